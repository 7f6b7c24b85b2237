//! The simulated Kinect and joint encoders over real shared memory: RGB-D frames at ~30 Hz
//! with intrinsics and stamps, joint states at 650 Hz, the true camera pose on its own service.

mod common;

use std::time::{Duration, Instant};

use common::{Proc, unique_prefix};
use glance_client::Glance;
use glance_ipc::qos::Qos;
use glance_ipc::{CameraPoseTruth, JointState, RgbdFrame};

/// `glance-sim` holding a grasp with the camera on, for 20 s.
fn start_camera_sim(prefix: &str) -> Proc {
    Proc::spawn(
        "glance-sim",
        &[
            "--prefix",
            prefix,
            "--scenario",
            "hold",
            "--camera",
            "--duration",
            "20",
        ],
    )
}

#[test]
fn simulator_streams_rgbd_frames_joint_states_and_the_true_camera_pose() {
    let _serial = common::serial();
    let prefix = unique_prefix("camera");
    let _sim = start_camera_sim(&prefix);
    let glance = Glance::attach(&prefix).unwrap();
    let mut frames = glance
        .subscribe_with::<RgbdFrame>(glance.names().rgbd(), Qos::IMAGE)
        .unwrap();
    let mut joints = glance
        .subscribe::<JointState>(glance.names().joints())
        .unwrap();
    let mut truth = glance
        .subscribe::<CameraPoseTruth>(glance.names().camera_truth())
        .unwrap();
    let summary = |f: &RgbdFrame| {
        let n = (f.intrinsics.width * f.intrinsics.height) as usize;
        let valid: Vec<f64> = f.depth[..n]
            .iter()
            .filter(|&&d| d != 0)
            .map(|&d| d as f64 * f.depth_scale)
            .collect();
        let mut sorted = valid.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
        let colours = f.rgb[..3 * n]
            .chunks(3)
            .filter(|c| c[2] > 150 && c[0] < 120)
            .count(); // the blue object
        (
            f.header.seq,
            f.header.source_stamp_ns,
            f.intrinsics,
            valid.len() as f64 / n as f64,
            median,
            colours,
        )
    };
    let first = common::wait_for(Duration::from_secs(15), || {
        frames
            .next_with(Duration::from_millis(100), summary)
            .unwrap()
    })
    .expect("a first RGB-D frame");
    let (_, _, k, valid, median, blue) = first;
    assert_eq!((k.width, k.height), (640, 480));
    assert!((k.fx - 525.0).abs() < 1e-9 && (k.cx - 319.5).abs() < 1e-9);
    assert!(
        (0.1..0.95).contains(&valid),
        "{:.0} % of pixels with depth",
        100.0 * valid
    );
    assert!((1.0..3.0).contains(&median), "median depth {median} m");
    assert!(blue > 200, "the blue object is visible ({blue} px)");
    let start = Instant::now();
    let mut n = 0;
    let mut last = first.0;
    let mut last_stamp = first.1;
    while start.elapsed() < Duration::from_secs(2) {
        // A cheap look at each frame, so the consumer keeps up with 30 Hz.
        if let Some((seq, stamp)) = frames
            .next_with(Duration::from_millis(200), |f| {
                (f.header.seq, f.header.source_stamp_ns)
            })
            .unwrap()
        {
            assert!(seq > last, "frames in order");
            assert!(stamp > last_stamp);
            last = seq;
            last_stamp = stamp;
            n += 1;
        }
    }
    let rate = n as f64 / start.elapsed().as_secs_f64();
    assert!(rate > 20.0, "{rate:.1} frames/s");
    let j = joints
        .next(Duration::from_secs(1))
        .unwrap()
        .expect("joint states");
    assert_eq!(j.n, 13);
    assert!(j.position[..13].iter().all(|p| p.is_finite()));
    let mut count = 0;
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(500) {
        if joints.next(Duration::from_millis(50)).unwrap().is_some() {
            count += 1;
        }
    }
    assert!(count > 250, "{count} joint states in 0.5 s");
    let pose = truth
        .next(Duration::from_secs(1))
        .unwrap()
        .expect("ground truth");
    let p = pose.camera_in_base.position;
    assert!(
        (p[0] - 1.5).abs() < 1e-6 && (p[1] - 0.9).abs() < 1e-6 && (p[2] - 1.1).abs() < 1e-6,
        "{p:?}"
    );
}

#[test]
fn snapshot_writes_the_rgbd_folder_format() {
    let _serial = common::serial();
    let prefix = unique_prefix("snapshot");
    let _sim = start_camera_sim(&prefix);
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(common::bin("glance"))
        .args([
            "camera",
            "snapshot",
            "--count",
            "2",
            "--timeout",
            "15",
            "--prefix",
            &prefix,
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let camera = std::fs::read_to_string(dir.path().join("camera.toml")).unwrap();
    assert!(
        camera.contains("fx = 525") && camera.contains("depth_scale = 0.001"),
        "{camera}"
    );
    let index = std::fs::read_to_string(dir.path().join("frames.csv")).unwrap();
    assert_eq!(index.lines().count(), 3, "{index}");
    for (name, colour, bits) in [
        (
            "frame_000001_color.png",
            png::ColorType::Rgb,
            png::BitDepth::Eight,
        ),
        (
            "frame_000001_depth.png",
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
        ),
    ] {
        let decoder = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(dir.path().join(name)).unwrap(),
        ));
        let mut reader = decoder.read_info().unwrap();
        let info = reader.info();
        assert_eq!(
            (info.width, info.height, info.color_type, info.bit_depth),
            (640, 480, colour, bits),
            "{name}"
        );
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).unwrap();
        if bits == png::BitDepth::Sixteen {
            let mm: Vec<u16> = buf
                .chunks(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .filter(|&d| d != 0)
                .collect();
            assert!(mm.len() > 30_000, "{} pixels with depth", mm.len());
            assert!(
                mm.iter().all(|&d| (500..=4000).contains(&d)),
                "depth within the sensor's range"
            );
        }
    }
}
