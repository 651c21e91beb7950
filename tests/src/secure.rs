//! The secure cell's side of the harness: a keystore made by `packing keystore`, node processes
//! in their enclaves, and the test's own participant in the client enclave.

use crate::{binary, run_ok, NodeProcess};
use cell_runtime::CellNode;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// `dir/keystore`, with every enclave of the cell's policy.
pub fn make_keystore(dir: &Path) -> PathBuf {
    let keystore = dir.join("keystore");
    run_ok(
        Command::new(binary("packing"))
            .args(["keystore", "create", "--enclaves"])
            .arg(&keystore),
    );
    keystore
}

/// SROS2's variables that put a process in `keystore` (its enclave comes from `--enclave`).
pub fn in_keystore<'a>(command: &'a mut Command, keystore: &Path) -> &'a mut Command {
    command
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", keystore)
}

/// A node of the cell in its enclave `/packing_cell/<name>`, once ready.
pub fn secure_node(name: &str, keystore: &Path, params: &[&str]) -> NodeProcess {
    let mut command = Command::new(binary(name));
    command.args(["--ros-args", "--enclave", &format!("/packing_cell/{name}")]);
    for param in params {
        command.args(["-p", param]);
    }
    in_keystore(&mut command, keystore);
    let node = NodeProcess::start_command(name, command);
    let wait = Duration::from_secs(60);
    assert!(node.wait_for_log("ready", wait), "{name} did not start");
    assert!(
        node.wait_for_log("secure: enclave", wait),
        "{name} is not in its enclave"
    );
    node
}

/// The test's own participant in the client enclave (its name must match the policy's
/// `packing_cli_*`).
pub fn client_peer(keystore: &Path, name: &str) -> CellNode {
    peer_in_enclave(keystore, name, "/packing_cell/client")
        .expect("the client peer starts in its enclave")
}

/// The test's own participant named `name` in `enclave`.
pub fn peer_in_enclave(keystore: &Path, name: &str, enclave: &str) -> anyhow::Result<CellNode> {
    // The node reads SROS2's variables from the environment, as every ROS 2 node does.
    std::env::set_var("ROS_SECURITY_ENABLE", "true");
    std::env::set_var("ROS_SECURITY_KEYSTORE", keystore);
    let peer = CellNode::start_with_args(
        name,
        &[],
        ["--ros-args", "--enclave", enclave].map(String::from),
    );
    std::env::remove_var("ROS_SECURITY_ENABLE");
    std::env::remove_var("ROS_SECURITY_KEYSTORE");
    peer
}
