//! Writer, reader, split, crash and repair, info and demonstrations, on temporary bags.

use crate::*;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::PoseStamped;
use packing_msgs::msg::{DemoEvent, DemoScene};
use packing_msgs::std_msgs::Header;
use std::path::PathBuf;

/// Removes a test's scratch folder when the test ends (passed or not).
struct Cleanup(PathBuf);
impl Drop for Cleanup {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bag_test_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pose(i: u64) -> PoseStamped {
    let mut p = PoseStamped {
        header: Header {
            stamp: Time::from_nanos(i as i64 * 1_000_000),
            frame_id: "world".into(),
        },
        ..Default::default()
    };
    p.pose.position.x = i as f64;
    p.pose.orientation.w = 1.0;
    p
}

fn write_poses(dir: &std::path::Path, n: u64, options: WriterOptions) -> writer::BagSummary {
    let mut w = BagWriter::create(dir, options).unwrap();
    let t = w.add_topic(TopicSpec::of::<PoseStamped>("/vr/headset/pose", ""));
    for i in 0..n {
        w.write(t, 1_000_000_000 + i * 1_000_000, &to_cdr(&pose(i)).unwrap())
            .unwrap();
    }
    w.finish().unwrap()
}

#[test]
fn what_is_written_is_read_back_with_every_compression() {
    for (name, compression) in [
        ("none", Compression::None),
        ("zstd", Compression::Zstd),
        ("lz4", Compression::Lz4),
    ] {
        let dir = tmp(name).join("bag");
        let _cleanup = Cleanup(dir.parent().unwrap().to_path_buf());
        let options = WriterOptions {
            compression,
            chunk_size: 4096,
            ..Default::default()
        };
        let summary = write_poses(&dir, 500, options);
        assert_eq!(summary.messages, 500);
        assert_eq!(summary.files, vec!["bag_0.mcap".to_string()]);
        let files = read_bag(&dir).unwrap();
        assert_eq!(files.len(), 1);
        assert!(
            files[0].has_summary && files[0].damage.is_none(),
            "{:?}",
            files[0].damage
        );
        let back: Vec<PoseStamped> = files[0]
            .messages
            .iter()
            .map(|m| {
                assert_eq!(m.type_name, "geometry_msgs/msg/PoseStamped");
                from_cdr(&m.data).unwrap()
            })
            .collect();
        assert_eq!(back, (0..500).map(pose).collect::<Vec<_>>());
        assert_eq!(
            files[0].topics[0].definition,
            <PoseStamped as packing_msgs::RosMessage>::DEFINITION
        );
        let meta = metadata::MetadataFile::read(&dir)
            .unwrap()
            .rosbag2_bagfile_information;
        assert_eq!(meta.message_count, 500);
        assert_eq!(meta.storage_identifier, "mcap");
        assert_eq!(meta.starting_time.nanoseconds_since_epoch, 1_000_000_000);
        assert_eq!(meta.duration.nanoseconds, 499_000_000);
        let shown = info::info(&dir).unwrap();
        assert_eq!(shown.messages, 500);
        assert!(shown.files[0].chunks > 1);
        let expected = match compression {
            Compression::None => "",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
        };
        assert_eq!(shown.files[0].compression, vec![expected.to_string()]);
        assert!(shown
            .to_string()
            .contains("/vr/headset/pose | Type: geometry_msgs/msg/PoseStamped | Count: 500"));
    }
}

#[test]
fn splits_by_size_and_by_duration() {
    let dir = tmp("split_size").join("s");
    let _c1 = Cleanup(dir.parent().unwrap().to_path_buf());
    let summary = write_poses(
        &dir,
        3000,
        WriterOptions {
            chunk_size: 8192,
            split_size: Some(40_000),
            ..Default::default()
        },
    );
    assert!(summary.files.len() > 2, "{:?}", summary.files);
    assert_eq!(messages(&dir).unwrap().len(), 3000);
    let meta = metadata::MetadataFile::read(&dir)
        .unwrap()
        .rosbag2_bagfile_information;
    assert_eq!(meta.relative_file_paths.len(), summary.files.len());
    assert_eq!(
        meta.files.iter().map(|f| f.message_count).sum::<u64>(),
        3000
    );

    let dir = tmp("split_time").join("t");
    let _c2 = Cleanup(dir.parent().unwrap().to_path_buf());
    // 1 ms apart, 250 ms per file: 4 files for 1000 messages.
    let summary = write_poses(
        &dir,
        1000,
        WriterOptions {
            split_duration: Some(250_000_000),
            ..Default::default()
        },
    );
    assert_eq!(summary.files.len(), 4);
    let all = messages(&dir).unwrap();
    assert_eq!(all.len(), 1000);
    assert!(all.windows(2).all(|w| w[0].log_time < w[1].log_time));
}

#[test]
fn a_killed_writer_leaves_its_flushed_chunks_and_repair_restores_the_bag() {
    let dir = tmp("crash").join("c");
    let _cleanup = Cleanup(dir.parent().unwrap().to_path_buf());
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let t = w.add_topic(TopicSpec::of::<PoseStamped>("/p", ""));
    for i in 0..300 {
        w.write(t, 1 + i, &to_cdr(&pose(i)).unwrap()).unwrap();
    }
    w.flush().unwrap();
    for i in 300..400 {
        w.write(t, 1 + i, &to_cdr(&pose(i)).unwrap()).unwrap();
    }
    // The process dies: no summary, no footer, no metadata; the open chunk is lost.
    std::mem::forget(w);
    let file = dir.join("c_0.mcap");
    // ... and the last write was torn half-way.
    let mut bytes = std::fs::read(&file).unwrap();
    bytes.extend_from_slice(&[0x06, 0xff, 0x00, 0x00]);
    std::fs::write(&file, &bytes).unwrap();
    assert!(!dir.join("metadata.yaml").exists());

    let before = read_bag(&dir).unwrap();
    assert_eq!(before[0].messages.len(), 300);
    assert!(before[0].damage.is_some());
    assert!(info::info(&dir).unwrap().to_string().contains("repair"));

    let report = repair::repair(&dir).unwrap();
    assert_eq!(report.messages, 300);
    assert!(report.files[0].rewritten);
    let after = read_bag(&dir).unwrap();
    assert!(after[0].has_summary && after[0].damage.is_none());
    assert_eq!(after[0].messages, before[0].messages);
    let meta = metadata::MetadataFile::read(&dir)
        .unwrap()
        .rosbag2_bagfile_information;
    assert_eq!(meta.message_count, 300);
    assert_eq!(
        meta.topics_with_message_count[0].topic_metadata.type_name,
        "geometry_msgs/msg/PoseStamped"
    );
    // Repairing a sound bag changes nothing.
    let again = repair::repair(&dir).unwrap();
    assert!(!again.files[0].rewritten);
    assert_eq!(again.messages, 300);
}

fn scene(id: &str, participant: &str) -> DemoScene {
    DemoScene {
        scene_id: id.into(),
        participant: participant.into(),
        ..Default::default()
    }
}

fn place(scene: &str, object: &str, id: &str) -> DemoEvent {
    DemoEvent {
        scene_id: scene.into(),
        object: object.into(),
        id: id.into(),
        ..Default::default()
    }
}

#[test]
fn demonstrations_come_back_from_bags_in_dataset_order() {
    let root = tmp("demos");
    let _cleanup = Cleanup(root.clone());
    let write = |name: &str, scenes: &[(&str, &[(&str, &str)])]| {
        let mut w = BagWriter::create(&root.join(name), WriterOptions::default()).unwrap();
        let s = w.add_topic(TopicSpec::of::<DemoScene>(demos::SCENE_TOPIC, ""));
        let p = w.add_topic(TopicSpec::of::<DemoEvent>(demos::PLACE_TOPIC, ""));
        let mut t = 0;
        for (id, places) in scenes {
            let participant = id.split('_').next().unwrap();
            w.write(s, t, &to_cdr(&scene(id, participant)).unwrap())
                .unwrap();
            for (object, pid) in *places {
                t += 1;
                w.write(p, t, &to_cdr(&place(id, object, pid)).unwrap())
                    .unwrap();
            }
        }
        w.finish().unwrap();
    };
    write(
        "b",
        &[(
            "p10_s2",
            &[
                ("004 sugar box", "a-1"),
                ("018 plum", "b-2"),
                ("004 sugar box", "a-1"),
            ],
        )],
    );
    write(
        "a",
        &[
            ("p9_s1", &[("013 apple", "c-3")]),
            ("p10_s1", &[("018 plum", "d-4"), ("018 plum", "e-5")]),
        ],
    );
    let demos = demonstrations_from_bags(&root).unwrap();
    let got: Vec<(&str, &str, Vec<&str>)> = demos
        .iter()
        .map(|d| {
            (
                d.participant.as_str(),
                d.scene.as_str(),
                d.objects.iter().map(|s| s.as_str()).collect(),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            ("p9", "p9_s1", vec!["013 apple"]),
            ("p10", "p10_s1", vec!["018 plum", "018 plum"]),
            ("p10", "p10_s2", vec!["004 sugar box", "018 plum"]),
        ]
    );
    let empty = tmp("empty");
    let _c2 = Cleanup(empty.clone());
    assert!(demonstrations_from_bags(&empty).is_err());
}
