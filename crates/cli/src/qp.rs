//! `rmpc qp`: export the condensed QP of one step and mode.
//!
//! The closed loop of Algorithm 1 is run up to step K; at that step the QP
//! of candidate mode I (for the mode in force at K) is written as
//! $\min_U \tfrac12 U^\top H U + f^\top U$ s.t. $G U \le h$ together with
//! the dual active-set solution, so that any other QP solver can check it.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;
use faer::{Col, MatRef};
use serde::Serialize;

use super::{CliError, ScenarioArgs, load_scenario, prepare, store};
use mpc::{DualActiveSet, DualSettings, QpSolver, QpStatus};
use sim::output::write_json;
use sim::{ControllerSpec, RunPlan};

/// `rmpc qp`.
#[derive(Debug, Args)]
pub struct QpArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The step k of the closed loop of Algorithm 1 (0-based).
    #[arg(long, default_value_t = 0)]
    pub step: usize,
    /// The candidate mode (1-based, as in the paper).
    #[arg(long, default_value_t = 1)]
    pub mode: usize,
    /// Where to write the QP and its solution.
    #[arg(long, value_name = "FILE")]
    pub json: PathBuf,
}

/// The JSON file of `rmpc qp`.
#[derive(Debug, Serialize)]
pub struct QpFile {
    /// Layout version (1).
    pub schema: u32,
    /// Scenario name.
    pub scenario: String,
    /// The step k (0-based).
    pub step: usize,
    /// 1-based mode in force at the step (δ_k, ε_k).
    pub current_mode: usize,
    /// 1-based candidate mode (δ, ε).
    pub mode: usize,
    /// $\hat x_k$.
    pub x_hat: Vec<f64>,
    /// $u_{k-1}$.
    pub u_prev: Vec<f64>,
    /// $\varepsilon_k$.
    pub eps_k: f64,
    /// The problem in words.
    pub problem: &'static str,
    /// H, row by row.
    pub h_matrix: Vec<Vec<f64>>,
    /// f.
    pub f: Vec<f64>,
    /// G, row by row (unit rows).
    pub g: Vec<Vec<f64>>,
    /// h.
    pub h: Vec<f64>,
    /// The constant x̂ᵀQx̂-type part of J* (J* = objective + constant).
    pub constant: f64,
    /// The dual active-set solution.
    pub solution: QpSolutionFile,
}

/// The solution part of [`QpFile`].
#[derive(Debug, Serialize)]
pub struct QpSolutionFile {
    /// The solver.
    pub solver: &'static str,
    /// `Solved`, `Infeasible`, `InitialStateRejected`, …
    pub status: String,
    /// The minimizer (empty unless solved).
    pub u: Vec<f64>,
    /// ½UᵀHU + fᵀU.
    pub objective: f64,
    /// J*.
    pub cost: f64,
    /// Largest violation of a row of G U ≤ h.
    pub max_violation: f64,
}

fn rows(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

/// Runs `rmpc qp`.
pub(super) fn qp_cmd(a: QpArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let mut s = load_scenario(&a.scenario.scenario)?;
    let nmodes = s.modes.len();
    if a.mode == 0 || a.mode > nmodes {
        return Err(CliError::BadArgument {
            what: "--mode",
            value: a.mode,
            reason: "must be a mode number between 1 and the number of modes",
        });
    }
    if a.step >= s.steps {
        return Err(CliError::BadArgument {
            what: "--step",
            value: a.step,
            reason: "must be below the scenario's number of steps",
        });
    }
    s.steps = a.step + 1;
    let exp = prepare(&a.scenario.scenario, &s)?;
    let st: Arc<dyn mpc::TerminalStore> = Arc::new(store(&a.scenario));
    let tables = Arc::new(exp.build_tables(Some(st), None)?);
    let trace = exp.run(&tables, &RunPlan::new(vec![ControllerSpec::anytime()]))?;
    let file = export(&s, &tables, &trace.runs[0], a.step, a.mode - 1)?;
    let (rec, qp) =
        (&trace.runs[0].records[a.step], tables.qp(trace.runs[0].records[a.step].mode, a.mode - 1));
    let solved = file.solution.status == "Solved";
    let cost = file.solution.cost;
    write_json(&file, &a.json).map_err(sim::Error::from)?;
    writeln!(
        out,
        "step {} (mode in force {}), candidate mode {}: {} variables, {} rows, {}{}; wrote {}",
        a.step,
        rec.mode + 1,
        a.mode,
        qp.map_or(0, |q| q.nvars()),
        qp.map_or(0, |q| q.nrows()),
        file.solution.status,
        if solved { format!(", J* = {cost:.6}") } else { String::new() },
        a.json.display()
    )?;
    Ok(())
}

/// The export of the QP of candidate mode `target` (0-based) at step `step`
/// of the closed-loop `run` of Algorithm 1 on `tables`, solved by the dual
/// active-set solver from the shared set-up. The initial state is accepted
/// or rejected by [`mpc::CondensedQp::initial_state_check`], the very check
/// the controller applies, so a problem the closed loop solved is exported
/// solved.
///
/// # Errors
/// [`CliError::BadArgument`] if the pair does not exist (excluded mode).
///
/// # Panics
/// If `step` is not a step of `run`.
pub fn export(
    s: &sim::Scenario,
    tables: &anytime::Tables,
    run: &sim::closed_loop::Run,
    step: usize,
    target: usize,
) -> Result<QpFile, CliError> {
    let rec = &run.records[step];
    let u_prev: Vec<f64> =
        if step == 0 { s.u_prev.clone() } else { run.records[step - 1].u.clone() };
    let Some(qp) = tables.qp(rec.mode, target) else {
        return Err(CliError::BadArgument {
            what: "--mode",
            value: target + 1,
            reason: "this mode is excluded (one of its sets is empty; see `rmpc sets`)",
        });
    };
    let x_hat = Col::from_fn(rec.x_hat.len(), |i| rec.x_hat[i]);
    let up = Col::from_fn(u_prev.len(), |i| u_prev[i]);
    let eps_k = s.modes[rec.mode].eps.scale();
    let f = qp.linear_term(x_hat.as_ref(), up.as_ref());
    let h = qp.rhs(x_hat.as_ref(), up.as_ref(), eps_k);
    let accepted = qp.initial_state_check(x_hat.as_ref(), up.as_ref(), eps_k);
    let mut solver = DualActiveSet::for_condensed(qp, DualSettings::default())
        .map_err(|e| CliError::Solver { reason: e.to_string() })?;
    let mut u = Col::zeros(qp.nvars());
    let summary = solver.solve(f.as_ref(), h.as_ref(), u.as_mut());
    let (qp_status, objective) = (QpStatus::from(summary.status), summary.objective);
    let objective = objective.unwrap_or(f64::NAN);
    let solved = qp_status == QpStatus::Solved && accepted.is_ok();
    let cost = if solved { qp.cost(x_hat.as_ref(), up.as_ref(), u.as_ref()) } else { f64::NAN };
    let constant = if solved { cost - objective } else { f64::NAN };
    let status = match accepted {
        Err(_) => "InitialStateRejected".to_string(),
        Ok(_) => format!("{qp_status:?}"),
    };
    Ok(QpFile {
        schema: 1,
        scenario: s.name.clone(),
        step,
        current_mode: rec.mode + 1,
        mode: target + 1,
        x_hat: rec.x_hat.clone(),
        u_prev,
        eps_k,
        problem: "minimize 0.5 U'HU + f'U subject to G U <= h (rows of G have unit norm)",
        h_matrix: rows(qp.hessian()),
        f: f.iter().copied().collect(),
        g: rows(qp.constraint_matrix().as_ref()),
        h: h.iter().copied().collect(),
        constant,
        solution: QpSolutionFile {
            solver: "dual active set",
            status,
            u: if solved { u.iter().copied().collect() } else { Vec::new() },
            objective: if solved { objective } else { f64::NAN },
            cost,
            max_violation: if solved {
                qp.max_violation(u.as_ref(), h.as_ref()).0
            } else {
                f64::NAN
            },
        },
    })
}
