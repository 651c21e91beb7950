//! The recorder node: subscribes to the `topics` parameter, serves `recorder/start` and
//! `recorder/stop`, publishes `recorder/status` for pacing. Everything received goes, through an
//! unbounded channel, to one thread that drives the [`Writer`] and carries out its effects.
//! SIGINT/SIGTERM close the bag properly; after SIGKILL, `packing bag repair` restores it.

use anyhow::{anyhow, Result};
use bag::{Compression, TopicSpec, WriterOptions};
use cell_runtime::logger::Logger;
use cell_runtime::params::check;
use cell_runtime::{info, qos, run_until_shutdown, service_mapping, warn, CellNode, ParamValue};
use futures::stream::{LocalBoxStream, StreamExt};
use futures::Future;
use packing_msgs::msg::RecorderStatus;
use packing_msgs::srv::{
    StartRecordingRequest, StartRecordingResponse, StopRecordingRequest, StopRecordingResponse,
};
use packing_msgs::topics;
use recorder::{Command, Effect, Note, Options, Reply, Writer};
use ros2_client::{Server, ServiceMapping};
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    cell_runtime::exit_code("recorder", run())
}

/// Where the writer's answer to a start or stop goes: the service handler waits on it.
type Answer = smol::channel::Sender<Reply>;

/// A subscription of any recordable type, as a stream of CDR bytes.
trait Source {
    fn bytes(&self) -> LocalBoxStream<'_, Result<Vec<u8>, String>>;
}

impl<T: packing_msgs::RosMessage + serde::Serialize + serde::de::DeserializeOwned> Source
    for ros2_client::Subscription<T>
{
    fn bytes(&self) -> LocalBoxStream<'_, Result<Vec<u8>, String>> {
        self.async_stream()
            .map(|r| match r {
                Ok((m, _)) => bag::to_cdr(&m).map_err(|e| e.to_string()),
                Err(e) => Err(format!("{e:?}")),
            })
            .boxed_local()
    }
}

fn subscribe(cell: &mut CellNode, spec: &TopicSpec) -> Result<Box<dyn Source>> {
    use packing_msgs::RosMessage;
    let q = qos::reliable(5000);
    macro_rules! by_type {
        ($($t:ty),*) => {
            $( if spec.type_name == <$t as RosMessage>::ros_name() {
                return Ok(Box::new(cell.subscription::<$t>(&spec.name, &q)?));
            } )*
        };
    }
    recorder::with_known_types!(by_type);
    Err(anyhow!(
        "{}: cannot subscribe to type {}",
        spec.name,
        spec.type_name
    ))
}

fn now_ns() -> u64 {
    packing_msgs::builtin_interfaces::Time::now()
        .as_nanos()
        .max(0) as u64
}

/// Checks parameter values, at start and when set through the parameter services: a bad one is
/// refused with the reason, never replaced by a default.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "topics" => recorder::parse_topics(check::text(value)?)
            .map(drop)
            .map_err(|e| e.to_string()),
        "output" => check::text(value).map(drop),
        "autostart" | "per_scene" => check::boolean(value).map(drop),
        "compression" => check::text(value)?
            .parse::<Compression>()
            .map(drop)
            .map_err(|e| e.to_string()),
        "chunk_size_kb" => check::integer(value, 1..=1_048_576).map(drop),
        "split_size_mb" => check::integer(value, 0..=1_048_576).map(drop),
        "split_duration_s" => check::number(value, 0.0..=31_536_000.0).map(drop),
        "flush_period_s" => check::number(value, 0.01..=3600.0).map(drop),
        "service_mapping" => check::one_of(value, &["enhanced", "cyclone"]).map(drop),
        _ => Err("is not a parameter of the recorder".into()),
    }
}

/// The recorder's parameters and their defaults.
fn parameters() -> Vec<(&'static str, ParamValue)> {
    vec![
        ("topics", ParamValue::String(recorder::default_topics())),
        ("output", ParamValue::String("bags/demos".into())),
        ("autostart", ParamValue::Boolean(true)),
        ("per_scene", ParamValue::Boolean(false)),
        ("compression", ParamValue::String("zstd".into())),
        ("chunk_size_kb", ParamValue::Integer(1024)),
        ("split_size_mb", ParamValue::Integer(0)),
        ("split_duration_s", ParamValue::Double(0.0)),
        ("flush_period_s", ParamValue::Double(0.5)),
        ("service_mapping", ParamValue::String("enhanced".into())),
    ]
}

/// What the parameters say, read once at start.
struct Settings {
    topics: Vec<TopicSpec>,
    options: Options,
    /// Where a recording goes when a start request names no other place.
    output: String,
    flush_period: Duration,
    mapping: ServiceMapping,
}

impl Settings {
    fn read(cell: &CellNode) -> Result<Settings> {
        let topics = recorder::parse_topics(&cell.param_str("topics"))?;
        let positive = |v: f64| (v > 0.0).then_some(v);
        let options = Options {
            writer: WriterOptions {
                compression: cell
                    .param_str("compression")
                    .parse::<Compression>()
                    .map_err(|e| anyhow!(e))?,
                chunk_size: cell.param_i64("chunk_size_kb").unwrap_or(1024).max(1) as u64 * 1024,
                split_size: positive(cell.param_i64("split_size_mb").unwrap_or(0) as f64)
                    .map(|mb| (mb * 1024.0 * 1024.0) as u64),
                split_duration: positive(cell.param_f64("split_duration_s").unwrap_or(0.0))
                    .map(|s| (s * 1e9) as u64),
            },
            per_scene: cell.param_bool("per_scene").unwrap_or(false),
        };
        let output = cell.param_str("output");
        let flush_period =
            Duration::from_secs_f64(cell.param_f64("flush_period_s").unwrap_or(0.5).max(0.01));
        let mapping = service_mapping(&cell.param_str("service_mapping"))?;
        Ok(Settings {
            topics,
            options,
            output,
            flush_period,
            mapping,
        })
    }
}

fn run() -> Result<()> {
    let mut cell = CellNode::start_validated("recorder", &parameters(), validate)?;
    let Settings {
        topics,
        options,
        output,
        flush_period,
        mapping,
    } = Settings::read(&cell)?;

    let sources: Vec<Box<dyn Source>> = topics
        .iter()
        .map(|t| subscribe(&mut cell, t))
        .collect::<Result<_>>()?;
    let start_server = cell.serve(topics::RECORDER_START, mapping)?;
    let stop_server = cell.serve(topics::RECORDER_STOP, mapping)?;
    let status_pub = cell.advertise(topics::RECORDER_STATUS)?;

    let (commands, inbox) = mpsc::channel::<Command<Answer>>();
    let (status_tx, status_rx) = smol::channel::unbounded::<RecorderStatus>();
    let (log_tx, log_rx) = smol::channel::unbounded::<Note>();
    let writer = Writer::new(topics.clone(), options, flush_period, Instant::now());
    let writer_thread = std::thread::Builder::new()
        .name("bag writer".into())
        .spawn(move || feed(writer, inbox, status_tx, log_tx))?;
    if cell.param_bool("autostart").unwrap_or(true) {
        autostart(&commands, &output)?;
    }
    let log = &cell.logger;
    info!(
        log,
        "ready: recording {} topics ({})",
        topics.len(),
        topic_names(&topics)
    );

    let inputs = forward_samples(&sources, &topics, &commands, log);
    let starts = serve_starts(&start_server, &output, &commands);
    let stops = serve_stops(&stop_server, &commands, log);
    let statuses = status_rx.for_each(|s| {
        let _ = status_pub.publish(s);
        futures::future::ready(())
    });
    let logs = log_rx.for_each(|note| {
        say(log, note);
        futures::future::ready(())
    });
    run_until_shutdown(async {
        futures::join!(inputs, starts, stops, statuses, logs);
    })?;
    log.info("shutting down: closing the bag");
    // Closing the channel stops the writer thread; it closes the recording and says how it went.
    drop(commands);
    for note in writer_thread.join().unwrap_or_default() {
        say(log, note);
    }
    Ok(())
}

/// Starts recording into `output` before serving anything (the `autostart` parameter): the
/// node does not run if it cannot.
fn autostart(commands: &mpsc::Sender<Command<Answer>>, output: &str) -> Result<()> {
    let start = |reply| Command::Start {
        output: output.to_owned(),
        reply,
    };
    match smol::block_on(ask(commands, start)) {
        Some(Reply::Started(answer)) if answer.ok => Ok(()),
        Some(Reply::Started(answer)) => Err(anyhow!("cannot start recording: {}", answer.message)),
        _ => Err(anyhow!("the writer thread died")),
    }
}

/// The recorded topics' names, for the log: `a, b, c`.
fn topic_names(topics: &[TopicSpec]) -> String {
    topics
        .iter()
        .map(|t| t.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Sends every sample of every recorded topic to the writer, stamped with when it came; a
/// malformed one is warned about.
fn forward_samples<'a>(
    sources: &'a [Box<dyn Source>],
    topics: &'a [TopicSpec],
    commands: &'a mpsc::Sender<Command<Answer>>,
    log: &'a Logger,
) -> impl Future<Output = ()> + 'a {
    futures::stream::select_all(
        sources
            .iter()
            .enumerate()
            .map(|(i, s)| s.bytes().map(move |r| (i, r)).boxed_local()),
    )
    .for_each(move |(topic, r)| {
        match r {
            Ok(data) => {
                let log_time = now_ns();
                commands
                    .send(Command::Message {
                        topic,
                        log_time,
                        data,
                    })
                    .ok();
            }
            Err(e) => warn!(log, "a malformed sample on {}: {e}", topics[topic].name),
        }
        futures::future::ready(())
    })
}

/// Serves `recorder/start`: the writer starts recording into the request's output, or into
/// `output` if it names none, and its answer is sent back.
fn serve_starts<'a>(
    server: &'a Server<StartRecordingRequest, StartRecordingResponse>,
    output: &'a str,
    commands: &'a mpsc::Sender<Command<Answer>>,
) -> impl Future<Output = ()> + 'a {
    server
        .receive_request_stream()
        .for_each(move |r| async move {
            if let Ok((id, request)) = r {
                let output = if request.output.is_empty() {
                    output.to_owned()
                } else {
                    request.output
                };
                let start = |reply| Command::Start { output, reply };
                if let Some(Reply::Started(answer)) = ask(commands, start).await {
                    let _ = server.async_send_response(id, answer).await;
                }
            }
        })
}

/// Serves `recorder/stop`: the writer closes the recording, and its answer is sent back.
fn serve_stops<'a>(
    server: &'a Server<StopRecordingRequest, StopRecordingResponse>,
    commands: &'a mpsc::Sender<Command<Answer>>,
    log: &'a Logger,
) -> impl Future<Output = ()> + 'a {
    server
        .receive_request_stream()
        .for_each(move |r| async move {
            if let Ok((id, request)) = r {
                if !request.reason.is_empty() {
                    info!(log, "stop requested: {}", request.reason);
                }
                let stop = |reply| Command::Stop { reply };
                if let Some(Reply::Stopped(answer)) = ask(commands, stop).await {
                    let _ = server.async_send_response(id, answer).await;
                }
            }
        })
}

/// Sends the writer a start or stop and waits for its answer (None if the writer thread died).
async fn ask(
    commands: &mpsc::Sender<Command<Answer>>,
    command: impl FnOnce(Answer) -> Command<Answer>,
) -> Option<Reply> {
    let (tx, rx) = smol::channel::bounded(1);
    commands.send(command(tx)).ok()?;
    rx.recv().await.ok()
}

/// The writer thread: feeds the writer what comes (a tick when nothing has for its wake period)
/// and carries out its effects; when the channel closes, closes the recording and returns the
/// last notes.
fn feed(
    mut writer: Writer,
    inbox: mpsc::Receiver<Command<Answer>>,
    statuses: smol::channel::Sender<RecorderStatus>,
    logs: smol::channel::Sender<Note>,
) -> Vec<Note> {
    loop {
        let command = match inbox.recv_timeout(writer.wake_period()) {
            Ok(command) => command,
            Err(mpsc::RecvTimeoutError::Timeout) => Command::Tick,
            Err(mpsc::RecvTimeoutError::Disconnected) => return writer.shutdown(),
        };
        for effect in writer.handle(command, Instant::now()) {
            match effect {
                Effect::Status(s) => {
                    let _ = statuses.try_send(s);
                }
                Effect::Log(note) => {
                    let _ = logs.try_send(note);
                }
                Effect::Reply(to, reply) => {
                    let _ = to.try_send(reply);
                }
            }
        }
    }
}

fn say(log: &Logger, note: Note) {
    match note {
        Note::Info(text) => log.info(&text),
        Note::Warn(text) => log.warn(&text),
        Note::Error(text) => log.error(&text),
    }
}
