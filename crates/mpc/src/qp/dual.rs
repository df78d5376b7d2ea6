//! The `dualqp` backend of [`QpSolver`] for condensed QPs.
//!
//! This module owns [`DualSetup`], the shared, immutable set-up of one
//! [`CondensedQp`] for the dense dual active-set solver of the `dualqp` crate
//! (Goldfarb–Idnani 1983 in the least-distance form of DAQP, Arnström,
//! Bemporad and Axehill 2022), and [`DualActiveSet`], one controller's solver:
//! an `Arc` of the set-up plus its own [`dualqp::Workspace`].
//!
//! # Design
//! The parameter of the condensed QP is $\theta = (\varepsilon_k, \bar z_0)$:
//! $f(\theta) = F_z \bar z_0$ and $h(\theta) = h_0 - \varepsilon_k h_g -
//! G_z \bar z_0$, so [`DualSetup::for_condensed`] passes $f_0 = 0$,
//! $F = [0 \; F_z]$, $E = [-h_g \; -G_z]$ to
//! [`dualqp::Problem::with_parameter`] (this order reproduces, bit for bit,
//! the least-distance data of the solver before it became a crate of its
//! own). Rows of stage $j \ge 2$ shift onto the same row of stage $j - 1$,
//! terminal rows onto themselves ([`WarmStart::Shifted`]).
//!
//! The rows are handed to the solver as factors ([`dualqp::StagedRows`]):
//! the stage basis is the prediction map $\Gamma_1, …, \Gamma_{N+1}$ (one
//! block of $n + m$ rows per stage) and row $r$ is its unit normal
//! $a_r / c_r$ on the block of its stage, so the set-up holds $O(N^2)$
//! numbers (the blocks on their supports: $\Gamma_j$ involves the inputs
//! $0..j-1$ only) and no Gram matrix.

use crate::condensed::CondensedQp;
use crate::qp::QpSolver;
use dualqp::{Problem, Summary, Workspace};
use faer::{ColMut, ColRef};
use std::sync::Arc;
use std::time::Duration;

pub use dualqp::{Settings as DualSettings, SetupError as DualSetupError, WarmStart};

/// The immutable `dualqp` set-up of one [`CondensedQp`] (reversed Cholesky
/// factor, the stage basis and the rows' normals, parametric maps of
/// $(\varepsilon_k, \bar z_0)$, stage shift). `Send + Sync`: build it once
/// offline and share it by `Arc` among the [`DualActiveSet`]s of many
/// controllers.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct DualSetup {
    problem: Problem,
    nz: usize,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<DualSetup>();
};

impl DualSetup {
    /// The set-up of `qp`'s QP with its affine maps and stage shift.
    ///
    /// # Errors
    /// [`DualSetupError`] (which pivot of $H$, which entry) if `dualqp`
    /// rejects the data.
    pub fn for_condensed(qp: &CondensedQp) -> Result<Arc<Self>, DualSetupError> {
        Self::build(qp, false)
    }

    /// The same set-up with the rows held dense: $M$ as an $r \times n$
    /// matrix ([`dualqp::Problem::new`]) instead of the stage basis and the
    /// normals. It solves the same QP (the same working sets, solutions
    /// equal up to round-off) at $O(rn)$ numbers instead of $O(N^2)$; it
    /// exists to measure one layout against the other (`cargo bench -p
    /// anytime-rmpc-mpc --bench dual -- layout`, docs/reproduction.md).
    ///
    /// # Errors
    /// As [`DualSetup::for_condensed`].
    pub fn for_condensed_dense(qp: &CondensedQp) -> Result<Arc<Self>, DualSetupError> {
        Self::build(qp, true)
    }

    fn build(qp: &CondensedQp, dense: bool) -> Result<Arc<Self>, DualSetupError> {
        let maps = qp.affine_maps();
        let (nv, m, nz) = (qp.nvars(), qp.nrows(), maps.f_z.ncols());
        let f =
            faer::Mat::from_fn(nv, nz + 1, |r, c| if c == 0 { 0.0 } else { maps.f_z[(r, c - 1)] });
        let e =
            faer::Mat::from_fn(
                m,
                nz + 1,
                |r, c| {
                    if c == 0 { -maps.hg[r] } else { -maps.g_z[(r, c - 1)] }
                },
            );
        // Stage layout: rows of stage j = 1..N come in blocks of equal size,
        // then the terminal rows (stage N + 1).
        let stages = qp.row_stage();
        let horizon = qp.horizon();
        let block = qp.n_stage_rows().checked_div(horizon).unwrap_or(0);
        let rzc = qp.row_normals().nrows();
        let per_stage = (m - rzc) / (horizon + 1);
        let shift: Vec<Option<usize>> = (0..m)
            .map(|r| match stages[r] {
                // Mixed rows: stage j ≥ 1 onto the same row of stage j − 1.
                j if r >= rzc => (j >= 1).then(|| r - per_stage),
                j if j >= 2 && j <= horizon && r >= block => Some(r - block),
                j if j > horizon => Some(r),
                _ => None,
            })
            .collect();
        // The stage basis Γ_1..Γ_{N+1} and the rows' normals a_r / c_r; with
        // mixed rows also the blocks (Γ_j; the rows of Γ_{j+1} holding u_j),
        // j = 0..N, of n + 2m rows.
        let (basis, sizes) = mixed_basis(qp, nz, horizon);
        let mut row_block: Vec<usize> = stages[..rzc].iter().map(|&s| s - 1).collect();
        row_block.extend(stages[rzc..].iter().map(|&s| horizon + 1 + s));
        let (normals_z, scale) = (qp.row_normals(), qp.row_scale());
        let mut normals: Vec<f64> =
            (0..rzc).flat_map(|r| (0..nz).map(move |k| normals_z[(r, k)] / scale[r])).collect();
        let mixed = qp.mixed_normals();
        normals.extend(
            (rzc..m).flat_map(|r| (0..mixed.ncols()).map(move |k| mixed[(r - rzc, k)] / scale[r])),
        );
        let problem = if dense {
            Problem::new(qp.hessian(), qp.constraint_matrix().as_ref())?
        } else {
            let rows = dualqp::StagedRows::new(basis.as_ref(), &sizes, &row_block, &normals);
            Problem::staged(qp.hessian(), rows)?
        };
        let problem = problem
            .with_parameter(faer::Col::zeros(nv).as_ref(), f.as_ref(), maps.h0, e.as_ref())?
            .with_stage_shift(&shift);
        Ok(Arc::new(DualSetup { problem, nz }))
    }

    /// The `dualqp` problem (parameter $\theta = (\varepsilon_k, \bar z_0)$).
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The heap memory of the set-up, in bytes.
    pub fn heap_bytes(&self) -> usize {
        self.problem.heap_bytes()
    }
}

/// The stage basis of `qp` and its block sizes: $\Gamma_1, …, \Gamma_{N+1}$
/// (blocks of $n + m$ rows), then, when `qp` has mixed rows, the blocks
/// $(\Gamma_j; P\Gamma_{j+1})$ for $j = 0..N$ ($P$ the rows of $u_j$ in
/// $\bar z_{j+1}$; blocks of $n + 2m$ rows) that the mixed rows' normals on
/// $(\bar z_j, u_j)$ apply to.
fn mixed_basis(qp: &CondensedQp, nz: usize, horizon: usize) -> (faer::Mat<f64>, Vec<usize>) {
    let gamma = qp.prediction_map();
    let mut sizes = vec![nz; horizon + 1];
    if qp.mixed_normals().nrows() == 0 {
        return (gamma.subrows(nz, nz * (horizon + 1)).to_owned(), sizes);
    }
    let (nx, nu) = (qp.nx(), qp.nu());
    let mut src: Vec<usize> = (nz..nz * (horizon + 2)).collect();
    for j in 0..=horizon {
        src.extend(j * nz..(j + 1) * nz);
        src.extend((j + 1) * nz + nx..(j + 1) * nz + nx + nu);
        sizes.push(nz + nu);
    }
    (faer::Mat::from_fn(src.len(), gamma.ncols(), |i, c| gamma[(src[i], c)]), sizes)
}

/// The dual active-set solver of one controller for one [`CondensedQp`]: an
/// `Arc` of the shared [`DualSetup`] and its own [`Workspace`] (working set,
/// factors, buffers; nothing is allocated by a solve).
#[derive(Debug)]
pub struct DualActiveSet {
    setup: Arc<DualSetup>,
    ws: Workspace,
    /// $(\varepsilon_k, \bar z_0)$ of the last parametric solve.
    theta: faer::Col<f64>,
    /// The iteration cap of the settings given at construction (restored by
    /// `set_limits(None, _)`).
    default_max_iter: usize,
}

impl DualActiveSet {
    /// A solver with its own set-up of `qp`.
    ///
    /// # Errors
    /// As [`DualSetup::for_condensed`].
    pub fn for_condensed(qp: &CondensedQp, settings: DualSettings) -> Result<Self, DualSetupError> {
        Ok(Self::from_setup(DualSetup::for_condensed(qp)?, settings))
    }

    /// A solver on a shared set-up, with a fresh workspace.
    pub fn from_setup(setup: Arc<DualSetup>, settings: DualSettings) -> Self {
        let ws = Workspace::new(setup.problem(), settings);
        let theta = faer::Col::zeros(setup.nz + 1);
        DualActiveSet { setup, ws, theta, default_max_iter: settings.max_iter }
    }

    /// The shared set-up.
    pub fn setup(&self) -> &Arc<DualSetup> {
        &self.setup
    }

    /// The settings.
    pub fn settings(&self) -> &DualSettings {
        self.ws.settings()
    }

    /// Changes the settings (e.g. the iteration cap) between solves.
    pub fn set_settings(&mut self, s: DualSettings) {
        self.ws.set_settings(s);
    }

    /// The full solution of the last solve (status, minimizer, working set,
    /// multipliers, iterations, objective, infeasibility certificate).
    pub fn solution(&self) -> &dualqp::Solution {
        self.ws.solution()
    }

    /// The working set of the last solve (row indices of $G$); at an optimum
    /// these are the active constraints.
    pub fn working_set(&self) -> &[usize] {
        self.ws.working_set()
    }

    /// Forgets the working set, so that the next solve starts cold.
    pub fn clear_working_set(&mut self) {
        self.ws.clear_working_set();
    }

    /// The heap memory of this solver's workspace (not the shared set-up), in bytes.
    pub fn workspace_bytes(&self) -> usize {
        self.ws.heap_bytes() + self.theta.nrows() * std::mem::size_of::<f64>()
    }
}

/// Copies the minimizer of a solved solution into `x`.
fn write_x(sol: &dualqp::Solution, mut x: ColMut<'_, f64>) {
    if let Some(s) = sol.x() {
        x.copy_from(s);
    }
}

impl QpSolver for DualActiveSet {
    #[track_caller]
    fn solve(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>, x: ColMut<'_, f64>) -> Summary {
        assert_eq!(x.nrows(), self.setup.problem.nvars(), "x has the wrong length");
        let sol = self.ws.solve(&self.setup.problem, f, h);
        write_x(sol, x);
        sol.summary()
    }

    fn set_limits(&mut self, max_iter: Option<usize>, time_limit: Option<Duration>) {
        let s = *self.ws.settings();
        self.ws.set_settings(
            s.with_max_iter(max_iter.unwrap_or(self.default_max_iter)).with_time_limit(time_limit),
        );
    }

    #[track_caller]
    fn solve_parametric(
        &mut self,
        z0: ColRef<'_, f64>,
        eps_k: f64,
        x: ColMut<'_, f64>,
    ) -> Option<Summary> {
        assert_eq!(z0.nrows(), self.setup.nz, "z0 has the wrong length");
        assert_eq!(x.nrows(), self.setup.problem.nvars(), "x has the wrong length");
        self.theta[0] = eps_k;
        for i in 0..self.setup.nz {
            self.theta[i + 1] = z0[i];
        }
        let sol = self.ws.solve_parametric(&self.setup.problem, self.theta.as_ref());
        write_x(sol, x);
        Some(sol.summary())
    }

    fn working_set(&self) -> &[usize] {
        self.ws.working_set()
    }

    /// Loads `rows` into the workspace and factorizes them (a cold-start
    /// backend, [`WarmStart::Cold`], ignores it).
    fn set_working_set(&mut self, rows: &[usize]) {
        if self.ws.settings().warm_start != WarmStart::Cold {
            self.ws.set_working_set(&self.setup.problem, rows);
        }
    }
}
