//! Verification of the Hertz-Mindlin contact laws against analytic results.

use fertibond::dem::material::{effective_shear, effective_youngs};
use fertibond::dem::{
    BondLaw, BondParams, EngineParams, HertzMindlin, InteractionCoefficients, Material, Particles,
    System, TangentialDamping, Wall,
};

/// Hertz force against the analytic law (the issue asks for 1 %).
const HERTZ_TOL: f64 = 0.01;
/// Restitution reproduced in an impact (the issue asks for 3 %).
const RESTITUTION_TOL: f64 = 0.03;

fn law(e: f64, mu: f64) -> HertzMindlin {
    let m = Material::PELLET;
    let c = InteractionCoefficients {
        restitution: e,
        friction: mu,
        rolling_friction: 0.0,
    };
    HertzMindlin::new(
        effective_youngs(&m, Some(&m)),
        effective_shear(&m, Some(&m)),
        &c,
        TangentialDamping::Edem,
    )
}

fn params(pair: HertzMindlin, dt: f64) -> EngineParams {
    EngineParams {
        dt,
        pair_law: pair,
        hertz_between_bonded: true,
        skin: 1e-4,
        max_speed: 100.0,
        parallel: false,
    }
}

fn two_spheres(r: f64, gap: f64) -> Particles {
    let mut p = Particles::default();
    p.push([0.0, 0.0, 0.0], r, 1000.0).unwrap();
    p.push([2.0 * r + gap, 0.0, 0.0], r, 1000.0).unwrap();
    p
}

#[test]
fn hertz_two_sphere_force_matches_analytic_law() {
    let r = 0.5e-3;
    let hm = law(0.5, 0.5);
    for &delta in &[1e-7, 1e-6, 1e-5, 5e-5] {
        let p = two_spheres(r, -delta);
        let sys = System::new(
            p,
            vec![],
            BondLaw::new(&BondParams::default()),
            vec![],
            params(hm, 1e-8),
        )
        .unwrap();
        let r_star = r / 2.0;
        let analytic = 4.0 / 3.0 * hm.e_star * r_star.sqrt() * delta.powf(1.5);
        let f = sys.particles.force[1][0];
        assert!(
            ((f - analytic) / analytic).abs() < HERTZ_TOL,
            "delta {delta}: force {f} N, Hertz {analytic} N"
        );
        // equal and opposite
        assert_eq!(sys.particles.force[0][0], -f);
    }
}

fn impact_restitution(e: f64) -> f64 {
    let r = 0.5e-3;
    let hm = law(e, 0.5);
    let mut p = two_spheres(r, 1e-6);
    let v0 = 0.1;
    p.vel[0] = [v0, 0.0, 0.0];
    p.vel[1] = [-v0, 0.0, 0.0];
    let mut sys = System::new(
        p,
        vec![],
        BondLaw::new(&BondParams::default()),
        vec![],
        params(hm, 2e-9),
    )
    .unwrap();
    let mut touched = false;
    for _ in 0..200_000 {
        sys.step().unwrap();
        let t = sys.touching_pairs() > 0;
        if t {
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched, "the spheres never met");
    let rel = sys.particles.vel[1][0] - sys.particles.vel[0][0];
    rel / (2.0 * v0)
}

#[test]
fn head_on_impact_reproduces_restitution() {
    for &e in &[0.265, 0.5, 0.9] {
        let got = impact_restitution(e);
        assert!(
            ((got - e) / e).abs() < RESTITUTION_TOL,
            "restitution {e}: measured {got}"
        );
    }
}

#[test]
fn sphere_wall_impact_reproduces_restitution() {
    let r = 0.5e-3;
    let m = Material::PELLET;
    let e = InteractionCoefficients::PELLET_STEEL.restitution;
    let wl = HertzMindlin::new(
        effective_youngs(&m, Some(&Material::STEEL)),
        effective_shear(&m, Some(&Material::STEEL)),
        &InteractionCoefficients::PELLET_STEEL,
        TangentialDamping::Edem,
    );
    let mut p = Particles::default();
    p.push([0.0, 0.0, r + 1e-6], r, 1000.0).unwrap();
    p.vel[0] = [0.0, 0.0, -0.2];
    let wall = Wall::new([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], wl);
    let mut sys = System::new(
        p,
        vec![],
        BondLaw::new(&BondParams::default()),
        vec![wall],
        params(law(0.5, 0.5), 2e-9),
    )
    .unwrap();
    let mut touched = false;
    for _ in 0..200_000 {
        sys.step().unwrap();
        let z = sys.particles.pos[0][2];
        if z < r {
            touched = true;
        } else if touched {
            break;
        }
    }
    let got = sys.particles.vel[0][2] / 0.2;
    assert!(
        ((got - e) / e).abs() < RESTITUTION_TOL,
        "restitution {e}: measured {got}"
    );
}

#[test]
fn tangential_force_is_capped_by_coulomb_limit() {
    // Constant overlap, steady tangential slip: the tangential force grows
    // as S_t xi, then saturates at mu F_n exactly.
    let mu = 0.4;
    let hm = law(0.5, mu);
    let (delta, r_star, m_star): (f64, f64, f64) = (2e-6, 2.5e-4, 1e-7);
    let n = [1.0, 0.0, 0.0];
    let v = [0.0, 1e-2, 0.0];
    let dt = 1e-7;
    let mut xi = [0.0; 3];
    let a = (r_star * delta).sqrt();
    let s_t = 8.0 * hm.g_star * a;
    let f_n = 4.0 / 3.0 * hm.e_star * r_star.sqrt() * delta.powf(1.5);
    let mut saturated = false;
    for k in 1..=5000 {
        let c = hm.evaluate(delta, n, r_star, m_star, v, &mut xi, dt);
        let ft = c.force_on_j[1].hypot(c.force_on_j[2]);
        let damping = hm.damping_factor * (s_t * m_star).sqrt() * v[1];
        let spring = s_t * (k as f64) * v[1] * dt;
        assert!(
            ft <= mu * f_n * (1.0 + 1e-12),
            "step {k}: |F_t| {ft} above mu F_n {}",
            mu * f_n
        );
        if spring + damping < mu * f_n {
            assert!(
                ((ft - spring - damping) / ft).abs() < 1e-9,
                "step {k}: stick force {ft}, expected {}",
                spring + damping
            );
        } else {
            saturated = true;
            assert!(
                ((ft - mu * f_n) / (mu * f_n)).abs() < 1e-12,
                "step {k}: sliding force {ft}"
            );
        }
        assert!(c.force_on_j[1] < 0.0, "friction must oppose the slip");
    }
    assert!(saturated, "the test never reached sliding");
}

#[test]
fn epsd_rolling_torque_is_a_capped_spring() {
    // Constant overlap, steady relative spin across the normal: the rolling
    // torque grows as k_r theta with k_r = 2.25 S_n mu_r^2 R*^2, then holds
    // at mu_r R* F_n, opposing the spin of body i.
    let mut hm = law(0.5, 0.5);
    hm.rolling_friction = 0.1;
    let (delta, r_star, m_star): (f64, f64, f64) = (2e-6, 2.5e-4, 1e-7);
    let n = [1.0, 0.0, 0.0];
    let w = [0.0, 0.0, 50.0];
    let dt = 1e-7;
    let mut xi = [0.0; 3];
    let mut m_r = [0.0; 3];
    let mut saturated = false;
    for k in 1..=20_000 {
        let c = hm.evaluate(delta, n, r_star, m_star, [0.0; 3], &mut xi, dt);
        let (t, _) = hm.epsd_torque(&c, r_star, n, w, &mut m_r, dt);
        let k_r = 2.25 * c.normal_stiffness * 0.01 * r_star * r_star;
        let elastic = k_r * w[2] * dt * k as f64;
        let cap = 0.1 * r_star * c.normal_force;
        assert!(t[2] < 0.0, "the torque must oppose the spin");
        if elastic < cap {
            assert!(
                ((-t[2] - elastic) / elastic).abs() < 1e-9,
                "step {k}: {} vs {elastic}",
                -t[2]
            );
        } else {
            saturated = true;
            assert!(
                ((-t[2] - cap) / cap).abs() < 1e-12,
                "step {k}: {} vs cap {cap}",
                -t[2]
            );
        }
    }
    assert!(saturated, "never reached the rolling limit");
}
