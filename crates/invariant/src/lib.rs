//! Maximal robust positively invariant (RPI) and robust control invariant
//! (RCI) polytopes for $z^+ = A z + B u + w$, $w \in \mathcal W$.
//!
//! The robust MPC of the paper ends its horizon in a terminal set
//! $\mathcal C(\delta, \varepsilon)$ that is robust control invariant inside
//! the tightened constraints (eq. 12–13). This crate computes such sets:
//! [`max_rpi`] for a closed loop $u = K z$ (Gilbert–Tan), [`max_rci`] by the
//! outside-in iteration $\Omega \leftarrow \Omega \cap \mathrm{Pre}(\Omega)$,
//! and [`grow_rci`] by the inside-out growth
//! $K \leftarrow \mathcal X \cap \mathrm{Pre}(K)$ from an RCI seed. Each
//! returns a [`Report`] (set, [`Termination`], [`Method`], iterations, facets
//! per iteration, time) and reports [`Progress`] to a callback that can stop
//! it. [`verify_rpi`], [`verify_feedback`] and [`verify_rci`] decide
//! invariance exactly (by LPs; [`verify_rci`] on an exactly computed
//! $\mathrm{Pre}(C)$, with a witness point for a disproof) and return a
//! [`Verdict`]; [`verify_rci_sampled`] is the older sampled necessary
//! condition, kept as an independent cross-check. Converged [`max_rci`] and
//! [`max_rpi`] reports carry the exact verdict ([`Report::verdict`]) and
//! Gilbert–Tan's determinedness index ([`Report::determinedness_index`]).
//!
//! # Example
//! The double integrator $x^+ = \begin{bmatrix}1&1\\0&1\end{bmatrix}x +
//! \begin{bmatrix}1\\0.5\end{bmatrix}u + w$ with $\|x\|_\infty \le 5$,
//! $|u| \le 1$, $\|w\|_\infty \le 0.05$:
//! ```
//! use faer::{col, mat};
//! use invariant::{grow_rci, max_rci, max_rpi, verify_rci, Options, Termination, VerifyOptions};
//! use invariant::{feedback_constraints, System};
//! use polytope::{Ball, Norm, Polytope};
//! use std::ops::ControlFlow;
//!
//! let w = Ball::centered(Norm::Inf, 2, 0.05).unwrap();
//! let sys = System::new(mat![[1.0, 1.0], [0.0, 1.0]], mat![[1.0], [0.5]], w).unwrap();
//! let x = Polytope::from_bounds(col![-5.0, -5.0].as_ref(), col![5.0, 5.0].as_ref()).unwrap();
//! let u = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
//! let opts = Options { max_iter: 100, ..Default::default() };
//!
//! // The maximal RCI set (outside-in); Err(NotConverged) would carry an outer bound only.
//! let rci = max_rci(&sys, &x, Some(&u), &opts, |_| ControlFlow::Continue(())).unwrap();
//! assert_eq!(rci.termination, Termination::Converged);
//!
//! // The maximal RPI set of a stabilizing gain, then grown inside-out.
//! let k = mat![[-0.52, -0.94]];
//! let x_cl = feedback_constraints(&x, k.as_ref(), &u);
//! let rpi = max_rpi(&sys.closed_loop(k.as_ref()), &x_cl, &opts, |_| ControlFlow::Continue(()))
//!     .unwrap();
//! let grown = grow_rci(&sys, &x, Some(&u), &rpi.set, &opts, |_| ControlFlow::Continue(()))
//!     .unwrap();
//! assert!(rpi.set.is_subset_of(&grown.set, opts.tol).unwrap());
//! assert!(grown.set.is_subset_of(&rci.set, opts.tol.scaled(10.0)).unwrap());
//!
//! // Independent check.
//! let v = verify_rci(&sys, &grown.set, Some(&u), &VerifyOptions::default()).unwrap();
//! assert!(v.holds, "worst margin {}", v.worst_margin);
//! ```
//!
//! # Design
//! A non-converged outside-in (or Gilbert–Tan) iterate contains the maximal
//! invariant set but is not invariant; it is only ever returned inside
//! [`Error::NotConverged`] as an [`OuterBound`], so it cannot be used as a
//! terminal set by accident. Inside-out iterates are invariant by
//! construction, so [`grow_rci`] returns them in a `Report` whatever stopped
//! it. Iterations test only the new rows for redundancy, skip LPs that a
//! bounding box decides, and run independent LPs on rayon
//! ([`Parallelism`]). Systems whose inputs are bounded inside the state (the
//! paper's expanded state $z = (x, u_{k-1})$) pass `input = None`, i.e.
//! $\mathcal U = \mathbb R^m$; [`pre`] then projects the $n$-dimensional
//! rotated set $\Omega \ominus \mathcal W$ along $\mathrm{range}(B)$ instead
//! of the $(n+m)$-dimensional lifted one.
//!
//! Block-separable problems (dynamics, inputs, disturbance and
//! constraints splitting into independent blocks, [`decompose`]) are
//! computed block by block: [`max_rci`] and [`max_rpi`] return the product
//! of the blocks' sets, exactly the maximal set; when rows of the
//! constraint set couple the blocks, [`max_rci`] starts outside-in from
//! the product of the blocks' sets without those rows (an outer bound).
//! [`Report::structure`] says which; [`Options::exploit_structure`] turns
//! it off.
//!
//! Row tests run on the certified dense simplex
//! ([`polytope::Polytope::support_points`]); two-dimensional projections
//! (the 3-D expanded systems, the double integrator's lifted set) walk the
//! output polygon with LPs; higher ones use Fourier–Motzkin
//! ([`Options::lp`], [`Options::projection`] select the previous path for
//! reference).
//!
//! On the case study's 6-D expanded state (T = 0.02 s, δ = 0.005 s,
//! $\mathcal W$ a 10⁻³ ∞-ball on $x$) the maximal RPI set of the LQR closed
//! loop has $t^\star = 153$ and 562 facets (about 2 s); the outside-in
//! iteration shaves about ×0.97 less per step and grows to hundreds of
//! facets, so it does not converge in minutes (`examples/rci_6d.rs`
//! measures the curve and the bracket); the terminal set to use is the RPI
//! set or its inside-out growth.
//!
//! # Features
//! None; rayon is always on and chosen at run time through
//! [`Options::parallelism`].

#![deny(missing_docs)]

mod backward;
mod batch;
mod bracket;
pub mod error;
pub mod options;
mod pre;
mod product;
mod rci;
pub mod report;
mod rpi;
pub mod structure;
mod system;
mod verify;

pub use bracket::bracket;
pub use error::{Error, OuterBound, Result, Role};
pub use options::{LpEngine, Options, Parallelism, Projection, VerifyOptions};
pub use pre::{pre, pre_with};
pub use rci::{grow_rci, max_rci, max_rci_bracket};
pub use report::{
    Bracket, Method, Progress, Report, Restart, Structure, Termination, Verdict, VolumeRatio,
    Witness,
};
pub use rpi::max_rpi;
pub use structure::{Block, Decomposition, decompose};
pub use system::{System, feedback_constraints};
pub use verify::{verify_feedback, verify_rci, verify_rci_sampled, verify_rpi};

// The types that cross threads (mode solves run on rayon) are Send + Sync.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<System>();
    send_sync::<Report>();
    send_sync::<Error>();
    send_sync::<Verdict>();
};
