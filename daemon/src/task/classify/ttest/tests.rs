use super::*;

const A: [f64; 6] = [0.91, 0.88, 0.93, 0.95, 0.90, 0.89];
const B: [f64; 5] = [0.80, 0.86, 0.79, 0.84, 0.82];

#[test]
fn welch_and_pooled_match_high_precision_reference() {
    // Reference values computed independently with mpmath (30 digits).
    let w = one_sided_t_test(&A, &B, 0.07, Variance::Welch).unwrap();
    assert!((w.t - 1.080_865_038_184_343).abs() < 1e-12);
    assert!((w.df - 8.276_627_289_683_87).abs() < 1e-9);
    assert!((w.p_value - 0.155_121_396_974_914_6).abs() < 1e-10);
    let p = one_sided_t_test(&A, &B, 0.07, Variance::Pooled).unwrap();
    assert!((p.t - 1.091_113_208_993_193).abs() < 1e-12);
    assert_eq!(p.df, 9.0);
    assert!((p.p_value - 0.151_785_445_090_336_6).abs() < 1e-10);
    assert!((w.mean_difference - (0.91 - 0.822)).abs() < 1e-12);
}

#[test]
fn welch_equals_pooled_for_equal_sizes_and_variances_and_delta_shifts_p() {
    let a = [1.0, 2.0, 3.0, 4.0];
    let b = [0.0, 1.0, 2.0, 3.0];
    let w = one_sided_t_test(&a, &b, 0.0, Variance::Welch).unwrap();
    let p = one_sided_t_test(&a, &b, 0.0, Variance::Pooled).unwrap();
    assert!((w.t - p.t).abs() < 1e-14 && (w.df - p.df).abs() < 1e-12);
    // H₁ "difference > δ" gets harder to support as δ grows.
    let p_small = one_sided_t_test(&a, &b, -0.5, Variance::Welch)
        .unwrap()
        .p_value;
    let p_big = one_sided_t_test(&a, &b, 1.5, Variance::Welch)
        .unwrap()
        .p_value;
    assert!(p_small < w.p_value && w.p_value < p_big);
    // δ equal to the observed difference gives t = 0 and p = ½.
    let mid = one_sided_t_test(&a, &b, 1.0, Variance::Pooled).unwrap();
    assert!(mid.t.abs() < 1e-14 && (mid.p_value - 0.5).abs() < 1e-12);
    // Swapping the samples and negating δ negates t.
    let s = one_sided_t_test(&B, &A, -0.07, Variance::Welch).unwrap();
    let o = one_sided_t_test(&A, &B, 0.07, Variance::Welch).unwrap();
    assert!((s.t + o.t).abs() < 1e-12);
}

#[test]
fn public_t_sf_and_failure_cases() {
    assert!((student_t_sf(2.0, 10.0) - 0.036_694).abs() < 1e-6);
    assert!((student_t_sf(1.0, 1.0) - 0.25).abs() < 1e-12);
    assert!(matches!(
        one_sided_t_test(&[1.0], &B, 0.0, Variance::Welch),
        Err(LearnerError::Empty(_))
    ));
    assert!(matches!(
        one_sided_t_test(&[1.0, 1.0], &[2.0, 2.0], 0.0, Variance::Pooled),
        Err(LearnerError::Degenerate(_))
    ));
    assert!(matches!(
        one_sided_t_test(&[1.0, f64::NAN], &B, 0.0, Variance::Welch),
        Err(LearnerError::NotFinite(_))
    ));
}
