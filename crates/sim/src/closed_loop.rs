//! The closed loop: estimator → controller → true plant, step by step.
//!
//! This module owns the simulation loop and the [`Run`] it records. At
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

use anytime::{Controller, Decision, EstimateFault, Step};
use faer::{Col, ColRef, Mat};
use mpc::QpStatus;
use polytope::Polytope;

use crate::estimator::{Disturbance, Estimator};
use crate::faults::{FaultDraws, StepFaults};
use crate::plant::Plant;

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

/// A controller in the loop. It keeps its own record of the mode in force
/// and of $u_{k-1}$, and fills a reused [`Step`] (so that a step allocates
/// nothing the controller does not: the loop times exactly this call).
pub trait Policy {
    /// One step from an estimate that arrived `latency` seconds after the
    /// sampling instant (the loop passes δ_k for an estimate on time).
    fn step_timed_into(&mut self, x_hat: ColRef<'_, f64>, latency: f64, out: &mut Step);
    /// One step without an estimate. The default decides nothing (the loop
    /// then holds $u_{k-1}$ and the mode).
    fn step_missing_into(&mut self, out: &mut Step) {
        out.modes.clear();
        out.decision = Decision::NoneFeasible;
        out.fallback = false;
        out.estimate_fault = Some(EstimateFault::Missing);
    }
    /// Caps every solve of the next step (fault injection). The default
    /// does nothing.
    fn cap_next_step(&mut self) {}
    /// The preparation phase after a step's input is applied and before the
    /// next estimate (timed apart from the step, as `prepare_time`). The
    /// default does nothing.
    fn prepare(&mut self) {}
}

impl Policy for Controller {
    fn step_timed_into(&mut self, x_hat: ColRef<'_, f64>, latency: f64, out: &mut Step) {
        Controller::step_timed_into(self, x_hat, latency, out);
    }
    fn step_missing_into(&mut self, out: &mut Step) {
        Controller::step_missing_into(self, out);
    }
    fn cap_next_step(&mut self) {
        Controller::cap_next_step(self);
    }
    fn prepare(&mut self) {
        Controller::prepare(self);
    }
}

/// The clock of the timed region of a step: `start` right before the
/// controller's step, `stop` right after it (the elapsed time is the
/// record's `step_time`).
pub trait Stopwatch {
    /// Starts the timed region.
    fn start(&mut self);
    /// Ends it; returns its length.
    fn stop(&mut self) -> Duration;
}

/// The wall clock ([`Instant`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct WallClock {
    t0: Option<Instant>,
}

impl Stopwatch for WallClock {
    fn start(&mut self) {
        self.t0 = Some(Instant::now());
    }
    fn stop(&mut self) -> Duration {
        self.t0.map_or(Duration::ZERO, |t| t.elapsed())
    }
}

/// The one infeasibility rule of every front: the step had an estimate (no
/// estimate fault), every mode's solve reached a verdict and none was
/// feasible (certified infeasible, or rejected before the QP), so no input
/// exists for it. At step 0 the premise of Theorem 2 fails (an infeasible
/// start); after a feasible step, the theorem says it cannot happen unless
/// its assumptions were violated. A fault is not an infeasibility: an
/// estimate fault (missing, late, non-finite) solves nothing, and a capped
/// (or otherwise undecided) solve proves nothing; with no plan to follow,
/// such a step holds its input ([`Held`]).
pub fn is_infeasible(step: &Step) -> bool {
    matches!(step.decision, Decision::NoneFeasible)
        && step.estimate_fault.is_none()
        && !step.modes.is_empty()
        && step.modes.iter().all(|o| {
            matches!(o.status, QpStatus::Infeasible | QpStatus::InitialStateRejected { .. })
        })
}

/// Why a step that returned no input held $u_{k-1}$ although it was not
/// infeasible ([`is_infeasible`]): a fault left no plan to follow (before the
/// first solved step, or once the shifted plan of eq. 15 ran out).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Held {
    /// The step had no usable estimate.
    Estimate(EstimateFault),
    /// Some mode's solve stopped without a verdict (iteration cap, time
    /// budget, numerical failure) and none was feasible.
    NoVerdict,
}

impl Held {
    /// Why `step` held its input, `None` when it returned one or was
    /// infeasible.
    pub fn of(step: &Step) -> Option<Held> {
        match (&step.decision, step.estimate_fault) {
            (Decision::Apply { .. }, _) => None,
            (_, Some(f)) => Some(Held::Estimate(f)),
            _ if is_infeasible(step) => None,
            _ => Some(Held::NoVerdict),
        }
    }
}

impl std::fmt::Display for Held {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Held::Estimate(e) => write!(f, "estimate-{e}"),
            Held::NoVerdict => f.write_str("no-verdict"),
        }
    }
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
    /// Why the input was held when a fault, not an infeasible problem, left
    /// no input ([`Held`]); `None` when the step returned an input or was
    /// infeasible ([`is_infeasible`]).
    pub held: Option<Held>,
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
    /// Wall time of the controller's preparation phase after the step
    /// (`anytime::Controller::prepare`: the problems of the mode in force
    /// solved at the predicted next state).
    /// Not part of the delay: it runs after $u_k$ is applied.
    pub prepare_time: Duration,
    /// Active-set iterations of the step's QP solves, summed over the modes
    /// solved (0 for a step without a usable estimate): with `step_time`,
    /// what attributes a slow step.
    pub qp_iterations: u32,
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
    /// The error set $\varepsilon_i\bar{\mathcal E}_i$ per mode, which the
    /// estimator samples.
    pub errors: Vec<crate::estimator::ModeErrors>,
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

/// Runs one controller in closed loop, timed by the wall clock, to the end
/// (see [`run_closed_loop_with`]).
///
/// # Panics
/// As [`run_closed_loop_with`].
#[track_caller]
pub fn run_closed_loop(
    setup: &LoopSetup,
    controller: ControllerId,
    policy: &mut dyn Policy,
    estimator: Estimator,
    disturbance: Disturbance,
) -> Run {
    let mut clock = WallClock::default();
    run_closed_loop_with(setup, controller, policy, estimator, disturbance, &mut clock, false).0
}

/// Runs one controller in closed loop; returns the run and whether its
/// first step [`is_infeasible`]. With `stop_at_infeasible_start`
/// such a run stops after step 0 (its one record says why).
///
/// # Algorithm
/// For $k = 0, \dots, K-1$: $\hat x_k = x_k + \varepsilon_k \tilde e_k$;
/// $(u_k, \text{mode}_{k+1})$ from the policy; $x_{k+1} = A x_k + B_1(\delta_k)
/// u_{k-1} + B_2(\delta_k) u_k + w_k$ (eq. 2). A step without a feasible
/// mode, or with a non-finite input, holds $u_{k-1}$ and the mode. The
/// timed region (`clock`) is the policy's step alone, into a reused
/// [`Step`]: everything the loop allocates is outside it.
///
/// # Panics
/// If the policy returns an input of the wrong length or a mode out of range.
#[track_caller]
pub fn run_closed_loop_with(
    setup: &LoopSetup,
    controller: ControllerId,
    policy: &mut dyn Policy,
    mut estimator: Estimator,
    mut disturbance: Disturbance,
    clock: &mut dyn Stopwatch,
    stop_at_infeasible_start: bool,
) -> (Run, bool) {
    let m = setup.u_prev.nrows();
    let n_modes = setup.eps.len();
    let mut x = setup.x0.clone();
    let mut u_prev = setup.u_prev.clone();
    let mut mode = setup.initial_mode;
    let mut records = Vec::with_capacity(setup.steps);
    let mut faults = setup.faults.clone();
    let mut st = Step::empty();
    let mut infeasible_start = false;
    for k in 0..setup.steps {
        let f = faults.next_step();
        let mut e = estimator.next_error_in(&setup.errors[mode]);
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
        let latency = if f.late { faults.spec().late.factor_or_default() * delay } else { delay };
        clock.start();
        if f.missing {
            policy.step_missing_into(&mut st);
        } else {
            policy.step_timed_into(x_hat.as_ref(), latency, &mut st);
        }
        let step_time = clock.stop();
        // The preparation phase (after u_k is applied, before the next
        // sample): timed apart, by the same clock.
        clock.start();
        policy.prepare();
        let prepare_time = clock.stop();
        if k == 0 {
            infeasible_start = is_infeasible(&st);
        }
        let (u, next, feasible, held) = match &st.decision {
            Decision::Apply { mode: c, input } if input.iter().all(|v| v.is_finite()) => {
                assert_eq!(input.nrows(), m, "policy returned an input of the wrong length");
                assert!(*c < n_modes, "policy returned mode {c} out of range");
                (input.clone(), *c, true, None)
            }
            // A non-finite input from a policy is no verdict either.
            Decision::Apply { .. } => (u_prev.clone(), mode, false, Some(Held::NoVerdict)),
            _ => (u_prev.clone(), mode, false, Held::of(&st)),
        };
        let mut mode_costs = vec![None; n_modes];
        for o in &st.modes {
            if o.total.is_finite() && o.mode < n_modes {
                mode_costs[o.mode] = Some(o.total);
            }
        }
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
            held,
            fallback: st.fallback,
            faults: f,
            estimate_fault: st.estimate_fault,
            state_margin: margin(&setup.state_set, x.as_ref()),
            input_margin: margin(&setup.input_set, u.as_ref()),
            step_time,
            prepare_time,
            qp_iterations: st.modes.iter().map(|o| o.iterations).fold(0, u32::saturating_add),
            mode_costs,
        });
        if infeasible_start && stop_at_infeasible_start {
            break;
        }
        x = setup.plant.step(mode, x.as_ref(), u_prev.as_ref(), u.as_ref(), w.as_ref());
        u_prev = u;
        mode = next;
    }
    let final_state_margin = margin(&setup.state_set, x.as_ref());
    (Run { controller, records, x_final: to_vec(&x), final_state_margin }, infeasible_start)
}

#[cfg(test)]
pub(crate) mod tests;
