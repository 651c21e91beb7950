//! What RustDDS logs, where an operator sees it: DDS Security's refusals of a remote
//! participant, reader or writer (RustDDS logs them at INFO) become WARN lines on stderr.
//! Everything else RustDDS says stays hidden unless `PACKING_DDS_LOG=error|warn|info|debug`
//! asks for it: a secure handshake logs about thirty WARN/ERROR lines while participants
//! discover each other before their keys are exchanged, and they mean nothing went wrong.

use log::{Level, LevelFilter, Log, Metadata, Record};

struct DdsLog {
    node: String,
    /// RustDDS records up to this level are shown as they are.
    shown: Option<Level>,
}

/// Installs the logger for this process (once; later calls keep the first). A plain node
/// without `PACKING_DDS_LOG` installs nothing, so RustDDS makes no log record at all.
pub fn install(node: &str, secure: bool) {
    let shown = std::env::var("PACKING_DDS_LOG")
        .ok()
        .and_then(|level| level.parse::<Level>().ok());
    let max_level = match (shown, secure) {
        (Some(level), _) => level.to_level_filter().max(LevelFilter::Info),
        (None, true) => LevelFilter::Info,
        (None, false) => return,
    };
    let logger = DdsLog {
        node: node.to_string(),
        shown,
    };
    if log::set_boxed_logger(Box::new(logger)).is_ok() {
        log::set_max_level(max_level);
    }
}

fn is_security_target(target: &str) -> bool {
    target.starts_with("rustdds::discovery::secure_discovery")
        || target.starts_with("rustdds::security")
}

/// A refusal by DDS Security that an operator should see.
pub fn is_security_refusal(target: &str, message: &str) -> bool {
    is_security_target(target)
        && [
            "Rejecting",
            "Rejected",
            "not allowed",
            "did not pass",
            "not compatible",
            "Failed to validate",
            "request failed",
            "message failed",
        ]
        .iter()
        .any(|word| message.contains(word))
}

impl Log for DdsLog {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.target().starts_with("rustdds")
    }

    fn log(&self, record: &Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        if self.shown.is_some_and(|level| record.level() <= level) {
            let (level, target) = (record.level(), record.target());
            eprintln!("[{}] DDS {level} {target}: {}", self.node, record.args());
        } else if record.level() <= Level::Info && is_security_target(record.target()) {
            // Only security's own records are formatted to be looked at.
            let message = record.args().to_string();
            if is_security_refusal(record.target(), &message) {
                eprintln!("[{}] WARN DDS Security: {message}", self.node);
            }
        }
    }

    fn flush(&self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_told_from_handshake_noise() {
        let discovery = "rustdds::discovery::secure_discovery";
        assert!(is_security_refusal(
            discovery,
            "Access control check did not pass for authenticated participant X to read topic rt/orders. Rejecting."
        ));
        assert!(is_security_refusal(
            "rustdds::security::authentication",
            "Remote participant X not allowed: Rejected"
        ));
        assert!(is_security_refusal(
            discovery,
            "Replying to a handshake request failed: certificate verify failed"
        ));
        assert!(!is_security_refusal(
            "rustdds::security::authentication",
            "handshake message resent"
        ));
        assert!(!is_security_refusal(
            "rustdds::dds::participant",
            "Rejecting"
        ));
        assert!(!is_security_refusal(
            discovery,
            "Access control check passed for X"
        ));
    }
}
