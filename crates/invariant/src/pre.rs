//! The robust predecessor set (one-step backward reachable set).
//!
//! This module owns [`pre`]:
//! $\mathrm{Pre}(\Omega) = \{z : \exists u \in \mathcal U,\ A z + B u \in \Omega \ominus \mathcal W\}$,
//! the operator behind the outside-in and inside-out recursions for the
//! paper's terminal set (eq. 13a: some admissible input keeps the successor in
//! the set for every disturbance).

use crate::error::Result;
use crate::options::Projection;
use crate::system::System;
use faer::{Col, Mat};
use polytope::{Polytope, Tol};

/// Rows whose normal is below this norm are treated as zero (the one
/// threshold of the workspace for that, shared with `polytope`).
use polytope::tol::ZERO_ROW;

/// Whether `p` is the canonical empty polytope that [`pre`] and
/// [`Polytope::remove_redundant`] return for an empty set (no LP).
pub(crate) fn is_empty_rep(p: &Polytope) -> bool {
    *p == Polytope::empty(p.dim())
}

/// Builds $\{x : A x \le b\}$ from rows produced by an operation: zero rows
/// are dropped when $b_i \ge -$`tol.abs` and make the set empty otherwise. With
/// no row left the result is the whole space, represented by one far-away
/// row.
pub(crate) fn from_rows(a: Mat<f64>, b: Col<f64>, tol: Tol) -> Result<Polytope> {
    let n = a.ncols();
    let mut keep = Vec::with_capacity(a.nrows());
    for i in 0..a.nrows() {
        let norm = a.row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= ZERO_ROW {
            if b[i] < -tol.abs {
                return Ok(Polytope::empty(n));
            }
        } else {
            keep.push(i);
        }
    }
    if keep.is_empty() {
        let a = Mat::from_fn(1, n, |_, j| if j == 0 { 1.0 } else { 0.0 });
        return Ok(Polytope::new(a, Col::from_fn(1, |_| f64::MAX.sqrt()))?);
    }
    let a2 = Mat::from_fn(keep.len(), n, |i, j| a[(keep[i], j)]);
    let b2 = Col::from_fn(keep.len(), |i| b[keep[i]]);
    Ok(Polytope::new(a2, b2)?)
}

/// $\mathrm{Pre}(\Omega) = \{z : \exists u \in \mathcal U,\ A z + B u \in \Omega \ominus \mathcal W\}$,
/// with $\mathcal U = \mathbb R^m$ when `input` is `None` (the paper's
/// expanded state, whose inputs are bounded inside $\Omega$ itself).
///
/// The result has no redundant rows; an empty result is
/// [`Polytope::empty`]. For a closed loop ($m = 0$) it is the preimage
/// $A^{-1}(\Omega \ominus \mathcal W)$.
///
/// # Algorithm
/// $\Omega \ominus \mathcal W$ by support functions (paper Section VI-A), then
/// the lifted polytope
/// $\{(z, u) : H A z + H B u \le h - h_{\mathcal W}(H),\ G u \le g\}$
/// is projected onto $z$ by [`Polytope::project`] (the shadow projection,
/// whose cost follows the output's facets; Fourier–Motzkin as its fallback).
///
/// # Tolerance
/// `tol` is used for emptiness and redundancy decisions only; the set itself
/// is computed without slack.
///
/// # Errors
/// [`crate::Error::Polytope`] or [`crate::Error::Support`] if an LP or a
/// support evaluation fails.
///
/// # Panics
/// If `omega.dim() != sys.dim()`, if `input` is given for a system without
/// inputs, or if `input.dim() != sys.ninputs()`.
#[track_caller]
pub fn pre(sys: &System, omega: &Polytope, input: Option<&Polytope>, tol: Tol) -> Result<Polytope> {
    pre_with(sys, omega, input, tol, Projection::Auto)
}

/// [`pre`] with an explicit projection method
/// ([`Projection::FourierMotzkin`] is the reference path of tests and
/// benchmarks).
///
/// # Errors
/// Those of [`pre`].
///
/// # Panics
/// Those of [`pre`].
#[track_caller]
pub fn pre_with(
    sys: &System,
    omega: &Polytope,
    input: Option<&Polytope>,
    tol: Tol,
    proj: Projection,
) -> Result<Polytope> {
    let (n, m) = (sys.dim(), sys.ninputs());
    assert_eq!(omega.dim(), n, "pre: the set's dimension differs from the system's");
    if let Some(u) = input {
        assert!(m > 0, "pre: an input set was given for a system without inputs");
        assert_eq!(u.dim(), m, "pre: the input set's dimension differs from the system's");
    }
    // Emptiness of Ω ⊖ W, of U and of the lifted set needs no LP of its
    // own: the redundancy removal that ends every route decides it and
    // returns the canonical `Polytope::empty` (see `is_empty_rep`).
    let tight = omega.pontryagin_difference(sys.w())?;
    let ha = tight.a() * sys.a();
    if m == 0 {
        let p = from_rows(ha, tight.b().to_owned(), tol)?;
        return Ok(p.remove_redundant(tol)?);
    }
    if input.is_none()
        && let Some(mmat) = complement(sys.b())
    {
        return pre_unconstrained(sys, &tight, mmat, tol, proj);
    }
    lifted_pre(sys, &tight, input, tol, proj)
}

fn project(p: &Polytope, dims: &[usize], tol: Tol, proj: Projection) -> Result<Polytope> {
    Ok(match proj {
        Projection::Auto => p.project(dims, tol)?,
        Projection::FourierMotzkin => p.project_fm(dims, tol)?,
    })
}

/// An orthogonal `n × n` matrix whose first `n − m` rows span
/// `range(b)^⊥` and whose last `m` rows span `range(b)`, when `b` has full
/// column rank `m < n`.
pub(crate) fn complement(b: faer::MatRef<'_, f64>) -> Option<Mat<f64>> {
    let (n, m) = (b.nrows(), b.ncols());
    if m >= n {
        return None;
    }
    let scale = b.norm_max().max(f64::MIN_POSITIVE);
    let mut basis: Vec<Col<f64>> = Vec::with_capacity(n);
    let push = |v: Col<f64>, basis: &mut Vec<Col<f64>>| -> bool {
        let mut v = v;
        for _ in 0..2 {
            for q in basis.iter() {
                let d: f64 = q.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                v -= q * d;
            }
        }
        let nv = v.norm_l2();
        if nv > 1e-9 {
            basis.push(v / nv);
            true
        } else {
            false
        }
    };
    for j in 0..m {
        let c = Col::from_fn(n, |i| b[(i, j)] / scale);
        if !push(c, &mut basis) {
            return None; // rank-deficient B: use the lifted projection
        }
    }
    for i in 0..n {
        if basis.len() == n {
            break;
        }
        push(Col::from_fn(n, |k| if k == i { 1.0 } else { 0.0 }), &mut basis);
    }
    // Rows: first the complement N, then the basis of range(B).
    (basis.len() == n).then(|| Mat::from_fn(n, n, |r, c| basis[(r + m) % n][c]))
}

/// Pre with $\mathcal U = \mathbb R^m$ and $B$ of full column rank: with
/// $M = [N; Q]$ orthogonal, the rows of $N$ spanning $\mathrm{range}(B)^\perp$
/// and those of $Q$ spanning $\mathrm{range}(B)$, $A z + B u \in \Omega'$ for
/// some $u$ iff $N A z \in N\Omega'$, and $N\Omega'$ is the projection of
/// $M\Omega' = \{y : H M^\top y \le h'\}$ onto its first $n - m$
/// coordinates. This projects an $n$-dimensional polytope instead of the
/// $(n+m)$-dimensional lifted one.
fn pre_unconstrained(
    sys: &System,
    tight: &Polytope,
    mmat: Mat<f64>,
    tol: Tol,
    proj: Projection,
) -> Result<Polytope> {
    let (n, m) = (sys.dim(), sys.ninputs());
    let rotated = tight.preimage(mmat.transpose());
    let dims: Vec<usize> = (0..n - m).collect();
    let y = project(&rotated, &dims, tol, proj)?;
    if is_empty_rep(&y) {
        return Ok(Polytope::empty(n));
    }
    let map = mmat.subrows(0, n - m) * sys.a();
    let p = from_rows(y.a() * &map, y.b().to_owned(), tol)?;
    if proj == Projection::Auto && full_row_rank(map.as_ref()) {
        // z ↦ N A z is onto, so a row of {z : N A z ∈ Y} is redundant iff
        // the row of Y it comes from is, and Y is irredundant: no LP. (The
        // set contains the lines of ker(N A), on which the simplex of the
        // redundancy removal cannot start and clarabel would decide every
        // row.)
        return Ok(p);
    }
    Ok(p.remove_redundant(tol)?)
}

/// Whether the rows of `m` are linearly independent (Gram–Schmidt with a
/// relative threshold of 1e-9).
fn full_row_rank(m: faer::MatRef<'_, f64>) -> bool {
    let scale = m.norm_max();
    if scale == 0.0 || !scale.is_finite() {
        return false;
    }
    let mut basis: Vec<Col<f64>> = Vec::with_capacity(m.nrows());
    for i in 0..m.nrows() {
        let mut v = m.row(i).transpose().to_owned() / scale;
        for _ in 0..2 {
            for q in &basis {
                let d: f64 = q.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                v -= q * d;
            }
        }
        let nv = v.norm_l2();
        if nv <= 1e-9 {
            return false;
        }
        basis.push(v / nv);
    }
    true
}

/// Pre by projecting the lifted polytope in $(z, u)$.
fn lifted_pre(
    sys: &System,
    tight: &Polytope,
    input: Option<&Polytope>,
    tol: Tol,
    proj: Projection,
) -> Result<Polytope> {
    let (n, m) = (sys.dim(), sys.ninputs());
    let ha = tight.a() * sys.a();
    let hb = tight.a() * sys.b();
    let k = tight.nrows();
    let p_rows = input.map_or(0, Polytope::nrows);
    let lifted_a = Mat::from_fn(k + p_rows, n + m, |i, j| {
        if i < k {
            if j < n { ha[(i, j)] } else { hb[(i, j - n)] }
        } else if j < n {
            0.0
        } else {
            input.map_or(0.0, |u| u.a()[(i - k, j - n)])
        }
    });
    let lifted_b = Col::from_fn(k + p_rows, |i| {
        if i < k { tight.b()[i] } else { input.map_or(0.0, |u| u.b()[i - k]) }
    });
    let lifted = from_rows(lifted_a, lifted_b, tol)?;
    let dims: Vec<usize> = (0..n).collect();
    project(&lifted, &dims, tol, proj)
}

#[cfg(test)]
mod tests;
