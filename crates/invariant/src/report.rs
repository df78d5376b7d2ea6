//! Progress, reports and verdicts: what comes out of the computations.
//!
//! This module owns the results of [`crate::max_rpi`], [`crate::max_rci`]
//! and [`crate::grow_rci`]: the [`Progress`] handed to the progress callback
//! after every iteration, the [`Report`] with its typed [`Termination`]
//! reason, the [`Method`] that produced the set and the [`Restart`] of the
//! incremental engine; the [`Verdict`] (with its [`Witness`]) of the
//! verifiers ([`crate::verify_rpi`], [`crate::verify_rci`], ...); and the
//! [`Bracket`] (with its [`VolumeRatio`]) of [`crate::bracket()`]; and the
//! [`Structure`] a set was computed with. What goes
//! in is in [`crate::options`]. It depends on no other module of the crate.

use faer::Col;
use polytope::Polytope;
use std::time::Duration;

/// The algorithm that produced a set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Maximal RPI set of a closed loop by Gilbert–Tan's recursion with the
    /// finite-determination test ([`crate::max_rpi`]).
    GilbertTan,
    /// Maximal RCI set by $\Omega \leftarrow \Omega \cap \mathrm{Pre}(\Omega)$
    /// ([`crate::max_rci`]).
    OutsideIn,
    /// RCI set grown by $K \leftarrow \mathcal X \cap \mathrm{Pre}(K)$ from an
    /// RCI seed ([`crate::grow_rci`]).
    InsideOut,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::GilbertTan => "Gilbert–Tan",
            Method::OutsideIn => "outside-in",
            Method::InsideOut => "inside-out",
        })
    }
}

/// How a set was computed with respect to the block structure of the
/// problem (`crate::structure`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Structure {
    /// On the whole state: the problem does not split, or splitting was
    /// turned off ([`crate::Options::exploit_structure`]).
    #[default]
    Whole,
    /// The product of the blocks' sets, each computed on its own: exact,
    /// since dynamics, constraints, inputs and disturbance all split.
    Product {
        /// State coordinates of each block.
        blocks: Vec<Vec<usize>>,
    },
    /// The dynamics, inputs and disturbance split but rows of the
    /// constraint set couple the blocks: the product of the blocks' sets
    /// without the coupling rows (an outer bound of the maximal set) was
    /// intersected with the constraints and used as the starting set of the
    /// outside-in iteration, which then ran on the whole state.
    ProductSeed {
        /// State coordinates of each block.
        blocks: Vec<Vec<usize>>,
        /// The coupling rows (indices into the irredundant constraint set).
        coupling_rows: Vec<usize>,
    },
}

impl std::fmt::Display for Structure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sizes = |b: &[Vec<usize>]| {
            b.iter().map(|s| s.len().to_string()).collect::<Vec<_>>().join(" + ")
        };
        match self {
            Structure::Whole => f.write_str("whole state"),
            Structure::Product { blocks } => {
                write!(f, "product of {} blocks ({} states; exact)", blocks.len(), sizes(blocks))
            }
            Structure::ProductSeed { blocks, coupling_rows } => write!(
                f,
                "product of {} blocks ({} states) as the outer-bound seed, {} coupling row{} \
                 intersected and iterated on the whole state",
                blocks.len(),
                sizes(blocks),
                coupling_rows.len(),
                if coupling_rows.len() == 1 { "" } else { "s" }
            ),
        }
    }
}

/// Why an iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Termination {
    /// The convergence test passed up to [`crate::Options::tol`].
    Converged,
    /// [`crate::Options::max_iter`] iterations were performed.
    MaxIterations,
    /// [`crate::Options::time_budget`] was exhausted.
    TimeBudget,
    /// The progress callback returned [`std::ops::ControlFlow::Break`].
    Stopped,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Termination::Converged => "converged",
            Termination::MaxIterations => "iteration cap reached",
            Termination::TimeBudget => "time budget exhausted",
            Termination::Stopped => "stopped by the caller",
        })
    }
}

/// What the progress callback sees after every iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// The running algorithm.
    pub method: Method,
    /// Iterations completed so far, those of a run abandoned by a
    /// [`Restart`] included: the count never goes back.
    pub iterations: usize,
    /// Index $k$ of the current iterate ($\Omega_k$, $K_k$ or $O_k$): equal
    /// to `iterations`, but after a restart, where it counts from the
    /// restart's starting set again.
    pub iterate: usize,
    /// Irredundant rows of the current iterate.
    pub facets: usize,
    /// Largest violation of the convergence test in this iteration (a
    /// distance; at most `tol` once converged).
    pub residual: f64,
    /// Time since the computation started.
    pub elapsed: Duration,
    /// Set when the iterations run again from the starting set on another
    /// path (see [`Restart`]).
    pub restart: Option<Restart>,
}

/// A restart of [`crate::max_rci`]: the incremental engine could not
/// certify a step, and the iteration ran again from $\Omega_0 = \mathcal X$
/// on the path of [`crate::Projection::FourierMotzkin`] (each iteration
/// projects the whole lifted set, by [`crate::Options::projection`], and tests the rows of
/// $\mathrm{Pre}$ against the iterate by LP).
///
/// The abandoned iterates are outer bounds like any other, but they are not
/// reported: the report's iterates, iterations and facets are the
/// restarted run's.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Restart {
    /// Iterations the incremental engine completed before it gave up.
    pub after: usize,
    /// Why it gave up: the error of the step it could not certify
    /// ([`polytope::Error::Unbounded`] for a facet of the lifted set left
    /// without neighbours, [`polytope::Error::Lp`] for an LP without a
    /// certified answer).
    pub reason: polytope::Error,
}

impl std::fmt::Display for Restart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the incremental engine gave up after {} iteration{} ({}): restarted from the \
             constraint set with a whole projection per iteration",
            self.after,
            if self.after == 1 { "" } else { "s" },
            self.reason
        )
    }
}

/// The result of an invariant-set computation.
///
/// For [`Method::GilbertTan`] and [`Method::OutsideIn`] a `Report` always has
/// `termination == Converged` (a non-converged iterate comes back as
/// [`crate::Error::NotConverged`]); for [`Method::InsideOut`] any termination
/// is possible and `set` is robust control invariant in every case.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The invariant set, with redundant rows removed.
    pub set: Polytope,
    /// Why the computation ended.
    pub termination: Termination,
    /// Which algorithm produced `set`.
    pub method: Method,
    /// Iterations performed: the number of iterates after the starting set
    /// that were computed and kept (for Gilbert–Tan, steps that appended
    /// rows; for outside-in, applications of $\mathrm{Pre}$ that cut the
    /// set; for inside-out, applications of $\mathrm{Pre}$, including the
    /// one that confirmed the fixed point). See
    /// [`Report::determinedness_index`] for the literature's count.
    pub iterations: usize,
    /// Gilbert and Tan's determinedness index $t^\star$ (Gilbert & Tan 1991;
    /// Kolmanovsky & Gilbert 1998): the smallest $t$ with
    /// $O_t = O_{t+1}$, so that $O_\infty = O_{t^\star}$; for the RCI
    /// iterations the same index of their iterates ($\Omega_t =
    /// \Omega_{t+1}$, resp. $K_t = K_{t+1}$). `None` unless converged.
    ///
    /// Conventions: deciding $t^\star$ takes $t^\star + 1$ passes of row
    /// tests (the last one confirms that nothing changes), see
    /// [`Report::passes`]. For [`Method::GilbertTan`] and
    /// [`Method::OutsideIn`] `iterations == t*`; for [`Method::InsideOut`]
    /// `iterations == t* + 1` (its last iteration is the confirming pass).
    pub determinedness_index: Option<usize>,
    /// For [`Method::OutsideIn`], the exact verdict of
    /// [`crate::verify_rci`] on the result (computed from the
    /// $\mathrm{Pre}$ of the final iterate); for [`Method::GilbertTan`], that
    /// of [`crate::verify_rpi`]; `None` for [`Method::InsideOut`], whose
    /// iterates are RCI by construction.
    pub verdict: Option<Verdict>,
    /// Irredundant rows of each iterate: `facets[0]` is the starting set,
    /// `facets[k]` the `k`-th iterate (for Gilbert–Tan, rows kept after
    /// pruning the new ones; the last entry is the irredundant count of
    /// `set`).
    pub facets: Vec<usize>,
    /// Largest violation of the convergence test at the last iteration: at
    /// most `tol` when converged (`-∞` when every test was decided by a
    /// bounding box without an LP). It is at solver-noise level or negative
    /// for a finitely determined set, and positive up to `tol` for one that
    /// converges only geometrically: such an outside-in set is invariant only
    /// up to that distance (see [`crate::max_rci`]).
    pub residual: f64,
    /// Wall-clock time.
    pub elapsed: Duration,
    /// For [`crate::max_rci_bracket`], the gap between `set` (certified) and
    /// an outer bound of the maximal RCI set; `None` otherwise.
    pub bracket: Option<Bracket>,
    /// For [`crate::max_rci`], the restart on the Fourier–Motzkin path when
    /// the incremental engine gave up (`iterations` and `facets` are then
    /// the restarted run's); `None` otherwise.
    pub restart: Option<Restart>,
    /// Whether the set is a product of the blocks' sets, or was seeded by
    /// one ([`Structure`]).
    pub structure: Structure,
}

impl Report {
    /// Passes of row tests, the confirming one included: $t^\star + 1$ when
    /// converged (some tools report this number as their iteration count),
    /// `None` otherwise.
    pub fn passes(&self) -> Option<usize> {
        self.determinedness_index.map(|t| t + 1)
    }
}

/// Where the worst margin of a verification was found.
#[derive(Debug, Clone, PartialEq)]
pub enum Witness {
    /// A row of the candidate set (or, for [`crate::verify_feedback`], of the input
    /// polytope when `input_row` is true).
    Row {
        /// Row index.
        row: usize,
        /// Whether the row belongs to the input polytope rather than the set.
        input_row: bool,
    },
    /// The facet of $\mathrm{Pre}(C)$ with the smallest margin
    /// (from [`crate::verify_rci`] when the property holds).
    PreFacet {
        /// Its unit normal $p$.
        normal: Col<f64>,
        /// Its right-hand side $q$.
        rhs: f64,
        /// A maximizer of $p^\top z$ over $C$.
        point: Col<f64>,
    },
    /// A point of the candidate set.
    Point {
        /// The point $z$.
        point: Col<f64>,
        /// The best input found for it (`None` for systems without inputs).
        input: Option<Col<f64>>,
    },
}

/// The outcome of a verification.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Whether the property holds (up to the tolerance).
    pub holds: bool,
    /// The smallest slack over everything checked: a distance, positive when
    /// strictly satisfied, negative when violated.
    pub worst_margin: f64,
    /// Where the worst margin occurs.
    pub witness: Witness,
}

/// The measured gap between a certified inner set $C$ and an outer bound $O$
/// of the maximal set, as computed by [`crate::bracket()`]: $\lambda^\star
/// \ge 1$ and a zero shortfall say that $C = O$ up to the tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Bracket {
    /// $\lambda^\star$: the outer set, shrunk towards the inner set's
    /// Chebyshev centre by this factor, fits in the inner set.
    pub shrink: f64,
    /// Largest $h_O(p) - h_C(p)$ over the outer set's unit facet normals
    /// $p$ (a distance, $\ge 0$ up to round-off when $C \subseteq O$).
    pub shortfall: f64,
    /// The volume ratio $\mathrm{vol}(C)/\mathrm{vol}(O)$ by Monte Carlo.
    pub volume: VolumeRatio,
}

/// A Monte Carlo estimate of a volume ratio with its 95 % Wilson interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeRatio {
    /// Points drawn in the outer set.
    pub samples: usize,
    /// Of which in the inner set.
    pub inside: usize,
    /// `inside / samples`.
    pub estimate: f64,
    /// Lower end of the 95 % Wilson score interval.
    pub lo: f64,
    /// Upper end of the 95 % Wilson score interval.
    pub hi: f64,
}

impl VolumeRatio {
    /// The estimate and its 95 % Wilson score interval for `inside` of
    /// `samples` draws.
    ///
    /// # Example
    /// ```
    /// let v = invariant::VolumeRatio::from_counts(100, 100);
    /// assert_eq!(v.estimate, 1.0);
    /// assert!(v.lo > 0.96 && v.hi == 1.0);
    /// ```
    pub fn from_counts(inside: usize, samples: usize) -> Self {
        if samples == 0 {
            return VolumeRatio { samples, inside, estimate: f64::NAN, lo: 0.0, hi: 1.0 };
        }
        // z_{0.975} of the standard normal.
        const Z: f64 = 1.959_963_984_540_054;
        let n = samples as f64;
        let p = inside as f64 / n;
        let z2 = Z * Z;
        let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
        let half = Z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
        VolumeRatio {
            samples,
            inside,
            estimate: p,
            lo: (centre - half).max(0.0),
            hi: (centre + half).min(1.0),
        }
    }
}
