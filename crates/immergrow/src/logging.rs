//! A plain stderr logger for programs built on immergrow (the `immergrow` binary, the
//! examples). The library itself only emits `log` records; installing a logger is the
//! application's choice.

/// Writes every enabled record as `[LEVEL] message` to stderr.
#[derive(Debug, Clone, Copy, Default)]
pub struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        eprintln!("[{}] {}", record.level(), record.args());
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

/// Installs [`StderrLogger`] at the level named by `RUST_LOG` (`error` … `trace`), or at
/// `default` when it is unset or unreadable. Does nothing if a logger is already installed.
pub fn init_from_env(default: log::LevelFilter) {
    if log::set_logger(&LOGGER).is_ok() {
        let level = std::env::var("RUST_LOG").ok().and_then(|l| l.parse().ok());
        log::set_max_level(level.unwrap_or(default));
    }
}
