//! What the split's two threads hand each other: the spheres one publishes
//! ([`Spheres`]), a step's hand-over ([`Post`]) and the bonds broken in it
//! ([`Broken`], merged in bond order by [`merge_broken`]).

use super::super::super::vec3::V3;

/// Which spheres a thread publishes.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Spheres {
    /// The own spheres that the other thread reads (see [`Part::links`]).
    Ghosts,
    /// The whole own range.
    Whole,
    /// None (the last step of a session).
    None,
}

/// What one thread hands the other after a step (one of two buffers, by
/// step parity) or for a rebuild: positions, velocities and spins of some
/// own spheres (see [`Spheres`]), whether an own sphere has used up half
/// the skin, the own bonds broken in the step and the forces of the own
/// contributing wall slots, wall by wall, in sphere order.
#[derive(Default)]
pub(super) struct Post {
    pub(super) pos: Vec<V3>,
    pub(super) vel: Vec<V3>,
    pub(super) omega: Vec<V3>,
    pub(super) moved: bool,
    pub(super) broken: Vec<Broken>,
    pub(super) wall_f: Vec<Vec<V3>>,
}

/// A bond broken in this step: `(index, i, j, released energy)`.
pub(super) type Broken = (usize, usize, usize, f64);

/// Both threads' broken bonds in bond order, each once (a bond across the
/// cut is in both lists, with the same values).
pub(super) fn merge_broken(a: &[Broken], b: &[Broken]) -> Vec<Broken> {
    let mut all: Vec<Broken> = a.iter().chain(b).copied().collect();
    all.sort_by_key(|x| x.0);
    all.dedup_by_key(|x| x.0);
    all
}
