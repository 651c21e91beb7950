//! rosbag2 bags in MCAP, without ROS installed: what the recorder writes, what `packing bag`
//! inspects and repairs, and what `packing train --bags` learns from.
//!
//! - [`writer`]: [`BagWriter`], a bag directory (`metadata.yaml` + `<name>_<i>.mcap`), `ros2`
//!   profile, `ros2msg` schemas with full definitions, `cdr` messages, zstd/lz4 chunks, split by
//!   size or duration, [`BagWriter::flush`] for crash safety.
//! - [`reader`]: every message back, tolerating files cut short by a crash.
//! - [`repair`]: summary and `metadata.yaml` restored after a crash.
//! - [`info`]: what a bag holds.
//! - [`cdr`]: messages to and from the bytes ROS 2 puts on the wire (and rosbag2 stores).
//! - [`demos`]: [`demonstrations_from_bags`], packing orders rebuilt from `/demo/*`.
//!
//! Pure: files in, files out; no DDS.

pub mod cdr;
pub mod demos;
pub mod info;
pub mod metadata;
pub mod reader;
pub mod repair;
pub mod writer;

pub use cdr::{from_cdr, to_cdr};
pub use demos::demonstrations_from_bags;
pub use reader::{messages, read_bag, BagMessage};
pub use writer::{BagWriter, Compression, TopicId, TopicSpec, WriterOptions};

#[cfg(test)]
mod tests;
