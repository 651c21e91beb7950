//! The executive against the simulated hardware in-process, with the placement library as the
//! placer: the same code the executor node runs over DDS.

use super::*;
use crate::controllers::Gripped;
use crate::request::{place_request, Item};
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
        let frames = self
            .sim
            .cell
            .frames()
            .into_iter()
            .map(|(id, p)| (id, pose(&p)))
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
    let ids: Vec<String> = cell.objects.iter().map(|o| o.id.clone()).collect();
    let mut arm = InProcess {
        sim: SimArm::new(cell),
    };
    let placer = placement::service::Placer::new(catalog.clone(), config, Default::default())
        .expect("the placer");
    let kinematics = Kinematics::builtin().expect("the URDF");
    let executive = PickPlace {
        kinematics: &kinematics,
        speeds: Speeds::default(),
        rate_hz: 50.0,
    };
    let floor = cell_frame(arm_kinematics::kinematics::BUILTIN_CELL_URDF, "box").expect("a box");
    let the_box = BoxSeen {
        floor,
        inner: catalog.box_spec.inner,
    };
    let item = |seen: &Seen, k: usize| Item {
        name: items[k].clone(),
        pose: seen.frame(&ids[k]).expect("every object on /tf"),
    };
    let mut packed = Vec::new();
    for (k, id) in ids.iter().enumerate() {
        let seen = arm.see();
        let contents: Vec<Item> = packed.iter().map(|&j| item(&seen, j)).collect();
        let to_come: Vec<Item> = (k + 1..items.len()).map(|j| item(&seen, j)).collect();
        let request = place_request(&item(&seen, k), &contents, &to_come, -1.0);
        let answer = place_service::respond(&placer, &request);
        assert!(
            answer.ok && answer.result == PlaceObjectResponse::PLACED,
            "{answer:?}"
        );
        if answer.regrasp {
            continue;
        }
        executive
            .pack(&mut arm, &item(&seen, k).pose, &answer, id)
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        arm.wait(1.0).expect("a wait");
        packed.push(k);
    }
    assert!(
        packed.len() >= 3,
        "only {packed:?} packed without a regrasp"
    );
    let seen = arm.see();
    for &k in &packed {
        let spec = catalog.lookup(&items[k]).expect("in the catalog");
        let at = seen.frame(&ids[k]).expect("on /tf");
        assert!(
            the_box.holds(spec, &at, 0.1),
            "{} is not in the box as seen: {at:?}",
            ids[k]
        );
        assert!(
            cell_world::box_fit::in_box(&arm.sim.cell, k, 0.1),
            "{} is not in the box",
            ids[k]
        );
    }
}
