//! The sets drawn on the figures, reduced to what a plane can show.
//!
//! This module owns [`Sets`] (the state set S, the input set U and the
//! terminal sets of the modes, as the figures receive them), the polygons of
//! a set on a pair of coordinates ([`slice_polygon`]: the other coordinates
//! at 0; [`safe_polygon`]: the projection on the first two) and the bound
//! lines of a set ([`coordinate_bounds`]: the rows that bound one
//! coordinate alone).

use polytope::{Polytope, Tol};

use super::FeasibleSlice;

/// The sets a figure can draw: S on x (phase plot and state bound lines), U
/// on u (input bound lines) and each mode's terminal set (phase plot), all
/// optional.
#[derive(Debug, Clone, Default)]
pub struct Sets {
    /// The state set S on x ∈ ℝⁿ.
    pub state: Option<Polytope>,
    /// The input set U on u ∈ ℝᵐ.
    pub input: Option<Polytope>,
    /// Terminal sets with their legend names (e.g. `"C, mode 1"`), on
    /// z = (x, u₋₁) or on x: the first n coordinates are the state.
    pub terminal: Vec<(String, Polytope)>,
    /// The feasible set of the initial mode's first problem on the phase
    /// plot's plane ([`Sets::with_feasible_set`]).
    pub feasible: Option<FeasibleSlice>,
}

impl Sets {
    /// S and U, without terminal sets.
    pub fn new(state: Polytope, input: Polytope) -> Self {
        Sets { state: Some(state), input: Some(input), terminal: Vec::new(), feasible: None }
    }

    /// These sets with the slice of the feasible set of mode `mode`'s
    /// (0-based) first problem on the phase plot's plane of `labels` for a
    /// plant of `tables` ([`FeasibleSlice::of_mode`]); unchanged without S,
    /// with a pair that is not two states, or when the slice cannot be
    /// traced.
    #[must_use]
    pub fn with_feasible_set(
        mut self,
        tables: &anytime::Tables,
        mode: usize,
        labels: &super::Labels,
    ) -> Self {
        let n = tables.config().plant.nx();
        if let (Some(s), Ok(pair)) = (&self.state, labels.phase_pair(n)) {
            self.feasible = FeasibleSlice::of_mode(tables, mode, pair, s);
        }
        self
    }

    /// These sets with every mode's terminal set C(δ, ε) of `tables` (the
    /// modes excluded offline have none), named `C, mode i` (1-based); with
    /// a set-point, moved from the tables' deviations to the plant's
    /// coordinates ($\mathcal C + (x_s, u_s)$).
    #[must_use]
    pub fn with_terminal_sets(mut self, tables: &anytime::Tables) -> Self {
        for i in 0..tables.modes().len() {
            if let Some(d) = tables.mode_data(i) {
                let set = &d.terminal().set;
                let set = match tables.operating_point() {
                    None => Some(set.clone()),
                    Some(op) => {
                        let c = faer::Col::from_fn(set.dim(), |j| match j < op.x().nrows() {
                            true => op.x()[j],
                            false => op.u()[j - op.x().nrows()],
                        });
                        let b = set.b() + set.a() * &c;
                        Polytope::new(set.a().to_owned(), b).ok()
                    }
                };
                if let Some(set) = set {
                    self.terminal.push((format!("C, mode {}", i + 1), set));
                }
            }
        }
        self
    }
}

/// The polygon of `p` on coordinates `pair` with every other coordinate at
/// 0 (the slice `{(a, b) : x ∈ p, x_i = a, x_j = b, x_k = 0 otherwise}`),
/// counter-clockwise; `None` when a coordinate is out of range, the pair
/// repeats one, or the slice is empty, flat or unbounded.
pub fn slice_polygon(p: &Polytope, pair: (usize, usize)) -> Option<Vec<(f64, f64)>> {
    let (i, j) = pair;
    let d = p.dim();
    if i >= d || j >= d || i == j {
        return None;
    }
    let embed = faer::Mat::from_fn(d, 2, |r, c| f64::from(u8::from(r == [i, j][c])));
    let s = p.preimage(embed.as_ref());
    let v = s.vertices_2d(Tol::DEFAULT).ok()?;
    (v.len() >= 3).then(|| v.into_iter().map(|[x, y]| (x, y)).collect())
}

/// The safe set's polygon on the first two coordinates, projected (`None`
/// when the projection is unbounded, empty or fails).
pub fn safe_polygon(s: &Polytope) -> Option<Vec<(f64, f64)>> {
    if s.dim() < 2 {
        return None;
    }
    let tol = Tol::DEFAULT;
    let p2 = if s.dim() == 2 { s.clone() } else { s.project(&[0, 1], tol).ok()? };
    let v = p2.vertices_2d(tol).ok()?;
    Some(v.into_iter().map(|[x, y]| (x, y)).collect())
}

/// Per coordinate, the tightest lower and upper bound that a row of `p`
/// puts on that coordinate alone (`a_i x_i ≤ b` with every other entry of
/// the row 0); rows that mix coordinates give no line.
pub fn coordinate_bounds(p: &Polytope) -> Vec<(Option<f64>, Option<f64>)> {
    let (a, b) = (p.a(), p.b());
    let mut out = vec![(None::<f64>, None::<f64>); p.dim()];
    for r in 0..a.nrows() {
        let nonzero: Vec<usize> = (0..a.ncols()).filter(|&c| a[(r, c)] != 0.0).collect();
        let [c] = nonzero[..] else { continue };
        let v = b[r] / a[(r, c)];
        if !v.is_finite() {
            continue;
        }
        let (lo, hi) = &mut out[c];
        if a[(r, c)] > 0.0 {
            *hi = Some(hi.map_or(v, |h| h.min(v)));
        } else {
            *lo = Some(lo.map_or(v, |l| l.max(v)));
        }
    }
    out
}
