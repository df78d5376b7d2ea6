//! Reports as text: what `rmpc sets` and `rmpc simulate` print.
//!
//! This module owns the wording of every report a front shows: the
//! command line prints these `Display` values, Python's `str()` returns
//! them, so the words are written once. [`RunTable`], [`ExclusionText`]
//! and [`CalibrationText`] are a run's (in `run`); [`BracketText`] is a
//! terminal set's bracket ([`crate::study::terminal_bracket`]); [`OfflineText`] is the
//! wording of an [`OfflineReport`]:
//! per mode its status, the empty set that excluded it (with the rows of its
//! Farkas certificate), or its data (the candidate gain K(δ), the
//! tightening of eq. 10 at a few stages, the terminal set of eq. 13 with its
//! method, facets and verified margin). The command line prints it; any
//! other front that shows the report reuses it.

mod run;

pub use run::{CalibrationText, ExclusionText, RunTable};

use crate::Scenario;
use crate::offline::{EmptyFinding, ModeReport, ModeStatus, OfflineReport, ReadyData};
use crate::offline::{TerminalReport, method_name};
use crate::scenario::{TerminalMethodSpec, TerminalSpec};
use std::fmt::{self, Display, Formatter};

/// The offline report of a scenario as text ([`Display`]).
///
/// # Example
/// ```no_run
/// let s = sim::Scenario::builtin("paper").unwrap();
/// let (r, _tables) = sim::offline::offline_report(&s, None, None).unwrap();
/// println!("{}", sim::report::OfflineText { scenario: &s, report: &r });
/// ```
#[derive(Debug, Clone, Copy)]
pub struct OfflineText<'a> {
    /// The scenario the report is of (its name, horizon and error norm).
    pub scenario: &'a Scenario,
    /// The report.
    pub report: &'a OfflineReport,
}

impl Display for OfflineText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let (s, r) = (self.scenario, self.report);
        writeln!(
            f,
            "scenario {}: {} modes, horizon N = {}, error norm {:?}",
            s.name,
            s.modes.len(),
            s.horizon,
            s.error_norm
        )?;
        for m in &r.modes {
            mode(f, m, &s.terminal)?;
        }
        let ready = r.ready_modes();
        writeln!(f)?;
        if ready.is_empty() {
            writeln!(f, "no mode remains: Algorithm 1 cannot run on this scenario")
        } else {
            writeln!(f, "modes that remain for Algorithm 1: {ready:?}")
        }
    }
}

/// One mode: its line, then why it was excluded or its data.
fn mode(f: &mut Formatter<'_>, m: &ModeReport, spec: &TerminalSpec) -> fmt::Result {
    writeln!(f)?;
    writeln!(
        f,
        "mode {} (δ = {} s, ε = {}): {}",
        m.mode,
        m.delay,
        m.eps,
        match m.status {
            ModeStatus::Ready => "ready",
            ModeStatus::Excluded => "EXCLUDED",
        }
    )?;
    if let Some(e) = &m.empty {
        empty(f, e)?;
        let last_ok = m.checks.iter().filter(|c| !c.empty).count();
        writeln!(
            f,
            "  {last_ok} sets before it are non-empty; no problem of this mode is feasible with this terminal set, so it is excluded"
        )?;
    }
    if let Some(d) = &m.data {
        gain_and_tightening(f, d)?;
        terminal(f, d)?;
        if let Some(why) = terminal_note(spec, &d.terminal) {
            writeln!(f, "  {why}")?;
        }
    }
    Ok(())
}

/// The empty set of an excluded mode and the rows that cannot all be met.
fn empty(f: &mut Formatter<'_>, e: &EmptyFinding) -> fmt::Result {
    match (e.conflict.is_empty(), e.violation) {
        (false, Some(v)) => {
            writeln!(
                f,
                "  empty set: {} — these rows cannot all be met (by {v:.4e}; Farkas certificate):",
                e.set
            )?;
            for c in &e.conflict {
                let mult = c.multiplier.map_or("—".to_owned(), |m| format!("{m:.3}"));
                writeln!(
                    f,
                    "    row {:>3}: {}  (tightened rhs {:.4e}, multiplier {mult})",
                    c.row, c.meaning, c.rhs
                )?;
            }
            Ok(())
        }
        _ => writeln!(f, "  empty set: {} — {}", e.set, e.row_meaning),
    }
}

/// The candidate gain K(δ) and the tightening of eq. (10) at stages 0, 1,
/// N/2 and N.
fn gain_and_tightening(f: &mut Formatter<'_>, d: &ReadyData) -> fmt::Result {
    writeln!(f, "  K(δ) (terminal / candidate gain, rows of u, columns of z = (x, u_prev)):")?;
    for row in &d.gain {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:>10.4}")).collect();
        writeln!(f, "    [{}]", cells.join(" "))?;
    }
    let nrows = d.tightening.first().map_or(0, |t| t.c.len());
    writeln!(
        f,
        "  tightening b − c_j − ε d_j − ε_k g_j over the {nrows} rows of Z (max over rows):"
    )?;
    let n = d.tightening.len();
    for j in [0usize, 1, n / 2, n - 1] {
        if let Some(t) = d.tightening.get(j) {
            let mx = |v: &[f64]| v.iter().copied().fold(0.0f64, f64::max);
            writeln!(
                f,
                "    j = {:>3}: max c = {:.4e}, max d = {:.4e}, max g = {:.4e}",
                t.stage,
                mx(&t.c),
                mx(&t.d),
                mx(&t.g)
            )?;
        }
    }
    Ok(())
}

/// The terminal set of eq. (13): method, iterations, facets, verified
/// margin and offline time.
fn terminal(f: &mut Formatter<'_>, d: &ReadyData) -> fmt::Result {
    let t = &d.terminal;
    write!(
        f,
        "  terminal set C(δ, ε): {}, {} iterations{}, {} facets",
        t.method,
        t.iterations,
        if t.method == "max-rpi-lqr" {
            format!(
                " (Gilbert–Tan determinedness index t* = {}; {} passes of row tests with the confirming one)",
                t.iterations,
                t.iterations + 1
            )
        } else {
            String::new()
        },
        t.facets
    )?;
    match t.verified_margin {
        Some(v) => writeln!(
            f,
            ", invariance verified (worst margin {v:.3e}; holds when ≥ −{:.0e}, the tolerance)",
            polytope::Tol::DEFAULT.abs
        )?,
        None => writeln!(f, ", not verified")?,
    }
    if let Some(s) = &t.structure {
        writeln!(f, "  block structure: {s}")?;
    }
    if let Some(sec) = t.seconds {
        writeln!(
            f,
            "  terminal set computed in {sec:.2} s (cached sets keep the time of the original run)"
        )?;
    }
    Ok(())
}

/// Why a terminal set is not the one the scenario asked for (a fallback),
/// or stopped at a cap: `None` when it is what was asked for.
fn terminal_note(spec: &TerminalSpec, t: &TerminalReport) -> Option<String> {
    let stopped = method_name(mpc::TerminalMethod::InsideOutGrowth { converged: false });
    let capped = t.method == stopped;
    let growth = || {
        if capped {
            format!(
                "inside-out growth from the LQR RPI set, stopped at its cap of {} steps \
                 (`terminal.growth_iter`) before a fixed point",
                spec.growth_iter
            )
        } else {
            format!("{} from the LQR RPI set", t.method)
        }
    };
    match spec.method {
        TerminalMethodSpec::MaxRci if t.method != method_name(mpc::TerminalMethod::MaxRci) => {
            Some(format!(
                "fell back: the scenario asks for max-rci, whose outside-in iteration did not \
                 converge within its cap of {} iterations (`terminal.max_iter`); this set is \
                 its fallback, {} (robust control invariant, verified above, but not the maximal set)",
                spec.max_iter,
                growth()
            ))
        }
        _ if capped => Some(format!(
            "stopped at a cap: {}; every iterate is RCI, so the set is valid but not the maximal \
             RCI set containing the seed",
            growth()
        )),
        _ => None,
    }
}

/// A mode's terminal-set bracket as one line ([`Display`]): between which
/// sets the maximal RCI set lies and how far the terminal set is from the
/// outer one.
#[derive(Debug, Clone, Copy)]
pub struct BracketText<'a> {
    /// The mode's number (from 1).
    pub mode: usize,
    /// The bracket.
    pub bracket: &'a crate::study::TerminalBracket,
    /// The budget the outside-in run had.
    pub budget: std::time::Duration,
}

impl Display for BracketText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let (o, b) = (&self.bracket.outer, &self.bracket.bracket);
        write!(f, "mode {}: ", self.mode)?;
        if o.converged {
            write!(
                f,
                "C ⊆ C∞, and C∞ is known: outside-in converged at iteration {} ({} facets, {:.2} s)",
                o.iterations,
                o.set.nrows(),
                o.elapsed.as_secs_f64()
            )?;
        } else {
            write!(
                f,
                "C ⊆ C∞ ⊆ Ω_{} (outside-in stopped by the budget of {} s after {:.2} s; {} facets, not invariant)",
                o.iterations,
                self.budget.as_secs_f64(),
                o.elapsed.as_secs_f64(),
                o.set.nrows()
            )?;
        }
        write!(
            f,
            "; the terminal set holds the bound shrunk by λ* = {:.4} about its centre, \
             falls short of it by up to {:.4e} (support gap over the bound's facets), and has {:.4} [{:.4}, {:.4}] \
             of its volume ({} samples)",
            b.shrink, b.shortfall, b.volume.estimate, b.volume.lo, b.volume.hi, b.volume.samples
        )
    }
}
