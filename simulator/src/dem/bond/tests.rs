use super::*;
use crate::dem::bond_lanes::xorshift;
use crate::dem::particles::Particles;

/// The bond-by-bond form of the update (each bond computes its own
/// geometry): the reference the blocks must match bit for bit. Returns
/// the output, `None` when the bond is or becomes broken.
fn reference_update(b: &mut Bond, law: &BondLaw, p: &Particles, dt: f64) -> Option<BondOut> {
    b.broke_now = false;
    if !b.intact {
        return None;
    }
    let (i, j) = (b.i as usize, b.j as usize);
    let d = vec3::sub(p.pos[j], p.pos[i]);
    let dist = vec3::norm(d);
    let n = vec3::scale(d, 1.0 / dist);
    let li = dist * b.frac_i;
    let lj = dist - li;
    let (wi, wj) = (p.omega[i], p.omega[j]);
    let tilt = vec3::Rotation::between(b.n_prev, n);
    let twist = vec3::Cayley::about(n, 0.5 * vec3::dot(vec3::add(wi, wj), n) * dt);
    let ft = twist.apply(tilt.apply(b.f_t));
    let mt = twist.apply(tilt.apply(b.m_t));
    let ft = vec3::sub(ft, vec3::scale(n, vec3::dot(ft, n)));
    let mt = vec3::sub(mt, vec3::scale(n, vec3::dot(mt, n)));
    b.n_prev = n;
    let vci = vec3::add(p.vel[i], vec3::cross(wi, vec3::scale(n, li)));
    let vcj = vec3::add(p.vel[j], vec3::cross(wj, vec3::scale(n, -lj)));
    let v = vec3::sub(vcj, vci);
    let v_n = vec3::dot(v, n);
    let v_t = vec3::sub(v, vec3::scale(n, v_n));
    let w = vec3::sub(wj, wi);
    let w_n = vec3::dot(w, n);
    let w_t = vec3::sub(w, vec3::scale(n, w_n));
    let s = b.stiffness_scale;
    b.f_n -= law.k_n * s * v_n * dt;
    b.f_t = vec3::sub(ft, vec3::scale(v_t, law.k_t * s * dt));
    b.m_n -= law.k_twist * s * w_n * dt;
    b.m_t = vec3::sub(mt, vec3::scale(w_t, law.k_bend * s * dt));
    if law.fails(b) || dist > f64::from(b.break_distance) {
        b.intact = false;
        b.broke_now = true;
        return None;
    }
    let mut f = vec3::add(vec3::scale(n, b.f_n), b.f_t);
    let mut m = vec3::add(vec3::scale(n, b.m_n), b.m_t);
    if law.damping_ratio > 0.0 {
        let ends = [p.mass[i], p.mass[j], p.inertia[i], p.inertia[j]];
        (f, m) = block::damped(law, s, ends, n, (v_n, v_t), (w_n, w_t), (f, m));
    }
    let nxf = vec3::cross(n, f);
    Some(BondOut {
        f_j: f,
        t_j: vec3::sub(m, vec3::scale(nxf, lj)),
        t_i: vec3::sub(vec3::scale(m, -1.0), vec3::scale(nxf, li)),
        live: true,
    })
}

/// The hot loop streams the bonds: the LAMMPS kinematics' state lives
/// in its side table (`bond_bpm::BpmState`), not in every bond (216
/// bytes with it, measured 8 % slower at R = 0.5).
#[test]
fn a_bond_stays_within_two_cache_lines() {
    assert!(
        std::mem::size_of::<Bond>() <= 128,
        "{}",
        std::mem::size_of::<Bond>()
    );
}

fn bits(v: V3) -> [u64; 3] {
    v.map(f64::to_bits)
}

#[test]
fn block_update_matches_the_bond_by_bond_reference_bitwise() {
    let mut u = xorshift(0x2545_f491_4f6c_dd1d);
    let mut p = Particles::default();
    for _ in 0..30 {
        p.push(
            [1e-3 * u(), 1e-3 * u(), 1e-3 * u()],
            2e-4 * (1.0 + 0.2 * u()),
            1500.0,
        )
        .unwrap();
    }
    for k in 0..p.len() {
        // fast enough that each step's increments are comparable to the
        // stored loads, so that any change in their rounding shows
        p.vel[k] = [u(), u(), u()];
        p.omega[k] = [500.0 * u(), 500.0 * u(), 500.0 * u()];
    }
    // 37 bonds: full blocks and a partial one; some already broken,
    // some weak enough to break now
    let mut bonds = Vec::new();
    for k in 0..37u32 {
        let (i, j) = (k % 30, (k * 7 + 3) % 30);
        let (i, j) = if i == j { (i, (j + 1) % 30) } else { (i, j) };
        let d = vec3::sub(p.pos[j as usize], p.pos[i as usize]);
        let n = vec3::scale(d, 1.0 / vec3::norm(d));
        let n_prev = vec3::add(n, [0.05 * u(), 0.05 * u(), 0.05 * u()]);
        let mut b = Bond::with_radii(
            i,
            j,
            vec3::scale(n_prev, 1.0 / vec3::norm(n_prev)),
            p.radius[i as usize],
            p.radius[j as usize],
        );
        b.f_n = 0.5 * u();
        b.f_t = [0.1 * u(), 0.1 * u(), 0.1 * u()];
        b.m_n = 1e-5 * u();
        b.m_t = [1e-5 * u(), 1e-5 * u(), 1e-5 * u()];
        b.stiffness_scale = 1.0 + 0.3 * u();
        b.strength_scale = if k % 5 == 0 { 1e-3 } else { 1.0 + 0.3 * u() };
        b.intact = k % 11 != 4;
        // the separation rule: some bonds already beyond their limit,
        // some just inside it
        if k % 7 == 2 {
            b.break_distance = (0.999 * vec3::norm(d)) as f32;
        } else if k % 7 == 5 {
            b.break_distance = (1.001 * vec3::norm(d)) as f32;
        }
        bonds.push(b);
    }
    let mut broke_any = 0;
    for criterion in [
        BreakCriterion::Separate,
        BreakCriterion::Summed,
        BreakCriterion::SummedPeerDeck,
    ] {
        for damping_ratio in [0.0, 0.3] {
            let law = BondLaw::new(&BondParams {
                criterion,
                damping_ratio,
                ..BondParams::default()
            });
            let dt = 1e-5;
            let mut a = bonds.clone();
            let mut out = vec![BondOut::default(); a.len()];
            let broke = update_bonds(&mut a, &mut out[..], &law, Ends::of(&p), dt);
            let mut r = bonds.clone();
            let mut broke_ref = 0;
            for (k, b) in r.iter_mut().enumerate() {
                let o = reference_update(b, &law, &p, dt);
                broke_ref += b.broke_now as usize;
                a[k].assert_same_bits(b, k);
                assert_eq!(out[k].live, o.is_some(), "bond {k}");
                if let Some(o) = o {
                    assert_eq!(bits(out[k].f_j), bits(o.f_j), "bond {k}");
                    assert_eq!(bits(out[k].t_i), bits(o.t_i), "bond {k}");
                    assert_eq!(bits(out[k].t_j), bits(o.t_j), "bond {k}");
                }
            }
            assert_eq!(broke, broke_ref);
            broke_any += broke;
        }
    }
    assert!(broke_any > 0, "the test must exercise breakage");
}
