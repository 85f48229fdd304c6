//! The pellets' measured data: compression tests, their force-displacement
//! curves, and the material (the paper's Tables 1 and 2).
//!
//! One reader serves every command: `fertibond regenerate --measured`,
//! `fertibond diagnose --measured` and the files `fertibond synth` writes.
//!
//! - [`MeasuredSet`] (`samples.rs`): the measured-data CSV, one row per
//!   compression test ([`MeasuredSample`]), and its moisture levels.
//! - [`curve`]: a force-displacement curve CSV and its two curve features.
//! - [`material`]: the material file (`--material FILE.toml`) or Tables 1
//!   and 2 as CSV, and the contact coefficients chosen from them.
//!
//! Every error is a [`MeasuredError`] that names the file, the line and
//! the column (or the key); line numbers count every line, blank and
//! comment lines included, whatever the line ends (LF, CRLF as Excel
//! writes, or CR; [`crate::csv_lines`]).
//!
//! # The measured-data format
//!
//! CSV with a header row (format and units also in `data/README.md`,
//! "Measured-data format"):
//!
//! | column | required | unit / meaning, accepted values |
//! | --- | --- | --- |
//! | `sample_id` | yes | any non-empty text |
//! | `moisture_content_pct` | yes | moisture content, % wet basis, in (0, 100) |
//! | `max_load_N` | yes | maximum load, N, in (0, 1e6] |
//! | `displacement_at_max_mm` | no | plate travel at the maximum load, mm, in (0, 1e3] |
//! | `initial_stiffness_N_per_mm` | no | secant slope between 20 % and 60 % of the peak before it, N/mm, in (0, 1e8] |
//! | `pre_peak_work_ratio` | no | work to the peak over (max load x displacement at max), in (0, 1] |
//! | `post_peak_load_ratio` | no | load 0.1 mm past the peak over the max load, in (0, 1] |
//! | `length_mm` | no | pellet length, mm, in (0, 1e3] |
//! | `loading_speed_mm_per_min` | no | plate speed, mm/min, in (0, 1e6] |
//! | `curve_csv` (alias `curve`) | no | path, relative to the file, of the sample's force-displacement curve ([`curve`]) |
//!
//! The upper bounds are plausibility ceilings: a value past one is a unit
//! or typing error, not a pellet. The rules:
//!
//! - fields are trimmed; a field may be quoted (`"A, B"`, `""` for a
//!   quote), as spreadsheets write text that holds a comma; a quote left
//!   open, or a field that holds a line break, is an error;
//! - lines starting with `#` are comments, blank lines are skipped, and a
//!   UTF-8 byte-order mark (Excel's "CSV UTF-8") is dropped;
//! - every row has as many fields as the header (a trailing comma on every
//!   line makes an unnamed column, which is ignored);
//! - a column the format does not define is refused (a typo must not drop
//!   data silently), as is a column named twice, ignoring case;
//! - an empty optional cell means "not measured";
//! - rows whose moistures agree to 0.01 % are replicates of one moisture
//!   level ([`MeasuredSet::groups`]); a `sample_id` may repeat across
//!   levels (ids numbered 1..n per level are common) but not within one;
//! - where a row gives a `curve_csv` and leaves a curve feature empty, the
//!   feature is computed from the curve, whose largest load must then
//!   match the row's `max_load_N` to 2 % ([`curve::CURVE_PEAK_TOL`]);
//! - [`MeasuredSet::read`] also requires two moisture levels, the fewest
//!   from which a load-moisture law can be fitted; `diagnose` requires
//!   three ([`MeasuredSet::read_with_levels`]).

pub mod curve;
pub(crate) mod error;
pub mod material;
mod samples;
pub(crate) mod table;

pub use error::MeasuredError;
pub use material::{ContactChoice, ContactRanges, MaterialFile, PelletMaterial};
pub use samples::{moisture_key, MeasuredSample, MeasuredSet, MoistureLevel, MIN_LEVELS};
