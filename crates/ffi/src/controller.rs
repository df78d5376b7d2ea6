//! The controller handle: Algorithm 1 (or one mode's robust MPC) stepping
//! into caller-owned buffers.
//!
//! This module owns [`RmpcController`], an opaque handle on an
//! `anytime::Controller` and the `anytime::Step` it fills at every step
//! (allocated when the controller is made, so that a step allocates nothing
//! the controller itself does not), its options ([`RmpcControllerOptions`])
//! and what a step reports ([`RmpcStepResult`]). Every function converts
//! its arguments, checks pointers and lengths, and forwards to
//! `anytime::Controller`: the decisions are the Rust controller's, bit for
//! bit.

use std::mem::MaybeUninit;

use anytime::{Controller, ControllerOptions, Decision, EstimateFault, SolverLimits, Step};
use faer::{Col, ColRef};
use mpc::QpStatus;

use crate::last_error::guard;
use crate::raw;
use crate::status::{Fail, RmpcStatus};
use crate::tables::RmpcTables;
use anytime::error_chain;

/// Opaque handle on a controller. Made by `rmpc_controller_new`, freed by
/// `rmpc_controller_free`. A controller has mutable state (the mode in
/// force, u₋₁, the solvers' working sets): use it from one thread at a
/// time (it may move between threads).
pub struct RmpcController {
    ctrl: Controller,
    step: Step,
    /// u = 0, for a reset without an input.
    zero_u: Col<f64>,
    nx: usize,
    nu: usize,
    n_modes: usize,
    /// Set when a call panicked: the state may be inconsistent.
    poisoned: bool,
}

/// Options of `rmpc_controller_new`. Start from
/// `rmpc_controller_options_default()` and set the fields you need.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmpcControllerOptions {
    /// Negative (the default, -1): Algorithm 1 over all modes. Otherwise the
    /// fixed-mode robust MPC of this mode (0-based): every step solves only
    /// its problem and stays in it (`initial_mode` is then ignored).
    pub fixed_mode: i32,
    /// The mode in force at the first step (0-based; Algorithm 1, line 2).
    /// Default 0.
    pub initial_mode: u32,
    /// α ≥ 0, the weight of the estimation cost in the mode choice
    /// J* + απ(δ) (also in the reported costs of a fixed mode). Default 0.
    pub alpha: f64,
    /// u₋₁, `u_prev_len` values (null, the default: zeros, and
    /// `u_prev_len` is ignored). Copied: the caller may free it when
    /// `rmpc_controller_new` returns.
    pub u_prev: *const f64,
    /// The length of `u_prev`: the tables' input dimension.
    pub u_prev_len: usize,
    /// An iteration cap of every QP solve (0, the default: the solver's own,
    /// 10 000). A solve that hits it counts as undecided: when no mode is
    /// decided the step applies the shifted plan of eq. (15).
    pub max_iterations: u32,
    /// A wall-time budget of every QP solve in seconds (0, the default:
    /// none), with the same consequence as the cap. Any other value must be
    /// finite and positive (`anytime::SolverLimits::new`, the one check of
    /// every front): a negative, NaN or too large budget is
    /// `RMPC_STATUS_BAD_ARGUMENT`.
    pub time_budget: f64,
}

/// Why a step had no usable estimate.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RmpcEstimateFault {
    /// The estimate was used.
    None = 0,
    /// No estimate (`rmpc_controller_step_missing`).
    Missing = 1,
    /// The latency exceeded the delay δ of the mode in force (or was NaN).
    Late = 2,
    /// The estimate had a NaN or infinite entry.
    NonFinite = 3,
    /// A fault of a newer version of the controller.
    Other = 99,
}

/// What one step did (besides the input and the costs).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmpcStepResult {
    /// The mode in force at this step, (δₖ, εₖ), whose ε bounded the
    /// estimate's error (0-based).
    pub current_mode: u32,
    /// The mode the estimator runs in at the next step (0-based): the mode
    /// chosen, or the mode in force when the step decided nothing.
    pub next_mode: u32,
    /// Whether the input is the shifted previous plan of eq. (15): no mode's
    /// solve reached a verdict, or the step had no usable estimate.
    pub fallback: bool,
    /// Why the step had no usable estimate (no problem was solved then).
    pub estimate_fault: RmpcEstimateFault,
    /// The number of modes whose problem was solved at this step.
    pub modes_solved: u32,
    /// Among them, those whose problem is feasible.
    pub modes_feasible: u32,
    /// Active-set iterations of the step's QP solves, summed over the modes.
    pub qp_iterations: u32,
    /// Wall time of the controller's step, in nanoseconds.
    pub elapsed_ns: u64,
}

impl RmpcControllerOptions {
    /// The defaults: Algorithm 1, initial mode 0, α = 0, u₋₁ = 0, the
    /// solver's own limits.
    pub const DEFAULT: RmpcControllerOptions = RmpcControllerOptions {
        fixed_mode: -1,
        initial_mode: 0,
        alpha: 0.0,
        u_prev: std::ptr::null(),
        u_prev_len: 0,
        max_iterations: 0,
        time_budget: 0.0,
    };
}

/// The default options (see `RmpcControllerOptions`).
#[unsafe(no_mangle)]
pub extern "C" fn rmpc_controller_options_default() -> RmpcControllerOptions {
    RmpcControllerOptions::DEFAULT
}

fn bad(message: String) -> Fail {
    Fail::new(RmpcStatus::BadArgument, message)
}

fn bad_len(what: &str, len: usize, expected: usize) -> Fail {
    Fail::new(RmpcStatus::BadLength, format!("`{what}` has length {len}, expected {expected}"))
}

/// `anytime::Error` as a status; modes in the message are 0-based (anytime
/// numbers them from 1 in its own messages, as the CLI does).
fn controller_fail(e: &anytime::Error) -> Fail {
    use anytime::Error as E;
    match e {
        E::InitialModeOutOfRange { index, modes } => bad(format!(
            "mode index {index} is out of range: the tables have {modes} modes (0-based)"
        )),
        E::ModeExcluded { mode } => Fail::new(
            RmpcStatus::ModeExcluded,
            format!(
                "mode index {mode} (mode {}) was excluded offline: one of its sets is empty",
                mode + 1
            ),
        ),
        E::BadAlpha { alpha } => bad(format!("alpha = {alpha} must be finite and non-negative")),
        E::BadInitialInput { expected } => {
            bad(format!("u_prev must have {expected} finite entries"))
        }
        E::Dual { .. } | E::Mpc { .. } => Fail::new(RmpcStatus::SolverSetup, error_chain(e)),
        _ => bad(error_chain(e)),
    }
}

/// Runs `body` on the controller behind `c`, poisoning it if the body
/// panics.
///
/// # Safety
/// `c` must be null or a live controller handle, not used by anyone else
/// during the call.
unsafe fn with_controller(
    c: *mut RmpcController,
    body: impl FnOnce(&mut RmpcController) -> Result<(), Fail>,
) -> RmpcStatus {
    let status = guard(|| {
        // SAFETY: null or a live handle used only by this call (contract).
        let c = unsafe { raw::get_mut(c, "controller")? };
        if c.poisoned {
            return Err(Fail::new(
                RmpcStatus::Panic,
                "the controller panicked in an earlier call: free it",
            ));
        }
        body(c)
    });
    if status == RmpcStatus::Panic {
        // SAFETY: as above; the body's borrow ended with the unwinding.
        if let Ok(c) = unsafe { raw::get_mut(c, "controller") } {
            c.poisoned = true;
        }
    }
    status
}

/// Makes a controller on `tables` with `options` (null: the defaults). On
/// success `*out` is a new handle (free it with `rmpc_controller_free`);
/// on failure it is null. The controller shares the tables (the tables
/// handle may be freed first). Its per-mode solves run sequentially on the
/// calling thread, with the dual active-set solver.
///
/// Returns `RMPC_STATUS_BAD_ARGUMENT` for a mode out of range, a negative
/// or non-finite α or a non-finite u₋₁, `RMPC_STATUS_BAD_LENGTH` if
/// `u_prev_len` is not the input dimension, `RMPC_STATUS_MODE_EXCLUDED` for
/// a fixed mode excluded offline, `RMPC_STATUS_SOLVER_SETUP` if a solver
/// cannot be set up.
///
/// # Safety
/// `tables` must be null or a live handle; `options` null or a valid
/// `RmpcControllerOptions` whose `u_prev` is null or points to
/// `u_prev_len` doubles; `out` valid for a write of a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_new(
    tables: *const RmpcTables,
    options: *const RmpcControllerOptions,
    out: *mut *mut RmpcController,
) -> RmpcStatus {
    guard(|| {
        // SAFETY: `out` is valid for a write of a pointer (contract).
        unsafe { raw::write(out, std::ptr::null_mut(), "out")? };
        // SAFETY: null or a live handle (contract).
        let t = unsafe { raw::get(tables, "tables")? };
        let o = if options.is_null() {
            RmpcControllerOptions::DEFAULT
        } else {
            // SAFETY: a valid options struct (contract).
            *unsafe { raw::get(options, "options")? }
        };
        let cfg = t.tables.config();
        let (nx, nu, n_modes) = (cfg.plant.nx(), cfg.plant.nu(), t.tables.modes().len());
        let mut copts = ControllerOptions::default()
            .with_alpha(o.alpha)
            .with_initial_mode(o.initial_mode as usize);
        if !o.u_prev.is_null() {
            // SAFETY: `u_prev_len` doubles at `u_prev` (contract).
            let u = unsafe { raw::slice(o.u_prev, o.u_prev_len, "options.u_prev")? };
            if u.len() != nu {
                return Err(bad_len("options.u_prev", u.len(), nu));
            }
            copts = copts.with_u_prev(Col::from_fn(nu, |i| u[i]));
        }
        let tables = t.tables.clone();
        let mut ctrl = match usize::try_from(o.fixed_mode) {
            Err(_) => Controller::new(tables, copts),
            Ok(mode) => Controller::fixed_mode(tables, mode, copts),
        }
        .map_err(|e| controller_fail(&e))?;
        // 0 is the options' "not set" (the default) for both fields; any
        // other budget goes through the one validation of `anytime`.
        let max_iter = (o.max_iterations > 0).then_some(o.max_iterations as usize);
        let budget = (o.time_budget != 0.0).then_some(o.time_budget);
        let limits = SolverLimits::new(max_iter, budget).map_err(|e| controller_fail(&e))?;
        if !limits.is_none() {
            ctrl.set_solver_limits(limits);
        }
        // The step record with room for every mode and an input, so that
        // not even the first step allocates it.
        let mut step = Step::empty();
        step.modes.reserve(n_modes);
        step.decision = Decision::Apply { mode: 0, input: Col::zeros(nu) };
        let handle =
            RmpcController { ctrl, step, zero_u: Col::zeros(nu), nx, nu, n_modes, poisoned: false };
        // SAFETY: as above.
        unsafe { raw::write(out, raw::into_handle(handle), "out") }
    })
}

/// Frees a controller; null does nothing.
///
/// # Safety
/// `controller` must be null or a handle from `rmpc_controller_new` not
/// yet freed; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_free(controller: *mut RmpcController) {
    let _ = guard(|| {
        // SAFETY: null or a live handle, freed once (contract).
        unsafe { raw::free(controller) };
        Ok(())
    });
}

/// Warm-starts every solver near the estimate `x_hat` (`nx` values): each
/// (current, candidate) problem is solved once there, so that the first
/// step starts from a nearby working set instead of a cold one. The
/// controller's mode, u₋₁ and plan are unchanged. Call it once before the
/// loop (at x₀), as the Rust closed loop does.
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `x_hat` null or `nx` readable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_prime(
    controller: *mut RmpcController,
    x_hat: *const f64,
    nx: usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        // SAFETY: `nx` readable doubles (contract).
        let x = estimate(c, unsafe { raw::slice(x_hat, nx, "x_hat")? })?;
        if !x.is_all_finite() {
            return Err(bad("`x_hat` has a NaN or infinite entry".into()));
        }
        c.ctrl.prime(x).map_err(|e| controller_fail(&e))
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

/// The preparation phase: call it after applying a step's input and before
/// the next estimate arrives (it does not count towards the delay). It
/// solves the problems of the mode in force (the new mode's after a switch)
/// at the state the plan predicts for the next sample, so that the next
/// step starts from working sets made for it; a second call before the
/// next step, or a call after a step without an estimate, does nothing
/// (`Controller::prepare` of `anytime`). The number of
/// problems solved goes to `*solved` (null: not written). Decisions are the
/// same as without it, up to the round-off of the QP solutions. It
/// allocates nothing.
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `solved` null or valid for a write of a `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_prepare(
    controller: *mut RmpcController,
    solved: *mut usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        let n = c.ctrl.prepare();
        if solved.is_null() {
            return Ok(());
        }
        // SAFETY: valid for a write of a `usize` (contract).
        unsafe { raw::write(solved, n, "solved") }
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

fn estimate<'a>(c: &RmpcController, x: &'a [f64]) -> Result<ColRef<'a, f64>, Fail> {
    if x.len() != c.nx {
        return Err(bad_len("x_hat", x.len(), c.nx));
    }
    Ok(ColRef::from_slice(x))
}

/// The caller's output buffers, checked.
struct Outputs<'a> {
    out: &'a mut MaybeUninit<RmpcStepResult>,
    input: &'a mut [MaybeUninit<f64>],
    costs: Option<&'a mut [MaybeUninit<f64>]>,
}

/// Checks the output arguments of a step.
///
/// # Safety
/// As the step functions' contracts for these arguments.
unsafe fn outputs<'a>(
    c: &RmpcController,
    out: *mut RmpcStepResult,
    input: *mut f64,
    nu: usize,
    costs: *mut f64,
    n_modes: usize,
) -> Result<Outputs<'a>, Fail> {
    // SAFETY: `out` valid for a write of an `RmpcStepResult`, `input` for
    // writes of `nu` doubles (contract).
    let (out, input) = unsafe { (raw::out(out, "out")?, raw::slice_out(input, nu, "input")?) };
    if nu != c.nu {
        return Err(bad_len("input", nu, c.nu));
    }
    let costs = if costs.is_null() {
        None
    } else {
        if n_modes != c.n_modes {
            return Err(bad_len("costs", n_modes, c.n_modes));
        }
        // SAFETY: `n_modes` writable doubles (contract).
        Some(unsafe { raw::slice_out(costs, n_modes, "costs")? })
    };
    Ok(Outputs { out, input, costs })
}

/// Copies the step into the caller's buffers; `NoneFeasible` when it
/// decided nothing.
fn report(c: &RmpcController, o: Outputs<'_>) -> Result<(), Fail> {
    let step = &c.step;
    if let Some(costs) = o.costs {
        for slot in costs.iter_mut() {
            slot.write(f64::NAN);
        }
        for m in &step.modes {
            if let Some(slot) = costs.get_mut(m.mode) {
                slot.write(m.total);
            }
        }
    }
    let fault = match step.estimate_fault {
        None => RmpcEstimateFault::None,
        Some(EstimateFault::Missing) => RmpcEstimateFault::Missing,
        Some(EstimateFault::Late) => RmpcEstimateFault::Late,
        Some(EstimateFault::NonFinite) => RmpcEstimateFault::NonFinite,
        Some(_) => RmpcEstimateFault::Other,
    };
    let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    o.out.write(RmpcStepResult {
        current_mode: count(step.current_mode),
        next_mode: count(c.ctrl.current_mode()),
        fallback: step.fallback,
        estimate_fault: fault,
        modes_solved: count(step.modes.len()),
        modes_feasible: count(step.modes.iter().filter(|m| m.status == QpStatus::Solved).count()),
        qp_iterations: step.modes.iter().map(|m| m.iterations).fold(0, u32::saturating_add),
        elapsed_ns: u64::try_from(step.elapsed.as_nanos()).unwrap_or(u64::MAX),
    });
    match &step.decision {
        Decision::Apply { input, .. } => {
            for (i, v) in o.input.iter_mut().enumerate() {
                v.write(input[i]);
            }
            Ok(())
        }
        Decision::NoneFeasible => Err(Fail::new(
            RmpcStatus::NoneFeasible,
            match step.estimate_fault {
                Some(f) => format!(
                    "no input: the estimate is {f} and there is no plan to follow (first step, \
                     or after a step without a feasible mode)"
                ),
                None => "no input: no mode's problem is feasible at this estimate".to_string(),
            },
        )),
        // A decision of a later `anytime` that this ABI does not know carries
        // no input it could write.
        _ => Err(Fail::new(
            RmpcStatus::NoneFeasible,
            "no input: the controller's decision is not one this ABI knows".to_string(),
        )),
    }
}

/// One step of Algorithm 1 (or of the fixed mode) for the estimate `x_hat`
/// (`nx` values, the states in the order of the scenario's `[plant] states`:
/// `x1` … `xn` by default) of the mode in force, delivered `latency` seconds after
/// the sampling instant. An estimate later than the delay δ of the mode in
/// force (or a NaN latency) is not used: the step follows the last plan
/// (eq. 15) and says so (`estimate_fault = RMPC_ESTIMATE_FAULT_LATE`); pass
/// 0 if you do not measure latency. An estimate with a NaN or infinite
/// entry is handled as a missing one.
///
/// Estimates and inputs are in the plant's own coordinates, with a
/// set-point too: tables built for a scenario with `[setpoint]` carry
/// (x_s, u_s), and the controller subtracts x_s from `x_hat` and u_s from
/// u₋₁ before it solves and adds u_s to the input it writes (`u_prev` of
/// the options and of `rmpc_controller_reset`, and
/// `rmpc_controller_previous_input`, are raw inputs as well).
///
/// Writes the result to `*out`, the input uₖ to `input` (`nu` values, the
/// inputs in the order of `[plant] inputs`: `u1` … `um` by default) and,
/// if `costs` is not null, J* + απ(δ) of every mode to `costs` (`n_modes`
/// values, by mode index: index i is mode i + 1): +∞ for a mode whose problem was solved without
/// a feasible solution (infeasible, or stopped by a limit), NaN for a mode
/// whose problem was not solved at this step (excluded offline, not a
/// candidate of a fixed-mode controller, or a step without a usable
/// estimate).
///
/// Returns `RMPC_STATUS_OK` with an input, or `RMPC_STATUS_NONE_FEASIBLE`
/// without one (see the status). A step whose solves reach a verdict
/// allocates nothing, from the first step on (with the dual active-set
/// solver, as `anytime::Controller::step_into`; the `alloc` test of the
/// crate counts every step of the case study's closed loop); a step that
/// follows the shifted plan (a late estimate, or no verdict) allocates
/// inside `anytime`.
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `x_hat` null or `nx` readable doubles; `out` null or
/// valid for writes of an `RmpcStepResult`; `input` null or `nu` writable
/// doubles; `costs` null or `n_modes` writable doubles. The buffers must
/// not overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_step(
    controller: *mut RmpcController,
    x_hat: *const f64,
    nx: usize,
    latency: f64,
    out: *mut RmpcStepResult,
    input: *mut f64,
    nu: usize,
    costs: *mut f64,
    n_modes: usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        // SAFETY: the buffers as in this function's contract.
        let (x, o) = unsafe {
            (
                estimate(c, raw::slice(x_hat, nx, "x_hat")?)?,
                outputs(c, out, input, nu, costs, n_modes)?,
            )
        };
        c.ctrl.step_timed_into(x, latency, &mut c.step);
        report(c, o)
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

/// A step without an estimate (the estimator returned nothing): the
/// controller applies the next input of its last plan by eq. (15), stays in
/// the plan's mode and reports `fallback` and
/// `RMPC_ESTIMATE_FAULT_MISSING`; no problem is solved. Without a plan (at
/// the first step, or after a step without a feasible mode) it returns
/// `RMPC_STATUS_NONE_FEASIBLE`. Outputs as `rmpc_controller_step`. Note:
/// following the shifted plan builds it in new buffers (inside
/// `anytime`), so such a step allocates.
///
/// # Safety
/// As `rmpc_controller_step` for `controller`, `out`, `input` and `costs`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_step_missing(
    controller: *mut RmpcController,
    out: *mut RmpcStepResult,
    input: *mut f64,
    nu: usize,
    costs: *mut f64,
    n_modes: usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        // SAFETY: the buffers as in this function's contract.
        let o = unsafe { outputs(c, out, input, nu, costs, n_modes)? };
        c.ctrl.step_missing_into(&mut c.step);
        report(c, o)
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

/// Restarts the closed loop in `mode` (0-based) with previous input
/// `u_prev` (`nu` values; null: zeros, and `nu` is ignored), keeping the
/// tables and the solvers' working sets. Allocates nothing.
/// `RMPC_STATUS_BAD_ARGUMENT` if the controller cannot be in `mode` (out of
/// range, excluded offline, or another mode than a fixed-mode controller's)
/// or `u_prev` is not finite.
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `u_prev` null or `nu` readable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_reset(
    controller: *mut RmpcController,
    mode: u32,
    u_prev: *const f64,
    nu: usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        let u = if u_prev.is_null() {
            c.zero_u.as_ref()
        } else {
            // SAFETY: `nu` readable doubles (contract).
            let u = unsafe { raw::slice(u_prev, nu, "u_prev")? };
            if nu != c.nu {
                return Err(bad_len("u_prev", nu, c.nu));
            }
            ColRef::from_slice(u)
        };
        let n_modes = c.n_modes;
        c.ctrl.reset(mode as usize, u).map_err(|e| match e {
            anytime::Error::InitialModeOutOfRange { index, .. } => bad(format!(
                "the controller cannot be in mode {index}: out of range (the tables have \
                 {n_modes} modes), excluded offline, or not the mode of a fixed-mode controller"
            )),
            e => controller_fail(&e),
        })
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

/// The mode in force (0-based): the mode whose estimate the next step
/// expects.
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `mode` null or valid for a write of a `uint32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_current_mode(
    controller: *mut RmpcController,
    mode: *mut u32,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        let m = u32::try_from(c.ctrl.current_mode()).unwrap_or(u32::MAX);
        // SAFETY: valid for a write of a `u32` (contract).
        unsafe { raw::write(mode, m, "mode") }
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}

/// The input applied at the last step, u₋₁ of the next one, into `input`
/// (`nu` values).
///
/// # Safety
/// `controller` must be null or a live handle used by no other thread
/// during the call; `input` null or `nu` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rmpc_controller_previous_input(
    controller: *mut RmpcController,
    input: *mut f64,
    nu: usize,
) -> RmpcStatus {
    let body = |c: &mut RmpcController| {
        // SAFETY: `nu` writable doubles (contract).
        let out = unsafe { raw::slice_out(input, nu, "input")? };
        if nu != c.nu {
            return Err(bad_len("input", nu, c.nu));
        }
        let u = c.ctrl.previous_input();
        for (i, v) in out.iter_mut().enumerate() {
            v.write(u[i]);
        }
        Ok(())
    };
    // SAFETY: a live handle used by this call only (contract).
    unsafe { with_controller(controller, body) }
}
