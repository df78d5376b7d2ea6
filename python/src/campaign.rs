//! `campaign_run` and `campaign_merge`: the campaign runner of the
//! `anytime-rmpc-campaign` crate (`campaign::run`, `campaign::merge`),
//! run with the interpreter detached. Ctrl-C cancels a run: the campaign's
//! progress callback returns `Break` at its next report, no new run starts,
//! the runs done stay in the output folder (running again resumes), and
//! `KeyboardInterrupt` is raised. The Python function
//! `anytime_rmpc.campaign` is built on these two (locally, or as shards on a
//! Dask cluster that are then merged).

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use campaign::{Campaign, CampaignError, RunOptions};
use pyo3::prelude::*;

use crate::errors::rmpc_error;
use crate::progress::detached;
use crate::tables::store;

fn options(
    shard: Option<(usize, usize)>,
    jobs: Option<usize>,
    figures: bool,
    cache_dir: Option<PathBuf>,
) -> RunOptions {
    let mut o = RunOptions::default().with_store(store(cache_dir, true)).with_figures(figures);
    if let Some((k, n)) = shard {
        o = o.with_shard(k, n);
    }
    if let Some(j) = jobs {
        o = o.with_jobs(j);
    }
    o
}

/// Runs the campaign of `file` into `out` (or shard `K` of `N`), resuming
/// the runs already there; returns the number of runs done by this call.
///
/// Raises `RmpcError` with the runner's message (bad campaign files name
/// the file, the field and the reason).
#[pyfunction]
#[pyo3(signature = (file, out, *, shard=None, jobs=None, figures=true, cache_dir=None))]
pub fn campaign_run(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    shard: Option<(usize, usize)>,
    jobs: Option<usize>,
    figures: bool,
    cache_dir: Option<PathBuf>,
) -> PyResult<usize> {
    let c =
        Campaign::from_toml_file(&file).map_err(|e| rmpc_error(py, anytime::error_chain(&e)))?;
    let cancel = Arc::new(AtomicBool::new(false));
    let failure: Mutex<Option<PyErr>> = Mutex::new(None);
    let flag = cancel.clone();
    let stop = move |_: campaign::Progress| {
        if flag.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let opts = options(shard, jobs, figures, cache_dir).with_progress(Arc::new(stop));
    let r = detached(py, &cancel, &failure, || campaign::run(&c, &out, &opts))?;
    if let Some(e) = failure.lock().ok().and_then(|mut s| s.take()) {
        return Err(e);
    }
    match r {
        Ok(o) => Ok(o.done),
        Err(CampaignError::Cancelled) => Err(rmpc_error(py, "cancelled".into())),
        Err(e) => Err(rmpc_error(py, anytime::error_chain(&e))),
    }
}

/// Merges the output folders `dirs` (shards of one campaign) into `out`.
#[pyfunction]
#[pyo3(signature = (dirs, out, *, figures=true))]
pub fn campaign_merge(
    py: Python<'_>,
    dirs: Vec<PathBuf>,
    out: PathBuf,
    figures: bool,
) -> PyResult<usize> {
    let opts = options(None, None, figures, None);
    let r = py.detach(|| campaign::merge(&dirs, &out, &opts));
    r.map(|o| o.runs).map_err(|e| rmpc_error(py, anytime::error_chain(&e)))
}
