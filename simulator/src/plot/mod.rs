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

mod svg;

pub use svg::{BarChart, Chart, RefLine, Series, SeriesStyle};

/// Writes `svg` to `path`, creating the parent directory.
pub fn save(path: &std::path::Path, svg: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)?;
        }
    }
    std::fs::write(path, svg)
}
