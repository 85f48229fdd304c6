//! VTK output for ParaView: per frame `spheres_NNNNN.vtp` (the spheres as
//! points with radius, velocity, force and broken-bond count) and
//! `bonds_NNNNN.vtp` (the bonds as lines between sphere centres, cell field
//! `intact` = 1 or 0), VTK XML PolyData in ASCII, and the series file
//! `frames.pvd` that lists every frame with the **plate travel (mm) as its
//! time**, parts 0 (spheres) and 1 (bonds): open `frames.pvd` in ParaView
//! and the time slider moves the plate.
//!
//! Formats: VTK's "VTK File Formats" (XML PolyData: `Points`, `Verts`,
//! `Lines` with `connectivity` and `offsets`, `PointData`, `CellData`) and
//! ParaView's PVD collection (`<VTKFile type="Collection">`, one `DataSet`
//! per file with `timestep`, `part` and `file`). ParaView's PVD reader
//! reads XML files only, hence `.vtp` rather than legacy `.vtk`.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::DemError;
use super::integrator::System;

/// The series file of a run's frames.
pub const SERIES_FILE: &str = "frames.pvd";

/// Whether `name` is a file of [`write_frame`] or [`FrameSeries`]
/// (`spheres_NNNNN.vtp`, `bonds_NNNNN.vtp`, [`SERIES_FILE`], or the
/// frames of the same names in the legacy `.vtk` format).
fn is_frame_name(name: &str) -> bool {
    name == SERIES_FILE
        || ["spheres_", "bonds_"].iter().any(|p| {
            name.strip_prefix(p)
                .and_then(|r| r.strip_suffix(".vtp").or_else(|| r.strip_suffix(".vtk")))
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

/// One `<DataArray>` of `n_comp` components, values space separated.
fn array<T: std::fmt::Display>(
    s: &mut String,
    ty: &str,
    name: Option<&str>,
    n_comp: usize,
    values: impl Iterator<Item = T>,
) {
    let _ = write!(s, "<DataArray type=\"{ty}\"");
    if let Some(n) = name {
        let _ = write!(s, " Name=\"{n}\"");
    }
    if n_comp > 1 {
        let _ = write!(s, " NumberOfComponents=\"{n_comp}\"");
    }
    s.push_str(" format=\"ascii\">\n");
    for (k, v) in values.enumerate() {
        let _ = write!(s, "{v}");
        s.push(if (k + 1) % (3 * n_comp.max(1)) == 0 {
            '\n'
        } else {
            ' '
        });
    }
    s.push_str("\n</DataArray>\n");
}

/// An `f64` in shortest exponent form (exact round trip).
struct E(f64);

impl std::fmt::Display for E {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:e}", self.0)
    }
}

fn points(s: &mut String, sys: &System) {
    s.push_str("<Points>\n");
    array(
        s,
        "Float64",
        None,
        3,
        sys.particles
            .pos
            .iter()
            .flat_map(|x| x.iter().map(|v| E(*v))),
    );
    s.push_str("</Points>\n");
}

const HEAD: &str = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n";
const TAIL: &str = "</Piece>\n</PolyData>\n</VTKFile>\n";

/// Writes frame `frame` of `sys` into `dir` (`spheres_NNNNN.vtp`,
/// `bonds_NNNNN.vtp`).
pub fn write_frame(dir: &Path, frame: usize, sys: &System) -> Result<(), DemError> {
    let p = &sys.particles;
    let n = p.len();
    let mut s = String::with_capacity(200 * n);
    s.push_str(HEAD);
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    array(
        &mut s,
        "Float64",
        Some("radius"),
        1,
        p.radius.iter().map(|r| E(*r)),
    );
    array(
        &mut s,
        "Int32",
        Some("broken_bonds"),
        1,
        p.broken_bonds.iter(),
    );
    array(
        &mut s,
        "Float64",
        Some("velocity"),
        3,
        p.vel.iter().flat_map(|v| v.iter().map(|c| E(*c))),
    );
    array(
        &mut s,
        "Float64",
        Some("force"),
        3,
        p.force.iter().flat_map(|v| v.iter().map(|c| E(*c))),
    );
    s.push_str("</PointData>\n");
    points(&mut s, sys);
    s.push_str("<Verts>\n");
    array(&mut s, "Int64", Some("connectivity"), 1, 0..n);
    array(&mut s, "Int64", Some("offsets"), 1, 1..=n);
    s.push_str("</Verts>\n");
    s.push_str(TAIL);
    write_all(&dir.join(format!("spheres_{frame:05}.vtp")), &s)?;

    let nb = sys.bonds.len();
    let mut b = String::with_capacity(40 * nb + 100 * n);
    b.push_str(HEAD);
    let _ = writeln!(
        b,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"{nb}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    b.push_str("<CellData Scalars=\"intact\">\n");
    array(
        &mut b,
        "Int32",
        Some("intact"),
        1,
        sys.bonds.iter().map(|bd| u8::from(bd.intact)),
    );
    b.push_str("</CellData>\n");
    points(&mut b, sys);
    b.push_str("<Lines>\n");
    array(
        &mut b,
        "Int64",
        Some("connectivity"),
        1,
        sys.bonds.iter().flat_map(|bd| [bd.i, bd.j]),
    );
    array(&mut b, "Int64", Some("offsets"), 1, (1..=nb).map(|k| 2 * k));
    b.push_str("</Lines>\n");
    b.push_str(TAIL);
    write_all(&dir.join(format!("bonds_{frame:05}.vtp")), &b)
}

/// The frames of one run and their series file: [`FrameSeries::write`]
/// writes the next frame and rewrites [`SERIES_FILE`] with every frame so
/// far (so an interrupted run still opens as a series).
#[derive(Debug, Clone)]
pub struct FrameSeries {
    dir: PathBuf,
    /// Plate travel of each frame written, mm.
    travels_mm: Vec<f64>,
}

impl FrameSeries {
    /// A series writing into `dir`.
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            travels_mm: Vec::new(),
        }
    }

    /// The plate travel of each frame written so far, mm.
    pub fn travels_mm(&self) -> &[f64] {
        &self.travels_mm
    }

    /// Writes `sys` as the next frame, at plate travel `travel_mm`, and the
    /// series file.
    pub fn write(&mut self, sys: &System, travel_mm: f64) -> Result<(), DemError> {
        let frame = self.travels_mm.len();
        write_frame(&self.dir, frame, sys)?;
        self.travels_mm.push(travel_mm);
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<!-- fertibond compression frames: timestep = plate travel (mm); part 0 = spheres, part 1 = bonds -->\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
        );
        for (k, t) in self.travels_mm.iter().enumerate() {
            for (part, stem) in [(0, "spheres"), (1, "bonds")] {
                let _ = writeln!(
                    s,
                    "<DataSet timestep=\"{}\" group=\"\" part=\"{part}\" file=\"{stem}_{k:05}.vtp\"/>",
                    E(*t)
                );
            }
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        write_all(&self.dir.join(SERIES_FILE), &s)
    }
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
        for n in [
            "spheres_00000.vtk",
            "bonds_01234.vtk",
            "spheres_00001.vtp",
            "bonds_00002.vtp",
            "frames.pvd",
        ] {
            assert!(is_frame_name(n), "{n}");
        }
        for n in [
            "spheres_.vtk",
            "spheres_00a01.vtk",
            "bonds_00001.vtk.bak",
            "bonds_00001.vtp.bak",
            "other.pvd",
            "mesh.vtk",
            "curve.csv",
        ] {
            assert!(!is_frame_name(n), "{n}");
        }
    }
}
