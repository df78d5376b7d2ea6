//! [`Scenario::prepare`]: the one validation of a scenario, into the typed
//! parts of an [`Experiment`].
//!
//! Every field is checked once, in the order of the file, and the first
//! problem is an error that names the field and the reason
//! ([`ScenarioError::Invalid`]): shapes, ranges, symmetric and definite
//! weights, non-empty bounded sets, the initial condition, sizes (memory
//! estimated before anything is allocated), faults, the replay files (read
//! here, once), and the derived magnitudes that offline or online arithmetic
//! would overflow with (ε·d_j of eq. 14, the stage cost on S and U, e^{A_c T}
//! of eq. 2, bounds and their squares: see [`MAGNITUDE_LIMIT`]). The typed
//! parts are built from the checked values: the robust MPC problem
//! ([`mpc::RmpcConfig`]), the mode table, the true plant discretized once per
//! mode, S and U, the estimator and the disturbance with their replay rows,
//! and the loop set-up.

use std::path::Path;
use std::sync::Arc;

use faer::{Col, Mat, Side};
use mpc::{ErrorShape, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Ball, Hyperrectangle, Point, Polytope, Tol};

use super::Experiment;
use super::setpoint::translated;
use crate::closed_loop::LoopSetup;
use crate::estimator::{Disturbance, Estimator, ModeErrors};
use crate::faults::FaultDraws;
use crate::scenario::error_set::mode_error_set;
use crate::scenario::{
    DisturbanceSpec, EstimatorSpec, FeedbackSpec, FieldPath, MEMORY_LIMIT_BYTES, PlantKind, R,
    Reason, Scenario, ScenarioError, SetSpec, TerminalMethodSpec, invalid, to_col, to_mat,
};

/// The largest magnitude of a number that enters products: a bound, a
/// state, an error bound ε, a weight. With every such number below
/// $10^{150}$, the squares and pairwise products that the tightening
/// (ε·d_j, eq. 14), the stage costs ($x^\top Q x$), the LPs and the QPs
/// form stay below $10^{300}$, inside `f64`; a larger one is a field error
/// of [`Scenario::prepare`], not an overflow (or a panic) offline.
pub const MAGNITUDE_LIMIT: f64 = 1e150;

/// The largest value of a derived product (a stage cost on the sets, an
/// estimation cost over the run): $10^{300}$.
pub const PRODUCT_LIMIT: f64 = 1e300;

impl Scenario {
    /// A built-in scenario: `paper`, `paper-scaled` or `paper-scaled-cost`,
    /// parsed from the TOML file shipped in `crates/sim/scenarios/` (embedded
    /// in the library, so it is the one source of the built-in values).
    ///
    /// # Errors
    /// [`ScenarioError::UnknownBuiltin`] for any other name.
    pub fn builtin(name: &str) -> R<Scenario> {
        let text = Scenario::builtin_toml(name)
            .ok_or_else(|| ScenarioError::UnknownBuiltin { name: name.to_owned() })?;
        Scenario::from_toml_str(text)
    }

    /// Parses and validates a scenario from TOML text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] for malformed TOML, unknown or missing keys;
    /// [`ScenarioError::Invalid`] for a value that fails validation.
    pub fn from_toml_str(text: &str) -> R<Scenario> {
        let s: Scenario = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { file: None, error: Box::new(e) })?;
        s.validate()?;
        Ok(s)
    }

    /// Reads, parses and validates a scenario file. A relative replay path
    /// is resolved against the file's folder.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`], plus [`ScenarioError::Io`]; every
    /// error names the file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> R<Scenario> {
        let path = path.as_ref();
        let s = Scenario::read_toml_file(path)?;
        s.validate().map_err(|e| e.with_file(path))?;
        Ok(s)
    }

    /// Checks every field (as [`Scenario::prepare`], which it calls).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the field and the reason;
    /// [`ScenarioError::Io`] for a replay file that cannot be read.
    pub fn validate(&self) -> R<()> {
        self.prepare().map(drop)
    }

    /// Validates every field once and returns the typed parts of the
    /// experiment (see the module docs). The fronts (`rmpc simulate`, `rmpc
    /// qp`, `rmpc sets`, campaigns, Python) call it once per scenario.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the field and the reason (the
    /// first problem found); [`ScenarioError::Io`] for a replay file that
    /// cannot be read.
    pub fn prepare(&self) -> R<Experiment> {
        let (s_set, u_set) = self.check()?;
        let operating = self.operating_point(&s_set, &u_set)?;
        let n = self.n();
        let delays: Vec<f64> = self.modes.iter().map(|m| m.delay).collect();
        let (sys, plant) = self.plant_models(&delays)?;
        let feedback = match &self.feedback {
            FeedbackSpec::Lqr { q, r } => Feedback::Lqr { q: to_mat(q), r: to_mat(r) },
            FeedbackSpec::Gain { k } => Feedback::Gain(to_mat(k)),
        };
        let config = RmpcConfig {
            plant: sys,
            period: self.plant.period,
            // With a set-point, the problem in deviations: (S − x_s) × (U − u_s).
            constraints: match &operating {
                None => z_product(&s_set, &u_set),
                Some(op) => translated(&s_set, &op.x().to_owned())
                    .and_then(|s| Ok((s, translated(&u_set, &op.u().to_owned())?)))
                    .and_then(|(s, u)| z_product(&s, &u)),
            }
            .map_err(|_| invalid(FieldPath::key("constraints"), Reason::EmptySet))?,
            disturbance: self.disturbance_set()?,
            error_norm: self.error_norm.norm(),
            q: to_mat(&self.cost.q),
            r: to_mat(&self.cost.r),
            rate: self.rate_weight(),
            mixed: self.mixed_rows(n, self.m())?,
            horizon: self.horizon,
            feedback,
            terminal: self.terminal_options(),
            tol: Tol::DEFAULT,
        };
        // The library's own shape checks (a validated scenario passes them).
        config.validate().map_err(|_| invalid(FieldPath::key("plant"), Reason::EmptySet))?;
        let estimator =
            Estimator::new(&self.estimator, self.error_norm.norm(), n, self.seed, self.steps)?;
        let disturbance = Disturbance::new(&self.disturbance, n, self.seed, self.steps)?;
        let (modes, errors) = self.modes_and_errors(config.error_norm, n)?;
        let setup = LoopSetup {
            plant,
            state_set: s_set,
            input_set: u_set,
            q: to_mat(&self.cost.q),
            r: to_mat(&self.cost.r),
            eps: modes.iter().map(|m: &anytime::Mode| m.eps).collect(),
            errors,
            penalty: self.modes.iter().map(|m| m.penalty).collect(),
            alpha: self.alpha,
            x0: to_col(&self.x0),
            u_prev: to_col(&self.u_prev),
            initial_mode: self.initial_mode_index(),
            steps: self.steps,
            delays,
            faults: FaultDraws::new(&self.faults, self.seed),
        };
        Ok(Experiment {
            scenario: self.clone(),
            config: Arc::new(config),
            modes,
            setup,
            estimator,
            disturbance,
            operating,
        })
    }

    /// The modes of the tables (each with its error shape, if any) and the
    /// error sets $\varepsilon_i\bar{\mathcal E}_i$ the estimator samples
    /// (the ball of `norm` for a mode without a shape).
    fn modes_and_errors(
        &self,
        norm: polytope::Norm,
        n: usize,
    ) -> R<(Vec<anytime::Mode>, Vec<ModeErrors>)> {
        let mut modes = Vec::with_capacity(self.modes.len());
        let mut errors = Vec::with_capacity(self.modes.len());
        for (i, m) in self.modes.iter().enumerate() {
            let p = FieldPath::mode(i);
            let (eps, shape) = mode_error_set(&p, &m.eps, m.error.as_ref(), n)?;
            let mode = anytime::Mode::new(m.delay, eps, m.penalty);
            let shape_in_force = shape.clone().unwrap_or(mpc::ErrorShape::Ball(norm));
            errors.push(
                ModeErrors::new(eps, shape_in_force, n)
                    .map_err(|_| invalid(p.then("error"), Reason::Unbounded))?,
            );
            modes.push(match shape {
                Some(s) => mode.with_shape(s),
                None => mode,
            });
        }
        Ok((modes, errors))
    }

    /// The disturbance set $\mathcal W$ ($\{0\}$ for `none`).
    fn disturbance_set(&self) -> R<mpc::Disturbance> {
        let n = self.n();
        let field = || invalid(FieldPath::key("disturbance"), Reason::EmptySet);
        Ok(match &self.disturbance {
            DisturbanceSpec::None {} => Arc::new(Point::origin(n)),
            DisturbanceSpec::Box { lo, hi } | DisturbanceSpec::Replay { lo, hi, .. } => Arc::new(
                Hyperrectangle::from_bounds(to_col(lo).as_ref(), to_col(hi).as_ref())
                    .map_err(|_| field())?,
            ),
            DisturbanceSpec::Ball { norm, radius } => {
                Arc::new(Ball::centered(norm.norm(), n, *radius).map_err(|_| field())?)
            }
        })
    }

    /// The rate weight $R_\Delta$ of `[cost] rate` (zeros without it).
    fn rate_weight(&self) -> Mat<f64> {
        self.cost.rate.as_deref().map_or_else(|| Mat::zeros(self.m(), self.m()), to_mat)
    }

    /// The terminal-set options.
    pub fn terminal_options(&self) -> TerminalOptions {
        let choice = match self.terminal.method {
            TerminalMethodSpec::MaxRci => TerminalChoice::MaxRci { fallback: true },
            TerminalMethodSpec::MaxRciStrict => TerminalChoice::MaxRci { fallback: false },
            TerminalMethodSpec::InsideOut => TerminalChoice::InsideOutGrowth,
            TerminalMethodSpec::MaxRpiLqr => TerminalChoice::MaxRpiLqr,
        };
        TerminalOptions {
            choice,
            max_iter: self.terminal.max_iter,
            growth_iter: self.terminal.growth_iter,
            ..TerminalOptions::default()
        }
    }

    /// The robust MPC problem of the scenario (the `config` of
    /// [`Scenario::prepare`]'s experiment).
    ///
    /// # Errors
    /// As [`Scenario::prepare`].
    pub fn rmpc_config(&self) -> R<RmpcConfig> {
        Ok(self.prepare()?.config().clone())
    }

    /// [`Reason::TooLarge`] for `horizon` or `steps` whose memory estimate
    /// exceeds [`MEMORY_LIMIT_BYTES`].
    fn check_sizes(&self) -> R<()> {
        let limit = MEMORY_LIMIT_BYTES;
        let bytes = self.tables_bytes_estimate();
        if bytes > limit {
            let what = "the offline tables (condensed QPs of every mode pair)";
            let reason = Reason::TooLarge { value: self.horizon, what, bytes, limit };
            return Err(invalid(FieldPath::key("horizon"), reason));
        }
        let bytes = self.trace_bytes_estimate();
        if bytes > limit {
            let what = "the closed-loop trace";
            let reason = Reason::TooLarge { value: self.steps, what, bytes, limit };
            return Err(invalid(FieldPath::key("steps"), reason));
        }
        Ok(())
    }

    /// Every field, in the order of the file (the replay files are read by
    /// `prepare`); returns $\mathcal S$ and $\mathcal U$.
    fn check(&self) -> R<(Polytope, Polytope)> {
        let (n, m) = self.check_plant()?;
        self.check_modes()?;
        self.check_disturbance(n)?;
        let (s, u) = self.check_constraints_and_weights(n, m)?;
        self.check_initial_condition(&s, &u, n, m)?;
        if self.terminal.max_iter == 0 {
            return Err(invalid(FieldPath::key("terminal").then("max_iter"), Reason::Zero));
        }
        if self.terminal.growth_iter == 0 {
            return Err(invalid(FieldPath::key("terminal").then("growth_iter"), Reason::Zero));
        }
        self.validate_faults()?;
        Ok((s, u))
    }

    /// The plant: $A_c$ ($n \times n$, $n \ge 1$) and $B_c$ ($n \times m$,
    /// $m \ge 1$) finite and below [`MAGNITUDE_LIMIT`], and a positive
    /// finite period T; returns $(n, m)$.
    fn check_plant(&self) -> R<(usize, usize)> {
        let plant = FieldPath::key("plant");
        let n = self.plant.a.len();
        if n == 0 {
            return Err(invalid(plant.then("a"), Reason::Empty));
        }
        check_matrix(&plant.then("a"), &self.plant.a, n, n)?;
        check_magnitudes(&plant.then("a"), self.plant.a.iter().flatten(), "the plant's products")?;
        let m = self.check_b_shape(n)?;
        check_matrix(&plant.then("b"), &self.plant.b, n, m)?;
        check_magnitudes(&plant.then("b"), self.plant.b.iter().flatten(), "the plant's products")?;
        let t = self.plant.period;
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                plant.then("period"),
                Reason::OutOfRange { value: t, lo: f64::MIN_POSITIVE, hi: f64::INFINITY },
            ));
        }
        self.check_names(n, m)?;
        Ok((n, m))
    }

    /// The modes (δ in [0, T], ε and the penalty π non-negative, ε below
    /// [`MAGNITUDE_LIMIT`]), α and the estimation cost of the run, the
    /// initial mode, the horizon N, the number of steps and the memory
    /// estimates of both.
    fn check_modes(&self) -> R<()> {
        let t = self.plant.period;
        let modes = FieldPath::key("modes");
        if self.modes.is_empty() {
            return Err(invalid(modes, Reason::Empty));
        }
        let n = self.n();
        for (i, md) in self.modes.iter().enumerate() {
            let p = FieldPath::mode(i);
            check_range(&p.then("delay"), md.delay, 0.0, t)?;
            if self.plant.kind == PlantKind::Discrete && md.delay != 0.0 && md.delay != t {
                let reason = Reason::DiscreteDelay { delay: md.delay, period: t };
                return Err(invalid(p.then("delay"), reason));
            }
            let (_, shape) = mode_error_set(&p, &md.eps, md.error.as_ref(), n)?;
            let eps = md.eps.scale();
            check_range(&p.then("eps"), eps, 0.0, f64::INFINITY)?;
            check_magnitudes(&p.then("eps"), [&eps], "ε·d_j of the tightening (eq. 14)")?;
            let replay = matches!(self.estimator, EstimatorSpec::Replay { .. });
            if replay
                && matches!(shape, Some(ErrorShape::Weighted { .. } | ErrorShape::Polytope(_)))
            {
                let hint = "a replayed estimator needs ball or box error sets (a weighted or \
                            polytope shape has no normalized form of its rows)";
                return Err(invalid(p.then("error"), Reason::NotApplicable { hint }));
            }
            check_range(&p.then("penalty"), md.penalty, 0.0, f64::INFINITY)?;
        }
        check_range(&FieldPath::key("alpha"), self.alpha, 0.0, f64::INFINITY)?;
        // The estimation cost α Σ π(δ_k) of the whole run.
        let max_penalty = self.modes.iter().map(|m| m.penalty).fold(0.0, f64::max);
        let est = self.alpha * max_penalty * self.steps as f64;
        if est.is_nan() || est > PRODUCT_LIMIT {
            return Err(invalid(
                FieldPath::key("alpha"),
                Reason::Magnitude {
                    value: est,
                    limit: PRODUCT_LIMIT,
                    what: "the estimation cost α Σ_k π(δ_k) of the run",
                },
            ));
        }
        if self.initial_mode < 1 || self.initial_mode > self.modes.len() {
            return Err(invalid(
                FieldPath::key("initial_mode"),
                Reason::IndexOutOfRange { value: self.initial_mode, lo: 1, hi: self.modes.len() },
            ));
        }
        if self.horizon == 0 {
            return Err(invalid(FieldPath::key("horizon"), Reason::Zero));
        }
        if self.steps == 0 {
            return Err(invalid(FieldPath::key("steps"), Reason::Zero));
        }
        self.check_sizes()?;
        Ok(())
    }

    /// The disturbance set $\mathcal W$ of the `n` states: bounds of length
    /// `n`, ordered, below [`MAGNITUDE_LIMIT`] and around the origin, or a
    /// non-negative radius.
    fn check_disturbance(&self, n: usize) -> R<()> {
        let d = FieldPath::key("disturbance");
        match &self.disturbance {
            DisturbanceSpec::None {} => {}
            DisturbanceSpec::Box { lo, hi } | DisturbanceSpec::Replay { lo, hi, .. } => {
                check_vec(&d.then("lo"), lo, n)?;
                check_vec(&d.then("hi"), hi, n)?;
                check_magnitudes(&d.then("lo"), lo, "the tightening by W")?;
                check_magnitudes(&d.then("hi"), hi, "the tightening by W")?;
                for i in 0..n {
                    if lo[i] > hi[i] {
                        return Err(invalid(
                            d.then("lo"),
                            Reason::InvertedBounds { index: i, lo: lo[i], hi: hi[i] },
                        ));
                    }
                    if lo[i] > 0.0 || hi[i] < 0.0 {
                        return Err(invalid(d.clone(), Reason::NoOrigin));
                    }
                }
            }
            DisturbanceSpec::Ball { radius, .. } => {
                check_range(&d.then("radius"), *radius, 0.0, f64::INFINITY)?;
                check_magnitudes(&d.then("radius"), [radius], "the tightening by W")?;
            }
        }
        Ok(())
    }

    /// The constraint sets $\mathcal S$ ($n$ states) and $\mathcal U$ ($m$
    /// inputs), non-empty and bounded, and the weights whose products with
    /// them must stay finite: the stage cost $x^\top Q x$ on $\mathcal S$,
    /// $u^\top R u$ on $\mathcal U$, and the LQR weights on $\mathcal Z =
    /// \mathcal S \times \mathcal U$ (or the given gain $K$); returns
    /// $\mathcal S$ and $\mathcal U$.
    fn check_constraints_and_weights(&self, n: usize, m: usize) -> R<(Polytope, Polytope)> {
        let c = FieldPath::key("constraints");
        let s = set_polytope(&c.then("state"), &self.constraints.state, n)?;
        let s = self.with_output_rows(s, n, m)?;
        self.mixed_rows(n, m)?;
        let u = set_polytope(&c.then("input"), &self.constraints.input, m)?;

        // The stage cost on the sets: x'Qx over S, u'Ru over U (and the
        // LQR weights on Z = S × U) must stay finite.
        let (rs, ru) = (extent(&s, &c.then("state"))?, extent(&u, &c.then("input"))?);
        let rz = rs.max(ru);
        let cost = FieldPath::key("cost");
        check_weight(&cost.then("q"), &self.cost.q, n, false, rs, "the stage cost x'Qx on S")?;
        check_weight(&cost.then("r"), &self.cost.r, m, true, ru, "the stage cost u'Ru on U")?;
        if let Some(rate) = &self.cost.rate {
            let what = "the rate cost Δu'R_Δ Δu on U − U";
            check_weight(&cost.then("rate"), rate, m, false, 2.0 * ru, what)?;
        }

        let fb = FieldPath::key("feedback");
        match &self.feedback {
            FeedbackSpec::Lqr { q, r } => {
                check_weight(&fb.then("q"), q, n + m, false, rz, "the LQR cost on Z")?;
                check_weight(&fb.then("r"), r, m, true, ru, "the LQR cost on U")?;
            }
            FeedbackSpec::Gain { k } => {
                if k.len() != m {
                    return Err(invalid(
                        fb.then("k"),
                        Reason::Length { expected: m, found: k.len() },
                    ));
                }
                check_matrix(&fb.then("k"), k, m, n + m)?;
                check_magnitudes(&fb.then("k"), k.iter().flatten(), "the feedback K z")?;
            }
        }
        Ok((s, u))
    }

    /// The initial condition: $x_0$ ($n$ entries) in $\mathcal S$ and
    /// $u_{-1}$ ($m$ entries) in $\mathcal U$, both below
    /// [`MAGNITUDE_LIMIT`].
    fn check_initial_condition(&self, s: &Polytope, u: &Polytope, n: usize, m: usize) -> R<()> {
        check_vec(&FieldPath::key("x0"), &self.x0, n)?;
        check_vec(&FieldPath::key("u_prev"), &self.u_prev, m)?;
        check_magnitudes(&FieldPath::key("x0"), &self.x0, "the stage cost")?;
        check_magnitudes(&FieldPath::key("u_prev"), &self.u_prev, "the stage cost")?;
        let names = self.plant.names();
        check_member(&FieldPath::key("x0"), s, &self.x0, "S", &|a, b| names.state_row(a, b))?;
        check_member(&FieldPath::key("u_prev"), u, &self.u_prev, "U", &|a, b| {
            names.input_row(a, b)
        })?;
        Ok(())
    }

    fn validate_faults(&self) -> R<()> {
        let f = FieldPath::key("faults");
        for (key, rate) in self.faults.kinds() {
            let p = f.then(key);
            check_range(&p.then("probability"), rate.probability, 0.0, 1.0)?;
            for (i, &k) in rate.steps.iter().enumerate() {
                if k >= self.steps {
                    return Err(invalid(
                        p.then("steps").at(i),
                        Reason::IndexOutOfRange { value: k, lo: 0, hi: self.steps - 1 },
                    ));
                }
            }
            match (key, rate.factor) {
                (_, None) => {}
                ("late" | "beyond_eps", Some(v)) => {
                    check_range(&p.then("factor"), v, 1.0, f64::INFINITY)?;
                    if v == 1.0 {
                        return Err(invalid(
                            p.then("factor"),
                            Reason::OutOfRange { value: v, lo: 1.0, hi: f64::INFINITY },
                        ));
                    }
                }
                (_, Some(_)) => {
                    return Err(invalid(
                        p.then("factor"),
                        Reason::NotApplicable {
                            hint: "only `late` and `beyond_eps` take a factor",
                        },
                    ));
                }
            }
        }
        Ok(())
    }

    /// The safe set $\mathcal S$ as an H-polytope.
    ///
    /// # Errors
    /// As [`Scenario::validate`] for `constraints.state`.
    pub fn state_set(&self) -> R<Polytope> {
        set_polytope(
            &FieldPath::key("constraints").then("state"),
            &self.constraints.state,
            self.n(),
        )
    }

    /// The input set $\mathcal U$ as an H-polytope.
    ///
    /// # Errors
    /// As [`Scenario::validate`] for `constraints.input`.
    pub fn input_set(&self) -> R<Polytope> {
        set_polytope(
            &FieldPath::key("constraints").then("input"),
            &self.constraints.input,
            self.m(),
        )
    }

    /// $\mathcal Z = \mathcal S \times \mathcal U$ on $z = (x, u_{k-1})$.
    ///
    /// # Errors
    /// As [`Scenario::state_set`] and [`Scenario::input_set`].
    pub fn z_set(&self) -> R<Polytope> {
        z_product(&self.state_set()?, &self.input_set()?)
            .map_err(|_| invalid(FieldPath::key("constraints"), Reason::EmptySet))
    }
}

/// $\mathcal S \times \mathcal U$ on $z = (x, u_{k-1})$.
fn z_product(s: &Polytope, u: &Polytope) -> polytope::Result<Polytope> {
    {
        let (n, m) = (s.dim(), u.dim());
        let rows = s.nrows() + u.nrows();
        let mut a = Mat::<f64>::zeros(rows, n + m);
        let mut b = Col::<f64>::zeros(rows);
        for i in 0..s.nrows() {
            for j in 0..n {
                a[(i, j)] = s.a()[(i, j)];
            }
            b[i] = s.b()[i];
        }
        for i in 0..u.nrows() {
            for j in 0..m {
                a[(s.nrows() + i, n + j)] = u.a()[(i, j)];
            }
            b[s.nrows() + i] = u.b()[i];
        }
        Polytope::new(a, b)
    }
}

fn check_range(p: &FieldPath, v: f64, lo: f64, hi: f64) -> R<()> {
    if !v.is_finite() {
        return Err(invalid(p.clone(), Reason::NonFinite { index: 0, value: v }));
    }
    if v < lo || v > hi {
        return Err(invalid(p.clone(), Reason::OutOfRange { value: v, lo, hi }));
    }
    Ok(())
}

pub(super) fn check_vec(p: &FieldPath, v: &[f64], n: usize) -> R<()> {
    if v.len() != n {
        return Err(invalid(p.clone(), Reason::Length { expected: n, found: v.len() }));
    }
    if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(invalid(p.clone(), Reason::NonFinite { index, value }));
    }
    Ok(())
}

pub(super) fn check_matrix(p: &FieldPath, rows: &[Vec<f64>], nr: usize, nc: usize) -> R<()> {
    if rows.len() != nr {
        return Err(invalid(p.clone(), Reason::Length { expected: nr, found: rows.len() }));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err(invalid(
                p.clone(),
                Reason::RowLength { row: i, expected: nc, found: r.len() },
            ));
        }
        if let Some((j, &value)) = r.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(invalid(p.clone(), Reason::NonFinite { index: i * nc + j, value }));
        }
    }
    Ok(())
}

/// A weight: entries below [`MAGNITUDE_LIMIT`], symmetric and PSD (PD with
/// `strict`), and its quadratic form on a set of extent `r` (the largest
/// coordinate over the set) below [`PRODUCT_LIMIT`].
fn check_weight(
    p: &FieldPath,
    rows: &[Vec<f64>],
    n: usize,
    strict: bool,
    r: f64,
    what: &'static str,
) -> R<()> {
    check_matrix(p, rows, n, n)?;
    check_magnitudes(p, rows.iter().flatten(), what)?;
    let largest = check_psd(p, rows, n, strict)?;
    let value = largest * r * r * n as f64;
    if value.is_nan() || value > PRODUCT_LIMIT {
        return Err(invalid(p.clone(), Reason::Magnitude { value, limit: PRODUCT_LIMIT, what }));
    }
    Ok(())
}

/// [`Reason::Magnitude`] for the first value above [`MAGNITUDE_LIMIT`].
pub(super) fn check_magnitudes<'a>(
    p: &FieldPath,
    values: impl IntoIterator<Item = &'a f64>,
    what: &'static str,
) -> R<()> {
    match values.into_iter().find(|v| v.abs() > MAGNITUDE_LIMIT) {
        Some(&value) => {
            Err(invalid(p.clone(), Reason::Magnitude { value, limit: MAGNITUDE_LIMIT, what }))
        }
        None => Ok(()),
    }
}

/// The largest |coordinate| over a bounded set (its bounding box, by LPs).
fn extent(set: &Polytope, p: &FieldPath) -> R<f64> {
    let bb = set.bounding_box().map_err(|_| invalid(p.clone(), Reason::Unbounded))?;
    let r = bb.lo().iter().chain(bb.hi().iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    Ok(r)
}

/// Symmetric, and PSD (or PD with `strict`), up to `mpc`'s tolerance of
/// weight checks ([`mpc::WEIGHT_TOL`] relative to [`mpc::weight_scale`]),
/// so that the scenario check and the library agree on every matrix.
/// Returns the largest eigenvalue.
fn check_psd(p: &FieldPath, rows: &[Vec<f64>], n: usize, strict: bool) -> R<f64> {
    check_matrix(p, rows, n, n)?;
    let m = to_mat(rows);
    let tol = mpc::WEIGHT_TOL * mpc::weight_scale(m.as_ref());
    for i in 0..n {
        for j in 0..i {
            let diff = (m[(i, j)] - m[(j, i)]).abs();
            if diff > tol {
                return Err(invalid(p.clone(), Reason::NotSymmetric { row: i, col: j, diff }));
            }
        }
    }
    let ev = m
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| invalid(p.clone(), Reason::NotPsd { min_eigenvalue: f64::NAN }))?;
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    if strict {
        if min.is_nan() || min <= tol {
            return Err(invalid(p.clone(), Reason::NotPd { min_eigenvalue: min }));
        }
    } else if min.is_nan() || min < -tol {
        return Err(invalid(p.clone(), Reason::NotPsd { min_eigenvalue: min }));
    }
    Ok(ev.iter().copied().fold(0.0f64, f64::max))
}

fn set_polytope(p: &FieldPath, spec: &SetSpec, n: usize) -> R<Polytope> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    match (&spec.lo, &spec.hi) {
        (Some(lo), Some(hi)) => {
            check_vec(&p.then("lo"), lo, n)?;
            check_vec(&p.then("hi"), hi, n)?;
            check_magnitudes(&p.then("lo"), lo, "the LPs and the stage cost on the set")?;
            check_magnitudes(&p.then("hi"), hi, "the LPs and the stage cost on the set")?;
            for i in 0..n {
                if lo[i] > hi[i] {
                    return Err(invalid(
                        p.then("lo"),
                        Reason::InvertedBounds { index: i, lo: lo[i], hi: hi[i] },
                    ));
                }
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                rows.push(e.clone());
                rhs.push(hi[i]);
                e[i] = -1.0;
                rows.push(e);
                rhs.push(-lo[i]);
            }
        }
        (None, None) => {}
        _ => return Err(invalid(p.clone(), Reason::IncompleteSet)),
    }
    match (&spec.a, &spec.b) {
        (Some(a), Some(b)) => {
            if a.is_empty() {
                return Err(invalid(p.then("a"), Reason::Empty));
            }
            check_matrix(&p.then("a"), a, a.len(), n)?;
            check_vec(&p.then("b"), b, a.len())?;
            check_magnitudes(&p.then("a"), a.iter().flatten(), "the normalization of the rows")?;
            check_magnitudes(&p.then("b"), b, "the LPs and the stage cost on the set")?;
            for (i, r) in a.iter().enumerate() {
                if r.iter().all(|&x| x == 0.0) {
                    return Err(invalid(p.then("a"), Reason::ZeroRow { row: i }));
                }
            }
            rows.extend(a.iter().cloned());
            rhs.extend(b.iter().copied());
        }
        (None, None) => {}
        _ => return Err(invalid(p.clone(), Reason::IncompleteSet)),
    }
    if rows.is_empty() {
        return Err(invalid(p.clone(), Reason::IncompleteSet));
    }
    let poly = Polytope::new(to_mat(&rows), to_col(&rhs))
        .map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
    match poly.is_empty(Tol::DEFAULT) {
        Ok(false) => {}
        _ => return Err(invalid(p.clone(), Reason::EmptySet)),
    }
    // S and U must be bounded (the tightening and the terminal set need
    // it); checked here so that `scenario check` catches what `simulate`
    // would only find offline.
    match poly.is_bounded(Tol::DEFAULT) {
        Ok(true) => Ok(poly),
        _ => Err(invalid(p.clone(), Reason::Unbounded)),
    }
}

/// `v` in `set` (named `name`), else [`Reason::NotInSet`] with the most
/// violated row by its meaning (`row` writes a row `a·v ≤ b`).
fn check_member(
    p: &FieldPath,
    set: &Polytope,
    v: &[f64],
    name: &'static str,
    row: &dyn Fn(&[f64], f64) -> String,
) -> R<()> {
    let x = to_col(v);
    if set.contains(x.as_ref(), Tol::DEFAULT) {
        return Ok(());
    }
    let r = set.a() * &x - set.b();
    let (row_i, violation) = r
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |acc, (i, v)| if v > acc.1 { (i, v) } else { acc });
    let a: Vec<f64> = (0..set.dim()).map(|j| set.a()[(row_i, j)]).collect();
    let bound = row(&a, set.b()[row_i]);
    Err(invalid(p.clone(), Reason::NotInSet { set: name, row: row_i, bound, violation }))
}

/// `x0` of [`Experiment::with_x0`]: finite, of the state's length, in
/// $\mathcal S$ (rows named by `names`).
pub(super) fn check_x0(s: &Polytope, x0: &[f64], names: &mpc::Names) -> R<()> {
    let p = FieldPath::key("x0");
    check_vec(&p, x0, s.dim())?;
    check_magnitudes(&p, x0, "the stage cost")?;
    check_member(&p, s, x0, "S", &|a, b| names.state_row(a, b))
}

/// `u_prev`: $m$ finite entries in $\mathcal U$ (`u`), below the magnitude
/// limit.
pub(super) fn check_u_prev(u: &Polytope, u_prev: &[f64], names: &mpc::Names) -> R<()> {
    let p = FieldPath::key("u_prev");
    check_vec(&p, u_prev, u.dim())?;
    check_magnitudes(&p, u_prev, "the stage cost")?;
    check_member(&p, u, u_prev, "U", &|a, b| names.input_row(a, b))
}
