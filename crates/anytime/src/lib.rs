//! Algorithm 1 of Nghiem, Pant and Mangharam, "Robust Model Predictive
//! Control with Anytime Estimation": robust MPC that also chooses the mode of
//! an anytime state estimator.
//!
//! An estimator mode is a pair (δ, ε) — worst-case delay and error bound —
//! with an estimation cost π(δ) ([`Mode`]). At every step the [`Controller`]
//! solves the robust MPC problem $\mathbb P_{\delta,\varepsilon}(\hat x_k,
//! \delta_k, \varepsilon_k, u_{k-1})$ of eq. (9) once per mode, picks the mode
//! that minimizes $J^\star_{\delta,\varepsilon} + \alpha\,\pi(\delta)$ (ties
//! go to the lowest index), returns its first input and remembers the mode
//! for the next step. All offline data — per mode the models, gains,
//! tightening vectors and terminal set (`mpc::ModeData`), per pair of modes
//! the condensed QP and its solver set-up — is one value, [`Tables`], built
//! once and shared by [`Arc`](std::sync::Arc) among any number of
//! [`Controller`]s (Algorithm 1 and fixed-mode baselines alike); a step only
//! forms linear terms and right-hand sides and solves QPs.
//!
//! | code | paper |
//! |---|---|
//! | `delay` | δ |
//! | `eps` | ε |
//! | `penalty` | π(δ) |
//! | `alpha` | α |
//!
//! # Example
//! ```
//! use anytime::{Controller, ControllerOptions, Decision, Mode, Tables, TablesOptions};
//! use faer::{col, mat, Mat};
//! use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
//! use polytope::{Norm, Point, Polytope, Tol};
//! use std::sync::Arc;
//!
//! // A scalar integrator x' = u with |x| ≤ 1 and |u| ≤ 1, on z = (x, u_prev).
//! let plant = ContinuousLti::new(mat![[0.0]], mat![[1.0]]).unwrap();
//! let z = Polytope::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
//! let cfg = RmpcConfig {
//!     plant: plant.into(),
//!     period: 0.1,
//!     constraints: z,
//!     disturbance: Arc::new(Point::origin(1)),
//!     error_norm: Norm::Inf,
//!     q: mat![[1.0]],
//!     r: mat![[0.1]],
//!     rate: mat![[0.0]],
//!     mixed: Default::default(),
//!     horizon: 5,
//!     feedback: Feedback::Lqr { q: Mat::identity(2, 2), r: mat![[1.0]] },
//!     terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
//!     tol: Tol::DEFAULT,
//! };
//! let modes = [
//!     Mode::new(0.05, 0.01, 1.0),
//!     Mode::new(0.01, 0.05, 0.2),
//! ];
//! // Offline, once (Algorithm 1, line 1); shareable by many controllers.
//! let tables = Arc::new(Tables::build(&cfg, &modes, &TablesOptions::default()).unwrap());
//! let mut ctrl = Controller::new(tables, ControllerOptions::default().with_alpha(0.5)).unwrap();
//! // Online, every sampling period.
//! let step = ctrl.step(col![0.5].as_ref());
//! let Decision::Apply { mode, input } = step.decision else { panic!("infeasible") };
//! assert!(mode < 2 && input[0].abs() <= 1.0);
//! ```
//!
//! # Design
//! Modes whose tightened or terminal sets are empty can never be feasible;
//! they are excluded when the tables are built and listed by
//! [`Tables::excluded`] (the build fails only when no mode survives). The mode solves of one
//! step are independent and run on rayon's pool when
//! [`Parallelism::Rayon`] is chosen at run time, or when
//! [`Parallelism::Auto`] measured that it pays ([`Controller::calibrate`]).
//!
//! # Worst case of a step
//! A step solves one QP per candidate mode of the mode in force (at most
//! the number of modes), each with the dual active-set backend, warm-started
//! from the working set that problem ended with at the last step. What
//! bounds a step:
//! - the **iteration cap** of every solve ([`Controller::set_solver_limits`];
//!   the backend's default is `dualqp::Settings::max_iter`, 10,000) and an
//!   optional **wall-time budget** per solve. An iteration costs one scan of
//!   the rows not proven satisfied (each evaluated slack costs $n_z$
//!   multiply-adds on its stage's product with the solver's point, formed
//!   once per stage and iteration from the stage basis, `dualqp`'s staged
//!   rows) and one update of the $LDL^\top$ factors ($O(n\,|\mathcal W|)$
//!   for $n$ inputs over the horizon and working set $\mathcal W$: the new
//!   row's Gram entries are dots with the cached working-set rows).
//! - the **fallback of eq. (15)**: a solve that hits a limit counts as
//!   undecided, and when no mode is decided the step applies the shifted
//!   plan of the last solved step, which is feasible by Theorem 2. So a
//!   deadline is kept by the limits, not by the data.
//! - **the preparation phase**: [`Controller::prepare`], called after the
//!   input is applied and before the next sample (outside the delay δ),
//!   solves the problems of the mode in force at the state the plan
//!   predicts (after a switch: the new mode's, from the working sets of the
//!   mode just left). The timed step then starts from working sets made for
//!   a state that differs from its own only by the estimation error and the
//!   disturbance, with its data in cache: the transient's active-set
//!   changes happen in the preparation phase. `sim`, the C example and the
//!   Python `simulate` call it after every step; without it a step takes
//!   more iterations and decides the same, up to round-off.
//!
//! Measured over 100 closed loops per case (`cargo bench -p anytime-rmpc-sim
//! --bench worst_case`: seeds 1–100, uniform and vertex errors, release,
//! each step's time the median of 5 runs of the deterministic loop; the
//! tables are in docs/reproduction.md, "Store factors, not products"): per
//! step, the active-set iterations summed over the three modes are at most
//! 7 for `paper-scaled-cost` (median 3, p99 5), 9 with N = 100 and 15 for
//! the braking cart (median 3, p99 7–8). The slowest step is 3.3–3.6× the
//! median step (12.5 µs) at N = 50, 5.9–6.6× (27 µs) at N = 100 and
//! 3.0–4.1× (5–6 µs) for the cart; the slowest steps are step 0 (a fresh
//! controller, caches cold: 2.5–3.3× and 3.9–4.4× without it) and the
//! transient's steps with the most iterations. A step's bound is therefore
//! the iteration cap and the time budget above, with the eq. (15)
//! fallback, not a multiple of the median.

#![deny(missing_docs)]

pub mod artifact;
mod controller;
mod error;
mod limits;
mod mode;
mod operating;
mod options;
mod parallel;
pub mod selection;
mod step;
mod tables;

pub use artifact::{ArtifactError, problem_fingerprint, problem_fingerprint_at};
pub use controller::{CALIBRATION_STEPS, Controller};
pub use error::{Error, Exclusion, Result, error_chain};
pub use limits::SolverLimits;
pub use mode::Mode;
/// How the per-mode solves of a step are spread over threads (the one
/// enum of the workspace; [`ControllerOptions`] defaults to sequential).
pub use mpc::Parallelism;
pub use operating::{OperatingPoint, steady_bound, steady_residual};
pub use options::{Backend, ControllerOptions};
pub use parallel::{Calibration, RAYON_MARGIN};
pub use selection::SelectionRule;
pub use step::{Decision, EstimateFault, ModeOutcome, Step};
pub use tables::{ProgressFn, Tables, TablesOptions};
