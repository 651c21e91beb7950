//! Packing an order through the launched cell: `launch_scripts/cell.sh` starts the nodes (intake,
//! planner, placer, arm_sim) as a user starts them, the order goes to `/orders` over DDS, and
//! what comes back on `/order_status` and `/placements` is the outcome. The bench runs this in a
//! private network namespace of its own ([`enter_private_network`]), so no other DDS traffic is
//! heard.

use cell_runtime::receive::receive_until;
use cell_runtime::CellNode;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::msg::{Order, OrderStatus, PlacementResult};
use packing_msgs::topics::{self, Qos};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const INSIDE: &str = "PACKING_BENCH_NETNS";
/// How long the nodes may take to say they are ready, and discovery to match.
const START: Duration = Duration::from_secs(60);
/// An order's whole execution at most.
const EXECUTION: Duration = Duration::from_secs(900);
/// After the order's end, how long without a new placement message ends its corrections.
const SETTLE: Duration = Duration::from_secs(1);

/// Re-runs this process in a private network namespace (once): the rest of `main` runs there.
pub fn enter_private_network() -> anyhow::Result<()> {
    if std::env::var_os(INSIDE).is_some() {
        cell_runtime::netns::bring_up_loopback()?;
        return Ok(());
    }
    // As root a network namespace is enough; others need a user namespace too.
    let flags = if unsafe { libc::geteuid() } == 0 {
        "-n"
    } else {
        "-rn"
    };
    let status = Command::new("unshare")
        .arg(flags)
        .arg(std::env::current_exe()?)
        .args(std::env::args().skip(1))
        .env(INSIDE, "1")
        .status()
        .map_err(|e| anyhow::anyhow!("`unshare` (util-linux) runs the cell bench: {e}"))?;
    std::process::exit(status.code().unwrap_or(1));
}

/// How an order packed through the cell ended.
#[derive(Debug, Clone)]
pub struct CellOutcome {
    pub end: OrderStatus,
    /// The last placement message of each index, in packing order.
    pub placements: Vec<PlacementResult>,
    /// What the placer said of its answer times (known once the cell has stopped).
    pub placer: Option<PlacerTimes>,
}

/// The cell as `cell.sh` starts it with `args`, running until dropped.
pub struct LaunchedCell {
    child: Child,
    log: Arc<Mutex<Vec<String>>>,
    /// The nodes' home: their state (the planner's orders, arm_sim's execution log) is this
    /// run's alone, so an order id packed before is packed again.
    _home: tempfile::TempDir,
}

impl LaunchedCell {
    /// Starts `cell.sh args` with the binaries beside this one and a home of its own, and waits
    /// until the four nodes that pack said they are ready.
    pub fn start(args: &[String]) -> anyhow::Result<LaunchedCell> {
        let root = workspace_root();
        let home = tempfile::tempdir()?;
        let bin = std::env::current_exe()?
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut child = Command::new(root.join("launch_scripts/cell.sh"))
            .args(args)
            .current_dir(&root)
            .env("PACKING_BIN", bin)
            .env("HOME", home.path())
            .env("PACKING_SKIP", "viz cell_description")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()?;
        let log = Arc::new(Mutex::new(Vec::new()));
        if let Some(stderr) = child.stderr.take() {
            let lines = log.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                    lock(&lines).push(line);
                }
            });
        }
        let cell = LaunchedCell {
            child,
            log,
            _home: home,
        };
        for node in ["intake", "planner", "placer", "arm_sim"] {
            if !cell.wait_for_log(&format!("{node} | INFO ready"), START) {
                anyhow::bail!("{node} did not start:\n{}", cell.log().join("\n"));
            }
        }
        Ok(cell)
    }

    fn wait_for_log(&self, text: &str, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if lock(&self.log).iter().any(|l| l.contains(text)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    pub fn log(&self) -> Vec<String> {
        lock(&self.log).clone()
    }
}

impl LaunchedCell {
    /// Stops the cell (every node on SIGTERM; `cell.sh` kills one that does not stop) and
    /// returns its whole log, the nodes' last words included.
    pub fn stop(mut self) -> Vec<String> {
        self.terminate();
        // The log's reader ends with the script's stderr.
        std::thread::sleep(Duration::from_millis(100));
        self.log()
    }

    fn terminate(&mut self) {
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let _ = self.child.wait();
    }
}

impl Drop for LaunchedCell {
    fn drop(&mut self) {
        self.terminate();
    }
}

/// What the placer node said of its answer times when it stopped
/// (`place_service::Latencies::summary`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlacerTimes {
    pub answers: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
    pub over_1s: usize,
    pub deadline: usize,
}

impl PlacerTimes {
    /// From the placer's last line in a cell's log, if it said it.
    pub fn from_log(log: &[String]) -> Option<PlacerTimes> {
        let line = log
            .iter()
            .rev()
            .find(|l| l.starts_with("placer |") && l.contains("answered "))?;
        let after = |key: &str| -> Option<f64> {
            let rest = &line[line.find(key)? + key.len()..];
            let end = rest
                .find(|c: char| !c.is_ascii_digit() && c != '.')
                .unwrap_or(rest.len());
            rest[..end].parse().ok()
        };
        Some(PlacerTimes {
            answers: after("answered ")? as usize,
            p50_ms: after("p50 ")?,
            p99_ms: after("p99 ")?,
            max_ms: after("max ")?,
            over_1s: after("over 1 s: ")? as usize,
            deadline: after("DEADLINE: ")? as usize,
        })
    }
}

fn lock<U>(m: &Mutex<U>) -> std::sync::MutexGuard<'_, U> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The workspace root (where `launch_scripts/` is).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Sends order `id` of `items` to the running cell and waits for its end and placements.
pub fn pack(cell: &LaunchedCell, id: &str, items: &[String]) -> anyhow::Result<CellOutcome> {
    let mut peer = CellNode::start_with_args("arm_bench", &[], Vec::<String>::new())?;
    let orders = peer.advertise(topics::ORDERS.with_qos(Qos::Reliable(10)))?;
    let statuses = peer.subscribe(topics::ORDER_STATUS)?;
    let placements = peer.subscribe(topics::PLACEMENTS.with_qos(Qos::Reliable(500)))?;
    if !smol::block_on(cell_runtime::matched::subscriber(
        &peer.node, &orders, START,
    )) {
        anyhow::bail!("intake did not match /orders");
    }
    orders
        .publish(Order {
            layout: Default::default(),
            stamp: Time::now(),
            order_id: id.into(),
            items: items.to_vec(),
        })
        .map_err(|e| anyhow::anyhow!("cannot send the order: {e:?}"))?;
    let end = receive_until(&statuses, EXECUTION, |s| {
        s.order_id == id && OrderStatus::is_final(s.state)
    })
    .ok_or_else(|| anyhow::anyhow!("{id} did not end:\n{}", cell.log().join("\n")))?;
    let mut placed = Vec::new();
    while let Some(p) = receive_until(&placements, SETTLE, |p| p.order_id == id) {
        p.replace_in(&mut placed);
    }
    Ok(CellOutcome {
        end,
        placements: placed,
        placer: None,
    })
}

impl CellOutcome {
    /// The outcome with what the placer said when `log`'s cell stopped.
    pub fn with_placer_times(self, log: &[String]) -> CellOutcome {
        CellOutcome {
            placer: PlacerTimes::from_log(log),
            ..self
        }
    }

    /// The objects that ended in the box, sorted by name.
    pub fn in_box(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .placements
            .iter()
            .filter(|p| p.in_box)
            .map(|p| p.object.clone())
            .collect();
        names.sort();
        names
    }

    /// Each fragile object loaded beyond its limit, once, with its highest peak and its limit (N).
    pub fn overloads(&self) -> Vec<(String, f64, f64)> {
        let mut over: Vec<(String, f64, f64)> = Vec::new();
        for p in &self.placements {
            let loads = p.fragile_below.iter().zip(&p.peak_load).zip(&p.load_limit);
            for ((below, &peak), &limit) in loads.filter(|((_, peak), limit)| peak > limit) {
                match over.iter_mut().find(|(name, _, _)| name == below) {
                    Some(o) => o.1 = o.1.max(peak),
                    None => over.push((below.clone(), peak, limit)),
                }
            }
        }
        over
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_placers_last_line_gives_its_answer_times() {
        let log = [
            "placer | INFO ready: shapes primitives".to_string(),
            "placer | INFO shutting down; answered 23 requests: p50 120 ms, p99 950 ms, max 980 ms; over 1 s: 0; DEADLINE: 0".to_string(),
            "cell: a node exited; stopping the cell".to_string(),
        ];
        let times = PlacerTimes::from_log(&log).unwrap();
        let want = PlacerTimes {
            answers: 23,
            p50_ms: 120.0,
            p99_ms: 950.0,
            max_ms: 980.0,
            over_1s: 0,
            deadline: 0,
        };
        assert_eq!(times, want);
        assert_eq!(PlacerTimes::from_log(&log[..1]), None);
    }
}
