//! The feasible-region study of issue 29: what a bigger terminal set buys
//! against a longer horizon.
//!
//! For each scenario (the initial mode's problem, `sim::study::one_mode`)
//! and each horizon N it computes three terminal sets of eq. (13):
//!
//! - `rpi`: the LQR maximal RPI set (the shipped method, `max-rpi-lqr`),
//!   verified;
//! - `rci`: the best certified RCI set within the budget: the maximal RCI set
//!   itself when outside-in converges within `--outer-budget`, else the
//!   inside-out growth from the RPI set within `--growth-budget`, verified by
//!   the exact verifier;
//! - `outer`: the outside-in iterate Omega_k at the deepest iteration reached
//!   within `--outer-budget` (contains the maximal RCI set; not invariant
//!   unless converged; only used to bound);
//!
//! then the share of Z = S x U (uniform samples of (x0, u_prev), ChaCha8,
//! `--seed`) whose first problem is feasible with each (95 % Wilson
//! interval), the online step time of the fixed-mode controller over
//! `--loops` closed loops of `--loop-steps` steps (through
//! `Experiment::run`) for `rpi` and `rci`, and figures of the regions on a
//! slice at zero velocity and zero previous input for the horizons of
//! `--figure-horizons`.
//!
//! Run (the whole study, both scenarios):
//! ```text
//! cargo run --release -p anytime-rmpc-sim --example feasible_region -- \
//!     --scenario scenarios/paper-scaled-cost.toml --scenario campaigns/braking.toml \
//!     --out docs/figures/feasible-region
//! ```
//! Writes `<out>/table.md`, `<out>/regions.csv` and
//! `<out>/<scenario>-N<n>.{svg,png}`; prints the table.

use std::error::Error;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mpc::TerminalChoice;
use plotters::coord::Shift;
use plotters::prelude::*;
use sim::closed_loop::ControllerId;
use sim::study::{self, FirstProblem, Fraction, StudySet};
use sim::{ControllerSpec, InfeasibleStart, RunPlan, Scenario};

type R<T> = Result<T, Box<dyn Error>>;

/// The command line.
#[derive(Debug, Clone)]
struct Args {
    scenarios: Vec<String>,
    out: PathBuf,
    horizons: Vec<usize>,
    figure_horizons: Vec<usize>,
    samples: usize,
    seed: u64,
    outer_budget: Duration,
    outer_iter: usize,
    growth_budget: Duration,
    growth_iter: usize,
    loops: usize,
    loop_steps: usize,
    grid: usize,
}

impl Default for Args {
    fn default() -> Self {
        Args {
            scenarios: Vec::new(),
            out: PathBuf::from("docs/figures/feasible-region"),
            horizons: vec![5, 10, 20, 30, 50],
            figure_horizons: vec![10, 50],
            samples: 3000,
            seed: 1,
            outer_budget: Duration::from_secs(30),
            outer_iter: 500,
            growth_budget: Duration::from_secs(20),
            growth_iter: 30,
            loops: 100,
            loop_steps: 100,
            grid: 61,
        }
    }
}

const USAGE: &str = "feasible_region [--scenario S]... [--out DIR] [--horizons 5,10,20,30,50] \
[--figure-horizons 10,50] [--samples 3000] [--seed 1] [--outer-budget 30] [--outer-iter 500] \
[--growth-budget 20] [--growth-iter 30] [--loops 100] [--loop-steps 100] [--grid 61]";

fn list(v: &str) -> R<Vec<usize>> {
    Ok(v.split(',').map(str::parse).collect::<Result<Vec<usize>, _>>()?)
}

fn parse_args() -> R<Args> {
    let mut a = Args::default();
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--help" || flag == "-h" {
            println!("{USAGE}");
            std::process::exit(0);
        }
        let v = it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        let secs = |v: &str| -> R<Duration> { Ok(Duration::from_secs_f64(v.parse()?)) };
        match flag.as_str() {
            "--scenario" => a.scenarios.push(v),
            "--out" => a.out = PathBuf::from(v),
            "--horizons" => a.horizons = list(&v)?,
            "--figure-horizons" => a.figure_horizons = list(&v)?,
            "--samples" => a.samples = v.parse()?,
            "--seed" => a.seed = v.parse()?,
            "--outer-budget" => a.outer_budget = secs(&v)?,
            "--outer-iter" => a.outer_iter = v.parse()?,
            "--growth-budget" => a.growth_budget = secs(&v)?,
            "--growth-iter" => a.growth_iter = v.parse()?,
            "--loops" => a.loops = v.parse()?,
            "--loop-steps" => a.loop_steps = v.parse()?,
            "--grid" => a.grid = v.parse()?,
            _ => return Err(format!("unknown flag {flag}\n{USAGE}").into()),
        }
    }
    if a.scenarios.is_empty() {
        a.scenarios = vec![
            "scenarios/paper-scaled-cost.toml".to_owned(),
            "campaigns/braking.toml".to_owned(),
        ];
    }
    Ok(a)
}

/// The three sets of the study, in the order of the table and the colours.
const SETS: [&str; 3] = ["rpi", "rci", "outer"];

/// One row of the table: one set at one horizon.
#[derive(Debug, Clone)]
struct Row {
    scenario: String,
    horizon: usize,
    set: &'static str,
    method: String,
    facets: usize,
    iterations: usize,
    offline: Duration,
    margin: Option<f64>,
    region: Fraction,
    solver_failures: usize,
    steps: Option<StepTimes>,
}

/// Online step times over the closed loops of one set.
#[derive(Debug, Clone, Copy)]
struct StepTimes {
    loops: usize,
    steps: usize,
    median_us: f64,
    worst_us: f64,
    infeasible_steps: usize,
}

fn main() -> R<()> {
    let args = parse_args()?;
    std::fs::create_dir_all(&args.out)?;
    let start = Instant::now();
    let mut rows = Vec::new();
    for s in &args.scenarios {
        study_scenario(&args, s, &mut rows, start)?;
    }
    print!("{}", write_outputs(&args, &rows, start)?);
    eprintln!("study done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// Writes `table.md` and `regions.csv` of the rows so far (after every
/// horizon, so that an interrupted study keeps what it measured); the table.
fn write_outputs(args: &Args, rows: &[Row], start: Instant) -> R<String> {
    let table = markdown(args, rows, start.elapsed());
    std::fs::write(args.out.join("table.md"), &table)?;
    std::fs::write(args.out.join("regions.csv"), csv(rows))?;
    Ok(table)
}

/// The three sets of one horizon, as (name, method, set record).
fn sets_at(args: &Args, exp: &sim::Experiment) -> R<(anytime::Tables, Vec<(String, StudySet)>)> {
    let t0 = Instant::now();
    let rpi_tables = study::build_tables(exp, TerminalChoice::MaxRpiLqr, true, None)?;
    let data = study::mode_data(&rpi_tables)?;
    let rpi = StudySet {
        set: data.terminal().set.clone(),
        iterations: data.terminal().iterations,
        converged: true,
        elapsed: t0.elapsed(),
        margin: data.terminal().verified,
    };
    eprintln!("  rpi: {} facets, {:.1} s", rpi.set.nrows(), rpi.elapsed.as_secs_f64());
    let outer = study::outer_bound(data, args.outer_budget, args.outer_iter)?;
    eprintln!(
        "  outer: {} facets at iteration {} (converged {}), {:.1} s",
        outer.set.nrows(),
        outer.iterations,
        outer.converged,
        outer.elapsed.as_secs_f64()
    );
    let (rci_method, rci) = if outer.converged {
        ("max-rci (outside-in, converged)".to_owned(), outer.clone())
    } else {
        let g = study::grown_set(data, args.growth_budget, args.growth_iter)?;
        let m = format!("inside-out from rpi, {} steps (converged {})", g.iterations, g.converged);
        (m, g)
    };
    eprintln!(
        "  rci: {} facets, {rci_method}, margin {:?}, {:.1} s",
        rci.set.nrows(),
        rci.margin,
        rci.elapsed.as_secs_f64()
    );
    let outer_method = if outer.converged {
        format!("outside-in, converged at {}", outer.iterations)
    } else {
        format!("outside-in Omega_{} (budget)", outer.iterations)
    };
    let named = vec![("max-rpi-lqr".to_owned(), rpi), (rci_method, rci), (outer_method, outer)];
    Ok((rpi_tables, named))
}

/// The rows of one scenario, appended to `rows`, and its figures.
fn study_scenario(args: &Args, arg: &str, rows: &mut Vec<Row>, start: Instant) -> R<()> {
    let scenario = Scenario::resolve(arg, None)?;
    let name = scenario.name.clone();
    for &n_h in &args.horizons {
        eprintln!("{name}, N = {n_h}");
        let exp = study::one_mode(&scenario, n_h)?;
        let (rpi_tables, named) = sets_at(args, &exp)?;
        let mut tables = vec![Arc::new(rpi_tables)];
        for (_, s) in &named[1..] {
            let given = TerminalChoice::Given(s.set.clone());
            tables.push(Arc::new(study::build_tables(&exp, given, false, None)?));
        }
        let points = study::sample_starts(&exp, args.samples, args.seed)?;
        let t0 = Instant::now();
        let (verdicts, failures) = verdicts(&tables, &points)?;
        eprintln!("  {} x 3 first problems in {:.1} s", points.len(), t0.elapsed().as_secs_f64());
        report_nesting(&verdicts);
        if args.figure_horizons.contains(&n_h) {
            for slice in slices(scenario.n()) {
                figure(args, &scenario, &exp, &tables, n_h, slice)?;
            }
        }
        for (k, ((method, s), t)) in named.iter().zip(&tables).enumerate() {
            let steps = if k < 2 && args.loops > 0 {
                Some(step_times(args, &scenario, t, &points, &verdicts[0], n_h)?)
            } else {
                None
            };
            rows.push(Row {
                scenario: name.clone(),
                horizon: n_h,
                set: SETS[k],
                method: method.clone(),
                facets: s.set.nrows(),
                iterations: s.iterations,
                offline: s.elapsed,
                margin: if k == 2 && !s.converged { None } else { s.margin },
                region: study::fraction(&verdicts[k]),
                solver_failures: failures[k],
                steps,
            });
        }
        write_outputs(args, rows, start)?;
    }
    Ok(())
}

/// Feasibility of every point with every set, and the solves that ended
/// neither solved nor infeasible (per set).
fn verdicts(
    tables: &[Arc<anytime::Tables>],
    points: &[Vec<f64>],
) -> R<(Vec<Vec<bool>>, Vec<usize>)> {
    let mut out = Vec::new();
    let mut failures = Vec::new();
    for t in tables {
        let mut p = FirstProblem::new(t)?;
        let mut bad = 0;
        let v = points
            .iter()
            .map(|z| {
                let st = p.status(z);
                if !matches!(
                    st,
                    mpc::QpStatus::Solved
                        | mpc::QpStatus::Infeasible
                        | mpc::QpStatus::InitialStateRejected { .. }
                ) {
                    bad += 1;
                }
                st == mpc::QpStatus::Solved
            })
            .collect();
        out.push(v);
        failures.push(bad);
    }
    Ok((out, failures))
}

/// Prints how many points break region(rpi) ⊆ region(rci) ⊆ region(outer).
fn report_nesting(v: &[Vec<bool>]) {
    let broken = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| **x && !**y).count();
    let (ab, bc) = (broken(&v[0], &v[1]), broken(&v[1], &v[2]));
    let shares: Vec<String> =
        v.iter().map(|x| format!("{:.2} %", 100.0 * study::fraction(x).estimate)).collect();
    eprintln!("  regions {shares:?}; nesting broken at {ab} (rpi/rci) and {bc} (rci/outer) points");
}

/// Step times of the fixed-mode controller with `tables` over closed loops
/// from the sampled points feasible with the RPI set (the first
/// `args.loops` of them), through `Experiment::run`.
fn step_times(
    args: &Args,
    scenario: &Scenario,
    tables: &Arc<anytime::Tables>,
    points: &[Vec<f64>],
    feasible: &[bool],
    n_h: usize,
) -> R<StepTimes> {
    let n = scenario.n();
    let plan = RunPlan::new(vec![ControllerSpec::fixed_mode(0)])
        .with_infeasible_start(InfeasibleStart::Skip);
    let mut times = Vec::new();
    let (mut loops, mut infeasible) = (0, 0);
    let starts = points.iter().zip(feasible).filter(|(_, f)| **f).map(|(z, _)| z);
    for (i, z) in starts.take(args.loops).enumerate() {
        let mut s = scenario.clone();
        s.x0 = z[..n].to_vec();
        s.u_prev = z[n..].to_vec();
        s.steps = args.loop_steps;
        s.seed = args.seed + i as u64;
        let exp = study::one_mode(&s, n_h)?;
        let trace = exp.run(tables, &plan)?;
        for run in trace.runs.iter().filter(|r| r.controller == ControllerId::FixedMode(0)) {
            loops += 1;
            for r in &run.records {
                times.push(r.step_time.as_secs_f64() * 1e6);
                infeasible += usize::from(!r.feasible);
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let median_us = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    let worst_us = times.last().copied().unwrap_or(f64::NAN);
    Ok(StepTimes { loops, steps: times.len(), median_us, worst_us, infeasible_steps: infeasible })
}

/// A slice of a figure: (pair of states, axis names, file suffix).
type Slice = ((usize, usize), (&'static str, &'static str), &'static str);

/// The slices of the figures: (pair of states, axis names, file suffix).
/// For the 4-state plant (px, py, vx, vy): (px, py) at zero velocity, and
/// (py, vy) at px = vx = 0, where the sets differ; for two states the (p, v)
/// plane itself. The previous input is zero, the other states too.
fn slices(n: usize) -> Vec<Slice> {
    if n >= 4 {
        vec![((0, 1), ("px", "py"), ""), ((1, 3), ("py", "vy"), "-py-vy")]
    } else {
        vec![((0, 1.min(n - 1)), ("p", "v"), "")]
    }
}

/// The region figure of one horizon: a grid on the slice, coloured by the
/// smallest set whose first problem is feasible there.
fn figure(
    args: &Args,
    scenario: &Scenario,
    exp: &sim::Experiment,
    tables: &[Arc<anytime::Tables>],
    n_h: usize,
    ((i, j), labels, suffix): ((usize, usize), (&str, &str), &str),
) -> R<()> {
    let (n, m) = (scenario.n(), scenario.m());
    let bb = exp.config().constraints.bounding_box()?;
    let (lo, hi) = (bb.lo(), bb.hi());
    let g = args.grid.max(2);
    let xs: Vec<f64> =
        (0..g).map(|k| lo[i] + (hi[i] - lo[i]) * k as f64 / (g - 1) as f64).collect();
    let ys: Vec<f64> =
        (0..g).map(|k| lo[j] + (hi[j] - lo[j]) * k as f64 / (g - 1) as f64).collect();
    let mut problems: Vec<FirstProblem> =
        tables.iter().map(|t| FirstProblem::new(t)).collect::<Result<_, _>>()?;
    let mut class = vec![vec![4u8; g]; g];
    for (b, &y) in ys.iter().enumerate() {
        for (a, &x) in xs.iter().enumerate() {
            let mut z = vec![0.0; n + m];
            z[i] = x;
            z[j] = y;
            if !exp.config().constraints.contains(faer::ColRef::from_slice(&z), exp.config().tol) {
                continue;
            }
            class[b][a] = problems.iter_mut().position(|p| p.feasible(&z)).map_or(3, |k| k as u8);
        }
    }
    let stem = format!("{}-N{n_h}{suffix}", scenario.name);
    let title = format!("{}: first problem feasible, N = {n_h}", scenario.name);
    let svg = args.out.join(format!("{stem}.svg"));
    let png = args.out.join(format!("{stem}.png"));
    sim::plot::register_font();
    {
        let root = SVGBackend::new(&svg, (640, 560)).into_drawing_area();
        draw_regions(&root, &title, labels, &xs, &ys, &class)?;
        root.present()?;
    }
    {
        let backend = sim::plot::Raster(BitMapBackend::new(&png, (640, 560)));
        let root = backend.into_drawing_area();
        draw_regions(&root, &title, labels, &xs, &ys, &class)?;
        root.present()?;
    }
    Ok(())
}

/// The colours and names of the classes of a figure's grid: 0 feasible
/// with rpi, 1 only with rci, 2 only with the outer bound, 3 infeasible in
/// Z (outside Z: white, no entry).
const CLASSES: [((u8, u8, u8), &str); 4] = [
    ((31, 119, 180), "feasible with rpi"),
    ((44, 160, 44), "only with rci"),
    ((255, 127, 14), "only with outer bound"),
    ((210, 210, 210), "infeasible"),
];

/// Draws the grid `class` (see [`CLASSES`]; 4 is outside Z), runs of one
/// class along x merged into one rectangle (small SVGs), the legend in a
/// strip of its own right of the chart.
fn draw_regions<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    labels: (&str, &str),
    xs: &[f64],
    ys: &[f64],
    class: &[Vec<u8>],
) -> R<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(w.saturating_sub(170));
    let (dx, dy) = (xs[1] - xs[0], ys[1] - ys[0]);
    let (x0, x1) = (xs[0] - dx / 2.0, xs[xs.len() - 1] + dx / 2.0);
    let (y0, y1) = (ys[0] - dy / 2.0, ys[ys.len() - 1] + dy / 2.0);
    let mut chart = ChartBuilder::on(&left)
        .caption(title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc(labels.0).y_desc(labels.1).disable_mesh().draw()?;
    for (k, ((r, g, b), _)) in CLASSES.iter().enumerate() {
        let c = RGBColor(*r, *g, *b);
        let mut rects = Vec::new();
        for (row_y, row) in ys.iter().zip(class) {
            let mut a = 0;
            while a < row.len() {
                let start = a;
                while a < row.len() && row[a] == row[start] {
                    a += 1;
                }
                if usize::from(row[start]) == k {
                    let (ya, yb) = (row_y - dy / 2.0, row_y + dy / 2.0);
                    let (xa, xb) = (xs[start] - dx / 2.0, xs[a - 1] + dx / 2.0);
                    rects.push(Rectangle::new([(xa, ya), (xb, yb)], c.filled()));
                }
            }
        }
        chart.draw_series(rects)?;
    }
    for (k, ((r, g, b), name)) in CLASSES.iter().enumerate() {
        let y = 60 + 24 * k as i32;
        let c = RGBColor(*r, *g, *b);
        right.draw(&Rectangle::new([(6, y - 6), (18, y + 6)], c.filled()))?;
        let font = ("sans-serif", 13).into_font().color(&BLACK);
        right.draw(&Text::new(name.to_owned(), (24, y - 7), font))?;
    }
    Ok(())
}

fn pct(f: &Fraction) -> String {
    format!("{:.2} [{:.2}, {:.2}]", 100.0 * f.estimate, 100.0 * f.lo, 100.0 * f.hi)
}

fn margin(r: &Row) -> String {
    match (r.set, r.margin) {
        ("outer", None) => "not invariant".to_owned(),
        (_, Some(m)) => format!("{m:.1e}"),
        (_, None) => "-".to_owned(),
    }
}

/// The markdown table of every row, the budgets and the answer.
fn markdown(args: &Args, rows: &[Row], total: Duration) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Budgets: outside-in {:.0} s (at most {} iterations), inside-out growth {:.0} s (at most {} \
         steps) per horizon; {} samples of Z = S x U, seed {}; {} closed loops of {} steps per set; \
         whole study {:.0} s.\n",
        args.outer_budget.as_secs_f64(),
        args.outer_iter,
        args.growth_budget.as_secs_f64(),
        args.growth_iter,
        args.samples,
        args.seed,
        args.loops,
        args.loop_steps,
        total.as_secs_f64()
    );
    let mut names: Vec<&str> = rows.iter().map(|r| r.scenario.as_str()).collect();
    names.dedup();
    for name in names {
        let rs: Vec<&Row> = rows.iter().filter(|r| r.scenario == name).collect();
        let _ = writeln!(s, "### {name}\n");
        s.push_str(
            "| N | set | method | facets | offline (s) | verified margin | region % of Z [95 % CI] \
             | step median (µs) | step worst (µs) |\n|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in &rs {
            let (med, worst) = match r.steps {
                Some(t) => (format!("{:.1}", t.median_us), format!("{:.1}", t.worst_us)),
                None => ("-".to_owned(), "-".to_owned()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} |",
                r.horizon,
                r.set,
                r.method,
                r.facets,
                r.offline.as_secs_f64(),
                margin(r),
                pct(&r.region),
                med,
                worst
            );
        }
        s.push('\n');
        answer(&mut s, &rs);
    }
    s
}

/// The answer of issue 29 for one scenario: the shortest N at which the RPI
/// set's region reaches the outer bound's at the longest horizon within one
/// percentage point.
fn answer(s: &mut String, rs: &[&Row]) {
    let Some(n_max) = rs.iter().map(|r| r.horizon).max() else { return };
    let get = |set: &str, n: usize| {
        rs.iter().find(|r| r.set == set && r.horizon == n).map(|r| r.region.estimate)
    };
    let (Some(c), Some(a)) = (get("outer", n_max), get("rpi", n_max)) else { return };
    let mut ns: Vec<usize> = rs.iter().map(|r| r.horizon).collect();
    ns.sort_unstable();
    ns.dedup();
    let reach = ns.iter().find(|&&n| get("rpi", n).is_some_and(|v| v >= c - 0.01));
    let _ = writeln!(
        s,
        "At N = {n_max}: outer bound {:.2} %, rpi {:.2} % (gap {:.2} percentage points). \
         Shortest N at which rpi is within one point of the outer bound at N = {n_max}: {}.\n",
        100.0 * c,
        100.0 * a,
        100.0 * (c - a),
        reach.map_or("none of the horizons studied".to_owned(), |n| n.to_string())
    );
}

/// The raw numbers, one line per row.
fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "scenario,horizon,set,method,facets,iterations,offline_s,margin,samples,feasible,\
         fraction,lo,hi,solver_failures,loops,steps,step_median_us,step_worst_us,infeasible_steps\n",
    );
    for r in rows {
        let t = r.steps;
        let _ = writeln!(
            s,
            "{},{},{},\"{}\",{},{},{:.3},{},{},{},{:.6},{:.6},{:.6},{},{},{},{},{},{}",
            r.scenario,
            r.horizon,
            r.set,
            r.method,
            r.facets,
            r.iterations,
            r.offline.as_secs_f64(),
            r.margin.map_or(String::new(), |m| format!("{m:e}")),
            r.region.samples,
            r.region.inside,
            r.region.estimate,
            r.region.lo,
            r.region.hi,
            r.solver_failures,
            t.map_or(String::new(), |t| t.loops.to_string()),
            t.map_or(String::new(), |t| t.steps.to_string()),
            t.map_or(String::new(), |t| format!("{:.1}", t.median_us)),
            t.map_or(String::new(), |t| format!("{:.1}", t.worst_us)),
            t.map_or(String::new(), |t| t.infeasible_steps.to_string()),
        );
    }
    s
}
