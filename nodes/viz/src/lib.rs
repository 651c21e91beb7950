//! Seeing the cell. Two nodes share this crate:
//!
//! - `cell_description` publishes what RViz and Foxglove need to draw the cell:
//!   `/robot_description` (the URDF of the arm and the cell, [`description`]) and `/cell_markers`
//!   (the box, the table and the order's objects in their `/tf` frames, a status text: [`scene`]).
//! - `viz` serves the cell's topics to the Foxglove app over its WebSocket protocol
//!   ([`bridge`]): the cell's topics, raw CDR with `ros2msg` schemas, like
//!   `foxglove_bridge`.
//!
//! Logic lives here as plain types with unit tests; `main.rs` and `bin/cell_description.rs` are
//! the DDS and WebSocket wiring.

pub mod bridge;
pub mod description;
pub mod mesh;
pub mod scene;
