//! ParaView output read back by an independent reader (the `vtkio` crate):
//! a compression run's `.vtp` frames hold one point per sphere, one line per
//! bond between the right spheres and a broken-bond field that matches the
//! run's curve, and `frames.pvd` lists every frame with the plate travel as
//! its time.

use fertibond::dem::{CompressionConfig, CompressionTest};
use vtkio::model::{Attribute, DataSet, Piece};

/// A small pellet that breaks bonds within a short travel, with frames
/// every 0.25 mm.
fn small() -> CompressionConfig {
    let mut c = fertibond_validation::small_pellet();
    c.vtk_every_mm = Some(0.25);
    c
}

fn piece(path: &std::path::Path) -> vtkio::model::PolyDataPiece {
    let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("{}: not PolyData", path.display());
    };
    assert_eq!(pieces.len(), 1);
    match pieces.into_iter().next() {
        Some(Piece::Inline(p)) => *p,
        _ => panic!("{}: piece not inline", path.display()),
    }
}

fn int_array(attrs: &[Attribute], name: &str) -> Vec<i64> {
    attrs
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name => d.data.clone().cast_into::<i64>(),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no array {name}"))
}

#[test]
fn frames_read_back_with_vtkio_and_match_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let test = CompressionTest::new(small())
        .expect("config")
        .with_vtk(dir.path());
    let n_spheres = test.system().particles.len();
    let bonds: Vec<(usize, usize)> = test
        .system()
        .bonds
        .iter()
        .map(|b| (b.i as usize, b.j as usize))
        .collect();
    let r = test.run(&mut ()).expect("run");
    // the series file: one timestep per frame, two parts each
    let pvd = std::fs::read_to_string(dir.path().join("frames.pvd")).expect("frames.pvd");
    let times: Vec<f64> = pvd
        .lines()
        .filter(|l| l.contains("part=\"0\""))
        .map(|l| {
            let t = l.split("timestep=\"").nth(1).expect("timestep");
            t[..t.find('"').expect("quote")].parse().expect("travel")
        })
        .collect();
    assert!(times.len() >= 5, "{} frames", times.len());
    assert!(times.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(times[0], 0.0);
    let mut broken_seen = 0;
    for (k, t) in times.iter().enumerate() {
        let spheres = piece(&dir.path().join(format!("spheres_{k:05}.vtp")));
        assert_eq!(spheres.num_points(), n_spheres, "frame {k}");
        let b = piece(&dir.path().join(format!("bonds_{k:05}.vtp")));
        assert_eq!(b.num_points(), n_spheres);
        let (conn, offsets) = b.lines.clone().expect("lines").into_xml();
        assert_eq!(offsets.len(), bonds.len(), "one line per bond");
        for (q, (i, j)) in bonds.iter().enumerate() {
            assert_eq!((conn[2 * q] as usize, conn[2 * q + 1] as usize), (*i, *j));
        }
        let intact = int_array(&b.data.cell, "intact");
        assert_eq!(intact.len(), bonds.len());
        let broken = intact.iter().filter(|v| **v == 0).count();
        // the curve row of the same state (frames are written between rows)
        let row = r
            .curve
            .iter()
            .find(|c| (c.displacement_mm - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no curve row at {t} mm"));
        assert_eq!(broken, row.broken_bonds, "frame {k} at {t} mm");
        assert_eq!(bonds.len() - broken, row.intact_bonds);
        // each broken bond counts once on each of its spheres
        let per_sphere: i64 = int_array(&spheres.data.point, "broken_bonds").iter().sum();
        assert_eq!(per_sphere as usize, 2 * broken);
        broken_seen = broken_seen.max(broken);
    }
    assert!(
        broken_seen > 0,
        "the run broke no bond: the check would be vacuous"
    );
    // a rerun into the same folder starts from a clean slate
    let removed = fertibond::dem::vtk::remove_frames(dir.path()).expect("remove");
    assert_eq!(removed, 2 * times.len() + 1);
}
