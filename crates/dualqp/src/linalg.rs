//! Small dense kernels on row-major slices, each with a fixed order of
//! operations (no run-time dispatch on the processor), so that the same
//! inputs give the same bits on every machine that runs the same binary.

/// Dot product with four independent accumulators (lets the compiler use
/// SIMD and hides the latency of the additions). `dot(a, b)` and
/// `dot(b, a)` give the same bits (the products commute, the sums are taken
/// in the same order).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..n {
        s += a[i] * b[i];
    }
    s
}

/// y += t·x, element by element (vectorized; each entry's rounding is that
/// of `y[i] += x[i] * t`).
#[inline]
pub(crate) fn axpy(y: &mut [f64], t: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += xi * t;
    }
}

/// The reversed Cholesky factorization $H = U U^\top$, $U$ upper triangular
/// (row-major n × n; the strict lower triangle is zero), from the lower
/// triangle of `h` (row-major n × n): the pivots are taken from the last
/// variable to the first, so that $U^{-\top}$ is lower triangular and a
/// constraint row that only involves the first $\ell$ variables keeps that
/// support in least-distance coordinates (see [`crate::Problem::staged`]).
///
/// # Errors
/// The index of the first pivot (in the order taken) that is not positive
/// or not finite.
pub(crate) fn cholesky_reversed(h: &[f64], n: usize) -> Result<Vec<f64>, usize> {
    let mut u = vec![0.0; n * n];
    for j in (0..n).rev() {
        // U[j][j]² = H[j][j] − Σ_{k>j} U[j][k]².
        let tail = &u[j * n + j + 1..(j + 1) * n];
        let d = h[j * n + j] - dot(tail, tail);
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(j);
        }
        let ujj = d.sqrt();
        u[j * n + j] = ujj;
        // U[i][j] = (H[i][j] − Σ_{k>j} U[i][k] U[j][k]) / U[j][j], i < j
        // (H[i][j] read from the lower triangle, H[j][i]).
        for i in 0..j {
            let (top, bottom) = u.split_at_mut(j * n);
            let s = h[j * n + i] - dot(&top[i * n + j + 1..(i + 1) * n], &bottom[j + 1..n]);
            top[i * n + j] = s / ujj;
        }
    }
    Ok(u)
}

/// Solves $U y = b$ in place (U upper triangular, row-major n × n). Entries
/// of `b` past the last non-zero stay exactly zero.
pub(crate) fn upper_solve(u: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let s = b[i] - dot(&u[i * n + i + 1..(i + 1) * n], &b[i + 1..n]);
        b[i] = s / u[i * n + i];
    }
}

/// Solves $U^\top x = b$ in place (U upper triangular, row-major n × n).
pub(crate) fn upper_transposed_solve(u: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let xi = b[i] / u[i * n + i];
        b[i] = xi;
        for (bk, &uk) in b[i + 1..n].iter_mut().zip(&u[i * n + i + 1..(i + 1) * n]) {
            *bk -= uk * xi;
        }
    }
}

/// Solves L̄ᵀ x = b in place for the leading k × k unit lower-triangular
/// block of a row-major matrix with row stride n.
pub(crate) fn back_unit_transposed(l: &[f64], n: usize, k: usize, b: &mut [f64]) {
    for i in (0..k).rev() {
        let xi = b[i];
        let row = &l[i * n..i * n + i];
        for q in 0..i {
            b[q] -= row[q] * xi;
        }
    }
}

#[cfg(test)]
mod tests;
