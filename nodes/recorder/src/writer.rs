//! The recorder's writer as a step type: [`Writer::handle`] takes one [`Command`] (a received
//! message, a start or stop request, or a tick when nothing came) and the time, and returns the
//! [`Effect`]s the node carries out: statuses to publish, lines to log, answers to send.
//!
//! The writer holds at most one [`Recording`]. While recording it flushes the open chunk every
//! `flush_period` (what a killed recorder leaves is readable up to there) and publishes the
//! status on every scene start and completion, every [`STATUS_EVERY`] messages and every
//! [`STATUS_PERIOD`]. The node feeds it from one thread and wakes it at least every
//! [`Writer::wake_period`], so the timed flush and status happen when no message comes.
//!
//! An answer carries the caller's token `R` (in the node, the channel the service handler waits
//! on), so the writer needs no DDS and a test can drive it directly.

use crate::recording::{Note, Options, Recording};
use bag::TopicSpec;
use packing_msgs::msg::RecorderStatus;
use packing_msgs::srv::{StartRecordingResponse, StopRecordingResponse};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The status goes out at least this often while recording.
pub const STATUS_PERIOD: Duration = Duration::from_millis(200);
/// ... and after this many messages.
pub const STATUS_EVERY: u32 = 100;

/// What the writer is told.
#[derive(Debug)]
pub enum Command<R> {
    /// A message (CDR bytes) received on topic `topic` (an index into the topic list), with its
    /// log time in ns since the epoch.
    Message {
        topic: usize,
        log_time: u64,
        data: Vec<u8>,
    },
    /// Start recording into `output` (a directory); answered with [`Reply::Started`].
    Start { output: String, reply: R },
    /// Close the recording; answered with [`Reply::Stopped`].
    Stop { reply: R },
    /// Nothing came for [`Writer::wake_period`]: a chance for the timed flush and status.
    Tick,
}

/// What the node must do after a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect<R> {
    /// Publish on `recorder/status`.
    Status(RecorderStatus),
    Log(Note),
    /// Answer a start or stop request.
    Reply(R, Reply),
}

/// The answer to a start or stop request.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    Started(StartRecordingResponse),
    Stopped(StopRecordingResponse),
}

/// The writer: the recording, if any, and when it last flushed and published its status.
pub struct Writer {
    topics: Vec<TopicSpec>,
    options: Options,
    flush_period: Duration,
    recording: Option<Recording>,
    last_flush: Instant,
    last_status: Instant,
    since_status: u32,
}

impl Writer {
    /// A writer of `topics` (messages name them by index), idle until started.
    pub fn new(
        topics: Vec<TopicSpec>,
        options: Options,
        flush_period: Duration,
        now: Instant,
    ) -> Writer {
        Writer {
            topics,
            options,
            flush_period,
            recording: None,
            last_flush: now,
            last_status: now,
            since_status: 0,
        }
    }

    /// How long the feeder may wait for a command before it sends [`Command::Tick`].
    pub fn wake_period(&self) -> Duration {
        self.flush_period.min(STATUS_PERIOD)
    }

    pub fn is_recording(&self) -> bool {
        self.recording.is_some()
    }

    /// One step: the command, then the flush and status that are due at `now`.
    pub fn handle<R>(&mut self, command: Command<R>, now: Instant) -> Vec<Effect<R>> {
        let mut effects = Vec::new();
        let mut urgent = false;
        match command {
            Command::Message {
                topic,
                log_time,
                data,
            } => {
                if let Some(r) = &mut self.recording {
                    urgent = r.message(topic, log_time, &data);
                    self.since_status += 1;
                }
            }
            Command::Start { output, reply } => {
                let response = self.start(&output);
                urgent = response.ok;
                effects.push(Effect::Log(Note::Info(response.message.clone())));
                effects.push(Effect::Reply(reply, Reply::Started(response)));
            }
            Command::Stop { reply } => {
                let response = match self.recording.take() {
                    None => StopRecordingResponse {
                        ok: false,
                        message: "not recording".into(),
                        ..Default::default()
                    },
                    Some(r) => {
                        let (bags, notes, status) = r.stop();
                        effects.extend(notes.into_iter().map(Effect::Log));
                        let response = StopRecordingResponse {
                            ok: true,
                            message: format!("wrote {} bag(s)", bags.len()),
                            written: status.written,
                            dropped: status.dropped,
                        };
                        effects.push(Effect::Status(status));
                        response
                    }
                };
                effects.push(Effect::Reply(reply, Reply::Stopped(response)));
            }
            Command::Tick => {}
        }
        if let Some(r) = &mut self.recording {
            if now.duration_since(self.last_flush) >= self.flush_period {
                r.flush();
                self.last_flush = now;
            }
            if urgent
                || self.since_status >= STATUS_EVERY
                || now.duration_since(self.last_status) >= STATUS_PERIOD
            {
                effects.push(Effect::Status(r.status()));
                self.last_status = now;
                self.since_status = 0;
            }
            effects.extend(r.notes.drain(..).map(Effect::Log));
        }
        effects
    }

    fn start(&mut self, output: &str) -> StartRecordingResponse {
        if let Some(r) = &self.recording {
            return StartRecordingResponse {
                ok: false,
                message: "already recording".into(),
                bag: r.output().display().to_string(),
            };
        }
        match Recording::start(
            self.topics.clone(),
            &PathBuf::from(output),
            self.options.clone(),
        ) {
            Ok(r) => {
                self.recording = Some(r);
                StartRecordingResponse {
                    ok: true,
                    message: format!("recording into {output}"),
                    bag: output.to_string(),
                }
            }
            Err(e) => StartRecordingResponse {
                ok: false,
                message: format!("{e:#}"),
                bag: output.to_string(),
            },
        }
    }

    /// Closes the recording, if any (the node is stopping): what to log, ending with a summary.
    pub fn shutdown(self) -> Vec<Note> {
        let Some(r) = self.recording else {
            return Vec::new();
        };
        let (bags, mut notes, s) = r.stop();
        notes.push(Note::Info(format!(
            "closed {} bag(s): {} messages received, {} written, {} dropped",
            bags.len(),
            s.received,
            s.written,
            s.dropped
        )));
        notes
    }

    /// The status now, when recording.
    pub fn status(&self) -> Option<RecorderStatus> {
        self.recording.as_ref().map(Recording::status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_topics, scratch};
    use bag::WriterOptions;
    use packing_msgs::msg::{DemoEvent, DemoScene};

    const FLUSH: Duration = Duration::from_millis(500);

    fn writer(topics: &str, per_scene: bool, now: Instant) -> Writer {
        let options = Options {
            writer: WriterOptions::default(),
            per_scene,
        };
        Writer::new(parse_topics(topics).unwrap(), options, FLUSH, now)
    }

    fn message<R>(topic: usize, m: &impl serde::Serialize) -> Command<R> {
        Command::Message {
            topic,
            log_time: 1,
            data: bag::to_cdr(m).unwrap(),
        }
    }

    fn scene(id: &str, places: u32) -> DemoScene {
        DemoScene {
            scene_id: id.into(),
            topics: vec!["/demo/place".into()],
            counts: vec![places],
            ..Default::default()
        }
    }

    fn statuses<R>(effects: &[Effect<R>]) -> Vec<&RecorderStatus> {
        effects
            .iter()
            .filter_map(|e| match e {
                Effect::Status(s) => Some(s),
                _ => None,
            })
            .collect()
    }

    fn logged<R>(effects: &[Effect<R>]) -> Vec<&Note> {
        effects
            .iter()
            .filter_map(|e| match e {
                Effect::Log(n) => Some(n),
                _ => None,
            })
            .collect()
    }

    /// The answer among `effects`, with the caller it goes to.
    fn answer(effects: Vec<Effect<u32>>) -> (u32, Reply) {
        let mut answers = effects.into_iter().filter_map(|e| match e {
            Effect::Reply(to, reply) => Some((to, reply)),
            _ => None,
        });
        answers.next().expect("an answer")
    }

    fn started(effects: Vec<Effect<u32>>) -> (u32, StartRecordingResponse) {
        match answer(effects) {
            (to, Reply::Started(r)) => (to, r),
            other => panic!("expected a start answer, got {other:?}"),
        }
    }

    fn stopped(effects: Vec<Effect<u32>>) -> (u32, StopRecordingResponse) {
        match answer(effects) {
            (to, Reply::Stopped(r)) => (to, r),
            other => panic!("expected a stop answer, got {other:?}"),
        }
    }

    fn start(w: &mut Writer, out: &std::path::Path, now: Instant) -> Vec<Effect<u32>> {
        let output = out.display().to_string();
        w.handle(Command::Start { output, reply: 1 }, now)
    }

    /// A writer of `topics`, recording into a fresh scratch directory since the instant returned.
    fn recording(name: &str, topics: &str, per_scene: bool) -> (Writer, PathBuf, Instant) {
        let out = scratch(name);
        let t0 = Instant::now();
        let mut w = writer(topics, per_scene, t0);
        assert!(started(start(&mut w, &out, t0)).1.ok);
        (w, out, t0)
    }

    #[test]
    fn a_start_records_messages_until_a_stop_answers_with_the_counts() {
        let out = scratch("writer_start_stop");
        let t0 = Instant::now();
        let mut w = writer("/demo/place", false, t0);
        assert!(w
            .handle(message::<u32>(0, &DemoEvent::default()), t0)
            .is_empty());
        let effects = start(&mut w, &out, t0);
        assert_eq!(
            logged(&effects),
            [&Note::Info(format!("recording into {}", out.display()))]
        );
        assert_eq!(
            statuses(&effects).len(),
            1,
            "a start publishes the status at once"
        );
        let (to, answer) = started(effects);
        assert!(answer.ok && to == 1, "{answer:?}");
        assert_eq!(answer.bag, out.display().to_string());
        for _ in 0..3 {
            w.handle(message::<u32>(0, &DemoEvent::default()), t0);
        }
        assert_eq!(w.status().unwrap().written, 3);

        let effects = w.handle(Command::Stop { reply: 2 }, t0);
        let last = statuses(&effects)[0].clone();
        assert!(!last.recording);
        assert_eq!((last.received, last.written, last.dropped), (3, 3, 0));
        let (to, answer) = stopped(effects);
        assert_eq!(to, 2);
        assert!(
            answer.ok && answer.message == "wrote 1 bag(s)",
            "{answer:?}"
        );
        assert_eq!((answer.written, answer.dropped), (3, 0));
        assert_eq!(bag::messages(&out).unwrap().len(), 3);
        assert!(!w.is_recording());
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_second_start_is_refused_and_a_stop_without_a_recording_says_so() {
        let out = scratch("writer_refusals");
        let t0 = Instant::now();
        let mut w = writer("/demo/place", false, t0);
        let (_, answer) = stopped(w.handle(Command::Stop { reply: 1 }, t0));
        assert!(
            !answer.ok && answer.message == "not recording",
            "{answer:?}"
        );
        assert!(started(start(&mut w, &out, t0)).1.ok);
        let other = Command::Start {
            output: "elsewhere".into(),
            reply: 2,
        };
        let (to, answer) = started(w.handle(other, t0));
        assert_eq!(to, 2);
        assert!(
            !answer.ok && answer.message == "already recording",
            "{answer:?}"
        );
        assert_eq!(
            answer.bag,
            out.display().to_string(),
            "the bag being written"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_start_that_cannot_create_its_bag_answers_why() {
        let out = scratch("writer_blocked");
        std::fs::create_dir_all(out.parent().unwrap()).unwrap();
        std::fs::write(&out, "a file, not a directory").unwrap();
        let t0 = Instant::now();
        let mut w = writer("/demo/place", false, t0);
        let (_, answer) = started(start(&mut w, &out, t0));
        assert!(
            !answer.ok && answer.message.contains("cannot create"),
            "{answer:?}"
        );
        assert!(!w.is_recording());
        let _ = std::fs::remove_file(&out);
    }

    #[test]
    fn per_scene_each_scene_gets_its_bag_and_its_start_and_end_publish_the_status() {
        let (mut w, out, t0) = recording("writer_per_scene", "/demo/scene,/demo/place", true);
        let effects = w.handle(message::<u32>(0, &scene("p1_s1", 2)), t0);
        let status = statuses(&effects);
        assert_eq!(status.len(), 1, "a scene start is urgent");
        assert_eq!(
            (status[0].scene_id.as_str(), status[0].scene_expected),
            ("p1_s1", 2)
        );
        assert_eq!(status[0].bag, out.join("p1_s1").display().to_string());
        let effects = w.handle(message::<u32>(1, &DemoEvent::default()), t0);
        assert!(
            statuses(&effects).is_empty(),
            "a message within the scene is not"
        );
        let effects = w.handle(message::<u32>(1, &DemoEvent::default()), t0);
        assert_eq!(
            statuses(&effects)[0].scenes_complete,
            1,
            "the scene completed"
        );
        assert!(
            logged(&effects)
                .iter()
                .any(|n| n.text().starts_with("wrote ") && n.text().contains("p1_s1")),
            "{effects:?}"
        );
        assert!(
            out.join("p1_s1/metadata.yaml").exists(),
            "closed when complete"
        );
        w.handle(message::<u32>(0, &scene("p1_s2", 3)), t0);
        w.handle(message::<u32>(1, &DemoEvent::default()), t0);
        let effects = w.handle(Command::Stop { reply: 1 }, t0);
        assert!(logged(&effects).contains(&&Note::Warn(
            "scene p1_s2 ended with 1 of the 3 messages it announced".into()
        )));
        let last = statuses(&effects)[0];
        assert_eq!((last.scenes_complete, last.scenes_incomplete), (1, 1));
        assert_eq!(stopped(effects).1.message, "wrote 2 bag(s)");
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn the_status_goes_out_every_hundred_messages_and_every_200_ms() {
        let (mut w, out, t0) = recording("writer_status", "/demo/place", false);
        let published = |effects: Vec<Effect<u32>>| statuses(&effects).len();
        let mut count = 0;
        for _ in 0..STATUS_EVERY - 1 {
            count += published(w.handle(message(0, &DemoEvent::default()), t0));
        }
        assert_eq!(count, 0);
        assert_eq!(
            published(w.handle(message(0, &DemoEvent::default()), t0)),
            1
        );
        let early = t0 + STATUS_PERIOD - Duration::from_millis(1);
        assert_eq!(published(w.handle(Command::Tick, early)), 0);
        assert_eq!(published(w.handle(Command::Tick, t0 + STATUS_PERIOD)), 1);
        assert_eq!(published(w.handle(Command::Tick, t0 + STATUS_PERIOD)), 0);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn the_open_chunk_is_flushed_every_flush_period_and_not_before() {
        let (mut w, out, t0) = recording("writer_flush", "/demo/place", false);
        for _ in 0..5 {
            w.handle(message::<u32>(0, &DemoEvent::default()), t0);
        }
        let readable = || {
            let files = bag::reader::storage_files(&out).unwrap();
            bag::reader::read_file(&files[0]).unwrap().messages.len()
        };
        w.handle::<u32>(Command::Tick, t0 + FLUSH - Duration::from_millis(1));
        assert_eq!(readable(), 0, "still in the open chunk");
        w.handle::<u32>(Command::Tick, t0 + FLUSH);
        assert_eq!(
            readable(),
            5,
            "flushed: what a killed recorder leaves reads"
        );
        assert_eq!(w.wake_period(), STATUS_PERIOD);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_message_that_cannot_be_written_is_counted_as_dropped_and_logged() {
        let (mut w, out, t0) = recording("writer_dropped", "/demo/place", false);
        // A full disk, simulated: the directory vanishes under the writer, so its file cannot
        // be created.
        std::fs::remove_dir_all(&out).unwrap();
        let effects = w.handle(message::<u32>(0, &DemoEvent::default()), t0);
        assert!(
            logged(&effects)
                .iter()
                .any(|n| matches!(n, Note::Error(t) if t.starts_with("dropped 1 messages"))),
            "{effects:?}"
        );
        let status = w.status().unwrap();
        assert_eq!((status.received, status.written, status.dropped), (1, 0, 1));
        let notes = w.shutdown();
        assert_eq!(
            notes.last().map(Note::text),
            Some("closed 1 bag(s): 1 messages received, 0 written, 1 dropped")
        );
    }

    #[test]
    fn shutdown_closes_the_bag_and_sums_up() {
        assert!(
            writer("/demo/place", false, Instant::now())
                .shutdown()
                .is_empty(),
            "nothing open"
        );
        let (mut w, out, t0) = recording("writer_shutdown", "/demo/place", false);
        w.handle(message::<u32>(0, &DemoEvent::default()), t0);
        let notes = w.shutdown();
        assert_eq!(
            notes.last(),
            Some(&Note::Info(
                "closed 1 bag(s): 1 messages received, 1 written, 0 dropped".into()
            ))
        );
        assert!(out.join("metadata.yaml").exists());
        let _ = std::fs::remove_dir_all(&out);
    }
}
