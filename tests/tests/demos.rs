//! Demonstrations end to end: vr_sim replays BoxED scenes over DDS, the recorder writes bags,
//! readers no one here wrote (PyPI rosbags, mcap + mcap-ros2-support) read them back, a
//! killed recorder's bag is repaired, and training from the bags equals training from JSON.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use boxed::dataset::{self, LoadOptions};
use cell_tests::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use vr_streams::schedule::{self, Item};

const WAIT: Duration = Duration::from_secs(60);

fn dataset_dir() -> Option<PathBuf> {
    boxed::dataset::shared_for_tests()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("demos_test_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn wait_exit(p: &mut NodeProcess, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while p.is_running() {
        assert!(
            Instant::now() < deadline,
            "{} did not finish in {timeout:?}",
            p.name
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Rows of `tests/python/read_bag.py`: (topic, fields).
type Rows = Vec<(String, Vec<String>)>;

fn python_rows(reader: &str, paths: &[PathBuf]) -> (bool, Rows, String) {
    let out = Command::new(python())
        .arg(workspace_root().join("tests/python/read_bag.py"))
        .arg(reader)
        .args(paths)
        .output()
        .unwrap();
    let rows = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let mut f = l.split('\t').map(String::from);
            assert_eq!(f.next().as_deref(), Some(reader));
            (f.next().unwrap(), f.collect())
        })
        .collect();
    (
        out.status.success(),
        rows,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn pose_fields(p: &packing_msgs::geometry_msgs::Pose) -> Vec<String> {
    let o = &p.orientation;
    [p.position.x, p.position.y, p.position.z, o.x, o.y, o.z, o.w]
        .iter()
        .map(|v| v.to_string())
        .collect()
}

fn stamp_fields(h: &packing_msgs::std_msgs::Header) -> Vec<String> {
    vec![h.stamp.as_nanos().to_string(), h.frame_id.clone()]
}

/// What vr_sim published for `scene`, as the Python script prints it; `base` from the bag.
fn expected_rows(scene: &str, base: i64) -> Rows {
    let s = dataset::load_scene(
        &dataset_dir().unwrap().join(scene),
        LoadOptions { trajectories: true },
    )
    .unwrap();
    let r = schedule::replay(&s, base);
    let sc = &r.scene;
    let objects: Vec<String> = sc
        .objects
        .iter()
        .map(|o| {
            format!(
                "{}|{}|{}|{}",
                o.name,
                o.instance,
                o.raw_id,
                pose_fields(&o.pose).join("|")
            )
        })
        .collect();
    let mut rows = vec![(
        schedule::SCENE.to_string(),
        [
            stamp_fields(&sc.header),
            vec![
                sc.scene_id.clone(),
                sc.participant.clone(),
                sc.topics.join(","),
                sc.counts
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
                objects.join(";"),
            ],
        ]
        .concat(),
    )];
    for t in &r.items {
        let fields = match &t.item {
            Item::Headset(m) | Item::Controller(m) => {
                [stamp_fields(&m.header), pose_fields(&m.pose)].concat()
            }
            Item::Grip(b) => vec![(b.data as u8).to_string()],
            Item::Pick(e) | Item::Place(e) => [
                stamp_fields(&e.header),
                vec![
                    e.scene_id.clone(),
                    e.object.clone(),
                    e.instance.to_string(),
                    e.id.clone(),
                    e.index.to_string(),
                ],
                pose_fields(&e.pose),
                pose_fields(&e.grasp),
            ]
            .concat(),
        };
        rows.push((t.item.topic().to_string(), fields));
    }
    rows
}

/// Same message, field by field: numbers compare as f64 (Python repr and Rust parse exactly).
fn same(a: &[String], b: &[String]) -> bool {
    let tokens = |s: &str| {
        s.split([';', '|', ','])
            .map(String::from)
            .collect::<Vec<_>>()
    };
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            let (tx, ty) = (tokens(x), tokens(y));
            tx.len() == ty.len()
                && tx
                    .iter()
                    .zip(&ty)
                    .all(|(p, q)| match (p.parse::<f64>(), q.parse::<f64>()) {
                        (Ok(u), Ok(v)) => u == v,
                        _ => p == q,
                    })
        })
}

/// Rows grouped by topic, in order (the bag interleaves topics by arrival).
fn by_topic(rows: &Rows, topic: &str) -> Vec<Vec<String>> {
    rows.iter()
        .filter(|(t, _)| t == topic)
        .map(|(_, f)| f.clone())
        .collect()
}

fn assert_prefix(read: &Rows, expected: &Rows, whole: bool) {
    let mut total = 0;
    for topic in [schedule::SCENE]
        .iter()
        .chain(schedule::STREAM_TOPICS.iter())
    {
        let got = by_topic(read, topic);
        let want = by_topic(expected, topic);
        if whole {
            assert_eq!(
                got.len(),
                want.len(),
                "{topic}: read {} of {} published",
                got.len(),
                want.len()
            );
        }
        assert!(got.len() <= want.len(), "{topic}: more read than published");
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(
                same(g, w),
                "{topic} message {i}:\n read      {g:?}\n published {w:?}"
            );
        }
        total += got.len();
    }
    assert_eq!(total, read.len(), "no other topics");
}

fn scene_base(rows: &Rows) -> i64 {
    let scene = by_topic(rows, schedule::SCENE);
    scene.first().expect("a /demo/scene message")[0]
        .parse()
        .unwrap()
}

#[test]
fn replayed_scenes_read_back_with_rosbags_and_mcap() {
    if !isolated("replayed_scenes_read_back_with_rosbags_and_mcap") {
        return;
    }
    let Some(data) = dataset_dir() else { return };
    let out = scratch("readback");
    let scenes = ["p10_s1", "p1_s1"];
    let mut recorder = NodeProcess::ready(
        "recorder",
        &[
            &format!("output:={}", out.display()),
            "per_scene:=true",
            "compression:=lz4",
        ],
    );
    let mut vr = NodeProcess::with_params(
        "vr_sim",
        &[
            &format!("dataset:={}", data.display()),
            &format!("scenes:={}", scenes.join(",")),
            "rate:=max",
            "wait_for_recorder:=true",
        ],
    );
    wait_exit(&mut vr, WAIT);
    assert!(
        vr.wait_for_log("done: 2 scenes replayed, 0 skipped", WAIT),
        "{:?}",
        vr.log_lines()
    );
    assert_eq!(recorder.stop(), Some(0));
    assert!(
        recorder
            .log_lines()
            .iter()
            .any(|l| l.contains("closed 2 bag(s)") && l.contains("0 dropped")),
        "{:?}",
        recorder.log_lines()
    );
    for scene in scenes {
        let dir = out.join(scene);
        let (ok, rosbags, err) = python_rows("rosbags", std::slice::from_ref(&dir));
        assert!(ok, "rosbags could not read {}: {err}", dir.display());
        let expected = expected_rows(scene, scene_base(&rosbags));
        assert_prefix(&rosbags, &expected, true);
        let mcaps = bag::reader::storage_files(&dir).unwrap();
        let (ok, mcap, err) = python_rows("mcap", &mcaps);
        assert!(
            ok && err.is_empty(),
            "mcap could not read {}: {err}",
            dir.display()
        );
        assert_prefix(&mcap, &expected, true);
        let info = Command::new(binary("packing"))
            .args(["bag", "info"])
            .arg(&dir)
            .output()
            .unwrap();
        let info = String::from_utf8_lossy(&info.stdout);
        assert!(
            info.contains(&format!("Messages:          {}", expected.len())),
            "{info}"
        );
        assert!(info.contains("(lz4)"), "{info}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_killed_recorder_keeps_its_flushed_chunks_and_repair_restores_the_bag() {
    if !isolated("a_killed_recorder_keeps_its_flushed_chunks_and_repair_restores_the_bag") {
        return;
    }
    let Some(data) = dataset_dir() else { return };
    let out = scratch("killed").join("bag");
    let mut recorder = NodeProcess::ready(
        "recorder",
        &[
            &format!("output:={}", out.display()),
            "flush_period_s:=0.2",
            "chunk_size_kb:=64",
        ],
    );
    let _vr = NodeProcess::with_params(
        "vr_sim",
        &[
            &format!("dataset:={}", data.display()),
            "scenes:=p10_s1",
            "rate:=20",
            "wait_for_recorder:=true",
        ],
    );
    // p10_s1 lasts 115 s: at 20x, about 6 s. Kill the recorder mid-way.
    assert!(recorder.wait_for_log("recording into", WAIT));
    std::thread::sleep(Duration::from_millis(3000));
    recorder.kill_hard();

    assert!(
        !out.join("metadata.yaml").exists(),
        "a killed recorder wrote no metadata"
    );
    let (ok, _, _) = python_rows("rosbags", std::slice::from_ref(&out));
    assert!(
        !ok,
        "rosbags needs metadata.yaml: it should fail before repair"
    );
    let mcaps = bag::reader::storage_files(&out).unwrap();
    assert_eq!(mcaps.len(), 1);
    let (ok, before, _) = python_rows("mcap", &mcaps);
    assert!(ok);
    assert!(
        before.len() > 100,
        "only {} messages survived",
        before.len()
    );
    let expected = expected_rows("p10_s1", scene_base(&before));
    assert!(before.len() < expected.len(), "killed mid-bag");
    assert_prefix(&before, &expected, false);

    let repair = Command::new(binary("packing"))
        .args(["bag", "repair"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        repair.status.success(),
        "{}",
        String::from_utf8_lossy(&repair.stderr)
    );
    let (ok, after, err) = python_rows("rosbags", std::slice::from_ref(&out));
    assert!(ok, "rosbags after repair: {err}");
    assert_eq!(
        after.len(),
        before.len(),
        "repair keeps every message that was readable"
    );
    assert_prefix(&after, &expected, false);
    let (ok, _, err) = python_rows("mcap", &mcaps);
    assert!(
        ok && err.is_empty(),
        "the repaired file reads to its end: {err}"
    );
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

#[test]
fn all_shared_scenes_recorded_as_bags_train_the_json_model() {
    // record_demos.sh makes its own network namespace.
    let Some(data) = dataset_dir() else { return };
    let out = scratch("all");
    let started = Instant::now();
    let run = Command::new(workspace_root().join("launch_scripts/record_demos.sh"))
        .arg(&out)
        .env("PACKING_BIN", bin_dir())
        .env("BOXED_DATASET", &data)
        .output()
        .unwrap();
    let elapsed = started.elapsed();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "record_demos.sh failed:\n{stderr}");
    eprintln!("recorded all scenes in {:.1} s", elapsed.as_secs_f64());
    let scenes = dataset::load_demonstrations(&data).unwrap();
    assert!(
        String::from_utf8_lossy(&run.stdout).contains(&format!("{} bags", scenes.len())),
        "{}",
        String::from_utf8_lossy(&run.stdout)
    );
    assert!(
        stderr.contains(" 0 dropped") && !stderr.contains("ended with"),
        "{stderr}"
    );

    let from_bags = bag::demonstrations_from_bags(&out).unwrap();
    assert_eq!(
        from_bags, scenes,
        "the packing orders rebuilt from the bags"
    );
    let train = |source: &str, dir: &Path, file: &str| {
        let model_file = out.join(file);
        let run = Command::new(binary("packing"))
            .args(["train", source])
            .arg(dir)
            .arg("--out")
            .arg(&model_file)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        sequence::Model::load(&model_file).unwrap()
    };
    let mut from_bag_model = train("--bags", &out, "from_bags.json");
    let from_json = train("--dataset", &data, "from_json.json");
    assert_eq!(
        from_bag_model.training.source,
        format!("bags ({} scenes)", scenes.len())
    );
    from_bag_model.training.source = from_json.training.source.clone();
    assert_eq!(from_bag_model, from_json);
    let _ = std::fs::remove_dir_all(&out);
}
