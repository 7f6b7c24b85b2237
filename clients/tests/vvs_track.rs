//! `glance vvs track` on an RGB-D folder written from the simulated Kinect (noise, table and
//! object included), starting from a guess a few centimetres off.

use std::io::BufWriter;
use std::path::Path;
use std::process::Command;

use glance_ipc::RgbdFrame;
use glance_sim::camera_sim::CameraSim;

fn write_png(path: &Path, w: u32, h: u32, colour: bool, data: &[u8]) {
    let f = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(BufWriter::new(f), w, h);
    if colour {
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
    } else {
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
    }
    enc.write_header().unwrap().write_image_data(data).unwrap();
}

#[test]
fn tracks_a_simulated_sequence_from_an_offset_guess() {
    let tmp = tempfile::tempdir().unwrap();
    // GLANCE_KEEP_TEST_DATA=1 keeps the folder for a look (its path is printed).
    let dir = if std::env::var_os("GLANCE_KEEP_TEST_DATA").is_some() {
        let kept = tmp.keep();
        eprintln!("test data kept in {}", kept.display());
        kept
    } else {
        tmp.path().to_path_buf()
    };
    let dir = dir.as_path();
    let mut sim = CameraSim::new(7);
    // A bent arm: straight up, the arm is symmetric about its base axis and the yaw of the
    // camera around it is unobservable.
    let mut q = sim.robot().home();
    q[0] = 0.3;
    q[1] = 0.4;
    q[3] = 1.1;
    let mut frame = RgbdFrame::boxed_zeroed();
    let (w, h) = (640u32, 480u32);
    let mut index = String::from("frame,seq,source_stamp_ns,color,depth\n");
    for i in 0..2 {
        sim.render_into(&q, &mut frame);
        let n = (w * h) as usize;
        let (c, d) = (format!("c{i}.png"), format!("d{i}.png"));
        write_png(&dir.join(&c), w, h, true, &frame.rgb[..3 * n]);
        let be: Vec<u8> = frame.depth[..n]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        write_png(&dir.join(&d), w, h, false, &be);
        index += &format!("{i},{i},{},{c},{d}\n", i * 33_333_333);
    }
    std::fs::write(dir.join("frames.csv"), index).unwrap();
    let k = sim.camera();
    std::fs::write(
        dir.join("camera.toml"),
        format!(
            "fx = {}\nfy = {}\ncx = {}\ncy = {}\nwidth = {w}\nheight = {h}\ndepth_scale = 0.001\n",
            k.fx, k.fy, k.cx, k.cy
        ),
    )
    .unwrap();
    let truth = sim.camera_in_base();
    let pose = |p: [f64; 3], q: [f64; 4]| {
        glam::DAffine3::from_rotation_translation(
            glam::DQuat::from_xyzw(q[0], q[1], q[2], q[3]),
            glam::DVec3::from_array(p),
        )
    };
    // The paper's errors are of the robot in the camera frame: invert camera-in-base.
    let truth = pose(truth.position, truth.orientation).inverse();
    let out = dir.join("poses.csv");
    let joints: Vec<String> = q.iter().map(|v| v.to_string()).collect();
    let run = Command::new(env!("CARGO_BIN_EXE_glance"))
        .args(["vvs", "track", "--input"])
        .arg(dir)
        .args(["--joints", &joints.join(",")])
        // Truth: eye (1.5, 0.9, 1.1) looking at (0.1, 0, 0.55).
        .args(["--eye", "1.53,0.88,1.12", "--target", "0.12,0.01,0.54"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut rows = csv::Reader::from_path(&out).unwrap();
    let header = rows.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut n = 0;
    for r in rows.records() {
        let r = r.unwrap();
        let v = |c: &str| -> f64 { r[col(c)].parse().unwrap() };
        let est = pose(
            [v("x"), v("y"), v("z")],
            [v("qx"), v("qy"), v("qz"), v("qw")],
        )
        .inverse();
        let t_err = (est.translation - truth.translation).length();
        let (_, dr, _) = (est * truth.inverse()).to_scale_rotation_translation();
        let r_err = dr.to_axis_angle().1.abs().to_degrees();
        eprintln!(
            "frame {n}: robot base off by {:.1} mm and {r_err:.2}°",
            t_err * 1e3
        );
        assert_eq!(&r[col("converged")], "true", "{r:?}");
        // Kinect noise, missing depth at edges, a table and an object that the model lacks.
        assert!(
            t_err < 0.01 && r_err < 1.0,
            "robot base off by {:.1} mm and {r_err:.2}°: {r:?}",
            t_err * 1e3
        );
        n += 1;
    }
    assert_eq!(n, 2);
    assert!(out.with_extension("json").is_file());
}

#[test]
fn a_malformed_folder_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("camera.toml"), "fx = 525\nfy = \"x\"\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_glance"))
        .args(["vvs", "track", "--input"])
        .arg(dir.path())
        .args(["--eye", "1,1,1", "--target", "0,0,0"])
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("camera.toml"), "{err}");
}

#[test]
fn experiment_vvs_writes_the_table_and_mostly_succeeds_with_depth() {
    let dir = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_glance"))
        .args([
            "experiment",
            "vvs",
            "--offsets",
            "2",
            "--convergence-runs",
            "1",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let table = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("| embedded | 2-D + 3-D"))
        .unwrap();
    let success = row.split('|').nth(3).unwrap().trim();
    let (ok, all) = success.split_once('/').unwrap();
    let (ok, all): (usize, usize) = (ok.parse().unwrap(), all.parse().unwrap());
    assert_eq!(all, 10);
    assert!(ok >= 8, "{row}");
    assert!(dir.path().join("trials.csv").is_file());
    assert!(dir.path().join("outlines_embedded.png").is_file());
    assert!(dir.path().join("convergence_embedded.png").is_file());
    let levels = std::fs::read_to_string(dir.path().join("convergence.csv")).unwrap();
    assert_eq!(levels.lines().count(), 1 + 15, "3 kinds × 5 sizes");
    assert!(table.contains("## Convergence"));
    assert!(table.contains("## Joint estimation"));
    assert!(dir.path().join("joints.csv").is_file());
}

/// `glance experiment vvs ARGS --no-keypoints --seed 4 --seeds SEEDS --out DIR`; returns the
/// file `csv` it wrote.
fn experiment_with_seeds(args: &[&str], seeds: &str, dir: &std::path::Path, csv: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_glance"))
        .args(["experiment", "vvs"])
        .args(args)
        .args(["--no-keypoints", "--seed", "4", "--seeds", seeds, "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read_to_string(dir.join(csv)).unwrap()
}

#[test]
fn experiment_vvs_pools_seeds_and_each_seed_runs_as_it_would_alone() {
    let run = |seeds: &str, dir: &std::path::Path| {
        let args = [
            "--offsets",
            "1",
            "--convergence-runs",
            "0",
            "--joint-runs",
            "0",
        ];
        experiment_with_seeds(&args, seeds, dir, "trials.csv")
    };
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let alone = run("1", one.path());
    let pooled = run("2", two.path());
    let header = pooled.lines().next().unwrap();
    let seed_col = header.split(',').position(|c| c == "seed").unwrap();
    let seed_of = |l: &str| l.split(',').nth(seed_col).unwrap().to_string();
    // 5 configurations × 1 offset × 2 feature sets per seed.
    let rows: Vec<&str> = pooled.lines().skip(1).collect();
    assert_eq!(rows.len(), 20);
    assert_eq!(rows.iter().filter(|l| seed_of(l) == "5").count(), 10);
    // Seed 4's runs in the pool are the runs of seed 4 alone.
    let first: Vec<&str> = rows.iter().copied().filter(|l| seed_of(l) == "4").collect();
    assert_eq!(first, alone.lines().skip(1).collect::<Vec<_>>());
    let table = std::fs::read_to_string(two.path().join("table.md")).unwrap();
    assert!(table.contains("| embedded | 2-D + 3-D | "), "{table}");
    assert!(table.contains("/10 |"), "{table}");
    assert!(table.contains("seeds 4–5 pooled"), "{table}");
}

/// The joint study pools over `--seeds` as Table I does: each seed's runs are its runs alone.
#[test]
fn experiment_vvs_pools_the_joint_study_over_seeds() {
    let run = |seeds: &str, dir: &std::path::Path| {
        let args = [
            "--offsets",
            "0",
            "--convergence-runs",
            "0",
            "--joint-runs",
            "1",
            "--joint-points",
            "1000",
        ];
        experiment_with_seeds(&args, seeds, dir, "joints.csv")
    };
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let alone = run("1", one.path());
    let pooled = run("2", two.path());
    let seed_col = pooled
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "seed")
        .unwrap();
    let seed_of = |l: &str| l.split(',').nth(seed_col).unwrap().to_string();
    // Five configurations × one run per seed.
    let rows: Vec<&str> = pooled.lines().skip(1).collect();
    assert_eq!(rows.len(), 10);
    let first: Vec<&str> = rows.iter().copied().filter(|l| seed_of(l) == "4").collect();
    assert_eq!(first, alone.lines().skip(1).collect::<Vec<_>>());
    assert_eq!(rows.iter().filter(|l| seed_of(l) == "5").count(), 5);
    let table = std::fs::read_to_string(two.path().join("table.md")).unwrap();
    assert!(table.contains("Runs of seeds 4–5 pooled"), "{table}");
    assert!(table.contains("/10 |"), "{table}");
    // --offsets 0: no Table I.
    assert!(!table.contains("Table I"), "{table}");
}

#[test]
fn experiment_vvs_refuses_zero_seeds() {
    let out = Command::new(env!("CARGO_BIN_EXE_glance"))
        .args(["experiment", "vvs", "--seeds", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--seeds"), "{err}");
}
