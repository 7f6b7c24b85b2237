//! Seeded stratified k-fold assignment shared by the KLR and SVM cross-validation.

use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;

/// Assigns each sample a fold in `0..k` so that every fold gets (as nearly as
/// possible) the same number of positives and of negatives; stratifying keeps
/// every training fold two-class for the balanced data sets of paper D.
pub(crate) fn stratified_folds(y: &[bool], k: usize, seed: u64) -> Vec<usize> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut fold = vec![0; y.len()];
    let mut offset = 0;
    for class in [true, false] {
        let mut idx: Vec<usize> = (0..y.len()).filter(|&i| y[i] == class).collect();
        idx.shuffle(&mut rng);
        for (r, &i) in idx.iter().enumerate() {
            // Continue the round-robin where the other class stopped so fold sizes stay even.
            fold[i] = (r + offset) % k;
        }
        offset = (offset + idx.len()) % k;
    }
    fold
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_are_balanced_per_class() {
        let y: Vec<bool> = (0..23).map(|i| i % 3 == 0).collect();
        let f = stratified_folds(&y, 4, 9);
        for c in [true, false] {
            let n = y.iter().filter(|&&v| v == c).count();
            for k in 0..4 {
                let m = (0..23).filter(|&i| f[i] == k && y[i] == c).count();
                assert!(m == n / 4 || m == n.div_ceil(4), "class {c} fold {k}: {m}");
            }
        }
        let sizes: Vec<usize> = (0..4)
            .map(|k| f.iter().filter(|&&v| v == k).count())
            .collect();
        assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
    }
}
