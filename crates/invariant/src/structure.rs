//! Block structure of $z^+ = A z + B u + w$ with its constraints.
//!
//! This module owns [`decompose`] and what it finds, a [`Decomposition`]
//! into [`Block`]s: the finest partition of the state coordinates (with
//! the inputs they drive) under which, after a permutation, $A$ and $B$ are
//! block diagonal, the disturbance set is a product
//! $\mathcal W = \prod_k \mathcal W_k$ (as [`polytope::Support::coordinate_blocks`]
//! proves it) and every row of the input set $\mathcal U$ touches one
//! block. The rows of the constraint set $\mathcal X$ that touch two blocks
//! or more are the **coupling rows**. [`Block::system`] and
//! [`Block::constraints`] give a block's own problem.
//!
//! The partition is the connected components of the coupling graph on the
//! $n$ states and $m$ inputs: state $i$ — state $j$ when $A_{ij} \ne 0$ or
//! $A_{ji} \ne 0$, state $i$ — input $l$ when $B_{il} \ne 0$, and the
//! variables of one block of $\mathcal W$ or one row of $\mathcal U$
//! together. Only structural zeros count: an entry is zero when it is
//! exactly `0.0` (no tolerance; see [`polytope::blocks`]). A $\mathcal W$
//! that cannot prove a product structure is one block, so the answer is
//! then "no split".
//!
//! # Why the product is exact
//! With $z = (z_1, \dots, z_K)$ in the blocks, $\mathcal X = \prod_k
//! \mathcal X_k$, $\mathcal U = \prod_k \mathcal U_k$ and $\mathcal W =
//! \prod_k \mathcal W_k$, the pre-set of a product is the product of the
//! pre-sets: $z \in \mathrm{Pre}(\prod_k \Omega_k)$ iff there are inputs
//! $u_k \in \mathcal U_k$ with $A_k z_k + B_k u_k + w_k \in \Omega_k$ for
//! all $w_k \in \mathcal W_k$ and every $k$, and the $u_k$, $w_k$ of
//! different blocks are independent. So every outside-in iterate is the
//! product of the blocks' iterates, $\Omega_{t+1} = \prod_k (\mathcal X_k
//! \cap \mathrm{Pre}_k(\Omega_{k,t}))$, and the maximal RCI (or RPI) set is
//! the product of the blocks' maximal sets. Without the coupling rows,
//! $\mathcal X \subseteq \mathcal X' = \prod_k \mathcal X'_k$, and the
//! product of the maximal sets in $\mathcal X'$ contains the maximal set in
//! $\mathcal X$: an outer bound.

use crate::system::System;
use faer::Mat;
use polytope::blocks::Partition;
use polytope::{LinearMap, Polytope};

/// One block: state coordinates and the inputs they are driven by.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    /// Its state coordinates, increasing.
    pub states: Vec<usize>,
    /// Its inputs, increasing (possibly none).
    pub inputs: Vec<usize>,
}

/// The block structure of a system with its constraints ([`decompose`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Decomposition {
    /// The blocks of the dynamics, $\mathcal W$ and $\mathcal U$ (at least
    /// one), ordered by their first state coordinate.
    pub blocks: Vec<Block>,
    /// Rows of the constraint set that touch two blocks or more.
    pub coupling_rows: Vec<usize>,
    /// The blocks of the whole problem, coupling rows included: the
    /// components of [`Decomposition::blocks`] that coupling rows join, as
    /// indices into it (each list increasing, ordered by first block).
    pub joined: Vec<Vec<usize>>,
}

impl Decomposition {
    /// Whether the whole problem splits: two blocks or more remain after the
    /// coupling rows joined theirs.
    pub fn is_product(&self) -> bool {
        self.joined.len() >= 2
    }

    /// The blocks of the whole problem ([`Decomposition::joined`]) as blocks
    /// of states and inputs.
    pub fn joined_blocks(&self) -> Vec<Block> {
        self.joined
            .iter()
            .map(|group| {
                let mut states: Vec<usize> =
                    group.iter().flat_map(|&g| self.blocks[g].states.iter().copied()).collect();
                let mut inputs: Vec<usize> =
                    group.iter().flat_map(|&g| self.blocks[g].inputs.iter().copied()).collect();
                states.sort_unstable();
                inputs.sort_unstable();
                Block { states, inputs }
            })
            .collect()
    }
}

/// The block structure of `sys` with the constraint set `x` and the input
/// set `input` ($\mathbb R^m$ when `None`): see the module documentation.
///
/// Inputs that drive no state belong to no block (they change nothing).
///
/// # Panics
/// If `x` is not in $\mathbb R^n$ or `input` not in $\mathbb R^m$.
#[track_caller]
pub fn decompose(sys: &System, x: &Polytope, input: Option<&Polytope>) -> Decomposition {
    let (n, m) = (sys.dim(), sys.ninputs());
    assert_eq!(x.dim(), n, "decompose: the constraint set's dimension differs from the system's");
    // Nodes: states 0..n, inputs n..n+m.
    let mut p = Partition::singletons(n + m);
    let (a, b) = (sys.a(), sys.b());
    for i in 0..n {
        for j in 0..n {
            if a[(i, j)] != 0.0 {
                p.union(i, j);
            }
        }
        for l in 0..m {
            if b[(i, l)] != 0.0 {
                p.union(i, n + l);
            }
        }
    }
    match sys.w().coordinate_blocks() {
        Some(labels) if labels.len() == n => {
            let mut lifted: Vec<usize> = labels;
            lifted.extend(n..n + m);
            // Input labels distinct from every W label.
            let top = lifted[..n].iter().copied().max().map_or(0, |t| t + 1);
            for (l, v) in lifted[n..].iter_mut().enumerate() {
                *v = top + l;
            }
            p.join_labels(&lifted);
        }
        _ => p.union_all(0..n),
    }
    if let Some(u) = input {
        assert_eq!(u.dim(), m, "decompose: the input set's dimension differs from the system's");
        for r in 0..u.nrows() {
            p.union_all((0..m).filter(|&l| u.a()[(r, l)] != 0.0).map(|l| n + l));
        }
    }
    let labels = p.labels();
    let blocks = blocks_of(&labels, n, m);
    let block_of =
        |state: usize| blocks.iter().position(|bl| bl.states.binary_search(&state).is_ok());
    let mut joined = Partition::singletons(blocks.len());
    let mut coupling_rows = Vec::new();
    for r in 0..x.nrows() {
        let touched: Vec<usize> =
            (0..n).filter(|&j| x.a()[(r, j)] != 0.0).filter_map(block_of).collect();
        if touched.iter().any(|&t| t != touched[0]) {
            coupling_rows.push(r);
            joined.union_all(touched);
        }
    }
    Decomposition { blocks, coupling_rows, joined: joined.groups() }
}

/// The blocks of a canonical labelling of states and inputs: one per label
/// that has a state.
fn blocks_of(labels: &[usize], n: usize, m: usize) -> Vec<Block> {
    let mut out: Vec<(usize, Block)> = Vec::new();
    for i in 0..n {
        match out.iter_mut().find(|(l, _)| *l == labels[i]) {
            Some((_, bl)) => bl.states.push(i),
            None => out.push((labels[i], Block { states: vec![i], inputs: Vec::new() })),
        }
    }
    for l in 0..m {
        if let Some((_, bl)) = out.iter_mut().find(|(lab, _)| *lab == labels[n + l]) {
            bl.inputs.push(l);
        }
    }
    out.into_iter().map(|(_, b)| b).collect()
}

impl Block {
    /// The block's own system $z_k^+ = A_k z_k + B_k u_k + w_k$, $w_k \in
    /// \pi_k \mathcal W$ (the projection of $\mathcal W$ onto the block,
    /// whose support function is that of $\mathcal W$ in the padded
    /// direction).
    ///
    /// # Errors
    /// Those of [`System::new`] (none for a block of a valid system).
    pub fn system(&self, sys: &System) -> crate::Result<System> {
        let (s, i) = (&self.states, &self.inputs);
        let a = Mat::from_fn(s.len(), s.len(), |r, c| sys.a()[(s[r], s[c])]);
        let b = Mat::from_fn(s.len(), i.len(), |r, c| sys.b()[(s[r], i[c])]);
        let select = Mat::from_fn(s.len(), sys.dim(), |r, c| if s[r] == c { 1.0 } else { 0.0 });
        System::new(a, b, LinearMap::new(select, sys.w_shared()))
    }

    /// The block's constraints: the rows of `x` that touch only its states,
    /// on them, and the rows of `input` on its inputs (`None` when it has no
    /// input, or no row bounds them: $\mathbb R^{m_k}$). `None` for the
    /// state constraints when no row of `x` lies in the block.
    pub fn constraints(
        &self,
        x: &Polytope,
        input: Option<&Polytope>,
    ) -> (Option<Polytope>, Option<Polytope>) {
        let u = match input {
            Some(u) if !self.inputs.is_empty() => u.rows_on(&self.inputs),
            _ => None,
        };
        (x.rows_on(&self.states), u)
    }
}

#[cfg(test)]
mod tests;
