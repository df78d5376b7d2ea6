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
//!     plant,
//!     period: 0.1,
//!     constraints: z,
//!     disturbance: Arc::new(Point::origin(1)),
//!     error_norm: Norm::Inf,
//!     q: mat![[1.0]],
//!     r: mat![[0.1]],
//!     horizon: 5,
//!     feedback: Feedback::Lqr { q: Mat::identity(2, 2), r: mat![[1.0]] },
//!     terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
//!     tol: Tol::DEFAULT,
//! };
//! let modes = [
//!     Mode { delay: 0.05, eps: 0.01, penalty: 1.0 },
//!     Mode { delay: 0.01, eps: 0.05, penalty: 0.2 },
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
//! [`Parallelism::Rayon`] is chosen at run time.

#![deny(missing_docs)]

mod controller;
mod error;
mod mode;
pub mod selection;
mod step;
mod tables;

pub use controller::{Backend, Controller, ControllerOptions, Parallelism};
pub use error::{Error, Exclusion, Result};
pub use mode::Mode;
pub use selection::SelectionRule;
pub use step::{Decision, EstimateFault, ModeOutcome, Step};
pub use tables::{ProgressFn, Tables, TablesOptions};
