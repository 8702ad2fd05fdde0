//! Node logging as rcutils and rcl do it: a console line in the rcutils format
//! (`[{severity}] [{time}] [{name}]: {message}` by default, or `RCUTILS_CONSOLE_OUTPUT_FORMAT`)
//! and an `rcl_interfaces/msg/Log` on `/rosout` (through ros2-client's rosout writer), each
//! switchable with `--enable-/--disable-stdout-logs` and `--enable-/--disable-rosout-logs`, and a
//! level set with `--log-level`.

use ros2_client::rosout::RosoutRaw;
use ros2_client::NodeLoggingHandle;
use std::io::Write;
use std::sync::{Arc, Mutex};

/// Log severity (rcutils levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Debug = 10,
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl Severity {
    /// The console name (`DEBUG`, `INFO`, `WARN`, `ERROR`, `FATAL`).
    pub fn name(self) -> &'static str {
        match self {
            Severity::Debug => "DEBUG",
            Severity::Info => "INFO",
            Severity::Warn => "WARN",
            Severity::Error => "ERROR",
            Severity::Fatal => "FATAL",
        }
    }
}

impl std::str::FromStr for Severity {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Ok(Severity::Debug),
            "info" => Ok(Severity::Info),
            "warn" | "warning" => Ok(Severity::Warn),
            "error" => Ok(Severity::Error),
            "fatal" => Ok(Severity::Fatal),
            _ => Err("the levels are debug, info, warn, error and fatal".into()),
        }
    }
}

impl From<Severity> for ros2_client::ros2::LogLevel {
    fn from(s: Severity) -> Self {
        use ros2_client::ros2::LogLevel as L;
        match s {
            Severity::Debug => L::Debug,
            Severity::Info => L::Info,
            Severity::Warn => L::Warn,
            Severity::Error => L::Error,
            Severity::Fatal => L::Fatal,
        }
    }
}

/// Where console lines go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Console {
    Stdout,
    Stderr,
    /// Collected in memory (tests).
    Memory,
    Off,
}

/// The rcl logger name of a node: its namespace and name joined by `.` without the leading
/// slash (`/sim/nosecap` -> `sim.nosecap`).
pub fn logger_name(node_ns: &str, node_name: &str) -> String {
    let ns = node_ns.trim_matches('/').replace('/', ".");
    if ns.is_empty() {
        node_name.to_string()
    } else {
        format!("{ns}.{node_name}")
    }
}

/// Format a console line with an rcutils format string. `time_ns` is the ROS time of the
/// record (ns since the epoch, or sim time).
pub fn format_line(
    format: &str,
    severity: Severity,
    name: &str,
    time_ns: i64,
    message: &str,
    file: &str,
    line: u32,
) -> String {
    let secs = time_ns.div_euclid(1_000_000_000);
    let nanos = time_ns.rem_euclid(1_000_000_000);
    format
        .replace("{severity}", severity.name())
        .replace("{name}", name)
        .replace("{time}", &format!("{secs}.{nanos:09}"))
        .replace("{time_as_nanoseconds}", &time_ns.to_string())
        .replace("{file_name}", file)
        .replace("{line_number}", &line.to_string())
        .replace("{function_name}", "")
        .replace("{message}", message)
}

/// The default rcutils console format.
pub const DEFAULT_FORMAT: &str = "[{severity}] [{time}] [{name}]: {message}";

/// A node's logger. Cheap to clone.
#[derive(Clone)]
pub struct Logger {
    inner: Arc<LoggerInner>,
}

struct LoggerInner {
    name: String,
    level: Severity,
    console: Console,
    format: String,
    rosout: Mutex<Option<NodeLoggingHandle>>,
    clock: Box<dyn Fn() -> i64 + Send + Sync>,
    memory: Mutex<Vec<String>>,
}

impl Logger {
    /// A logger named `name` writing at `level` and above to `console`, stamping records with
    /// `clock` (ROS time, ns).
    pub fn new(
        name: &str,
        level: Severity,
        console: Console,
        clock: impl Fn() -> i64 + Send + Sync + 'static,
    ) -> Self {
        let format = std::env::var("RCUTILS_CONSOLE_OUTPUT_FORMAT")
            .ok()
            .filter(|f| !f.is_empty())
            .unwrap_or_else(|| DEFAULT_FORMAT.to_string());
        Self {
            inner: Arc::new(LoggerInner {
                name: name.to_string(),
                level,
                console,
                format,
                rosout: Mutex::new(None),
                clock: Box::new(clock),
                memory: Mutex::new(Vec::new()),
            }),
        }
    }

    /// Also publish records on `/rosout` through this handle.
    pub fn attach_rosout(&self, handle: NodeLoggingHandle) {
        *self.inner.rosout.lock().unwrap_or_else(|e| e.into_inner()) = Some(handle);
    }

    /// The logger name.
    pub fn name(&self) -> &str {
        &self.inner.name
    }

    /// Whether records at `severity` are emitted.
    pub fn enabled(&self, severity: Severity) -> bool {
        severity >= self.inner.level
    }

    /// Emit one record.
    pub fn log_at(&self, severity: Severity, message: &str, file: &str, line: u32) {
        if !self.enabled(severity) {
            return;
        }
        let inner = &self.inner;
        let t = (inner.clock)();
        let text = || format_line(&inner.format, severity, &inner.name, t, message, file, line);
        match inner.console {
            Console::Stdout => {
                let mut out = std::io::stdout().lock();
                let _ = writeln!(out, "{}", text());
                let _ = out.flush();
            }
            Console::Stderr => {
                let _ = writeln!(std::io::stderr().lock(), "{}", text());
            }
            Console::Memory => inner
                .memory
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(text()),
            Console::Off => {}
        }
        if let Some(h) = inner
            .rosout
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            h.rosout_raw(
                ros2_client::builtin_interfaces::Time::from_nanos(t),
                severity,
                &inner.name,
                message,
                file,
                "",
                line,
            );
        }
    }

    pub fn debug(&self, message: impl AsRef<str>) {
        self.log_at(Severity::Debug, message.as_ref(), file!(), line!());
    }
    pub fn info(&self, message: impl AsRef<str>) {
        self.log_at(Severity::Info, message.as_ref(), file!(), line!());
    }
    pub fn warn(&self, message: impl AsRef<str>) {
        self.log_at(Severity::Warn, message.as_ref(), file!(), line!());
    }
    pub fn error(&self, message: impl AsRef<str>) {
        self.log_at(Severity::Error, message.as_ref(), file!(), line!());
    }

    /// Console lines collected so far (with [`Console::Memory`]).
    pub fn memory(&self) -> Vec<String> {
        self.inner
            .memory
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rcutils_default_format() {
        let line = format_line(
            DEFAULT_FORMAT,
            Severity::Info,
            "sim.nosecap",
            1_700_000_000_012_345_678,
            "ready",
            "f.rs",
            1,
        );
        assert_eq!(line, "[INFO] [1700000000.012345678] [sim.nosecap]: ready");
        assert_eq!(logger_name("/sim/a", "nosecap"), "sim.a.nosecap");
        assert_eq!(logger_name("/", "nosecap"), "nosecap");
    }

    #[test]
    fn level_filters_and_memory_console_collects() {
        let l = Logger::new("n", Severity::Warn, Console::Memory, || 0);
        l.info("hidden");
        l.warn("shown");
        assert_eq!(l.memory(), ["[WARN] [0.000000000] [n]: shown"]);
        assert_eq!("Warning".parse::<Severity>(), Ok(Severity::Warn));
        assert!("loud".parse::<Severity>().is_err());
    }
}
