//! The offline building block of MPC for tracking (Limon, Alvarado, Alamo
//! and Camacho 2008, "MPC for tracking piecewise constant references for
//! constrained linear systems"), made robust by the paper's tightening.
//!
//! This module owns [`SteadyStates`], the parametrization of the plant's
//! steady states, and [`TrackingTerminalSet`], the terminal set for tracking
//! of one estimator mode (δ, ε).
//!
//! # Steady states
//! The steady states $(x_s, u_s)$ of the plant solve $(A - I) x_s + B u_s =
//! 0$ for a plant in discrete time and $A_c x_s + B_c u_s = 0$ for one in
//! continuous time. They are $(x_s, u_s) = M\theta$, $\theta \in \mathbb
//! R^{n_\theta}$, with $M$ an orthonormal basis of the null space of $[A -
//! I,\ B]$ (resp. $[A_c,\ B_c]$), from faer's full SVD. A constant input
//! $u_{k-1} = u_k = u_s$ keeps $x_s$ steady whatever part of the period each
//! is applied for, so for every delay δ the delayed model (eq. 2, 8) has the
//! steady state $z_s(\theta) = (x_s, u_s)$ on $z = (x, u_{k-1})$ with input
//! $u_s$: $\hat A(\delta) z_s + \hat B(\delta) u_s = z_s$. With the eq. (8)
//! ordering of $z$, $z_s(\theta) = M\theta$ and $u_s(\theta) = M_u\theta$
//! (the last $m$ rows of $M$).
//!
//! # The terminal set for tracking
//! With $\Delta z = z - z_s(\theta)$ and the mode's terminal gain $K$ (the
//! gain of its `max-rpi-lqr` terminal set, [`ModeData::terminal_gain`]), the
//! control law $u = K\Delta z + u_s(\theta)$ gives the augmented closed loop
//! (Limon 2008, Section 4, here with the disturbance of eq. 13)
//! $$\Delta z^+ = (\hat A + \hat B K)\Delta z + w, \quad \theta^+ = \theta,
//! \quad w \in L_N\hat F\widehat{\mathcal W}(\varepsilon, \varepsilon),$$
//! the system and the disturbance of the mode's maximal RPI terminal set
//! (eq. 13). Its constraints are those of that set, in the new coordinates:
//! - $z = \Delta z + z_s(\theta) \in \mathcal Z_N(\varepsilon,
//!   \varepsilon)$ (eq. 10, 14);
//! - the mixed rows of stage N ([`crate::mixed`]) on $(z, u)$ with $u =
//!   K\Delta z + u_s(\theta)$ (the input constraints themselves are rows of
//!   $\mathcal Z$ on $u_{k-1}$, which the invariance carries to $u_k$);
//! - the λ-tightening of the steady state: $z_s(\theta) \in
//!   \lambda\mathcal Z_N(\varepsilon, \varepsilon)$ and the mixed rows at
//!   $(z_s(\theta), u_s(\theta))$ with their bounds scaled by λ, on θ alone,
//!   $\lambda \in (0, 1)$ ([`DEFAULT_LAMBDA`]). A row $h^\top v \le b$ becomes
//!   $h^\top v \le \lambda b$, so this is a strict tightening of the rows
//!   with $b > 0$ (every row when the origin is in the interior).
//!
//! $\Omega$ is the maximal RPI set of the augmented loop in these
//! constraints, a polytope in $(\Delta z, \theta) \in \mathbb R^{n_z +
//! n_\theta}$: Limon 2008's invariant set for tracking, robust against the
//! disturbance of eq. (13). The identity block of θ makes the loop only
//! marginally stable, and without the λ rows the maximal set need not be
//! finitely determined; keeping the steady states strictly inside the
//! constraints makes it so (Gilbert and Tan 1991, "Linear systems with state
//! and control constraints: the theory and application of maximal output
//! admissible sets", whose tightening of the steady-state output Limon 2008
//! applies to θ). It is computed by [`invariant::max_rpi`] on the
//! augmented [`invariant::System`], the disturbance embedded by a
//! [`polytope::LinearMap`] $[L_N\hat F;\ 0]$; the rows of $\Omega$ are unit
//! norm, as every [`Polytope`].
//!
//! # Cost
//! λ trades the admissible steady states for the work of the recursion: the
//! margin $(1 - \lambda) b$ that ends it shrinks with $1 - \lambda$. On the
//! case study (first mode of `paper-scaled-cost`, 8 dimensions) the set
//! takes 529 Gilbert–Tan steps and 13 s with λ = 0.9 (2238 facets), but 1419
//! steps and about 8 minutes with λ = 0.99 (6936 facets), beyond the default
//! cap `rpi_max_iter = 1000`; the mode's own LQR set takes 154 steps, 1.3 s.
//! The product set [`TrackingTerminalSet::product`] (σ = 0.5) takes 155
//! steps and 0.9 s there, with 577 facets: the mode's LQR set for the
//! constraints scaled by σ, times the steady states that leave room for it
//! (smaller than the maximal set; the first choice where the maximal one
//! is too slow or too large for the online QP).
//!
//! # The problem
//! [`TrackingQp`] is problem (9) of one mode pair with θ as decision
//! variables and either set as its terminal constraint.

use crate::diagnostics::{EmptyCause, EmptyStage};
use crate::error::{Error, Result, check_finite};
use crate::mode::{ModeData, RmpcConfig};
use crate::model::PlantModel;
use crate::terminal::method::TerminalMethod;
use crate::terminal::recursion_options;
use faer::{Col, ColRef, Mat, MatRef};
use invariant::{System, Termination};
use polytope::{LinearMap, Polytope};
use std::ops::ControlFlow;
use std::time::Duration;

mod product;
mod qp;
pub use qp::TrackingQp;

/// The relative size below which a singular value of $[A - I,\ B]$ (or
/// $[A_c,\ B_c]$) counts as zero: $\sigma_i \le 10^{-10}\,\sigma_{\max}$.
/// Its right singular vector then belongs to the steady-state basis $M$.
pub const STEADY_RANK_TOL: f64 = 1e-10;

/// The default λ of the steady-state tightening of a
/// [`TrackingTerminalSet`] (Limon 2008 takes λ close to 1: the admissible
/// steady states are $\lambda\mathcal Z_N$).
pub const DEFAULT_LAMBDA: f64 = 0.99;

/// σ of [`TrackingTerminalSet::product`] when there is no reason for
/// another: half of every constraint for the deviation, the rest for the
/// steady states.
pub const DEFAULT_SIGMA: f64 = 0.5;

/// How a [`TrackingTerminalSet`] was built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackingMethod {
    /// The maximal RPI set of the augmented loop with the λ-tightening of
    /// the steady states ([`TrackingTerminalSet::build`]).
    Maximal {
        /// λ ∈ (0, 1).
        lambda: f64,
    },
    /// The product $\mathcal C_\sigma \times \Theta_\sigma$
    /// ([`TrackingTerminalSet::product`]).
    Product {
        /// σ ∈ (0, 1).
        sigma: f64,
    },
}

/// The steady states of the plant, $(x_s, u_s) = M\theta$ (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyStates {
    /// $M$, $(n + m) \times n_\theta$, orthonormal columns.
    basis: Mat<f64>,
    /// $n$.
    nx: usize,
}

impl SteadyStates {
    /// The steady states of `plant`: an orthonormal basis of the null space
    /// of $[A - I,\ B]$ (discrete) or $[A_c,\ B_c]$ (continuous), the right
    /// singular vectors of its full SVD whose singular values are at most
    /// [`STEADY_RANK_TOL`] times the largest one (all of them for a zero
    /// matrix). The null space has dimension at least $m \ge 1$.
    ///
    /// # Errors
    /// [`Error::Eigen`] when the SVD fails (the crate's error for a failed
    /// spectral decomposition).
    pub fn new(plant: &PlantModel) -> Result<Self> {
        let (nx, nu) = (plant.nx(), plant.nu());
        let g =
            match plant {
                PlantModel::Continuous(p) => Mat::from_fn(nx, nx + nu, |i, j| {
                    if j < nx { p.a()[(i, j)] } else { p.b()[(i, j - nx)] }
                }),
                PlantModel::Discrete(p) => Mat::from_fn(nx, nx + nu, |i, j| {
                    if j < nx {
                        p.a()[(i, j)] - if i == j { 1.0 } else { 0.0 }
                    } else {
                        p.b()[(i, j - nx)]
                    }
                }),
            };
        let svd = g.svd().map_err(|_| Error::Eigen)?;
        let s = svd.S().column_vector();
        let smax = s.iter().copied().fold(0.0f64, f64::max);
        let rank = s.iter().filter(|&&v| v > STEADY_RANK_TOL * smax).count();
        let v = svd.V();
        let basis = v.subcols(rank, nx + nu - rank).to_owned();
        Ok(SteadyStates { basis, nx })
    }

    /// $M$, $(n + m) \times n_\theta$ with orthonormal columns: $(x_s, u_s)
    /// = M\theta$, which is also $z_s(\theta)$ on $z = (x, u_{k-1})$.
    pub fn basis(&self) -> MatRef<'_, f64> {
        self.basis.as_ref()
    }
    /// $n_\theta$, the dimension of the steady-state space.
    pub fn dim(&self) -> usize {
        self.basis.ncols()
    }
    /// The number of states $n$.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// The number of inputs $m$.
    pub fn nu(&self) -> usize {
        self.basis.nrows() - self.nx
    }
    /// $M_u$, the last $m$ rows of $M$: $u_s(\theta) = M_u\theta$.
    pub fn input_basis(&self) -> MatRef<'_, f64> {
        self.basis.as_ref().subrows(self.nx, self.nu())
    }

    fn check_theta(&self, theta: ColRef<'_, f64>) -> Result<()> {
        if theta.nrows() != self.dim() {
            return Err(Error::Shape {
                what: "θ length",
                expected: self.dim(),
                found: theta.nrows(),
            });
        }
        check_finite("θ", theta.as_mat())
    }

    /// $z_s(\theta) = (x_s, u_s) = M\theta \in \mathbb R^{n+m}$, the steady
    /// state of every mode's delayed model (eq. 2, 8), held with input
    /// $u_s(\theta)$.
    ///
    /// # Errors
    /// [`Error::Shape`] unless θ has $n_\theta$ entries; [`Error::NonFinite`].
    pub fn z_s(&self, theta: ColRef<'_, f64>) -> Result<Col<f64>> {
        self.check_theta(theta)?;
        Ok(&self.basis * theta)
    }

    /// $x_s(\theta)$, the first $n$ entries of $z_s(\theta)$.
    ///
    /// # Errors
    /// As [`SteadyStates::z_s`].
    pub fn x_s(&self, theta: ColRef<'_, f64>) -> Result<Col<f64>> {
        self.check_theta(theta)?;
        Ok(self.basis.as_ref().subrows(0, self.nx) * theta)
    }

    /// $u_s(\theta) = M_u\theta$, the input that holds $x_s(\theta)$.
    ///
    /// # Errors
    /// As [`SteadyStates::z_s`].
    pub fn u_s(&self, theta: ColRef<'_, f64>) -> Result<Col<f64>> {
        self.check_theta(theta)?;
        Ok(self.input_basis() * theta)
    }

    /// The θ minimizing $\|x_s(\theta) - x_{\text{ref}}\|_2$: the
    /// minimum-norm least-squares solution of $M_x\theta = x_{\text{ref}}$
    /// (thin SVD of $M_x$, singular values at most [`STEADY_RANK_TOL`] times
    /// the largest dropped; θ = 0 when $M_x = 0$, i.e. the only steady state
    /// is the origin).
    ///
    /// # Errors
    /// [`Error::Shape`] unless `x_ref` has $n$ entries; [`Error::NonFinite`];
    /// [`Error::Eigen`] when the SVD fails.
    pub fn closest(&self, x_ref: ColRef<'_, f64>) -> Result<Col<f64>> {
        if x_ref.nrows() != self.nx {
            return Err(Error::Shape {
                what: "x_ref length",
                expected: self.nx,
                found: x_ref.nrows(),
            });
        }
        check_finite("x_ref", x_ref.as_mat())?;
        let mx = self.basis.as_ref().subrows(0, self.nx);
        let mut theta = Col::zeros(self.dim());
        if self.nx == 0 || self.dim() == 0 {
            return Ok(theta);
        }
        let svd = mx.thin_svd().map_err(|_| Error::Eigen)?;
        let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
        let smax = s.iter().copied().fold(0.0f64, f64::max);
        for k in 0..s.nrows() {
            if s[k].partial_cmp(&(STEADY_RANK_TOL * smax)).is_none_or(|o| o.is_le()) {
                continue;
            }
            let c = (u.col(k).transpose() * x_ref) / s[k];
            for j in 0..theta.nrows() {
                theta[j] += v[(j, k)] * c;
            }
        }
        Ok(theta)
    }
}

/// The terminal set for tracking of one mode: the maximal RPI set $\Omega$
/// of the augmented closed loop on $(\Delta z, \theta)$ (module docs).
#[derive(Debug, Clone)]
pub struct TrackingTerminalSet {
    set: Polytope,
    constraints: Polytope,
    closed_loop: Mat<f64>,
    basis: Mat<f64>,
    method: TrackingMethod,
    iterations: usize,
    verified: Option<f64>,
    elapsed: Duration,
}

/// Checks that λ lies in the open interval (0, 1).
///
/// # Errors
/// [`Error::BadTrackingParameter`].
fn check_lambda(lambda: f64) -> Result<()> {
    if lambda > 0.0 && lambda < 1.0 {
        return Ok(());
    }
    Err(Error::BadTrackingParameter { what: "λ", value: lambda })
}

/// $\hat A + \hat BK$ of the mode's terminal gain (the loop of its
/// `max-rpi-lqr` set, eq. 13).
fn terminal_loop(mode: &ModeData) -> Mat<f64> {
    let e = mode.expanded();
    &e.a_hat + &e.b_hat * mode.terminal_gain()
}

/// $\mathrm{diag}(A_K, I_{n_\theta})$: the loop on $(\Delta z, \theta)$ with θ held.
fn augmented_loop(a_k: &Mat<f64>, nth: usize) -> Mat<f64> {
    let nz = a_k.nrows();
    Mat::from_fn(nz + nth, nz + nth, |i, j| match (i < nz, j < nz) {
        (true, true) => a_k[(i, j)],
        (false, false) if i == j => 1.0,
        _ => 0.0,
    })
}

/// `steady` must be of the mode's plant.
///
/// # Errors
/// [`Error::Shape`] otherwise.
fn check_basis(mode: &ModeData, steady: &SteadyStates) -> Result<()> {
    let nz = mode.expanded().nz();
    if steady.basis().nrows() != nz || steady.nx() != mode.expanded().nx() {
        return Err(Error::Shape {
            what: "steady-state basis rows",
            expected: nz,
            found: steady.basis().nrows(),
        });
    }
    Ok(())
}

/// Rows on $(\Delta z, \theta)$ and their right-hand sides, grown row by row.
#[derive(Default)]
struct RowSet {
    rows: Vec<Vec<f64>>,
    rhs: Vec<f64>,
}

impl RowSet {
    fn push(&mut self, row: Vec<f64>, b: f64) {
        self.rows.push(row);
        self.rhs.push(b);
    }

    fn into_polytope(self, dim: usize) -> Result<Polytope> {
        let a = Mat::from_fn(self.rows.len(), dim, |i, j| self.rows[i][j]);
        let b = Col::from_fn(self.rhs.len(), |i| self.rhs[i]);
        Ok(Polytope::new(a, b)?)
    }
}

/// Whether a row has an entry larger than the tolerance of the mode's
/// `terminal_constraints` (rows under the gain that vanish are dropped
/// there too).
fn nonzero(row: &[f64]) -> bool {
    row.iter().any(|v| v.abs() > polytope::Tol::DEFAULT.abs)
}

/// The constraint set of $\Omega$ on $(\Delta z, \theta)$ (module docs): the
/// rows of $\mathcal Z_N(\varepsilon, \varepsilon)$ and of the mixed rows of
/// stage N under $u = K\Delta z + u_s(\theta)$, then their λ-tightened rows
/// on θ alone (θ-rows that vanish dropped).
///
/// # Errors
/// [`Error::MixedRowInfeasible`] for a mixed row that vanishes with a
/// negative bound; [`Error::BadEps`] for a non-finite bound; those of
/// [`Polytope::new`].
fn constraint_set(mode: &ModeData, steady: &SteadyStates, lambda: f64) -> Result<Polytope> {
    let (eps, n_h) = (mode.eps(), mode.horizon());
    let tightening = mode.tightening();
    let m_z = steady.basis();
    let (nz, nth) = (m_z.nrows(), m_z.ncols());
    let mut full = RowSet::default();
    let mut theta_rows = RowSet::default();
    let z_rhs = tightening.stage_rhs(n_h, eps, eps);
    if !z_rhs.is_all_finite() {
        return Err(Error::BadEps { eps });
    }
    let h = tightening.constraints().a();
    let hm: Mat<f64> = h * m_z;
    for i in 0..h.nrows() {
        let th: Vec<f64> = hm.row(i).iter().copied().collect();
        let row: Vec<f64> = h.row(i).iter().copied().chain(th.iter().copied()).collect();
        full.push(row, z_rhs[i]);
        if nonzero(&th) {
            theta_rows.push(vec![0.0; nz].into_iter().chain(th).collect(), lambda * z_rhs[i]);
        }
    }
    let mixed = mode.mixed();
    if !mixed.is_empty() {
        let rows = mixed.rows().a();
        let rhs = mixed.stage_rhs(n_h, eps, eps);
        if !rhs.is_all_finite() {
            return Err(Error::BadEps { eps });
        }
        let hz = rows.subcols(0, nz);
        let hv = rows.subcols(nz, rows.ncols() - nz);
        let dz: Mat<f64> = hz + hv * mode.terminal_gain();
        let th: Mat<f64> = hz * m_z + hv * steady.input_basis();
        for i in 0..rows.nrows() {
            let t: Vec<f64> = th.row(i).iter().copied().collect();
            let row: Vec<f64> = dz.row(i).iter().copied().chain(t.iter().copied()).collect();
            if nonzero(&row) {
                full.push(row, rhs[i]);
            } else if rhs[i].partial_cmp(&0.0).is_none_or(|o| o.is_lt()) {
                return Err(Error::MixedRowInfeasible { row: i, rhs: rhs[i] });
            }
            if nonzero(&t) {
                theta_rows.push(vec![0.0; nz].into_iter().chain(t).collect(), lambda * rhs[i]);
            }
        }
    }
    full.rows.extend(theta_rows.rows);
    full.rhs.extend(theta_rows.rhs);
    full.into_polytope(nz + nth)
}

/// The [`Error`] of a failed Gilbert–Tan recursion on the augmented loop,
/// as the mode's own terminal set reports it.
fn recursion_error(e: invariant::Error) -> Error {
    match e {
        invariant::Error::EmptySet { .. } | invariant::Error::DisturbanceTooLarge => {
            Error::EmptySet {
                stage: EmptyStage::Invariant,
                cause: EmptyCause::Recursion { method: TerminalMethod::MaxRpiLqr },
                diagnostics: Box::default(),
            }
        }
        invariant::Error::NotConverged(b) if b.termination != Termination::Stopped => {
            Error::TerminalNotConverged {
                method: TerminalMethod::MaxRpiLqr,
                iterations: b.iterations,
            }
        }
        invariant::Error::NotConverged(_) => Error::Cancelled,
        other => Error::Invariant(other),
    }
}

impl TrackingTerminalSet {
    /// The terminal set for tracking of `mode` (built from `cfg`) for the
    /// steady states `steady` of `cfg.plant`, with the steady-state
    /// tightening `lambda` ([`DEFAULT_LAMBDA`] is the usual choice).
    ///
    /// # Algorithm
    /// The augmented loop $\begin{bmatrix}\hat A + \hat BK & 0\\ 0 &
    /// I\end{bmatrix}$ with the disturbance $[L_N\hat F;\ 0]\,
    /// \widehat{\mathcal W}(\varepsilon, \varepsilon)$ and the constraint set
    /// of the module docs go to [`invariant::max_rpi`] (Gilbert–Tan) with
    /// `cfg.tol`, `cfg.terminal.rpi_max_iter` and `cfg.terminal.time_budget`.
    /// The recursion verifies its result exactly, whatever
    /// `cfg.terminal.verify` says ([`TrackingTerminalSet::verified`]).
    /// `steady` must be [`SteadyStates::new`] of `cfg.plant` (only its
    /// shape is checked).
    ///
    /// # Errors
    /// [`Error::BadTrackingParameter`] unless $0 < \lambda < 1$; [`Error::Shape`] when `steady` is not of
    /// the mode's plant; [`Error::EmptySet`] when the recursion empties the
    /// set; [`Error::TerminalNotConverged`] when it stops at the cap or the
    /// budget; [`Error::MixedRowInfeasible`], [`Error::BadEps`]; those of
    /// the sets and of the recursion.
    pub fn build(
        mode: &ModeData,
        cfg: &RmpcConfig,
        steady: &SteadyStates,
        lambda: f64,
    ) -> Result<Self> {
        let start = std::time::Instant::now();
        check_lambda(lambda)?;
        let nz = mode.expanded().nz();
        check_basis(mode, steady)?;
        let nth = steady.dim();
        let dim = nz + nth;
        let closed_loop = augmented_loop(&terminal_loop(mode), nth);
        let tightening = mode.tightening();
        let lf_n = tightening.lf_n();
        let embed = Mat::from_fn(dim, lf_n.ncols(), |i, j| if i < nz { lf_n[(i, j)] } else { 0.0 });
        let w = LinearMap::new(embed, tightening.w_hat(mode.eps(), mode.eps())?);
        let sys = System::autonomous(closed_loop.clone(), w)?;
        let constraints = constraint_set(mode, steady, lambda)?;
        let opts = recursion_options(cfg.tol, cfg.terminal.rpi_max_iter, &cfg.terminal);
        let report = invariant::max_rpi(&sys, &constraints, &opts, |_| ControlFlow::Continue(()))
            .map_err(recursion_error)?;
        Ok(TrackingTerminalSet {
            set: report.set,
            constraints,
            closed_loop,
            basis: steady.basis().to_owned(),
            method: TrackingMethod::Maximal { lambda },
            iterations: report.iterations,
            verified: report.verdict.map(|v| v.worst_margin),
            elapsed: start.elapsed(),
        })
    }

    /// $\Omega$ on $(\Delta z, \theta) \in \mathbb R^{n_z + n_\theta}$ (rows
    /// unit norm, redundant rows removed).
    pub fn set(&self) -> &Polytope {
        &self.set
    }
    /// The constraint set $\Omega$ was computed in (module docs), on
    /// $(\Delta z, \theta)$.
    pub fn constraints(&self) -> &Polytope {
        &self.constraints
    }
    /// The augmented closed loop $\mathrm{diag}(\hat A + \hat BK,\ I)$.
    pub fn closed_loop(&self) -> MatRef<'_, f64> {
        self.closed_loop.as_ref()
    }
    /// λ of the steady-state tightening.
    pub fn lambda(&self) -> Option<f64> {
        match self.method {
            TrackingMethod::Maximal { lambda } => Some(lambda),
            TrackingMethod::Product { .. } => None,
        }
    }
    /// How the set was built.
    pub fn method(&self) -> TrackingMethod {
        self.method
    }
    /// $n_z = n + m$.
    pub fn nz(&self) -> usize {
        self.basis.nrows()
    }
    /// $n_\theta$.
    pub fn n_theta(&self) -> usize {
        self.basis.ncols()
    }
    /// Gilbert–Tan steps until the set was determined.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// The worst margin of the exact RPI verification of $\Omega$ (≥ −tol
    /// means it holds), `None` when the recursion did not verify.
    pub fn verified(&self) -> Option<f64> {
        self.verified
    }
    /// Wall time of [`TrackingTerminalSet::build`].
    pub fn elapsed(&self) -> Duration {
        self.elapsed
    }

    fn point(&self, dz: ColRef<'_, f64>, theta: ColRef<'_, f64>) -> Result<Col<f64>> {
        let (nz, nth) = (self.nz(), self.n_theta());
        if dz.nrows() != nz {
            return Err(Error::Shape { what: "Δz length", expected: nz, found: dz.nrows() });
        }
        if theta.nrows() != nth {
            return Err(Error::Shape { what: "θ length", expected: nth, found: theta.nrows() });
        }
        check_finite("Δz", dz.as_mat())?;
        check_finite("θ", theta.as_mat())?;
        Ok(Col::from_fn(nz + nth, |i| if i < nz { dz[i] } else { theta[i - nz] }))
    }

    /// Whether $(\Delta z, \theta) \in \Omega$ (within `tol`, as
    /// [`Polytope::contains`]).
    ///
    /// # Errors
    /// [`Error::Shape`] for the wrong lengths; [`Error::NonFinite`].
    pub fn contains(
        &self,
        dz: ColRef<'_, f64>,
        theta: ColRef<'_, f64>,
        tol: polytope::Tol,
    ) -> Result<bool> {
        Ok(self.set.contains(self.point(dz, theta)?.as_ref(), tol))
    }

    /// Whether the state $z$ with the steady-state target θ is in the
    /// terminal set: $(z - z_s(\theta), \theta) \in \Omega$.
    ///
    /// # Errors
    /// As [`TrackingTerminalSet::contains`].
    pub fn contains_state(
        &self,
        z: ColRef<'_, f64>,
        theta: ColRef<'_, f64>,
        tol: polytope::Tol,
    ) -> Result<bool> {
        let p = self.point(z, theta)?;
        let z_s: Col<f64> = &self.basis * theta;
        let dz = Col::from_fn(self.nz(), |i| p[i] - z_s[i]);
        self.contains(dz.as_ref(), theta, tol)
    }

    /// The slice of $\Omega$ at θ: $\{\Delta z : (\Delta z, \theta) \in
    /// \Omega\}$ (rows that vanish at fixed θ dropped; the canonical empty
    /// set when one of them fails by more than `tol`).
    ///
    /// # Errors
    /// As [`TrackingTerminalSet::contains`]; those of [`Polytope::new`].
    pub fn slice(&self, theta: ColRef<'_, f64>, tol: polytope::Tol) -> Result<Polytope> {
        let nz = self.nz();
        let p = self.point(Col::<f64>::zeros(nz).as_ref(), theta)?;
        let (a, b) = (self.set.a(), self.set.b());
        let mut keep = Vec::new();
        let mut rhs = Vec::new();
        for i in 0..a.nrows() {
            let shift: f64 = (nz..a.ncols()).map(|j| a[(i, j)] * p[j]).sum();
            let r = b[i] - shift;
            if nonzero(&a.row(i).subcols(0, nz).iter().copied().collect::<Vec<_>>()) {
                keep.push(i);
                rhs.push(r);
            } else if !tol.le(0.0, r) {
                return Ok(Polytope::empty(nz));
            }
        }
        let rows = Mat::from_fn(keep.len(), nz, |i, j| a[(keep[i], j)]);
        Ok(Polytope::new(rows, Col::from_fn(rhs.len(), |i| rhs[i]))?)
    }
}

#[cfg(test)]
mod tests;
