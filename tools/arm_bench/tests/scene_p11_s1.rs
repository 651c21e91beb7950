//! BoxED scene p11_s1 packed by the cell's own code path: the planner node's library plans it,
//! the episode packs it in rapier.

use arm_bench::CellPlanner;
use arm_episode::episode::{run_order, EpisodeConfig, NoObserver, ObjectOutcome, OrderOutcome};
use catalog::Catalog;
use cell_world::convert;
use rapier3d::math::Vector;

/// BoxED scene p11_s1 (14 objects, two bleach cleansers, mustard and cracker box among them),
/// laid out as on its table, as mesh hulls (when the meshes are there) and ordered by the
/// planner's default method: `complete` asks for
/// every object in the box with every bleach cleanser upright, else at least 12 of the 14 in
/// the box, the bleach cleansers among them. Skipped with a message when the dataset is
/// absent, unless PACKING_REQUIRE_DATASET=1.
fn pack_p11_s1(complete: bool) {
    let Some(dir) = boxed::dataset::shared_for_tests() else {
        assert!(
            std::env::var("PACKING_REQUIRE_DATASET").as_deref() != Ok("1"),
            "PACKING_REQUIRE_DATASET=1 but the BoxED dataset is absent"
        );
        return;
    };
    let catalog = Catalog::builtin();
    let table = cell_world::scene::SceneTable::load(&dir.join("p11_s1"), &catalog).expect("p11_s1");
    let items = table.items();
    assert_eq!(items.len(), 14);
    let mut config = EpisodeConfig::default();
    config.cell.layout = table.layout_for(&items, &catalog).expect("its own table");
    // The objects' real shapes, as the cell test and the bench pack the scenes.
    config.cell.mesh_dir = boxed::dataset::default_meshes_dir();
    // The planner node's own library, as the cell plans: the published sequence, re-planned
    // only after a deviation.
    let model = sequence::Model::builtin();
    let planner =
        CellPlanner::new(&model, "choice_medoid", true, "p11_s1", &items).expect("planned");
    let mut planner = planner.asked("p11_s1");
    let out = run_order(
        &config,
        &catalog,
        "p11_s1",
        &items,
        &mut planner,
        &mut NoObserver,
    );
    let (in_box, _) = out.in_box_count();
    if complete {
        assert_eq!(out.outcome, OrderOutcome::Done, "{:?}", out.outside_box());
        assert!(out.outside_box().is_empty(), "{:?}", out.outside_box());
    } else {
        assert!(in_box >= 12, "{in_box} of 14 in the box: {:?}", out.outcome);
    }
    let bleach: Vec<&ObjectOutcome> = out
        .objects
        .iter()
        .filter(|o| o.name == "021 bleach cleanser")
        .collect();
    assert_eq!(bleach.len(), 2);
    for b in bleach {
        let up = convert::pose(&b.pose).rotation * Vector::Z;
        assert!(b.in_box, "bleach not in the box: {b:?}");
        assert!(!complete || up.z.abs() > 0.99, "bleach not upright: {b:?}");
    }
}

#[test]
fn scene_p11_s1_packs_at_least_12_of_14_the_bleach_among_them() {
    pack_p11_s1(false);
}

/// The target: the order ends DONE, all 14 in the box, both bleach cleansers upright (the
/// cracker box stands along the side wall, the two bleach cleansers beside each other at
/// the arm's wall).
#[test]
fn scene_p11_s1_packs_completely_with_the_bleach_upright() {
    pack_p11_s1(true);
}
