//! The uncertain linear system $z^+ = A z + B u + w$, $w \in \mathcal W$.
//!
//! This module owns [`System`]: validated matrices $A$ ($n \times n$) and
//! $B$ ($n \times m$, possibly $m = 0$ for a closed loop) and the disturbance
//! set $\mathcal W$, held through its support function. For the paper's
//! terminal set (eq. 13) $A = \hat A(\delta)$, $B = \hat B(\delta)$ and
//! $\mathcal W = L_N \hat F \widehat{\mathcal W}(\varepsilon, \varepsilon)$.

use crate::error::{Error, Result, Role};
use faer::{Col, Mat, MatRef};
use polytope::{Polytope, Support};
use std::sync::Arc;

/// $z^+ = A z + B u + w$ with $w \in \mathcal W$.
///
/// Cloning is cheap for the disturbance set (it is shared).
///
/// # Example
/// ```
/// use faer::{mat, Mat};
/// use invariant::System;
/// use polytope::{Ball, Norm};
/// let w = Ball::centered(Norm::Inf, 2, 0.1).unwrap();
/// let sys = System::new(mat![[1.0, 1.0], [0.0, 1.0]], mat![[0.5], [1.0]], w).unwrap();
/// assert_eq!((sys.dim(), sys.ninputs()), (2, 1));
/// let k = mat![[-0.5, -1.0]];
/// let cl = sys.closed_loop(k.as_ref());
/// assert_eq!(cl.ninputs(), 0);
/// ```
#[derive(Clone)]
pub struct System {
    a: Mat<f64>,
    b: Mat<f64>,
    w: Arc<dyn Support + Send + Sync>,
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("a", &self.a)
            .field("b", &self.b)
            .field("w_dim", &self.w.dim())
            .finish()
    }
}

fn check_finite(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(Error::NonFinite { what, row: i, col: j });
            }
        }
    }
    Ok(())
}

impl System {
    /// The system with state matrix `a`, input matrix `b` and disturbance
    /// set `w`.
    ///
    /// # Errors
    /// [`Error::Shape`] if `a` is not square or empty, `b` has another number
    /// of rows, or `w` another dimension; [`Error::NonFinite`] for NaN or
    /// infinite entries; [`Error::EmptyOperand`] if `w` is empty;
    /// [`Error::Unbounded`] if `w` is unbounded; [`Error::Support`] if its
    /// support function fails.
    pub fn new(a: Mat<f64>, b: Mat<f64>, w: impl Support + Send + Sync + 'static) -> Result<Self> {
        let n = a.nrows();
        if n == 0 {
            return Err(Error::Shape { what: "rows of A", expected: 1, found: 0 });
        }
        if a.ncols() != n {
            return Err(Error::Shape { what: "columns of A", expected: n, found: a.ncols() });
        }
        if b.nrows() != n {
            return Err(Error::Shape { what: "rows of B", expected: n, found: b.nrows() });
        }
        if w.dim() != n {
            return Err(Error::Shape { what: "dimension of W", expected: n, found: w.dim() });
        }
        check_finite("A", a.as_ref())?;
        check_finite("B", b.as_ref())?;
        // W must be non-empty and bounded: probe ±e_j.
        for j in 0..n {
            for s in [1.0, -1.0] {
                let d = Col::from_fn(n, |i| if i == j { s } else { 0.0 });
                let h = w.support(d.as_ref())?;
                if h == f64::NEG_INFINITY {
                    return Err(Error::EmptyOperand { role: Role::Disturbance });
                }
                if h == f64::INFINITY {
                    return Err(Error::Unbounded { role: Role::Disturbance });
                }
            }
        }
        Ok(System { a, b, w: Arc::new(w) })
    }

    /// The input-free system $z^+ = A z + w$ (a closed loop), with $m = 0$.
    ///
    /// # Errors
    /// As [`System::new`].
    pub fn autonomous(a: Mat<f64>, w: impl Support + Send + Sync + 'static) -> Result<Self> {
        let n = a.nrows();
        System::new(a, Mat::zeros(n, 0), w)
    }

    /// The closed loop $z^+ = (A + B K) z + w$ under the linear feedback
    /// $u = K z$, as an input-free system.
    ///
    /// Input constraints do not carry over: intersect the constraints with
    /// $\{z : K z \in \mathcal U\}$ (see [`feedback_constraints`]).
    ///
    /// # Panics
    /// If `k` is not `m × n` or has a non-finite entry.
    #[track_caller]
    #[must_use]
    pub fn closed_loop(&self, k: MatRef<'_, f64>) -> System {
        assert!(
            k.nrows() == self.ninputs() && k.ncols() == self.dim(),
            "closed_loop: K must be m × n"
        );
        assert!(k.is_all_finite(), "closed_loop: K has a non-finite entry");
        let a_cl = &self.a + &self.b * k;
        System { a: a_cl, b: Mat::zeros(self.dim(), 0), w: Arc::clone(&self.w) }
    }

    /// State dimension $n$.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }

    /// Input dimension $m$ (zero for a closed loop).
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// $A$.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// $B$.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }

    /// $\mathcal W$.
    pub fn w(&self) -> &(dyn Support + Send + Sync) {
        &*self.w
    }

    /// The shared handle to $\mathcal W$.
    pub fn w_shared(&self) -> Arc<dyn Support + Send + Sync> {
        Arc::clone(&self.w)
    }
}

/// $\mathcal X \cap \{z : K z \in \mathcal U\}$: the constraints of the closed
/// loop under $u = K z$ when the inputs are bounded by a separate polytope.
///
/// # Panics
/// If `k` is not `input.dim() × x.dim()`.
#[track_caller]
#[must_use]
pub fn feedback_constraints(x: &Polytope, k: MatRef<'_, f64>, input: &Polytope) -> Polytope {
    assert!(
        k.nrows() == input.dim() && k.ncols() == x.dim(),
        "feedback_constraints: K must be m × n"
    );
    x.intersection(&input.preimage(k))
}
