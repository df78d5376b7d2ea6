//! Invariant sets of block-separable problems as products of the blocks'
//! sets.
//!
//! This module owns the block-by-block runs behind [`crate::max_rci`] and
//! [`crate::max_rpi`] when [`crate::structure::decompose`] splits the
//! problem: [`product_report`], the exact product
//! $C_\infty = \prod_k C_{\infty,k}$ of the blocks' maximal sets (the
//! pre-set of a product is the product of the pre-sets, see
//! `crate::structure`), and [`product_seed`], the product of the blocks'
//! maximal sets without the coupling rows intersected with all of
//! $\mathcal X$, an outer bound of the maximal set that the outside-in
//! iteration starts from. The algorithm that runs on one block is passed in
//! (a [`Solver`]), so this module depends on neither recursion.
//!
//! The blocks run one after the other on the calling thread, each with the
//! time left of [`Options::time_budget`] and the whole
//! [`Options::max_iter`]; the progress callback sees each block's
//! [`Progress`] (its iterate and facets) with [`Progress::iterations`]
//! counted on from the blocks before it.

use crate::error::{Error, OuterBound, Result, Role};
use crate::options::Options;
use crate::report::{Progress, Report, Restart, Structure, Verdict, Witness};
use crate::structure::{Block, Decomposition};
use crate::system::System;
use faer::Col;
use polytope::Polytope;
use std::ops::ControlFlow;
use std::time::Instant;

/// The computation run on one block: `(system, constraints, inputs,
/// options, progress)` to its report (the public recursions, with
/// [`Options::exploit_structure`] off).
pub(crate) type Solver<'a> = &'a mut dyn FnMut(
    &System,
    &Polytope,
    Option<&Polytope>,
    &Options,
    &mut dyn FnMut(&Progress) -> ControlFlow<()>,
) -> Result<Report>;

/// What one block's run gave.
enum Outcome {
    Converged(Box<Report>),
    /// Stopped by the cap or the budget, with its outer bound.
    Outer(Box<OuterBound>),
}

/// The options of a block's run: `opts` with the time left and without
/// structure (the block is already split as finely as it goes).
fn block_options(opts: &Options, start: Instant) -> Options {
    Options {
        time_budget: opts.time_budget.map(|b| b.saturating_sub(start.elapsed())),
        exploit_structure: false,
        ..*opts
    }
}

/// Runs `solve` on every block in turn. A block stopped by the cap or the
/// budget is kept as an outer bound when `keep_outer` is set; otherwise,
/// and always for one stopped by the callback, the run ends with
/// [`Error::NotConverged`] carrying the product of the blocks' outer
/// bounds (the sets of the blocks done, that block's iterate, the
/// constraints of the blocks not run).
#[allow(clippy::too_many_arguments)]
fn run_blocks(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    blocks: &[Block],
    opts: &Options,
    start: Instant,
    keep_outer: bool,
    on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
    solve: Solver<'_>,
) -> Result<Vec<Outcome>> {
    let mut done: Vec<Outcome> = Vec::with_capacity(blocks.len());
    let mut offset = 0usize;
    for bl in blocks {
        let (xk, uk) = bl.constraints(x, input);
        let xk = xk.ok_or(Error::Unbounded { role: Role::Constraints })?;
        let sk = bl.system(sys)?;
        let mut cb = |p: &Progress| {
            let mut q = p.clone();
            q.iterations += offset;
            on_progress(&q)
        };
        let outcome = match solve(&sk, &xk, uk.as_ref(), &block_options(opts, start), &mut cb) {
            Ok(r) => Outcome::Converged(Box::new(r)),
            Err(Error::NotConverged(o))
                if keep_outer && o.termination != crate::Termination::Stopped =>
            {
                Outcome::Outer(o)
            }
            Err(Error::NotConverged(o)) => {
                let mut sets: Vec<Polytope> = done.iter().map(|d| set_of(d).clone()).collect();
                sets.push(o.outer_bound.clone());
                for b in &blocks[sets.len()..] {
                    let xb = b.constraints(x, input).0;
                    sets.push(xb.ok_or(Error::Unbounded { role: Role::Constraints })?);
                }
                return Err(Error::NotConverged(Box::new(OuterBound {
                    outer_bound: product(&sets, blocks, sys.dim()),
                    elapsed: start.elapsed(),
                    iterations: offset + o.iterations,
                    ..*o
                })));
            }
            Err(e) => return Err(e),
        };
        offset += match &outcome {
            Outcome::Converged(r) => r.iterations,
            Outcome::Outer(o) => o.iterations,
        };
        done.push(outcome);
    }
    Ok(done)
}

fn set_of(o: &Outcome) -> &Polytope {
    match o {
        Outcome::Converged(r) => &r.set,
        Outcome::Outer(o) => &o.outer_bound,
    }
}

/// $\prod_k P_k$ with factor $k$ on the states of block $k$.
fn product(sets: &[Polytope], blocks: &[Block], n: usize) -> Polytope {
    let factors: Vec<(&Polytope, &[usize])> =
        sets.iter().zip(blocks).map(|(s, b)| (s, b.states.as_slice())).collect();
    Polytope::product_on(&factors, n)
}

/// The state coordinates of each block.
fn coordinates(blocks: &[Block]) -> Vec<Vec<usize>> {
    blocks.iter().map(|b| b.states.clone()).collect()
}

/// The facets of every iterate of the product: a block that converged
/// stays at its last iterate.
fn combined_facets(reports: &[Report]) -> Vec<usize> {
    let len = reports.iter().map(|r| r.facets.len()).max().unwrap_or(0);
    (0..len)
        .map(|t| reports.iter().map(|r| r.facets.get(t).or(r.facets.last()).unwrap_or(&0)).sum())
        .collect()
}

/// The maximal RCI (or RPI) set of a problem that splits into `blocks`
/// (no coupling row) as the product of the blocks' maximal sets, each
/// computed by `solve`.
///
/// The report: the product set (irredundant: its rows are the blocks'
/// irredundant rows), iterations and determinedness index the largest of
/// the blocks' (the product's iterate $t$ is the product of the blocks'
/// iterates $t$, fixed once every block is), facets per iterate summed,
/// residual the largest, the first restart, the verdict composed exactly
/// from the blocks' ([`product_verdict`]) and [`Structure::Product`].
///
/// # Errors
/// Those of the blocks' runs; [`Error::NotConverged`] with the product of
/// the blocks' outer bounds when a block stops.
#[allow(clippy::too_many_arguments)]
pub(crate) fn product_report(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    blocks: &[Block],
    opts: &Options,
    start: Instant,
    on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
    solve: Solver<'_>,
) -> Result<Report> {
    let outcomes = run_blocks(sys, x, input, blocks, opts, start, false, on_progress, solve)?;
    let reports: Vec<Report> = outcomes
        .into_iter()
        .filter_map(|o| match o {
            Outcome::Converged(r) => Some(*r),
            Outcome::Outer(_) => None,
        })
        .collect();
    let Some(first) = reports.first() else {
        return Err(Error::EmptyOperand { role: Role::Constraints });
    };
    let sets: Vec<Polytope> = reports.iter().map(|r| r.set.clone()).collect();
    let set = product(&sets, blocks, sys.dim());
    let verdict = match reports.iter().map(|r| r.verdict.clone()).collect::<Option<Vec<_>>>() {
        Some(v) => Some(product_verdict(&v, &sets, blocks, sys)?),
        None => None,
    };
    let restart: Option<Restart> = reports.iter().find_map(|r| r.restart.clone());
    Ok(Report {
        set,
        termination: first.termination,
        method: first.method,
        iterations: reports.iter().map(|r| r.iterations).max().unwrap_or(0),
        determinedness_index: reports.iter().map(|r| r.determinedness_index).max().flatten(),
        verdict,
        facets: combined_facets(&reports),
        residual: reports.iter().map(|r| r.residual).fold(f64::NEG_INFINITY, f64::max),
        elapsed: start.elapsed(),
        bracket: None,
        restart,
        structure: Structure::Product { blocks: coordinates(blocks) },
    })
}

/// The starting set of the outside-in iteration for a problem whose blocks
/// only coupling rows join: $\Omega_0 = \mathcal X \cap \prod_k C_k$ with
/// $C_k$ block $k$'s maximal RCI set in its constraints without the
/// coupling rows (or, when its run stops at the cap or the budget, its
/// last iterate: an outer bound too), irredundant; and the iterations the
/// blocks took. `None` when a block is unbounded without the coupling rows
/// (no seed: the caller runs on the whole state).
///
/// Every RCI subset of $\mathcal X$ lies in the maximal RCI set of the
/// relaxed product problem, $\prod_k C_k$, so $\Omega_0$ contains the
/// maximal RCI set, and the outside-in iteration from it converges to that
/// set exactly (its iterates decrease and contain every RCI subset of
/// $\mathcal X$; its fixed point is RCI in $\mathcal X$).
///
/// # Errors
/// Those of the blocks' runs ([`Error::EmptySet`] when a relaxed block has
/// no RCI set, hence neither has the whole problem);
/// [`Error::NotConverged`] when the callback stops a block.
#[allow(clippy::too_many_arguments)]
pub(crate) fn product_seed(
    sys: &System,
    x: &Polytope,
    input: Option<&Polytope>,
    d: &Decomposition,
    opts: &Options,
    start: Instant,
    on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
    solve: Solver<'_>,
) -> Result<Option<(Polytope, usize)>> {
    let outcomes = match run_blocks(sys, x, input, &d.blocks, opts, start, true, on_progress, solve)
    {
        Err(Error::Unbounded { role: Role::Constraints }) => return Ok(None),
        r => r?,
    };
    let iterations = outcomes
        .iter()
        .map(|o| match o {
            Outcome::Converged(r) => r.iterations,
            Outcome::Outer(o) => o.iterations,
        })
        .sum();
    let sets: Vec<Polytope> = outcomes.iter().map(|o| set_of(o).clone()).collect();
    let seed = x.intersection(&product(&sets, &d.blocks, sys.dim())).remove_redundant(opts.tol)?;
    Ok(Some((seed, iterations)))
}

/// The verdict of a product set from its blocks' verdicts (`verdicts[k]`
/// of `sets[k]`), exactly: the rows of the product's pre-set are the
/// blocks' rows padded with zeros, and the support of the product in a
/// padded direction is the block's, so every margin is a block's margin.
/// It holds when every block's holds; its worst margin is the smallest, at
/// the witness of that block lifted to the whole state (a row index
/// shifted past the rows of the blocks before it; a normal padded with
/// zeros; a point completed by the Chebyshev centres of the other blocks'
/// sets, an input by zeros on the other blocks' inputs).
///
/// # Errors
/// [`Error::EmptyOperand`] for no verdict; Chebyshev-centre failures.
pub(crate) fn product_verdict(
    verdicts: &[Verdict],
    sets: &[Polytope],
    blocks: &[Block],
    sys: &System,
) -> Result<Verdict> {
    let worst = (0..verdicts.len())
        .min_by(|&i, &j| verdicts[i].worst_margin.total_cmp(&verdicts[j].worst_margin))
        .ok_or(Error::EmptyOperand { role: Role::Candidate })?;
    let v = &verdicts[worst];
    let n = sys.dim();
    let pad = |c: &Col<f64>| {
        let mut full = Col::<f64>::zeros(n);
        for (j, &s) in blocks[worst].states.iter().enumerate() {
            full[s] = c[j];
        }
        full
    };
    let complete = |c: &Col<f64>| -> Result<Col<f64>> {
        let mut full = pad(c);
        for (k, bl) in blocks.iter().enumerate().filter(|(k, _)| *k != worst) {
            let centre = sets[k].chebyshev_center()?.center;
            for (j, &s) in bl.states.iter().enumerate() {
                full[s] = centre[j];
            }
        }
        Ok(full)
    };
    let witness = match &v.witness {
        Witness::Row { row, input_row: false } => Witness::Row {
            row: row + sets[..worst].iter().map(Polytope::nrows).sum::<usize>(),
            input_row: false,
        },
        w @ Witness::Row { .. } => w.clone(),
        Witness::PreFacet { normal, rhs, point } => {
            Witness::PreFacet { normal: pad(normal), rhs: *rhs, point: complete(point)? }
        }
        Witness::Point { point, input } => Witness::Point {
            point: complete(point)?,
            input: input.as_ref().map(|u| {
                let mut full = Col::<f64>::zeros(sys.ninputs());
                for (j, &l) in blocks[worst].inputs.iter().enumerate() {
                    full[l] = u[j];
                }
                full
            }),
        },
    };
    Ok(Verdict { holds: verdicts.iter().all(|v| v.holds), worst_margin: v.worst_margin, witness })
}

#[cfg(test)]
mod tests;
