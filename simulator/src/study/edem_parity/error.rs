//! The parity study's error.

use std::path::PathBuf;

/// An error of `fertibond edem-parity`.
#[derive(Debug, thiserror::Error)]
pub enum ParityError {
    /// A bad option.
    #[error("{0}")]
    Options(String),
    /// The base configuration is refused.
    #[error("the base configuration is refused")]
    Config(#[source] crate::dem::DemError),
    /// The paper's tables cannot be read.
    #[error("reading the paper's EDEM runs")]
    Tables(#[from] crate::measured::MeasuredError),
    /// The campaign failed.
    #[error("the parity campaign")]
    Campaign(#[from] crate::campaign::CampaignError),
    /// An output cannot be written.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
