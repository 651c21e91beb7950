//! The bench's and its examples' one stderr logger: log records of the libraries they name, as
//! `LEVEL message` lines.

/// Prints the records whose target starts with one of `targets` (all when empty).
struct StderrLog {
    targets: &'static [&'static str],
}

impl log::Log for StderrLog {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        self.targets.is_empty()
            || self
                .targets
                .iter()
                .any(|t| metadata.target().starts_with(t))
    }

    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            eprintln!("{} {}", record.level(), record.args());
        }
    }

    fn flush(&self) {}
}

/// Installs the logger for this process up to `level` (once; a later call keeps the first).
pub fn install(level: log::LevelFilter, targets: &'static [&'static str]) {
    if log::set_boxed_logger(Box::new(StderrLog { targets })).is_ok() {
        log::set_max_level(level);
    }
}
