//! What every bond law's pass shares: the blocks of [`BLOCK`] bonds with
//! their per-lane arrays ([`Lane`], read and written by [`at`] and [`put`],
//! or [`at_n`] and [`put_n`] for any number of components), the sphere data
//! a pass reads ([`Ends`]) and where it puts each bond's output
//! ([`BondSink`], [`Accumulate`]), and the last loop of a block that
//! writes each bond back and emits its output ([`write_back`]).
//!
//! The two laws, [`super::bond`]'s incremental law and [`super::bond_bpm`]'s
//! total formulation, each hold their own forces and take these from here.
//! The bond state and constants they both read ([`super::bond::Bond`],
//! [`super::bond::BondLaw`] with the failure rule) are defined in
//! [`super::bond`]; `bond_bpm` uses those types, `bond` uses nothing of
//! `bond_bpm`, and this module uses neither (a bond reaches
//! [`write_back`] through the [`LaneBond`] trait).
//!
//! Lane arrays are structure-of-arrays copies of a block's inputs and
//! results, so that a law's straight loops over the lanes vectorise; the
//! accessors only copy values and perform no arithmetic, so they change no
//! bit of any result.

use super::vec3::{self, V3};

/// Bonds are updated in blocks of this many, by every law (8, 16 and 32
/// measured the same within the scatter of the busy test machine).
pub(crate) const BLOCK: usize = 8;

/// One value per bond of a block.
pub(crate) type Lane = [f64; BLOCK];

/// Reads lane `k` of a per-component array as a vector.
#[inline(always)]
pub(crate) fn at(a: &[Lane; 3], k: usize) -> V3 {
    [a[0][k], a[1][k], a[2][k]]
}

/// Writes vector `v` into lane `k` of a per-component array.
#[inline(always)]
pub(crate) fn put(a: &mut [Lane; 3], k: usize, v: V3) {
    a[0][k] = v[0];
    a[1][k] = v[1];
    a[2][k] = v[2];
}

/// Reads lane `k` of an `N`-component array.
#[inline(always)]
pub(crate) fn at_n<const N: usize>(a: &[Lane; N], k: usize) -> [f64; N] {
    std::array::from_fn(|c| a[c][k])
}

/// Writes `v` into lane `k` of an `N`-component array.
#[inline(always)]
pub(crate) fn put_n<const N: usize>(a: &mut [Lane; N], k: usize, v: [f64; N]) {
    for c in 0..N {
        a[c][k] = v[c];
    }
}

/// The sphere data a bond update reads (split from
/// [`super::particles::Particles`] so that the forces can be written at the
/// same time).
#[derive(Clone, Copy)]
pub(crate) struct Ends<'a> {
    pub pos: &'a [V3],
    pub vel: &'a [V3],
    pub omega: &'a [V3],
    pub mass: &'a [f64],
    pub inertia: &'a [f64],
}

impl<'a> Ends<'a> {
    /// All of `p`.
    #[cfg(test)]
    pub fn of(p: &'a super::particles::Particles) -> Self {
        Ends {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            mass: &p.mass,
            inertia: &p.inertia,
        }
    }

    /// What a bond pass reads of `p`, and its force and torque arrays to
    /// write at the same time.
    pub fn split(p: &'a mut super::particles::Particles) -> (Self, &'a mut [V3], &'a mut [V3]) {
        let ends = Ends {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            mass: &p.mass,
            inertia: &p.inertia,
        };
        (ends, &mut p.force, &mut p.torque)
    }
}

/// Where a bond law's pass puts each bond's output.
pub(crate) trait BondSink {
    /// Bond `k` (between spheres `i` and `j`) holds: force `f_j` on j (on i
    /// it is `-f_j`), torques `t_i`, `t_j`. Called in bond order.
    fn live(&mut self, k: usize, i: usize, j: usize, f_j: V3, t_i: V3, t_j: V3);
    /// Bond `k` is broken or broke in this step: it adds nothing.
    fn dead(&mut self, k: usize);
}

/// Adds each bond's output straight onto the spheres' force and torque, in
/// bond order: for every sphere the contributions arrive in the same order
/// as a separate reduction pass over the bonds would add them.
pub(crate) struct Accumulate<'a> {
    pub force: &'a mut [V3],
    pub torque: &'a mut [V3],
}

impl BondSink for Accumulate<'_> {
    #[inline(always)]
    fn live(&mut self, _k: usize, i: usize, j: usize, f_j: V3, t_i: V3, t_j: V3) {
        self.force[j] = vec3::add(self.force[j], f_j);
        self.force[i] = vec3::sub(self.force[i], f_j);
        self.torque[i] = vec3::add(self.torque[i], t_i);
        self.torque[j] = vec3::add(self.torque[j], t_j);
    }
    #[inline(always)]
    fn dead(&mut self, _k: usize) {}
}

/// Each lane's output of a step: the force on sphere j (on i it is the
/// negative) and the torques on i and j.
pub(crate) struct Outputs {
    pub f_j: [Lane; 3],
    pub t_i: [Lane; 3],
    pub t_j: [Lane; 3],
}

impl Outputs {
    /// All lanes zero.
    pub const ZERO: Outputs = Outputs {
        f_j: [[0.0; BLOCK]; 3],
        t_i: [[0.0; BLOCK]; 3],
        t_j: [[0.0; BLOCK]; 3],
    };
}

/// A bond as the last loop of a block ([`write_back`]) sees it; the bond
/// state of both laws ([`super::bond::Bond`]) implements it.
pub(crate) trait LaneBond {
    /// Its spheres i and j.
    fn ends(&self) -> (usize, usize);
    /// Whether it held before this step.
    fn intact(&self) -> bool;
    /// Breaks it in this step.
    fn break_now(&mut self);
}

/// The last loop of a block whose first bond has index `first`: for each
/// bond of `blk` (lane `k`) that held before this step, `store` writes the
/// lane's new state into it and says whether it fails now. A bond that
/// fails breaks and, as one broken before, adds nothing; every other one
/// hands its lane of `out` to `sink`. Returns the number of bonds that
/// broke.
#[inline(always)]
pub(crate) fn write_back<B: LaneBond, S: BondSink + ?Sized>(
    blk: &mut [B],
    first: usize,
    sink: &mut S,
    out: &Outputs,
    mut store: impl FnMut(usize, &mut B) -> bool,
) -> usize {
    let mut broke = 0;
    for (k, b) in blk.iter_mut().enumerate() {
        if !b.intact() {
            sink.dead(first + k);
            continue;
        }
        if store(k, b) {
            b.break_now();
            broke += 1;
            sink.dead(first + k);
            continue;
        }
        let (i, j) = b.ends();
        sink.live(
            first + k,
            i,
            j,
            at(&out.f_j, k),
            at(&out.t_i, k),
            at(&out.t_j, k),
        );
    }
    broke
}

/// One bond's output of a step, as a law's pass hands it to its sink: the
/// force on sphere j (on i it is the negative) and the torques on i and j.
/// A bond
/// that is broken, or broke in this step, is not `live` and adds nothing.
/// (Only the bitwise test stores outputs; the runs add them straight onto
/// the spheres.)
#[cfg(test)]
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct BondOut {
    pub f_j: V3,
    pub t_i: V3,
    pub t_j: V3,
    pub live: bool,
}

/// Stores each bond's output (index `k` relative to the slice's first
/// bond).
#[cfg(test)]
impl BondSink for [BondOut] {
    #[inline(always)]
    fn live(&mut self, k: usize, _i: usize, _j: usize, f_j: V3, t_i: V3, t_j: V3) {
        self[k] = BondOut {
            f_j,
            t_i,
            t_j,
            live: true,
        };
    }
    #[inline(always)]
    fn dead(&mut self, k: usize) {
        self[k].live = false;
    }
}

/// A small deterministic generator (xorshift, no dependency) of values in
/// [-0.5, 0.5), for the laws' bitwise tests.
#[cfg(test)]
pub(crate) fn xorshift(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}
