//! The whole cell as the launch script starts it (intake, planner, arm simulation as separate
//! processes), packing orders end to end over DDS.

// Test code: a failed unwrap is a failed test, with its location.
#![allow(clippy::unwrap_used)]

use cell_tests::customer::{Customer, TEN};
use cell_tests::*;
use packing_msgs::msg::{OrderStatus, PlacementResult};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(30);

/// The cell as the launch script starts it, and a customer.
struct Cell {
    launch: NodeProcess,
    _home: tempfile::TempDir,
    customer: Customer,
}

impl Cell {
    fn launch() -> Cell {
        Self::launch_with(&[])
    }

    /// The cell with arguments to the launch script.
    fn launch_with(args: &[&str]) -> Cell {
        let home = tempfile::tempdir().unwrap();
        let mut script =
            std::process::Command::new(workspace_root().join("launch_scripts/cell.sh"));
        script
            .args(args)
            .env("HOME", home.path())
            .env("PACKING_BIN", bin_dir());
        let launch = NodeProcess::start_command("cell.sh", script);
        for node in ["intake", "planner", "placer", "arm_sim"] {
            assert!(
                launch.wait_for_log(&format!("{node} | INFO ready"), WAIT),
                "{node} did not start"
            );
        }
        Cell {
            launch,
            _home: home,
            customer: Customer::new(),
        }
    }

    fn pack(&self, id: &str, items: &[&str]) -> (OrderStatus, Vec<PlacementResult>) {
        self.customer.pack(id, items)
    }
}

#[test]
fn ten_objects_are_packed_into_the_box_without_overloading_anything_fragile() {
    if !isolated("ten_objects_are_packed_into_the_box_without_overloading_anything_fragile") {
        return;
    }
    let cell = Cell::launch();
    let (end, placements) = cell.pack("ten", &TEN);
    assert_eq!(end.state, OrderStatus::DONE, "{end:?}");
    assert_eq!(placements.len(), TEN.len(), "{placements:?}");
    for p in &placements {
        assert!(p.in_box, "{} is not in the box: {p:?}", p.object);
        for ((below, load), limit) in p.fragile_below.iter().zip(&p.peak_load).zip(&p.load_limit) {
            assert!(
                load <= limit,
                "{} loads {below} with {load:.2} N > {limit} N",
                p.object
            );
        }
    }
}

#[test]
fn an_order_that_cannot_be_packed_fails_with_a_reason_and_the_next_one_is_packed() {
    if !isolated("an_order_that_cannot_be_packed_fails_with_a_reason_and_the_next_one_is_packed") {
        return;
    }
    let cell = Cell::launch();
    // 98% of the box by bounding volume: the intake accepts it, the arm runs out of room.
    let too_much = [
        "bleach cleanser",
        "bleach cleanser",
        "bleach cleanser",
        "cracker box",
        "cracker box",
        "cracker box",
    ];
    let (end, _) = cell.pack("too-much", &too_much);
    assert_eq!(end.state, OrderStatus::FAILED, "{end:?}");
    assert_eq!(end.reason_code, OrderStatus::REASON_BOX_FULL, "{end:?}");
    assert!(!end.reason.is_empty(), "{end:?}");
    let (next, placements) = cell.pack("after", &["apple", "tuna fish can", "sugar box"]);
    assert_eq!(next.state, OrderStatus::DONE, "{next:?}");
    assert!(placements.iter().all(|p| p.in_box), "{placements:?}");
}

#[test]
fn the_same_order_twice_ends_in_identical_poses() {
    if !isolated("the_same_order_twice_ends_in_identical_poses") {
        return;
    }
    let cell = Cell::launch();
    let items = ["cracker box", "tuna fish can", "apple", "bread"];
    let (first_end, first) = cell.pack("same-1", &items);
    let (second_end, second) = cell.pack("same-2", &items);
    assert_eq!(first_end.state, second_end.state);
    let poses = |ps: &[PlacementResult]| {
        ps.iter()
            .map(|p| (p.object.clone(), p.pose.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(poses(&first), poses(&second));
}

#[test]
fn the_demo_packs_its_order_and_prints_where_everything_went() {
    if !isolated("the_demo_packs_its_order_and_prints_where_everything_went") {
        return;
    }
    let home = tempfile::tempdir().unwrap();
    let stdout = run_ok(
        std::process::Command::new(workspace_root().join("launch_scripts/demo.sh"))
            .env("PACKING_NETNS", "1")
            .env("PACKING_BIN", bin_dir())
            .env("HOME", home.path()),
    );
    for line in [
        "status ACCEPTED",
        "status PLANNED",
        "sequence choice_medoid: ",
        "status DONE",
        "planner | INFO ready",
    ] {
        assert!(stdout.contains(line), "no `{line}` in\n{stdout}");
    }
    assert_eq!(stdout.matches(") in the box").count(), 10, "{stdout}");
}

#[test]
fn a_planner_killed_mid_order_is_restarted_and_the_order_still_completes() {
    if !isolated("a_planner_killed_mid_order_is_restarted_and_the_order_still_completes") {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let _intake = NodeProcess::start("intake", &[]);
    let mut planner = start_planner(state.path());
    let arm_state = tempfile::tempdir().unwrap();
    let arm = start_arm(arm_state.path(), &[]);
    let customer = Customer::new();
    customer.send("crash", &TEN);
    assert!(
        receive_until(&customer.statuses, WAIT, |s| s.order_id == "crash"
            && s.state == OrderStatus::EXECUTING)
        .is_some()
    );
    // Mid-order: the arm asks /next_object before each of the ten picks.
    std::thread::sleep(Duration::from_millis(100));
    planner.kill_hard();
    std::thread::sleep(Duration::from_millis(500));
    let _planner = start_planner(state.path());
    let (end, placed) = customer.end_of("crash", TEN.len());
    assert_eq!(
        end.state,
        OrderStatus::DONE,
        "{end:?}\n{}",
        arm.log_lines().join("\n")
    );
    assert_eq!(placed.len(), TEN.len());
    assert!(placed.iter().all(|p| p.in_box), "{placed:?}");
}

#[test]
fn a_product_added_to_the_catalog_at_launch_is_accepted_planned_and_packed() {
    if !isolated("a_product_added_to_the_catalog_at_launch_is_accepted_planned_and_packed") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let catalog = dir.path().join("catalog.yaml");
    let added = "  - { name: 200 flour bag, size: [0.16, 0.10, 0.12], mass: 1.0, shape: box }\n";
    std::fs::write(
        &catalog,
        format!("{}\n{added}", catalog::BUILTIN_YAML.trim_end()),
    )
    .unwrap();
    let cell = Cell::launch_with(&["--catalog", &catalog.display().to_string()]);
    let (end, placed) = cell.pack("flour", &["flour bag", "apple", "tuna fish can"]);
    assert_eq!(end.state, OrderStatus::DONE, "{end:?}");
    let flour = placed.iter().find(|p| p.object == "200 flour bag");
    assert!(flour.is_some_and(|p| p.in_box), "{placed:?}");
}

/// A BoxED scene of the `dataset` packed by the cell as `cell.sh` starts it, `arm_sim` given the
/// scene's table (`scene`) and the placer and arm_sim the object meshes (`--meshes`): its table
/// objects as the order, planned by the planner. The final status, the placements and the items.
fn pack_scene(
    dataset: &std::path::Path,
    key: &str,
) -> (OrderStatus, Vec<PlacementResult>, Vec<String>) {
    let meshes =
        boxed::dataset::default_meshes_dir().unwrap_or_else(|| dataset.with_file_name("meshes"));
    let scene = dataset.join(key);
    // The scene's table objects, as arm_sim's `SceneTable::items` names them.
    let catalog = catalog::Catalog::builtin();
    let items = cell_world::scene::SceneTable::load(&scene, &catalog)
        .unwrap()
        .items();
    let cell = Cell::launch_with(&[
        "--param",
        "arm_sim",
        &format!("scene:={}", scene.display()),
        // The planner is told where arm_sim set the objects down, and plans on it.
        "--param",
        "arm_sim",
        "send_layout:=true",
        "--meshes",
        &meshes.display().to_string(),
    ]);
    // arm_sim logs a scene it cannot read and lays the table out automatically instead.
    let log = cell.launch.log_lines().join("\n");
    let meshes_used = log.contains(&format!("shapes from {}", meshes.display()));
    assert!(meshes_used && !log.contains("parameter scene"), "{log}");
    let names: Vec<&str> = items.iter().map(String::as_str).collect();
    let (end, placements) = cell.pack(key, &names);
    (end, placements, items)
}

/// BoxED scene p11_s1 (14 table objects: two bleach cleansers, mustard, cracker box, bread among
/// them) packed by the cell.
fn pack_scene_p11_s1(dataset: &std::path::Path) -> (OrderStatus, Vec<PlacementResult>) {
    let (end, placements, items) = pack_scene(dataset, "p11_s1");
    assert_eq!(items.len(), 14, "{items:?}");
    (end, placements)
}

/// An order packed by the bench's code path in this process: the planner node's library, the
/// placer library in-process, the episode with arm_sim's defaults and the mesh hulls. Laid out
/// as the BoxED scene `table` (the planner told the layout), or as arm_sim lays out any order.
fn bench_placements(
    table: Option<&cell_world::scene::SceneTable>,
    key: &str,
    items: &[String],
) -> Vec<PlacementResult> {
    let catalog = catalog::Catalog::builtin();
    let model = sequence::Model::builtin();
    let planner = arm_bench::CellPlanner::new(&model, "choice_medoid", true, key, items).unwrap();
    let sequence = planner.sequence().to_vec();
    let mut config = arm_episode::EpisodeConfig::default();
    if let Some(table) = table {
        config.cell.layout = table.layout_for(&sequence, &catalog).unwrap();
        config.send_layout = true;
    }
    config.cell.mesh_dir = boxed::dataset::default_meshes_dir();
    let out = arm_episode::run_order(
        &config,
        &catalog,
        key,
        &sequence,
        &mut planner.asked(key),
        &mut arm_episode::episode::NoObserver,
    );
    order_execution::executor::placement_results(&out, config.place.max_above_rim)
}

/// The same in both, to the bit: index, object, in the box, final pose.
fn assert_same_placements(key: &str, cell: &[PlacementResult], bench: &[PlacementResult]) {
    assert_eq!(cell.len(), bench.len(), "{key}");
    for (c, b) in cell.iter().zip(bench) {
        let what = |p: &PlacementResult| {
            let (a, q) = (&p.pose.position, &p.pose.orientation);
            (
                p.index,
                p.object.clone(),
                p.in_box,
                [a.x, a.y, a.z, q.x, q.y, q.z, q.w].map(f64::to_bits),
            )
        };
        assert_eq!(what(c), what(b), "{key}: the cell {c:?}\nthe bench {b:?}");
    }
}

/// 21 items (12.4 L of the box's 13 L) with four half egg cartons and two strawberries still to
/// come from the first pick: the placer's answers take more than the 1 s after which arm_sim
/// sends a request again, and once each resend was abandoned with its answer, so the first call
/// was never answered.
const EGG_CARTONS: [&str; 21] = [
    "half egg carton",
    "half egg carton",
    "half egg carton",
    "half egg carton",
    "apple",
    "apple",
    "apple",
    "apple",
    "pear",
    "pear",
    "strawberry",
    "strawberry",
    "sugar box",
    "tomato soup can",
    "bleach cleanser",
    "masterchef can",
    "potted meat can",
    "pudding box",
    "tuna fish can",
    "plum",
    "lemon",
];

#[test]
fn an_order_with_four_egg_cartons_that_once_hung_is_packed_by_the_cell_as_by_the_bench() {
    let Some(dataset) = boxed::dataset::shared_for_tests() else {
        return;
    };
    if !isolated(
        "an_order_with_four_egg_cartons_that_once_hung_is_packed_by_the_cell_as_by_the_bench",
    ) {
        return;
    }
    let meshes =
        boxed::dataset::default_meshes_dir().unwrap_or_else(|| dataset.with_file_name("meshes"));
    let cell = Cell::launch_with(&["--meshes", &meshes.display().to_string()]);
    let key = "eggs";
    let (end, placed) = cell.pack(key, &EGG_CARTONS);
    assert_honest(key, &end, &placed);
    assert!(!end.reason.contains("no answer"), "{end:?}");
    let catalog = catalog::Catalog::builtin();
    let items: Vec<String> = EGG_CARTONS
        .iter()
        .map(|n| catalog.lookup(n).unwrap().name.clone())
        .collect();
    assert_same_placements(key, &placed, &bench_placements(None, key, &items));
}

#[test]
fn three_boxed_scenes_are_packed_by_the_cell_exactly_as_the_bench_packs_them() {
    let Some(dataset) = boxed::dataset::shared_for_tests() else {
        return;
    };
    if !isolated("three_boxed_scenes_are_packed_by_the_cell_exactly_as_the_bench_packs_them") {
        return;
    }
    for key in ["p3_s1", "p11_s1", "p2_s1"] {
        let (end, cell, items) = pack_scene(&dataset, key);
        assert_honest(key, &end, &cell);
        let catalog = catalog::Catalog::builtin();
        let table = cell_world::scene::SceneTable::load(&dataset.join(key), &catalog).unwrap();
        let bench = bench_placements(Some(&table), key, &items);
        assert_same_placements(key, &cell, &bench);
    }
}

/// DONE only when every object is in the box; otherwise FAILED, naming each one outside.
fn assert_honest(key: &str, end: &OrderStatus, placements: &[PlacementResult]) {
    let outside: Vec<&PlacementResult> = placements.iter().filter(|p| !p.in_box).collect();
    if outside.is_empty() {
        assert_eq!(end.state, OrderStatus::DONE, "{key}: {end:?}");
        return;
    }
    assert_eq!(end.state, OrderStatus::FAILED, "{key}: {end:?} {outside:?}");
    for p in outside {
        assert!(
            end.reason.contains(&p.object),
            "{key}: {} not named in {end:?}",
            p.object
        );
    }
}

/// How far (degrees) a pose's z axis is from the world's vertical.
fn tilt_deg(p: &PlacementResult) -> f64 {
    let q = &p.pose.orientation;
    (1.0 - 2.0 * (q.x * q.x + q.y * q.y))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

fn bleach(placements: &[PlacementResult]) -> Vec<&PlacementResult> {
    let bleach: Vec<_> = placements
        .iter()
        .filter(|p| p.object == "021 bleach cleanser")
        .collect();
    assert_eq!(bleach.len(), 2, "{placements:?}");
    bleach
}

/// The target: DONE, all 14 in the box, both bleach cleansers standing upright.
#[test]
fn a_boxed_scene_of_14_objects_is_packed_completely_with_the_bleach_upright() {
    let Some(dataset) = boxed::dataset::shared_for_tests() else {
        return;
    };
    if !isolated("a_boxed_scene_of_14_objects_is_packed_completely_with_the_bleach_upright") {
        return;
    }
    let (end, placements) = pack_scene_p11_s1(&dataset);
    assert_eq!(end.state, OrderStatus::DONE, "{end:?} {placements:?}");
    assert_eq!(placements.len(), 14, "{placements:?}");
    let outside: Vec<_> = placements.iter().filter(|p| !p.in_box).collect();
    assert!(outside.is_empty(), "not in the box: {outside:?}");
    for b in bleach(&placements) {
        assert!(
            tilt_deg(b) <= 8.0,
            "bleach tilted {:.1} deg: {b:?}",
            tilt_deg(b)
        );
    }
}

/// `packing order` on a cell packing in real time: a short `--timeout` ends it with exit 2 while
/// the order still runs; the next order, minutes of quiet while its objects are packed, is
/// followed to DONE and exits 0.
#[test]
fn packing_order_follows_a_real_time_order_to_its_end_and_exits_by_its_final_status() {
    if !isolated("packing_order_follows_a_real_time_order_to_its_end_and_exits_by_its_final_status")
    {
        return;
    }
    let cell = Cell::launch_with(&["--param", "arm_sim", "pacing:=realtime"]);
    let order = |id: &str, timeout: &str| {
        std::process::Command::new(binary("packing"))
            .args(["order", "--id", id, "--timeout", timeout])
            .args(["sugar box", "tuna fish can", "apple"])
            .output()
            .unwrap()
    };
    let short = order("short", "4");
    let log = || cell.launch.log_lines().join("\n");
    assert_eq!(short.status.code(), Some(2), "{short:?}\n{}", log());
    let long = order("long", "240");
    let stdout = String::from_utf8_lossy(&long.stdout);
    assert_eq!(long.status.code(), Some(0), "{stdout}\n{}", log());
    assert!(stdout.contains("status DONE"), "{stdout}");
    assert_eq!(stdout.matches(") in the box").count(), 3, "{stdout}");
}

#[test]
fn an_arm_packing_hulls_and_a_placer_packing_primitives_say_so_at_the_first_object() {
    let Some(dataset) = boxed::dataset::shared_for_tests() else {
        return;
    };
    if !isolated("an_arm_packing_hulls_and_a_placer_packing_primitives_say_so_at_the_first_object")
    {
        return;
    }
    let meshes =
        boxed::dataset::default_meshes_dir().unwrap_or_else(|| dataset.with_file_name("meshes"));
    // mesh_dir for arm_sim alone: the placer packs primitives.
    let mesh_dir = format!("mesh_dir:={}", meshes.display());
    let cell = Cell::launch_with(&["--param", "arm_sim", &mesh_dir]);
    let (end, placed) = cell.pack("shapes", &["sugar box", "apple"]);
    assert_eq!(end.state, OrderStatus::FAILED, "{end:?}");
    assert_eq!(
        end.reason_code,
        OrderStatus::REASON_PLACER_FAILED,
        "{end:?}"
    );
    let reason = &end.reason;
    assert!(reason.contains("shapes differ"), "{reason}");
    assert!(
        reason.contains("primitives") && reason.contains("hulls of"),
        "{reason}"
    );
    assert!(!reason.contains("outside the box"), "{reason}");
    assert!(placed.iter().all(|p| !p.in_box), "{placed:?}");
}
