//! Incremental backward reachability: $\mathrm{Pre}(\Omega_k)$ from
//! $\mathrm{Pre}(\Omega_{k-1})$ and what changed between the two iterates.
//!
//! This module owns the engine of the outside-in recursions
//! $\Omega_{k+1} = \mathcal X \cap \mathrm{Pre}(\Omega_k)$ (paper eq. 13, and
//! its margin variant for the certified stop): it keeps the "lifted" set
//! $L_k$ whose projection is $\mathrm{Pre}(\Omega_k)$, as a
//! [`polytope::ops::Shadow`] (facet graph and projection, updated by
//! insertion), and turns the new facets of $\mathrm{Pre}(\Omega_k)$ into the
//! rows inserted for $\Omega_{k+1}$.
//!
//! # Algorithm
//! With $\mathcal U = \mathbb R^m$ and $B$ of full column rank (the paper's
//! expanded state), an orthogonal $M = [N; Q]$ with $\mathrm{range}(Q^\top) =
//! \mathrm{range}(B)$ gives $\mathrm{Pre}(\Omega) = \{z : N A z \in Y\}$ with
//! $Y$ the projection of $L = M(\Omega \ominus \mathcal W)$ onto its first
//! $n - m$ coordinates. Otherwise $L = \{(z, u) : H(Az + Bu) \le h -
//! h_{\mathcal W}(H),\ G u \le g\}$ and $\mathrm{Pre}(\Omega) = \pi_z(L)$.
//!
//! Because $\Omega_{k+1} = \mathcal X \cap \mathrm{Pre}(\Omega_k) =
//! \Omega_k \cap \{\text{new facets of } \mathrm{Pre}(\Omega_k)\}$ and
//! $(\Omega \cap H) \ominus \mathcal W = (\Omega \ominus \mathcal W) \cap
//! (H \ominus \mathcal W)$, $L_{k+1}$ is $L_k$ with the new facets (shifted by
//! $h_{\mathcal W}$) inserted, and a facet of $\mathrm{Pre}(\Omega_{k+1})$
//! that is not a facet of $\mathrm{Pre}(\Omega_k)$ comes from a new edge of
//! $L$'s facet graph. When an insertion leaves $L$ unchanged,
//! $\mathrm{Pre}$ stops changing and $\Omega_{k+1} = \mathcal X \cap
//! \mathrm{Pre}(\Omega_k)$ is a fixed point: the maximal RCI set (for
//! $\mathcal W$ enlarged by the margin).
//!
//! A margin $\rho \ge 0$ shifts every row by $h_{\mathcal W}(a) + \rho$ (unit
//! rows): $\Omega \ominus (\mathcal W \oplus \rho\mathbb B)$ for the
//! Euclidean unit ball $\mathbb B$, the iteration of Rungger & Tabuada's
//! certified stop.

use crate::error::{Error, Result};
use crate::system::System;
use faer::{Col, Mat, MatRef};
use polytope::ops::Shadow;
use polytope::{Polytope, Tol};

/// How $L$ is formed and $\mathrm{Pre}$ read back.
enum Route {
    /// $L = M(\Omega \ominus \mathcal W)$; `na` $= N A$.
    Rotated { m: Mat<f64>, na: Mat<f64> },
    /// $L \subset \mathbb R^{n+m}$ over $(z, u)$.
    Lifted,
}

/// The engine (see the module documentation).
pub(crate) struct Backward<'a> {
    sys: &'a System,
    route: Route,
    shadow: Shadow,
    margin: f64,
    /// Rows of the next iterate that cut $L$ by at most this are not
    /// inserted (see [`Backward::step`]).
    pub skip: f64,
}

/// What one [`Backward::step`] did.
pub(crate) struct Step {
    /// The new facets of $\mathrm{Pre}$ as unit rows `[a | b]` in $z$.
    pub fresh: Mat<f64>,
    /// Rows that cut $L$ and became its facets.
    pub inserted: usize,
    /// Largest cut depth in $L$ of the rows handed in (a distance; the
    /// convergence residual), $-\infty$ for none.
    pub depth: f64,
}

/// Unit rows `[a | b]` (normalizing each row of `a` and its `b`), dropping
/// rows with a zero normal.
fn unit_rows(a: MatRef<'_, f64>, b: impl Fn(usize) -> f64) -> Mat<f64> {
    let (k, n) = (a.nrows(), a.ncols());
    let mut out: Vec<f64> = Vec::with_capacity(k * (n + 1));
    let mut m = 0;
    for i in 0..k {
        let nrm = (0..n).map(|j| a[(i, j)] * a[(i, j)]).sum::<f64>().sqrt();
        if nrm <= polytope::tol::ZERO_ROW || !nrm.is_finite() {
            continue;
        }
        out.extend((0..n).map(|j| a[(i, j)] / nrm));
        out.push(b(i) / nrm);
        m += 1;
    }
    Mat::from_fn(m, n + 1, |i, j| out[i * (n + 1) + j])
}

impl<'a> Backward<'a> {
    /// The engine for $\Omega_0 = $ `x` (irredundant, bounded) and the
    /// facets of $\mathrm{Pre}(\Omega_0)$ (all new) as unit rows in $z$.
    ///
    /// # Errors
    /// [`Error::EmptySet`]-like emptiness comes back as
    /// [`polytope::Error::Empty`] inside [`Error::Polytope`]; support and LP
    /// failures as their errors.
    pub(crate) fn new(
        sys: &'a System,
        x: &Polytope,
        input: Option<&Polytope>,
        margin: f64,
        tol: Tol,
    ) -> Result<(Self, Mat<f64>)> {
        let (n, m) = (sys.dim(), sys.ninputs());
        let route = match (input, crate::pre::complement(sys.b())) {
            (None, Some(mm)) => {
                let na = mm.subrows(0, n - m) * sys.a();
                Route::Rotated { m: mm, na }
            }
            _ => Route::Lifted,
        };
        let rows = unit_rows(x.a(), |i| x.b()[i]);
        let (la, lb) = lift(sys, &route, rows.as_ref(), margin)?;
        let (la, lb) = match (&route, input) {
            (Route::Lifted, Some(u)) => {
                let k = la.nrows();
                let pu = u.nrows();
                let a = Mat::from_fn(k + pu, n + m, |i, j| {
                    if i < k {
                        la[(i, j)]
                    } else if j < n {
                        0.0
                    } else {
                        u.a()[(i - k, j - n)]
                    }
                });
                let b = Col::from_fn(k + pu, |i| if i < k { lb[i] } else { u.b()[i - k] });
                (a, b)
            }
            _ => (la, lb),
        };
        let lifted = Polytope::new(la, lb)?;
        let keep = match route {
            Route::Rotated { .. } => n - m,
            Route::Lifted => n,
        };
        let shadow = Shadow::new(&lifted, keep, tol)?;
        let eng = Backward { sys, route, shadow, margin, skip: 0.0 };
        let y = eng.shadow.projection();
        let fresh = eng.pull_back(y.a(), |i| y.b()[i]);
        Ok((eng, fresh))
    }

    /// Unit rows in $z$ of the facets `a y ≤ b` of the projection.
    fn pull_back(&self, a: MatRef<'_, f64>, b: impl Fn(usize) -> f64) -> Mat<f64> {
        match &self.route {
            Route::Rotated { na, .. } => {
                let g = a * na;
                unit_rows(g.as_ref(), b)
            }
            Route::Lifted => unit_rows(a, b),
        }
    }

    /// Inserts the new rows of the next iterate (unit rows `[a | b]` in $z$)
    /// and returns the new facets of its $\mathrm{Pre}$.
    pub(crate) fn step(&mut self, rows: MatRef<'_, f64>) -> Result<Step> {
        if rows.nrows() == 0 {
            return Ok(Step {
                fresh: Mat::zeros(0, self.sys.dim() + 1),
                inserted: 0,
                depth: f64::NEG_INFINITY,
            });
        }
        let (la, lb) = lift(self.sys, &self.route, rows, self.margin)?;
        let ins = self.shadow.insert_deeper(la.as_ref(), lb.as_ref(), self.skip)?;
        let inserted = ins.lifted.ids.iter().filter(|i| i.is_some()).count();
        let depth = ins.lifted.depth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let nf = &ins.new_facets;
        let d = nf.ncols() - 1;
        let fresh = self.pull_back(nf.as_ref().subcols(0, d), |i| nf[(i, d)]);
        Ok(Step { fresh, inserted, depth })
    }

    /// The current $\mathrm{Pre}$ as a polytope in $z$ (every facet of the
    /// projection pulled back; a cylinder in the rotated route).
    pub(crate) fn pre_rows(&self) -> Mat<f64> {
        let y = self.shadow.projection();
        self.pull_back(y.a(), |i| y.b()[i])
    }
}

/// The rows of $L$ for unit rows `[a | b]` of $\Omega$: shifted by
/// $h_{\mathcal W}(a) + \rho$ and mapped into $L$'s coordinates.
fn lift(
    sys: &System,
    route: &Route,
    rows: MatRef<'_, f64>,
    margin: f64,
) -> Result<(Mat<f64>, Col<f64>)> {
    let n = sys.dim();
    let k = rows.nrows();
    let mut b = Col::zeros(k);
    for i in 0..k {
        let a = rows.row(i).subcols(0, n).transpose().to_owned();
        let h = sys.w().support(a.as_ref())?;
        if !h.is_finite() {
            return Err(Error::Unbounded { role: crate::error::Role::Disturbance });
        }
        b[i] = rows[(i, n)] - h - margin;
    }
    let a = rows.subcols(0, n);
    let la = match route {
        Route::Rotated { m, .. } => a * m.transpose(),
        Route::Lifted => {
            let m = sys.ninputs();
            let ha = a * sys.a();
            let hb = a * sys.b();
            Mat::from_fn(k, n + m, |i, j| if j < n { ha[(i, j)] } else { hb[(i, j - n)] })
        }
    };
    Ok((la, b))
}
