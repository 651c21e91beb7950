//! What every node of the packing cell shares, so each node's `main` is only its own wiring:
//! the ROS command line and parameters, the ROS DDS environment, QoS profiles, logging to
//! stderr and `/rosout`, and clean shutdown.

pub mod args;
pub mod busy_poll;
pub mod call;
pub mod dds_env;
pub mod dds_log;
pub mod journal;
pub mod logger;
pub mod matched;
pub mod netns;
pub mod node;
pub mod params;
pub mod receive;
pub mod security;
pub mod shutdown;

/// The QoS profiles, where the graph contract (`packing_msgs::topics`) defines them.
pub use packing_msgs::qos;

pub use node::{service_mapping, CellNode};
pub use params::ParamValue;
pub use shutdown::{run_until_shutdown, run_until_shutdown_polling};

/// A node's exit: 0 when `result` is Ok; else the error, with its causes, on stderr, and 1.
/// `fn main() -> ExitCode { cell_runtime::exit_code("intake", run()) }`.
pub fn exit_code(node: &str, result: anyhow::Result<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("[{node}] ERROR {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
