//! `[constraints.output]` and `[constraints.rate]`: bounds on outputs
//! $y = C x + D u$ and on $\Delta u$.
//!
//! This module owns the reading of [`OutputSpec`](crate::scenario::OutputSpec)
//! and [`RateSpec`](crate::scenario::RateSpec). An output whose row of $D$
//! is zero (or with `d` left out) gives the two rows $c_i^\top x \le hi_i$
//! and $-c_i^\top x \le -lo_i$ appended to $\mathcal S$, so that they are
//! tightened (eq. 10, 12, 14), enter the terminal set (eq. 13) and are
//! checked in closed loop exactly as the rows of $\mathcal S$ are. An
//! output with feedthrough, $y_k = C x_k + D u_k$ ($u_k$ the input decided
//! at step $k$), and every rate limit $lo \le u_k - u_{k-1} \le hi$ become
//! [`mpc::MixedRows`] on $(x_k, u_{k-1}, u_k)$: rate rows first, input by
//! input, then the outputs with feedthrough, each as `≤ hi`, `≥ lo`.

use faer::Mat;
use mpc::MixedRows;
use polytope::{Polytope, Tol};

use super::prepare::{check_magnitudes, check_matrix, check_vec};
use crate::scenario::{FieldPath, R, Reason, Scenario, TerminalMethodSpec, invalid};

impl Scenario {
    /// $\mathcal S$ with the output rows of `[constraints.output]`, if any.
    ///
    /// # Errors
    /// Field-path errors at `constraints.output.*`: `c` not `p × n` (p ≥ 1)
    /// or with a zero row, `d` not `p × m`, bounds not of
    /// length `p`, inverted or beyond [`super::MAGNITUDE_LIMIT`];
    /// [`Reason::EmptySet`] at `constraints.output` when the rows leave
    /// nothing of $\mathcal S$.
    pub(super) fn with_output_rows(&self, s: Polytope, n: usize, m: usize) -> R<Polytope> {
        let Some(out) = &self.constraints.output else { return Ok(s) };
        let p = FieldPath::key("constraints").then("output");
        let rows = out.c.len();
        if rows == 0 {
            return Err(invalid(p.then("c"), Reason::Empty));
        }
        check_matrix(&p.then("c"), &out.c, rows, n)?;
        check_magnitudes(&p.then("c"), out.c.iter().flatten(), "the normalization of the rows")?;
        if let Some(i) = out.c.iter().position(|r| r.iter().all(|&v| v == 0.0)) {
            return Err(invalid(p.then("c"), Reason::ZeroRow { row: i }));
        }
        if let Some(d) = &out.d {
            check_matrix(&p.then("d"), d, rows, m)?;
            check_magnitudes(&p.then("d"), d.iter().flatten(), "the normalization of the rows")?;
        }
        for (key, v) in [("lo", &out.lo), ("hi", &out.hi)] {
            check_vec(&p.then(key), v, rows)?;
            check_magnitudes(&p.then(key), v, "the LPs and the stage cost on the set")?;
        }
        for i in 0..rows {
            if out.lo[i] > out.hi[i] {
                let reason = Reason::InvertedBounds { index: i, lo: out.lo[i], hi: out.hi[i] };
                return Err(invalid(p.then("lo"), reason));
            }
        }
        let on_x: Vec<usize> = (0..rows).filter(|&i| !self.has_feedthrough(i)).collect();
        let (a, b) = (s.a(), s.b());
        let r0 = a.nrows();
        let total = r0 + 2 * on_x.len();
        let stacked = Mat::from_fn(total, n, |i, j| match i {
            i if i < r0 => a[(i, j)],
            i if (i - r0) % 2 == 0 => out.c[on_x[(i - r0) / 2]][j],
            i => -out.c[on_x[(i - r0) / 2]][j],
        });
        let rhs = faer::Col::from_fn(total, |i| match i {
            i if i < r0 => b[i],
            i if (i - r0) % 2 == 0 => out.hi[on_x[(i - r0) / 2]],
            i => -out.lo[on_x[(i - r0) / 2]],
        });
        let set = Polytope::new(stacked, rhs).map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
        match set.is_empty(Tol::DEFAULT) {
            Ok(false) => Ok(set),
            _ => Err(invalid(p, Reason::EmptySet)),
        }
    }
}

impl Scenario {
    /// Whether output `i` of `[constraints.output]` has a non-zero row of
    /// $D$ (a mixed row, not a row of $\mathcal S$).
    fn has_feedthrough(&self, i: usize) -> bool {
        let d = self.constraints.output.as_ref().and_then(|o| o.d.as_ref());
        d.and_then(|d| d.get(i)).is_some_and(|r| r.iter().any(|&v| v != 0.0))
    }

    /// The mixed rows of `[constraints.rate]` and of the outputs with
    /// feedthrough (module docs), for `n` states and `m` inputs.
    ///
    /// # Errors
    /// Field-path errors at `constraints.rate.lo`/`hi` (not `m` entries,
    /// not finite, beyond [`super::MAGNITUDE_LIMIT`], `lo > hi`, or a bound
    /// that excludes Δu = 0), and at `terminal.method` when there are mixed
    /// rows and the method is not `max-rpi-lqr`; those of
    /// [`Scenario::with_output_rows`] for the outputs.
    pub(super) fn mixed_rows(&self, n: usize, m: usize) -> R<MixedRows> {
        let mut rows = MixedRows::default();
        if let Some(rate) = &self.constraints.rate {
            let p = FieldPath::key("constraints").then("rate");
            for (key, v) in [("lo", &rate.lo), ("hi", &rate.hi)] {
                check_vec(&p.then(key), v, m)?;
                check_magnitudes(&p.then(key), v, "the LPs on the rate rows")?;
            }
            for i in 0..m {
                let (lo, hi) = (rate.lo[i], rate.hi[i]);
                if lo > hi {
                    let reason = Reason::InvertedBounds { index: i, lo, hi };
                    return Err(invalid(p.then("lo"), reason));
                }
                let hint = "a rate limit must admit Δu = 0 (lo ≤ 0 ≤ hi): a steady state \
                            keeps its input";
                if lo > 0.0 {
                    return Err(invalid(p.then("lo"), Reason::NotApplicable { hint }));
                }
                if hi < 0.0 {
                    return Err(invalid(p.then("hi"), Reason::NotApplicable { hint }));
                }
            }
            let r = MixedRows::rate_limits(n, &rate.lo, &rate.hi)
                .map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
            rows = r;
        }
        if let Some(out) = &self.constraints.output {
            let p = FieldPath::key("constraints").then("output");
            let mixed: Vec<usize> = (0..out.c.len()).filter(|&i| self.has_feedthrough(i)).collect();
            if !mixed.is_empty() {
                let d = out.d.as_ref().map_or(&[][..], Vec::as_slice);
                let a = Mat::from_fn(2 * mixed.len(), n + 2 * m, |r, c| {
                    let (i, sign) = (mixed[r / 2], if r % 2 == 0 { 1.0 } else { -1.0 });
                    match c {
                        c if c < n => sign * out.c[i][c],
                        c if c < n + m => 0.0,
                        c => sign * d[i][c - n - m],
                    }
                });
                let b = faer::Col::from_fn(2 * mixed.len(), |r| {
                    let i = mixed[r / 2];
                    if r % 2 == 0 { out.hi[i] } else { -out.lo[i] }
                });
                let outs =
                    MixedRows::new(a, b).map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
                rows = rows.stacked(outs).map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
            }
        }
        if !rows.is_empty() && self.terminal.method != TerminalMethodSpec::MaxRpiLqr {
            let hint = "rate limits and outputs with feedthrough need method = \"max-rpi-lqr\" \
                        (their rows must hold under the terminal control law u = Kz)";
            return Err(invalid(
                FieldPath::key("terminal").then("method"),
                Reason::NotApplicable { hint },
            ));
        }
        Ok(rows)
    }
}
