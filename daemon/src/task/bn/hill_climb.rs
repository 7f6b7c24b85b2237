//! Greedy hill climbing on the BIC score in the space of DAGs (paper D, Section III-B: "a
//! greedy search algorithm ... local and in the space of DAGs", started from the maximum
//! weight spanning tree as suggested by Leray & François 2004). Moves: add, remove or
//! reverse one arc, keeping the graph acyclic. The move semantics (best move each step,
//! stop when its gain is ≤ epsilon, a tabu list of the inverses of recent moves, fixed and
//! forbidden arcs) follow pgmpy's `HillClimbSearch`, so results can be compared with it.
//!
//! Speed: BIC decomposes over families, so each step only needs the score change of
//! toggling one parent of one node. Those changes are kept in an n × n table and only the
//! rows of nodes whose parent set just changed are recomputed; family scores are memoised
//! by [`BicScorer`]. Acyclicity uses the transitive closure (bitsets) of the current DAG,
//! rebuilt once per step.

mod search;

use crate::task::bn::{BnError, DiscreteData};

use crate::task::bn::mwst::chow_liu;
use crate::task::bn::score::{BicScorer, check_dag};
use search::Search;

/// One local change of the DAG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Move {
    /// Add the arc `from → to`.
    Add {
        /// Tail of the arc.
        from: usize,
        /// Head of the arc.
        to: usize,
    },
    /// Remove the arc `from → to`.
    Remove {
        /// Tail of the arc.
        from: usize,
        /// Head of the arc.
        to: usize,
    },
    /// Replace the existing arc `from → to` by `to → from`.
    Reverse {
        /// Tail of the arc before the move.
        from: usize,
        /// Head of the arc before the move.
        to: usize,
    },
}

/// Options of [`hill_climb`]. `Default` matches pgmpy's `HillClimbSearch.estimate`
/// defaults (no in-degree limit, 10^6 iterations, epsilon 1e-4, tabu length 100).
#[derive(Debug, Clone, PartialEq)]
pub struct HillClimbOptions {
    /// Most parents a node may get from the search (arcs of the start DAG are kept).
    pub max_parents: Option<usize>,
    /// Most moves applied.
    pub max_iterations: usize,
    /// Stop when the best move improves the score by at most this (≥ 0).
    pub epsilon: f64,
    /// Length of the tabu list: after a move, its inverse is barred for this many moves
    /// (0 disables it). With tabu the end point is a local optimum among non-tabu moves.
    pub tabu_length: usize,
    /// Arcs `(from, to)` that must not be in the result (removed from the start DAG).
    pub forbidden: Vec<(usize, usize)>,
    /// Arcs `(from, to)` that must be in the result (added to the start DAG, never removed
    /// or reversed).
    pub required: Vec<(usize, usize)>,
}

impl Default for HillClimbOptions {
    fn default() -> Self {
        Self {
            max_parents: None,
            max_iterations: 1_000_000,
            epsilon: 1e-4,
            tabu_length: 100,
            forbidden: Vec::new(),
            required: Vec::new(),
        }
    }
}

/// A move that was applied and its score gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AppliedMove {
    /// The move.
    pub change: Move,
    /// BIC after minus BIC before (> epsilon).
    pub delta: f64,
}

/// Outcome of [`hill_climb`].
#[derive(Debug, Clone, PartialEq)]
pub struct HillClimbResult {
    /// Parent sets of the final DAG (each sorted ascending).
    pub parents: Vec<Vec<usize>>,
    /// BIC of the final DAG.
    pub score: f64,
    /// BIC of the start DAG after applying required / forbidden arcs.
    pub start_score: f64,
    /// Search steps run (each scans all legal moves; the last may find none to apply).
    pub iterations: usize,
    /// The moves applied, in order.
    pub moves: Vec<AppliedMove>,
}

/// Validate an arc list against `n` nodes.
fn check_arcs(name: &str, arcs: &[(usize, usize)], n: usize) -> Result<(), BnError> {
    for &(a, b) in arcs {
        if a >= n || b >= n || a == b {
            return Err(crate::task::bn::invalid_option(
                name,
                format!("arc ({a}, {b}) is not an arc between two of the {n} variables"),
            ));
        }
    }
    Ok(())
}

/// Greedy hill climbing on BIC from the DAG `start` (parent sets over the columns of
/// `data`). The score never decreases; the result is a local optimum: no legal, non-tabu
/// single move improves it by more than `options.epsilon` (unless `max_iterations` ran out).
pub fn hill_climb(
    data: &DiscreteData,
    start: &[Vec<usize>],
    options: &HillClimbOptions,
) -> Result<HillClimbResult, BnError> {
    check_dag(data, start)?;
    let n = data.width();
    if !(options.epsilon.is_finite() && options.epsilon >= 0.0) {
        return Err(crate::task::bn::invalid_option(
            "epsilon",
            format!("must be finite and >= 0, got {}", options.epsilon),
        ));
    }
    check_arcs("forbidden", &options.forbidden, n)?;
    check_arcs("required", &options.required, n)?;
    if let Some(&(a, b)) = options
        .required
        .iter()
        .find(|arc| options.forbidden.contains(arc))
    {
        return Err(crate::task::bn::invalid_option(
            "required",
            format!("arc ({a}, {b}) is also forbidden"),
        ));
    }
    let mut parents: Vec<Vec<usize>> = start
        .iter()
        .enumerate()
        .map(|(v, ps)| {
            ps.iter()
                .copied()
                .filter(|&p| !options.forbidden.contains(&(p, v)))
                .collect()
        })
        .collect();
    for &(a, b) in &options.required {
        if !parents[b].contains(&a) {
            parents[b].push(a);
        }
    }
    check_dag(data, &parents)?;
    let mut search = Search::new(BicScorer::new(data), parents, options);
    let start_score = search.score();
    let mut moves = Vec::new();
    let mut iterations = 0;
    while moves.len() < options.max_iterations {
        iterations += 1;
        match search.best_move() {
            Some((change, delta)) if delta > options.epsilon => {
                search.apply(change);
                moves.push(AppliedMove { change, delta });
            }
            _ => break,
        }
    }
    let score = search.score();
    let mut parents = search.into_parents();
    for ps in &mut parents {
        ps.sort_unstable();
    }
    Ok(HillClimbResult {
        parents,
        score,
        start_score,
        iterations,
        moves,
    })
}

/// Paper D's structure learning: the Chow–Liu tree rooted at `root` as the start DAG, then
/// [`hill_climb`].
pub fn learn_dag(
    data: &DiscreteData,
    root: usize,
    options: &HillClimbOptions,
) -> Result<HillClimbResult, BnError> {
    let start = chow_liu(data, root, false)?;
    hill_climb(data, &start, options)
}

#[cfg(test)]
mod tests;
