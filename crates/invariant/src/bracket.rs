//! How far a certified inner set is from an outer bound of the maximal set.
//!
//! This module owns [`bracket()`], which computes a [`Bracket`]: for an
//! inner set $C$ (certified invariant, so $C \subseteq \mathcal C_\infty$)
//! and an outer set $O$ (an outside-in iterate, so $\mathcal C_\infty
//! \subseteq O$) it measures the gap that remains, three ways:
//!
//! - the **shrink factor** $\lambda^\star = \max\{\lambda : c + \lambda(O - c)
//!   \subseteq C\}$ with $c$ the Chebyshev centre of $C$: for each unit facet
//!   $a_i^\top z \le b_i$ of $C$,
//!   $\lambda_i = (b_i - a_i^\top c) / (h_O(a_i) - a_i^\top c)$ and
//!   $\lambda^\star = \min_i \lambda_i$ (one support LP per facet);
//! - the **shortfall** $\max_j\, h_O(p_j) - h_C(p_j)$ over the unit facets
//!   $p_j$ of $O$, a distance (one support LP per facet);
//! - the **volume ratio** $\mathrm{vol}(C) / \mathrm{vol}(O)$, by Monte Carlo:
//!   points drawn uniformly in $O$ (rejection from its bounding box, a
//!   seeded ChaCha8 stream, so the same sets give the same bytes) and the
//!   fraction in $C$, with a 95 % Wilson score interval.
//!
//! $\lambda^\star \ge 1$ and a zero shortfall say that $C = O$ up to the
//! tolerance: the maximal set is then known exactly.

use crate::error::{Error, Result, Role};
use crate::report::{Bracket, VolumeRatio};
use faer::Col;
use polytope::{Polytope, Tol};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Draws at most this many box points per requested sample before giving up
/// on rejection sampling (a polytope far thinner than its bounding box).
const MAX_DRAWS_PER_SAMPLE: usize = 100_000;

/// Measures the gap between `inner` ($C$) and `outer` ($O$), with `samples`
/// Monte Carlo points in $O$ drawn from the stream `seed`.
///
/// Membership in the volume estimate uses `tol` (a point within `tol` of
/// $C$'s facets counts as inside).
///
/// # Errors
/// [`Error::EmptyOperand`] when either set is empty, [`Error::Unbounded`]
/// when either is unbounded, [`Error::Sampling`] when fewer than `samples`
/// points of $O$ were found in `samples × 100 000` box draws; LP failures.
///
/// # Panics
/// When the two sets have different dimensions.
///
/// # Example
/// ```
/// use invariant::bracket;
/// use polytope::{Polytope, Tol};
/// use faer::col;
/// let outer = Polytope::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
/// let inner = Polytope::from_bounds(col![-0.5, -0.5].as_ref(), col![0.5, 0.5].as_ref()).unwrap();
/// let b = bracket(&inner, &outer, 4000, 7, Tol::DEFAULT).unwrap();
/// assert!((b.shrink - 0.5).abs() < 1e-9);
/// assert!((b.shortfall - 0.5).abs() < 1e-9);
/// assert!(b.volume.lo < 0.25 && 0.25 < b.volume.hi);
/// ```
pub fn bracket(
    inner: &Polytope,
    outer: &Polytope,
    samples: usize,
    seed: u64,
    tol: Tol,
) -> Result<Bracket> {
    assert_eq!(inner.dim(), outer.dim(), "bracket: the sets have different dimensions");
    let n = inner.dim();
    let centre = match inner.chebyshev_center() {
        Ok(ball) => ball.center,
        Err(polytope::Error::Empty) => return Err(Error::EmptyOperand { role: Role::Candidate }),
        Err(polytope::Error::Unbounded) => return Err(Error::Unbounded { role: Role::Candidate }),
        Err(e) => return Err(e.into()),
    };
    let supports = |p: &Polytope, dirs: faer::MatRef<'_, f64>, role: Role| -> Result<Vec<f64>> {
        let (h, _) = match p.support_points(dirs) {
            Err(polytope::Error::Empty) => return Err(Error::EmptyOperand { role }),
            r => r?,
        };
        if h.iter().any(|v| v.is_nan()) {
            return Err(Error::Lp { status: polytope::LpStatus::NumericalFailure });
        }
        if h.iter().any(|v| v.is_infinite()) {
            return Err(Error::Unbounded { role });
        }
        Ok(h)
    };
    // λ*: one support LP of O per facet of C.
    let h_outer = supports(outer, inner.a().transpose(), Role::Outer)?;
    let mut shrink = f64::INFINITY;
    for (i, &ho) in h_outer.iter().enumerate() {
        let ac: f64 = (0..n).map(|j| inner.a()[(i, j)] * centre[j]).sum();
        let room = inner.b()[i] - ac;
        let reach = ho - ac;
        if reach > 0.0 {
            shrink = shrink.min(room / reach);
        }
    }
    // Shortfall: one support LP of C per facet of O.
    let h_inner = supports(inner, outer.a().transpose(), Role::Candidate)?;
    let shortfall =
        (0..outer.nrows()).map(|j| outer.b()[j] - h_inner[j]).fold(f64::NEG_INFINITY, f64::max);
    let volume = volume_ratio(inner, outer, samples, seed, tol)?;
    Ok(Bracket { shrink, shortfall, volume })
}

/// The Monte Carlo volume ratio of [`bracket`].
fn volume_ratio(
    inner: &Polytope,
    outer: &Polytope,
    samples: usize,
    seed: u64,
    tol: Tol,
) -> Result<VolumeRatio> {
    let n = outer.dim();
    let bbox = match outer.bounding_box() {
        Ok(b) => b,
        Err(polytope::Error::Empty) => return Err(Error::EmptyOperand { role: Role::Outer }),
        Err(polytope::Error::Unbounded) => return Err(Error::Unbounded { role: Role::Outer }),
        Err(e) => return Err(e.into()),
    };
    let (lo, hi) = (bbox.lo(), bbox.hi());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut z = Col::<f64>::zeros(n);
    let (mut found, mut inside, mut draws) = (0usize, 0usize, 0usize);
    let cap = samples.saturating_mul(MAX_DRAWS_PER_SAMPLE);
    while found < samples {
        if draws >= cap {
            return Err(Error::Sampling { draws, found });
        }
        draws += 1;
        for j in 0..n {
            z[j] = if hi[j] > lo[j] { rng.random_range(lo[j]..=hi[j]) } else { lo[j] };
        }
        // Strict membership in O (no tolerance): uniform in O itself.
        if !outer.contains(z.as_ref(), Tol { abs: 0.0, rel: 0.0 }) {
            continue;
        }
        found += 1;
        if inner.contains(z.as_ref(), tol) {
            inside += 1;
        }
    }
    Ok(VolumeRatio::from_counts(inside, samples))
}

#[cfg(test)]
mod tests;
