//! The EM iterations of [`super::Gmm`] (Dempster, Laird & Rubin 1977) for a full-covariance
//! mixture, started from k-means++ seeds.

use rand::Rng;

use super::{Component, Gmm, GmmParams, MIN_MASS};
use crate::task::select::error::FeatureError;
use crate::task::select::kmeanspp::{kmeanspp_seeds, sq_dist};

/// One EM run from fresh k-means++ seeds.
pub(super) fn run_em<R: Rng + ?Sized>(
    x: &[f64],
    d: usize,
    params: &GmmParams,
    rng: &mut R,
) -> Result<Gmm, FeatureError> {
    let (n, k) = (x.len() / d, params.k);
    let seeds = kmeanspp_seeds(x, d, k, rng)?;
    // Initial responsibilities: hard assignment to the nearest seed.
    let mut resp = vec![0.0; n * k];
    for (xi, ri) in x.chunks_exact(d).zip(resp.chunks_exact_mut(k)) {
        let mut best = (0, f64::INFINITY);
        for (j, &s) in seeds.iter().enumerate() {
            let dist = sq_dist(xi, &x[s * d..(s + 1) * d]);
            if dist < best.1 {
                best = (j, dist);
            }
        }
        ri[best.0] = 1.0;
    }
    let mut comps = m_step(x, d, &resp, k, params.reg, None)?;
    let mut trace = Vec::new();
    loop {
        let ll = e_step(&comps, x, d, &mut resp);
        if !ll.is_finite() {
            return Err(FeatureError::Numerical(
                "EM log-likelihood is not finite".into(),
            ));
        }
        let converged = trace
            .last()
            .is_some_and(|&prev: &f64| (ll - prev).abs() <= params.tol * ll.abs());
        trace.push(ll);
        if converged || trace.len() > params.max_iter {
            break;
        }
        comps = m_step(x, d, &resp, k, params.reg, Some(&comps))?;
    }
    Ok(Gmm {
        dim: d,
        components: comps,
        log_likelihood: *trace
            .last()
            .expect("the EM loop pushes before it can break"),
        trace,
    })
}

/// Fill `resp` (row-major `n × k`) with posterior probabilities; returns the total
/// log-likelihood.
fn e_step(comps: &[Component], x: &[f64], d: usize, resp: &mut [f64]) -> f64 {
    let k = comps.len();
    let mut z = vec![0.0; d];
    let mut total = 0.0;
    for (xi, ri) in x.chunks_exact(d).zip(resp.chunks_exact_mut(k)) {
        for (r, c) in ri.iter_mut().zip(comps) {
            *r = c.log_weighted(xi, &mut z);
        }
        total += normalise_log(ri);
    }
    total
}

/// Weighted means and covariances (+ reg·I) from responsibilities.
///
/// Two passes over the rows (means, then centred second moments) for numerical accuracy;
/// rows outer and components inner so `resp` is read contiguously.
fn m_step(
    x: &[f64],
    d: usize,
    resp: &[f64],
    k: usize,
    reg: f64,
    prev: Option<&[Component]>,
) -> Result<Vec<Component>, FeatureError> {
    let mut masses = vec![0.0; k];
    let mut means = vec![0.0; k * d];
    for (xi, ri) in x.chunks_exact(d).zip(resp.chunks_exact(k)) {
        for ((m, mean), &r) in masses.iter_mut().zip(means.chunks_exact_mut(d)).zip(ri) {
            *m += r;
            for (a, v) in mean.iter_mut().zip(xi) {
                *a += r * v;
            }
        }
    }
    for (mean, &m) in means.chunks_exact_mut(d).zip(&masses) {
        if m >= MIN_MASS {
            mean.iter_mut().for_each(|a| *a /= m);
        }
    }
    // Lower triangles of the scatter matrices, row-major d × d per component.
    let mut scatter = vec![0.0; k * d * d];
    let mut dev = vec![0.0; d];
    for (xi, ri) in x.chunks_exact(d).zip(resp.chunks_exact(k)) {
        for ((sc, mean), &r) in scatter
            .chunks_exact_mut(d * d)
            .zip(means.chunks_exact(d))
            .zip(ri)
        {
            if r == 0.0 {
                continue;
            }
            for ((e, v), m) in dev.iter_mut().zip(xi).zip(mean) {
                *e = v - m;
            }
            for a in 0..d {
                let ra = r * dev[a];
                for (s, db) in sc[a * d..a * d + a + 1].iter_mut().zip(&dev) {
                    *s += ra * db;
                }
            }
        }
    }
    let total: f64 = masses.iter().map(|m| m.max(MIN_MASS)).sum();
    let mut out = Vec::with_capacity(k);
    for (j, &mass) in masses.iter().enumerate() {
        let weight = mass.max(MIN_MASS) / total;
        if mass < MIN_MASS {
            let old = prev.and_then(|p| p.get(j)).ok_or_else(|| {
                FeatureError::Numerical(format!("component {j} lost all responsibility"))
            })?;
            out.push(Component::new(weight, old.mean.clone(), old.cov.clone())?);
            continue;
        }
        let mut cov = scatter[j * d * d..(j + 1) * d * d].to_vec();
        for a in 0..d {
            for b in 0..=a {
                let v = cov[a * d + b] / mass + if a == b { reg } else { 0.0 };
                cov[a * d + b] = v;
                cov[b * d + a] = v;
            }
        }
        out.push(Component::new(
            weight,
            means[j * d..(j + 1) * d].to_vec(),
            cov,
        )?);
    }
    Ok(out)
}

/// Turn log-weights into probabilities in place; returns their log-sum-exp.
pub(super) fn normalise_log(lp: &mut [f64]) -> f64 {
    let max = lp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // exp underflows to exactly 0 below −746; skipping the call avoids libm's slow
    // underflow path, which far-away components hit constantly.
    let shifted_exp = |v: f64| {
        if v - max < -746.0 {
            0.0
        } else {
            (v - max).exp()
        }
    };
    let mut s = 0.0;
    for v in lp.iter_mut() {
        *v = shifted_exp(*v);
        s += *v;
    }
    lp.iter_mut().for_each(|v| *v /= s);
    max + s.ln()
}
