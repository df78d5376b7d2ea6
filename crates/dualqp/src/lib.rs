#![doc = include_str!("../README.md")]
//!
//! # Algorithm
//! With the reversed Cholesky factor $H = U U^\top$ ($U$ upper triangular)
//! and $u = U^\top x + U^{-1} f$ the QP becomes the least-distance problem
//! $\min_u \tfrac12\|u\|^2$ s.t. $M u \le d$ with $M = G U^{-\top}$ and
//! $d = h + M U^{-1} f$ (rows of $M$ scaled to unit norm, $d$ with them).
//! Its dual is $\min_{\lambda \ge 0} \tfrac12 \lambda^\top M M^\top \lambda +
//! d^\top \lambda$. The solver keeps a working set $\mathcal A$ of linearly
//! independent rows, the factorization $M_{\mathcal A} M_{\mathcal A}^\top =
//! \bar L D \bar L^\top$ and a dual-feasible $\lambda \ge 0$: the dual
//! active-set method of Goldfarb and Idnani, "A numerically stable dual
//! method for solving strictly convex quadratic programs" (Math.
//! Programming 27, 1983), in the least-distance form of Arnström, Bemporad
//! and Axehill, "A dual active-set solver for embedded quadratic
//! programming using recursive LDLᵀ updates" (DAQP, IEEE TAC 67(8), 2022):
//!
//! 1. $\lambda^\star = -(M_{\mathcal A} M_{\mathcal A}^\top)^{-1} d_{\mathcal A}$.
//! 2. If some $\lambda^\star_i < 0$: step from $\lambda$ towards $\lambda^\star$
//!    until a multiplier reaches zero and drop that row (a rank-one update of
//!    the trailing block of $\bar L D \bar L^\top$).
//! 3. Otherwise $\lambda = \lambda^\star$, $u = -M_{\mathcal A}^\top\lambda$; if
//!    the most violated row $j$ of $M u \le d$ is violated by less than the
//!    tolerance, $u$ is optimal. Else add $j$ (one forward substitution). If
//!    $M_j$ depends linearly on $M_{\mathcal A}$, $M_j^\top = M_{\mathcal A}^\top p$,
//!    the dual is improved along $(\Delta\lambda_j, \Delta\lambda_{\mathcal A}) =
//!    (1, -p)$, which leaves $M^\top\lambda$ unchanged: if $p \le 0$ this
//!    direction is a Farkas certificate ($\Delta\lambda \ge 0$,
//!    $M^\top\Delta\lambda = 0$, $d^\top\Delta\lambda < 0$) and the QP is
//!    infeasible; otherwise step until a multiplier of $\mathcal A$ reaches
//!    zero, drop it, and add $j$.
//!
//! A solve starts from a working set chosen by [`WarmStart`] (or loaded by
//! [`Workspace::set_working_set`], e.g. the final working set of another
//! problem with the same rows), with $\lambda = 0$, which is dual feasible
//! for any working set. A loaded working set is factorized in one pass,
//! bit for bit as appending its rows one by one would, in $|\mathcal A|^3/6$
//! vectorized multiply-adds.
//!
//! # Data layout: factors, not products
//! The rows of $M$ are held either densely ([`Problem::new`]) or as a stage
//! basis with one short normal per row ([`Problem::staged`],
//! [`StagedRows`]): row $i$ is $\bar a_i^\top \tilde B_{s(i)}$ with $\tilde
//! B_s = B_s U^{-\top}$. The factor is reversed so that $U^{-\top}$ is lower
//! triangular: a block whose rows involve only the first $\ell_s$ variables
//! (a prediction stage $s$ of a condensed MPC problem depends on the inputs
//! $0..s-1$ only) keeps that support, and is stored and multiplied on it. No
//! Gram matrix $MM^\top$ is formed: the Gram entries the factorization needs
//! are dot products of the working set's rows, cached in the
//! [`Workspace`] when a row enters ($|\mathcal A|$ dot products per added
//! row), and the slack $d_r - M_r u$ of a row costs a block product
//! $\tilde B_s u$ (once per block and iteration) and $n_s$ multiply-adds. The
//! memory of a condensed MPC problem with horizon $N$ is then $O(N^2)$, like
//! that of DAQP's dense $M$ divided by the stage count, instead of the
//! $O(r^2)$ of a Gram matrix.
//!
//! Step 3 needs the slack of every row. It is evaluated only for rows that
//! might be violated: the others are proven satisfied by
//! $d_i - M_i u \ge d_i - \|u\|$, or by a lower bound recorded when the slack
//! was last evaluated and carried over with the distance $u$ has moved since
//! and the change of $d_i$ (both lowered by a rounding allowance), so the row
//! chosen is the one a full scan would choose, bit for bit (checked against
//! a full scan in debug builds). In a receding-horizon loop, where $u$ moves
//! little from solve to solve, an iteration costs $O(|\mathcal A|^2 +
//! |\mathcal A|\,n + r)$ plus the rows near activity. An infeasibility
//! verdict is only returned when the certificate checks out numerically;
//! otherwise the status is [`Status::NumericalError`].
//!
//! Every kernel (the Cholesky factorization included) has a fixed order of
//! operations, written in this crate: a problem built on one machine and
//! loaded on another solves bit for bit alike.
//!
//! # Design
//! - [`Problem`] is the immutable set-up (`Send + Sync`, shared by `Arc`);
//!   [`Workspace`] is the mutable state of one user of it. All buffers are
//!   allocated by [`Workspace::new`]: a solve does not touch the heap.
//! - Outcomes are values ([`Status`] inside a [`Solution`]); only the set-up
//!   returns errors ([`SetupError`]); misuse (wrong lengths, a workspace of
//!   another problem) panics.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod error;
mod layout;
mod linalg;
mod problem;
mod settings;
mod solution;
mod workspace;

pub use error::{Matrix, SetupError};
pub use layout::StagedRows;
pub use problem::{Layout, Problem};
pub use settings::{Settings, WarmStart};
pub use solution::{Solution, Status, Summary};
pub use workspace::Workspace;
