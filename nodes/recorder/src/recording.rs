//! One recording, from start to stop: the bags (one, or one per scene), the current scene and
//! the counts, fed one received message at a time.
//!
//! Counting: a `/demo/scene` announces how many messages the scene will send on each topic;
//! the recording counts what it got of the topics it records against that and notes a scene
//! that ends short. A message it cannot write (disk full, ...) is counted as dropped and noted
//! (the first and every 1000th); nothing it received is discarded otherwise.

use crate::SCENE_TOPIC;
use anyhow::{anyhow, Result};
use bag::{BagWriter, TopicId, TopicSpec, WriterOptions};
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{DemoScene, RecorderStatus};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct Options {
    pub writer: WriterOptions,
    /// One bag per scene: `<output>/<scene id>/`.
    pub per_scene: bool,
}

/// A line for the node's log, with its level.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Note {
    Info(String),
    Warn(String),
    Error(String),
}

impl Note {
    pub fn text(&self) -> &str {
        match self {
            Note::Info(t) | Note::Warn(t) | Note::Error(t) => t,
        }
    }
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
    pub notes: Vec<Note>,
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
                Ok(s) => self.notes.push(Note::Info(format!(
                    "wrote {} ({} messages)",
                    dir.display(),
                    s.messages
                ))),
                Err(e) => self
                    .notes
                    .push(Note::Error(format!("closing {}: {e:#}", dir.display()))),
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
                self.notes.push(Note::Warn(format!(
                    "scene {} ended with {} of the {} messages it announced",
                    s.id, s.received, s.expected
                )));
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
                            self.notes.push(Note::Error(format!("{e:#}")));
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
                    .push(Note::Warn(format!("a malformed /demo/scene: {e}"))),
            }
            urgent = true;
        }
        match &mut self.bag {
            Some((writer, ids)) => match writer.write(ids[index], log_time, data) {
                Ok(()) => self.written += 1,
                Err(e) => {
                    self.dropped += 1;
                    if self.dropped == 1 || self.dropped.is_multiple_of(1000) {
                        self.notes.push(Note::Error(format!(
                            "dropped {} messages so far, writing {}: {e:#}",
                            self.dropped,
                            writer.dir().display()
                        )));
                    }
                }
            },
            None => {
                self.unassigned += 1;
                if self.unassigned == 1 || self.unassigned.is_multiple_of(1000) {
                    self.notes.push(Note::Warn(format!(
                        "{} messages came with no scene bag open (not recorded)",
                        self.unassigned
                    )));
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
                self.notes.push(Note::Error(format!(
                    "flushing {}: {e:#}",
                    writer.dir().display()
                )));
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

    /// Closes everything; returns the bag directories written, the last notes and the final
    /// status (`recording` false).
    pub fn stop(mut self) -> (Vec<PathBuf>, Vec<Note>, RecorderStatus) {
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
    use crate::{parse_topics, scratch as tmp};
    use packing_msgs::msg::DemoEvent;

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
            notes.contains(&Note::Warn(
                "scene p1_s2 ended with 1 of the 3 messages it announced".into()
            )),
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
            r.notes
                .iter()
                .any(|n| matches!(n, Note::Error(t) if t.contains("dropped"))),
            "{:?}",
            r.notes
        );
    }
}
