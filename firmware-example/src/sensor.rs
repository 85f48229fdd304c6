//! The moisture sensor: the trait the controller reads, a scripted stand-in
//! for the firmware demo and the tests, and the plausibility monitor that
//! turns raw readings into trusted moisture values or [`SensorFault`]s.
//!
//! # Fault rules
//!
//! A reading `x` (moisture content, % wet basis) is checked in this order:
//!
//! 1. **Non-finite**: `x` is NaN or ±∞ (a dead ADC channel or a broken
//!    conversion). Fault [`SensorFault::NonFinite`].
//! 2. **Out of range**: `x < min` or `x > max`, where `[min, max]` is the
//!    moisture validity range of the active coefficient set (7.4 to 18.9 %
//!    for the paper's Eq. 12). Outside it the load model is an extrapolation
//!    nobody validated. Fault [`SensorFault::OutOfRange`].
//! 3. **Stuck**: a real capacitive or NIR moisture signal carries noise, so
//!    `n ≥ stuck_samples` consecutive readings with `|x_k − x_first| ≤
//!    stuck_band_pct` (all within the band around the first of the run) mean
//!    a frozen sensor or a hung bus. Fault [`SensorFault::Stuck`], held
//!    until a reading leaves the band.
//!
//! Leaving a fault needs `recovery_samples` consecutive good readings
//! (hysteresis), so a flickering sensor cannot toggle the disc speed.

use core::fmt;

/// A source of moisture readings (moisture content, % wet basis).
///
/// A sensor that cannot produce a value returns NaN; the controller treats
/// that as a fault, never as a number.
pub trait MoistureSensor {
    /// One reading, moisture content in % (wet basis).
    fn read_moisture_pct(&mut self) -> f32;
}

/// A sensor that replays a fixed list of readings, then repeats the last one
/// (which the monitor will, correctly, flag as stuck after a while). An empty
/// list reads NaN.
#[derive(Debug, Clone)]
pub struct ScriptedSensor<'a> {
    readings: &'a [f32],
    next: usize,
}

impl<'a> ScriptedSensor<'a> {
    /// A sensor replaying `readings` (moisture, %).
    pub const fn new(readings: &'a [f32]) -> Self {
        Self { readings, next: 0 }
    }

    /// How many readings have been taken so far.
    pub fn taken(&self) -> usize {
        self.next
    }
}

impl MoistureSensor for ScriptedSensor<'_> {
    fn read_moisture_pct(&mut self) -> f32 {
        let value = match self.readings.get(self.next) {
            Some(&x) => x,
            None => self.readings.last().copied().unwrap_or(f32::NAN),
        };
        self.next = self.next.saturating_add(1);
        value
    }
}

/// Why a reading is not trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorFault {
    /// The reading was NaN or infinite.
    NonFinite,
    /// The reading lies outside the model's moisture validity range.
    OutOfRange {
        /// The reading, moisture %.
        value_pct: f32,
        /// The lowest valid moisture, %.
        min_pct: f32,
        /// The highest valid moisture, %.
        max_pct: f32,
    },
    /// The reading has not moved for `samples` consecutive samples.
    Stuck {
        /// The frozen value, moisture %.
        value_pct: f32,
        /// Consecutive samples inside the stuck band so far.
        samples: u32,
    },
}

impl fmt::Display for SensorFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SensorFault::NonFinite => write!(f, "moisture reading is not finite"),
            SensorFault::OutOfRange {
                value_pct,
                min_pct,
                max_pct,
            } => write!(
                f,
                "moisture reading {value_pct} % is outside the model's range [{min_pct}, {max_pct}] %"
            ),
            SensorFault::Stuck { value_pct, samples } => write!(
                f,
                "moisture reading stuck at {value_pct} % for {samples} samples"
            ),
        }
    }
}

/// Settings of the [`SensorMonitor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorConfig {
    /// Consecutive readings inside the stuck band that declare the sensor
    /// stuck, samples (default: 20; at a 10 Hz loop, 2 s of a frozen value).
    /// Must be at least 2.
    pub stuck_samples: u32,
    /// Half-width of the stuck band, moisture % (default: 1e-4 %, far below
    /// any real sensor's noise floor, so only a frozen value trips it).
    /// Must be finite and ≥ 0.
    pub stuck_band_pct: f32,
    /// Consecutive good readings needed to leave a fault, samples (default:
    /// 3). Must be at least 1.
    pub recovery_samples: u32,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            stuck_samples: 20,
            stuck_band_pct: 1e-4,
            recovery_samples: 3,
        }
    }
}

/// A [`MonitorConfig`] field with an impossible value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvalidMonitorConfig {
    /// The field's name.
    pub field: &'static str,
    /// Its value, as f32.
    pub value: f32,
    /// What it must satisfy.
    pub rule: &'static str,
}

impl fmt::Display for InvalidMonitorConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "monitor setting {} = {} is invalid: it must be {}",
            self.field, self.value, self.rule
        )
    }
}

impl MonitorConfig {
    /// Checks every field; the first bad one is named in the error.
    pub fn validate(&self) -> Result<(), InvalidMonitorConfig> {
        if self.stuck_samples < 2 {
            return Err(InvalidMonitorConfig {
                field: "stuck_samples",
                value: self.stuck_samples as f32,
                rule: "at least 2",
            });
        }
        if !(self.stuck_band_pct.is_finite() && self.stuck_band_pct >= 0.0) {
            return Err(InvalidMonitorConfig {
                field: "stuck_band_pct",
                value: self.stuck_band_pct,
                rule: "finite and >= 0",
            });
        }
        if self.recovery_samples < 1 {
            return Err(InvalidMonitorConfig {
                field: "recovery_samples",
                value: self.recovery_samples as f32,
                rule: "at least 1",
            });
        }
        Ok(())
    }
}

/// What the monitor concluded about one reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// The reading is trusted: moisture %, ready for the model.
    Good(f32),
    /// The reading itself is bad.
    Fault(SensorFault),
    /// The reading is plausible, but the monitor is still inside its
    /// recovery window after a fault: `good_so_far` of `needed` good
    /// readings seen. The controller stays on its fallback.
    Recovering {
        /// The (plausible) reading, moisture %.
        value_pct: f32,
        /// Good readings seen since the last fault.
        good_so_far: u32,
        /// Good readings needed to leave the fault.
        needed: u32,
    },
}

/// Turns raw readings into [`Verdict`]s (see the module docs for the rules).
#[derive(Debug, Clone)]
pub struct SensorMonitor {
    config: MonitorConfig,
    /// First value of the current run of near-identical readings.
    run_value: f32,
    /// Length of that run (0 before the first finite reading).
    run_len: u32,
    /// Good readings since the last fault; `None` when not recovering.
    recovering: Option<u32>,
}

impl SensorMonitor {
    /// A monitor with checked settings. It starts in the "recovering" state,
    /// so the first `recovery_samples` readings after power-up are not yet
    /// trusted.
    pub fn new(config: MonitorConfig) -> Result<Self, InvalidMonitorConfig> {
        config.validate()?;
        Ok(Self {
            config,
            run_value: f32::NAN,
            run_len: 0,
            recovering: Some(0),
        })
    }

    /// The settings.
    pub fn config(&self) -> &MonitorConfig {
        &self.config
    }

    /// Judges one reading against the validity range `[min_pct, max_pct]`.
    pub fn check(&mut self, reading_pct: f32, min_pct: f32, max_pct: f32) -> Verdict {
        let fault = self.classify(reading_pct, min_pct, max_pct);
        match fault {
            Some(fault) => {
                self.recovering = Some(0);
                Verdict::Fault(fault)
            }
            None => match self.recovering {
                None => Verdict::Good(reading_pct),
                Some(seen) => {
                    let seen = seen.saturating_add(1);
                    if seen >= self.config.recovery_samples {
                        self.recovering = None;
                        Verdict::Good(reading_pct)
                    } else {
                        self.recovering = Some(seen);
                        Verdict::Recovering {
                            value_pct: reading_pct,
                            good_so_far: seen,
                            needed: self.config.recovery_samples,
                        }
                    }
                }
            },
        }
    }

    fn classify(&mut self, x: f32, min_pct: f32, max_pct: f32) -> Option<SensorFault> {
        if !x.is_finite() {
            // A NaN breaks any run of equal values.
            self.run_len = 0;
            return Some(SensorFault::NonFinite);
        }
        // Track the run before the range check, so a sensor frozen outside
        // the range is still reported as stuck once the run is long enough.
        if self.run_len > 0 && (x - self.run_value).abs() <= self.config.stuck_band_pct {
            self.run_len = self.run_len.saturating_add(1);
        } else {
            self.run_value = x;
            self.run_len = 1;
        }
        if self.run_len >= self.config.stuck_samples {
            return Some(SensorFault::Stuck {
                value_pct: self.run_value,
                samples: self.run_len,
            });
        }
        // `!(a <= b)` style so that a NaN bound also counts as out of range.
        if !(x >= min_pct && x <= max_pct) {
            return Some(SensorFault::OutOfRange {
                value_pct: x,
                min_pct,
                max_pct,
            });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: f32 = 7.4;
    const MAX: f32 = 18.9;

    fn monitor(stuck: u32, recovery: u32) -> SensorMonitor {
        SensorMonitor::new(MonitorConfig {
            stuck_samples: stuck,
            stuck_band_pct: 1e-4,
            recovery_samples: recovery,
        })
        .expect("valid test config")
    }

    /// A slowly varying, noisy but plausible signal around `centre` %.
    fn wobble(k: u32, centre: f32) -> f32 {
        centre + 0.01 * ((k % 7) as f32 - 3.0)
    }

    #[test]
    fn good_readings_pass_after_power_up_recovery() {
        let mut m = monitor(20, 3);
        assert!(matches!(
            m.check(12.0, MIN, MAX),
            Verdict::Recovering {
                good_so_far: 1,
                needed: 3,
                ..
            }
        ));
        assert!(matches!(
            m.check(12.01, MIN, MAX),
            Verdict::Recovering { good_so_far: 2, .. }
        ));
        assert_eq!(m.check(12.02, MIN, MAX), Verdict::Good(12.02));
        for k in 0..200 {
            let x = wobble(k, 12.0);
            assert_eq!(m.check(x, MIN, MAX), Verdict::Good(x), "sample {k}");
        }
    }

    #[test]
    fn nan_and_infinities_are_faults() {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut m = monitor(20, 1);
            assert_eq!(
                m.check(bad, MIN, MAX),
                Verdict::Fault(SensorFault::NonFinite)
            );
        }
    }

    #[test]
    fn out_of_range_is_a_fault_and_the_bounds_are_inclusive() {
        let mut m = monitor(20, 1);
        assert_eq!(m.check(MIN, MIN, MAX), Verdict::Good(MIN));
        assert_eq!(m.check(MAX, MIN, MAX), Verdict::Good(MAX));
        for bad in [7.3999, 18.9001, -1.0, 100.0, f32::MAX, f32::MIN] {
            assert_eq!(
                m.check(bad, MIN, MAX),
                Verdict::Fault(SensorFault::OutOfRange {
                    value_pct: bad,
                    min_pct: MIN,
                    max_pct: MAX
                }),
                "reading {bad}"
            );
            // Leave the fault again for the next case.
            assert_eq!(
                m.check(12.0 + bad.signum() * 0.1, MIN, MAX),
                Verdict::Good(12.0 + bad.signum() * 0.1)
            );
        }
    }

    #[test]
    fn a_frozen_value_is_stuck_after_exactly_stuck_samples_and_stays_stuck() {
        let mut m = monitor(5, 1);
        for k in 1..5 {
            assert_eq!(m.check(11.0, MIN, MAX), Verdict::Good(11.0), "sample {k}");
        }
        for k in 5..12 {
            assert_eq!(
                m.check(11.0, MIN, MAX),
                Verdict::Fault(SensorFault::Stuck {
                    value_pct: 11.0,
                    samples: k
                }),
                "sample {k}"
            );
        }
        // Any movement beyond the band clears it (recovery_samples = 1).
        assert_eq!(m.check(11.5, MIN, MAX), Verdict::Good(11.5));
    }

    #[test]
    fn readings_inside_the_band_count_as_stuck_outside_do_not() {
        let mut m = monitor(4, 1);
        // Within ±1e-4 of the first of the run: stuck at the 4th.
        for x in [10.0, 10.00005, 9.99995] {
            assert_eq!(m.check(x, MIN, MAX), Verdict::Good(x));
        }
        assert!(matches!(
            m.check(10.00008, MIN, MAX),
            Verdict::Fault(SensorFault::Stuck { samples: 4, .. })
        ));
        // A genuinely noisy signal never trips it.
        let mut m = monitor(4, 1);
        for k in 0..500 {
            let x = wobble(k, 10.0);
            assert_eq!(m.check(x, MIN, MAX), Verdict::Good(x), "sample {k}");
        }
    }

    #[test]
    fn a_sensor_frozen_out_of_range_becomes_stuck() {
        let mut m = monitor(3, 1);
        assert!(matches!(
            m.check(30.0, MIN, MAX),
            Verdict::Fault(SensorFault::OutOfRange { .. })
        ));
        assert!(matches!(
            m.check(30.0, MIN, MAX),
            Verdict::Fault(SensorFault::OutOfRange { .. })
        ));
        assert!(matches!(
            m.check(30.0, MIN, MAX),
            Verdict::Fault(SensorFault::Stuck { samples: 3, .. })
        ));
    }

    #[test]
    fn recovery_needs_consecutive_good_readings() {
        let mut m = monitor(20, 3);
        for x in [12.0, 12.1, 12.2] {
            m.check(x, MIN, MAX);
        }
        assert!(matches!(m.check(f32::NAN, MIN, MAX), Verdict::Fault(_)));
        assert!(matches!(
            m.check(12.3, MIN, MAX),
            Verdict::Recovering { good_so_far: 1, .. }
        ));
        assert!(matches!(
            m.check(12.4, MIN, MAX),
            Verdict::Recovering { good_so_far: 2, .. }
        ));
        // A fault inside the window restarts it.
        assert!(matches!(m.check(50.0, MIN, MAX), Verdict::Fault(_)));
        assert!(matches!(
            m.check(12.5, MIN, MAX),
            Verdict::Recovering { good_so_far: 1, .. }
        ));
        assert!(matches!(
            m.check(12.6, MIN, MAX),
            Verdict::Recovering { good_so_far: 2, .. }
        ));
        assert_eq!(m.check(12.7, MIN, MAX), Verdict::Good(12.7));
    }

    #[test]
    fn bad_settings_are_rejected_by_name() {
        let bad = [
            (
                MonitorConfig {
                    stuck_samples: 1,
                    ..MonitorConfig::default()
                },
                "stuck_samples",
            ),
            (
                MonitorConfig {
                    stuck_band_pct: -1.0,
                    ..MonitorConfig::default()
                },
                "stuck_band_pct",
            ),
            (
                MonitorConfig {
                    stuck_band_pct: f32::NAN,
                    ..MonitorConfig::default()
                },
                "stuck_band_pct",
            ),
            (
                MonitorConfig {
                    recovery_samples: 0,
                    ..MonitorConfig::default()
                },
                "recovery_samples",
            ),
        ];
        for (config, field) in bad {
            let err = SensorMonitor::new(config).expect_err(field);
            assert_eq!(err.field, field);
        }
        assert!(SensorMonitor::new(MonitorConfig::default()).is_ok());
    }

    #[test]
    fn scripted_sensor_replays_then_holds_the_last_value() {
        let mut s = ScriptedSensor::new(&[1.0, 2.0]);
        assert_eq!(s.read_moisture_pct(), 1.0);
        assert_eq!(s.read_moisture_pct(), 2.0);
        assert_eq!(s.read_moisture_pct(), 2.0);
        assert_eq!(s.taken(), 3);
        assert!(ScriptedSensor::new(&[]).read_moisture_pct().is_nan());
    }
}
