//! The executive against the simulated hardware in-process, with the placement library as the
//! placer: the same code the executor node runs over DDS.

use super::*;
use crate::controllers::Gripped;
use crate::seen::BoxSeen;
use arm_hardware::{Ended, FollowError, SimArm};
use arm_kinematics::nalgebra::{Quaternion, Translation3, UnitQuaternion};
use arm_kinematics::{cell_frame, Kinematics, Pose, Speeds};
use cell_world::cell::{Cell, CellConfig};
use packing_msgs::srv::PlaceObjectResponse;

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
    fn follow(&mut self, trajectory: joint_trajectory::Trajectory) -> Result<(), Stopped> {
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

/// A planner that plays `sequence` back.
struct Scripted(Vec<String>);

impl order::Planner for Scripted {
    fn next_object(&mut self, placed: &[String]) -> Result<(Option<String>, Vec<String>), String> {
        let mut left = self.0.clone();
        for p in placed {
            if let Some(k) = left.iter().position(|s| s == p) {
                left.remove(k);
            }
        }
        let next = (!left.is_empty()).then(|| left.remove(0));
        Ok((next, left))
    }
}

/// The placement library as the placer.
struct Library(placement::service::Placer);

impl order::Placer for Library {
    fn place_object(
        &mut self,
        request: &packing_msgs::srv::PlaceObjectRequest,
    ) -> Result<PlaceObjectResponse, String> {
        Ok(place_service::respond(&self.0, request))
    }
}

#[test]
fn the_executive_packs_an_order_through_the_controllers_seeing_only_joints_and_frames() {
    let catalog = catalog::Catalog::builtin();
    let items: Vec<String> = [
        "004 sugar box",
        "005 tomato soup can",
        "013 apple",
        "007 tuna fish can",
    ]
    .map(String::from)
    .to_vec();
    let config = CellConfig::default();
    let cell = Cell::new(&config, &catalog, &items).expect("a cell");
    let mut arm = InProcess {
        sim: SimArm::new(cell),
    };
    let placer = placement::service::Placer::new(catalog.clone(), config, Default::default());
    let kinematics = Kinematics::builtin().expect("the URDF");
    let executive = PickPlace {
        kinematics: &kinematics,
        speeds: Speeds::default(),
        rate_hz: 50.0,
    };
    let floor = cell_frame(arm_kinematics::kinematics::BUILTIN_CELL_URDF, "box").expect("a box");
    let mut packing = order::Packing {
        executive: &executive,
        planner: &mut Scripted(items.clone()),
        placer: &mut Library(placer.expect("the placer")),
        catalog: &catalog,
        the_box: BoxSeen {
            floor,
            inner: catalog.box_spec.inner,
        },
        max_above_rim: 0.1,
    };
    let order = order::OrderObjects::of(&items, &catalog).expect("catalog items");
    let mut placed = Vec::new();
    let end = packing.pack(&mut arm, &order, &mut placed);
    // The sugar box's first place needs a regrasp (the cell has no station for one): it is
    // passed over, and packed as it lies once the soup can is in.
    assert_eq!(end, Ok(()));
    assert_eq!(placed, [1, 0, 2, 3]);
    let in_box = packing.in_box(&arm.see(), &order);
    assert_eq!(in_box, [true; 4]);
    for k in 0..4 {
        assert!(
            cell_world::box_fit::in_box(&arm.sim.cell, k, 0.1),
            "{} is not in the box",
            order.frames[k]
        );
    }
}
