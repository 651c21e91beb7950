//! The VR stream simulator node: replays BoxED scenes on `/vr/*` and `/demo/*` (the `schedule`
//! module), at real time, N times faster, or as fast as possible with `/clock`, as the `pacer`
//! module's [`Pacer`] says. With `wait_for_recorder`, it follows `recorder/status` so the pacer
//! can keep a bounded window of messages in flight and have each scene acknowledged whole before
//! the next: nothing is lost to DDS history limits under bursts.

use anyhow::{anyhow, Context as _, Result};
use boxed::dataset::{load_scene, LoadOptions};
use cell_runtime::matched::subscriber;
use cell_runtime::params::check;
use cell_runtime::{error, info, run_until_shutdown, warn, CellNode, ParamValue};
use futures::StreamExt;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::PoseStamped;
use packing_msgs::msg::{DemoEvent, DemoScene, RecorderStatus};
use packing_msgs::rosgraph_msgs::Clock;
use packing_msgs::std_msgs::Bool;
use packing_msgs::topics;
use ros2_client::Publisher;
use std::cell::RefCell;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use vr_streams::pacer::{Pace, Paced, Pacer, Publish, SceneDone, Window};
use vr_streams::schedule::{self, Item};

fn main() -> ExitCode {
    cell_runtime::exit_code("vr_sim", run())
}

struct Outputs {
    headset: Publisher<PoseStamped>,
    controller: Publisher<PoseStamped>,
    grip: Publisher<Bool>,
    scene: Publisher<DemoScene>,
    pick: Publisher<DemoEvent>,
    place: Publisher<DemoEvent>,
    clock: Publisher<Clock>,
}

struct Settings {
    pace: Pace,
    clock: bool,
    wait_for_recorder: bool,
    window: u64,
    gap_ns: u64,
    timeout: Duration,
}

/// Checks parameter values, at start and when set through the parameter services: a bad one is
/// refused with the reason, never replaced by a default.
fn validate(name: &str, value: &ParamValue) -> Result<(), String> {
    match name {
        "dataset" | "scenes" => check::text(value).map(drop),
        "rate" => {
            let text = match value {
                ParamValue::String(s) => s.clone(),
                ParamValue::Integer(i) => i.to_string(),
                ParamValue::Double(d) => d.to_string(),
                _ => return Err("must be a speed factor or `max`".into()),
            };
            text.parse::<Pace>().map(drop)
        }
        "clock" | "wait_for_recorder" | "wait_for_subscribers" => check::boolean(value).map(drop),
        "window" => check::integer(value, 1..=1_000_000).map(drop),
        "scene_gap" => check::number(value, 0.0..=3600.0).map(drop),
        "timeout" => check::number(value, 0.1..=86_400.0).map(drop),
        _ => Err("is not a parameter of vr_sim".into()),
    }
}

fn run() -> Result<()> {
    let mut cell = CellNode::start_validated(
        "vr_sim",
        &[
            ("dataset", ParamValue::String(String::new())),
            ("scenes", ParamValue::String(String::new())),
            ("rate", ParamValue::String("1".into())),
            ("clock", ParamValue::Boolean(true)),
            ("wait_for_recorder", ParamValue::Boolean(false)),
            ("window", ParamValue::Integer(1000)),
            ("wait_for_subscribers", ParamValue::Boolean(false)),
            ("scene_gap", ParamValue::Double(1.0)),
            ("timeout", ParamValue::Double(30.0)),
        ],
        validate,
    )?;
    let dataset = match cell.param_str("dataset") {
        d if !d.is_empty() => PathBuf::from(d),
        _ => boxed::dataset::default_dir().ok_or_else(|| {
            anyhow!(
                "no dataset: set the `dataset` parameter or BOXED_DATASET \
                 (looked for shared/boxed/Dataset here and in the folders above)"
            )
        })?,
    };
    let mut names: Vec<String> = cell
        .param_str("scenes")
        .split([',', ' '])
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    names.extend(cell.args.iter().cloned());
    let settings = Settings {
        pace: cell
            .param_str("rate")
            .parse()
            .map_err(|e: String| anyhow!(e))?,
        clock: cell.param_bool("clock").unwrap_or(true),
        wait_for_recorder: cell.param_bool("wait_for_recorder").unwrap_or(false),
        window: cell.param_i64("window").unwrap_or(1000).max(1) as u64,
        gap_ns: (cell.param_f64("scene_gap").unwrap_or(1.0).max(0.0) * 1e9) as u64,
        timeout: Duration::from_secs_f64(cell.param_f64("timeout").unwrap_or(30.0).max(0.1)),
    };
    let wait_for_subscribers = cell.param_bool("wait_for_subscribers").unwrap_or(false);
    let dirs = schedule::scene_dirs(&dataset, &names)
        .with_context(|| format!("cannot list scenes in {}", dataset.display()))?;

    let outputs = Outputs {
        headset: cell.advertise(topics::VR_HEADSET)?,
        controller: cell.advertise(topics::VR_CONTROLLER)?,
        grip: cell.advertise(topics::VR_GRIP)?,
        scene: cell.advertise(topics::DEMO_SCENE)?,
        pick: cell.advertise(topics::DEMO_PICK)?,
        place: cell.advertise(topics::DEMO_PLACE)?,
        clock: cell.advertise(topics::CLOCK)?,
    };
    let status_sub = cell.subscribe(topics::RECORDER_STATUS)?;
    let status: RefCell<Option<RecorderStatus>> = RefCell::new(None);
    let log = &cell.logger;
    info!(
        log,
        "ready: {} scenes from {}, rate {:?}",
        dirs.len(),
        dataset.display(),
        settings.pace
    );

    let follow = status_sub.async_stream().for_each(|s| {
        if let Ok((s, _)) = s {
            *status.borrow_mut() = Some(s);
        }
        futures::future::ready(())
    });
    let work = async {
        if wait_for_subscribers || settings.wait_for_recorder {
            // One deadline for all six streams.
            let deadline = Instant::now() + settings.timeout;
            let left = || deadline.saturating_duration_since(Instant::now());
            let node = &cell.node;
            let matched = subscriber(node, &outputs.scene, left()).await
                && subscriber(node, &outputs.place, left()).await
                && subscriber(node, &outputs.pick, left()).await
                && subscriber(node, &outputs.grip, left()).await
                && subscriber(node, &outputs.controller, left()).await
                && subscriber(node, &outputs.headset, left()).await;
            if !matched {
                log.warn("no subscriber on every stream yet; replaying anyway");
            }
        }
        if settings.wait_for_recorder
            && !wait_until(settings.timeout, || {
                status.borrow().as_ref().is_some_and(|s| s.recording)
            })
            .await
        {
            log.warn("the recorder is not recording; replaying anyway");
        }
        replay_all(&dirs, &outputs, &settings, &status, log).await
    };
    let result = run_until_shutdown(async {
        futures::pin_mut!(work);
        futures::pin_mut!(follow);
        match futures::future::select(work, follow).await {
            futures::future::Either::Left((r, _)) => r,
            futures::future::Either::Right(_) => Err(anyhow!("recorder status stream ended")),
        }
    })?;
    match result {
        None => log.info("interrupted"),
        Some(r) => r?,
    }
    Ok(())
}

async fn replay_all(
    dirs: &[PathBuf],
    out: &Outputs,
    settings: &Settings,
    status: &RefCell<Option<RecorderStatus>>,
    log: &cell_runtime::logger::Logger,
) -> Result<()> {
    let started = Instant::now();
    let window = settings.wait_for_recorder.then_some(Window {
        size: settings.window,
        timeout: settings.timeout,
    });
    let now_ns = || Time::now().as_nanos();
    let mut pacer = Pacer::new(
        settings.pace,
        settings.clock,
        window,
        settings.gap_ns,
        now_ns(),
    );
    let (mut replayed, mut skipped, mut total) = (0usize, 0usize, 0u64);
    for dir in dirs {
        let name = dir
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let scene = match load_scene(dir, LoadOptions { trajectories: true }) {
            Ok(s) => s,
            Err(e) => {
                warn!(log, "skipping scene {name}: {e}");
                skipped += 1;
                continue;
            }
        };
        let replay = schedule::replay(&scene, pacer.begin_scene(now_ns()));
        let id = replay.scene.scene_id.clone();
        let acknowledged = || {
            status
                .borrow()
                .as_ref()
                .filter(|s| s.scene_id == id)
                .map_or(0, |s| s.scene_received as u64)
        };
        pacer.announced(Instant::now());
        publish(&out.scene, replay.scene.clone(), log);
        for item in replay.items {
            let Publish { clock, gave_up } =
                when_ready(|now| pacer.next(item.t, now, acknowledged())).await;
            if let Some(b) = gave_up {
                warn!(
                    log,
                    "{id}: the recorder acknowledged {} of {} messages for {:?}; \
                     no longer pacing on it",
                    b.acknowledged,
                    b.sent,
                    settings.timeout
                );
            }
            if let Some(clock) = clock {
                publish(&out.clock, Clock { clock }, log);
            }
            match item.item {
                Item::Headset(m) => publish(&out.headset, m, log),
                Item::Controller(m) => publish(&out.controller, m, log),
                Item::Grip(m) => publish(&out.grip, m, log),
                Item::Pick(m) => publish(&out.pick, m, log),
                Item::Place(m) => publish(&out.place, m, log),
            }
        }
        let SceneDone { next, short } =
            when_ready(|now| pacer.end_scene(replay.duration, now, acknowledged())).await;
        if let Some(b) = short {
            warn!(
                log,
                "{id}: the recorder has {} of {} messages after {:?}",
                b.acknowledged,
                b.sent,
                settings.timeout
            );
        }
        let sent = pacer.sent() + 1;
        total += sent;
        replayed += 1;
        info!(log, "replayed {id}: {sent} messages");
        sleep_until(next).await;
    }
    info!(
        log,
        "done: {replayed} scenes replayed, {skipped} skipped, {total} messages in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    if replayed == 0 {
        return Err(anyhow!("no scene could be replayed"));
    }
    Ok(())
}

/// Asks `pacer` (given the time) until it is ready, sleeping until the instant it names.
async fn when_ready<T>(mut pacer: impl FnMut(Instant) -> Paced<T>) -> T {
    loop {
        match pacer(Instant::now()) {
            Paced::WaitUntil(at) => sleep_until(at).await,
            Paced::Ready(ready) => return ready,
        }
    }
}

async fn sleep_until(at: Instant) {
    if at > Instant::now() {
        smol::Timer::at(at).await;
    }
}

fn publish<T: serde::Serialize + std::fmt::Debug>(
    publisher: &Publisher<T>,
    m: T,
    log: &cell_runtime::logger::Logger,
) {
    if let Err(e) = publisher.publish(m) {
        error!(log, "could not publish: {e:?}");
    }
}

async fn wait_until(timeout: Duration, condition: impl Fn() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while !condition() {
        if Instant::now() >= deadline {
            return false;
        }
        smol::Timer::after(Duration::from_micros(500)).await;
    }
    true
}
