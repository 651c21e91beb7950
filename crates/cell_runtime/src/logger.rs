//! Node logging: each line goes to stderr (prefixed with the node's name) and to `/rosout`,
//! which names the file and line of the call (not of this module). The macros
//! [`info!`](crate::info!), [`warn!`](crate::warn!) and [`error!`](crate::error!) take a
//! format string: `info!(log, "accepted {id}")`.

use ros2_client::{log::LogLevel, rosout::RosoutRaw, NodeLoggingHandle};

pub struct Logger {
    name: String,
    handle: NodeLoggingHandle,
    /// Off under the launch script, which prefixes every line with the node's name itself.
    prefix: bool,
}

impl Logger {
    pub fn new(name: &str, handle: NodeLoggingHandle) -> Self {
        Self {
            name: name.to_string(),
            handle,
            prefix: std::env::var_os("PACKING_LAUNCHED").is_none(),
        }
    }

    #[track_caller]
    fn log(&self, level: LogLevel, label: &str, message: &str) {
        let caller = std::panic::Location::caller();
        if self.prefix {
            eprintln!("[{}] {label} {message}", self.name);
        } else {
            eprintln!("{label} {message}");
        }
        self.handle.rosout_raw(
            ros2_client::builtin_interfaces::Time::now(),
            level,
            &self.name,
            message,
            caller.file(),
            "",
            caller.line(),
        );
    }

    #[track_caller]
    pub fn info(&self, message: &str) {
        self.log(LogLevel::Info, "INFO", message);
    }
    #[track_caller]
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, "WARN", message);
    }
    #[track_caller]
    pub fn error(&self, message: &str) {
        self.log(LogLevel::Error, "ERROR", message);
    }
}

/// `info!(logger, "format {args}")`: an INFO line on stderr and `/rosout`.
#[macro_export]
macro_rules! info {
    ($logger:expr, $($arg:tt)+) => { $logger.info(&format!($($arg)+)) };
}

/// `warn!(logger, "format {args}")`: a WARN line on stderr and `/rosout`.
#[macro_export]
macro_rules! warn {
    ($logger:expr, $($arg:tt)+) => { $logger.warn(&format!($($arg)+)) };
}

/// `error!(logger, "format {args}")`: an ERROR line on stderr and `/rosout`.
#[macro_export]
macro_rules! error {
    ($logger:expr, $($arg:tt)+) => { $logger.error(&format!($($arg)+)) };
}
