//! Serving `/place_object` without DDS: [`wire`] turns its messages into the placement library's
//! request and answer and back, for the placer and for its clients; [`workers`] is the placer
//! node's pool, which answers many callers at once, each by its deadline; [`latency`] what the
//! node says of its answer times when it stops.

pub mod latency;
pub mod wire;
pub mod workers;

pub use latency::Latencies;
pub use wire::{answer_of, message_of, pose_msg, respond, respond_by};
pub use workers::{Answer, PoolConfig, Workers};
