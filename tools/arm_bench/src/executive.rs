//! Orders packed by the executor's own library (`arm_executive`) against the simulated
//! hardware (`arm_hardware`) in-process: the `executor` node's code path without DDS, seeing
//! only the joints and the frames, with the placement library as the placer and the planner
//! node's library as the planner.

use crate::CellPlanner;
use arm_episode::episode::{
    honest, object_outcome, BoxFull, EpisodeConfig, EpisodeOutcome, OrderFailure, OrderOutcome,
};
use arm_executive::controllers::Gripped;
use arm_executive::order::{self, OrderObjects, Packing};
use arm_executive::seen::BoxSeen;
use arm_executive::{Controllers, PickPlace, Seen, Stopped};
use arm_hardware::{Ended, FollowError, SimArm};
use arm_kinematics::kinematics::BUILTIN_CELL_URDF;
use arm_kinematics::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use arm_kinematics::{cell_frame, Kinematics, Pose, Speeds};
use catalog::Catalog;
use cell_world::cell::Cell;
use packing_msgs::srv::{
    NextObjectRequest, NextObjectResponse, PlaceObjectRequest, PlaceObjectResponse,
};

/// The simulated arm as its controllers: each call steps the world until it ends.
struct InProcess {
    sim: SimArm,
}

/// Longest a controller call may take (simulated s).
const TIMEOUT: f64 = 60.0;

impl InProcess {
    fn until<T>(&mut self, mut ended: impl FnMut(Ended) -> Option<T>) -> Result<T, Stopped> {
        for _ in 0..(TIMEOUT / self.sim.cell.dt) as usize {
            if let Some(out) = self.sim.step().into_iter().find_map(&mut ended) {
                return Ok(out);
            }
        }
        Err(Stopped::Lost("no end within 60 s".into()))
    }
}

impl Controllers for InProcess {
    fn follow(&mut self, trajectory: arm_hardware::Trajectory) -> Result<(), Stopped> {
        self.sim
            .follow(trajectory)
            .map_err(|e| Stopped::Refused(e.to_string()))?;
        let end = self.until(|e| match e {
            Ended::Follow(r) => Some(r),
            _ => None,
        })?;
        end.map_err(|e| match e {
            FollowError::PathToleranceViolated(m) | FollowError::GoalToleranceViolated(m) => {
                Stopped::Blocked(m)
            }
            other => Stopped::Refused(other.to_string()),
        })
    }

    fn grip(&mut self, position: f64, max_effort: f64) -> Result<Gripped, Stopped> {
        self.sim.grip(position, max_effort);
        self.until(|e| match e {
            Ended::Grip(r) => Some(Gripped {
                position: r.position,
                stalled: r.stalled,
                reached_goal: r.reached_goal,
            }),
            _ => None,
        })
    }

    fn wait(&mut self, seconds: f64) -> Result<(), Stopped> {
        for _ in 0..(seconds / self.sim.cell.dt) as usize {
            self.sim.step();
        }
        Ok(())
    }

    fn see(&mut self) -> Seen {
        let names = self.sim.joint_names();
        let joints = names
            .into_iter()
            .zip(self.sim.positions().iter().copied())
            .collect();
        // Named as /tf names them.
        let frames = self.sim.cell.frames().into_iter();
        let frames = frames
            .map(|(id, p)| (packing_msgs::object_frame_id(&id), pose(&p)))
            .collect();
        Seen { joints, frames }
    }
}

fn pose(p: &cell_world::FramePose) -> Pose {
    let ([x, y, z], [qx, qy, qz, qw]) = (p.position, p.orientation);
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz)),
    )
}

/// The planner node's library, asked as `/next_object` is.
struct Asked<'a>(&'a CellPlanner);

impl order::Planner for Asked<'_> {
    fn next_object(&mut self, request: &NextObjectRequest) -> Result<NextObjectResponse, String> {
        Ok(self.0.next_object(request))
    }
}

/// The placement library, answering as `/place_object` does.
struct Library(placement::service::Placer);

impl order::Placer for Library {
    fn place_object(
        &mut self,
        request: &PlaceObjectRequest,
    ) -> Result<PlaceObjectResponse, String> {
        Ok(place_service::respond(&self.0, request))
    }
}

/// Packs `items` (laid out on the table in this order, as the hardware lays out a sequence)
/// through the executive; the outcome as the simulation's referee judges it.
pub fn pack(
    order_id: &str,
    items: &[String],
    config: &EpisodeConfig,
    catalog: &Catalog,
    planner: &CellPlanner,
) -> Result<EpisodeOutcome, String> {
    let cell = Cell::new(&config.cell, catalog, items).map_err(|e| e.to_string())?;
    let placer =
        placement::service::Placer::new(catalog.clone(), config.cell.clone(), config.place.clone())
            .map_err(|e| e.to_string())?;
    let kinematics = Kinematics::builtin().map_err(|e| e.to_string())?;
    let executive = PickPlace {
        kinematics: &kinematics,
        speeds: Speeds::default(),
        rate_hz: 50.0,
    };
    let floor = cell_frame(BUILTIN_CELL_URDF, "box").map_err(|e| e.to_string())?;
    let max = config.place.max_above_rim;
    let mut packing = Packing {
        executive: &executive,
        order_id,
        planner: &mut Asked(planner),
        placer: &mut Library(placer),
        catalog,
        the_box: BoxSeen {
            floor,
            inner: catalog.box_spec.inner,
        },
        max_above_rim: max,
    };
    let order = OrderObjects::of(items, catalog)?;
    let mut arm = InProcess {
        sim: SimArm::new(cell),
    };
    let mut placed = Vec::new();
    let end = packing.pack(&mut arm, &order, &mut placed);
    let _ = arm.wait(config.final_settle);
    let sim = &arm.sim;
    let rest = (0..items.len()).filter(|i| !placed.contains(i));
    let objects: Vec<_> = placed
        .iter()
        .copied()
        .chain(rest)
        .map(|i| {
            object_outcome(&sim.cell, &sim.monitor, i, placed.contains(&i), max, |_| {
                None
            })
        })
        .collect();
    let outcome = match end {
        Ok(()) => honest(OrderOutcome::Done, &objects),
        Err(e) => OrderOutcome::Failed(failure_of(e)),
    };
    Ok(EpisodeOutcome {
        order_id: order_id.to_string(),
        outcome,
        objects,
        fragile: sim.monitor.peaks(&sim.cell),
        sim_time: sim.cell.time,
        steps: sim.cell.steps,
    })
}

/// The executive's failure as the episode's.
fn failure_of(e: order::OrderFailure) -> OrderFailure {
    match e {
        order::OrderFailure::BoxFull {
            left,
            packed,
            total,
        } => OrderFailure::BoxFull(BoxFull {
            left_out: left.into_iter().map(|id| (id, None)).collect(),
            other_reasons: Vec::new(),
            packed,
            total,
        }),
        order::OrderFailure::Arm(e) => OrderFailure::Arm(e),
        order::OrderFailure::Planner(e) => OrderFailure::Planner(e),
        order::OrderFailure::Placer(e) => OrderFailure::Placer(e),
        order::OrderFailure::Interrupted(e) => OrderFailure::Interrupted(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_executive_packs_an_order_through_the_controllers_seeing_only_joints_and_frames() {
        let catalog = Catalog::builtin();
        let items: Vec<String> = [
            "004 sugar box",
            "005 tomato soup can",
            "013 apple",
            "007 tuna fish can",
        ]
        .map(String::from)
        .to_vec();
        let model = sequence::Model::builtin();
        let planner = CellPlanner::new(&model, "choice_medoid", true, "x", &items).expect("a plan");
        let config = EpisodeConfig::default();
        let out = pack("x", planner.sequence(), &config, &catalog, &planner).expect("a cell");
        assert_eq!(out.outcome, OrderOutcome::Done);
        assert!(
            out.objects.iter().all(|o| o.placed && o.in_box),
            "{:?}",
            out.outside_box()
        );
        assert!(out.violations().is_empty());
    }
}
