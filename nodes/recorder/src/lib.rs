//! The recorder's logic, free of DDS: which topics (and their types), and [`Recording`], the
//! state of one recording (bags, per-scene split, counts), driven by the node's writer thread.
//!
//! Counting: a `/demo/scene` announces how many messages the scene will send on each topic;
//! the recorder counts what it got of the topics it records against that, reports it on
//! `recorder/status`, and warns about a scene that ends short. A message it cannot write
//! (disk full, ...) is counted as dropped and said so; nothing it received is discarded
//! otherwise.

use anyhow::{anyhow, bail, Result};
use bag::{BagWriter, TopicId, TopicSpec, WriterOptions};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{DemoScene, RecorderStatus};
use std::path::{Path, PathBuf};

pub const DEFAULT_TOPICS: &str =
    "/demo/scene,/demo/pick,/demo/place,/vr/headset/pose,/vr/controller/pose,/vr/controller/grip";
pub const SCENE_TOPIC: &str = packing_msgs::topics::DEMO_SCENE.name;

/// Calls `$apply!(T, ...)` with every message type the recorder can record: the one list of
/// them (used for definitions here and for subscriptions in the node).
#[macro_export]
macro_rules! with_known_types {
    ($apply:ident) => {
        $apply!(
            packing_msgs::geometry_msgs::PoseStamped,
            packing_msgs::std_msgs::Bool,
            packing_msgs::msg::DemoScene,
            packing_msgs::msg::DemoEvent,
            packing_msgs::msg::RecorderStatus,
            packing_msgs::msg::Order,
            packing_msgs::msg::OrderStatus,
            packing_msgs::msg::PackingSequence,
            packing_msgs::msg::PlacementResult,
            packing_msgs::rosgraph_msgs::Clock,
            packing_msgs::sensor_msgs::JointState,
            packing_msgs::tf2_msgs::TFMessage
        )
    };
}

/// The message types the recorder can subscribe to, by `package/msg/Name`.
pub fn definition_of(type_name: &str) -> Option<&'static str> {
    use packing_msgs::RosMessage;
    macro_rules! pick {
        ($($t:ty),*) => {
            $( if type_name == <$t>::ros_name() { return Some(<$t as RosMessage>::DEFINITION); } )*
        };
    }
    with_known_types!(pick);
    None
}

/// The type of a well-known topic.
pub fn known_type(topic: &str) -> Option<&'static str> {
    Some(match topic {
        "/vr/headset/pose" | "/vr/controller/pose" => "geometry_msgs/msg/PoseStamped",
        "/vr/controller/grip" => "std_msgs/msg/Bool",
        "/demo/scene" => "packing_msgs/msg/DemoScene",
        "/demo/pick" | "/demo/place" => "packing_msgs/msg/DemoEvent",
        "/clock" => "rosgraph_msgs/msg/Clock",
        "/tf" | "/tf_static" => "tf2_msgs/msg/TFMessage",
        "/joint_states" => "sensor_msgs/msg/JointState",
        "/orders" | "/orders/accepted" => "packing_msgs/msg/Order",
        "/order_status" => "packing_msgs/msg/OrderStatus",
        "/packing_sequence" => "packing_msgs/msg/PackingSequence",
        _ => return None,
    })
}

/// `"/a,/b:pkg/msg/T"` -> topics with their types (a known topic needs no type).
pub fn parse_topics(list: &str) -> Result<Vec<TopicSpec>> {
    let qos = bag::metadata::qos_yaml(true, false, 5000);
    let mut specs: Vec<TopicSpec> = Vec::new();
    for entry in list
        .split([',', ' ', '\n'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let (name, ty) = match entry.split_once(':') {
            Some((n, t)) => (n.to_string(), t.to_string()),
            None => (
                entry.to_string(),
                known_type(entry)
                    .ok_or_else(|| {
                        anyhow!(
                            "topic {entry} has no known type: write it as {entry}:package/msg/Type"
                        )
                    })?
                    .to_string(),
            ),
        };
        if !name.starts_with('/') {
            bail!("topic {name} must be absolute (start with /)");
        }
        let definition = definition_of(&ty)
            .ok_or_else(|| anyhow!("topic {name}: the recorder cannot record type {ty}"))?;
        if !specs.iter().any(|s| s.name == name) {
            specs.push(TopicSpec {
                name,
                type_name: ty,
                definition: definition.to_string(),
                qos: qos.clone(),
            });
        }
    }
    if specs.is_empty() {
        bail!("no topic to record");
    }
    Ok(specs)
}

#[derive(Debug, Clone)]
pub struct Options {
    pub writer: WriterOptions,
    /// One bag per scene: `<output>/<scene id>/`.
    pub per_scene: bool,
}

struct Scene {
    id: String,
    expected: u64,
    received: u64,
}

/// One recording, from start to stop.
pub struct Recording {
    topics: Vec<TopicSpec>,
    options: Options,
    output: PathBuf,
    bag: Option<(BagWriter, Vec<TopicId>)>,
    scene: Option<Scene>,
    pub received: u64,
    pub written: u64,
    pub dropped: u64,
    /// Messages that came when no bag was open (per-scene mode, between scenes).
    pub unassigned: u64,
    pub scenes_complete: u32,
    pub scenes_incomplete: u32,
    /// What the node should log.
    pub notes: Vec<String>,
    bags: Vec<PathBuf>,
}

impl Recording {
    pub fn start(topics: Vec<TopicSpec>, output: &Path, options: Options) -> Result<Recording> {
        let mut r = Recording {
            topics,
            options,
            output: output.to_path_buf(),
            bag: None,
            scene: None,
            received: 0,
            written: 0,
            dropped: 0,
            unassigned: 0,
            scenes_complete: 0,
            scenes_incomplete: 0,
            notes: Vec::new(),
            bags: Vec::new(),
        };
        if r.options.per_scene {
            std::fs::create_dir_all(output)
                .map_err(|e| anyhow!("{}: cannot create: {e}", output.display()))?;
        } else {
            r.open(output.to_path_buf())?;
        }
        Ok(r)
    }

    fn open(&mut self, dir: PathBuf) -> Result<()> {
        let mut writer = BagWriter::create(&dir, self.options.writer.clone())?;
        let ids = self
            .topics
            .iter()
            .map(|t| writer.add_topic(t.clone()))
            .collect();
        self.bag = Some((writer, ids));
        self.bags.push(dir);
        Ok(())
    }

    fn close(&mut self) {
        if let Some((writer, _)) = self.bag.take() {
            let dir = writer.dir().to_path_buf();
            match writer.finish() {
                Ok(s) => {
                    self.notes
                        .push(format!("wrote {} ({} messages)", dir.display(), s.messages))
                }
                Err(e) => self
                    .notes
                    .push(format!("ERROR closing {}: {e:#}", dir.display())),
            }
        }
    }

    /// The bag directory being written.
    pub fn bag_dir(&self) -> String {
        self.bag
            .as_ref()
            .map(|(w, _)| w.dir().display().to_string())
            .unwrap_or_default()
    }

    pub fn output(&self) -> &Path {
        &self.output
    }

    fn end_scene(&mut self) {
        if let Some(s) = self.scene.take() {
            if s.received < s.expected {
                self.scenes_incomplete += 1;
                self.notes.push(format!(
                    "WARN scene {} ended with {} of the {} messages it announced",
                    s.id, s.received, s.expected
                ));
            }
        }
    }

    /// One received message (CDR bytes) on topic `index` of the topic list. Returns true when
    /// the status should be published now (scene started or completed).
    pub fn message(&mut self, index: usize, log_time: u64, data: &[u8]) -> bool {
        self.received += 1;
        let mut urgent = false;
        let is_scene = self.topics[index].name == SCENE_TOPIC;
        if is_scene {
            self.end_scene();
            match bag::from_cdr::<DemoScene>(data) {
                Ok(scene) => {
                    let expected = scene
                        .topics
                        .iter()
                        .zip(&scene.counts)
                        .filter(|(t, _)| self.topics.iter().any(|s| &s.name == *t))
                        .map(|(_, c)| *c as u64)
                        .sum();
                    if self.options.per_scene {
                        self.close();
                        let dir = self.output.join(safe_name(&scene.scene_id));
                        if let Err(e) = self.open(dir) {
                            self.notes.push(format!("ERROR {e:#}"));
                        }
                    }
                    self.scene = Some(Scene {
                        id: scene.scene_id,
                        expected,
                        received: 0,
                    });
                }
                Err(e) => self
                    .notes
                    .push(format!("WARN a malformed /demo/scene: {e}")),
            }
            urgent = true;
        }
        match &mut self.bag {
            Some((writer, ids)) => match writer.write(ids[index], log_time, data) {
                Ok(()) => self.written += 1,
                Err(e) => {
                    self.dropped += 1;
                    if self.dropped == 1 || self.dropped % 1000 == 0 {
                        self.notes.push(format!(
                            "ERROR dropped {} messages so far, writing {}: {e:#}",
                            self.dropped,
                            writer.dir().display()
                        ));
                    }
                }
            },
            None => {
                self.unassigned += 1;
                if self.unassigned == 1 || self.unassigned % 1000 == 0 {
                    self.notes.push(format!(
                        "WARN {} messages came with no scene bag open (not recorded)",
                        self.unassigned
                    ));
                }
            }
        }
        if !is_scene {
            if let Some(s) = &mut self.scene {
                s.received += 1;
                if s.received == s.expected {
                    self.scenes_complete += 1;
                    urgent = true;
                    if self.options.per_scene {
                        self.close();
                    }
                }
            }
        }
        urgent
    }

    /// Hands the open chunk to the OS (crash safety).
    pub fn flush(&mut self) {
        if let Some((writer, _)) = &mut self.bag {
            if let Err(e) = writer.flush() {
                self.notes
                    .push(format!("ERROR flushing {}: {e:#}", writer.dir().display()));
            }
        }
    }

    pub fn status(&self) -> RecorderStatus {
        RecorderStatus {
            stamp: Time::now(),
            recording: true,
            bag: self.bag_dir(),
            scene_id: self
                .scene
                .as_ref()
                .map(|s| s.id.clone())
                .unwrap_or_default(),
            scene_expected: self.scene.as_ref().map_or(0, |s| s.expected as u32),
            scene_received: self.scene.as_ref().map_or(0, |s| s.received as u32),
            scenes_complete: self.scenes_complete,
            scenes_incomplete: self.scenes_incomplete,
            received: self.received,
            written: self.written,
            dropped: self.dropped,
        }
    }

    /// Closes everything; returns the bag directories written.
    pub fn stop(mut self) -> (Vec<PathBuf>, Vec<String>, RecorderStatus) {
        self.end_scene();
        let mut status = self.status();
        self.close();
        status.recording = false;
        (self.bags, self.notes, status)
    }
}

/// A scene id as a folder name (no path separators or dots at the start).
fn safe_name(id: &str) -> String {
    let s: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "scene".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use packing_msgs::msg::DemoEvent;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("recorder_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn topic_lists_parse() {
        let specs = parse_topics(DEFAULT_TOPICS).unwrap();
        assert_eq!(specs.len(), 6);
        assert_eq!(specs[0].type_name, "packing_msgs/msg/DemoScene");
        let custom = parse_topics("/x:geometry_msgs/msg/PoseStamped /clock").unwrap();
        assert_eq!(custom[1].type_name, "rosgraph_msgs/msg/Clock");
        assert!(parse_topics("/mystery")
            .unwrap_err()
            .to_string()
            .contains("/mystery:package/msg/Type"));
        assert!(parse_topics("/x:foo/msg/Bar").is_err());
        assert!(parse_topics("relative").is_err());
    }

    #[test]
    fn one_bag_per_scene_with_counts_against_the_announcement() {
        let out = tmp("per_scene");
        let topics = parse_topics("/demo/scene,/demo/place").unwrap();
        let options = Options {
            writer: WriterOptions::default(),
            per_scene: true,
        };
        let mut r = Recording::start(topics, &out, options).unwrap();
        let scene = |id: &str, places: u32| DemoScene {
            scene_id: id.into(),
            participant: "p1".into(),
            topics: vec!["/demo/place".into(), "/vr/headset/pose".into()],
            counts: vec![places, 99],
            ..Default::default()
        };
        let place = DemoEvent::default();
        assert!(r.message(0, 1, &bag::to_cdr(&scene("p1_s1", 2)).unwrap()));
        assert_eq!(
            r.status().scene_expected,
            2,
            "unrecorded topics are not expected"
        );
        assert!(!r.message(1, 2, &bag::to_cdr(&place).unwrap()));
        assert!(r.message(1, 3, &bag::to_cdr(&place).unwrap()), "complete");
        assert_eq!(r.status().scenes_complete, 1);
        assert!(
            out.join("p1_s1/metadata.yaml").exists(),
            "closed when complete"
        );
        r.message(0, 4, &bag::to_cdr(&scene("p1_s2", 3)).unwrap());
        r.message(1, 5, &bag::to_cdr(&place).unwrap());
        let (bags, notes, status) = r.stop();
        assert_eq!(bags, vec![out.join("p1_s1"), out.join("p1_s2")]);
        assert_eq!((status.scenes_complete, status.scenes_incomplete), (1, 1));
        assert!(
            notes
                .iter()
                .any(|n| n.contains("p1_s2 ended with 1 of the 3")),
            "{notes:?}"
        );
        assert_eq!(bag::messages(&out.join("p1_s2")).unwrap().len(), 2);
        assert_eq!(status.written, 5);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn write_failures_are_counted_as_dropped() {
        let out = tmp("full");
        let topics = parse_topics("/demo/place").unwrap();
        let options = Options {
            writer: WriterOptions {
                chunk_size: 1024,
                ..Default::default()
            },
            per_scene: false,
        };
        let mut r = Recording::start(topics, &out, options).unwrap();
        // A full disk, simulated: the directory vanishes under the writer, so its file cannot
        // be created.
        std::fs::remove_dir_all(&out).unwrap();
        let data = bag::to_cdr(&DemoEvent::default()).unwrap();
        for i in 0..10 {
            r.message(0, i, &data);
        }
        assert_eq!(r.received, 10);
        assert_eq!(r.written + r.dropped, 10);
        assert!(r.dropped > 0);
        assert!(
            r.notes.iter().any(|n| n.contains("dropped")),
            "{:?}",
            r.notes
        );
    }
}
