//! The EDEM-equivalent pellet: the construction calibrated to the paper's
//! own EDEM runs (`fertibond edem-calibrate`, fitted on Tables 4 and 6,
//! Table 7 held out; the committed calibration is `data/edem/`).
//!
//! EDEM's *Hertz-Mindlin with Bonding* differs from the default engine in
//! two ways that the calibration settles:
//!
//! - **The separation rule** (paper section 2.3.2: a bond breaks "when the
//!   force and torque reach their limit values or the distance between
//!   particles exceeds the set contact radius"): a bond also breaks when
//!   its spheres' centre distance exceeds `pellet.bond_distance_factor`
//!   times the sum of their radii (`bond.break_beyond_contact_radius`).
//! - **Where the plate starts**: the paper's plate starts clear of the
//!   pellet and its Y1 counts from there; the gap
//!   ([`EDEM_PLATE_GAP_MM`]) is a pure travel offset
//!   (`loading.initial_gap_mm`), fitted to the fit tables' Y1 without new
//!   runs. The travel cap grows by the same gap, so the pellet is pressed
//!   as far as the default's.
//!
//! Everything else is the default pellet (R = 0.5 mm spheres, random dense
//! at solid fraction 0.55, bonds formed within 1.1 x (Ri + Rj)): of the
//! constructions scored on the fit tables (VALIDATION.md, section 4.1),
//! the better. A test
//! (`tests/tests/edem_preset.rs`) holds this preset equal to
//! `data/edem/best.toml`, and reruns one hold-out point against its
//! committed result.

use super::CompressionConfig;

/// The plate's starting gap fitted to the Y1 of Tables 4 and 6 (mm).
pub const EDEM_PLATE_GAP_MM: f64 = 0.47;

impl CompressionConfig {
    /// The EDEM-equivalent pellet (module docs): the default pellet with
    /// EDEM's separation rule and the calibrated plate gap.
    pub fn edem_equivalent() -> Self {
        let mut c = Self::default();
        c.apply_edem_rules();
        c
    }

    /// Puts this configuration on EDEM's rules: the separation rule on, the
    /// plate started [`EDEM_PLATE_GAP_MM`] clear, and the travel cap grown
    /// by the gap so that the pellet is pressed as far as before.
    pub fn apply_edem_rules(&mut self) {
        self.bond.break_beyond_contact_radius = true;
        self.loading.start_clear_by(EDEM_PLATE_GAP_MM);
    }
}
