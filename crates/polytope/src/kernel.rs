//! The crate's one inner product, shared by the simplex, the facet graph,
//! Clarkson's rays and the support functions.
//!
//! Every $a^\top b$ of the crate is this function, so that all of them sum
//! in the same order (left to right, from the first pair).

/// $a^\top b = \sum_i a_i b_i$ over the pairs of `a` and `b` (up to the
/// shorter), summed left to right. Slices and vectors pass as they are,
/// faer columns and rows by their `iter()`.
#[inline]
pub(crate) fn dot<'a, 'b>(
    a: impl IntoIterator<Item = &'a f64>,
    b: impl IntoIterator<Item = &'b f64>,
) -> f64 {
    a.into_iter().zip(b).map(|(x, y)| x * y).sum()
}
