//! The total-deformation bond kinematics of LAMMPS `bond_style
//! bpm/rotational` (Wang 2009; Mora & Wang 2009; LAMMPS
//! `BondBPMRotational::elastic_forces`), as an option of the bond law for
//! the LAMMPS peer preset ([`super::bond::BondKinematics::LammpsTotal`]).
//!
//! Each bond keeps its reference vector `r0 = x_1 - x_2` (sphere 1 = the
//! bond's `i`, sphere 2 = its `j`) from its first evaluation, and its own
//! copies `q_1`, `q_2` of the two spheres' orientations, integrated every
//! step from the half-step angular velocities as LAMMPS's `fix
//! nve/bpm/sphere` does (`MathExtra::richardson_sphere`, step `dt/2`); all
//! start at the identity. With `r = x_1 - x_2`, `r_b = q_2^* r q_2` (the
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
//! **State.** The reference vector and the two orientations live in a side
//! table of `BpmState`, one per bond, that only this kinematics allocates
//! and touches (`System` keeps it next to its bonds, empty for the default
//! incremental law, whose [`Bond`] then stays small).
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
/// `dt/2`, from the identity at the table's creation), for the serial
/// path of [`super::bond::BondKinematics::LammpsTotal`] (LAMMPS integrates
/// one quaternion per atom in the same way).
///
/// The two-thread split does not advance it: it integrates the bonds'
/// copies. It then marks the table stale ([`Orientations::invalidate`]);
/// the next serial evaluation takes every sphere's entry back from the
/// copies of an intact shared bond of it. An entry of a sphere without one
/// is read by no bond again, except by a bond first evaluated later, which
/// is shared only if the entry is exactly the identity, where its own copy
/// would start too.
#[derive(Debug, Clone, Default)]
pub(crate) struct Orientations {
    q: Vec<Quat>,
    /// Whether `q` holds the current orientations (false after a split).
    current: bool,
    /// Whether bonds may be evaluated for the first time in the next
    /// evaluation (the bond table grew or the table was created).
    pending: bool,
}

impl Orientations {
    /// Marks the table stale (the split integrates the bonds' copies) and
    /// notes that new bonds may follow.
    pub(crate) fn invalidate(&mut self) {
        self.current = false;
        self.pending = true;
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

/// Advances `b` (with its state `st`) by one step in the total formulation
/// and returns its output (force on j, torques on i and j), or breaks it
/// (sets `intact = false`, `broke_now = true`) and returns `None`. The bond
/// integrates its own copies of its spheres' orientations (the path of the
/// two-thread split, and of bonds that are not `shared`).
pub(crate) fn update(
    b: &mut Bond,
    st: &mut BpmState,
    law: &BondLaw,
    p: super::bond::Ends<'_>,
    dt: f64,
) -> Option<(V3, V3, V3)> {
    let (i1, i2) = (b.i as usize, b.j as usize);
    let r = vec3::sub(p.pos[i1], p.pos[i2]);
    if !st.set {
        st.r0 = r;
        st.r0_mag = vec3::norm(r);
        st.set = true;
    }
    st.q_i = richardson(st.q_i, p.omega[i1], 0.5 * dt);
    st.q_j = richardson(st.q_j, p.omega[i2], 0.5 * dt);
    evaluate(b, law, r, st.r0, st.r0_mag, st.q_i, st.q_j)
}

/// Advances every sphere's entry of `o` by one step (its spin from `omega`)
/// after [`Orientations::sync`]; returns, while new bonds may be evaluated,
/// which entries were exactly the identity before the step.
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
    for (q, &w) in o.q.iter_mut().zip(omega) {
        *q = richardson(*q, w, dtq);
    }
    was_identity
}

/// [`update`] on the serial path, after [`advance`]: a `shared` bond reads
/// its spheres' orientations from `o` (and stores them as its copies);
/// `was_identity` is what [`advance`] returned (for bonds evaluated for the
/// first time).
pub(crate) fn update_shared(
    b: &mut Bond,
    st: &mut BpmState,
    o: &Orientations,
    was_identity: Option<&[bool]>,
    law: &BondLaw,
    p: super::bond::Ends<'_>,
    dt: f64,
) -> Option<(V3, V3, V3)> {
    let (i1, i2) = (b.i as usize, b.j as usize);
    if !st.set {
        st.shared = was_identity.is_some_and(|w| w[i1] && w[i2]);
    }
    if !st.shared {
        return update(b, st, law, p, dt);
    }
    let r = vec3::sub(p.pos[i1], p.pos[i2]);
    if !st.set {
        st.r0 = r;
        st.r0_mag = vec3::norm(r);
        st.set = true;
    }
    st.q_i = o.q[i1];
    st.q_j = o.q[i2];
    evaluate(b, law, r, st.r0, st.r0_mag, st.q_i, st.q_j)
}

/// The forces of the module docs for a bond with the current vector `r`,
/// reference `r0` (length `r0_mag`) and orientations `q1`, `q2` of its
/// spheres.
#[inline(always)]
fn evaluate(
    b: &mut Bond,
    law: &BondLaw,
    r: V3,
    r0: V3,
    r0_mag: f64,
    q1: Quat,
    q2: Quat,
) -> Option<(V3, V3, V3)> {
    let s = b.stiffness_scale;
    let (kr, ks, kt, kb) = (law.k_n * s, law.k_t * s, law.k_twist * s, law.k_bend * s);
    let r_mag = vec3::norm(r);
    let rinv = 1.0 / r_mag;
    // normal force, in sphere 2's frame
    let q2inv = qconj(q2);
    let rb = qrot(q2inv, r);
    let fr = kr * (r_mag - r0_mag);
    let f_rot = vec3::scale(rb, fr * rinv);
    // shear from the bond's rotation relative to sphere 2
    let gamma = acos_limit(vec3::dot(r0, rb) * rinv / r0_mag);
    let sdir = unit_or_zero(vec3::cross(rb, vec3::cross(rb, r0)));
    let mut fs = vec3::scale(sdir, ks * r_mag * gamma);
    let tdir = unit_or_zero(vec3::cross(r0, rb));
    let mut ts = vec3::scale(tdir, 0.5 * r_mag * ks * r_mag * gamma);
    // the frame m that takes z onto r_b (Wang & Mora 2009)
    let sq = std::f64::consts::SQRT_2 * 0.5;
    let mut mq = [sq * ((r_mag + rb[2]).max(0.0) * rinv).sqrt(), 0.0, 0.0, 0.0];
    let rxy = (rb[0] * rb[0] + rb[1] * rb[1]).sqrt();
    if rxy != 0.0 {
        let m = -sq / rxy * ((r_mag - rb[2]).max(0.0) * rinv).sqrt();
        mq[1] = m * rb[1];
        mq[2] = -m * rb[0];
    }
    // relative rotation of sphere 1 against sphere 2, in frame m
    let q21 = qmul(qmul(qconj(mq), qmul(q2inv, q1)), mq);
    let t = (q21[0] * q21[0] + q21[3] * q21[3]).sqrt();
    let mut psi = if t != 0.0 {
        2.0 * acos_limit(q21[0] / t)
    } else {
        0.0
    };
    if q21[3] < 0.0 {
        psi = -psi;
    }
    if q21[3] == 0.0 {
        psi = 0.0;
    }
    let theta = acos_limit(q21[0] * q21[0] - q21[1] * q21[1] - q21[2] * q21[2] + q21[3] * q21[3]);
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
    fs = vec3::add(fs, qrot(mq, fsp));
    ts = vec3::add(ts, qrot(mq, tsp));
    // stored values (lab frame) for output and the failure rule
    b.f_n = -fr;
    b.f_t = qrot(q2, fs);
    b.m_t = qrot(q2, tb);
    b.m_n = vec3::norm(tt);
    if law.fails(b) {
        b.intact = false;
        b.broke_now = true;
        return None;
    }
    let tbt = vec3::add(tt, tb);
    Some((
        qrot(q2, vec3::add(f_rot, fs)),
        qrot(q2, vec3::sub(ts, tbt)),
        qrot(q2, vec3::add(ts, tbt)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::bond::{
        update_bonds_total, BondKinematics, BondOut, BondParams, BreakCriterion, Ends,
    };
    use crate::dem::particles::Particles;

    fn bits(v: V3) -> [u64; 3] {
        v.map(f64::to_bits)
    }

    /// The serial path (one orientation per sphere, read by the shared
    /// bonds) against every bond integrating its own copies: the same bits
    /// for the states and the outputs, step by step, through breakage, a
    /// stretch on the per-bond path (as the split runs it) and bonds
    /// evaluated for the first time after their spheres have turned.
    #[test]
    fn sphere_orientations_give_the_per_bond_copies_bits() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut u = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particles::default();
        for _ in 0..24 {
            p.push([1e-3 * u(), 1e-3 * u(), 1e-3 * u()], 2e-4, 1500.0)
                .unwrap();
        }
        let bond = |k: u32, p: &Particles| {
            let (i, j) = (k % 24, (k * 5 + 7) % 24);
            let (i, j) = if i == j { (i, (j + 1) % 24) } else { (i, j) };
            let d = vec3::sub(p.pos[j as usize], p.pos[i as usize]);
            let mut b = Bond::new(i, j, vec3::scale(d, 1.0 / vec3::norm(d)));
            // a third weak enough to break at different steps
            b.strength_scale = if k % 3 == 0 {
                2e-3 * (k + 1) as f64
            } else {
                1e3
            };
            b.intact = k % 13 != 6;
            b
        };
        let law = BondLaw::new(&BondParams {
            kinematics: BondKinematics::LammpsTotal,
            criterion: BreakCriterion::SummedPeerDeck,
            ..BondParams::default()
        });
        let dt = 1e-6;
        let mut shared: Vec<Bond> = (0..30).map(|k| bond(k, &p)).collect();
        let mut own = shared.clone();
        let (mut st_s, mut st_o) = (vec![BpmState::default(); 30], vec![BpmState::default(); 30]);
        let mut orient = Orientations::default();
        let mut broke_any = 0;
        for step in 0..400 {
            if step == 150 {
                // bonds whose spheres have turned: not shared, own copies
                for k in 30..40 {
                    shared.push(bond(k, &p));
                    own.push(bond(k, &p));
                }
                st_s.resize(40, BpmState::default());
                st_o.resize(40, BpmState::default());
                orient.expect_new_bonds();
            }
            if step == 250 {
                orient.invalidate();
            }
            let split = (250..260).contains(&step);
            for k in 0..p.len() {
                p.omega[k] = vec3::add(p.omega[k], [50.0 * u(), 50.0 * u(), 50.0 * u()]);
                p.vel[k] = [0.01 * u(), 0.01 * u(), 0.01 * u()];
                let v = p.vel[k];
                vec3::axpy(&mut p.pos[k], dt, v);
            }
            let mut out_s = vec![BondOut::default(); shared.len()];
            let mut out_o = vec![BondOut::default(); own.len()];
            let o = (!split).then_some(&mut orient);
            let bs = update_bonds_total(
                &mut shared,
                &mut st_s,
                o,
                &mut out_s[..],
                &law,
                Ends::of(&p),
                dt,
            );
            let bo = update_bonds_total(
                &mut own,
                &mut st_o,
                None,
                &mut out_o[..],
                &law,
                Ends::of(&p),
                dt,
            );
            assert_eq!(bs, bo, "step {step}");
            broke_any += bs;
            // the same states but for the flag (the per-bond path sets none)
            for (k, (a, b)) in st_s.iter().zip(&st_o).enumerate() {
                let unshared = BpmState {
                    shared: false,
                    ..*a
                };
                assert_eq!(unshared, *b, "step {step} bond {k}");
            }
            for (k, (a, b)) in out_s.iter().zip(&out_o).enumerate() {
                assert_eq!(a.live, b.live, "step {step} bond {k}");
                if a.live {
                    assert_eq!(bits(a.f_j), bits(b.f_j), "step {step} bond {k}");
                    assert_eq!(bits(a.t_i), bits(b.t_i), "step {step} bond {k}");
                    assert_eq!(bits(a.t_j), bits(b.t_j), "step {step} bond {k}");
                }
            }
        }
        assert!(
            broke_any > 3,
            "the test must exercise breakage: {broke_any}"
        );
        let late_shared = st_s[30..].iter().filter(|s| s.shared).count();
        assert_eq!(
            late_shared, 0,
            "late bonds on turned spheres keep own copies"
        );
        assert!(st_s[..30].iter().filter(|s| s.shared).count() > 20);
    }
}
