//! Sphere packings of a cylinder and bond formation.
//!
//! The cylinder has its axis along x, from x = 0 to L, centred on y = z = 0.
//! Sphere centres are kept inside the cylinder of radius `D/2 - R` between
//! `x = R` and `x = L - R`, so every sphere lies inside the `D x L`
//! envelope (as in the LAMMPS peer deck).
//!
//! - [`fcc`]: the face-centred cubic lattice of touching spheres (cube edge
//!   `2 sqrt(2) R`, first x-plane at `x = R`), generated exactly as the
//!   peer deck's `lattice fcc ... origin R/a 0 0` + `create_atoms` in a
//!   cylinder region (1e-9 m tolerance). Same sphere set as the peer's
//!   `data/init_r05.data` and `init_r03.data.gz`.
//! - [`random_dense`]: a seeded, deterministic dense random packing. `N =
//!   round(phi V_envelope / V_sphere)` centres are drawn uniformly in the
//!   centre region (ChaCha8 stream from the seed), then overlaps are
//!   removed by iterated Jacobi projection (each overlapping pair is pushed
//!   apart along its normal by half the overlap each, and centres are
//!   projected back into the centre region) until the largest overlap is
//!   below `1e-4 R`. A draw that is still overlapping after 20 000 sweeps
//!   (it has jammed) is retried with a fresh draw: attempt `k = 1, 2, ...,
//!   PACKING_ATTEMPTS - 1` draws from the same seed's ChaCha8 stream number
//!   `k` (`set_stream(k)`), so the retries are deterministic and a seed
//!   whose first draw packs gets exactly that draw (attempt 0; the
//!   golden-hash and cache tests pin such packings). When every attempt
//!   fails the error names the sphere count, the pellet, the target fraction, the
//!   smallest remaining overlap and the likely cause.
//! - [`bonds_within`]: bonds between every pair whose centre distance is
//!   below `factor (R_i + R_j)` (the peer: 1.1).

use std::collections::HashMap;

use rand::{Rng, SeedableRng};

use super::error::DemError;
use super::vec3::{self, V3};

/// FCC lattice sites of touching spheres of radius `r` inside the cylinder
/// (all lengths in m). Sorted by (x, y, z).
pub fn fcc(r: f64, diameter: f64, length: f64) -> Vec<V3> {
    let a = 2.0 * 2f64.sqrt() * r;
    let ox = r / a;
    let rc = diameter / 2.0 - r + 1e-9;
    let (xlo, xhi) = (r - 1e-9, length - r + 1e-9);
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let nx = (length / a).ceil() as i64 + 2;
    let ny = (diameter / a).ceil() as i64 + 2;
    let mut out = Vec::new();
    for i in -2..=nx {
        for j in -ny..=ny {
            for k in -ny..=ny {
                for b in &basis {
                    let x = a * (i as f64 + b[0] + ox);
                    let y = a * (j as f64 + b[1]);
                    let z = a * (k as f64 + b[2]);
                    if x >= xlo && x <= xhi && (y * y + z * z).sqrt() <= rc {
                        out.push([x, y, z]);
                    }
                }
            }
        }
    }
    out.sort_by(|p, q| p.partial_cmp(q).unwrap_or(std::cmp::Ordering::Equal));
    out
}

fn grid_of(pos: &[V3], cell: f64) -> HashMap<(i64, i64, i64), Vec<usize>> {
    let mut g: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (k, x) in pos.iter().enumerate() {
        g.entry(cell_key(*x, cell)).or_default().push(k);
    }
    g
}

fn cell_key(x: V3, cell: f64) -> (i64, i64, i64) {
    (
        (x[0] / cell).floor() as i64,
        (x[1] / cell).floor() as i64,
        (x[2] / cell).floor() as i64,
    )
}

/// Calls `f(i, j, d)` for every pair `i < j` closer than `cut`, in sorted order.
fn pairs_within(pos: &[V3], cut: f64, mut f: impl FnMut(usize, usize, V3)) {
    let g = grid_of(pos, cut);
    let mut list = Vec::new();
    for (i, x) in pos.iter().enumerate() {
        let (cx, cy, cz) = cell_key(*x, cut);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = g.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &j in v {
                            if j > i && vec3::norm2(vec3::sub(pos[j], *x)) < cut * cut {
                                list.push((i, j));
                            }
                        }
                    }
                }
            }
        }
    }
    list.sort_unstable();
    for (i, j) in list {
        f(i, j, vec3::sub(pos[j], pos[i]));
    }
}

/// Random draws tried per packing (see the module docs).
pub const PACKING_ATTEMPTS: u64 = 8;

/// Bulk random close packing fraction (Scott & Kilgour 1969), the limit
/// quoted when a packing fails.
const RANDOM_CLOSE_PACKING: f64 = 0.64;

/// Seeded dense random packing of spheres of radius `r` at solid fraction
/// `phi` of the envelope (see the module docs).
pub fn random_dense(
    r: f64,
    diameter: f64,
    length: f64,
    phi: f64,
    seed: u64,
) -> Result<Vec<V3>, DemError> {
    let v_env = std::f64::consts::PI * diameter * diameter / 4.0 * length;
    let v_s = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let n = (phi * v_env / v_s).round() as usize;
    if n == 0 {
        return Err(DemError::Packing(format!(
            "a solid fraction of {phi} holds no sphere of radius {r:e} m"
        )));
    }
    let mut best = f64::INFINITY;
    for attempt in 0..PACKING_ATTEMPTS {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        if attempt > 0 {
            rng.set_stream(attempt);
        }
        match relax(r, diameter, length, n, &mut rng) {
            Ok(pos) => return Ok(pos),
            Err(worst) => best = best.min(worst),
        }
    }
    let why = if phi >= RANDOM_CLOSE_PACKING {
        format!("the target fraction is at or above random close packing ({RANDOM_CLOSE_PACKING})")
    } else {
        format!(
            "the pellet is too small for {n} spheres at this fraction: it is only {:.1} sphere diameters across \
             and {:.1} long, and the walls lower the densest random packing below the bulk {RANDOM_CLOSE_PACKING}",
            diameter / (2.0 * r),
            length / (2.0 * r)
        )
    };
    Err(DemError::Packing(format!(
        "could not pack {n} spheres of radius {:.4} mm into a {:.3} mm x {:.3} mm cylinder at solid fraction {phi} \
         (seed {seed}, {PACKING_ATTEMPTS} draws of 20000 sweeps each): the smallest remaining largest overlap is {:.2e} \
         of the radius (tolerance 1e-4); likely cause: {why}; lower pellet.packing_fraction or the sphere radius",
        r * 1e3,
        diameter * 1e3,
        length * 1e3,
        best / r
    )))
}

/// One draw of `n` centres from `rng` and its overlap removal; `Err` holds
/// the largest overlap (m) left after the last sweep.
fn relax(
    r: f64,
    diameter: f64,
    length: f64,
    n: usize,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Result<Vec<V3>, f64> {
    let rc = diameter / 2.0 - r;
    let (xlo, xhi) = (r, length - r);
    let mut pos: Vec<V3> = Vec::with_capacity(n);
    while pos.len() < n {
        let x = rng.gen_range(xlo..=xhi);
        let y = rng.gen_range(-rc..=rc);
        let z = rng.gen_range(-rc..=rc);
        if y * y + z * z <= rc * rc {
            pos.push([x, y, z]);
        }
    }
    let project = |p: &mut V3| {
        p[0] = p[0].clamp(xlo, xhi);
        let rr = (p[1] * p[1] + p[2] * p[2]).sqrt();
        if rr > rc {
            p[1] *= rc / rr;
            p[2] *= rc / rr;
        }
    };
    let tol = 1e-4 * r;
    let d0 = 2.0 * r;
    // flat cell grid over the centre region (cell edge 2R)
    let nx = ((xhi - xlo) / d0).floor().max(0.0) as usize + 1;
    let nyz = ((2.0 * rc) / d0).floor().max(0.0) as usize + 1;
    let cell_of = |p: &V3| -> (usize, usize, usize) {
        let cx = (((p[0] - xlo) / d0).floor().max(0.0) as usize).min(nx - 1);
        let cy = (((p[1] + rc) / d0).floor().max(0.0) as usize).min(nyz - 1);
        let cz = (((p[2] + rc) / d0).floor().max(0.0) as usize).min(nyz - 1);
        (cx, cy, cz)
    };
    let ncell = nx * nyz * nyz;
    let mut head = vec![usize::MAX; ncell];
    let mut next = vec![usize::MAX; n];
    let mut disp = vec![vec3::ZERO; n];
    let mut worst = f64::INFINITY;
    for _it in 0..20_000 {
        head.iter_mut().for_each(|h| *h = usize::MAX);
        for (k, p) in pos.iter().enumerate() {
            let (cx, cy, cz) = cell_of(p);
            let c = (cx * nyz + cy) * nyz + cz;
            next[k] = head[c];
            head[c] = k;
        }
        disp.iter_mut().for_each(|d| *d = vec3::ZERO);
        worst = 0.0f64;
        for i in 0..n {
            let (cx, cy, cz) = cell_of(&pos[i]);
            for ax in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for ay in cy.saturating_sub(1)..=(cy + 1).min(nyz - 1) {
                    for az in cz.saturating_sub(1)..=(cz + 1).min(nyz - 1) {
                        let mut j = head[(ax * nyz + ay) * nyz + az];
                        while j != usize::MAX {
                            if j > i {
                                let d = vec3::sub(pos[j], pos[i]);
                                let d2 = vec3::norm2(d);
                                if d2 < d0 * d0 {
                                    let dist = d2.sqrt();
                                    let ov = d0 - dist;
                                    worst = worst.max(ov);
                                    let nrm = if dist > 0.0 {
                                        vec3::scale(d, 1.0 / dist)
                                    } else {
                                        [1.0, 0.0, 0.0]
                                    };
                                    // push 10 % further than needed to speed up convergence
                                    let s = 0.55 * ov;
                                    vec3::axpy(&mut disp[j], s, nrm);
                                    vec3::axpy(&mut disp[i], -s, nrm);
                                }
                            }
                            j = next[j];
                        }
                    }
                }
            }
        }
        if worst < tol {
            return Ok(pos);
        }
        for (p, d) in pos.iter_mut().zip(&disp) {
            *p = vec3::add(*p, *d);
            project(p);
        }
    }
    Err(worst)
}

/// Bonds between all pairs with centre distance below `factor (R_i + R_j)`;
/// equal radii `r` assumed for the search cut-off. Returns sorted `(i, j)`.
pub fn bonds_within(pos: &[V3], radius: &[f64], factor: f64) -> Vec<(u32, u32)> {
    let rmax = radius.iter().cloned().fold(0.0, f64::max);
    let mut out = Vec::new();
    pairs_within(pos, factor * 2.0 * rmax, |i, j, d| {
        let cut = factor * (radius[i] + radius[j]);
        if vec3::norm2(d) < cut * cut {
            out.push((i as u32, j as u32));
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The default pellet (R = 0.5 mm, 6 x 10 mm, 0.55): seed 103 jams on
    /// its first draw (the `bbd-26` failure of the quick regeneration); the
    /// retry packs it, and a seed whose first draw succeeds is unchanged.
    #[test]
    fn a_jammed_draw_is_retried_and_first_draws_are_unchanged() {
        let (r, d, l, phi) = (0.5e-3, 6e-3, 10e-3, 0.55);
        let n = (phi * std::f64::consts::PI * d * d / 4.0 * l
            / (4.0 / 3.0 * std::f64::consts::PI * r * r * r))
            .round() as usize;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(103);
        assert!(
            relax(r, d, l, n, &mut rng).is_err(),
            "seed 103's first draw packs"
        );
        let pos = random_dense(r, d, l, phi, 103).expect("retried packing");
        assert_eq!(pos.len(), n);
        for i in 0..n {
            for j in i + 1..n {
                let dist = vec3::norm2(vec3::sub(pos[j], pos[i])).sqrt();
                assert!(dist > 2.0 * r - 1e-4 * r, "{i} {j} overlap");
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let first = relax(r, d, l, n, &mut rng).expect("seed 1's first draw packs");
        assert_eq!(random_dense(r, d, l, phi, 1).unwrap(), first);
    }

    #[test]
    fn a_packing_that_cannot_succeed_says_why() {
        let e = random_dense(0.5e-3, 2.2e-3, 3e-3, 0.66, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("spheres of radius 0.5000 mm"), "{e}");
        assert!(e.contains("random close packing"), "{e}");
        assert!(e.contains("8 draws"), "{e}");
    }
}
