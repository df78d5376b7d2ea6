//! The `rmpc` command line: arguments, validation and the commands.
//!
//! This crate owns the two layers of the command line (ripgrep's style):
//! [`Cli`], the raw arguments parsed by clap, and [`run`], which validates
//! them (a scenario name or file) and runs a command, writing data to `out`
//! and progress to the terminal's stderr. `main.rs` only maps the outcome to
//! an exit code: 0 on success, 1 on a runtime error, 2 on a usage error.

pub mod campaign;
pub mod qp;

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use std::sync::Arc;

use anytime::Parallelism;

use sim::metrics::Metrics;
use sim::offline::{OfflineReport, SetStore, offline_report_of};
use sim::output::{Summary, write_csv, write_json};
use sim::plot;
use sim::scenario::{BUILTIN_NAMES, EstimatorSpec, Scenario, ScenarioError};
use sim::simulate::SimOptions;
use sim::trace::Trace;

/// Robust MPC with anytime estimation: simulate Algorithm 1 of Nghiem, Pant
/// and Mangharam on a scenario, inspect its offline sets, or start a
/// scenario of your own from a built-in one.
#[derive(Debug, Parser)]
#[command(
    name = "rmpc",
    version,
    about,
    after_help = "Start with `rmpc simulate` (the default scenario `paper-scaled-cost`), then look at out/summary.json and the figures in out/.\nTo describe your own system: `rmpc scenario show paper-scaled > my.toml`, edit it, then `rmpc simulate --scenario my.toml`."
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run Algorithm 1 and every fixed-mode baseline that is feasible at
    /// step 0 in closed loop on the true plant; print a table and write
    /// summary.json, trace.csv and the figures.
    Simulate(SimulateArgs),
    /// Compute and report the offline data of every mode: gain K, tightening
    /// vectors, terminal set and how it was computed, and which sets are
    /// empty (stage and constraint row).
    Sets(SetsArgs),
    /// Write the condensed QP of one step and candidate mode of the closed
    /// loop (H, f, G, h and the dual active-set solution) as JSON, to check
    /// it with any other QP solver.
    Qp(qp::QpArgs),
    /// Run a campaign: Algorithm 1 with each selection rule and every fixed
    /// mode over a grid of parameters and seeds (or merge its shards).
    Campaign(campaign::CampaignArgs),
    /// Build the offline tables of a scenario and write them as one tables
    /// file (versioned, checksummed, with the problem's fingerprint), for
    /// `rmpc simulate --tables` and the C ABI (`anytime-rmpc-ffi`).
    Build(BuildArgs),
    /// Built-in scenarios.
    Scenario {
        /// What to do.
        #[command(subcommand)]
        command: ScenarioCommand,
    },
}

/// `rmpc scenario …`.
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Print a built-in scenario as TOML (a commented template for your own).
    Show {
        /// `paper`, `paper-scaled` or `paper-scaled-cost`.
        name: String,
    },
    /// List the built-in scenarios.
    List,
    /// Check a scenario file (or name) and report the first invalid field.
    Check {
        /// A built-in name or a TOML file.
        scenario: String,
    },
}

/// Arguments shared by the commands that read a scenario.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// A built-in scenario name (`paper`, `paper-scaled`, `paper-scaled-cost`)
    /// or the path of a TOML scenario file.
    #[arg(long, short = 's', default_value = "paper-scaled-cost", value_name = "NAME|FILE")]
    pub scenario: String,
    /// Folder caching computed terminal sets (the sets shipped for the
    /// built-in scenarios are always read first).
    #[arg(long, default_value = ".rmpc-cache", value_name = "DIR")]
    pub cache: PathBuf,
    /// Do not read or write the cache folder.
    #[arg(long)]
    pub no_cache: bool,
    /// Log each step of the offline work as a line on stderr (useful when
    /// stderr is not a terminal and the progress bar is hidden).
    #[arg(long)]
    pub log_progress: bool,
}

/// Estimator models selectable on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// Uniform in E(ε_k).
    Uniform,
    /// Random vertices of E(ε_k) (worst case).
    Vertex,
    /// No error.
    Zero,
}

/// `rmpc simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output folder for summary.json, trace.csv and the figures.
    #[arg(long, short = 'o', default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the scenario's estimator model.
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Override the number of steps.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Run Algorithm 1 only, without the fixed-mode baselines.
    #[arg(long)]
    pub no_baselines: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Solve the modes of each step in parallel where it pays: `auto` (the
    /// value of a bare `--parallel`) times the steps of a short nominal loop
    /// from x0 both ways and uses rayon only if it is faster (the choice is
    /// printed on stderr);
    /// `rayon` always uses rayon's pool. Without the flag the modes are
    /// solved one after the other. Every choice gives the same results.
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "auto", value_name = "HOW")]
    pub parallel: Option<ParallelArg>,
    /// Run even when the first step is infeasible (x0 outside every mode's
    /// feasible region, so Theorem 2 gives no guarantee); the summary's
    /// `status` and stderr say so. Without it such a run is an error.
    #[arg(long)]
    pub allow_infeasible_start: bool,
    /// Run on the tables of this file (written by `rmpc build` for the same
    /// scenario) instead of building them; the file's fingerprint must be
    /// the scenario's.
    #[arg(long, value_name = "FILE")]
    pub tables: Option<PathBuf>,
}

/// `rmpc build`.
#[derive(Debug, Args)]
pub struct BuildArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The tables file to write.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub out: PathBuf,
}

/// `rmpc sets`.
#[derive(Debug, Args)]
pub struct SetsArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Also write the full report as JSON: per mode the gain, all
    /// tightening vectors, the discretization (A, B1, B2), the expanded model
    /// (Â, B̂, F̂) and the terminal set as an H-representation.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also bound the maximal RCI set of each mode from outside: run the
    /// outside-in iteration for about SECONDS per mode (at least one
    /// iteration) and report how far the terminal set is from that bound
    /// (shrink factor λ*, shortfall, volume ratio).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub bracket: Option<std::time::Duration>,
    /// With `--bracket`: make the outside-in run a resumable job, writing
    /// `DIR/mode-<i>.txt` after every iteration (progress on stderr:
    /// iteration, facets, cut).
    #[arg(long, value_name = "DIR", requires = "bracket")]
    pub checkpoint: Option<PathBuf>,
    /// With `--checkpoint`: continue the job from its checkpoints (without
    /// it an existing checkpoint is an error, never overwritten).
    #[arg(long, requires = "checkpoint")]
    pub resume: bool,
}

/// A positive, finite number of seconds.
fn parse_seconds(s: &str) -> Result<std::time::Duration, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("`{s}`: need a positive, finite number of seconds"));
    }
    std::time::Duration::try_from_secs_f64(v).map_err(|e| format!("`{s}`: {e}"))
}

/// Errors of the command line.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// A library error.
    #[error(transparent)]
    Sim(#[from] sim::Error),
    /// Writing to stdout failed (a broken pipe is not reported).
    #[error("writing output")]
    Stdout(#[from] std::io::Error),
    /// No mode of the scenario can be used.
    #[error("no mode of scenario `{scenario}` has non-empty offline sets (see `rmpc sets`)")]
    NoModeLeft {
        /// The scenario name.
        scenario: String,
    },
    /// A command-line value is out of range.
    #[error("{what} {value}: {reason}")]
    BadArgument {
        /// The option.
        what: &'static str,
        /// The value given.
        value: usize,
        /// What is required.
        reason: &'static str,
    },
    /// A command-line value is rejected, with the reason.
    #[error("{flag}: {reason}")]
    Flag {
        /// The option.
        flag: &'static str,
        /// Why.
        reason: String,
    },
    /// A campaign failed.
    #[error(transparent)]
    Campaign(#[from] ::campaign::CampaignError),
    /// The QP solver could not be set up.
    #[error("QP solver: {reason}")]
    Solver {
        /// Why.
        reason: String,
    },
    /// The resumable outside-in job of a mode (`rmpc sets --checkpoint`)
    /// failed.
    #[error("the outside-in job of mode {mode}")]
    Checkpoint {
        /// The mode (from 1).
        mode: usize,
        /// Why.
        #[source]
        source: sim::outside_in::OutsideInError,
    },
    /// The bracket of a terminal set (`rmpc sets --bracket`) failed.
    #[error("the bracket of mode {mode}")]
    Bracket {
        /// The mode (from 1).
        mode: usize,
        /// Why.
        #[source]
        source: sim::study::StudyError,
    },
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Sim(e.into())
    }
}

impl CliError {
    /// Whether this is a broken pipe on stdout (exit 0, as `head` closed it).
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, CliError::Stdout(e) if e.kind() == std::io::ErrorKind::BrokenPipe)
    }
}

/// Resolves a `--scenario` value ([`Scenario::resolve`]: a built-in name,
/// else a file), parsed but not validated: the commands apply their
/// overrides, then prepare it (the one validation).
///
/// # Errors
/// [`ScenarioError`]: unknown name (for a value that is not a path), or the
/// file's errors (naming the file).
pub fn load_scenario(arg: &str) -> Result<Scenario, ScenarioError> {
    Scenario::resolve(arg, None)
}

/// Prepares a scenario read by [`load_scenario`]: an error names the file
/// when the scenario came from one.
///
/// # Errors
/// [`ScenarioError`] naming the file, the field and the reason.
pub fn prepare(arg: &str, s: &Scenario) -> Result<sim::Experiment, ScenarioError> {
    s.prepare().map_err(|e| match BUILTIN_NAMES.contains(&arg) {
        true => e,
        false => e.with_file(std::path::Path::new(arg)),
    })
}

fn store(a: &ScenarioArgs) -> SetStore {
    SetStore::standard(if a.no_cache { None } else { Some(a.cache.as_path()) })
}

/// A progress display for offline work on stderr (hidden when stderr is not
/// a terminal), and the callback that drives it (with `log`, also one line
/// per event on stderr).
pub fn offline_progress(log: bool) -> (ProgressBar, Arc<anytime::ProgressFn>) {
    let start = std::time::Instant::now();
    let pb = ProgressBar::new_spinner();
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let p2 = pb.clone();
    let f = move |mode: usize, p: &mpc::Progress| {
        let msg = format!("mode {} (δ = {}, ε = {}): {}", mode + 1, p.delay, p.eps, p.phase);
        if log {
            eprintln!("[{:>8.1} s] {msg}", start.elapsed().as_secs_f64());
        }
        p2.set_message(msg);
        p2.tick();
        std::ops::ControlFlow::Continue(())
    };
    (pb, Arc::new(f))
}

/// Prints the offline report as text ([`sim::report::OfflineText`]).
///
/// # Errors
/// Only write errors.
pub fn print_offline(s: &Scenario, r: &OfflineReport, out: &mut dyn Write) -> std::io::Result<()> {
    write!(out, "{}", sim::report::OfflineText { scenario: s, report: r })
}

/// Runs a parsed command line, writing data to `out`.
///
/// # Errors
/// [`CliError`]; the caller maps it to exit code 1.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Scenario { command } => match command {
            ScenarioCommand::List => {
                for n in BUILTIN_NAMES {
                    let s = Scenario::builtin(n)?;
                    writeln!(out, "{n:<20} {}", s.description)?;
                }
                Ok(())
            }
            ScenarioCommand::Show { name } => {
                let text =
                    Scenario::builtin_toml(&name).ok_or(ScenarioError::UnknownBuiltin { name })?;
                out.write_all(text.as_bytes())?;
                Ok(())
            }
            ScenarioCommand::Check { scenario } => {
                let s = load_scenario(&scenario)?;
                prepare(&scenario, &s)?;
                let count = |k: usize, one: &str, many: &str| {
                    format!("{k} {}", if k == 1 { one } else { many })
                };
                writeln!(
                    out,
                    "{scenario}: valid scenario `{}` ({}, {}, {})",
                    s.name,
                    count(s.n(), "state", "states"),
                    count(s.m(), "input", "inputs"),
                    count(s.modes.len(), "mode", "modes")
                )?;
                Ok(())
            }
        },
        Command::Sets(a) => {
            let s = load_scenario(&a.scenario.scenario)?;
            let exp = prepare(&a.scenario.scenario, &s)?;
            let st: Arc<dyn mpc::TerminalStore> = Arc::new(store(&a.scenario));
            let (pb, cb) = offline_progress(a.scenario.log_progress);
            let report = offline_report_of(&exp, Some(st), Some(cb));
            pb.finish_and_clear();
            let (report, tables) = report?;
            print_offline(&s, &report, out)?;
            match (a.bracket, &tables) {
                (Some(budget), Some(tables)) => print_brackets(tables, budget, &a, out)?,
                (Some(_), None) => writeln!(out, "no mode has a terminal set to bracket")?,
                (None, _) => {}
            }
            if let Some(p) = &a.json {
                write_json(&report, p).map_err(sim::Error::from)?;
                writeln!(out, "wrote {}", p.display())?;
            }
            Ok(())
        }
        Command::Simulate(a) => simulate_cmd(a, out),
        Command::Build(a) => build_cmd(a, out),
        Command::Qp(a) => qp::qp_cmd(a, out),
        Command::Campaign(a) => campaign::campaign_cmd(a, out),
    }
}

fn simulate_cmd(a: SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let mut s = load_scenario(&a.scenario.scenario)?;
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    if let Some(e) = a.estimator {
        s.estimator = match e {
            EstimatorArg::Uniform => EstimatorSpec::Uniform {},
            EstimatorArg::Vertex => EstimatorSpec::Vertex {},
            EstimatorArg::Zero => EstimatorSpec::Zero {},
        };
    }
    if let Some(k) = a.steps {
        if k == 0 {
            return Err(CliError::BadArgument {
                what: "--steps",
                value: 0,
                reason: "must be at least 1",
            });
        }
        s.steps = k;
    }
    // The one validation, after the overrides; the trace's size is checked
    // before anything is allocated: name the flag when --steps is the cause.
    let exp = match prepare(&a.scenario.scenario, &s) {
        Ok(exp) => exp,
        Err(e) => {
            return Err(match (e.field(), e.reason(), a.steps) {
                (Some(f), Some(r), Some(_)) if *f == sim::scenario::FieldPath::key("steps") => {
                    CliError::Flag { flag: "--steps", reason: r.to_string() }
                }
                _ => e.into(),
            });
        }
    };
    let (pb, cb) = offline_progress(a.scenario.log_progress);
    let parallelism = match a.parallel {
        None => Parallelism::Sequential,
        Some(ParallelArg::Rayon) => Parallelism::Rayon,
        Some(ParallelArg::Auto) => Parallelism::Auto,
    };
    let plan = SimOptions::default()
        .with_baselines(!a.no_baselines)
        .with_allow_infeasible_start(a.allow_infeasible_start)
        .with_parallelism(parallelism)
        .plan(exp.modes().len());
    let tables = match &a.tables {
        Some(path) => exp.load_tables(path),
        None => exp.build_tables(Some(Arc::new(store(&a.scenario))), Some(cb)),
    };
    // The tables are kept for the figures (the terminal sets).
    let (tables, trace) = match tables.map(Arc::new) {
        Ok(t) => {
            let trace = exp.run(&t, &plan);
            (Some(t), trace)
        }
        Err(e) => (None, Err(e)),
    };
    pb.finish_and_clear();
    let trace = no_mode_left(&s, trace, out)?;
    if let Some(c) = &trace.calibration {
        eprintln!("{}", sim::report::CalibrationText(c));
    }
    let metrics = Metrics::from(&trace);
    write!(out, "{}", sim::report::RunTable { trace: &trace, metrics: &metrics })?;
    if !trace.infeasible_start.is_empty() {
        let who: Vec<String> = trace.infeasible_start.iter().map(ToString::to_string).collect();
        eprintln!(
            "warning: {} ran from an infeasible first step (--allow-infeasible-start): \
             Theorem 2 does not apply; the summary's status is `infeasible-start`",
            who.join(", ")
        );
    }
    // summary.json is written last: a run that fails on the way leaves no
    // summary of its own (every file is written to a temporary name and
    // renamed, so none is half-written).
    let dir = &a.out;
    write_csv(&trace, dir.join("trace.csv")).map_err(sim::Error::from)?;
    if !a.no_plots {
        write_figures(&exp, tables.as_deref(), &trace, dir, out)?;
    }
    let summary = Summary::new(&trace, &metrics, concat!("rmpc ", env!("CARGO_PKG_VERSION")));
    write_json(&summary, dir.join("summary.json")).map_err(sim::Error::from)?;
    writeln!(
        out,
        "wrote {} and {}",
        dir.join("trace.csv").display(),
        dir.join("summary.json").display()
    )?;
    Ok(())
}

/// The figures of `rmpc simulate` (over S, U and, with `tables`, the
/// terminal sets and the initial mode's feasible set) and the line that
/// lists them.
fn write_figures(
    exp: &sim::Experiment,
    tables: Option<&anytime::Tables>,
    trace: &Trace,
    dir: &std::path::Path,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let setup = exp.setup();
    let labels = plot::Labels::from_scenario(&trace.scenario);
    let mut sets = plot::Sets::new(setup.state_set.clone(), setup.input_set.clone());
    if let Some(t) = tables {
        sets = sets.with_terminal_sets(t).with_feasible_set(t, setup.initial_mode, &labels);
    }
    let figs = plot::all(trace, &labels, &sets, dir).map_err(sim::Error::from)?;
    let text = figs.iter().all(|f| f.text);
    let mut stems: Vec<String> = Vec::new();
    for f in &figs {
        let stem = f.path.file_stem().map(|s| s.to_string_lossy().into_owned());
        if let Some(stem) = stem.filter(|s| !stems.contains(s)) {
            stems.push(stem);
        }
    }
    writeln!(
        out,
        "wrote {} figures ({}; PNG and SVG) in {}{}",
        figs.len(),
        stems.join(", "),
        dir.display(),
        if text { "" } else { " (without text: no usable system font)" }
    )?;
    Ok(())
}

/// How `--parallel` chooses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ParallelArg {
    /// Rayon only where a measurement at x0 finds it faster.
    Auto,
    /// Always rayon's pool.
    Rayon,
}

/// The value of an offline build or a run, or its error; when every mode
/// is excluded, each exclusion is printed first and the error is
/// [`CliError::NoModeLeft`].
fn no_mode_left<T>(
    s: &Scenario,
    r: Result<T, sim::Error>,
    out: &mut dyn Write,
) -> Result<T, CliError> {
    match r {
        Ok(t) => Ok(t),
        Err(sim::Error::Anytime(anytime::Error::AllModesExcluded { exclusions })) => {
            writeln!(out, "scenario {}: every mode has an empty offline set:", s.name)?;
            for x in &exclusions {
                writeln!(out, "  {}", sim::report::ExclusionText { scenario: s, exclusion: x })?;
            }
            Err(CliError::NoModeLeft { scenario: s.name.clone() })
        }
        Err(e) => Err(e.into()),
    }
}

fn build_cmd(a: BuildArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let s = load_scenario(&a.scenario.scenario)?;
    let exp = prepare(&a.scenario.scenario, &s)?;
    let (pb, cb) = offline_progress(a.scenario.log_progress);
    let start = std::time::Instant::now();
    let tables = exp.build_tables(Some(Arc::new(store(&a.scenario))), Some(cb));
    pb.finish_and_clear();
    let tables = no_mode_left(&s, tables, out)?;
    let built = start.elapsed();
    sim::TablesFile::save(&tables, &a.out).map_err(sim::Error::from)?;
    let bytes = std::fs::metadata(&a.out).map(|m| m.len()).map_err(CliError::Stdout)?;
    let excluded: Vec<String> =
        tables.excluded().iter().map(|x| (x.mode + 1).to_string()).collect();
    writeln!(out, "scenario    {}", s.name)?;
    writeln!(
        out,
        "modes       {} ({})",
        tables.modes().len(),
        if excluded.is_empty() {
            "none excluded".to_string()
        } else {
            format!("excluded: {} (see `rmpc sets`)", excluded.join(", "))
        }
    )?;
    writeln!(out, "fingerprint {}", tables.fingerprint().map_err(sim::Error::from)?)?;
    writeln!(out, "built in    {:.3} s", built.as_secs_f64())?;
    writeln!(out, "wrote {} ({bytes} bytes)", a.out.display())?;
    Ok(())
}

#[cfg(test)]
mod tests;

/// `rmpc sets --bracket`: one line per mode with a terminal set
/// ([`sim::report::BracketText`]); with `--checkpoint`, the outside-in run
/// of each mode is the resumable job of [`sim::outside_in`].
fn print_brackets(
    tables: &anytime::Tables,
    budget: std::time::Duration,
    a: &SetsArgs,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    writeln!(out, "\nmaximal RCI set C∞ of each terminal problem (13), bracketed:")?;
    for i in 0..tables.modes().len() {
        let Some(data) = tables.mode_data(i) else { continue };
        let mode = i + 1;
        let bracket = match &a.checkpoint {
            None => sim::study::terminal_bracket(data, budget, 2000, 1),
            Some(dir) => {
                let path = dir.join(format!("mode-{mode}.txt"));
                let log = &mut |it: &sim::outside_in::Iteration| {
                    eprintln!(
                        "mode {mode}: Ω_{}: {} facets, cut {:.3e}, {:.1} s",
                        it.iteration,
                        it.facets,
                        it.cut,
                        it.elapsed.as_secs_f64()
                    );
                };
                let outer = sim::outside_in::run(data, &path, a.resume, budget, log)
                    .map_err(|e| CliError::Checkpoint { mode, source: e })?;
                sim::study::bracket_by(data, outer, 2000, 1)
            }
        };
        let bracket = bracket.map_err(|source| CliError::Bracket { mode, source })?;
        let text = sim::report::BracketText { mode, bracket: &bracket, budget };
        writeln!(out, "  {text}")?;
    }
    Ok(())
}
