//! Recording and replay with real processes: `glance record` of a live run (simulator with
//! camera, `glanced` with the pose tracker), the file read back by an independent reader (the
//! PyPI `mcap` package), `glanced --offline --pose` bit-identical twice (slip states and pose
//! estimates, as close to the truth as the live tracker's), `glance replay` driving a
//! fresh `glanced`, and a truncated file replayed up to the damage with a clear error.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{Proc, bin, run_glance, serial, spawn_glanced, unique_prefix, write_model};
use glance::recording::{Message, RecordingReader, Stream};
use glance_ipc::SlipStatus;
use serde_json::Value;

const RECORD_S: &str = "5";

fn json_file(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Counts per stream with the Rust reader.
fn counts(path: &Path) -> BTreeMap<Stream, u64> {
    let mut c = BTreeMap::new();
    for m in RecordingReader::open(path).unwrap().messages() {
        *c.entry(m.unwrap().message.stream()).or_default() += 1;
    }
    c
}

/// Records a live run into `dir/live.mcap`; returns its path and the recorder's summary.
fn record_live(dir: &Path, model: &Path) -> (PathBuf, Value) {
    let prefix = unique_prefix("record");
    let mut daemon = spawn_glanced(&prefix, model, &["--pose"]);
    let mut sim = Proc::spawn(
        "glance-sim",
        &["--prefix", &prefix, "--camera", "--duration", "20"],
    );
    let file = dir.join("live.mcap");
    let summary = dir.join("record.json");
    let (ok, err) = run_glance(&[
        "--prefix",
        &prefix,
        "record",
        file.to_str().unwrap(),
        "--duration",
        RECORD_S,
        "--quiet",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(ok, "glance record failed: {err}");
    sim.terminate();
    daemon.terminate();
    (file, json_file(&summary))
}

/// Per pose estimate in `estimates`: converged, and the distance of its camera position to
/// the true one of the same frame in `truth`, m.
fn pose_errors(estimates: &Path, truth: &Path) -> Vec<(bool, f64)> {
    let mut true_position = BTreeMap::new();
    for m in RecordingReader::open(truth).unwrap().messages() {
        if let Message::CameraTruth(t) = m.unwrap().message {
            true_position.insert(t.header.seq, t.camera_in_base.position);
        }
    }
    RecordingReader::open(estimates)
        .unwrap()
        .messages()
        .filter_map(|m| match m.unwrap().message {
            Message::Pose(p) => {
                // A frame at the edges of the recording may lack its truth.
                let t = true_position.get(&p.frame_seq)?;
                let e = p.camera_in_base.position;
                let d = (0..3).map(|i| (e[i] - t[i]).powi(2)).sum::<f64>().sqrt();
                Some((p.status & glance_ipc::PoseStatus::CONVERGED != 0, d))
            }
            _ => None,
        })
        .collect()
}

/// The slip states of a recording.
fn slip_states(path: &Path) -> Vec<glance_ipc::SlipState> {
    RecordingReader::open(path)
        .unwrap()
        .messages()
        .filter_map(|m| match m.unwrap().message {
            Message::Slip(s) => Some(s),
            _ => None,
        })
        .collect()
}

fn python_with_mcap() -> Option<String> {
    let python = std::env::var("GLANCE_PYTHON").ok();
    let required = python.is_some();
    let python = python.unwrap_or_else(|| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import mcap.reader"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            !required,
            "GLANCE_PYTHON={python} cannot import the `mcap` package"
        );
        eprintln!("skipped: {python} has no `mcap` package (set GLANCE_PYTHON)");
        return None;
    }
    Some(python)
}

#[test]
fn record_read_independently_offline_twice_and_replay() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = write_model(dir.path());
    let (file, rec) = record_live(dir.path(), &model);

    // The recorder kept what it received, every drop counted; the 650 Hz streams lost (almost)
    // nothing. Camera frames may queue-drop here: in a debug build on two shared cores the
    // writing thread's base64 + zstd of 2.5 MB per frame can fall behind 30 Hz (the release
    // benchmark drops none).
    for (name, s) in rec["streams"].as_object().unwrap() {
        let n = |k: &str| s[k].as_u64().unwrap();
        assert_eq!(
            n("received"),
            n("written") + n("queue_drops"),
            "{name}: {s}"
        );
        if name != "rgbd" {
            assert_eq!(n("queue_drops"), 0, "{name}: {s}");
        }
    }
    let wrench = &rec["streams"]["wrench"];
    let received = wrench["received"].as_u64().unwrap();
    assert!(received > 2000, "{wrench}");
    assert!(
        wrench["sequence_gaps"].as_u64().unwrap() * 100 < received,
        "more than 1 % of the wrench samples lost: {wrench}"
    );
    assert!(rec["streams"]["rgbd"]["written"].as_u64().unwrap() >= 30);

    // The Rust reader sees what the recorder wrote.
    let ours = counts(&file);
    for (name, s) in rec["streams"].as_object().unwrap() {
        let stream = Stream::parse(name).unwrap();
        assert_eq!(
            ours.get(&stream).copied().unwrap_or(0),
            s["written"].as_u64().unwrap(),
            "{name}"
        );
    }

    // An independent reader: channels, schemas, counts and stamps.
    if let Some(python) = python_with_mcap() {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/check_recording.py");
        let out = Command::new(python)
            .arg(script)
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["chunk_compressions"], serde_json::json!(["zstd"]));
        let topics = v["topics"].as_object().unwrap();
        let topic = |suffix: &str| {
            topics
                .iter()
                .find(|(t, _)| t.ends_with(suffix))
                .unwrap_or_else(|| panic!("no topic …{suffix} in {topics:?}"))
                .1
        };
        for (suffix, schema, stream) in [
            ("/ft/wrench", "glance.WrenchSample", Stream::Wrench),
            ("/slip/state", "glance.SlipState", Stream::Slip),
            ("/joints/state", "glance.JointState", Stream::Joints),
            ("/camera/rgbd/color", "foxglove.RawImage", Stream::Rgbd),
            ("/camera/rgbd/depth", "foxglove.RawImage", Stream::Rgbd),
            (
                "/camera/rgbd/calibration",
                "foxglove.CameraCalibration",
                Stream::Rgbd,
            ),
            (
                "/sim/camera_truth",
                "foxglove.FrameTransform",
                Stream::CameraTruth,
            ),
            ("/pose/estimate", "glance.PoseEstimate", Stream::Pose),
            ("/pose/estimate/tf", "foxglove.FrameTransform", Stream::Pose),
        ] {
            let t = topic(suffix);
            assert_eq!(t["schema"], schema, "{suffix}");
            assert_eq!(t["schema_encoding"], "jsonschema", "{suffix}");
            assert_eq!(t["message_encoding"], "json", "{suffix}");
            assert_eq!(t["schema_is_json"], true, "{suffix}");
            // Every message is JSON and its header stamp is the MCAP publish time.
            assert_eq!(t["all_json"], true, "{suffix}");
            assert_eq!(t["log_time_monotonic"], true, "{suffix}");
            assert_eq!(t["count"].as_u64(), ours.get(&stream).copied(), "{suffix}");
            assert_eq!(t["metadata"]["glance.stream"], stream.name(), "{suffix}");
        }
        assert_eq!(topic("/ft/wrench")["seq_gaps"], wrench["sequence_gaps"]);
    }

    // Offline: two runs write identical files, with one slip state per period.
    let mut outputs = Vec::new();
    for run in 0..2 {
        let out = dir.path().join(format!("offline-{run}.mcap"));
        let st = Command::new(bin("glanced"))
            .args(["--offline", file.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--model", model.to_str().unwrap(), "--pose"])
            .env("RUST_LOG", "warn")
            .status()
            .unwrap();
        assert!(st.success());
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0] == outputs[1], "offline runs differ");
    let offline = dir.path().join("offline-0.mcap");
    let states = slip_states(&offline);
    let seconds: f64 = RECORD_S.parse().unwrap();
    assert!(
        (states.len() as f64 - 650.0 * seconds).abs() < 0.1 * 650.0 * seconds,
        "{} slip states from {seconds} s",
        states.len()
    );
    assert!(
        states
            .windows(2)
            .all(|w| w[1].header.seq == w[0].header.seq + 1)
    );
    // Mostly fresh, and not much less often than the live loop's states in the same
    // recording. Measured on a loaded two-core VM: 0.65 offline against 0.85 live (the
    // offline run marks more ticks STALE; an open fidelity gap, see the session-7 note), on a
    // quiet one both above 0.8.
    let fresh = |s: &[glance_ipc::SlipState]| {
        s.iter().filter(|s| s.status.is_fresh()).count() as f64 / s.len().max(1) as f64
    };
    let (offline_fresh, live_fresh) = (fresh(&states), fresh(&slip_states(&file)));
    assert!(
        offline_fresh > 0.5 && offline_fresh > live_fresh - 0.3,
        "fresh: {offline_fresh:.3} offline, {live_fresh:.3} live"
    );

    // With --pose the tracker ran on every recorded frame: one estimate each, mostly
    // converged, and as close to the true camera pose as the live tracker's.
    let frames = ours[&Stream::Rgbd];
    let offline_poses = pose_errors(&offline, &file);
    let live_poses = pose_errors(&file, &file);
    assert_eq!(counts(&offline)[&Stream::Pose], frames);
    let converged = |p: &[(bool, f64)]| p.iter().filter(|(c, _)| *c).count();
    assert!(converged(&offline_poses) * 10 >= offline_poses.len() * 8);
    let median = |p: &[(bool, f64)]| {
        let mut e: Vec<f64> = p.iter().filter(|(c, _)| *c).map(|(_, e)| *e).collect();
        e.sort_by(f64::total_cmp);
        e[e.len() / 2]
    };
    let (off, live) = (median(&offline_poses), median(&live_poses));
    eprintln!(
        "median position error: offline {:.1} mm, live {:.1} mm",
        off * 1e3,
        live * 1e3
    );
    // Measured (camera position, the 5 s from the tracker's start): 5.7 mm offline, 7.3 mm
    // live; before the colour edges and the fusion of frames 9–28 mm offline and 8–10 mm
    // live, varying from recording to recording.
    assert!(
        off < 0.015 && off < 1.5 * live + 0.005,
        "median position error offline {off} m, live {live} m"
    );

    // Replay into a fresh glanced: it computes fresh margins from the recorded samples.
    let prefix = unique_prefix("replay");
    let mut daemon = spawn_glanced(&prefix, &model, &[]);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let rerecorded = dir.path().join("replayed.mcap");
    let recorder = Command::new(bin("glance"))
        .args(["--prefix", &prefix, "record"])
        .arg(&rerecorded)
        .args(["--services", "slip", "--duration", "5.5", "--quiet"])
        .env("RUST_LOG", "warn")
        .spawn()
        .unwrap();
    let replay_summary = dir.path().join("replay.json");
    let (ok, err) = run_glance(&[
        "--prefix",
        &prefix,
        "replay",
        file.to_str().unwrap(),
        "--summary",
        replay_summary.to_str().unwrap(),
    ]);
    assert!(ok, "glance replay failed: {err}");
    assert!(recorder.wait_with_output().unwrap().status.success());
    daemon.terminate();
    let rep = json_file(&replay_summary);
    assert_eq!(
        rep["published"]["wrench"].as_u64(),
        ours.get(&Stream::Wrench).copied()
    );
    assert!(
        rep["timing_error_median_us"].as_f64().unwrap() < 2000.0,
        "{rep}"
    );
    let replayed = slip_states(&rerecorded);
    let fresh = replayed
        .iter()
        .filter(|s| !s.status.has(SlipStatus::STALE_WRENCH))
        .count();
    assert!(
        fresh as f64 > 0.6 * 650.0 * seconds,
        "{fresh} fresh slip states of {} while replaying",
        replayed.len()
    );

    // A truncated copy: the readable part replays, then a clear error naming the file.
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let cut_summary = dir.path().join("cut.json");
    let (ok, err) = run_glance(&[
        "--prefix",
        &unique_prefix("cut"),
        "replay",
        cut.to_str().unwrap(),
        "--max",
        "--summary",
        cut_summary.to_str().unwrap(),
    ]);
    assert!(!ok, "a truncated file must not pass silently");
    assert!(
        err.contains("cut.mcap") && err.contains("ends early"),
        "{err}"
    );
    let cut_rep = json_file(&cut_summary);
    assert!(
        cut_rep["published"]["wrench"].as_u64().unwrap() > 100,
        "{cut_rep}"
    );
}

#[test]
fn bad_arguments_name_what_is_wrong() {
    let (ok, err) = run_glance(&["record", "/tmp/x.mcap", "--services", "wrench,bogus"]);
    assert!(!ok && err.contains("bogus"), "{err}");
    let (ok, err) = run_glance(&["replay", "/nonexistent/in.mcap"]);
    assert!(!ok && err.contains("/nonexistent/in.mcap"), "{err}");
    let (ok, err) = run_glance(&["replay", "/tmp/x.mcap", "--services", "slip"]);
    assert!(!ok && err.contains("slip"), "{err}");
}
