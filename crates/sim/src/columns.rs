//! The columns of `trace.csv`, declared once: a leaf of the crate.
//!
//! This module owns [`TraceColumn`]: one column of the trace, or one family
//! of columns (one per state, per input or per mode, [`Repeat`]). Each
//! variant's documentation is what the column holds, [`TraceColumn::name`]
//! and [`TraceColumn::repeat`] are its name and its family, and
//! [`TraceColumn::ALL`] is the file order. The CSV header, the CSV lines and
//! the typed columns (module `output`), Python's `Trace.columns()` and the
//! keys of `Trace.run()`, and the list in README.md (held to it by a test)
//! all come from here.

/// How many columns of the file a [`TraceColumn`] spans, and their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Repeat {
    /// One column, named by the column's name.
    One,
    /// One per state: `<name>_1` … `<name>_n`.
    PerState,
    /// One per input: `<name>_1` … `<name>_m`.
    PerInput,
    /// One per mode: `<name>_1` … `<name>_K`.
    PerMode,
}

/// A column, or a family of columns, of `trace.csv` (one row per step and
/// controller). Numbers are written in Rust's shortest round-trip form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TraceColumn {
    /// The controller: `anytime` or `fixed-mode-<i>`.
    Controller,
    /// The step k.
    K,
    /// The mode in force at step k (1-based).
    Mode,
    /// The true state $x_k$, one column per state.
    X,
    /// The estimate $\hat x_k$, one column per state.
    XHat,
    /// The input $u_k$, one column per input.
    U,
    /// $\ell(x_k, u_k)$ on the true state.
    Cost,
    /// $\alpha\pi(\delta_k)$.
    EstimationCost,
    /// Whether the controller returned an input.
    Feasible,
    /// Why a step without an input held it although it was not infeasible:
    /// `estimate-missing`, `estimate-late`, `estimate-non-finite` or
    /// `no-verdict` (a capped or failed solve); empty otherwise. A step with
    /// `feasible = false` and an empty `held` was infeasible.
    Held,
    /// The margin of $x_k$ in $\mathcal S$.
    StateMargin,
    /// The margin of $u_k$ in $\mathcal U$.
    InputMargin,
    /// Whether the input is the shifted plan of eq. (15).
    Fallback,
    /// The injected faults of the step joined by `+` (empty for none).
    Faults,
    /// What the controller detected: `missing`, `late` or `non-finite`
    /// (empty for none).
    EstimateFault,
    /// The wall time of the controller's step (µs).
    StepTimeUs,
    /// The wall time of the controller's preparation phase after the step
    /// (µs; `anytime::Controller::prepare`, not part of the delay).
    PrepareTimeUs,
    /// The active-set iterations of the step's QP solves, summed over the
    /// modes.
    QpIterations,
    /// Per mode i, the total $J^\star + \alpha\pi(\delta_i)$ the controller
    /// found for mode i at that step (empty when that problem was
    /// infeasible or not solved).
    ModeCosts,
}

impl TraceColumn {
    /// Every column, in file order.
    pub const ALL: [TraceColumn; 19] = [
        TraceColumn::Controller,
        TraceColumn::K,
        TraceColumn::Mode,
        TraceColumn::X,
        TraceColumn::XHat,
        TraceColumn::U,
        TraceColumn::Cost,
        TraceColumn::EstimationCost,
        TraceColumn::Feasible,
        TraceColumn::Held,
        TraceColumn::StateMargin,
        TraceColumn::InputMargin,
        TraceColumn::Fallback,
        TraceColumn::Faults,
        TraceColumn::EstimateFault,
        TraceColumn::StepTimeUs,
        TraceColumn::PrepareTimeUs,
        TraceColumn::QpIterations,
        TraceColumn::ModeCosts,
    ];

    /// The name and the family of each column: the one place they are
    /// written.
    const fn decl(self) -> (&'static str, Repeat) {
        use Repeat::{One, PerInput, PerMode, PerState};
        match self {
            TraceColumn::Controller => ("controller", One),
            TraceColumn::K => ("k", One),
            TraceColumn::Mode => ("mode", One),
            TraceColumn::X => ("x", PerState),
            TraceColumn::XHat => ("xhat", PerState),
            TraceColumn::U => ("u", PerInput),
            TraceColumn::Cost => ("cost", One),
            TraceColumn::EstimationCost => ("estimation_cost", One),
            TraceColumn::Feasible => ("feasible", One),
            TraceColumn::Held => ("held", One),
            TraceColumn::StateMargin => ("state_margin", One),
            TraceColumn::InputMargin => ("input_margin", One),
            TraceColumn::Fallback => ("fallback", One),
            TraceColumn::Faults => ("faults", One),
            TraceColumn::EstimateFault => ("estimate_fault", One),
            TraceColumn::StepTimeUs => ("step_time_us", One),
            TraceColumn::PrepareTimeUs => ("prepare_time_us", One),
            TraceColumn::QpIterations => ("qp_iterations", One),
            TraceColumn::ModeCosts => ("J", PerMode),
        }
    }

    /// The name: of the file column, or the stem of a family's (`x` for
    /// `x_1` … `x_n`).
    pub const fn name(self) -> &'static str {
        self.decl().0
    }

    /// How many file columns it spans.
    pub const fn repeat(self) -> Repeat {
        self.decl().1
    }

    /// The number of its file columns for `n` states, `m` inputs and
    /// `modes` modes.
    pub fn width(self, n: usize, m: usize, modes: usize) -> usize {
        match self.repeat() {
            Repeat::One => 1,
            Repeat::PerState => n,
            Repeat::PerInput => m,
            Repeat::PerMode => modes,
        }
    }

    /// The names of its file columns for `n` states, `m` inputs and `modes`
    /// modes, numbered (`x_1` … `x_n` for a family, 1-based).
    pub fn names(self, n: usize, m: usize, modes: usize) -> Vec<String> {
        let numbers = |count: usize| (1..=count).map(|i| i.to_string()).collect::<Vec<_>>();
        self.labelled(&numbers(n), &numbers(m), modes)
    }

    /// The names of its file columns with the states' and the inputs' labels
    /// ([`column_labels`]): `x_<label>` for the states' family, `u_<label>`
    /// for the inputs', `J_1` … `J_K` for the modes' (modes are numbered
    /// from 1 everywhere).
    pub fn labelled(self, states: &[String], inputs: &[String], modes: usize) -> Vec<String> {
        let family = |labels: &[String]| -> Vec<String> {
            labels.iter().map(|l| format!("{}_{l}", self.name())).collect()
        };
        match self.repeat() {
            Repeat::One => vec![self.name().to_owned()],
            Repeat::PerState => family(states),
            Repeat::PerInput => family(inputs),
            Repeat::PerMode => (1..=modes).map(|i| format!("{}_{i}", self.name())).collect(),
        }
    }

    /// The name as a documentation lists it: the name, or `<name>_*` for a
    /// family.
    pub fn pattern(self) -> String {
        match self.repeat() {
            Repeat::One => self.name().to_owned(),
            _ => format!("{}_*", self.name()),
        }
    }
}

/// The labels of a family's columns: the declared names (`[plant] states`
/// or `inputs`) when there is one per member, else the numbers 1 … `count`.
/// The paper's plant declares `px, py, vx, vy` and `ax, ay`, so its trace
/// has `x_px` … `xhat_vy`, `u_ax`, `u_ay`; a plant without names has
/// `x_1` … `x_n`.
pub fn column_labels(declared: &[String], count: usize) -> Vec<String> {
    if declared.len() == count {
        declared.to_vec()
    } else {
        (1..=count).map(|i| i.to_string()).collect()
    }
}
