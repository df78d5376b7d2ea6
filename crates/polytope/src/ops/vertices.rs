//! Vertices of a 2-D polytope, in counter-clockwise order (for plotting).

use crate::error::{Error, Result};
use crate::polytope::Polytope;
use crate::tol::Tol;

impl Polytope {
    /// The vertices of a bounded non-empty 2-D polytope, counter-clockwise.
    ///
    /// # Algorithm
    /// Redundancy removal, then facets sorted by the angle of their normal;
    /// consecutive facet lines intersect in the vertices.
    ///
    /// # Errors
    /// [`Error::Empty`], [`Error::Unbounded`] or [`Error::Lp`].
    ///
    /// # Panics
    /// If `self.dim() != 2`.
    #[track_caller]
    pub fn vertices_2d(&self, tol: Tol) -> Result<Vec<[f64; 2]>> {
        assert_eq!(self.dim(), 2, "vertices_2d needs a 2-D polytope");
        if self.is_empty(tol)? {
            return Err(Error::Empty);
        }
        if !self.is_bounded(tol)? {
            return Err(Error::Unbounded);
        }
        let p = self.remove_redundant(tol)?;
        let mut rows: Vec<(f64, usize)> =
            (0..p.nrows()).map(|i| (p.a()[(i, 1)].atan2(p.a()[(i, 0)]), i)).collect();
        rows.sort_by(|x, y| x.0.total_cmp(&y.0));
        let m = rows.len();
        let mut out: Vec<[f64; 2]> = Vec::with_capacity(m);
        for k in 0..m {
            let (i, j) = (rows[k].1, rows[(k + 1) % m].1);
            let (a1, a2, b1) = (p.a()[(i, 0)], p.a()[(i, 1)], p.b()[i]);
            let (c1, c2, b2) = (p.a()[(j, 0)], p.a()[(j, 1)], p.b()[j]);
            let det = a1 * c2 - a2 * c1;
            if det.abs() < 1e-14 {
                continue;
            }
            let v = [(b1 * c2 - a2 * b2) / det, (a1 * b2 - b1 * c1) / det];
            if out.last().is_none_or(|w| (w[0] - v[0]).hypot(w[1] - v[1]) > tol.abs) {
                out.push(v);
            }
        }
        if out.len() > 1 {
            let (f, l) = (out[0], out[out.len() - 1]);
            if (f[0] - l[0]).hypot(f[1] - l[1]) <= tol.abs {
                out.pop();
            }
        }
        Ok(out)
    }
}
