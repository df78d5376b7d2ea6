//! The H-polytope $P = \{x \in \mathbb{R}^n : A x \le b\}$ with normalized rows.
//!
//! This module owns the [`Polytope`] type, its validated constructors and the
//! operations that need no more than a few LPs: membership, emptiness,
//! boundedness, the Chebyshev ball, intersection, preimage and image under
//! linear maps, containment, equality, the bounding box and the Pontryagin
//! difference by support functions (paper Section VI-A). The heavier
//! algorithms (redundancy removal, projection, explicit Minkowski sum, 2-D
//! vertex enumeration) live in [`crate::ops`].
//!
//! # Architecture invariant
//! Every row $a_i$ has $\|a_i\|_2 = 1$, so $b_i - a_i^\top x$ is the
//! Euclidean distance from $x$ to the $i$-th hyperplane and a [`Tol`]'s
//! `abs` is a distance. No row is zero and no entry is non-finite.

use crate::error::{Error, Result, SupportError};
use crate::lp::{LpSolution, LpSolver, LpStatus};
use crate::support::{Hyperrectangle, Support, check_dir, check_finite_col, check_finite_mat, dot};
use crate::tol::Tol;
use faer::{Col, ColRef, Mat, MatRef};

/// Rows whose norm is below this (relative to the largest entry scale) are
/// treated as zero when an operation produces them.
pub(crate) const ZERO_ROW: f64 = 1e-12;

/// A convex polyhedron $\{x : A x \le b\}$ in H-representation with rows of
/// unit Euclidean norm.
///
/// # Example
/// ```
/// use faer::{col, mat};
/// use polytope::{Polytope, Tol};
/// // The triangle x ≥ 0, y ≥ 0, x + y ≤ 1.
/// let p = Polytope::new(mat![[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]], col![0.0, 0.0, 1.0]).unwrap();
/// assert!(p.contains(col![0.2, 0.2].as_ref(), Tol::DEFAULT));
/// assert!(!p.contains(col![0.8, 0.8].as_ref(), Tol::DEFAULT));
/// let c = p.chebyshev_center().unwrap();
/// assert!((c.radius - 1.0 / (2.0 + 2f64.sqrt())).abs() < 1e-6);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Polytope {
    a: Mat<f64>,
    b: Col<f64>,
}

/// The largest ball inside a polytope.
#[derive(Clone, Debug, PartialEq)]
pub struct ChebyshevBall {
    /// Its center.
    pub center: Col<f64>,
    /// Its radius (zero for a lower-dimensional set).
    pub radius: f64,
}

impl Polytope {
    /// $\{x : A x \le b\}$, with every row scaled to unit norm.
    ///
    /// # Errors
    /// [`Error::NoRows`] if `a` has no rows or no columns,
    /// [`Error::Shape`] if `b` has a different length,
    /// [`Error::NonFinite`] for NaN or infinite entries,
    /// [`Error::ZeroRow`] for a row whose normal is zero.
    pub fn new(a: Mat<f64>, b: Col<f64>) -> Result<Self> {
        if a.nrows() == 0 || a.ncols() == 0 {
            return Err(Error::NoRows);
        }
        if b.nrows() != a.nrows() {
            return Err(Error::Shape {
                what: "length of b",
                expected: a.nrows(),
                found: b.nrows(),
            });
        }
        check_finite_mat("A", a.as_ref())?;
        check_finite_col("b", b.as_ref())?;
        for i in 0..a.nrows() {
            if a.row(i).iter().all(|&v| v == 0.0) {
                return Err(Error::ZeroRow { row: i });
            }
        }
        let mut p = Polytope { a, b };
        p.normalize_rows();
        Ok(p)
    }

    /// The box $\{x : lo \le x \le hi\}$.
    ///
    /// # Errors
    /// Non-finite bounds, `lo > hi` or different lengths.
    pub fn from_bounds(lo: ColRef<'_, f64>, hi: ColRef<'_, f64>) -> Result<Self> {
        let h = Hyperrectangle::from_bounds(lo, hi)?;
        Ok(Polytope::from(&h))
    }

    /// A canonical empty polytope in $\mathbb{R}^n$ ($x_1 \le -1$, $-x_1 \le -1$).
    ///
    /// # Panics
    /// If `n == 0`.
    #[track_caller]
    pub fn empty(n: usize) -> Self {
        assert!(n > 0, "Polytope::empty needs a positive dimension");
        let mut a = Mat::zeros(2, n);
        a[(0, 0)] = 1.0;
        a[(1, 0)] = -1.0;
        Polytope { a, b: Col::from_fn(2, |_| -1.0) }
    }

    /// Builds a polytope from rows produced by an operation (not by a user):
    /// rows are normalized, zero rows with $b_i \ge 0$ are dropped, and a zero
    /// row with $b_i < 0$ (up to `ZERO_ROW`) makes the set empty.
    pub(crate) fn from_raw(a: Mat<f64>, b: Col<f64>) -> Self {
        let n = a.ncols();
        let mut keep = Vec::with_capacity(a.nrows());
        for i in 0..a.nrows() {
            let norm = a.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm <= ZERO_ROW {
                if b[i] < -ZERO_ROW {
                    return Polytope::empty(n);
                }
            } else {
                keep.push(i);
            }
        }
        if keep.is_empty() {
            // The whole space; represent it by a harmless far-away row so that
            // the type keeps at least one row. Callers that need boundedness
            // will find it unbounded.
            let mut a = Mat::zeros(1, n);
            a[(0, 0)] = 1.0;
            return Polytope { a, b: Col::from_fn(1, |_| f64::MAX.sqrt()) };
        }
        let a2 = Mat::from_fn(keep.len(), n, |i, j| a[(keep[i], j)]);
        let b2 = Col::from_fn(keep.len(), |i| b[keep[i]]);
        let mut p = Polytope { a: a2, b: b2 };
        p.normalize_rows();
        p
    }

    /// Rows selected by index, kept as they are (already normalized).
    pub(crate) fn select_rows(&self, rows: &[usize]) -> Self {
        let n = self.dim();
        Polytope {
            a: Mat::from_fn(rows.len(), n, |i, j| self.a[(rows[i], j)]),
            b: Col::from_fn(rows.len(), |i| self.b[rows[i]]),
        }
    }

    fn normalize_rows(&mut self) {
        for i in 0..self.a.nrows() {
            let norm = self.a.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
            let s = 1.0 / norm;
            for j in 0..self.a.ncols() {
                self.a[(i, j)] *= s;
            }
            self.b[i] *= s;
        }
    }

    /// Ambient dimension $n$.
    pub fn dim(&self) -> usize {
        self.a.ncols()
    }

    /// Number of rows (facets, if irredundant).
    pub fn nrows(&self) -> usize {
        self.a.nrows()
    }

    /// The normalized constraint matrix $A$.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// The right-hand side $b$.
    pub fn b(&self) -> ColRef<'_, f64> {
        self.b.as_ref()
    }

    /// The same constraint normals with another right-hand side (e.g. a
    /// tightened one).
    ///
    /// # Errors
    /// [`Error::NonFinite`] if `b` has a non-finite entry.
    ///
    /// # Panics
    /// If `b.nrows() != self.nrows()`.
    #[track_caller]
    pub fn with_rhs(&self, b: Col<f64>) -> Result<Self> {
        assert_eq!(b.nrows(), self.nrows(), "with_rhs: wrong length");
        check_finite_col("b", b.as_ref())?;
        Ok(Polytope { a: self.a.clone(), b })
    }

    /// The largest violation $\max_i (a_i^\top x - b_i)$: negative inside,
    /// a distance to the nearest violated hyperplane bound outside.
    ///
    /// # Panics
    /// If `x.nrows() != self.dim()`.
    #[track_caller]
    pub fn max_violation(&self, x: ColRef<'_, f64>) -> f64 {
        assert_eq!(x.nrows(), self.dim(), "point has the wrong dimension");
        (0..self.nrows())
            .map(|i| dot(self.a.row(i).transpose(), x) - self.b[i])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether $x \in P$ up to `tol`.
    ///
    /// # Tolerance
    /// Accepts points up to `tol.slack(b_i)` outside each row: errs toward
    /// "inside".
    ///
    /// # Panics
    /// If `x.nrows() != self.dim()`.
    #[track_caller]
    pub fn contains(&self, x: ColRef<'_, f64>, tol: Tol) -> bool {
        assert_eq!(x.nrows(), self.dim(), "point has the wrong dimension");
        (0..self.nrows()).all(|i| tol.le(dot(self.a.row(i).transpose(), x), self.b[i]))
    }

    /// LP: $\min_{x, t} t$ s.t. $A x - t\mathbf 1 \le b$, $t \ge -R$.
    /// With unit rows, $-t^\star$ is the Chebyshev radius (capped at $R$).
    fn chebyshev_lp(&self, cap: f64) -> LpSolution {
        let (m, n) = (self.nrows(), self.dim());
        let a = Mat::from_fn(m + 1, n + 1, |i, j| {
            if i < m {
                if j < n { self.a[(i, j)] } else { -1.0 }
            } else if j == n {
                -1.0
            } else {
                0.0
            }
        });
        let b = Col::from_fn(m + 1, |i| if i < m { self.b[i] } else { cap });
        let c = Col::from_fn(n + 1, |j| if j == n { 1.0 } else { 0.0 });
        LpSolver::new(a.as_ref(), b.as_ref()).minimize(c.as_ref())
    }

    /// The largest Euclidean ball in $P$.
    ///
    /// # Errors
    /// [`Error::Empty`] if $P$ is empty (the best "radius" is negative by more
    /// than [`Tol::DEFAULT`]), [`Error::Unbounded`] if balls of any radius fit,
    /// [`Error::Lp`] if the LP fails.
    pub fn chebyshev_center(&self) -> Result<ChebyshevBall> {
        let cap = 1e9;
        let s = self.chebyshev_lp(cap);
        match s.status {
            LpStatus::Optimal => {
                let r = -s.x[self.dim()];
                if r < -Tol::DEFAULT.abs {
                    return Err(Error::Empty);
                }
                if r >= cap * (1.0 - 1e-9) {
                    return Err(Error::Unbounded);
                }
                Ok(ChebyshevBall {
                    center: Col::from_fn(self.dim(), |j| s.x[j]),
                    radius: r.max(0.0),
                })
            }
            status => Err(Error::Lp { status }),
        }
    }

    /// Whether $P = \emptyset$.
    ///
    /// # Tolerance
    /// A polytope is empty when no point violates every row by less than
    /// `tol.abs`: lower-dimensional sets (a point, a segment) are non-empty,
    /// and a set that is empty only by less than `tol.abs` is reported
    /// non-empty.
    ///
    /// # Errors
    /// [`Error::Lp`] if the LP fails.
    pub fn is_empty(&self, tol: Tol) -> Result<bool> {
        let s = self.chebyshev_lp(1.0);
        match s.status {
            LpStatus::Optimal => {
                let t = s.x[self.dim()];
                let scale = self.b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                Ok(t > tol.slack(scale))
            }
            status => Err(Error::Lp { status }),
        }
    }

    /// Whether $P$ is bounded (an empty polytope is bounded).
    ///
    /// # Algorithm
    /// $P \neq \emptyset$ is bounded iff its recession cone
    /// $\{d : A d \le 0\}$ is $\{0\}$; this maximizes $\pm e_i^\top d$ over the
    /// cone intersected with the unit box ($2n$ LPs on one solver).
    ///
    /// # Tolerance
    /// Unbounded when some recession direction of the unit box has a
    /// coordinate above `tol.abs`.
    ///
    /// # Errors
    /// [`Error::Lp`] if an LP fails.
    pub fn is_bounded(&self, tol: Tol) -> Result<bool> {
        if self.is_empty(tol)? {
            return Ok(true);
        }
        let (m, n) = (self.nrows(), self.dim());
        let a = Mat::from_fn(m + 2 * n, n, |i, j| {
            if i < m {
                self.a[(i, j)]
            } else if i - m == 2 * j {
                1.0
            } else if i - m == 2 * j + 1 {
                -1.0
            } else {
                0.0
            }
        });
        let b = Col::from_fn(m + 2 * n, |i| if i < m { 0.0 } else { 1.0 });
        let mut lp = LpSolver::new(a.as_ref(), b.as_ref());
        for j in 0..n {
            for s in [-1.0, 1.0] {
                let c = Col::from_fn(n, |k| if k == j { s } else { 0.0 });
                let sol = lp.minimize(c.as_ref());
                match sol.status {
                    LpStatus::Optimal if -sol.value > tol.abs => return Ok(false),
                    LpStatus::Optimal => {}
                    status => return Err(Error::Lp { status }),
                }
            }
        }
        Ok(true)
    }

    /// $P \cap Q$ (rows stacked; no redundancy removal).
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    #[must_use]
    pub fn intersection(&self, q: &Polytope) -> Polytope {
        assert_eq!(self.dim(), q.dim(), "intersection: dimensions differ");
        let (m1, m2) = (self.nrows(), q.nrows());
        Polytope {
            a: Mat::from_fn(m1 + m2, self.dim(), |i, j| {
                if i < m1 { self.a[(i, j)] } else { q.a[(i - m1, j)] }
            }),
            b: Col::from_fn(m1 + m2, |i| if i < m1 { self.b[i] } else { q.b[i - m1] }),
        }
    }

    /// The preimage $\{x \in \mathbb{R}^k : M x \in P\} = \{x : A M x \le b\}$
    /// for an `n × k` matrix `M`. Rows of $AM$ that vanish are dropped (or make
    /// the set empty if their right-hand side is negative).
    ///
    /// # Panics
    /// If `m.nrows() != self.dim()` or `m` has a non-finite entry.
    #[track_caller]
    #[must_use]
    pub fn preimage(&self, m: MatRef<'_, f64>) -> Polytope {
        assert_eq!(m.nrows(), self.dim(), "preimage: map rows must equal the polytope's dimension");
        assert!(m.is_all_finite(), "preimage: map has a non-finite entry");
        let am = &self.a * m;
        Polytope::from_raw(am, self.b.clone())
    }

    /// The image $\{M x : x \in P\} = \{y : A M^{-1} y \le b\}$ under an
    /// invertible square map.
    ///
    /// # Errors
    /// [`Error::Singular`] if `M` is singular or so ill-conditioned that
    /// $\|M M^{-1} - I\|_\infty > 10^{-9}$.
    ///
    /// # Panics
    /// If `M` is not `n × n`.
    #[track_caller]
    pub fn image(&self, m: MatRef<'_, f64>) -> Result<Polytope> {
        let n = self.dim();
        assert!(m.nrows() == n && m.ncols() == n, "image: map must be n × n");
        check_finite_mat("M", m)?;
        let inv = invert(m)?;
        Ok(Polytope::from_raw(&self.a * &inv, self.b.clone()))
    }

    /// $P \ominus V = \{x : x + v \in P\ \forall v \in V\}$, by shifting each row
    /// by the support function: $b_i - h_V(a_i)$. Exact for any H-representation
    /// of $P$ (redundant rows included).
    ///
    /// # Errors
    /// [`Error::BadOperand`] if $V$ is empty; an unbounded $V$ gives the empty
    /// polytope. [`Error::Support`] if a support evaluation fails.
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn pontryagin_difference<S: Support + ?Sized>(&self, v: &S) -> Result<Polytope> {
        assert_eq!(v.dim(), self.dim(), "pontryagin_difference: dimensions differ");
        let h = v.support_many(self.a.transpose())?;
        let mut b = self.b.clone();
        for i in 0..b.nrows() {
            if h[i] == f64::NEG_INFINITY {
                return Err(Error::BadOperand("empty"));
            }
            if h[i] == f64::INFINITY {
                return Ok(Polytope::empty(self.dim()));
            }
            b[i] -= h[i];
        }
        Ok(Polytope { a: self.a.clone(), b })
    }

    /// Whether $P \subseteq Q$: $h_P(q_i) \le c_i$ for every row of $Q$.
    ///
    /// # Tolerance
    /// Each row may be exceeded by `tol.slack(c_i)`: errs toward "subset".
    /// An empty $P$ (per [`Polytope::is_empty`]) is a subset of anything.
    ///
    /// # Errors
    /// [`Error::Lp`] if an LP fails.
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn is_subset_of(&self, q: &Polytope, tol: Tol) -> Result<bool> {
        assert_eq!(self.dim(), q.dim(), "is_subset_of: dimensions differ");
        if self.is_empty(tol)? {
            return Ok(true);
        }
        let mut lp = LpSolver::new(self.a.as_ref(), self.b.as_ref());
        for i in 0..q.nrows() {
            let c = Col::from_fn(self.dim(), |j| -q.a[(i, j)]);
            let s = lp.minimize(c.as_ref());
            match s.status {
                LpStatus::Optimal => {
                    if !tol.le(-s.value, q.b[i]) {
                        return Ok(false);
                    }
                }
                LpStatus::Unbounded => return Ok(false),
                status => return Err(Error::Lp { status }),
            }
        }
        Ok(true)
    }

    /// Set equality by mutual containment.
    ///
    /// # Tolerance
    /// As [`Polytope::is_subset_of`], both ways.
    ///
    /// # Errors
    /// [`Error::Lp`] if an LP fails.
    #[track_caller]
    pub fn approx_eq(&self, q: &Polytope, tol: Tol) -> Result<bool> {
        Ok(self.is_subset_of(q, tol)? && q.is_subset_of(self, tol)?)
    }

    /// The smallest axis-aligned box containing $P$ ($2n$ LPs).
    ///
    /// # Errors
    /// [`Error::Empty`], [`Error::Unbounded`] or [`Error::Lp`].
    pub fn bounding_box(&self) -> Result<Hyperrectangle> {
        let n = self.dim();
        let mut lp = LpSolver::new(self.a.as_ref(), self.b.as_ref());
        let mut lo = Col::zeros(n);
        let mut hi = Col::zeros(n);
        for j in 0..n {
            for (s, out) in [(1.0, &mut lo), (-1.0, &mut hi)] {
                let c = Col::from_fn(n, |k| if k == j { s } else { 0.0 });
                let sol = lp.minimize(c.as_ref());
                match sol.status {
                    LpStatus::Optimal => out[j] = s * sol.value,
                    LpStatus::Infeasible => return Err(Error::Empty),
                    LpStatus::Unbounded => return Err(Error::Unbounded),
                    status => return Err(Error::Lp { status }),
                }
            }
        }
        for j in 0..n {
            if lo[j] > hi[j] {
                let mid = 0.5 * (lo[j] + hi[j]);
                lo[j] = mid;
                hi[j] = mid;
            }
        }
        Hyperrectangle::from_bounds(lo.as_ref(), hi.as_ref())
    }

    /// Support values of $P$ in the columns of `dirs`, on one reused LP.
    ///
    /// # Errors
    /// [`SupportError::Lp`] on LP failure.
    ///
    /// # Panics
    /// If `dirs.nrows() != self.dim()`.
    #[track_caller]
    pub fn support_many_lp(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        assert_eq!(dirs.nrows(), self.dim(), "support directions have the wrong dimension");
        let mut lp = LpSolver::new(self.a.as_ref(), self.b.as_ref());
        let mut out = Col::zeros(dirs.ncols());
        for k in 0..dirs.ncols() {
            check_dir(dirs.col(k), self.dim())?;
            out[k] = support_value(&mut lp, dirs.col(k))?;
        }
        Ok(out)
    }
}

/// $\max d^\top x$ on the LP's feasible set, with `±∞` conventions.
pub(crate) fn support_value(lp: &mut LpSolver, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
    let c = Col::from_fn(d.nrows(), |j| -d[j]);
    let s = lp.minimize(c.as_ref());
    match s.status {
        LpStatus::Optimal => Ok(-s.value),
        LpStatus::Infeasible => Ok(f64::NEG_INFINITY),
        LpStatus::Unbounded => Ok(f64::INFINITY),
        status => Err(SupportError::Lp { status }),
    }
}

/// Inverse of a square matrix by full-pivoting LU, with a residual check.
pub(crate) fn invert(m: MatRef<'_, f64>) -> Result<Mat<f64>> {
    use faer::linalg::solvers::DenseSolveCore;
    let n = m.nrows();
    let lu = m.full_piv_lu();
    let inv = lu.inverse();
    if !inv.is_all_finite() {
        return Err(Error::Singular);
    }
    let r = m * &inv;
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let e = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((r[(i, j)] - e).abs());
        }
    }
    if worst > 1e-9 {
        return Err(Error::Singular);
    }
    Ok(inv)
}

impl Support for Polytope {
    fn dim(&self) -> usize {
        self.a.ncols()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        let mut lp = LpSolver::new(self.a.as_ref(), self.b.as_ref());
        support_value(&mut lp, d)
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        self.support_many_lp(dirs)
    }
}

impl From<&Hyperrectangle> for Polytope {
    fn from(h: &Hyperrectangle) -> Self {
        let n = h.dim();
        let a = Mat::from_fn(2 * n, n, |i, j| {
            if i == 2 * j {
                1.0
            } else if i == 2 * j + 1 {
                -1.0
            } else {
                0.0
            }
        });
        let (lo, hi) = (h.lo(), h.hi());
        let b = Col::from_fn(2 * n, |i| if i % 2 == 0 { hi[i / 2] } else { -lo[i / 2] });
        Polytope { a, b }
    }
}

#[cfg(test)]
mod tests;
