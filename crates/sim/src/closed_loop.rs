//! The closed loop: estimator → controller → true plant, step by step.
//!
//! This module owns the simulation loop and the [`Trace`](crate::simulate::Trace) it records. At
//! step $k$ the estimator running in mode $(\delta_k, \varepsilon_k)$ returns
//! $\hat x_k = x_k + e_k$ with $e_k \in \mathcal E(\varepsilon_k)$, the
//! controller (any [`Policy`]; Algorithm 1 or a fixed-mode baseline) returns
//! $u_k$ and the next mode, and the true plant moves by paper eq. (2) with
//! the delay $\delta_k$ of the mode in force. Costs are measured on the true
//! states: $\ell(x_k, u_k) = x_k^\top Q x_k + u_k^\top R u_k$ and the
//! estimation cost $\alpha\,\pi(\delta_k)$.
//!
//! When the controller finds no feasible mode the step is recorded as
//! infeasible and the loop holds the previous input and the current mode
//! (a documented fallback; Theorem 2 says it never happens after a
//! feasible first step).
//!
//! Faults of the scenario's `[faults]` table ([`crate::faults`]) are drawn
//! per step and injected here: a missing, late or NaN estimate, an error
//! beyond ε, a capped solver. Each record says which faults were injected,
//! which one the controller detected and whether it applied the shifted plan
//! of eq. (15).

use std::fmt;
use std::time::{Duration, Instant};

use faer::{Col, ColRef, Mat};
use polytope::Polytope;

use crate::estimator::{Disturbance, Estimator};
use crate::faults::{FaultDraws, StepFaults};
use crate::plant::Plant;
use anytime::EstimateFault;

/// Which controller a run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerId {
    /// Algorithm 1 over all modes.
    Anytime,
    /// The robust MPC restricted to one mode (0-based index; displayed
    /// 1-based as `fixed-mode-<i>`).
    FixedMode(usize),
}

impl fmt::Display for ControllerId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControllerId::Anytime => write!(f, "anytime"),
            ControllerId::FixedMode(i) => write!(f, "fixed-mode-{}", i + 1),
        }
    }
}

/// A controller's choice at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// The mode for the next step (0-based).
    pub mode: usize,
    /// The input $u_k$.
    pub input: Col<f64>,
}

/// What a [`Policy`] returns at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyStep {
    /// `None` when no mode is feasible.
    pub choice: Option<Choice>,
    /// Per mode, the total cost $J^\star + \alpha\pi$ (`None`: infeasible or
    /// not solved).
    pub mode_costs: Vec<Option<f64>>,
    /// Whether the input is the shifted previous plan of eq. (15).
    pub fallback: bool,
    /// The estimate fault the controller detected, if any.
    pub estimate_fault: Option<EstimateFault>,
}

impl PolicyStep {
    /// A step without a decision and without fault (no mode feasible).
    pub fn none_feasible(modes: usize) -> Self {
        PolicyStep {
            choice: None,
            mode_costs: vec![None; modes],
            fallback: false,
            estimate_fault: None,
        }
    }
}

/// A controller in the loop. It keeps its own record of the mode in force
/// and of $u_{k-1}$.
pub trait Policy {
    /// One step from the estimate $\hat x_k$.
    fn step(&mut self, x_hat: ColRef<'_, f64>) -> PolicyStep;
    /// One step from an estimate that arrived `latency` seconds after the
    /// sampling instant (the loop passes δ_k for an estimate on time). The
    /// default ignores the latency.
    fn step_timed(&mut self, x_hat: ColRef<'_, f64>, latency: f64) -> PolicyStep {
        let _ = latency;
        self.step(x_hat)
    }
    /// One step without an estimate. The default decides nothing (the loop
    /// then holds $u_{k-1}$ and the mode).
    fn step_missing(&mut self) -> PolicyStep {
        PolicyStep {
            choice: None,
            mode_costs: Vec::new(),
            fallback: false,
            estimate_fault: Some(EstimateFault::Missing),
        }
    }
    /// Caps every solve of the next step (fault injection). The default
    /// does nothing.
    fn cap_next_step(&mut self) {}
}

/// One step of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step index $k$.
    pub k: usize,
    /// The mode in force at step $k$ (0-based), whose $\varepsilon_k$ bounds
    /// $e_k$ and whose $\delta_k$ drives eq. (2).
    pub mode: usize,
    /// True state $x_k$.
    pub x: Vec<f64>,
    /// Estimate $\hat x_k$ as delivered (NaN when missing or NaN by a fault).
    pub x_hat: Vec<f64>,
    /// Applied input $u_k$.
    pub u: Vec<f64>,
    /// $\ell(x_k, u_k)$ on the true state.
    pub stage_cost: f64,
    /// $\alpha\,\pi(\delta_k)$.
    pub estimation_cost: f64,
    /// Whether the controller returned an input (a solved mode, or the
    /// shifted plan of eq. 15); `false` holds $u_{k-1}$.
    pub feasible: bool,
    /// Whether the input is the shifted plan of eq. (15).
    pub fallback: bool,
    /// The faults injected at this step.
    pub faults: StepFaults,
    /// The estimate fault the controller detected (missing, late, non-finite).
    pub estimate_fault: Option<EstimateFault>,
    /// $\min_i (b_i - a_i^\top x_k)$ over the rows of $\mathcal S$ (a signed
    /// distance, as rows are normalized; negative means outside).
    pub state_margin: f64,
    /// The same for $u_k$ and $\mathcal U$.
    pub input_margin: f64,
    /// Wall time of the controller's step.
    pub step_time: Duration,
    /// Per-mode total costs reported by the controller.
    pub mode_costs: Vec<Option<f64>>,
}

/// One controller's closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Which controller.
    pub controller: ControllerId,
    /// Steps $0, \dots, K-1$.
    pub records: Vec<StepRecord>,
    /// The state $x_K$ after the last step.
    pub x_final: Vec<f64>,
    /// Its margin in $\mathcal S$.
    pub final_state_margin: f64,
}

/// Everything fixed during a run.
#[derive(Debug, Clone)]
pub struct LoopSetup {
    /// The true plant.
    pub plant: Plant,
    /// $\mathcal S$.
    pub state_set: Polytope,
    /// $\mathcal U$.
    pub input_set: Polytope,
    /// $Q$.
    pub q: Mat<f64>,
    /// $R$.
    pub r: Mat<f64>,
    /// $\varepsilon_i$ per mode.
    pub eps: Vec<f64>,
    /// $\pi_i$ per mode.
    pub penalty: Vec<f64>,
    /// $\alpha$.
    pub alpha: f64,
    /// $x_0$.
    pub x0: Col<f64>,
    /// $u_{-1}$.
    pub u_prev: Col<f64>,
    /// Mode in force at step 0 (0-based).
    pub initial_mode: usize,
    /// Number of steps.
    pub steps: usize,
    /// δ_i per mode (s): the latency of an estimate on time.
    pub delays: Vec<f64>,
    /// The faults to inject (cloned afresh by every run, so every controller
    /// meets the same faults).
    pub faults: FaultDraws,
}

/// Signed margin $\min_i (b_i - a_i^\top v)$ of `v` in `p`, reported
/// against the one tolerance (`Tol::DEFAULT.abs`, a distance since rows
/// have unit norm): a point outside `p` by at most the tolerance meets the
/// constraint by the crate's convention and reads +0, so a negative margin
/// is always a violation beyond the tolerance. NaN (a non-finite point)
/// stays NaN.
pub fn margin(p: &Polytope, v: ColRef<'_, f64>) -> f64 {
    let m = 0.0 - p.max_violation(v);
    if (-polytope::Tol::DEFAULT.abs..0.0).contains(&m) { 0.0 } else { m }
}

fn quad(m: &Mat<f64>, v: &Col<f64>) -> f64 {
    let mv = m * v;
    (0..v.nrows()).map(|i| v[i] * mv[i]).sum()
}

fn to_vec(c: &Col<f64>) -> Vec<f64> {
    c.iter().copied().collect()
}

/// Runs one controller in closed loop.
///
/// # Algorithm
/// For $k = 0, \dots, K-1$: $\hat x_k = x_k + \varepsilon_k \tilde e_k$;
/// $(u_k, \text{mode}_{k+1})$ from the policy; $x_{k+1} = A x_k + B_1(\delta_k)
/// u_{k-1} + B_2(\delta_k) u_k + w_k$ (eq. 2). A step without a feasible
/// mode, or with a non-finite input, holds $u_{k-1}$ and the mode.
///
/// # Panics
/// If the policy returns an input of the wrong length or a mode out of range.
#[track_caller]
pub fn run_closed_loop(
    setup: &LoopSetup,
    controller: ControllerId,
    policy: &mut dyn Policy,
    mut estimator: Estimator,
    mut disturbance: Disturbance,
) -> Run {
    let m = setup.u_prev.nrows();
    let mut x = setup.x0.clone();
    let mut u_prev = setup.u_prev.clone();
    let mut mode = setup.initial_mode;
    let mut records = Vec::with_capacity(setup.steps);
    let mut faults = setup.faults.clone();
    for k in 0..setup.steps {
        let f = faults.next_step();
        let mut e = estimator.next_error(setup.eps[mode]);
        if f.beyond_eps {
            let factor = faults.spec().beyond_eps.factor_or_default();
            for i in 0..e.nrows() {
                e[i] *= factor;
            }
        }
        let mut x_hat = &x + &e;
        if f.missing || f.nan {
            for i in 0..x_hat.nrows() {
                x_hat[i] = f64::NAN;
            }
        }
        if f.solver_cap {
            policy.cap_next_step();
        }
        let delay = setup.delays[mode];
        let t0 = Instant::now();
        let st = if f.missing {
            policy.step_missing()
        } else if f.late {
            policy.step_timed(x_hat.as_ref(), faults.spec().late.factor_or_default() * delay)
        } else {
            policy.step_timed(x_hat.as_ref(), delay)
        };
        let step_time = t0.elapsed();
        let (u, next, feasible) = match st.choice {
            Some(c) if c.input.iter().all(|v| v.is_finite()) => {
                assert_eq!(c.input.nrows(), m, "policy returned an input of the wrong length");
                assert!(c.mode < setup.eps.len(), "policy returned mode {} out of range", c.mode);
                (c.input, c.mode, true)
            }
            _ => (u_prev.clone(), mode, false),
        };
        let w = disturbance.sample();
        records.push(StepRecord {
            k,
            mode,
            x: to_vec(&x),
            x_hat: to_vec(&x_hat),
            u: to_vec(&u),
            stage_cost: quad(&setup.q, &x) + quad(&setup.r, &u),
            estimation_cost: setup.alpha * setup.penalty[mode],
            feasible,
            fallback: st.fallback,
            faults: f,
            estimate_fault: st.estimate_fault,
            state_margin: margin(&setup.state_set, x.as_ref()),
            input_margin: margin(&setup.input_set, u.as_ref()),
            step_time,
            mode_costs: st.mode_costs,
        });
        x = setup.plant.step(mode, x.as_ref(), u_prev.as_ref(), u.as_ref(), w.as_ref());
        u_prev = u;
        mode = next;
    }
    let final_state_margin = margin(&setup.state_set, x.as_ref());
    Run { controller, records, x_final: to_vec(&x), final_state_margin }
}

#[cfg(test)]
mod tests;
