//! Figures of a closed-loop trace, PNG and SVG, like the paper's Fig. 3–6.
//!
//! This module owns the figures: [`trajectory`] (true and estimated
//! positions of Algorithm 1 over the polygon of the safe set projected on
//! the first two coordinates, with the fixed-mode trajectories; Fig. 3),
//! [`velocities`] (the other states, true and estimated; Fig. 4),
//! [`inputs`] (Fig. 5) and [`modes`] (the mode in force per step; Fig. 6).
//! [`all`] writes every figure in both formats.
//!
//! Text is drawn with DejaVu Sans, embedded in the crate
//! (`data/fonts/DejaVuSans.ttf`, Bitstream Vera licence in
//! `data/fonts/LICENSE-DejaVu.txt`) and rendered by plotters' pure-Rust
//! `ab_glyph` path, so figures need no system font and no C library. Should
//! text still fail to draw, the figure is redrawn without any text (no
//! caption, labels or legend) rather than failing; [`Rendered::text`] says
//! which happened.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use polytope::{Polytope, Tol};

use crate::closed_loop::{ControllerId, Run};
use crate::trace::Trace;

/// Failure to draw or write a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The drawing backend failed (even without text).
    #[error("{}: cannot draw the figure", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// The backend's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The folder could not be created.
    #[error("cannot create {}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The trace has no run of Algorithm 1 to plot.
    #[error("the trace has no run of Algorithm 1")]
    NoAnytimeRun,
}

/// A written figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rendered {
    /// The file.
    pub path: PathBuf,
    /// Whether text (caption, labels, legend) was drawn.
    pub text: bool,
}

#[derive(Debug, Clone, Copy)]
enum Style {
    Line,
    Thin,
    Dots,
}

struct Series {
    label: String,
    color: RGBColor,
    style: Style,
    points: Vec<(f64, f64)>,
}

struct Chart {
    title: String,
    x_desc: String,
    y_desc: String,
    polygon: Option<Vec<(f64, f64)>>,
    series: Vec<Series>,
    size: (u32, u32),
    y_range: Option<(f64, f64)>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn bounds(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let pts =
        chart.series.iter().flat_map(|s| s.points.iter()).chain(chart.polygon.iter().flatten());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let pad = |a: f64, b: f64| {
        if !a.is_finite() {
            return (0.0, 1.0);
        }
        let w = (b - a).abs().max(1e-9 * a.abs().max(1.0));
        (a - 0.05 * w, b + 0.05 * w)
    };
    (pad(x0, x1), pad(y0, y1))
}

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart,
    text: bool,
) -> DrawResult<DB::ErrorType> {
    root.fill(&WHITE)?;
    let ((x0, x1), (mut y0, mut y1)) = bounds(chart);
    if let Some((a, b)) = chart.y_range {
        (y0, y1) = (a, b);
    }
    let mut b = ChartBuilder::on(root);
    b.margin(12);
    if text {
        b.caption(&chart.title, ("sans-serif", 22)).x_label_area_size(40).y_label_area_size(60);
    } else {
        b.x_label_area_size(4).y_label_area_size(4);
    }
    let mut ctx = b.build_cartesian_2d(x0..x1, y0..y1)?;
    if text {
        ctx.configure_mesh()
            .x_desc(&chart.x_desc)
            .y_desc(&chart.y_desc)
            .light_line_style(WHITE)
            .draw()?;
    } else {
        ctx.configure_mesh().x_labels(0).y_labels(0).light_line_style(WHITE).draw()?;
    }
    if let Some(poly) = &chart.polygon {
        let mut closed = poly.clone();
        if let Some(&first) = poly.first() {
            closed.push(first);
        }
        ctx.draw_series(std::iter::once(Polygon::new(
            poly.clone(),
            RGBColor(230, 236, 245).filled(),
        )))?;
        let a = ctx.draw_series(LineSeries::new(closed, BLACK.stroke_width(2)))?;
        if text {
            a.label("safe set S (projected)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
    }
    for s in &chart.series {
        let c = s.color;
        let anno = match s.style {
            Style::Line => ctx.draw_series(LineSeries::new(s.points.clone(), c.stroke_width(2)))?,
            Style::Thin => {
                ctx.draw_series(LineSeries::new(s.points.clone(), c.mix(0.8).stroke_width(1)))?
            }
            Style::Dots => {
                ctx.draw_series(s.points.iter().map(|&p| Circle::new(p, 1, c.mix(0.6).filled())))?
            }
        };
        if text {
            anno.label(&s.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
            });
        }
    }
    if text {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// DejaVu Sans (Bitstream Vera licence, see `data/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");

/// Registers [`FONT`] as plotters' `sans-serif` family, once per process;
/// whether that succeeded.
fn font_registered() -> bool {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .is_ok()
    })
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family (once
/// per process), for other crates' figures; whether text can be drawn.
pub fn register_font() -> bool {
    font_registered()
}

/// Draws `chart` into a temporary file of the target's folder and renames
/// it over `path`, so that a figure is either written whole or reported as
/// an error (a backend that fails silently leaves no temporary file, and
/// the rename reports it).
fn render(chart: &Chart, path: &Path) -> Result<Rendered, PlotError> {
    let text = font_registered();
    let svg = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    type Failure = Box<dyn std::error::Error + Send + Sync>;
    let attempt = |tmp: &Path, text: bool| -> Result<(), Failure> {
        if svg {
            let root = SVGBackend::new(tmp, chart.size).into_drawing_area();
            draw(&root, chart, text).map_err(|e| Box::new(e) as Failure)
        } else {
            let root = BitMapBackend::new(tmp, chart.size).into_drawing_area();
            draw(&root, chart, text).map_err(|e| Box::new(e) as Failure)
        }
    };
    let mut drawn = text;
    let mut failure: Option<Failure> = None;
    // The one atomic-write helper: the backend writes the temporary file
    // (named like the target, so it picks the format from the extension).
    let written = crate::output::replace_atomically(path, |tmp| {
        match attempt(tmp, text) {
            Ok(()) => {}
            Err(_) => match attempt(tmp, false) {
                Ok(()) => drawn = false,
                Err(e) => {
                    failure = Some(e);
                    return Err(std::io::Error::other("drawing failed"));
                }
            },
        }
        // A backend that fails silently writes nothing: never ship an empty figure.
        if std::fs::metadata(tmp)?.len() == 0 {
            return Err(std::io::Error::other("the figure backend wrote nothing"));
        }
        Ok(())
    });
    match (written, failure) {
        (_, Some(source)) => Err(PlotError::Draw { path: path.to_path_buf(), source }),
        (Err((path, source)), None) => Err(PlotError::Io { path, source }),
        (Ok(()), None) => Ok(Rendered { path: path.to_path_buf(), text: drawn }),
    }
}

fn anytime(trace: &Trace) -> Result<&Run, PlotError> {
    trace.run(ControllerId::Anytime).ok_or(PlotError::NoAnytimeRun)
}

fn times(trace: &Trace, run: &Run) -> Vec<f64> {
    let t = trace.scenario.plant.period;
    run.records.iter().map(|r| r.k as f64 * t).collect()
}

fn state_label(i: usize, n: usize) -> String {
    // The case study's names when the plant is 4-state planar.
    if n == 4 { ["px", "py", "vx", "vy"][i].to_owned() } else { format!("x_{}", i + 1) }
}

/// The safe set's polygon on the first two coordinates (`None` when the
/// projection is unbounded, empty or fails).
pub fn safe_polygon(s: &Polytope) -> Option<Vec<(f64, f64)>> {
    if s.dim() < 2 {
        return None;
    }
    let tol = Tol::DEFAULT;
    let p2 = if s.dim() == 2 { s.clone() } else { s.project(&[0, 1], tol).ok()? };
    let v = p2.vertices_2d(tol).ok()?;
    Some(v.into_iter().map(|[x, y]| (x, y)).collect())
}

/// Fig. 3: positions (first two states) of Algorithm 1, true and estimated,
/// over the projected safe set, with every fixed-mode run's true positions.
///
/// # Errors
/// [`PlotError`]; a trace with fewer than two states has no such figure.
pub fn trajectory(
    trace: &Trace,
    safe: Option<&[(f64, f64)]>,
    path: impl AsRef<Path>,
) -> Result<Rendered, PlotError> {
    let n = trace.scenario.n();
    let any = anytime(trace)?;
    let pos = |run: &Run, est: bool| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = run
            .records
            .iter()
            .map(|r| if est { (r.x_hat[0], r.x_hat[1 % n]) } else { (r.x[0], r.x[1 % n]) })
            .collect();
        if !est {
            v.push((run.x_final[0], run.x_final[1 % n]));
        }
        v
    };
    let mut series = Vec::new();
    for (i, run) in trace.runs.iter().filter(|r| r.controller != ControllerId::Anytime).enumerate()
    {
        series.push(Series {
            label: format!("{} (true)", run.controller),
            color: PALETTE[2 + i % 4],
            style: Style::Thin,
            points: pos(run, false),
        });
    }
    series.push(Series {
        label: "anytime (estimated)".into(),
        color: PALETTE[1],
        style: Style::Dots,
        points: pos(any, true),
    });
    series.push(Series {
        label: "anytime (true)".into(),
        color: PALETTE[0],
        style: Style::Line,
        points: pos(any, false),
    });
    let chart = Chart {
        title: format!("{}: trajectory and safe set of positions", trace.scenario.name),
        x_desc: state_label(0, n),
        y_desc: state_label(1.min(n - 1), n),
        polygon: safe.map(<[_]>::to_vec),
        series,
        size: (800, 700),
        y_range: None,
    };
    render(&chart, path.as_ref())
}

fn time_chart(
    trace: &Trace,
    title: &str,
    y_desc: &str,
    pick: &[(String, Vec<f64>, bool)],
) -> Chart {
    let run = trace.run(ControllerId::Anytime);
    let t = run.map(|r| times(trace, r)).unwrap_or_default();
    let series = pick
        .iter()
        .enumerate()
        .map(|(i, (label, ys, est))| Series {
            label: label.clone(),
            color: PALETTE[i % PALETTE.len()],
            style: if *est { Style::Dots } else { Style::Line },
            points: t.iter().copied().zip(ys.iter().copied()).collect(),
        })
        .collect();
    Chart {
        title: format!("{}: {title}", trace.scenario.name),
        x_desc: "t (s)".into(),
        y_desc: y_desc.into(),
        polygon: None,
        series,
        size: (900, 500),
        y_range: None,
    }
}

/// Fig. 4: the states beyond the first two (the velocities of the case
/// study) of Algorithm 1, true and estimated, over time.
///
/// # Errors
/// [`PlotError`].
pub fn velocities(trace: &Trace, path: impl AsRef<Path>) -> Result<Rendered, PlotError> {
    let run = anytime(trace)?;
    let n = trace.scenario.n();
    let dims: Vec<usize> = if n > 2 { (2..n).collect() } else { (0..n).collect() };
    let mut pick = Vec::new();
    for &i in &dims {
        let name = state_label(i, n);
        pick.push((format!("{name} (true)"), run.records.iter().map(|r| r.x[i]).collect(), false));
        pick.push((
            format!("{name} (estimated)"),
            run.records.iter().map(|r| r.x_hat[i]).collect(),
            true,
        ));
    }
    render(
        &time_chart(trace, "estimated and true velocities (anytime)", "velocity", &pick),
        path.as_ref(),
    )
}

/// Fig. 5: the inputs of Algorithm 1 over time.
///
/// # Errors
/// [`PlotError`].
pub fn inputs(trace: &Trace, path: impl AsRef<Path>) -> Result<Rendered, PlotError> {
    let run = anytime(trace)?;
    let m = trace.scenario.m();
    let names = ["ax", "ay"];
    let pick: Vec<_> = (0..m)
        .map(|i| {
            let name = if m == 2 { names[i].to_owned() } else { format!("u_{}", i + 1) };
            (name, run.records.iter().map(|r| r.u[i]).collect(), false)
        })
        .collect();
    render(&time_chart(trace, "control inputs (anytime)", "input", &pick), path.as_ref())
}

/// Fig. 6: the mode in force at each step under Algorithm 1 (1-based).
///
/// # Errors
/// [`PlotError`].
pub fn modes(trace: &Trace, path: impl AsRef<Path>) -> Result<Rendered, PlotError> {
    let run = anytime(trace)?;
    let t = trace.scenario.plant.period;
    // A staircase: hold each mode over its step.
    let mut pts = Vec::with_capacity(2 * run.records.len());
    for r in &run.records {
        let m = (r.mode + 1) as f64;
        pts.push((r.k as f64 * t, m));
        pts.push(((r.k + 1) as f64 * t, m));
    }
    let mut chart = time_chart(trace, "estimation mode in force (anytime)", "mode", &[]);
    chart.series.push(Series {
        label: "mode".into(),
        color: PALETTE[0],
        style: Style::Line,
        points: pts,
    });
    chart.y_range = Some((0.5, trace.scenario.modes.len() as f64 + 0.5));
    render(&chart, path.as_ref())
}

/// Writes `trajectory`, `velocities`, `inputs` and `modes` as PNG and SVG
/// into `dir`.
///
/// # Errors
/// The first [`PlotError`].
pub fn all(
    trace: &Trace,
    safe: Option<&[(f64, f64)]>,
    dir: impl AsRef<Path>,
) -> Result<Vec<Rendered>, PlotError> {
    let dir = dir.as_ref();
    let mut out = Vec::new();
    for ext in ["png", "svg"] {
        out.push(trajectory(trace, safe, dir.join(format!("trajectory.{ext}")))?);
        out.push(velocities(trace, dir.join(format!("velocities.{ext}")))?);
        out.push(inputs(trace, dir.join(format!("inputs.{ext}")))?);
        out.push(modes(trace, dir.join(format!("modes.{ext}")))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
