//! Errors of the campaign machinery.

use std::path::PathBuf;

/// Everything that can go wrong while planning, running or collecting a
/// campaign. Each variant names the file or value involved.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A file or directory could not be read or written.
    #[error("cannot read or write {path}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A JSON file is malformed.
    #[error("{path}: malformed JSON")]
    Json {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// The campaign directory already holds a campaign planned with other
    /// settings.
    #[error(
        "{dir} holds a campaign planned with other settings (hash {found}, now {expected}); \
         use another directory, or --force to replan it (finished runs whose spec is unchanged are kept)"
    )]
    SettingsChanged {
        /// The campaign directory.
        dir: PathBuf,
        /// The hash on disk.
        found: String,
        /// The hash of the settings now asked for.
        expected: String,
    },
    /// The directory is not a planned campaign.
    #[error(
        "{0} is not a campaign directory (no campaign.json): run `fertibond campaign plan` first"
    )]
    NotACampaign(PathBuf),
    /// Two runs share an id, or an id is not a safe file name.
    #[error("bad run id {id:?}: {why}")]
    BadRunId {
        /// The id.
        id: String,
        /// What is wrong.
        why: &'static str,
    },
    /// Runs are still missing when all were required.
    #[error("{dir}: {missing} of {total} runs have no result yet (first: {first})")]
    Incomplete {
        /// The campaign directory.
        dir: PathBuf,
        /// How many lack a result.
        missing: usize,
        /// How many runs there are.
        total: usize,
        /// The first missing run id.
        first: String,
    },
    /// An option of the SLURM script cannot be written safely or is not
    /// a form SLURM accepts.
    #[error("invalid `{option}` = {value:?}: {why}")]
    SlurmOption {
        /// The option, as `fertibond campaign slurm` names it.
        option: &'static str,
        /// The value given.
        value: String,
        /// What is wrong, and what is accepted.
        why: String,
    },
    /// A thread pool could not be built.
    #[error("cannot build a pool of {threads} threads: {why}")]
    Pool {
        /// The requested size.
        threads: usize,
        /// The cause.
        why: String,
    },
}

impl CampaignError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        CampaignError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
