//! The launch script's own duties: a node that does not stop on SIGTERM is killed after a few
//! seconds, by name, so stopping the cell never waits for ever and leaves nothing running.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::*;
use std::os::unix::fs::PermissionsExt;
use std::time::{Duration, Instant};

#[test]
fn a_node_that_ignores_sigterm_is_killed_by_name_after_its_grace() {
    // Stand-in binaries: `intake` ignores SIGTERM, `planner` stops on it; the rest are absent
    // (cell.sh skips what is not built).
    let bin = tempfile::tempdir().unwrap();
    let node = |name: &str, trap: &str| {
        let path = bin.path().join(name);
        let script = format!(
            "#!/usr/bin/env bash\n{trap}\necho 'INFO ready' >&2\nwhile :; do sleep 0.1; done\n"
        );
        std::fs::write(&path, script).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    };
    node("intake", "trap '' TERM");
    node("planner", "trap 'exit 0' TERM");
    let mut script = std::process::Command::new(workspace_root().join("launch_scripts/cell.sh"));
    script
        .env("PACKING_BIN", bin.path())
        .env("STOP_GRACE_S", "2");
    let mut launch = NodeProcess::start_command("cell.sh", script);
    for name in ["intake", "planner"] {
        let ready = format!("{name} | INFO ready");
        assert!(
            launch.wait_for_log(&ready, Duration::from_secs(30)),
            "{name}"
        );
    }
    let asked = Instant::now();
    let code = launch.stop();
    let took = asked.elapsed();
    let log = launch.log_lines().join("\n");
    assert_eq!(code, Some(0), "{log}");
    assert!(took < Duration::from_secs(5), "{took:?}\n{log}");
    assert!(
        log.contains("cell: intake did not stop within 2 s of SIGTERM; killing it"),
        "{log}"
    );
    assert!(!log.contains("planner did not stop"), "{log}");
    let left = std::process::Command::new("pgrep")
        .args(["-f", &bin.path().display().to_string()])
        .output()
        .unwrap();
    assert!(left.stdout.is_empty(), "left running: {:?}", left.stdout);
}
