//! The bitmap backend of every figure (PNG): plotters' backend with its own
//! text and thick-line strokes.
//!
//! This module owns [`Raster`], a [`DrawingBackend`] that wraps another one
//! (plotters' `BitMapBackend`) and replaces two of its drawings, both of
//! which made the PNG differ from the SVG of the same figure:
//!
//! - **Text.** plotters 0.3.7's `ab_glyph` path places each glyph by its
//!   own pixel box, truncating a different fraction per glyph and dropping
//!   its side bearing, so a full stop stood up to 2 px above the digits'
//!   baseline ("0·5") and touched the digit before it. [`Raster`] lays the
//!   text out on one baseline with ab_glyph's positioned glyphs (advance,
//!   kerning and side bearings; sub-pixel positions), at the same size and
//!   anchor as plotters.
//! - **Thick lines.** plotters' stroker joins the segments of a polyline
//!   with mitres, and the inner mitre of a sharp turn (an input chattering
//!   between its bounds, a trajectory reversing within a few pixels) has no
//!   limit: it drew spikes far beyond the data. [`Raster`] strokes each
//!   segment as its own quadrilateral with a round join (a disc) at every
//!   inner vertex, which is what a vector viewer draws for the SVG's
//!   polyline up to the join's shape.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont, point};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The embedded font, parsed once (`None`: it does not parse, and text
/// falls back to the wrapped backend's).
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(super::FONT).ok()).as_ref()
}

/// A bitmap backend with the text and thick-line strokes of the module docs;
/// everything else is the wrapped backend's.
pub struct Raster<DB>(pub DB);

type R<E> = Result<(), DrawingErrorKind<E>>;

impl<DB: DrawingBackend> DrawingBackend for Raster<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> R<Self::ErrorType> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> R<Self::ErrorType> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> R<Self::ErrorType> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> R<Self::ErrorType> {
        if style.stroke_width() <= 1 {
            self.0.draw_line(from, to, style)
        } else {
            self.draw_path([from, to], style)
        }
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> R<Self::ErrorType> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> R<Self::ErrorType> {
        let w = style.stroke_width();
        if w <= 1 || style.color().alpha == 0.0 {
            return self.0.draw_path(path, style);
        }
        let mut pts: Vec<BackendCoord> = path.into_iter().collect();
        pts.dedup();
        let color = style.color();
        let half = f64::from(w) / 2.0;
        for seg in pts.windows(2) {
            self.0.fill_polygon(quad(seg[0], seg[1], half), &color)?;
        }
        if w > 2 {
            for &p in pts.iter().skip(1).take(pts.len().saturating_sub(2)) {
                self.0.draw_circle(p, (w - 1) / 2, &color, true)?;
            }
        }
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> R<Self::ErrorType> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> R<Self::ErrorType> {
        self.0.fill_polygon(vert, style)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> R<Self::ErrorType> {
        match font() {
            Some(f) => draw_text(self, f, text, style, pos),
            None => self.0.draw_text(text, style, pos),
        }
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> R<Self::ErrorType> {
        self.0.blit_bitmap(pos, size, src)
    }
}

/// The quadrilateral of the segment `a`–`b` stroked `half` pixels to each
/// side (rounded outwards by the polygon filler).
fn quad(a: BackendCoord, b: BackendCoord, half: f64) -> Vec<BackendCoord> {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = dx.hypot(dy);
    if len == 0.0 {
        return vec![a];
    }
    let (nx, ny) = (-dy / len * half, dx / len * half);
    let at = |p: BackendCoord, s: f64| {
        ((f64::from(p.0) + s * nx).round() as i32, (f64::from(p.1) + s * ny).round() as i32)
    };
    vec![at(a, 1.0), at(b, 1.0), at(b, -1.0), at(a, -1.0)]
}

/// Text on one baseline: plotters' box (the advance widths, height
/// size / 1.24) anchored as plotters anchors it, the baseline at size / 2
/// below the box's top as in plotters' own drawing, every glyph placed by
/// ab_glyph at its sub-pixel position.
fn draw_text<DB: DrawingBackend, TStyle: BackendTextStyle>(
    backend: &mut Raster<DB>,
    font: &FontRef<'static>,
    text: &str,
    style: &TStyle,
    pos: BackendCoord,
) -> R<DB::ErrorType> {
    let color = style.color();
    if color.alpha == 0.0 {
        return Ok(());
    }
    let size = style.size() as f32;
    let scaled = font.as_scaled(size);
    let mut glyphs = Vec::new();
    let mut pen = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        glyphs.push(id.with_scale_and_position(size, point(pen, size / 2.0)));
        pen += scaled.h_advance(id);
        prev = Some(id);
    }
    let (width, height) = (pen as i32, (f64::from(size) / 1.24) as i32);
    let dx = match style.anchor().h_pos {
        HPos::Left => 0,
        HPos::Right => -width,
        HPos::Center => -width / 2,
    };
    let dy = match style.anchor().v_pos {
        VPos::Top => 0,
        VPos::Center => -height / 2,
        VPos::Bottom => -height,
    };
    let trans = style.transform();
    let (w, h) = backend.get_size();
    let mut pixels = Vec::new();
    for g in glyphs {
        if let Some(q) = font.outline_glyph(g) {
            let b = q.px_bounds();
            q.draw(|x, y, cov| {
                pixels.push((b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, cov));
            });
        }
    }
    for (x, y, cov) in pixels {
        let (x, y) = trans.transform(x + dx, y + dy);
        let (x, y) = (pos.0 + x, pos.1 + y);
        if cov > 0.0 && x >= 0 && y >= 0 && x < w as i32 && y < h as i32 {
            let c = BackendColor { alpha: color.alpha * f64::from(cov.min(1.0)), rgb: color.rgb };
            backend.0.draw_pixel((x, y), c)?;
        }
    }
    Ok(())
}
