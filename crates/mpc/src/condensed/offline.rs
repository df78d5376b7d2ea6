//! The offline pieces of a [`CondensedQp`](crate::CondensedQp), built once
//! per mode pair by [`CondensedQp::build`](crate::CondensedQp::build).
//!
//! This module owns the prediction maps $\Phi_j, \Gamma_j$ of eq. (9b)–(9c)
//! ([`prediction_maps`]), the condensed cost (9a) ([`condensed_cost`], with
//! the rate cost on $\Delta u$ of [`add_rate_cost`]) and
//! the constraint rows of eq. (9f)–(9g) with the tightening of eq. (14)
//! ([`constraint_rows`]), scaled to unit norm on $U$ ([`scale_rows`]).

use crate::error::{Error, Result};
use crate::expanded::ExpandedLti;
use crate::mixed::MixedTightening;
use crate::tighten::Tightening;
use faer::{Col, Mat, MatRef};

/// Rows whose coefficients on $U$ have a norm below this are not normalized
/// (they do not depend on $U$ at all).
const ZERO_ROW: f64 = 1e-13;

/// The prediction maps of eq. (9b)–(9c), $\bar z_j = \Phi_j \bar z_0 +
/// \Gamma_j U$, stacked for $j = 0..N+1$ (`(Φ, Γ)`, $(n+m)(N+2)$ rows each):
/// $\Phi_0 = I$, $\Gamma_0 = 0$, the first step on the model of `first`
/// $(\hat A(\delta_k), \hat B(\delta_k))$, every later one on that of `mode`
/// $(\hat A(\delta), \hat B(\delta))$.
pub(super) fn prediction_maps(
    first: &ExpandedLti,
    mode: &ExpandedLti,
    n_h: usize,
) -> (Mat<f64>, Mat<f64>) {
    let (nz, nu) = (mode.nz(), mode.nu());
    let nv = nu * (n_h + 1);
    let mut phi = Mat::<f64>::zeros(nz * (n_h + 2), nz);
    let mut gamma = Mat::<f64>::zeros(nz * (n_h + 2), nv);
    for i in 0..nz {
        phi[(i, i)] = 1.0;
    }
    for j in 0..=n_h {
        let (a, b) = if j == 0 { (&first.a_hat, &first.b_hat) } else { (&mode.a_hat, &mode.b_hat) };
        let pj = phi.as_ref().subrows(j * nz, nz).to_owned();
        let gj = gamma.as_ref().subrows(j * nz, nz).to_owned();
        let p_next = a * &pj;
        let mut g_next = a * &gj;
        for r in 0..nz {
            for c in 0..nu {
                g_next[(r, j * nu + c)] += b[(r, c)];
            }
        }
        phi.as_mut().subrows_mut((j + 1) * nz, nz).copy_from(&p_next);
        gamma.as_mut().subrows_mut((j + 1) * nz, nz).copy_from(&g_next);
    }
    (phi, gamma)
}

/// The condensed cost (9a), $\tfrac12 U^\top H U + \bar z_0^\top F_z^\top U +
/// \bar z_0^\top C \bar z_0$ over the prediction maps `phi`, `gamma` (see
/// [`prediction_maps`]): `(H, F_z, C)` with $H = 2(\sum_j \Gamma_j^\top
/// \tilde Q \Gamma_j + I_{N+1} \otimes R)$ symmetrized, $F_z = 2 \sum_j
/// \Gamma_j^\top \tilde Q \Phi_j$ and $C = \sum_j \Phi_j^\top \tilde Q
/// \Phi_j$, $j = 0..N$.
pub(super) fn condensed_cost(
    phi: &Mat<f64>,
    gamma: &Mat<f64>,
    q_tilde: &Mat<f64>,
    r: &Mat<f64>,
    nz: usize,
    nu: usize,
    n_h: usize,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let nv = nu * (n_h + 1);
    let mut hessian = Mat::<f64>::zeros(nv, nv);
    let mut f_z = Mat::<f64>::zeros(nv, nz);
    let mut c_z = Mat::<f64>::zeros(nz, nz);
    for j in 0..=n_h {
        let pj = phi.as_ref().subrows(j * nz, nz);
        let gj = gamma.as_ref().subrows(j * nz, nz);
        let qg = q_tilde * gj;
        hessian += gj.transpose() * &qg * 2.0;
        f_z += qg.transpose() * pj * 2.0;
        c_z += pj.transpose() * q_tilde * pj;
    }
    for j in 0..=n_h {
        for a in 0..nu {
            for b in 0..nu {
                hessian[(j * nu + a, j * nu + b)] += 2.0 * r[(a, b)];
            }
        }
    }
    // Symmetrize.
    let hessian = Mat::from_fn(nv, nv, |i, j| 0.5 * (hessian[(i, j)] + hessian[(j, i)]));
    (hessian, f_z, c_z)
}

/// Adds the rate cost $\sum_{j=0}^{N} \Delta u_j^\top W \Delta u_j$,
/// $\Delta u_j = u_j - u_{j-1}$, to the condensed cost `(H, F_z, C)` of
/// [`condensed_cost`] (with $W$ the symmetric part of `rate`, and $u_{-1} =
/// P\bar z_0$ the last $m$ entries of $\bar z_0$, eq. 8): $H$ gains $2W$ on
/// the diagonal blocks ($4W$ for $j < N$) and $-2W$ next to them, the block
/// of $u_0$ in $F_z$ gains $-2WP$ and $C$ gains $P^\top W P$. An all-zero
/// `rate` adds nothing (the cost is the same, bit for bit).
pub(super) fn add_rate_cost(
    (hessian, f_z, c_z): (&mut Mat<f64>, &mut Mat<f64>, &mut Mat<f64>),
    rate: &Mat<f64>,
    nx: usize,
    nu: usize,
    n_h: usize,
) {
    let entries = rate_hessian(rate.as_ref(), nu, n_h);
    if entries.is_empty() {
        return;
    }
    for &(row, col, v) in &entries {
        hessian[(row, col)] += v;
    }
    let w = |a: usize, b: usize| 0.5 * (rate[(a, b)] + rate[(b, a)]);
    for a in 0..nu {
        for b in 0..nu {
            f_z[(a, nx + b)] -= 2.0 * w(a, b);
            c_z[(nx + a, nx + b)] += w(a, b);
        }
    }
}

/// The entries `(row, col, value)` of the Hessian of the rate cost
/// $\sum_{j=0}^N \Delta u_j^\top W \Delta u_j$ in the stacked inputs
/// $(u_0, \dots, u_N)$, with $W$ the symmetric part of `rate`: $4W$ on the
/// diagonal blocks $j < N$, $2W$ on the last, $-2W$ on the blocks next to
/// them (upper then lower, per entry of $W$). Empty for an all-zero weight.
/// The one statement of the rate cost's Hessian: the condensed QP adds it,
/// clarabel's explicit-state form takes its upper triangle.
pub(crate) fn rate_hessian(
    rate: MatRef<'_, f64>,
    nu: usize,
    n_h: usize,
) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    if rate.col_iter().all(|c| c.iter().all(|&v| v == 0.0)) {
        return out;
    }
    let w = |a: usize, b: usize| 0.5 * (rate[(a, b)] + rate[(b, a)]);
    for j in 0..=n_h {
        let diag = if j < n_h { 4.0 } else { 2.0 };
        for a in 0..nu {
            for b in 0..nu {
                out.push((j * nu + a, j * nu + b, diag * w(a, b)));
                if j < n_h {
                    out.push((j * nu + a, (j + 1) * nu + b, -2.0 * w(a, b)));
                    out.push(((j + 1) * nu + a, j * nu + b, -2.0 * w(a, b)));
                }
            }
        }
    }
    out
}

/// The constraint rows of problem (9) before scaling: the rows of
/// $\mathcal Z_j(\varepsilon_k, \varepsilon)$ for $j = 1..N$, then those of
/// $\mathcal Z_f(\varepsilon_k, \varepsilon)$ (eq. 9f–g, 14).
pub(super) struct ConstraintRows {
    /// The row normals on $\bar z_j$, one row per constraint.
    pub row_normal: Mat<f64>,
    /// The stage $j$ of each row ($N + 1$ for the terminal set).
    pub row_stage: Vec<usize>,
    /// The right-hand side at $\varepsilon_k = 0$.
    pub h0: Col<f64>,
    /// The coefficient $g$ of $\varepsilon_k$ in the right-hand side.
    pub hg: Col<f64>,
}

/// The rows of the stage sets $\mathcal Z_j$, $j = 1..N$, and of the
/// terminal set $\mathcal Z_f$ of the tightening `t` of a mode with error
/// bound `eps`, with their right-hand sides split as $h_0 - \varepsilon_k
/// h_g$ (eq. 14). `g_k`, when given, replaces the coefficients $g_j$
/// ($j = 0..N$) and $g_f$ of `t` by those of the current mode's error shape
/// ([`Tightening::g_for`]).
///
/// # Errors
/// [`Error::Shape`] if `t` has no terminal set attached.
pub(super) fn constraint_rows(
    t: &Tightening,
    nz: usize,
    n_h: usize,
    eps: f64,
    g_k: Option<&(Vec<Col<f64>>, Col<f64>)>,
) -> Result<ConstraintRows> {
    let z = t.constraints();
    let term = t.terminal().ok_or(Error::Shape { what: "terminal set", expected: 1, found: 0 })?;
    let cset = term.invariant_set();
    let rz = z.nrows();
    let rc = cset.nrows();
    let nrows = rz * n_h + rc;
    let mut row_normal = Mat::<f64>::zeros(nrows, nz);
    let mut row_stage = Vec::with_capacity(nrows);
    let mut h0 = Col::<f64>::zeros(nrows);
    let mut hg = Col::<f64>::zeros(nrows);
    let mut row = 0;
    for j in 1..=n_h {
        let rhs = t.stage_rhs(j, 0.0, eps);
        for i in 0..rz {
            row_normal.as_mut().row_mut(row).copy_from(z.a().row(i));
            row_stage.push(j);
            h0[row] = rhs[i];
            hg[row] = g_k.map_or_else(|| t.g(j)[i], |(g, _)| g[j][i]);
            row += 1;
        }
    }
    let rhs_f = t.terminal_rhs(0.0, eps);
    for i in 0..rc {
        row_normal.as_mut().row_mut(row).copy_from(cset.a().row(i));
        row_stage.push(n_h + 1);
        h0[row] = rhs_f[i];
        hg[row] = g_k.map_or_else(|| term.g()[i], |(_, g_f)| g_f[i]);
        row += 1;
    }
    Ok(ConstraintRows { row_normal, row_stage, h0, hg })
}

/// Scales every row of `rows` so that its coefficients on $U$ (the row
/// normal times $\Gamma_j$ of its stage) have unit norm, rows that do not
/// depend on $U$ excepted: divides $h_0$ and $h_g$ in place and returns
/// `(G_z, scale)`, with $G_z$ the scaled coefficients on $\bar z_0$ (the
/// row normal times $\Phi_j$) and `scale` the factor of each row.
pub(super) fn scale_rows(
    rows: &mut ConstraintRows,
    phi: &Mat<f64>,
    gamma: &Mat<f64>,
    nz: usize,
) -> (Mat<f64>, Col<f64>) {
    let nrows = rows.row_stage.len();
    let mut g_z = Mat::<f64>::zeros(nrows, nz);
    let mut row_scale = Col::<f64>::zeros(nrows);
    for r in 0..nrows {
        let s = rows.row_stage[r];
        let nrm = rows.row_normal.as_ref().row(r);
        let gr = nrm * gamma.as_ref().subrows(s * nz, nz);
        let gzr = nrm * phi.as_ref().subrows(s * nz, nz);
        let norm = gr.norm_l2();
        let scale = if norm > ZERO_ROW { norm } else { 1.0 };
        row_scale[r] = scale;
        for c in 0..nz {
            g_z[(r, c)] = gzr[c] / scale;
        }
        rows.h0[r] /= scale;
        rows.hg[r] /= scale;
    }
    (g_z, row_scale)
}

/// The mixed rows of problem (9) (rows on $(\bar z_j, u_j)$, $j = 0..N$,
/// [`crate::mixed`]), scaled to unit norm on $U$ as [`scale_rows`] does.
pub(super) struct MixedQpRows {
    /// The unscaled normals on $(\bar z_j, u_j)$, stage-major.
    pub normal: Mat<f64>,
    /// The stage $j$ of each row.
    pub stage: Vec<usize>,
    /// The scaled coefficients on $\bar z_0$.
    pub g_z: Mat<f64>,
    /// The factor of each row.
    pub scale: Col<f64>,
    /// The scaled right-hand side at $\varepsilon_k = 0$.
    pub h0: Col<f64>,
    /// The scaled coefficient of $\varepsilon_k$.
    pub hg: Col<f64>,
}

/// The rows of the mixed tightening `t` at every stage $j = 0..N$ of a mode
/// with error bound `eps`; `g_k`, when given, replaces its coefficients
/// $g_j$ (columns) by those of the current mode's error shape. Row $i$ at
/// stage $j$ is $h_{z,i}^\top \bar z_j + h_{v,i}^\top u_j \le b_i -
/// c_{j,i} - \varepsilon d_{j,i} - \varepsilon_k g_{j,i}$ with $\bar z_j =
/// \Phi_j \bar z_0 + \Gamma_j U$ and $u_j$ the input rows of $\bar z_{j+1}$.
pub(super) fn mixed_rows(
    t: &MixedTightening,
    n_h: usize,
    eps: f64,
    g_k: Option<&Mat<f64>>,
    (phi, gamma, nx): (&Mat<f64>, &Mat<f64>, usize),
) -> MixedQpRows {
    let rows = t.rows();
    let (r, nz) = (rows.nrows(), phi.ncols());
    let nu = nz - nx;
    let total = r * (n_h + 1);
    let width = if r == 0 { 0 } else { nz + nu };
    let mut out = MixedQpRows {
        normal: Mat::zeros(total, width),
        stage: Vec::with_capacity(total),
        g_z: Mat::zeros(total, nz),
        scale: Col::zeros(total),
        h0: Col::zeros(total),
        hg: Col::zeros(total),
    };
    for j in 0..=n_h {
        let rhs = t.stage_rhs(j, 0.0, eps);
        let g = g_k.map_or_else(|| t.g(j), |g| g.col(j).to_owned());
        let on = |m: &Mat<f64>, row: faer::RowRef<'_, f64>| -> faer::Row<f64> {
            row.subcols(0, nz) * m.as_ref().subrows(j * nz, nz)
                + row.subcols(nz, nu) * m.as_ref().subrows((j + 1) * nz + nx, nu)
        };
        for i in 0..r {
            let k = j * r + i;
            let a = rows.a().row(i);
            out.normal.as_mut().row_mut(k).copy_from(a);
            out.stage.push(j);
            let (gu, gz) = (on(gamma, a), on(phi, a));
            let norm = gu.norm_l2();
            let scale = if norm > ZERO_ROW { norm } else { 1.0 };
            out.scale[k] = scale;
            for c in 0..nz {
                out.g_z[(k, c)] = gz[c] / scale;
            }
            out.h0[k] = rhs[i] / scale;
            out.hg[k] = g[i] / scale;
        }
    }
    out
}

/// `(G_z, scale, h_0, h_g)` of the other rows followed by those of `mixed`.
pub(super) fn append_mixed(
    mixed: &MixedQpRows,
    (g_z, scale, h0, hg): (Mat<f64>, Col<f64>, Col<f64>, Col<f64>),
) -> (Mat<f64>, Col<f64>, Col<f64>, Col<f64>) {
    if mixed.stage.is_empty() {
        return (g_z, scale, h0, hg);
    }
    let r0 = g_z.nrows();
    let total = r0 + mixed.stage.len();
    let cat =
        |a: &Col<f64>, b: &Col<f64>| Col::from_fn(total, |i| if i < r0 { a[i] } else { b[i - r0] });
    let g =
        Mat::from_fn(
            total,
            g_z.ncols(),
            |i, c| {
                if i < r0 { g_z[(i, c)] } else { mixed.g_z[(i - r0, c)] }
            },
        );
    (g, cat(&scale, &mixed.scale), cat(&h0, &mixed.h0), cat(&hg, &mixed.hg))
}
