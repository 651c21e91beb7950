//! No decoder the cell owns panics on any input: random and mutated bytes go into the catalog
//! YAML, the model file, the BoxED JSON loader, the bag reader (and `bag info`, `bag repair`) and
//! the CDR of every message type, each for a bounded number of cases and time. Every failure
//! must be an error that says what is wrong. Seeded, so a failure can be replayed.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use bag::cdr::{from_cdr, to_cdr};
use packing_msgs::{geometry_msgs, msg, rosgraph_msgs, sensor_msgs, srv, std_msgs, tf2_msgs};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const BUDGET: Duration = Duration::from_secs(3);

/// One mutation of `seed`: flipped, dropped or inserted bytes, a cut, or noise.
fn mutate(rng: &mut StdRng, seed: &[u8]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..rng.random_range(1..8) {
        let at = if bytes.is_empty() {
            0
        } else {
            rng.random_range(0..bytes.len())
        };
        match rng.random_range(0..5) {
            0 if !bytes.is_empty() => bytes[at] ^= 1 << rng.random_range(0..8),
            1 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            2 => bytes.insert(at, rng.random()),
            3 => bytes.truncate(at),
            _ => {
                let noise: Vec<u8> = (0..rng.random_range(1..64)).map(|_| rng.random()).collect();
                bytes.splice(at..at, noise);
            }
        }
    }
    bytes
}

/// Runs `decode` on mutations of the seeds until `cases` or the time budget is used up.
fn fuzz(
    name: &str,
    seeds: &[Vec<u8>],
    cases: usize,
    mut decode: impl FnMut(&[u8]) -> Option<String>,
) {
    let mut rng = StdRng::seed_from_u64(7);
    let started = Instant::now();
    let mut errors = 0;
    let mut ran = 0;
    while ran < cases && started.elapsed() < BUDGET {
        let input = match rng.random_range(0..10) {
            0 => (0..rng.random_range(0..256))
                .map(|_| rng.random())
                .collect(),
            _ => {
                let seed = &seeds[rng.random_range(0..seeds.len())];
                mutate(&mut rng, seed)
            }
        };
        if let Some(error) = decode(&input) {
            assert!(!error.trim().is_empty(), "{name}: an error with no text");
            errors += 1;
        }
        ran += 1;
    }
    assert!(ran > 0);
    eprintln!("{name}: {ran} inputs, {errors} refused with an error, no panic");
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("decoders_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_catalog_yaml_never_panics() {
    let seed = catalog::BUILTIN_YAML.as_bytes().to_vec();
    fuzz("catalog", &[seed], 5000, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        catalog::Catalog::from_yaml(&text, "fuzz")
            .err()
            .map(|e| e.to_string())
    });
}

#[test]
fn the_model_file_never_panics() {
    let text = std::fs::read(workspace().join("config/model.json")).unwrap();
    fuzz("model file", &[text], 300, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        sequence::Model::from_json(&text)
            .err()
            .map(|e| e.to_string())
    });
}

#[test]
fn the_boxed_loader_never_panics() {
    let scene = scratch("boxed").join("p1_s1");
    std::fs::create_dir_all(&scene).unwrap();
    let (placements, initial) = boxed_seeds();
    let files = ["PickPlace_dataset.json", "initial_objects.json"];
    let seeds = [placements.clone(), initial.clone()];
    let mut which = 0;
    fuzz("BoxED JSON", &seeds, 2000, |bytes| {
        // One file mutated at a time, the other valid.
        which = (which + 1) % 2;
        std::fs::write(scene.join(files[which]), bytes).unwrap();
        std::fs::write(scene.join(files[1 - which]), &seeds[1 - which]).unwrap();
        let options = boxed::dataset::LoadOptions { trajectories: true };
        boxed::dataset::load_scene(&scene, options)
            .err()
            .map(|e| e.to_string())
    });
    let _ = std::fs::remove_dir_all(scene.parent().unwrap());
}

#[test]
fn the_bag_reader_info_and_repair_never_panic() {
    let dir = scratch("bag");
    let original = dir.join("original");
    let mut writer = bag::BagWriter::create(&original, bag::WriterOptions::default()).unwrap();
    let topic = writer.add_topic(bag::TopicSpec::of::<msg::OrderStatus>("/order_status", ""));
    for i in 0..20 {
        let status = msg::OrderStatus {
            order_id: format!("o{i}"),
            state: msg::OrderStatus::DONE,
            ..Default::default()
        };
        writer
            .write(topic, 1_000 + i, &to_cdr(&status).unwrap())
            .unwrap();
    }
    writer.finish().unwrap();
    let mcap = bag::reader::storage_files(&original).unwrap().remove(0);
    let seed = std::fs::read(&mcap).unwrap();
    let metadata = std::fs::read(original.join("metadata.yaml")).unwrap();
    let case = dir.join("case");
    fuzz("bag", &[seed], 400, |bytes| {
        let _ = std::fs::remove_dir_all(&case);
        std::fs::create_dir_all(&case).unwrap();
        std::fs::write(case.join(mcap.file_name().unwrap()), bytes).unwrap();
        std::fs::write(case.join("metadata.yaml"), &metadata).unwrap();
        // A damaged file is read as far as it goes and says where it stopped.
        let damage = match bag::reader::read_bag(&case) {
            Err(e) => Some(format!("{e:#}")),
            Ok(files) => files.into_iter().find_map(|f| f.damage),
        };
        let _ = bag::info::info(&case);
        let _ = bag::repair::repair(&case);
        damage
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// Decodes mutations of a valid sample of `T`.
fn cdr_never_panics<T>(sample: T)
where
    T: serde::Serialize + serde::de::DeserializeOwned,
{
    let name = std::any::type_name::<T>();
    let seed = to_cdr(&sample).unwrap();
    fuzz(name, &[seed], 3000, |bytes| {
        from_cdr::<T>(bytes).err().map(|e| e.to_string())
    });
}

#[test]
fn the_cdr_of_every_message_type_never_panics() {
    let pose = geometry_msgs::Pose::default();
    cdr_never_panics(msg::Order {
        order_id: "o-1".into(),
        items: vec!["013 apple".into(), "101 bread".into()],
        ..Default::default()
    });
    cdr_never_panics(msg::OrderStatus {
        reason: "why".into(),
        ..Default::default()
    });
    cdr_never_panics(msg::PackingSequence {
        objects: vec!["a".into()],
        scores: vec![0.5],
        ..Default::default()
    });
    cdr_never_panics(msg::PlacementResult {
        fragile_below: vec!["egg".into()],
        peak_load: vec![1.0],
        load_limit: vec![3.0],
        pose: pose.clone(),
        ..Default::default()
    });
    cdr_never_panics(msg::DemoScene::default());
    cdr_never_panics(msg::DemoEvent::default());
    cdr_never_panics(msg::RecorderStatus::default());
    cdr_never_panics(srv::NextObjectRequest {
        layout: Default::default(),
        order_id: "o".into(),
        placed: vec!["x".into()],
    });
    cdr_never_panics(srv::NextObjectResponse::default());
    cdr_never_panics(geometry_msgs::PoseStamped::default());
    cdr_never_panics(std_msgs::Bool::default());
    cdr_never_panics(rosgraph_msgs::Clock::default());
    cdr_never_panics(sensor_msgs::JointState {
        name: vec!["j1".into()],
        position: vec![0.1],
        ..Default::default()
    });
    cdr_never_panics(tf2_msgs::TFMessage {
        transforms: vec![geometry_msgs::TransformStamped::default()],
    });
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A real scene's two JSON files when the dataset is here, else a small hand-written scene.
fn boxed_seeds() -> (Vec<u8>, Vec<u8>) {
    if let Some(dir) = boxed::dataset::default_dir() {
        let scene = dir.join("p10_s1");
        if let (Ok(p), Ok(i)) = (
            std::fs::read(scene.join("PickPlace_dataset.json")),
            std::fs::read(scene.join("initial_objects.json")),
        ) {
            return (p, i);
        }
    }
    let rotation = "[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]";
    let placements = format!(
        r#"[{{"id":"013 apple(Clone)-1","pickRotation":{rotation},"pickTranslation":[0,0,0],"placeRotation":{rotation},"placeTranslation":[0,0.1,0]}}]"#
    );
    let initial =
        format!(r#"[{{"name":"013 apple-1","rotation":{rotation},"translation":[0,0.7,0]}}]"#);
    (placements.into_bytes(), initial.into_bytes())
}
