//! The names and units of the states and inputs (`[plant] states`,
//! `inputs`, `state_units`, `input_units`): their checks, the scenario's
//! [`mpc::Names`] with the defaults filled in, and the shape of `plant.b`
//! (whose columns are the inputs).
//!
//! Names are optional; when given, there is one per state (`states`) or per
//! input (`inputs`), each non-empty and unique among the states and inputs
//! together (a row of $\mathcal Z$ mixes both). Units are optional too; when
//! given, there is one per state or per input (`""` for none).

use super::error::{FieldPath, Reason, invalid};
use super::{R, Scenario};

impl Scenario {
    /// The names and units of the states and inputs, every missing name
    /// filled in (`x1`…`xn`, `u1`…`um`).
    pub fn names(&self) -> mpc::Names {
        let (n, m) = (self.n(), self.m());
        let given = self.plant.names();
        mpc::Names {
            states: (0..n).map(|i| given.state(i)).collect(),
            inputs: (0..m).map(|i| given.input(i)).collect(),
            ..given
        }
    }

    /// The checks of `plant.states`, `plant.inputs`, `plant.state_units`
    /// and `plant.input_units` for a plant of `n` states and `m` inputs.
    pub(crate) fn check_names(&self, n: usize, m: usize) -> R<()> {
        let plant = FieldPath::key("plant");
        let p = &self.plant;
        let lists = [
            ("states", &p.states, n, "state"),
            ("inputs", &p.inputs, m, "input"),
            ("state_units", &p.state_units, n, "state"),
            ("input_units", &p.input_units, m, "input"),
        ];
        for (key, list, expected, per) in lists {
            if !list.is_empty() && list.len() != expected {
                let reason = Reason::PerItem { expected, found: list.len(), per };
                return Err(invalid(plant.then(key), reason));
            }
        }
        // Names: non-empty, unique across the states and the inputs.
        let mut seen: Vec<(&str, &'static str, usize)> = Vec::new();
        for (key, list) in [("states", &p.states), ("inputs", &p.inputs)] {
            for (i, name) in list.iter().enumerate() {
                let field = plant.then(key).at(i);
                if name.trim().is_empty() {
                    return Err(invalid(field, Reason::EmptyName));
                }
                if let Some(&(_, k, j)) = seen.iter().find(|(s, _, _)| *s == name.as_str()) {
                    let reason =
                        Reason::DuplicateName { name: name.clone(), first: format!("{k}[{j}]") };
                    return Err(invalid(field, reason));
                }
                seen.push((name, key, i));
            }
        }
        Ok(())
    }

    /// $B_c$ has $n$ rows and $m \ge 1$ columns (its first row's; a row of
    /// another length is `check_matrix`'s [`Reason::RowLength`]):
    /// [`Reason::MatrixShape`] otherwise; returns $m$.
    pub(crate) fn check_b_shape(&self, n: usize) -> R<usize> {
        let b = &self.plant.b;
        let m = b.first().map_or(0, Vec::len);
        if b.len() != n || m == 0 {
            let reason = Reason::MatrixShape {
                rows: n,
                cols: None,
                what: "one row per state, one column per input",
                found_rows: b.len(),
                found_cols: m,
            };
            return Err(invalid(FieldPath::key("plant").then("b"), reason));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests;
