// Over 800 lines because a third of it is the test module: the bond-by-bond
// reference of this law, which the block kernel must match bit for bit and
// which needs the kernel's private functions. The law itself is one concept
// (the pass, its per-bond state and the spheres' orientations it reads).
//! The total-deformation bond kinematics of LAMMPS `bond_style
//! bpm/rotational` (Wang 2009; Mora & Wang 2009; LAMMPS
//! `BondBPMRotational::elastic_forces`), as an option of the bond law for
//! the LAMMPS peer preset ([`super::bond::BondKinematics::LammpsTotal`]).
//!
//! Each bond keeps its reference vector `r0 = x_1 - x_2` (sphere 1 = the
//! bond's `i`, sphere 2 = its `j`) from its first evaluation, and the
//! orientations `q_1`, `q_2` of its two spheres, integrated every step from
//! the half-step angular velocities as LAMMPS's `fix nve/bpm/sphere` does
//! (`MathExtra::richardson_sphere`, step `dt/2`) from the identity at the
//! bond's first evaluation. With `r = x_1 - x_2`, `r_b = q_2^* r q_2` (the
//! bond in sphere 2's frame):
//!
//! - normal: `F_r = k_r (|r| - |r0|)` along `r` (positive in tension);
//! - shear from the bond's rotation in sphere 2's frame:
//!   `gamma = acos(r0 . r_b / (|r0| |r|))`, `F_s = k_s |r| gamma` along
//!   `r_b x (r_b x r0)`, with the torque `T_s = |r|/2 x F_s` on both spheres;
//! - the relative rotation `q_21 = m^* (q_2^* q_1) m`, in the frame `m` that
//!   takes z onto `r_b`, split into bending `theta` and twist `psi`:
//!   `T_b = k_b theta`, `T_t = k_t psi`, plus the extra shear
//!   `F_s' = k_s |r| theta / 2` and its torque;
//! - the bond breaks when the summed criterion of the law
//!   ([`super::bond::BreakCriterion`]) reaches 1 with `F_r`, `|F_s|`,
//!   `|T_b|`, `|T_t|`.
//!
//! **State.** The reference vector and the bond's copies of the two
//! orientations live in a side table of `BpmState`, one per bond, that only
//! this kinematics allocates and touches (`System` keeps it next to its
//! bonds, empty for the default incremental law, whose [`Bond`] then stays
//! small). On the serial path the orientations are integrated once per
//! sphere and step (`Orientations`, as LAMMPS keeps one per atom) instead
//! of twice per bond: a bond first evaluated while both its spheres' entries
//! are exactly the identity (all bonds of a run, which are evaluated when
//! the system is built) starts, integrates and reads bitwise the same
//! values, so it only stores them as its copies; any other bond integrates
//! its own. Each thread of the two-thread split keeps its own table and
//! advances the entries of its bonds' ends (own spheres and ghosts) only;
//! the next serial step takes the per-sphere table back from the bonds'
//! copies. Both paths give the same bits.
//!
//! **Layout.** The bonds go in blocks of 8 with per-lane arrays, as the
//! incremental law's (`bond::update_bonds`; both take them from
//! `bond_lanes`); only the three `acos` stay library calls, lane by lane.
//!
//! These are path-independent values: the shear force is `k_s |r| gamma`
//! with the *current* length, where the incremental law of
//! [`super::bond`] integrates `k_s v_t dt`. On the peer's R = 0.5 mm
//! structure the two differ by 3 % in the shear force at 1.07 mm of travel
//! (the bonds there are compressed by up to 14 %), and this option brings
//! the load curve onto LAMMPS's to 5 digits (VALIDATION.md). The stored
//! `f_n`, `f_t`, `m_n`, `m_t` of the bond then hold these values (in the
//! lab frame) for output and for the failure rule; `Bond::energy` is the
//! quadratic form of them.

use super::bond::{Bond, BondLaw};
use super::bond_lanes::{
    at_n as at, put_n as put, write_back, BondSink, Ends, Lane, Outputs, BLOCK,
};
use super::vec3::{self, V3};

/// A quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// The per-bond state of this kinematics: the reference vector `x_i - x_j`
/// (m) and its length, and the bond's copies of its two spheres'
/// orientations, set on the bond's first evaluation.
///
/// `shared` marks a bond first evaluated while the per-sphere table of
/// [`Orientations`] still held the identity for both its spheres: its two
/// copies are then, bit for bit, those spheres' entries of the table (same
/// start, same angular velocities, same operations), so the serial path
/// reads the table instead of integrating the copies and only stores them
/// back (for the two-thread split, which integrates them per bond).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BpmState {
    r0: V3,
    r0_mag: f64,
    set: bool,
    shared: bool,
    q_i: Quat,
    q_j: Quat,
}

impl Default for BpmState {
    /// Not yet evaluated: identity orientations, no reference vector.
    fn default() -> Self {
        BpmState {
            r0: vec3::ZERO,
            r0_mag: 0.0,
            set: false,
            shared: false,
            q_i: IDENTITY,
            q_j: IDENTITY,
        }
    }
}

/// The orientation of every sphere, integrated once per sphere and step
/// with the same operations as the bonds' copies ([`richardson`], step
/// `dt/2`, from the identity at the table's creation), for
/// [`super::bond::BondKinematics::LammpsTotal`] (LAMMPS integrates one
/// quaternion per atom in the same way).
///
/// The serial path keeps one table and advances every entry. Each thread of
/// the two-thread split keeps its own copy ([`Orientations::for_split`])
/// and advances only the entries its bonds read (the ends of its bonds,
/// own spheres and ghosts, whose angular velocities it holds every step):
/// an entry advanced on both threads goes through the same operations on
/// the same inputs, so both copies, and the serial table, agree bitwise.
/// A shared bond stores the entries it reads as its copies every step, so
/// after a split the serial table is marked stale
/// ([`Orientations::invalidate`]) and the next serial evaluation takes
/// every sphere's entry back from the copies of an intact shared bond of
/// it. An entry of a sphere without one is read by no bond again, except by
/// a bond first evaluated later, which is shared only if the entry is
/// exactly the identity, where its own copy would start too.
#[derive(Debug, Clone, Default)]
pub(crate) struct Orientations {
    q: Vec<Quat>,
    /// Whether `q` holds the current orientations (false after a split).
    current: bool,
    /// Whether bonds may be evaluated for the first time in the next
    /// evaluation (the bond table grew or the table was created).
    pending: bool,
    /// The entries to advance, ascending (a split thread's: the ends of its
    /// bonds); `None`: all.
    only: Option<Vec<u32>>,
}

impl Orientations {
    /// Marks the table stale (the split integrates the bonds' copies) and
    /// notes that new bonds may follow.
    pub(crate) fn invalidate(&mut self) {
        self.current = false;
        self.pending = true;
    }

    /// A split thread's copy of the table, advancing only the entries
    /// `ends` (the ends of that thread's bonds): stale, so that its first
    /// evaluation takes the entries back from the thread's bonds' copies.
    pub(crate) fn for_split(&self, mut ends: Vec<u32>) -> Self {
        ends.sort_unstable();
        ends.dedup();
        Orientations {
            q: self.q.clone(),
            current: false,
            pending: true,
            only: Some(ends),
        }
    }

    /// Notes that bonds not yet evaluated may be evaluated next.
    pub(crate) fn expect_new_bonds(&mut self) {
        self.pending = true;
    }

    /// Sizes the table to `n` spheres (new ones at the identity) and, when
    /// stale, takes the entries back from the intact shared bonds' copies.
    fn sync(&mut self, n: usize, bonds: &[Bond], bpm: &[BpmState]) {
        if self.q.len() != n {
            self.q.resize(n, IDENTITY);
            self.pending = true;
        }
        if !self.current {
            for (b, st) in bonds.iter().zip(bpm) {
                if b.intact && st.set && st.shared {
                    self.q[b.i as usize] = st.q_i;
                    self.q[b.j as usize] = st.q_j;
                }
            }
            self.current = true;
        }
    }
}

fn qmul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn qconj(q: Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Rotates `v` by `q`: `q v q^*`.
fn qrot(q: Quat, v: V3) -> V3 {
    let r = qmul(qmul(q, [0.0, v[0], v[1], v[2]]), qconj(q));
    [r[1], r[2], r[3]]
}

fn qnormalize(q: Quat) -> Quat {
    let n = 1.0 / (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] * n, q[1] * n, q[2] * n, q[3] * n]
}

fn qaxpy(q: Quat, a: f64, w: Quat) -> Quat {
    [
        q[0] + a * w[0],
        q[1] + a * w[1],
        q[2] + a * w[2],
        q[3] + a * w[3],
    ]
}

/// One orientation step `dq/dt = 1/2 omega q` by Richardson extrapolation
/// (LAMMPS `MathExtra::richardson_sphere`, called with `dtq = dt/2`).
pub fn richardson(q: Quat, w: V3, dtq: f64) -> Quat {
    let wv = [0.0, w[0], w[1], w[2]];
    let wq = qmul(wv, q);
    let full = qnormalize(qaxpy(q, dtq, wq));
    let half = qnormalize(qaxpy(q, 0.5 * dtq, wq));
    let wq = qmul(wv, half);
    let half = qnormalize(qaxpy(half, 0.5 * dtq, wq));
    qnormalize([
        2.0 * half[0] - full[0],
        2.0 * half[1] - full[1],
        2.0 * half[2] - full[2],
        2.0 * half[3] - full[3],
    ])
}

fn acos_limit(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos()
}

fn unit_or_zero(v: V3) -> V3 {
    let n = vec3::norm(v);
    if n > 0.0 {
        vec3::scale(v, 1.0 / n)
    } else {
        vec3::ZERO
    }
}

/// Advances the spheres' entries of `o` (every entry, or those it lists)
/// by one step (their spins from `omega`) after [`Orientations::sync`];
/// returns, while new bonds may be evaluated, which entries were exactly the
/// identity before the step.
pub(crate) fn advance(
    o: &mut Orientations,
    bonds: &[Bond],
    bpm: &[BpmState],
    omega: &[V3],
    dt: f64,
) -> Option<Vec<bool>> {
    o.sync(omega.len(), bonds, bpm);
    let was_identity = o.pending.then(|| {
        o.q.iter()
            .map(|q| q.map(f64::to_bits) == IDENTITY.map(f64::to_bits))
            .collect()
    });
    o.pending = false;
    let dtq = 0.5 * dt;
    match &o.only {
        None => {
            for (q, &w) in o.q.iter_mut().zip(omega) {
                *q = richardson(*q, w, dtq);
            }
        }
        Some(list) => {
            for &k in list {
                let k = k as usize;
                o.q[k] = richardson(o.q[k], omega[k], dtq);
            }
        }
    }
    was_identity
}

/// The bond pass of [`super::bond::BondKinematics::LammpsTotal`] (the peer
/// preset), with the sink contract of the incremental law's
/// (`bond::update_bonds`; here [`update_bonds`]). With `orient` (the serial
/// path) every sphere's orientation is integrated once ([`advance`]) and
/// the bonds read it; without (the two-thread split) each bond integrates
/// its own copies of its two spheres' orientations. Both give the same
/// bits.
pub(crate) fn update_bonds_total<S: BondSink + ?Sized>(
    bonds: &mut [Bond],
    bpm: &mut [BpmState],
    orient: Option<&mut Orientations>,
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
) -> usize {
    assert_eq!(bpm.len(), bonds.len(), "one bpm state per bond");
    match orient {
        Some(o) => {
            let fresh = advance(o, bonds, bpm, p.omega, dt);
            let src = Source::Spheres(o, fresh.as_deref());
            update_bonds(bonds, bpm, src, sink, law, p, dt)
        }
        None => update_bonds(bonds, bpm, Source::Copies, sink, law, p, dt),
    }
}

/// Where the bonds' orientations come from in [`update_bonds`].
#[derive(Clone, Copy)]
pub(crate) enum Source<'a> {
    /// Each bond integrates its own copies (the two-thread split).
    Copies,
    /// The per-sphere table after [`advance`], and what [`advance`]
    /// returned (the serial path); bonds that are not `shared` still
    /// integrate their own copies.
    Spheres(&'a Orientations, Option<&'a [bool]>),
}

/// A bond's step before its forces: sets its reference vector on its first
/// evaluation (and whether it is `shared`), brings its two orientations to
/// this step (read from the table or integrated, see [`Source`]), and
/// returns its current vector `r = x_1 - x_2`.
#[inline(always)]
fn prepare(b: &Bond, st: &mut BpmState, src: Source<'_>, p: Ends<'_>, dt: f64) -> V3 {
    let (i1, i2) = (b.i as usize, b.j as usize);
    let r = vec3::sub(p.pos[i1], p.pos[i2]);
    if !st.set {
        st.shared = matches!(src, Source::Spheres(_, Some(w)) if w[i1] && w[i2]);
        st.r0 = r;
        st.r0_mag = vec3::norm(r);
        st.set = true;
    }
    match src {
        Source::Spheres(o, _) if st.shared => {
            st.q_i = o.q[i1];
            st.q_j = o.q[i2];
        }
        _ => {
            st.q_i = richardson(st.q_i, p.omega[i1], 0.5 * dt);
            st.q_j = richardson(st.q_j, p.omega[i2], 0.5 * dt);
        }
    }
    r
}

/// Advances the intact bonds by one step in the total formulation (the
/// equations of the module docs) and hands each bond's output (force on j,
/// torques on i and j) to `sink`, in bond order; a bond that fails is
/// broken (`intact = false`, `broke_now = true`) and adds nothing. Returns
/// the number of bonds that broke.
///
/// **Layout.** As [`super::bond`]'s incremental law: the bonds go in
/// blocks of [`BLOCK`]; each bond of a block is prepared ([`prepare`]) and
/// its inputs copied into per-lane arrays; straight loops over the lanes
/// then compute the geometry up to the three `acos` arguments, the `acos`
/// (library calls, one lane at a time), and the forces, torques and stored
/// values; a last loop applies the failure rule and emits. Each lane
/// performs exactly the floating-point operations of the bond-by-bond
/// form (`reference` in the tests), so the bits are the same; the lanes of
/// broken bonds (and the padding of the last block) compute thrown-away
/// values and skip the `acos`.
pub(crate) fn update_bonds<S: BondSink + ?Sized>(
    bonds: &mut [Bond],
    bpm: &mut [BpmState],
    src: Source<'_>,
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
) -> usize {
    let mut l = Lanes::new();
    let mut broke = 0;
    for (n, (blk, sts)) in bonds
        .chunks_mut(BLOCK)
        .zip(bpm.chunks_mut(BLOCK))
        .enumerate()
    {
        broke += update_block(blk, sts, n * BLOCK, src, sink, law, p, dt, &mut l);
    }
    broke
}

/// The per-lane arrays of one block, reused from block to block (lanes of
/// broken bonds and past the end of a short last block keep earlier,
/// finite values).
struct Lanes {
    live: [bool; BLOCK],
    r: [Lane; 3],
    r0: [Lane; 3],
    r0_mag: Lane,
    q1: [Lane; 4],
    q2: [Lane; 4],
    s: Lane,
    r_mag: Lane,
    rinv: Lane,
    fr: Lane,
    f_rot: [Lane; 3],
    sdir: [Lane; 3],
    tdir: [Lane; 3],
    mq: [Lane; 4],
    q21: [Lane; 4],
    t: Lane,
    c_gamma: Lane,
    c_psi: Lane,
    c_theta: Lane,
    gamma: Lane,
    acos_psi: Lane,
    theta: Lane,
    fs: [Lane; 3],
    ts: [Lane; 3],
    tb: [Lane; 3],
    tt: [Lane; 3],
    f_t: [Lane; 3],
    m_t: [Lane; 3],
    m_n: Lane,
    out: Outputs,
}

impl Lanes {
    fn new() -> Self {
        const Z: Lane = [0.0; BLOCK];
        const O: Lane = [1.0; BLOCK];
        Lanes {
            live: [false; BLOCK],
            // unit lengths and identity orientations in unused lanes
            r: [O, Z, Z],
            r0: [O, Z, Z],
            r0_mag: O,
            q1: [O, Z, Z, Z],
            q2: [O, Z, Z, Z],
            s: O,
            r_mag: O,
            rinv: O,
            fr: Z,
            f_rot: [Z; 3],
            sdir: [Z; 3],
            tdir: [Z; 3],
            mq: [O, Z, Z, Z],
            q21: [O, Z, Z, Z],
            t: O,
            c_gamma: O,
            c_psi: O,
            c_theta: O,
            gamma: Z,
            acos_psi: Z,
            theta: Z,
            fs: [Z; 3],
            ts: [Z; 3],
            tb: [Z; 3],
            tt: [Z; 3],
            f_t: [Z; 3],
            m_t: [Z; 3],
            m_n: Z,
            out: Outputs::ZERO,
        }
    }
}

/// One block of [`update_bonds`] (at most [`BLOCK`] bonds, the first of
/// index `first`).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn update_block<S: BondSink + ?Sized>(
    blk: &mut [Bond],
    sts: &mut [BpmState],
    first: usize,
    src: Source<'_>,
    sink: &mut S,
    law: &BondLaw,
    p: Ends<'_>,
    dt: f64,
    l: &mut Lanes,
) -> usize {
    // 1. prepare and gather
    for (k, (b, st)) in blk.iter_mut().zip(sts.iter_mut()).enumerate() {
        b.broke_now = false;
        l.live[k] = b.intact;
        if !b.intact {
            continue;
        }
        let r = prepare(b, st, src, p, dt);
        put(&mut l.r, k, r);
        put(&mut l.r0, k, st.r0);
        l.r0_mag[k] = st.r0_mag;
        put(&mut l.q1, k, st.q_i);
        put(&mut l.q2, k, st.q_j);
        l.s[k] = b.stiffness_scale;
    }
    for k in blk.len()..BLOCK {
        l.live[k] = false;
    }
    // 2. geometry up to the acos arguments
    geometry(l, law);
    // 3. the acos, lane by lane (library calls), live bonds only
    for k in 0..BLOCK {
        if l.live[k] {
            l.gamma[k] = acos_limit(l.c_gamma[k]);
            l.acos_psi[k] = acos_limit(l.c_psi[k]);
            l.theta[k] = acos_limit(l.c_theta[k]);
        }
    }
    // 4. shear, bending and twist in sphere 2's frame
    shear_bend_twist(l, law);
    // 5. stored values and outputs in the lab frame
    lab_frame(l);
    // 6. the failure rule, and emit
    write_back(blk, first, sink, &l.out, |k, b| {
        b.f_n = -l.fr[k];
        b.f_t = at(&l.f_t, k);
        b.m_t = at(&l.m_t, k);
        b.m_n = l.m_n[k];
        law.fails(b)
    })
}

/// Step 2 of [`update_block`]: per lane, the geometry up to the three
/// `acos` arguments (normal force, shear direction, the frame `m` and the
/// relative rotation `q21`).
#[inline(always)]
fn geometry(l: &mut Lanes, law: &BondLaw) {
    for k in 0..BLOCK {
        let (r, r0, q1, q2) = (at(&l.r, k), at(&l.r0, k), at(&l.q1, k), at(&l.q2, k));
        let r0_mag = l.r0_mag[k];
        let kr = law.k_n * l.s[k];
        let r_mag = vec3::norm(r);
        let rinv = 1.0 / r_mag;
        // normal force, in sphere 2's frame
        let q2inv = qconj(q2);
        let rb = qrot(q2inv, r);
        let fr = kr * (r_mag - r0_mag);
        put(&mut l.f_rot, k, vec3::scale(rb, fr * rinv));
        // shear from the bond's rotation relative to sphere 2
        l.c_gamma[k] = vec3::dot(r0, rb) * rinv / r0_mag;
        put(
            &mut l.sdir,
            k,
            unit_or_zero(vec3::cross(rb, vec3::cross(rb, r0))),
        );
        put(&mut l.tdir, k, unit_or_zero(vec3::cross(r0, rb)));
        let mq = frame_m(rb, r_mag, rinv);
        // relative rotation of sphere 1 against sphere 2, in frame m
        let q21 = qmul(qmul(qconj(mq), qmul(q2inv, q1)), mq);
        let t = (q21[0] * q21[0] + q21[3] * q21[3]).sqrt();
        l.c_psi[k] = q21[0] / t;
        l.c_theta[k] = q21[0] * q21[0] - q21[1] * q21[1] - q21[2] * q21[2] + q21[3] * q21[3];
        put(&mut l.mq, k, mq);
        put(&mut l.q21, k, q21);
        l.t[k] = t;
        l.r_mag[k] = r_mag;
        l.rinv[k] = rinv;
        l.fr[k] = fr;
    }
}

/// Step 4 of [`update_block`]: per lane, shear, bending and twist in
/// sphere 2's frame.
#[inline(always)]
fn shear_bend_twist(l: &mut Lanes, law: &BondLaw) {
    for k in 0..BLOCK {
        let s = l.s[k];
        let (ks, kt, kb) = (law.k_t * s, law.k_twist * s, law.k_bend * s);
        let (r_mag, gamma, theta) = (l.r_mag[k], l.gamma[k], l.theta[k]);
        let (mq, q21) = (at(&l.mq, k), at(&l.q21, k));
        let mut fs = vec3::scale(at(&l.sdir, k), ks * r_mag * gamma);
        let mut ts = vec3::scale(at(&l.tdir, k), 0.5 * r_mag * ks * r_mag * gamma);
        let psi = if l.t[k] != 0.0 {
            2.0 * l.acos_psi[k]
        } else {
            0.0
        };
        let [tb, tt, fsb, tsb] = bend_twist(q21, mq, psi, theta, [ks, kt, kb], r_mag);
        fs = vec3::add(fs, fsb);
        ts = vec3::add(ts, tsb);
        put(&mut l.fs, k, fs);
        put(&mut l.ts, k, ts);
        put(&mut l.tb, k, tb);
        put(&mut l.tt, k, tt);
    }
}

/// The frame `m` that takes z onto `r_b` (Wang & Mora 2009), for
/// `r_mag = |r_b|` and `rinv = 1 / r_mag`.
#[inline(always)]
fn frame_m(rb: V3, r_mag: f64, rinv: f64) -> Quat {
    let sq = std::f64::consts::SQRT_2 * 0.5;
    let mut mq = [sq * ((r_mag + rb[2]).max(0.0) * rinv).sqrt(), 0.0, 0.0, 0.0];
    let rxy = (rb[0] * rb[0] + rb[1] * rb[1]).sqrt();
    if rxy != 0.0 {
        let m = -sq / rxy * ((r_mag - rb[2]).max(0.0) * rinv).sqrt();
        mq[1] = m * rb[1];
        mq[2] = -m * rb[0];
    }
    mq
}

/// From the relative rotation `q21` in frame `mq`, its twist angle `psi`
/// (before its sign) and its bending angle `theta`, with the shear, twist
/// and bending stiffnesses `[ks, kt, kb]`: the bending and twisting moments
/// and the bending's shear force and moment, in sphere 2's frame.
#[inline(always)]
fn bend_twist(q21: Quat, mq: Quat, psi: f64, theta: f64, k: [f64; 3], r_mag: f64) -> [V3; 4] {
    let [ks, kt, kb] = k;
    let mut psi = psi;
    if q21[3] < 0.0 {
        psi = -psi;
    }
    if q21[3] == 0.0 {
        psi = 0.0;
    }
    let out_plane = q21[0] * q21[0] + q21[3] * q21[3];
    let in_plane = q21[1] * q21[1] + q21[2] * q21[2];
    let (cos_phi, sin_phi) = if in_plane == 0.0 {
        (0.0, 0.0)
    } else if out_plane == 0.0 {
        (q21[2] / in_plane.sqrt(), -q21[1] / in_plane.sqrt())
    } else {
        let d = (out_plane * in_plane).sqrt();
        (
            (q21[1] * q21[3] + q21[0] * q21[2]) / d,
            (q21[2] * q21[3] - q21[0] * q21[1]) / d,
        )
    };
    let tb = qrot(mq, [-kb * theta * sin_phi, kb * theta * cos_phi, 0.0]);
    let tt = qrot(mq, [0.0, 0.0, kt * psi]);
    let fsp = [
        -0.5 * ks * r_mag * theta * cos_phi,
        -0.5 * ks * r_mag * theta * sin_phi,
        0.0,
    ];
    let tsp = [
        0.25 * ks * r_mag * r_mag * theta * sin_phi,
        -0.25 * ks * r_mag * r_mag * theta * cos_phi,
        0.0,
    ];
    [tb, tt, qrot(mq, fsp), qrot(mq, tsp)]
}

/// Step 5 of [`update_block`]: per lane, the stored values and the outputs
/// in the lab frame.
#[inline(always)]
fn lab_frame(l: &mut Lanes) {
    for k in 0..BLOCK {
        let q2 = at(&l.q2, k);
        let (fs, ts, tb, tt) = (at(&l.fs, k), at(&l.ts, k), at(&l.tb, k), at(&l.tt, k));
        put(&mut l.f_t, k, qrot(q2, fs));
        put(&mut l.m_t, k, qrot(q2, tb));
        l.m_n[k] = vec3::norm(tt);
        let tbt = vec3::add(tt, tb);
        put(&mut l.out.f_j, k, qrot(q2, vec3::add(at(&l.f_rot, k), fs)));
        put(&mut l.out.t_i, k, qrot(q2, vec3::sub(ts, tbt)));
        put(&mut l.out.t_j, k, qrot(q2, vec3::add(ts, tbt)));
    }
}

#[cfg(test)]
mod tests;
