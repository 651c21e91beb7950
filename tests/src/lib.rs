//! Harness for the cell's end-to-end tests: each test runs in a private network namespace (only
//! loopback, so no DDS traffic leaves the machine and tests do not hear each other), starts node
//! binaries as real processes, and talks to them over DDS like any ROS 2 peer would.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

pub mod customer;
pub mod secure;

use cell_runtime::CellNode;
use ros2_client::{Publisher, Subscription};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const INSIDE: &str = "PACKING_TEST_NETNS";

/// Runs the calling test in its own network namespace. Returns true inside it (go on with the
/// test); outside, it re-runs this one test there, asserts it passed, and returns false.
pub fn isolated(test_name: &str) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        cell_runtime::netns::bring_up_loopback()
            .expect("loopback comes up in the test's network namespace");
        return true;
    }
    let output = this_process_in_private_network()
        // An ignored test runs only when asked for (`--ignored`), so inside it runs anyway.
        .args([test_name, "--exact", "--include-ignored", "--nocapture"])
        .args(["--test-threads", "1"])
        .output()
        .expect("`unshare` (util-linux) runs each DDS test in a private network namespace");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success() && stdout.contains("1 passed"),
        "{test_name} failed in its network namespace ({}):\n{stdout}\n{stderr}",
        output.status
    );
    false
}

/// This executable again, in a new network namespace (as root a network namespace is enough;
/// others need a user namespace too).
fn this_process_in_private_network() -> Command {
    let flags = if unsafe { libc::geteuid() } == 0 {
        "-n"
    } else {
        "-rn"
    };
    let mut command = Command::new("unshare");
    command
        .arg(flags)
        .arg(std::env::current_exe().unwrap())
        .env(INSIDE, "1");
    command
}

/// For bench binaries: re-runs the whole process in a private network namespace (once), so the
/// rest of `main` runs there.
pub fn enter_private_network() {
    if std::env::var_os(INSIDE).is_some() {
        cell_runtime::netns::bring_up_loopback()
            .expect("loopback comes up in the network namespace");
        return;
    }
    let status = this_process_in_private_network()
        .args(std::env::args().skip(1))
        .status()
        .expect("`unshare` (util-linux) runs the bench in a private network namespace");
    std::process::exit(status.code().unwrap_or(1));
}

/// Median and 99th percentile, in microseconds.
pub fn percentiles_us(samples: &mut [Duration]) -> (f64, f64) {
    samples.sort();
    let at =
        |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize].as_secs_f64() * 1e6;
    (at(0.5), at(0.99))
}

/// The workspace root (where `target/`, `config/` and `.venv/` are).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Where the workspace's binaries are: beside this test's profile (tests live in
/// target/release/deps, bench binaries in target/release). Scripts get it as `PACKING_BIN`.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    let dir = if dir.ends_with("deps") {
        dir.parent().unwrap()
    } else {
        dir
    };
    dir.to_path_buf()
}

/// A binary of the workspace, built in the same profile as this test.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo build --release --workspace --bins` first (tests/run.sh does)",
        path.display()
    );
    path
}

/// A node binary running as a child process; its stderr is kept, and it is stopped on drop.
pub struct NodeProcess {
    pub name: String,
    child: Child,
    log: Arc<Mutex<Vec<String>>>,
}

impl NodeProcess {
    pub fn start(binary_name: &str, args: &[&str]) -> NodeProcess {
        let mut command = Command::new(binary(binary_name));
        command.args(args);
        Self::start_command(binary_name, command)
    }

    /// A node with ROS parameters (`key:=value`, given as `--ros-args -p ...`).
    pub fn with_params(binary_name: &str, params: &[&str]) -> NodeProcess {
        let mut args = vec!["--ros-args"];
        for param in params {
            args.extend(["-p", param]);
        }
        Self::start(binary_name, &args)
    }

    /// A node with parameters, once it has said it is ready.
    pub fn ready(binary_name: &str, params: &[&str]) -> NodeProcess {
        let node = Self::with_params(binary_name, params);
        assert!(
            node.wait_for_log("ready", Duration::from_secs(30)),
            "{binary_name} did not start"
        );
        node
    }

    /// Any command (e.g. the launch script), watched the same way.
    pub fn start_command(name: &str, mut command: Command) -> NodeProcess {
        let binary_name = name;
        let mut child = command
            .current_dir(workspace_root())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {binary_name}: {e}"));
        let log = Arc::new(Mutex::new(Vec::new()));
        let stderr = child.stderr.take().unwrap();
        let lines = log.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                lines.lock().unwrap().push(line);
            }
        });
        NodeProcess {
            name: binary_name.to_string(),
            child,
            log,
        }
    }

    /// Waits until the node logged a line containing `text`.
    pub fn wait_for_log(&self, text: &str, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if self.log_lines().iter().any(|l| l.contains(text)) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    pub fn log_lines(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    pub fn is_running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL: the crash case.
    pub fn kill_hard(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM, then waits for a clean exit; returns the exit code.
    pub fn stop(&mut self) -> Option<i32> {
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.kill_hard();
        None
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        if self.is_running() {
            self.stop();
        }
        if std::thread::panicking() {
            eprintln!(
                "--- log of {} ---\n{}",
                self.name,
                self.log_lines().join("\n")
            );
        }
    }
}

/// The planner, keeping its orders in `state_dir`, once ready.
pub fn start_planner(state_dir: &std::path::Path) -> NodeProcess {
    NodeProcess::ready("planner", &[&format!("state_dir:={}", state_dir.display())])
}

/// The arm simulation, keeping what it executed in `state_dir`, once ready.
pub fn start_arm(state_dir: &std::path::Path, params: &[&str]) -> NodeProcess {
    let state = format!("state_dir:={}", state_dir.display());
    let mut all = vec![state.as_str()];
    all.extend(params);
    NodeProcess::ready("arm_sim", &all)
}

/// The test's own ROS 2 node.
pub fn test_peer(name: &str) -> CellNode {
    CellNode::start_with_args(name, &[], Vec::<String>::new()).expect("test peer node starts")
}

/// Runs `work` for at most `timeout`: its output, or None.
pub use cell_runtime::call::within;

/// Waits until the publisher has matched a subscriber (DDS discovery done).
pub fn wait_for_subscriber<T: serde::Serialize>(
    peer: &CellNode,
    publisher: &Publisher<T>,
    timeout: Duration,
) {
    let matched = smol::block_on(cell_runtime::matched::subscriber(
        &peer.node, publisher, timeout,
    ));
    assert!(matched, "no subscriber matched within {timeout:?}");
}

/// Takes samples until `wanted` says yes (returns that sample) or `timeout` passes (None).
pub use cell_runtime::receive::receive_until;

/// Everything that arrives within `window`.
pub fn receive_all<T: serde::de::DeserializeOwned + 'static>(
    subscription: &Subscription<T>,
    window: Duration,
) -> Vec<T> {
    let mut all = Vec::new();
    let deadline = Instant::now() + window;
    while let Some(sample) = receive_until(
        subscription,
        deadline.saturating_duration_since(Instant::now()),
        |_| true,
    ) {
        all.push(sample);
    }
    all
}

/// The Python of the test venv (`tests/setup_python.sh` makes it), for peers no one here wrote.
pub fn python() -> PathBuf {
    let python = workspace_root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run tests/setup_python.sh (tests/run.sh does) to install cyclonedds, rosbags and mcap",
        python.display()
    );
    python
}

/// A real ROS 2 client: `tests/python/<script>` run by the Python of `.venv-ros`, which holds
/// rclpy (ROS 2 Jazzy wheels, Fast DDS) and `packing_msgs` built for it by rosidl
/// (`tests/setup_ros.sh` makes it). Its logs go to a scratch folder, not `~/.ros`.
pub fn rclpy(script: &str, args: &[&str]) -> Command {
    let python = workspace_root().join(".venv-ros/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run tests/setup_ros.sh (tests/run.sh does) to install rclpy",
        python.display()
    );
    let mut command = Command::new(python);
    command
        .arg(workspace_root().join("tests/python").join(script))
        .args(args)
        .env(
            "ROS_LOG_DIR",
            std::env::temp_dir().join("packing_rclpy_logs"),
        )
        .env_remove("RMW_IMPLEMENTATION");
    command
}

/// Calls a service and waits at most `timeout` for the answer.
pub fn call<Req, Resp>(
    client: &ros2_client::Client<Req, Resp>,
    request: Req,
    timeout: Duration,
) -> Option<Resp>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    within(timeout, client.async_call_service(request)).and_then(Result::ok)
}

/// Calls an idempotent service until it answers: a request sent before the server has matched
/// our writer (just started, or restarted) is lost, and sending it again is harmless.
pub fn call_until_answered<Req, Resp>(
    peer: &CellNode,
    client: &ros2_client::Client<Req, Resp>,
    request: Req,
    timeout: Duration,
) -> Option<Resp>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let retry_every = Duration::from_secs(2);
    cell_runtime::call::call_until_answered(client, &peer.node, &request, timeout, retry_every).ok()
}

/// Waits until a service server is matched.
pub fn wait_for_service<Req, Resp>(
    peer: &CellNode,
    client: &ros2_client::Client<Req, Resp>,
    timeout: Duration,
) where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let matched = smol::block_on(cell_runtime::matched::server(&peer.node, client, timeout));
    assert!(matched, "no service server matched within {timeout:?}");
}

/// Runs a command to the end, asserts it succeeded (showing its output if not), returns stdout.
pub fn run_ok(command: &mut Command) -> String {
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run {command:?}: {e}"));
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "{command:?} failed ({}):\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

/// The Cyclone DDS (Python) peer: publishes an order on `rt/orders`, prints what comes back.
pub fn cyclone_order(args: &[&str]) -> String {
    run_ok(
        Command::new(python())
            .arg(workspace_root().join("tests/python/cyclone_order.py"))
            .args(args),
    )
}
