//! The layout and drawing of a figure, the same for PNG and SVG.
//!
//! This module owns [`Figure`] (a title, panels stacked on a shared x axis,
//! a legend strip on the right that never covers data), how a [`Series`] is
//! drawn ([`Style`]), and [`render`], which draws a figure into a file
//! atomically with the text-less fallback. One generic function draws every
//! backend: the SVG backend, and for PNG the bitmap backend wrapped in
//! [`Raster`] (its own text and thick-line strokes, see `raster`).

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::raster::Raster;
use super::style::{tick_label, ticks};
use super::{PlotError, Rendered};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Style {
    /// A solid polyline, 2 px (broken at non-finite points).
    Line,
    /// Filled dots of radius 2 px.
    Dots,
    /// A dashed polyline, 2 px (bound lines).
    Dashed,
    /// A closed polygon filled with the light fill, outlined in the colour.
    Region,
    /// A closed polygon, outline only.
    Outline,
}

/// One series: its legend text (empty: no legend entry), colour, style and
/// points in data coordinates.
#[derive(Debug, Clone)]
pub(crate) struct Series {
    pub label: String,
    pub color: (u8, u8, u8),
    pub style: Style,
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub(crate) struct Panel {
    /// The y axis' name.
    pub y_desc: String,
    /// The series, drawn in order (the last on top).
    pub series: Vec<Series>,
    /// Fixed y ticks (e.g. the modes' integers) instead of computed ones.
    pub y_ticks: Option<Vec<f64>>,
    /// A fixed y range instead of the data's.
    pub y_range: Option<(f64, f64)>,
}

/// A figure: panels stacked vertically on one x axis, one legend.
#[derive(Debug, Clone)]
pub(crate) struct Figure {
    pub title: String,
    pub x_desc: String,
    pub panels: Vec<Panel>,
    /// The size of one panel in pixels.
    pub panel_size: (u32, u32),
}

/// The title strip's height.
const TITLE_H: u32 = 40;
/// The height of a legend line.
const LEGEND_LINE: u32 = 20;
/// The light fill of a region (one of [`super::style::RESERVED`]).
const FILL: RGBColor = RGBColor(222, 230, 242);
/// The colour of the mesh lines.
const MESH: RGBColor = RGBColor(232, 232, 232);

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

impl Figure {
    /// The legend's entries: every labelled series once, in order.
    pub fn legend(&self) -> Vec<&Series> {
        let mut out: Vec<&Series> = Vec::new();
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !s.label.is_empty() && !out.iter().any(|e| e.label == s.label && e.color == s.color)
            {
                out.push(s);
            }
        }
        out
    }

    /// The legend strip's width: room for the longest label.
    pub fn legend_width(&self) -> u32 {
        let chars = self.legend().iter().map(|s| s.label.chars().count()).max().unwrap_or(0);
        (56 + 8 * chars as u32).clamp(150, 380)
    }

    /// The figure's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        let panels = TITLE_H + n * self.panel_size.1;
        let legend = TITLE_H + 24 + LEGEND_LINE * self.legend().len() as u32;
        (self.panel_size.0 + self.legend_width(), panels.max(legend))
    }

    /// The x coordinate (pixels) where the legend strip starts: nothing of
    /// the data is drawn right of it.
    pub fn legend_x(&self) -> u32 {
        self.panel_size.0
    }

    /// The x range shared by every panel: the finite data of all of them.
    fn x_range(&self) -> (f64, f64) {
        let xs = self.panels.iter().flat_map(|p| &p.series).flat_map(|s| &s.points);
        padded(xs.map(|p| p.0), 0.02)
    }
}

/// The finite range of `v` padded by `pad` of its width on both sides
/// ((0, 1) when nothing is finite).
fn padded(v: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let w = (hi - lo).abs().max(1e-9 * lo.abs().max(1.0));
    (lo - pad * w, hi + pad * w)
}

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;
type Ctx<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked, Ticked>>;

/// A linear f64 axis whose ticks are exactly the given ones (plotters picks
/// its own otherwise, e.g. 1.5 and 2.5 on the mode axis).
struct Ticked {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn new((lo, hi): (f64, f64), ticks: Vec<f64>) -> Self {
        Ticked { inner: (lo..hi).into(), ticks }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() { Vec::new() } else { self.ticks.clone() }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Draws `fig` on `root`.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    text: bool,
) -> DrawResult<DB::ErrorType> {
    root.fill(&WHITE)?;
    let (w, _) = fig.size();
    let (top, body) = root.split_vertically(TITLE_H);
    if text {
        let style =
            ("sans-serif", 20).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
        top.draw(&Text::new(fig.title.clone(), (w as i32 / 2, TITLE_H as i32 / 2), style))?;
    }
    let (plots, legend) = body.split_horizontally(fig.legend_x());
    let areas = plots.split_evenly((fig.panels.len().max(1), 1));
    let x = fig.x_range();
    let last = fig.panels.len().saturating_sub(1);
    for (i, (area, panel)) in areas.iter().zip(&fig.panels).enumerate() {
        let x_desc = if i == last { fig.x_desc.as_str() } else { "" };
        draw_panel(area, panel, x, x_desc, text)?;
    }
    if text {
        draw_legend(&legend, &fig.legend())?;
    }
    root.present()
}

/// One panel: mesh, ticks, series.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (x0, x1): (f64, f64),
    x_desc: &str,
    text: bool,
) -> DrawResult<DB::ErrorType> {
    let (y0, y1) = panel
        .y_range
        .unwrap_or_else(|| padded(panel.series.iter().flat_map(|s| &s.points).map(|p| p.1), 0.06));
    let (xt, xs) = ticks(x0, x1, 8);
    let (yt, ys) = match &panel.y_ticks {
        Some(t) => (t.clone(), 1.0),
        None => ticks(y0, y1, 5),
    };
    let mut b = ChartBuilder::on(area);
    b.margin(8).margin_right(20);
    if text {
        b.x_label_area_size(if x_desc.is_empty() { 26 } else { 46 }).y_label_area_size(76);
    } else {
        b.x_label_area_size(4).y_label_area_size(4);
    }
    let (xt, yt) = if text { (xt, yt) } else { (vec![], vec![]) };
    let mut ctx = b.build_cartesian_2d(Ticked::new((x0, x1), xt), Ticked::new((y0, y1), yt))?;
    let xf = |v: &f64| tick_label(*v, xs);
    let yf = |v: &f64| tick_label(*v, ys);
    let mut mesh = ctx.configure_mesh();
    mesh.bold_line_style(MESH)
        .light_line_style(TRANSPARENT)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf);
    if text {
        mesh.x_desc(x_desc).y_desc(&panel.y_desc).label_style(("sans-serif", 13));
    }
    mesh.draw()?;
    for s in &panel.series {
        draw_series(&mut ctx, s)?;
    }
    Ok(())
}

/// The finite runs of `points` (a polyline breaks at a NaN or infinity).
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &p in points {
        if p.0.is_finite() && p.1.is_finite() {
            if let Some(run) = out.last_mut() {
                run.push(p);
            }
        } else if out.last().is_some_and(|r| !r.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// A solid polyline of width 2.
fn stroke<DB: DrawingBackend>(
    ctx: &mut Ctx<'_, DB>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
) -> DrawResult<DB::ErrorType> {
    ctx.draw_series(std::iter::once(PathElement::new(pts, color.stroke_width(2))))?;
    Ok(())
}

fn draw_series<DB: DrawingBackend>(ctx: &mut Ctx<'_, DB>, s: &Series) -> DrawResult<DB::ErrorType> {
    let c = rgb(s.color);
    match s.style {
        Style::Line => {
            for run in finite_runs(&s.points) {
                stroke(ctx, run, c)?;
            }
        }
        Style::Dots => {
            let pts = s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
            ctx.draw_series(pts.map(|&p| Circle::new(p, 2, c.filled())))?;
        }
        Style::Dashed => {
            for run in finite_runs(&s.points) {
                ctx.draw_series(DashedLineSeries::new(run, 9, 6, c.stroke_width(2)))?;
            }
        }
        Style::Region | Style::Outline => {
            let mut closed: Vec<(f64, f64)> = finite_runs(&s.points).concat();
            if s.style == Style::Region {
                ctx.draw_series(std::iter::once(Polygon::new(closed.clone(), FILL.filled())))?;
            }
            if let Some(&first) = closed.first() {
                closed.push(first);
            }
            stroke(ctx, closed, c)?;
        }
    }
    Ok(())
}

/// The legend strip: a sample of each series and its label.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[&Series],
) -> DrawResult<DB::ErrorType> {
    let font = ("sans-serif", 13).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, s) in entries.iter().enumerate() {
        let y = 20 + (LEGEND_LINE * k as u32) as i32;
        let c = rgb(s.color);
        let (a, b) = (10, 40);
        match s.style {
            Style::Line | Style::Outline => {
                area.draw(&PathElement::new(vec![(a, y), (b, y)], c.stroke_width(2)))?;
            }
            Style::Dashed => {
                for x in [a, a + 12, a + 24] {
                    area.draw(&PathElement::new(vec![(x, y), (x + 7, y)], c.stroke_width(2)))?;
                }
            }
            Style::Dots => {
                for x in [a + 4, a + 15, a + 26] {
                    area.draw(&Circle::new((x, y), 2, c.filled()))?;
                }
            }
            Style::Region => {
                area.draw(&Rectangle::new([(a, y - 6), (b, y + 6)], FILL.filled()))?;
                area.draw(&Rectangle::new([(a, y - 6), (b, y + 6)], c.stroke_width(2)))?;
            }
        }
        area.draw(&Text::new(s.label.clone(), (b + 8, y), font.clone()))?;
    }
    Ok(())
}

/// Draws `fig` into a temporary file of the target's folder and renames
/// it over `path` (SVG for a `.svg` file, PNG otherwise), so that a figure
/// is either written whole or reported as an error; redrawn without text
/// when text fails.
pub(crate) fn render(fig: &Figure, path: &Path) -> Result<Rendered, PlotError> {
    let text = super::font_registered();
    let svg = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    type Failure = Box<dyn std::error::Error + Send + Sync>;
    let size = fig.size();
    let attempt = |tmp: &Path, text: bool| -> Result<(), Failure> {
        if svg {
            let root = SVGBackend::new(tmp, size).into_drawing_area();
            draw(&root, fig, text).map_err(|e| Box::new(e) as Failure)
        } else {
            let root = Raster(BitMapBackend::new(tmp, size)).into_drawing_area();
            draw(&root, fig, text).map_err(|e| Box::new(e) as Failure)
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

/// `fig` drawn into an RGB buffer by [`Raster`] (`plain`: by plotters'
/// bitmap backend alone, to show what [`Raster`] corrects).
#[cfg(test)]
pub(crate) fn draw_to_buffer(fig: &Figure, plain: bool) -> Vec<u8> {
    let (w, h) = fig.size();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let text = super::font_registered();
        let bitmap = BitMapBackend::with_buffer(&mut buf, (w, h));
        let drawn = if plain {
            draw(&bitmap.into_drawing_area(), fig, text).map_err(|e| e.to_string())
        } else {
            draw(&Raster(bitmap).into_drawing_area(), fig, text).map_err(|e| e.to_string())
        };
        assert!(drawn.is_ok(), "{drawn:?}");
    }
    buf
}
