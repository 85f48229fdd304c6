//! The persistent two-thread split of a run (`threads > 1`): a split of
//! the *spheres*, with one barrier per step.
//!
//! The spheres are cut once per session into a lower range `0..c`, owned
//! by the calling (main) thread, and an upper range `c..n`, owned by one
//! helper thread; `c` balances the bonds and candidate pairs of the two
//! ranges. A session runs consecutive split stretches (from one divergence
//! check to the next, [`HEALTH_INTERVAL`] steps) with one helper thread,
//! until the run ends or [`Choice`] is due to time the serial path again.
//!
//! Each thread keeps a full copy of the spheres (its own range current,
//! the others refreshed as needed), copies of the bonds touching its range
//! (bond order) and of the candidate pairs touching it (`(i, j)` order),
//! and its range's wall slots. A bond or pair across the cut is computed by
//! both threads from the same inputs, so both copies stay identical, and
//! each thread adds outputs only onto its own spheres. Each thread hands the
//! other, per step, only the spheres that the other's bonds and pairs reach
//! ("ghosts": the own ends of the cross bonds and pairs, which both threads
//! list identically). Per step `s`, on both threads:
//!
//! 1. zero the own forces; the own bonds (outputs onto own spheres, in
//!    bond order), wall slots, pairs; the touching pairs' outputs (pair
//!    order) and then the walls' (wall by wall, by sphere) onto the own
//!    spheres; second half kick; the next step's half kick and drift of the
//!    own spheres, and whether one of them has used up half the skin;
//! 2. publish the ghosts, that flag, the own bonds broken in this step and
//!    the forces of the own contributing wall slots (in sphere order) in
//!    slot `s mod 2` of the own double buffer; **barrier**;
//! 3. take the other's ghosts; main completes step `s`'s serial reduction:
//!    each wall's force `F_w = -sum_k f_k` and work `W += dt sum_k f_k .
//!    v_w` over the slots in sphere order (its own list, then the
//!    helper's, as one running sum) and the bonds broken in step `s` (both
//!    lists merged in bond order), and moves the walls;
//! 4. both threads decide the neighbour-list rebuild from the same inputs
//!    (either flag of 1, or a bond broken in step `s` on either side); on a
//!    rebuild they swap their whole ranges (one more barrier), each builds
//!    the list from the full positions with its own bonds' intact flags and
//!    keeps the pairs touching its range, then both re-list their ghosts.
//!
//! The double buffer makes one barrier enough: the reader of slot `s mod 2`
//! reads it before reaching the barrier of step `s + 1`, which the writer
//! must pass before it writes that slot again (step `s + 2`).
//!
//! At a divergence check (a stretch boundary) step 1 stops after the second
//! half kick: the threads swap their whole ranges, main runs the check on
//! its full copy and tells the helper whether to go on (one barrier), then
//! both do the half kick and drift and swap ghosts (one barrier) before
//! step 4. The first half kick, drift and neighbour check of a session run
//! before the helper starts, and its last step ends after the second half
//! kick; then the bonds, wall slots, pairs and the helper's range go back
//! into the system.
//!
//! Every sphere thus receives its bond contributions in bond order, then
//! pairs, then walls, with the serial operations, and the serial reductions
//! (walls, breakage) run in the serial order: the results are bitwise those
//! of the serial path.
//!
//! Safe Rust only: what one thread hands the other sits in a `Mutex`, taken
//! once per phase and uncontended because the barriers order the phases.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::Instant;

use super::super::bond::{
    update_bonds, update_bonds_total, Bond, BondKinematics, BondLaw, BondSink, Ends,
};
use super::super::bond_bpm::{BpmState, Orientations};
use super::super::contact_sphere_sphere::PairContact;
use super::super::contact_sphere_wall::WallSlot;
use super::super::error::DemError;
use super::super::particles::Particles;
use super::super::vec3::{self, V3};
use super::{
    account_breakage, check_health, kick, move_walls, moved, pair_pass, rebuild_list,
    released_energy, wall_pass, EngineParams, System, WallConsts, HEALTH_INTERVAL,
};

/// A barrier for two threads that spins (then yields, on a busy machine)
/// instead of sleeping: a step here lasts tens of microseconds.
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

    /// The stretches (their steps) that one split session runs from step
    /// `step` on, with `left` steps to go: a split probe alone, or the split
    /// stretches up to the next probe or serial stretch (empty if the next
    /// stretch is serial). Only a probe changes the choice, so the plan is
    /// exact.
    fn plan(&self, mut step: u64, mut left: u64) -> Vec<u64> {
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
/// each on the split or serially (see [`Choice`]); consecutive split
/// stretches share one session (one helper thread).
pub(super) fn run(sys: &mut System, n: u64) -> Result<(), DemError> {
    let mut left = n;
    while left > 0 {
        let m = left.min(HEALTH_INTERVAL - sys.step % HEALTH_INTERVAL);
        let (split, probe) = if sys.particles.len() < 2 {
            (false, false)
        } else {
            sys.split_choice.pick(m)
        };
        if split {
            let plan = sys.split_choice.plan(sys.step, left);
            let seconds = session(sys, &plan)?;
            for (&m, &t) in plan.iter().zip(&seconds) {
                sys.split_choice.record(true, probe, t, m);
                left -= m;
            }
            // (the checks between the session's stretches ran inside it)
            if sys.step % HEALTH_INTERVAL == 0 {
                sys.check_health()?;
            }
        } else {
            let t0 = Instant::now();
            for _ in 0..m {
                sys.step()?;
            }
            let seconds = t0.elapsed().as_secs_f64();
            sys.split_choice.record(false, probe, seconds, m);
            left -= m;
        }
    }
    Ok(())
}

/// One split session: the stretches of `plan` (their steps) with the
/// divergence checks between them; returns the seconds of each stretch
/// (the session's setup and write-back excluded: the session shares them
/// among its stretches).
fn session(sys: &mut System, plan: &[u64]) -> Result<Vec<f64>, DemError> {
    let total: u64 = plan.iter().sum();
    let n = sys.particles.len();
    let law = sys.bond_law;
    let params = sys.params;
    sys.bpm_table();
    // the first step's half kick, drift, walls and neighbour list (the
    // threads do the later ones)
    sys.begin_step();
    let extra = MAIN_EXTRA * n as f64 + sys.split_choice.shift;
    let (c, units) = cut(&sys.bonds, &sys.pairs, n, extra);
    let helper = Part::new(sys, c..n, 0..c, Some(sys.particles.clone()));
    let mut main = Part::new(sys, 0..c, c..n, None);
    sys.pairs = Vec::new();
    let bond_of = std::mem::take(&mut sys.bond_of);
    let posts: [[Mutex<Post>; 2]; 2] = Default::default();
    let whole: [Mutex<Post>; 2] = Default::default();
    let stop = AtomicBool::new(false);
    let barrier = SpinBarrier::new();
    let sh = Shared {
        posts: &posts,
        whole: &whole,
        stop: &stop,
        barrier: &barrier,
        law: &law,
        params: &params,
        bond_of: &bond_of,
        first: sys.step,
        total,
    };
    let mut lead = Lead {
        sys,
        seconds: Vec::with_capacity(plan.len()),
        mark: Instant::now(),
    };
    let (done, helper) = std::thread::scope(|s| {
        let h = s.spawn(move || {
            let _guard = BreakOnPanic(sh.barrier);
            let mut helper = helper;
            // the helper's drive has no check to fail
            let _ = drive(&mut helper, HELPER, &sh, None);
            helper
        });
        let _guard = BreakOnPanic(sh.barrier);
        let done = drive(&mut main, MAIN, &sh, Some(&mut lead));
        let helper = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
        (done, helper)
    });
    let Lead {
        sys,
        mut seconds,
        mark,
    } = lead;
    if done.is_ok() {
        // the serial reduction of the last step
        let post = lock(&posts[HELPER][((total - 1) % 2) as usize]);
        finish_step(sys, &mut main, &post, params.dt);
        seconds.push(mark.elapsed().as_secs_f64());
    }
    sys.split_choice
        .learn([main.waited, helper.waited], main.busy + helper.busy, units);
    sys.bond_of = bond_of;
    main.finish(sys);
    helper.finish(sys);
    done.map(|()| seconds)
}

/// Index of main's and the helper's buffers in [`Shared`].
const MAIN: usize = 0;
const HELPER: usize = 1;

/// The calling thread's extra share of a session: the system (less what
/// the parts hold) and the timing of the stretches.
struct Lead<'a> {
    sys: &'a mut System,
    seconds: Vec<f64>,
    /// When the current stretch began.
    mark: Instant,
}

/// The serial end of step `s` on main (module docs, 3): each wall's force
/// and work over the contributing slots in sphere order (main's, then the
/// helper's `post`), and the bonds broken in the step.
fn finish_step(sys: &mut System, main: &mut Part, post: &Post, dt: f64) {
    for (w, (a, b)) in sys
        .walls
        .iter_mut()
        .zip(main.wall_f.iter().zip(&post.wall_f))
    {
        let mut fw = vec3::ZERO;
        let mut power = 0.0;
        for f in a.iter().chain(b) {
            fw = vec3::sub(fw, *f);
            power += vec3::dot(*f, w.velocity);
        }
        w.force = fw;
        w.work_j += power * dt;
    }
    if !main.broken.is_empty() || !post.broken.is_empty() {
        let now = merge_broken(&main.broken, &post.broken);
        account_breakage(
            now.into_iter(),
            &mut sys.broken_bonds,
            &mut sys.rebuild_now,
            &mut main.p.broken_bonds,
            &mut sys.released_j,
        );
    }
}

/// Which spheres a thread publishes.
#[derive(Clone, Copy, PartialEq)]
enum Spheres {
    /// The own spheres that the other thread reads (see [`Part::links`]).
    Ghosts,
    /// The whole own range.
    Whole,
    /// None (the last step of a session).
    None,
}

/// The steps of one thread (module docs): `me` is [`MAIN`] (with `lead`)
/// or [`HELPER`]. Returns the divergence found at a check (main only).
fn drive(
    part: &mut Part,
    me: usize,
    sh: &Shared<'_>,
    mut lead: Option<&mut Lead<'_>>,
) -> Result<(), DemError> {
    let dt = sh.params.dt;
    let skin = sh.params.skin;
    let other = 1 - me;
    for s in 0..sh.total {
        let last = s + 1 == sh.total;
        // a divergence check follows this step
        let check = !last && (sh.first + s + 1) % HEALTH_INTERVAL == 0;
        let slot = (s % 2) as usize;
        // 1. forces, kicks, drift
        let t0 = Instant::now();
        part.forces(sh.law, sh.params, dt);
        part.second_half(dt);
        let drift = !last && !check;
        if drift {
            part.first_half(dt, skin);
        }
        if let Some(l) = lead.as_deref_mut() {
            l.sys.step += 1;
            l.sys.time += dt;
            if drift {
                move_walls(&mut l.sys.walls, dt);
            }
        }
        // 2. publish, barrier
        let what = match (last, check) {
            (true, _) => Spheres::None,
            (false, true) => Spheres::Whole,
            (false, false) => Spheres::Ghosts,
        };
        part.post(&mut lock(&sh.posts[me][slot]), what);
        if last {
            break;
        }
        part.clock(t0, sh.barrier);
        // 3. the other's spheres; main: the serial end of step s
        let (mut other_moved, other_broke) = {
            let post = lock(&sh.posts[other][slot]);
            part.take(&post, what);
            if let Some(l) = lead.as_deref_mut() {
                finish_step(l.sys, part, &post, dt);
            }
            (post.moved, !post.broken.is_empty())
        };
        if check {
            if let Some(l) = lead.as_deref_mut() {
                let now = Instant::now();
                l.seconds.push((now - l.mark).as_secs_f64());
                l.mark = now;
                let sys = &*l.sys;
                let health = check_health(
                    &part.p,
                    &sys.walls,
                    &sys.params,
                    (sys.step, sys.time),
                    sys.initial_j,
                );
                if let Err(e) = health {
                    sh.stop.store(true, Ordering::Release);
                    sh.barrier.wait();
                    return Err(e);
                }
            }
            sh.barrier.wait();
            if sh.stop.load(Ordering::Acquire) {
                return Ok(());
            }
            // the half kick and drift that step 1 left out, and the ghosts
            part.first_half(dt, skin);
            if let Some(l) = lead.as_deref_mut() {
                move_walls(&mut l.sys.walls, dt);
            }
            part.post(&mut lock(&sh.posts[me][slot]), Spheres::Ghosts);
            sh.barrier.wait();
            let post = lock(&sh.posts[other][slot]);
            part.take(&post, Spheres::Ghosts);
            other_moved = post.moved;
        }
        // 4. the neighbour list, decided alike on both threads
        if part.moved || other_moved || !part.broken.is_empty() || other_broke {
            part.post(&mut lock(&sh.whole[me]), Spheres::Whole);
            sh.barrier.wait();
            part.take(&lock(&sh.whole[other]), Spheres::Whole);
            part.rebuild(sh.params, sh.bond_of);
            if let Some(l) = lead.as_deref_mut() {
                l.sys.rebuild_now = false;
            }
        }
    }
    Ok(())
}

/// Where to cut the spheres: the `c` that balances the work of `0..c` (one
/// unit per bond touching it, half a unit per candidate pair touching it,
/// plus `extra` for main's serial share) against that of `c..n`. Returns
/// `c` and the work of both ranges. Any `c` gives the same bits.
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
        hi[p.j as usize] += 0.5;
    }
    // main(c): bonds with min < c and pairs with i < c; helper(c): bonds
    // with max >= c and pairs with j >= c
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

/// Main's serial share per sphere in the balance of [`cut`], in bonds (the
/// wall reduction and the breakage book-keeping of each step).
const MAIN_EXTRA: f64 = 0.02;

/// What one thread hands the other after a step (one of two buffers, by
/// step parity) or for a rebuild: positions, velocities and spins of some
/// own spheres (see [`Spheres`]), whether an own sphere has used up half
/// the skin, the own bonds broken in the step and the forces of the own
/// contributing wall slots, wall by wall, in sphere order.
#[derive(Default)]
struct Post {
    pos: Vec<V3>,
    vel: Vec<V3>,
    omega: Vec<V3>,
    moved: bool,
    broken: Vec<Broken>,
    wall_f: Vec<Vec<V3>>,
}

/// What both threads reach (all references and constants).
#[derive(Clone, Copy)]
struct Shared<'a> {
    /// Each thread's double buffer of posts (`[MAIN]`, `[HELPER]`).
    posts: &'a [[Mutex<Post>; 2]; 2],
    /// Each thread's whole range, for a rebuild.
    whole: &'a [Mutex<Post>; 2],
    /// Set by main when a check failed: the helper stops.
    stop: &'a AtomicBool,
    barrier: &'a SpinBarrier,
    law: &'a BondLaw,
    params: &'a EngineParams,
    bond_of: &'a HashMap<(u32, u32), u32>,
    /// The system's step at the start of the session.
    first: u64,
    /// Steps in the session.
    total: u64,
}

/// A bond broken in this step: `(index, i, j, released energy)`.
type Broken = (usize, usize, usize, f64);

/// One thread's share of a session.
struct Part {
    /// The own spheres.
    lo: usize,
    hi: usize,
    /// The other thread's.
    other: std::ops::Range<usize>,
    /// A full copy of the spheres (main's is the system's): the own range
    /// is advanced here, the ghosts refreshed every step, the rest at a
    /// rebuild or check.
    p: Particles,
    /// Copies of the bonds touching the own range, in bond order, their
    /// indices and (LAMMPS kinematics only) their side-table entries.
    bonds: Vec<Bond>,
    idx: Vec<u32>,
    bpm: Vec<BpmState>,
    /// (LAMMPS kinematics only) this thread's table of the spheres'
    /// orientations, advanced for the ends of its bonds
    /// ([`Orientations::for_split`]).
    orient: Orientations,
    /// Which bonds hold, by bond index (exact for the own bonds).
    intact: Vec<bool>,
    /// The candidate pairs touching the own range, in `(i, j)` order.
    pairs: Vec<PairContact>,
    /// Positions at the last neighbour-list build.
    pos_at_build: Vec<V3>,
    /// Neighbour-list builds in this session.
    rebuilds: u64,
    /// The own spheres the other thread reads and the other's spheres this
    /// one reads, ascending (see [`Part::links`]).
    export: Vec<u32>,
    import: Vec<u32>,
    /// The walls' constants and the own range's slots of each wall.
    walls: Vec<WallConsts>,
    slots: Vec<Vec<WallSlot>>,
    /// The forces of the own contributing slots in this step, by wall.
    wall_f: Vec<Vec<V3>>,
    /// Own bonds broken in this step.
    broken: Vec<Broken>,
    /// Whether an own sphere has used up half the skin (after a drift).
    moved: bool,
    /// Seconds spent on the steps and waiting at the step barrier.
    busy: f64,
    waited: f64,
}

impl Part {
    /// The share of `own`, with `p` the helper's copy of the spheres
    /// (`None`: main, which takes the system's).
    fn new(
        sys: &mut System,
        own: std::ops::Range<usize>,
        other: std::ops::Range<usize>,
        p: Option<Particles>,
    ) -> Self {
        let (lo, hi) = (own.start, own.end);
        let mine = |k: u32| own.contains(&(k as usize));
        let mut idx = Vec::new();
        let mut bonds = Vec::new();
        let mut bpm = Vec::new();
        for (k, b) in sys.bonds.iter().enumerate() {
            if mine(b.i) || mine(b.j) {
                idx.push(k as u32);
                bonds.push(*b);
                if !sys.bpm.is_empty() {
                    bpm.push(sys.bpm[k]);
                }
            }
        }
        let pairs = sys
            .pairs
            .iter()
            .filter(|c| mine(c.i) || mine(c.j))
            .copied()
            .collect();
        let intact = sys.bonds.iter().map(|b| b.intact).collect();
        let walls = sys.walls.iter().map(WallConsts::of).collect();
        let slots = sys.walls.iter().map(|w| w.slots[lo..hi].to_vec()).collect();
        let orient = match sys.bond_law.kinematics {
            BondKinematics::LammpsTotal => sys
                .bpm_orient
                .for_split(bonds.iter().flat_map(|b: &Bond| [b.i, b.j]).collect()),
            BondKinematics::Incremental => Orientations::default(),
        };
        let p = p.unwrap_or_else(|| std::mem::take(&mut sys.particles));
        let mut part = Part {
            lo,
            hi,
            other,
            p,
            bonds,
            idx,
            bpm,
            orient,
            intact,
            pairs,
            pos_at_build: sys.pos_at_build.clone(),
            rebuilds: 0,
            export: Vec::new(),
            import: Vec::new(),
            wall_f: vec![Vec::new(); sys.walls.len()],
            walls,
            slots,
            broken: Vec::new(),
            moved: false,
            busy: 0.0,
            waited: 0.0,
        };
        part.links();
        part
    }

    /// Lists the ghosts both ways: the own and the other's ends of the
    /// bonds and pairs across the cut. The other thread holds the same
    /// cross bonds and pairs, so its lists are these two swapped.
    fn links(&mut self) {
        let own = self.lo..self.hi;
        let (mut export, mut import) = (Vec::new(), Vec::new());
        let ends = self.bonds.iter().map(|b| (b.i, b.j));
        for (i, j) in ends.chain(self.pairs.iter().map(|c| (c.i, c.j))) {
            match (own.contains(&(i as usize)), own.contains(&(j as usize))) {
                (true, false) => {
                    export.push(i);
                    import.push(j);
                }
                (false, true) => {
                    export.push(j);
                    import.push(i);
                }
                _ => {}
            }
        }
        for l in [&mut export, &mut import] {
            l.sort_unstable();
            l.dedup();
        }
        (self.export, self.import) = (export, import);
    }

    /// Ends a step's work (begun at `t0`) at the step barrier, timing both.
    fn clock(&mut self, t0: Instant, barrier: &SpinBarrier) {
        let t1 = Instant::now();
        barrier.wait();
        self.busy += (t1 - t0).as_secs_f64();
        self.waited += t1.elapsed().as_secs_f64();
    }

    /// The own spheres' forces and torques (module docs, 1): bonds, wall
    /// slots, pairs, then the pairs' and walls' outputs; notes the bonds
    /// that break and the contributing slots' forces.
    fn forces(&mut self, law: &BondLaw, params: &EngineParams, dt: f64) {
        self.bonds(law, dt);
        for (w, s) in self.walls.iter().zip(self.slots.iter_mut()) {
            wall_pass(*w, self.lo, s, &self.p, dt);
        }
        {
            let intact = &self.intact;
            pair_pass(&mut self.pairs, params, &self.p, dt, |k| intact[k]);
        }
        let (lo, hi) = (self.lo, self.hi);
        let own = |k: usize| (lo..hi).contains(&k);
        let p = &mut self.p;
        let (force, torque) = (&mut p.force, &mut p.torque);
        for c in &self.pairs {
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
        for (w, f) in self.slots.iter().zip(self.wall_f.iter_mut()) {
            f.clear();
            for (o, s) in w.iter().enumerate() {
                if !s.contributes() {
                    continue;
                }
                let k = lo + o;
                force[k] = vec3::add(force[k], s.f);
                torque[k] = vec3::add(torque[k], s.t);
                f.push(s.f);
            }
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
        let (bonds, bpm) = (&mut self.bonds, &mut self.bpm);
        let broke = match law.kinematics {
            BondKinematics::LammpsTotal => {
                let orient = Some(&mut self.orient);
                update_bonds_total(bonds, bpm, orient, &mut sink, law, ends, dt)
            }
            BondKinematics::Incremental => update_bonds(bonds, bpm, &mut sink, law, ends, dt),
        };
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

    /// The second half kick of the own spheres.
    fn second_half(&mut self, dt: f64) {
        let r = self.lo..self.hi;
        let p = &mut self.p;
        kick(
            None,
            &mut p.vel[r.clone()],
            &mut p.omega[r.clone()],
            &p.mass[r.clone()],
            &p.inertia[r.clone()],
            &p.force[r.clone()],
            &p.torque[r],
            dt,
        );
        self.moved = false;
    }

    /// The next step's half kick and drift of the own spheres, the walls'
    /// constants' move, and whether an own sphere has used up half the
    /// skin.
    fn first_half(&mut self, dt: f64, skin: f64) {
        let r = self.lo..self.hi;
        let p = &mut self.p;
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
        self.moved = moved(&p.pos[r.clone()], &self.pos_at_build[r], skin);
    }

    /// Fills `o` with the step's hand-over (see [`Post`]).
    fn post(&self, o: &mut Post, what: Spheres) {
        let p = &self.p;
        o.pos.clear();
        o.vel.clear();
        o.omega.clear();
        match what {
            Spheres::Ghosts => {
                for &k in &self.export {
                    let k = k as usize;
                    o.pos.push(p.pos[k]);
                    o.vel.push(p.vel[k]);
                    o.omega.push(p.omega[k]);
                }
            }
            Spheres::Whole => {
                let r = self.lo..self.hi;
                o.pos.extend_from_slice(&p.pos[r.clone()]);
                o.vel.extend_from_slice(&p.vel[r.clone()]);
                o.omega.extend_from_slice(&p.omega[r]);
            }
            Spheres::None => {}
        }
        o.moved = self.moved;
        o.broken.clone_from(&self.broken);
        o.wall_f.clone_from(&self.wall_f);
    }

    /// Takes the other thread's spheres from its hand-over `o`.
    fn take(&mut self, o: &Post, what: Spheres) {
        let p = &mut self.p;
        match what {
            Spheres::Ghosts => {
                for (x, &k) in self.import.iter().enumerate() {
                    let k = k as usize;
                    p.pos[k] = o.pos[x];
                    p.vel[k] = o.vel[x];
                    p.omega[k] = o.omega[x];
                }
            }
            Spheres::Whole => {
                let r = self.other.clone();
                p.pos[r.clone()].copy_from_slice(&o.pos);
                p.vel[r.clone()].copy_from_slice(&o.vel);
                p.omega[r].copy_from_slice(&o.omega);
            }
            Spheres::None => {}
        }
    }

    /// Rebuilds the neighbour list from the full positions (after a swap of
    /// the ranges), keeps the pairs touching the own range (their history
    /// comes from the own old pairs, which hold every such pair's) and
    /// re-lists the ghosts.
    fn rebuild(&mut self, params: &EngineParams, bond_of: &HashMap<(u32, u32), u32>) {
        let intact = &self.intact;
        rebuild_list(
            &self.p,
            params,
            bond_of,
            &|k| intact[k],
            &mut self.pairs,
            &mut self.pos_at_build,
            &mut self.rebuilds,
        );
        let own = self.lo..self.hi;
        self.pairs
            .retain(|c| own.contains(&(c.i as usize)) || own.contains(&(c.j as usize)));
        self.links();
    }

    /// Writes the bonds, pairs, wall slots and spheres back into `sys`:
    /// main's (range `0..c`) first, whose copy of the spheres becomes the
    /// system's, then the helper's, which adds its range and the pairs
    /// only it holds.
    fn finish(self, sys: &mut System) {
        for (b, &k) in self.bonds.iter().zip(&self.idx) {
            sys.bonds[k as usize] = *b;
        }
        for (s, &k) in self.bpm.iter().zip(&self.idx) {
            sys.bpm[k as usize] = *s;
        }
        for (w, s) in sys.walls.iter_mut().zip(&self.slots) {
            w.slots[self.lo..self.hi].copy_from_slice(s);
        }
        if self.lo == 0 {
            sys.particles = self.p;
            sys.pairs = self.pairs;
            sys.pos_at_build = self.pos_at_build;
            sys.rebuilds += self.rebuilds;
        } else {
            let r = self.lo..self.hi;
            let (d, s) = (&mut sys.particles, &self.p);
            d.pos[r.clone()].copy_from_slice(&s.pos[r.clone()]);
            d.vel[r.clone()].copy_from_slice(&s.vel[r.clone()]);
            d.omega[r.clone()].copy_from_slice(&s.omega[r.clone()]);
            d.force[r.clone()].copy_from_slice(&s.force[r.clone()]);
            d.torque[r].copy_from_slice(&s.torque[self.lo..self.hi]);
            // main holds every pair with i < c (sorted: these come after)
            let lo = self.lo as u32;
            sys.pairs
                .extend(self.pairs.iter().filter(|c| c.i >= lo).copied());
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

#[cfg(test)]
mod tests {
    use super::{BreakOnPanic, Choice, SpinBarrier, HEALTH_INTERVAL, PROBE_EVERY};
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

    /// Runs `steps` steps of `c` serially and on the forced split from the
    /// same start and compares the bits; returns the bonds broken.
    fn split_matches_serial(c: CompressionConfig, steps: u64) -> usize {
        // the split alone (no switching to serial)
        split_matches_serial_with(c, steps, true)
    }

    /// [`split_matches_serial`], with `force`: the split alone, else the
    /// run's own choice between the split and the serial path.
    fn split_matches_serial_with(mut c: CompressionConfig, steps: u64, force: bool) -> usize {
        c.threads = 1;
        let mut one = CompressionTest::new(c.clone()).unwrap().system().clone();
        one.run(steps).unwrap();
        c.threads = 2;
        let mut two = CompressionTest::new(c).unwrap().system().clone();
        two.split_choice.force_split = force;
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

    /// A 3 mm pellet, loosely packed: few spheres, bonds break early.
    fn small_pellet() -> CompressionConfig {
        let mut c = CompressionConfig::default();
        c.pellet.diameter_mm = 3.0;
        c.pellet.length_mm = 3.0;
        c.pellet.packing_fraction = 0.45;
        c
    }

    /// The split must give the serial bits also once bonds break (the
    /// golden-hash test covers the intact phase of the default pellet), with
    /// and without the Hertz contact between bonded spheres.
    #[test]
    fn two_threads_match_one_bitwise_through_bond_breakage() {
        for hertz_between_bonded in [true, false] {
            let mut c = small_pellet();
            c.contact.hertz_between_bonded = hertz_between_bonded;
            let dt = CompressionTest::new(c.clone()).unwrap().system().params.dt;
            // 0.6 mm of travel at the default 50 mm/s
            let steps = (0.6e-3 / 50e-3 / dt) as u64;
            let broken = split_matches_serial(c, steps);
            assert!(broken > 0, "no bond broke: the test must exercise breakage");
        }
    }

    /// The LAMMPS kinematics on the split (each thread advancing the
    /// orientations of its bonds' ends in its own table) through bond
    /// breakage: forced, and with the run's own choice, which times a
    /// serial stretch, then a split one, then keeps the faster (so the
    /// serial table goes stale in a split session and is taken back from
    /// the bonds' copies afterwards).
    #[test]
    fn lammps_kinematics_split_matches_serial_through_breakage_and_path_switches() {
        let mut c = small_pellet();
        c.bond.kinematics = BondKinematics::LammpsTotal;
        let dt = CompressionTest::new(c.clone()).unwrap().system().params.dt;
        let steps = (0.6e-3 / 50e-3 / dt) as u64;
        assert!(steps > 3 * HEALTH_INTERVAL, "the run must switch paths");
        for force in [true, false] {
            let broken = split_matches_serial_with(c.clone(), steps, force);
            assert!(broken > 0, "no bond broke: the test must exercise breakage");
        }
    }

    /// A divergence found by a check inside a split session (here in the
    /// helper's range) stops the run at the same step, with the same cause
    /// and the same state, as on the serial path.
    #[test]
    fn a_divergence_inside_a_session_stops_as_the_serial_run_does() {
        let c = small_pellet();
        let run = |threads: usize| {
            let mut c = c.clone();
            c.threads = threads;
            let mut s = CompressionTest::new(c).unwrap().system().clone();
            s.split_choice.force_split = true;
            let k = s.particles.len() - 1;
            // three times max_speed (100 m/s): the first check fails
            s.particles.vel[k] = [300.0, 0.0, 0.0];
            let e = s.run(4 * HEALTH_INTERVAL).unwrap_err();
            (e.to_string(), s.step, s.state_hash())
        };
        let one = run(1);
        assert_eq!(one.1, HEALTH_INTERVAL, "{}", one.0);
        assert_eq!(run(2), one);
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
