//! When a parallel run takes the split: stretch by stretch, between the
//! split and the serial path, timed every few stretches; and where the cut
//! between the threads' ranges moves as their waits show.

use super::super::HEALTH_INTERVAL;

/// Stretches between two timing probes.
const PROBE_EVERY: u64 = 40;

/// How a parallel run chooses, stretch by stretch, between the split and
/// the serial path (they give the same bits, so the choice changes only
/// the speed). Every [`PROBE_EVERY`] stretches it times one full stretch of
/// each and then keeps the faster until the next probe.
#[derive(Debug, Clone, Default)]
pub(crate) struct Choice {
    /// Always split (the benchmark measures the split as such).
    pub force_split: bool,
    /// Stretches so far.
    count: u64,
    /// Seconds per step of the last probe: serial, split.
    probe: [f64; 2],
    /// Whether the split is the current choice.
    use_split: bool,
    /// Work (in bonds) that main takes less than the balance of [`super::cut`]
    /// gives it, learnt from the barrier waits (see [`Choice::learn`]).
    pub(super) shift: f64,
}

impl Choice {
    /// The path of the next stretch of `m` steps and whether it is a probe.
    pub(super) fn pick(&self, m: u64) -> (bool, bool) {
        if self.force_split {
            return (true, false);
        }
        let full = m == HEALTH_INTERVAL;
        match self.count % PROBE_EVERY {
            0 if full => (false, true),
            1 if full => (true, true),
            _ => (self.use_split, false),
        }
    }

    /// The stretches (their steps) that one split session runs from step
    /// `step` on, with `left` steps to go: a split probe alone, or the split
    /// stretches up to the next probe or serial stretch (empty if the next
    /// stretch is serial). Only a probe changes the choice, so the plan is
    /// exact.
    pub(super) fn plan(&self, mut step: u64, mut left: u64) -> Vec<u64> {
        let mut c = self.clone();
        let mut out = Vec::new();
        while left > 0 {
            let m = left.min(HEALTH_INTERVAL - step % HEALTH_INTERVAL);
            let (split, probe) = c.pick(m);
            if !split || (probe && !out.is_empty()) {
                break;
            }
            out.push(m);
            if probe {
                break;
            }
            c.record(split, probe, 0.0, m);
            step += m;
            left -= m;
        }
        out
    }

    /// Moves the cut towards balance after a session: `waited` is the
    /// time each thread (main, helper) spent at the step barriers, `busy`
    /// the time both spent on their steps, `units` the work of both in the
    /// units of [`cut`]. A quarter of the measured gap is corrected per
    /// session, and the shift stays within a tenth of the work (on a loaded
    /// machine the waits are mostly a descheduled thread's, which is noise);
    /// any cut gives the same bits.
    pub(super) fn learn(&mut self, waited: [f64; 2], busy: f64, units: f64) {
        if busy <= 0.0 || units <= 0.0 {
            return;
        }
        // main waited for the helper: main can take more (less shift)
        let gap = (waited[0] - waited[1]) / (busy / units);
        let limit = 0.1 * units;
        self.shift = (self.shift - 0.25 * gap).clamp(-limit, limit);
    }

    pub(super) fn record(&mut self, split: bool, probe: bool, seconds: f64, m: u64) {
        if probe {
            self.probe[split as usize] = seconds / m as f64;
            if split {
                self.use_split = self.probe[1] < self.probe[0];
            }
        }
        // a probe pair starts on full stretches: a short one does not count
        if probe || self.count % PROBE_EVERY > 1 {
            self.count += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Choice, HEALTH_INTERVAL, PROBE_EVERY};

    #[test]
    fn the_choice_probes_both_paths_then_keeps_the_faster() {
        let mut c = Choice::default();
        let full = HEALTH_INTERVAL;
        assert_eq!(c.pick(full), (false, true));
        c.record(false, true, 2.0, full);
        assert_eq!(c.pick(full), (true, true));
        c.record(true, true, 1.0, full);
        assert_eq!(c.pick(full), (true, false), "split measured faster");
        let mut c = Choice::default();
        c.record(false, true, 1.0, full);
        c.record(true, true, 2.0, full);
        assert_eq!(c.pick(full), (false, false), "serial measured faster");
        // a short first stretch does not start the probe pair
        let mut c = Choice::default();
        assert_eq!(c.pick(7), (false, false));
        c.record(false, false, 1.0, 7);
        assert_eq!(c.pick(full), (false, true));
        let forced = Choice {
            force_split: true,
            ..Choice::default()
        };
        assert_eq!(forced.pick(full), (true, false));
    }

    #[test]
    fn a_session_runs_the_split_stretches_up_to_the_next_probe() {
        let full = HEALTH_INTERVAL;
        let mut c = Choice::default();
        c.record(false, true, 2.0, full);
        assert_eq!(
            c.plan(full, 100 * full),
            vec![full],
            "the split probe alone"
        );
        c.record(true, true, 1.0, full);
        let plan = c.plan(2 * full, 100 * full);
        assert_eq!(
            plan,
            vec![full; PROBE_EVERY as usize - 2],
            "up to the next probe"
        );
        assert_eq!(
            c.plan(2 * full + 7, full),
            vec![full - 7, 7],
            "to the checks"
        );
        let mut serial = Choice::default();
        serial.record(false, true, 1.0, full);
        serial.record(true, true, 2.0, full);
        assert!(serial.plan(2 * full, 10 * full).is_empty(), "serial chosen");
        let forced = Choice {
            force_split: true,
            ..Choice::default()
        };
        assert_eq!(
            forced.plan(0, 20 * full + 3),
            [vec![full; 20], vec![3]].concat()
        );
    }

    #[test]
    fn the_cut_moves_work_to_the_thread_that_waited() {
        let mut c = Choice::default();
        // main waited 0.1 s of 2 s busy over 1000 units: a gap of 50 units
        c.learn([0.1, 0.0], 2.0, 1000.0);
        assert_eq!(c.shift, -12.5, "main takes more");
        c.learn([0.0, 0.3], 2.0, 1000.0);
        assert_eq!(c.shift, 25.0, "the helper takes more");
        c.learn([0.0, 100.0], 2.0, 1000.0);
        assert_eq!(c.shift, 100.0, "bounded");
        c.learn([1.0, 0.0], 0.0, 0.0);
        assert_eq!(c.shift, 100.0, "no timing, no change");
    }
}
