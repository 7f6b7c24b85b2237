//! Flat table layouts and the allocation-free kernels that propagation runs on.
//!
//! A table over variables `vars` (ascending) is a flat `Vec<f64>` in mixed radix with the
//! **last variable varying fastest**, the same convention as the CPTs of `crate::task::bn::Network`.
//! Moving mass between a clique and a separator uses a precomputed index map (clique entry →
//! separator entry), so marginalising is one scatter-add and multiplying one gather.

/// Shape of a table: its variables, their cardinalities and strides.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// Variables, ascending.
    pub vars: Vec<usize>,
    /// Cardinality of each variable in `vars`.
    pub cards: Vec<usize>,
    /// Stride of each variable in `vars` (last one is 1).
    pub strides: Vec<usize>,
    /// Number of entries (1 for the empty table).
    pub size: usize,
}

impl Layout {
    /// Layout of a table over `vars` (ascending); `None` when its size overflows `usize`.
    pub fn new(vars: &[usize], all_cards: &[usize]) -> Option<Self> {
        let cards: Vec<usize> = vars.iter().map(|&v| all_cards[v]).collect();
        let mut strides = vec![0; vars.len()];
        let mut size = 1usize;
        for k in (0..vars.len()).rev() {
            strides[k] = size;
            size = size.checked_mul(cards[k])?;
        }
        Some(Self {
            vars: vars.to_vec(),
            cards,
            strides,
            size,
        })
    }

    /// Position of variable `v` in `vars`.
    pub fn position(&self, v: usize) -> Option<usize> {
        self.vars.binary_search(&v).ok()
    }

    /// State of `vars[k]` at flat index `i`.
    fn state_at(&self, i: usize, k: usize) -> usize {
        (i / self.strides[k]) % self.cards[k]
    }

    /// For every entry of this table, the index of the matching entry of `sub`, whose
    /// variables must all be in this table.
    pub fn projection_map(&self, sub: &Layout) -> Vec<u32> {
        let positions: Vec<usize> = sub
            .vars
            .iter()
            .map(|&v| {
                self.position(v)
                    .expect("a separator's variables are in both of its cliques")
            })
            .collect();
        (0..self.size)
            .map(|i| {
                let j: usize = positions
                    .iter()
                    .zip(&sub.strides)
                    .map(|(&k, &s)| self.state_at(i, k) * s)
                    .sum();
                u32::try_from(j).expect("table sizes are capped below u32::MAX at construction")
            })
            .collect()
    }

    /// Multiply `table` (this layout) by the CPT of `child` given `parents` (CPT layout of
    /// `crate::task::bn::Network`); the family must lie within this layout.
    pub fn multiply_cpt(&self, table: &mut [f64], child: usize, parents: &[usize], cpt: &[f64]) {
        let pos = |v: usize| {
            self.position(v)
                .expect("each CPT is assigned to a clique holding its family")
        };
        let child_k = pos(child);
        let parent_k: Vec<usize> = parents.iter().map(|&p| pos(p)).collect();
        let child_card = self.cards[child_k];
        for (i, x) in table.iter_mut().enumerate() {
            let row = parent_k
                .iter()
                .fold(0, |row, &k| row * self.cards[k] + self.state_at(i, k));
            *x *= cpt[row * child_card + self.state_at(i, child_k)];
        }
    }
}

/// `out[map[i]] += table[i]`; `out` must be zeroed by the caller.
#[inline]
pub fn marginalise(table: &[f64], map: &[u32], out: &mut [f64]) {
    for (&x, &j) in table.iter().zip(map) {
        out[j as usize] += x;
    }
}

/// `table[i] *= factor[map[i]]`.
#[inline]
pub fn multiply(table: &mut [f64], map: &[u32], factor: &[f64]) {
    for (x, &j) in table.iter_mut().zip(map) {
        *x *= factor[j as usize];
    }
}

/// Sum `table` onto one of its variables (given by its stride and cardinality) into `out`
/// (length `card`, overwritten). Works block by block, with no per-entry division.
pub fn sum_onto(table: &[f64], stride: usize, card: usize, out: &mut [f64]) {
    out.fill(0.0);
    for block in table.chunks_exact(stride * card) {
        for (o, run) in out.iter_mut().zip(block.chunks_exact(stride)) {
            *o += run.iter().sum::<f64>();
        }
    }
}

/// Zero every entry of `table` whose variable (stride, cardinality) is not in `state`: the
/// evidence indicator, applied as a mask of contiguous runs.
pub fn keep_state(table: &mut [f64], stride: usize, card: usize, state: usize) {
    for block in table.chunks_exact_mut(stride * card) {
        block[..state * stride].fill(0.0);
        block[(state + 1) * stride..].fill(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_strides_put_last_variable_fastest() {
        let l = Layout::new(&[1, 3], &[9, 2, 9, 3]).expect("small");
        assert_eq!(l.strides, vec![3, 1]);
        assert_eq!(l.size, 6);
        assert_eq!(Layout::new(&[], &[]).map(|l| l.size), Some(1));
    }

    #[test]
    fn projection_marginalises_like_a_direct_sum() {
        // Table over (0, 1, 2) with cards (2, 3, 2); project onto (0, 2).
        let all = [2, 3, 2];
        let big = Layout::new(&[0, 1, 2], &all).expect("small");
        let sub = Layout::new(&[0, 2], &all).expect("small");
        let table: Vec<f64> = (0..12).map(|i| i as f64).collect();
        let map = big.projection_map(&sub);
        let mut out = vec![0.0; 4];
        marginalise(&table, &map, &mut out);
        // Entry (a, c) = Σ_b table[a·6 + b·2 + c].
        for a in 0..2 {
            for c in 0..2 {
                let want: f64 = (0..3).map(|b| table[a * 6 + b * 2 + c]).sum();
                assert_eq!(out[a * 2 + c], want);
            }
        }
        let mut t2 = vec![1.0; 12];
        multiply(&mut t2, &map, &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(t2[6 + 2 * 2 + 1], 4.0);
    }

    #[test]
    fn sum_onto_and_mask_agree_with_index_arithmetic() {
        let table: Vec<f64> = (0..24).map(|i| (i * i) as f64).collect();
        // Middle variable of (2, 3, 4): stride 4, card 3.
        let mut out = vec![0.0; 3];
        sum_onto(&table, 4, 3, &mut out);
        for (s, &o) in out.iter().enumerate() {
            let want: f64 = (0..24).filter(|i| (i / 4) % 3 == s).map(|i| table[i]).sum();
            assert_eq!(o, want);
        }
        let mut masked = table.clone();
        keep_state(&mut masked, 4, 3, 1);
        for (i, (&m, &t)) in masked.iter().zip(&table).enumerate() {
            assert_eq!(m, if (i / 4) % 3 == 1 { t } else { 0.0 });
        }
    }

    #[test]
    fn cpt_multiplication_uses_bncore_row_order() {
        // p(2 | 0, 1), cards (2, 2, 2): row = s0·2 + s1; the table is over (0, 1, 2).
        let cpt = [0.1, 0.9, 0.2, 0.8, 0.3, 0.7, 0.4, 0.6];
        let l = Layout::new(&[0, 1, 2], &[2, 2, 2]).expect("small");
        let mut t = vec![1.0; 8];
        l.multiply_cpt(&mut t, 2, &[0, 1], &cpt);
        assert_eq!(t, cpt.to_vec());
        // Parents listed in the other order: row = s1·2 + s0.
        let mut t = vec![1.0; 8];
        l.multiply_cpt(&mut t, 2, &[1, 0], &cpt);
        assert_eq!(t[2 + 1], cpt[4 + 1], "s0=0, s1=1, s2=1 reads row 1·2 + 0");
    }
}
