//! The shifted candidate solution of the recursive-feasibility proof.
//!
//! This module owns [`shifted_candidate`], eq. (15) of the paper's appendix:
//! from a solution of $\mathbb P_{\delta,\varepsilon}$ at step $k$ and a
//! realization of $e_k$, $e_{k+1}$, $w_k$, it builds inputs that are feasible
//! for $\mathbb P_{\delta,\varepsilon}$ at step $k+1$ (Theorem 1). It is used
//! by the property tests and is available to callers as a fallback input
//! sequence.

use crate::condensed::MpcSolution;
use crate::error::{Error, Result};
use crate::mode::ModeData;
use crate::terminal::method::TerminalMethod;
use faer::{Col, ColRef, Mat};
use polytope::LpStatus;
use polytope::lp::minimize;

/// The candidate of eq. (15) for step $k+1$.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// $u_{k+1+j|k+1}$ in column $j$, $m \times (N+1)$.
    pub inputs: Mat<f64>,
    /// $\hat x_{k+1} = x_{k+1} - e_{k+1}$ (eq. 6).
    pub x_hat_next: Col<f64>,
    /// $u_k = u^\star_{k|k}$, the previous input at step $k+1$.
    pub u_prev_next: Col<f64>,
    /// $\hat w_k = w_k + A e_k - e_{k+1}$.
    pub w_hat: Col<f64>,
    /// The margin by which $\kappa$ met the terminal condition
    /// ($\ge -$tol when the terminal set behaves as RCI at this point).
    pub kappa_margin: f64,
}

/// Builds eq. (15): $u_{k+1+i|k+1} = u^\star_{k+1+i|k} + K_i L_i \hat F \hat
/// w_k$ for $i = 0..N-1$ and $u_{k+N+1|k+1} = \kappa(\bar z_{k+N+1|k+1})$
/// with $\bar z_{k+N+1|k+1} = \bar z^\star_{k+N+1|k} + L_N\hat F\hat w_k$.
///
/// # Algorithm
/// $\kappa(z) = K z$ when the terminal set is the LQR RPI set; otherwise
/// $\kappa(z)$ solves the LP $\min_{u,t} t$ s.t. $H_{\mathcal C}(\hat A z +
/// \hat B u) - t\mathbf 1 \le b_{\mathcal Z_f(\varepsilon, \varepsilon)}$,
/// $t \ge -1$, i.e. it asks for $\hat A z + \hat B u \in \mathcal
/// Z_f(\varepsilon, \varepsilon) = \mathcal C \ominus L_N\hat F\widehat{\mathcal W}(\varepsilon, \varepsilon)$
/// (eq. 13a), and reports $-t^\star$ as `kappa_margin`.
///
/// `sol` must come from a QP whose later mode is `mode` (any first mode).
///
/// # Errors
/// [`Error::Lp`] if the κ LP fails.
///
/// # Panics
/// If `sol` is not a solved solution of the right size, or the vectors have
/// the wrong length.
#[track_caller]
pub fn shifted_candidate(
    sol: &MpcSolution,
    mode: &ModeData,
    e_k: ColRef<'_, f64>,
    e_next: ColRef<'_, f64>,
    w_k: ColRef<'_, f64>,
) -> Result<Candidate> {
    let ex = mode.expanded();
    let n = ex.nx();
    let m = ex.nu();
    let nz = ex.nz();
    let n_h = mode.horizon();
    assert_eq!(sol.status, crate::QpStatus::Solved, "shifted_candidate needs a solved problem");
    assert_eq!(
        (sol.inputs.nrows(), sol.inputs.ncols()),
        (m, n_h + 1),
        "solution has the wrong input shape"
    );
    assert_eq!(
        (sol.states.nrows(), sol.states.ncols()),
        (nz, n_h + 2),
        "solution has the wrong state shape"
    );
    assert_eq!(e_k.nrows(), n, "e_k has the wrong length");
    assert_eq!(e_next.nrows(), n, "e_next has the wrong length");
    assert_eq!(w_k.nrows(), n, "w_k has the wrong length");
    let a = &mode.delayed().a;
    let w_hat: Col<f64> = w_k + a * e_k - e_next;
    let fw: Col<f64> = &ex.f_hat * &w_hat;
    let mut inputs = Mat::zeros(m, n_h + 1);
    for i in 0..n_h {
        let corr: Col<f64> = &mode.gains()[i] * (mode.l(i) * &fw);
        for r in 0..m {
            inputs[(r, i)] = sol.inputs[(r, i + 1)] + corr[r];
        }
    }
    let z_end: Col<f64> = sol.states.col(n_h + 1) + mode.l(n_h) * &fw;
    let t = mode.tightening();
    let cset = t.terminal().map(|t| t.invariant_set().clone()).ok_or(Error::Shape {
        what: "terminal set",
        expected: 1,
        found: 0,
    })?;
    let rhs = t.terminal_rhs(mode.eps(), mode.eps());
    let az: Col<f64> = &ex.a_hat * &z_end;
    let kappa_u: Col<f64>;
    let margin;
    if mode.terminal().method == TerminalMethod::MaxRpiLqr {
        kappa_u = mode.terminal_gain() * &z_end;
        let next: Col<f64> = &az + &ex.b_hat * &kappa_u;
        let hv: Col<f64> = cset.a() * &next;
        margin = (0..rhs.nrows()).map(|i| rhs[i] - hv[i]).fold(f64::INFINITY, f64::min);
    } else {
        let hb: Mat<f64> = cset.a() * &ex.b_hat;
        let haz: Col<f64> = cset.a() * &az;
        let r = cset.nrows();
        let lp_a = Mat::from_fn(r + 1, m + 1, |i, j| match (i < r, j < m) {
            (true, true) => hb[(i, j)],
            (true, false) => -1.0,
            (false, true) => 0.0,
            (false, false) => -1.0,
        });
        let lp_b = Col::from_fn(r + 1, |i| if i < r { rhs[i] - haz[i] } else { 1.0 });
        let c = Col::from_fn(m + 1, |j| if j == m { 1.0 } else { 0.0 });
        let lp = minimize(c.as_ref(), lp_a.as_ref(), lp_b.as_ref());
        if lp.status != LpStatus::Optimal {
            return Err(Error::Lp { status: lp.status });
        }
        kappa_u = lp.x.subrows(0, m).to_owned();
        margin = -lp.x[m];
    }
    for r in 0..m {
        inputs[(r, n_h)] = kappa_u[r];
    }
    let x_hat_next = Col::from_fn(n, |i| sol.states[(i, 1)] + w_hat[i]);
    Ok(Candidate {
        inputs,
        x_hat_next,
        u_prev_next: sol.first_input.clone(),
        w_hat,
        kappa_margin: margin,
    })
}
