//! `rmpc campaign FILE` and `rmpc campaign merge DIR...`: many closed loops
//! over a grid, with a progress bar and ETA (see the `campaign` crate).

use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use campaign::grid::Axis;
use campaign::run::{Outcome, Phase, Progress};
use campaign::{Campaign, RunOptions};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sim::offline::SetStore;

use crate::CliError;

/// `rmpc campaign`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    /// `merge`, or nothing to run a campaign file.
    #[command(subcommand)]
    pub command: Option<CampaignCommand>,
    /// Running a campaign file.
    #[command(flatten)]
    pub run: CampaignRunArgs,
}

/// `rmpc campaign FILE …`.
#[derive(Debug, Args)]
pub struct CampaignRunArgs {
    /// The campaign file (TOML).
    #[arg(required = true, value_name = "FILE")]
    pub file: Option<PathBuf>,
    /// Output folder (runs already in it are skipped: resume).
    #[arg(long, short = 'o', default_value = "campaign-out", value_name = "DIR")]
    pub out: PathBuf,
    /// Run only shard K of N (deterministic: run i belongs to shard i mod N + 1).
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Worker threads (default: one per core).
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
    /// Folder caching computed terminal sets (shipped sets are read first).
    #[arg(long, default_value = ".rmpc-cache", value_name = "DIR")]
    pub cache: PathBuf,
    /// Do not read or write the cache folder.
    #[arg(long)]
    pub no_cache: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plots: bool,
}

/// `rmpc campaign merge`.
#[derive(Debug, Subcommand)]
pub enum CampaignCommand {
    /// Merge the output folders of shards into one (equal to the unsharded run).
    Merge {
        /// The shards' output folders.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// The merged output folder.
        #[arg(long, short = 'o', default_value = "campaign-out", value_name = "DIR")]
        out: PathBuf,
        /// Do not draw figures.
        #[arg(long)]
        no_plots: bool,
    },
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected K/N, e.g. 2/4"))?;
    let k: usize = k.trim().parse().map_err(|_| format!("`{s}`: K is not a number"))?;
    let n: usize = n.trim().parse().map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

fn progress_bar() -> (ProgressBar, Arc<campaign::run::ProgressFn>) {
    let pb = ProgressBar::new(0);
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {msg} {wide_bar} {pos}/{len} (ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let p2 = pb.clone();
    let last = Mutex::new(None::<Phase>);
    let f = move |p: Progress| {
        if let Ok(mut l) = last.lock()
            && *l != Some(p.phase)
        {
            *l = Some(p.phase);
            p2.reset();
            p2.set_message(match p.phase {
                Phase::Tables => "offline tables",
                _ => "closed loops",
            });
        }
        p2.set_length(p.total as u64);
        p2.set_position(p.done as u64);
        std::ops::ControlFlow::Continue(())
    };
    (pb, Arc::new(f))
}

/// Runs `rmpc campaign`.
///
/// # Errors
/// [`CliError::Campaign`] for a bad campaign file, another campaign in the
/// output folder, a failed run or an output file.
pub fn campaign_cmd(a: CampaignArgs, out: &mut dyn Write) -> Result<(), CliError> {
    match a.command {
        Some(CampaignCommand::Merge { dirs, out: dir, no_plots }) => {
            let opts = RunOptions::default().with_figures(!no_plots);
            let o = campaign::merge(&dirs, &dir, &opts)?;
            writeln!(out, "merged {} folders: {} rows", dirs.len(), o.rows.len())?;
            let c = campaign_of(&dir)?;
            report(&c, &o, &dir, out)
        }
        None => {
            let r = a.run;
            let Some(file) = r.file else {
                return Err(CliError::Flag {
                    flag: "FILE",
                    reason: "a campaign file is required".into(),
                });
            };
            let c = Campaign::from_toml_file(&file)?;
            let store = SetStore::standard(if r.no_cache { None } else { Some(r.cache.as_path()) });
            let (pb, cb) = progress_bar();
            let mut opts = RunOptions::default()
                .with_store(Arc::new(store))
                .with_progress(cb)
                .with_figures(!r.no_plots);
            if let Some((k, n)) = r.shard {
                opts = opts.with_shard(k, n);
            }
            if let Some(j) = r.jobs {
                opts = opts.with_jobs(usize::from(j));
            }
            let o = campaign::run(&c, &r.out, &opts);
            pb.finish_and_clear();
            let o = o?;
            writeln!(
                out,
                "campaign {}: {} runs{}, {} skipped (already in {}), {} done: {} closed loops in {:.2} s ({:.1} loops/s; offline tables {:.2} s)",
                c.spec.name,
                o.runs,
                r.shard.map_or(String::new(), |(k, n)| format!(" in shard {k}/{n}")),
                o.skipped,
                r.out.display(),
                o.done,
                o.loops,
                o.runs_time.as_secs_f64(),
                o.loops as f64 / o.runs_time.as_secs_f64().max(1e-9),
                o.tables_time.as_secs_f64()
            )?;
            report(&c, &o, &r.out, out)
        }
    }
}

fn campaign_of(dir: &std::path::Path) -> Result<Campaign, CliError> {
    let p = dir.join("campaign.json");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| campaign::CampaignError::Output { path: p.clone(), what: e.to_string() })?;
    let m: campaign::run::Manifest = serde_json::from_str(&text)
        .map_err(|e| campaign::CampaignError::Output { path: p, what: e.to_string() })?;
    Ok(Campaign::with_base(m.spec, m.base)?)
}

fn report(
    c: &Campaign,
    o: &Outcome,
    dir: &std::path::Path,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let ok: Vec<&campaign::Row> =
        o.rows.iter().filter(|r| r.status == campaign::Status::Ok).collect();
    let violations =
        ok.iter().filter(|r| !(r.min_state_margin >= 0.0 && r.min_input_margin >= 0.0)).count();
    let infeasible: u64 = ok.iter().map(|r| r.infeasible_steps).sum();
    let fallbacks: u64 = ok.iter().map(|r| r.fallbacks).sum();
    let not_ok = o.rows.len() - ok.len();
    writeln!(
        out,
        "{} closed loops with a feasible first step: {} with a violated constraint, {} infeasible steps, {} fallback steps; {} controllers not run or infeasible at step 0 (excluded offline, or outside the theorems' assumption)",
        ok.len(),
        violations,
        infeasible,
        fallbacks,
        not_ok
    )?;
    let axes: Vec<Axis> = Axis::ALL.iter().copied().filter(|&a| c.axis_len(a) > 1).collect();
    write!(out, "{:>5}", "cell")?;
    for a in &axes {
        write!(out, " {:>12}", a.name())?;
    }
    writeln!(
        out,
        " {:<20} {:>5} {:<13} {:>14} {:>10} {:>21} {:>7}",
        "rule", "pairs", "best fixed", "best mean", "rel. diff", "95% CI", "verdict"
    )?;
    for s in &o.cells {
        write!(out, "{:>5}", s.cell.index)?;
        for a in &axes {
            write!(out, " {:>12}", s.cell.label(*a))?;
        }
        writeln!(
            out,
            " {:<20} {:>5} {:<13} {:>14.2} {:>+9.3}% [{:>+8.3}%, {:>+8.3}%] {:>7}",
            s.rule,
            s.diff.n,
            s.best_fixed.as_deref().unwrap_or("none"),
            s.best_mean,
            100.0 * s.rel.mean,
            100.0 * s.rel.lo,
            100.0 * s.rel.hi,
            s.diff.verdict()
        )?;
    }
    writeln!(
        out,
        "wrote {}, {}, {}{}",
        dir.join("runs.csv").display(),
        dir.join("runs.parquet").display(),
        dir.join("cells.csv").display(),
        if o.figures.is_empty() {
            String::new()
        } else {
            format!(" and {} figures", o.figures.len())
        }
    )?;
    Ok(())
}
