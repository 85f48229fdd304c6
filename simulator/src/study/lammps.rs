//! Driving the LAMMPS peer: its structure files, and timing its deck
//! `in.pellet` in a LAMMPS binary (`lmp`) for the speed comparison of
//! `fertibond bench`.

use std::path::{Path, PathBuf};

use crate::dem::PeerStructure;

/// Errors of a LAMMPS run.
#[derive(Debug, thiserror::Error)]
pub enum LammpsError {
    /// The deck `in.pellet` is not next to the data directory.
    #[error("peer deck in.pellet next to {}", data.display())]
    Deck {
        /// The data directory.
        data: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The scratch directory of the run could not be made.
    #[error("creating {}", dir.display())]
    Scratch {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The binary could not be started.
    #[error("running LAMMPS `{}`", lmp.display())]
    Spawn {
        /// The binary.
        lmp: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// LAMMPS exited with an error.
    #[error("LAMMPS `{}` failed ({status}): {tail}", lmp.display())]
    Failed {
        /// The binary.
        lmp: PathBuf,
        /// Its exit status.
        status: std::process::ExitStatus,
        /// The last lines of its output, ` | `-separated, last first.
        tail: String,
    },
    /// A "Loop time" line of its log holds a field that is not a number.
    #[error("LAMMPS {what}")]
    LoopLine {
        /// `loop time`, `loop steps` or `loop atoms`.
        what: &'static str,
        /// The cause.
        source: std::num::ParseFloatError,
    },
    /// Its log holds no loop time.
    #[error("LAMMPS `{}` printed no loop time", lmp.display())]
    NoLoopTime {
        /// The binary.
        lmp: PathBuf,
    },
}

/// The structure file of a peer structure in the peer's data directory.
pub fn peer_data_file(dir: &Path, which: PeerStructure) -> PathBuf {
    match which {
        PeerStructure::R05 => dir.join("init_r05.data"),
        PeerStructure::R03 => dir.join("init_r03.data.gz"),
    }
}

/// The case name of a peer structure (the bench rows of both codes use it).
pub fn peer_name(which: PeerStructure) -> &'static str {
    match which {
        PeerStructure::R05 => "peer R=0.5 mm",
        PeerStructure::R03 => "peer R=0.3 mm",
    }
}

/// The timing of one LAMMPS run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LammpsTiming {
    /// Loop time summed over the run's loops (s).
    pub seconds: f64,
    /// Particle-steps per second over them.
    pub particle_steps_per_s: f64,
}

/// Sums LAMMPS's "Loop time of T on P procs for N steps with M atoms"
/// lines of `log`: the loop time and the particle-steps `N M`; `None`
/// without a positive loop time.
pub fn parse_loop_times(log: &str) -> Result<Option<LammpsTiming>, LammpsError> {
    let (mut seconds, mut particle_steps) = (0.0, 0.0);
    let num = |s: &str, what| {
        s.parse::<f64>()
            .map_err(|source| LammpsError::LoopLine { what, source })
    };
    for line in log.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        if w.len() >= 13 && line.starts_with("Loop time of ") {
            let t = num(w[3], "loop time")?;
            let n = num(w[8], "loop steps")?;
            let m = num(w[11], "loop atoms")?;
            seconds += t;
            particle_steps += n * m;
        }
    }
    Ok((seconds > 0.0).then(|| LammpsTiming {
        seconds,
        particle_steps_per_s: particle_steps / seconds,
    }))
}

/// Times the peer deck `in.pellet` (next to the data directory
/// `peer_data`) in LAMMPS `lmp` for `steps` steps on one rank, on the
/// structure `which` at its time step, in a scratch directory removed
/// afterwards.
pub fn measure(
    lmp: &Path,
    peer_data: &Path,
    which: PeerStructure,
    steps: u64,
) -> Result<LammpsTiming, LammpsError> {
    let deck = peer_data
        .join("../in.pellet")
        .canonicalize()
        .map_err(|source| LammpsError::Deck {
            data: peer_data.to_path_buf(),
            source,
        })?;
    let (r, dt) = match which {
        PeerStructure::R05 => ("0.5e-3", "2e-7"),
        PeerStructure::R03 => ("0.3e-3", "1e-7"),
    };
    let dir = std::env::temp_dir().join(format!("fertibond-bench-lammps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|source| LammpsError::Scratch {
        dir: dir.clone(),
        source,
    })?;
    let out = std::process::Command::new(lmp)
        .current_dir(&dir)
        .args(["-in"])
        .arg(&deck)
        .args(["-var", "tag", "bench", "-var", "R", r, "-var", "dt", dt])
        .args(["-var", "nrun", &steps.to_string(), "-log", "none"])
        .output()
        .map_err(|source| LammpsError::Spawn {
            lmp: lmp.to_path_buf(),
            source,
        });
    let _ = std::fs::remove_dir_all(&dir);
    let out = out?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let tail: String = text.lines().rev().take(5).collect::<Vec<_>>().join(" | ");
        return Err(LammpsError::Failed {
            lmp: lmp.to_path_buf(),
            status: out.status,
            tail,
        });
    }
    parse_loop_times(&text)?.ok_or_else(|| LammpsError::NoLoopTime {
        lmp: lmp.to_path_buf(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_times_are_summed_over_the_log() {
        let log = "LAMMPS (2 Aug 2023)\n\
                   Loop time of 0.5 on 1 procs for 100 steps with 243 atoms\n\
                   Performance: ...\n\
                   Loop time of 1.5 on 1 procs for 1900 steps with 243 atoms\n";
        let t = parse_loop_times(log).unwrap().unwrap();
        assert_eq!(t.seconds, 2.0);
        assert_eq!(t.particle_steps_per_s, 2000.0 * 243.0 / 2.0);
        assert_eq!(parse_loop_times("no loops here\n").unwrap(), None);
        let e = parse_loop_times("Loop time of x on 1 procs for 100 steps with 243 atoms\n")
            .unwrap_err();
        assert_eq!(e.to_string(), "LAMMPS loop time");
    }
}
