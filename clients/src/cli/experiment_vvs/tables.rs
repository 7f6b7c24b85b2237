//! The Markdown of `glance experiment vvs`'s `table.md`: Table I, the convergence study of
//! Fig. 5 and the joint study, each next to the paper's numbers.

use std::fmt::Write as _;

use super::{ExperimentVvsArgs, JointFeatures, JointRun, Level, Trial, seeds_text};

/// Table I of paper C: success, mean and median errors per robot and feature set, and the
/// edge bias at the true pose. `robots`: name and arm joints.
pub(super) fn table_one(
    md: &mut String,
    args: &ExperimentVvsArgs,
    robots: &[(&str, usize)],
    trials: &[Trial],
    edge_bias: &[(String, f64)],
) -> std::fmt::Result {
    md.push_str(
        "# Paper C, Table I, in simulation\n\n\
         Errors of the robot base in the camera frame after tracking: the share of runs that \
         ended within 20 mm and 2° (\"success\"), the mean errors of those runs, and the \
         median over all runs; the paper's KUKA numbers (simulation) for comparison. Command: \
         `glance experiment vvs`.\n\n\
         | robot | features | success | parallel | perpendicular | rotation | median of all runs | iterations | paper: parallel / perpendicular / rotation |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for &(name, _) in robots {
        for (label, paper) in [
            ("2-D", "11.3 mm / 40.1 mm / 1.01°"),
            ("2-D + 3-D", "9.8 mm / 9.2 mm / 0.63°"),
        ] {
            let all: Vec<&Trial> = trials
                .iter()
                .filter(|t| t.robot == name && t.features == label)
                .collect();
            let ok: Vec<&&Trial> = all.iter().filter(|t| t.success).collect();
            let mean = |f: &dyn Fn(&Trial) -> f64, unit: &str, digits: usize| {
                if ok.is_empty() {
                    "—".to_string()
                } else {
                    let m = ok.iter().map(|t| f(t)).sum::<f64>() / ok.len() as f64;
                    format!("{m:.digits$}{unit}")
                }
            };
            let median = |f: &dyn Fn(&Trial) -> f64| {
                let mut v: Vec<f64> = all.iter().map(|t| f(t)).collect();
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
            };
            writeln!(
                md,
                "| {name} | {label} | {}/{} | {} | {} | {} | {:.1} mm / {:.1} mm / {:.2}° | {:.1} | {paper} |",
                ok.len(),
                all.len(),
                mean(&|t| t.parallel_mm, " mm", 1),
                mean(&|t| t.perpendicular_mm, " mm", 1),
                mean(&|t| t.rotation_deg, "°", 2),
                median(&|t| t.parallel_mm),
                median(&|t| t.perpendicular_mm),
                median(&|t| t.rotation_deg),
                all.iter().map(|t| t.iterations as f64).sum::<f64>() / all.len().max(1) as f64,
            )?;
        }
    }
    writeln!(
        md,
        "\nInitial offsets: translation up to {} mm, rotation up to {}°, uniform in magnitude, random directions; {}.",
        args.max_offset_mm,
        args.max_offset_deg,
        seeds_text(
            args,
            "configurations, offsets, camera noise and keypoint database"
        )
    )?;
    writeln!(
        md,
        "\nEdge bias: the mean edge residual at the true pose per configuration of seed {} \
         (matches within 3 px; positive: the image edges lie inside the model's outline; {} \
         shading):\n",
        args.seed,
        if args.flat_shading { "flat" } else { "Lambert" }
    )?;
    for &(name, _) in robots {
        let bias: Vec<String> = edge_bias
            .iter()
            .filter(|b| b.0 == name)
            .map(|b| format!("{:+.2}", b.1))
            .collect();
        writeln!(md, "- {name}: {} px", bias.join(", "))?;
    }
    Ok(())
}

/// The convergence study (paper C, Fig. 5): converged runs per error kind and size.
pub(super) fn convergence(
    md: &mut String,
    robots: &[(&str, usize)],
    levels: &[Level],
) -> std::fmt::Result {
    md.push_str(
            "\n## Convergence (paper C, Fig. 5), 2-D + 3-D\n\n\
             Share of runs ending within 20 mm and 2° from initial errors of exactly the given \
             size in random directions, spread over the five configurations (`convergence_<robot>.png`). The paper: \"for \
             translational errors of less than 10 cm and rotational errors of less than 10 \
             degrees, the method converges with high probability\".\n\n\
             | robot | error | 2 | 4 | 6 | 8 | 10 |\n|---|---|---|---|---|---|---|\n",
        );
    for &(name, _) in robots {
        for (kind, unit) in [
            ("rotation", "°"),
            ("translation", " cm"),
            ("both", " cm and °"),
        ] {
            let cells: Vec<String> = levels
                .iter()
                .filter(|l| l.robot == name && l.kind == kind)
                .map(|l| format!("{}/{}", l.converged, l.runs))
                .collect();
            writeln!(
                md,
                "| {name} | {kind} (2–10{unit}) | {} |",
                cells.join(" | ")
            )?;
        }
    }
    Ok(())
}

/// The joint study: successes over all and over the observable joints, their RMS, and the
/// medians.
pub(super) fn joints(
    md: &mut String,
    args: &ExperimentVvsArgs,
    robots: &[(&str, usize)],
    joint_runs: &[JointRun],
) -> std::fmt::Result {
    let features = match args.joint_features {
        JointFeatures::Both => "2-D + 3-D",
        JointFeatures::Edges => "2-D only",
        JointFeatures::Depth => "3-D only",
    };
    write!(
        md,
        "\n## Joint estimation, {features}\n\n\
             Camera pose known, every arm joint off by up to ±{}° (uniform), the arm joints \
             estimated; success = final RMS joint error below 1°. Observable joints: those \
             whose Cramér–Rao bound at the truth (one pixel of noise per match) is within \
             {}°; a flange roll about a symmetric link, or a joint coaxial with another near \
             a singularity, is not fixed by the image. The paper (KUKA, real images, 6 \
             joints): 91 % converged, 0.83° mean-square error. Runs of {}.\n\n\
             | robot | success, all joints | RMS of successes | success, observable joints | RMS of those successes | observable joints per view | initial RMS | median final RMS, all / observable | success, joints 1–6 (the paper's set) | RMS of those |\n|---|---|---|---|---|---|---|---|---|---|\n",
        args.joint_error_deg,
        args.observable_bound_deg,
        seeds_text(args, "configurations, starts and camera noise")
    )?;
    for &(name, arm) in robots {
        let all: Vec<&JointRun> = joint_runs.iter().filter(|r| r.robot == name).collect();
        // RMS over the successes of `f` (the error that counts for them).
        let of_successes = |ok: &dyn Fn(&JointRun) -> bool, f: &dyn Fn(&JointRun) -> f64| {
            let v: Vec<f64> = all.iter().filter(|r| ok(r)).map(|r| f(r)).collect();
            let n = v.len();
            let rms = if n == 0 {
                "—".to_string()
            } else {
                format!(
                    "{:.2}°",
                    (v.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt()
                )
            };
            (n, rms)
        };
        let (n_all, rms_all) = of_successes(&|r| r.success, &|r| r.final_rms_deg);
        let (n_seen, rms_seen) =
            of_successes(&|r| r.success_observable, &|r| r.final_rms_observable_deg);
        let (n_first6, rms_first6) =
            of_successes(&|r| r.success_first6, &|r| r.final_rms_first6_deg);
        let init = all.iter().map(|r| r.initial_rms_deg).sum::<f64>() / all.len().max(1) as f64;
        let median = |f: &dyn Fn(&JointRun) -> f64| {
            let mut v: Vec<f64> = all.iter().map(|r| f(r)).collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        };
        let mut views: Vec<usize> = all.iter().map(|r| r.observable_joints).collect();
        views.sort_unstable();
        views.dedup();
        let views: Vec<String> = views.iter().map(|v| v.to_string()).collect();
        writeln!(
            md,
            "| {name} | {n_all}/{} | {rms_all} | {n_seen}/{} | {rms_seen} | {} of {arm} | {init:.2}° | {:.2}° / {:.2}° | {n_first6}/{} | {rms_first6} |",
            all.len(),
            all.len(),
            views.join(", "),
            median(&|r| r.final_rms_deg),
            median(&|r| r.final_rms_observable_deg),
            all.len(),
        )?;
    }
    Ok(())
}
