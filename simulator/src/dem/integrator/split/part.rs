//! One thread's share of a split session ([`Part`]): its spheres, the
//! copies of the bonds, pairs and wall slots touching them, and the phases
//! of its step (module docs of [`super`]).

use std::collections::HashMap;
use std::time::Instant;

use super::super::super::bond::{update_bonds, Bond, BondKinematics, BondLaw};
use super::super::super::bond_bpm::{update_bonds_total, BpmState, Orientations};
use super::super::super::bond_lanes::{BondSink, Ends};
use super::super::super::contact_sphere_sphere::PairContact;
use super::super::super::contact_sphere_wall::WallSlot;
use super::super::super::particles::Particles;
use super::super::super::vec3::{self, V3};
use super::super::{
    kick, moved, pair_pass, rebuild_list, released_energy, wall_pass, EngineParams, System,
    WallConsts,
};
use super::barrier::SpinBarrier;
use super::post::{Broken, Post, Spheres};

/// One thread's share of a session.
pub(super) struct Part {
    /// The own spheres.
    lo: usize,
    hi: usize,
    /// The other thread's.
    other: std::ops::Range<usize>,
    /// A full copy of the spheres (main's is the system's): the own range
    /// is advanced here, the ghosts refreshed every step, the rest at a
    /// rebuild or check.
    pub(super) p: Particles,
    /// Copies of the bonds touching the own range, in bond order, their
    /// indices and (LAMMPS kinematics only) their side-table entries.
    bonds: Vec<Bond>,
    idx: Vec<u32>,
    bpm: Vec<BpmState>,
    /// (LAMMPS kinematics only) this thread's table of the spheres'
    /// orientations, advanced for the ends of its bonds
    /// ([`Orientations::for_split`]).
    orient: Orientations,
    /// Which bonds hold, by bond index (exact for the own bonds).
    intact: Vec<bool>,
    /// The candidate pairs touching the own range, in `(i, j)` order.
    pairs: Vec<PairContact>,
    /// Positions at the last neighbour-list build.
    pos_at_build: Vec<V3>,
    /// Neighbour-list builds in this session.
    rebuilds: u64,
    /// The own spheres the other thread reads and the other's spheres this
    /// one reads, ascending (see [`Part::links`]).
    export: Vec<u32>,
    import: Vec<u32>,
    /// The walls' constants and the own range's slots of each wall.
    walls: Vec<WallConsts>,
    slots: Vec<Vec<WallSlot>>,
    /// The forces of the own contributing slots in this step, by wall.
    pub(super) wall_f: Vec<Vec<V3>>,
    /// Own bonds broken in this step.
    pub(super) broken: Vec<Broken>,
    /// Whether an own sphere has used up half the skin (after a drift).
    pub(super) moved: bool,
    /// Seconds spent on the steps and waiting at the step barrier.
    pub(super) busy: f64,
    pub(super) waited: f64,
}

impl Part {
    /// The share of `own`, with `p` the helper's copy of the spheres
    /// (`None`: main, which takes the system's).
    pub(super) fn new(
        sys: &mut System,
        own: std::ops::Range<usize>,
        other: std::ops::Range<usize>,
        p: Option<Particles>,
    ) -> Self {
        let (lo, hi) = (own.start, own.end);
        let mine = |k: u32| own.contains(&(k as usize));
        let mut idx = Vec::new();
        let mut bonds = Vec::new();
        let mut bpm = Vec::new();
        for (k, b) in sys.bonds.iter().enumerate() {
            if mine(b.i) || mine(b.j) {
                idx.push(k as u32);
                bonds.push(*b);
                if !sys.bpm.is_empty() {
                    bpm.push(sys.bpm[k]);
                }
            }
        }
        let pairs = sys
            .pairs
            .iter()
            .filter(|c| mine(c.i) || mine(c.j))
            .copied()
            .collect();
        let intact = sys.bonds.iter().map(|b| b.intact).collect();
        let walls = sys.walls.iter().map(WallConsts::of).collect();
        let slots = sys.walls.iter().map(|w| w.slots[lo..hi].to_vec()).collect();
        let orient = match sys.bond_law.kinematics {
            BondKinematics::LammpsTotal => sys
                .bpm_orient
                .for_split(bonds.iter().flat_map(|b: &Bond| [b.i, b.j]).collect()),
            BondKinematics::Incremental => Orientations::default(),
        };
        let p = p.unwrap_or_else(|| std::mem::take(&mut sys.particles));
        let mut part = Part {
            lo,
            hi,
            other,
            p,
            bonds,
            idx,
            bpm,
            orient,
            intact,
            pairs,
            pos_at_build: sys.pos_at_build.clone(),
            rebuilds: 0,
            export: Vec::new(),
            import: Vec::new(),
            wall_f: vec![Vec::new(); sys.walls.len()],
            walls,
            slots,
            broken: Vec::new(),
            moved: false,
            busy: 0.0,
            waited: 0.0,
        };
        part.links();
        part
    }

    /// Lists the ghosts both ways: the own and the other's ends of the
    /// bonds and pairs across the cut. The other thread holds the same
    /// cross bonds and pairs, so its lists are these two swapped.
    fn links(&mut self) {
        let own = self.lo..self.hi;
        let (mut export, mut import) = (Vec::new(), Vec::new());
        let ends = self.bonds.iter().map(|b| (b.i, b.j));
        for (i, j) in ends.chain(self.pairs.iter().map(|c| (c.i, c.j))) {
            match (own.contains(&(i as usize)), own.contains(&(j as usize))) {
                (true, false) => {
                    export.push(i);
                    import.push(j);
                }
                (false, true) => {
                    export.push(j);
                    import.push(i);
                }
                _ => {}
            }
        }
        for l in [&mut export, &mut import] {
            l.sort_unstable();
            l.dedup();
        }
        (self.export, self.import) = (export, import);
    }

    /// Ends a step's work (begun at `t0`) at the step barrier, timing both.
    pub(super) fn clock(&mut self, t0: Instant, barrier: &SpinBarrier) {
        let t1 = Instant::now();
        barrier.wait();
        self.busy += (t1 - t0).as_secs_f64();
        self.waited += t1.elapsed().as_secs_f64();
    }

    /// The own spheres' forces and torques (module docs, 1): bonds, wall
    /// slots, pairs, then the pairs' and walls' outputs; notes the bonds
    /// that break and the contributing slots' forces.
    pub(super) fn forces(&mut self, law: &BondLaw, params: &EngineParams, dt: f64) {
        self.bonds(law, dt);
        for (w, s) in self.walls.iter().zip(self.slots.iter_mut()) {
            wall_pass(*w, self.lo, s, &self.p, dt);
        }
        {
            let intact = &self.intact;
            pair_pass(&mut self.pairs, params, &self.p, dt, |k| intact[k]);
        }
        let (lo, hi) = (self.lo, self.hi);
        let own = |k: usize| (lo..hi).contains(&k);
        let p = &mut self.p;
        let (force, torque) = (&mut p.force, &mut p.torque);
        for c in &self.pairs {
            if !c.touching {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            if own(j) {
                force[j] = vec3::add(force[j], c.out_f_j);
                torque[j] = vec3::add(torque[j], c.out_t_j);
            }
            if own(i) {
                force[i] = vec3::sub(force[i], c.out_f_j);
                torque[i] = vec3::add(torque[i], c.out_t_i);
            }
        }
        for (w, f) in self.slots.iter().zip(self.wall_f.iter_mut()) {
            f.clear();
            for (o, s) in w.iter().enumerate() {
                if !s.contributes() {
                    continue;
                }
                let k = lo + o;
                force[k] = vec3::add(force[k], s.f);
                torque[k] = vec3::add(torque[k], s.t);
                f.push(s.f);
            }
        }
    }

    /// The own bonds, outputs onto the own spheres (zeroed first); notes
    /// the bonds that break.
    fn bonds(&mut self, law: &BondLaw, dt: f64) {
        let (lo, hi) = (self.lo, self.hi);
        let p = &mut self.p;
        p.force[lo..hi].fill(vec3::ZERO);
        p.torque[lo..hi].fill(vec3::ZERO);
        let (ends, force, torque) = Ends::split(p);
        let mut sink = OwnRange {
            force,
            torque,
            lo,
            hi,
        };
        let (bonds, bpm) = (&mut self.bonds, &mut self.bpm);
        let broke = match law.kinematics {
            BondKinematics::LammpsTotal => {
                let orient = Some(&mut self.orient);
                update_bonds_total(bonds, bpm, orient, &mut sink, law, ends, dt)
            }
            BondKinematics::Incremental => update_bonds(bonds, &mut sink, law, ends, dt),
        };
        self.broken.clear();
        if broke > 0 {
            for (b, &k) in self.bonds.iter().zip(&self.idx) {
                if b.broke_now {
                    let e = released_energy(b, law);
                    self.broken
                        .push((k as usize, b.i as usize, b.j as usize, e));
                    self.intact[k as usize] = false;
                }
            }
        }
    }

    /// The second half kick of the own spheres.
    pub(super) fn second_half(&mut self, dt: f64) {
        let r = self.lo..self.hi;
        let p = &mut self.p;
        kick(
            None,
            &mut p.vel[r.clone()],
            &mut p.omega[r.clone()],
            &p.mass[r.clone()],
            &p.inertia[r.clone()],
            &p.force[r.clone()],
            &p.torque[r],
            dt,
        );
        self.moved = false;
    }

    /// The next step's half kick and drift of the own spheres, the walls'
    /// constants' move, and whether an own sphere has used up half the
    /// skin.
    pub(super) fn first_half(&mut self, dt: f64, skin: f64) {
        let r = self.lo..self.hi;
        let p = &mut self.p;
        kick(
            Some(&mut p.pos[r.clone()]),
            &mut p.vel[r.clone()],
            &mut p.omega[r.clone()],
            &p.mass[r.clone()],
            &p.inertia[r.clone()],
            &p.force[r.clone()],
            &p.torque[r.clone()],
            dt,
        );
        move_wall_consts(&mut self.walls, dt);
        self.moved = moved(&p.pos[r.clone()], &self.pos_at_build[r], skin);
    }

    /// Fills `o` with the step's hand-over (see [`Post`]).
    pub(super) fn post(&self, o: &mut Post, what: Spheres) {
        let p = &self.p;
        o.pos.clear();
        o.vel.clear();
        o.omega.clear();
        match what {
            Spheres::Ghosts => {
                for &k in &self.export {
                    let k = k as usize;
                    o.pos.push(p.pos[k]);
                    o.vel.push(p.vel[k]);
                    o.omega.push(p.omega[k]);
                }
            }
            Spheres::Whole => {
                let r = self.lo..self.hi;
                o.pos.extend_from_slice(&p.pos[r.clone()]);
                o.vel.extend_from_slice(&p.vel[r.clone()]);
                o.omega.extend_from_slice(&p.omega[r]);
            }
            Spheres::None => {}
        }
        o.moved = self.moved;
        o.broken.clone_from(&self.broken);
        o.wall_f.clone_from(&self.wall_f);
    }

    /// Takes the other thread's spheres from its hand-over `o`.
    pub(super) fn take(&mut self, o: &Post, what: Spheres) {
        let p = &mut self.p;
        match what {
            Spheres::Ghosts => {
                for (x, &k) in self.import.iter().enumerate() {
                    let k = k as usize;
                    p.pos[k] = o.pos[x];
                    p.vel[k] = o.vel[x];
                    p.omega[k] = o.omega[x];
                }
            }
            Spheres::Whole => {
                let r = self.other.clone();
                p.pos[r.clone()].copy_from_slice(&o.pos);
                p.vel[r.clone()].copy_from_slice(&o.vel);
                p.omega[r].copy_from_slice(&o.omega);
            }
            Spheres::None => {}
        }
    }

    /// Rebuilds the neighbour list from the full positions (after a swap of
    /// the ranges), keeps the pairs touching the own range (their history
    /// comes from the own old pairs, which hold every such pair's) and
    /// re-lists the ghosts.
    pub(super) fn rebuild(&mut self, params: &EngineParams, bond_of: &HashMap<(u32, u32), u32>) {
        let intact = &self.intact;
        rebuild_list(
            &self.p,
            params,
            bond_of,
            &|k| intact[k],
            &mut self.pairs,
            &mut self.pos_at_build,
            &mut self.rebuilds,
        );
        let own = self.lo..self.hi;
        self.pairs
            .retain(|c| own.contains(&(c.i as usize)) || own.contains(&(c.j as usize)));
        self.links();
    }

    /// Writes the bonds, pairs, wall slots and spheres back into `sys`:
    /// main's (range `0..c`) first, whose copy of the spheres becomes the
    /// system's, then the helper's, which adds its range and the pairs
    /// only it holds.
    pub(super) fn finish(self, sys: &mut System) {
        for (b, &k) in self.bonds.iter().zip(&self.idx) {
            sys.bonds[k as usize] = *b;
        }
        for (s, &k) in self.bpm.iter().zip(&self.idx) {
            sys.bpm[k as usize] = *s;
        }
        for (w, s) in sys.walls.iter_mut().zip(&self.slots) {
            w.slots[self.lo..self.hi].copy_from_slice(s);
        }
        if self.lo == 0 {
            sys.particles = self.p;
            sys.pairs = self.pairs;
            sys.pos_at_build = self.pos_at_build;
            sys.rebuilds += self.rebuilds;
        } else {
            let r = self.lo..self.hi;
            let (d, s) = (&mut sys.particles, &self.p);
            d.pos[r.clone()].copy_from_slice(&s.pos[r.clone()]);
            d.vel[r.clone()].copy_from_slice(&s.vel[r.clone()]);
            d.omega[r.clone()].copy_from_slice(&s.omega[r.clone()]);
            d.force[r.clone()].copy_from_slice(&s.force[r.clone()]);
            d.torque[r].copy_from_slice(&s.torque[self.lo..self.hi]);
            // main holds every pair with i < c (sorted: these come after)
            let lo = self.lo as u32;
            sys.pairs
                .extend(self.pairs.iter().filter(|c| c.i >= lo).copied());
        }
    }
}

/// Moves the walls' constants as [`move_walls`] moves the walls.
fn move_wall_consts(walls: &mut [WallConsts], dt: f64) {
    for w in walls {
        let v = w.velocity;
        vec3::axpy(&mut w.point, dt, v);
    }
}

/// Adds each bond's output only onto the spheres of `lo..hi`, with the
/// operations of `Accumulate`.
struct OwnRange<'a> {
    force: &'a mut [V3],
    torque: &'a mut [V3],
    lo: usize,
    hi: usize,
}

impl BondSink for OwnRange<'_> {
    #[inline(always)]
    fn live(&mut self, _k: usize, i: usize, j: usize, f_j: V3, t_i: V3, t_j: V3) {
        if (self.lo..self.hi).contains(&j) {
            self.force[j] = vec3::add(self.force[j], f_j);
            self.torque[j] = vec3::add(self.torque[j], t_j);
        }
        if (self.lo..self.hi).contains(&i) {
            self.force[i] = vec3::sub(self.force[i], f_j);
            self.torque[i] = vec3::add(self.torque[i], t_i);
        }
    }
    #[inline(always)]
    fn dead(&mut self, _k: usize) {}
}
