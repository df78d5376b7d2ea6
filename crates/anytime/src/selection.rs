//! Mode-selection rules: how Algorithm 1 ranks the feasible modes of a step.
//!
//! This module owns [`SelectionRule`] and the per-controller state a rule
//! needs (`Scorer`). The paper's rule (Algorithm 1, line 7) ranks every
//! solved mode by $J^\star_{\delta,\varepsilon} + \alpha\,\pi(\delta)$ with
//! $J^\star$ the optimal cost of eq. (9a); it stays the default.
//!
//! # Why other rules
//! On the case study (docs/reproduction.md) $J^\star$ ranks the modes
//! against their true closed-loop cost: a smaller $\varepsilon$ gives looser
//! tightened sets (eq. 10), so the accurate mode's prediction is cheaper,
//! while its longer delay, during which $u_{k-1}$ still acts, is nearly
//! invisible to a cost sampled at $t_k$ only (for a double integrator
//! $B_1(\delta) + B_2(\delta)$ does not depend on δ, so the delay changes
//! the sampled states only through input changes). Two alternatives:
//!
//! - [`SelectionRule::Interval`]: the same optimal plan, scored by the stage
//!   cost integrated over each sampling interval, $\frac1T\int_{t_j}^{t_{j+1}}
//!   x(t)^\top Q x(t) + u(t)^\top R u(t)\,dt$, with $u(t) = u_{j-1}$ on
//!   $[t_j, t_j + \delta_j)$ and $u_j$ after it (the continuous plant between
//!   samples, as in eq. 2). Every mode's score then measures the same
//!   physical quantity, the cost over time of the motion it plans, including
//!   the part driven by $u_{k-1}$ during the delay. The first interval runs
//!   in the current mode $\delta_k$, the others in the candidate's δ, as in
//!   eq. (9c). The integral is the quadratic form $\xi^\top M(\delta)\xi$ of
//!   $\xi = (x_j, u_{j-1}, u_j)$, computed once per mode (Van Loan). A plant
//!   given in discrete time has no motion between samples: the rule then
//!   scores as [`SelectionRule::Paper`].
//! - [`SelectionRule::Value`]: the first step of each plan on the model,
//!   then the unconstrained infinite-horizon cost-to-go of the candidate's
//!   delay, $\ell(\hat x_k, u_{k|k}) + z_{k+1}^\top P(\delta) z_{k+1} +
//!   \alpha\pi(\delta)$, with $z_{k+1} = \hat A(\delta_k) z_k + \hat
//!   B(\delta_k) u_{k|k}$ and $P(\delta)$ the LQR value of $(\hat A(\delta),
//!   \hat B(\delta))$ for the stage cost $x^\top Q x + u^\top R u$. It keeps
//!   the delay's effect on the future and leaves out the tightening, which
//!   makes the plans of inaccurate modes look dear although the applied input
//!   $u_{k|k}$ is only constrained by $\mathcal U$ (and the state by
//!   $\mathcal Z_0$); the problem $\mathbb P_{\delta,\varepsilon}$ is still
//!   solved, for feasibility and for $u_{k|k}$.
//! - [`SelectionRule::Hysteresis`]: the paper's score, but the mode in force
//!   is kept unless another mode is cheaper by more than a relative margin
//!   (against chattering between modes whose scores differ by noise).
//!
//! # Why every rule keeps Theorems 1–2
//! A rule only chooses among the modes whose problem
//! $\mathbb P_{\delta,\varepsilon}(\hat x_k, \delta_k, \varepsilon_k,
//! u_{k-1})$ was *solved* (feasible). Theorem 2's proof uses nothing about
//! the choice but that: the chosen mode's problem is feasible, so by
//! Theorem 1 $u_k \in \mathcal U$, $x_{k+1} \in \mathcal S$ and the same
//! mode's problem is feasible at $k+1$. An infeasible mode gets an infinite
//! score under every rule and is never chosen; the hysteresis rule only
//! keeps the current mode when that mode was solved at this step.

use std::fmt;
use std::str::FromStr;

use faer::{Col, ColRef, Mat};
use mpc::{ExpandedLti, RmpcConfig};

use crate::mode::Mode;

/// How Algorithm 1 ranks the solved modes of a step (see the module docs).
///
/// `#[non_exhaustive]`: rules may be added. Written as text (for scenario
/// and campaign files, [`FromStr`] and [`fmt::Display`]): `paper`,
/// `interval`, `value`, `hysteresis:<margin>` (e.g. `hysteresis:0.01`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum SelectionRule {
    /// $J^\star + \alpha\pi(\delta)$ (Algorithm 1, line 7). Ties: lowest index.
    #[default]
    Paper,
    /// The plan's stage cost integrated over each sampling interval (per
    /// unit time $T$) $+ \alpha\pi(\delta)$. Ties: lowest index.
    Interval,
    /// $\ell(\hat x_k, u_{k|k}) + z_{k+1}^\top P(\delta) z_{k+1} + \alpha\pi(\delta)$
    /// (see the module docs). Ties: lowest index.
    Value,
    /// The paper's score; the mode in force is kept unless another solved
    /// mode's score is below $(1 - \text{margin})$ times the current one's
    /// (the scores are non-negative). `margin = 0` is the paper's rule
    /// except on exact ties.
    Hysteresis {
        /// Relative margin, $0 \le \text{margin} < 1$.
        margin: f64,
    },
}

impl SelectionRule {
    /// `Ok` if the rule's parameters are in range; otherwise the reason.
    ///
    /// # Errors
    /// A hysteresis margin outside $[0, 1)$ or not finite.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            SelectionRule::Hysteresis { margin } if !(0.0..1.0).contains(&margin) => {
                Err(format!("hysteresis margin {margin} must be in [0, 1)"))
            }
            _ => Ok(()),
        }
    }
}

impl fmt::Display for SelectionRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SelectionRule::Paper => write!(f, "paper"),
            SelectionRule::Interval => write!(f, "interval"),
            SelectionRule::Value => write!(f, "value"),
            SelectionRule::Hysteresis { margin } => write!(f, "hysteresis:{margin}"),
        }
    }
}

impl FromStr for SelectionRule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let rule = match s {
            "paper" => SelectionRule::Paper,
            "interval" => SelectionRule::Interval,
            "value" => SelectionRule::Value,
            _ => match s.strip_prefix("hysteresis:") {
                Some(m) => {
                    let margin: f64 =
                        m.parse().map_err(|_| format!("`{m}` is not a number (in `{s}`)"))?;
                    SelectionRule::Hysteresis { margin }
                }
                None => {
                    return Err(format!(
                        "unknown selection rule `{s}` (known: paper, interval, value, hysteresis:<margin>)"
                    ));
                }
            },
        };
        rule.validate()?;
        Ok(rule)
    }
}

/// The state a rule needs inside a controller: for [`SelectionRule::Interval`]
/// the matrices $M(\delta_i)$ and the expanded models of every mode, and
/// buffers so that scoring does not allocate.
pub(crate) struct Scorer {
    rule: SelectionRule,
    /// Per mode: $M(\delta_i) / T$ on $\xi = (x, u_{-}, u)$ (interval rule)
    /// or $P(\delta_i)$ on $z$ (value rule), and $(\hat A, \hat B)$.
    interval: Vec<(Mat<f64>, ExpandedLti)>,
    /// $Q$ and $R$ of the stage cost (value rule).
    q: Mat<f64>,
    r: Mat<f64>,
    z: Col<f64>,
    z_next: Col<f64>,
    xi: Col<f64>,
}

impl Scorer {
    /// The scorer of `rule` for `modes` of `cfg`. Only the interval rule does
    /// offline work (two matrix exponentials per mode).
    pub(crate) fn new(rule: SelectionRule, cfg: &RmpcConfig, modes: &[Mode]) -> Self {
        let (n, m) = (cfg.plant.nx(), cfg.plant.nu());
        let mut interval = Vec::new();
        if rule == SelectionRule::Value {
            for md in modes {
                let Ok(d) = cfg.plant.delayed(cfg.period, md.delay) else {
                    interval.clear();
                    break;
                };
                let ex = ExpandedLti::new(&d);
                let qe =
                    Mat::from_fn(
                        n + m,
                        n + m,
                        |i, j| if i < n && j < n { cfg.q[(i, j)] } else { 0.0 },
                    );
                match mpc::dlqr(
                    ex.a_hat.as_ref(),
                    ex.b_hat.as_ref(),
                    qe.as_ref(),
                    cfg.r.as_ref(),
                    &mpc::DareOptions::default(),
                ) {
                    Ok(l) => interval.push((l.p, ex)),
                    Err(_) => {
                        interval.clear();
                        break;
                    }
                }
            }
        }
        if rule == SelectionRule::Interval {
            for md in modes {
                // `Tables::build` validated every delay against the period.
                // A discrete plant has no motion between samples to
                // integrate: the rule falls back to the paper's cost.
                let (Ok(d), Some(plant)) =
                    (cfg.plant.delayed(cfg.period, md.delay), cfg.plant.continuous())
                else {
                    interval.clear();
                    break;
                };
                let mut mm = interval_cost_matrix(
                    plant.a(),
                    plant.b(),
                    cfg.q.as_ref(),
                    cfg.r.as_ref(),
                    cfg.period,
                    md.delay,
                );
                mm *= faer::Scale(1.0 / cfg.period);
                interval.push((mm, ExpandedLti::new(&d)));
            }
        }
        Scorer {
            rule,
            interval,
            q: cfg.q.clone(),
            r: cfg.r.clone(),
            z: Col::zeros(n + m),
            z_next: Col::zeros(n + m),
            xi: Col::zeros(n + 2 * m),
        }
    }

    /// The score of a solved candidate `target` whose problem was solved with
    /// `current` as the mode in force: `cost` is its $J^\star$, `z0` =
    /// $(\hat x_k, u_{k-1})$, `u` its plan $(u_{k|k}, \dots, u_{k+N|k})$.
    pub(crate) fn score(
        &mut self,
        current: usize,
        target: usize,
        cost: f64,
        estimation: f64,
        z0: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> f64 {
        match self.rule {
            SelectionRule::Interval if !self.interval.is_empty() => {
                self.interval_cost(current, target, z0, u) + estimation
            }
            SelectionRule::Value if !self.interval.is_empty() => {
                self.value_cost(current, target, z0, u) + estimation
            }
            _ => cost + estimation,
        }
    }

    /// Whether a candidate with score `best` replaces the mode in force whose
    /// score at this step is `current` (`None`: the mode in force was not solved).
    pub(crate) fn switches(&self, best: f64, current: Option<f64>) -> bool {
        match (self.rule, current) {
            (SelectionRule::Hysteresis { margin }, Some(c)) => best < (1.0 - margin) * c,
            _ => true,
        }
    }

    fn value_cost(
        &mut self,
        current: usize,
        target: usize,
        z0: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> f64 {
        let nz = self.z.nrows();
        let (n, nu) = (self.q.nrows(), self.r.nrows());
        let mut stage = 0.0;
        for i in 0..n {
            for j in 0..n {
                stage += z0[i] * self.q[(i, j)] * z0[j];
            }
        }
        for i in 0..nu {
            for j in 0..nu {
                stage += u[i] * self.r[(i, j)] * u[j];
            }
        }
        let ex = &self.interval[current].1;
        for r in 0..nz {
            let mut v = 0.0;
            for c in 0..nz {
                v += ex.a_hat[(r, c)] * z0[c];
            }
            for c in 0..nu {
                v += ex.b_hat[(r, c)] * u[c];
            }
            self.z[r] = v;
        }
        stage + quad(self.interval[target].0.as_ref(), self.z.as_ref())
    }

    fn interval_cost(
        &mut self,
        current: usize,
        target: usize,
        z0: ColRef<'_, f64>,
        u: ColRef<'_, f64>,
    ) -> f64 {
        let nz = self.z.nrows();
        let nu = self.xi.nrows() - nz;
        let steps = u.nrows() / nu;
        self.z.copy_from(z0);
        let mut total = 0.0;
        for j in 0..steps {
            let (mm, ex) = &self.interval[if j == 0 { current } else { target }];
            for i in 0..nz {
                self.xi[i] = self.z[i];
            }
            for i in 0..nu {
                self.xi[nz + i] = u[j * nu + i];
            }
            total += quad(mm.as_ref(), self.xi.as_ref());
            // z_{j+1} = Â z_j + B̂ u_j, in place.
            for r in 0..nz {
                let mut v = 0.0;
                for c in 0..nz {
                    v += ex.a_hat[(r, c)] * self.z[c];
                }
                for c in 0..nu {
                    v += ex.b_hat[(r, c)] * u[j * nu + c];
                }
                self.z_next[r] = v;
            }
            std::mem::swap(&mut self.z, &mut self.z_next);
        }
        total
    }
}

fn quad(m: faer::MatRef<'_, f64>, v: ColRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for i in 0..v.nrows() {
        let mut r = 0.0;
        for j in 0..v.nrows() {
            r += m[(i, j)] * v[j];
        }
        s += v[i] * r;
    }
    s
}

/// $M(\delta)$ with $\int_0^T x(t)^\top Q x(t) + u(t)^\top R u(t)\,dt =
/// \xi^\top M \xi$ for $\xi = (x_0, u_-, u)$, $\dot x = A x + B u(t)$,
/// $u(t) = u_-$ on $[0, \delta)$ and $u$ on $[\delta, T)$.
///
/// # Algorithm
/// On $[0, \delta)$, $\dot\xi = G_1 \xi$ with $G_1 = \begin{bmatrix}A & B & 0\\
/// 0&0&0\\0&0&0\end{bmatrix}$ and integrand $\xi^\top W_1 \xi$, $W_1 =
/// \mathrm{diag}(Q, R, 0)$; on $[\delta, T)$ likewise with $G_2$ (B in the
/// last block) and $W_2 = \mathrm{diag}(Q, 0, R)$. Each
/// $\int_0^\tau e^{G^\top t} W e^{G t} dt = E_{22}^\top E_{12}$ from
/// $\exp\left(\tau\begin{bmatrix}-G^\top & W\\ 0 & G\end{bmatrix}\right)$
/// (Van Loan, 1978), and $M = I_1 + e^{G_1^\top \delta} I_2 e^{G_1 \delta}$.
pub fn interval_cost_matrix(
    a: faer::MatRef<'_, f64>,
    b: faer::MatRef<'_, f64>,
    q: faer::MatRef<'_, f64>,
    r: faer::MatRef<'_, f64>,
    period: f64,
    delay: f64,
) -> Mat<f64> {
    let (n, m) = (a.nrows(), b.ncols());
    let d = n + 2 * m;
    let g = |second: bool| {
        Mat::from_fn(d, d, |i, j| {
            if i >= n {
                0.0
            } else if j < n {
                a[(i, j)]
            } else if (j < n + m) != second {
                b[(i, (j - n) % m)]
            } else {
                0.0
            }
        })
    };
    let w = |second: bool| {
        Mat::from_fn(d, d, |i, j| {
            if i < n && j < n {
                q[(i, j)]
            } else if i >= n && j >= n && ((i < n + m) != second) && ((j < n + m) != second) {
                r[((i - n) % m, (j - n) % m)]
            } else {
                0.0
            }
        })
    };
    let (g1, g2) = (g(false), g(true));
    let gram = |g: &Mat<f64>, w: &Mat<f64>, tau: f64| -> Mat<f64> {
        let c = Mat::from_fn(2 * d, 2 * d, |i, j| match (i < d, j < d) {
            (true, true) => -g[(j, i)] * tau,
            (true, false) => w[(i, j - d)] * tau,
            (false, true) => 0.0,
            (false, false) => g[(i - d, j - d)] * tau,
        });
        let e = expm(&c);
        let e12 = Mat::from_fn(d, d, |i, j| e[(i, d + j)]);
        let e22 = Mat::from_fn(d, d, |i, j| e[(d + i, d + j)]);
        e22.transpose() * e12
    };
    let i1 = gram(&g1, &w(false), delay);
    let i2 = gram(&g2, &w(true), period - delay);
    let mut g1d = g1.clone();
    g1d *= faer::Scale(delay);
    let phi = expm(&g1d);
    let mut mm = &i1 + phi.transpose() * &i2 * &phi;
    // Symmetrize round-off.
    let t = mm.transpose().to_owned();
    mm += &t;
    mm *= faer::Scale(0.5);
    mm
}

/// $e^{C}$ by scaling and squaring with a degree-18 Taylor polynomial
/// (the scaled matrix has norm at most 1/2, so the truncation is below
/// $10^{-20}$ relative; the blocks here are small and well scaled).
fn expm(c: &Mat<f64>) -> Mat<f64> {
    let n = c.nrows();
    let norm = (0..n).map(|i| (0..n).map(|j| c[(i, j)].abs()).sum::<f64>()).fold(0.0_f64, f64::max);
    let mut s = 0u32;
    while norm / 2f64.powi(s as i32) > 0.5 && s < 60 {
        s += 1;
    }
    let mut x = c.clone();
    x *= faer::Scale(1.0 / 2f64.powi(s as i32));
    let mut term = Mat::<f64>::identity(n, n);
    let mut sum = Mat::<f64>::identity(n, n);
    for k in 1..=18 {
        term = &term * &x;
        term *= faer::Scale(1.0 / k as f64);
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[cfg(test)]
mod tests;
