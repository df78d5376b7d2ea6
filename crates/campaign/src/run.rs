//! Running a campaign: offline tables once per (ε, δ, N), closed loops in
//! parallel, resume, shards and merge.
//!
//! This module owns [`run`] and [`merge`] and the layout of an output folder:
//!
//! - `campaign.json`: the campaign (spec and resolved base scenario), its
//!   fingerprint and the shard, so that a resume or a merge only ever
//!   combines runs of the same campaign;
//! - `runs.csv`: the tidy table, appended run by run while the campaign
//!   runs (a run's rows are written together, so an interrupted campaign
//!   loses at most the runs in flight), rewritten in campaign order at the
//!   end; `runs.parquet`: the same table;
//! - `cells.csv`: per grid cell and rule, the paired statistics of
//!   [`crate::stats`] ([`crate::cells`]); figures with the `plots` feature.
//!
//! A run is one seed of one grid cell with every controller of the
//! campaign, all on the same random stream (common random numbers, as in
//! `rmpc simulate`). Run `i` (campaign order: cell-major, then seed) belongs
//! to shard `K/N` when `i mod N = K − 1`, so the assignment depends only on
//! the campaign file.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::OpenOptions;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anytime::Tables;
use mpc::TerminalStore;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::closed_loop::ControllerId;
use sim::metrics::ControllerMetrics;
use sim::scenario::Scenario;
use sim::trace::{SkipReason, Slot};
use sim::{ControllerSpec, InfeasibleStart, RunPlan};

use crate::cells::{CellSummary, summarize, write_cells};
use crate::error::{CampaignError, out_err};
use crate::grid::{Cell, join};
use crate::spec::{Campaign, CampaignSpec};
use crate::table::{self, Row, Status};

/// What a progress report is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Phase {
    /// Building the offline tables (`done` of `total` table sets).
    Tables,
    /// Closed loops (`done` of `total` runs of this invocation).
    Runs,
}

/// A progress report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// The phase.
    pub phase: Phase,
    /// Done so far.
    pub done: usize,
    /// Total of the phase.
    pub total: usize,
}

/// The progress callback (called from worker threads); returning
/// `Break` cancels the campaign ([`CampaignError::Cancelled`]): no new run
/// starts, the runs done are in the table, and running again resumes.
pub type ProgressFn = dyn Fn(Progress) -> ControlFlow<()> + Send + Sync;

/// Options of [`run`] and [`merge`].
#[derive(Clone, Default)]
#[non_exhaustive]
pub struct RunOptions {
    /// `(K, N)`: run only shard K of N (1-based K).
    pub shard: Option<(usize, usize)>,
    /// Worker threads (`None`: rayon's default, one per core).
    pub jobs: Option<usize>,
    /// Terminal-set store used to build the tables.
    pub store: Option<Arc<dyn TerminalStore>>,
    /// Progress callback.
    pub on_progress: Option<Arc<ProgressFn>>,
    /// Draw the figures (with the `plots` feature).
    pub figures: bool,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("shard", &self.shard)
            .field("jobs", &self.jobs)
            .field("store", &self.store.is_some())
            .field("figures", &self.figures)
            .finish_non_exhaustive()
    }
}

impl RunOptions {
    /// With a shard `(K, N)`.
    #[must_use]
    pub fn with_shard(mut self, k: usize, n: usize) -> Self {
        self.shard = Some((k, n));
        self
    }
    /// With a number of worker threads.
    #[must_use]
    pub fn with_jobs(mut self, jobs: usize) -> Self {
        self.jobs = Some(jobs);
        self
    }
    /// With a terminal-set store.
    #[must_use]
    pub fn with_store(mut self, store: Arc<dyn TerminalStore>) -> Self {
        self.store = Some(store);
        self
    }
    /// With a progress callback.
    #[must_use]
    pub fn with_progress(mut self, f: Arc<ProgressFn>) -> Self {
        self.on_progress = Some(f);
        self
    }
    /// With or without figures.
    #[must_use]
    pub fn with_figures(mut self, on: bool) -> Self {
        self.figures = on;
        self
    }
}

/// What [`run`] or [`merge`] did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Runs of this shard (or of the campaign).
    pub runs: usize,
    /// Runs found complete in the output folder and skipped.
    pub skipped: usize,
    /// Runs done by this invocation.
    pub done: usize,
    /// Closed loops done by this invocation (runs × controllers).
    pub loops: usize,
    /// Wall time of the offline tables.
    pub tables_time: Duration,
    /// Wall time of the closed loops.
    pub runs_time: Duration,
    /// Every row of the output, in campaign order.
    pub rows: Vec<Row>,
    /// Per cell and rule.
    pub cells: Vec<CellSummary>,
    /// Figures written.
    pub figures: Vec<PathBuf>,
}

/// The file `campaign.json` of an output folder.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The fingerprint ([`wire::Fingerprint`]) of `spec` and `base`.
    pub fingerprint: String,
    /// The shard of this folder, `K/N` (`None`: the whole campaign or a merge).
    pub shard: Option<String>,
    /// The campaign as written.
    pub spec: CampaignSpec,
    /// The base scenario, resolved.
    pub base: Scenario,
}

impl Manifest {
    /// The manifest of a campaign (or of one shard of it) in the folder `dir`.
    fn of(
        c: &Campaign,
        shard: Option<(usize, usize)>,
        dir: &Path,
    ) -> Result<Manifest, CampaignError> {
        let fingerprint = wire::Fingerprint::new("anytime-rmpc/campaign/manifest/v2")
            .part(&(&c.spec, &c.base))
            .map_err(|e| out_err(&dir.join("campaign.json"), e))?
            .hex();
        Ok(Manifest {
            fingerprint,
            shard: shard.map(|(k, n)| format!("{k}/{n}")),
            spec: c.spec.clone(),
            base: c.base.clone(),
        })
    }

    /// Creates the folder `dir` and writes the manifest there, or checks
    /// that the manifest already there is this one (same campaign, same
    /// shard), so that a resume only ever adds runs of the same campaign.
    fn open(&self, dir: &Path) -> Result<(), CampaignError> {
        std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
        match Manifest::read(dir)? {
            Some(m) if m.fingerprint != self.fingerprint => Err(CampaignError::Mismatch(format!(
                "{} holds another campaign (`{}`, fingerprint {}); use another --out",
                dir.display(),
                m.spec.name,
                m.fingerprint
            ))),
            Some(m) if m.shard != self.shard => Err(CampaignError::Mismatch(format!(
                "{} holds shard {} of this campaign, not {}",
                dir.display(),
                m.shard.as_deref().unwrap_or("(all)"),
                self.shard.as_deref().unwrap_or("(all)")
            ))),
            _ => self.write(dir),
        }
    }

    fn read(dir: &Path) -> Result<Option<Manifest>, CampaignError> {
        let p = dir.join("campaign.json");
        if !p.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&p).map_err(|e| out_err(&p, e))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| out_err(&p, format!("not a campaign manifest: {e}")))
    }

    fn write(&self, dir: &Path) -> Result<(), CampaignError> {
        let p = dir.join("campaign.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| out_err(&p, e))?;
        sim::output::write_atomic(&p, (text + "\n").as_bytes()).map_err(|e| out_err(&p, e))
    }
}

/// The controller labels of a campaign, in table order.
pub fn controller_labels(c: &Campaign) -> Vec<String> {
    c.rules
        .iter()
        .map(|r| format!("anytime:{r}"))
        .chain(c.fixed.iter().map(|&i| ControllerId::FixedMode(i).to_string()))
        .collect()
}

/// The rows of one run: every controller of the campaign on one seed of one
/// cell, through the cell's prepared experiment ([`Campaign::experiment`])
/// and [`sim::Experiment::run`], the run path of every front (one plan of
/// every controller, [`InfeasibleStart::Skip`]). A
/// controller whose first step is infeasible stops at step 0: its row says
/// `infeasible-at-start`, with NaN costs and margins (a fault at step 0, an
/// estimate fault or a capped solve, is not an infeasible start).
///
/// # Errors
/// [`CampaignError::Sim`] if a controller cannot be set up.
pub fn run_one(
    c: &Campaign,
    cell: &Cell,
    seed: u64,
    run: u64,
    tables: &Arc<Tables>,
) -> Result<Vec<Row>, CampaignError> {
    let exp = c.experiment(cell, seed)?;
    let s = exp.scenario();
    let modes = s.modes.len();
    let sim_err = |source| CampaignError::Sim { cell: cell.index, source };
    let base_row = |controller: String, status: Status| Row {
        run,
        cell: cell.index as u64,
        alpha: cell.alpha,
        eps_scale: cell.eps_scale,
        eps: join(&cell.eps),
        delay: join(&cell.delay),
        horizon: cell.horizon as u64,
        estimator: cell.estimator.name().to_owned(),
        seed,
        x0: join(&s.x0),
        initial_mode: s.initial_mode as u64,
        controller,
        status,
        steps: s.steps as u64,
        total_cost: f64::NAN,
        control_cost: f64::NAN,
        estimation_cost: f64::NAN,
        min_state_margin: f64::NAN,
        min_input_margin: f64::NAN,
        infeasible_steps: 0,
        held_steps: 0,
        fallbacks: 0,
        switches: 0,
        mode_steps: String::new(),
        time_s: 0.0,
    };
    let plan = RunPlan::new(
        c.rules
            .iter()
            .map(|&rule| ControllerSpec::anytime().with_selection(rule))
            .chain(c.fixed.iter().map(|&i| ControllerSpec::fixed_mode(i)))
            .collect(),
    )
    .with_infeasible_start(InfeasibleStart::Skip);
    let trace = exp.run(tables, &plan).map_err(sim_err)?;
    let label = |spec: &ControllerSpec| match spec.id {
        ControllerId::Anytime => format!("anytime:{}", spec.selection),
        id => id.to_string(),
    };
    let mut rows = Vec::with_capacity(trace.entries.len());
    for e in &trace.entries {
        let time_s = e.wall_time.as_secs_f64();
        let row = match e.slot {
            Slot::Skipped(i) => {
                let status = match trace.skipped[i].reason {
                    SkipReason::Excluded => Status::Excluded,
                    SkipReason::InfeasibleAtStart => Status::InfeasibleAtStart,
                };
                let mut row = base_row(label(&e.spec), status);
                if status == Status::InfeasibleAtStart {
                    row.time_s = time_s;
                }
                row
            }
            Slot::Ran(i) => {
                let r = &trace.runs[i];
                let m = ControllerMetrics::of_run(r, modes);
                let mut row = base_row(label(&e.spec), Status::Ok);
                row.total_cost = m.total_cost;
                row.control_cost = m.control_cost;
                row.estimation_cost = m.estimation_cost;
                row.min_state_margin = m.min_state_margin;
                row.min_input_margin = m.min_input_margin;
                row.infeasible_steps = m.infeasible_steps as u64;
                row.held_steps = m.held_steps as u64;
                row.fallbacks = r.records.iter().filter(|r| r.fallback).count() as u64;
                row.switches = m.mode_switches as u64;
                row.mode_steps =
                    m.mode_histogram.iter().map(ToString::to_string).collect::<Vec<_>>().join("/");
                row.time_s = time_s;
                row
            }
        };
        rows.push(row);
    }
    Ok(rows)
}

fn in_pool<T: Send>(jobs: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, CampaignError> {
    match jobs {
        None => Ok(f()),
        Some(j) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(j.max(1))
                .build()
                .map_err(|source| CampaignError::Threads { jobs: j.max(1), source })?;
            Ok(pool.install(f))
        }
    }
}

/// One run: its index in campaign order, its cell and its seed.
type RunKey<'c> = (u64, &'c Cell, u64);

/// The progress reports of a campaign and its cancellation flag, shared by
/// every worker: the flag is set when the callback returns `Break`.
#[derive(Clone)]
struct Reporter {
    on_progress: Option<Arc<ProgressFn>>,
    cancelled: Arc<AtomicBool>,
}

impl Reporter {
    fn new(on_progress: Option<Arc<ProgressFn>>) -> Self {
        Reporter { on_progress, cancelled: Arc::new(AtomicBool::new(false)) }
    }

    /// Reports `done` of `total` in `phase` (and notes a cancellation).
    fn report(&self, phase: Phase, done: usize, total: usize) {
        if let Some(f) = &self.on_progress
            && f(Progress { phase, done, total }).is_break()
        {
            self.cancelled.store(true, Ordering::Relaxed);
        }
    }

    /// Whether the callback asked to stop.
    fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// Runs a campaign (or one shard of it) into `out`, skipping the runs
/// already complete there, then writes the tables, the summary and the
/// figures of everything in `out`.
///
/// # Errors
/// [`CampaignError::Mismatch`] if `out` holds another campaign or shard;
/// [`CampaignError::Sim`] if the tables of a cell cannot be built or a run
/// cannot be set up; [`CampaignError::Output`] for files.
pub fn run(c: &Campaign, out: &Path, opts: &RunOptions) -> Result<Outcome, CampaignError> {
    if let Some((k, n)) = opts.shard
        && !(n >= 1 && (1..=n).contains(&k))
    {
        return Err(CampaignError::Mismatch(format!("shard {k}/{n}: need 1 ≤ K ≤ N")));
    }
    Manifest::of(c, opts.shard, out)?.open(out)?;
    let cells = c.cells();
    let csv = out.join("runs.csv");
    let (total, pending) = resume(c, &cells, &csv, opts.shard)?;
    let reporter = Reporter::new(opts.on_progress.clone());
    let t_tables = Instant::now();
    let tables = build_tables(c, &cells, &pending, opts, &reporter)?;
    let tables_time = t_tables.elapsed();
    let t_runs = Instant::now();
    run_pending(c, &pending, &tables, &csv, opts.jobs, &reporter)?;
    let runs_time = t_runs.elapsed();
    let rows = table::read_csv(&csv)?;
    let mut o = finalize(c, out, rows, opts)?;
    o.runs = total;
    o.skipped = total - pending.len();
    o.done = pending.len();
    o.loops = pending.len() * controller_labels(c).len();
    o.tables_time = tables_time;
    o.runs_time = runs_time;
    Ok(o)
}

/// The runs of a shard (or of the campaign) that are still to do: the
/// shard's runs and those of them not complete in the table `csv` (a run is
/// complete when it has one row per controller). The table is rewritten with
/// the complete runs of the shard only, so that the pending ones are then
/// appended. Returns the number of runs of the shard and the pending ones.
fn resume<'c>(
    c: &Campaign,
    cells: &'c [Cell],
    csv: &Path,
    shard: Option<(usize, usize)>,
) -> Result<(usize, Vec<RunKey<'c>>), CampaignError> {
    let seeds = c.seeds();
    let ns = seeds.len();
    let labels = controller_labels(c);
    let existing = if csv.exists() { table::read_csv(csv)? } else { Vec::new() };
    let mut per_run: BTreeMap<u64, Vec<Row>> = BTreeMap::new();
    for r in existing {
        per_run.entry(r.run).or_default().push(r);
    }
    let complete = |rows: &Vec<Row>| {
        let have: BTreeSet<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
        labels.iter().all(|l| have.contains(l.as_str())) && rows.len() == labels.len()
    };
    per_run.retain(|_, v| complete(v));
    let mine: Vec<RunKey<'c>> = cells
        .iter()
        .flat_map(|cell| {
            seeds
                .iter()
                .enumerate()
                .map(move |(j, &seed)| ((cell.index * ns + j) as u64, cell, seed))
        })
        .filter(|(i, _, _)| shard.is_none_or(|(k, n)| *i as usize % n == k - 1))
        .collect();
    per_run.retain(|i, _| mine.iter().any(|(j, _, _)| j == i));
    let total = mine.len();
    let pending: Vec<RunKey<'c>> =
        mine.into_iter().filter(|(i, _, _)| !per_run.contains_key(i)).collect();
    // Rewrite the table with the complete runs only, then append.
    let kept: Vec<Row> = per_run.values().flatten().cloned().collect();
    table::write_csv(csv, &kept)?;
    Ok((total, pending))
}

/// Builds, in parallel, the offline tables of every table set the pending
/// runs use (each from the first cell that uses it), by their index
/// ([`Cell::tables`]). The offline work reports (and may be cancelled) at
/// every progress event of a mode, so that a cancellation does not wait for
/// a table set.
fn build_tables(
    c: &Campaign,
    cells: &[Cell],
    pending: &[RunKey<'_>],
    opts: &RunOptions,
    reporter: &Reporter,
) -> Result<BTreeMap<usize, Arc<Tables>>, CampaignError> {
    let needed: BTreeSet<usize> = pending.iter().map(|(_, cell, _)| cell.tables).collect();
    // Each table set from the first cell, in grid order, that uses it.
    let mut first_cell: BTreeMap<usize, &Cell> = BTreeMap::new();
    for cell in cells.iter().filter(|cell| needed.contains(&cell.tables)) {
        first_cell.entry(cell.tables).or_insert(cell);
    }
    let first_cell: Vec<(usize, &Cell)> = first_cell.into_iter().collect();
    let built = Arc::new(AtomicUsize::new(0));
    let n_tables = needed.len();
    reporter.report(Phase::Tables, 0, n_tables);
    let stop: Arc<anytime::ProgressFn> = {
        let (built, reporter) = (built.clone(), reporter.clone());
        Arc::new(move |_, _: &mpc::Progress| {
            reporter.report(Phase::Tables, built.load(Ordering::Relaxed), n_tables);
            if reporter.cancelled() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
        })
    };
    let tables: Vec<(usize, Result<Arc<Tables>, CampaignError>)> = in_pool(opts.jobs, || {
        first_cell
            .par_iter()
            .map(|&(t, cell)| {
                if reporter.cancelled() {
                    return (t, Err(CampaignError::Cancelled));
                }
                let res = c.experiments[cell.index]
                    .build_tables(opts.store.clone(), Some(stop.clone()))
                    .map(Arc::new)
                    .map_err(|source| match source {
                        sim::Error::Anytime(anytime::Error::Cancelled) => CampaignError::Cancelled,
                        source => CampaignError::Sim { cell: cell.index, source },
                    });
                reporter.report(Phase::Tables, built.fetch_add(1, Ordering::Relaxed) + 1, n_tables);
                (t, res)
            })
            .collect()
    })?;
    let mut by_index = BTreeMap::new();
    for (t, res) in tables {
        by_index.insert(t, res?);
    }
    Ok(by_index)
}

/// Runs the pending runs in parallel on their cells' tables, appending each
/// run's rows to the table `csv` as it ends. Cancelled: the rows done are
/// in the table (a rerun resumes) and [`CampaignError::Cancelled`] is
/// returned.
fn run_pending(
    c: &Campaign,
    pending: &[RunKey<'_>],
    tables: &BTreeMap<usize, Arc<Tables>>,
    csv: &Path,
    jobs: Option<usize>,
    reporter: &Reporter,
) -> Result<(), CampaignError> {
    let file = OpenOptions::new().append(true).open(csv).map_err(|e| out_err(csv, e))?;
    let writer = Mutex::new(std::io::BufWriter::new(file));
    let done = AtomicUsize::new(0);
    reporter.report(Phase::Runs, 0, pending.len());
    let results: Vec<Result<(), CampaignError>> = in_pool(jobs, || {
        pending
            .par_iter()
            .map(|&(i, cell, seed)| {
                if reporter.cancelled() {
                    return Err(CampaignError::Cancelled);
                }
                let tables = tables.get(&cell.tables).ok_or_else(|| {
                    CampaignError::Mismatch(format!("no tables for cell {}", cell.index))
                })?;
                let rows = run_one(c, cell, seed, i, tables)?;
                {
                    let mut w = writer.lock().map_err(|_| out_err(csv, "writer poisoned"))?;
                    table::append_rows(&mut *w, &rows).map_err(|e| out_err(csv, e))?;
                }
                reporter.report(
                    Phase::Runs,
                    done.fetch_add(1, Ordering::Relaxed) + 1,
                    pending.len(),
                );
                Ok(())
            })
            .collect()
    })?;
    drop(writer);
    // Cancelled: the rows done are in the table (a rerun resumes); nothing
    // else is written.
    if reporter.cancelled() {
        return Err(CampaignError::Cancelled);
    }
    results.into_iter().collect()
}

/// Merges the output folders of shards (or of any runs of one campaign) into
/// `out`: the union of their rows, then the tables, summary and figures as
/// [`run`] writes them. With every shard `1/N … N/N`, the result equals the
/// unsharded campaign's output (up to the wall-time column).
///
/// # Errors
/// [`CampaignError::Mismatch`] for folders of different campaigns, or two
/// folders with different results for the same run and controller.
pub fn merge(dirs: &[PathBuf], out: &Path, opts: &RunOptions) -> Result<Outcome, CampaignError> {
    let mut manifest: Option<Manifest> = None;
    let mut rows: BTreeMap<(u64, String), Row> = BTreeMap::new();
    if dirs.is_empty() {
        return Err(CampaignError::Mismatch("nothing to merge: give at least one folder".into()));
    }
    for d in dirs {
        let m = Manifest::read(d)?.ok_or_else(|| {
            CampaignError::Mismatch(format!(
                "{}: no campaign.json (not a campaign output)",
                d.display()
            ))
        })?;
        if let Some(first) = &manifest
            && first.fingerprint != m.fingerprint
        {
            return Err(CampaignError::Mismatch(format!(
                "{} is campaign `{}` ({}), the first folder is `{}` ({})",
                d.display(),
                m.spec.name,
                m.fingerprint,
                first.spec.name,
                first.fingerprint
            )));
        }
        let text = |r: &Row, path: &Path| {
            r.clone().without_time().to_csv().map_err(|e| CampaignError::Output {
                path: path.to_path_buf(),
                what: format!("cannot serialize run {} of {}: {e}", r.run, r.controller),
            })
        };
        let runs = d.join("runs.csv");
        for r in table::read_csv(&runs)? {
            let key = (r.run, r.controller.clone());
            match rows.get(&key) {
                Some(old) if text(old, &runs)? != text(&r, &runs)? => {
                    return Err(CampaignError::Mismatch(format!(
                        "run {} of {} differs between folders ({})",
                        r.run,
                        r.controller,
                        d.display()
                    )));
                }
                Some(_) => {}
                None => {
                    rows.insert(key, r);
                }
            }
        }
        manifest.get_or_insert(m);
    }
    let m = manifest.ok_or_else(|| CampaignError::Mismatch("nothing to merge".into()))?;
    let c = Campaign::with_base(m.spec.clone(), m.base.clone())?;
    std::fs::create_dir_all(out).map_err(|e| out_err(out, e))?;
    Manifest::of(&c, None, out)?.write(out)?;
    let rows: Vec<Row> = rows.into_values().collect();
    let mut o = finalize(&c, out, rows, opts)?;
    o.runs = c.cells().len() * c.seeds().len();
    Ok(o)
}

/// Sorts the rows into campaign order and writes `runs.csv`, `runs.parquet`,
/// `cells.csv` and the figures.
fn finalize(
    c: &Campaign,
    out: &Path,
    mut rows: Vec<Row>,
    opts: &RunOptions,
) -> Result<Outcome, CampaignError> {
    let labels = controller_labels(c);
    let order = |r: &Row| labels.iter().position(|l| *l == r.controller).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| (r.run, order(r)));
    table::write_csv(&out.join("runs.csv"), &rows)?;
    table::write_parquet(&out.join("runs.parquet"), &rows)?;
    let cells = summarize(c, &rows)?;
    write_cells(&out.join("cells.csv"), &cells)?;
    #[allow(unused_mut)]
    let mut figures = Vec::new();
    #[cfg(feature = "plots")]
    if opts.figures {
        figures = crate::plot::all(c, &cells, out)?;
    }
    let _ = opts;
    Ok(Outcome {
        runs: 0,
        skipped: 0,
        done: 0,
        loops: 0,
        tables_time: Duration::ZERO,
        runs_time: Duration::ZERO,
        rows,
        cells,
        figures,
    })
}
