//! The constraint rows of a [`CondensedQp`] from their factors: $G$ itself
//! (for backends and exports), one row, $GU$, and the largest violation of
//! $GU \le h$ (eq. 9f–9g), each row a stage normal times $\Gamma_j$ over
//! its scale.

use super::CondensedQp;
use faer::{Col, ColRef, Mat};

impl CondensedQp {
    /// $G$, rows normalized to unit norm (except rows that do not depend on
    /// $U$), formed from its factors: row $r$ is $a_r^\top \Gamma_{s(r)} /
    /// c_r$ with the normal $a_r$ ([`CondensedQp::row_normals`]) on the
    /// stage $s(r)$ ([`CondensedQp::row_stage`]) and the scale $c_r$
    /// ([`CondensedQp::row_scale`]). The QP holds only these factors (and
    /// the solver its own, [`crate::DualSetup`]); this allocates the
    /// $r \times m(N+1)$ matrix, for backends and exports that need it.
    pub fn constraint_matrix(&self) -> Mat<f64> {
        let nv = self.nvars();
        let mut g = Mat::<f64>::zeros(self.nrows(), nv);
        for r in 0..self.nrows() {
            let gr = self.row_on_u(r);
            for c in 0..nv {
                g[(r, c)] = gr[c] / self.row_scale[r];
            }
        }
        g
    }

    /// Row `r` of $G$ unscaled: normal times $\Gamma_j$ (a mixed row's input
    /// part times the rows of $\Gamma_{j+1}$ holding $u_j$).
    fn row_on_u(&self, r: usize) -> faer::Row<f64> {
        let (nz, nx, nu) = (self.nz, self.nx, self.nu);
        let s = self.row_stage[r];
        let rz = self.row_normal.nrows();
        if r < rz {
            return self.row_normal.as_ref().row(r) * self.gamma.as_ref().subrows(s * nz, nz);
        }
        let n = self.mixed_normal.as_ref().row(r - rz);
        n.subcols(0, nz) * self.gamma.as_ref().subrows(s * nz, nz)
            + n.subcols(nz, nu) * self.gamma.as_ref().subrows((s + 1) * nz + nx, nu)
    }

    /// $GU$ from the factors of $G$: the stacked $\Gamma U$ once, then one
    /// normal per row (a distance per row, as the rows of $G$ have unit
    /// norm).
    fn constraint_times(&self, u: ColRef<'_, f64>) -> Col<f64> {
        let (nz, nx, rz) = (self.nz, self.nx, self.row_normal.nrows());
        let y: Col<f64> = &self.gamma * u;
        Col::from_fn(self.nrows(), |r| {
            let s = self.row_stage[r];
            let mut v = 0.0;
            if r < rz {
                for k in 0..nz {
                    v += self.row_normal[(r, k)] * y[s * nz + k];
                }
            } else {
                let n = self.mixed_normal.as_ref().row(r - rz);
                for k in 0..nz {
                    v += n[k] * y[s * nz + k];
                }
                for k in 0..self.nu {
                    v += n[nz + k] * y[(s + 1) * nz + nx + k];
                }
            }
            v / self.row_scale[r]
        })
    }

    /// The largest violation $\max_i (G U - h)_i$ and its row: a distance,
    /// since the rows of $G$ have unit norm (rows that do not depend on $U$
    /// are left unscaled).
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn max_violation(&self, u: ColRef<'_, f64>, h: ColRef<'_, f64>) -> (f64, usize) {
        let gu = self.constraint_times(u);
        let mut worst = (f64::NEG_INFINITY, 0);
        for i in 0..self.nrows() {
            let v = gu[i] - h[i];
            if v > worst.0 || v.is_nan() {
                worst = (v, i);
            }
        }
        worst
    }

    /// Whether a solution a backend reported solved is feasible for
    /// $GU \le h$ in the crate's one convention: every row (unit norm) holds
    /// up to the mode's `tol.slack(h_i)`, and nothing is NaN.
    pub fn accepts_solution(&self, u: ColRef<'_, f64>, h: ColRef<'_, f64>) -> bool {
        let gu = self.constraint_times(u);
        (0..self.nrows()).all(|i| gu[i] - h[i] <= self.tol.slack(h[i]))
    }
}
