//! The spreader controller: one [`Controller::step`] per control period reads
//! the moisture sensor, runs the predictor and commands the disc-speed limit.
//!
//! # Chain (per step)
//!
//! ```text
//! reading ──monitor──▶ moisture M ──Eq. 12 form──▶ load F(M) ──inverse──▶ (A, B, D, E)
//!                                          │
//!                                          └──Hertz: v_c = K F^{5/6}──▶ n_max = 60 v_c / (2π S r)
//! ```
//!
//! (the models and their sources are documented in `fertibond-predictor`).
//!
//! # Safe fallback
//!
//! Whenever the reading is not trusted (see [`crate::sensor`]) or the
//! predictor fails, the controller commands the **fallback speed** and raises
//! the fault flag. By default the fallback is the smallest disc-speed limit
//! over the whole moisture validity range of the active set:
//!
//! ```text
//! n_fallback = min(n_max(M_min), n_max(M*), n_max(M_max))
//! ```
//!
//! with `M*` the predictor's moisture of the smallest load over the range
//! (`Predictor::smallest_load_moisture_pct`: an end, or the vertex of a
//! moisture model with a square term `c2 x²`, `c2 > 0`). That is the exact
//! minimum because `n_max` grows monotonically with `F` (`∝ F^{5/6}`), and
//! the smallest `F(M)` over the range lies at `M*`; the ends are evaluated
//! too, so the fallback never exceeds either end's limit. Whatever the true moisture
//! inside the validity range, that speed does not crush pellets that the
//! model would protect. Pellets wetter than the range (a sensor reading high
//! because it is right) are weaker still and outside what the model covers:
//! where that can happen, configure a lower fallback. An operator may set a
//! lower fallback, never a higher one ([`ControllerError::UnsafeFallback`]).
//!
//! # Conservative limit
//!
//! With [`ControllerConfig::limit_basis`] set to
//! [`LimitBasis::LowerBound`], the controller commands the disc limit at
//! the lower prediction bound of the crushing load at that confidence
//! (`Predictor::conservative_disc_limit_rpm`), instead of at the predicted
//! load: the speed at which only a fraction `(1 − c)/2` of pellets would be
//! weaker than the model allows. The fallback is then also at most the
//! smallest such limit over the moisture range
//! (`Predictor::lowest_load_bound_n`), and a coefficient set without
//! prediction intervals is refused (it cannot give that limit).
//!
//! # Targets the bonding-parameter inverse cannot reach
//!
//! Near the wet end of the range (paper set: above about 18.1 % moisture,
//! where the moisture-load line, Eq. 12 form, asks for less than the
//! smallest load the Box-Behnken box reaches) the inverse returns
//! `Infeasible`. The disc limit does not depend on the bonding parameters
//! (only on the load), so it is still valid there: the controller then takes
//! the saturating prediction, commands its disc limit and reports
//! [`Status::parameters_clamped`]; that is not a fault.
//!
//! # Coefficient updates
//!
//! [`Controller::load_coefficients`] takes a blob (the bytes of a flash
//! sector): it is decoded in place into caller-owned scratch storage,
//! checked and compiled into the controller's candidate predictor by
//! `Predictor::compile_blob_into` (magic, version, length, CRC-32, values),
//! and must give a valid fallback for the configured geometry; then the
//! candidate is swapped in.
//! Only then does it replace the active set; otherwise the controller keeps
//! the set it had (the built-in one at power-up) and returns the reason.

use core::fmt;

use fertibond_predictor::{
    builtin, CoefficientSet, Confidence, Error, Prediction, Predictor, SpreaderGeometry,
};

use crate::sensor::{
    InvalidMonitorConfig, MoistureSensor, MonitorConfig, SensorFault, SensorMonitor, Verdict,
};

/// The actuator: the disc drive's speed-limit input.
pub trait DiscDrive {
    /// Commands the highest allowed spinner-disc speed, rpm.
    fn set_speed_limit_rpm(&mut self, rpm: f32);
}

/// Settings of the [`Controller`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// The spreader: vane entry radius, m, and safety factor on the impact
    /// speed, - (default: 0.10 m and 1.5).
    pub geometry: SpreaderGeometry,
    /// Sensor plausibility settings (default: [`MonitorConfig::default`]).
    pub monitor: MonitorConfig,
    /// Disc speed used while faulted, rpm (default: `None`, the smallest
    /// disc limit over the moisture range; see the module docs). A value
    /// above that minimum is rejected.
    pub fallback_disc_speed_rpm: Option<f32>,
    /// Which load the commanded limit is computed at (default:
    /// [`LimitBasis::Predicted`]; see the module docs).
    pub limit_basis: LimitBasis,
}

/// The load the commanded disc limit is computed at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitBasis {
    /// The predicted crushing load (the moisture line).
    Predicted,
    /// The lower bound of a new pellet's crushing load at this confidence
    /// (the moisture line's prediction interval): a conservative limit.
    LowerBound(Confidence),
}

impl ControllerConfig {
    /// The defaults (a constant, for `const` storage).
    pub const DEFAULT: Self = Self {
        geometry: SpreaderGeometry {
            vane_entry_radius_m: 0.10,
            safety_factor: 1.5,
        },
        monitor: MonitorConfig::DEFAULT,
        fallback_disc_speed_rpm: None,
        limit_basis: LimitBasis::Predicted,
    };
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a controller could not be built or a coefficient set not installed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerError {
    /// The sensor monitor's settings are invalid.
    Monitor(InvalidMonitorConfig),
    /// The coefficient set (or blob) was rejected by the predictor.
    Coefficients(Error),
    /// The geometry lies outside what the coefficient set accepts.
    Geometry(Error),
    /// The configured fallback speed is not a positive finite number, or
    /// exceeds the smallest disc limit over the moisture range.
    UnsafeFallback {
        /// The configured fallback, rpm.
        configured_rpm: f32,
        /// The highest safe fallback for this set and geometry, rpm.
        safe_max_rpm: f32,
    },
}

impl fmt::Display for ControllerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControllerError::Monitor(e) => write!(f, "{e}"),
            ControllerError::Coefficients(e) => write!(f, "coefficient set rejected: {e}"),
            ControllerError::Geometry(e) => write!(f, "spreader geometry rejected: {e}"),
            ControllerError::UnsafeFallback {
                configured_rpm,
                safe_max_rpm,
            } => write!(
                f,
                "fallback disc speed {configured_rpm} rpm is unsafe: it must be positive and at most {safe_max_rpm} rpm"
            ),
        }
    }
}

/// Where the active coefficient set came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetSource {
    /// The set compiled into the firmware (`builtin::paper()`).
    Builtin,
    /// A blob accepted by [`Controller::load_coefficients`].
    Blob,
}

/// Why the controller is on its fallback speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The reading is not trusted.
    Sensor(SensorFault),
    /// The reading is plausible again, but not for long enough yet.
    Recovering {
        /// Good readings since the last fault.
        good_so_far: u32,
        /// Good readings needed.
        needed: u32,
    },
    /// The predictor failed on a trusted reading.
    Model(Error),
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Sensor(s) => write!(f, "{s}"),
            Fault::Recovering {
                good_so_far,
                needed,
            } => {
                write!(
                    f,
                    "recovering from a sensor fault ({good_so_far}/{needed} good readings)"
                )
            }
            Fault::Model(e) => write!(f, "predictor failed: {e}"),
        }
    }
}

/// The outcome of one [`Controller::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// The raw sensor reading, moisture %.
    pub reading_pct: f32,
    /// The disc-speed limit commanded this step, rpm.
    pub disc_speed_limit_rpm: f32,
    /// `Some` while on the fallback speed: why. The fault flag is
    /// `fault.is_some()` ([`Status::fault_flag`]).
    pub fault: Option<Fault>,
    /// The prediction behind the command (`None` on the fallback).
    pub prediction: Option<Prediction>,
    /// The load lay outside what the bonding-parameter inverse reaches, so
    /// the parameters in `prediction` were clamped to the box edge (the disc
    /// limit is unaffected; see the module docs).
    pub parameters_clamped: bool,
}

impl Status {
    /// The fault flag: true while the controller runs on its fallback speed.
    pub fn fault_flag(&self) -> bool {
        self.fault.is_some()
    }
}

/// The spreader controller (see the module docs).
///
/// About 3.8 KB (two compiled predictors: the active one and the candidate
/// that set changes compile into). On a small-stack target keep it in a
/// `static`: [`Controller::unloaded`] is a `const fn`, and
/// [`Controller::init_builtin`], [`Controller::init`] and
/// [`Controller::load_coefficients`] work in place.
#[derive(Debug, Clone)]
pub struct Controller {
    predictor: Predictor,
    /// Where set changes are compiled and checked before they are swapped
    /// in; its contents between calls are unspecified.
    candidate: Predictor,
    source: SetSource,
    geometry: SpreaderGeometry,
    fallback_rpm: f32,
    configured_fallback: Option<f32>,
    monitor: SensorMonitor,
    limit_basis: LimitBasis,
}

/// The smallest disc limit over the moisture range (see the module docs):
/// at the moisture of the smallest load, and at both ends.
fn safe_fallback(p: &Predictor, g: &SpreaderGeometry) -> Result<f32, ControllerError> {
    let (lo, hi) = p.moisture_range_pct();
    let mut min = f32::INFINITY;
    for m in [lo, p.smallest_load_moisture_pct(), hi] {
        let (pred, sat) = p.predict_saturating(m, g);
        if sat.geometry_clamped {
            // `predict` names the bad geometry value; the saturating call
            // only says that it clamped.
            return Err(ControllerError::Geometry(match p.predict(m, g) {
                Err(e) => e,
                Ok(_) => Error::InvalidModel("geometry clamped"),
            }));
        }
        let rpm = pred.disc_speed_limit_rpm;
        if !(rpm.is_finite() && rpm > 0.0) {
            return Err(ControllerError::Coefficients(Error::InvalidModel(
                "disc-speed limit in the moisture range is not positive",
            )));
        }
        min = min.min(rpm);
    }
    Ok(min)
}

/// [`safe_fallback`] for the configured limit basis: on the lower bound,
/// also at most the smallest conservative limit over the moisture range.
fn basis_fallback(
    p: &Predictor,
    g: &SpreaderGeometry,
    basis: LimitBasis,
) -> Result<f32, ControllerError> {
    let safe = safe_fallback(p, g)?;
    let LimitBasis::LowerBound(c) = basis else {
        return Ok(safe);
    };
    let lower = p
        .lowest_load_bound_n(c)
        .and_then(|(_, m)| p.conservative_disc_limit_rpm(m, g, c))
        .map_err(ControllerError::Coefficients)?;
    if !(lower.is_finite() && lower > 0.0) {
        return Err(ControllerError::Coefficients(Error::InvalidModel(
            "the lower load bound is not positive somewhere in the moisture range",
        )));
    }
    Ok(safe.min(lower))
}

fn choose_fallback(configured: Option<f32>, safe_max_rpm: f32) -> Result<f32, ControllerError> {
    match configured {
        None => Ok(safe_max_rpm),
        Some(rpm) if rpm.is_finite() && rpm > 0.0 && rpm <= safe_max_rpm => Ok(rpm),
        Some(rpm) => Err(ControllerError::UnsafeFallback {
            configured_rpm: rpm,
            safe_max_rpm,
        }),
    }
}

impl Controller {
    /// A controller with no coefficient set, as a constant (storage for
    /// [`Controller::init_builtin`] or [`Controller::init`]). Until one of
    /// those succeeds it is faulted on every reading (every moisture is out
    /// of the empty range, or the monitor is still recovering) and commands
    /// a fallback of 0 rpm: the disc stays stopped.
    pub const fn unloaded() -> Self {
        Self {
            predictor: Predictor::unloaded(),
            candidate: Predictor::unloaded(),
            source: SetSource::Builtin,
            geometry: ControllerConfig::DEFAULT.geometry,
            fallback_rpm: 0.0,
            configured_fallback: None,
            monitor: SensorMonitor::DEFAULT,
            limit_basis: LimitBasis::Predicted,
        }
    }

    /// A controller running the built-in paper set (by value: about 3.8 KB
    /// of result plus a 3.3 KB set on the stack; on a small-stack target use
    /// [`Controller::init_builtin`]).
    pub fn with_builtin(config: ControllerConfig) -> Result<Self, ControllerError> {
        Self::new_from(&builtin::paper(), config, SetSource::Builtin)
    }

    /// A controller running `set`, which counts as a [`SetSource::Blob`].
    pub fn new(set: &CoefficientSet, config: ControllerConfig) -> Result<Self, ControllerError> {
        Self::new_from(set, config, SetSource::Blob)
    }

    fn new_from(
        set: &CoefficientSet,
        config: ControllerConfig,
        source: SetSource,
    ) -> Result<Self, ControllerError> {
        let mut c = Self::unloaded();
        c.install(set, config, source)?;
        Ok(c)
    }

    /// [`Controller::with_builtin`] in place: writes the built-in set into
    /// `scratch` (caller-owned, e.g. a `static`; its contents afterwards
    /// are the paper set), compiles it into this controller's storage and
    /// configures it, with nothing of the set's or the predictor's size on
    /// the stack. On `Err` the controller keeps its previous set and
    /// configuration.
    pub fn init_builtin(
        &mut self,
        config: ControllerConfig,
        scratch: &mut CoefficientSet,
    ) -> Result<(), ControllerError> {
        builtin::paper_into(scratch);
        self.install(scratch, config, SetSource::Builtin)
    }

    /// [`Controller::new`] in place (the set counts as a
    /// [`SetSource::Blob`]). On `Err` the controller keeps its previous set
    /// and configuration.
    pub fn init(
        &mut self,
        set: &CoefficientSet,
        config: ControllerConfig,
    ) -> Result<(), ControllerError> {
        self.install(set, config, SetSource::Blob)
    }

    /// Compiles `set` into the candidate, checks it and the configuration,
    /// then swaps it in and resets the monitor. Changes nothing on `Err`
    /// (but the candidate's contents).
    fn install(
        &mut self,
        set: &CoefficientSet,
        config: ControllerConfig,
        source: SetSource,
    ) -> Result<(), ControllerError> {
        let monitor = SensorMonitor::new(config.monitor).map_err(ControllerError::Monitor)?;
        self.candidate
            .compile_into(set)
            .map_err(ControllerError::Coefficients)?;
        let fallback_rpm = choose_fallback(
            config.fallback_disc_speed_rpm,
            basis_fallback(&self.candidate, &config.geometry, config.limit_basis)?,
        )?;
        core::mem::swap(&mut self.predictor, &mut self.candidate);
        self.source = source;
        self.limit_basis = config.limit_basis;
        self.geometry = config.geometry;
        self.fallback_rpm = fallback_rpm;
        self.configured_fallback = config.fallback_disc_speed_rpm;
        self.monitor = monitor;
        Ok(())
    }

    /// Where the active coefficient set came from.
    pub fn source(&self) -> SetSource {
        self.source
    }

    /// The active compiled predictor.
    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    /// The disc speed commanded while faulted, rpm.
    pub fn fallback_rpm(&self) -> f32 {
        self.fallback_rpm
    }

    /// The load the commanded limit is computed at.
    pub fn limit_basis(&self) -> LimitBasis {
        self.limit_basis
    }

    /// Installs the coefficient set in `blob` if it passes every check;
    /// otherwise keeps the active set and says why. Sensor-monitor state is
    /// kept either way.
    ///
    /// `scratch` is caller-owned storage for the decoded set (3.3 KB): the
    /// blob is decoded into it in place and compiled into the controller's
    /// candidate predictor (`Predictor::compile_blob_into`), which is
    /// swapped in only when every check passes, so neither the set nor a
    /// predictor sits on the stack, and a firmware can keep the scratch in
    /// a static. Its contents afterwards are unspecified (a valid set or
    /// a partly decoded one); the active predictor never depends on it.
    pub fn load_coefficients(
        &mut self,
        blob: &[u8],
        scratch: &mut CoefficientSet,
    ) -> Result<(), ControllerError> {
        // Compiled and checked in the candidate's storage, then swapped in:
        // neither the set nor a predictor is ever built on the stack.
        self.candidate
            .compile_blob_into(blob, scratch)
            .map_err(ControllerError::Coefficients)?;
        let fallback_rpm = choose_fallback(
            self.configured_fallback,
            basis_fallback(&self.candidate, &self.geometry, self.limit_basis)?,
        )?;
        core::mem::swap(&mut self.predictor, &mut self.candidate);
        self.fallback_rpm = fallback_rpm;
        self.source = SetSource::Blob;
        Ok(())
    }

    /// One control period: read, judge, predict, command.
    pub fn step(&mut self, sensor: &mut impl MoistureSensor, drive: &mut impl DiscDrive) -> Status {
        let reading = sensor.read_moisture_pct();
        let status = self.evaluate(reading);
        drive.set_speed_limit_rpm(status.disc_speed_limit_rpm);
        status
    }

    /// The decision for one reading, without the I/O (what
    /// [`Controller::step`] commands).
    pub fn evaluate(&mut self, reading_pct: f32) -> Status {
        let (lo, hi) = self.predictor.moisture_range_pct();
        let fallback = |fault| Status {
            reading_pct,
            disc_speed_limit_rpm: self.fallback_rpm,
            fault: Some(fault),
            prediction: None,
            parameters_clamped: false,
        };
        let moisture = match self.monitor.check(reading_pct, lo, hi) {
            Verdict::Good(m) => m,
            Verdict::Fault(f) => return fallback(Fault::Sensor(f)),
            Verdict::Recovering {
                good_so_far,
                needed,
                ..
            } => {
                return fallback(Fault::Recovering {
                    good_so_far,
                    needed,
                })
            }
        };
        let (prediction, clamped) = match self.predictor.predict(moisture, &self.geometry) {
            Ok(p) => (p, false),
            Err(Error::Infeasible { .. }) => {
                let (p, sat) = self.predictor.predict_saturating(moisture, &self.geometry);
                if sat.moisture_clamped || sat.moisture_non_finite || sat.geometry_clamped {
                    return fallback(Fault::Model(Error::InvalidModel(
                        "saturating prediction clamped more than the inverse target",
                    )));
                }
                (p, true)
            }
            Err(e) => return fallback(Fault::Model(e)),
        };
        let rpm = match self.limit_basis {
            LimitBasis::Predicted => prediction.disc_speed_limit_rpm,
            LimitBasis::LowerBound(c) => {
                match self
                    .predictor
                    .conservative_disc_limit_rpm(moisture, &self.geometry, c)
                {
                    Ok(rpm) => rpm,
                    Err(e) => return fallback(Fault::Model(e)),
                }
            }
        };
        if !(rpm.is_finite() && rpm > 0.0) {
            return fallback(Fault::Model(Error::NonFinite("disc-speed limit")));
        }
        Status {
            reading_pct,
            disc_speed_limit_rpm: rpm,
            fault: None,
            prediction: Some(prediction),
            parameters_clamped: clamped,
        }
    }
}

#[cfg(test)]
mod tests;
