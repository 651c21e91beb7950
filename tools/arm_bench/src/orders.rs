//! The orders the bench packs: BoxED scenes (each table's objects, laid out as on its table, with
//! the person's own order) and orders drawn like them.

use catalog::Catalog;
use cell_world::cell::Layout;
use cell_world::scene::SceneTable;
use rand::{seq::SliceRandom, Rng, SeedableRng};
use std::path::{Path, PathBuf};

/// One order of a packing run: its items (on the table in this order), how they lie there, and
/// for BoxED scenes the order the person packed them in and the scene itself (for the replay).
pub struct BenchOrder {
    pub id: String,
    pub items: Vec<String>,
    pub layout: Layout,
    /// The scene's table, to lay out another order of the same items (the planner's sequence).
    pub table: Option<SceneTable>,
    /// The scene's folder, as arm_sim's `scene` parameter takes it.
    pub scene_dir: Option<PathBuf>,
    pub people: Option<Vec<String>>,
    pub scene: Option<boxed::dataset::Scene>,
}

/// `n` scenes spread evenly over a BoxED dataset, each as its table's objects in its layout.
pub fn scene_orders(
    dir: &Path,
    n: usize,
    held_out: bool,
    catalog: &Catalog,
) -> anyhow::Result<Vec<BenchOrder>> {
    let scenes = boxed::dataset::load_dataset(dir, Default::default())?;
    let n = n.min(scenes.len());
    let picked: Vec<usize> = (0..n).map(|i| i * scenes.len() / n).collect();
    let chosen: Vec<usize> = if held_out {
        (0..scenes.len()).filter(|i| !picked.contains(i)).collect()
    } else {
        picked
    };
    chosen
        .into_iter()
        .map(|i| {
            let scene = &scenes[i];
            let table = SceneTable::from_scene(scene, catalog)?;
            let items = table.items();
            let layout = table.layout_for(&items, catalog)?;
            // The person's order; a table object they never placed goes last.
            let mut people = scene.order();
            let mut left = items.clone();
            for p in &people {
                if let Some(k) = left.iter().position(|x| x == p) {
                    left.remove(k);
                }
            }
            people.extend(left);
            Ok(BenchOrder {
                scene_dir: Some(dir.join(&table.key)),
                id: table.key.clone(),
                items,
                layout,
                table: Some(table),
                people: Some(people),
                scene: Some(scene.clone()),
            })
        })
        .collect()
}

/// Orders like BoxED scenes: objects drawn at random (up to 3 copies of one), until their bounding
/// volumes reach a target drawn in 70-90% of the box volume; an object that would pass 90% is skipped.
pub fn draw_orders(catalog: &Catalog, n: usize, seed: u64) -> Vec<Vec<String>> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x5eed_0bde);
    let box_volume = catalog.box_spec.volume();
    let mut orders = Vec::with_capacity(n);
    while orders.len() < n {
        let target = rng.random_range(0.7..0.9) * box_volume;
        let mut pool: Vec<&catalog::ObjectSpec> =
            catalog.objects.iter().flat_map(|o| [o, o, o]).collect();
        pool.shuffle(&mut rng);
        let mut items = Vec::new();
        let mut volume = 0.0;
        for o in pool {
            if volume >= target {
                break;
            }
            if volume + o.volume() > 0.9 * box_volume {
                continue;
            }
            volume += o.volume();
            items.push(o.name.clone());
        }
        if volume >= 0.7 * box_volume {
            orders.push(items);
        }
    }
    orders
}
