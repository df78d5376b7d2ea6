//! Cartesian products of H-polytopes and their coordinate blocks.
//!
//! This module owns [`Polytope::cartesian_product`] ($P \times Q = \{(p,
//! q) : p \in P,\ q \in Q\}$), [`Polytope::product_on`] (a product whose
//! factors sit on given coordinates, i.e. a product followed by a
//! permutation), [`Polytope::rows_on`] (the rows that touch only some
//! coordinates, on those coordinates) and [`Polytope::row_blocks`] (the
//! coordinates the rows couple). With $P = \{A_P p \le b_P\}$ and $Q =
//! \{A_Q q \le b_Q\}$,
//! $$P \times Q = \left\{x : \begin{bmatrix} A_P & 0 \\ 0 & A_Q
//! \end{bmatrix} x \le \begin{bmatrix} b_P \\ b_Q \end{bmatrix}\right\},$$
//! no LP needed: the rows are copied bit for bit, padded with exact zeros,
//! so they stay unit-norm.

use crate::blocks::Partition;
use crate::polytope::Polytope;
use faer::{Col, Mat};

impl Polytope {
    /// $P \times Q \subseteq \mathbb R^{n_P + n_Q}$, the coordinates of `self`
    /// first. Rows are those of `self` then those of `q`, padded with zeros;
    /// irredundant factors with non-empty partners give an irredundant
    /// product.
    ///
    /// # Example
    /// ```
    /// use faer::col;
    /// use polytope::{Polytope, Tol};
    /// let p = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    /// let q = Polytope::from_bounds(col![0.0].as_ref(), col![2.0].as_ref()).unwrap();
    /// let pq = p.cartesian_product(&q);
    /// assert!(pq.contains(col![-1.0, 2.0].as_ref(), Tol::DEFAULT));
    /// assert!(!pq.contains(col![0.0, 2.5].as_ref(), Tol::DEFAULT));
    /// ```
    #[must_use]
    pub fn cartesian_product(&self, q: &Polytope) -> Polytope {
        let (np, nq) = (self.dim(), q.dim());
        let first: Vec<usize> = (0..np).collect();
        let second: Vec<usize> = (np..np + nq).collect();
        Polytope::product_on(&[(self, &first), (q, &second)], np + nq)
    }

    /// $\{x \in \mathbb R^n : x_{I_k} \in P_k \text{ for every } k\}$ for
    /// the factors $(P_k, I_k)$: the $j$-th coordinate of factor $k$ is the
    /// product's coordinate given by the $j$-th entry of $I_k$. The rows are the factors' in order, each
    /// copied bit for bit into the columns $I_k$.
    ///
    /// # Panics
    /// If a factor's dimension differs from the length of its index list,
    /// if the index lists are not a partition of $\{0, \dots, n - 1\}$, or if
    /// there are no factors.
    #[track_caller]
    #[must_use]
    pub fn product_on(factors: &[(&Polytope, &[usize])], n: usize) -> Polytope {
        assert!(!factors.is_empty(), "product_on: no factors");
        let mut seen = vec![false; n];
        for (p, idx) in factors {
            assert_eq!(
                p.dim(),
                idx.len(),
                "product_on: a factor's dimension differs from its indices"
            );
            for &i in *idx {
                assert!(i < n && !seen[i], "product_on: the indices are not a partition of 0..n");
                seen[i] = true;
            }
        }
        assert!(seen.iter().all(|&s| s), "product_on: the indices are not a partition of 0..n");
        let rows: usize = factors.iter().map(|(p, _)| p.nrows()).sum();
        let mut a = Mat::<f64>::zeros(rows, n);
        let mut b = Col::<f64>::zeros(rows);
        let mut r = 0;
        for (p, idx) in factors {
            for i in 0..p.nrows() {
                for (j, &c) in idx.iter().enumerate() {
                    a[(r, c)] = p.a()[(i, j)];
                }
                b[r] = p.b()[i];
                r += 1;
            }
        }
        Polytope::from_unit_rows(a, b)
    }

    /// The rows of `self` whose non-zero entries all lie in `coords`, on
    /// those coordinates (in the order of `coords`): a polytope in
    /// $\mathbb R^{|I|}$ that contains the projection of `self` onto the
    /// coordinates $I$, and equals it when every row of `self` lies in a
    /// block of `coords` or of its complement ([`Polytope::row_blocks`]).
    /// `None` when no row lies in `coords` (the projection is then
    /// unconstrained by rows of its own).
    ///
    /// # Panics
    /// If a coordinate is out of range or repeated, or `coords` is empty.
    #[track_caller]
    pub fn rows_on(&self, coords: &[usize]) -> Option<Polytope> {
        let n = self.dim();
        assert!(!coords.is_empty(), "rows_on: no coordinates");
        let mut inside = vec![false; n];
        for &c in coords {
            assert!(c < n && !inside[c], "rows_on: a coordinate is out of range or repeated");
            inside[c] = true;
        }
        let keep: Vec<usize> = (0..self.nrows())
            .filter(|&i| (0..n).all(|j| inside[j] || self.a()[(i, j)] == 0.0))
            .collect();
        if keep.is_empty() {
            return None;
        }
        let a = Mat::from_fn(keep.len(), coords.len(), |i, j| self.a()[(keep[i], coords[j])]);
        let b = Col::from_fn(keep.len(), |i| self.b()[keep[i]]);
        // The dropped entries are exact zeros: the rows keep their norms.
        Some(Polytope::from_unit_rows(a, b))
    }

    /// The partition of the coordinates whose groups are the components of
    /// the graph in which a row joins the coordinates of its non-zero
    /// entries (structural zeros only, see [`crate::blocks`]). Every row
    /// touches one group, so `self` is the product of its
    /// [`Polytope::rows_on`] the groups (a group no row touches is
    /// unconstrained).
    pub fn row_blocks(&self) -> Partition {
        let n = self.dim();
        let mut p = Partition::singletons(n);
        for i in 0..self.nrows() {
            p.union_all((0..n).filter(|&j| self.a()[(i, j)] != 0.0));
        }
        p
    }
}

#[cfg(test)]
mod tests;
