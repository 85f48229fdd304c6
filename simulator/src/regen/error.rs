//! Everything that can stop a regeneration ([`RegenError`]), and the
//! adapters that attach a stage or a file to a cause.

use std::path::{Path, PathBuf};

use crate::campaign::CampaignError;
use crate::doe::DesignError;
use crate::export::ExportError;
use crate::fit::FitError;
use crate::measured::MeasuredError as InputError;

/// Everything that can stop a regeneration.
#[derive(Debug, thiserror::Error)]
pub enum RegenError {
    /// A user file is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The campaign machinery failed.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A design could not be built.
    #[error("building the {stage} design")]
    Design {
        /// Which stage.
        stage: &'static str,
        /// The cause.
        source: DesignError,
    },
    /// A fit failed.
    #[error("fitting {what}")]
    Fit {
        /// Which model.
        what: String,
        /// The cause.
        source: Box<FitError>,
    },
    /// Exporting or compiling the coefficient set failed.
    #[error("building the regenerated coefficient set")]
    Export(#[from] ExportError),
    /// The predictor refused the regenerated set.
    #[error("the predictor refused the regenerated set ({what}): {source}")]
    Predictor {
        /// Where.
        what: String,
        /// The cause.
        source: fertibond_predictor::Error,
    },
    /// Too few runs succeeded to go on.
    #[error("{stage}: only {ok} of {total} runs succeeded; failed runs: {failed}")]
    TooManyFailures {
        /// Which stage.
        stage: &'static str,
        /// Successful runs.
        ok: usize,
        /// All runs.
        total: usize,
        /// Ids and errors of the failed runs.
        failed: String,
    },
    /// A setting is out of range.
    #[error("invalid setting {name} = {value}: {why}")]
    Setting {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// The limit.
        why: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// `--plan-only`: a stage has been planned and waits for its runs.
    #[error("stage {stage} planned in {dir}: {pending} runs to do (`fertibond campaign run-one`, or `campaign slurm`); rerun `regenerate` afterwards")]
    Planned {
        /// Which stage.
        stage: String,
        /// Its campaign directory.
        dir: PathBuf,
        /// Runs without a result.
        pending: usize,
    },
}

/// Wraps a fit error with the model it was fitting.
pub(crate) fn fit_err(what: impl Into<String>) -> impl FnOnce(FitError) -> RegenError {
    let what = what.into();
    move |source| RegenError::Fit {
        what,
        source: Box::new(source),
    }
}

/// Wraps an I/O error with the file it concerns.
pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RegenError + '_ {
    move |source| RegenError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Wraps a design error with the stage that built the design.
pub(crate) fn design_err(stage: &'static str) -> impl FnOnce(DesignError) -> RegenError {
    move |source| RegenError::Design { stage, source }
}

/// A bad field of a data file, as an [`InputError::Field`].
pub(crate) fn bad_field(path: &Path, line: u64, field: &str, msg: &str) -> RegenError {
    RegenError::Input(InputError::Field {
        path: path.to_path_buf(),
        line,
        field: field.into(),
        message: msg.into(),
    })
}
