//! Problem (9) for tracking: the condensed QP of one mode pair with an
//! artificial steady state as extra decision variables (Limon, Alvarado,
//! Alamo and Camacho, *MPC for tracking piecewise constant references for
//! constrained linear systems*, Automatica 44(9), 2008), robust by the
//! paper's tightening (eq. 10, 12, 14).
//!
//! This module owns [`TrackingQp`]. Its variables are $V = (U, \theta)$:
//! the inputs $U$ of [`CondensedQp`] and the parameter $\theta \in \mathbb
//! R^{n_\theta}$ of a steady state $\bar z_s(\theta) = (x_s, u_s) = M\theta$
//! of the plant (a steady state of every delayed model, eq. 2 and 8, since
//! $u_{k-1} = u_k = u_s$ keeps $x_s$ steady for any delay). Against
//! problem (9) three things change:
//!
//! - **cost**: the stage cost penalizes the distance to the artificial
//!   steady state, $\sum_{j=0}^{N} \|\bar z_j - M\theta\|^2_{\tilde Q} +
//!   \|u_j - M_u\theta\|^2_R$ (+ the rate cost, in which θ cancels), plus
//!   the offset cost $\|M_x\theta - x_{\text{ref}}\|^2_T$: the reference
//!   enters the linear term only;
//! - **terminal constraint**: $(\bar z_{N+1} - M\theta, \theta) \in
//!   \Omega_f(\varepsilon_k, \varepsilon)$, the rows of a terminal set for
//!   tracking $\Omega$ on $(\Delta z, \theta)$ tightened as the rows of
//!   $\mathcal C$ are (eq. 12, 14), by the support values of their
//!   $\Delta z$ part;
//! - the **stage constraints** $\bar z_j \in \mathcal Z_j(\varepsilon_k,
//!   \varepsilon)$ and the mixed rows are those of [`CondensedQp`],
//!   unchanged (they do not involve θ).
//!
//! The constraints do not depend on $x_{\text{ref}}$, so a reference that
//! changes between steps never makes the next problem infeasible: the
//! shifted candidate of eq. (15) with θ kept and the terminal input
//! $K(\bar z_N - M\theta) + M_u\theta$ ([`TrackingQp::shifted_inputs`]) is
//! feasible whenever $\Omega$ is robust positively invariant for $\Delta
//! z^+ = (\hat A + \hat BK)\Delta z + L_N\hat F\hat w$, $\theta^+ =
//! \theta$ inside the constraints (Theorem 1's argument with $\Delta z$ for
//! $z$).
//!
//! # Design
//! Built on a [`CondensedQp`] of the same pair, whose prediction maps,
//! weights and rows it reuses; the rows are held dense, for the dense
//! [`dualqp::Problem`]. A building block: the controller does not use it
//! yet.

use crate::condensed::CondensedQp;
use crate::error::{Error, Result};
use crate::mode::{ModeData, RmpcConfig};
use faer::{Col, ColRef, Mat, MatRef};
use polytope::Polytope;

/// Rows whose coefficients on $V$ have a norm below this are not
/// normalized (the convention of [`CondensedQp`]).
const ZERO_ROW: f64 = 1e-13;

/// Problem (9) for tracking for one pair $(\delta_k, \delta)$ (see the
/// module docs): $\min \tfrac12 V^\top H V + f^\top V$ s.t. $GV \le h$ with
/// $f = F_z \bar z_0 + F_r x_{\text{ref}}$, $h = h_0 - \varepsilon_k h_g -
/// G_z \bar z_0$.
#[derive(Debug, Clone)]
pub struct TrackingQp {
    base: CondensedQp,
    ntheta: usize,
    /// $M$, $(n+m) \times n_\theta$.
    steady: Mat<f64>,
    hessian: Mat<f64>,
    /// The θ rows of $F_z$ ($n_\theta \times (n+m)$); the $U$ rows are the base's.
    f_theta: Mat<f64>,
    /// $F_r = -2 M_x^\top T$ ($n_\theta \times n$).
    f_ref: Mat<f64>,
    /// The base's stage rows (indices into its rows), then the mixed rows.
    kept: Vec<usize>,
    /// The number of terminal rows, and their $G_z$ rows, $h_0$, $h_g$.
    n_term: usize,
    term_gz: Mat<f64>,
    term_h0: Col<f64>,
    term_hg: Col<f64>,
    term_scale: Col<f64>,
    /// $G$ in full, rows: kept base rows, then terminal rows.
    g: Mat<f64>,
}

impl TrackingQp {
    /// Problem (9) for tracking of the pair (`first`, `mode`), the current
    /// and the candidate mode: the steady states $M\theta$ (`steady`, $(n+m)
    /// \times n_\theta$, columns $(x_s, u_s)$ with $x_s$ steady under $u_s$),
    /// the terminal set for tracking `omega` on $(\Delta z, \theta) \in
    /// \mathbb R^{n+m+n_\theta}$, and the offset weight `offset` $T$ ($n
    /// \times n$, positive semi-definite; the offset cost must make the
    /// Hessian's θ block positive definite together with the stage cost).
    ///
    /// # Errors
    /// [`Error::Shape`] for inputs of the wrong size; those of
    /// [`CondensedQp::build`] and of the tightening of the terminal rows
    /// ([`crate::Tightening::with_terminal`], [`crate::Tightening::g_for`]).
    pub fn build(
        first: &ModeData,
        mode: &ModeData,
        cfg: &RmpcConfig,
        steady: MatRef<'_, f64>,
        omega: &Polytope,
        offset: MatRef<'_, f64>,
    ) -> Result<Self> {
        let base = CondensedQp::build(first, mode, cfg)?;
        let (nx, nu, nz, n_h) = (base.nx(), base.nu(), base.nz(), base.horizon());
        let ntheta = steady.ncols();
        shape("steady states", nz, steady.nrows())?;
        shape("terminal set for tracking", nz + ntheta, omega.dim())?;
        shape("offset weight rows", nx, offset.nrows())?;
        shape("offset weight columns", nx, offset.ncols())?;
        let nvu = base.nvars();
        let phi = base.state_map();
        let gamma = base.prediction_map();
        let (q, r) = base.weights();
        let (hessian, f_theta, f_ref) =
            tracking_cost(&base, phi, steady, offset, (q, r), (nx, nu, nz, n_h, nvu));
        let rz = base.row_normals().nrows();
        let kept: Vec<usize> = (0..base.n_stage_rows()).chain(rz..base.nrows()).collect();
        let term = terminal_rows(first, mode, &base, phi, gamma, steady, omega)?;
        let nv = nvu + ntheta;
        let gb = base.constraint_matrix();
        let nk = kept.len();
        let g = Mat::from_fn(nk + term.g.nrows(), nv, |i, c| {
            if i < nk { if c < nvu { gb[(kept[i], c)] } else { 0.0 } } else { term.g[(i - nk, c)] }
        });
        Ok(TrackingQp {
            base,
            ntheta,
            steady: steady.to_owned(),
            hessian,
            f_theta,
            f_ref,
            kept,
            n_term: term.g.nrows(),
            term_gz: term.gz,
            term_h0: term.h0,
            term_hg: term.hg,
            term_scale: term.scale,
            g,
        })
    }

    /// The problem (9) of the pair this one extends.
    pub fn base(&self) -> &CondensedQp {
        &self.base
    }
    /// $n_\theta$.
    pub fn ntheta(&self) -> usize {
        self.ntheta
    }
    /// $M$.
    pub fn steady(&self) -> MatRef<'_, f64> {
        self.steady.as_ref()
    }
    /// The number of variables $m(N+1) + n_\theta$.
    pub fn nvars(&self) -> usize {
        self.hessian.nrows()
    }
    /// $H$, positive definite.
    pub fn hessian(&self) -> MatRef<'_, f64> {
        self.hessian.as_ref()
    }
    /// $G$, rows of unit norm (except rows that do not depend on $V$): the
    /// stage rows of the base problem, its mixed rows, then the terminal
    /// rows for tracking.
    pub fn constraint_matrix(&self) -> MatRef<'_, f64> {
        self.g.as_ref()
    }
    /// The number of terminal rows (the last rows of $G$).
    pub fn n_terminal_rows(&self) -> usize {
        self.n_term
    }
    /// The positive factor each row was divided by (the base's for its rows).
    pub fn row_scale(&self) -> Col<f64> {
        let s = self.base.row_scale();
        let nk = self.kept.len();
        Col::from_fn(nk + self.term_scale.nrows(), |i| {
            if i < nk { s[self.kept[i]] } else { self.term_scale[i - nk] }
        })
    }

    /// $f = F_z \bar z_0 + F_r x_{\text{ref}}$.
    ///
    /// # Panics
    /// If a vector has the wrong length.
    #[track_caller]
    pub fn linear_term(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        x_ref: ColRef<'_, f64>,
    ) -> Col<f64> {
        let fu = self.base.linear_term(x_hat, u_prev);
        let z0 = self.z0(x_hat, u_prev);
        let ft: Col<f64> = &self.f_theta * &z0 + &self.f_ref * x_ref;
        let nvu = self.base.nvars();
        Col::from_fn(self.nvars(), |i| if i < nvu { fu[i] } else { ft[i - nvu] })
    }

    /// $h = h_0 - \varepsilon_k h_g - G_z \bar z_0$ (no reference: the
    /// constraints do not depend on it).
    ///
    /// # Panics
    /// If a vector has the wrong length.
    #[track_caller]
    pub fn rhs(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>, eps_k: f64) -> Col<f64> {
        let hb = self.base.rhs(x_hat, u_prev, eps_k);
        let z0 = self.z0(x_hat, u_prev);
        let gz: Col<f64> = &self.term_gz * &z0;
        let nk = self.kept.len();
        Col::from_fn(nk + self.term_h0.nrows(), |i| {
            if i < nk {
                hb[self.kept[i]]
            } else {
                let t = i - nk;
                self.term_h0[t] - eps_k * self.term_hg[t] - gz[t]
            }
        })
    }

    /// The shifted candidate's variables (eq. 15) from a solution `v` at
    /// step $k$, for the mode `mode` of this pair's candidate: the inputs of
    /// the candidate of the base problem `shifted` ($u_{k+1+i|k+1}$,
    /// $i = 0..N-1$, as [`crate::shifted_candidate`] gives them; its last
    /// input is replaced) and its shifted terminal state `z_end`
    /// $= \bar z^\star_{N+1|k} + L_N\hat F\hat w_k$, with θ kept and the
    /// terminal input $K(\bar z_{\text{end}} - M\theta) + M_u\theta$.
    ///
    /// # Panics
    /// If a size is wrong.
    #[track_caller]
    pub fn shifted_inputs(
        &self,
        mode: &ModeData,
        v: ColRef<'_, f64>,
        shifted: MatRef<'_, f64>,
        z_end: ColRef<'_, f64>,
    ) -> Col<f64> {
        let (nu, n_h) = (self.base.nu(), self.base.horizon());
        let nvu = self.base.nvars();
        assert_eq!(v.nrows(), self.nvars(), "v has the wrong length");
        let theta = v.subrows(nvu, self.ntheta);
        let zs: Col<f64> = &self.steady * theta;
        let dz: Col<f64> = z_end - &zs;
        let k = mode.terminal_gain();
        let kdz: Col<f64> = k * &dz;
        let nz = self.base.nz();
        Col::from_fn(self.nvars(), |i| {
            if i < nu * n_h {
                shifted[(i % nu, i / nu)]
            } else if i < nvu {
                let c = i - nu * n_h;
                kdz[c] + zs[nz - nu + c]
            } else {
                theta[i - nvu]
            }
        })
    }
}

impl TrackingQp {
    /// $\bar z_0 = (\hat x_k, u_{k-1})$.
    fn z0(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>) -> Col<f64> {
        let z = self.base.z0_vec(x_hat, u_prev);
        Col::from_fn(z.len(), |i| z[i])
    }
}

fn shape(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found { Ok(()) } else { Err(Error::Shape { what, expected, found }) }
}

/// The Hessian on $V$ and the θ rows of the linear term (see the module
/// docs), sums over $j = 0..N$ with $E_j$ the rows of $U$ holding $u_j$:
/// - $H_{U\theta} = -2\sum_j (\Gamma_j^\top \tilde Q M + E_j^\top R M_u)$;
/// - $H_{\theta\theta} = 2\sum_j (M^\top \tilde Q M + M_u^\top R M_u) +
///   2M_x^\top T M_x$;
/// - $F_{\theta} = -2\sum_j M^\top\tilde Q\Phi_j$ and $F_r = -2M_x^\top T$.
fn tracking_cost(
    base: &CondensedQp,
    phi: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    t: MatRef<'_, f64>,
    (q, r): (MatRef<'_, f64>, MatRef<'_, f64>),
    (nx, nu, nz, n_h, nvu): (usize, usize, usize, usize, usize),
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let nth = m.ncols();
    let gamma = base.prediction_map();
    let mx = m.subrows(0, nx);
    let mu = m.subrows(nz - nu, nu);
    let qm: Mat<f64> = q * m;
    let rmu: Mat<f64> = r * mu;
    let mut h_ut = Mat::<f64>::zeros(nvu, nth);
    let mut f_theta = Mat::<f64>::zeros(nth, nz);
    for j in 0..=n_h {
        let gj = gamma.subrows(j * nz, nz);
        h_ut -= gj.transpose() * &qm * 2.0;
        for a in 0..nu {
            for c in 0..nth {
                h_ut[(j * nu + a, c)] -= 2.0 * rmu[(a, c)];
            }
        }
        f_theta -= qm.transpose() * phi.subrows(j * nz, nz) * 2.0;
    }
    let per_stage: Mat<f64> = m.transpose() * &qm + mu.transpose() * &rmu;
    let h_tt: Mat<f64> = per_stage * (2.0 * (n_h + 1) as f64) + mx.transpose() * t * mx * 2.0;
    let hb = base.hessian();
    let nv = nvu + nth;
    let hessian = Mat::from_fn(nv, nv, |i, c| match (i < nvu, c < nvu) {
        (true, true) => hb[(i, c)],
        (true, false) => h_ut[(i, c - nvu)],
        (false, true) => h_ut[(c, i - nvu)],
        (false, false) => 0.5 * (h_tt[(i - nvu, c - nvu)] + h_tt[(c - nvu, i - nvu)]),
    });
    let f_ref: Mat<f64> = mx.transpose() * t * -2.0;
    (hessian, f_theta, f_ref)
}

/// The terminal rows for tracking on $V$, normalized.
struct TerminalRows {
    g: Mat<f64>,
    gz: Mat<f64>,
    h0: Col<f64>,
    hg: Col<f64>,
    scale: Col<f64>,
}

/// Row $i$ of $\Omega$, $(a_\Delta, a_\theta) \le b$, on $V$: $a_\Delta^\top
/// \Gamma_{N+1} U + (a_\theta - M^\top a_\Delta)^\top\theta \le b -
/// a_\Delta^\top\Phi_{N+1}\bar z_0 - \|a_\Delta\|(c_f + \varepsilon d_f +
/// \varepsilon_k g_f)(a_\Delta / \|a_\Delta\|)$, the coefficients of eq. (12)
/// in the direction of $a_\Delta$ (support values are positively
/// homogeneous; a row on θ alone is not tightened).
fn terminal_rows(
    first: &ModeData,
    mode: &ModeData,
    base: &CondensedQp,
    phi: MatRef<'_, f64>,
    gamma: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
    omega: &Polytope,
) -> Result<TerminalRows> {
    let (nz, n_h, nvu) = (base.nz(), base.horizon(), base.nvars());
    let nth = m.ncols();
    let (a, b) = (omega.a(), omega.b());
    let nr = a.nrows();
    let norms: Vec<f64> =
        (0..nr).map(|i| (0..nz).map(|c| a[(i, c)] * a[(i, c)]).sum::<f64>().sqrt()).collect();
    let on_z: Vec<usize> = (0..nr).filter(|&i| norms[i] > ZERO_ROW).collect();
    let (mut cf, mut df, mut gf) = (vec![0.0; nr], vec![0.0; nr], vec![0.0; nr]);
    if !on_z.is_empty() {
        let dirs = Mat::from_fn(on_z.len(), nz, |i, c| a[(on_z[i], c)] / norms[on_z[i]]);
        let p = Polytope::new(dirs, Col::ones(on_z.len()))?;
        let t = mode.tightening().clone().with_terminal(&p)?;
        let tt =
            t.terminal().ok_or(Error::Shape { what: "terminal set", expected: 1, found: 0 })?;
        let g = if first.shape() == mode.shape() {
            tt.g().clone()
        } else {
            let ls: Vec<Mat<f64>> = (0..=n_h).map(|j| mode.l(j).to_owned()).collect();
            t.g_for(&ls, mode.expanded().f_hat.as_ref(), first.shape())?.1
        };
        for (k, &i) in on_z.iter().enumerate() {
            cf[i] = norms[i] * tt.c()[k];
            df[i] = norms[i] * tt.d()[k];
            gf[i] = norms[i] * g[k];
        }
    }
    let a_dz = a.subcols(0, nz);
    let g_n1 = gamma.subrows((n_h + 1) * nz, nz);
    let gu: Mat<f64> = a_dz * g_n1;
    let gt: Mat<f64> = a.subcols(nz, nth) - a_dz * m;
    let gz_raw: Mat<f64> = a_dz * phi.subrows((n_h + 1) * nz, nz);
    let eps = mode.eps();
    let mut scale = Col::<f64>::zeros(nr);
    for i in 0..nr {
        let s2: f64 = (0..nvu).map(|c| gu[(i, c)] * gu[(i, c)]).sum::<f64>()
            + (0..nth).map(|c| gt[(i, c)] * gt[(i, c)]).sum::<f64>();
        scale[i] = if s2.sqrt() > ZERO_ROW { s2.sqrt() } else { 1.0 };
    }
    Ok(TerminalRows {
        g: Mat::from_fn(nr, nvu + nth, |i, c| {
            (if c < nvu { gu[(i, c)] } else { gt[(i, c - nvu)] }) / scale[i]
        }),
        gz: Mat::from_fn(nr, nz, |i, c| gz_raw[(i, c)] / scale[i]),
        h0: Col::from_fn(nr, |i| (b[i] - cf[i] - eps * df[i]) / scale[i]),
        hg: Col::from_fn(nr, |i| gf[i] / scale[i]),
        scale,
    })
}
