use super::*;

/// The texts the maps print: a tick label and a cell's mean.
struct Numbers;

impl Figure for Numbers {
    fn size(&self) -> (u32, u32) {
        (160, 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB::ErrorType> {
        root.fill(&WHITE)?;
        root.draw(&Text::new(fmt_f(0.5), (10, 10), ("sans-serif", 12).into_font()))?;
        root.draw(&Text::new("+0.500%", (60, 10), ("sans-serif", 13).into_font()))?;
        root.present()
    }
}

use crate::grid::fmt_f;

/// Per glyph (split at blank columns) its rows (top, bottom) of ink.
fn glyphs(path: &Path) -> Vec<(usize, usize)> {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let ink = |x: usize, y: usize| buf[3 * (y * w + x)] < 160;
    let mut out = Vec::new();
    let mut cur: Option<(usize, usize)> = None;
    for x in 0..w {
        let rows: Vec<usize> = (0..h).filter(|&y| ink(x, y)).collect();
        match (rows.first(), rows.last()) {
            (Some(&a), Some(&b)) => cur = Some(cur.map_or((a, b), |(t, u)| (t.min(a), u.max(b)))),
            _ => out.extend(cur.take()),
        }
    }
    out.extend(cur);
    out
}

#[test]
fn numbers_print_a_full_stop_on_the_baseline() {
    assert_eq!(fmt_f(0.5), "0.5");
    assert!(sim::plot::register_font());
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("numbers.png");
    save(&Numbers, &png).unwrap();
    let svg = tmp.path().join("numbers.svg");
    save(&Numbers, &svg).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains(">\n0.5\n</text>") && text.contains(">\n+0.500%\n</text>"), "{text}");
    // "0.5" then "+0.500%": the full stops are glyphs 1 and 4, on the
    // baseline of the digit before them (±1 px), low in the line.
    let g = glyphs(&png);
    assert_eq!(g.len(), 3 + 7, "{g:?}");
    for (digit, dot) in [(g[0], g[1]), (g[4], g[5])] {
        assert!(dot.1.abs_diff(digit.1) <= 1, "{g:?}");
        assert!(4 * (dot.0 - digit.0) >= 3 * (digit.1 - digit.0), "{g:?}");
    }
}
