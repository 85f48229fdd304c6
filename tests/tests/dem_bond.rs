//! Verification of the parallel bond: stiffness, failure at C and D,
//! bending of a bonded beam.

use fertibond::dem::material::{effective_shear, effective_youngs};
use fertibond::dem::{
    Bond, BondLaw, BondParams, BreakCriterion, EngineParams, HertzMindlin, InteractionCoefficients,
    Material, Particles, System, TangentialDamping,
};

/// Relative error allowed on a linear spring law (round-off only).
const LINEAR_TOL: f64 = 1e-9;
/// Relative error allowed where the bond frame turns by 1e-3 rad.
const SMALL_ROTATION_TOL: f64 = 1e-4;
/// Discrete beam deflection against its analytic solution.
const BEAM_TOL: f64 = 1e-3;

const R: f64 = 0.5e-3;
const HEAVY: f64 = 1e20;

fn engine(dt: f64) -> EngineParams {
    let m = Material::PELLET;
    let c = InteractionCoefficients::PELLET_PELLET;
    EngineParams {
        dt,
        pair_law: HertzMindlin::new(
            effective_youngs(&m, Some(&m)),
            effective_shear(&m, Some(&m)),
            &c,
            TangentialDamping::Edem,
        ),
        hertz_between_bonded: false,
        skin: 1e-4,
        max_speed: 100.0,
        parallel: false,
    }
}

/// Two heavy bonded spheres, touching along x.
fn pair(params: &BondParams, vel_j: [f64; 3], omega_i: [f64; 3], omega_j: [f64; 3]) -> System {
    let mut p = Particles::default();
    p.push([0.0, 0.0, 0.0], R, HEAVY).unwrap();
    p.push([2.0 * R, 0.0, 0.0], R, HEAVY).unwrap();
    p.vel[1] = vel_j;
    p.omega[0] = omega_i;
    p.omega[1] = omega_j;
    let b = Bond::new(0, 1, [1.0, 0.0, 0.0]);
    System::new(p, vec![b], BondLaw::new(params), vec![], engine(1e-7)).unwrap()
}

#[test]
fn axial_and_shear_stiffness_equal_s_times_a() {
    let bp = BondParams::default();
    let law = BondLaw::new(&bp);
    let area = std::f64::consts::PI * (0.3e-3f64).powi(2);
    assert!((law.k_n - 3.36e10 * area).abs() < 1e-9 * law.k_n);
    assert!((law.k_t - 2.24e10 * area).abs() < 1e-9 * law.k_t);
    // axial: pull j along x
    let v = 1e-3;
    let mut s = pair(&bp, [v, 0.0, 0.0], [0.0; 3], [0.0; 3]);
    s.run(1000).unwrap();
    let stretch = s.particles.pos[1][0] - 2.0 * R;
    let f = s.particles.force[1][0];
    let k = -f / stretch;
    eprintln!("axial stiffness {k} N/m, S_n A = {}", law.k_n);
    assert!(((k - law.k_n) / law.k_n).abs() < LINEAR_TOL);
    assert_eq!(s.particles.force[0][0], -f, "equal and opposite");
    // shear: move j along y by 1e-3 of the bond length
    let mut s = pair(&bp, [0.0, v, 0.0], [0.0; 3], [0.0; 3]);
    s.run(10_000).unwrap();
    let dy = s.particles.pos[1][1];
    let d = (s.particles.pos[1][0].powi(2) + dy * dy).sqrt();
    let n = [s.particles.pos[1][0] / d, dy / d, 0.0];
    let f = s.particles.force[1];
    let f_t = [
        f[0] - (f[0] * n[0] + f[1] * n[1]) * n[0],
        f[1] - (f[0] * n[0] + f[1] * n[1]) * n[1],
    ];
    let ft = f_t[0].hypot(f_t[1]);
    let k = ft / dy;
    eprintln!("shear stiffness {k} N/m, S_t A = {}", law.k_t);
    assert!(
        ((k - law.k_t) / law.k_t).abs() < SMALL_ROTATION_TOL,
        "shear stiffness {k}"
    );
}

#[test]
fn twisting_and_bending_stiffness() {
    let bp = BondParams::default();
    let law = BondLaw::new(&bp);
    // P&C: twisting uses S_t J, bending S_n I (the paper's Eq. 6 swaps them)
    let j = std::f64::consts::PI * (0.3e-3f64).powi(4) / 2.0;
    assert!((law.k_twist - 2.24e10 * j).abs() < 1e-12 * law.k_twist);
    assert!((law.k_bend - 3.36e10 * j / 2.0).abs() < 1e-12 * law.k_bend);
    let w = 1.0;
    // twist: spin the spheres in opposite senses about the bond axis
    let mut s = pair(&bp, [0.0; 3], [-w, 0.0, 0.0], [w, 0.0, 0.0]);
    s.run(1000).unwrap();
    let angle = 2.0 * w * 1000.0 * 1e-7;
    let m = s.bonds[0].m_n;
    assert!(
        ((-m / angle - law.k_twist) / law.k_twist).abs() < LINEAR_TOL,
        "twist {m}"
    );
    // pure bending: opposite spins about z give no shear at the contact point
    let mut s = pair(&bp, [0.0; 3], [0.0, 0.0, -w], [0.0, 0.0, w]);
    s.run(1000).unwrap();
    let mt = s.bonds[0].m_t;
    let mag = mt[0].hypot(mt[1]).hypot(mt[2]);
    assert!(
        ((mag / angle - law.k_bend) / law.k_bend).abs() < SMALL_ROTATION_TOL,
        "bend {mag}"
    );
    let ft = s.bonds[0].f_t;
    assert!(
        ft[0].hypot(ft[1]).hypot(ft[2]) < 1e-9 * mag / R,
        "pure bending made shear force {ft:?}"
    );
}

/// Runs until the bond breaks; returns (stresses before, stresses at break).
fn run_to_break(mut s: System, max_steps: usize) -> ((f64, f64), (f64, f64)) {
    let law = s.bond_law;
    let mut prev = law.stresses(&s.bonds[0]);
    for _ in 0..max_steps {
        s.step().unwrap();
        if !s.bonds[0].intact {
            return (prev, law.stresses(&s.bonds[0]));
        }
        prev = law.stresses(&s.bonds[0]);
    }
    panic!("the bond did not break in {max_steps} steps");
}

#[test]
fn bond_breaks_exactly_at_critical_normal_stress() {
    let bp = BondParams::default();
    let law = BondLaw::new(&bp);
    let v = 0.05;
    let (before, at) = run_to_break(pair(&bp, [v, 0.0, 0.0], [0.0; 3], [0.0; 3]), 1_000_000);
    let step = law.k_n * v * 1e-7 / law.area;
    eprintln!(
        "tension: sigma before {} Pa, at break {} Pa, C = {}",
        before.0, at.0, bp.critical_normal_stress_pa
    );
    assert!(before.0 <= bp.critical_normal_stress_pa && at.0 > bp.critical_normal_stress_pa);
    assert!(at.0 - before.0 <= step * (1.0 + 1e-9));
    // bending also breaks at C
    let w = 20.0;
    let (before, at) = run_to_break(
        pair(&bp, [0.0; 3], [0.0, 0.0, -w], [0.0, 0.0, w]),
        1_000_000,
    );
    eprintln!(
        "bending: sigma before {} Pa, at break {} Pa",
        before.0, at.0
    );
    assert!(before.0 <= bp.critical_normal_stress_pa && at.0 > bp.critical_normal_stress_pa);
    assert!((at.0 - before.0) / bp.critical_normal_stress_pa < 1e-3);
}

#[test]
fn bond_breaks_exactly_at_critical_shear_stress() {
    let bp = BondParams::default();
    let v = 0.05;
    let (before, at) = run_to_break(pair(&bp, [0.0, v, 0.0], [0.0; 3], [0.0; 3]), 1_000_000);
    eprintln!(
        "shear: tau before {} Pa, at break {} Pa, D = {}",
        before.1, at.1, bp.critical_shear_stress_pa
    );
    assert!(before.1 <= bp.critical_shear_stress_pa && at.1 > bp.critical_shear_stress_pa);
    assert!((at.1 - before.1) / bp.critical_shear_stress_pa < 1e-3);
    // the tensile stress stayed well below C: the shear rule broke it
    assert!(at.0 < 0.1 * bp.critical_normal_stress_pa);
    // twist also breaks at D
    let w = 20.0;
    let (before, at) = run_to_break(
        pair(&bp, [0.0; 3], [-w, 0.0, 0.0], [w, 0.0, 0.0]),
        1_000_000,
    );
    assert!(before.1 <= bp.critical_shear_stress_pa && at.1 > bp.critical_shear_stress_pa);
}

#[test]
fn summed_criterion_breaks_earlier_under_mixed_load() {
    let v = 0.05;
    let mut steps = Vec::new();
    for crit in [BreakCriterion::Separate, BreakCriterion::Summed] {
        let bp = BondParams {
            criterion: crit,
            ..BondParams::default()
        };
        let mut s = pair(&bp, [v, 0.2 * v, 0.0], [0.0; 3], [0.0; 3]);
        let mut n = 0;
        while s.bonds[0].intact {
            s.step().unwrap();
            n += 1;
            assert!(n < 1_000_000);
        }
        steps.push(n);
    }
    assert!(
        steps[1] < steps[0],
        "summed {} steps, separate {}",
        steps[1],
        steps[0]
    );
}

#[test]
fn bonded_beam_bends_as_the_discrete_timoshenko_chain() {
    // A chain of m bonds along x: sphere 0 clamped (heavy), the tip sphere
    // heavy (no rotation) and moved sideways by delta; the inner spheres
    // relax under bond damping. Analytic: delta / F = m / k_t
    // + l^2 / (4 k_b) sum_b [S_{b-1} + S_b], S_b = b (m - b).
    let m = 4;
    let bp = BondParams {
        damping_ratio: 0.7,
        ..BondParams::default()
    };
    let law = BondLaw::new(&bp);
    let mut p = Particles::default();
    for k in 0..=m {
        let rho = if k == 0 || k == m { HEAVY } else { 1000.0 };
        p.push([2.0 * R * k as f64, 0.0, 0.0], R, rho).unwrap();
    }
    let bonds = (0..m)
        .map(|k| Bond::new(k as u32, k as u32 + 1, [1.0, 0.0, 0.0]))
        .collect();
    let dt = 2e-7;
    let mut s = System::new(p, bonds, law, vec![], engine(dt)).unwrap();
    s.particles.vel[m] = [0.0, 1e-3, 0.0];
    s.rebase_energy();
    s.run(2000).unwrap();
    s.particles.vel[m] = [0.0; 3];
    s.run(200_000).unwrap();
    let delta = s.particles.pos[m][1];
    let f = -s.particles.force[m][1];
    let l = 2.0 * R;
    let sb = |b: usize| (b * (m - b)) as f64;
    let compliance = m as f64 / law.k_t
        + l * l / (4.0 * law.k_bend) * (1..=m).map(|b| sb(b - 1) + sb(b)).sum::<f64>();
    let predicted = delta / compliance;
    eprintln!("beam tip force {f} N, discrete beam theory {predicted} N");
    assert!(
        ((f - predicted) / predicted).abs() < BEAM_TOL,
        "tip force {f}, theory {predicted}"
    );
}

#[test]
fn rigid_rotation_leaves_the_bond_unstressed() {
    // Two bonded spheres spinning rigidly about z (and about the bond axis):
    // the stored shear force and moments must stay zero, the normal force
    // only carries the centripetal load.
    let bp = BondParams::default();
    let law = BondLaw::new(&bp);
    let w = 200.0;
    let mut p = Particles::default();
    p.push([-R, 0.0, 0.0], R, 1000.0).unwrap();
    p.push([R, 0.0, 0.0], R, 1000.0).unwrap();
    p.vel[0] = [0.0, -w * R, 0.0];
    p.vel[1] = [0.0, w * R, 0.0];
    p.omega[0] = [0.3 * w, 0.0, w];
    p.omega[1] = [0.3 * w, 0.0, w];
    let mut s = System::new(
        p,
        vec![Bond::new(0, 1, [1.0, 0.0, 0.0])],
        law,
        vec![],
        engine(1e-7),
    )
    .unwrap();
    // turn by 1 rad about z
    s.run(50_000).unwrap();
    let b = s.bonds[0];
    let m = 1000.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let centripetal = m * w * w * R;
    let ft = b.f_t[0].hypot(b.f_t[1]).hypot(b.f_t[2]);
    let mt = b.m_t[0].hypot(b.m_t[1]).hypot(b.m_t[2]);
    eprintln!("after 1 rad: |F_t| {ft:e} N, |M_t| {mt:e} N m, |M_n| {:e}, F_n {:e} N (centripetal {centripetal:e})", b.m_n.abs(), b.f_n);
    // what a frame that failed to turn would leave: k_t * (R * 1 rad)
    let scale = law.k_t * R;
    assert!(ft < 1e-6 * scale, "shear {ft}");
    assert!(mt < 1e-6 * law.k_bend, "bending {mt}");
    assert!(b.m_n.abs() < 1e-6 * law.k_twist, "twist {}", b.m_n);
    // started unstretched, the tension oscillates between 0 and twice the
    // centripetal load
    assert!(
        -b.f_n >= 0.0 && -b.f_n <= 2.1 * centripetal,
        "normal {}",
        b.f_n
    );
}
