//! `/place_object` messages to and from the placement library's request and answer
//! ([`placement::service`]), for the placer and for its clients. Every conversion copies the
//! `f64`s as they are, so a request sent over DDS is answered exactly as the same request
//! in-process.

use cell_world::convert::FramePose;
use packing_msgs::geometry_msgs;
use packing_msgs::srv::{PlaceObjectRequest, PlaceObjectResponse};
use placement::service::{
    DropSeen, Frame, Grasp, Item, NoPlace, Place, PlaceAnswer, PlaceRequest, Placer, RequestError,
};
use placement::{Cause, Deadline};

/// Answers one `/place_object` request with `placer` (by the request's deadline, if it says
/// one): the placement, no place (with the check that stopped it), or `ok = false` with why the
/// request is refused.
pub fn respond(placer: &Placer, request: &PlaceObjectRequest) -> PlaceObjectResponse {
    refused_or(request_of(request).and_then(|r| placer.answer(&r)))
}

/// [`respond`] by `deadline` (the request's own is not looked at: the caller made `deadline`
/// of it).
pub fn respond_by(
    placer: &Placer,
    request: &PlaceObjectRequest,
    deadline: Deadline,
) -> PlaceObjectResponse {
    refused_or(request_of(request).and_then(|r| placer.answer_by(&r, deadline)))
}

fn refused_or(answer: Result<PlaceAnswer, RequestError>) -> PlaceObjectResponse {
    match answer {
        Ok(answer) => response_of(&answer),
        Err(e) => PlaceObjectResponse {
            ok: false,
            error: e.to_string(),
            ..Default::default()
        },
    }
}

/// A pose as a message.
pub fn pose_msg(p: &FramePose) -> geometry_msgs::Pose {
    let [x, y, z] = p.position;
    let [qx, qy, qz, qw] = p.orientation;
    geometry_msgs::Pose {
        position: geometry_msgs::Point { x, y, z },
        orientation: geometry_msgs::Quaternion {
            x: qx,
            y: qy,
            z: qz,
            w: qw,
        },
    }
}

/// A pose message as a pose.
pub fn frame_pose(p: &geometry_msgs::Pose) -> FramePose {
    let (a, q) = (&p.position, &p.orientation);
    FramePose {
        position: [a.x, a.y, a.z],
        orientation: [q.x, q.y, q.z, q.w],
    }
}

fn items(
    what: &str,
    names: &[String],
    poses: &[geometry_msgs::Pose],
    optional: bool,
) -> Result<Vec<Item>, RequestError> {
    if poses.len() != names.len() && !(optional && poses.is_empty()) {
        return Err(RequestError::Count(format!(
            "{} poses for {} {what}",
            poses.len(),
            names.len()
        )));
    }
    Ok(names
        .iter()
        .enumerate()
        .map(|(k, name)| Item {
            name: name.clone(),
            pose: poses.get(k).map_or(FramePose::IDENTITY, frame_pose),
        })
        .collect())
}

/// The library's request of a message.
pub fn request_of(msg: &PlaceObjectRequest) -> Result<PlaceRequest, RequestError> {
    Ok(PlaceRequest {
        object: Item {
            name: msg.object.clone(),
            pose: frame_pose(&msg.pose),
        },
        frame: Frame::parse(&msg.frame)?,
        contents: items("contents", &msg.contents, &msg.content_poses, false)?,
        to_come: items("to_come", &msg.to_come, &msg.to_come_poses, true)?,
        avoid: msg.avoid.iter().map(frame_pose).collect(),
        max_above_rim: (msg.max_above_rim >= 0.0 || msg.max_above_rim.is_nan())
            .then_some(msg.max_above_rim),
        drop_tests: usize::try_from(msg.drop_tests).ok(),
        quick: msg.quick,
        shapes: Some(msg.shapes.clone()).filter(|s| !s.is_empty()),
        deadline: deadline_of(msg.deadline)?,
    })
}

/// A message's deadline: none when it is 0 or negative (the placer's), else seconds up to an
/// hour.
fn deadline_of(seconds: f64) -> Result<Option<f64>, RequestError> {
    if seconds <= 0.0 {
        return Ok(None);
    }
    placement::service::deadline_of(seconds).map(|_| Some(seconds))
}

/// The message of a library request (what a client sends).
pub fn message_of(request: &PlaceRequest) -> PlaceObjectRequest {
    let names = |v: &[Item]| v.iter().map(|i| i.name.clone()).collect();
    let poses = |v: &[Item]| v.iter().map(|i| pose_msg(&i.pose)).collect();
    PlaceObjectRequest {
        object: request.object.name.clone(),
        pose: pose_msg(&request.object.pose),
        frame: match request.frame {
            Frame::World => "world",
            Frame::Box => "box",
        }
        .to_string(),
        contents: names(&request.contents),
        content_poses: poses(&request.contents),
        to_come: names(&request.to_come),
        to_come_poses: poses(&request.to_come),
        avoid: request.avoid.iter().map(pose_msg).collect(),
        max_above_rim: request.max_above_rim.unwrap_or(-1.0),
        drop_tests: request
            .drop_tests
            .map_or(-1, |n| i32::try_from(n).unwrap_or(i32::MAX)),
        quick: request.quick,
        shapes: request.shapes.clone().unwrap_or_default(),
        deadline: request.deadline.unwrap_or(0.0),
    }
}

/// The result code of a cause.
pub fn result_code(cause: Cause) -> u8 {
    match cause {
        Cause::NoPose => PlaceObjectResponse::NO_POSE,
        Cause::TooHigh => PlaceObjectResponse::TOO_HIGH,
        Cause::Unstable => PlaceObjectResponse::UNSTABLE,
        Cause::Fingers => PlaceObjectResponse::FINGERS,
        Cause::Reach => PlaceObjectResponse::OUT_OF_REACH,
        Cause::Overlap => PlaceObjectResponse::OVERLAP,
        Cause::Drop => PlaceObjectResponse::DROP_FAILED,
        Cause::Deadline => PlaceObjectResponse::DEADLINE,
    }
}

fn cause_of(code: u8) -> Option<Cause> {
    [
        Cause::NoPose,
        Cause::TooHigh,
        Cause::Unstable,
        Cause::Fingers,
        Cause::Reach,
        Cause::Overlap,
        Cause::Drop,
        Cause::Deadline,
    ]
    .into_iter()
    .find(|&c| result_code(c) == code)
}

/// The message of an answer.
pub fn response_of(answer: &PlaceAnswer) -> PlaceObjectResponse {
    let p = match answer {
        Err(no) => {
            return PlaceObjectResponse {
                ok: true,
                result: result_code(no.cause),
                reason: no.reason.clone(),
                ..Default::default()
            }
        }
        Ok(p) => p,
    };
    let [x, y, z, w] = p.resting;
    let drop = p.drop.unwrap_or(DropSeen {
        moved: 0.0,
        tilt: 0.0,
        peak_share: 0.0,
    });
    PlaceObjectResponse {
        ok: true,
        result: PlaceObjectResponse::PLACED,
        release_pose: pose_msg(&p.release),
        settled_pose: pose_msg(&p.settled),
        resting: geometry_msgs::Quaternion { x, y, z, w },
        yaw: p.yaw,
        regrasp: p.regrasp,
        face_up: p.face_up.clone(),
        grasp: pose_msg(&p.grasp.tcp_in_object),
        finger_opening: p.grasp.finger_opening,
        approach: p.approach.iter().map(pose_msg).collect(),
        carry_bottom: p.carry_bottom,
        top_above_rim: p.top_above_rim,
        below_rim: p.below_rim,
        drop_tested: p.drop.is_some(),
        drop_moved: drop.moved,
        drop_tilt: drop.tilt,
        fragile_peak_share: drop.peak_share,
        displaces: p.displaces.iter().map(|&k| k as u32).collect(),
        ..Default::default()
    }
}

/// The answer of a message (what a client gets), or the placer's error.
pub fn answer_of(msg: &PlaceObjectResponse) -> Result<PlaceAnswer, String> {
    if !msg.ok {
        return Err(msg.error.clone());
    }
    if msg.result != PlaceObjectResponse::PLACED {
        let cause = cause_of(msg.result)
            .ok_or_else(|| format!("unknown /place_object result {}", msg.result))?;
        return Ok(Err(NoPlace {
            cause,
            reason: msg.reason.clone(),
        }));
    }
    let q = &msg.resting;
    Ok(Ok(Place {
        release: frame_pose(&msg.release_pose),
        settled: frame_pose(&msg.settled_pose),
        resting: [q.x, q.y, q.z, q.w],
        yaw: msg.yaw,
        regrasp: msg.regrasp,
        face_up: msg.face_up.clone(),
        grasp: Grasp {
            tcp_in_object: frame_pose(&msg.grasp),
            finger_opening: msg.finger_opening,
        },
        approach: msg.approach.iter().map(frame_pose).collect(),
        carry_bottom: msg.carry_bottom,
        top_above_rim: msg.top_above_rim,
        below_rim: msg.below_rim,
        drop: msg.drop_tested.then_some(DropSeen {
            moved: msg.drop_moved,
            tilt: msg.drop_tilt,
            peak_share: msg.fragile_peak_share,
        }),
        displaces: msg.displaces.iter().map(|&k| k as usize).collect(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> PlaceRequest {
        let pose = |x: f64| FramePose {
            position: [x, 0.01, 0.0165],
            orientation: [0.0, 0.0, 0.38268343236, 0.92387953251],
        };
        PlaceRequest {
            object: Item {
                name: "013 apple".into(),
                pose: pose(0.3),
            },
            frame: Frame::Box,
            contents: vec![Item {
                name: "007 tuna fish can".into(),
                pose: pose(0.05),
            }],
            to_come: vec![Item {
                name: "101 bread".into(),
                pose: pose(-0.3),
            }],
            avoid: vec![pose(0.1)],
            max_above_rim: Some(0.05),
            drop_tests: Some(3),
            quick: false,
            shapes: Some("primitives".into()),
            deadline: Some(60.0),
        }
    }

    #[test]
    fn a_request_and_its_answer_cross_the_wire_unchanged() {
        let r = request();
        assert_eq!(request_of(&message_of(&r)), Ok(r.clone()));
        let placer = Placer::new(
            catalog::Catalog::builtin(),
            Default::default(),
            Default::default(),
        )
        .expect("the built-in cell");
        let answer = placer.answer(&r).expect("a good request");
        assert!(answer.is_ok(), "{answer:?}");
        assert_eq!(answer_of(&response_of(&answer)), Ok(answer.clone()));
        // Through the messages, as a client gets it from the node.
        let over_the_wire = answer_of(&respond(&placer, &message_of(&r)));
        assert_eq!(over_the_wire, Ok(answer));
    }

    #[test]
    fn a_bad_message_gets_a_clear_error_and_nothing_else() {
        let placer = Placer::new(
            catalog::Catalog::builtin(),
            Default::default(),
            Default::default(),
        )
        .expect("the built-in cell");
        let mut m = message_of(&request());
        m.frame = "map".into();
        let response = respond(&placer, &m);
        assert!(
            !response.ok && response.error.contains("\"map\""),
            "{response:?}"
        );
        assert!(response.release_pose.position.x == 0.0 && response.approach.is_empty());
        let mut m = message_of(&request());
        m.content_poses.clear();
        let response = respond(&placer, &m);
        assert!(!response.ok && response.error.contains("0 poses for 1 contents"));
        let mut m = message_of(&request());
        m.object = "anvil".into();
        assert!(respond(&placer, &m).error.contains("not in the catalog"));
        let mut m = message_of(&request());
        m.deadline = f64::NAN;
        assert!(respond(&placer, &m).error.contains("deadline"));
        let mut m = message_of(&request());
        m.shapes = "hulls of 3 meshes 00ff".into();
        assert!(respond(&placer, &m).error.contains("shapes differ"));
        assert_eq!(
            answer_of(&respond(&placer, &m)).map(|_| ()),
            Err(respond(&placer, &m).error)
        );
    }

    #[test]
    fn no_place_crosses_the_wire_with_its_cause() {
        for cause in [
            Cause::NoPose,
            Cause::TooHigh,
            Cause::Reach,
            Cause::Drop,
            Cause::Deadline,
        ] {
            let answer: PlaceAnswer = Err(NoPlace {
                cause,
                reason: "why".into(),
            });
            assert_eq!(answer_of(&response_of(&answer)), Ok(answer));
        }
    }
}
