//! `flexair.read_log`: an MCAP log written by flexair back into arrays (and its events into
//! dicts); `tolerant=True` reads the complete part of a truncated log through the core's
//! recovery (`flexair_core::log::recover_bytes`, in memory).
//!
//! Messages are JSON objects `{"t": ..., "<signal>": number | null, ...}`; nested objects
//! give dotted signal names, so log format 2 (groups as nested objects, the `log_format`
//! metadata entry) and format 1 (flat dotted keys, no entry) read the same, and a newer format
//! is refused. Columns come in message order (format 2: grouped). Numbers are
//! parsed with Rust's correctly rounded `f64` parser, so the arrays are bit-identical to what
//! was simulated (the writer prints the shortest round-trip representation).

use crate::convert::json_to_py;
use crate::errors::{IntoPyResult, flexair_error, guard};
use flexair_core::Error;
use flexair_core::log::{EVENTS_TOPIC, LOG_FORMAT};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Columns of one topic, in message key order.
#[derive(Debug, Default)]
struct Topic {
    name: String,
    keys: Vec<String>,
    columns: Vec<Vec<f64>>,
    /// Unit of every key (from the channel's JSON schema: `"description": "unit: m/s"`).
    units: Vec<String>,
}

/// The units of `keys` in a channel's JSON schema (`t` in s; empty when the schema says none).
fn units_of(schema: Option<&mcap::Schema<'_>>, keys: &[String]) -> Vec<String> {
    let props = schema
        .and_then(|s| serde_json::from_slice::<serde_json::Value>(&s.data).ok())
        .and_then(|v| v.get("properties").cloned());
    keys.iter()
        .map(|k| {
            if k == "t" {
                return "s".to_string();
            }
            // A flat field, else the path through nested objects' properties.
            let field = props.as_ref().and_then(|p| {
                p.get(k).cloned().or_else(|| {
                    let mut cur = p.clone();
                    let mut parts = k.split('.').peekable();
                    while let Some(part) = parts.next() {
                        let next = cur.get(part)?.clone();
                        cur = if parts.peek().is_some() {
                            next.get("properties")?.clone()
                        } else {
                            next
                        };
                    }
                    Some(cur)
                })
            });
            field
                .as_ref()
                .and_then(|p| p.get("description"))
                .and_then(|d| d.as_str())
                .and_then(|d| d.strip_prefix("unit: "))
                .unwrap_or("")
                .to_string()
        })
        .collect()
}

/// Parse a JSON object of numbers and nulls into (key, value) pairs. Nested objects (a log
/// that writes a group such as `{"eta": {"wing_bend_1": ...}}`) give dotted keys
/// (`eta.wing_bend_1`), the names of the signals.
fn parse_flat(data: &[u8], out: &mut Vec<(String, f64)>) -> Result<(), String> {
    out.clear();
    let text = std::str::from_utf8(data).map_err(|e| e.to_string())?;
    let mut i = 0;
    skip_ws(text.as_bytes(), &mut i);
    parse_object(text, &mut i, "", 0, out)?;
    skip_ws(text.as_bytes(), &mut i);
    if i != text.len() {
        return Err(format!("unexpected text after the object at byte {i}"));
    }
    Ok(())
}

fn skip_ws(b: &[u8], i: &mut usize) {
    while *i < b.len() && b[*i].is_ascii_whitespace() {
        *i += 1;
    }
}

/// The object at `i` (at `{`), its keys prefixed with `prefix`; `i` ends after its `}`.
fn parse_object(
    text: &str,
    i: &mut usize,
    prefix: &str,
    depth: usize,
    out: &mut Vec<(String, f64)>,
) -> Result<(), String> {
    let b = text.as_bytes();
    if depth > 16 {
        return Err("objects nested more than 16 deep".into());
    }
    if b.get(*i) != Some(&b'{') {
        return Err("expected a JSON object".into());
    }
    *i += 1;
    skip_ws(b, i);
    if b.get(*i) == Some(&b'}') {
        *i += 1;
        return Ok(());
    }
    loop {
        skip_ws(b, i);
        if b.get(*i) != Some(&b'"') {
            return Err(format!("expected a key at byte {i}"));
        }
        let start = *i;
        *i += 1;
        let mut escaped = false;
        while *i < b.len() && b[*i] != b'"' {
            if b[*i] == b'\\' {
                escaped = true;
                *i += 1;
            }
            *i += 1;
        }
        if *i >= b.len() {
            return Err("unterminated key".into());
        }
        let name = if escaped {
            serde_json::from_str::<String>(&text[start..=*i]).map_err(|e| e.to_string())?
        } else {
            text[start + 1..*i].to_string()
        };
        let key = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}.{name}")
        };
        *i += 1;
        skip_ws(b, i);
        if b.get(*i) != Some(&b':') {
            return Err(format!("expected ':' after key `{key}`"));
        }
        *i += 1;
        skip_ws(b, i);
        if b.get(*i) == Some(&b'{') {
            parse_object(text, i, &key, depth + 1, out)?;
        } else {
            let vstart = *i;
            while *i < b.len() && !matches!(b[*i], b',' | b'}') && !b[*i].is_ascii_whitespace() {
                *i += 1;
            }
            let token = &text[vstart..*i];
            let v = if token == "null" {
                f64::NAN
            } else {
                token
                    .parse::<f64>()
                    .map_err(|_| format!("value of `{key}` is not a number: `{token}`"))?
            };
            out.push((key, v));
        }
        skip_ws(b, i);
        match b.get(*i) {
            Some(b',') => *i += 1,
            Some(b'}') => {
                *i += 1;
                return Ok(());
            }
            _ => return Err("expected ',' or '}'".into()),
        }
    }
}

/// What a log holds: the signal topics' columns and the events.
#[derive(Debug, Default)]
struct Log {
    topics: Vec<Topic>,
    events: Vec<serde_json::Value>,
}

fn read(path: &PathBuf, tolerant: bool) -> Result<Result<Log, String>, Error> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: p.clone(),
        source,
    })?;
    let log_err = |m: String| Error::Log {
        path: p.clone(),
        message: m,
    };
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(log_err(if bytes.is_empty() {
            "empty file: not an MCAP file".into()
        } else {
            "not an MCAP file (it does not start with the MCAP magic bytes)".into()
        }));
    }
    let recovered;
    let data: &[u8] = if tolerant {
        recovered = flexair_core::log::recover_bytes(&bytes, &p)?.0;
        &recovered
    } else {
        &bytes
    };
    let damaged = |e: mcap::McapError| {
        log_err(format!(
            "{e}: the file is truncated or damaged; read_log(path, tolerant=True) reads its \
             complete part and `flexair log recover` repairs it"
        ))
    };
    // Only flexair's own logs: another writer's file is refused before its messages are read.
    let not_flexair = |why: String| {
        log_err(format!(
            "not a flexair log ({why}): read_log reads the logs flexair writes \
             (`flexair simulate --log`, `Aircraft.simulate(log=...)`); read other MCAP files \
             with the `mcap` package"
        ))
    };
    let header = mcap::read::LinearReader::new(data)
        .ok()
        .and_then(|mut r| match r.next() {
            Some(Ok(mcap::records::Record::Header(h))) => Some(h),
            _ => None,
        });
    if let Some(h) = header
        && !h.library.starts_with("flexair")
    {
        return Err(not_flexair(format!("written by {:?}", h.library)));
    }
    // Log formats 1 (flat dotted keys) and 2 (groups as nested objects) read the same; a
    // newer format is refused rather than misread.
    if let Ok(Some(summary)) = mcap::Summary::read(data) {
        for index in &summary.metadata_indexes {
            let Ok(m) = mcap::read::metadata(data, index) else {
                continue;
            };
            let Some(f) = m.metadata.get("log_format") else {
                continue;
            };
            if !f.parse::<u32>().is_ok_and(|f| f <= LOG_FORMAT) {
                return Err(log_err(format!(
                    "log format {f:?} (metadata record `{}`, written by flexair {}) is not one \
                     this flexair reads (formats 1 to {LOG_FORMAT}); read it with a newer flexair",
                    m.name,
                    m.metadata.get("version").map_or("?", |v| v.as_str())
                )));
            }
        }
    }
    let stream = mcap::MessageStream::new(data).map_err(damaged)?;
    let mut log = Log::default();
    let mut row = Vec::new();
    for msg in stream {
        let msg = msg.map_err(damaged)?;
        let schema = msg.channel.schema.as_ref().map(|s| s.name.as_str());
        if !schema.is_some_and(|n| n.starts_with("flexair."))
            || msg.channel.message_encoding != "json"
        {
            return Err(not_flexair(format!(
                "channel `{}` has schema {:?} and encoding {:?}",
                msg.channel.topic,
                schema.unwrap_or(""),
                msg.channel.message_encoding
            )));
        }
        if msg.channel.topic == EVENTS_TOPIC {
            match serde_json::from_slice(&msg.data) {
                Ok(v) => log.events.push(v),
                Err(e) => return Ok(Err(format!("{p}: topic {EVENTS_TOPIC}: {e}"))),
            }
            continue;
        }
        if let Err(e) = parse_flat(&msg.data, &mut row) {
            return Ok(Err(format!("{p}: topic {}: {e}", msg.channel.topic)));
        }
        let topics = &mut log.topics;
        let ti = match topics.iter().position(|t| t.name == msg.channel.topic) {
            Some(i) => i,
            None => {
                let keys: Vec<String> = row.iter().map(|(k, _)| k.clone()).collect();
                topics.push(Topic {
                    name: msg.channel.topic.clone(),
                    units: units_of(msg.channel.schema.as_deref(), &keys),
                    keys,
                    columns: vec![Vec::new(); row.len()],
                });
                topics.len() - 1
            }
        };
        let t = &mut topics[ti];
        let same =
            row.len() == t.keys.len() && row.iter().zip(&t.keys).all(|((k, _), key)| k == key);
        if !same {
            return Ok(Err(format!(
                "{p}: topic {}: a message has different fields than the first one",
                t.name
            )));
        }
        for (c, (_, v)) in t.columns.iter_mut().zip(row.iter()) {
            c.push(*v);
        }
    }
    Ok(Ok(log))
}

/// The key of the units in the native result (`flexair.read_log` moves them to `Log.units`):
/// `{topic: {"t": "s", "<signal>": unit}}`.
const UNITS_KEY: &str = "/units";

/// Read an MCAP log written by flexair (`simulate(log=...)` or `flexair simulate --log`):
/// `{topic: {"t": array, "<signal>": array, ...}}` for the topics `/state`, `/outputs`,
/// `/inputs` and `/loads`; `null` values (non-finite at write time) become NaN. The
/// returned `Log` (a dict) has `units`, the unit of every column, `{topic: {"t": "s",
/// "<signal>": unit}}` (from the channels' JSON schemas). When the log
/// has events (an error, an interruption), `"/events"` holds them as a list of dicts
/// `{"t", "kind", "message", ...}`.
///
/// `tolerant=True` reads the complete part of a truncated or damaged log (every complete
/// chunk, as `flexair log recover` would keep it) instead of raising.
///
/// Raises `FileError` when the file cannot be read, is not an MCAP file or not a flexair log
/// (another writer's, or channels flexair does not write), or (unless
/// `tolerant`) is truncated or damaged; with `tolerant`, when nothing is complete.
#[pyfunction]
#[pyo3(signature = (path, tolerant = false))]
pub fn read_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    tolerant: bool,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        let log = py
            .detach(|| read(&path, tolerant))
            .py(py)?
            .map_err(|m| flexair_error(py, m))?;
        let out = PyDict::new(py);
        let units = PyDict::new(py);
        for t in log.topics {
            let d = PyDict::new(py);
            let u = PyDict::new(py);
            for ((k, c), unit) in t.keys.into_iter().zip(t.columns).zip(t.units) {
                u.set_item(&k, unit)?;
                d.set_item(k, PyArray1::from_vec(py, c))?;
            }
            units.set_item(&t.name, u)?;
            out.set_item(t.name, d)?;
        }
        out.set_item(UNITS_KEY, units)?;
        if !log.events.is_empty() {
            let events = PyList::empty(py);
            for e in &log.events {
                events.append(json_to_py(py, e)?)?;
            }
            out.set_item(EVENTS_TOPIC, events)?;
        }
        Ok(out)
    })
}
