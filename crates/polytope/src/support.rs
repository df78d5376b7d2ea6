//! Support functions and the sets that are described by them.
//!
//! The support function of a closed convex set $V \subseteq \mathbb{R}^n$ is
//! $h_V(d) = \sup_{v \in V} d^\top v$. It is all that the Pontryagin
//! difference of an H-polytope needs (paper Section VI-A): for
//! $P = \{x : a_i^\top x \le b_i\}$,
//! $P \ominus V = \{x : a_i^\top x \le b_i - h_V(a_i)\}$.
//!
//! This module owns the [`Support`] trait and its closed-form sets: norm
//! balls ([`Ball`], with $h(d) = c^\top d + r\,\|d\|_q$, $1/p + 1/q = 1$),
//! axis-aligned boxes ([`Hyperrectangle`]), points ([`Point`]) and
//! V-polytopes ([`VPolytope`]). Lazy combinations live in [`crate::lazy`];
//! H-polytopes implement the trait by LP.

use crate::error::{Error, Result, SupportError};
use crate::kernel::dot;
use faer::{Col, ColRef, Mat, MatRef};

/// A closed convex set given by its support function.
///
/// `Ok(+∞)` means the set is unbounded in direction `d`; `Ok(−∞)` means the
/// set is empty. `Err` means the value could not be computed (an LP failed).
///
/// # Example
/// ```
/// use faer::col;
/// use polytope::{Ball, Norm, Support};
/// let e = Ball::centered(Norm::Inf, 3, 0.5).unwrap();
/// // h(d) = 0.5 * ||d||_1 for the ∞-ball.
/// assert_eq!(e.support(col![1.0, -2.0, 0.0].as_ref()).unwrap(), 1.5);
/// ```
pub trait Support {
    /// Ambient dimension.
    fn dim(&self) -> usize;

    /// $h(d) = \sup_{v} d^\top v$.
    ///
    /// # Panics
    /// Implementations panic if `d.nrows() != self.dim()`.
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError>;

    /// Support values in every column of `dirs` (an `n × k` matrix). Sets
    /// whose support needs an LP override this to reuse one solver.
    ///
    /// # Panics
    /// If `dirs.nrows() != self.dim()`.
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        let mut out = Col::zeros(dirs.ncols());
        for j in 0..dirs.ncols() {
            out[j] = self.support(dirs.col(j))?;
        }
        Ok(out)
    }

    /// A partition of the coordinates into blocks such that the set is the
    /// Cartesian product of its projections onto the blocks, as one label
    /// per coordinate (canonical: numbered by first appearance, see
    /// [`crate::blocks::Partition::labels`]); `None` when the set cannot
    /// prove one, which callers read as a single block.
    ///
    /// The partition need not be the finest one, only proven: any
    /// coarsening of a valid partition is valid. Only structural zeros count
    /// ([`crate::blocks`]). The default is `None`; the sets of this crate
    /// override it: boxes, points and ∞-balls split into coordinates, an
    /// H-polytope into the components of the coordinates its rows couple,
    /// a [`crate::LinearMap`] as [`crate::blocks::image_blocks`], a sum
    /// into the join of its terms' blocks.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        None
    }
}

impl<S: Support + ?Sized> Support for &S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        (**self).support(d)
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        (**self).support_many(dirs)
    }
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        (**self).coordinate_blocks()
    }
}

impl<S: Support + ?Sized> Support for Box<S> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        (**self).support(d)
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        (**self).support_many(dirs)
    }
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        (**self).coordinate_blocks()
    }
}

impl<S: Support + ?Sized> Support for std::sync::Arc<S> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        (**self).support(d)
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        (**self).support_many(dirs)
    }
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        (**self).coordinate_blocks()
    }
}

#[track_caller]
pub(crate) fn check_dir(d: ColRef<'_, f64>, n: usize) -> Result<(), SupportError> {
    assert_eq!(d.nrows(), n, "support direction has the wrong dimension");
    match d.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SupportError::NonFiniteDirection { index }),
        None => Ok(()),
    }
}

pub(crate) fn check_finite_col(what: &'static str, v: ColRef<'_, f64>) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(row) => Err(Error::NonFinite { what, row, col: 0 }),
        None => Ok(()),
    }
}

pub(crate) fn check_finite_mat(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(Error::NonFinite { what, row: i, col: j });
            }
        }
    }
    Ok(())
}

/// A vector norm: the `p` of an $\ell_p$ ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Norm {
    /// $\|x\|_1$.
    One,
    /// $\|x\|_2$.
    Two,
    /// $\|x\|_\infty$.
    Inf,
}

impl Norm {
    /// The norm of `x`.
    pub fn of(self, x: ColRef<'_, f64>) -> f64 {
        match self {
            Norm::One => x.iter().map(|v| v.abs()).sum(),
            Norm::Two => x.iter().map(|v| v * v).sum::<f64>().sqrt(),
            Norm::Inf => x.iter().fold(0.0, |m, v| m.max(v.abs())),
        }
    }

    /// The dual norm ($q$ with $1/p + 1/q = 1$).
    pub fn dual(self) -> Norm {
        match self {
            Norm::One => Norm::Inf,
            Norm::Two => Norm::Two,
            Norm::Inf => Norm::One,
        }
    }
}

/// A norm ball $\{x : \|x - c\|_p \le r\}$.
#[derive(Debug, Clone, PartialEq)]
pub struct Ball {
    norm: Norm,
    center: Col<f64>,
    radius: f64,
}

impl Ball {
    /// A ball with the given center and radius.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite center or radius,
    /// [`Error::NegativeRadius`] for `radius < 0`, [`Error::NoRows`] for an
    /// empty center.
    pub fn new(norm: Norm, center: Col<f64>, radius: f64) -> Result<Self> {
        if center.nrows() == 0 {
            return Err(Error::NoRows);
        }
        check_finite_col("center", center.as_ref())?;
        if !radius.is_finite() {
            return Err(Error::NonFinite { what: "radius", row: 0, col: 0 });
        }
        if radius < 0.0 {
            return Err(Error::NegativeRadius { what: "radius", value: radius });
        }
        Ok(Ball { norm, center, radius })
    }

    /// A ball of radius `radius` centered at the origin of $\mathbb{R}^n$,
    /// e.g. the error set $\mathcal{E}(\varepsilon)$ of the paper.
    ///
    /// # Errors
    /// As [`Ball::new`].
    pub fn centered(norm: Norm, n: usize, radius: f64) -> Result<Self> {
        Ball::new(norm, Col::zeros(n), radius)
    }

    /// The norm.
    pub fn norm(&self) -> Norm {
        self.norm
    }
    /// The center.
    pub fn center(&self) -> ColRef<'_, f64> {
        self.center.as_ref()
    }
    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Support for Ball {
    fn dim(&self) -> usize {
        self.center.nrows()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        Ok(dot(self.center.iter(), d.iter()) + self.radius * self.norm.dual().of(d))
    }
    /// Every coordinate for the ∞-ball (a box) and in one dimension;
    /// `None` for the 1- and 2-balls of two or more coordinates.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        (self.norm == Norm::Inf || self.dim() == 1 || self.radius == 0.0)
            .then(|| (0..self.dim()).collect())
    }
}

/// An axis-aligned box $\{x : |x_i - c_i| \le r_i\}$.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperrectangle {
    center: Col<f64>,
    radius: Col<f64>,
}

impl Hyperrectangle {
    /// A box from its center and half-widths.
    ///
    /// # Errors
    /// Non-finite entries, negative half-widths, or shapes that differ.
    pub fn new(center: Col<f64>, radius: Col<f64>) -> Result<Self> {
        if center.nrows() == 0 {
            return Err(Error::NoRows);
        }
        if radius.nrows() != center.nrows() {
            return Err(Error::Shape {
                what: "radius length",
                expected: center.nrows(),
                found: radius.nrows(),
            });
        }
        check_finite_col("center", center.as_ref())?;
        check_finite_col("radius", radius.as_ref())?;
        if let Some(i) = radius.iter().position(|&r| r < 0.0) {
            return Err(Error::NegativeRadius { what: "radius", value: radius[i] });
        }
        Ok(Hyperrectangle { center, radius })
    }

    /// A box from lower and upper bounds.
    ///
    /// # Errors
    /// Non-finite entries, `lo > hi`, or shapes that differ.
    pub fn from_bounds(lo: ColRef<'_, f64>, hi: ColRef<'_, f64>) -> Result<Self> {
        if lo.nrows() != hi.nrows() {
            return Err(Error::Shape {
                what: "hi length",
                expected: lo.nrows(),
                found: hi.nrows(),
            });
        }
        check_finite_col("lo", lo)?;
        check_finite_col("hi", hi)?;
        if let Some(index) = (0..lo.nrows()).find(|&i| lo[i] > hi[i]) {
            return Err(Error::InvertedBounds { index, lo: lo[index], hi: hi[index] });
        }
        // `hi − lo` (and `lo + hi`) overflow for bounds near ±f64::MAX:
        // then halve first (otherwise the plain formulas, as before).
        let half = |v: f64, a: f64, b: f64| if v.is_finite() { 0.5 * v } else { 0.5 * a + 0.5 * b };
        let center = Col::from_fn(lo.nrows(), |i| half(lo[i] + hi[i], lo[i], hi[i]));
        let radius = Col::from_fn(lo.nrows(), |i| half(hi[i] - lo[i], hi[i], -lo[i]));
        Hyperrectangle::new(center, radius)
    }

    /// Center.
    pub fn center(&self) -> ColRef<'_, f64> {
        self.center.as_ref()
    }
    /// Half-widths.
    pub fn radius(&self) -> ColRef<'_, f64> {
        self.radius.as_ref()
    }
    /// Lower corner.
    pub fn lo(&self) -> Col<f64> {
        Col::from_fn(self.center.nrows(), |i| self.center[i] - self.radius[i])
    }
    /// Upper corner.
    pub fn hi(&self) -> Col<f64> {
        Col::from_fn(self.center.nrows(), |i| self.center[i] + self.radius[i])
    }
}

impl Support for Hyperrectangle {
    fn dim(&self) -> usize {
        self.center.nrows()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        Ok(dot(self.center.iter(), d.iter())
            + self.radius.iter().zip(d.iter()).map(|(r, v)| r * v.abs()).sum::<f64>())
    }
    /// Every coordinate.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        Some((0..self.dim()).collect())
    }
}

/// A single point $\{p\}$ (the zero disturbance set $\{0\}$ is a point).
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    p: Col<f64>,
}

impl Point {
    /// The point `p`.
    ///
    /// # Errors
    /// Non-finite or empty `p`.
    pub fn new(p: Col<f64>) -> Result<Self> {
        if p.nrows() == 0 {
            return Err(Error::NoRows);
        }
        check_finite_col("point", p.as_ref())?;
        Ok(Point { p })
    }
    /// The origin of $\mathbb{R}^n$.
    ///
    /// # Panics
    /// If `n == 0`.
    #[track_caller]
    pub fn origin(n: usize) -> Self {
        assert!(n > 0, "the origin needs a positive dimension");
        Point { p: Col::zeros(n) }
    }
    /// Coordinates.
    pub fn coords(&self) -> ColRef<'_, f64> {
        self.p.as_ref()
    }
}

impl Support for Point {
    fn dim(&self) -> usize {
        self.p.nrows()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        Ok(dot(self.p.iter(), d.iter()))
    }
    /// Every coordinate.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        Some((0..self.dim()).collect())
    }
}

/// The convex hull of finitely many points, stored as the columns of an
/// `n × k` matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct VPolytope {
    v: Mat<f64>,
}

impl VPolytope {
    /// The convex hull of the columns of `v`.
    ///
    /// # Errors
    /// No vertices, zero dimension, or non-finite entries.
    pub fn new(v: Mat<f64>) -> Result<Self> {
        if v.nrows() == 0 || v.ncols() == 0 {
            return Err(Error::NoRows);
        }
        check_finite_mat("vertices", v.as_ref())?;
        Ok(VPolytope { v })
    }
    /// The points, one per column.
    pub fn vertices(&self) -> MatRef<'_, f64> {
        self.v.as_ref()
    }
}

impl Support for VPolytope {
    fn dim(&self) -> usize {
        self.v.nrows()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        Ok((0..self.v.ncols())
            .map(|j| dot(self.v.col(j).iter(), d.iter()))
            .fold(f64::NEG_INFINITY, f64::max))
    }
}

#[cfg(test)]
mod tests;
