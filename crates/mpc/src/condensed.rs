//! The condensed QP of one mode pair (δ_k, δ).
//!
//! This module owns [`CondensedQp`]: problem (9) with the states eliminated,
//! so that the only variables are $U = (u_{k|k}, …, u_{k+N|k}) \in
//! \mathbb R^{m(N+1)}$, and [`MpcSolution`]. With $\bar z_0 = (\hat x_k,
//! u_{k-1})$, eq. (9b)–(9c) give $\bar z_j = \Phi_j \bar z_0 + \Gamma_j U$
//! where $\Phi_1 = \hat A(\delta_k)$, $\Gamma_1 = \hat B(\delta_k) E_0$ and
//! $\Phi_{j+1} = \hat A(\delta)\Phi_j$,
//! $\Gamma_{j+1} = \hat A(\delta)\Gamma_j + \hat B(\delta) E_j$. The cost (9a) is $\tfrac12 U^\top H U + f^\top U +
//! \bar z_0^\top C \bar z_0$ with $f = F_z \bar z_0$; the constraints
//! $\bar z_j \in \mathcal Z_j(\varepsilon_k, \varepsilon)$, $j = 1..N$, and
//! $\bar z_{N+1} \in \mathcal Z_f(\varepsilon_k, \varepsilon)$ (eq. 9f–g, 14)
//! are $G U \le h_0 - \varepsilon_k h_g - G_z \bar z_0$. Everything but the
//! two affine maps is built once, offline.

use crate::error::{Error, Result};
use crate::mode::{ModeData, RmpcConfig};
use crate::qp::{QpSolver, QpStatus};
use faer::{Col, ColMut, ColRef, Mat, MatRef};
use std::time::Duration;

mod infeasibility;
mod offline;
mod rows;
pub(crate) use offline::rate_hessian;
mod online;
pub use infeasibility::Infeasibility;
pub use online::{AffineMaps, QpOutcome, QpWorkspace};

/// Problem (9) for one pair $(\delta_k, \delta)$ in condensed form.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CondensedQp {
    nx: usize,
    nu: usize,
    nz: usize,
    horizon: usize,
    eps: f64,
    eps_k: f64,
    #[serde(with = "polytope::serde_faer::mat")]
    hessian: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    f_z: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    c_z: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    g_z: Mat<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    h0: Col<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    hg: Col<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    row_scale: Col<f64>,
    row_stage: Vec<usize>,
    #[serde(with = "polytope::serde_faer::mat")]
    row_normal: Mat<f64>,
    /// Normals of the mixed rows on $(\bar z_j, u_j)$, stage-major, after `row_normal`'s.
    #[serde(with = "polytope::serde_faer::mat")]
    mixed_normal: Mat<f64>,
    n_stage_rows: usize,
    #[serde(with = "polytope::serde_faer::mat")]
    phi: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    gamma: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    z_rows: Mat<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    z_b: Col<f64>,
    #[serde(with = "polytope::serde_faer::col")]
    z_g0: Col<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    a_first: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    b_first: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    a_mode: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    b_mode: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    q_tilde: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    r: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    rate: Mat<f64>,
    tol: polytope::Tol,
}

/// The solution of problem (9) at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcSolution {
    /// How the solve ended. The other fields are meaningful only for
    /// [`QpStatus::Solved`]; otherwise they are zero and `cost` is `+∞`.
    pub status: QpStatus,
    /// $u_{k|k}^\star$.
    pub first_input: Col<f64>,
    /// $u_{k+j|k}^\star$ in column $j$, $m \times (N+1)$.
    pub inputs: Mat<f64>,
    /// The nominal $\bar z_{k+j|k}$ in column $j$, $(n+m) \times (N+2)$.
    pub states: Mat<f64>,
    /// $J^\star$ of eq. (9a), including the constant $\hat x_k^\top Q \hat x_k$.
    pub cost: f64,
    /// Wall time of the QP solve.
    pub elapsed: Duration,
}

#[inline]
fn matvec_into(m: MatRef<'_, f64>, x: &[f64], out: &mut ColMut<'_, f64>) {
    for i in 0..m.nrows() {
        out[i] = 0.0;
    }
    for j in 0..m.ncols() {
        let xj = x[j];
        if xj != 0.0 {
            for i in 0..m.nrows() {
                out[i] += m[(i, j)] * xj;
            }
        }
    }
}

impl CondensedQp {
    /// Builds the QP for the pair `(first, mode)`: the first prediction step
    /// uses the model of `first` ($\delta_k$), every later step the model of
    /// `mode` (δ), whose tightening and terminal set give the constraints.
    ///
    /// # Algorithm
    /// The recursion for $\Phi_j, \Gamma_j$ in the module docs; $H = 2(\sum_{j=1}^N
    /// \Gamma_j^\top \tilde Q \Gamma_j + I_{N+1} \otimes R)$ with $\tilde Q =
    /// \hat F Q \hat F^\top$; every constraint row is scaled so that its
    /// coefficients on $U$ have unit norm. No row is removed (none is proven
    /// redundant).
    ///
    /// # Errors
    /// [`Error::Shape`] if the modes or the configuration disagree in size.
    pub fn build(first: &ModeData, mode: &ModeData, cfg: &RmpcConfig) -> Result<Self> {
        Self::build_with_first_shape(first.expanded(), (first.eps(), first.shape()), mode, cfg)
    }

    /// [`CondensedQp::build`] from the first step's expanded model
    /// $(\hat A(\delta_k), \hat B(\delta_k))$ and error bound $\varepsilon_k$
    /// alone: the current mode need not have offline data of its own (e.g. an
    /// initial mode whose own sets are empty, which is still the mode of the
    /// first estimate).
    ///
    /// # Errors
    /// As [`CondensedQp::build`].
    pub fn build_with_first_model(
        ek: &crate::ExpandedLti,
        eps_k: f64,
        mode: &ModeData,
        cfg: &RmpcConfig,
    ) -> Result<Self> {
        Self::build_with_first_shape(ek, (eps_k, mode.shape()), mode, cfg)
    }

    /// [`CondensedQp::build_with_first_model`] for a current mode whose
    /// error set is $\varepsilon_k\bar{\mathcal E}_k$, `(eps_k, shape_k)`:
    /// the coefficients $h_g$ of $\varepsilon_k$ and those of the initial
    /// check $\mathcal Z_0(\varepsilon_k, \varepsilon)$ are support values
    /// of $\bar{\mathcal E}_k$ ([`crate::Tightening::g_for`]); the online
    /// path still multiplies them by the scalar $\varepsilon_k$. A shape
    /// equal to the candidate mode's uses its stored coefficients (bit for
    /// bit [`CondensedQp::build_with_first_model`]).
    ///
    /// # Errors
    /// As [`CondensedQp::build`]; those of [`crate::Tightening::g_for`].
    pub fn build_with_first_shape(
        ek: &crate::ExpandedLti,
        (eps_k, shape_k): (f64, &crate::ErrorShape),
        mode: &ModeData,
        cfg: &RmpcConfig,
    ) -> Result<Self> {
        let ex = mode.expanded();
        let nz = ex.nz();
        let nx = ex.nx();
        let nu = ex.nu();
        if ek.nz() != nz || ek.nu() != nu {
            return Err(Error::Shape {
                what: "first mode state dimension",
                expected: nz,
                found: ek.nz(),
            });
        }
        if cfg.q.nrows() != nx {
            return Err(Error::Shape {
                what: "stage cost Q rows",
                expected: nx,
                found: cfg.q.nrows(),
            });
        }
        if cfg.r.nrows() != nu {
            return Err(Error::Shape {
                what: "stage cost R rows",
                expected: nu,
                found: cfg.r.nrows(),
            });
        }
        let n_h = mode.horizon();
        // Φ_j, Γ_j stacked for j = 0..N+1.
        let (phi, gamma) = offline::prediction_maps(ek, ex, n_h);
        let f_hat = &ex.f_hat;
        let q_tilde = f_hat * &cfg.q * f_hat.transpose();
        let (mut hessian, mut f_z, mut c_z) =
            offline::condensed_cost(&phi, &gamma, &q_tilde, &cfg.r, nz, nu, n_h);
        if cfg.rate.nrows() != nu || cfg.rate.ncols() != nu {
            return Err(Error::Shape {
                what: "rate weight rows and columns",
                expected: nu,
                found: cfg.rate.nrows().max(cfg.rate.ncols()),
            });
        }
        offline::add_rate_cost((&mut hessian, &mut f_z, &mut c_z), &cfg.rate, nx, nu, n_h);
        // Constraint rows.
        let t = mode.tightening();
        let eps = mode.eps();
        let z = t.constraints();
        let own_g = if shape_k == mode.shape() {
            None
        } else {
            let ls: Vec<Mat<f64>> = (0..=n_h).map(|j| mode.l(j).to_owned()).collect();
            Some(t.g_for(&ls, ex.f_hat.as_ref(), shape_k)?)
        };
        let mut rows = offline::constraint_rows(t, nz, n_h, eps, own_g.as_ref())?;
        let (g_z, row_scale) = offline::scale_rows(&mut rows, &phi, &gamma, nz);
        let mixed_g = if shape_k == mode.shape() { None } else { Some(mode.mixed_g_for(shape_k)?) };
        let mixed =
            offline::mixed_rows(mode.mixed(), n_h, eps, mixed_g.as_ref(), (&phi, &gamma, nx));
        let offline::ConstraintRows { row_normal, mut row_stage, h0, hg } = rows;
        let (g_z, row_scale, h0, hg) = offline::append_mixed(&mixed, (g_z, row_scale, h0, hg));
        row_stage.extend_from_slice(&mixed.stage);
        let mixed_normal = mixed.normal;
        Ok(CondensedQp {
            nx,
            nu,
            nz,
            horizon: n_h,
            eps,
            eps_k,
            hessian,
            f_z,
            c_z,
            g_z,
            h0,
            hg,
            row_scale,
            row_stage,
            row_normal,
            mixed_normal,
            n_stage_rows: z.nrows() * n_h,
            phi,
            gamma,
            z_rows: z.a().to_owned(),
            z_b: z.b().to_owned(),
            z_g0: own_g.as_ref().map_or_else(|| t.g(0).clone(), |(g, _)| g[0].clone()),
            a_first: ek.a_hat.clone(),
            b_first: ek.b_hat.clone(),
            a_mode: ex.a_hat.clone(),
            b_mode: ex.b_hat.clone(),
            q_tilde,
            r: cfg.r.clone(),
            rate: cfg.rate.clone(),
            tol: mode.tol(),
        })
    }

    /// Checks that every matrix and vector of deserialized data has the
    /// shape the online step indexes it with, so that a problem read from
    /// a file cannot make a step index out of bounds.
    ///
    /// # Errors
    /// [`Error::Shape`] naming the first inconsistent part.
    pub fn check_shapes(&self) -> Result<()> {
        let (nx, nu, nz, n_h) = (self.nx, self.nu, self.nz, self.horizon);
        let nv = nu.saturating_mul(n_h.saturating_add(1));
        let m = self.h0.nrows();
        let rz = self.z_rows.nrows();
        let stacked = nz.saturating_mul(n_h.saturating_add(2));
        let checks: [(&'static str, usize, usize); 32] = [
            ("n + m", nz, nx.saturating_add(nu)),
            ("Hessian rows", self.hessian.nrows(), nv),
            ("Hessian columns", self.hessian.ncols(), nv),
            ("F_z rows", self.f_z.nrows(), nv),
            ("F_z columns", self.f_z.ncols(), nz),
            ("C_z rows", self.c_z.nrows(), nz),
            ("C_z columns", self.c_z.ncols(), nz),
            ("G_z rows", self.g_z.nrows(), m),
            ("G_z columns", self.g_z.ncols(), nz),
            ("h0 rows", self.h0.nrows(), m),
            ("hg rows", self.hg.nrows(), m),
            ("row scale rows", self.row_scale.nrows(), m),
            ("row stages", self.row_stage.len(), m),
            ("row normals rows", self.row_normal.nrows() + self.mixed_normal.nrows(), m),
            ("row normals columns", self.row_normal.ncols(), nz),
            ("stage rows", self.n_stage_rows.min(m), self.n_stage_rows),
            ("Φ rows", self.phi.nrows(), stacked),
            ("Φ columns", self.phi.ncols(), nz),
            ("Γ rows", self.gamma.nrows(), stacked),
            ("Γ columns", self.gamma.ncols(), nv),
            ("Z columns", self.z_rows.ncols(), nz),
            ("Z b rows", self.z_b.nrows(), rz),
            ("Z g0 rows", self.z_g0.nrows(), rz),
            (
                "first Â rows",
                self.a_first.nrows().saturating_mul(self.a_first.ncols()),
                nz.saturating_mul(nz),
            ),
            (
                "first B̂ rows",
                self.b_first.nrows().saturating_mul(self.b_first.ncols()),
                nz.saturating_mul(nu),
            ),
            (
                "Â rows",
                self.a_mode.nrows().saturating_mul(self.a_mode.ncols()),
                nz.saturating_mul(nz),
            ),
            (
                "B̂ rows",
                self.b_mode.nrows().saturating_mul(self.b_mode.ncols()),
                nz.saturating_mul(nu),
            ),
            ("Q̃ rows", self.q_tilde.nrows(), nz),
            ("Q̃ columns", self.q_tilde.ncols(), nz),
            ("R rows", self.r.nrows().saturating_mul(self.r.ncols()), nu.saturating_mul(nu)),
            (
                "rate weight rows",
                self.rate.nrows().saturating_mul(self.rate.ncols()),
                nu.saturating_mul(nu),
            ),
            ("first B̂ columns", self.b_first.ncols().min(nu), self.b_first.ncols()),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(Error::Shape { what, expected, found });
            }
        }
        let rzc = self.row_normal.nrows().min(m);
        if let Some(&s) =
            self.row_stage[..rzc].iter().find(|&&s| s == 0 || s > n_h.saturating_add(1))
        {
            return Err(Error::Shape {
                what: "row stage (1..=N+1)",
                expected: n_h.saturating_add(1),
                found: s,
            });
        }
        if let Some(&s) = self.row_stage[rzc..].iter().find(|&&s| s > n_h) {
            return Err(Error::Shape { what: "mixed-row stage (0..=N)", expected: n_h, found: s });
        }
        if self.mixed_normal.nrows() > 0 && self.mixed_normal.ncols() != nz.saturating_add(nu) {
            return Err(Error::Shape {
                what: "mixed-row normal columns",
                expected: nz.saturating_add(nu),
                found: self.mixed_normal.ncols(),
            });
        }
        Ok(())
    }

    /// $H$ ($m(N+1)$ square, positive definite).
    pub fn hessian(&self) -> MatRef<'_, f64> {
        self.hessian.as_ref()
    }

    /// The normals of the mixed rows on $(\bar z_j, u_j)$ of their stage
    /// $j$ ([`CondensedQp::row_stage`] of rows `row_normals().nrows()..`),
    /// unscaled (see [`crate::mixed`]).
    pub fn mixed_normals(&self) -> MatRef<'_, f64> {
        self.mixed_normal.as_ref()
    }

    /// Number of variables $m(N+1)$.
    pub fn nvars(&self) -> usize {
        self.hessian.nrows()
    }
    /// Number of constraint rows ($N$ times the rows of $\mathcal Z$, plus the rows of $\mathcal C$).
    pub fn nrows(&self) -> usize {
        self.row_stage.len()
    }
    /// Number of stage rows (the first rows; terminal rows follow).
    pub fn n_stage_rows(&self) -> usize {
        self.n_stage_rows
    }
    /// The horizon N.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// $n$.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// $m$.
    pub fn nu(&self) -> usize {
        self.nu
    }
    /// $n + m$.
    pub fn nz(&self) -> usize {
        self.nz
    }
    /// ε of the mode.
    pub fn eps(&self) -> f64 {
        self.eps
    }
    /// ε of the first mode (the usual $\varepsilon_k$; any value may be passed online).
    pub fn eps_first(&self) -> f64 {
        self.eps_k
    }
    /// The stage of each row: 1..N for $\mathcal Z_j$, N+1 for terminal rows,
    /// then 0..N for the mixed rows (`row_normals().nrows()..`).
    pub fn row_stage(&self) -> &[usize] {
        &self.row_stage
    }
    /// The unit normals (rows of $\mathcal Z$ or $\mathcal C$) on $\bar z_{\text{stage}}$ of the
    /// rows before the mixed rows ([`CondensedQp::mixed_normals`]).
    pub fn row_normals(&self) -> MatRef<'_, f64> {
        self.row_normal.as_ref()
    }
    /// The stacked prediction map $\Gamma = (\Gamma_0; …; \Gamma_{N+1})$,
    /// $(n+m)(N+2) \times m(N+1)$: $\bar z_j = \Phi_j \bar z_0 + \Gamma_j U$,
    /// and $\Gamma_j$ involves the inputs $0..j-1$ only.
    pub fn prediction_map(&self) -> MatRef<'_, f64> {
        self.gamma.as_ref()
    }

    /// The stacked $\Phi = (\Phi_0; …; \Phi_{N+1})$, $(n+m)(N+2) \times
    /// (n+m)$, of $\bar z_j = \Phi_j \bar z_0 + \Gamma_j U$.
    pub(crate) fn state_map(&self) -> MatRef<'_, f64> {
        self.phi.as_ref()
    }

    /// The heap memory of this QP's data, in bytes (its matrices and
    /// vectors; the solver's set-up is counted by [`crate::DualSetup::heap_bytes`]).
    pub fn heap_bytes(&self) -> usize {
        let mats = [
            &self.hessian,
            &self.f_z,
            &self.c_z,
            &self.g_z,
            &self.row_normal,
            &self.mixed_normal,
            &self.phi,
            &self.gamma,
            &self.z_rows,
            &self.a_first,
            &self.b_first,
            &self.a_mode,
            &self.b_mode,
            &self.q_tilde,
            &self.r,
            &self.rate,
        ];
        let cols = [&self.h0, &self.hg, &self.row_scale, &self.z_b, &self.z_g0];
        let f = std::mem::size_of::<f64>();
        mats.iter().map(|m| m.nrows() * m.ncols() * f).sum::<usize>()
            + cols.iter().map(|c| c.nrows() * f).sum::<usize>()
            + self.row_stage.len() * std::mem::size_of::<usize>()
    }

    /// The positive factor each row was divided by.
    pub fn row_scale(&self) -> ColRef<'_, f64> {
        self.row_scale.as_ref()
    }
    /// $(\hat A(\delta_k), \hat B(\delta_k))$ and $(\hat A(\delta), \hat B(\delta))$.
    pub fn models(&self) -> [(MatRef<'_, f64>, MatRef<'_, f64>); 2] {
        [
            (self.a_first.as_ref(), self.b_first.as_ref()),
            (self.a_mode.as_ref(), self.b_mode.as_ref()),
        ]
    }
    /// $\tilde Q = \hat F Q \hat F^\top$ and $R$.
    pub fn weights(&self) -> (MatRef<'_, f64>, MatRef<'_, f64>) {
        (self.q_tilde.as_ref(), self.r.as_ref())
    }
    /// The rate weight $R_\Delta$ of $\Delta u_j = u_j - u_{j-1}$ (all zeros
    /// for none; see [`RmpcConfig::rate`]).
    pub fn rate_weight(&self) -> MatRef<'_, f64> {
        self.rate.as_ref()
    }

    #[track_caller]
    fn z0(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>) -> [f64; 64] {
        assert_eq!(x_hat.nrows(), self.nx, "x_hat has the wrong length");
        assert_eq!(u_prev.nrows(), self.nu, "u_prev has the wrong length");
        assert!(self.nz <= 64, "state dimension above 64: use z0_vec");
        let mut z = [0.0; 64];
        for i in 0..self.nx {
            z[i] = x_hat[i];
        }
        for i in 0..self.nu {
            z[self.nx + i] = u_prev[i];
        }
        z
    }

    pub(crate) fn z0_vec(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>) -> Vec<f64> {
        if self.nz <= 64 {
            self.z0(x_hat, u_prev)[..self.nz].to_vec()
        } else {
            x_hat.iter().chain(u_prev.iter()).copied().collect()
        }
    }

    /// $f = F_z \bar z_0$ into `out`.
    ///
    /// # Panics
    /// On wrong lengths, or for $n + m > 64$ (use [`CondensedQp::linear_term`]).
    #[track_caller]
    pub fn linear_term_into(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        mut out: ColMut<'_, f64>,
    ) {
        assert_eq!(out.nrows(), self.nvars(), "linear term buffer has the wrong length");
        let z = self.z0(x_hat, u_prev);
        matvec_into(self.f_z.as_ref(), &z[..self.nz], &mut out);
    }

    /// $f = F_z \bar z_0$.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn linear_term(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>) -> Col<f64> {
        let z = self.z0_vec(x_hat, u_prev);
        let mut out = Col::zeros(self.nvars());
        matvec_into(self.f_z.as_ref(), &z, &mut out.as_mut());
        out
    }

    /// $h = h_0 - \varepsilon_k h_g - G_z \bar z_0$ into `out`.
    ///
    /// # Panics
    /// On wrong lengths, or for $n + m > 64$ (use [`CondensedQp::rhs`]).
    #[track_caller]
    pub fn rhs_into(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
        mut out: ColMut<'_, f64>,
    ) {
        assert_eq!(out.nrows(), self.nrows(), "rhs buffer has the wrong length");
        let z = self.z0(x_hat, u_prev);
        self.rhs_core(&z[..self.nz], eps_k, &mut out);
    }

    fn rhs_core(&self, z: &[f64], eps_k: f64, out: &mut ColMut<'_, f64>) {
        matvec_into(self.g_z.as_ref(), z, out);
        for i in 0..self.nrows() {
            out[i] = self.h0[i] - eps_k * self.hg[i] - out[i];
        }
    }

    /// $h = h_0 - \varepsilon_k h_g - G_z \bar z_0$.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn rhs(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>, eps_k: f64) -> Col<f64> {
        let z = self.z0_vec(x_hat, u_prev);
        let mut out = Col::zeros(self.nrows());
        self.rhs_core(&z, eps_k, &mut out.as_mut());
        out
    }

    /// The worst margin of $\bar z_{k|k} = (\hat x_k, u_{k-1})$ in
    /// $\mathcal Z_0(\varepsilon_k, \varepsilon) = \mathcal Z \ominus \hat F
    /// \mathcal E(\varepsilon_k)$ (eq. 10a, 9f at $j = 0$), and its row:
    /// $\min_i (b_i - \varepsilon_k g_{0,i} - h_i^\top \bar z_0)$. Negative
    /// means the initial state is outside.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn initial_margin(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
    ) -> (f64, usize) {
        let z = self.z0_vec(x_hat, u_prev);
        self.margin_at(ColRef::from_slice(&z), eps_k)
    }

    /// The initial-state check of [`CondensedQp::solve_into`] and
    /// [`CondensedQp::solve`]: $\bar z_{k|k} = (\hat x_k, u_{k-1}) \in
    /// \mathcal Z_0(\varepsilon_k, \varepsilon)$ up to the tolerance of the
    /// mode (a row may be violated by at most `tol.slack(b_i)`, round-off of
    /// an input that sits on its bound). `Ok` carries the smallest margin
    /// (negative within the tolerance is accepted), `Err` the
    /// [`QpStatus::InitialStateRejected`] a solve would return. Use this to
    /// decide exactly as the controller does, e.g. when exporting a QP.
    ///
    /// # Errors
    /// [`QpStatus::InitialStateRejected`] with the violated row and margin.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn initial_state_check(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
    ) -> std::result::Result<f64, QpStatus> {
        let worst = self.initial_margin(x_hat, u_prev, eps_k);
        self.accept_initial(worst).map(|()| worst.0)
    }

    /// The verdict on the worst (margin, row) of the initial state.
    pub(crate) fn accept_initial(
        &self,
        (margin, row): (f64, usize),
    ) -> std::result::Result<(), QpStatus> {
        if margin.is_nan() || margin < -self.tol.slack(self.z_b[row]) {
            Err(QpStatus::InitialStateRejected { row, margin })
        } else {
            Ok(())
        }
    }

    /// $\min_i (b_i - \varepsilon_k g_{0,i} - h_i^\top z)$ and its row.
    fn margin_at(&self, z: ColRef<'_, f64>, eps_k: f64) -> (f64, usize) {
        let mut worst = (f64::INFINITY, 0);
        for i in 0..self.z_rows.nrows() {
            let hz: f64 = (0..self.nz).map(|j| self.z_rows[(i, j)] * z[j]).sum();
            let m = self.z_b[i] - eps_k * self.z_g0[i] - hz;
            if m < worst.0 || m.is_nan() {
                worst = (m, i);
            }
        }
        worst
    }

    /// The nominal states $\bar z_j = \Phi_j \bar z_0 + \Gamma_j U$, $j = 0..N+1$, as columns.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn states(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> Mat<f64> {
        assert_eq!(u.nrows(), self.nvars(), "U has the wrong length");
        let z: Col<f64> =
            Col::from_fn(self.nz, |i| if i < self.nx { x_hat[i] } else { u_prev[i - self.nx] });
        let all: Col<f64> = &self.phi * &z + &self.gamma * u;
        Mat::from_fn(self.nz, self.horizon + 2, |i, j| all[j * self.nz + i])
    }

    /// $\tfrac12 U^\top H U + f^\top U + \bar z_0^\top C \bar z_0$, the cost (9a).
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn cost(&self, x_hat: ColRef<'_, f64>, u_prev: ColRef<'_, f64>, u: ColRef<'_, f64>) -> f64 {
        let z: Col<f64> =
            Col::from_fn(self.nz, |i| if i < self.nx { x_hat[i] } else { u_prev[i - self.nx] });
        let f = &self.f_z * &z;
        let hu = &self.hessian * u;
        let cz = &self.c_z * &z;
        0.5 * (u.transpose() * &hu) + f.transpose() * u + z.transpose() * &cz
    }

    /// Solves problem (9) for $(\hat x_k, u_{k-1}, \varepsilon_k)$.
    ///
    /// # Algorithm
    /// First the initial check $\bar z_{k|k} \in \mathcal Z_0(\varepsilon_k,
    /// \varepsilon)$ ([`CondensedQp::initial_margin`]); a violation beyond the
    /// tolerance returns [`QpStatus::InitialStateRejected`] without a QP.
    /// Then the QP is solved by [`CondensedQp::solve_into`] (through the
    /// backend's parametric path when it has one, else with $f$ and $h$
    /// formed), $h$ is formed and a solution reported solved but violating a
    /// row beyond the tolerance ([`CondensedQp::accepts_solution`]) is reported as
    /// [`QpStatus::NumericalFailure`]. This allocates the workspace and the
    /// solution; the online loop uses `solve_into` directly.
    ///
    /// # Panics
    /// On wrong lengths, or if `solver` returns a vector of the wrong length.
    #[track_caller]
    pub fn solve(
        &self,
        solver: &mut dyn QpSolver,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
    ) -> MpcSolution {
        let mut ws = QpWorkspace::new(self);
        let o = self.solve_into(solver, x_hat, u_prev, eps_k, &mut ws);
        if o.status != QpStatus::Solved {
            return self.failed(o.status, o.elapsed);
        }
        // Independent check of the returned point against the formed data
        // (backends with a parametric path never formed h).
        let h = self.rhs(x_hat, u_prev, eps_k);
        if !self.accepts_solution(ws.u.as_ref(), h.as_ref()) {
            return self.failed(QpStatus::NumericalFailure, o.elapsed);
        }
        let u = ws.u.as_ref();
        let inputs = Mat::from_fn(self.nu, self.horizon + 1, |i, j| u[j * self.nu + i]);
        MpcSolution {
            status: QpStatus::Solved,
            first_input: inputs.col(0).to_owned(),
            inputs,
            states: self.states(x_hat, u_prev, u),
            cost: o.cost,
            elapsed: o.elapsed,
        }
    }

    fn failed(&self, status: QpStatus, elapsed: Duration) -> MpcSolution {
        MpcSolution {
            status,
            first_input: Col::zeros(self.nu),
            inputs: Mat::zeros(self.nu, self.horizon + 1),
            states: Mat::zeros(self.nz, self.horizon + 2),
            cost: f64::INFINITY,
            elapsed,
        }
    }
}
