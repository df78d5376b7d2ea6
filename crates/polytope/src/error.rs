//! Typed errors of the `polytope` crate.

use crate::lp::LpStatus;

/// Failure of a support-function evaluation.
///
/// `±∞` are valid support values (empty set, unbounded direction) and come
/// back as `Ok`; an `Err` means the value could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SupportError {
    /// The LP behind a support function did not reach a reliable answer.
    #[error("support LP ended with status {status:?}")]
    Lp {
        /// The LP's final status.
        status: LpStatus,
    },
    /// The direction contained a NaN or an infinite entry.
    #[error("support direction has a non-finite entry at index {index}")]
    NonFiniteDirection {
        /// Index of the first offending entry.
        index: usize,
    },
}

/// Errors of the `polytope` crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A matrix or vector handed to a constructor has a NaN or infinite entry.
    #[error("{what} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which argument (`"A"`, `"b"`, `"center"`, …).
        what: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry (0 for vectors).
        col: usize,
    },
    /// Arguments of a constructor have inconsistent shapes.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which argument and which of its sizes.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// An H-representation row with a zero normal vector.
    #[error("row {row} of A is zero")]
    ZeroRow {
        /// Index of the row.
        row: usize,
    },
    /// A row whose normalized form cannot be represented: `b_i / ‖a_i‖₂`
    /// overflows (e.g. `1e-300 x ≤ 1e300`).
    #[error("row {row}: b_i / |a_i| = {b} / {norm:e} is not representable")]
    RowScale {
        /// Index of the row.
        row: usize,
        /// Its right-hand side.
        b: f64,
        /// The Euclidean norm of its normal (may itself be subnormal).
        norm: f64,
    },
    /// A stored row (of a deserialized polytope) that is not of unit norm.
    #[error("row {row} of a stored polytope has norm {norm}, not 1")]
    NotNormalized {
        /// Index of the row.
        row: usize,
        /// Its Euclidean norm.
        norm: f64,
    },
    /// An H-representation without any row, or a set of dimension zero.
    #[error("a polytope needs at least one row and one column")]
    NoRows,
    /// A lower bound exceeds its upper bound.
    #[error("bound {index}: lower bound {lo} exceeds upper bound {hi}")]
    InvertedBounds {
        /// Coordinate index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A negative radius for a ball or box.
    #[error("{what} must be non-negative, found {value}")]
    NegativeRadius {
        /// Which argument.
        what: &'static str,
        /// The value found.
        value: f64,
    },
    /// The operation needs a non-empty set.
    #[error("the set is empty")]
    Empty,
    /// The operation needs a bounded set.
    #[error("the set is unbounded")]
    Unbounded,
    /// A linear map that must be invertible is singular (or numerically so).
    #[error("the linear map is singular")]
    Singular,
    /// An operand whose support function is `+∞` or `−∞` where a finite one
    /// is required.
    #[error("the operand set is {0}")]
    BadOperand(&'static str),
    /// An LP failed.
    #[error("LP failed with status {status:?}")]
    Lp {
        /// The LP's final status.
        status: LpStatus,
    },
    /// A support-function evaluation failed.
    #[error(transparent)]
    Support(#[from] SupportError),
}

/// Convenience alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
