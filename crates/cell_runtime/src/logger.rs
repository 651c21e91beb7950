//! Node logging: each line goes to stderr (prefixed with the node's name) and to `/rosout`.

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

    fn log(&self, level: LogLevel, label: &str, message: &str) {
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
            file!(),
            "",
            line!(),
        );
    }

    pub fn info(&self, message: &str) {
        self.log(LogLevel::Info, "INFO", message);
    }
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, "WARN", message);
    }
    pub fn error(&self, message: &str) {
        self.log(LogLevel::Error, "ERROR", message);
    }
}
