//! The workspace's single tolerance convention.
//!
//! Every decision predicate (membership, containment, emptiness, redundancy,
//! equality, convergence) takes a [`Tol`] explicitly; there is no global or
//! mutable tolerance. Because rows of every [`crate::Polytope`] are normalized
//! to unit Euclidean norm, `abs` is a distance in the units of the state.
//!
//! A comparison `a ≤ b` is accepted when `a ≤ b + abs + rel·max(|a|, |b|)`
//! (abs-or-rel, as in faer's `ApproxEq`).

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
mod tests {
    use super::*;

    /// The default must be looser than the LP solver's own accuracy, otherwise
    /// predicates would flip on solver noise.
    #[test]
    fn default_is_looser_than_clarabel() {
        let s = clarabel::solver::DefaultSettings::<f64>::default();
        assert!(Tol::DEFAULT.abs >= 10.0 * s.tol_feas);
        assert!(Tol::DEFAULT.abs >= 10.0 * s.tol_gap_abs);
    }

    #[test]
    fn comparisons() {
        let t = Tol { abs: 1e-6, rel: 0.0 };
        assert!(t.le(1.0, 1.0 + 0.5e-6));
        assert!(t.le(1.0 + 0.5e-6, 1.0));
        assert!(!t.le(1.0 + 2e-6, 1.0));
        assert!(t.lt(1.0, 1.0 + 2e-6));
        assert!(!t.lt(1.0, 1.0 + 0.5e-6));
        assert!(t.eq(3.0, 3.0 + 1e-7));
    }
}
