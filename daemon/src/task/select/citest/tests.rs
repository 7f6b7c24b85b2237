use crate::task::bn::{DiscreteData, Variable};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::*;

fn var(name: &str, card: usize) -> Variable {
    let states: Vec<String> = (0..card).map(|s| s.to_string()).collect();
    Variable {
        name: name.into(),
        states,
    }
}

#[test]
fn g2_matches_hand_computation_on_a_2x2_table() {
    // Table [[30, 10], [10, 30]]: G² = 2 Σ n ln(n N / (r c)) with all margins 40, N = 80.
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (a, b, n) in [(0, 0, 30), (0, 1, 10), (1, 0, 10), (1, 1, 30)] {
        x.extend(std::iter::repeat_n(a, n));
        y.extend(std::iter::repeat_n(b, n));
    }
    let data = DiscreteData::new(vec![var("x", 2), var("y", 2)], vec![x, y]).unwrap();
    let r = g2_test(&data, 0, 1, &[], 5.0);
    let expect = 2.0
        * (2.0 * 30.0 * (30.0f64 * 80.0 / 1600.0).ln()
            + 2.0 * 10.0 * (10.0f64 * 80.0 / 1600.0).ln());
    assert!((r.statistic - expect).abs() < 1e-10);
    assert_eq!(r.df, 1);
    assert!((r.p_value - crate::special::gamma::chi2_sf(expect, 1.0)).abs() < 1e-15);
    assert!(r.p_value < 1e-4 && r.reliable);
}

#[test]
fn conditional_independence_and_dependence() {
    // Chain X → Z → Y: X ⊥ Y | Z but not marginally.
    let mut rng = SmallRng::seed_from_u64(4);
    let n = 4000;
    let (mut xs, mut zs, mut ys) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        let x = u32::from(rng.random::<f64>() < 0.5);
        let z = if rng.random::<f64>() < 0.85 { x } else { 1 - x };
        let y = if rng.random::<f64>() < 0.85 { z } else { 1 - z };
        xs.push(x);
        zs.push(z);
        ys.push(y);
    }
    let data = DiscreteData::new(
        vec![var("x", 2), var("z", 2), var("y", 2)],
        vec![xs, zs, ys],
    )
    .unwrap();
    assert!(g2_test(&data, 0, 2, &[], 5.0).p_value < 1e-10);
    let c = g2_test(&data, 0, 2, &[1], 5.0);
    assert_eq!(c.df, 2);
    assert!(c.p_value > 0.01, "{c:?}");
    // Symmetric in x and y.
    let c2 = g2_test(&data, 2, 0, &[1], 5.0);
    assert!((c.statistic - c2.statistic).abs() < 1e-9);
}

#[test]
fn empty_cells_reduce_degrees_of_freedom() {
    // Z = 0 → X ∈ {0, 1}, Y ∈ {0, 1, 2}; Z = 1 → X = 2 only. Full df would be 2·(2·2) = 8.
    let rows: Vec<(u32, u32, u32)> = (0..120)
        .map(|i| {
            if i < 90 {
                (i % 2, i % 3, 0)
            } else {
                (2, i % 3, 1)
            }
        })
        .collect();
    let col = |f: fn(&(u32, u32, u32)) -> u32| rows.iter().map(f).collect::<Vec<u32>>();
    let data = DiscreteData::new(
        vec![var("x", 3), var("y", 3), var("z", 2)],
        vec![col(|r| r.0), col(|r| r.1), col(|r| r.2)],
    )
    .unwrap();
    let r = g2_test(&data, 0, 1, &[2], 5.0);
    // Stratum 0: (2 − 1)(3 − 1) = 2; stratum 1: (1 − 1)(3 − 1) = 0.
    assert_eq!(r.df, 2);
    // Too few samples per df flags the test as unreliable.
    assert!(!g2_test(&data, 0, 1, &[2], 100.0).reliable);
    // A constant variable gives df = 0 and p = 1.
    let data1 = data.select_rows(&(90..120).collect::<Vec<_>>());
    let r1 = g2_test(&data1, 0, 1, &[], 5.0);
    assert_eq!((r1.df, r1.p_value), (0, 1.0));
}
