//! The errors of campaigns, a leaf of the crate.
//!
//! This module owns [`CampaignError`], what every other module returns: an
//! invalid campaign names the file, the field path and the reason (as the
//! scenario format does, see [`sim::scenario`]); a failed output names the
//! file. It also owns the two constructors the modules share, one for an
//! invalid field and one for an output file.

use std::fmt;
use std::path::{Path, PathBuf};

use sim::ScenarioError;

/// An invalid campaign, or a failure to run it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A file could not be read.
    #[error("{}: cannot read", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key, a missing key or a value
    /// of the wrong type (the parser's message names the key and the line).
    #[error("{}: {error}", file.as_deref().map_or_else(|| "<campaign>".into(), |f| f.display().to_string()))]
    Parse {
        /// The file, if any.
        file: Option<PathBuf>,
        /// The parser's error.
        error: Box<toml::de::Error>,
    },
    /// A field has an invalid value.
    #[error("{}: field `{field}`: {reason}", file.as_deref().map_or_else(|| "<campaign>".into(), |f| f.display().to_string()))]
    Invalid {
        /// The file, if any.
        file: Option<PathBuf>,
        /// Where in the campaign, e.g. `grid.eps_scale[2]`.
        field: String,
        /// Why.
        reason: String,
    },
    /// The base scenario is invalid (the error names its file and field).
    #[error("base scenario")]
    Scenario(#[source] ScenarioError),
    /// The offline tables or a run failed.
    #[error("grid cell {cell}")]
    Sim {
        /// The cell (0-based).
        cell: usize,
        /// The failure.
        #[source]
        source: sim::Error,
    },
    /// An output file could not be read or written.
    #[error("{}: {what}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        what: String,
    },
    /// Shards that cannot be merged, or an output folder of another campaign.
    #[error("{0}")]
    Mismatch(String),
    /// The thread pool of `--jobs` could not be started.
    #[error("cannot start a pool of {jobs} threads for the runs")]
    Threads {
        /// The number of threads asked for.
        jobs: usize,
        /// Rayon's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// The progress callback asked to stop (the runs done so far are in the
    /// output folder: running again resumes).
    #[error("cancelled")]
    Cancelled,
}

/// The result of the crate's fallible functions.
pub(crate) type R<T> = Result<T, CampaignError>;

/// An invalid value of the campaign field `field` (the file is added by
/// [`crate::Campaign::from_toml_file`]).
pub(crate) fn invalid(field: impl fmt::Display, reason: impl fmt::Display) -> CampaignError {
    CampaignError::Invalid { file: None, field: field.to_string(), reason: reason.to_string() }
}

/// A failure to read or write the output file `path`.
pub(crate) fn out_err(path: &Path, e: impl fmt::Display) -> CampaignError {
    CampaignError::Output { path: path.to_path_buf(), what: e.to_string() }
}
