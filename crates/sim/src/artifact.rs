//! Tables files: [`anytime::Tables`] written to and read from disk.
//!
//! This module owns [`TablesFile`], the file side of the tables artifact
//! whose format `anytime::artifact` defines (the crates below `sim` do no
//! I/O): [`TablesFile::save`] writes atomically through the workspace's one
//! atomic-write helper ([`crate::output::replace_atomically`]) and
//! [`TablesFile::load`] names the file in every error. An experiment reads
//! the tables of its own problem with [`crate::Experiment::load_tables`].

use std::path::Path;

use anytime::{ArtifactError, Tables};

/// Saving and loading [`Tables`] as a file (`use sim::TablesFile;`).
///
/// # Example
/// ```
/// use sim::{Scenario, TablesFile};
/// use std::sync::Arc;
/// let exp = Scenario::resolve("paper-scaled-cost", None).unwrap().prepare().unwrap();
/// let shipped = Arc::new(sim::offline::SetStore::standard(None));
/// let tables = exp.build_tables(Some(shipped), None).unwrap();
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("robot.rmpc");
/// tables.save(&path).unwrap();
/// let loaded = anytime::Tables::load(&path, Some(&exp.fingerprint().unwrap())).unwrap();
/// assert_eq!(loaded.modes(), tables.modes());
/// ```
pub trait TablesFile: Sized {
    /// Writes the tables file `path` atomically (a reader never sees half a
    /// file; the folder is created if needed).
    ///
    /// # Errors
    /// [`ArtifactError::Io`] naming the file or folder;
    /// [`ArtifactError::Encode`].
    fn save(&self, path: impl AsRef<Path>) -> Result<(), ArtifactError>;

    /// Reads the tables file `path`; with `expect`, the fingerprint (hex) of
    /// the problem the caller wants tables for (see
    /// [`Tables::from_bytes`] for every check).
    ///
    /// # Errors
    /// [`ArtifactError::Io`], or [`ArtifactError::InFile`] naming the file,
    /// with what is wrong with its content as the source.
    fn load(path: impl AsRef<Path>, expect: Option<&str>) -> Result<Self, ArtifactError>;
}

impl TablesFile for Tables {
    fn save(&self, path: impl AsRef<Path>) -> Result<(), ArtifactError> {
        let bytes = self.to_bytes()?;
        crate::output::replace_atomically(path.as_ref(), |tmp| std::fs::write(tmp, &bytes))
            .map_err(|(path, source)| ArtifactError::Io { path, source })
    }

    fn load(path: impl AsRef<Path>, expect: Option<&str>) -> Result<Self, ArtifactError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path)
            .map_err(|source| ArtifactError::Io { path: path.to_path_buf(), source })?;
        Tables::from_bytes(&bytes, expect)
            .map_err(|e| ArtifactError::InFile { path: path.to_path_buf(), source: Box::new(e) })
    }
}

#[cfg(test)]
mod tests;
