//! Work above the DEM engine: studies that run it many times, the LAMMPS
//! peer they compare with, and the files and figures of one run. The
//! engine ([`crate::dem`]) knows nothing of this layer; studies of many
//! runs run them through [`crate::campaign`], the crate's one batch runner.
//!
//! - [`convergence`]: the paired, ensemble time-step and plate-speed study
//!   (`fertibond convergence`);
//! - [`edem_parity`]: our engine at every EDEM run of the paper (Tables
//!   4, 6, 7), side by side with EDEM's loads (`fertibond edem-parity`);
//! - [`edem_calibration`]: the pellet construction fitted to those runs
//!   (`fertibond edem-calibrate`);
//! - [`mod@bench`]: engine throughput, in rounds, and its ratio to LAMMPS
//!   (`fertibond bench`);
//! - [`campaign_bench`]: how well the quick regeneration's campaigns fill
//!   the cores, and the wall time predicted for larger nodes
//!   (`fertibond bench --campaign`);
//! - [`lammps`]: the LAMMPS peer's structure files, and timing its deck;
//! - [`simulate`]: one run as `fertibond simulate` makes it (the
//!   sensitivity perturbation, the quasi-static check, the output files);
//! - [`curve_figures`]: a run's load, breakage and energy charts (SVG).

pub mod bench;
pub mod campaign_bench;
pub mod convergence;
pub mod curve_figures;
pub mod edem_calibration;
pub mod edem_parity;
pub mod lammps;
pub mod simulate;
