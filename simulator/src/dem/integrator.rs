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
//! Spheres need no orientation: every law uses angular velocities only.
//! This is the symplectic leapfrog/Verlet scheme for the conservative part.
//!
//! **Determinism.** Each bond, contact pair and wall slot first computes its
//! own output (in parallel with rayon when enabled); the outputs are then
//! summed onto the spheres in one fixed order (bonds by index, pairs by
//! `(i, j)`, walls by sphere index). Results are therefore bitwise identical
//! for any number of threads.
//!
//! **Threads.** A run is serial unless `threads > 1` (campaigns parallelise
//! across runs instead). With a pool, each step makes one fork-join in
//! which thread t updates the t-th share of the bonds and of every wall's
//! slots, and the pair pass runs in parallel only when it has at least
//! `2 MIN_CHUNK` (512) pairs; the reduction and the Verlet kicks stay
//! serial. On the small peer systems this split gains little (see
//! `VALIDATION.md`, Speed).
//!
//! **Divergence** is checked every [`HEALTH_INTERVAL`] steps and at the end
//! of a run: a non-finite position, velocity or spin; a sphere faster than
//! `max_speed`; a sphere whose centre has passed through a wall or left a
//! 1 m box; or a kinetic energy above ten times the energy put in (initial
//! energy plus wall work). Each stops the run with the step and the cause.

use std::collections::HashMap;

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use super::bond::{update_bonds, Accumulate, Bond, BondLaw, BondOut, BondSink, Ends};
use super::contact_sphere_sphere::{HertzMindlin, PairContact};
use super::contact_sphere_wall::{Wall, WallSlot};
use super::error::DemError;
use super::neighbor;
use super::particles::Particles;
use super::vec3::{self, V3};

/// Steps between divergence checks.
pub const HEALTH_INTERVAL: u64 = 50;
/// Smallest work unit of the parallel passes.
#[cfg(feature = "parallel")]
const MIN_CHUNK: usize = 256;

/// Chunk length giving each rayon thread about two chunks.
#[cfg(feature = "parallel")]
fn chunk_for(len: usize) -> usize {
    (len / (2 * rayon::current_num_threads())).max(MIN_CHUNK)
}

/// One thread's share of a step's bond and wall-slot passes: its bonds and,
/// per wall, the index of its first sphere and its slots.
#[cfg(feature = "parallel")]
type Share<'a> = (
    &'a mut [Bond],
    &'a mut [BondOut],
    Vec<(usize, &'a mut [WallSlot])>,
);

/// The constants of one wall that its slot pass reads.
#[derive(Clone, Copy)]
struct WallConsts {
    law: HertzMindlin,
    point: V3,
    normal: V3,
    velocity: V3,
}

impl WallConsts {
    fn of(w: &Wall) -> Self {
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
fn wall_pass(w: WallConsts, base: usize, slots: &mut [WallSlot], p: &Particles, dt: f64) {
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
    /// Use rayon inside the step.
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
    pairs: Vec<PairContact>,
    /// Per-bond outputs of the current step (scratch, reused every step).
    bond_out: Vec<BondOut>,
    bond_of: HashMap<(u32, u32), u32>,
    pos_at_build: Vec<V3>,
    released_j: f64,
    initial_j: f64,
    rebuilds: u64,
    rebuild_now: bool,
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
            bond_law,
            walls,
            params,
            step: 0,
            time: 0.0,
            broken_bonds: 0,
            pairs: Vec::new(),
            bond_out: Vec::new(),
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
        let exclude = (!self.params.hertz_between_bonded).then_some(&self.bonds[..]);
        self.pairs = neighbor::build_pairs(
            &self.particles,
            self.params.skin,
            &self.bond_of,
            exclude,
            &self.pairs,
        );
        self.pos_at_build.clone_from(&self.particles.pos);
        self.rebuilds += 1;
    }

    /// Re-records the energy reference of the divergence check and of the
    /// energy account: call after setting velocities or positions by hand.
    pub fn rebase_energy(&mut self) {
        let e = self.energy();
        self.initial_j = e.kinetic_j + e.bond_elastic_j + e.contact_elastic_j - e.wall_work_j;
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

    fn compute_forces(&mut self, dt: f64) {
        let law = self.bond_law;
        #[cfg(feature = "parallel")]
        let threads = if self.params.parallel {
            rayon::current_num_threads()
        } else {
            1
        };
        #[cfg(not(feature = "parallel"))]
        let threads = 1;
        // 1. bonds. Serial: each bond adds its output straight onto the
        // spheres (in bond order, the first contributions after zeroing);
        // threaded: outputs go to `bond_out` and are added in bond order
        // below.
        let broke = if threads <= 1 {
            let p = &mut self.particles;
            p.force.fill(vec3::ZERO);
            p.torque.fill(vec3::ZERO);
            let ends = Ends {
                pos: &p.pos,
                vel: &p.vel,
                omega: &p.omega,
                mass: &p.mass,
                inertia: &p.inertia,
            };
            let mut sink = Accumulate {
                force: &mut p.force,
                torque: &mut p.torque,
            };
            let broke = update_bonds(&mut self.bonds, &mut sink, &law, ends, dt);
            let p = &self.particles;
            for w in self.walls.iter_mut() {
                wall_pass(WallConsts::of(w), 0, &mut w.slots, p, dt);
            }
            broke
        } else {
            #[cfg(feature = "parallel")]
            {
                self.threaded_bonds_and_walls(threads, dt)
            }
            #[cfg(not(feature = "parallel"))]
            0
        };
        // 2. pairs (after the bonds: a bond broken this step no longer
        // excludes its pair)
        let p = &self.particles;
        let pl = self.params.pair_law;
        let hb = self.params.hertz_between_bonded;
        let bonds = &self.bonds;
        let run_pairs = |c: &mut [PairContact]| {
            for pc in c {
                let skip = !hb && pc.bond != u32::MAX && bonds[pc.bond as usize].intact;
                pc.compute(&pl, p, dt, skip);
            }
        };
        #[cfg(feature = "parallel")]
        if threads > 1 && self.pairs.len() >= 2 * MIN_CHUNK {
            let ch = chunk_for(self.pairs.len());
            self.pairs.par_chunks_mut(ch).for_each(run_pairs);
        } else {
            run_pairs(&mut self.pairs);
        }
        #[cfg(not(feature = "parallel"))]
        run_pairs(&mut self.pairs);
        // 4. fixed-order reduction: bonds by index, pairs by (i, j), walls
        let p = &mut self.particles;
        if threads > 1 {
            p.force.fill(vec3::ZERO);
            p.torque.fill(vec3::ZERO);
            let mut sink = Accumulate {
                force: &mut p.force,
                torque: &mut p.torque,
            };
            for o in self.bond_out.iter().filter(|o| o.live) {
                sink.live(0, o.i as usize, o.j as usize, o.f_j, o.t_i, o.t_j);
            }
        }
        if broke > 0 {
            // breakage account, in bond order
            for b in self.bonds.iter().filter(|b| b.broke_now) {
                self.broken_bonds += 1;
                self.rebuild_now = true;
                p.broken_bonds[b.i as usize] += 1;
                p.broken_bonds[b.j as usize] += 1;
                let mut whole = *b;
                whole.intact = true;
                self.released_j += whole.energy(&law);
            }
        }
        for c in &self.pairs {
            if !c.touching {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            p.force[j] = vec3::add(p.force[j], c.out_f_j);
            p.force[i] = vec3::sub(p.force[i], c.out_f_j);
            p.torque[i] = vec3::add(p.torque[i], c.out_t_i);
            p.torque[j] = vec3::add(p.torque[j], c.out_t_j);
        }
        for w in &mut self.walls {
            let mut fw = vec3::ZERO;
            let mut power = 0.0;
            for (k, s) in w.slots.iter().enumerate() {
                if !s.active || (s.energy == 0.0 && s.f == vec3::ZERO) {
                    continue;
                }
                p.force[k] = vec3::add(p.force[k], s.f);
                p.torque[k] = vec3::add(p.torque[k], s.t);
                fw = vec3::sub(fw, s.f);
                power += vec3::dot(s.f, w.velocity);
            }
            w.force = fw;
            w.work_j += power * dt;
        }
    }

    /// The bond and wall-slot passes on the rayon pool, in one fork-join:
    /// part t takes the t-th share of the bonds (their outputs go to
    /// `bond_out`) and of every wall's slots. Returns the bonds broken now.
    #[cfg(feature = "parallel")]
    fn threaded_bonds_and_walls(&mut self, threads: usize, dt: f64) -> usize {
        let law = self.bond_law;
        if self.bond_out.len() != self.bonds.len() {
            self.bond_out = vec![BondOut::default(); self.bonds.len()];
        }
        let p = &self.particles;
        let wc: Vec<WallConsts> = self.walls.iter().map(WallConsts::of).collect();
        let bch = self.bonds.len().div_ceil(threads).max(1);
        let sch = p.len().div_ceil(threads).max(1);
        let mut parts: Vec<Share<'_>> = self
            .bonds
            .chunks_mut(bch)
            .zip(self.bond_out.chunks_mut(bch))
            .map(|(c, o)| (c, o, Vec::new()))
            .collect();
        parts.resize_with(threads.max(parts.len()), || {
            (&mut [][..], &mut [][..], Vec::new())
        });
        for w in self.walls.iter_mut() {
            for (t, c) in w.slots.chunks_mut(sch).enumerate() {
                parts[t].2.push((t * sch, c));
            }
        }
        parts
            .par_iter_mut()
            .map(|(bonds, out, walls)| {
                let b = update_bonds(bonds, &mut **out, &law, Ends::of(p), dt);
                for (wi, (base, c)) in walls.iter_mut().enumerate() {
                    wall_pass(wc[wi], *base, c, p, dt);
                }
                b
            })
            .sum()
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<(), DemError> {
        let dt = self.params.dt;
        {
            let p = &mut self.particles;
            for k in 0..p.len() {
                let a = 0.5 * dt / p.mass[k];
                let b = 0.5 * dt / p.inertia[k];
                vec3::axpy(&mut p.vel[k], a, p.force[k]);
                vec3::axpy(&mut p.omega[k], b, p.torque[k]);
                let v = p.vel[k];
                vec3::axpy(&mut p.pos[k], dt, v);
            }
        }
        for w in &mut self.walls {
            let v = w.velocity;
            vec3::axpy(&mut w.point, dt, v);
        }
        let half_skin2 = 0.25 * self.params.skin * self.params.skin;
        let moved = self
            .particles
            .pos
            .iter()
            .zip(&self.pos_at_build)
            .any(|(a, b)| vec3::norm2(vec3::sub(*a, *b)) > half_skin2);
        if moved || self.rebuild_now {
            self.rebuild_now = false;
            self.rebuild();
        }
        self.compute_forces(dt);
        {
            let p = &mut self.particles;
            for k in 0..p.len() {
                let a = 0.5 * dt / p.mass[k];
                let b = 0.5 * dt / p.inertia[k];
                vec3::axpy(&mut p.vel[k], a, p.force[k]);
                vec3::axpy(&mut p.omega[k], b, p.torque[k]);
            }
        }
        self.step += 1;
        self.time += dt;
        if self.step % HEALTH_INTERVAL == 0 {
            self.check_health()?;
        }
        Ok(())
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The divergence checks (see the module docs).
    pub fn check_health(&self) -> Result<(), DemError> {
        let p = &self.particles;
        let fail = |cause: String| DemError::Diverged {
            step: self.step,
            time_s: self.time,
            cause,
        };
        let vmax2 = self.params.max_speed * self.params.max_speed;
        for k in 0..p.len() {
            if !(vec3::is_finite(p.pos[k])
                && vec3::is_finite(p.vel[k])
                && vec3::is_finite(p.omega[k]))
            {
                return Err(fail(format!(
                    "sphere {k} has a non-finite position, velocity or spin"
                )));
            }
            if vec3::norm2(p.pos[k]) > 1.0 {
                return Err(fail(format!("lost sphere {k}: it left the 1 m box")));
            }
            for (wi, w) in self.walls.iter().enumerate() {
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
                    self.params.max_speed
                )));
            }
        }
        let e = self.energy();
        let input = self.initial_j + self.walls.iter().map(|w| w.work_j.abs()).sum::<f64>();
        if e.kinetic_j > 10.0 * input + 1e-9 {
            return Err(fail(format!(
                "runaway kinetic energy {:.3e} J, more than ten times the energy put in ({input:.3e} J)",
                e.kinetic_j
            )));
        }
        Ok(())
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
