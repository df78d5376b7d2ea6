//! `[constraints.output]`: bounds on outputs $y = C x$, as rows of
//! $\mathcal S$.
//!
//! This module owns the reading of [`OutputSpec`](crate::scenario::OutputSpec):
//! each bound $lo_i \le c_i^\top x \le hi_i$ becomes the two rows
//! $c_i^\top x \le hi_i$ and $-c_i^\top x \le -lo_i$ appended to
//! $\mathcal S$, so that they are tightened (eq. 10, 12, 14), enter the
//! terminal set (eq. 13) and are checked in closed loop exactly as the rows
//! of $\mathcal S$ are. A feedthrough $D \ne 0$ would be a row on
//! $(x_k, u_k)$, which no stage of the expanded state $z_k = (x_k,
//! u_{k-1})$ (eq. 8) holds: it is refused.

use faer::Mat;
use polytope::{Polytope, Tol};

use super::prepare::{check_magnitudes, check_matrix, check_vec};
use crate::scenario::{FieldPath, R, Reason, Scenario, invalid};

impl Scenario {
    /// $\mathcal S$ with the output rows of `[constraints.output]`, if any.
    ///
    /// # Errors
    /// Field-path errors at `constraints.output.*`: `c` not `p × n` (p ≥ 1)
    /// or with a zero row, a non-zero `d` or one not `p × m`, bounds not of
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
            if d.iter().flatten().any(|&v| v != 0.0) {
                let hint = "d = 0 only (or leave d out): a row on (x_k, u_k) is not a row of \
                            the expanded state z_k = (x_k, u_{k-1}) at one stage";
                return Err(invalid(p.then("d"), Reason::NotApplicable { hint }));
            }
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
        let (a, b) = (s.a(), s.b());
        let r0 = a.nrows();
        let total = r0 + 2 * rows;
        let stacked = Mat::from_fn(total, n, |i, j| match i {
            i if i < r0 => a[(i, j)],
            i if (i - r0) % 2 == 0 => out.c[(i - r0) / 2][j],
            i => -out.c[(i - r0) / 2][j],
        });
        let rhs = faer::Col::from_fn(total, |i| match i {
            i if i < r0 => b[i],
            i if (i - r0) % 2 == 0 => out.hi[(i - r0) / 2],
            i => -out.lo[(i - r0) / 2],
        });
        let set = Polytope::new(stacked, rhs).map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
        match set.is_empty(Tol::DEFAULT) {
            Ok(false) => Ok(set),
            _ => Err(invalid(p, Reason::EmptySet)),
        }
    }
}
