//! Batches of independent LPs over one polytope: support values in many
//! directions, with a cheap bounding-box test before any LP and rayon chunks.
//! Each chunk runs the certified warm-started dense simplex of
//! [`Polytope::support_points`] ([`LpEngine::Simplex`], the default) or
//! reuses one clarabel solver through `update_q` ([`LpEngine::Clarabel`],
//! the reference path kept for tests and benchmarks).

use crate::error::{Error, Result};
use crate::options::Parallelism;
use faer::{Col, ColRef, Mat, MatRef};
use polytope::lp::{LpEngine, LpSolver};
use polytope::{LpStatus, Polytope, Tol};
use rayon::prelude::*;

/// Smallest chunk of LPs handed to one rayon task.
const MIN_CHUNK: usize = 8;

/// Outcome of testing a candidate row $c^\top z \le d$ against a polytope $P$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RowTest {
    /// $h_P(c) \le d$ up to the tolerance: the row is redundant; the value is
    /// the violation $h_P(c) - d$ (`-∞` if only the cheap bound was used).
    Redundant(f64),
    /// $h_P(c) > d$ beyond the tolerance, by this much (`+∞` if $P$ is
    /// unbounded along $c$ or the LP could not decide).
    Violated(f64),
}

impl RowTest {
    pub(crate) fn violation(self) -> f64 {
        match self {
            RowTest::Redundant(v) | RowTest::Violated(v) => v,
        }
    }
}

/// Upper bounds of $h_P$ from a box that contains $P$.
#[derive(Debug, Clone)]
pub(crate) struct BoxBound {
    lo: Col<f64>,
    hi: Col<f64>,
}

impl BoxBound {
    pub(crate) fn of(p: &Polytope) -> Result<Self> {
        let h = p.bounding_box()?;
        Ok(BoxBound { lo: h.lo(), hi: h.hi() })
    }
    pub(crate) fn upper(&self, c: ColRef<'_, f64>) -> f64 {
        (0..c.nrows()).map(|j| (c[j] * self.lo[j]).max(c[j] * self.hi[j])).sum()
    }
}

/// Support values of $\{z : A z \le b\}$ in the columns of `dirs`.
/// `Err(Error::Lp { Infeasible })` if the polytope is empty; `+∞` entries for
/// unbounded directions; numerical failures come back as `NaN` entries for
/// the caller to treat conservatively.
pub(crate) fn supports(
    a: MatRef<'_, f64>,
    b: ColRef<'_, f64>,
    dirs: MatRef<'_, f64>,
    par: Parallelism,
) -> Result<Vec<f64>> {
    supports_with(a, b, dirs, par, LpEngine::default())
}

/// [`supports`] with an explicit LP engine.
pub(crate) fn supports_with(
    a: MatRef<'_, f64>,
    b: ColRef<'_, f64>,
    dirs: MatRef<'_, f64>,
    par: Parallelism,
    engine: LpEngine,
) -> Result<Vec<f64>> {
    let k = dirs.ncols();
    let poly = match engine {
        LpEngine::Simplex => Polytope::new(a.to_owned(), b.to_owned()).ok(),
        LpEngine::Clarabel => None,
    };
    let run = |range: std::ops::Range<usize>| -> Result<Vec<f64>> {
        if let Some(p) = &poly {
            let sub = dirs.subcols(range.start, range.len());
            match p.support_points(sub) {
                Ok((v, _)) => return Ok(v),
                Err(polytope::Error::Empty) => {
                    return Err(Error::Lp { status: LpStatus::Infeasible });
                }
                // Anything else: the clarabel loop below decides per LP.
                Err(_) => {}
            }
        }
        let mut lp = LpSolver::new(a, b);
        let mut out = Vec::with_capacity(range.len());
        for j in range {
            let c = Col::from_fn(dirs.nrows(), |i| -dirs[(i, j)]);
            let s = lp.minimize(c.as_ref());
            out.push(match s.status {
                LpStatus::Optimal => -s.value,
                LpStatus::Unbounded => f64::INFINITY,
                LpStatus::Infeasible => return Err(Error::Lp { status: LpStatus::Infeasible }),
                // `NumericalFailure` (or a status of a later `polytope`): no
                // reliable answer, which the callers report.
                _ => f64::NAN,
            });
        }
        Ok(out)
    };
    let threads = rayon::current_num_threads().max(1);
    if par == Parallelism::Sequential || threads == 1 || k < 2 * MIN_CHUNK {
        return run(0..k);
    }
    let chunk = k.div_ceil(threads).max(MIN_CHUNK);
    let ranges: Vec<_> = (0..k).step_by(chunk).map(|s| s..(s + chunk).min(k)).collect();
    let parts: Vec<Result<Vec<f64>>> = ranges.into_par_iter().map(run).collect();
    let mut out = Vec::with_capacity(k);
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

/// Tests each candidate row $c_j^\top z \le d_j$ (columns of `cands`, entries
/// of `rhs`) against $P$. Candidates whose box bound already satisfies the row
/// skip the LP.
///
/// # Errors
/// `Error::Lp { Infeasible }` if $P$ is empty.
#[cfg(test)]
pub(crate) fn test_rows(
    p: &Polytope,
    bound: Option<&BoxBound>,
    cands: MatRef<'_, f64>,
    rhs: &[f64],
    tol: Tol,
    par: Parallelism,
) -> Result<Vec<RowTest>> {
    test_rows_with(p, bound, cands, rhs, tol, par, LpEngine::default())
}

/// [`test_rows`] with an explicit LP engine.
pub(crate) fn test_rows_with(
    p: &Polytope,
    bound: Option<&BoxBound>,
    cands: MatRef<'_, f64>,
    rhs: &[f64],
    tol: Tol,
    par: Parallelism,
    engine: LpEngine,
) -> Result<Vec<RowTest>> {
    let k = cands.ncols();
    let mut out = vec![RowTest::Redundant(f64::NEG_INFINITY); k];
    let mut todo = Vec::new();
    for j in 0..k {
        match bound {
            Some(bb) if tol.le(bb.upper(cands.col(j)), rhs[j]) => {}
            _ => todo.push(j),
        }
    }
    if todo.is_empty() {
        return Ok(out);
    }
    let dirs = Mat::from_fn(cands.nrows(), todo.len(), |i, t| cands[(i, todo[t])]);
    let h = supports_with(p.a(), p.b(), dirs.as_ref(), par, engine)?;
    for (t, &j) in todo.iter().enumerate() {
        let v = h[t] - rhs[j];
        out[j] = if h[t].is_nan() {
            RowTest::Violated(f64::INFINITY)
        } else if tol.le(h[t], rhs[j]) {
            RowTest::Redundant(v)
        } else {
            RowTest::Violated(v)
        };
    }
    Ok(out)
}

/// Rows of `q` as columns (directions) and its right-hand side as a vector.
pub(crate) fn rows_of(q: &Polytope) -> (Mat<f64>, Vec<f64>) {
    (q.a().transpose().to_owned(), q.b().iter().copied().collect())
}

/// `p ∩ {rows j of q with keep[j]}`.
pub(crate) fn append_rows(p: &Polytope, q: &Polytope, keep: &[usize]) -> Result<Polytope> {
    let (m1, n) = (p.nrows(), p.dim());
    let a = Mat::from_fn(m1 + keep.len(), n, |i, j| {
        if i < m1 { p.a()[(i, j)] } else { q.a()[(keep[i - m1], j)] }
    });
    let b = Col::from_fn(m1 + keep.len(), |i| if i < m1 { p.b()[i] } else { q.b()[keep[i - m1]] });
    Ok(Polytope::new(a, b)?)
}

#[cfg(test)]
mod tests;
