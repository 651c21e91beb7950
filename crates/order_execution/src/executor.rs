//! The node's step: one `/packing_sequence` in; the order's final `/order_status` and its
//! `/placements` out. The node's `main.rs` only moves messages between DDS and this type.
//!
//! [`Executor::execute`] chooses the table layout (a BoxED scene's table when the `scene`
//! parameter names one, else the automatic layout), runs the order ([`run_order_placing`]) with the
//! planner behind [`NextObject`], keeps simulated time running on across orders (so `/clock` never
//! goes back), and maps the outcome to messages: FAILED with the reason or DONE, and one
//! `PlacementResult` per object whose `note` says where it is (in the box, below the rim or how
//! far above it, turned by a regrasp, or why it is not in the box).

use arm_episode::episode::{
    run_order_placing, EpisodeConfig, EpisodeOutcome, ObjectOutcome, Observer, OrderFailure,
    OrderOutcome, Snapshot,
};
use arm_episode::next_object::NextObject;
use arm_episode::place::PlaceObject;
use catalog::Catalog;
use cell_world::scene::SceneTable;
use cell_world::FramePose;
use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs;
use packing_msgs::msg::{OrderStatus, PlacementResult};
use packing_msgs::object_frame_id as tf_frame_id;

/// Executes orders one after another in fresh cells.
pub struct Executor {
    pub config: EpisodeConfig,
    pub catalog: Catalog,
    /// The BoxED table orders are laid out as, if any.
    pub scene: Option<SceneTable>,
    /// Simulated time (s) at which the next order starts.
    sim_offset: f64,
}

/// What one order did.
#[derive(Debug, Clone)]
pub struct Execution {
    /// The final state (`OrderStatus::DONE` or `FAILED`), the reason and its code
    /// (`OrderStatus::REASON_*`).
    pub state: u8,
    pub reason: String,
    pub reason_code: u8,
    /// One per object: packed ones in packing order, then those left on the table.
    pub placements: Vec<PlacementResult>,
    /// The episode, when it ran (not when the layout was impossible).
    pub outcome: Option<EpisodeOutcome>,
    /// One line for the log.
    pub summary: String,
}

impl Executor {
    pub fn new(config: EpisodeConfig, catalog: Catalog, scene: Option<SceneTable>) -> Executor {
        Executor {
            config,
            catalog,
            scene,
            sim_offset: 0.0,
        }
    }

    /// Simulated time (s) at which the next order starts: add it to a [`Snapshot`]'s time.
    pub fn sim_offset(&self) -> f64 {
        self.sim_offset
    }

    /// How orders are laid out on the table, for the log.
    pub fn layout_note(&self) -> String {
        self.scene
            .as_ref()
            .map_or("automatically".to_string(), |t| {
                format!("as on the table of {}", t.key)
            })
    }

    /// Runs one order: `objects` are the items laid out on the table.
    pub fn execute(
        &mut self,
        order_id: &str,
        objects: &[String],
        planner: &mut dyn NextObject,
        placer: &mut dyn PlaceObject,
        observer: &mut dyn Observer,
    ) -> Execution {
        let mut config = self.config.clone();
        if let Some(table) = &self.scene {
            match table.layout_for(objects, &self.catalog) {
                Ok(layout) => config.cell.layout = layout,
                Err(e) => {
                    return Execution {
                        state: OrderStatus::FAILED,
                        reason: e.to_string(),
                        reason_code: OrderStatus::REASON_INVALID_ORDER,
                        placements: Vec::new(),
                        outcome: None,
                        summary: format!("failed {order_id}: {e}"),
                    }
                }
            }
        }
        let start = std::time::Instant::now();
        let out = run_order_placing(
            &config,
            &self.catalog,
            order_id,
            objects,
            planner,
            placer,
            observer,
        );
        self.sim_offset += out.sim_time;
        let (in_box, below) = out.in_box_count();
        let (state, reason, reason_code, summary) = match &out.outcome {
            OrderOutcome::Done => (
                OrderStatus::DONE,
                String::new(),
                OrderStatus::REASON_NONE,
                format!(
                    "done {order_id}: {in_box} of {} objects in the box ({below} below the rim), {} fragile overloads, {:.1} s simulated in {:.2} s",
                    out.objects.len(),
                    out.violations().len(),
                    out.sim_time,
                    start.elapsed().as_secs_f64()
                ),
            ),
            OrderOutcome::Failed(failure) => (
                OrderStatus::FAILED,
                failure.to_string(),
                reason_code(failure),
                format!("failed {order_id}: {failure}"),
            ),
        };
        Execution {
            state,
            reason,
            reason_code,
            placements: placement_results(&out, self.config.place.max_above_rim),
            outcome: Some(out),
            summary,
        }
    }
}

/// Why the planner stops answering for an order canceled on request (`/orders/cancel`).
pub const CANCELED: &str = "canceled on request";

impl Executor {
    /// An order stopped on request after the object in hand (its planner answered
    /// [`CANCELED`]): CANCELED, what is in the box stays and every placement still goes out.
    pub fn canceled(&self, mut done: Execution) -> Execution {
        let Some(out) = &done.outcome else {
            return done;
        };
        let max = self.config.place.max_above_rim;
        done.placements = placements_of(out, Ending::Canceled, max);
        let in_box = done.placements.iter().filter(|p| p.in_box).count();
        let total = done.placements.len();
        done.state = OrderStatus::CANCELED;
        done.reason_code = OrderStatus::REASON_CANCELED;
        done.reason =
            format!("{CANCELED}: {in_box} of {total} objects in the box, the rest on the table");
        done.summary = format!("canceled {}: {}", out.order_id, done.reason);
        done
    }
}

/// The `OrderStatus` reason code of a failure.
pub fn reason_code(failure: &OrderFailure) -> u8 {
    match failure {
        OrderFailure::InvalidOrder(_) => OrderStatus::REASON_INVALID_ORDER,
        OrderFailure::BoxFull(_) => OrderStatus::REASON_BOX_FULL,
        OrderFailure::OutsideTheBox(_) => OrderStatus::REASON_OUTSIDE_THE_BOX,
        OrderFailure::Setup(_) | OrderFailure::Arm(_) => OrderStatus::REASON_ARM_FAILED,
        OrderFailure::Planner(_) => OrderStatus::REASON_PLANNER_FAILED,
        OrderFailure::Placer(_) => OrderStatus::REASON_PLACER_FAILED,
        OrderFailure::Canceled(_) => OrderStatus::REASON_CANCELED,
        OrderFailure::Interrupted(_) => OrderStatus::REASON_INTERRUPTED,
    }
}

/// How an order ended, for what its placements say of the objects it did not pack.
#[derive(Clone, Copy)]
enum Ending<'a> {
    Done,
    Failed(&'a OrderFailure),
    Canceled,
}

pub use place_service::pose_msg;

/// A pose as a transform message.
pub fn transform_msg(p: &FramePose) -> geometry_msgs::Transform {
    let geometry_msgs::Pose {
        position,
        orientation,
    } = pose_msg(p);
    geometry_msgs::Transform {
        translation: geometry_msgs::Vector3 {
            x: position.x,
            y: position.y,
            z: position.z,
        },
        rotation: orientation,
    }
}

/// Every frame of a snapshot as `/tf` transforms (parent `world`), stamped `stamp`.
pub fn transforms(s: &Snapshot, stamp: &Time) -> Vec<geometry_msgs::TransformStamped> {
    s.frames
        .iter()
        .map(|(id, pose)| geometry_msgs::TransformStamped {
            header: packing_msgs::std_msgs::Header {
                stamp: stamp.clone(),
                frame_id: "world".into(),
            },
            child_frame_id: tf_frame_id(id),
            transform: transform_msg(pose),
        })
        .collect()
}

/// Simulated seconds as a stamp.
pub fn sim_time(seconds: f64) -> Time {
    Time::from_nanos((seconds * 1e9).round() as i64)
}

/// One message per object: packed ones in packing order, then those left on the table.
pub fn placement_results(out: &EpisodeOutcome, max_above_rim: f64) -> Vec<PlacementResult> {
    let ending = match &out.outcome {
        OrderOutcome::Failed(r) => Ending::Failed(r),
        OrderOutcome::Done => Ending::Done,
    };
    placements_of(out, ending, max_above_rim)
}

fn placements_of(out: &EpisodeOutcome, ending: Ending, max_above_rim: f64) -> Vec<PlacementResult> {
    out.objects
        .iter()
        .enumerate()
        .map(|(index, o)| message(&out.order_id, index, o, ending, max_above_rim))
        .collect()
}

/// The message of a placed object that has settled, `index` in the packing order of `order_id`.
pub fn placement_result(
    order_id: &str,
    index: usize,
    o: &ObjectOutcome,
    max_above_rim: f64,
) -> PlacementResult {
    message(order_id, index, o, Ending::Done, max_above_rim)
}

fn message(
    order_id: &str,
    index: usize,
    o: &ObjectOutcome,
    ending: Ending,
    max_above_rim: f64,
) -> PlacementResult {
    PlacementResult {
        stamp: Time::now(),
        order_id: order_id.to_string(),
        object: o.name.clone(),
        index: index as u32,
        pose: pose_msg(&o.pose),
        in_box: o.in_box,
        fragile_below: o.fragile_below.iter().map(|f| f.object.clone()).collect(),
        peak_load: o.fragile_below.iter().map(|f| f.peak_load).collect(),
        load_limit: o.fragile_below.iter().map(|f| f.limit).collect(),
        note: note(o, ending, max_above_rim),
    }
}

/// Where the object is, for people: in the box, below the rim or how far above it, turned by a
/// regrasp, or why it is not in the box.
fn note(o: &ObjectOutcome, ending: Ending, max_above_rim: f64) -> String {
    let frame = tf_frame_id(&o.object);
    let cm = o.above_rim * 100.0;
    let turned = if o.turned {
        ", turned onto another face (modelled regrasp)"
    } else {
        ""
    };
    match (o.placed, o.in_box) {
        (true, true) if o.below_rim => format!("frame {frame}: in the box, below the rim{turned}"),
        (true, true) => {
            format!("frame {frame}: in the box, its top {cm:.1} cm above the rim{turned}")
        }
        (true, false) if o.above_rim > max_above_rim => format!(
            "frame {frame}: placed, but its top ended {cm:.1} cm above the rim (more than {:.1} cm)",
            max_above_rim * 100.0
        ),
        (true, false) => format!("frame {frame}: placed, but ended outside the box"),
        (false, _) => match ending {
            Ending::Failed(OrderFailure::BoxFull(full))
                if full.left_out.iter().any(|(id, _)| *id == o.object) =>
            {
                format!("frame {frame}: not packed, it fit nowhere in the box")
            }
            Ending::Failed(_) => format!("frame {frame}: not packed, the order failed before it"),
            Ending::Canceled => format!("frame {frame}: not packed, the order was canceled"),
            Ending::Done => format!("frame {frame}: not packed"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm_episode::episode::NoObserver;
    use arm_episode::policy;

    fn placer() -> placement::service::Placer {
        let config = EpisodeConfig::default();
        placement::service::Placer::new(Catalog::builtin(), config.cell, config.place)
            .expect("the built-in cell")
    }

    #[test]
    fn an_order_ends_with_a_status_and_one_placement_per_object_and_the_clock_runs_on() {
        let mut ex = Executor::new(EpisodeConfig::default(), Catalog::builtin(), None);
        let items: Vec<String> = ["007 tuna fish can", "058 golf ball"]
            .map(String::from)
            .to_vec();
        let mut planner = policy::scripted(items.clone());
        let first = ex.execute("o1", &items, &mut planner, &mut placer(), &mut NoObserver);
        assert_eq!(
            (first.state, first.reason.as_str()),
            (OrderStatus::DONE, "")
        );
        assert_eq!(first.placements.len(), 2);
        for (k, p) in first.placements.iter().enumerate() {
            assert_eq!(p.index as usize, k);
            assert!(p.in_box, "{}", p.note);
            assert!(p.note.contains("in the box, below the rim"), "{}", p.note);
        }
        let offset = ex.sim_offset();
        assert!(offset > 1.0);
        // A planner that names what is not on the table fails the next order, and time runs on.
        let mut wrong =
            |_: &[String]| -> Result<Option<String>, String> { Ok(Some("013 apple".into())) };
        let second = ex.execute("o2", &items, &mut wrong, &mut placer(), &mut NoObserver);
        assert_eq!(second.state, OrderStatus::FAILED);
        assert_eq!(second.reason_code, OrderStatus::REASON_PLANNER_FAILED);
        assert!(
            second.reason.contains("none is left on the table"),
            "{}",
            second.reason
        );
        assert!(second
            .placements
            .iter()
            .all(|p| !p.in_box && p.note.contains("the order failed before it")));
        assert!(ex.sim_offset() >= offset);
    }

    #[test]
    fn a_canceled_order_keeps_what_is_in_the_box_and_says_so() {
        let mut ex = Executor::new(EpisodeConfig::default(), Catalog::builtin(), None);
        let items: Vec<String> = ["007 tuna fish can", "058 golf ball", "013 apple"]
            .map(String::from)
            .to_vec();
        let mut asked = 0;
        let mut stop_after_one = |placed: &[String]| -> Result<Option<String>, String> {
            asked += 1;
            match placed.len() {
                0 => Ok(Some(items[0].clone())),
                _ => Err(CANCELED.into()),
            }
        };
        let done = ex.execute(
            "c1",
            &items,
            &mut stop_after_one,
            &mut placer(),
            &mut NoObserver,
        );
        let out = ex.canceled(done);
        assert_eq!(asked, 2);
        assert_eq!(out.state, OrderStatus::CANCELED);
        assert_eq!(out.reason_code, OrderStatus::REASON_CANCELED);
        assert!(
            out.reason.contains("1 of 3 objects in the box"),
            "{}",
            out.reason
        );
        assert!(out.placements[0].in_box, "{}", out.placements[0].note);
        for p in &out.placements[1..] {
            assert!(
                !p.in_box && p.note.contains("the order was canceled"),
                "{}",
                p.note
            );
        }
        assert!(out.summary.starts_with("canceled c1"), "{}", out.summary);
    }

    #[test]
    fn an_item_the_scene_table_lacks_fails_the_order_before_it_runs() {
        let scene = SceneTable {
            key: "p1_s1".into(),
            objects: vec![("018 plum".to_string(), [0.0, 1.0])],
        };
        let mut ex = Executor::new(EpisodeConfig::default(), Catalog::builtin(), Some(scene));
        let items = vec!["058 golf ball".to_string()];
        let mut planner = policy::scripted(items.clone());
        let out = ex.execute("o", &items, &mut planner, &mut placer(), &mut NoObserver);
        assert_eq!(out.state, OrderStatus::FAILED);
        assert_eq!(out.reason_code, OrderStatus::REASON_INVALID_ORDER);
        assert!(
            out.reason.contains("not on the table of scene p1_s1"),
            "{}",
            out.reason
        );
        assert!(out.outcome.is_none());
        assert_eq!(ex.sim_offset(), 0.0);
    }
}
