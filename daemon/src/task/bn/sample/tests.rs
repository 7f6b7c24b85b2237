use super::*;
use crate::task::bn::bif::parse_bif;
use rand::SeedableRng;
use rand::rngs::SmallRng;

/// Exact marginals of every variable by brute-force enumeration of the joint.
fn exact_marginals(net: &Network) -> Vec<Vec<f64>> {
    let n = net.len();
    let mut marg: Vec<Vec<f64>> = (0..n).map(|v| vec![0.0; net.cardinality(v)]).collect();
    let mut a = vec![0usize; n];
    loop {
        let p = net.joint_probability(&a);
        for v in 0..n {
            marg[v][a[v]] += p;
        }
        // Odometer increment.
        let mut v = 0;
        while v < n {
            a[v] += 1;
            if a[v] < net.cardinality(v) {
                break;
            }
            a[v] = 0;
            v += 1;
        }
        if v == n {
            return marg;
        }
    }
}

#[test]
fn asia_empirical_marginals_match_exact_ones() {
    let net = parse_bif(include_str!("../bif/asia.bif"), "asia.bif").expect("valid file");
    let exact = exact_marginals(&net);
    // Sanity of the enumeration: p(smoke = yes) = 0.5, p(lung = yes) = 0.055.
    assert!((exact[2][0] - 0.5).abs() < 1e-12);
    assert!((exact[3][0] - 0.055).abs() < 1e-12);
    let rows = 50_000;
    let data = sample(&net, rows, &mut SmallRng::seed_from_u64(7));
    for (v, marginal) in exact.iter().enumerate() {
        for (k, &p) in marginal.iter().enumerate() {
            let count = data.column(v).iter().filter(|&&s| s as usize == k).count();
            let freq = count as f64 / rows as f64;
            // 5 standard errors of a binomial proportion.
            let tol = 5.0 * (p * (1.0 - p) / rows as f64).sqrt() + 1e-9;
            assert!(
                (freq - p).abs() <= tol,
                "{} state {k}: {freq} vs {p}",
                net.variables()[v].name
            );
        }
    }
}

#[test]
fn zero_probability_states_are_never_drawn() {
    // either = lung OR tub is deterministic in ASIA: check it on every sample.
    let net = parse_bif(include_str!("../bif/asia.bif"), "asia.bif").expect("valid file");
    let data = sample(&net, 20_000, &mut SmallRng::seed_from_u64(3));
    let (tub, lung, either) = (1, 3, 5);
    for r in 0..data.rows() {
        let yes = |v: usize| data.column(v)[r] == 0;
        assert_eq!(yes(either), yes(tub) || yes(lung), "row {r}");
    }
    assert_eq!(draw(&[0.0, 1.0, 0.0], 0.999_999_9), 1);
    assert_eq!(draw(&[0.3, 0.7 - 1e-12, 0.0], 1.0 - 1e-13), 1);
}
