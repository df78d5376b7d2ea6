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
//! gets its own pair of figures, named after it.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::cells::CellSummary;
use crate::error::CampaignError;
use crate::grid::Axis;
use crate::spec::Campaign;

const MODE_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn err(path: &Path, e: impl std::fmt::Display) -> CampaignError {
    CampaignError::Output { path: path.to_path_buf(), what: format!("cannot draw: {e}") }
}

fn axis_index(a: Axis) -> usize {
    Axis::ALL.iter().position(|&b| b == a).unwrap_or(0)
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
    let keep: Vec<usize> = [fx, fy].iter().flatten().map(|&a| axis_index(a)).collect();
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
            for ext in ["png", "svg"] {
                let p = out.join(format!("phase-{name}.{ext}"));
                phase(c, &sel, &title, &p, text)?;
                files.push(p);
                let p = out.join(format!("modes-{name}.{ext}"));
                modes(c, &sel, &title, &p, text)?;
                files.push(p);
            }
        }
    }
    Ok(files)
}

fn phase(
    c: &Campaign,
    sel: &[&CellSummary],
    label: &str,
    path: &Path,
    text: bool,
) -> Result<(), CampaignError> {
    let (fx, fy) = c.figure_axes;
    let ix = |s: &CellSummary| fx.map_or(0, |a| s.cell.at[axis_index(a)]);
    let iy = |s: &CellSummary| fy.map_or(0, |a| s.cell.at[axis_index(a)]);
    let nx = fx.map_or(1, |a| c.axis_len(a));
    let ny = fy.map_or(1, |a| c.axis_len(a));
    let scale = sel.iter().map(|s| s.rel.mean.abs()).filter(|v| v.is_finite()).fold(0.0, f64::max);
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let xl: Vec<String> = (0..nx)
        .map(|i| {
            sel.iter()
                .find(|s| ix(s) == i)
                .map_or(String::new(), |s| fx.map_or(String::new(), |a| s.cell.label(a)))
        })
        .collect();
    let yl: Vec<String> = (0..ny)
        .map(|i| {
            sel.iter()
                .find(|s| iy(s) == i)
                .map_or(String::new(), |s| fy.map_or(String::new(), |a| s.cell.label(a)))
        })
        .collect();
    let title =
        format!("{label}: (Alg. 1 − best fixed) / best fixed (colour ±{:.3}%)", 100.0 * scale);
    macro_rules! body {
        ($root:expr) => {{
            (|| -> Result<(), String> {
                let root = $root;
                root.fill(&WHITE).map_err(|e| e.to_string())?;
                let mut b = ChartBuilder::on(&root);
                b.margin(16);
                if text {
                    b.caption(&title, ("sans-serif", 16))
                        .x_label_area_size(44)
                        .y_label_area_size(70);
                }
                let mut ctx = b
                    .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
                    .map_err(|e| e.to_string())?;
                if text {
                    ctx.configure_mesh()
                        .disable_mesh()
                        .x_labels(nx)
                        .y_labels(ny)
                        .x_label_formatter(&|v| {
                            let i = v.round();
                            if (v - i).abs() < 1e-6 && i >= 0.0 {
                                xl.get(i as usize).cloned().unwrap_or_default()
                            } else {
                                String::new()
                            }
                        })
                        .y_label_formatter(&|v| {
                            let i = v.round();
                            if (v - i).abs() < 1e-6 && i >= 0.0 {
                                yl.get(i as usize).cloned().unwrap_or_default()
                            } else {
                                String::new()
                            }
                        })
                        .x_desc(fx.map_or("", Axis::name))
                        .y_desc(fy.map_or("", Axis::name))
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
                for s in sel {
                    let (x, y) = (ix(s) as f64, iy(s) as f64);
                    let col = diverging(s.rel.mean / scale);
                    ctx.draw_series(std::iter::once(Rectangle::new(
                        [(x - 0.48, y - 0.48), (x + 0.48, y + 0.48)],
                        col.filled(),
                    )))
                    .map_err(|e| e.to_string())?;
                    if s.diff.verdict() != "none" {
                        ctx.draw_series(std::iter::once(Rectangle::new(
                            [(x - 0.46, y - 0.46), (x + 0.46, y + 0.46)],
                            BLACK.stroke_width(3),
                        )))
                        .map_err(|e| e.to_string())?;
                    }
                    if text {
                        let t = if s.rel.mean.is_finite() {
                            format!("{:+.3}%", 100.0 * s.rel.mean)
                        } else {
                            "n/a".to_owned()
                        };
                        ctx.draw_series(std::iter::once(Text::new(
                            t,
                            (x - 0.3, y + 0.05),
                            ("sans-serif", 13).into_font().color(&BLACK),
                        )))
                        .map_err(|e| e.to_string())?;
                    }
                }
                root.present().map_err(|e| e.to_string())?;
                Ok(())
            })()
        }};
    }
    let size = (160 + 110 * nx as u32, 120 + 70 * ny as u32);
    let size = (size.0.max(720), size.1.max(300));
    let svg = path.extension().is_some_and(|e| e == "svg");
    let r = if svg {
        body!(SVGBackend::new(path, size).into_drawing_area())
    } else {
        body!(BitMapBackend::new(path, size).into_drawing_area())
    };
    r.map_err(|e| err(path, e))
}

fn modes(
    c: &Campaign,
    sel: &[&CellSummary],
    label: &str,
    path: &Path,
    text: bool,
) -> Result<(), CampaignError> {
    let (fx, fy) = c.figure_axes;
    let name = |s: &CellSummary| {
        [fx, fy].iter().flatten().map(|&a| s.cell.label(a)).collect::<Vec<_>>().join("/")
    };
    let n = sel.len();
    let nm = c.base.modes.len();
    let title = format!(
        "{label}: mean fraction of steps per mode (cells: {})",
        [fx, fy].iter().flatten().map(|a| a.name()).collect::<Vec<_>>().join("/")
    );
    let names: Vec<String> = sel.iter().map(|s| name(s)).collect();
    macro_rules! body {
        ($root:expr) => {{
            (|| -> Result<(), String> {
                let root = $root;
                root.fill(&WHITE).map_err(|e| e.to_string())?;
                let mut b = ChartBuilder::on(&root);
                b.margin(16);
                if text {
                    b.caption(&title, ("sans-serif", 16))
                        .x_label_area_size(90)
                        .y_label_area_size(50);
                }
                let mut ctx = b
                    .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.0)
                    .map_err(|e| e.to_string())?;
                if text {
                    ctx.configure_mesh()
                        .disable_x_mesh()
                        .x_labels(n.min(60))
                        .x_label_formatter(&|v| {
                            let i = v.round();
                            if (v - i).abs() < 1e-6 && i >= 0.0 {
                                names.get(i as usize).cloned().unwrap_or_default()
                            } else {
                                String::new()
                            }
                        })
                        .x_label_style(("sans-serif", 10).into_font())
                        .y_desc("fraction of steps")
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
                for m in 0..nm {
                    let color = MODE_COLORS[m % MODE_COLORS.len()];
                    let a = ctx
                        .draw_series(sel.iter().enumerate().map(|(i, s)| {
                            let below: f64 = s.mode_usage[..m].iter().sum();
                            let x = i as f64;
                            Rectangle::new(
                                [(x - 0.4, below), (x + 0.4, below + s.mode_usage[m])],
                                color.filled(),
                            )
                        }))
                        .map_err(|e| e.to_string())?;
                    if text {
                        a.label(format!("mode {}", m + 1)).legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                        });
                    }
                }
                if text {
                    ctx.configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
                root.present().map_err(|e| e.to_string())?;
                Ok(())
            })()
        }};
    }
    let size = ((200 + 56 * n as u32).max(720), 420);
    let svg = path.extension().is_some_and(|e| e == "svg");
    let r = if svg {
        body!(SVGBackend::new(path, size).into_drawing_area())
    } else {
        body!(BitMapBackend::new(path, size).into_drawing_area())
    };
    r.map_err(|e| err(path, e))
}
