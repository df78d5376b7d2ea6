//! The four figures of a trace, as [`Figure`]s handed to the renderer.
//!
//! This module owns what each figure shows (which series, in which colour
//! and order) and the colour of each series across figures ([`Colors`]).

use std::path::Path;

use super::chart::{Figure, Panel, Series, Style, render};
use super::sets::{coordinate_bounds, slice_polygon};
use super::style::palette;
use super::{Labels, PlotError, Rendered, Sets};
use crate::closed_loop::{ControllerId, Run};
use crate::trace::Trace;

/// Black: the outline of S.
const BLACK: (u8, u8, u8) = (0, 0, 0);
/// The feasible set's dashed outline on the phase plot (a grey apart from the
/// palette's colours).
const FEASIBLE: (u8, u8, u8) = (110, 110, 110);
/// Dark grey: bound lines.
const BOUND: (u8, u8, u8) = (80, 80, 80);

/// The colour of every series of a trace, the same in every figure:
/// Algorithm 1 first, its estimates next, then the other controllers in
/// trace order, then the terminal sets.
pub(crate) struct Colors {
    /// Per run of the trace (in `trace.runs` order).
    pub runs: Vec<(u8, u8, u8)>,
    /// Algorithm 1's estimates.
    pub estimate: (u8, u8, u8),
    /// Per terminal set of the [`Sets`].
    pub terminal: Vec<(u8, u8, u8)>,
}

impl Colors {
    pub fn new(trace: &Trace, terminal_sets: usize) -> Self {
        let p = palette(trace.runs.len() + 2 + terminal_sets);
        let mut next = 2;
        let runs = trace
            .runs
            .iter()
            .map(|r| {
                if r.controller == ControllerId::Anytime {
                    p[0]
                } else {
                    next += 1;
                    p[next - 1]
                }
            })
            .collect();
        // Without a run of Algorithm 1, p[0] and p[1] are simply unused.
        let terminal = (0..terminal_sets).map(|i| p[next + i]).collect();
        Colors { runs, estimate: p[1], terminal }
    }
}

/// The runs with their colours in drawing order: the other controllers in
/// trace order, Algorithm 1 last (on top, and last in the legend).
fn drawing_order<'a>(trace: &'a Trace, colors: &Colors) -> Vec<(&'a Run, (u8, u8, u8))> {
    let mut v: Vec<_> = trace.runs.iter().zip(colors.runs.iter().copied()).collect();
    v.sort_by_key(|(r, _)| r.controller == ControllerId::Anytime);
    v
}

fn anytime(trace: &Trace) -> Result<&Run, PlotError> {
    trace.run(ControllerId::Anytime).ok_or(PlotError::NoAnytimeRun)
}

/// The true state `i` of `run` at every sampling instant, the final state
/// included, against time.
fn state_over_time(trace: &Trace, run: &Run, i: usize) -> Vec<(f64, f64)> {
    let t = trace.scenario.plant.period;
    let mut v: Vec<(f64, f64)> = run.records.iter().map(|r| (r.k as f64 * t, r.x[i])).collect();
    let end = run.records.last().map_or(0, |r| r.k + 1);
    if let Some(&x) = run.x_final.get(i) {
        v.push((end as f64 * t, x));
    }
    v
}

/// Dashed lines across `[t0, t1]` at the bounds `set` puts on coordinate
/// `i` alone.
fn bound_lines(
    bounds: &[(Option<f64>, Option<f64>)],
    i: usize,
    (t0, t1): (f64, f64),
    label: &str,
) -> Vec<Series> {
    let Some(&(lo, hi)) = bounds.get(i) else { return vec![] };
    [lo, hi]
        .into_iter()
        .flatten()
        .map(|b| Series {
            label: label.to_owned(),
            color: BOUND,
            style: Style::Dashed,
            points: vec![(t0, b), (t1, b)],
        })
        .collect()
}

/// The time span of a trace: 0 to the end of its longest run.
fn span(trace: &Trace) -> (f64, f64) {
    let t = trace.scenario.plant.period;
    let steps =
        trace.runs.iter().filter_map(|r| r.records.last()).map(|r| r.k + 1).max().unwrap_or(1);
    (0.0, steps as f64 * t)
}

fn title(trace: &Trace, what: &str) -> String {
    format!("{}: {what}", trace.scenario.name)
}

/// Fig. 3: the phase plot of the pair of states [`Labels::phase_pair`]:
/// every controller's true trajectory, Algorithm 1's estimates as dots,
/// over the slice of S and of each terminal set at the other coordinates =
/// 0 (S alone when the plant has two states: then it is no slice).
///
/// # Errors
/// [`PlotError`]; [`PlotError::PhasePair`] when the pair is not two
/// different states of the plant.
pub fn trajectory(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
    path: impl AsRef<Path>,
) -> Result<Rendered, PlotError> {
    render(&trajectory_figure(trace, labels, sets)?, path.as_ref())
}

/// The figure of [`trajectory`].
pub(crate) fn trajectory_figure(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
) -> Result<Figure, PlotError> {
    let n = trace.scenario.n();
    let (i, j) = labels.phase_pair(n)?;
    let any = anytime(trace)?;
    let colors = Colors::new(trace, sets.terminal.len());
    let mut series = Vec::new();
    let state = sets.state.as_ref().and_then(|s| Some((s.dim(), slice_polygon(s, (i, j))?)));
    if let Some((dim, poly)) = state {
        let label = if dim == 2 { "S".to_owned() } else { "S (slice at 0)".to_owned() };
        series.push(Series { label, color: BLACK, style: Style::Region, points: poly });
    }
    if let Some(f) = sets.feasible.as_ref().filter(|f| f.pair == (i, j)) {
        let label = if n == 2 { f.label.clone() } else { format!("{} (slice at 0)", f.label) };
        let mut points = f.points.clone();
        points.extend(f.points.first().copied());
        series.push(Series { label, color: FEASIBLE, style: Style::Dashed, points });
    }
    for ((name, c), &color) in sets.terminal.iter().zip(&colors.terminal) {
        if let Some(poly) = slice_polygon(c, (i, j)) {
            let label = if c.dim() == 2 { name.clone() } else { format!("{name} (slice at 0)") };
            series.push(Series { label, color, style: Style::Outline, points: poly });
        }
    }
    let pair = |run: &Run| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = run.records.iter().map(|r| (r.x[i], r.x[j])).collect();
        if let (Some(&a), Some(&b)) = (run.x_final.get(i), run.x_final.get(j)) {
            v.push((a, b));
        }
        v
    };
    // Other controllers below Algorithm 1, its estimates below its truth.
    for (run, &color) in trace.runs.iter().zip(&colors.runs) {
        if run.controller != ControllerId::Anytime {
            let label = run.controller.to_string();
            series.push(Series { label, color, style: Style::Line, points: pair(run) });
        }
    }
    series.push(Series {
        label: "anytime (estimated)".into(),
        color: colors.estimate,
        style: Style::Dots,
        points: any.records.iter().map(|r| (r.x_hat[i], r.x_hat[j])).collect(),
    });
    let at = trace.runs.iter().position(|r| r.controller == ControllerId::Anytime);
    series.push(Series {
        label: "anytime".into(),
        color: at.map_or(colors.estimate, |k| colors.runs[k]),
        style: Style::Line,
        points: pair(any),
    });
    let fig = Figure {
        title: title(
            trace,
            &format!("phase plot {} / {}", labels.state_name(i), labels.state_name(j)),
        ),
        x_desc: labels.state_axis(i),
        panels: vec![Panel { y_desc: labels.state_axis(j), series, ..Panel::default() }],
        panel_size: (760, 640),
    };
    Ok(fig)
}

/// Fig. 4: one panel per state over time: every controller's true state,
/// Algorithm 1's estimate as dots, dashed lines at the bounds S puts on that
/// state alone, and a black dashed line at the set-point `[setpoint] x`, if
/// any.
///
/// # Errors
/// [`PlotError`].
pub fn states(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
    path: impl AsRef<Path>,
) -> Result<Rendered, PlotError> {
    render(&states_figure(trace, labels, sets)?, path.as_ref())
}

/// The figure of [`states`].
pub(crate) fn states_figure(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
) -> Result<Figure, PlotError> {
    let any = anytime(trace)?;
    let colors = Colors::new(trace, 0);
    let bounds = sets.state.as_ref().map(coordinate_bounds).unwrap_or_default();
    let t = trace.scenario.plant.period;
    let panels = (0..trace.scenario.n())
        .map(|i| {
            let mut series = bound_lines(&bounds, i, span(trace), "bound of S");
            if let Some(x_s) = trace.scenario.setpoint.as_ref().and_then(|sp| sp.x.get(i)) {
                let (t0, t1) = span(trace);
                let points = vec![(t0, *x_s), (t1, *x_s)];
                series.push(Series {
                    label: "set-point".into(),
                    color: BLACK,
                    style: Style::Dashed,
                    points,
                });
            }
            // The estimates below the true states (dense dots would hide them).
            series.push(Series {
                label: "anytime (estimated)".into(),
                color: colors.estimate,
                style: Style::Dots,
                points: any.records.iter().map(|r| (r.k as f64 * t, r.x_hat[i])).collect(),
            });
            for (run, color) in drawing_order(trace, &colors) {
                let label = run.controller.to_string();
                let points = state_over_time(trace, run, i);
                series.push(Series { label, color, style: Style::Line, points });
            }
            Panel { y_desc: labels.state_axis(i), series, ..Panel::default() }
        })
        .collect();
    let fig = Figure {
        title: title(trace, "states, true and estimated"),
        x_desc: "t (s)".into(),
        panels,
        panel_size: (900, 210),
    };
    Ok(fig)
}

/// Fig. 5: one panel per input over time, held over each step: every
/// controller, dashed lines at the bounds U puts on that input alone.
///
/// # Errors
/// [`PlotError`].
pub fn inputs(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
    path: impl AsRef<Path>,
) -> Result<Rendered, PlotError> {
    render(&inputs_figure(trace, labels, sets)?, path.as_ref())
}

/// The figure of [`inputs`].
pub(crate) fn inputs_figure(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
) -> Result<Figure, PlotError> {
    anytime(trace)?;
    let colors = Colors::new(trace, 0);
    let bounds = sets.input.as_ref().map(coordinate_bounds).unwrap_or_default();
    let t = trace.scenario.plant.period;
    let panels = (0..trace.scenario.m())
        .map(|i| {
            let mut series = bound_lines(&bounds, i, span(trace), "bound of U");
            for (run, color) in drawing_order(trace, &colors) {
                let mut points = Vec::with_capacity(2 * run.records.len());
                for r in &run.records {
                    points.push((r.k as f64 * t, r.u[i]));
                    points.push(((r.k + 1) as f64 * t, r.u[i]));
                }
                let label = run.controller.to_string();
                series.push(Series { label, color, style: Style::Line, points });
            }
            Panel { y_desc: labels.input_axis(i), series, ..Panel::default() }
        })
        .collect();
    let fig = Figure {
        title: title(trace, "inputs"),
        x_desc: "t (s)".into(),
        panels,
        panel_size: (900, 210),
    };
    Ok(fig)
}

/// Fig. 6: the mode in force at each step under Algorithm 1 (1-based, one
/// tick per mode).
///
/// # Errors
/// [`PlotError`].
pub fn modes(trace: &Trace, path: impl AsRef<Path>) -> Result<Rendered, PlotError> {
    render(&modes_figure(trace)?, path.as_ref())
}

/// The figure of [`modes`].
pub(crate) fn modes_figure(trace: &Trace) -> Result<Figure, PlotError> {
    let run = anytime(trace)?;
    let colors = Colors::new(trace, 0);
    let at = trace.runs.iter().position(|r| r.controller == ControllerId::Anytime);
    let t = trace.scenario.plant.period;
    // A staircase: hold each mode over its step.
    let mut points = Vec::with_capacity(2 * run.records.len());
    for r in &run.records {
        let m = (r.mode + 1) as f64;
        points.push((r.k as f64 * t, m));
        points.push(((r.k + 1) as f64 * t, m));
    }
    let count = trace.scenario.modes.len().max(1);
    let panel = Panel {
        y_desc: "mode".into(),
        series: vec![Series {
            label: "anytime".into(),
            color: at.map_or(colors.estimate, |k| colors.runs[k]),
            style: Style::Line,
            points,
        }],
        y_ticks: Some((1..=count).map(|m| m as f64).collect()),
        y_range: Some((0.5, count as f64 + 0.5)),
    };
    let fig = Figure {
        title: title(trace, "estimation mode in force (anytime)"),
        x_desc: "t (s)".into(),
        panels: vec![panel],
        panel_size: (900, 320),
    };
    Ok(fig)
}
