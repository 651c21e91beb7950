//! Demonstrations from recorded bags: each scene's packing order rebuilt from `/demo/scene` and
//! `/demo/place`, the same [`boxed::Demonstration`]s the BoxED loader gives, so training
//! from bags and from the JSON files gives the same model.
//!
//! A scene starts with its `/demo/scene` message; its order is the first placement of each
//! placement id (re-placements do not pack an object twice). Scenes are sorted like the
//! dataset loader sorts them (participant, then scene number); a scene recorded twice counts
//! once (the last recording wins).

use crate::cdr::from_cdr;
use crate::reader::{find_bags, read_bag};
use anyhow::{bail, Context as _, Result};
use boxed::dataset::from_box_centre;
use boxed::Demonstration;
use packing_msgs::msg::{DemoEvent, DemoScene};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

pub const SCENE_TOPIC: &str = packing_msgs::topics::DEMO_SCENE.name;
pub const PLACE_TOPIC: &str = packing_msgs::topics::DEMO_PLACE.name;

struct Building {
    demo: Demonstration,
    seen: HashSet<String>,
}

/// Every demonstration in the bags under `dir` (a bag directory or a folder of them).
pub fn demonstrations_from_bags(dir: &Path) -> Result<Vec<Demonstration>> {
    let bags = find_bags(dir)?;
    if bags.is_empty() {
        bail!(
            "{}: no bag here (no metadata.yaml or .mcap file)",
            dir.display()
        );
    }
    let mut scenes: BTreeMap<(u64, u64, String), Demonstration> = BTreeMap::new();
    for bag in &bags {
        let mut current: Option<Building> = None;
        let finish = |b: Option<Building>, scenes: &mut BTreeMap<_, _>| {
            if let Some(b) = b {
                scenes.insert(sort_key(&b.demo.scene), b.demo);
            }
        };
        for file in read_bag(bag)? {
            for m in &file.messages {
                if m.topic == SCENE_TOPIC {
                    let scene: DemoScene = from_cdr(&m.data).with_context(|| {
                        format!("{}: a {SCENE_TOPIC} message", file.path.display())
                    })?;
                    finish(current.take(), &mut scenes);
                    current = Some(Building {
                        demo: Demonstration {
                            participant: scene.participant,
                            scene: scene.scene_id,
                            objects: Vec::new(),
                            table: scene
                                .objects
                                .iter()
                                .map(|o| {
                                    let p = &o.pose.position;
                                    (o.name.clone(), from_box_centre([p.x, p.y, p.z]))
                                })
                                .collect(),
                        },
                        seen: HashSet::new(),
                    });
                } else if m.topic == PLACE_TOPIC {
                    let place: DemoEvent = from_cdr(&m.data).with_context(|| {
                        format!("{}: a {PLACE_TOPIC} message", file.path.display())
                    })?;
                    match &mut current {
                        Some(b) if b.demo.scene == place.scene_id => {
                            if b.seen.insert(place.id.clone()) {
                                b.demo.objects.push(place.object);
                            }
                        }
                        _ => bail!(
                            "{}: a {PLACE_TOPIC} of scene {:?} outside that scene (its {SCENE_TOPIC} \
                             is missing)",
                            file.path.display(),
                            place.scene_id
                        ),
                    }
                }
            }
        }
        finish(current.take(), &mut scenes);
    }
    if scenes.is_empty() {
        bail!("{}: the bags hold no {SCENE_TOPIC} message", dir.display());
    }
    Ok(scenes.into_values().collect())
}

/// `p10_s3` sorts as (10, 3); other names after, by name.
fn sort_key(scene: &str) -> (u64, u64, String) {
    let parsed = scene.strip_prefix('p').and_then(|r| {
        let (p, s) = r.split_once("_s")?;
        Some((p.parse().ok()?, s.parse().ok()?))
    });
    match parsed {
        Some((p, s)) => (p, s, String::new()),
        None => (u64::MAX, u64::MAX, scene.to_string()),
    }
}
