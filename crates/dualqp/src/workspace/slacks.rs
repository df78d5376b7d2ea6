//! Step 3's pricing: the most violated row of $Mu \le d$, evaluated only for
//! the rows that bounds cannot prove satisfied.
//!
//! A slack $s_r = d_r - M_r u$ comes from the problem's layout: a dot product
//! of the row for the dense layout; for the staged layout the block product
//! $y_s = \tilde B_s u$ (formed once per call, for the blocks of the rows
//! evaluated) and then $s_r = d_r - \bar a_r^\top y_{s(r)}$, $n_s$
//! multiply-adds per row.

use super::Workspace;
use crate::layout::Rows;
use crate::linalg::dot;
use crate::problem::Problem;

impl Workspace {
    /// The rounding allowance $\tau = 8(2n' + 2)(1 + \sqrt{n'})\,\kappa\,
    /// \epsilon$ of the slack bounds (see `most_violated`), with $n'$ the
    /// variables plus the largest block and $\kappa$ the largest rounding
    /// factor of a row product (1 for dense rows); `None` (no bounds) where it
    /// would not be small.
    fn tau(&self, p: &Problem) -> Option<f64> {
        let extra = match &p.rows {
            Rows::Dense(_) => 0,
            Rows::Staged(s) => s.blocks.iter().map(|b| b.nb).max().unwrap_or(0),
        };
        let n = (self.n + extra) as f64;
        let tau = 8.0 * (2.0 * n + 2.0) * (1.0 + n.sqrt()) * p.kappa * f64::EPSILON;
        (tau < 1e-3).then_some(tau)
    }

    /// $M_r u$ at the current `u`: from the block product of row `r`'s
    /// block (formed on first use in this call, marked by `stamp`) or, for
    /// dense rows, the row itself.
    #[inline]
    fn row_times_u(&mut self, p: &Problem, r: usize) -> f64 {
        match &p.rows {
            Rows::Dense(rows) => dot(&rows[r * self.n..(r + 1) * self.n], &self.u),
            Rows::Staged(s) => {
                let b = s.row_block[r] as usize;
                if self.y_stamp[b] != self.stamp {
                    let blk = s.blocks[b];
                    s.apply_block(b, &self.u, &mut self.y[blk.y..blk.y + blk.nb]);
                    self.y_stamp[b] = self.stamp;
                }
                s.normal_dot(r, &self.y)
            }
        }
    }

    /// The most violated row of $Mu \le d$ at the current $u$ (by more than
    /// the primal tolerance), or `None` at an optimum: the first row, in
    /// index order, of least computed slack $s_r = d_r - M_r u$.
    ///
    /// # Bounds
    /// Only rows whose slack could be negative are evaluated; the others are
    /// proven satisfied, so the row chosen and the verdict are those of a
    /// full scan, bit for bit (checked against one in debug builds). Two
    /// proofs, with unit rows $\|M_r\| = 1$:
    /// - $s_r \ge d_r - \|u\|$;
    /// - a lower bound recorded when $s_r$ was last evaluated, carried over
    ///   with $|s_r(u') - s_r(u)| \le \|u' - u\|$ (a cumulative `drift` of
    ///   $u$ since then) and the change of $d_r$ since then (new solves).
    ///
    /// Every bound is lowered by the rounding of what it is compared with:
    /// a computed slack differs from the exact one by at most
    /// $\tau(|d_r| + 2\|\lambda\|_1)$ (`tau`), a computed $u$
    /// from $-M_{\mathcal A}^\top\lambda$ by $\tau\|\lambda\|_1$, and each
    /// update of a bound by a few units of its own rounding. In the steady
    /// state of a receding-horizon loop $u$ moves little from step to step,
    /// so most rows are skipped: an iteration then costs $O(r)$ plus the
    /// rows near activity (and their blocks' products).
    pub(super) fn most_violated(&mut self, p: &Problem) -> Option<usize> {
        let (n, m) = (self.n, self.m);
        // u has moved: every block product is stale.
        self.stamp += 1;
        let l1: f64 = self.lam.iter().map(|l| l.abs()).sum();
        let tau = self.tau(p);
        // The drift of u since the last call (an upper bound on the exact
        // distance), and the ‖u‖ screen.
        let mut du2 = 0.0;
        for c in 0..n {
            let t = self.u[c] - self.u_seen[c];
            du2 += t * t;
        }
        self.u_seen.copy_from_slice(&self.u);
        let (ubound, t) = match tau {
            Some(t) => {
                let du = du2.sqrt();
                let e = 2.0 * f64::EPSILON;
                let step = du * (1.0 + t) + t * (l1 + self.l1_seen);
                self.drift = self.drift + step + e * (self.drift + step);
                let unorm = dot(&self.u, &self.u).sqrt();
                let b = (unorm * (1.0 + t) + t * l1) / (1.0 - t) * (1.0 + t);
                (if b.is_finite() { b } else { f64::INFINITY }, t)
            }
            None => (f64::INFINITY, f64::INFINITY),
        };
        self.l1_seen = l1;
        let drift = self.drift;
        let e = 4.0 * f64::EPSILON;
        // A row is skipped when a bound proves its computed slack positive.
        self.need.clear();
        for r in 0..m {
            let d = self.d[r];
            if d > ubound || self.in_active[r] || p.zero_row[r] {
                continue;
            }
            // The recorded bound, moved by the change of d_r since.
            let (b, dr) = (self.slack_lb[r], self.d_rec[r]);
            let lb = b + (d - dr) - drift;
            let margin = t * (d.abs() + 2.0 * l1) + e * (b.abs() + d.abs() + dr.abs() + drift);
            if lb > margin {
                continue;
            }
            self.need.push(r);
        }
        let mut worst = -self.settings.primal_tol;
        let mut add = None;
        for idx in 0..self.need.len() {
            let r = self.need[idx];
            let s = self.d[r] - self.row_times_u(p, r);
            // The bound recorded for later calls (NaN-safe: a NaN bound
            // proves nothing and the row is evaluated again).
            let b = s - t * (self.d[r].abs() + 2.0 * l1);
            self.slack_lb[r] = b + drift - e * (b.abs() + drift);
            self.d_rec[r] = self.d[r];
            if s < worst {
                worst = s;
                add = Some(r);
            }
        }
        #[cfg(debug_assertions)]
        {
            let full = self.full_scan(p);
            debug_assert_eq!(add, full, "the slack bounds skipped the row to add");
        }
        add
    }

    /// The most violated row by evaluating every slack, as `most_violated`
    /// would without bounds (the check of its bounds in debug builds).
    #[cfg(debug_assertions)]
    fn full_scan(&mut self, p: &Problem) -> Option<usize> {
        let mut worst = -self.settings.primal_tol;
        let mut add = None;
        for r in 0..self.m {
            if self.in_active[r] || p.zero_row[r] {
                continue;
            }
            let s = self.d[r] - self.row_times_u(p, r);
            if s < worst {
                worst = s;
                add = Some(r);
            }
        }
        add
    }
}
