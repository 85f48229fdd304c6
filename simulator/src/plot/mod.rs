//! Dependency-free SVG charts: x-y charts (lines and markers, with reference
//! lines) and horizontal bar charts. The fit engine's diagnostics
//! ([`crate::fit::plots`]) are built on these; the DEM and regeneration work
//! reuse them for force-displacement curves and the like.
//!
//! ```
//! use fertibond::plot::{Chart, Series};
//! let svg = Chart::new("Load", "displacement (mm)", "load (N)")
//!     .with(Series::line("sim", vec![(0.0, 0.0), (1.0, 50.0), (1.4, 80.0)]))
//!     .with(Series::markers("test", vec![(1.38, 80.1)]))
//!     .render();
//! assert!(svg.starts_with("<svg"));
//! ```
//!
//! Non-finite points are skipped; an empty chart still renders (axes only).
//! Output is deterministic (fixed number formatting), so figures diff cleanly.
//!
//! **PNG.** [`save`] also writes a PNG copy beside each `.svg` when the
//! `rsvg-convert` tool (Debian package `librsvg2-bin`) is on the `PATH`; set
//! `FERTIBOND_PNG=0` to turn that off. Without the tool only the SVG is
//! written: SVG opens in any browser, Inkscape or LibreOffice.

mod svg;

pub use svg::{BarChart, Chart, RefLine, Series, SeriesStyle};

/// Writes `svg` to `path`, creating the parent directory, and a PNG copy
/// beside it (`path` with extension `png`) when `rsvg-convert` is available
/// (see the module docs). A failed PNG conversion is not an error: the SVG
/// is the figure of record.
pub fn save(path: &std::path::Path, svg: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)?;
        }
    }
    std::fs::write(path, svg)?;
    if path.extension().is_some_and(|e| e == "svg") {
        let _ = write_png_beside(path);
    }
    Ok(())
}

/// Converts the SVG at `svg_path` into a PNG beside it with `rsvg-convert`.
/// Returns the PNG's path, or `None` when PNG output is off
/// (`FERTIBOND_PNG=0`), the tool is missing or the conversion failed.
pub fn write_png_beside(svg_path: &std::path::Path) -> Option<std::path::PathBuf> {
    if std::env::var_os("FERTIBOND_PNG").is_some_and(|v| v == "0") {
        return None;
    }
    let png = svg_path.with_extension("png");
    let status = std::process::Command::new("rsvg-convert")
        .arg("--background-color=white")
        .arg("-o")
        .arg(&png)
        .arg(svg_path)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .ok()?;
    status.success().then_some(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn save_writes_the_svg_and_a_png_when_the_tool_exists() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join("fig.svg");
        let svg = Chart::new("t", "x", "y")
            .with(Series::line("s", vec![(0.0, 0.0), (1.0, 1.0)]))
            .render();
        save(&p, &svg).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), svg);
        let have_tool = std::process::Command::new("rsvg-convert")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success());
        let png = p.with_extension("png");
        if have_tool && std::env::var_os("FERTIBOND_PNG").is_none() {
            let bytes = std::fs::read(&png).unwrap();
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
        }
    }
}
