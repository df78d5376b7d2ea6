//! Delayed discretization, candidate feedback, constraint tightening and the
//! condensed robust MPC QPs of Nghiem, Pant and Mangharam, "Robust Model
//! Predictive Control with Anytime Estimation".
//!
//! Offline, for every estimator mode (δ, ε), [`ModeData::build`] discretizes
//! the plant with the actuation delay (eq. 2), expands the state with the
//! previous input (eq. 8), picks the candidate gains $K_j(\delta)$ and their
//! transition matrices $L_j$ (eq. 11), precomputes the tightening vectors of
//! eq. (10)/(14), computes the terminal invariant set of eq. (13) (through
//! the `invariant` crate, cached by a [`TerminalStore`]) and checks every
//! tightened set for emptiness. For every pair of modes (δ_k, δ),
//! [`CondensedQp::build`] eliminates the states of problem (9); online only
//! the linear term and the right-hand side are formed and a [`QpSolver`]
//! (clarabel: [`ClarabelQp`]) is re-solved.
//!
//! Symbols: `delay` is δ, `eps` is ε, `eps_k` is $\varepsilon_k$ (the error
//! bound of the current estimate), `x_hat` is $\hat x_k$, `u_prev` is $u_{k-1}$.
//!
//! # Example
//! ```
//! use faer::{col, mat};
//! use mpc::{ContinuousLti, discretize, ExpandedLti};
//! let sys = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap();
//! let d = discretize(&sys, 0.02, 0.005).unwrap();
//! let e = ExpandedLti::new(&d);
//! assert_eq!(e.nz(), 3);
//! // B2(δ) = ((T−δ)²/2, T−δ) for the double integrator.
//! assert!((d.b2[(1, 0)] - 0.015).abs() < 1e-15);
//! ```
//!
//! # Design
//! - Empty tightened or terminal sets are reported by the typed error
//!   [`Error::EmptySet`] `{ stage, row, violation, diagnostics }` from
//!   [`ModeData::build`]: a built [`ModeData`] never holds an empty set, and
//!   callers turn the error into an exclusion of the mode.
//! - [`QpSolver::solve`] takes the condensed online data $(f, h)$ only; the
//!   explicit-state clarabel form ([`QpForm::ExplicitState`]) rebuilds its
//!   own sparse data from the same $(f, h)$ using deviation states
//!   $\zeta_j = \Gamma_j U$, so both forms are interchangeable.
//! - The terminal control law for [`shifted_candidate`] is $K z$ for the
//!   LQR RPI set and a small LP on $\mathcal C$ otherwise.
//! - No I/O: terminal sets are cached through the [`TerminalStore`] trait
//!   ([`MemoryStore`] here; files are `sim::store`'s business).
//! - Terminal sets: [`TerminalChoice::MaxRci`] runs the outside-in maximal RCI
//!   recursion and is used only when it converged; otherwise (with
//!   `fallback`) the maximal RPI set of the LQR closed loop is used, grown
//!   inside-out for `growth_iter` steps ([`TerminalMethod`] records which).
//!   On the case study the outside-in iteration has not converged after
//!   tens of iterations and a minute, and one inside-out step from the
//!   ~600-facet RPI set takes minutes, so the defaults (`max_iter = 50`,
//!   `growth_iter = 0`) end at the LQR RPI set there.
//!
//! # Deviations from the agreed interface
//! - [`TerminalOptions`] holds its own iteration caps (`max_iter`,
//!   `rpi_max_iter`, `growth_iter`), `tol`, `verify` and `time_budget`
//!   instead of an embedded `invariant::Options`, and [`TerminalChoice`] has
//!   a `Given(Polytope)` variant for sets supplied by the caller.
//! - [`CondensedQp::build`] takes $\hat A(\delta_k), \hat B(\delta_k)$ from
//!   `first`; $\varepsilon_k$ is an argument of every online call (the pair's
//!   QP is valid for any $\varepsilon_k$).
//! - [`Feedback::Sequence`] holds exactly $N$ gains $K_0..K_{N-1}$ (only these
//!   enter eq. 11); the terminal law of the LQR RPI set uses the last one.
//! - [`shifted_candidate`] returns a [`Candidate`] (inputs, next estimate,
//!   previous input, $\hat w_k$, the κ margin) rather than bare inputs.
//!
//! # Features
//! - `serde`: reserved (no types are serialized yet).

#![deny(missing_docs)]

pub mod candidate;
pub mod condensed;
pub mod diagnostics;
pub mod disturbance;
pub mod error;
pub mod error_shape;
pub mod expanded;
pub mod lqr;
pub mod mixed;
pub mod mode;
pub mod model;
pub mod names;
pub mod qp;
pub mod terminal;
pub mod tighten;
pub mod tracking;

pub use candidate::{Candidate, shifted_candidate};
pub use condensed::{AffineMaps, CondensedQp, Infeasibility, MpcSolution, QpOutcome, QpWorkspace};
pub use diagnostics::{
    Conflict, ConflictRow, Diagnostics, EmptyCause, EmptyStage, RowViolation, SetCheck,
};
pub use disturbance::{
    Disturbance, DisturbanceData, DisturbanceSet, SampledDisturbance, discretize_disturbance,
};
pub use error::{Error, Result, ShapeProblem};
pub use error_shape::{ErrorShape, ScaledShape};
pub use expanded::ExpandedLti;
/// How independent work is spread over threads (one enum for the whole
/// workspace; each options struct documents its own default).
pub use invariant::Parallelism;
/// How a terminal set used the block structure of its problem
/// ([`TerminalSet::structure`]).
pub use invariant::Structure;
pub use lqr::{DareOptions, Lqr, WEIGHT_TOL, dlqr, transition_matrices, weight_scale};
pub use mixed::{MixedRows, MixedTightening};
pub use mode::{Feedback, ModeData, Phase, Progress, RmpcConfig};
pub use model::{ContinuousLti, DelayedLti, DiscreteLti, PlantModel, discretize};
pub use names::Names;
pub use qp::clarabel::{ClarabelQp, QpForm};
pub use qp::dual::{DualActiveSet, DualSettings, DualSetup, DualSetupError, WarmStart};
pub use qp::{QpSolver, QpStatus, Summary};
pub use terminal::method::{TerminalChoice, TerminalMethod, TerminalOptions};
pub use terminal::{MemoryStore, TerminalKey, TerminalRecord, TerminalSet, TerminalStore};
pub use tighten::{TerminalTightening, Tightening, w_hat};
pub use tracking::{SteadyStates, TrackingMethod, TrackingQp, TrackingTerminalSet};
