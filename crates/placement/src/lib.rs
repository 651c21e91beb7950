//! Where and how to put the next object in the box, without DDS.
//!
//! [`search`]: the height-map search ([`candidates`], [`lookahead`], [`params`]) over the object's resting poses and yaws ([`orient`],
//! [`height_map`]), scored like the strongest published placers, with the fingers, the reach
//! along the place's bearing, the estimated loads on fragile objects ([`load_book`]) and the
//! lookahead, then checked in rapier by drop tests ([`verify`]); [`people_faces`] says which way
//! up people packed each product. [`service`] is the stateless request -> answer function that
//! `/place_object` serves: it rebuilds the box from the request and answers with the pose, the
//! grasp and the approach.

pub mod candidates;
mod column_bound;
pub mod deadline;
pub mod height_map;
pub mod load_book;
pub mod lookahead;
pub mod orient;
pub mod params;
pub mod people_faces;
pub mod rebuild;
pub mod request;
pub mod search;
pub mod service;
mod spot;
pub mod verify;

pub use deadline::Deadline;
pub use height_map::{HeightMap, Profile, Sample};
pub use load_book::LoadBook;
pub use lookahead::{LOOKAHEAD, LOOKAHEAD_SHARE};
pub use params::*;
pub use search::*;
pub use verify::Verdict;
