//! MCAP logs of simulations: the writer ([`McapLogger`], or [`ThreadedLogger`] on a background
//! thread), the events a run ends with ([`LogEvent`]) and the recovery of truncated files
//! ([`recover`]). The format is documented in docs/physics.md, section *Logs*.
//!
//! One channel per kind of signal: `/state`, `/outputs`, `/inputs`, `/loads`. Messages are
//! JSON objects `{"t": time_s, "<signal>": value, ...}` (non-finite values as `null`) in which
//! dotted names are nested objects (`{"eta": {"wing_bend_1": value}}`, log format
//! [`LOG_FORMAT`] = 2; format 1 wrote them as flat dotted keys), on channels with a `jsonschema`
//! schema of the same nesting giving every signal's unit. The layout and the rule on colliding
//! names are in [`check_signal_names`]. Log time
//! and publish time are the simulation time in nanoseconds. The `/events` channel holds the
//! events of the run (an error, an interruption, information). A metadata record
//! `flexair.start`, written when the log is created, holds the version, `log_format`, solver, step and
//! command line; the `flexair` record written when the log is finished repeats them and adds the
//! solver statistics and the `outcome` (`completed`, `error` or `interrupted`). The exact
//! aircraft file is attached, so a log is self-describing and reproducible, and with it the
//! external matrix files it references (up to 16 MiB each; every one is recorded with its
//! SHA-256 in the metadata `external_files`).
//!
//! Faults: a logger that is dropped without being finished (an early return on an error, a
//! panic) still finishes its file, with an `interrupted` event. A process that is killed loses
//! at most the open chunk: a chunk holds at most [`CHUNK_SECONDS`] of log time and about
//! [`CHUNK_BYTES`] of uncompressed messages, and every finished chunk is handed to the
//! operating system at once (and forced to disk at most every [`SYNC_INTERVAL`]). [`recover`]
//! turns such a file back into a valid one.
//!
//! Names: a log is written as `NAME.partial` ([`partial_path`]) and renamed to `NAME` when it is
//! finished (completed, failed, interrupted or dropped), so a file at the final name is always
//! a finished log and an earlier file of that name stays until the new one replaces it. Only a
//! killed process (or a log that could not be written) leaves `NAME.partial`.

mod event;
mod layout;
mod recover;
mod threaded;

pub use event::{EventKind, LogEvent, Outcome};
pub use recover::{Dropped, RecoverReport, recover, recover_bytes};
pub use threaded::ThreadedLogger;

use crate::error::Error;
use crate::model::{Model, Signals};
use crate::sim::{RunSummary, Sample};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Signal topics in channel order.
pub const TOPICS: [&str; 4] = ["/state", "/outputs", "/inputs", "/loads"];

/// The topic of run events.
pub const EVENTS_TOPIC: &str = "/events";

/// Version of the layout of the messages, the `log_format` entry of the metadata records: 2,
/// groups of signals (dotted names) as nested objects. Logs without the entry are format 1,
/// where every signal was a flat key (`"eta.wing_bend_1": value`); readers read both.
pub const LOG_FORMAT: u32 = 2;

/// Name of the metadata record written when a log is finished.
pub const METADATA_NAME: &str = "flexair";

/// Name of the metadata record written when a log is created (what was known at the start).
pub const START_METADATA_NAME: &str = "flexair.start";

/// A chunk holds the messages of at most this many seconds of log time: the chunk is closed
/// when the log time of a sample crosses a whole second.
pub const CHUNK_SECONDS: u64 = 1;

/// A chunk is closed once its uncompressed messages exceed this size (so it holds at most this
/// plus one sample).
pub const CHUNK_BYTES: u64 = 4 * 1024 * 1024;

/// Finished chunks are forced to disk (`fdatasync`, on a helper thread) at most this often, and
/// when the log is finished. A killed process loses only the open chunk; a power loss can lose
/// in addition what was written since the last sync.
pub const SYNC_INTERVAL: Duration = Duration::from_secs(1);

/// Forces a file to disk on a helper thread, so that a slow `fdatasync` (tens of milliseconds
/// for the megabytes a fast run writes in a second) never stalls the writer.
struct Syncer {
    tx: std::sync::mpsc::SyncSender<()>,
    handle: std::thread::JoinHandle<()>,
}

impl Syncer {
    fn start(file: File) -> Option<Self> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<()>(1);
        let handle = std::thread::Builder::new()
            .name("flexair-log-sync".into())
            .spawn(move || {
                for () in rx {
                    // A failure shows again in the synchronous sync that finishes the log.
                    let _ = file.sync_data();
                }
            })
            .ok()?;
        Some(Self { tx, handle })
    }

    /// Ask for a sync, unless one is already waiting.
    fn request(&self) {
        let _ = self.tx.try_send(());
    }

    /// Wait for the sync in progress and end the thread.
    fn stop(self) {
        drop(self.tx);
        let _ = self.handle.join();
    }
}

/// Writes a simulation to an MCAP file.
pub struct McapLogger {
    writer: mcap::Writer<BufWriter<File>>,
    /// A second handle of the file, to force it to disk when the log is finished.
    sync: Option<File>,
    syncer: Option<Syncer>,
    last_sync: Instant,
    path: String,
    /// Where the file is written (`NAME.partial`) and where it goes when finished.
    partial: PathBuf,
    final_path: PathBuf,
    channels: [u16; 4],
    events_channel: u16,
    /// The message layout of each signal topic (format 2, nested groups).
    layouts: [layout::Layout; 4],
    seq: u32,
    buf: Vec<u8>,
    metadata: BTreeMap<String, String>,
    /// Whole second of log time of the open chunk.
    open_second: Option<u64>,
    last_t: f64,
    samples: u64,
    events: u64,
    finished: bool,
}

impl std::fmt::Debug for McapLogger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLogger")
            .field("path", &self.path)
            .field("samples", &self.samples)
            .field("events", &self.events)
            .finish()
    }
}

/// What the metadata record and the attachment carry.
#[derive(Debug, Clone, Default)]
pub struct LogInfo {
    /// Key/value pairs of the `flexair.start` and `flexair` metadata records (`version` and
    /// `aircraft` are added).
    pub metadata: BTreeMap<String, String>,
    /// File name of the aircraft attachment.
    pub aircraft_name: String,
    /// Exact aircraft file text.
    pub aircraft_text: String,
    /// Media type of the attachment (`application/toml` or `application/yaml`).
    pub aircraft_media_type: String,
    /// The external matrix files of the aircraft: each attached under the path the aircraft
    /// file writes when it is at most [`crate::spec::external::ATTACH_MAX_BYTES`], and all
    /// recorded (path, size, SHA-256, whether attached) in the metadata `external_files`.
    pub external: crate::spec::external::ExternalFiles,
}

/// What finishing a log wrote.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FinishedLog {
    /// The log file.
    pub path: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// Samples logged (each on the four signal topics).
    pub samples: u64,
    /// Events logged, the final one included.
    pub events: u64,
    /// Messages in the file.
    pub messages: u64,
    /// Chunks in the file.
    pub chunks: u32,
}

/// Check that the signals of every topic of `model` can be written as nested objects (log
/// format 2): within a topic, no signal named like a group of others (`eta` next to `eta.x`),
/// no name twice, no empty part between dots, no name beginning with the time key `t`. The
/// error names the log `path`, the topic and both signals. [`McapLogger::create`] checks this
/// before it creates the file.
///
/// Layout: a name is split at its dots into nested keys; the members of a group come in the
/// order of their signals and the groups in the order of their first signal.
pub fn check_signal_names(path: &Path, model: &Model) -> Result<(), Error> {
    layouts(path, model).map(|_| ())
}

fn layouts(path: &Path, model: &Model) -> Result<[layout::Layout; 4], Error> {
    let sets: [&Signals; 4] = [&model.states, &model.outputs, &model.inputs, &model.loads];
    let mut out = Vec::with_capacity(4);
    for (topic, set) in TOPICS.iter().zip(sets) {
        out.push(
            layout::Layout::new(topic, set).map_err(|message| Error::Log {
                path: path.display().to_string(),
                message,
            })?,
        );
    }
    out.try_into().map_err(|_| Error::Log {
        path: path.display().to_string(),
        message: "internal: four topics expected".into(),
    })
}

/// The name a log is written under until it is finished: `NAME.partial` next to `NAME`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Log time (ns) of a simulation time (s); negative and NaN times become 0.
fn time_ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// The writer options of flexair logs (and of recovered files).
pub(crate) fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .library(format!("flexair {}", env!("CARGO_PKG_VERSION")))
        // zstd level 1 on the logging thread: measured on the README's main job (60 s at
        // 1 kHz), 115x real time and 30.5 MB against LZ4's 97x and 61.6 MB; zstd's own
        // worker threads or level 3 were slower on 2 cores (docs/benchmarks.md).
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(CHUNK_BYTES))
}

impl McapLogger {
    /// Create the log `path` (written as `path.partial` until it is finished, module docs) and
    /// write schemas, channels, the aircraft attachment and the `flexair.start` metadata record;
    /// these reach the operating system before this returns. Missing folders are created.
    pub fn create(path: &Path, model: &Model, info: &LogInfo) -> Result<Self, Error> {
        let p = path.display().to_string();
        let err = |e: mcap::McapError| Error::Log {
            path: p.clone(),
            message: e.to_string(),
        };
        let layouts = layouts(path, model)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| {
                match dir.ancestors().find(|a| a.is_file()) {
                    Some(f) => Error::Log {
                        path: p.clone(),
                        message: format!("`{}` is a file, not a folder", f.display()),
                    },
                    None => Error::Io {
                        path: dir.display().to_string(),
                        source,
                    },
                }
            })?;
        }
        let partial = partial_path(path);
        let file = File::create(&partial).map_err(|source| Error::Io {
            path: partial.display().to_string(),
            source,
        })?;
        let sync = file.try_clone().ok();
        let syncer = file.try_clone().ok().and_then(Syncer::start);
        let mut writer = write_options()
            .profile("")
            .create(BufWriter::new(file))
            .map_err(err)?;
        let sets: [&Signals; 4] = [&model.states, &model.outputs, &model.inputs, &model.loads];
        let mut channels = [0u16; 4];
        for (i, topic) in TOPICS.iter().enumerate() {
            let name = format!("flexair{}", topic.replace('/', "."));
            let schema_bytes = serde_json::to_vec(&layouts[i].schema).unwrap_or_default();
            let schema = writer
                .add_schema(&name, "jsonschema", &schema_bytes)
                .map_err(err)?;
            let mut meta = BTreeMap::new();
            meta.insert("units".to_string(), sets[i].units().join(","));
            channels[i] = writer
                .add_channel(schema, topic, "json", &meta)
                .map_err(err)?;
        }
        let events_schema = writer
            .add_schema("flexair.events", "jsonschema", &event::schema())
            .map_err(err)?;
        let events_channel = writer
            .add_channel(
                events_schema,
                EVENTS_TOPIC,
                "json",
                &BTreeMap::from([("units".to_string(), String::new())]),
            )
            .map_err(err)?;
        writer
            .attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: info.aircraft_name.clone(),
                media_type: info.aircraft_media_type.clone(),
                data: std::borrow::Cow::Borrowed(info.aircraft_text.as_bytes()),
            })
            .map_err(err)?;
        for f in &info.external.files {
            if let Some(data) = &f.data {
                writer
                    .attach(&mcap::Attachment {
                        log_time: 0,
                        create_time: 0,
                        name: f.reference.clone(),
                        media_type: f.media_type.clone(),
                        data: std::borrow::Cow::Borrowed(data),
                    })
                    .map_err(err)?;
            }
        }
        let mut metadata = info.metadata.clone();
        if !info.external.is_empty() {
            metadata.insert("external_files".into(), info.external.metadata());
        }
        metadata.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        metadata.insert("log_format".into(), LOG_FORMAT.to_string());
        metadata.insert("aircraft".into(), model.name.clone());
        writer
            .write_metadata(&mcap::records::Metadata {
                name: START_METADATA_NAME.into(),
                metadata: metadata.clone(),
            })
            .map_err(err)?;
        writer.flush().map_err(err)?;
        Ok(Self {
            writer,
            sync,
            syncer,
            last_sync: Instant::now(),
            path: p,
            partial,
            final_path: path.to_path_buf(),
            channels,
            events_channel,
            layouts,
            seq: 0,
            buf: Vec::with_capacity(4096),
            metadata,
            open_second: None,
            last_t: 0.0,
            samples: 0,
            events: 0,
            finished: false,
        })
    }

    /// The log file (its final name).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Add or replace a metadata entry (written at [`McapLogger::finish`]).
    pub fn set_metadata(&mut self, key: &str, value: String) {
        self.metadata.insert(key.to_string(), value);
    }

    /// Record a run's summary in the metadata: `stats` (solver statistics as JSON) and
    /// `wall_time_s`.
    pub fn set_run_summary(&mut self, summary: &RunSummary) {
        self.set_metadata(
            "stats",
            serde_json::to_string(&summary.stats).unwrap_or_default(),
        );
        self.set_metadata("wall_time_s", summary.wall_time_s.to_string());
    }

    fn log_err(&self, e: mcap::McapError) -> Error {
        Error::Log {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn write_message(&mut self, channel: u16, ns: u64) -> Result<(), Error> {
        self.seq = self.seq.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: ns,
            publish_time: ns,
        };
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(|e| self.log_err(e))
    }

    fn write_one(&mut self, ch: usize, t: f64, ns: u64, values: &[f64]) -> Result<(), Error> {
        let mut fmt = ryu::Buffer::new();
        self.buf.clear();
        self.buf.extend_from_slice(b"{\"t\":");
        self.buf.extend_from_slice(fmt.format(t).as_bytes());
        let layout = &self.layouts[ch];
        for (prefix, i) in &layout.parts {
            self.buf.extend_from_slice(prefix);
            match values.get(*i) {
                Some(v) if v.is_finite() => {
                    self.buf.extend_from_slice(fmt.format_finite(*v).as_bytes())
                }
                _ => self.buf.extend_from_slice(b"null"),
            }
        }
        self.buf.extend_from_slice(&layout.tail);
        self.write_message(self.channels[ch], ns)
    }

    /// Close the open chunk and hand it to the operating system; have the file forced to disk
    /// (on the helper thread) when the last sync is [`SYNC_INTERVAL`] old.
    fn flush_chunk(&mut self) -> Result<(), Error> {
        self.writer.flush().map_err(|e| self.log_err(e))?;
        if self.last_sync.elapsed() >= SYNC_INTERVAL {
            self.last_sync = Instant::now();
            if let Some(s) = &self.syncer {
                s.request();
            }
        }
        Ok(())
    }

    /// Force the file to disk now.
    fn sync_file(&mut self) -> Result<(), Error> {
        if let Some(s) = self.syncer.take() {
            s.stop();
        }
        match &self.sync {
            Some(f) => f.sync_data().map_err(|source| Error::Io {
                path: self.path.clone(),
                source,
            }),
            None => Ok(()),
        }
    }

    /// Log one sample on the four signal topics. The chunk is closed first when the sample's
    /// log time is in another whole second than the open chunk's.
    pub fn log(&mut self, s: &Sample) -> Result<(), Error> {
        let ns = time_ns(s.t);
        let second = ns / (CHUNK_SECONDS * 1_000_000_000);
        if self.open_second.is_some_and(|open| open != second) {
            self.flush_chunk()?;
        }
        self.open_second = Some(second);
        self.write_one(0, s.t, ns, s.x)?;
        self.write_one(1, s.t, ns, s.y)?;
        self.write_one(2, s.t, ns, s.u)?;
        self.write_one(3, s.t, ns, s.loads)?;
        self.last_t = s.t;
        self.samples += 1;
        Ok(())
    }

    /// Log an event at time `t` (s) on `/events`; its chunk is closed at once, so the event
    /// survives a later kill.
    pub fn event(&mut self, t: f64, kind: EventKind, message: &str) -> Result<(), Error> {
        self.log_event(&LogEvent::new(kind, message).at(t))
    }

    /// Log an event with structured fields (see [`LogEvent`]) on `/events`.
    pub fn log_event(&mut self, event: &LogEvent) -> Result<(), Error> {
        let t = event.t.unwrap_or(self.last_t);
        self.buf = event.to_json(self.last_t);
        self.write_message(self.events_channel, time_ns(t))?;
        self.events += 1;
        self.flush_chunk()
    }

    /// Finish a completed run: write the `flexair` metadata record (outcome `completed`) and
    /// the summary; close the file.
    pub fn finish(self) -> Result<FinishedLog, Error> {
        self.finish_with(None)
    }

    /// Finish the log with `event` (written on `/events`) as its last record: the `flexair`
    /// metadata record gets `outcome` = `completed` (no event or an `info` one), `error` or
    /// `interrupted`, and for the last two `error` = the event's message; `end_time_s` is the
    /// time of the last sample. Then the summary and the footer; the file is forced to disk and
    /// renamed from `NAME.partial` to `NAME`.
    pub fn finish_with(mut self, event: Option<LogEvent>) -> Result<FinishedLog, Error> {
        self.finish_inner(event)
    }

    fn finish_inner(&mut self, event: Option<LogEvent>) -> Result<FinishedLog, Error> {
        self.finished = true;
        let outcome = event
            .as_ref()
            .map_or(Outcome::Completed, |e| e.kind.outcome());
        if let Some(e) = &event {
            self.log_event(e)?;
        }
        let mut metadata = std::mem::take(&mut self.metadata);
        metadata.insert("outcome".into(), outcome.as_str().into());
        if let Some(e) = event.as_ref().filter(|_| outcome != Outcome::Completed) {
            metadata.insert("error".into(), e.message.clone());
        }
        if self.samples > 0 {
            metadata.insert("end_time_s".into(), self.last_t.to_string());
        }
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: METADATA_NAME.into(),
                metadata,
            })
            .map_err(|e| self.log_err(e))?;
        let summary = self.writer.finish().map_err(|e| self.log_err(e))?;
        self.sync_file()?;
        std::fs::rename(&self.partial, &self.final_path).map_err(|source| Error::Io {
            path: self.path.clone(),
            source,
        })?;
        let stats = summary.stats.unwrap_or_default();
        Ok(FinishedLog {
            path: self.path.clone(),
            outcome,
            samples: self.samples,
            events: self.events,
            messages: stats.message_count,
            chunks: stats.chunk_count,
        })
    }
}

/// The message of the `interrupted` event of a logger dropped without being finished.
pub(crate) fn dropped_message() -> &'static str {
    if std::thread::panicking() {
        "log dropped while its thread panicked (the run did not finish)"
    } else {
        "log dropped before it was finished"
    }
}

impl Drop for McapLogger {
    /// A logger dropped without [`McapLogger::finish`] finishes its file with an `interrupted`
    /// event (errors are ignored: there is no one to report them to).
    fn drop(&mut self) {
        if !self.finished {
            let _ = self.finish_inner(Some(LogEvent::interrupted(dropped_message())));
        }
    }
}
