//! The G² (likelihood-ratio) test of conditional independence `X ⊥ Y | Z` on discrete data,
//! as used by HITON (Aliferis et al. 2003) and MMHC (Tsamardinos, Brown & Aliferis 2006).
//!
//! `G² = 2 Σ_{x,y,z} N_xyz ln(N_xyz N_z / (N_xz N_yz))`, asymptotically χ² with
//! `Σ_z (|X_z| − 1)(|Y_z| − 1)` degrees of freedom, where `|X_z|` counts the values of X seen
//! in stratum z: structurally empty rows/columns carry no parameters, so they are removed
//! from the degrees of freedom (Spirtes, Glymour & Scheines 2000; Tsamardinos et al. 2006).
//! A test with 0 degrees of freedom has no power and returns p = 1.

use crate::task::bn::DiscreteData;

use crate::special::gamma::chi2_sf;

/// Outcome of one G² test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CiTestResult {
    /// The G² statistic.
    pub statistic: f64,
    /// Degrees of freedom after removing empty cells.
    pub df: usize,
    /// `P(χ²_df ≥ G²)`; 1 when `df = 0`.
    pub p_value: f64,
    /// Whether there are at least `min_samples_per_df · max(df, 1)` rows: the heuristic of
    /// Tsamardinos et al. 2006 (five samples per degree of freedom) for when the χ²
    /// approximation can be trusted. Callers decide what an unreliable test means.
    pub reliable: bool,
}

/// Test `x ⊥ y | z` on `data` (`x`, `y`, `z` are column indices, `z` possibly empty).
///
/// Panics if an index is out of range (callers validate them).
pub fn g2_test(
    data: &DiscreteData,
    x: usize,
    y: usize,
    z: &[usize],
    min_samples_per_df: f64,
) -> CiTestResult {
    let rows = data.rows();
    let (strata, n_strata) = stratum_codes(data, z);
    let (cx, cy) = (data.cardinality(x), data.cardinality(y));
    let cell = cx * cy;
    let mut counts = vec![0u32; n_strata * cell];
    for ((&s, &vx), &vy) in strata.iter().zip(data.column(x)).zip(data.column(y)) {
        counts[s as usize * cell + vx as usize * cy + vy as usize] += 1;
    }
    let mut statistic = 0.0;
    let mut df = 0usize;
    let mut nx = vec![0u32; cx];
    let mut ny = vec![0u32; cy];
    for table in counts.chunks_exact(cell) {
        nx.fill(0);
        ny.fill(0);
        for (i, row) in table.chunks_exact(cy).enumerate() {
            for (j, &c) in row.iter().enumerate() {
                nx[i] += c;
                ny[j] += c;
            }
        }
        let nz: u32 = nx.iter().sum();
        if nz == 0 {
            continue;
        }
        for (i, row) in table.chunks_exact(cy).enumerate() {
            for (j, &c) in row.iter().enumerate() {
                if c > 0 {
                    let ratio =
                        f64::from(c) * f64::from(nz) / (f64::from(nx[i]) * f64::from(ny[j]));
                    statistic += f64::from(c) * ratio.ln();
                }
            }
        }
        let seen_x = nx.iter().filter(|&&c| c > 0).count();
        let seen_y = ny.iter().filter(|&&c| c > 0).count();
        df += seen_x.saturating_sub(1) * seen_y.saturating_sub(1);
    }
    // Rounding can leave a tiny negative sum when X and Y are exactly independent.
    let statistic = (2.0 * statistic).max(0.0);
    let p_value = if df == 0 {
        1.0
    } else {
        chi2_sf(statistic, df as f64)
    };
    CiTestResult {
        statistic,
        df,
        p_value,
        reliable: rows as f64 >= min_samples_per_df * df.max(1) as f64,
    }
}

/// Dense index of each row's configuration of `z`, and the number of distinct ones.
///
/// Codes are re-densified after each variable, so they stay below the row count and the
/// mixed-radix product of the cardinalities can never overflow.
fn stratum_codes(data: &DiscreteData, z: &[usize]) -> (Vec<u32>, usize) {
    let rows = data.rows();
    let mut codes = vec![0u32; rows];
    let mut n_codes = 1usize;
    for &v in z {
        let card = data.cardinality(v);
        let mut remap = vec![u32::MAX; n_codes * card];
        let mut next = 0u32;
        for (c, &s) in codes.iter_mut().zip(data.column(v)) {
            let slot = &mut remap[*c as usize * card + s as usize];
            if *slot == u32::MAX {
                *slot = next;
                next += 1;
            }
            *c = *slot;
        }
        n_codes = next as usize;
    }
    (codes, n_codes.max(1))
}

#[cfg(test)]
mod tests;
