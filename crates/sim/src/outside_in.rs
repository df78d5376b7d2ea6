//! The outside-in iteration of a mode's terminal problem as a resumable
//! offline job.
//!
//! This module owns [`run`]: the iteration $\Omega_{k+1} = \Omega_k \cap
//! \mathrm{Pre}(\Omega_k)$ of paper Section VI-B on the problem of eq. (13)
//! ([`crate::study::terminal_system`]), one iteration at a time, with a
//! [`Checkpoint`] written after every iteration, so that a run stopped by
//! its budget (or killed) continues where it stopped. Every $\Omega_k$
//! contains the maximal RCI set $\mathcal C_\infty$; a run that converges
//! returns $\mathcal C_\infty$ itself, checked by the exact verifier.
//!
//! Resuming is exact: since the iterates are nested, $\mathcal Z_N \cap
//! \mathrm{Pre}(\Omega_k) = \Omega_k \cap \mathrm{Pre}(\Omega_k)$, so the
//! iteration started from the checkpoint $\Omega_k$ (taken as the
//! constraint set) produces $\Omega_{k+1}, \Omega_{k+2}, \dots$; and a run
//! that is resumed takes the same steps as one that is not (every iteration
//! starts from the set read back from its checkpoint), so both end with the
//! same bytes.
//!
//! A checkpoint names the terminal-set key of its problem
//! ([`mpc::ModeData::terminal_key`]): resuming another problem's checkpoint
//! is an error that names the file and both keys.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use invariant::{Options, Termination, VerifyOptions};
use mpc::{ModeData, TerminalMethod, TerminalRecord};
use polytope::Polytope;

use crate::store::{decode, encode};
use crate::study::{StudyError, StudySet, terminal_system};

/// The first line of a checkpoint file.
const HEADER: &str = "anytime-rmpc outside-in checkpoint v1";

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct CheckpointError {
    /// The checkpoint file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// Failures of a [`run`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutsideInError {
    /// The checkpoint cannot be used (read, written, or resumed).
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The problem cannot be formed, or the recursion failed.
    #[error(transparent)]
    Study(#[from] StudyError),
}

impl From<invariant::Error> for OutsideInError {
    fn from(e: invariant::Error) -> Self {
        OutsideInError::Study(e.into())
    }
}

/// The state of a run after an iteration: the iterate $\Omega_k$ and the
/// key of the problem it belongs to.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The terminal-set key of the problem.
    pub key: String,
    /// The iteration `k` (0 for $\mathcal Z_N$ itself).
    pub iteration: usize,
    /// $\Omega_k$.
    pub set: Polytope,
    /// Whether the iteration converged ($\Omega_k = \mathcal C_\infty$).
    pub converged: bool,
}

impl Checkpoint {
    /// The checkpoint as text: the header, `key`, `iteration`, `converged`,
    /// then the set in the terminal-set text form ([`crate::store::encode`]).
    pub fn to_text(&self) -> String {
        let record = TerminalRecord {
            a: self.set.a().to_owned(),
            b: self.set.b().to_owned(),
            method: TerminalMethod::MaxRci,
            iterations: self.iteration,
            elapsed: Duration::ZERO,
            verified: None,
        };
        format!(
            "{HEADER}\nkey {}\niteration {}\nconverged {}\n{}",
            self.key,
            self.iteration,
            self.converged,
            encode(&record)
        )
    }

    /// Parses [`Checkpoint::to_text`]; `path` names the file in errors.
    ///
    /// # Errors
    /// [`CheckpointError`] naming the first malformed line.
    pub fn from_text(text: &str, path: &Path) -> Result<Self, CheckpointError> {
        let bad = |reason: String| CheckpointError { path: path.to_path_buf(), reason };
        let mut lines = text.splitn(5, '\n');
        let mut field = |line: usize, name: &str| -> Result<String, CheckpointError> {
            let l = lines.next().unwrap_or_default();
            if name.is_empty() {
                return (l == HEADER)
                    .then(String::new)
                    .ok_or_else(|| bad(format!("line 1: expected `{HEADER}`")));
            }
            l.strip_prefix(name)
                .and_then(|r| r.strip_prefix(' '))
                .map(str::to_owned)
                .ok_or_else(|| bad(format!("line {line}: expected `{name} …`")))
        };
        field(1, "")?;
        let key = field(2, "key")?;
        let it = field(3, "iteration")?;
        let iteration = it.parse().map_err(|_| bad(format!("line 3: bad count `{it}`")))?;
        let conv = field(4, "converged")?;
        let converged = conv.parse().map_err(|_| bad(format!("line 4: bad flag `{conv}`")))?;
        let rest = lines.next().unwrap_or_default();
        let record = decode(rest).map_err(|e| bad(format!("line {}: {}", e.line + 4, e.reason)))?;
        let set = Polytope::new(record.a, record.b).map_err(|e| bad(e.to_string()))?;
        Ok(Checkpoint { key, iteration, set, converged })
    }

    /// Reads the checkpoint at `path`, `None` when there is no file.
    ///
    /// # Errors
    /// [`CheckpointError`] for a file that cannot be read or parsed.
    pub fn read(path: &Path) -> Result<Option<Self>, CheckpointError> {
        match std::fs::read_to_string(path) {
            Ok(text) => Self::from_text(&text, path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(CheckpointError { path: path.to_path_buf(), reason: e.to_string() }),
        }
    }

    /// Writes the checkpoint to `path` through a temporary file renamed over
    /// it, so that a run killed while writing keeps the previous checkpoint.
    ///
    /// # Errors
    /// [`CheckpointError`] for a file that cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        write_text(path, &self.to_text())
    }
}

/// Writes `text` to `path` through a temporary file renamed over it.
fn write_text(path: &Path, text: &str) -> Result<(), CheckpointError> {
    let err =
        |e: std::io::Error| CheckpointError { path: path.to_path_buf(), reason: e.to_string() };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// One iteration of a [`run`], as its progress callback sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// The iteration `k` just computed ($\Omega_k$), counted from the start
    /// of the job (over every resume).
    pub iteration: usize,
    /// Rows of $\Omega_k$.
    pub facets: usize,
    /// The deepest cut of the iteration: how far $\Omega_{k-1}$ sticks out
    /// of $\mathrm{Pre}(\Omega_{k-1})$ (0 at convergence).
    pub cut: f64,
    /// Wall time of this run so far (not of earlier runs of the job).
    pub elapsed: Duration,
}

/// Runs (or, with `resume`, continues) the outside-in iteration of `data`'s
/// terminal problem for about `budget` (at least one iteration: the budget
/// is checked between iterations), writing the checkpoint `path` after every
/// iteration and calling `on_iteration`. Returns the last iterate: an outer
/// bound of $\mathcal C_\infty$, or $\mathcal C_\infty$ itself when
/// `converged` (with the verifier's margin).
///
/// # Errors
/// [`OutsideInError::Checkpoint`] when `path` exists but `resume` is not
/// set (nothing is overwritten), when its problem key is not `data`'s, when
/// it cannot be read or written, or for a mode without a key (a
/// disturbance set without a data form); [`OutsideInError::Study`] for the
/// recursion's errors other than non-convergence.
pub fn run(
    data: &ModeData,
    path: &Path,
    resume: bool,
    budget: Duration,
    on_iteration: &mut dyn FnMut(&Iteration),
) -> Result<StudySet, OutsideInError> {
    let start = Instant::now();
    let fail = |reason: String| CheckpointError { path: path.into(), reason };
    let key = data
        .terminal_key()
        .ok_or_else(|| fail("the mode has no terminal-set key to checkpoint under".into()))?
        .to_string();
    let (sys, z_n) = terminal_system(data)?;
    let fail = |reason| OutsideInError::Checkpoint(fail(reason));
    let mut cp = match Checkpoint::read(path)? {
        Some(cp) if !resume => {
            return Err(fail(format!(
                "a checkpoint of iteration {} exists: resume it, or remove the file",
                cp.iteration
            )));
        }
        Some(cp) if cp.key != key => {
            return Err(fail(format!(
                "the checkpoint is of another problem (key {}, this mode's is {key})",
                cp.key
            )));
        }
        Some(cp) => cp,
        None => Checkpoint { key, iteration: 0, set: z_n, converged: false },
    };
    let opts = Options { tol: data.tol(), max_iter: 1, ..Default::default() };
    let mut margin = None;
    let mut first = true;
    while !cp.converged && (first || start.elapsed() < budget) {
        first = false;
        let from = &cp.set;
        let (set, steps, converged, cut) =
            match invariant::max_rci(&sys, from, None, &opts, |_| ControlFlow::Continue(())) {
                Ok(r) => {
                    margin = r.verdict.map(|v| v.worst_margin);
                    (r.set, r.iterations, r.termination == Termination::Converged, r.residual)
                }
                Err(invariant::Error::NotConverged(b)) => {
                    (b.outer_bound, b.iterations, false, b.residual)
                }
                Err(e) => return Err(e.into()),
            };
        let next = Checkpoint { iteration: cp.iteration + steps.max(1), set, converged, ..cp };
        let text = next.to_text();
        write_text(path, &text)?;
        // Go on from the set as the checkpoint holds it (rows through
        // `Polytope::new` once more), as a resumed run does: both runs then
        // take the same steps, bit for bit.
        cp = Checkpoint::from_text(&text, path)?;
        on_iteration(&Iteration {
            iteration: cp.iteration,
            facets: cp.set.nrows(),
            cut,
            elapsed: start.elapsed(),
        });
    }
    if cp.converged && margin.is_none() {
        // Resumed at convergence: the verifier's margin of C∞ afresh.
        let vopts = VerifyOptions { tol: data.tol(), ..Default::default() };
        margin = Some(invariant::verify_rci(&sys, &cp.set, None, &vopts)?.worst_margin);
    }
    Ok(StudySet {
        iterations: cp.iteration,
        converged: cp.converged,
        elapsed: start.elapsed(),
        margin,
        set: cp.set,
    })
}

#[cfg(test)]
mod tests;
