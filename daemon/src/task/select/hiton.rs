//! HITON-PC and HITON-MB (Aliferis, Tsamardinos & Statnikov 2003, "HITON: a novel Markov
//! blanket algorithm for optimal variable selection"): the first step of paper D's variable
//! selection (Sec. V-2), which induces the Markov blanket MB(T) of the task variable T.
//!
//! Independence is decided by the G² test ([`crate::task::select::citest`]) at level α. Conditioning sets
//! hold at most [`HitonParams::max_conditioning`] variables. A *conditional* test with too few
//! samples per degree of freedom (see [`HitonParams::min_samples_per_df`]) is skipped: that
//! set is not accepted as a separator, so sparse data never removes a variable on an
//! untrustworthy test. Unconditional tests are always used.

use crate::task::bn::DiscreteData;

use crate::task::select::citest::{CiTestResult, g2_test};
use crate::task::select::error::FeatureError;

/// HITON settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HitonParams {
    /// Significance level α: p ≤ α means dependent.
    pub alpha: f64,
    /// Largest conditioning set tried.
    pub max_conditioning: usize,
    /// Conditional tests with fewer than this many rows per degree of freedom are skipped.
    pub min_samples_per_df: f64,
    /// Keep X in PC(T) only if T ∈ PC(X) as well (the symmetry correction of Aliferis et al.
    /// 2010, "Local causal and Markov blanket induction", GLL-PC). Without it HITON-PC can
    /// keep a variable that no subset of PC(T) separates from T although some other set
    /// does (e.g. a co-parent's other child reached through a collider).
    pub symmetry_correction: bool,
}

impl Default for HitonParams {
    fn default() -> Self {
        Self {
            alpha: 0.05,
            max_conditioning: 3,
            min_samples_per_df: 5.0,
            symmetry_correction: true,
        }
    }
}

/// PC(T) with, for every variable outside it, the set that separated it from T.
#[derive(Clone)]
struct PcResult {
    pc: Vec<usize>,
    sepsets: Vec<Option<Vec<usize>>>,
}

/// HITON-PC: the parents and children of `target`, sorted ascending.
///
/// Candidates marginally dependent on T are admitted in order of decreasing association
/// (increasing p-value, then larger G²); after each admission every member that some subset
/// (size ≤ `max_conditioning`) of the other members renders independent of T is removed.
/// Then, with [`HitonParams::symmetry_correction`], members X with T ∉ PC(X) are dropped.
pub fn hiton_pc(
    data: &DiscreteData,
    target: usize,
    params: &HitonParams,
) -> Result<Vec<usize>, FeatureError> {
    check(data, target, params)?;
    let mut pc = Hiton::new(data, params).pc(target).pc;
    pc.sort_unstable();
    Ok(pc)
}

/// HITON-MB: the Markov blanket of `target` (parents, children, spouses), sorted ascending.
///
/// MB = PC(T) ∪ spouses, where Y ∈ PC(X) for X ∈ PC(T), Y ∉ PC(T) ∪ {T}, is a spouse when
/// it is dependent on T given `sepset(T, Y) ∪ {X}` — conditioning on the common child X
/// opens the collider T → X ← Y. A spouse test with too few samples admits nothing.
pub fn hiton_mb(
    data: &DiscreteData,
    target: usize,
    params: &HitonParams,
) -> Result<Vec<usize>, FeatureError> {
    check(data, target, params)?;
    let mut h = Hiton::new(data, params);
    let PcResult { pc, sepsets } = h.pc(target);
    let mut mb = pc.clone();
    for &x in &pc {
        for y in h.pc(x).pc {
            if y == target || mb.contains(&y) {
                continue;
            }
            let mut z = sepsets[y]
                .clone()
                .expect("every variable outside PC(T) was separated from T by some set");
            if !z.contains(&x) {
                z.push(x);
            }
            let r = g2_test(data, target, y, &z, params.min_samples_per_df);
            if r.reliable && r.p_value <= params.alpha {
                mb.push(y);
            }
        }
    }
    mb.sort_unstable();
    Ok(mb)
}

/// One HITON run over a dataset, memoising the uncorrected PC sets it computes.
struct Hiton<'a> {
    data: &'a DiscreteData,
    params: &'a HitonParams,
    raw: Vec<Option<PcResult>>,
}

impl<'a> Hiton<'a> {
    fn new(data: &'a DiscreteData, params: &'a HitonParams) -> Self {
        Self {
            data,
            params,
            raw: vec![None; data.width()],
        }
    }

    fn raw_pc(&mut self, t: usize) -> &PcResult {
        let (data, params) = (self.data, self.params);
        self.raw[t].get_or_insert_with(|| pc_with_sepsets(data, t, params))
    }

    /// PC(t), symmetry-corrected when asked; a member dropped by the correction takes the
    /// separating set found from its own side.
    fn pc(&mut self, t: usize) -> PcResult {
        let mut r = self.raw_pc(t).clone();
        if !self.params.symmetry_correction {
            return r;
        }
        let mut kept = Vec::with_capacity(r.pc.len());
        for &x in &r.pc {
            let rx = self.raw_pc(x);
            if rx.pc.contains(&t) {
                kept.push(x);
            } else {
                r.sepsets[x] = rx.sepsets[t].clone();
            }
        }
        r.pc = kept;
        r
    }
}

fn check(data: &DiscreteData, target: usize, params: &HitonParams) -> Result<(), FeatureError> {
    if target >= data.width() {
        return Err(FeatureError::Parameter(format!(
            "target index {target} out of range ({} variables)",
            data.width()
        )));
    }
    if data.rows() == 0 {
        return Err(FeatureError::Empty("HITON needs at least one row".into()));
    }
    if !(params.alpha > 0.0 && params.alpha < 1.0) || params.min_samples_per_df.is_nan() {
        return Err(FeatureError::Parameter(format!(
            "HITON needs 0 < α < 1 (got {}) and a numeric samples-per-df",
            params.alpha
        )));
    }
    Ok(())
}

fn pc_with_sepsets(data: &DiscreteData, t: usize, params: &HitonParams) -> PcResult {
    let mut sepsets: Vec<Option<Vec<usize>>> = vec![None; data.width()];
    // Rank candidates by marginal association; the marginally independent are separated by ∅.
    let mut open: Vec<(usize, CiTestResult)> = Vec::new();
    for v in (0..data.width()).filter(|&v| v != t) {
        let r = g2_test(data, t, v, &[], params.min_samples_per_df);
        if r.p_value <= params.alpha {
            open.push((v, r));
        } else {
            sepsets[v] = Some(Vec::new());
        }
    }
    open.sort_by(|a, b| {
        a.1.p_value
            .total_cmp(&b.1.p_value)
            .then(b.1.statistic.total_cmp(&a.1.statistic))
            .then(a.0.cmp(&b.0))
    });

    let mut pc: Vec<usize> = Vec::new();
    for (x, _) in open {
        // The newcomer against all subsets of the current members.
        if let Some(s) = find_separator(data, t, x, &pc, None, params) {
            sepsets[x] = Some(s);
            continue;
        }
        pc.push(x);
        // Old members were already tested against every subset without x, so only subsets
        // containing x are new (the member set only shrank otherwise).
        let mut i = 0;
        while i < pc.len() {
            let y = pc[i];
            if y == x {
                i += 1;
                continue;
            }
            let others: Vec<usize> = pc.iter().copied().filter(|&v| v != y).collect();
            if let Some(s) = find_separator(data, t, y, &others, Some(x), params) {
                sepsets[y] = Some(s);
                pc.remove(i);
            } else {
                i += 1;
            }
        }
    }
    PcResult { pc, sepsets }
}

/// A subset S of `pool` (1 ≤ |S| ≤ max_conditioning, containing `must` when given) with
/// `t ⊥ y | S` by a reliable test, if any.
fn find_separator(
    data: &DiscreteData,
    t: usize,
    y: usize,
    pool: &[usize],
    must: Option<usize>,
    params: &HitonParams,
) -> Option<Vec<usize>> {
    let rest: Vec<usize> = pool.iter().copied().filter(|&v| Some(v) != must).collect();
    let fixed = usize::from(must.is_some());
    let max = params.max_conditioning.min(rest.len() + fixed);
    let mut subset = Vec::with_capacity(max);
    for size in 1.max(fixed)..=max {
        let mut comb = Combinations::new(rest.len(), size - fixed);
        while let Some(idx) = comb.next_indices() {
            subset.clear();
            subset.extend(must);
            subset.extend(idx.iter().map(|&i| rest[i]));
            let r = g2_test(data, t, y, &subset, params.min_samples_per_df);
            if r.reliable && r.p_value > params.alpha {
                return Some(subset.clone());
            }
        }
    }
    None
}

/// Lexicographic k-subsets of `0..n`.
struct Combinations {
    n: usize,
    idx: Vec<usize>,
    started: bool,
}

impl Combinations {
    fn new(n: usize, k: usize) -> Self {
        Self {
            n,
            idx: (0..k).collect(),
            started: false,
        }
    }

    fn next_indices(&mut self) -> Option<&[usize]> {
        let k = self.idx.len();
        if k > self.n {
            return None;
        }
        if !self.started {
            self.started = true;
            return Some(&self.idx);
        }
        // Rightmost index that can still move right.
        let i = (0..k).rev().find(|&i| self.idx[i] < self.n - k + i)?;
        self.idx[i] += 1;
        for j in i + 1..k {
            self.idx[j] = self.idx[j - 1] + 1;
        }
        Some(&self.idx)
    }
}

#[cfg(test)]
mod tests;
