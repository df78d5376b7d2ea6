//! The names and units of a plant's states and inputs, and the one
//! formatter of a constraint row by its meaning.
//!
//! Every message that mentions a row of $\mathcal S$, $\mathcal U$,
//! $\mathcal Z = \mathcal S \times \mathcal U$, a tightened set or a
//! terminal set names it by what it bounds, through [`Names::state_row`],
//! [`Names::input_row`] or [`Names::z_row`]: a row on one coordinate reads
//! as a bound of that coordinate (`omega ≤ 2 rad/s`, `v ≥ -12 V`), any
//! other row as its linear form (`0.707·theta + 0.707·omega ≤ 2.3`). The
//! coordinates of $z = (x, u_{-})$ are the states, then the inputs.
//!
//! A name that is not given is `x1`…`xn` for the states and `u1`…`um` for
//! the inputs (1-based, as in the paper); a missing or empty unit is none.

use serde::{Deserialize, Serialize};

/// Names (and optional units) of the states and inputs.
///
/// Every list may be shorter than the plant (or empty, as
/// [`Names::default`]): the missing entries take the default names.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Names {
    /// Names of the states, in order.
    pub states: Vec<String>,
    /// Names of the inputs, in order.
    pub inputs: Vec<String>,
    /// Units of the states (`""`: none).
    pub state_units: Vec<String>,
    /// Units of the inputs (`""`: none).
    pub input_units: Vec<String>,
}

/// Coefficients below this fraction of a row's largest are not written.
const NEGLIGIBLE: f64 = 1e-9;

impl Names {
    /// The default names of a plant with `n` states and `m` inputs:
    /// `x1`…`xn`, `u1`…`um`, no units.
    pub fn numbered(n: usize, m: usize) -> Self {
        Names {
            states: (0..n).map(|i| default_name("x", i)).collect(),
            inputs: (0..m).map(|i| default_name("u", i)).collect(),
            state_units: Vec::new(),
            input_units: Vec::new(),
        }
    }

    /// The name of state `i` (0-based).
    pub fn state(&self, i: usize) -> String {
        named(&self.states, i, "x")
    }

    /// The name of input `i` (0-based).
    pub fn input(&self, i: usize) -> String {
        named(&self.inputs, i, "u")
    }

    /// The unit of state `i`, if any.
    pub fn state_unit(&self, i: usize) -> Option<&str> {
        unit(&self.state_units, i)
    }

    /// The unit of input `i`, if any.
    pub fn input_unit(&self, i: usize) -> Option<&str> {
        unit(&self.input_units, i)
    }

    /// The name of state `i` with its unit: `theta (rad)`.
    pub fn state_axis(&self, i: usize) -> String {
        with_unit(self.state(i), self.state_unit(i))
    }

    /// The name of input `i` with its unit: `v (V)`.
    pub fn input_axis(&self, i: usize) -> String {
        with_unit(self.input(i), self.input_unit(i))
    }

    /// The row $a^\top x \le b$ on the states, by its meaning.
    pub fn state_row(&self, a: &[f64], b: f64) -> String {
        let coords: Vec<(String, Option<&str>)> =
            (0..a.len()).map(|i| (self.state(i), self.state_unit(i))).collect();
        row_text(&coords, a, b)
    }

    /// The row $a^\top u \le b$ on the inputs, by its meaning.
    pub fn input_row(&self, a: &[f64], b: f64) -> String {
        let coords: Vec<(String, Option<&str>)> =
            (0..a.len()).map(|i| (self.input(i), self.input_unit(i))).collect();
        row_text(&coords, a, b)
    }

    /// The row $a^\top z \le b$ on $z = (x, u)$ with `n` states, by its
    /// meaning (the coordinates after the states are the inputs).
    pub fn z_row(&self, n: usize, a: &[f64], b: f64) -> String {
        let coords: Vec<(String, Option<&str>)> = (0..a.len())
            .map(|i| {
                if i < n {
                    (self.state(i), self.state_unit(i))
                } else {
                    (self.input(i - n), self.input_unit(i - n))
                }
            })
            .collect();
        row_text(&coords, a, b)
    }
}

impl Names {
    /// The row $a^\top (x_k, u_{k-1}, u_k) \le b$ of [`crate::MixedRows`]
    /// with `n` states and `m` inputs, by its meaning: a rate limit on one
    /// input reads `rate of v ≤ 0.5 V` (per step: $u_k - u_{k-1}$), any
    /// other row its linear form over the states, `v(k-1)` and `v(k)`.
    pub fn mixed_row(&self, n: usize, m: usize, a: &[f64], b: f64) -> String {
        let largest = a.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let live: Vec<usize> =
            (0..a.len()).filter(|&i| a[i].abs() > NEGLIGIBLE * largest).collect();
        if let &[p, c] = live.as_slice()
            && p >= n
            && p < n + m
            && c == p + m
            && (a[p] + a[c]).abs() <= NEGLIGIBLE * largest
        {
            let i = p - n;
            let coords = [(format!("rate of {}", self.input(i)), self.input_unit(i))];
            return row_text(&coords, &[a[c]], b);
        }
        let coords: Vec<(String, Option<&str>)> = (0..a.len())
            .map(|i| match i {
                i if i < n => (self.state(i), self.state_unit(i)),
                i if i < n + m => (format!("{}(k-1)", self.input(i - n)), self.input_unit(i - n)),
                i => (format!("{}(k)", self.input(i - n - m)), self.input_unit(i - n - m)),
            })
            .collect();
        row_text(&coords, a, b)
    }
}

fn default_name(prefix: &str, i: usize) -> String {
    format!("{prefix}{}", i + 1)
}

fn named(names: &[String], i: usize, prefix: &str) -> String {
    names.get(i).filter(|s| !s.is_empty()).cloned().unwrap_or_else(|| default_name(prefix, i))
}

fn unit(units: &[String], i: usize) -> Option<&str> {
    units.get(i).map(String::as_str).filter(|u| !u.is_empty())
}

fn with_unit(name: String, unit: Option<&str>) -> String {
    match unit {
        Some(u) => format!("{name} ({u})"),
        None => name,
    }
}

/// `a·z ≤ b` over named coordinates: a bound of one coordinate (with its
/// unit) when one coefficient is not negligible, else the linear form.
fn row_text(coords: &[(String, Option<&str>)], a: &[f64], b: f64) -> String {
    let largest = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let terms: Vec<usize> =
        (0..a.len()).filter(|&i| a[i].abs() > NEGLIGIBLE * largest && a[i] != 0.0).collect();
    match terms.as_slice() {
        [] => format!("0 ≤ {}", number(b)),
        &[i] => {
            let (name, unit) = &coords[i];
            let (op, bound) = if a[i] > 0.0 { ("≤", b / a[i]) } else { ("≥", b / a[i]) };
            match unit {
                Some(u) => format!("{name} {op} {} {u}", number(bound)),
                None => format!("{name} {op} {}", number(bound)),
            }
        }
        _ => {
            let mut s = String::new();
            for (k, &i) in terms.iter().enumerate() {
                let c = a[i];
                let sign = match (k, c < 0.0) {
                    (0, false) => "",
                    (0, true) => "-",
                    (_, false) => " + ",
                    (_, true) => " - ",
                };
                s.push_str(sign);
                if (c.abs() - 1.0).abs() > 1e-12 {
                    s.push_str(&number(c.abs()));
                    s.push('·');
                }
                s.push_str(&coords[i].0);
            }
            format!("{s} ≤ {}", number(b))
        }
    }
}

/// A number with four significant digits, without trailing zeros
/// (`2.3`, `-12`, `0.7071`, `1.5e-7`).
pub fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        let decimals = (3.0 - mag).max(0.0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
        if s == "-0" { "0".to_owned() } else { s.to_owned() }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => {
                let m =
                    if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
