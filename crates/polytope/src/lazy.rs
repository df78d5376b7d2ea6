//! Lazy set operations: linear maps and Minkowski sums, evaluated through
//! their support functions.
//!
//! $h_{MV}(d) = h_V(M^\top d)$ and $h_{A \oplus B}(d) = h_A(d) + h_B(d)$.
//! Nothing is ever converted to an H-representation here, which is what keeps
//! the constraint tightening of the paper (eq. 10, 12, 14) exact and cheap:
//! $\widehat{\mathcal W}(\varepsilon_k, \varepsilon) = \mathcal W \oplus
//! A\mathcal E(\varepsilon_k) \oplus (-\mathcal E(\varepsilon))$ is a
//! [`MinkowskiSum`] of [`LinearMap`]s of balls.

use crate::error::SupportError;
use crate::support::{Support, check_dir};
use faer::{Col, ColRef, Mat, MatRef};

/// The image $MV = \{Mv : v \in V\}$ of a set under a linear map
/// `M` (an `m × n` matrix, `n = V.dim()`).
#[derive(Debug, Clone)]
pub struct LinearMap<S> {
    m: Mat<f64>,
    set: S,
}

impl<S: Support> LinearMap<S> {
    /// The set `M·set`.
    ///
    /// # Panics
    /// If `m.ncols() != set.dim()` or `m` has a non-finite entry (a
    /// programming error: maps are built by calling code, not read from
    /// users).
    #[track_caller]
    pub fn new(m: Mat<f64>, set: S) -> Self {
        assert_eq!(
            m.ncols(),
            set.dim(),
            "LinearMap: matrix columns must match the set's dimension"
        );
        assert!(m.is_all_finite(), "LinearMap: matrix has a non-finite entry");
        LinearMap { m, set }
    }
    /// The matrix.
    pub fn matrix(&self) -> MatRef<'_, f64> {
        self.m.as_ref()
    }
    /// The mapped set.
    pub fn set(&self) -> &S {
        &self.set
    }
}

impl<S: Support> Support for LinearMap<S> {
    fn dim(&self) -> usize {
        self.m.nrows()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        let md: Col<f64> = self.m.transpose() * d;
        self.set.support(md.as_ref())
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        assert_eq!(dirs.nrows(), self.dim(), "support directions have the wrong dimension");
        let md: Mat<f64> = self.m.transpose() * dirs;
        self.set.support_many(md.as_ref())
    }
    /// [`crate::blocks::image_blocks`] of the matrix and the set's blocks.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        let inner = self.set.coordinate_blocks();
        Some(crate::blocks::image_blocks(self.m.as_ref(), inner.as_deref()))
    }
}

/// The Minkowski sum $A \oplus B = \{a + b\}$ of two sets of equal dimension.
#[derive(Debug, Clone)]
pub struct MinkowskiSum<A, B> {
    a: A,
    b: B,
}

impl<A: Support, B: Support> MinkowskiSum<A, B> {
    /// `a ⊕ b`.
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn new(a: A, b: B) -> Self {
        assert_eq!(a.dim(), b.dim(), "MinkowskiSum: operands have different dimensions");
        MinkowskiSum { a, b }
    }
    /// The first operand.
    pub fn first(&self) -> &A {
        &self.a
    }
    /// The second operand.
    pub fn second(&self) -> &B {
        &self.b
    }
}

/// `h_a + h_b` with the conventions `x + (−∞) = −∞` (an empty operand makes
/// the sum empty) and `+∞ + finite = +∞`.
fn add_support(a: f64, b: f64) -> f64 {
    if a == f64::NEG_INFINITY || b == f64::NEG_INFINITY { f64::NEG_INFINITY } else { a + b }
}

impl<A: Support, B: Support> Support for MinkowskiSum<A, B> {
    fn dim(&self) -> usize {
        self.a.dim()
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim())?;
        Ok(add_support(self.a.support(d)?, self.b.support(d)?))
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        let ha = self.a.support_many(dirs)?;
        let hb = self.b.support_many(dirs)?;
        Ok(Col::from_fn(ha.nrows(), |i| add_support(ha[i], hb[i])))
    }
    /// The join of the operands' blocks: with $A = \prod_q A_q$ and $B =
    /// \prod_q B_q$ over a common coarsening, $A \oplus B = \prod_q (A_q
    /// \oplus B_q)$.
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        join_blocks(self.dim(), [self.a.coordinate_blocks(), self.b.coordinate_blocks()])
    }
}

/// The join (common coarsening) of the blocks of the terms of a sum: `None`
/// as soon as one term has none.
pub(crate) fn join_blocks(
    dim: usize,
    terms: impl IntoIterator<Item = Option<Vec<usize>>>,
) -> Option<Vec<usize>> {
    let mut p = crate::blocks::Partition::singletons(dim);
    for t in terms {
        p.join_labels(&t?);
    }
    Some(p.labels())
}

/// The Minkowski sum of any number of sets of one dimension, held as trait
/// objects (handy when the number of terms is only known at run time).
pub struct SumOf {
    dim: usize,
    terms: Vec<Box<dyn Support + Send + Sync>>,
}

impl std::fmt::Debug for SumOf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SumOf").field("dim", &self.dim).field("terms", &self.terms.len()).finish()
    }
}

impl SumOf {
    /// An empty sum in $\mathbb{R}^n$, i.e. the set $\{0\}$.
    pub fn new(dim: usize) -> Self {
        SumOf { dim, terms: Vec::new() }
    }
    /// Adds a term.
    ///
    /// # Panics
    /// If the term's dimension differs.
    #[track_caller]
    pub fn push(&mut self, s: impl Support + Send + Sync + 'static) {
        assert_eq!(s.dim(), self.dim, "SumOf: term has a different dimension");
        self.terms.push(Box::new(s));
    }
    /// Adds a term (builder style).
    #[track_caller]
    #[must_use]
    pub fn with(mut self, s: impl Support + Send + Sync + 'static) -> Self {
        self.push(s);
        self
    }
}

impl Support for SumOf {
    fn dim(&self) -> usize {
        self.dim
    }
    fn support(&self, d: ColRef<'_, f64>) -> Result<f64, SupportError> {
        check_dir(d, self.dim)?;
        let mut h = 0.0;
        for t in &self.terms {
            h = add_support(h, t.support(d)?);
        }
        Ok(h)
    }
    fn support_many(&self, dirs: MatRef<'_, f64>) -> Result<Col<f64>, SupportError> {
        assert_eq!(dirs.nrows(), self.dim, "support directions have the wrong dimension");
        let mut h = Col::<f64>::zeros(dirs.ncols());
        for t in &self.terms {
            let ht = t.support_many(dirs)?;
            for i in 0..h.nrows() {
                h[i] = add_support(h[i], ht[i]);
            }
        }
        Ok(h)
    }
    /// The join of the terms' blocks (every coordinate for the empty sum,
    /// $\{0\}$).
    fn coordinate_blocks(&self) -> Option<Vec<usize>> {
        join_blocks(self.dim, self.terms.iter().map(|t| t.coordinate_blocks()))
    }
}

#[cfg(test)]
mod tests;
