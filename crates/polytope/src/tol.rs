//! The workspace's single tolerance convention.
//!
//! Every decision predicate (membership, containment, emptiness, redundancy,
//! equality, convergence) takes a [`Tol`] explicitly; there is no global or
//! mutable tolerance. Because rows of every [`crate::Polytope`] are normalized
//! to unit Euclidean norm, `abs` is a distance in the units of the state.
//!
//! A comparison `a ≤ b` is accepted when `a ≤ b + abs + rel·max(|a|, |b|)`
//! (abs-or-rel, as in faer's `ApproxEq`).
//!
//! # What the magnitude is
//! The `rel` part only covers the numbers a comparison actually looks at:
//! the two operands of [`Tol::le`] (a row's `a_i x` and `b_i` in
//! [`crate::Polytope::contains`], a support value and `b_i` in
//! [`crate::Polytope::is_subset_of`]). It is never the largest entry of the
//! whole data: a row far away from the point in question does not loosen
//! the test. The set predicates (emptiness and with it the Chebyshev ball,
//! containment, redundancy removal) are purely absolute ([`Tol::le_dist`]):
//! distances above `abs`, up to the rounding resolution [`ROUNDING`] of the
//! numbers compared, so that translating or scaling a set does not change
//! their answers. Point membership ([`crate::Polytope::contains`]) keeps
//! the abs-or-rel [`Tol::le`] per row.
//!
//! # Certification thresholds
//! Two constants are not decision tolerances but acceptance tests of LP
//! answers: [`Tol::LP_CHECK`] (a point returned as optimal must satisfy
//! every row up to `LP_CHECK.slack(|b_i| + ‖a_i‖₁‖x‖_∞)`) and the simplex
//! core's own rounding-level checks (`1e-9` of the same scale on internally
//! scaled data). Decisions then apply the caller's [`Tol`] on top.

/// The relative rounding resolution below which no decision is made:
/// `64 ε ≈ 1.4e-14` times the magnitude of the numbers that a decision
/// combines (e.g. an emptiness depth computed from right-hand sides of size
/// `1e11` is not resolved below `1.4e-3`).
pub const ROUNDING: f64 = 64.0 * f64::EPSILON;

/// Rows whose normal has a norm at or below this are treated as zero rows
/// (0·x ≤ b) when an operation produces them: by `Polytope::new`, by the
/// one-step backward reachable set and by the Gilbert–Tan row tests of the
/// `invariant` crate, which use this constant, so that all of them call the
/// same rows zero.
pub const ZERO_ROW: f64 = 1e-12;

/// An absolute-plus-relative tolerance.
///
/// # Example
/// ```
/// use polytope::Tol;
/// let tol = Tol::DEFAULT;
/// assert!(tol.le(1.0 + 1e-9, 1.0));
/// assert!(!tol.le(1.0 + 1e-3, 1.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tol {
    /// Absolute slack (a distance, for normalized rows).
    pub abs: f64,
    /// Relative slack, multiplied by the magnitude of the operands.
    pub rel: f64,
}

impl Tol {
    /// The workspace default: `abs = 1e-7`, at least ten times clarabel's
    /// default feasibility and gap tolerances (1e-8), and `rel = 1e-9`.
    pub const DEFAULT: Tol = Tol { abs: 1e-7, rel: 1e-9 };

    /// The acceptance test of a point an LP solver returns as optimal:
    /// each row may be violated by `LP_CHECK.slack(s_i)`, where
    /// `s_i = |b_i| + ‖a_i‖₁‖x‖_∞` is the size of the numbers in
    /// `a_i x − b_i` (so the test scales with rounding, not with far-away
    /// rows). This was `1e-6·(1 + s_i)` as the literal `lp::FEAS_CHECK`;
    /// the value is unchanged.
    pub const LP_CHECK: Tol = Tol { abs: 1e-6, rel: 1e-6 };

    /// A tolerance `k` times looser than `self` (used by tests, which scale
    /// the default with the problem size).
    #[must_use]
    pub fn scaled(self, k: f64) -> Tol {
        Tol { abs: self.abs * k, rel: self.rel * k }
    }

    /// The slack allowed when comparing quantities of magnitude `scale`.
    #[inline]
    pub fn slack(self, scale: f64) -> f64 {
        self.abs + self.rel * scale.abs()
    }

    /// `a ≤ b` up to the tolerance.
    #[inline]
    pub fn le(self, a: f64, b: f64) -> bool {
        a <= b + self.slack(a.abs().max(b.abs()))
    }

    /// `a ≤ b` as distances: `a ≤ b + abs + ROUNDING·max(|a|, |b|)`. The
    /// relative part is only the rounding resolution [`ROUNDING`], not
    /// `rel`, so the answer does not change when the data is translated or
    /// scaled (used by the set predicates: emptiness, containment,
    /// redundancy).
    #[inline]
    pub fn le_dist(self, a: f64, b: f64) -> bool {
        a <= b + self.abs + ROUNDING * a.abs().max(b.abs())
    }

    /// `a < b` by more than the tolerance (the strict complement of
    /// [`Tol::le`] with the operands swapped).
    #[inline]
    pub fn lt(self, a: f64, b: f64) -> bool {
        !self.le(b, a)
    }

    /// `|a − b|` within the tolerance.
    #[inline]
    pub fn eq(self, a: f64, b: f64) -> bool {
        self.le(a, b) && self.le(b, a)
    }
}

impl Default for Tol {
    fn default() -> Self {
        Tol::DEFAULT
    }
}

#[cfg(test)]
mod tests;
