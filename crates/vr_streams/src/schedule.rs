//! A scene as the rig would have streamed it: every message with its time since the scene
//! started, in the order to publish, all poses already in the ROS frame (`boxed::frame`).
//!
//! - `/vr/headset/pose`: the headset trajectory, when the scene has one.
//! - `/vr/controller/pose`: while carrying, the object's trajectory pose composed with the
//!   inverse of the grasp (`T_world_gripper = T_world_object * T_grasp^-1`); between carries
//!   nothing is sent: the controller holds its last pose.
//! - `/vr/controller/grip`: `true` (closed) at each pick-up, `false` at each release.
//! - `/demo/pick` at a carry's first sample (the object's pose then); `/demo/place` at its last
//!   sample (the placement's recorded place pose). A re-placement (an id placed again) has no
//!   trajectory of its own: its `/demo/place` comes 1 ms after the placement before it.
//! - `/demo/scene` first, announcing how many messages each topic will carry.

use boxed::dataset::{Placement, Scene};
use boxed::frame::Rigid;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::PoseStamped;
use packing_msgs::msg::{DemoEvent, DemoObject, DemoScene};
use packing_msgs::std_msgs::{Bool, Header};
use packing_msgs::topics;
use std::collections::HashSet;

pub const HEADSET: &str = topics::VR_HEADSET.name;
pub const CONTROLLER: &str = topics::VR_CONTROLLER.name;
pub const GRIP: &str = topics::VR_GRIP.name;
pub const SCENE: &str = topics::DEMO_SCENE.name;
pub const PICK: &str = topics::DEMO_PICK.name;
pub const PLACE: &str = topics::DEMO_PLACE.name;
pub const FRAME: &str = "world";

/// The topics a scene streams on after `/demo/scene`, in a fixed order.
pub const STREAM_TOPICS: [&str; 5] = [HEADSET, CONTROLLER, GRIP, PICK, PLACE];

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Headset(PoseStamped),
    Controller(PoseStamped),
    Grip(Bool),
    Pick(DemoEvent),
    Place(DemoEvent),
}

impl Item {
    pub fn topic(&self) -> &'static str {
        match self {
            Item::Headset(_) => HEADSET,
            Item::Controller(_) => CONTROLLER,
            Item::Grip(_) => GRIP,
            Item::Pick(_) => PICK,
            Item::Place(_) => PLACE,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Timed {
    /// Nanoseconds since the scene started.
    pub t: u64,
    pub item: Item,
}

/// One scene, ready to publish.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    pub scene: DemoScene,
    pub items: Vec<Timed>,
    /// Time of the last item, ns.
    pub duration: u64,
}

fn ms_to_ns(ms: f64) -> u64 {
    if ms.is_finite() && ms > 0.0 {
        (ms * 1e6).round() as u64
    } else {
        0
    }
}

fn header(base: i64, t: u64) -> Header {
    Header {
        stamp: Time::from_nanos(base + t as i64),
        frame_id: FRAME.into(),
    }
}

/// The replay of `scene` (loaded with trajectories), stamps counted from `base` (ns).
pub fn replay(scene: &Scene, base: i64) -> Replay {
    let key = scene.key();
    let mut items: Vec<Timed> = Vec::new();
    let event = |index: usize, p: &Placement, t: u64, pose: &Rigid| DemoEvent {
        header: header(base, t),
        scene_id: key.clone(),
        object: p.name.clone(),
        instance: p.instance,
        id: p.id.clone(),
        index: index as u32,
        pose: pose.to_pose(),
        grasp: Rigid::from_unity(&p.pick).to_pose(),
    };
    let mut seen = HashSet::new();
    let mut last_place: Option<u64> = None;
    for (index, p) in scene.placements.iter().enumerate() {
        let first = seen.insert(p.id.as_str());
        let samples = if first {
            scene
                .trajectories
                .iter()
                .find(|t| t.id == p.id)
                .map(|t| t.samples.as_slice())
                .unwrap_or(&[])
        } else {
            &[]
        };
        // Where the object was let go: BoxED stores the position box-normalised.
        let place_pose = Rigid::from_unity(&p.place_world());
        let mut place_at = last_place.map_or(0, |t| t + 1_000_000);
        if let (Some(start), Some(end)) = (samples.first(), samples.last()) {
            let t0 = ms_to_ns(start.time_ms);
            let grasp_inverse = Rigid::from_unity(&p.pick).inverse();
            items.push(Timed {
                t: t0,
                item: Item::Pick(event(index, p, t0, &Rigid::from_unity(&start.pose))),
            });
            items.push(Timed {
                t: t0,
                item: Item::Grip(Bool { data: true }),
            });
            for s in samples {
                let t = ms_to_ns(s.time_ms);
                let gripper = Rigid::from_unity(&s.pose).compose(&grasp_inverse);
                items.push(Timed {
                    t,
                    item: Item::Controller(PoseStamped {
                        header: header(base, t),
                        pose: gripper.to_pose(),
                    }),
                });
            }
            let t1 = ms_to_ns(end.time_ms);
            items.push(Timed {
                t: t1,
                item: Item::Grip(Bool { data: false }),
            });
            place_at = place_at.max(t1);
        }
        items.push(Timed {
            t: place_at,
            item: Item::Place(event(index, p, place_at, &place_pose)),
        });
        last_place = Some(place_at);
    }
    for s in scene.camera.iter().flatten() {
        let t = ms_to_ns(s.time_ms);
        items.push(Timed {
            t,
            item: Item::Headset(PoseStamped {
                header: header(base, t),
                pose: Rigid::from_unity(&s.pose).to_pose(),
            }),
        });
    }
    // Stable: what happens at one instant keeps the order above (pick, grip, poses, release).
    items.sort_by_key(|i| i.t);
    let counts = STREAM_TOPICS
        .iter()
        .map(|topic| items.iter().filter(|i| i.item.topic() == *topic).count() as u32)
        .collect();
    let objects = scene
        .initial_objects
        .iter()
        .map(|o| DemoObject {
            name: o.name.clone(),
            instance: o.instance,
            raw_id: o.raw_name.clone(),
            pose: Rigid::from_unity(&o.pose).to_pose(),
        })
        .collect();
    Replay {
        scene: DemoScene {
            header: header(base, 0),
            scene_id: key.clone(),
            participant: format!("p{}", scene.participant),
            objects,
            topics: STREAM_TOPICS.iter().map(|s| s.to_string()).collect(),
            counts,
        },
        duration: items.last().map_or(0, |i| i.t),
        items,
    }
}

/// The scenes to replay: `names` (`p10_s1`, ...; empty = every scene folder of `dataset`,
/// sorted by participant then scene).
pub fn scene_dirs(
    dataset: &std::path::Path,
    names: &[String],
) -> std::io::Result<Vec<std::path::PathBuf>> {
    if !names.is_empty() {
        return Ok(names.iter().map(|n| dataset.join(n)).collect());
    }
    let mut dirs: Vec<(u32, u32, std::path::PathBuf)> = std::fs::read_dir(dataset)?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_str()?.to_string();
            let (p, s) = name.strip_prefix('p')?.split_once("_s")?;
            Some((p.parse().ok()?, s.parse().ok()?, e.path()))
        })
        .filter(|(_, _, p)| p.is_dir())
        .collect();
    dirs.sort();
    Ok(dirs.into_iter().map(|(_, _, p)| p).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use boxed::dataset::{self, LoadOptions};

    #[test]
    fn a_shared_scene_streams_as_the_rig_would() {
        let Some(dir) = crate::shared_dataset() else {
            return;
        };
        let scene =
            dataset::load_scene(&dir.join("p10_s1"), LoadOptions { trajectories: true }).unwrap();
        let r = replay(&scene, 1_000_000_000);
        assert_eq!(r.scene.scene_id, "p10_s1");
        assert_eq!(r.scene.participant, "p10");
        assert_eq!(r.scene.objects.len(), scene.initial_objects.len());
        let count = |topic: &str| {
            let on_topic = r.items.iter().filter(|i| i.item.topic() == topic);
            on_topic.count() as u32
        };
        for (topic, announced) in r.scene.topics.iter().zip(&r.scene.counts) {
            assert_eq!(count(topic), *announced, "{topic}");
        }
        assert_eq!(count(PLACE) as usize, scene.placements.len());
        assert_eq!(count(PICK) as usize, scene.order().len());
        assert_eq!(
            count(HEADSET) as usize,
            scene.camera.as_ref().unwrap().len()
        );
        let samples: usize = scene.trajectories.iter().map(|t| t.samples.len()).sum();
        assert_eq!(count(CONTROLLER) as usize, samples);
        assert!(r.items.windows(2).all(|w| w[0].t <= w[1].t));
        // The places, first placement of each id, give the packing order.
        let mut seen = HashSet::new();
        let order: Vec<String> = r
            .items
            .iter()
            .filter_map(|i| match &i.item {
                Item::Place(e) if seen.insert(e.id.clone()) => Some(e.object.clone()),
                _ => None,
            })
            .collect();
        assert_eq!(order, scene.order());
        // Grip closes at each pick and opens at each release, alternating.
        let grips: Vec<bool> = r
            .items
            .iter()
            .filter_map(|i| match &i.item {
                Item::Grip(b) => Some(b.data),
                _ => None,
            })
            .collect();
        assert!(grips.chunks(2).all(|c| c == [true, false]));
        // While carrying, gripper * grasp = the object's pose.
        let first = &scene.trajectories[0];
        let p = scene.placements.iter().find(|p| p.id == first.id).unwrap();
        let Item::Controller(c) = &r
            .items
            .iter()
            .find(|i| matches!(i.item, Item::Controller(_)))
            .unwrap()
            .item
        else {
            unreachable!()
        };
        let object = Rigid::from_unity(&first.samples[0].pose);
        let q = c.pose.orientation.clone();
        let back = {
            let g = Rigid::from_unity(&p.pick);
            let gripper = object.compose(&g.inverse());
            gripper.compose(&g)
        };
        assert!((back.translation[2] - object.translation[2]).abs() < 1e-9);
        assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-9);
        assert_eq!(
            c.header.stamp.as_nanos(),
            1_000_000_000 + ms_to_ns(first.samples[0].time_ms) as i64
        );
    }
}
