//! One placer node shared by three cells: each cell (intake, planner, arm_sim in its namespace)
//! calls `/place_object`, all three pack at once, and each gets exactly the placements it gets
//! when it packs alone (the placer is stateless).

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::customer::Customer;
use cell_tests::*;
use packing_msgs::msg::{OrderStatus, PlacementResult};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(60);

/// An order per cell; the three differ, so a mixed-up answer would show.
const ORDERS: [&[&str]; 3] = [
    &[
        "sugar box",
        "tomato soup can",
        "apple",
        "lemon",
        "golf ball",
    ],
    &["cracker box", "tuna fish can", "orange", "plum", "banana"],
    &[
        "pudding box",
        "mustard bottle",
        "pear",
        "peach",
        "toothpaste",
    ],
];

/// The cell in `namespace` as `cell.sh` starts it, but for the placer: its arm_sim calls the
/// shared `/place_object`.
fn launch_cell(namespace: &str, home: &std::path::Path) -> (NodeProcess, Customer) {
    let mut script = std::process::Command::new(workspace_root().join("launch_scripts/cell.sh"));
    script
        .args([
            "--param",
            "arm_sim",
            "place_object_service:=/place_object",
            namespace,
        ])
        .env("HOME", home)
        .env("PACKING_BIN", bin_dir())
        .env("PACKING_SKIP", "placer viz cell_description");
    let launch = NodeProcess::start_command(&format!("cell.sh {namespace}"), script);
    for node in ["intake", "planner", "arm_sim"] {
        assert!(
            launch.wait_for_log(&format!("{node} | INFO ready"), WAIT),
            "{node} of {namespace} did not start"
        );
    }
    (launch, Customer::in_namespace(namespace))
}

/// What a placement says of where its object went, to the bit.
fn what(p: &PlacementResult) -> (usize, String, bool, [u64; 7]) {
    let (a, q) = (&p.pose.position, &p.pose.orientation);
    let bits = [a.x, a.y, a.z, q.x, q.y, q.z, q.w].map(f64::to_bits);
    (p.index as usize, p.object.clone(), p.in_box, bits)
}

#[test]
fn three_cells_share_one_placer_and_each_packs_as_it_does_alone() {
    if !isolated("three_cells_share_one_placer_and_each_packs_as_it_does_alone") {
        return;
    }
    let _placer = NodeProcess::ready("placer", &[]);
    let home = tempfile::tempdir().unwrap();
    let cells: Vec<(NodeProcess, Customer)> = (1..=3)
        .map(|k| launch_cell(&format!("/cell{k}"), home.path()))
        .collect();
    // All three at once.
    for (k, (_, customer)) in cells.iter().enumerate() {
        customer.send(&format!("together-{k}"), ORDERS[k]);
    }
    let together: Vec<Vec<PlacementResult>> = cells
        .iter()
        .enumerate()
        .map(|(k, (launch, customer))| {
            let (end, placed) = customer.end_of(&format!("together-{k}"), ORDERS[k].len());
            let log = launch.log_lines().join("\n");
            assert_eq!(
                end.state,
                OrderStatus::DONE,
                "cell{}: {end:?}\n{log}",
                k + 1
            );
            placed
        })
        .collect();
    // Then each alone, the others idle.
    for (k, (_, customer)) in cells.iter().enumerate() {
        let (end, alone) = customer.pack(&format!("alone-{k}"), ORDERS[k]);
        assert_eq!(end.state, OrderStatus::DONE, "cell{}: {end:?}", k + 1);
        let (a, b): (Vec<_>, Vec<_>) = (
            together[k].iter().map(what).collect(),
            alone.iter().map(what).collect(),
        );
        assert_eq!(a, b, "cell{}: together and alone differ", k + 1);
    }
}
