//! [`ThreadedLogger`]: an [`McapLogger`] on a background writer thread.

use super::{EventKind, FinishedLog, LogEvent, McapLogger};
use crate::error::Error;
use crate::model::Model;
use crate::sim::{RunSummary, Sample};
use std::sync::mpsc::{Receiver, SyncSender};
use std::thread::JoinHandle;

/// What the simulation thread hands to the writer, in order.
enum ToWriter {
    Sample(f64, Vec<f64>),
    Event(Box<LogEvent>),
    Metadata(String, String),
}

/// Writes an MCAP log on a background thread: the simulation thread copies each sample into a
/// recycled buffer and hands it over, so formatting and compression run in parallel with the
/// integration. Buffers circulate through two bounded channels, so the steady state does not
/// allocate. Events and metadata travel through the same queue, in order with the samples.
///
/// Finish it with [`ThreadedLogger::finish`] or [`ThreadedLogger::finish_with`]. Dropped
/// without that (an early return, a panic), it waits for the writer and finishes the file with
/// an `interrupted` event, so the file is never lost.
#[derive(Debug)]
pub struct ThreadedLogger {
    to_writer: Option<SyncSender<ToWriter>>,
    free: Receiver<Vec<f64>>,
    handle: Option<JoinHandle<(McapLogger, Result<(), Error>)>>,
    sizes: [usize; 4],
    path: String,
}

/// Buffers in flight between the simulation and the writer thread.
const IN_FLIGHT: usize = 256;

impl ThreadedLogger {
    /// Start the writer thread for `logger`.
    pub fn new(mut logger: McapLogger, model: &Model) -> Self {
        let sizes = [
            model.n_states(),
            model.n_outputs(),
            model.n_inputs(),
            model.loads.len(),
        ];
        let path = logger.path().to_string();
        let total: usize = sizes.iter().sum();
        let (to_writer, from_sim) = std::sync::mpsc::sync_channel::<ToWriter>(IN_FLIGHT);
        let (give_back, free) = std::sync::mpsc::sync_channel::<Vec<f64>>(IN_FLIGHT + 1);
        for _ in 0..IN_FLIGHT {
            let _ = give_back.send(vec![0.0; total]);
        }
        let handle = std::thread::spawn(move || {
            let mut result = Ok(());
            for msg in from_sim {
                match msg {
                    ToWriter::Sample(t, buf) => {
                        if result.is_ok() {
                            let (x, rest) = buf.split_at(sizes[0]);
                            let (y, rest) = rest.split_at(sizes[1]);
                            let (u, l) = rest.split_at(sizes[2]);
                            result = logger.log(&Sample {
                                t,
                                x,
                                u,
                                y,
                                loads: l,
                            });
                        }
                        let _ = give_back.send(buf);
                    }
                    ToWriter::Event(e) => {
                        if result.is_ok() {
                            result = logger.log_event(&e);
                        }
                    }
                    ToWriter::Metadata(k, v) => logger.set_metadata(&k, v),
                }
            }
            (logger, result)
        });
        Self {
            to_writer: Some(to_writer),
            free,
            handle: Some(handle),
            sizes,
            path,
        }
    }

    /// The log file.
    pub fn path(&self) -> &str {
        &self.path
    }

    fn stopped(&self) -> Error {
        Error::Log {
            path: self.path.clone(),
            message: "the log writer thread stopped".into(),
        }
    }

    fn send(&mut self, msg: ToWriter) -> Result<(), Error> {
        match &self.to_writer {
            Some(tx) => tx.send(msg).map_err(|_| self.stopped()),
            None => Err(self.stopped()),
        }
    }

    /// Queue one sample (blocks only when the writer is `IN_FLIGHT` samples behind).
    pub fn log(&mut self, s: &Sample) -> Result<(), Error> {
        let [nx, ny, nu, nl] = self.sizes;
        if s.x.len() != nx || s.y.len() != ny || s.u.len() != nu || s.loads.len() != nl {
            return Err(Error::invalid(
                "log sample",
                format!(
                    "expected {nx} states, {ny} outputs, {nu} inputs and {nl} loads, found {}, {}, {} and {}",
                    s.x.len(),
                    s.y.len(),
                    s.u.len(),
                    s.loads.len()
                ),
            ));
        }
        let mut buf = self.free.recv().map_err(|_| self.stopped())?;
        buf[..nx].copy_from_slice(s.x);
        buf[nx..nx + ny].copy_from_slice(s.y);
        buf[nx + ny..nx + ny + nu].copy_from_slice(s.u);
        buf[nx + ny + nu..].copy_from_slice(s.loads);
        self.send(ToWriter::Sample(s.t, buf))
    }

    /// Queue an event at time `t` (s) for `/events` (see [`McapLogger::event`]).
    pub fn event(&mut self, t: f64, kind: EventKind, message: &str) -> Result<(), Error> {
        self.log_event(LogEvent::new(kind, message).at(t))
    }

    /// Queue an event with structured fields for `/events`.
    pub fn log_event(&mut self, event: LogEvent) -> Result<(), Error> {
        self.send(ToWriter::Event(Box::new(event)))
    }

    /// Add or replace a metadata entry (written when the log is finished).
    pub fn set_metadata(&mut self, key: &str, value: String) -> Result<(), Error> {
        self.send(ToWriter::Metadata(key.to_string(), value))
    }

    /// Record a run's summary in the metadata (see [`McapLogger::set_run_summary`]).
    pub fn set_run_summary(&mut self, summary: &RunSummary) -> Result<(), Error> {
        self.set_metadata(
            "stats",
            serde_json::to_string(&summary.stats).unwrap_or_default(),
        )?;
        self.set_metadata("wall_time_s", summary.wall_time_s.to_string())
    }

    /// Close the queue and wait for the writer to write everything queued.
    fn shutdown(&mut self) -> Result<McapLogger, Error> {
        drop(self.to_writer.take());
        let Some(handle) = self.handle.take() else {
            return Err(self.stopped());
        };
        match handle.join() {
            Ok((logger, Ok(()))) => Ok(logger),
            // The logger's own drop tries to finish the file; after a write error it cannot.
            Ok((_logger, Err(e))) => Err(e),
            Err(_) => Err(Error::Log {
                path: self.path.clone(),
                message: "the log writer thread panicked".into(),
            }),
        }
    }

    /// Wait for the writer, then hand back the logger (to add metadata and finish it).
    pub fn join(mut self) -> Result<McapLogger, Error> {
        self.shutdown()
    }

    /// Wait for the writer and finish the log of a completed run (see [`McapLogger::finish`]).
    pub fn finish(self) -> Result<FinishedLog, Error> {
        self.finish_with(None)
    }

    /// Wait for the writer, then finish the log with `event` as its last record (see
    /// [`McapLogger::finish_with`]).
    pub fn finish_with(mut self, event: Option<LogEvent>) -> Result<FinishedLog, Error> {
        self.shutdown()?.finish_with(event)
    }
}

impl Drop for ThreadedLogger {
    /// Waits for the writer; the logger it hands back finishes the file with an `interrupted`
    /// event as it is dropped.
    fn drop(&mut self) {
        if self.handle.is_some() {
            let _ = self.shutdown();
        }
    }
}
