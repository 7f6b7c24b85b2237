//! `glance experiment slip`: paper B, Section V, in simulation. 14 slides train the f_slip GP,
//! 10 pushes the τ_slip GP, 10 rotations a separate τ_slip GP; held-out test slides and pushes
//! check the lower bounds (Fig. 10–11) and expose the rotation GP's inconsistency with pushes
//! (Fig. 12).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use glance::gp::{FitOptions, GpRegression, fit_hyperparameters};
use glance::slip::TrainingExample;
use glance_sim::actions::ActionRun;
use glance_sim::campaign::Campaign;

use super::plot::{GpCurve, gp_plot};
use super::slip_train::examples;

/// Arguments of `glance experiment slip`.
#[derive(clap::Args, Debug)]
pub struct ExperimentSlipArgs {
    /// Output folder (created).
    #[arg(long, default_value = "experiment-slip")]
    pub out: PathBuf,
    /// Seed of the simulation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Held-out test actions of each kind.
    #[arg(long, default_value_t = 8)]
    pub tests: usize,
}

/// How a GP's 2σ band fits a set of test points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestFit {
    /// Test points.
    pub n: usize,
    /// Fraction of test points above the lower 2σ bound (the stability boundary).
    pub above_lower: f64,
    /// Fraction within the ±2σ band.
    pub within_band: f64,
    /// Mean standardised residual (y − μ)/σ.
    pub mean_z: f64,
}

impl TestFit {
    /// Residuals of `tests` under `gp`.
    pub fn of(gp: &GpRegression, tests: &[TrainingExample]) -> Self {
        let mut above = 0;
        let mut within = 0;
        let mut z_sum = 0.0;
        for t in tests {
            let p = gp.predict(&t.features);
            let z = (t.value - p.mean) / p.std_observed();
            above += (t.value >= p.lower(2.0)) as usize;
            within += (z.abs() <= 2.0) as usize;
            z_sum += z;
        }
        let n = tests.len().max(1) as f64;
        Self {
            n: tests.len(),
            above_lower: above as f64 / n,
            within_band: within as f64 / n,
            mean_z: z_sum / n,
        }
    }

    /// The paper's Fig. 12 finding, quantified: the test points are not explained by the GP
    /// (fewer than half inside the 2σ band, or a mean residual beyond 2σ).
    pub fn inconsistent(&self) -> bool {
        self.within_band < 0.5 || self.mean_z.abs() > 2.0
    }
}

fn fit(ex: &[TrainingExample], seed: u64) -> anyhow::Result<GpRegression> {
    let x: Vec<Vec<f64>> = ex.iter().map(|e| e.features.clone()).collect();
    let y: Vec<f64> = ex.iter().map(|e| e.value).collect();
    Ok(fit_hyperparameters(
        &x,
        &y,
        &FitOptions {
            seed,
            ..FitOptions::default()
        },
    )?)
}

fn curve(gp: &GpRegression, lo: f64, hi: f64) -> GpCurve {
    let mut c = GpCurve::default();
    for i in 0..=200 {
        let x = lo + (hi - lo) * i as f64 / 200.0;
        let p = gp.predict(&[x]);
        c.x.push(x);
        c.mean.push(p.mean);
        c.lower.push(p.lower(2.0));
        c.upper.push(p.upper(2.0));
    }
    c
}

fn points(ex: &[TrainingExample]) -> Vec<(f64, f64)> {
    ex.iter().map(|e| (e.features[0], e.value)).collect()
}

fn write_curve(path: &Path, c: &GpCurve, truth: impl Fn(f64) -> f64) -> anyhow::Result<()> {
    let mut s = String::from("x_m,mean,lower_2sigma,upper_2sigma,truth\n");
    for i in 0..c.x.len() {
        writeln!(
            s,
            "{},{},{},{},{}",
            c.x[i],
            c.mean[i],
            c.lower[i],
            c.upper[i],
            truth(c.x[i])
        )?;
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn hyper_row(name: &str, gp: &GpRegression, unit: &str) -> String {
    let k = gp.kernel();
    format!(
        "| {name} | {} | {:.4} {unit} | {:.4} m | {:.4} {unit} | {:.2} |",
        gp.len(),
        k.signal_std,
        k.length_scales[0],
        k.noise_std,
        gp.log_marginal_likelihood()
    )
}

/// Runs `glance experiment slip`.
pub fn run(args: &ExperimentSlipArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let campaign = Campaign {
        seed: args.seed,
        tests: args.tests,
        ..Campaign::default()
    };
    eprintln!(
        "simulating {} slides, {} pushes, {} rotations and {} + {} test actions …",
        campaign.slides, campaign.pushes, campaign.rotations, campaign.tests, campaign.tests
    );
    let runs = campaign.run();
    let (slides, pushes, rotations) = (
        examples(&runs.slides)?,
        examples(&runs.pushes)?,
        examples(&runs.rotations)?,
    );
    let (test_slides, test_pushes) = (examples(&runs.test_slides)?, examples(&runs.test_pushes)?);
    eprintln!("fitting GPs …");
    let gp_f = fit(&slides, args.seed)?;
    let gp_push = fit(&pushes, args.seed)?;
    let gp_rot = fit(&rotations, args.seed)?;

    let mut csv = String::from("set,action,x_m,extracted,true_peak,rel_error\n");
    let groups: [(&str, &[ActionRun], &[TrainingExample]); 5] = [
        ("train", &runs.slides, &slides),
        ("train", &runs.pushes, &pushes),
        ("train", &runs.rotations, &rotations),
        ("test", &runs.test_slides, &test_slides),
        ("test", &runs.test_pushes, &test_pushes),
    ];
    let mut worst_rel: f64 = 0.0;
    for (set, rs, ex) in groups {
        for (r, e) in rs.iter().zip(ex) {
            let rel = (e.value - r.true_peak) / r.true_peak;
            worst_rel = worst_rel.max(rel.abs());
            writeln!(
                csv,
                "{set},{},{},{},{},{}",
                r.setup.action.as_str(),
                r.setup.x,
                e.value,
                r.true_peak,
                rel
            )?;
        }
    }
    std::fs::write(args.out.join("examples.csv"), csv)?;

    let o = &campaign.object;
    let (lo, hi) = (0.0, o.length);
    let (cf, cp, cr) = (
        curve(&gp_f, lo, hi),
        curve(&gp_push, lo, hi),
        curve(&gp_rot, lo, hi),
    );
    write_curve(&args.out.join("gp_f_slip.csv"), &cf, |x| {
        o.f_slip(x, campaign.f_n)
    })?;
    write_curve(&args.out.join("gp_tau_slip_push.csv"), &cp, |x| {
        o.tau_slip(x, campaign.f_n)
    })?;
    write_curve(&args.out.join("gp_tau_slip_rotate.csv"), &cr, |x| {
        o.tau_slip(x, campaign.f_n)
    })?;
    let xl = "hand position on the object, x (m)";
    gp_plot(
        &args.out.join("fig10_f_slip.png"),
        "f_slip GP from sliding (cf. paper B Fig. 10)",
        xl,
        "f_slip (N)",
        &cf,
        &points(&slides),
        &points(&test_slides),
    )?;
    gp_plot(
        &args.out.join("fig11_tau_slip_push.png"),
        "τ_slip GP from pushing (cf. Fig. 11)",
        xl,
        "τ_slip (N·m)",
        &cp,
        &points(&pushes),
        &points(&test_pushes),
    )?;
    gp_plot(
        &args.out.join("fig12_tau_slip_rotate.png"),
        "τ_slip GP from rotation vs push tests (cf. Fig. 12)",
        xl,
        "τ_slip (N·m)",
        &cr,
        &points(&rotations),
        &points(&test_pushes),
    )?;

    let fit_f = TestFit::of(&gp_f, &test_slides);
    let fit_push = TestFit::of(&gp_push, &test_pushes);
    let fit_rot = TestFit::of(&gp_rot, &test_pushes);
    let mut md = String::new();
    writeln!(md, "# Slip boundary: paper B, Section V, in simulation\n")?;
    writeln!(
        md,
        "Command: `glance experiment slip --out {} --seed {}`\n",
        args.out.display(),
        args.seed
    )?;
    writeln!(
        md,
        "Simulated box {:.2} m long, grip force {} N, ATI Mini45 noise model; peaks extracted from 650 Hz F/T profiles (worst error against the simulator's true peak: {:.2} %).\n",
        o.length,
        campaign.f_n,
        100.0 * worst_rel
    )?;
    writeln!(
        md,
        "## Hyperparameters (maximum marginal likelihood, squared exponential + noise, Eq. 6)\n"
    )?;
    writeln!(
        md,
        "| GP | examples | σ_f | l | σ_n | log marginal likelihood |\n|---|---|---|---|---|---|"
    )?;
    writeln!(md, "{}", hyper_row("f_slip (slides)", &gp_f, "N"))?;
    writeln!(md, "{}", hyper_row("τ_slip (pushes)", &gp_push, "N·m"))?;
    writeln!(md, "{}\n", hyper_row("τ_slip (rotations)", &gp_rot, "N·m"))?;
    writeln!(md, "## Held-out tests against the 2σ bounds\n")?;
    writeln!(
        md,
        "| GP | tests | above lower bound | within ±2σ | mean (y−μ)/σ | consistent | paper |\n|---|---|---|---|---|---|---|"
    )?;
    let yes = |f: &TestFit| if f.inconsistent() { "**no**" } else { "yes" };
    writeln!(
        md,
        "| f_slip (slides) vs test slides | {} | {:.0} % | {:.0} % | {:+.2} | {} | most test points above the lower bound (Fig. 10) |",
        fit_f.n,
        100.0 * fit_f.above_lower,
        100.0 * fit_f.within_band,
        fit_f.mean_z,
        yes(&fit_f)
    )?;
    writeln!(
        md,
        "| τ_slip (pushes) vs test pushes | {} | {:.0} % | {:.0} % | {:+.2} | {} | test points follow the GP (Fig. 11) |",
        fit_push.n,
        100.0 * fit_push.above_lower,
        100.0 * fit_push.within_band,
        fit_push.mean_z,
        yes(&fit_push)
    )?;
    writeln!(
        md,
        "| τ_slip (rotations) vs test pushes | {} | {:.0} % | {:.0} % | {:+.2} | {} | clear offset: not physically consistent (Fig. 12) |",
        fit_rot.n,
        100.0 * fit_rot.above_lower,
        100.0 * fit_rot.within_band,
        fit_rot.mean_z,
        yes(&fit_rot)
    )?;
    writeln!(
        md,
        "\nInconsistency flag (fewer than 50 % of tests within ±2σ, or |mean residual| > 2σ): rotation-trained GP **{}**, push-trained GP **{}**.",
        if fit_rot.inconsistent() {
            "inconsistent"
        } else {
            "consistent"
        },
        if fit_push.inconsistent() {
            "inconsistent"
        } else {
            "consistent"
        }
    )?;
    writeln!(
        md,
        "\nFiles: `examples.csv` (every action: extracted and true peak), `gp_*.csv` (mean, bounds and the simulator's true curve), `fig10_f_slip.png`, `fig11_tau_slip_push.png`, `fig12_tau_slip_rotate.png`."
    )?;
    std::fs::write(args.out.join("results.md"), &md)?;
    print!("{md}");
    Ok(())
}
