//! Figures of a campaign (PNG and SVG, plotters, pure Rust; feature `plots`).
//!
//! This module owns two figures per selection rule:
//!
//! - `phase-<rule>`: the phase diagram over the campaign's two figure axes
//!   of the paired relative difference (Algorithm 1 − best fixed mode) /
//!   best fixed mode, one coloured square per cell (blue: Algorithm 1
//!   cheaper, red: dearer, white: equal; the colour saturates at the
//!   largest |difference| of the figure), the mean in % written in the
//!   square, and a black frame where the 95 % interval excludes zero;
//!   `(n)` after the mean: a cell with fewer paired runs than seeds;
//! - `modes-<rule>`: the mean fraction of steps in each mode, one stacked
//!   bar per cell.
//!
//! With several values of another axis than the two figure axes, each value
//! gets its own pair of figures, named after it. Each figure is drawn by
//! one function generic over the plotters backend, for both formats; the
//! PNG through [`sim::plot::Raster`] (digits and full stops on one baseline,
//! as in the SVG), the colours of the modes from [`sim::plot::style::palette`]
//! (none repeats), the legend of the mode usage in a strip of its own right
//! of the bars (it covers none).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use sim::plot::Raster;

use crate::cells::CellSummary;
use crate::error::CampaignError;
use crate::grid::Axis;
use crate::spec::Campaign;

fn err(path: &Path, e: impl std::fmt::Display) -> CampaignError {
    CampaignError::Output { path: path.to_path_buf(), what: format!("cannot draw: {e}") }
}

/// Diverging colour of `v` in [−1, 1]: blue (−1), white (0), red (+1).
fn diverging(v: f64) -> RGBColor {
    let v = if v.is_finite() { v.clamp(-1.0, 1.0) } else { 0.0 };
    let mix =
        |a: u8, b: u8, t: f64| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
    if v < 0.0 {
        let t = -v;
        RGBColor(mix(255, 33, t), mix(255, 102, t), mix(255, 172, t))
    } else {
        RGBColor(mix(255, 178, v), mix(255, 24, v), mix(255, 43, v))
    }
}

/// The cells of one rule drawn in one figure: those whose other axes (not
/// the figure axes) are at the values `other`.
fn drawn<'a>(
    cells: &'a [CellSummary],
    rule: &str,
    fx: Option<Axis>,
    fy: Option<Axis>,
    other: &[usize],
) -> Vec<&'a CellSummary> {
    cells.iter().filter(|s| s.rule == rule && others(s, fx, fy) == other).collect()
}

/// The value indices of the axes other than the figure axes.
fn others(s: &CellSummary, fx: Option<Axis>, fy: Option<Axis>) -> Vec<usize> {
    let keep: Vec<usize> = [fx, fy].iter().flatten().map(|&a| a.index()).collect();
    (0..Axis::ALL.len()).map(|i| if keep.contains(&i) { 0 } else { s.cell.at[i] }).collect()
}

/// Writes both figures of every rule in PNG and SVG into `out`.
///
/// # Errors
/// [`CampaignError::Output`] when a figure cannot be drawn or written.
pub fn all(c: &Campaign, cells: &[CellSummary], out: &Path) -> Result<Vec<PathBuf>, CampaignError> {
    let text = sim::plot::register_font();
    let mut files = Vec::new();
    let (fx, fy) = c.figure_axes;
    let mut combos: Vec<Vec<usize>> = cells.iter().map(|s| others(s, fx, fy)).collect();
    combos.sort();
    combos.dedup();
    for rule in &c.rules {
        let label = format!("anytime:{rule}");
        for other in &combos {
            let sel = drawn(cells, &label, fx, fy, other);
            let Some(first) = sel.first() else { continue };
            // With several values of another axis, one figure per value,
            // named after it (e.g. `phase-paper-initial_mode-3`).
            let mut name = rule.to_string().replace(':', "-");
            let mut sub = String::new();
            for &a in &Axis::ALL {
                if Some(a) != fx && Some(a) != fy && c.axis_len(a) > 1 {
                    name += &format!("-{}-{}", a.name(), first.cell.label(a).replace(';', "_"));
                    sub += &format!(", {} = {}", a.name(), first.cell.label(a));
                }
            }
            let title = format!("{label}{sub}");
            let phase = PhaseDiagram::new(c, &sel, &title, text);
            let modes = ModeUsage::new(c, &sel, &title, text);
            for ext in ["png", "svg"] {
                let p = out.join(format!("phase-{name}.{ext}"));
                save(&phase, &p)?;
                files.push(p);
                let p = out.join(format!("modes-{name}.{ext}"));
                save(&modes, &p)?;
                files.push(p);
            }
        }
    }
    Ok(files)
}

/// The result of drawing on a backend of error type `E`.
type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

/// A figure, drawn by one function for every plotters backend.
trait Figure {
    /// Its size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws it on `root` and presents it.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB::ErrorType>;
}

/// Draws `fig` into `path`: SVG for a `.svg` file, PNG otherwise.
fn save(fig: &impl Figure, path: &Path) -> Result<(), CampaignError> {
    let svg = path.extension().is_some_and(|e| e == "svg");
    let r = if svg {
        fig.draw(&SVGBackend::new(path, fig.size()).into_drawing_area()).map_err(|e| e.to_string())
    } else {
        fig.draw(&Raster(BitMapBackend::new(path, fig.size())).into_drawing_area())
            .map_err(|e| e.to_string())
    };
    r.map_err(|e| err(path, e))
}

/// The label of the value at `i` of an axis, `index` giving the value
/// index of a cell on it (empty where no drawn cell has that value).
fn tick_labels(
    sel: &[&CellSummary],
    axis: Option<Axis>,
    n: usize,
    index: impl Fn(&CellSummary) -> usize,
) -> Vec<String> {
    (0..n)
        .map(|i| {
            sel.iter()
                .find(|s| index(s) == i)
                .map_or(String::new(), |s| axis.map_or(String::new(), |a| s.cell.label(a)))
        })
        .collect()
}

/// The text of the tick at `v` from `labels` (empty off the integers).
fn tick(labels: &[String], v: f64) -> String {
    let i = v.round();
    if (v - i).abs() < 1e-6 && i >= 0.0 {
        labels.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// The phase diagram of one rule (see the module docs).
struct PhaseDiagram<'a> {
    sel: &'a [&'a CellSummary],
    fx: Option<Axis>,
    fy: Option<Axis>,
    /// Values of each figure axis.
    nx: usize,
    ny: usize,
    /// Their tick labels.
    xl: Vec<String>,
    yl: Vec<String>,
    /// The |relative difference| at which the colour saturates.
    scale: f64,
    title: String,
    text: bool,
}

impl<'a> PhaseDiagram<'a> {
    fn new(c: &Campaign, sel: &'a [&'a CellSummary], label: &str, text: bool) -> Self {
        let (fx, fy) = c.figure_axes;
        let nx = fx.map_or(1, |a| c.axis_len(a));
        let ny = fy.map_or(1, |a| c.axis_len(a));
        let scale =
            sel.iter().map(|s| s.rel.mean.abs()).filter(|v| v.is_finite()).fold(0.0, f64::max);
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let at = |a: Option<Axis>| move |s: &CellSummary| a.map_or(0, |a| s.cell.at[a.index()]);
        PhaseDiagram {
            sel,
            fx,
            fy,
            nx,
            ny,
            xl: tick_labels(sel, fx, nx, at(fx)),
            yl: tick_labels(sel, fy, ny, at(fy)),
            scale,
            title: format!(
                "{label}: (Alg. 1 − best fixed) / best fixed (colour ±{:.3}%)",
                100.0 * scale
            ),
            text,
        }
    }

    /// The position of a cell: its value indices on the figure axes.
    fn at(&self, s: &CellSummary) -> (f64, f64) {
        let i = |a: Option<Axis>| a.map_or(0, |a| s.cell.at[a.index()]);
        (i(self.fx) as f64, i(self.fy) as f64)
    }

    /// The ticks, their labels and the axis names.
    fn mesh<DB: DrawingBackend>(
        &self,
        ctx: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ) -> DrawResult<DB::ErrorType> {
        ctx.configure_mesh()
            .disable_mesh()
            .x_labels(self.nx)
            .y_labels(self.ny)
            .x_label_formatter(&|v| tick(&self.xl, *v))
            .y_label_formatter(&|v| tick(&self.yl, *v))
            .x_desc(self.fx.map_or("", Axis::name))
            .y_desc(self.fy.map_or("", Axis::name))
            .draw()
    }

    /// One cell: its coloured square, a black frame where the interval
    /// excludes zero, and the mean in % (with text).
    fn square<DB: DrawingBackend>(
        &self,
        ctx: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        s: &CellSummary,
    ) -> DrawResult<DB::ErrorType> {
        let (x, y) = self.at(s);
        let col = diverging(s.rel.mean / self.scale);
        ctx.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.48, y - 0.48), (x + 0.48, y + 0.48)],
            col.filled(),
        )))?;
        if s.diff.verdict() != "none" {
            ctx.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.46, y - 0.46), (x + 0.46, y + 0.46)],
                BLACK.stroke_width(3),
            )))?;
        }
        if self.text {
            let t = if s.rel.mean.is_finite() {
                format!("{:+.3}%", 100.0 * s.rel.mean)
            } else {
                "n/a".to_owned()
            };
            ctx.draw_series(std::iter::once(Text::new(
                t,
                (x - 0.3, y + 0.05),
                ("sans-serif", 13).into_font().color(&BLACK),
            )))?;
        }
        Ok(())
    }
}

impl Figure for PhaseDiagram<'_> {
    fn size(&self) -> (u32, u32) {
        let size = (160 + 110 * self.nx as u32, 120 + 70 * self.ny as u32);
        (size.0.max(720), size.1.max(300))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB::ErrorType> {
        root.fill(&WHITE)?;
        let mut b = ChartBuilder::on(root);
        b.margin(16);
        if self.text {
            b.caption(&self.title, ("sans-serif", 16)).x_label_area_size(44).y_label_area_size(70);
        }
        let mut ctx =
            b.build_cartesian_2d(-0.5..(self.nx as f64 - 0.5), -0.5..(self.ny as f64 - 0.5))?;
        if self.text {
            self.mesh(&mut ctx)?;
        }
        for s in self.sel {
            self.square(&mut ctx, s)?;
        }
        root.present()
    }
}

/// The mean fraction of steps in each mode of one rule, one stacked bar
/// per cell.
struct ModeUsage<'a> {
    sel: &'a [&'a CellSummary],
    /// Modes of the campaign.
    modes: usize,
    /// The bars' labels: the cell's values on the figure axes.
    names: Vec<String>,
    title: String,
    text: bool,
}

impl<'a> ModeUsage<'a> {
    fn new(c: &Campaign, sel: &'a [&'a CellSummary], label: &str, text: bool) -> Self {
        let (fx, fy) = c.figure_axes;
        let name = |s: &CellSummary| {
            [fx, fy].iter().flatten().map(|&a| s.cell.label(a)).collect::<Vec<_>>().join("/")
        };
        let title = format!(
            "{label}: mean fraction of steps per mode (cells: {})",
            [fx, fy].iter().flatten().map(|a| a.name()).collect::<Vec<_>>().join("/")
        );
        ModeUsage {
            sel,
            modes: c.base.modes.len(),
            names: sel.iter().map(|s| name(s)).collect(),
            title,
            text,
        }
    }
}

/// The width of the mode usage's legend strip.
const LEGEND_W: u32 = 120;

impl Figure for ModeUsage<'_> {
    fn size(&self) -> (u32, u32) {
        let h = (60 + 20 * self.modes as u32).max(420);
        ((200 + 56 * self.sel.len() as u32).max(720) + LEGEND_W, h)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB::ErrorType> {
        let (n, text) = (self.sel.len(), self.text);
        root.fill(&WHITE)?;
        let (bars, legend) = root.split_horizontally(self.size().0 - LEGEND_W);
        let mut b = ChartBuilder::on(&bars);
        b.margin(16);
        if text {
            b.caption(&self.title, ("sans-serif", 16)).x_label_area_size(90).y_label_area_size(50);
        }
        let mut ctx = b.build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.0)?;
        if text {
            ctx.configure_mesh()
                .disable_x_mesh()
                .x_labels(n.min(60))
                .x_label_formatter(&|v| tick(&self.names, *v))
                .x_label_style(("sans-serif", 10).into_font())
                .y_labels(11)
                .y_label_formatter(&|v| sim::plot::style::tick_label(*v, 0.1))
                .y_desc("fraction of steps")
                .draw()?;
        }
        let colors = sim::plot::style::palette(self.modes);
        for (m, &(r, g, bl)) in colors.iter().enumerate() {
            let color = RGBColor(r, g, bl);
            ctx.draw_series(self.sel.iter().enumerate().map(|(i, s)| {
                let below: f64 = s.mode_usage[..m].iter().sum();
                let x = i as f64;
                Rectangle::new(
                    [(x - 0.4, below), (x + 0.4, below + s.mode_usage[m])],
                    color.filled(),
                )
            }))?;
            if text {
                // The legend in its own strip: it covers no bar.
                let y = 50 + 20 * m as i32;
                legend.draw(&Rectangle::new([(8, y - 6), (22, y + 6)], color.filled()))?;
                let font = ("sans-serif", 13)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center));
                legend.draw(&Text::new(format!("mode {}", m + 1), (30, y), font))?;
            }
        }
        root.present()
    }
}

#[cfg(test)]
mod tests;
