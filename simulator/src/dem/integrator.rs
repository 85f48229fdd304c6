//! The time loop: velocity Verlet for translation and rotation.
//!
//! With force `F` and torque `T` from the current positions, each step is
//!
//! 1. `v += dt/2 F/m`, `omega += dt/2 T/I` (half kick);
//! 2. `x += dt v` (drift; walls move by `dt v_wall`);
//! 3. new `F`, `T` from the new positions and the half-step velocities
//!    (bond increments are then exactly `v_{n+1/2} dt`);
//! 4. `v += dt/2 F/m`, `omega += dt/2 T/I`.
//!
//! Spheres need no orientation: every law uses angular velocities only,
//! except the LAMMPS bond kinematics, which integrates one per sphere in
//! its bond pass (`bond_bpm`).
//! This is the symplectic leapfrog/Verlet scheme for the conservative part.
//!
//! **Determinism.** Every sphere's force and torque are summed in one
//! fixed order: its bonds by bond index, then its contact pairs by `(i, j)`,
//! then the walls in order. Results are therefore bitwise identical for any
//! number of threads.
//!
//! **Threads.** A run is serial unless `threads > 1` (campaigns parallelise
//! across runs instead, and the serial path is the default). With
//! `threads > 1`, [`System::run`] uses a persistent two-thread split of the
//! spheres (`integrator/split/`): one helper thread per split session (the
//! stretches of [`HEALTH_INTERVAL`] steps up to the next timing of the
//! serial path, the divergence checks inside it) owns the upper range of
//! the spheres and the calling thread the lower one; each computes the
//! bonds and candidate pairs touching its range (one across the cut on
//! both threads, identically), adds outputs onto its own spheres only, in
//! the order above, and integrates them; the calling thread also reduces
//! the wall forces and books broken bonds, in the serial order. One spin
//! barrier per step (the module docs of `integrator/split/` give the
//! phases). The LAMMPS bond kinematics is split the same way. Because both
//! paths give the same bits, a parallel run times them against each other now and then and takes the
//! split only while it is measured faster (on a busy machine a spinning
//! helper can lose its core and make the split slower than serial).
//! [`System::step`] is always serial.
//!
//! **Divergence** is checked every [`HEALTH_INTERVAL`] steps and at the end
//! of a run: a non-finite position, velocity or spin; a sphere faster than
//! `max_speed`; a sphere whose centre has passed through a wall or left a
//! 1 m box; or a kinetic energy above ten times the energy put in (initial
//! energy plus wall work). Each stops the run with the step and the cause.

use std::collections::HashMap;

use super::bond::{update_bonds, Bond, BondKinematics, BondLaw};
use super::bond_bpm::{update_bonds_total, BpmState, Orientations};
use super::bond_lanes::{Accumulate, Ends};
use super::contact_sphere_sphere::{HertzMindlin, PairContact};
use super::contact_sphere_wall::{Wall, WallSlot};
use super::error::DemError;
use super::neighbor;
use super::particles::Particles;
use super::vec3::{self, V3};

mod split;

/// Steps between divergence checks.
pub const HEALTH_INTERVAL: u64 = 50;
/// The constants of one wall that its slot pass reads.
#[derive(Clone, Copy)]
pub(super) struct WallConsts {
    law: HertzMindlin,
    point: V3,
    normal: V3,
    velocity: V3,
}

impl WallConsts {
    pub(super) fn of(w: &Wall) -> Self {
        WallConsts {
            law: w.law,
            point: w.point,
            normal: w.normal,
            velocity: w.velocity,
        }
    }
}

/// Evaluates wall `w` against spheres `base..base + slots.len()`, writing
/// each slot's output. A sphere out of contact gets a zero slot; a slot
/// that is already zero (inactive) is not rewritten, which is bitwise the
/// same and saves rewriting every sphere's slot every step.
pub(super) fn wall_pass(
    w: WallConsts,
    base: usize,
    slots: &mut [WallSlot],
    p: &Particles,
    dt: f64,
) {
    for (o, s) in slots.iter_mut().enumerate() {
        let k = base + o;
        if w.distance_of(p.pos[k]) >= p.radius[k] {
            if s.active {
                *s = WallSlot::default();
            }
            continue;
        }
        let (f, t, e) = Wall::contact(
            &w.law,
            w.point,
            w.normal,
            w.velocity,
            p.pos[k],
            p.vel[k],
            p.omega[k],
            p.radius[k],
            p.mass[k],
            p.inertia[k],
            &mut s.xi,
            &mut s.m_r,
            dt,
        );
        s.f = f;
        s.t = t;
        s.energy = e;
        s.active = true;
    }
}

impl WallConsts {
    /// `(x - p) . n_w`, exactly as [`Wall::contact`] computes it.
    #[inline(always)]
    fn distance_of(&self, x: V3) -> f64 {
        vec3::dot(vec3::sub(x, self.point), self.normal)
    }
}

/// The half kick `v += dt/2 F/m`, `omega += dt/2 T/I` of every sphere,
/// then, given the positions, the drift `x += dt v`.
#[allow(clippy::too_many_arguments)]
pub(super) fn kick(
    mut pos: Option<&mut [V3]>,
    vel: &mut [V3],
    omega: &mut [V3],
    mass: &[f64],
    inertia: &[f64],
    force: &[V3],
    torque: &[V3],
    dt: f64,
) {
    for k in 0..vel.len() {
        let a = 0.5 * dt / mass[k];
        let b = 0.5 * dt / inertia[k];
        vec3::axpy(&mut vel[k], a, force[k]);
        vec3::axpy(&mut omega[k], b, torque[k]);
        if let Some(x) = pos.as_deref_mut() {
            let v = vel[k];
            vec3::axpy(&mut x[k], dt, v);
        }
    }
}

/// Moves every wall by `dt` times its velocity.
pub(super) fn move_walls(walls: &mut [Wall], dt: f64) {
    for w in walls {
        let v = w.velocity;
        vec3::axpy(&mut w.point, dt, v);
    }
}

/// Whether some sphere has moved more than half the skin since the last
/// neighbour-list build.
pub(super) fn moved(pos: &[V3], at_build: &[V3], skin: f64) -> bool {
    let half_skin2 = 0.25 * skin * skin;
    pos.iter()
        .zip(at_build)
        .any(|(a, b)| vec3::norm2(vec3::sub(*a, *b)) > half_skin2)
}

/// Rebuilds the pair list (`intact(k)`: whether bond k holds).
pub(super) fn rebuild_list(
    p: &Particles,
    params: &EngineParams,
    bond_of: &HashMap<(u32, u32), u32>,
    intact: &dyn Fn(usize) -> bool,
    pairs: &mut Vec<PairContact>,
    pos_at_build: &mut Vec<V3>,
    rebuilds: &mut u64,
) {
    let exclude = (!params.hertz_between_bonded).then_some(intact);
    *pairs = neighbor::build_pairs(p, params.skin, bond_of, exclude, pairs);
    pos_at_build.clone_from(&p.pos);
    *rebuilds += 1;
}

/// The elastic energy a bond that has just broken held.
pub(super) fn released_energy(b: &Bond, law: &BondLaw) -> f64 {
    let mut whole = *b;
    whole.intact = true;
    whole.energy(law)
}

/// Books the bonds broken in this step, `(index, i, j, released energy)`
/// in bond order.
pub(super) fn account_breakage(
    broken: impl Iterator<Item = (usize, usize, usize, f64)>,
    total: &mut usize,
    rebuild_now: &mut bool,
    per_sphere: &mut [u32],
    released_j: &mut f64,
) {
    for (_, i, j, e) in broken {
        *total += 1;
        *rebuild_now = true;
        per_sphere[i] += 1;
        per_sphere[j] += 1;
        *released_j += e;
    }
}

/// Evaluates the candidate pairs (`intact(k)`: whether bond k holds).
pub(super) fn pair_pass(
    pairs: &mut [PairContact],
    params: &EngineParams,
    p: &Particles,
    dt: f64,
    intact: impl Fn(usize) -> bool,
) {
    let hb = params.hertz_between_bonded;
    for pc in pairs {
        let skip = !hb && pc.bond != u32::MAX && intact(pc.bond as usize);
        pc.compute(&params.pair_law, p, dt, skip);
    }
}

/// Adds the touching pairs' outputs (by `(i, j)`) and then the walls'
/// (wall by wall, by sphere) onto the spheres; records each wall's force
/// and work.
pub(super) fn add_pairs_and_walls(
    force: &mut [V3],
    torque: &mut [V3],
    pairs: &[PairContact],
    walls: &mut [Wall],
    dt: f64,
) {
    for c in pairs {
        if !c.touching {
            continue;
        }
        let (i, j) = (c.i as usize, c.j as usize);
        force[j] = vec3::add(force[j], c.out_f_j);
        force[i] = vec3::sub(force[i], c.out_f_j);
        torque[i] = vec3::add(torque[i], c.out_t_i);
        torque[j] = vec3::add(torque[j], c.out_t_j);
    }
    for w in walls {
        let mut fw = vec3::ZERO;
        let mut power = 0.0;
        for (k, s) in w.slots.iter().enumerate() {
            if !s.contributes() {
                continue;
            }
            force[k] = vec3::add(force[k], s.f);
            torque[k] = vec3::add(torque[k], s.t);
            fw = vec3::sub(fw, s.f);
            power += vec3::dot(s.f, w.velocity);
        }
        w.force = fw;
        w.work_j += power * dt;
    }
}

/// The divergence checks of the module docs on spheres `p` and `walls` at
/// `(step, time)`, given the energy at the start `initial_j` (the split
/// runs them on its own copy of the spheres).
pub(super) fn check_health(
    p: &Particles,
    walls: &[Wall],
    params: &EngineParams,
    (step, time_s): (u64, f64),
    initial_j: f64,
) -> Result<(), DemError> {
    let fail = |cause: String| DemError::Diverged {
        step,
        time_s,
        cause,
    };
    let vmax2 = params.max_speed * params.max_speed;
    for k in 0..p.len() {
        if !(vec3::is_finite(p.pos[k]) && vec3::is_finite(p.vel[k]) && vec3::is_finite(p.omega[k]))
        {
            return Err(fail(format!(
                "sphere {k} has a non-finite position, velocity or spin"
            )));
        }
        if vec3::norm2(p.pos[k]) > 1.0 {
            return Err(fail(format!("lost sphere {k}: it left the 1 m box")));
        }
        for (wi, w) in walls.iter().enumerate() {
            if w.distance(p.pos[k]) < 0.0 {
                return Err(fail(format!(
                    "lost sphere {k}: its centre passed through wall {wi}"
                )));
            }
        }
        let v2 = vec3::norm2(p.vel[k]);
        if v2 > vmax2 {
            return Err(fail(format!(
                "runaway: sphere {k} moves at {:.3e} m/s, above max_speed {:.3e} m/s",
                v2.sqrt(),
                params.max_speed
            )));
        }
    }
    // the kinetic energy as `System::energy` computes it (the rest of the
    // account is not needed here)
    let kinetic_j = p.kinetic_energy();
    let input = initial_j + walls.iter().map(|w| w.work_j.abs()).sum::<f64>();
    if kinetic_j > 10.0 * input + 1e-9 {
        return Err(fail(format!(
            "runaway kinetic energy {kinetic_j:.3e} J, more than ten times the energy put in ({input:.3e} J)"
        )));
    }
    Ok(())
}

/// Run-time options of the engine.
#[derive(Debug, Clone, Copy)]
pub struct EngineParams {
    /// Time step (s).
    pub dt: f64,
    /// Sphere-sphere contact law.
    pub pair_law: HertzMindlin,
    /// Whether bonded spheres that overlap also feel the Hertz contact
    /// (EDEM: yes; LAMMPS peer deck: no).
    pub hertz_between_bonded: bool,
    /// Neighbour-list skin (m).
    pub skin: f64,
    /// Speed above which the run is declared diverged (m/s).
    pub max_speed: f64,
    /// Allow the two-thread split in [`System::run`] (module docs).
    pub parallel: bool,
}

/// The energy account of a run (J).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct EnergyAccount {
    /// Translational + rotational kinetic energy.
    pub kinetic_j: f64,
    /// Elastic energy of the intact bonds.
    pub bond_elastic_j: f64,
    /// Elastic energy of the contacts (Hertz + tangential spring).
    pub contact_elastic_j: f64,
    /// Elastic energy that the broken bonds held when they broke.
    pub released_by_breakage_j: f64,
    /// Work done by the walls on the spheres.
    pub wall_work_j: f64,
    /// Energy at the start of the run (kinetic + elastic).
    pub initial_j: f64,
    /// `initial + wall work - kinetic - bond - contact`: dissipated by
    /// contact damping, friction and broken bonds (includes the
    /// released-by-breakage term and integration error).
    pub dissipated_j: f64,
}

/// A running DEM system.
#[derive(Debug, Clone)]
pub struct System {
    /// The spheres.
    pub particles: Particles,
    /// The bonds.
    pub bonds: Vec<Bond>,
    /// The side table of [`BondKinematics::LammpsTotal`], one entry per
    /// bond; empty for the default kinematics (sized by `bpm_table`).
    pub(super) bpm: Vec<BpmState>,
    /// The spheres' orientations of [`BondKinematics::LammpsTotal`] on the
    /// serial path (`bond_bpm::Orientations`); empty otherwise.
    bpm_orient: Orientations,
    /// The bond law.
    pub bond_law: BondLaw,
    /// The walls.
    pub walls: Vec<Wall>,
    /// Engine options.
    pub params: EngineParams,
    /// Steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Bonds broken so far.
    pub broken_bonds: usize,
    pub(super) pairs: Vec<PairContact>,
    /// Which path a parallel run takes (see `integrator/split.rs`).
    pub(crate) split_choice: split::Choice,
    pub(super) bond_of: HashMap<(u32, u32), u32>,
    pub(super) pos_at_build: Vec<V3>,
    pub(super) released_j: f64,
    initial_j: f64,
    pub(super) rebuilds: u64,
    pub(super) rebuild_now: bool,
}

impl System {
    /// Assembles a system and evaluates the initial forces.
    pub fn new(
        particles: Particles,
        bonds: Vec<Bond>,
        bond_law: BondLaw,
        mut walls: Vec<Wall>,
        params: EngineParams,
    ) -> Result<Self, DemError> {
        let n = particles.len();
        let mut bond_of = HashMap::with_capacity(bonds.len());
        for (k, b) in bonds.iter().enumerate() {
            if b.i as usize >= n || b.j as usize >= n || b.i == b.j {
                return Err(DemError::invalid(
                    "bonds",
                    format!("bond {k} ({}, {})", b.i, b.j),
                    &format!("ends must be distinct spheres below {n}"),
                ));
            }
            bond_of.insert((b.i.min(b.j), b.i.max(b.j)), k as u32);
        }
        for w in &mut walls {
            w.slots = vec![WallSlot::default(); n];
        }
        let mut s = System {
            particles,
            bonds,
            bpm: Vec::new(),
            bpm_orient: Orientations::default(),
            bond_law,
            walls,
            params,
            step: 0,
            time: 0.0,
            broken_bonds: 0,
            pairs: Vec::new(),
            split_choice: split::Choice::default(),
            bond_of,
            pos_at_build: Vec::new(),
            released_j: 0.0,
            initial_j: 0.0,
            rebuilds: 0,
            rebuild_now: false,
        };
        s.rebuild();
        s.compute_forces(0.0);
        let e = s.energy();
        s.initial_j = e.kinetic_j + e.bond_elastic_j + e.contact_elastic_j;
        Ok(s)
    }

    fn rebuild(&mut self) {
        let bonds = &self.bonds;
        rebuild_list(
            &self.particles,
            &self.params,
            &self.bond_of,
            &|k| bonds[k].intact,
            &mut self.pairs,
            &mut self.pos_at_build,
            &mut self.rebuilds,
        );
    }

    /// Re-records the energy reference of the divergence check and of the
    /// energy account: call after setting velocities or positions by hand.
    pub fn rebase_energy(&mut self) {
        let e = self.energy();
        self.initial_j = e.kinetic_j + e.bond_elastic_j + e.contact_elastic_j - e.wall_work_j;
    }

    /// After the sphere radii were changed by hand (the swelling stage):
    /// the neighbour list is rebuilt before the next force evaluation and
    /// the energy reference re-recorded (the change is work from outside).
    pub(super) fn radii_changed(&mut self) {
        self.rebuild_now = true;
        self.rebase_energy();
    }

    /// Restarts the clock and the step count from zero (after a
    /// preparation stage, so that the test's travel starts there) and
    /// re-records the energy reference.
    pub(super) fn restart_clock(&mut self) {
        self.time = 0.0;
        self.step = 0;
        self.rebase_energy();
    }

    /// The `(i, j)` sphere pairs of the current neighbour list (candidates
    /// within the skin; without Hertz between bonded spheres, the bonded
    /// pairs are not among them).
    pub(super) fn candidate_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.pairs.iter().map(|c| (c.i as usize, c.j as usize))
    }

    /// Number of neighbour-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Number of intact bonds.
    pub fn intact_bonds(&self) -> usize {
        self.bonds.len() - self.broken_bonds
    }

    /// Number of sphere pairs currently touching.
    pub fn touching_pairs(&self) -> usize {
        self.pairs.iter().filter(|c| c.touching).count()
    }

    /// Sizes the side table of the bond kinematics to the bonds (empty
    /// unless the law is [`BondKinematics::LammpsTotal`]; new bonds start
    /// unevaluated), for the two-thread split, which integrates the bonds'
    /// own orientation copies: the serial path's per-sphere table is then
    /// stale until the next serial evaluation takes it back from them.
    pub(super) fn bpm_table(&mut self) {
        self.size_bpm_table();
        self.bpm_orient.invalidate();
    }

    /// [`System::bpm_table`] without the invalidation (the serial path).
    fn size_bpm_table(&mut self) {
        let n = match self.bond_law.kinematics {
            BondKinematics::LammpsTotal => self.bonds.len(),
            BondKinematics::Incremental => 0,
        };
        if self.bpm.len() != n {
            self.bpm.resize(n, BpmState::default());
            self.bpm_orient.expect_new_bonds();
        }
    }

    fn compute_forces(&mut self, dt: f64) {
        self.size_bpm_table();
        let law = self.bond_law;
        // 1. bonds: each adds its output straight onto the spheres, in bond
        // order (the first contributions after zeroing)
        let p = &mut self.particles;
        p.force.fill(vec3::ZERO);
        p.torque.fill(vec3::ZERO);
        let (ends, force, torque) = Ends::split(p);
        let mut sink = Accumulate { force, torque };
        let (bonds, bpm, orient) = (&mut self.bonds, &mut self.bpm, &mut self.bpm_orient);
        let broke = match law.kinematics {
            BondKinematics::LammpsTotal => {
                update_bonds_total(bonds, bpm, Some(orient), &mut sink, &law, ends, dt)
            }
            BondKinematics::Incremental => update_bonds(bonds, &mut sink, &law, ends, dt),
        };
        // 2. wall slots
        let p = &self.particles;
        for w in self.walls.iter_mut() {
            wall_pass(WallConsts::of(w), 0, &mut w.slots, p, dt);
        }
        if broke > 0 {
            let broken = self.bonds.iter().enumerate().filter(|(_, b)| b.broke_now);
            account_breakage(
                broken.map(|(k, b)| (k, b.i as usize, b.j as usize, released_energy(b, &law))),
                &mut self.broken_bonds,
                &mut self.rebuild_now,
                &mut self.particles.broken_bonds,
                &mut self.released_j,
            );
        }
        // 3. pairs (after the bonds: a bond broken this step no longer
        // excludes its pair)
        let bonds = &self.bonds;
        pair_pass(&mut self.pairs, &self.params, &self.particles, dt, |k| {
            bonds[k].intact
        });
        // 4. the rest of the fixed-order reduction: pairs, walls
        let p = &mut self.particles;
        add_pairs_and_walls(
            &mut p.force,
            &mut p.torque,
            &self.pairs,
            &mut self.walls,
            dt,
        );
    }

    /// The first half of a step: half kick and drift of every sphere, the
    /// walls' move, and the neighbour list rebuilt when the skin is used up
    /// or a bond broke (shared by [`System::step`] and the split).
    fn begin_step(&mut self) {
        let dt = self.params.dt;
        {
            let p = &mut self.particles;
            kick(
                Some(&mut p.pos),
                &mut p.vel,
                &mut p.omega,
                &p.mass,
                &p.inertia,
                &p.force,
                &p.torque,
                dt,
            );
        }
        move_walls(&mut self.walls, dt);
        if moved(&self.particles.pos, &self.pos_at_build, self.params.skin) || self.rebuild_now {
            self.rebuild_now = false;
            self.rebuild();
        }
    }

    /// Advances one step (always serial).
    pub fn step(&mut self) -> Result<(), DemError> {
        let dt = self.params.dt;
        self.begin_step();
        self.compute_forces(dt);
        {
            let p = &mut self.particles;
            kick(
                None,
                &mut p.vel,
                &mut p.omega,
                &p.mass,
                &p.inertia,
                &p.force,
                &p.torque,
                dt,
            );
        }
        self.step += 1;
        self.time += dt;
        if self.step % HEALTH_INTERVAL == 0 {
            self.check_health()?;
        }
        Ok(())
    }

    /// Runs `n` steps: serially, or with the persistent two-thread split
    /// when the engine is parallel (see the module docs). Both give the
    /// same bits.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        if self.params.parallel {
            return split::run(self, n);
        }
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The divergence checks (see the module docs).
    pub fn check_health(&self) -> Result<(), DemError> {
        check_health(
            &self.particles,
            &self.walls,
            &self.params,
            (self.step, self.time),
            self.initial_j,
        )
    }

    /// The energy account now.
    pub fn energy(&self) -> EnergyAccount {
        let kinetic_j = self.particles.kinetic_energy();
        let bond_elastic_j: f64 = self.bonds.iter().map(|b| b.energy(&self.bond_law)).sum();
        let contact_elastic_j: f64 = self.pairs.iter().map(|c| c.energy).sum::<f64>()
            + self
                .walls
                .iter()
                .flat_map(|w| w.slots.iter().map(|s| s.energy))
                .sum::<f64>();
        let wall_work_j: f64 = self.walls.iter().map(|w| w.work_j).sum();
        EnergyAccount {
            kinetic_j,
            bond_elastic_j,
            contact_elastic_j,
            released_by_breakage_j: self.released_j,
            wall_work_j,
            initial_j: self.initial_j,
            dissipated_j: self.initial_j + wall_work_j
                - kinetic_j
                - bond_elastic_j
                - contact_elastic_j,
        }
    }

    /// A hash of the full dynamic state (positions, velocities, spins, bond
    /// state), for determinism tests.
    pub fn state_hash(&self) -> u64 {
        // FNV-1a over the bit patterns: stable across platforms and versions.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for b in x.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        let p = &self.particles;
        for k in 0..p.len() {
            for x in p.pos[k].iter().chain(&p.vel[k]).chain(&p.omega[k]) {
                eat(x.to_bits());
            }
        }
        for b in &self.bonds {
            eat(b.intact as u64);
            eat(b.f_n.to_bits());
            eat(b.m_n.to_bits());
            for x in b.f_t.iter().chain(&b.m_t) {
                eat(x.to_bits());
            }
        }
        h
    }
}
