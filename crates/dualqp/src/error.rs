//! Typed errors of the set-up ([`crate::Problem`]).

/// The matrix of the set-up in which a [`SetupError`] was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Matrix {
    /// The Hessian $H$.
    H,
    /// The constraint matrix $G$.
    G,
    /// The scaled constraint rows $M = G U^{-\top}$, or the stage basis
    /// $B U^{-\top}$ (an overflow in the triangular solve).
    M,
    /// The stage basis $B$ of [`crate::StagedRows`] (`row` is the basis row).
    Basis,
    /// The normals of [`crate::StagedRows`] (`row` is the constraint row,
    /// `col` the entry of its normal).
    Normals,
    /// The constant linear term $f_0$ of the parametric form.
    F0,
    /// The parametric linear map $F$ of $f(\theta) = f_0 + F\theta$.
    F,
    /// The constant right-hand side $h_0$ of the parametric form.
    H0,
    /// The parametric right-hand-side map $E$ of $h(\theta) = h_0 + E\theta$.
    E,
    /// The least-distance data derived from $(f_0, F, h_0, E)$ (an overflow);
    /// `row` is the variable (for $U^{-1}f_0$, $U^{-1}F$) or the constraint
    /// row, `col` the parameter.
    LeastDistance,
}

/// Why a [`crate::Problem`] could not be set up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The Cholesky factorization of $H$ met a non-positive pivot: $H$ is not
    /// (numerically) positive definite.
    #[error("the Hessian is not positive definite (pivot {pivot})")]
    NotPositiveDefinite {
        /// The index of the failing pivot.
        pivot: usize,
    },
    /// An entry of the data (or of a quantity derived from it) is not finite.
    #[error("{matrix:?} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which matrix.
        matrix: Matrix,
        /// Its row.
        row: usize,
        /// Its column (0 for vectors).
        col: usize,
    },
}
