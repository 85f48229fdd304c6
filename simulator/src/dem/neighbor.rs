//! Neighbour search: a hashed cell grid builds the list of candidate pairs
//! closer than `R_i + R_j + skin`; the list is rebuilt when some sphere has
//! moved more than `skin / 2` since the last build, so no contact can be
//! missed in between. When bonded spheres feel no Hertz contact, pairs with
//! an intact bond are left out (and the list is rebuilt when a bond breaks).
//! Pairs are kept sorted by `(i, j)`, `i < j`, and the
//! tangential history of pairs present in both lists is carried over.

use std::collections::HashMap;

use super::contact_sphere_sphere::PairContact;
use super::particles::Particles;
use super::vec3::{self, V3};

/// Builds the sorted candidate pair list. `bond_of` maps `(i, j)` to a bond
/// index; with `exclude_bonded`, pairs whose bond holds (`intact(k)`) are
/// left out.
pub(crate) fn build_pairs(
    p: &Particles,
    skin: f64,
    bond_of: &HashMap<(u32, u32), u32>,
    exclude_bonded: Option<&dyn Fn(usize) -> bool>,
    old: &[PairContact],
) -> Vec<PairContact> {
    let n = p.len();
    if n == 0 {
        return Vec::new();
    }
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let cell = 2.0 * rmax + skin;
    let key = |x: V3| -> (i64, i64, i64) {
        (
            (x[0] / cell).floor() as i64,
            (x[1] / cell).floor() as i64,
            (x[2] / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for k in 0..n {
        grid.entry(key(p.pos[k])).or_default().push(k as u32);
    }
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for i in 0..n {
        let (cx, cy, cz) = key(p.pos[i]);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &j in list {
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            let cut = p.radius[i] + p.radius[j] + skin;
                            if vec3::norm2(vec3::sub(p.pos[j], p.pos[i])) < cut * cut {
                                pairs.push((i as u32, j as u32));
                            }
                        }
                    }
                }
            }
        }
    }
    pairs.sort_unstable();
    let mut out = Vec::with_capacity(pairs.len());
    let mut o = 0;
    for (i, j) in pairs {
        let bond = bond_of.get(&(i, j)).copied().unwrap_or(u32::MAX);
        if let Some(intact) = exclude_bonded {
            if bond != u32::MAX && intact(bond as usize) {
                continue;
            }
        }
        let mut c = PairContact::new(i, j, bond);
        while o < old.len() && (old[o].i, old[o].j) < (i, j) {
            o += 1;
        }
        if o < old.len() && (old[o].i, old[o].j) == (i, j) {
            c.xi = old[o].xi;
        }
        out.push(c);
    }
    out
}
