//! A model of a campaign's wall time from its runs' measured times: the
//! runs, in design order, go one per core, each to the first core that is
//! free (greedy list scheduling; a work-stealing pool over the pending runs
//! and a SLURM job array of one run per task both behave so, up to their
//! start-up costs). `fertibond bench --campaign` compares the measured wall
//! time with it and with the ideal `summed run time / cores`, and predicts
//! a larger node from the same run times.

/// The wall time (s) of runs taking `run_seconds` each, in this order, on
/// `cores` cores (0 is taken as 1): when every core is busy, the next run
/// starts on the core that frees first. It is at least the longest run and
/// at least `sum / cores`, and exceeds the larger of the two by less than
/// the longest run.
pub fn makespan(run_seconds: &[f64], cores: usize) -> f64 {
    let mut free_at = vec![0.0_f64; cores.max(1)];
    for &t in run_seconds {
        // the core that frees first (`min_by` keeps the first among equals)
        let k = free_at
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(k, _)| k);
        free_at[k] += t.max(0.0);
    }
    free_at.iter().copied().fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::makespan;

    #[test]
    fn bounds_and_small_cases() {
        assert_eq!(makespan(&[], 4), 0.0);
        assert_eq!(makespan(&[3.0], 0), 3.0);
        // 2 cores: [4, 1] then 2 on the core free at 1, 3 on it at 3
        assert_eq!(makespan(&[4.0, 1.0, 2.0, 3.0], 2), 6.0);
        let runs: Vec<f64> = (1..=29).map(|k| 1.0 + (k % 7) as f64 * 0.3).collect();
        let sum: f64 = runs.iter().sum();
        let longest = runs.iter().copied().fold(0.0, f64::max);
        for cores in [1, 2, 3, 8, 32, 64] {
            let m = makespan(&runs, cores);
            let lower = (sum / cores as f64).max(longest);
            assert!(m >= lower - 1e-12 && m < lower + longest, "{cores}: {m}");
        }
        assert_eq!(makespan(&runs, 1), sum);
        assert_eq!(makespan(&runs, 64), longest);
    }
}
