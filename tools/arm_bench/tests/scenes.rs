//! BoxED scenes packed by the cell's own code path: the planner node's library plans them, the
//! episode packs them in rapier, as mesh hulls when the meshes are there. Skipped with a message
//! when the dataset is absent, unless PACKING_REQUIRE_DATASET=1.

use arm_bench::CellPlanner;
use arm_episode::episode::{run_order, EpisodeConfig, EpisodeOutcome, NoObserver, OrderOutcome};
use catalog::Catalog;
use cell_world::convert;
use rapier3d::math::Vector;

/// Scene `key` laid out as on its table and packed in the planner's default order, or `None`
/// without the dataset.
fn pack_scene(key: &str) -> Option<EpisodeOutcome> {
    let Some(dir) = boxed::dataset::shared_for_tests() else {
        assert!(
            std::env::var("PACKING_REQUIRE_DATASET").as_deref() != Ok("1"),
            "PACKING_REQUIRE_DATASET=1 but the BoxED dataset is absent"
        );
        return None;
    };
    let catalog = Catalog::builtin();
    let table = cell_world::scene::SceneTable::load(&dir.join(key), &catalog).expect("the scene");
    let items = table.items();
    let mut config = EpisodeConfig::default();
    config.cell.layout = table.layout_for(&items, &catalog).expect("its own table");
    // The objects' real shapes, as the cell test and the bench pack the scenes.
    config.cell.mesh_dir = boxed::dataset::default_meshes_dir();
    // The planner node's own library, as the cell plans: the published sequence, re-planned
    // only after a deviation.
    let model = sequence::Model::builtin();
    let planner = CellPlanner::new(&model, "choice_medoid", true, key, &items).expect("planned");
    let mut planner = planner.asked(key);
    Some(run_order(
        &config,
        &catalog,
        key,
        &items,
        &mut planner,
        &mut NoObserver,
    ))
}

/// The bleach cleansers of `out`: both in the box, and upright if `upright`.
fn assert_bleach(out: &EpisodeOutcome, upright: bool) {
    let bleach: Vec<_> = out
        .objects
        .iter()
        .filter(|o| o.name == "021 bleach cleanser")
        .collect();
    assert_eq!(bleach.len(), 2);
    for b in bleach {
        let up = convert::pose(&b.pose).rotation * Vector::Z;
        assert!(b.in_box, "bleach not in the box: {b:?}");
        assert!(!upright || up.z.abs() > 0.99, "bleach not upright: {b:?}");
    }
}

/// `out` ended DONE with nothing overloaded.
fn assert_done_and_nothing_overloaded(out: &EpisodeOutcome) {
    assert_eq!(out.outcome, OrderOutcome::Done, "{:?}", out.outside_box());
    assert!(
        out.violations().is_empty(),
        "overloaded: {:?}",
        out.violations()
    );
}

/// p11_s1 (14 objects, two bleach cleansers, mustard and cracker box among them): at least 12
/// in the box, the bleach cleansers among them.
#[test]
fn scene_p11_s1_packs_at_least_12_of_14_the_bleach_among_them() {
    let Some(out) = pack_scene("p11_s1") else {
        return;
    };
    assert_eq!(out.objects.len(), 14);
    let (in_box, _) = out.in_box_count();
    assert!(in_box >= 12, "{in_box} of 14 in the box: {:?}", out.outcome);
    assert_bleach(&out, false);
}

/// The target: the order ends DONE, all 14 in the box, both bleach cleansers upright (the
/// cracker box stands along the side wall, the two bleach cleansers beside each other at
/// the arm's wall).
#[test]
fn scene_p11_s1_packs_completely_with_the_bleach_upright() {
    let Some(out) = pack_scene("p11_s1") else {
        return;
    };
    assert_eq!(out.outcome, OrderOutcome::Done, "{:?}", out.outside_box());
    assert!(out.outside_box().is_empty(), "{:?}", out.outside_box());
    assert_bleach(&out, true);
}

/// p10_s2 (13 objects): an egg carton, two breads and a banana under a heavy order, three
/// master chef cans and two bleach cleansers. Every object in the box, nothing overloaded.
#[test]
fn scene_p10_s2_packs_egg_carton_bread_and_banana_with_the_cans_and_crushes_nothing() {
    let Some(out) = pack_scene("p10_s2") else {
        return;
    };
    assert_eq!(out.objects.len(), 13);
    assert_done_and_nothing_overloaded(&out);
    for name in ["100 half egg carton", "101 bread", "011 banana"] {
        assert!(
            out.objects.iter().any(|o| o.name == name && o.in_box),
            "{name}"
        );
    }
    assert_bleach(&out, false);
}

/// p11_s7 (12 objects): two bleach cleansers and two egg cartons in a box that has room above
/// the rim for the cartons only if a bleach cleanser lies down. Every object in the box, the
/// order DONE, nothing overloaded.
#[test]
fn scene_p11_s7_leaves_two_egg_cartons_room_beside_the_bleach() {
    let Some(out) = pack_scene("p11_s7") else {
        return;
    };
    assert_eq!(out.objects.len(), 12);
    assert_done_and_nothing_overloaded(&out);
    let cartons = out
        .objects
        .iter()
        .filter(|o| o.name == "100 half egg carton");
    assert!(cartons.clone().count() == 2 && cartons.clone().all(|o| o.in_box));
    assert_bleach(&out, false);
}
