use super::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

#[test]
fn auc_with_ties_matches_hand_computation() {
    // All scores equal: every pair is a tie → ½.
    assert_eq!(
        auc(&[0.3; 5], &[true, false, true, false, false]).unwrap(),
        0.5
    );
    // Perfect separation and perfect inversion.
    let l = [true, true, false, false];
    assert_eq!(auc(&[0.9, 0.8, 0.2, 0.1], &l).unwrap(), 1.0);
    assert_eq!(auc(&[0.1, 0.2, 0.8, 0.9], &l).unwrap(), 0.0);
    // Positives {0.8, 0.5}, negatives {0.5, 0.2, 0.5}: pairs (pos > neg) count 1,
    // ties ½: 0.8 beats all three (3); 0.5 ties two and beats one (1 + 2·½ = 2) → 5/6.
    let s = [0.8, 0.5, 0.5, 0.2, 0.5];
    let l = [true, true, false, false, false];
    assert!((auc(&s, &l).unwrap() - 5.0 / 6.0).abs() < 1e-15);
}

#[test]
fn auc_equals_pairwise_probability_on_random_tied_data() {
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..20 {
        let n = rng.random_range(2..60);
        let s: Vec<f64> = (0..n)
            .map(|_| f64::from(rng.random_range(0..6u8)))
            .collect();
        let mut l: Vec<bool> = (0..n).map(|_| rng.random_bool(0.4)).collect();
        l[0] = true;
        l[1] = false;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                if l[i] && !l[j] {
                    den += 1.0;
                    num += if s[i] > s[j] {
                        1.0
                    } else if s[i] == s[j] {
                        0.5
                    } else {
                        0.0
                    };
                }
            }
        }
        let a = auc(&s, &l).unwrap();
        assert!((a - num / den).abs() < 1e-12);
        // The trapezoid area of the tie-aware ROC curve is the same number.
        let c = roc_curve(&s, &l).unwrap();
        assert!((trapezoid_area(&c) - a).abs() < 1e-12);
    }
}

#[test]
fn roc_curve_points_and_diagonal_ties() {
    let s = [0.9, 0.5, 0.5, 0.1];
    let l = [true, true, false, false];
    let c = roc_curve(&s, &l).unwrap();
    // One point per distinct threshold plus the origin; the 0.5 tie moves diagonally.
    assert_eq!(c, vec![(0.0, 0.0), (0.0, 0.5), (0.5, 1.0), (1.0, 1.0)]);
    let equal = roc_curve(&[1.0; 4], &l).unwrap();
    assert_eq!(equal, vec![(0.0, 0.0), (1.0, 1.0)]);
}

#[test]
fn mean_roc_vertical_average_and_sd() {
    let c1 = vec![(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
    let c2 = vec![(0.0, 0.0), (1.0, 1.0)];
    let grid = [0.0, 0.25, 1.0];
    let (m, sd) = mean_roc(&[c1.clone(), c2], &grid).unwrap();
    // c1 is 1 everywhere (top of its vertical segment at 0); c2 is the diagonal.
    let want_m = [0.5, 0.625, 1.0];
    let want_sd = [0.5f64.sqrt(), (2.0 * 0.375f64.powi(2)).sqrt(), 0.0];
    for k in 0..3 {
        assert!((m[k] - want_m[k]).abs() < 1e-12);
        assert!((sd[k] - want_sd[k]).abs() < 1e-12);
    }
    let (m1, sd1) = mean_roc(&[c1], &fpr_grid(11)).unwrap();
    assert!(m1.iter().all(|&v| v == 1.0) && sd1.iter().all(|&v| v == 0.0));
    assert_eq!(fpr_grid(3), vec![0.0, 0.5, 1.0]);
}

#[test]
fn invalid_inputs_are_rejected() {
    assert!(matches!(
        auc(&[0.1, 0.2], &[true, true]),
        Err(LearnerError::SingleClass(_))
    ));
    assert!(matches!(
        auc(&[0.1], &[true, false]),
        Err(LearnerError::Shape(_))
    ));
    assert!(matches!(
        auc(&[f64::NAN, 0.2], &[true, false]),
        Err(LearnerError::NotFinite(_))
    ));
    assert!(mean_roc(&[], &[0.5]).is_err());
    assert!(mean_roc(&[vec![(0.5, 0.0), (0.0, 1.0)]], &[0.5]).is_err());
}
