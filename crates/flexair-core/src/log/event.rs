//! Events of a log: what happened during a run and how it ended.
//!
//! An event is one JSON message on the `/events` channel,
//! `{"t": time_s, "kind": "error" | "interrupted" | "info", "message": "...", ...}`, with
//! structured fields after the message (for a simulation error: `code`, `solver`, `hint`, ...).
//! The event a log is finished with also sets the `outcome` of the `flexair` metadata record.

use crate::error::Error;
use std::collections::BTreeMap;

/// What kind of event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The run stopped on an error.
    Error,
    /// The run was stopped before its end (Ctrl-C, a dropped logger, a panic).
    Interrupted,
    /// Information; a log finished with an `info` event has the outcome `completed`.
    Info,
}

impl EventKind {
    /// `error`, `interrupted` or `info`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Error => "error",
            Self::Interrupted => "interrupted",
            Self::Info => "info",
        }
    }

    /// The outcome of a log finished with an event of this kind.
    pub fn outcome(self) -> Outcome {
        match self {
            Self::Error => Outcome::Error,
            Self::Interrupted => Outcome::Interrupted,
            Self::Info => Outcome::Completed,
        }
    }
}

/// How a run ended: the `outcome` entry of the `flexair` metadata record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// Finished normally.
    Completed,
    /// Stopped on an error (the `error` entry holds its message).
    Error,
    /// Stopped before its end (the `error` entry says why).
    Interrupted,
}

impl Outcome {
    /// `completed`, `error` or `interrupted`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Error => "error",
            Self::Interrupted => "interrupted",
        }
    }
}

/// One event of the `/events` channel.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEvent {
    /// Simulation time (s); `None` writes the time of the last logged sample (0 before any).
    pub t: Option<f64>,
    /// Kind.
    pub kind: EventKind,
    /// Human-readable message.
    pub message: String,
    /// Structured fields written after `t`, `kind` and `message` (which they cannot replace).
    pub fields: BTreeMap<String, serde_json::Value>,
}

impl LogEvent {
    /// An event of `kind` at the time of the last logged sample.
    pub fn new(kind: EventKind, message: impl Into<String>) -> Self {
        Self {
            t: None,
            kind,
            message: message.into(),
            fields: BTreeMap::new(),
        }
    }

    /// An `error` event.
    pub fn error(message: impl Into<String>) -> Self {
        Self::new(EventKind::Error, message)
    }

    /// An `interrupted` event.
    pub fn interrupted(message: impl Into<String>) -> Self {
        Self::new(EventKind::Interrupted, message)
    }

    /// An `info` event.
    pub fn info(message: impl Into<String>) -> Self {
        Self::new(EventKind::Info, message)
    }

    /// At simulation time `t` (s).
    pub fn at(mut self, t: f64) -> Self {
        self.t = Some(t);
        self
    }

    /// With a structured field.
    pub fn with(mut self, key: &str, value: impl Into<serde_json::Value>) -> Self {
        self.fields.insert(key.to_string(), value.into());
        self
    }

    /// The `error` event of a flexair error: the message is the error's text, `code` names the
    /// variant (`non_finite_state`, `newton_failed`, ...), and the variant's fields follow
    /// (`solver`, `hint`, `residual`, `step`, `max_steps`, `path`, ...). Errors that carry a
    /// simulation time set `t`; the others leave it to the logger (time of the last sample).
    /// [`Error::Interrupted`] gives an `interrupted` event at the time reached.
    pub fn from_error(err: &Error) -> Self {
        let e = Self::error(err.to_string());
        match err {
            Error::Interrupted { time } => Self::interrupted(err.to_string())
                .at(*time)
                .with("code", "interrupted"),
            Error::UnknownParameter { path, .. } => e
                .with("code", "unknown_parameter")
                .with("path", path.as_str()),
            Error::Config(c) => e
                .with("code", "config")
                .with("file", c.file.as_str())
                .with("problems", c.diagnostics.len()),
            Error::Io { path, source } => e
                .with("code", "io")
                .with("path", path.as_str())
                .with("cause", source.to_string()),
            Error::InvalidSetting { field, .. } => e
                .with("code", "invalid_setting")
                .with("field", field.as_str()),
            Error::UnknownSolver { name, .. } => {
                e.with("code", "unknown_solver").with("name", name.as_str())
            }
            Error::NonFiniteState { time, solver, hint } => e
                .at(*time)
                .with("code", "non_finite_state")
                .with("solver", solver.as_str())
                .with("hint", hint.as_str()),
            Error::NewtonFailed {
                time,
                residual,
                solver,
                hint,
            } => e
                .at(*time)
                .with("code", "newton_failed")
                .with("solver", solver.as_str())
                .with("residual", *residual)
                .with("hint", hint.as_str()),
            Error::StepSizeTooSmall { time, step, solver } => e
                .at(*time)
                .with("code", "step_size_too_small")
                .with("solver", solver.as_str())
                .with("step", *step),
            Error::TooManySteps {
                time,
                max_steps,
                solver,
            } => e
                .at(*time)
                .with("code", "too_many_steps")
                .with("solver", solver.as_str())
                .with("max_steps", *max_steps),
            Error::UnknownName { kind, name, .. } => e
                .with("code", "unknown_name")
                .with("name_kind", kind.as_str())
                .with("name", name.as_str()),
            Error::InvalidArgument { what, .. } => e
                .with("code", "invalid_argument")
                .with("what", what.as_str()),
            Error::Trim(f) => e.with("code", "trim").with("reason", f.reason.as_str()),
            Error::Log { path, .. } => e.with("code", "log").with("path", path.as_str()),
        }
    }

    /// The JSON message, with `t_default` when the event has no time: `t`, `kind` and
    /// `message` first, then the fields in key order. Non-finite numbers are written as `null`.
    pub(crate) fn to_json(&self, t_default: f64) -> Vec<u8> {
        let text = |v: &serde_json::Value| serde_json::to_string(v).unwrap_or_default();
        let mut out = format!(
            "{{\"t\":{},\"kind\":\"{}\",\"message\":{}",
            text(&serde_json::json!(self.t.unwrap_or(t_default))),
            self.kind.as_str(),
            text(&self.message.as_str().into()),
        );
        for (k, v) in &self.fields {
            if !matches!(k.as_str(), "t" | "kind" | "message") {
                out.push(',');
                out.push_str(&text(&k.as_str().into()));
                out.push(':');
                out.push_str(&text(v));
            }
        }
        out.push('}');
        out.into_bytes()
    }
}

/// The JSON Schema of the `/events` channel.
pub(crate) fn schema() -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({
        "title": "flexair.events",
        "type": "object",
        "properties": {
            "t": {"type": ["number", "null"], "description": "simulation time (s)"},
            "kind": {"type": "string", "enum": ["error", "interrupted", "info"]},
            "message": {"type": "string"},
            "code": {
                "type": "string",
                "description": "error variant, e.g. non_finite_state, newton_failed, log"
            },
            "solver": {"type": "string", "description": "integrator"},
            "hint": {"type": "string", "description": "likely cause"},
        },
        "required": ["t", "kind", "message"],
        "additionalProperties": true,
    }))
    .unwrap_or_default()
}
