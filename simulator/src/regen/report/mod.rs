//! The outputs of a regeneration, one exporter per format: [`markdown`]
//! (`DIR/report.md`, every stage beside the paper's tables), [`svg`] (the
//! figures it links) and [`json`] (`DIR/regeneration.json`). They read a
//! finished [`Regeneration`], the fitted models kept for the figures and
//! the paper's tables ([`crate::regen::paper`]); they compute nothing of
//! the chain.

use std::path::Path;

use crate::campaign;
use crate::regen::error::RegenError;
use crate::regen::paper::PaperTables;
use crate::regen::result::{Models, Regeneration};

pub mod json;
pub mod markdown;
pub mod svg;

/// Writes the figures and `out/report.md`.
pub(crate) fn write(
    out: &Path,
    g: &Regeneration,
    models: &Models,
    paper: &PaperTables,
) -> Result<(), RegenError> {
    let residual_figures = svg::write(out, g, models)?;
    let md = markdown::render(g, paper, &residual_figures);
    campaign::store::atomic_write(&out.join("report.md"), md.as_bytes())?;
    Ok(())
}
