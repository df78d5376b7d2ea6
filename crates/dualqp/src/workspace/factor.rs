//! The working set's $\bar L D \bar L^\top$ factorization of
//! $M_{\mathcal A} M_{\mathcal A}^\top$: appending a row (one forward
//! substitution), removing one (a rank-one update of the trailing block),
//! loading a whole working set in one pass, and the stationary multipliers
//! $\lambda^\star = -(M_{\mathcal A} M_{\mathcal A}^\top)^{-1} d_{\mathcal A}$.
//!
//! The Gram entries $M_i M_j^\top$ are dot products of the working set's
//! cached rows ($M_q$ is formed once, when row $q$ enters, from the problem's
//! layout), over the shorter of the two supports: no Gram matrix is stored.

use super::Workspace;
use crate::linalg::{back_unit_transposed, dot};
use crate::problem::Problem;

impl Workspace {
    /// $M_a M_b^\top$ for two rows held at `(start, len)` in `rows` and
    /// `other` (the same bits in either order).
    #[inline]
    fn gram(a: &[f64], la: usize, b: &[f64], lb: usize) -> f64 {
        let l = la.min(lb);
        dot(&a[..l], &b[..l])
    }

    /// Makes `rows` the working set (λ = 0), as if they were appended one
    /// by one with `try_append`, skipping the dependent ones.
    ///
    /// When no row is dependent (the usual case: a working set carried over
    /// from a nearby problem) the factorization is computed in one
    /// right-looking pass (`factor_candidates`): the same operations on the
    /// same operands, in the same order for every entry, as the appends, so
    /// the factors agree bit for bit, but as contiguous updates instead of
    /// one triangular solve per row ($|\mathcal A|^3/6$ vectorized
    /// multiply-adds instead of as many dependent ones). Otherwise the rows
    /// are appended one by one.
    pub(super) fn load_working_set(&mut self, p: &Problem, rows: &[usize]) {
        self.clear_working_set();
        // Candidates: in range, not vanishing, first occurrence, at most n
        // (more are dependent); `in_active` marks them meanwhile.
        self.cand.clear();
        for &r in rows {
            if self.cand.len() < self.n && r < self.m && !p.zero_row[r] && !self.in_active[r] {
                self.in_active[r] = true;
                self.cand.push(r);
            }
        }
        if self.factor_candidates(p) {
            self.active.extend_from_slice(&self.cand);
            self.lam.resize(self.active.len(), 0.0);
            return;
        }
        self.free.append(&mut self.slot);
        for &r in &self.cand {
            self.in_active[r] = false;
        }
        for &r in rows {
            if r < self.m && !p.zero_row[r] && !self.in_active[r] && self.try_append(p, r) {
                self.lam.push(0.0);
            }
        }
    }

    /// The $\bar L D \bar L^\top$ factors of the Gram matrix of `cand` (in
    /// that order) into `ldl_l`, `ldl_d`, with the candidates' rows in the
    /// row cache (slots in `slot`); false as soon as a pivot is at or below
    /// the dependence tolerance (a dependent row: the caller frees the slots
    /// and appends one by one instead).
    ///
    /// Entry $(r, s)$, $s < r$, starts at $M_r M_s^\top$ and receives, for
    /// $c = 0, 1, …, s - 1$, $-\bar L_{sc} W_{rc}$ with $W_{rc}$ its column-$c$
    /// value once final; the pivot of $r$ starts at 1 and receives
    /// $-W_{rc}^2 / D_c$: the forward substitution and the pivot of an
    /// append, reordered across rows only.
    fn factor_candidates(&mut self, p: &Problem) -> bool {
        let (n, k) = (self.n, self.cand.len());
        for a in 0..k {
            let s = self.free.pop().expect("a slot per working-set row");
            let len = p.rows.row_into(self.cand[a], n, &mut self.rows[s * n..(s + 1) * n]);
            self.row_len[s] = len;
            self.slot.push(s);
        }
        for a in 0..k {
            let (sa, la) = (self.slot[a], self.row_len[self.slot[a]]);
            for b in 0..a {
                let (sb, lb) = (self.slot[b], self.row_len[self.slot[b]]);
                self.ldl_l[a * n + b] = Self::gram(
                    &self.rows[sb * n..(sb + 1) * n],
                    lb,
                    &self.rows[sa * n..(sa + 1) * n],
                    la,
                );
            }
            self.ldl_d[a] = 1.0;
        }
        for c in 0..k {
            let dc = self.ldl_d[c];
            if dc.is_nan() || dc <= self.settings.dependence_tol {
                return false;
            }
            for r in c + 1..k {
                self.tmp[r] = self.ldl_l[r * n + c] / dc;
            }
            for r in c + 1..k {
                let w = self.ldl_l[r * n + c];
                let lc = &self.tmp[c + 1..r];
                for (a, &l) in self.ldl_l[r * n + c + 1..r * n + r].iter_mut().zip(lc) {
                    *a -= l * w;
                }
                self.ldl_d[r] -= w * w / dc;
                self.ldl_l[r * n + c] = self.tmp[r];
            }
        }
        true
    }

    /// Appends row `j` to the factorization if it is independent of the
    /// working set; returns false (with p, $M_j^\top = M_{\mathcal A}^\top p$,
    /// in `tmp2`) when it is dependent. Either way $M_j$ is left in
    /// `cand_row`.
    pub(super) fn try_append(&mut self, p: &Problem, j: usize) -> bool {
        let n = self.n;
        let k = self.active.len();
        self.cand_len = p.rows.row_into(j, n, &mut self.cand_row);
        if k >= n {
            // n independent rows already span the space: j is dependent.
            self.dependent_direction();
            return false;
        }
        // y = M_A M_jᵀ, then w = L̄⁻¹ y.
        self.gram_products();
        for q in 0..k {
            let mut s = self.tmp[q];
            let lrow = &self.ldl_l[q * n..q * n + q];
            for c in 0..q {
                s -= lrow[c] * self.tmp[c];
            }
            self.tmp[q] = s;
        }
        // δ = ‖M_j‖² − Σ w_q² / D_q, with ‖M_j‖ = 1.
        let mut delta = 1.0;
        for q in 0..k {
            delta -= self.tmp[q] * self.tmp[q] / self.ldl_d[q];
        }
        if delta <= self.settings.dependence_tol {
            // p solves L̄ᵀ p = D⁻¹ w.
            for q in 0..k {
                self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
            }
            back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
            return false;
        }
        for q in 0..k {
            self.ldl_l[k * n + q] = self.tmp[q] / self.ldl_d[q];
        }
        self.ldl_d[k] = delta;
        self.active.push(j);
        self.in_active[j] = true;
        let s = self.free.pop().expect("a slot per working-set row");
        let len = self.cand_len;
        self.rows[s * n..s * n + len].copy_from_slice(&self.cand_row[..len]);
        self.row_len[s] = len;
        self.slot.push(s);
        true
    }

    /// $y = M_{\mathcal A} M_j^\top$ into `tmp[..|A|]` for the candidate row
    /// in `cand_row`: one dot product per working-set row, over the shorter
    /// support, in $O(|\mathcal A|\,n)$.
    fn gram_products(&mut self) {
        let n = self.n;
        for q in 0..self.active.len() {
            let s = self.slot[q];
            self.tmp[q] = Self::gram(
                &self.rows[s * n..(s + 1) * n],
                self.row_len[s],
                &self.cand_row,
                self.cand_len,
            );
        }
    }

    /// For `k = n`: p with $M_j^\top = M_{\mathcal A}^\top p$ ($M_{\mathcal A}$
    /// square and invertible), in `tmp2`, for the row in `cand_row`.
    fn dependent_direction(&mut self) {
        let n = self.n;
        let k = self.active.len();
        self.gram_products();
        // (M_A M_Aᵀ) p = M_A M_jᵀ.
        for q in 0..k {
            let mut s = self.tmp[q];
            for c in 0..q {
                s -= self.ldl_l[q * n + c] * self.tmp[c];
            }
            self.tmp[q] = s;
        }
        for q in 0..k {
            self.tmp2[q] = self.tmp[q] / self.ldl_d[q];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.tmp2[..k]);
    }

    /// Removes the working-set entry at position `pos` (a rank-one update of
    /// the trailing block of $\bar L D \bar L^\top$); its cached row's slot
    /// is freed.
    pub(super) fn remove(&mut self, pos: usize) {
        let n = self.n;
        let k = self.active.len();
        let row = self.active.remove(pos);
        self.in_active[row] = false;
        self.lam.remove(pos);
        let s = self.slot.remove(pos);
        self.free.push(s);
        let alpha0 = self.ldl_d[pos];
        // v = column `pos` of L̄ below the diagonal; shift rows up, drop the column.
        for r in pos + 1..k {
            self.tmp[r - pos - 1] = self.ldl_l[r * n + pos];
        }
        for r in pos + 1..k {
            let (dst, src) = ((r - 1) * n, r * n);
            for c in 0..pos {
                self.ldl_l[dst + c] = self.ldl_l[src + c];
            }
            for c in pos + 1..r {
                self.ldl_l[dst + c - 1] = self.ldl_l[src + c];
            }
            self.ldl_d[r - 1] = self.ldl_d[r];
        }
        // Trailing block (rows/cols pos..k-1 in the new numbering) += α v vᵀ.
        let t = k - 1 - pos;
        let mut alpha = alpha0;
        for jj in 0..t {
            let j = pos + jj;
            let pj = self.tmp[jj];
            let dj = self.ldl_d[j];
            let dnew = dj + alpha * pj * pj;
            let beta = pj * alpha / dnew;
            alpha *= dj / dnew;
            self.ldl_d[j] = dnew;
            for rr in jj + 1..t {
                let r = pos + rr;
                self.tmp[rr] -= pj * self.ldl_l[r * n + j];
                self.ldl_l[r * n + j] += beta * self.tmp[rr];
            }
        }
    }

    /// λ* = −(M_A M_Aᵀ)⁻¹ d_A into `lam_star`.
    pub(super) fn stationary_multipliers(&mut self) {
        let n = self.n;
        let k = self.active.len();
        for (q, &i) in self.active.iter().enumerate() {
            self.lam_star[q] = -self.d[i];
        }
        for q in 0..k {
            let mut s = self.lam_star[q];
            for c in 0..q {
                s -= self.ldl_l[q * n + c] * self.lam_star[c];
            }
            self.lam_star[q] = s;
        }
        for q in 0..k {
            self.lam_star[q] /= self.ldl_d[q];
        }
        back_unit_transposed(&self.ldl_l, n, k, &mut self.lam_star[..k]);
    }
}
