//! Recordings: every stream written to MCAP reads back bit for bit; schemas are JSON Schema
//! objects; a truncated or corrupt file still yields everything before the damage.

use glance::recording::{Message, RecordingReader, RecordingWriter, Stream};
use glance_ipc::{
    CameraPoseTruth, GraspState, GraspVerdict, Header, JointState, LoopStatistics, ObjectCloud,
    PoseEstimate, RgbdFrame, ServiceNames, ServicePrefix, ShapeSummary, SlipState, SlipStatus,
    TactileContacts, TouchAction, WrenchSample,
};

fn header(seq: u64) -> Header {
    Header::new(
        seq,
        1_000_000_000 + seq * 1_538_461,
        999_000_000 + seq * 1_538_461,
    )
}

fn frame(seq: u64) -> Box<RgbdFrame> {
    let mut f = RgbdFrame::boxed_zeroed();
    f.header = header(seq);
    f.intrinsics.fx = 525.0;
    f.intrinsics.fy = 525.5;
    f.intrinsics.cx = 319.5;
    f.intrinsics.cy = 239.5;
    f.intrinsics.width = 64;
    f.intrinsics.height = 48;
    f.depth_scale = 0.001;
    for (i, b) in f.rgb[..64 * 48 * 3].iter_mut().enumerate() {
        *b = (i * 31 % 256) as u8;
    }
    for (i, d) in f.depth[..64 * 48].iter_mut().enumerate() {
        *d = (i * 977 % 65_536) as u16;
    }
    f
}

fn cloud(seq: u64) -> Box<ObjectCloud> {
    let mut c = ObjectCloud::boxed_zeroed();
    c.header = header(seq);
    c.after_touch = 2;
    c.count = 101;
    c.eye = [1.0, -0.5, 0.75];
    for (i, p) in c.points[..101].iter_mut().enumerate() {
        *p = [i as f32 * 0.01, -0.1 / (i as f32 + 1.0), 0.3];
    }
    c
}

fn tactile(seq: u64) -> Box<TactileContacts> {
    let mut t = Box::<TactileContacts>::default();
    t.header = header(seq);
    t.touch = 3;
    t.count = 7;
    t.action_index = -1;
    t.angle = 0.4;
    t.height = 0.02;
    for (i, c) in t.cells[..7].iter_mut().enumerate() {
        c.position = [0.1 * i as f32, 0.2, 0.3];
        c.pressure = 1.5 + i as f32;
        c.finger = i as u8 % 3;
        c.link = 1;
        c.row = i as u8;
        c.col = 12;
    }
    t
}

fn wrench(seq: u64) -> WrenchSample {
    WrenchSample {
        header: header(seq),
        force: [0.1 * seq as f64, -2.5, 1e-300],
        torque: [f64::NAN, f64::INFINITY, -0.0],
    }
}

fn write_all(path: &std::path::Path, n: u64) {
    let prefix = ServicePrefix::new("rec-test").unwrap();
    let mut w = RecordingWriter::create(path, &prefix).unwrap();
    for seq in 0..n {
        let t = 2_000_000_000 + seq * 1000;
        w.write(t, &wrench(seq)).unwrap();
        w.write(
            t,
            &SlipState {
                header: header(seq),
                margin: f64::NAN,
                status: SlipStatus(SlipStatus::STALE_WRENCH),
                ..Default::default()
            },
        )
        .unwrap();
        if seq % 10 == 0 {
            w.write(t, &*frame(seq)).unwrap();
            w.write(t, &*cloud(seq)).unwrap();
            w.write(t, &*tactile(seq)).unwrap();
            let mut j = JointState {
                header: header(seq),
                n: 7,
                ..Default::default()
            };
            j.position[3] = -1.25;
            w.write(t, &j).unwrap();
            w.write(
                t,
                &GraspState {
                    header: header(seq),
                    grasped: 1,
                    grip_force: 12.5,
                    ..Default::default()
                },
            )
            .unwrap();
            let mut truth = CameraPoseTruth {
                header: header(seq),
                ..Default::default()
            };
            truth.camera_in_base.position = [1.5, 0.25, 0.8];
            w.write(t, &truth).unwrap();
            w.write(
                t,
                &PoseEstimate {
                    header: header(seq),
                    frame_seq: seq,
                    residual_px: 0.75,
                    ..Default::default()
                },
            )
            .unwrap();
            w.write(
                t,
                &TouchAction {
                    header: header(seq),
                    angle: 0.5,
                    ..Default::default()
                },
            )
            .unwrap();
            w.write(
                t,
                &ShapeSummary {
                    header: header(seq),
                    volume: 1e-3,
                    ..Default::default()
                },
            )
            .unwrap();
            w.write(
                t,
                &GraspVerdict {
                    header: header(seq),
                    p_success: 0.875,
                    ..Default::default()
                },
            )
            .unwrap();
            let mut stats = LoopStatistics {
                header: header(seq),
                ticks: 650,
                ..Default::default()
            };
            stats.lateness.bins[17] = 3;
            w.write(t, &stats).unwrap();
        }
    }
    let counts = w.finish().unwrap();
    assert_eq!(counts[&Stream::Wrench], n);
    assert_eq!(counts[&Stream::Rgbd], n.div_ceil(10));
}

#[test]
fn every_stream_reads_back_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.mcap");
    write_all(&path, 40);
    let reader = RecordingReader::open(&path).unwrap();
    let mut seen = std::collections::BTreeMap::<Stream, u64>::new();
    for m in reader.messages() {
        let m = m.unwrap();
        let seq = m.message.header().seq;
        assert_eq!(*m.message.header(), header(seq));
        assert_eq!(m.publish_time_ns, header(seq).stamp_ns);
        *seen.entry(m.message.stream()).or_default() += 1;
        match m.message {
            Message::Wrench(w) => {
                let want = wrench(seq);
                let bits = |a: [f64; 3]| a.map(f64::to_bits);
                assert_eq!(bits(w.force), bits(want.force));
                assert!(w.torque[0].is_nan());
                assert_eq!(
                    bits([w.torque[1], w.torque[2], 0.0]),
                    bits([f64::INFINITY, -0.0, 0.0])
                );
            }
            Message::Rgbd(f) => {
                let want = frame(seq);
                assert_eq!(f.intrinsics, want.intrinsics);
                assert_eq!(f.depth_scale, want.depth_scale);
                assert!(f.rgb[..] == want.rgb[..], "colour of frame {seq}");
                assert!(f.depth[..] == want.depth[..], "depth of frame {seq}");
            }
            Message::ObjectCloud(c) => {
                let want = cloud(seq);
                assert_eq!(c.points(), want.points());
                assert_eq!((c.eye, c.after_touch), (want.eye, want.after_touch));
            }
            Message::Tactile(t) => {
                let want = tactile(seq);
                assert_eq!(t.cells[..7], want.cells[..7]);
                assert_eq!((t.count, t.action_index, t.angle), (7, -1, want.angle));
            }
            Message::Slip(s) => {
                assert!(s.margin.is_nan() && s.status.has(SlipStatus::STALE_WRENCH))
            }
            Message::Joints(j) => assert_eq!((j.n, j.position[3]), (7, -1.25)),
            Message::CameraTruth(t) => assert_eq!(t.camera_in_base.position, [1.5, 0.25, 0.8]),
            Message::SlipStats(s) => assert_eq!((s.ticks, s.lateness.bins[17]), (650, 3)),
            Message::Pose(p) => assert_eq!((p.frame_seq, p.residual_px), (seq, 0.75)),
            Message::GateVerdict(v) => assert_eq!(v.p_success, 0.875),
            Message::Grasp(g) => assert_eq!(g.grip_force, 12.5),
            Message::TouchAction(a) => assert_eq!(a.angle, 0.5),
            Message::TouchShape(s) => assert_eq!(s.volume, 1e-3),
        }
    }
    assert_eq!(seen.len(), Stream::ALL.len(), "{seen:?}");
    assert_eq!(seen[&Stream::Wrench], 40);
    assert_eq!(seen[&Stream::Rgbd], 4);
}

#[test]
fn topics_are_the_service_names() {
    let names = ServiceNames::new(ServicePrefix::new("lab/arm-2").unwrap());
    for s in Stream::ALL {
        assert_eq!(
            s.service(&names).as_str(),
            format!("lab/arm-2/{}", s.service_leaf())
        );
        assert_eq!(Stream::parse(s.name()), Some(s));
        for (i, c) in s.channels().iter().enumerate() {
            let schema = s.schema(i);
            assert_eq!(schema["type"], "object", "{}", c.schema_name);
            assert!(schema["properties"].is_object(), "{}", c.schema_name);
        }
    }
}

#[test]
fn a_truncated_file_yields_what_came_before_then_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.mcap");
    write_all(&path, 3000);
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let reader = RecordingReader::open(&cut).unwrap();
    let (mut ok, mut errors) = (0u64, Vec::new());
    for m in reader.messages() {
        match m {
            Ok(_) => ok += 1,
            Err(e) => errors.push(e.to_string()),
        }
    }
    assert!(ok > 1000, "only {ok} messages before the cut");
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("cut.mcap"), "{}", errors[0]);

    // Corrupted bytes inside the last chunk: the chunks before it still read.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert!(summary.chunk_indexes.len() >= 2);
    let last = summary.chunk_indexes.last().unwrap();
    let mut bad = bytes.clone();
    let at = (last.chunk_start_offset + last.chunk_length / 2) as usize;
    for b in &mut bad[at..at + 64] {
        *b ^= 0x5a;
    }
    let corrupt = dir.path().join("corrupt.mcap");
    std::fs::write(&corrupt, &bad).unwrap();
    let reader = RecordingReader::open(&corrupt).unwrap();
    let results: Vec<_> = reader.messages().collect();
    let good = results.iter().filter(|r| r.is_ok()).count();
    let bad_items = results.len() - good;
    assert!(good > 0 && bad_items > 0, "{good} good, {bad_items} errors");

    // Not an MCAP file at all.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"this is not mcap").unwrap();
    let reader = RecordingReader::open(&junk).unwrap();
    let first = reader.messages().next().expect("an error item");
    let e = first.unwrap_err().to_string();
    assert!(e.contains("junk.mcap"), "{e}");
    assert!(RecordingReader::open(&dir.path().join("missing.mcap")).is_err());
}
