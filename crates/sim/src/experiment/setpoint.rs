//! `[setpoint]` in an experiment: the checks of $(x_s, u_s)$ against the
//! plant and the sets, the problem in deviation coordinates, and the
//! admissibility of the set-point for every mode once the tables exist.
//!
//! The offline problem is built for $\mathcal S - x_s$ and $\mathcal U -
//! u_s$ (the error and disturbance sets, the weights and the plant
//! unchanged: the plant is linear and $(x_s, u_s)$ steady for every delay),
//! and the tables carry $(x_s, u_s)$ ([`anytime::OperatingPoint`]), so the
//! controller takes raw estimates and returns raw inputs. Theorem 2 holds
//! for the deviations, hence $x = x_s + \tilde x \in \mathcal S$ and $u =
//! u_s + \tilde u \in \mathcal U$ in the plant's coordinates, which the
//! closed loop, the traces and the figures use throughout.

use anytime::{OperatingPoint, Tables};
use faer::Col;
use polytope::{Polytope, Tol};

use super::prepare::{check_magnitudes, check_vec};
use crate::scenario::{FieldPath, R, Reason, Scenario, ScenarioError, invalid, to_col};

impl Scenario {
    /// The operating point of `[setpoint]` (`None` without one): $x_s$ of
    /// length $n$, finite, below the magnitude limit, strictly inside
    /// $\mathcal S$, a steady state of the plant with $u_s$ (given or
    /// computed, [`Scenario::steady_input`]) in $\mathcal U$.
    ///
    /// # Errors
    /// Field-path errors at `setpoint.x` and `setpoint.u`.
    pub(super) fn operating_point(&self, s: &Polytope, u: &Polytope) -> R<Option<OperatingPoint>> {
        let Some(sp) = &self.setpoint else { return Ok(None) };
        let p = FieldPath::key("setpoint");
        let (n, m) = (self.n(), self.m());
        check_vec(&p.then("x"), &sp.x, n)?;
        check_magnitudes(&p.then("x"), &sp.x, "the deviations from the set-point")?;
        if let Some(given) = &sp.u {
            check_vec(&p.then("u"), given, m)?;
            check_magnitudes(&p.then("u"), given, "the deviations from the set-point")?;
        }
        let names = self.plant.names();
        // Strictly inside S: every row with a margin above the tolerance.
        let x = to_col(&sp.x);
        let margins = s.b() - s.a() * &x;
        let (row, margin) = margins
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::INFINITY), |acc, (i, v)| if v < acc.1 { (i, v) } else { acc });
        if margin.partial_cmp(&Tol::DEFAULT.abs).is_none_or(|o| o.is_le()) {
            let a: Vec<f64> = (0..n).map(|j| s.a()[(row, j)]).collect();
            let bound = names.state_row(&a, s.b()[row]);
            return Err(invalid(p.then("x"), Reason::NotInterior { bound, margin }));
        }
        let u_s = self.steady_input(sp)?;
        let uc = to_col(&u_s);
        if !u.contains(uc.as_ref(), Tol::DEFAULT) {
            let r = u.a() * &uc - u.b();
            let (row, violation) =
                r.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |acc, (i, v)| {
                    if v > acc.1 { (i, v) } else { acc }
                });
            let a: Vec<f64> = (0..m).map(|j| u.a()[(row, j)]).collect();
            let bound = names.input_row(&a, u.b()[row]);
            let input = format!(
                "[{}]",
                u_s.iter().map(|v| mpc::names::number(*v)).collect::<Vec<_>>().join(", ")
            );
            let reason =
                Reason::SteadyInputOutside { input, given: sp.u.is_some(), bound, violation };
            return Err(invalid(p.then("u"), reason));
        }
        let op = OperatingPoint::new(x, uc)
            .map_err(|_| invalid(p.then("x"), Reason::NonFinite { index: 0, value: f64::NAN }))?;
        Ok(Some(op))
    }
}

/// `set − c`: the rows of `set` with right-hand sides $b - A c$.
pub(super) fn translated(set: &Polytope, c: &Col<f64>) -> polytope::Result<Polytope> {
    let b = set.b() - set.a() * c;
    Polytope::new(set.a().to_owned(), b)
}

/// The error of a set-point around which mode `x.mode`'s sets are empty.
pub(super) fn inadmissible(x: &anytime::Exclusion) -> ScenarioError {
    let detail = format!(
        "its sets around the set-point are empty ({} at {}); move the set-point away from the \
         bounds or remove the mode",
        x.cause, x.stage
    );
    let field = FieldPath::key("setpoint").then("x");
    invalid(field, Reason::SetpointInadmissible { mode: x.mode, detail })
}

/// Every mode must survive the build in the deviations (a mode whose
/// tightened or terminal set is empty around the set-point is not
/// admissible), and its first problem at the set-point itself (deviation
/// 0, $u_{-1} = u_s$, the mode's own ε) must be feasible.
///
/// # Errors
/// [`Reason::SetpointInadmissible`] at `setpoint.x`, naming the mode and
/// the constraint by its meaning.
pub(super) fn check_admissible(scenario: &Scenario, tables: &Tables) -> R<()> {
    if tables.operating_point().is_none() {
        return Ok(());
    }
    let cfg = tables.config();
    let (x0, u0) = (Col::<f64>::zeros(cfg.plant.nx()), Col::<f64>::zeros(cfg.plant.nu()));
    let names = scenario.plant.names();
    let field = FieldPath::key("setpoint").then("x");
    for (mode, m) in tables.modes().iter().enumerate() {
        // A mode whose sets are empty in the deviations is not admissible:
        // no problem of it is feasible around the set-point.
        if let Some(x) = tables.exclusion(mode) {
            return Err(inadmissible(x));
        }
        let Some(qp) = tables.qp(mode, mode) else { continue };
        let found = qp.infeasibility(x0.as_ref(), u0.as_ref(), m.eps).map_err(|e| {
            let detail = format!("its first problem could not be analysed ({e})");
            invalid(field.clone(), Reason::SetpointInadmissible { mode, detail })
        })?;
        if let Some(d) = found {
            let detail = format!(
                "its first problem at the set-point itself (deviation 0, u_-1 = u_s, ε of the \
                 mode) is infeasible: {}",
                d.describe(&names)
            );
            return Err(invalid(field, Reason::SetpointInadmissible { mode, detail }));
        }
    }
    Ok(())
}
