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
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn a_file_error_names_the_file_and_the_damage() {
        let exp = Scenario::resolve("paper-scaled", None).unwrap().prepare().unwrap();
        let tables = exp.build_tables(None, None).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join("robot.rmpc");
        tables.save(&path).unwrap();
        // Round trip through the file, for this experiment's problem.
        let loaded = exp.load_tables(&path).unwrap();
        assert_eq!(loaded.to_bytes().unwrap(), tables.to_bytes().unwrap());
        // The file holds factors, not products: at most 12 MiB for the case
        // study (the version-1 file with Gram matrices took 82.6 MiB, 24.6
        // MiB without), less than one dense copy of its constraint matrices.
        let bytes = std::fs::metadata(&path).unwrap().len() as usize;
        assert!(bytes <= 12 << 20, "{bytes} bytes");
        let modes = tables.modes().len();
        let dense: usize = (0..modes)
            .flat_map(|c| (0..modes).map(move |t| (c, t)))
            .filter_map(|(c, t)| tables.qp(c, t))
            .map(|qp| qp.nrows() * qp.nvars() * 8)
            .sum();
        assert!(bytes < dense, "{bytes} bytes against {dense} for the constraint matrices");
        // paper-scaled-cost differs from paper-scaled by α only, a
        // closed-loop setting: the same problem, the same tables.
        let same = Scenario::resolve("paper-scaled-cost", None).unwrap().prepare().unwrap();
        assert_eq!(same.fingerprint().unwrap(), exp.fingerprint().unwrap());
        same.load_tables(&path).unwrap();
        // Another scenario's problem (the paper's ε).
        let other = Scenario::resolve("paper", None).unwrap().prepare().unwrap();
        let msg = anytime::error_chain(&other.load_tables(&path).unwrap_err());
        assert!(msg.contains("robot.rmpc") && msg.contains("another problem"), "{msg}");
        // Truncated.
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.truncate(bytes.len() - 3);
        std::fs::write(&path, &bytes).unwrap();
        let msg = anytime::error_chain(&exp.load_tables(&path).unwrap_err());
        assert!(msg.contains("robot.rmpc") && msg.contains("truncated"), "{msg}");
        let e = Tables::load(dir.path().join("missing.rmpc"), None).map(|_| ()).unwrap_err();
        assert!(matches!(e, ArtifactError::Io { .. }) && e.to_string().contains("missing.rmpc"));
    }
}
