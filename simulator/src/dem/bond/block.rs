//! The incremental law's pass over the bonds, in blocks of [`BLOCK`]
//! (the equations are in [`super`]'s docs).

use super::super::bond_lanes::{at, put, write_back, BondSink, Ends, Lane, Outputs, BLOCK};
use super::super::vec3::{self, V3};
use super::{Bond, BondLaw, BreakCriterion};

/// Advances `bonds` by one step (the equations are in the module docs) and
/// hands each bond's output to `sink`, in bond order; returns the number of
/// bonds that broke in this step (their `broke_now` is set). This is the
/// default kinematics; [`super::BondKinematics::LammpsTotal`] has its own
/// pass (`bond_bpm::update_bonds_total`).
///
/// **Layout.** Bonds go in blocks of [`BLOCK`]. A block first copies its
/// bonds' state and its end spheres' positions, velocities and spins into
/// small per-component arrays (structure of arrays, reused from block to
/// block); three straight, branch-free loops over all lanes (geometry,
/// frame rotation, increments and output; the compiler vectorises them)
/// then run the whole update, a fourth applies the failure rule, and a last
/// loop writes the new state back, leaving broken bonds untouched, and
/// emits the outputs. Every bond performs exactly the same floating-point
/// operations in the same order as the bond-by-bond reference
/// (`reference_update` in the tests), so the results are bitwise the same;
/// only the work of broken bonds (and of the padding lanes of the last
/// block) is done and thrown away.
pub(crate) fn update_bonds<S: BondSink + ?Sized>(
    bonds: &mut [Bond],
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
) -> usize {
    let mut scratch = Scratch::new();
    let mut broke = 0;
    for (b, blk) in bonds.chunks_mut(BLOCK).enumerate() {
        broke += if law.damping_ratio > 0.0 {
            update_block::<true, S>(blk, b * BLOCK, sink, law, p, dt, &mut scratch)
        } else {
            update_block::<false, S>(blk, b * BLOCK, sink, law, p, dt, &mut scratch)
        };
    }
    broke
}

/// The per-lane arrays of one block, reused across blocks (lanes past the
/// end of a short last block keep earlier, finite values).
struct Scratch {
    dx: [Lane; 3],
    vi: [Lane; 3],
    vj: [Lane; 3],
    wi: [Lane; 3],
    wj: [Lane; 3],
    np: [Lane; 3],
    ft0: [Lane; 3],
    mt0: [Lane; 3],
    fn0: Lane,
    mn0: Lane,
    frac: Lane,
    ks: Lane,
    mi: Lane,
    mj: Lane,
    ii: Lane,
    ij: Lane,
    n_o: [Lane; 3],
    ft1: [Lane; 3],
    mt1: [Lane; 3],
    fn1: Lane,
    mn1: Lane,
    ftn: Lane,
    mtn: Lane,
    out: Outputs,
    fail: [bool; BLOCK],
    dist_l: Lane,
    c_l: Lane,
    inv_tilt_l: Lane,
    h_l: [Lane; 3],
    s_twist_l: Lane,
}

impl Scratch {
    fn new() -> Self {
        const Z: [Lane; 3] = [[0.0; BLOCK]; 3];
        const O: Lane = [1.0; BLOCK];
        Scratch {
            // unit centre offset and masses in unused lanes: no 0/0
            dx: [O; 3],
            vi: Z,
            vj: Z,
            wi: Z,
            wj: Z,
            np: Z,
            ft0: Z,
            mt0: Z,
            fn0: [0.0; BLOCK],
            mn0: [0.0; BLOCK],
            frac: [0.5; BLOCK],
            ks: O,
            mi: O,
            mj: O,
            ii: O,
            ij: O,
            n_o: Z,
            ft1: Z,
            mt1: Z,
            fn1: [0.0; BLOCK],
            mn1: [0.0; BLOCK],
            ftn: [0.0; BLOCK],
            mtn: [0.0; BLOCK],
            out: Outputs::ZERO,
            fail: [false; BLOCK],
            dist_l: O,
            c_l: [0.0; BLOCK],
            inv_tilt_l: O,
            h_l: Z,
            s_twist_l: O,
        }
    }
}

/// One block of [`update_bonds`] (at most [`BLOCK`] bonds); `DAMP` selects
/// the optional viscous bond damping. The stages are separate functions,
/// inlined into this one.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn update_block<const DAMP: bool, S: BondSink + ?Sized>(
    blk: &mut [Bond],
    first: usize,
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
    sc: &mut Scratch,
) -> usize {
    gather::<DAMP>(blk, p, sc);
    // the update, all lanes, no branches, in three loops (fewer live
    // values per loop, so fewer register spills)
    geometry(sc, dt);
    rotate_stored(sc);
    increments::<DAMP>(sc, law, dt);
    failures(blk, sc, law);
    // broken bonds keep their state
    let Scratch {
        n_o,
        ft1,
        mt1,
        fn1,
        mn1,
        out,
        fail,
        ..
    } = sc;
    write_back(blk, first, sink, out, |k, b| {
        b.n_prev = at(n_o, k);
        b.f_n = fn1[k];
        b.f_t = at(ft1, k);
        b.m_n = mn1[k];
        b.m_t = at(mt1, k);
        fail[k]
    })
}

/// Stage 1 of [`update_block`]: clears each bond's `broke_now` and copies
/// its state and its end spheres' data into the lanes.
#[inline(always)]
fn gather<const DAMP: bool>(blk: &mut [Bond], p: Ends<'_>, sc: &mut Scratch) {
    for (k, b) in blk.iter_mut().enumerate() {
        b.broke_now = false;
        let (i, j) = (b.i as usize, b.j as usize);
        let d = vec3::sub(p.pos[j], p.pos[i]);
        put(&mut sc.dx, k, d);
        put(&mut sc.vi, k, p.vel[i]);
        put(&mut sc.vj, k, p.vel[j]);
        put(&mut sc.wi, k, p.omega[i]);
        put(&mut sc.wj, k, p.omega[j]);
        put(&mut sc.np, k, b.n_prev);
        put(&mut sc.ft0, k, b.f_t);
        put(&mut sc.mt0, k, b.m_t);
        sc.fn0[k] = b.f_n;
        sc.mn0[k] = b.m_n;
        sc.frac[k] = b.frac_i;
        sc.ks[k] = b.stiffness_scale;
        if DAMP {
            (sc.mi[k], sc.mj[k]) = (p.mass[i], p.mass[j]);
            (sc.ii[k], sc.ij[k]) = (p.inertia[i], p.inertia[j]);
        }
    }
}

/// Stage 2a of [`update_block`]: centre distance, unit normal i -> j, the
/// tilt rotation n_prev -> n and the twist about n by the mean spin
/// (omega_i + omega_j)/2 . n dt.
#[inline(always)]
fn geometry(sc: &mut Scratch, dt: f64) {
    for k in 0..BLOCK {
        let d = at(&sc.dx, k);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let inv_d = 1.0 / dist;
        let n = [d[0] * inv_d, d[1] * inv_d, d[2] * inv_d];
        let n_prev = at(&sc.np, k);
        let c = n_prev[0] * n[0] + n_prev[1] * n[1] + n_prev[2] * n[2];
        let ws = vec3::add(at(&sc.wi, k), at(&sc.wj, k));
        let spin = 0.5 * (ws[0] * n[0] + ws[1] * n[1] + ws[2] * n[2]) * dt;
        let half = 0.5 * spin;
        let h = [n[0] * half, n[1] * half, n[2] * half];
        put(&mut sc.n_o, k, n);
        sc.dist_l[k] = dist;
        sc.c_l[k] = c;
        sc.inv_tilt_l[k] = 1.0 / (1.0 + c).max(1e-12);
        put(&mut sc.h_l, k, h);
        sc.s_twist_l[k] = 2.0 / (1.0 + (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]));
    }
}

/// Stage 2b of [`update_block`]: turns the stored shear force and bending
/// moment with the bond and removes their round-off normal components.
#[inline(always)]
fn rotate_stored(sc: &mut Scratch) {
    for k in 0..BLOCK {
        let n = at(&sc.n_o, k);
        let tilt =
            vec3::Rotation::from_parts(vec3::cross(at(&sc.np, k), n), sc.c_l[k], sc.inv_tilt_l[k]);
        let twist = vec3::Cayley::from_parts(at(&sc.h_l, k), sc.s_twist_l[k]);
        let ft = twist.apply(tilt.apply(at(&sc.ft0, k)));
        let mt = twist.apply(tilt.apply(at(&sc.mt0, k)));
        put(
            &mut sc.ft0,
            k,
            vec3::sub(ft, vec3::scale(n, vec3::dot(ft, n))),
        );
        put(
            &mut sc.mt0,
            k,
            vec3::sub(mt, vec3::scale(n, vec3::dot(mt, n))),
        );
    }
}

/// Stage 2c of [`update_block`]: relative motion of the contact point, the
/// increments, and the output (used only if the bond holds).
#[inline(always)]
fn increments<const DAMP: bool>(sc: &mut Scratch, law: &BondLaw, dt: f64) {
    for k in 0..BLOCK {
        let n = at(&sc.n_o, k);
        let (wiv, wjv) = (at(&sc.wi, k), at(&sc.wj, k));
        let (ft, mt) = (at(&sc.ft0, k), at(&sc.mt0, k));
        let dist = sc.dist_l[k];
        let li = dist * sc.frac[k];
        let lj = dist - li;
        let vci = vec3::add(at(&sc.vi, k), vec3::cross(wiv, vec3::scale(n, li)));
        let vcj = vec3::add(at(&sc.vj, k), vec3::cross(wjv, vec3::scale(n, -lj)));
        let v = vec3::sub(vcj, vci);
        let v_n = vec3::dot(v, n);
        let v_t = vec3::sub(v, vec3::scale(n, v_n));
        let w = vec3::sub(wjv, wiv);
        let w_n = vec3::dot(w, n);
        let w_t = vec3::sub(w, vec3::scale(n, w_n));
        // increments
        let s = sc.ks[k];
        let f_n = sc.fn0[k] - law.k_n * s * v_n * dt;
        let f_t = vec3::sub(ft, vec3::scale(v_t, law.k_t * s * dt));
        let m_n = sc.mn0[k] - law.k_twist * s * w_n * dt;
        let m_t = vec3::sub(mt, vec3::scale(w_t, law.k_bend * s * dt));
        sc.fn1[k] = f_n;
        sc.mn1[k] = m_n;
        put(&mut sc.ft1, k, f_t);
        put(&mut sc.mt1, k, m_t);
        sc.ftn[k] = vec3::norm(f_t);
        sc.mtn[k] = vec3::norm(m_t);
        // output (used only if the bond holds)
        let mut f = vec3::add(vec3::scale(n, f_n), f_t);
        let mut m = vec3::add(vec3::scale(n, m_n), m_t);
        if DAMP {
            let ends = [sc.mi[k], sc.mj[k], sc.ii[k], sc.ij[k]];
            (f, m) = damped(law, s, ends, n, (v_n, v_t), (w_n, w_t), (f, m));
        }
        // torques: on j, M + (-l_j n) x F; on i, -M + (l_i n) x (-F)
        let nxf = vec3::cross(n, f);
        put(&mut sc.out.f_j, k, f);
        put(&mut sc.out.t_j, k, vec3::sub(m, vec3::scale(nxf, lj)));
        put(
            &mut sc.out.t_i,
            k,
            vec3::sub(vec3::scale(m, -1.0), vec3::scale(nxf, li)),
        );
    }
}

/// Stage 3 of [`update_block`]: the failure rule (the same expressions as
/// [`BondLaw::fails`]), then EDEM's separation rule (never true for an
/// infinite distance).
#[inline(always)]
fn failures(blk: &[Bond], sc: &mut Scratch, law: &BondLaw) {
    let inv = &law.inv;
    let (fn1, mn1, ftn, mtn, fail) = (&sc.fn1, &sc.mn1, &sc.ftn, &sc.mtn, &mut sc.fail);
    match law.criterion {
        BreakCriterion::Separate => {
            for (k, b) in blk.iter().enumerate() {
                let s = b.strength_scale;
                let sigma = -fn1[k] * inv[0] + mtn[k] * inv[1];
                let tau = ftn[k] * inv[0] + mn1[k].abs() * inv[2];
                fail[k] = sigma > law.sigma_c * s || tau > law.tau_c * s;
            }
        }
        BreakCriterion::Summed => {
            for (k, b) in blk.iter().enumerate() {
                let ratio =
                    -fn1[k] * inv[3] + ftn[k] * inv[4] + mtn[k] * inv[5] + mn1[k].abs() * inv[6];
                fail[k] = ratio >= b.strength_scale;
            }
        }
        BreakCriterion::SummedPeerDeck => {
            for (k, b) in blk.iter().enumerate() {
                let ratio =
                    -fn1[k] * inv[3] + ftn[k] * inv[4] + mtn[k] * inv[6] + mn1[k].abs() * inv[5];
                fail[k] = ratio >= b.strength_scale;
            }
        }
    }
    for (k, b) in blk.iter().enumerate() {
        fail[k] |= sc.dist_l[k] > f64::from(b.break_distance);
    }
}

/// The optional viscous damping ([`super`]'s docs) of a bond with
/// stiffness scale `s` between spheres of masses and moments of inertia
/// `[m_i, m_j, I_i, I_j]`, normal `n`, relative velocity `(v_n, v_t)` and
/// spin `(w_n, w_t)` of its contact point: its force and moment `(f, m)`
/// less the damping force and moment.
#[inline(always)]
pub(super) fn damped(
    law: &BondLaw,
    s: f64,
    ends: [f64; 4],
    n: V3,
    (v_n, v_t): (f64, V3),
    (w_n, w_t): (f64, V3),
    (f, m): (V3, V3),
) -> (V3, V3) {
    let [mi, mj, ii, ij] = ends;
    let z2 = 2.0 * law.damping_ratio;
    let m_star = mi * mj / (mi + mj);
    let i_star = ii * ij / (ii + ij);
    let gn = z2 * (law.k_n * s * m_star).sqrt();
    let gt = z2 * (law.k_t * s * m_star).sqrt();
    let gtw = z2 * (law.k_twist * s * i_star).sqrt();
    let gb = z2 * (law.k_bend * s * i_star).sqrt();
    let f = vec3::sub(f, vec3::add(vec3::scale(n, gn * v_n), vec3::scale(v_t, gt)));
    let m = vec3::sub(
        m,
        vec3::add(vec3::scale(n, gtw * w_n), vec3::scale(w_t, gb)),
    );
    (f, m)
}
