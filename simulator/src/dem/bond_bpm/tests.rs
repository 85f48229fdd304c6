use super::*;
use crate::dem::bond::{BondKinematics, BondParams, BreakCriterion};
use crate::dem::bond_lanes::{xorshift, BondOut};
use crate::dem::particles::Particles;

fn bits(v: V3) -> [u64; 3] {
    v.map(f64::to_bits)
}

/// The bond-by-bond form of the forces for a bond with the current
/// vector `r`, reference `r0` (length `r0_mag`) and orientations `q1`,
/// `q2` of its spheres: the reference the blocks must match bit for bit.
fn reference(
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
    let mq = frame_m(rb, r_mag, rinv);
    // relative rotation of sphere 1 against sphere 2, in frame m
    let q21 = qmul(qmul(qconj(mq), qmul(q2inv, q1)), mq);
    let t = (q21[0] * q21[0] + q21[3] * q21[3]).sqrt();
    let psi = if t != 0.0 {
        2.0 * acos_limit(q21[0] / t)
    } else {
        0.0
    };
    let theta = acos_limit(q21[0] * q21[0] - q21[1] * q21[1] - q21[2] * q21[2] + q21[3] * q21[3]);
    let [tb, tt, fsb, tsb] = bend_twist(q21, mq, psi, theta, [ks, kt, kb], r_mag);
    fs = vec3::add(fs, fsb);
    ts = vec3::add(ts, tsb);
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

/// The serial path (one orientation per sphere, read by the shared
/// bonds) against every bond integrating its own copies: the same bits
/// for the states and the outputs, step by step, through breakage, a
/// stretch on the per-bond path (as the split runs it) and bonds
/// evaluated for the first time after their spheres have turned.
#[test]
fn sphere_orientations_give_the_per_bond_copies_bits() {
    let mut u = xorshift(0x9e37_79b9_7f4a_7c15);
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

/// The blocks against the bond-by-bond reference, bit for bit, on
/// turned orientations, for full and partial blocks, broken bonds and
/// bonds that break now.
#[test]
fn blocks_match_the_bond_by_bond_reference_bitwise() {
    let mut u = xorshift(0x2545_f491_4f6c_dd1d);
    let mut p = Particles::default();
    for _ in 0..30 {
        p.push([1e-3 * u(), 1e-3 * u(), 1e-3 * u()], 2e-4, 1500.0)
            .unwrap();
    }
    for k in 0..p.len() {
        p.omega[k] = [2e3 * u(), 2e3 * u(), 2e3 * u()];
    }
    let law = BondLaw::new(&BondParams {
        kinematics: BondKinematics::LammpsTotal,
        criterion: BreakCriterion::Summed,
        ..BondParams::default()
    });
    let dt = 1e-5;
    let mut bonds = Vec::new();
    let mut sts = Vec::new();
    for k in 0..37u32 {
        let (i, j) = (k % 30, (k * 7 + 3) % 30);
        let (i, j) = if i == j { (i, (j + 1) % 30) } else { (i, j) };
        let mut b = Bond::new(i, j, [1.0, 0.0, 0.0]);
        b.stiffness_scale = 1.0 + 0.3 * u();
        b.strength_scale = if k % 5 == 0 { 1e-3 } else { 1e3 };
        b.intact = k % 11 != 4;
        bonds.push(b);
        // a reference vector off the current one, turned orientations
        let r = vec3::sub(p.pos[i as usize], p.pos[j as usize]);
        let r0 = vec3::add(r, [1e-5 * u(), 1e-5 * u(), 1e-5 * u()]);
        let q = |u: &mut dyn FnMut() -> f64| qnormalize([1.0, 0.1 * u(), 0.1 * u(), 0.1 * u()]);
        sts.push(BpmState {
            r0,
            r0_mag: vec3::norm(r0),
            set: true,
            shared: false,
            q_i: q(&mut u),
            q_j: q(&mut u),
        });
    }
    let (mut a, mut sa) = (bonds.clone(), sts.clone());
    let mut out = vec![BondOut::default(); a.len()];
    let broke = update_bonds(
        &mut a,
        &mut sa,
        Source::Copies,
        &mut out[..],
        &law,
        Ends::of(&p),
        dt,
    );
    let mut broke_ref = 0;
    for k in 0..bonds.len() {
        let (b, st) = (&mut bonds[k], &mut sts[k]);
        b.broke_now = false;
        let o = if b.intact {
            let r = prepare(b, st, Source::Copies, Ends::of(&p), dt);
            reference(b, &law, r, st.r0, st.r0_mag, st.q_i, st.q_j)
        } else {
            None
        };
        broke_ref += b.broke_now as usize;
        assert_eq!(sa[k], *st, "bond {k}");
        a[k].assert_same_bits(b, k);
        assert_eq!(out[k].live, o.is_some(), "bond {k}");
        if let Some((f_j, t_i, t_j)) = o {
            assert_eq!(bits(out[k].f_j), bits(f_j), "bond {k}");
            assert_eq!(bits(out[k].t_i), bits(t_i), "bond {k}");
            assert_eq!(bits(out[k].t_j), bits(t_j), "bond {k}");
        }
    }
    assert_eq!(broke, broke_ref);
    assert!(broke > 0, "the test must exercise breakage");
}
