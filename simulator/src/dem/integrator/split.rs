//! The persistent two-thread split of a run (`threads > 1`).
//!
//! The bonds are cut once into a lower part `0..h`, run by the calling
//! (main) thread, and an upper part `h..`, run by one helper thread. The
//! helper is started once per stretch of steps up to the next divergence
//! check (at most [`HEALTH_INTERVAL`] steps) and lives for all of them;
//! inside a stretch the two threads meet at a spin barrier twice per step:
//!
//! 1. main: half kick, drift, walls, neighbour list (the helper waits);
//! 2. barrier; both: bond pass, main on `0..h` adding its outputs straight
//!    onto the spheres, the helper on `h..` writing its outputs to a
//!    buffer; main also runs the wall slots;
//! 3. barrier; main: adds the helper's outputs in bond order, books broken
//!    bonds, runs the pairs, adds pairs and walls, second half kick.
//!
//! Every sphere thus receives its bond contributions in bond order (all of
//! main's bonds come before the helper's), then pairs, then walls: the
//! serial order, so the results are bitwise those of the serial path.
//!
//! Safe Rust only: the spheres sit in an `RwLock` (written by main in
//! phases 1 and 3, read by both in phase 2), the helper's bonds are a
//! disjoint `&mut` slice, its outputs a `Mutex`, each lock taken once per
//! phase and uncontended because the barrier orders the phases.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};

use super::super::bond::{update_bonds, Accumulate, Bond, BondLaw, BondOut, BondSink, Ends};
use super::super::bond_bpm::BpmState;
use super::super::error::DemError;
use super::super::particles::Particles;
use super::super::vec3;
use super::{
    account_breakage, add_pairs_and_walls, kick, move_walls, moved, pair_pass, rebuild_list,
    released_energy, wall_pass, System, WallConsts, HEALTH_INTERVAL,
};

/// Share of the bonds the helper takes: a little more than half, because
/// main also runs the wall slots in the same phase.
const HELPER_SHARE: f64 = 0.52;

/// A barrier for two threads that spins (then yields, on a busy machine)
/// instead of sleeping: a phase here lasts tens of microseconds.
struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
    /// Set when the other thread panicked: waiting would never end.
    broken: AtomicBool,
}

impl SpinBarrier {
    fn new() -> Self {
        SpinBarrier {
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            broken: AtomicBool::new(false),
        }
    }

    /// Returns once both threads have called it.
    fn wait(&self) {
        let g = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) == 1 {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == g {
            if self.broken.load(Ordering::Acquire) {
                // a bug, not bad input: pass the helper's panic on
                panic!("the helper thread of the two-thread split panicked");
            }
            if spins < 4096 {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

fn read<T>(l: &RwLock<T>) -> RwLockReadGuard<'_, T> {
    l.read().unwrap_or_else(PoisonError::into_inner)
}

fn write<T>(l: &RwLock<T>) -> RwLockWriteGuard<'_, T> {
    l.write().unwrap_or_else(PoisonError::into_inner)
}

fn lock<T>(l: &Mutex<T>) -> MutexGuard<'_, T> {
    l.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Marks the barrier broken if the helper unwinds, so that the main thread
/// stops waiting for it.
struct BreakOnPanic<'a>(&'a SpinBarrier);

impl Drop for BreakOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.broken.store(true, Ordering::Release);
        }
    }
}

/// What the helper hands over after its bond pass.
struct HelperOut {
    /// Outputs of bonds `h..`, relative index.
    out: Vec<BondOut>,
    /// Bonds broken in this step: `(index, i, j, released energy)`.
    broken: Vec<(usize, usize, usize, f64)>,
}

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
}

impl Choice {
    /// The path of the next stretch of `m` steps and whether it is a probe.
    fn pick(&self, m: u64) -> (bool, bool) {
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

    fn record(&mut self, split: bool, probe: bool, seconds: f64, m: u64) {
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

/// [`System::run`] when parallel: stretches up to each divergence check,
/// each on the split or serially (see [`Choice`]).
pub(super) fn run(sys: &mut System, n: u64) -> Result<(), DemError> {
    let mut left = n;
    while left > 0 {
        let m = left.min(HEALTH_INTERVAL - sys.step % HEALTH_INTERVAL);
        let (split, probe) = sys.split_choice.pick(m);
        let t0 = std::time::Instant::now();
        if split {
            stretch(sys, m);
        } else {
            for _ in 0..m {
                sys.step()?;
            }
        }
        let seconds = t0.elapsed().as_secs_f64();
        sys.split_choice.record(split, probe, seconds, m);
        left -= m;
        // (a serial stretch has run the check in `step`)
        if split && sys.step % HEALTH_INTERVAL == 0 {
            sys.check_health()?;
        }
    }
    Ok(())
}

/// `m` steps (no divergence check inside) on two threads.
fn stretch(sys: &mut System, m: u64) {
    let dt = sys.params.dt;
    let law = sys.bond_law;
    let nb = sys.bonds.len();
    let h = nb - ((nb as f64 * HELPER_SHARE) as usize).min(nb);
    let mut force = std::mem::take(&mut sys.particles.force);
    let mut torque = std::mem::take(&mut sys.particles.torque);
    let spheres = RwLock::new(std::mem::take(&mut sys.particles));
    let mut intact: Vec<bool> = sys.bonds.iter().map(|b| b.intact).collect();
    let mut out = std::mem::take(&mut sys.split_out);
    out.resize(nb - h, BondOut::default());
    let helper = Mutex::new(HelperOut {
        out,
        broken: Vec::new(),
    });
    let barrier = SpinBarrier::new();
    let stop = AtomicBool::new(false);
    sys.bpm_table();
    let (bonds_main, bonds_helper) = sys.bonds.split_at_mut(h);
    // (empty for the default kinematics)
    let hb = h.min(sys.bpm.len());
    let (bpm_main, bpm_helper) = sys.bpm.split_at_mut(hb);
    let (walls, pairs, params) = (&mut sys.walls, &mut sys.pairs, &sys.params);
    let (bond_of, pos_at_build) = (&sys.bond_of, &mut sys.pos_at_build);
    let (rebuilds, rebuild_now) = (&mut sys.rebuilds, &mut sys.rebuild_now);
    let (broken_total, released_j) = (&mut sys.broken_bonds, &mut sys.released_j);
    let (step, time) = (&mut sys.step, &mut sys.time);
    std::thread::scope(|s| {
        let (spheres_h, helper_h, barrier_h, stop_h) = (&spheres, &helper, &barrier, &stop);
        s.spawn(move || {
            let _guard = BreakOnPanic(barrier_h);
            helper_loop(
                bonds_helper,
                bpm_helper,
                spheres_h,
                helper_h,
                barrier_h,
                stop_h,
                &law,
                h,
                dt,
            );
        });
        for _ in 0..m {
            // 1. half kick, drift, walls, neighbour list
            {
                let mut pw = write(&spheres);
                let p = &mut *pw;
                kick(
                    Some(&mut p.pos),
                    &mut p.vel,
                    &mut p.omega,
                    &p.mass,
                    &p.inertia,
                    &force,
                    &torque,
                    dt,
                );
                move_walls(walls, dt);
                if moved(&p.pos, pos_at_build, params.skin) || *rebuild_now {
                    *rebuild_now = false;
                    rebuild_list(
                        p,
                        params,
                        bond_of,
                        &|k| intact[k],
                        pairs,
                        pos_at_build,
                        rebuilds,
                    );
                }
            }
            barrier.wait();
            // 2. bonds 0..h and the wall slots, while the helper runs h..
            let broke_main = {
                let p = read(&spheres);
                force.fill(vec3::ZERO);
                torque.fill(vec3::ZERO);
                let mut sink = Accumulate {
                    force: &mut force,
                    torque: &mut torque,
                };
                let b = update_bonds(bonds_main, bpm_main, &mut sink, &law, Ends::of(&p), dt);
                for w in walls.iter_mut() {
                    wall_pass(WallConsts::of(w), 0, &mut w.slots, &p, dt);
                }
                b
            };
            barrier.wait();
            // 3. the helper's outputs after main's, breakage, pairs, walls,
            // second half kick
            {
                let o = lock(&helper);
                let mut sink = Accumulate {
                    force: &mut force,
                    torque: &mut torque,
                };
                for b in o.out.iter().filter(|b| b.live) {
                    sink.live(0, b.i as usize, b.j as usize, b.f_j, b.t_i, b.t_j);
                }
                let mut pw = write(&spheres);
                let p = &mut *pw;
                if broke_main > 0 || !o.broken.is_empty() {
                    let now = bonds_main.iter().enumerate().filter(|(_, b)| b.broke_now);
                    let now = now
                        .map(|(k, b)| (k, b.i as usize, b.j as usize, released_energy(b, &law)))
                        .chain(o.broken.iter().copied());
                    let now: Vec<_> = now.collect();
                    for &(k, ..) in &now {
                        intact[k] = false;
                    }
                    account_breakage(
                        now.into_iter(),
                        broken_total,
                        rebuild_now,
                        &mut p.broken_bonds,
                        released_j,
                    );
                }
                pair_pass(pairs, params, p, dt, |k| intact[k]);
                add_pairs_and_walls(&mut force, &mut torque, pairs, walls, dt);
                kick(
                    None,
                    &mut p.vel,
                    &mut p.omega,
                    &p.mass,
                    &p.inertia,
                    &force,
                    &torque,
                    dt,
                );
            }
            *step += 1;
            *time += dt;
        }
        stop.store(true, Ordering::Release);
        barrier.wait();
    });
    sys.particles = spheres.into_inner().unwrap_or_else(PoisonError::into_inner);
    sys.particles.force = force;
    sys.particles.torque = torque;
    sys.split_out = helper
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner)
        .out;
}

/// The helper thread of a stretch: its bond pass once per step, between
/// the two barriers, until main raises `stop`.
#[allow(clippy::too_many_arguments)]
fn helper_loop(
    bonds_helper: &mut [Bond],
    bpm_helper: &mut [BpmState],
    spheres_h: &RwLock<Particles>,
    helper_h: &Mutex<HelperOut>,
    barrier_h: &SpinBarrier,
    stop_h: &AtomicBool,
    law: &BondLaw,
    h: usize,
    dt: f64,
) {
    loop {
        barrier_h.wait();
        if stop_h.load(Ordering::Acquire) {
            break;
        }
        {
            let p = read(spheres_h);
            let mut o = lock(helper_h);
            let HelperOut { out, broken } = &mut *o;
            broken.clear();
            if update_bonds(
                bonds_helper,
                bpm_helper,
                &mut out[..],
                law,
                Ends::of(&p),
                dt,
            ) > 0
            {
                let now = bonds_helper.iter().enumerate().filter(|(_, b)| b.broke_now);
                broken.extend(
                    now.map(|(k, b)| (h + k, b.i as usize, b.j as usize, released_energy(b, law))),
                );
            }
        }
        barrier_h.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::{BreakOnPanic, Choice, SpinBarrier, HEALTH_INTERVAL};
    use crate::dem::{CompressionConfig, CompressionTest};

    #[test]
    #[should_panic(expected = "helper thread of the two-thread split panicked")]
    fn a_dead_helper_turns_the_wait_into_a_panic_not_a_hang() {
        let b = SpinBarrier::new();
        std::thread::scope(|s| {
            let helper = s.spawn(|| {
                let _guard = BreakOnPanic(&b);
                panic!("helper bug");
            });
            assert!(helper.join().is_err());
        });
        b.wait();
    }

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

    /// The split must give the serial bits also once bonds break (the
    /// golden-hash test covers the intact phase of the default pellet).
    #[test]
    fn two_threads_match_one_bitwise_through_bond_breakage() {
        let mut c = CompressionConfig::default();
        c.pellet.diameter_mm = 3.0;
        c.pellet.length_mm = 3.0;
        c.pellet.packing_fraction = 0.45;
        c.loading.max_travel_mm = 0.6;
        c.threads = 1;
        let r = CompressionTest::new(c.clone())
            .unwrap()
            .run(&mut ())
            .unwrap();
        let broken = r.curve.last().map(|row| row.broken_bonds).unwrap_or(0);
        assert!(broken > 0, "no bond broke: the test must exercise breakage");
        // the same steps on the split alone (no switching to serial)
        c.threads = 2;
        let mut sys = CompressionTest::new(c).unwrap().system().clone();
        sys.split_choice.force_split = true;
        sys.run(r.steps).unwrap();
        assert_eq!(sys.broken_bonds, broken);
        assert_eq!(
            sys.energy().released_by_breakage_j.to_bits(),
            r.energy.released_by_breakage_j.to_bits()
        );
        assert_eq!(sys.state_hash(), r.state_hash, "1 and 2 threads differ");
    }
}
