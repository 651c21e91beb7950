//! Asking the placer where and how to put an object: the [`PlaceObject`] trait the episode calls
//! before each pick, with a request built from what the cell sees ([`request`]). The placer
//! library answers it in-process ([`placement::service::Placer`]); the node can send the same
//! request over DDS as `/place_object`. Both give the same answer, bit for bit: the answer
//! depends on the request alone. A full request that gets no answer, or no place by its
//! deadline, is asked again as a quick one ([`ask`]): an order does not fail for one late answer.

use crate::outcome::OrderFailure;
use cell_world::box_fit::{over_the_box, WALL_SLACK};
use cell_world::cell::Cell;
use cell_world::convert;
use placement::service::{Frame, Item, PlaceAnswer, PlaceRequest, Placer};
use placement::Cause;
use rapier3d::math::{Pose, Real, Rotation};

/// Why a placer gave no answer to use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacerError {
    /// The placer refused the request, with its reason.
    #[error("{service} refused the request: {reason}")]
    Refused { service: String, reason: String },
    /// No answer came.
    #[error("no answer from {service} within {waited:.1} s")]
    NoAnswer { service: String, waited: f64 },
    /// The caller is stopping: no answer is waited for.
    #[error("{0}")]
    Interrupted(String),
}

/// What the episode asks before each pick.
pub trait PlaceObject {
    /// The placer's answer, or why there is none (a refused request, no placer answering).
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, PlacerError>;
}

impl PlaceObject for Placer {
    fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, PlacerError> {
        self.answer(request).map_err(|e| PlacerError::Refused {
            service: "the placer".into(),
            reason: e.to_string(),
        })
    }
}

/// Asks `placer`; a full request that gets no answer, or no place by its deadline, is asked
/// again as a quick one (the first place that passes the map checks). `Err` says which
/// service failed and how, both times.
pub fn ask(
    placer: &mut dyn PlaceObject,
    request: &PlaceRequest,
) -> Result<PlaceAnswer, OrderFailure> {
    let first = placer.place_object(request);
    let late = match &first {
        Ok(Err(no)) => no.cause == Cause::Deadline,
        Err(PlacerError::NoAnswer { .. }) => true,
        _ => false,
    };
    if request.quick || !late {
        return first.map_err(|e| failure(format!("placer: {e}"), &e));
    }
    let quick = PlaceRequest {
        quick: true,
        ..request.clone()
    };
    log::debug!("{}: asked again, quick: {first:?}", request.object.name);
    placer.place_object(&quick).map_err(|e| {
        let why = match first {
            Err(f) => format!("placer: {f}; asked again quick: {e}"),
            _ => format!("placer: no place in time; asked again quick: {e}"),
        };
        failure(why, &e)
    })
}

/// The order's failure when the placer failed with `e` (said as `why`).
fn failure(why: String, e: &PlacerError) -> OrderFailure {
    match e {
        PlacerError::Interrupted(_) => OrderFailure::Interrupted(why),
        _ => OrderFailure::Placer(why),
    }
}

/// The request for object `obj` of `cell`: what of `placed` lies in or on the box as it lies now
/// (an object knocked onto the table is not in the box), in packing order; `obj` and every other object still to come in their resting poses on
/// the table; `avoid` the world release poses it fell out from. Returns the request and the cell
/// index of each object to come.
pub fn request(
    cell: &Cell,
    obj: usize,
    placed: &[usize],
    avoid: &[Pose],
    max_above_rim: f64,
    quick: bool,
) -> (PlaceRequest, Vec<usize>) {
    let shapes = cell.shapes.clone();
    let item = |i: usize, pose: Pose| Item {
        name: cell.objects[i].spec.name.clone(),
        pose: convert::frame_pose(&pose),
    };
    // As it stands on the table, however the gripper holds it now.
    let on_table = |i: usize| {
        let o = &cell.objects[i];
        let at = cell.object_pose(i).translation;
        item(
            i,
            Pose::from_parts(at, Rotation::from_rotation_z(o.table_yaw as Real) * o.rest),
        )
    };
    let to_come: Vec<usize> = (0..cell.objects.len())
        .filter(|&i| i != obj && !placed.contains(&i))
        .collect();
    let request = PlaceRequest {
        object: on_table(obj),
        frame: Frame::World,
        contents: placed
            .iter()
            .filter(|&&i| over_the_box(cell, i, WALL_SLACK))
            .map(|&i| item(i, cell.object_pose(i)))
            .collect(),
        to_come: to_come.iter().map(|&i| on_table(i)).collect(),
        avoid: avoid.iter().map(convert::frame_pose).collect(),
        max_above_rim: Some(max_above_rim),
        drop_tests: None,
        quick,
        shapes: Some(shapes),
        deadline: None,
    };
    (request, to_come)
}

#[cfg(test)]
mod tests {
    use super::*;
    use placement::service::NoPlace;

    /// A placer whose full requests get `full`, and quick ones `quick`; it notes what it was asked.
    struct Scripted {
        full: Result<PlaceAnswer, PlacerError>,
        quick: Result<PlaceAnswer, PlacerError>,
        asked: Vec<bool>,
    }

    impl PlaceObject for Scripted {
        fn place_object(&mut self, request: &PlaceRequest) -> Result<PlaceAnswer, PlacerError> {
            self.asked.push(request.quick);
            match request.quick {
                true => self.quick.clone(),
                false => self.full.clone(),
            }
        }
    }

    fn no(cause: Cause) -> Result<PlaceAnswer, PlacerError> {
        Ok(Err(NoPlace {
            cause,
            reason: cause.label().into(),
        }))
    }

    fn silent() -> Result<PlaceAnswer, PlacerError> {
        Err(PlacerError::NoAnswer {
            service: "/place_object".into(),
            waited: 30.0,
        })
    }

    fn full_request() -> PlaceRequest {
        let item = Item {
            name: "013 apple".into(),
            pose: convert::FramePose::IDENTITY,
        };
        PlaceRequest::new(item, Frame::World)
    }

    fn ask_scripted(
        full: Result<PlaceAnswer, PlacerError>,
        quick: Result<PlaceAnswer, PlacerError>,
    ) -> (Result<PlaceAnswer, OrderFailure>, Vec<bool>) {
        let mut placer = Scripted {
            full,
            quick,
            asked: Vec::new(),
        };
        let answer = ask(&mut placer, &full_request());
        (answer, placer.asked)
    }

    #[test]
    fn a_late_or_missing_answer_is_asked_again_quick_and_a_refusal_is_not() {
        let (answer, asked) = ask_scripted(silent(), no(Cause::TooHigh));
        assert_eq!(
            (answer, asked),
            (Ok(no(Cause::TooHigh).unwrap()), vec![false, true])
        );
        let (answer, asked) = ask_scripted(no(Cause::Deadline), no(Cause::Fingers));
        assert_eq!(
            (answer, asked),
            (Ok(no(Cause::Fingers).unwrap()), vec![false, true])
        );
        let (answer, asked) = ask_scripted(no(Cause::Drop), no(Cause::Fingers));
        assert_eq!((answer, asked), (Ok(no(Cause::Drop).unwrap()), vec![false]));
        let refused = Err(PlacerError::Refused {
            service: "/place_object".into(),
            reason: "shapes differ".into(),
        });
        let (answer, asked) = ask_scripted(refused, no(Cause::Fingers));
        let Err(OrderFailure::Placer(err)) = answer else {
            panic!("refused: {answer:?}");
        };
        assert!(
            err.contains("/place_object refused the request: shapes differ"),
            "{err}"
        );
        assert_eq!(asked, [false]);
    }

    #[test]
    fn silent_twice_the_order_fails_naming_the_service_and_both_waits() {
        let (answer, asked) = ask_scripted(silent(), silent());
        let err = answer.expect_err("no answer");
        assert_eq!(asked, [false, true]);
        assert_eq!(
            err,
            OrderFailure::Placer("placer: no answer from /place_object within 30.0 s; asked again quick: no answer from /place_object within 30.0 s".into())
        );
    }
}
