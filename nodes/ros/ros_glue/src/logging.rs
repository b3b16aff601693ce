//! `RUST_LOG`-style logging to stderr (env_logger), also published on `/rosout` once a node
//! with rosout enabled exists (`ros2 topic echo /rosout`).
//!
//! Level: `RUST_LOG` when set (full env_logger syntax), else `--log-level`, else `info`.
//! Records of the DDS stack itself (`rustdds`, `ros2_client`, `mio`) are never sent to
//! rosout, so publishing a log line cannot log again.

use std::sync::{Mutex, OnceLock};

use log::{Level, LevelFilter, Log, Metadata, Record};
use ros2_client::{NodeLoggingHandle, RosoutRaw, log::LogLevel};

struct RosoutSink {
    handle: NodeLoggingHandle,
    level: LevelFilter,
}

struct GlueLogger {
    stderr: Option<env_logger::Logger>,
    rosout: Mutex<Option<RosoutSink>>,
}

static LOGGER: OnceLock<&'static GlueLogger> = OnceLock::new();

thread_local! {
    static IN_ROSOUT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

const DDS_TARGETS: [&str; 4] = ["rustdds", "ros2_client", "mio", "speedy"];

impl Log for GlueLogger {
    fn enabled(&self, metadata: &Metadata<'_>) -> bool {
        self.stderr.as_ref().is_some_and(|l| l.enabled(metadata)) || self.rosout_enabled(metadata)
    }

    fn log(&self, record: &Record<'_>) {
        if let Some(l) = &self.stderr
            && l.matches(record)
        {
            l.log(record);
        }
        if !self.rosout_enabled(record.metadata()) || IN_ROSOUT.with(|f| f.get()) {
            return;
        }
        IN_ROSOUT.with(|f| f.set(true));
        if let Ok(guard) = self.rosout.lock()
            && let Some(sink) = guard.as_ref()
        {
            let level = match record.level() {
                Level::Error => LogLevel::Error,
                Level::Warn => LogLevel::Warn,
                Level::Info => LogLevel::Info,
                Level::Debug | Level::Trace => LogLevel::Debug,
            };
            sink.handle.rosout_raw(
                ros2_client::builtin_interfaces::Time::now(),
                level,
                sink.handle.base_name(),
                &record.args().to_string(),
                record.file().unwrap_or(""),
                record.module_path().unwrap_or(""),
                record.line().unwrap_or(0),
            );
        }
        IN_ROSOUT.with(|f| f.set(false));
    }

    fn flush(&self) {
        if let Some(l) = &self.stderr {
            l.flush();
        }
    }
}

impl GlueLogger {
    fn rosout_enabled(&self, metadata: &Metadata<'_>) -> bool {
        if DDS_TARGETS.iter().any(|t| metadata.target().starts_with(t)) {
            return false;
        }
        self.rosout
            .lock()
            .ok()
            .and_then(|g| g.as_ref().map(|s| metadata.level() <= s.level))
            .unwrap_or(false)
    }
}

/// Installs the logger once per process (later calls only adjust nothing and return).
/// `default_level` applies when `RUST_LOG` is unset; `to_stderr = false` is
/// `--disable-stdout-logs`.
pub fn init_logging(default_level: Option<LevelFilter>, to_stderr: bool) {
    LOGGER.get_or_init(|| {
        let stderr = to_stderr.then(|| {
            let mut b = env_logger::Builder::new();
            b.filter_level(default_level.unwrap_or(LevelFilter::Info));
            // The DDS stack warns about routine things on loopback (no multicast on `lo`,
            // locator fallbacks): errors only, unless RUST_LOG asks for more.
            for t in DDS_TARGETS {
                b.filter_module(t, LevelFilter::Error);
            }
            // Routine on a loopback-only participant (`lo` has no multicast) and at
            // shutdown (entities outliving the participant's event loop by a moment).
            b.filter_module("rustdds::network::udp_listener", LevelFilter::Off);
            b.filter_module("rustdds::dds::pubsub", LevelFilter::Off);
            if let Ok(spec) = std::env::var("RUST_LOG") {
                b.parse_filters(&spec);
            }
            b.build()
        });
        let max = stderr
            .as_ref()
            .map(|l| l.filter())
            .unwrap_or(LevelFilter::Off)
            .max(default_level.unwrap_or(LevelFilter::Info));
        let logger: &'static GlueLogger = Box::leak(Box::new(GlueLogger {
            stderr,
            rosout: Mutex::new(None),
        }));
        if log::set_logger(logger).is_ok() {
            log::set_max_level(max);
        }
        logger
    });
}

/// Sends log records at `level` or above to `/rosout` through `handle` (the latest node
/// registered wins; one node per process is the usual case).
pub(crate) fn attach_rosout(handle: NodeLoggingHandle, level: LevelFilter) {
    if let Some(logger) = LOGGER.get()
        && let Ok(mut sink) = logger.rosout.lock()
    {
        *sink = Some(RosoutSink { handle, level });
    }
}
