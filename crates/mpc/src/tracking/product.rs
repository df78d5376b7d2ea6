//! The product terminal set for tracking, $\Omega = \mathcal C_\sigma \times
//! \Theta_\sigma$: a cheap alternative to the maximal set of
//! [`TrackingTerminalSet::build`], with as many rows as the mode's own
//! terminal set plus one per constraint.
//!
//! Write the constraint rows of $\Omega$ (module docs of [`super`]) as
//! $p_i^\top \Delta z + q_i^\top \theta \le b_i$ ($p_i$ from $\mathcal
//! Z_N$ and the mixed rows under $u = K\Delta z + u_s(\theta)$, $q_i$ their
//! values at the steady state). With $\sigma \in (0, 1)$:
//! - $\mathcal C_\sigma$ is the maximal RPI set of $\Delta z^+ = (\hat A +
//!   \hat BK)\Delta z + w$, $w \in L_N\hat F\widehat{\mathcal
//!   W}(\varepsilon, \varepsilon)$ (eq. 13), inside $\{p_i^\top\Delta z \le
//!   \sigma b_i\}$: the mode's LQR terminal set for the constraints scaled
//!   by σ;
//! - $\Theta_\sigma = \{\theta : q_i^\top\theta \le b_i -
//!   h_{\mathcal C_\sigma}(p_i)\}$, the steady states that leave room for
//!   all of $\mathcal C_\sigma$ around them.
//!
//! Then every $(\Delta z, \theta) \in \Omega$ meets every row ($p_i^\top
//! \Delta z \le h_{\mathcal C_\sigma}(p_i)$), and $\Omega$ is RPI for the
//! augmented loop, since $\mathcal C_\sigma$ is RPI for the $\Delta z$ part
//! and θ is held: what Theorem 1 asks of a terminal set for tracking. It
//! contains $(0, \theta)$ for every θ with $q_i^\top\theta \le (1 -
//! \sigma) b_i$, since $h_{\mathcal C_\sigma}(p_i) \le \sigma b_i$. It is
//! smaller than the maximal set (a deviation may not grow where the steady
//! state has room), and its recursion is the one of a mode's own terminal
//! set, on $n + m$ dimensions, with no marginally stable θ block.

use super::{
    SteadyStates, TrackingMethod, TrackingTerminalSet, augmented_loop, constraint_set, nonzero,
    recursion_error, terminal_loop,
};
use crate::error::{Error, Result};
use crate::mode::{ModeData, RmpcConfig};
use crate::terminal::recursion_options;
use faer::{Col, Mat};
use invariant::System;
use polytope::{LinearMap, Polytope};
use std::ops::ControlFlow;

impl TrackingTerminalSet {
    /// The product terminal set $\mathcal C_\sigma \times \Theta_\sigma$ of
    /// `mode` (module docs of [`crate::tracking`]'s `product`), from the
    /// recursion options of `cfg` as [`TrackingTerminalSet::build`].
    ///
    /// # Errors
    /// [`Error::BadTrackingParameter`] unless $0 < \sigma < 1$;
    /// [`Error::Shape`] when `steady` is not of the mode's plant;
    /// [`Error::EmptySet`] when $\mathcal C_\sigma$ is empty (σ too small
    /// for the disturbance); [`Error::TerminalNotConverged`]; those of the
    /// sets.
    pub fn product(
        mode: &ModeData,
        cfg: &RmpcConfig,
        steady: &SteadyStates,
        sigma: f64,
    ) -> Result<Self> {
        let start = std::time::Instant::now();
        if !(sigma > 0.0 && sigma < 1.0) {
            return Err(Error::BadTrackingParameter { what: "σ", value: sigma });
        }
        let e = mode.expanded();
        let nz = e.nz();
        super::check_basis(mode, steady)?;
        let nth = steady.dim();
        // The rows (p_i, q_i) ≤ b_i, without the λ rows (λ = 1 repeats the
        // θ parts with the full bound; they are implied).
        let rows = constraint_set(mode, steady, 1.0)?;
        let (a, b) = (rows.a(), rows.b());
        let part = |i: usize, cols: std::ops::Range<usize>| -> Vec<f64> {
            cols.map(|c| a[(i, c)]).collect()
        };
        let on_dz: Vec<usize> = (0..a.nrows()).filter(|&i| nonzero(&part(i, 0..nz))).collect();
        let x = Polytope::new(
            Mat::from_fn(on_dz.len(), nz, |i, c| a[(on_dz[i], c)]),
            Col::from_fn(on_dz.len(), |i| sigma * b[on_dz[i]]),
        )?;
        let a_k = terminal_loop(mode);
        let t = mode.tightening();
        let w = LinearMap::new(t.lf_n().to_owned(), t.w_hat(mode.eps(), mode.eps())?);
        let sys = System::autonomous(a_k.clone(), w)?;
        let opts = recursion_options(cfg.tol, cfg.terminal.rpi_max_iter, &cfg.terminal);
        let report = invariant::max_rpi(&sys, &x, &opts, |_| ControlFlow::Continue(()))
            .map_err(recursion_error)?;
        let c = report.set;
        let p = Mat::from_fn(nz, a.nrows(), |r, i| a[(i, r)]);
        let h_c = c.support_many_lp(p.as_ref())?;
        // Ω's rows: C_σ's on Δz, then Θ_σ's on θ (rows with no θ part are
        // implied: h_C(p_i) ≤ σ b_i ≤ b_i).
        let on_theta: Vec<usize> =
            (0..a.nrows()).filter(|&i| nonzero(&part(i, nz..nz + nth))).collect();
        let nc = c.nrows();
        let dim = nz + nth;
        let omega = Polytope::new(
            Mat::from_fn(nc + on_theta.len(), dim, |i, j| match (i < nc, j < nz) {
                (true, true) => c.a()[(i, j)],
                (true, false) | (false, true) => 0.0,
                (false, false) => a[(on_theta[i - nc], j)],
            }),
            Col::from_fn(nc + on_theta.len(), |i| {
                if i < nc { c.b()[i] } else { b[on_theta[i - nc]] - h_c[on_theta[i - nc]] }
            }),
        )?;
        let omega = omega.remove_redundant(cfg.tol)?;
        let closed_loop = augmented_loop(&a_k, nth);
        Ok(TrackingTerminalSet {
            set: omega,
            constraints: rows,
            closed_loop,
            basis: steady.basis().to_owned(),
            method: TrackingMethod::Product { sigma },
            iterations: report.iterations,
            verified: report.verdict.map(|v| v.worst_margin),
            elapsed: start.elapsed(),
        })
    }
}
