//! What a `/place_object` request says ([`PlaceRequest`]) and why a placer refuses one
//! ([`RequestError`]), with the limits a request must keep.

use cell_world::convert::FramePose;

/// Simulated time (s) the rebuilt box settles before the search: its contacts and the loads
/// they carry are the pile's own.
pub const SETTLE: f64 = 0.1;

/// Most objects a request may name (in the box, the object, still to come).
pub const MAX_OBJECTS: usize = 100;

/// The frame of a request's poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The cell's world (REP 103, the floor under the arm base).
    World,
    /// The box: the centre of its inner floor, x along its long side away from the arm.
    Box,
}

impl Frame {
    pub fn parse(name: &str) -> Result<Frame, RequestError> {
        match name {
            "world" => Ok(Frame::World),
            "box" => Ok(Frame::Box),
            other => Err(RequestError::Frame(other.to_string())),
        }
    }
}

/// An object and its body pose (the centre of its catalog bounding box, turned as it lies).
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// Catalog name, as people type it.
    pub name: String,
    pub pose: FramePose,
}

/// Everything a placement depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceRequest {
    /// The object to place and where it is now (on the table, or held): its resting pose there
    /// is the one a place without a regrasp keeps.
    pub object: Item,
    pub frame: Frame,
    /// What is in the box, in the order it was packed, as it lies now.
    pub contents: Vec<Item>,
    /// What is still to come after it (on the table), in planned order: the lookahead keeps a
    /// place for each.
    pub to_come: Vec<Item>,
    /// Release poses this object fell out of the box from before: not chosen again.
    pub avoid: Vec<FramePose>,
    /// How far (m) a top may stand above the rim; `None`: the placer's.
    pub max_above_rim: Option<f64>,
    /// Most drop tests; `None`: the placer's.
    pub drop_tests: Option<usize>,
    /// Only whether there is room: the first place that passes the map checks, no drop test.
    pub quick: bool,
    /// The shapes the caller packs ([`cell_world::cell::shape_set`]); `None`: not said (no check).
    pub shapes: Option<String>,
    /// Seconds to answer by; `None`: the placer's deadline.
    pub deadline: Option<f64>,
}

impl PlaceRequest {
    /// Object `object` into an empty box, with the placer's own settings.
    pub fn new(object: Item, frame: Frame) -> PlaceRequest {
        PlaceRequest {
            object,
            frame,
            contents: Vec::new(),
            to_come: Vec::new(),
            avoid: Vec::new(),
            max_above_rim: None,
            drop_tests: None,
            quick: false,
            shapes: None,
            deadline: None,
        }
    }
}

/// A request the placer refuses, with why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestError {
    #[error("{name:?} is not in the catalog{}", closest.as_ref().map(|c| format!(" (closest: {c:?})")).unwrap_or_default())]
    UnknownObject {
        name: String,
        closest: Option<String>,
    },
    #[error("unknown frame {0:?}: poses are in \"world\" or \"box\"")]
    Frame(String),
    #[error("the pose of {0} is not a finite pose with a unit quaternion")]
    BadPose(String),
    #[error("{0} lies outside the box")]
    Outside(String),
    #[error("{a} and {b} overlap by {:.1} mm (at most {:.0} mm)", depth * 1000.0, MAX_OVERLAP * 1000.0)]
    Overlap { a: String, b: String, depth: f64 },
    #[error("{0} objects in one request: at most {MAX_OBJECTS}")]
    TooMany(usize),
    #[error("{0}")]
    Count(String),
    #[error("max_above_rim {0} is not a height from 0 to 0.5 m")]
    MaxAboveRim(f64),
    #[error("deadline {0} is not a time from 0 to 3600 s")]
    Deadline(f64),
    #[error("shapes differ: the caller packs {caller}, this placer packs {placer} (give both nodes the same mesh_dir: cell.sh --meshes DIR gives both)")]
    Shapes { caller: String, placer: String },
}

/// Deepest overlap (m) between two contents that the rebuild accepts: settled neighbours touch,
/// and in rapier a tuna can hull was seen resting 3.7 cm deep in a mug's (hulls of a pile sink
/// into each other at times).
pub const MAX_OVERLAP: f64 = 0.05;

/// A request's deadline (s) as a duration, if it is one from 0 to an hour.
pub fn deadline_of(seconds: f64) -> Result<std::time::Duration, RequestError> {
    if (0.0..=3600.0).contains(&seconds) {
        Ok(std::time::Duration::from_secs_f64(seconds))
    } else {
        Err(RequestError::Deadline(seconds))
    }
}
