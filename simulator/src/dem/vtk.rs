//! Legacy-format VTK output for ParaView: one `spheres_NNNNN.vtk` (points
//! with radius, velocity, force and broken-bond count) and one
//! `bonds_NNNNN.vtk` (lines with `intact` = 1 or 0) per frame.

use std::io::Write;
use std::path::Path;

use super::error::DemError;
use super::integrator::System;

/// Writes frame `frame` of `sys` into `dir`.
pub fn write_frame(dir: &Path, frame: usize, sys: &System) -> Result<(), DemError> {
    let p = &sys.particles;
    let n = p.len();
    let sp = dir.join(format!("spheres_{frame:05}.vtk"));
    let mut s = String::with_capacity(200 * n);
    s.push_str("# vtk DataFile Version 3.0\nfertibond spheres\nASCII\nDATASET POLYDATA\n");
    s.push_str(&format!("POINTS {n} double\n"));
    for x in &p.pos {
        s.push_str(&format!("{:e} {:e} {:e}\n", x[0], x[1], x[2]));
    }
    s.push_str(&format!("VERTICES {n} {}\n", 2 * n));
    for k in 0..n {
        s.push_str(&format!("1 {k}\n"));
    }
    s.push_str(&format!(
        "POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default\n"
    ));
    for r in &p.radius {
        s.push_str(&format!("{r:e}\n"));
    }
    s.push_str("SCALARS broken_bonds int 1\nLOOKUP_TABLE default\n");
    for b in &p.broken_bonds {
        s.push_str(&format!("{b}\n"));
    }
    s.push_str("VECTORS velocity double\n");
    for v in &p.vel {
        s.push_str(&format!("{:e} {:e} {:e}\n", v[0], v[1], v[2]));
    }
    s.push_str("VECTORS force double\n");
    for f in &p.force {
        s.push_str(&format!("{:e} {:e} {:e}\n", f[0], f[1], f[2]));
    }
    write_all(&sp, &s)?;
    let nb = sys.bonds.len();
    let mut b = String::with_capacity(40 * nb + 200 * n);
    b.push_str("# vtk DataFile Version 3.0\nfertibond bonds\nASCII\nDATASET POLYDATA\n");
    b.push_str(&format!("POINTS {n} double\n"));
    for x in &p.pos {
        b.push_str(&format!("{:e} {:e} {:e}\n", x[0], x[1], x[2]));
    }
    b.push_str(&format!("LINES {nb} {}\n", 3 * nb));
    for bd in &sys.bonds {
        b.push_str(&format!("2 {} {}\n", bd.i, bd.j));
    }
    b.push_str(&format!(
        "CELL_DATA {nb}\nSCALARS intact int 1\nLOOKUP_TABLE default\n"
    ));
    for bd in &sys.bonds {
        b.push_str(if bd.intact { "1\n" } else { "0\n" });
    }
    write_all(&dir.join(format!("bonds_{frame:05}.vtk")), &b)
}

fn write_all(path: &Path, s: &str) -> Result<(), DemError> {
    let mut f = std::fs::File::create(path).map_err(|e| DemError::io(path, e))?;
    f.write_all(s.as_bytes()).map_err(|e| DemError::io(path, e))
}
