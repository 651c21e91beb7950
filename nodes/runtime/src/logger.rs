//! Node logging: each line goes to stderr (prefixed with the node's name) and to `/rosout`.

use ros2_client::{log::LogLevel, rosout::RosoutRaw, NodeLoggingHandle};

pub struct Logger {
    name: String,
    handle: NodeLoggingHandle,
}

impl Logger {
    pub fn new(name: &str, handle: NodeLoggingHandle) -> Self {
        Self {
            name: name.to_string(),
            handle,
        }
    }

    fn log(&self, level: LogLevel, label: &str, message: &str) {
        eprintln!("[{}] {label} {message}", self.name);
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
