//! The persistent two-thread split of a run (`threads > 1`): a split of
//! the *spheres*.
//!
//! The spheres are cut once per stretch into a lower range `0..c`, owned by
//! the calling (main) thread, and an upper range `c..n`, owned by one
//! helper thread; `c` balances the bonds and candidate pairs of the two
//! ranges (main, which also runs the little serial work, takes a little
//! less). The helper is started once per stretch of steps up to the next
//! divergence check (at most [`HEALTH_INTERVAL`] steps) and lives for all
//! of them. Each thread keeps a full copy of the spheres and private copies
//! of the bonds touching its range, in bond order; a bond across the cut is
//! computed by both threads from the same inputs, so both copies stay
//! identical, and each thread adds a bond's output only onto its own
//! spheres. The pair list (sorted by `(i, j)`) is cut at the first pair
//! with `i >= c`; each thread evaluates its part. Per step:
//!
//! 1. both: zero the own spheres' forces, own bonds (outputs onto own
//!    spheres), own wall slots, own pairs (the helper first waits for main
//!    to have built this step's pair list, see 3);
//! 2. barrier; both: add the touching pairs' outputs (all pairs, in pair
//!    order) and the walls' (wall by wall) onto the own spheres, second half
//!    kick, the next step's half kick and drift of the own spheres, publish
//!    them (see 3); main also reduces each wall's force and work over all
//!    slots in sphere order, books the bonds broken in this step (both
//!    threads' lists merged in bond order) and moves the walls;
//! 3. barrier; main copies the helper's range into its copy, the helper
//!    the spheres of main's that its bonds reach; main then checks the skin and rebuilds the pair list if due (with the bonds
//!    intact before the next step, as the serial step does) and flags it
//!    ready.
//!
//! Every sphere thus receives its bond contributions in bond order, then
//! pairs, then walls, with the serial operations: the results are bitwise
//! those of the serial path. The first half kick, drift and neighbour check
//! of a stretch run before the helper starts, and its last step ends after
//! the second half kick; then the bonds, wall slots, pairs and the helper's
//! range go back into the system.
//!
//! Safe Rust only: what one thread hands to the other (its published range,
//! the helper's wall slots and broken bonds, the two parts of the pair
//! list) sits in a `Mutex` or `RwLock`, each taken once per phase and
//! uncontended because the barriers (and the ready flag) order the phases.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};
use std::time::Instant;

use super::super::bond::{update_bonds, Bond, BondLaw, BondSink, Ends};
use super::super::bond_bpm::BpmState;
use super::super::contact_sphere_sphere::PairContact;
use super::super::contact_sphere_wall::{Wall, WallSlot};
use super::super::error::DemError;
use super::super::particles::Particles;
use super::super::vec3::{self, V3};
use super::{
    account_breakage, kick, move_walls, moved, pair_pass, rebuild_list, released_energy, wall_pass,
    EngineParams, System, WallConsts, HEALTH_INTERVAL,
};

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
            self.check();
            spins = pause(spins);
        }
    }

    /// Panics if the other thread did (waiting would never end).
    fn check(&self) {
        if self.broken.load(Ordering::Acquire) {
            // a bug, not bad input: pass the other thread's panic on
            panic!("the other thread of the two-thread split panicked");
        }
    }
}

/// One round of a wait: spin a while, then yield (on a busy machine).
#[inline]
fn pause(spins: u32) -> u32 {
    if spins < 4096 {
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
    spins.saturating_add(1)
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

/// Marks the barrier broken if its thread unwinds, so that the other one
/// stops waiting for it.
struct BreakOnPanic<'a>(&'a SpinBarrier);

impl Drop for BreakOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.broken.store(true, Ordering::Release);
        }
    }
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
    /// Work (in bonds) that main takes less than the balance of [`cut`]
    /// gives it, learnt from the barrier waits (see [`Choice::learn`]).
    shift: f64,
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

    /// Moves the cut towards balance after a split stretch: `waited` is the
    /// time each thread (main, helper) spent at the barrier after its own
    /// bonds, pairs and slots, `busy` the time both spent on them, `units`
    /// the work of both in the units of [`cut`]. A quarter of the measured
    /// gap is corrected per stretch, and the shift stays within a tenth of
    /// the work (on a loaded machine the waits are mostly a descheduled
    /// thread's, which is noise); any cut gives the same bits.
    fn learn(&mut self, waited: [f64; 2], busy: f64, units: f64) {
        if busy <= 0.0 || units <= 0.0 {
            return;
        }
        // main waited for the helper: main can take more (less shift)
        let gap = (waited[0] - waited[1]) / (busy / units);
        let limit = 0.1 * units;
        self.shift = (self.shift - 0.25 * gap).clamp(-limit, limit);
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
        let (split, probe) = if sys.particles.len() < 2 {
            (false, false)
        } else {
            sys.split_choice.pick(m)
        };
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
    let n = sys.particles.len();
    let dt = sys.params.dt;
    let law = sys.bond_law;
    let params = sys.params;
    sys.bpm_table();
    // the first step's half kick, drift, walls and neighbour list (the
    // loop does the later ones)
    sys.begin_step();
    let extra = MAIN_EXTRA * n as f64 + sys.split_choice.shift;
    let (c, units) = cut(&sys.bonds, &sys.pairs, n, extra);
    let (lo, hi) = split_pairs(std::mem::take(&mut sys.pairs), c);
    let (pairs_lo, pairs_hi) = (RwLock::new(lo), RwLock::new(hi));
    let mut main_slots: Vec<Vec<WallSlot>> =
        sys.walls.iter().map(|w| w.slots[..c].to_vec()).collect();
    let helper_slots = RwLock::new(sys.walls.iter().map(|w| w.slots[c..].to_vec()).collect());
    let helper = Part::new(sys, c, n, Some(sys.particles.clone()));
    let ghosts = ghosts(&helper.bonds, c);
    let mut main = Part::new(sys, 0, c, None);
    let helper_broken = Mutex::new(Vec::new());
    let pub_main = Mutex::new(Published::default());
    let pub_helper = Mutex::new(Published::default());
    let pairs_ready = AtomicU64::new(1);
    let barrier = SpinBarrier::new();
    let shared = Shared {
        helper_slots: &helper_slots,
        helper_broken: &helper_broken,
        pub_main: &pub_main,
        pub_helper: &pub_helper,
        pairs_lo: &pairs_lo,
        pairs_hi: &pairs_hi,
        pairs_ready: &pairs_ready,
        ghosts: &ghosts,
        barrier: &barrier,
        law: &law,
        params: &params,
        m,
    };
    let helper = std::thread::scope(|s| {
        let h = s.spawn(move || {
            let _guard = BreakOnPanic(shared.barrier);
            helper_loop(helper, shared)
        });
        let _guard = BreakOnPanic(shared.barrier);
        for step in 0..m {
            let last = step + 1 == m;
            // 1. own bonds, own pairs, own wall slots
            let t0 = Instant::now();
            main.refresh_walls(&sys.walls);
            main.bonds(&law, dt);
            {
                let intact = &main.intact;
                pair_pass(&mut write(&pairs_lo), &params, &main.p, dt, |k| intact[k]);
            }
            main.slots(&mut main_slots, dt);
            main.clock(t0, &barrier);
            // 2. pairs and walls onto the own spheres, kicks, drift; the
            // walls' force and work, the bonds broken in this step
            {
                let (lo, hi, hs) = (read(&pairs_lo), read(&pairs_hi), read(&helper_slots));
                main.add_pairs_and_slots(&lo, &hi, &main_slots);
                main.integrate(last, dt);
                reduce_walls(&mut sys.walls, &main_slots, &hs, dt);
            }
            {
                let hb = lock(&helper_broken);
                if !main.broken.is_empty() || !hb.is_empty() {
                    let now = merge_broken(&main.broken, &hb);
                    for &(k, ..) in &now {
                        main.intact[k] = false;
                    }
                    account_breakage(
                        now.into_iter(),
                        &mut sys.broken_bonds,
                        &mut sys.rebuild_now,
                        &mut main.p.broken_bonds,
                        &mut sys.released_j,
                    );
                }
            }
            sys.step += 1;
            sys.time += dt;
            if last {
                break;
            }
            move_walls(&mut sys.walls, dt);
            main.publish_some(&pub_main, &ghosts);
            barrier.wait();
            // 3. the helper's range, then the next step's neighbour list
            main.fetch(&pub_helper, c, n);
            if moved(&main.p.pos, &sys.pos_at_build, params.skin) || sys.rebuild_now {
                sys.rebuild_now = false;
                let (mut lo, mut hi) = (write(&pairs_lo), write(&pairs_hi));
                let mut all = std::mem::take(&mut *lo);
                all.append(&mut hi);
                let intact = &main.intact;
                rebuild_list(
                    &main.p,
                    &params,
                    &sys.bond_of,
                    &|k| intact[k],
                    &mut all,
                    &mut sys.pos_at_build,
                    &mut sys.rebuilds,
                );
                (*lo, *hi) = split_pairs(all, c);
            }
            pairs_ready.store(step + 2, Ordering::Release);
        }
        h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
    });
    // back into the system
    let slots = helper_slots
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner);
    let mut pairs = pairs_lo
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner);
    pairs.append(
        &mut pairs_hi
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner),
    );
    sys.pairs = pairs;
    let waited = [main.waited, helper.waited];
    sys.split_choice
        .learn(waited, main.busy + helper.busy, units);
    main.finish(sys, &main_slots, None);
    helper.finish(sys, &slots, Some(c..n));
}

/// Main's spheres that the helper's bonds reach: all it reads of main's
/// range (its pairs, `c <= i < j`, and its wall slots are its own
/// spheres'), so all main hands it each step.
fn ghosts(helper_bonds: &[Bond], c: usize) -> Vec<u32> {
    let mut g: Vec<u32> = helper_bonds
        .iter()
        .flat_map(|b| [b.i, b.j])
        .filter(|&k| (k as usize) < c)
        .collect();
    g.sort_unstable();
    g.dedup();
    g
}

/// The pair list (sorted by `(i, j)`) cut into the pairs whose `i` is below
/// `c` (main's) and the rest (the helper's).
fn split_pairs(mut all: Vec<PairContact>, c: usize) -> (Vec<PairContact>, Vec<PairContact>) {
    let k = all.partition_point(|p| (p.i as usize) < c);
    let hi = all.split_off(k);
    (all, hi)
}

/// Where to cut the spheres: the `c` that balances the work of `0..c` (one
/// unit per bond touching it, half a unit per candidate pair whose `i` is
/// in it, plus `extra` for main's serial share) against that of `c..n`.
/// Returns `c` and the work of both ranges. Any `c` gives the same bits.
fn cut(bonds: &[Bond], pairs: &[PairContact], n: usize, extra: f64) -> (usize, f64) {
    let mut lo = vec![0.0f64; n + 1];
    let mut hi = vec![0.0f64; n + 1];
    for b in bonds {
        let (i, j) = (b.i.min(b.j) as usize, b.i.max(b.j) as usize);
        lo[i] += 1.0;
        hi[j] += 1.0;
    }
    for p in pairs {
        lo[p.i as usize] += 0.5;
        hi[p.i as usize] += 0.5;
    }
    // main(c): bonds with min < c and pairs with i < c; helper(c): bonds
    // with max >= c and pairs with i >= c
    let (mut main, mut helper) = (0.0, hi.iter().sum::<f64>());
    let mut best = (f64::INFINITY, n / 2, 0.0);
    for c in 1..n {
        main += lo[c - 1];
        helper -= hi[c - 1];
        let cost = (main + extra).max(helper);
        if cost < best.0 {
            best = (cost, c, main + helper);
        }
    }
    (best.1, best.2)
}

/// Main's serial share per sphere in the balance of [`cut`], in bonds
/// (moving check, wall reduction, copying the helper's range).
const MAIN_EXTRA: f64 = 0.1;

/// What one thread hands the other after its integration: its range's
/// positions, velocities and spins.
#[derive(Default)]
struct Published {
    pos: Vec<V3>,
    vel: Vec<V3>,
    omega: Vec<V3>,
}

/// What both threads reach (all references and constants).
#[derive(Clone, Copy)]
struct Shared<'a> {
    helper_slots: &'a RwLock<Vec<Vec<WallSlot>>>,
    helper_broken: &'a Mutex<Vec<Broken>>,
    pub_main: &'a Mutex<Published>,
    pub_helper: &'a Mutex<Published>,
    pairs_lo: &'a RwLock<Vec<PairContact>>,
    pairs_hi: &'a RwLock<Vec<PairContact>>,
    /// `s + 1` once the pair list of step `s` (of the stretch) is built.
    pairs_ready: &'a AtomicU64,
    /// Main's spheres that the helper reads (see [`ghosts`]).
    ghosts: &'a [u32],
    barrier: &'a SpinBarrier,
    law: &'a BondLaw,
    params: &'a EngineParams,
    m: u64,
}

/// A bond broken in this step: `(index, i, j, released energy)`.
type Broken = (usize, usize, usize, f64);

/// One thread's share of a stretch.
struct Part {
    /// The own spheres.
    lo: usize,
    hi: usize,
    /// A full copy of the spheres (main's is the system's): the own range
    /// is advanced here, the other refreshed every step.
    p: Particles,
    /// Copies of the bonds touching the own range, in bond order, their
    /// indices and (LAMMPS kinematics only) their side-table entries.
    bonds: Vec<Bond>,
    idx: Vec<u32>,
    bpm: Vec<BpmState>,
    /// Which bonds hold, by bond index (exact for the own bonds; main's
    /// also takes the helper's breaks, for the neighbour list).
    intact: Vec<bool>,
    /// The walls' constants.
    walls: Vec<WallConsts>,
    /// Own bonds broken in this step.
    broken: Vec<Broken>,
    /// Seconds spent on phase 1 and waiting at the barrier after it.
    busy: f64,
    waited: f64,
}

impl Part {
    /// The share of `lo..hi`, with `p` the helper's copy of the spheres
    /// (`None`: main, which takes the system's).
    fn new(sys: &mut System, lo: usize, hi: usize, p: Option<Particles>) -> Self {
        let own = |k: u32| (lo..hi).contains(&(k as usize));
        let mut idx = Vec::new();
        let mut bonds = Vec::new();
        let mut bpm = Vec::new();
        for (k, b) in sys.bonds.iter().enumerate() {
            if own(b.i) || own(b.j) {
                idx.push(k as u32);
                bonds.push(*b);
                if !sys.bpm.is_empty() {
                    bpm.push(sys.bpm[k]);
                }
            }
        }
        let intact = sys.bonds.iter().map(|b| b.intact).collect();
        let walls = sys.walls.iter().map(WallConsts::of).collect();
        let p = p.unwrap_or_else(|| std::mem::take(&mut sys.particles));
        Part {
            lo,
            hi,
            p,
            bonds,
            idx,
            bpm,
            intact,
            walls,
            broken: Vec::new(),
            busy: 0.0,
            waited: 0.0,
        }
    }

    /// Ends phase 1 (begun at `t0`) at the barrier, timing both.
    fn clock(&mut self, t0: Instant, barrier: &SpinBarrier) {
        let t1 = Instant::now();
        barrier.wait();
        self.busy += (t1 - t0).as_secs_f64();
        self.waited += t1.elapsed().as_secs_f64();
    }

    /// Takes main's wall constants from the walls (after they moved).
    fn refresh_walls(&mut self, walls: &[Wall]) {
        for (c, w) in self.walls.iter_mut().zip(walls) {
            *c = WallConsts::of(w);
        }
    }

    /// The own bonds, outputs onto the own spheres (zeroed first); notes
    /// the bonds that break.
    fn bonds(&mut self, law: &BondLaw, dt: f64) {
        let (lo, hi) = (self.lo, self.hi);
        let p = &mut self.p;
        p.force[lo..hi].fill(vec3::ZERO);
        p.torque[lo..hi].fill(vec3::ZERO);
        let ends = Ends {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            mass: &p.mass,
            inertia: &p.inertia,
        };
        let mut sink = OwnRange {
            force: &mut p.force,
            torque: &mut p.torque,
            lo,
            hi,
        };
        let broke = update_bonds(&mut self.bonds, &mut self.bpm, &mut sink, law, ends, dt);
        self.broken.clear();
        if broke > 0 {
            for (b, &k) in self.bonds.iter().zip(&self.idx) {
                if b.broke_now {
                    let e = released_energy(b, law);
                    self.broken
                        .push((k as usize, b.i as usize, b.j as usize, e));
                    self.intact[k as usize] = false;
                }
            }
        }
    }

    /// The own range's `slots` of each wall.
    fn slots(&self, slots: &mut [Vec<WallSlot>], dt: f64) {
        for (w, s) in self.walls.iter().zip(slots.iter_mut()) {
            wall_pass(*w, self.lo, s, &self.p, dt);
        }
    }

    /// The touching pairs' outputs (main's pairs, then the helper's: the
    /// `(i, j)` order) and then the walls' onto the own spheres, with the
    /// operations of `add_pairs_and_walls`.
    fn add_pairs_and_slots(
        &mut self,
        lo_pairs: &[PairContact],
        hi_pairs: &[PairContact],
        slots: &[Vec<WallSlot>],
    ) {
        let (lo, hi) = (self.lo, self.hi);
        let own = |k: usize| (lo..hi).contains(&k);
        let p = &mut self.p;
        let (force, torque) = (&mut p.force, &mut p.torque);
        for c in lo_pairs.iter().chain(hi_pairs) {
            if !c.touching {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            if own(j) {
                force[j] = vec3::add(force[j], c.out_f_j);
                torque[j] = vec3::add(torque[j], c.out_t_j);
            }
            if own(i) {
                force[i] = vec3::sub(force[i], c.out_f_j);
                torque[i] = vec3::add(torque[i], c.out_t_i);
            }
        }
        for w in slots {
            for (o, s) in w.iter().enumerate() {
                if !s.contributes() {
                    continue;
                }
                let k = lo + o;
                force[k] = vec3::add(force[k], s.f);
                torque[k] = vec3::add(torque[k], s.t);
            }
        }
    }

    /// The second half kick of the own spheres and, unless `last`, the next
    /// step's half kick and drift (and the walls' constants' move).
    fn integrate(&mut self, last: bool, dt: f64) {
        let r = self.lo..self.hi;
        let p = &mut self.p;
        kick(
            None,
            &mut p.vel[r.clone()],
            &mut p.omega[r.clone()],
            &p.mass[r.clone()],
            &p.inertia[r.clone()],
            &p.force[r.clone()],
            &p.torque[r.clone()],
            dt,
        );
        if !last {
            kick(
                Some(&mut p.pos[r.clone()]),
                &mut p.vel[r.clone()],
                &mut p.omega[r.clone()],
                &p.mass[r.clone()],
                &p.inertia[r.clone()],
                &p.force[r.clone()],
                &p.torque[r.clone()],
                dt,
            );
            move_wall_consts(&mut self.walls, dt);
        }
    }

    /// Hands the own range's positions, velocities and spins over.
    fn publish(&self, to: &Mutex<Published>) {
        let r = self.lo..self.hi;
        let mut o = lock(to);
        o.pos.clear();
        o.pos.extend_from_slice(&self.p.pos[r.clone()]);
        o.vel.clear();
        o.vel.extend_from_slice(&self.p.vel[r.clone()]);
        o.omega.clear();
        o.omega.extend_from_slice(&self.p.omega[r]);
    }

    /// Hands the spheres `idx` (of the own range) over.
    fn publish_some(&self, to: &Mutex<Published>, idx: &[u32]) {
        let mut o = lock(to);
        let p = &self.p;
        o.pos.clear();
        o.pos.extend(idx.iter().map(|&k| p.pos[k as usize]));
        o.vel.clear();
        o.vel.extend(idx.iter().map(|&k| p.vel[k as usize]));
        o.omega.clear();
        o.omega.extend(idx.iter().map(|&k| p.omega[k as usize]));
    }

    /// Takes the spheres `idx` from what the other thread published.
    fn fetch_some(&mut self, from: &Mutex<Published>, idx: &[u32]) {
        let o = lock(from);
        for (x, &k) in idx.iter().enumerate() {
            let k = k as usize;
            self.p.pos[k] = o.pos[x];
            self.p.vel[k] = o.vel[x];
            self.p.omega[k] = o.omega[x];
        }
    }

    /// Takes the other thread's range `lo..hi` from what it published.
    fn fetch(&mut self, from: &Mutex<Published>, lo: usize, hi: usize) {
        let o = lock(from);
        self.p.pos[lo..hi].copy_from_slice(&o.pos);
        self.p.vel[lo..hi].copy_from_slice(&o.vel);
        self.p.omega[lo..hi].copy_from_slice(&o.omega);
    }

    /// Writes the bonds and wall slots back into `sys`, and the spheres:
    /// main's copy whole (`r` `None`), the helper's own range.
    fn finish(self, sys: &mut System, slots: &[Vec<WallSlot>], r: Option<std::ops::Range<usize>>) {
        for (b, &k) in self.bonds.iter().zip(&self.idx) {
            sys.bonds[k as usize] = *b;
        }
        for (s, &k) in self.bpm.iter().zip(&self.idx) {
            sys.bpm[k as usize] = *s;
        }
        for (w, s) in sys.walls.iter_mut().zip(slots) {
            w.slots[self.lo..self.hi].copy_from_slice(s);
        }
        match r {
            None => sys.particles = self.p,
            Some(r) => {
                let (d, s) = (&mut sys.particles, &self.p);
                d.pos[r.clone()].copy_from_slice(&s.pos[r.clone()]);
                d.vel[r.clone()].copy_from_slice(&s.vel[r.clone()]);
                d.omega[r.clone()].copy_from_slice(&s.omega[r.clone()]);
                d.force[r.clone()].copy_from_slice(&s.force[r.clone()]);
                d.torque[r.clone()].copy_from_slice(&s.torque[r]);
            }
        }
    }
}

/// Moves the walls' constants as [`move_walls`] moves the walls.
fn move_wall_consts(walls: &mut [WallConsts], dt: f64) {
    for w in walls {
        let v = w.velocity;
        vec3::axpy(&mut w.point, dt, v);
    }
}

/// Adds each bond's output only onto the spheres of `lo..hi`, with the
/// operations of `Accumulate`.
struct OwnRange<'a> {
    force: &'a mut [V3],
    torque: &'a mut [V3],
    lo: usize,
    hi: usize,
}

impl BondSink for OwnRange<'_> {
    #[inline(always)]
    fn live(&mut self, _k: usize, i: usize, j: usize, f_j: V3, t_i: V3, t_j: V3) {
        if (self.lo..self.hi).contains(&j) {
            self.force[j] = vec3::add(self.force[j], f_j);
            self.torque[j] = vec3::add(self.torque[j], t_j);
        }
        if (self.lo..self.hi).contains(&i) {
            self.force[i] = vec3::sub(self.force[i], f_j);
            self.torque[i] = vec3::add(self.torque[i], t_i);
        }
    }
    #[inline(always)]
    fn dead(&mut self, _k: usize) {}
}

/// Both threads' broken bonds in bond order, each once (a bond across the
/// cut is in both lists, with the same values).
fn merge_broken(a: &[Broken], b: &[Broken]) -> Vec<Broken> {
    let mut all: Vec<Broken> = a.iter().chain(b).copied().collect();
    all.sort_by_key(|x| x.0);
    all.dedup_by_key(|x| x.0);
    all
}

/// Each wall's force and work over all slots in sphere order: main's
/// `0..c`, then the helper's (as `add_pairs_and_walls` sums them).
fn reduce_walls(walls: &mut [Wall], lo: &[Vec<WallSlot>], hi: &[Vec<WallSlot>], dt: f64) {
    for ((w, a), b) in walls.iter_mut().zip(lo).zip(hi) {
        let mut fw = vec3::ZERO;
        let mut power = 0.0;
        for s in a.iter().chain(b) {
            if !s.contributes() {
                continue;
            }
            fw = vec3::sub(fw, s.f);
            power += vec3::dot(s.f, w.velocity);
        }
        w.force = fw;
        w.work_j += power * dt;
    }
}

/// The helper thread of a stretch: its range's bonds, wall slots and pairs,
/// forces and integration for `m` steps; returns its share.
fn helper_loop(mut part: Part, sh: Shared<'_>) -> Part {
    let dt = sh.params.dt;
    for step in 0..sh.m {
        let last = step + 1 == sh.m;
        // 1.
        let t0 = Instant::now();
        part.bonds(sh.law, dt);
        lock(sh.helper_broken).clone_from(&part.broken);
        part.slots(&mut write(sh.helper_slots), dt);
        // main builds the pair list of this step after its own fetch
        let mut spins = 0u32;
        while sh.pairs_ready.load(Ordering::Acquire) <= step {
            sh.barrier.check();
            spins = pause(spins);
        }
        {
            let intact = &part.intact;
            pair_pass(&mut write(sh.pairs_hi), sh.params, &part.p, dt, |k| {
                intact[k]
            });
        }
        part.clock(t0, sh.barrier);
        // 2.
        {
            let (lo, hi) = (read(sh.pairs_lo), read(sh.pairs_hi));
            part.add_pairs_and_slots(&lo, &hi, &read(sh.helper_slots));
        }
        part.integrate(last, dt);
        if last {
            break;
        }
        part.publish(sh.pub_helper);
        sh.barrier.wait();
        // 3.
        part.fetch_some(sh.pub_main, sh.ghosts);
    }
    part
}

#[cfg(test)]
mod tests {
    use super::{BreakOnPanic, Choice, SpinBarrier, HEALTH_INTERVAL};
    use crate::dem::{BondKinematics, CompressionConfig, CompressionTest, PeerStructure};

    #[test]
    #[should_panic(expected = "other thread of the two-thread split panicked")]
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

    /// Runs `steps` steps of `c` serially and on the forced split from the
    /// same start and compares the bits; returns the bonds broken.
    fn split_matches_serial(mut c: CompressionConfig, steps: u64) -> usize {
        c.threads = 1;
        let mut one = CompressionTest::new(c.clone()).unwrap().system().clone();
        one.run(steps).unwrap();
        c.threads = 2;
        let mut two = CompressionTest::new(c).unwrap().system().clone();
        // the split alone (no switching to serial)
        two.split_choice.force_split = true;
        two.run(steps).unwrap();
        assert_eq!(two.broken_bonds, one.broken_bonds);
        assert_eq!(
            two.energy().released_by_breakage_j.to_bits(),
            one.energy().released_by_breakage_j.to_bits()
        );
        assert_eq!(two.state_hash(), one.state_hash(), "1 and 2 threads differ");
        for (a, b) in two.walls.iter().zip(&one.walls) {
            assert_eq!(a.force.map(f64::to_bits), b.force.map(f64::to_bits));
            assert_eq!(a.work_j.to_bits(), b.work_j.to_bits());
        }
        assert_eq!(two.bpm, one.bpm, "LAMMPS-kinematics states differ");
        assert_eq!(two.rebuilds(), one.rebuilds());
        one.broken_bonds
    }

    /// The split must give the serial bits also once bonds break (the
    /// golden-hash test covers the intact phase of the default pellet), with
    /// and without the Hertz contact between bonded spheres.
    #[test]
    fn two_threads_match_one_bitwise_through_bond_breakage() {
        for hertz_between_bonded in [true, false] {
            let mut c = CompressionConfig::default();
            c.pellet.diameter_mm = 3.0;
            c.pellet.length_mm = 3.0;
            c.pellet.packing_fraction = 0.45;
            c.contact.hertz_between_bonded = hertz_between_bonded;
            let dt = CompressionTest::new(c.clone()).unwrap().system().params.dt;
            // 0.6 mm of travel at the default 50 mm/s
            let steps = (0.6e-3 / 50e-3 / dt) as u64;
            let broken = split_matches_serial(c, steps);
            assert!(broken > 0, "no bond broke: the test must exercise breakage");
        }
    }

    /// The forced split through a whole default run to fracture (88 596
    /// steps) and on the peer's R = 0.3 mm structure: heavy, run with
    /// `cargo test --release -p fertibond -- --ignored split`.
    #[test]
    #[ignore]
    fn two_threads_match_one_bitwise_on_full_runs() {
        let broken = split_matches_serial(CompressionConfig::default(), 88_596);
        assert!(
            broken > 100,
            "the default run must fracture: {broken} broken"
        );
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/peers/lammps/data/init_r03.data.gz");
        for kinematics in [BondKinematics::Incremental, BondKinematics::LammpsTotal] {
            let mut c = CompressionConfig::lammps_peer(PeerStructure::R03, data.clone());
            c.bond.kinematics = kinematics;
            split_matches_serial(c, 5_000);
        }
    }

    /// The same on the LAMMPS peer's R = 0.5 mm structure with its preset
    /// (LAMMPS bond kinematics and lever arms), intact phase.
    #[test]
    fn two_threads_match_one_bitwise_on_the_peer_preset() {
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/peers/lammps/data/init_r05.data");
        let c = CompressionConfig::lammps_peer(PeerStructure::R05, data);
        split_matches_serial(c, 3000);
    }
}
