//! The recorder node: subscribes to the `topics` parameter, writes rosbag2 (MCAP) bags on a
//! writer thread, `recorder/start` and `recorder/stop` services, `recorder/status` for pacing.
//! SIGINT/SIGTERM close the bag properly; after SIGKILL, `packing bag repair` restores it.

use anyhow::{anyhow, Result};
use bag::{Compression, TopicSpec, WriterOptions};
use cell_runtime::{qos, run_until_shutdown, service_mapping, CellNode, ParamValue};
use futures::stream::{LocalBoxStream, StreamExt};
use packing_msgs::msg::RecorderStatus;
use packing_msgs::srv::{StartRecordingResponse, StopRecordingResponse};
use packing_msgs::topics;
use recorder::{Options, Recording};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("[recorder] ERROR {e:#}");
            ExitCode::FAILURE
        }
    }
}

enum Command {
    Message(usize, u64, Vec<u8>),
    Start(String, smol::channel::Sender<StartRecordingResponse>),
    Stop(smol::channel::Sender<StopRecordingResponse>),
    Shutdown,
}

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

fn run() -> Result<()> {
    let mut cell = CellNode::start(
        "recorder",
        &[
            (
                "topics",
                ParamValue::String(recorder::DEFAULT_TOPICS.into()),
            ),
            ("output", ParamValue::String("bags/demos".into())),
            ("autostart", ParamValue::Boolean(true)),
            ("per_scene", ParamValue::Boolean(false)),
            ("compression", ParamValue::String("zstd".into())),
            ("chunk_size_kb", ParamValue::Integer(1024)),
            ("split_size_mb", ParamValue::Integer(0)),
            ("split_duration_s", ParamValue::Double(0.0)),
            ("flush_period_s", ParamValue::Double(0.5)),
            ("service_mapping", ParamValue::String("enhanced".into())),
        ],
    )?;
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

    let sources: Vec<Box<dyn Source>> = topics
        .iter()
        .map(|t| subscribe(&mut cell, t))
        .collect::<Result<_>>()?;
    let start_server = cell.serve(topics::RECORDER_START, mapping)?;
    let stop_server = cell.serve(topics::RECORDER_STOP, mapping)?;
    let status_pub = cell.advertise(topics::RECORDER_STATUS)?;

    let (commands, inbox) = mpsc::channel::<Command>();
    let (status_tx, status_rx) = smol::channel::unbounded::<RecorderStatus>();
    let (log_tx, log_rx) = smol::channel::unbounded::<String>();
    let writer_topics = topics.clone();
    let writer = std::thread::Builder::new()
        .name("bag writer".into())
        .spawn(move || {
            writer_loop(
                writer_topics,
                options,
                inbox,
                status_tx,
                log_tx,
                flush_period,
            )
        })?;
    if cell.param_bool("autostart").unwrap_or(true) {
        let (tx, rx) = smol::channel::bounded(1);
        commands.send(Command::Start(output.clone(), tx)).ok();
        let reply = smol::block_on(rx.recv()).map_err(|_| anyhow!("the writer thread died"))?;
        if !reply.ok {
            return Err(anyhow!("cannot start recording: {}", reply.message));
        }
    }
    let log = &cell.logger;
    log.info(&format!(
        "ready: recording {} topics ({})",
        topics.len(),
        topics
            .iter()
            .map(|t| t.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));

    let inputs = futures::stream::select_all(
        sources
            .iter()
            .enumerate()
            .map(|(i, s)| s.bytes().map(move |r| (i, r)).boxed_local()),
    )
    .for_each(|(i, r)| {
        match r {
            Ok(bytes) => {
                commands.send(Command::Message(i, now_ns(), bytes)).ok();
            }
            Err(e) => log.warn(&format!("a malformed sample on {}: {e}", topics[i].name)),
        }
        futures::future::ready(())
    });
    let starts = start_server.receive_request_stream().for_each(|r| async {
        if let Ok((id, request)) = r {
            let (tx, rx) = smol::channel::bounded(1);
            let dir = if request.output.is_empty() {
                output.clone()
            } else {
                request.output
            };
            commands.send(Command::Start(dir, tx)).ok();
            if let Ok(reply) = rx.recv().await {
                let _ = start_server.async_send_response(id, reply).await;
            }
        }
    });
    let stops = stop_server.receive_request_stream().for_each(|r| async {
        if let Ok((id, request)) = r {
            if !request.reason.is_empty() {
                log.info(&format!("stop requested: {}", request.reason));
            }
            let (tx, rx) = smol::channel::bounded(1);
            commands.send(Command::Stop(tx)).ok();
            if let Ok(reply) = rx.recv().await {
                let _ = stop_server.async_send_response(id, reply).await;
            }
        }
    });
    let statuses = status_rx.for_each(|s| {
        let _ = status_pub.publish(s);
        futures::future::ready(())
    });
    let logs = log_rx.for_each(|line| {
        match line.split_once(' ') {
            Some(("ERROR", rest)) => log.error(rest),
            Some(("WARN", rest)) => log.warn(rest),
            _ => log.info(&line),
        }
        futures::future::ready(())
    });
    run_until_shutdown(async {
        futures::join!(inputs, starts, stops, statuses, logs);
    })?;
    log.info("shutting down: closing the bag");
    commands.send(Command::Shutdown).ok();
    let _ = writer.join();
    Ok(())
}

fn writer_loop(
    topics: Vec<TopicSpec>,
    options: Options,
    inbox: mpsc::Receiver<Command>,
    status: smol::channel::Sender<RecorderStatus>,
    log: smol::channel::Sender<String>,
    flush_period: Duration,
) {
    let mut recording: Option<Recording> = None;
    let mut last_flush = Instant::now();
    let mut last_status = Instant::now();
    let mut since_status = 0u32;
    let say = |r: &mut Recording| {
        for note in r.notes.drain(..) {
            let _ = log.try_send(note);
        }
    };
    loop {
        let command = match inbox.recv_timeout(flush_period.min(Duration::from_millis(200))) {
            Ok(c) => Some(c),
            Err(mpsc::RecvTimeoutError::Timeout) => None,
            Err(mpsc::RecvTimeoutError::Disconnected) => Some(Command::Shutdown),
        };
        let mut urgent = false;
        match command {
            Some(Command::Message(i, t, bytes)) => {
                if let Some(r) = &mut recording {
                    urgent = r.message(i, t, &bytes);
                    since_status += 1;
                }
            }
            Some(Command::Start(dir, reply)) => {
                let response = if recording.is_some() {
                    StartRecordingResponse {
                        ok: false,
                        message: "already recording".into(),
                        bag: recording.as_ref().unwrap().output().display().to_string(),
                    }
                } else {
                    match Recording::start(topics.clone(), &PathBuf::from(&dir), options.clone()) {
                        Ok(r) => {
                            recording = Some(r);
                            urgent = true;
                            StartRecordingResponse {
                                ok: true,
                                message: format!("recording into {dir}"),
                                bag: dir.clone(),
                            }
                        }
                        Err(e) => StartRecordingResponse {
                            ok: false,
                            message: format!("{e:#}"),
                            bag: dir.clone(),
                        },
                    }
                };
                let _ = log.try_send(response.message.clone());
                let _ = reply.try_send(response);
            }
            Some(Command::Stop(reply)) => {
                let response = match recording.take() {
                    None => StopRecordingResponse {
                        ok: false,
                        message: "not recording".into(),
                        ..Default::default()
                    },
                    Some(r) => {
                        let (bags, notes, s) = r.stop();
                        for note in notes {
                            let _ = log.try_send(note);
                        }
                        let _ = status.try_send(s.clone());
                        StopRecordingResponse {
                            ok: true,
                            message: format!("wrote {} bag(s)", bags.len()),
                            written: s.written,
                            dropped: s.dropped,
                        }
                    }
                };
                let _ = reply.try_send(response);
            }
            Some(Command::Shutdown) => {
                if let Some(r) = recording.take() {
                    let (bags, notes, s) = r.stop();
                    for note in notes {
                        eprintln!("[recorder] {note}");
                    }
                    eprintln!(
                        "[recorder] INFO closed {} bag(s): {} messages received, {} written, {} dropped",
                        bags.len(),
                        s.received,
                        s.written,
                        s.dropped
                    );
                }
                return;
            }
            None => {}
        }
        if let Some(r) = &mut recording {
            if last_flush.elapsed() >= flush_period {
                r.flush();
                last_flush = Instant::now();
            }
            if urgent || since_status >= 100 || last_status.elapsed() >= Duration::from_millis(200)
            {
                let _ = status.try_send(r.status());
                last_status = Instant::now();
                since_status = 0;
            }
            say(r);
        }
    }
}
