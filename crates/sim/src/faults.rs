//! Estimator and solver faults injected into the closed loop.
//!
//! A real anytime estimator can be late, absent or wrong, and a real-time
//! controller can run out of time. This module owns the `[faults]` table of a
//! scenario ([`FaultsSpec`]) and its seeded per-step draws ([`FaultDraws`]).
//! Every step draws the same number of random numbers from its own stream
//! (seed `faults.seed`, default the scenario's seed), so every controller of a
//! run meets the same faults at the same steps and the estimation errors are
//! those of the run without faults.
//!
//! | fault | what the loop does | detected by the controller |
//! |---|---|---|
//! | `missing` | delivers no estimate | yes: eq. (15) with $\hat w_k = 0$ |
//! | `late` | delivers the estimate `factor`·δ_k after the sampling instant | yes (latency > δ_k): as missing |
//! | `nan` | delivers an estimate of NaNs | yes (non-finite): as missing |
//! | `beyond_eps` | scales the error $e_k$ by `factor` > 1 (outside $\mathcal E(\varepsilon_k)$) | no: a violation of the assumption of Theorem 2, reported with the margins after it |
//! | `solver_cap` | caps every QP solve of the step at zero iterations | yes (no verdict): eq. (15) with the estimate |
//!
//! When several faults fall on one step, `missing` wins over `nan`, which
//! wins over `late`; `solver_cap` and `beyond_eps` combine with the others.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// When one kind of fault happens: at listed steps, and/or at every step
/// with a probability.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultRate {
    /// Steps $k$ (0-based, as in `trace.csv`) at which the fault happens.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub steps: Vec<usize>,
    /// Probability in $[0, 1]$ of the fault at every other step (seeded).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub probability: f64,
    /// For `late`: the latency as a multiple of δ_k (> 1, default 2); for
    /// `beyond_eps`: the factor on the error (> 1, default 2). Not allowed
    /// for the other faults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
}

fn is_zero(p: &f64) -> bool {
    *p == 0.0
}

impl FaultRate {
    /// Whether this fault never happens.
    pub fn is_off(&self) -> bool {
        self.steps.is_empty() && self.probability == 0.0 && self.factor.is_none()
    }
    /// `factor`, or its default 2.
    pub fn factor_or_default(&self) -> f64 {
        self.factor.unwrap_or(2.0)
    }
}

/// The `[faults]` table of a scenario (all faults off by default).
///
/// ```
/// let s = sim::Scenario::from_toml_str(&format!(
///     "{}\n[faults]\nmissing = {{ probability = 0.1 }}\nbeyond_eps = {{ steps = [3], factor = 1.5 }}\n",
///     sim::Scenario::builtin_toml("paper-scaled").unwrap()
/// ))
/// .unwrap();
/// assert_eq!(s.faults.missing.probability, 0.1);
/// assert_eq!(s.faults.beyond_eps.factor_or_default(), 1.5);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsSpec {
    /// Seed of the fault draws (default: the scenario's seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// No estimate.
    #[serde(default, skip_serializing_if = "FaultRate::is_off")]
    pub missing: FaultRate,
    /// An estimate after δ_k.
    #[serde(default, skip_serializing_if = "FaultRate::is_off")]
    pub late: FaultRate,
    /// An estimate of NaNs.
    #[serde(default, skip_serializing_if = "FaultRate::is_off")]
    pub nan: FaultRate,
    /// An error beyond ε_k by `factor`.
    #[serde(default, skip_serializing_if = "FaultRate::is_off")]
    pub beyond_eps: FaultRate,
    /// Every solve of the step capped at zero iterations.
    #[serde(default, skip_serializing_if = "FaultRate::is_off")]
    pub solver_cap: FaultRate,
}

impl FaultsSpec {
    /// Whether no fault is configured.
    pub fn is_empty(&self) -> bool {
        self.seed.is_none() && self.kinds().iter().all(|(_, r)| r.is_off())
    }
    /// The five kinds with their TOML keys, in the order of the draws.
    pub fn kinds(&self) -> [(&'static str, &FaultRate); 5] {
        [
            ("missing", &self.missing),
            ("late", &self.late),
            ("nan", &self.nan),
            ("beyond_eps", &self.beyond_eps),
            ("solver_cap", &self.solver_cap),
        ]
    }
}

/// The faults injected at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct StepFaults {
    /// No estimate is delivered.
    pub missing: bool,
    /// The estimate is delivered late.
    pub late: bool,
    /// The estimate is NaN.
    pub nan: bool,
    /// The error is scaled beyond ε_k.
    pub beyond_eps: bool,
    /// The solves are capped.
    pub solver_cap: bool,
}

impl StepFaults {
    /// Whether any fault is injected.
    pub fn any(&self) -> bool {
        self.missing || self.late || self.nan || self.beyond_eps || self.solver_cap
    }
    /// The injected faults joined by `+` (`missing+solver_cap`), empty for none.
    pub fn label(&self) -> String {
        let names = [
            (self.missing, "missing"),
            (self.late, "late"),
            (self.nan, "nan"),
            (self.beyond_eps, "beyond_eps"),
            (self.solver_cap, "solver_cap"),
        ];
        names.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect::<Vec<_>>().join("+")
    }
}

/// The seeded per-step fault draws of a run.
#[derive(Debug, Clone)]
pub struct FaultDraws {
    spec: FaultsSpec,
    rng: ChaCha8Rng,
    k: usize,
}

impl FaultDraws {
    /// The draws of `spec`, seeded by `spec.seed` or else `seed`.
    pub fn new(spec: &FaultsSpec, seed: u64) -> Self {
        FaultDraws {
            spec: spec.clone(),
            rng: ChaCha8Rng::seed_from_u64(spec.seed.unwrap_or(seed) ^ 0xFA17_5EED_0000_0000),
            k: 0,
        }
    }

    /// The spec being drawn from.
    pub fn spec(&self) -> &FaultsSpec {
        &self.spec
    }

    /// The faults of the next step (five uniform draws per step, always).
    pub fn next_step(&mut self) -> StepFaults {
        let k = self.k;
        self.k += 1;
        let mut hit = [false; 5];
        for (h, (_, r)) in hit.iter_mut().zip(self.spec.kinds()) {
            let u: f64 = self.rng.random();
            *h = r.steps.contains(&k) || u < r.probability;
        }
        StepFaults {
            missing: hit[0],
            late: hit[1],
            nan: hit[2],
            beyond_eps: hit[3],
            solver_cap: hit[4],
        }
    }
}

#[cfg(test)]
mod tests;
