//! The secure cell (DDS Security, SROS2 enclaves): each node in its own enclave of a keystore
//! that `packing keystore` made, talking only to participants whose identity the keystore's CA
//! signed, each allowed only what `config/security/policy.xml` says.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::secure::{client_peer, in_keystore, make_keystore, peer_in_enclave, secure_node};
use cell_tests::*;
use packing_msgs::msg::OrderStatus;
use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// `packing order ...` (stdout, and whether it ended DONE).
fn packing_order(keystore: Option<&Path>, env: &[(&str, &str)], args: &[&str]) -> (String, bool) {
    let mut command = Command::new(binary("packing"));
    command.arg("order").args(args);
    if let Some(keystore) = keystore {
        in_keystore(&mut command, keystore);
    }
    command.envs(env.iter().copied());
    let output = command.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (text, output.status.success())
}

/// `packing order` for one apple that must not be heard: no DONE, not even ACCEPTED. Its output.
fn refused_order(keystore: Option<&Path>, env: &[(&str, &str)], id: &str, who: &str) -> String {
    let (output, done) = packing_order(keystore, env, &["--id", id, "--timeout", "8", "apple"]);
    assert!(
        !done && !output.contains("ACCEPTED"),
        "{who} was heard:\n{output}"
    );
    output
}

/// Every order id the cell announced a status for, as a secure client hears them (latched).
fn announced_orders(keystore: &Path) -> Vec<String> {
    let mut peer = client_peer(keystore, "packing_cli_test");
    let statuses = peer.subscribe(packing_msgs::topics::ORDER_STATUS).unwrap();
    receive_all(&statuses, Duration::from_secs(3))
        .into_iter()
        .map(|s: OrderStatus| s.order_id)
        .collect()
}

#[test]
fn a_secure_cell_packs_an_order_sent_from_the_client_enclave() {
    if !isolated("a_secure_cell_packs_an_order_sent_from_the_client_enclave") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let keystore = make_keystore(dir.path());
    // The whole cell as the launch script starts it, every node in its enclave.
    let mut script = Command::new(workspace_root().join("launch_scripts/cell.sh"));
    script
        .arg("--secure")
        .arg(&keystore)
        .env("HOME", dir.path())
        .env("PACKING_BIN", bin_dir());
    let cell = NodeProcess::start_command("cell.sh", script);
    for node in ["intake", "planner", "arm_sim", "cell_description", "viz"] {
        let enclave = format!("{node} | INFO secure: enclave /packing_cell/{node}");
        assert!(
            cell.wait_for_log(&enclave, Duration::from_secs(60)),
            "{node} not in its enclave"
        );
    }
    for node in ["intake", "planner", "arm_sim"] {
        let ready = format!("{node} | INFO ready");
        assert!(
            cell.wait_for_log(&ready, Duration::from_secs(60)),
            "{node} did not start"
        );
    }
    let (output, done) = packing_order(
        Some(&keystore),
        &[],
        &[
            "--id",
            "secure-1",
            "--timeout",
            "240",
            "sugar box",
            "apple",
            "tuna fish can",
        ],
    );
    assert!(
        done && output.contains("status DONE"),
        "the secure order did not end DONE:\n{output}"
    );
    assert!(output.contains("in the box"), "{output}");
}

#[test]
fn participants_without_an_identity_from_the_keystore_are_not_heard() {
    if !isolated("participants_without_an_identity_from_the_keystore_are_not_heard") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let keystore = make_keystore(dir.path());
    let state = dir.path().display().to_string();
    let intake = secure_node("intake", &keystore, &[]);
    let _planner = secure_node(
        "planner",
        &keystore,
        &[&format!("state_dir:={state}/planner")],
    );

    // Plain ros2-client (no security at all); the intake says it refused it.
    refused_order(None, &[], "plain-1", "a plain peer");
    assert!(
        intake.wait_for_log("WARN DDS Security", Duration::from_secs(5)),
        "the intake did not log the refusal"
    );
    // Eclipse Cyclone DDS (PyPI, no security plugins).
    let cyclone = Command::new(python())
        .arg(workspace_root().join("tests/python/cyclone_order.py"))
        .args(["apple", "--order-id", "cyclone-1", "--timeout", "8"])
        .output()
        .unwrap();
    assert!(
        !cyclone.status.success(),
        "Cyclone DDS was heard: {cyclone:?}"
    );
    // A plain `/next_object` call gets no answer.
    let (output, answered) = {
        let output = Command::new(binary("packing"))
            .args(["next", "plain-1", "--timeout", "5"])
            .output()
            .unwrap();
        (format!("{output:?}"), output.status.success())
    };
    assert!(
        !answered,
        "a plain /next_object call was answered: {output}"
    );

    // Another CA's identity, with the same enclave names and policy.
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    let other_keystore = make_keystore(&other);
    let before = intake.log_lines().len();
    let output = refused_order(
        Some(&other_keystore),
        &[],
        "other-ca-1",
        "another CA's client",
    );
    // The side that validates the other's identity first logs the refusal.
    let intake_told = intake.log_lines()[before..]
        .iter()
        .any(|l| l.contains("WARN DDS Security"));
    assert!(
        intake_told || output.contains("WARN DDS Security"),
        "no one logged the refusal:\n{output}"
    );

    // An expired identity from the right CA.
    let expired = dir.path().join("expired");
    run_ok(Command::new("cp").arg("-r").arg(&keystore).arg(&expired));
    run_ok(
        Command::new(binary("packing"))
            .args(["keystore", "enclave"])
            .arg(&expired)
            .args([
                "/packing_cell/client",
                "--valid-from",
                "2020-01-01",
                "--valid-until",
                "2021-01-01",
            ]),
    );
    refused_order(Some(&expired), &[], "expired-1", "an expired client");

    // The cell goes on working, and announced none of those orders.
    let (output, _) = packing_order(
        Some(&keystore),
        &[],
        &["--id", "good-1", "--timeout", "30", "apple"],
    );
    assert!(
        output.contains("ACCEPTED"),
        "the cell stopped hearing its client:\n{output}"
    );
    let announced = announced_orders(&keystore);
    assert!(announced.contains(&"good-1".to_string()), "{announced:?}");
    for refused in ["plain-1", "cyclone-1", "other-ca-1", "expired-1"] {
        assert!(
            !announced.contains(&refused.to_string()),
            "{refused} in {announced:?}"
        );
    }
}

#[test]
fn an_enclave_without_permission_to_order_is_refused() {
    if !isolated("an_enclave_without_permission_to_order_is_refused") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let keystore = make_keystore(dir.path());
    let _intake = secure_node("intake", &keystore, &[]);
    // The arm's identity is valid, but the arm may not publish /orders (nor be the CLI).
    let output = refused_order(
        Some(&keystore),
        &[("ROS_SECURITY_ENCLAVE_OVERRIDE", "/packing_cell/arm_sim")],
        "arm-order-1",
        "the arm's enclave",
    );
    assert!(output.contains("not allowed by security"), "{output}");
    let mut arm = peer_in_enclave(&keystore, "arm_sim", "/packing_cell/arm_sim").unwrap();
    let refused = arm
        .advertise(packing_msgs::topics::ORDERS)
        .err()
        .expect("the arm's enclave may not publish /orders");
    assert!(format!("{refused:#}").contains("rt/orders"), "{refused:#}");
    assert!(arm.advertise(packing_msgs::topics::PLACEMENTS).is_ok());
    assert!(announced_orders(&keystore).is_empty());
    // Enforce: a node whose enclave has no files does not start.
    let mut command = Command::new(binary("intake"));
    command.args(["--ros-args", "--enclave", "/packing_cell/nobody"]);
    in_keystore(&mut command, &keystore);
    let output = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("/packing_cell/nobody"),
        "{stderr}"
    );
}

/// Captures every frame on loopback (a raw packet socket; this test is root in its own network
/// namespace) until stopped.
struct Capture {
    bytes: Arc<Mutex<Vec<u8>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Capture {
    fn start() -> Capture {
        let socket = unsafe {
            libc::socket(
                libc::AF_PACKET,
                libc::SOCK_RAW,
                (libc::ETH_P_ALL as u16).to_be() as i32,
            )
        };
        assert!(
            socket >= 0,
            "no raw socket: {}",
            std::io::Error::last_os_error()
        );
        let timeout = libc::timeval {
            tv_sec: 0,
            tv_usec: 100_000,
        };
        unsafe {
            libc::setsockopt(
                socket,
                libc::SOL_SOCKET,
                libc::SO_RCVTIMEO,
                &timeout as *const _ as *const libc::c_void,
                std::mem::size_of::<libc::timeval>() as u32,
            )
        };
        let bytes = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (into, stopped) = (bytes.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let mut frame = vec![0u8; 65536];
            while !stopped.load(Ordering::Relaxed) {
                let n = unsafe { libc::recv(socket, frame.as_mut_ptr() as *mut _, frame.len(), 0) };
                if n > 0 {
                    into.lock().unwrap().extend_from_slice(&frame[..n as usize]);
                }
            }
            unsafe { libc::close(socket) };
        });
        Capture {
            bytes,
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> Vec<u8> {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap();
        std::mem::take(&mut self.bytes.lock().unwrap())
    }
}

fn contains(haystack: &[u8], needle: &str) -> bool {
    haystack
        .windows(needle.len())
        .any(|w| w == needle.as_bytes())
}

#[test]
fn orders_and_their_types_are_not_readable_on_the_wire() {
    if !isolated("orders_and_their_types_are_not_readable_on_the_wire") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let keystore = make_keystore(dir.path());
    // Plain first: the capture sees the order id and the names, so it would see them.
    let plain = {
        let _intake = NodeProcess::ready("intake", &[]);
        let capture = Capture::start();
        let (output, _) = packing_order(
            None,
            &[],
            &["--id", "wire-plain-4711", "--timeout", "20", "apple"],
        );
        assert!(output.contains("ACCEPTED"), "{output}");
        capture.finish()
    };
    for visible in ["wire-plain-4711", "apple", "packing_msgs"] {
        assert!(contains(&plain, visible), "the capture missed `{visible}`");
    }
    let secured = {
        let _intake = secure_node("intake", &keystore, &[]);
        let capture = Capture::start();
        let (output, _) = packing_order(
            Some(&keystore),
            &[],
            &["--id", "wire-secret-4711", "--timeout", "20", "apple"],
        );
        assert!(output.contains("ACCEPTED"), "{output}");
        capture.finish()
    };
    assert!(
        secured.len() > 10_000,
        "captured only {} bytes",
        secured.len()
    );
    // The order, its items and the message types are not readable. Topic names are, in one
    // place only: DDS Security's authentication handshake carries each participant's signed
    // permissions document (which lists them) and certificate in clear, by design.
    let readable: Vec<&str> = ["wire-secret-4711", "apple", "packing_msgs"]
        .into_iter()
        .filter(|secret| contains(&secured, secret))
        .collect();
    assert!(readable.is_empty(), "readable on the wire: {readable:?}");
}
