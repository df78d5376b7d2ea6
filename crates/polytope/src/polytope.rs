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
use crate::kernel::dot;
use crate::lp::{Certificate, LpSolver, LpStatus};
use crate::support::{Hyperrectangle, Support, check_dir, check_finite_col, check_finite_mat};
use crate::tol::{ROUNDING, Tol};
use faer::{Col, ColRef, Mat, MatRef};

pub(crate) use crate::tol::ZERO_ROW;

/// Outcome of [`Polytope::normalize_row`].
enum RowNorm {
    Unit,
    Zero,
    Overflow,
}

/// $\|v\|_2$ without overflow or underflow (scaled by the largest entry).
pub(crate) fn row_norm(v: faer::RowRef<'_, f64>) -> f64 {
    let mx = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if mx == 0.0 || !mx.is_finite() {
        return mx;
    }
    mx * v.iter().map(|x| (x / mx) * (x / mx)).sum::<f64>().sqrt()
}

/// The Chebyshev LP's answer ([`Polytope::chebyshev_lp`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cheb {
    /// The optimal center.
    pub center: Vec<f64>,
    /// The optimal radius: negative (minus the emptiness depth) for an
    /// empty set, at the LP's cap for an unbounded one.
    pub radius: f64,
    /// Magnitude of the right-hand sides the optimum rests on.
    pub scale: f64,
    /// The radius exceeds every `b_i`: only an unbounded set does that.
    pub unbounded: bool,
}

impl Cheb {
    /// Empty by more than `tol.abs` (see [`Polytope::is_empty`]).
    pub fn is_empty(&self, tol: Tol) -> bool {
        -self.radius > tol.abs + ROUNDING * self.scale
    }
}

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

/// The shape and finiteness checks of every constructor from rows.
fn check_rows(a: &Mat<f64>, b: &Col<f64>) -> Result<()> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Err(Error::NoRows);
    }
    if b.nrows() != a.nrows() {
        return Err(Error::Shape { what: "length of b", expected: a.nrows(), found: b.nrows() });
    }
    check_finite_mat("A", a.as_ref())?;
    check_finite_col("b", b.as_ref())
}

impl Polytope {
    /// A polytope from rows already normalized by [`Polytope::new`] (as a
    /// serialized polytope stores them): checks shapes, finiteness (first, so
    /// that the norms are finite) and unit row norms (within 1e-9), and
    /// keeps every bit.
    pub(crate) fn from_stored_rows(a: Mat<f64>, b: Col<f64>) -> Result<Self> {
        check_rows(&a, &b)?;
        for i in 0..a.nrows() {
            let norm = row_norm(a.row(i));
            if (norm - 1.0).abs() > 1e-9 {
                return Err(Error::NotNormalized { row: i, norm });
            }
        }
        Ok(Polytope { a, b })
    }

    /// $\{x : A x \le b\}$, with every row scaled to unit norm.
    ///
    /// # Errors
    /// [`Error::NoRows`] if `a` has no rows or no columns,
    /// [`Error::Shape`] if `b` has a different length,
    /// [`Error::NonFinite`] for NaN or infinite entries,
    /// [`Error::ZeroRow`] for a row whose normal is zero,
    /// [`Error::RowScale`] for a row whose normalized right-hand side
    /// `b_i / ‖a_i‖₂` overflows.
    ///
    /// # Normalization
    /// Each row is first scaled by the power of two nearest to its largest
    /// entry (exact), then divided by its Euclidean norm, so neither
    /// `1e200·x ≤ 1e200` nor `1e-200·x ≤ 1e-200` overflows or underflows:
    /// both become `x ≤ 1`.
    pub fn new(a: Mat<f64>, b: Col<f64>) -> Result<Self> {
        check_rows(&a, &b)?;
        for i in 0..a.nrows() {
            if a.row(i).iter().all(|&v| v == 0.0) {
                return Err(Error::ZeroRow { row: i });
            }
        }
        let mut p = Polytope { a, b };
        for i in 0..p.a.nrows() {
            match p.normalize_row(i) {
                RowNorm::Unit => {}
                RowNorm::Zero => return Err(Error::ZeroRow { row: i }),
                RowNorm::Overflow => {
                    let norm = row_norm(p.a.row(i));
                    return Err(Error::RowScale { row: i, b: p.b[i], norm });
                }
            }
        }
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
            let norm = row_norm(a.row(i));
            if !b[i].is_finite() {
                if b[i] == f64::NEG_INFINITY || b[i].is_nan() {
                    return Polytope::empty(n);
                }
            } else if norm <= ZERO_ROW {
                if b[i] < -ZERO_ROW {
                    return Polytope::empty(n);
                }
            } else {
                keep.push(i);
            }
        }
        let mut p = Polytope {
            a: Mat::from_fn(keep.len(), n, |i, j| a[(keep[i], j)]),
            b: Col::from_fn(keep.len(), |i| b[keep[i]]),
        };
        let mut unit = Vec::with_capacity(keep.len());
        for i in 0..p.a.nrows() {
            match p.normalize_row(i) {
                RowNorm::Unit => unit.push(i),
                // b_i/‖a_i‖ overflows: +∞ is no constraint, −∞ an empty set.
                RowNorm::Overflow if p.b[i] < 0.0 => return Polytope::empty(n),
                RowNorm::Overflow | RowNorm::Zero => {}
            }
        }
        if unit.is_empty() {
            // The whole space; represent it by a harmless far-away row so that
            // the type keeps at least one row. Callers that need boundedness
            // will find it unbounded.
            let mut a = Mat::zeros(1, n);
            a[(0, 0)] = 1.0;
            return Polytope { a, b: Col::from_fn(1, |_| f64::MAX.sqrt()) };
        }
        if unit.len() < p.a.nrows() {
            p = p.select_rows(&unit);
        }
        p
    }

    /// A polytope from rows that are already unit vectors with finite
    /// right-hand sides (produced inside the crate; not re-normalized).
    pub(crate) fn from_unit_rows(a: Mat<f64>, b: Col<f64>) -> Self {
        debug_assert_eq!(a.nrows(), b.nrows());
        debug_assert!((0..a.nrows()).all(|i| (row_norm(a.row(i)) - 1.0).abs() < 1e-9));
        Polytope { a, b }
    }

    /// Rows selected by index, kept as they are (already normalized).
    pub(crate) fn select_rows(&self, rows: &[usize]) -> Self {
        let n = self.dim();
        Polytope {
            a: Mat::from_fn(rows.len(), n, |i, j| self.a[(rows[i], j)]),
            b: Col::from_fn(rows.len(), |i| self.b[rows[i]]),
        }
    }

    /// Scales row `i` (and `b_i`) to a unit normal without overflow or
    /// underflow. Rows whose largest entry lies in `[1e-100, 1e100]` use
    /// the plain `1/‖a_i‖₂` (as before); others are first scaled by the
    /// power of two nearest their largest entry (exact), then by the
    /// Euclidean norm of the result (between 1 and `√n`).
    fn normalize_row(&mut self, i: usize) -> RowNorm {
        let n = self.a.ncols();
        let mx = self.a.row(i).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if mx == 0.0 || !mx.is_finite() {
            return RowNorm::Zero;
        }
        if (1e-100..=1e100).contains(&mx) {
            // Squares cannot overflow or underflow here: the plain formula
            // (bit-for-bit what earlier versions computed).
            let norm = self.a.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
            let s = 1.0 / norm;
            let bi = self.b[i] * s;
            if !bi.is_finite() {
                return RowNorm::Overflow;
            }
            for j in 0..n {
                self.a[(i, j)] *= s;
            }
            self.b[i] = bi;
            return RowNorm::Unit;
        }
        // 2^-e in two exact factors (2^1074 alone would overflow).
        let e = mx.log2().round() as i32;
        let (f1, f2) = (2f64.powi(-e / 2), 2f64.powi(-e - (-e / 2)));
        let mut nrm2 = 0.0;
        for j in 0..n {
            let v = self.a[(i, j)] * f1 * f2;
            nrm2 += v * v;
        }
        let nrm = nrm2.sqrt();
        let bi = self.b[i] * f1 * f2 / nrm;
        if !bi.is_finite() {
            return RowNorm::Overflow;
        }
        for j in 0..n {
            self.a[(i, j)] = self.a[(i, j)] * f1 * f2 / nrm;
        }
        self.b[i] = bi;
        RowNorm::Unit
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
    /// # Non-finite points
    /// NaN when `x` has a NaN entry, or when some `a_i^\top x - b_i` is NaN
    /// (an infinite coordinate against opposite infinite terms): never a
    /// finite or `−∞` value that would read as "inside".
    ///
    /// # Panics
    /// If `x.nrows() != self.dim()`.
    #[track_caller]
    pub fn max_violation(&self, x: ColRef<'_, f64>) -> f64 {
        assert_eq!(x.nrows(), self.dim(), "point has the wrong dimension");
        if x.iter().any(|v| v.is_nan()) {
            return f64::NAN;
        }
        let mut worst = f64::NEG_INFINITY;
        for i in 0..self.nrows() {
            let v = dot(self.a.row(i).iter(), x.iter()) - self.b[i];
            if v.is_nan() {
                return f64::NAN;
            }
            worst = worst.max(v);
        }
        worst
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
        (0..self.nrows()).all(|i| tol.le(dot(self.a.row(i).iter(), x.iter()), self.b[i]))
    }

    /// The Chebyshev LP $\max_{x, r} r$ s.t. $A x + r\mathbf 1 \le b$,
    /// $r \le R$ with $R = 1.5\max_i |b_i|$ (or 1 when $b = 0$): with unit
    /// rows, $r^\star$ is the Chebyshev radius when $P$ is bounded (then
    /// $r^\star \le \max_i b_i < R$) and minus the emptiness depth
    /// $\min_x \max_i (a_i^\top x - b_i)$ when $P$ is empty.
    ///
    /// Also returns the magnitude of the right-hand sides the optimum rests
    /// on: $\sum_i \lambda_i |b_i|$ over the certificate's multipliers
    /// (which sum to one), or without a certificate the largest $|b_i|$ of
    /// the rows active at the optimum; relative tolerances use it instead of
    /// the largest $|b_i|$ of the whole set.
    pub(crate) fn chebyshev_lp(&self) -> Result<Cheb> {
        let (m, n) = (self.nrows(), self.dim());
        let bmax = self.b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let cap = if bmax == 0.0 {
            1.0
        } else if bmax > f64::MAX / 1.5 {
            f64::MAX
        } else {
            1.5 * bmax
        };
        let a = Mat::from_fn(m + 1, n + 1, |i, j| {
            if i < m {
                if j < n { self.a[(i, j)] } else { 1.0 }
            } else if j == n {
                1.0
            } else {
                0.0
            }
        });
        let b = Col::from_fn(m + 1, |i| if i < m { self.b[i] } else { cap });
        let c = Col::from_fn(n + 1, |j| if j == n { -1.0 } else { 0.0 });
        let mut lp = LpSolver::new(a.as_ref(), b.as_ref());
        let s = lp.minimize(c.as_ref());
        if s.status != LpStatus::Optimal {
            return Err(Error::Lp { status: s.status });
        }
        let r = s.x[n];
        let scale = match lp.certificate() {
            Some(Certificate::Optimal { multipliers }) => {
                (0..m).map(|i| multipliers[i] * self.b[i].abs()).sum::<f64>()
            }
            _ => {
                let x = s.x.as_ref();
                let xn = (0..n).fold(0.0f64, |a, j| a.max(x[j].abs()));
                (0..m)
                    .filter(|&i| {
                        let ax: f64 = (0..n).map(|j| self.a[(i, j)] * x[j]).sum();
                        ax + r >= self.b[i] - 1e-9 * (1.0 + self.b[i].abs() + xn)
                    })
                    .fold(0.0f64, |a, i| a.max(self.b[i].abs()))
            }
        };
        let bmax_signed = self.b.iter().fold(f64::NEG_INFINITY, |s, &v| s.max(v));
        Ok(Cheb {
            center: (0..n).map(|j| s.x[j]).collect(),
            radius: r,
            scale,
            unbounded: r > bmax_signed + Tol::DEFAULT.slack(bmax_signed),
        })
    }

    /// The largest Euclidean ball in $P$.
    ///
    /// # Tolerance
    /// [`Error::Empty`] exactly when [`Polytope::is_empty`] with
    /// [`Tol::DEFAULT`] says so; a set that is empty by less than that comes
    /// back as a ball of radius zero.
    ///
    /// # Errors
    /// [`Error::Empty`] if $P$ is empty, [`Error::Unbounded`] if $P$ is
    /// unbounded and balls of any radius fit, [`Error::Lp`] if the LP fails.
    pub fn chebyshev_center(&self) -> Result<ChebyshevBall> {
        let c = self.chebyshev_lp()?;
        if c.is_empty(Tol::DEFAULT) {
            return Err(Error::Empty);
        }
        if c.unbounded {
            return Err(Error::Unbounded);
        }
        Ok(ChebyshevBall {
            center: Col::from_fn(self.dim(), |j| c.center[j]),
            radius: c.radius.max(0.0),
        })
    }

    /// Whether $P = \emptyset$.
    ///
    /// # Tolerance
    /// A polytope is empty when no point violates every row by at most
    /// `tol.abs` (a distance: rows are unit vectors); `tol.rel` plays no
    /// part, so neither the magnitude of the data nor rows far away loosen
    /// the test. Lower-dimensional sets (a point, a segment) are non-empty,
    /// and a set that is empty only by less than `tol.abs` is reported
    /// non-empty. The only relative term is the rounding resolution
    /// [`crate::tol::ROUNDING`] times the magnitude of the right-hand sides
    /// that prove emptiness (`Σ y_i |b_i|` over the LP's multipliers): a gap
    /// of `1e-4` next to rows at `1e6` is seen, one of `1e-6` between rows
    /// at `1e11` (below the spacing of floats there) is not.
    ///
    /// # Errors
    /// [`Error::Lp`] if the LP fails.
    pub fn is_empty(&self, tol: Tol) -> Result<bool> {
        Ok(self.chebyshev_lp()?.is_empty(tol))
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
    /// Each row may be exceeded by `tol.abs` (up to rounding,
    /// [`Tol::le_dist`]; `tol.rel` plays no part): errs toward "subset".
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
                    if !tol.le_dist(-s.value, q.b[i]) {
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
    /// The components of the coordinates that the rows couple (a row
    /// couples the coordinates of its non-zero entries): each row touches
    /// one block, so $\{x : A x \le b\} = \prod_k \{x_k : A_k x_k \le
    /// b_k\}$.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        Some(self.row_blocks().labels())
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
