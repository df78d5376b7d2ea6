//! Verifiers of robust invariance.
//!
//! This module owns [`verify_rpi`] and [`verify_feedback`] (exact, by support
//! functions, for a closed loop), [`verify_rci`] (exact, by LPs on an exactly
//! computed $\mathrm{Pre}(C)$), [`verify_rci_sampled`] (the previous
//! sampling check, kept as an independent necessary condition); their
//! [`Verdict`] is in [`crate::report`], their [`VerifyOptions`] in
//! [`crate::options`]. The property checked is eq. 13a of the paper:
//! $C \subseteq \mathrm{Pre}(C) = \{z : \exists u \in \mathcal U,\
//! A z + B u + w \in C\ \forall w \in \mathcal W\}$.
//!
//! # Exact RCI verification
//! $C \subseteq \mathrm{Pre}(C)$ is a containment of a polytope in a
//! projection, which has no single-LP test; [`verify_rci`] therefore
//! computes $\mathrm{Pre}(C)$ exactly (Fourier–Motzkin projection of the
//! lifted polytope $\{(z, u) : H(Az + Bu) \le h - h_{\mathcal W}(H),\
//! u \in \mathcal U\}$, [`crate::pre`]) and solves one LP per facet
//! $p_i^\top z \le q_i$ of it: $C \subseteq \mathrm{Pre}(C)$ iff
//! $h_C(p_i) \le q_i$ for all $i$. The margin
//! $\min_i (q_i - h_C(p_i))$ is, rows being unit vectors, the largest $r$
//! with $C \oplus r\mathbb B \subseteq \mathrm{Pre}(C)$ when positive, and
//! minus the largest distance by which $C$ sticks out of a facet of
//! $\mathrm{Pre}(C)$ when negative. A disproof is confirmed independently of
//! the projection: the maximizer $z^\star \in C$ of the violated facet gets
//! the LP $\min_{u \in \mathcal U} \max_j (H_j(Az^\star + Bu) - h'_j)$,
//! whose positive value shows that no input keeps $z^\star$'s successor in
//! $C$ for every disturbance. Vertex enumeration is never needed.

use crate::batch;
use crate::error::{Error, Result, Role};
use crate::options::{Parallelism, VerifyOptions};
use crate::pre::{is_empty_rep, pre};
use crate::report::{Verdict, Witness};
use crate::system::System;
use faer::{Col, Mat, MatRef};
use polytope::lp::LpSolver;
use polytope::{LpStatus, Polytope, Support, Tol};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

fn margin_ok(tol: Tol, margin: f64, scale: f64) -> bool {
    margin >= -tol.slack(scale)
}

/// Whether $A_{cl} C \oplus \mathcal W \subseteq C$, exactly.
///
/// # Algorithm
/// For each row $c_i^\top z \le d_i$ of $C$, the slack
/// $d_i - h_C(A_{cl}^\top c_i) - h_{\mathcal W}(c_i)$, with $h_C$ by LP (all
/// on one solver).
///
/// # Tolerance
/// Holds when every slack is at least `-tol.slack(d_i)`.
///
/// # Errors
/// [`Error::EmptyOperand`] if `c` is empty, [`Error::Unbounded`] if it is
/// unbounded along some $A_{cl}^\top c_i$; LP and support failures.
///
/// # Panics
/// If the dimensions of `a_cl`, `w` and `c` differ.
#[track_caller]
pub fn verify_rpi(
    a_cl: MatRef<'_, f64>,
    w: &(impl Support + ?Sized),
    c: &Polytope,
    tol: Tol,
) -> Result<Verdict> {
    let n = c.dim();
    assert!(a_cl.nrows() == n && a_cl.ncols() == n, "verify_rpi: A_cl must be n × n");
    assert_eq!(w.dim(), n, "verify_rpi: W has the wrong dimension");
    if c.is_empty(tol)? {
        return Err(Error::EmptyOperand { role: Role::Candidate });
    }
    let dirs = a_cl.transpose() * c.a().transpose();
    let hc = match batch::supports(c.a(), c.b(), dirs.as_ref(), Parallelism::Sequential) {
        Err(Error::Lp { status: LpStatus::Infeasible }) => {
            return Err(Error::EmptyOperand { role: Role::Candidate });
        }
        r => r?,
    };
    let hw = w.support_many(c.a().transpose())?;
    let mut worst = (f64::INFINITY, 0usize, true);
    for i in 0..c.nrows() {
        if hc[i].is_nan() {
            return Err(Error::Lp { status: LpStatus::NumericalFailure });
        }
        if hc[i] == f64::INFINITY {
            return Err(Error::Unbounded { role: Role::Candidate });
        }
        let slack = c.b()[i] - hc[i] - hw[i];
        let ok = margin_ok(tol, slack, c.b()[i]);
        if slack < worst.0 {
            worst = (slack, i, worst.2 && ok);
        } else {
            worst.2 &= ok;
        }
    }
    Ok(Verdict {
        holds: worst.2,
        worst_margin: worst.0,
        witness: Witness::Row { row: worst.1, input_row: false },
    })
}

/// Whether $C$ is RCI under the linear law $u = K z$: $(A + BK) C \oplus
/// \mathcal W \subseteq C$ and (if given) $K C \subseteq \mathcal U$,
/// exactly.
///
/// # Algorithm
/// [`verify_rpi`] on $A + BK$, plus the slacks $g_j - h_C(K^\top g_j)$ of the
/// input rows.
///
/// # Tolerance
/// As [`verify_rpi`].
///
/// # Errors
/// As [`verify_rpi`].
///
/// # Panics
/// On dimension mismatches.
#[track_caller]
pub fn verify_feedback(
    sys: &System,
    k: MatRef<'_, f64>,
    c: &Polytope,
    input: Option<&Polytope>,
    tol: Tol,
) -> Result<Verdict> {
    let cl = sys.closed_loop(k);
    let mut v = verify_rpi(cl.a(), cl.w(), c, tol)?;
    if let Some(u) = input {
        assert_eq!(
            u.dim(),
            sys.ninputs(),
            "verify_feedback: the input set has the wrong dimension"
        );
        let dirs = k.transpose() * u.a().transpose();
        let hc = batch::supports(c.a(), c.b(), dirs.as_ref(), Parallelism::Sequential)?;
        for j in 0..u.nrows() {
            if hc[j].is_nan() {
                return Err(Error::Lp { status: LpStatus::NumericalFailure });
            }
            let slack = u.b()[j] - hc[j];
            v.holds &= margin_ok(tol, slack, u.b()[j]);
            if slack < v.worst_margin {
                v.worst_margin = slack;
                v.witness = Witness::Row { row: j, input_row: true };
            }
        }
    }
    Ok(v)
}

/// The sampler's draws from a seeded ChaCha8 stream (the workspace's one
/// generator family): raw words, uniform numbers and Box–Muller normals.
struct Draws(ChaCha8Rng);

impl Draws {
    fn new(seed: u64) -> Self {
        Draws(ChaCha8Rng::seed_from_u64(seed))
    }
    fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Points of $C$ to check: maximizers of perturbed facet normals, of the
/// coordinate directions and of random directions (generically vertices),
/// plus random convex combinations of them.
fn sample_points(c: &Polytope, opts: &VerifyOptions) -> Result<Vec<Col<f64>>> {
    let n = c.dim();
    let mut rng = Draws::new(opts.seed);
    let mut dirs: Vec<Col<f64>> = Vec::new();
    for i in 0..c.nrows() {
        // A small random tilt makes the maximizer a vertex of facet i rather
        // than the centre of the face an interior-point solver would return.
        dirs.push(Col::from_fn(n, |j| c.a()[(i, j)] + 1e-3 * rng.normal()));
    }
    for j in 0..n {
        for s in [1.0, -1.0] {
            dirs.push(Col::from_fn(n, |k| if k == j { s } else { 0.0 } + 1e-3 * rng.normal()));
        }
    }
    for _ in 0..opts.directions {
        dirs.push(Col::from_fn(n, |_| rng.normal()));
    }
    let d = Mat::from_fn(n, dirs.len(), |i, j| dirs[j][i]);
    let mut lp = LpSolver::new(c.a(), c.b());
    let mut pts = Vec::with_capacity(dirs.len() + opts.combinations);
    for j in 0..d.ncols() {
        let obj = Col::from_fn(n, |i| -d[(i, j)]);
        let s = lp.minimize(obj.as_ref());
        match s.status {
            LpStatus::Optimal => pts.push(s.x),
            LpStatus::Infeasible => return Err(Error::EmptyOperand { role: Role::Candidate }),
            LpStatus::Unbounded => return Err(Error::Unbounded { role: Role::Candidate }),
            status => return Err(Error::Lp { status }),
        }
    }
    let base = pts.len();
    for _ in 0..opts.combinations {
        let picks = [0; 3].map(|_| (rng.next_u64() % base as u64) as usize);
        let wts = [0; 3].map(|_| rng.unit() + 1e-3);
        let sum: f64 = wts.iter().sum();
        pts.push(Col::from_fn(n, |i| {
            picks.iter().zip(wts.iter()).map(|(&p, &w)| w * pts[p][i]).sum::<f64>() / sum
        }));
    }
    Ok(pts)
}

/// The best slack $\max_{u \in \mathcal U} \min_i (h'_i - H_i(Az + Bu))$ of
/// one point, with the input that attains it.
fn point_margin(
    sys: &System,
    tight: &Polytope,
    input: Option<&Polytope>,
    z: &Col<f64>,
) -> Result<(f64, Option<Col<f64>>)> {
    let (n, m, k) = (sys.dim(), sys.ninputs(), tight.nrows());
    let az = sys.a() * z;
    let r =
        Col::from_fn(k, |i| tight.b()[i] - (0..n).map(|j| tight.a()[(i, j)] * az[j]).sum::<f64>());
    if m == 0 {
        let slack = r.iter().copied().fold(f64::INFINITY, f64::min);
        return Ok((slack, None));
    }
    // min t  s.t.  H B u − t·1 ≤ r,  G u ≤ g;  slack = −t.
    let hb = tight.a() * sys.b();
    let p = input.map_or(0, Polytope::nrows);
    let a = Mat::from_fn(k + p, m + 1, |i, j| {
        if i < k {
            if j < m { hb[(i, j)] } else { -1.0 }
        } else if j < m {
            input.map_or(0.0, |u| u.a()[(i - k, j)])
        } else {
            0.0
        }
    });
    let b = Col::from_fn(k + p, |i| if i < k { r[i] } else { input.map_or(0.0, |u| u.b()[i - k]) });
    let c = Col::from_fn(m + 1, |j| if j == m { 1.0 } else { 0.0 });
    let s = LpSolver::new(a.as_ref(), b.as_ref()).minimize(c.as_ref());
    match s.status {
        LpStatus::Optimal => Ok((-s.value, Some(Col::from_fn(m, |j| s.x[j])))),
        LpStatus::Unbounded => Ok((f64::INFINITY, None)),
        LpStatus::Infeasible => Err(Error::EmptyOperand { role: Role::Input }),
        status => Err(Error::Lp { status }),
    }
}

/// A sampled **necessary** condition for robust control invariance of `c`
/// (see [`verify_rci`] for the exact test): for the sampled $z \in C$ some
/// $u \in \mathcal U$ has $A z + B u \in C \ominus \mathcal W$.
///
/// # Algorithm
/// The property holds iff it holds at every vertex of $C$ (take the convex
/// combination of the vertices' inputs). The verifier samples extreme points
/// (maximizers over $C$ of tilted facet normals, tilted coordinate directions
/// and `opts.directions` random directions, seeded), adds
/// `opts.combinations` random convex combinations, and solves for each point
/// the LP $\min_{u, t} t$ s.t. $H(Az + Bu) - h' \le t\mathbf 1$, $u \in \mathcal U$,
/// where $C \ominus \mathcal W = \{y : H y \le h'\}$. It uses neither
/// [`crate::pre`] nor a projection. Sampling checks a necessary condition: a
/// vertex that no direction hits is not checked; `holds == false` is always a
/// genuine counterexample.
///
/// # Tolerance
/// Holds when every point's best slack is at least `-opts.tol.slack(s)`,
/// with `s` the largest |right-hand side| of `c`.
///
/// # Errors
/// [`Error::EmptyOperand`] for an empty `c` or input set, [`Error::Unbounded`]
/// for an unbounded `c`; LP and support failures.
///
/// # Panics
/// On dimension mismatches.
#[track_caller]
pub fn verify_rci_sampled(
    sys: &System,
    c: &Polytope,
    input: Option<&Polytope>,
    opts: &VerifyOptions,
) -> Result<Verdict> {
    check_rci_args(sys, c, input);
    if c.is_empty(opts.tol)? {
        return Err(Error::EmptyOperand { role: Role::Candidate });
    }
    let tight = c.pontryagin_difference(sys.w())?;
    let pts = sample_points(c, opts)?;
    let margins: Vec<Result<(f64, Option<Col<f64>>)>> = match opts.parallelism {
        Parallelism::Sequential => {
            pts.iter().map(|z| point_margin(sys, &tight, input, z)).collect()
        }
        Parallelism::Rayon | Parallelism::Auto => {
            pts.par_iter().map(|z| point_margin(sys, &tight, input, z)).collect()
        }
    };
    let mut worst: Option<(f64, usize, Option<Col<f64>>)> = None;
    for (i, r) in margins.into_iter().enumerate() {
        let (slack, u) = r?;
        if worst.as_ref().is_none_or(|w| slack < w.0) {
            worst = Some((slack, i, u));
        }
    }
    // `pts` is never empty: it holds at least the 2n coordinate maximizers.
    let Some((slack, i, u)) = worst else {
        return Err(Error::EmptyOperand { role: Role::Candidate });
    };
    Ok(Verdict {
        holds: margin_ok(opts.tol, slack, c.b().iter().fold(0.0f64, |m, v| m.max(v.abs()))),
        worst_margin: slack,
        witness: Witness::Point { point: pts[i].clone(), input: u },
    })
}

#[track_caller]
fn check_rci_args(sys: &System, c: &Polytope, input: Option<&Polytope>) {
    assert_eq!(c.dim(), sys.dim(), "verify_rci: the set's dimension differs from the system's");
    if let Some(u) = input {
        assert!(
            sys.ninputs() > 0,
            "verify_rci: an input set was given for a system without inputs"
        );
        assert_eq!(u.dim(), sys.ninputs(), "verify_rci: the input set has the wrong dimension");
    }
}

/// Whether `c` is robust control invariant for `sys` with inputs in `input`
/// ($\mathbb R^m$ when `None`): for every $z \in C$ some $u \in \mathcal U$
/// has $A z + B u + w \in C$ for every $w \in \mathcal W$ (paper eq. 13a),
/// decided exactly.
///
/// # Algorithm
/// $C \subseteq \mathrm{Pre}(C)$ is a containment in a projection, which
/// has no single-LP test, and checking every vertex of $C$ would need vertex
/// enumeration. Instead $\mathrm{Pre}(C)$ is computed exactly by
/// [`crate::pre`] (projection of the lifted polytope
/// $\{(z, u) : H(Az + Bu) \le h - h_{\mathcal W}(H),\ u \in \mathcal U\}$),
/// and $C \subseteq \mathrm{Pre}(C)$ iff $h_C(p_i) \le q_i$ for each of its
/// facets $p_i^\top z \le q_i$: one LP per facet over $C$ (certified dense
/// simplex, clarabel fallback). `holds == false` comes with
/// [`Witness::Point`]: a point $z^\star \in C$ and the best input for it,
/// confirmed by an LP that does not use the projection. `holds == true`
/// comes with [`Witness::PreFacet`], the facet of $\mathrm{Pre}(C)$ closest
/// to $C$.
///
/// # Tolerance
/// [`Verdict::worst_margin`] is $\min_i (q_i - h_C(p_i))$ over the unit
/// facets $p_i^\top z \le q_i$ of $\mathrm{Pre}(C)$, a distance. The set
/// holds when every margin is at least `-opts.tol.slack(q_i)`. The computed
/// $\mathrm{Pre}(C)$ contains the exact one and exceeds it by at most
/// `opts.tol` along the normal of each row its redundancy removal dropped,
/// so `holds == true` proves
/// $C \oplus (\text{worst\_margin} - \text{tol})\,\mathbb B \subseteq \mathrm{Pre}(C)$
/// in that sense: with a positive margin above `tol`, $C$ is RCI with room
/// to spare; with a margin in $[-\text{tol}, \text{tol}]$, RCI up to `tol`
/// (the convergence criterion of [`crate::max_rci`]). A disproof needs a
/// margin below `-tol` **and** a witness whose own LP confirms it.
///
/// # Errors
/// [`Error::EmptyOperand`] for an empty `c` or input set, [`Error::Unbounded`]
/// for a `c` unbounded along a facet normal of $\mathrm{Pre}(C)$;
/// [`Error::VerifierDisagrees`] if a violated facet's maximizer passes the
/// point LP (the projection is then wrong); LP, projection and support
/// failures.
///
/// # Panics
/// On dimension mismatches.
#[track_caller]
pub fn verify_rci(
    sys: &System,
    c: &Polytope,
    input: Option<&Polytope>,
    opts: &VerifyOptions,
) -> Result<Verdict> {
    check_rci_args(sys, c, input);
    if c.is_empty(opts.tol)? {
        return Err(Error::EmptyOperand { role: Role::Candidate });
    }
    if let Some(u) = input
        && u.is_empty(opts.tol)?
    {
        return Err(Error::EmptyOperand { role: Role::Input });
    }
    let p = pre(sys, c, input, opts.tol)?;
    verify_against_pre(sys, c, &p, input, opts.tol)
}

/// The exact test of [`verify_rci`] with $\mathrm{Pre}(C)$ given (as
/// computed by [`crate::pre`]); [`crate::max_rci`] calls it on the
/// $\mathrm{Pre}$ of its final iterate.
pub(crate) fn verify_against_pre(
    sys: &System,
    c: &Polytope,
    pre_c: &Polytope,
    input: Option<&Polytope>,
    tol: Tol,
) -> Result<Verdict> {
    let tight = c.pontryagin_difference(sys.w())?;
    let scale = c.b().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Disproof at a point: confirmed by the point LP, which uses no projection.
    let disprove = |z: Col<f64>, margin: f64| -> Result<Verdict> {
        let (slack, u) = point_margin(sys, &tight, input, &z)?;
        if slack >= -1e-9 * (1.0 + scale) {
            return Err(Error::VerifierDisagrees { pre_margin: margin, point_margin: slack });
        }
        Ok(Verdict {
            holds: false,
            worst_margin: margin,
            witness: Witness::Point { point: z, input: u },
        })
    };
    if is_empty_rep(pre_c) {
        // No point has an admissible input: any point of C is a witness.
        let z = match c.chebyshev_center() {
            Ok(ball) => ball.center,
            Err(polytope::Error::Unbounded) => {
                return Err(Error::Unbounded { role: Role::Candidate });
            }
            Err(e) => return Err(e.into()),
        };
        return disprove(z, f64::NEG_INFINITY);
    }
    let dirs = pre_c.a().transpose();
    let (h, pts) = match c.support_points(dirs) {
        Err(polytope::Error::Empty) => return Err(Error::EmptyOperand { role: Role::Candidate }),
        r => r?,
    };
    let mut worst: Option<(f64, usize, bool)> = None;
    let mut holds = true;
    for i in 0..pre_c.nrows() {
        if h[i].is_nan() {
            return Err(Error::Lp { status: LpStatus::NumericalFailure });
        }
        if h[i] == f64::INFINITY {
            return Err(Error::Unbounded { role: Role::Candidate });
        }
        let q = pre_c.b()[i];
        let margin = q - h[i];
        let ok = margin_ok(tol, margin, q);
        holds &= ok;
        if worst.is_none_or(|w| margin < w.0) {
            worst = Some((margin, i, ok));
        }
    }
    let Some((margin, i, _)) = worst else {
        return Err(Error::EmptyOperand { role: Role::Candidate });
    };
    let Some(point) = pts[i].clone() else {
        return Err(Error::Unbounded { role: Role::Candidate });
    };
    if !holds {
        return disprove(point, margin);
    }
    Ok(Verdict {
        holds: true,
        worst_margin: margin,
        witness: Witness::PreFacet {
            normal: pre_c.a().row(i).transpose().to_owned(),
            rhs: pre_c.b()[i],
            point,
        },
    })
}

#[cfg(test)]
mod tests;
