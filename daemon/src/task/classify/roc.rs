//! ROC analysis for paper D's evaluation (Section V, Fig. 5 and Tab. II): AUC,
//! empirical ROC curves and vertically averaged ROC curves with ±1 sd bands.

use crate::task::classify::error::LearnerError;

#[cfg(test)]
mod tests;

fn check_scores(scores: &[f64], labels: &[bool]) -> Result<(usize, usize), LearnerError> {
    if scores.len() != labels.len() {
        return Err(LearnerError::Shape(format!(
            "{} scores but {} labels",
            scores.len(),
            labels.len()
        )));
    }
    if scores.iter().any(|s| s.is_nan()) {
        return Err(LearnerError::NotFinite("classifier scores"));
    }
    let pos = labels.iter().filter(|&&l| l).count();
    let neg = labels.len() - pos;
    if pos == 0 || neg == 0 {
        return Err(LearnerError::SingleClass(
            "ROC needs positives and negatives",
        ));
    }
    Ok((pos, neg))
}

/// Area under the ROC curve via the Mann–Whitney U statistic with mid-ranks:
/// AUC = (R₊ − n₊(n₊+1)/2) / (n₊ n₋), where R₊ is the sum of the (tie-averaged)
/// ranks of the positives. Equals P(s₊ > s₋) + ½ P(s₊ = s₋); all-equal scores give ½.
/// Infinite scores are allowed (they rank first or last); NaN is rejected.
pub fn auc(scores: &[f64], labels: &[bool]) -> Result<f64, LearnerError> {
    let (pos, neg) = check_scores(scores, labels)?;
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    let mut rank_sum_pos = 0.0;
    let mut start = 0;
    while start < idx.len() {
        let mut end = start + 1;
        while end < idx.len() && scores[idx[end]] == scores[idx[start]] {
            end += 1;
        }
        // Ranks start+1 ..= end share their mean.
        let mid = (start + 1 + end) as f64 / 2.0;
        let tied_pos = idx[start..end].iter().filter(|&&i| labels[i]).count();
        rank_sum_pos += mid * tied_pos as f64;
        start = end;
    }
    let u = rank_sum_pos - (pos * (pos + 1)) as f64 / 2.0;
    Ok(u / (pos as f64 * neg as f64))
}

/// Empirical ROC curve as (FPR, TPR) points, from (0, 0) to (1, 1), one point
/// per distinct score threshold (scores ≥ threshold are called positive). Tied
/// scores move the curve diagonally, so its trapezoid area equals [`auc`].
pub fn roc_curve(scores: &[f64], labels: &[bool]) -> Result<Vec<(f64, f64)>, LearnerError> {
    let (pos, neg) = check_scores(scores, labels)?;
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let mut curve = vec![(0.0, 0.0)];
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut start = 0;
    while start < idx.len() {
        let mut end = start;
        while end < idx.len() && scores[idx[end]] == scores[idx[start]] {
            if labels[idx[end]] {
                tp += 1;
            } else {
                fp += 1;
            }
            end += 1;
        }
        curve.push((fp as f64 / neg as f64, tp as f64 / pos as f64));
        start = end;
    }
    Ok(curve)
}

/// Trapezoid-rule area under a piecewise-linear curve given as (x, y) points.
pub fn trapezoid_area(curve: &[(f64, f64)]) -> f64 {
    curve
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) * (w[0].1 + w[1].1) / 2.0)
        .sum()
}

/// `points` evenly spaced FPR values 0, 1/(points−1), …, 1 (points ≥ 2).
pub fn fpr_grid(points: usize) -> Vec<f64> {
    let k = points.max(2) - 1;
    (0..=k).map(|i| i as f64 / k as f64).collect()
}

/// TPR of a monotone ROC curve at `fpr` by linear interpolation; on a vertical
/// segment (several points with the same FPR) the highest TPR is taken, i.e.
/// the best operating point reachable at that false-positive rate.
fn tpr_at(curve: &[(f64, f64)], fpr: f64) -> f64 {
    // Last point with FPR ≤ fpr (top of any vertical segment there).
    let i = curve.partition_point(|p| p.0 <= fpr);
    if i == 0 {
        return curve[0].1;
    }
    let (x0, y0) = curve[i - 1];
    match curve.get(i) {
        Some(&(x1, y1)) if x1 > x0 => y0 + (y1 - y0) * (fpr - x0) / (x1 - x0),
        _ => y0,
    }
}

/// Vertical averaging of ROC curves (Fawcett 2006, "An introduction to ROC
/// analysis"): for each FPR in `grid` the TPR of every curve is interpolated
/// linearly and the mean and sample standard deviation (n − 1; 0 for a single
/// curve) across curves are returned — the average ROC with ±1 sd bands of
/// paper D, Fig. 5. Curves must be sorted by FPR as [`roc_curve`] returns them.
pub fn mean_roc(
    curves: &[Vec<(f64, f64)>],
    grid: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), LearnerError> {
    if curves.is_empty() || curves.iter().any(|c| c.is_empty()) {
        return Err(LearnerError::Empty("ROC curves"));
    }
    if grid.iter().any(|g| !g.is_finite()) {
        return Err(LearnerError::NotFinite("FPR grid"));
    }
    for c in curves {
        if c.windows(2).any(|w| w[1].0 < w[0].0 || w[1].1 < w[0].1)
            || c.iter().any(|p| p.0.is_nan() || p.1.is_nan())
        {
            return Err(LearnerError::Shape(
                "ROC curve is not monotone in FPR and TPR".into(),
            ));
        }
    }
    let n = curves.len() as f64;
    let mut mean = Vec::with_capacity(grid.len());
    let mut sd = Vec::with_capacity(grid.len());
    for &g in grid {
        let vals: Vec<f64> = curves.iter().map(|c| tpr_at(c, g)).collect();
        let m = vals.iter().sum::<f64>() / n;
        let var = if curves.len() > 1 {
            vals.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        mean.push(m);
        sd.push(var.sqrt());
    }
    Ok((mean, sd))
}
