//! The feasible set of a mode's first problem on the phase plane.
//!
//! This module owns [`FeasibleSlice`]: the slice of the feasible set
//! $\mathcal X_N = \{\hat x_0 : \text{problem (9) of the pair } (i, i)
//! \text{ is feasible}\}$ of a mode i on the phase plot's two states, with
//! every other state and $u_{-1}$ at 0 (in the plant's coordinates, as the
//! slices of S and of the terminal sets are). The feasible set of a linear
//! MPC is a polytope (the projection of the polyhedron of problem (9) on
//! $\hat x_0$), so its slice is a convex polygon, star-shaped about any of
//! its points: [`FeasibleSlice::of_mode`] finds its boundary along
//! [`RAYS`] rays from a feasible centre by bisection on the very solver the
//! controller uses ([`crate::study::FirstProblem`]), each ray bounded by
//! where it leaves S (no feasible initial state is outside S). The polygon
//! is an inner approximation whose vertices lie on the boundary within
//! [`BISECTIONS`] halvings of the ray's length in S.

use polytope::Polytope;

use crate::study::FirstProblem;

/// Rays cast from the centre.
pub const RAYS: usize = 48;

/// Halvings of each ray's interval (a vertex within $2^{-16}$ of the ray's
/// length in S of the boundary, or on S's boundary itself).
pub const BISECTIONS: usize = 16;

/// The slice of a mode's feasible set on a pair of states (see the module
/// docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibleSlice {
    /// The legend's name (`X_N, mode 3`).
    pub label: String,
    /// The two states of the plane (0-based).
    pub pair: (usize, usize),
    /// The polygon, one vertex per ray, counter-clockwise.
    pub points: Vec<(f64, f64)>,
}

impl FeasibleSlice {
    /// The slice of mode `mode`'s (0-based) feasible set on `pair`, with
    /// `state_set` S bounding the rays; `None` when the mode has no
    /// problem (excluded offline), no point of the plane near the centre
    /// (the set-point's pair, else the origin) is feasible, or S does not
    /// bound a ray.
    pub fn of_mode(
        tables: &anytime::Tables,
        mode: usize,
        pair: (usize, usize),
        state_set: &Polytope,
    ) -> Option<Self> {
        let cfg = tables.config();
        let (n, m) = (cfg.plant.nx(), cfg.plant.nu());
        let (i, j) = pair;
        if i >= n || j >= n || i == j || state_set.dim() != n {
            return None;
        }
        let mut problem = FirstProblem::of_mode(tables, mode).ok()?;
        let op = tables.operating_point();
        // z0 = (x̂_0, u_-1) in the tables' deviations for a point of the plane.
        let mut z = vec![0.0; n + m];
        let mut feasible = |p: (f64, f64)| {
            for (k, v) in z.iter_mut().enumerate() {
                let raw = match k {
                    _ if k == i => p.0,
                    _ if k == j => p.1,
                    _ => 0.0,
                };
                let shift = op.map_or(0.0, |o| if k < n { o.x()[k] } else { o.u()[k - n] });
                *v = raw - shift;
            }
            problem.feasible(&z)
        };
        let centre = op.map_or((0.0, 0.0), |o| (o.x()[i], o.x()[j]));
        let centre = [centre, (0.0, 0.0)].into_iter().find(|&c| feasible(c))?;
        let mut points = Vec::with_capacity(RAYS);
        for k in 0..RAYS {
            let angle = std::f64::consts::TAU * k as f64 / RAYS as f64;
            let d = (angle.cos(), angle.sin());
            let reach = exit_of(state_set, pair, centre, d)?;
            let at = |t: f64| (centre.0 + t * d.0, centre.1 + t * d.1);
            let t = if feasible(at(reach)) {
                reach
            } else {
                let (mut lo, mut hi) = (0.0, reach);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (lo + hi);
                    if feasible(at(mid)) { lo = mid } else { hi = mid }
                }
                lo
            };
            points.push(at(t));
        }
        Some(FeasibleSlice { label: format!("X_N, mode {}", mode + 1), pair, points })
    }
}

/// How far the ray `centre + t·d` (on the plane of `pair`, every other
/// state at 0) goes before it leaves `s`; `None` when `s` does not bound it.
fn exit_of(s: &Polytope, pair: (usize, usize), centre: (f64, f64), d: (f64, f64)) -> Option<f64> {
    let (a, b) = (s.a(), s.b());
    let mut reach = f64::INFINITY;
    for r in 0..a.nrows() {
        let slope = a[(r, pair.0)] * d.0 + a[(r, pair.1)] * d.1;
        if slope > 0.0 {
            let room = b[r] - a[(r, pair.0)] * centre.0 - a[(r, pair.1)] * centre.1;
            reach = reach.min((room / slope).max(0.0));
        }
    }
    reach.is_finite().then_some(reach)
}
