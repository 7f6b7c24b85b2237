//! State of one hill-climbing run: the DAG, cached score changes, closure and tabu list.

use std::collections::VecDeque;

use super::{HillClimbOptions, Move};
use crate::task::bn::score::BicScorer;

/// Mutable search state. `delta[y * n + x]` is the BIC change of toggling `x` in the parent
/// set of `y` (add if absent, remove if present); `-inf` where adding is not allowed by
/// `max_parents` (or `x == y`).
pub(super) struct Search<'a> {
    scorer: BicScorer<'a>,
    n: usize,
    parents: Vec<Vec<usize>>,
    /// `arc[x * n + y]`: the arc `x → y` is present.
    arc: Vec<bool>,
    local: Vec<f64>,
    delta: Vec<f64>,
    forbidden: Vec<bool>,
    required: Vec<bool>,
    max_parents: usize,
    /// Words per row of `reach`.
    words: usize,
    /// `reach[u * words ..]`: bitset of nodes reachable from `u` by a path of ≥ 1 arcs.
    reach: Vec<u64>,
    tabu: VecDeque<Move>,
    tabu_length: usize,
    /// How many times each move is in `tabu`: index `kind * n * n + from * n + to`.
    tabu_count: Vec<u32>,
    scratch: Vec<usize>,
}

impl<'a> Search<'a> {
    pub(super) fn new(
        scorer: BicScorer<'a>,
        parents: Vec<Vec<usize>>,
        options: &HillClimbOptions,
    ) -> Self {
        let n = parents.len();
        let mut arc = vec![false; n * n];
        for (v, ps) in parents.iter().enumerate() {
            for &p in ps {
                arc[p * n + v] = true;
            }
        }
        let mark = |arcs: &[(usize, usize)]| {
            let mut m = vec![false; n * n];
            for &(a, b) in arcs {
                m[a * n + b] = true;
            }
            m
        };
        let forbidden = mark(&options.forbidden);
        let required = mark(&options.required);
        let words = n.div_ceil(64);
        let mut s = Self {
            scorer,
            n,
            parents,
            arc,
            local: vec![0.0; n],
            delta: vec![f64::NEG_INFINITY; n * n],
            forbidden,
            required,
            max_parents: options.max_parents.unwrap_or(usize::MAX),
            words,
            reach: vec![0; n * words],
            tabu: VecDeque::with_capacity(options.tabu_length),
            tabu_length: options.tabu_length,
            tabu_count: vec![0; 3 * n * n],
            scratch: Vec::new(),
        };
        for v in 0..n {
            s.refresh(v);
        }
        s
    }

    /// Current BIC.
    pub(super) fn score(&self) -> f64 {
        self.local.iter().sum()
    }

    pub(super) fn into_parents(self) -> Vec<Vec<usize>> {
        self.parents
    }

    /// Recompute the local score of `y` and its row of toggle deltas.
    fn refresh(&mut self, y: usize) {
        let n = self.n;
        self.local[y] = self.scorer.local(y, &self.parents[y]);
        for x in 0..n {
            let d = if x == y {
                f64::NEG_INFINITY
            } else if self.arc[x * n + y] {
                self.scratch.clear();
                self.scratch
                    .extend(self.parents[y].iter().copied().filter(|&p| p != x));
                self.scorer.local(y, &self.scratch) - self.local[y]
            } else if self.parents[y].len() >= self.max_parents {
                f64::NEG_INFINITY
            } else {
                self.scratch.clear();
                self.scratch.extend_from_slice(&self.parents[y]);
                self.scratch.push(x);
                self.scorer.local(y, &self.scratch) - self.local[y]
            };
            self.delta[y * n + x] = d;
        }
    }

    /// Transitive closure by reverse topological order: reach(u) = ∪ over children c of
    /// {c} ∪ reach(c).
    fn rebuild_reach(&mut self) {
        let order = crate::task::bn::network::topological_order(&self.parents)
            .expect("the search keeps the graph acyclic");
        let (n, w) = (self.n, self.words);
        self.reach.iter_mut().for_each(|x| *x = 0);
        for &u in order.iter().rev() {
            for c in 0..n {
                if self.arc[u * n + c] {
                    self.reach[u * w + c / 64] |= 1 << (c % 64);
                    for k in 0..w {
                        let bits = self.reach[c * w + k];
                        self.reach[u * w + k] |= bits;
                    }
                }
            }
        }
    }

    fn reaches(&self, from: usize, to: usize) -> bool {
        self.reach[from * self.words + to / 64] >> (to % 64) & 1 == 1
    }

    fn tabu_index(&self, m: Move) -> usize {
        let nn = self.n * self.n;
        match m {
            Move::Add { from, to } => from * self.n + to,
            Move::Remove { from, to } => nn + from * self.n + to,
            Move::Reverse { from, to } => 2 * nn + from * self.n + to,
        }
    }

    fn is_tabu(&self, m: Move) -> bool {
        self.tabu_count[self.tabu_index(m)] > 0
    }

    /// The legal move with the largest score gain (first found among equals: adds, then
    /// removals, then reversals, each by ascending (from, to)), or `None` if none is legal.
    pub(super) fn best_move(&mut self) -> Option<(Move, f64)> {
        self.rebuild_reach();
        let n = self.n;
        let mut best: Option<(Move, f64)> = None;
        let mut offer = |m: Move, d: f64| {
            if d > f64::NEG_INFINITY && best.is_none_or(|(_, b)| d > b) {
                best = Some((m, d));
            }
        };
        for x in 0..n {
            for y in 0..n {
                if x == y || self.arc[x * n + y] || self.arc[y * n + x] || self.forbidden[x * n + y]
                {
                    continue;
                }
                let m = Move::Add { from: x, to: y };
                // x → y closes a cycle iff y already reaches x.
                if !self.reaches(y, x) && !self.is_tabu(m) {
                    offer(m, self.delta[y * n + x]);
                }
            }
        }
        for x in 0..n {
            for y in 0..n {
                if self.arc[x * n + y] && !self.required[x * n + y] {
                    let m = Move::Remove { from: x, to: y };
                    if !self.is_tabu(m) {
                        offer(m, self.delta[y * n + x]);
                    }
                }
            }
        }
        for x in 0..n {
            for y in 0..n {
                if !self.arc[x * n + y] || self.required[x * n + y] || self.forbidden[y * n + x] {
                    continue;
                }
                let m = Move::Reverse { from: x, to: y };
                if self.is_tabu(m) || self.is_tabu(Move::Reverse { from: y, to: x }) {
                    continue;
                }
                // y → x closes a cycle iff x reaches y other than through the arc x → y.
                let other_path =
                    (0..n).any(|c| c != y && self.arc[x * n + c] && self.reaches(c, y));
                if !other_path {
                    offer(m, self.delta[y * n + x] + self.delta[x * n + y]);
                }
            }
        }
        best
    }

    /// Apply a legal move, update the affected rows and the tabu list (pgmpy's rule: store
    /// the inverse of adds and removals, and the reversal itself).
    pub(super) fn apply(&mut self, m: Move) {
        let n = self.n;
        let (tabu, changed): (Move, &[usize]) = match m {
            Move::Add { from, to } => {
                self.parents[to].push(from);
                self.arc[from * n + to] = true;
                (Move::Remove { from, to }, &[to])
            }
            Move::Remove { from, to } => {
                self.parents[to].retain(|&p| p != from);
                self.arc[from * n + to] = false;
                (Move::Add { from, to }, &[to])
            }
            Move::Reverse { from, to } => {
                self.parents[to].retain(|&p| p != from);
                self.arc[from * n + to] = false;
                self.parents[from].push(to);
                self.arc[to * n + from] = true;
                (m, &[to, from])
            }
        };
        let changed = changed.to_vec();
        for v in changed {
            self.refresh(v);
        }
        if self.tabu_length > 0 {
            if self.tabu.len() == self.tabu_length {
                let old = self
                    .tabu
                    .pop_front()
                    .expect("a full tabu list is not empty");
                let i = self.tabu_index(old);
                self.tabu_count[i] -= 1;
            }
            let i = self.tabu_index(tabu);
            self.tabu_count[i] += 1;
            self.tabu.push_back(tabu);
        }
    }
}
