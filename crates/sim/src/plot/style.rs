//! Colours and axis ticks of the figures.
//!
//! This module owns the palette ([`palette`]: one colour per series that never
//! repeats, the same for the same index in every figure and every run) and
//! the tick positions and labels of a numeric axis ([`ticks`],
//! [`tick_label`]), so that every figure prints numbers the same way.

/// The first colours: Tableau's ten (its grey, which anti-aliased black text
/// also produces and which reads as a bound line, replaced by teal), then
/// five darker ones.
const BASE: [(u8, u8, u8); 15] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
    (0, 128, 128),
    (0, 63, 92),
    (122, 81, 0),
    (0, 104, 55),
    (102, 0, 102),
    (160, 0, 60),
];

/// The colours of `n` series: the fifteen of `BASE` first, then hues on the
/// golden angle with three lightness and three saturation levels, each
/// nudged until it differs from every colour before it and from
/// [`RESERVED`] (so no two series of a figure share one, whatever `n`). The
/// colour of series `i` is the same for every `n > i`.
pub fn palette(n: usize) -> Vec<(u8, u8, u8)> {
    let mut out: Vec<(u8, u8, u8)> = BASE.iter().copied().take(n).collect();
    for k in 0..n.saturating_sub(BASE.len()) {
        let hue = (k as f64 * 137.507_764_050_037_85).rem_euclid(360.0);
        let light = [0.38, 0.5, 0.62][k % 3];
        let sat = [0.85, 0.65, 0.75][(k / 3) % 3];
        let mut c = hsl(hue, sat, light);
        while out.contains(&c) || is_reserved(c) {
            c.2 = c.2.wrapping_add(7);
        }
        out.push(c);
    }
    out
}

/// The colours the figures use for other things than series: black (axes,
/// text, the outline of S), the dark grey of bound lines, the fill of S,
/// white.
pub const RESERVED: [(u8, u8, u8); 4] = [(0, 0, 0), (80, 80, 80), (222, 230, 242), (255, 255, 255)];

fn is_reserved(c: (u8, u8, u8)) -> bool {
    RESERVED.contains(&c)
}

/// HSL to 8-bit RGB (hue in degrees, saturation and lightness in [0, 1]).
fn hsl(h: f64, s: f64, l: f64) -> (u8, u8, u8) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp.rem_euclid(2.0) - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to = |v: f64| ((v + m).clamp(0.0, 1.0) * 255.0).round() as u8;
    (to(r), to(g), to(b))
}

/// Tick positions of an axis from `lo` to `hi`: multiples of a step of 1,
/// 2, 2.5 or 5 times a power of ten, about `target` of them, and that step.
pub fn ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return (vec![], 1.0);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|f| f * mag).find(|s| *s >= raw);
    let step = step.unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let v = (first..=last).map(|k| k as f64 * step).map(|v| if v == 0.0 { 0.0 } else { v });
    (v.collect(), step)
}

/// The text of the tick `v` on an axis of tick spacing `step`: as many
/// decimals as the step needs, a plain ASCII minus and full stop (`0.5`,
/// `-2.5`, `100`).
pub fn tick_label(v: f64, step: f64) -> String {
    let mut d = 0usize;
    while d < 12
        && ((step * 10f64.powi(d as i32)).round() - step * 10f64.powi(d as i32)).abs() > 1e-6
    {
        d += 1;
    }
    let s = format!("{v:.d$}");
    // Never "-0" or "-0.0".
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}
