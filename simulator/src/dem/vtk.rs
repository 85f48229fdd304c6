//! Legacy-format VTK output for ParaView: one `spheres_NNNNN.vtk` (points
//! with radius, velocity, force and broken-bond count) and one
//! `bonds_NNNNN.vtk` (lines with `intact` = 1 or 0) per frame.

use std::io::Write;
use std::path::Path;

use super::error::DemError;
use super::integrator::System;

/// Whether `name` is a frame file of [`write_frame`]
/// (`spheres_NNNNN.vtk` or `bonds_NNNNN.vtk`).
fn is_frame_name(name: &str) -> bool {
    ["spheres_", "bonds_"].iter().any(|p| {
        name.strip_prefix(p)
            .and_then(|r| r.strip_suffix(".vtk"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// Removes the frame files of an earlier run from `dir` (nothing else), so
/// that a rerun into the same folder cannot leave frames that are not its
/// own; returns how many were removed. A missing `dir` has none.
pub fn remove_frames(dir: &Path) -> Result<usize, DemError> {
    let io = |e: std::io::Error| DemError::io(dir, e);
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(io(e)),
    };
    let mut removed = 0;
    for e in entries {
        let e = e.map_err(io)?;
        if e.file_name().to_str().is_some_and(is_frame_name) {
            std::fs::remove_file(e.path()).map_err(io)?;
            removed += 1;
        }
    }
    Ok(removed)
}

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

#[cfg(test)]
mod tests {
    use super::is_frame_name;

    #[test]
    fn only_frame_files_are_frame_names() {
        for n in ["spheres_00000.vtk", "bonds_01234.vtk"] {
            assert!(is_frame_name(n), "{n}");
        }
        for n in [
            "spheres_.vtk",
            "spheres_00a01.vtk",
            "bonds_00001.vtk.bak",
            "mesh.vtk",
            "curve.csv",
        ] {
            assert!(!is_frame_name(n), "{n}");
        }
    }
}
