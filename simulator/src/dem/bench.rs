//! Throughput figures: particle-steps/s and bond-steps/s of the intact
//! phase of a compression run (the plates move, no bond has broken yet).

use super::compression::{CompressionConfig, CompressionTest};
use super::error::DemError;

/// One benchmark figure.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchFigure {
    /// Case label.
    pub case: String,
    /// Threads.
    pub threads: usize,
    /// Spheres.
    pub spheres: usize,
    /// Bonds.
    pub bonds: usize,
    /// Steps timed.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Wall time of the timed steps (s).
    pub seconds: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Bond-steps per second.
    pub bond_steps_per_s: f64,
}

/// Times `steps` steps of `config` on `threads` threads (after 200 warm-up
/// steps); `threads > 1` times the two-thread split.
pub fn measure(
    case: &str,
    mut config: CompressionConfig,
    threads: usize,
    steps: u64,
) -> Result<BenchFigure, DemError> {
    config.threads = threads;
    let t = CompressionTest::new(config)?;
    let mut sys = t.system().clone();
    // threads > 1: measure the two-thread split itself (a run would switch
    // to the serial path where that is measured faster)
    sys.split_choice.force_split = threads > 1;
    let go = |sys: &mut super::System| -> Result<f64, DemError> {
        sys.run(200)?;
        let s = std::time::Instant::now();
        sys.run(steps)?;
        Ok(s.elapsed().as_secs_f64())
    };
    #[cfg(feature = "parallel")]
    let seconds = {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| DemError::invalid("threads", threads, &e.to_string()))?;
        pool.install(|| go(&mut sys))?
    };
    #[cfg(not(feature = "parallel"))]
    let seconds = go(&mut sys)?;
    let n = sys.particles.len();
    let nb = sys.bonds.len();
    Ok(BenchFigure {
        case: case.to_string(),
        threads,
        spheres: n,
        bonds: nb,
        steps,
        dt_s: sys.params.dt,
        seconds,
        particle_steps_per_s: n as f64 * steps as f64 / seconds,
        bond_steps_per_s: nb as f64 * steps as f64 / seconds,
    })
}
