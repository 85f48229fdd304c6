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
//!
//! One concept per file: [`barrier`] (the two threads' barrier), [`choice`]
//! (when to split, and where to cut), [`part`] (one thread's share and the
//! phases of its step), [`post`] (what the threads hand each other); this
//! file runs the sessions and drives the steps.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::super::bond::{Bond, BondLaw};
use super::super::contact_sphere_sphere::PairContact;
use super::super::error::DemError;
use super::super::vec3;
use super::{account_breakage, check_health, move_walls, EngineParams, System, HEALTH_INTERVAL};
use barrier::{lock, BreakOnPanic, SpinBarrier};
use part::Part;
use post::{merge_broken, Post, Spheres};

mod barrier;
mod choice;
mod part;
mod post;
#[cfg(test)]
mod tests;

pub(crate) use choice::Choice;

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
