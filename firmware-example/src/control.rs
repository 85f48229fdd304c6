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
//! n_fallback = min(n_max(M_min), n_max(M_max))
//! ```
//!
//! which is the exact minimum because `F(M)` is linear in `M` and `n_max`
//! grows monotonically with `F` (`∝ F^{5/6}`). Whatever the true moisture,
//! that speed does not crush pellets that the model would protect. An
//! operator may set a lower fallback, never a higher one
//! ([`ControllerError::UnsafeFallback`]).
//!
//! # Targets the bonding-parameter inverse cannot reach
//!
//! Near the wet end of the range (paper set: above about 18.3 % moisture,
//! where Eq. 12 asks for less than the smallest load the Box-Behnken box
//! reaches) the inverse returns `Infeasible`. The disc limit does not depend
//! on the bonding parameters (only on the load), so it is still valid there:
//! the controller then takes the saturating prediction, commands its disc
//! limit and reports [`Status::parameters_clamped`]; that is not a fault.
//!
//! # Coefficient updates
//!
//! [`Controller::load_coefficients`] takes a blob (the bytes of a flash
//! sector): it is decoded and checked by
//! `CoefficientSet::from_blob` (magic, version, length, CRC-32, values),
//! compiled, and must give a valid fallback for the configured geometry.
//! Only then does it replace the active set; otherwise the controller keeps
//! the set it had (the built-in one at power-up) and returns the reason.

use core::fmt;

use fertibond_predictor::{
    builtin, CoefficientSet, Error, Prediction, Predictor, SpreaderGeometry,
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
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            geometry: SpreaderGeometry {
                vane_entry_radius_m: 0.10,
                safety_factor: 1.5,
            },
            monitor: MonitorConfig::default(),
            fallback_disc_speed_rpm: None,
        }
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
#[derive(Debug, Clone)]
pub struct Controller {
    predictor: Predictor,
    source: SetSource,
    geometry: SpreaderGeometry,
    fallback_rpm: f32,
    configured_fallback: Option<f32>,
    monitor: SensorMonitor,
}

/// The smallest disc limit over the moisture range (see the module docs).
fn safe_fallback(p: &Predictor, g: &SpreaderGeometry) -> Result<f32, ControllerError> {
    let (lo, hi) = p.moisture_range_pct();
    let mut min = f32::INFINITY;
    for m in [lo, hi] {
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
                "disc-speed limit at the end of the moisture range is not positive",
            )));
        }
        min = min.min(rpm);
    }
    Ok(min)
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
    /// A controller running the built-in paper set.
    pub fn with_builtin(config: ControllerConfig) -> Result<Self, ControllerError> {
        let set = builtin::paper();
        let mut c = Self::new(&set, config)?;
        c.source = SetSource::Builtin;
        Ok(c)
    }

    /// A controller running `set`, which counts as a [`SetSource::Blob`].
    pub fn new(set: &CoefficientSet, config: ControllerConfig) -> Result<Self, ControllerError> {
        let monitor = SensorMonitor::new(config.monitor).map_err(ControllerError::Monitor)?;
        let predictor = Predictor::new(set).map_err(ControllerError::Coefficients)?;
        let safe = safe_fallback(&predictor, &config.geometry)?;
        let fallback_rpm = choose_fallback(config.fallback_disc_speed_rpm, safe)?;
        Ok(Self {
            predictor,
            source: SetSource::Blob,
            geometry: config.geometry,
            fallback_rpm,
            configured_fallback: config.fallback_disc_speed_rpm,
            monitor,
        })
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

    /// Installs the coefficient set in `blob` if it passes every check;
    /// otherwise keeps the active set and says why. Sensor-monitor state is
    /// kept either way.
    pub fn load_coefficients(&mut self, blob: &[u8]) -> Result<(), ControllerError> {
        let predictor = CoefficientSet::from_blob(blob)
            .and_then(|set| Predictor::new(&set))
            .map_err(ControllerError::Coefficients)?;
        let safe = safe_fallback(&predictor, &self.geometry)?;
        let fallback_rpm = choose_fallback(self.configured_fallback, safe)?;
        self.predictor = predictor;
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
        let rpm = prediction.disc_speed_limit_rpm;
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
