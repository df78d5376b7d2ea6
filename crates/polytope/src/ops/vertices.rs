//! Vertices of a 2-D polytope in counter-clockwise order (for plotting).
//!
//! This module owns [`Polytope::vertices_2d`].

use crate::error::{Error, Result};
use crate::lp::{LpSolver, LpStatus};
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::col;

impl Polytope {
    /// The vertices of a bounded non-empty 2-D polytope, counter-clockwise,
    /// without repetition. A point gives one vertex, a segment its two end
    /// points.
    ///
    /// # Algorithm
    /// A full-dimensional polygon: redundancy removal, then facets sorted by
    /// the angle of their normal; consecutive facet lines meet in the
    /// vertices. A set whose Chebyshev radius is below `tol.abs` is a point
    /// or a segment: its end points are the LP optima along its longer
    /// bounding-box side.
    ///
    /// # Tolerance
    /// Vertices closer than `tol.abs` are merged; emptiness and boundedness
    /// follow [`Polytope::is_empty`] and [`Polytope::is_bounded`].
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
        let close = |v: &[f64; 2], w: &[f64; 2]| (v[0] - w[0]).hypot(v[1] - w[1]) <= tol.abs;
        let cheb = match self.chebyshev_center() {
            Ok(c) => c,
            // Empty within clarabel's accuracy but not within `tol`: a point.
            Err(Error::Empty) => crate::ChebyshevBall { center: faer::Col::zeros(2), radius: 0.0 },
            Err(e) => return Err(e),
        };
        if cheb.radius <= tol.abs {
            let bb = self.bounding_box()?;
            let r = bb.radius();
            let axis = if r[0] >= r[1] { 0 } else { 1 };
            let mut lp = LpSolver::new(self.a(), self.b());
            let mut ends = Vec::with_capacity(2);
            for s in [1.0, -1.0] {
                let c = if axis == 0 { col![s, 0.0] } else { col![0.0, s] };
                let sol = lp.minimize(c.as_ref());
                if sol.status != LpStatus::Optimal {
                    return Err(Error::Lp { status: sol.status });
                }
                ends.push([sol.x[0], sol.x[1]]);
            }
            if close(&ends[0], &ends[1]) {
                let c = bb.center();
                return Ok(vec![[c[0], c[1]]]);
            }
            return Ok(ends);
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
            if out.last().is_none_or(|w| !close(w, &v)) {
                out.push(v);
            }
        }
        while out.len() > 1 && close(&out[0], &out[out.len() - 1]) {
            out.pop();
        }
        Ok(out)
    }
}
