//! Recovery of truncated or damaged MCAP files: [`recover`] (file to file) and
//! [`recover_bytes`] (in memory).
//!
//! The input is read record by record from the start. Recovery keeps the schemas and channels,
//! every chunk that is complete (whole record present, decompresses to its stated size, CRC
//! right, every record inside it well formed: a chunk is kept whole or not at all), messages
//! outside chunks, complete attachments and complete metadata records. It stops at the data
//! section's end or at the first record that is not whole (a torn last chunk, a chunk the
//! writer never closed, a cut inside a record header). Indexes, statistics and the summary are
//! not copied but written anew. The output is a valid MCAP file with a `recovered` metadata
//! record; the [`RecoverReport`] lists what was kept and what was dropped.
//!
//! No input panics: lengths are checked against the bytes present before anything is read or
//! allocated, decompression is bounded by the chunk's stated size, and a record is at most
//! [`MAX_RECORD`] bytes.

use super::write_options;
use crate::error::Error;
use mcap::records::{Record, op};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{BufReader, BufWriter, Cursor, Read, Seek, Write};
use std::path::Path;

/// Largest record (or decompressed chunk) recovery reads into memory: 1 GiB. A flexair chunk
/// holds about [`CHUNK_BYTES`](super::CHUNK_BYTES) plus one sample.
pub const MAX_RECORD: u64 = 1 << 30;

/// What [`recover`] kept and dropped.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RecoverReport {
    /// The input (as given).
    pub input: String,
    /// Size of the input (bytes).
    pub input_bytes: u64,
    /// Bytes of whole records from the start of the input; everything after was dropped.
    pub valid_bytes: u64,
    /// Whether the input's data section was complete (its end record was reached).
    pub complete: bool,
    /// Messages recovered per topic.
    pub messages: BTreeMap<String, u64>,
    /// Complete chunks recovered (chunks without messages included).
    pub chunks: u64,
    /// Schemas recovered.
    pub schemas: u64,
    /// Channels recovered.
    pub channels: u64,
    /// Attachments recovered.
    pub attachments: u64,
    /// Names of the metadata records recovered, in file order (the `recovered` record that
    /// recovery adds is not listed).
    pub metadata: Vec<String>,
    /// Log time of the last recovered message (s).
    pub last_log_time_s: Option<f64>,
    /// What was dropped, in file order.
    pub dropped: Vec<Dropped>,
}

impl RecoverReport {
    /// Messages recovered on all topics.
    pub fn total_messages(&self) -> u64 {
        self.messages.values().sum()
    }
}

/// A part of the input that was not recovered.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Dropped {
    /// Byte offset in the input.
    pub offset: u64,
    /// Bytes dropped from `offset` on.
    pub bytes: u64,
    /// What it was (`chunk`, `attachment`, `metadata`, `message`, `record`, ...).
    pub what: String,
    /// Why it was dropped.
    pub reason: String,
    /// Records dropped: 1, or the number of messages of one chunk dropped for the same reason
    /// (e.g. on a channel whose definition was lost).
    pub count: u64,
}

/// Recover `input` (a possibly truncated MCAP file) into a valid MCAP file `output`. The
/// output is written to a temporary file in `output`'s folder and renamed when complete, so
/// `output` is either the whole result or untouched.
///
/// Fails (without writing `output`) when `input` cannot be read, is empty or not an MCAP file,
/// when no complete message could be recovered, or when `output` is `input`.
pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, Error> {
    let name = input.display().to_string();
    let io_err = |path: &Path| {
        let path = path.display().to_string();
        move |source| Error::Io { path, source }
    };
    let file = std::fs::File::open(input).map_err(io_err(input))?;
    let len = file.metadata().map_err(io_err(input))?.len();
    if output.exists()
        && let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize())
        && a == b
    {
        return Err(Error::Log {
            path: name,
            message: "the output must be another file than the input".into(),
        });
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = output
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .ok_or_else(|| Error::Log {
            path: output.display().to_string(),
            message: "the output is not a file name".into(),
        })?;
    let tmp = dir.join(format!(".{file_name}.recovering-{}", std::process::id()));
    // Reported under the output's name: the temporary name means nothing to the caller.
    let out = std::fs::File::create(&tmp).map_err(io_err(output))?;
    let result =
        scan(BufReader::new(file), len, &name, BufWriter::new(out)).and_then(|(w, report)| {
            let f = w.into_inner().map_err(|e| Error::Io {
                path: output.display().to_string(),
                source: e.into_error(),
            })?;
            f.sync_all().map_err(io_err(output))?;
            drop(f);
            std::fs::rename(&tmp, output).map_err(io_err(output))?;
            Ok(report)
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// [`recover`] in memory: the recovered MCAP file and the report. `name` is used in messages.
pub fn recover_bytes(input: &[u8], name: &str) -> Result<(Vec<u8>, RecoverReport), Error> {
    let (out, report) = scan(input, input.len() as u64, name, Cursor::new(Vec::new()))?;
    Ok((out.into_inner(), report))
}

/// The record kind of an opcode, for messages.
fn kind(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "private record",
    }
}

/// Opcodes of the MCAP specification and private ones (0x80 and up); anything else means the
/// bytes are not a record.
fn known_opcode(opcode: u8) -> bool {
    (op::HEADER..=op::DATA_END).contains(&opcode) || opcode >= 0x80
}

/// One step of reading the input.
enum Next {
    /// A whole record at `offset`, its body in the scanner's buffer.
    Record { offset: u64, opcode: u8 },
    /// The input ended on a record boundary.
    End,
    /// The rest of the input is not a whole record (already reported as dropped).
    Stop,
}

/// Reads whole records from the input.
struct Scanner<R: Read> {
    r: R,
    pos: u64,
    len: u64,
    body: Vec<u8>,
}

impl<R: Read> Scanner<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<()> {
        self.r.read_exact(buf)?;
        self.pos += buf.len() as u64;
        Ok(())
    }

    fn next(&mut self, report: &mut RecoverReport) -> std::io::Result<Next> {
        let offset = self.pos;
        let remaining = self.len - offset;
        if remaining == 0 {
            return Ok(Next::End);
        }
        let mut drop_rest = |what: &str, reason: String| {
            report.dropped.push(Dropped {
                offset,
                bytes: remaining,
                what: what.into(),
                reason,
                count: 1,
            });
            Ok(Next::Stop)
        };
        if remaining < 9 {
            return drop_rest(
                "record",
                format!("torn record header: {remaining} of 9 bytes present"),
            );
        }
        let mut head = [0u8; 9];
        self.read(&mut head)?;
        let opcode = head[0];
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&head[1..]);
        let len = u64::from_le_bytes(len_bytes);
        if !known_opcode(opcode) {
            return drop_rest(
                "data",
                format!("not an MCAP record (opcode 0x{opcode:02x}): the rest is unreadable"),
            );
        }
        let available = remaining - 9;
        if len > available {
            let reason = if opcode == op::CHUNK && len == u64::MAX {
                "unfinished: the writer stopped while this chunk was open".to_string()
            } else {
                format!("torn: {available} of {len} bytes present")
            };
            return drop_rest(kind(opcode), reason);
        }
        if len > MAX_RECORD {
            // Whole, but too large to read: skip it.
            std::io::copy(&mut (&mut self.r).take(len), &mut std::io::sink())?;
            self.pos += len;
            report.dropped.push(Dropped {
                offset,
                bytes: 9 + len,
                what: kind(opcode).into(),
                reason: format!("{len} bytes: larger than the {MAX_RECORD} bytes recovery reads"),
                count: 1,
            });
            return self.next(report);
        }
        self.body.clear();
        self.body.resize(len as usize, 0);
        let mut body = std::mem::take(&mut self.body);
        let read = self.read(&mut body);
        self.body = body;
        read?;
        Ok(Next::Record { offset, opcode })
    }
}

/// The output writer and the recovered schema/channel ids.
struct Out<W: Write + Seek> {
    w: mcap::Writer<W>,
    name: String,
    topics: BTreeMap<u16, String>,
    report: RecoverReport,
}

/// Whether a writer error is the output failing (fatal) rather than a record it refuses.
fn output_failed(e: &mcap::McapError) -> bool {
    matches!(
        e,
        mcap::McapError::Io(_) | mcap::McapError::AttemptedWriteAfterFailure
    )
}

impl<W: Write + Seek> Out<W> {
    fn fatal(&self, e: mcap::McapError) -> Error {
        Error::Log {
            path: self.name.clone(),
            message: format!("writing the recovered file: {e}"),
        }
    }

    fn drop_record(&mut self, offset: u64, bytes: u64, what: &str, reason: String) {
        if let Some(last) = self.report.dropped.last_mut()
            && last.offset == offset
            && last.what == what
            && last.reason == reason
        {
            last.count += 1;
            return;
        }
        self.report.dropped.push(Dropped {
            offset,
            bytes,
            what: what.into(),
            reason,
            count: 1,
        });
    }

    /// Apply a schema, channel or message (from a chunk or outside one). A record the output
    /// refuses (a conflicting redefinition, a message on an unknown channel) is dropped.
    fn apply(&mut self, record: Record<'_>, offset: u64, bytes: u64) -> Result<(), Error> {
        let result = match &record {
            Record::Schema { header, data } => self
                .w
                .add_schema_with_id(header.id, &header.name, &header.encoding, data)
                .map(|_| self.report.schemas += 1),
            Record::Channel(c) => self
                .w
                .add_channel_with_id(
                    c.id,
                    c.schema_id,
                    &c.topic,
                    &c.message_encoding,
                    &c.metadata,
                )
                .map(|_| {
                    if self.topics.insert(c.id, c.topic.clone()).is_none() {
                        self.report.channels += 1;
                    }
                }),
            Record::Message { header, data } => {
                self.w.write_to_known_channel(header, data).map(|_| {
                    let topic = self.topics.get(&header.channel_id).cloned();
                    *self
                        .report
                        .messages
                        .entry(topic.unwrap_or_default())
                        .or_default() += 1;
                    let t = header.log_time as f64 * 1e-9;
                    let last = self.report.last_log_time_s.get_or_insert(t);
                    *last = last.max(t);
                })
            }
            _ => Ok(()),
        };
        match result {
            Ok(()) => Ok(()),
            Err(e) if output_failed(&e) => Err(self.fatal(e)),
            Err(e) => {
                let what = kind(record.opcode());
                self.drop_record(offset, bytes, what, e.to_string());
                Ok(())
            }
        }
    }

    /// A whole chunk record: kept whole or dropped whole.
    fn chunk(&mut self, body: &[u8], offset: u64) -> Result<(), Error> {
        let bytes = 9 + body.len() as u64;
        let records = match chunk_records(body) {
            Ok(r) => r,
            Err(reason) => {
                self.drop_record(offset, bytes, "chunk", reason);
                return Ok(());
            }
        };
        self.report.chunks += 1;
        for r in records {
            self.apply(r, offset, bytes)?;
        }
        Ok(())
    }

    fn attachment(&mut self, body: &[u8], offset: u64) -> Result<(), Error> {
        let bytes = 9 + body.len() as u64;
        // mcap's parser slices past the header without checking that the CRC fits: check first.
        let fits = attachment_header_len(body)
            .and_then(|n| n.checked_add(4))
            .is_some_and(|n| n <= body.len());
        if !fits {
            self.drop_record(offset, bytes, "attachment", "malformed header".into());
            return Ok(());
        }
        match mcap::parse_record(op::ATTACHMENT, body) {
            Ok(Record::Attachment { header, data, .. }) => {
                let a = mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                };
                self.w.attach(&a).map_err(|e| self.fatal(e))?;
                self.report.attachments += 1;
            }
            Ok(_) => {}
            Err(e) => self.drop_record(offset, bytes, "attachment", e.to_string()),
        }
        Ok(())
    }

    fn metadata(&mut self, body: &[u8], offset: u64) -> Result<(), Error> {
        match mcap::parse_record(op::METADATA, body) {
            Ok(Record::Metadata(m)) => {
                self.w.write_metadata(&m).map_err(|e| self.fatal(e))?;
                self.report.metadata.push(m.name);
            }
            Ok(_) => {}
            Err(e) => {
                let bytes = 9 + body.len() as u64;
                self.drop_record(offset, bytes, "metadata", e.to_string());
            }
        }
        Ok(())
    }
}

/// Byte length of an attachment record's header up to and including its data length field, if
/// the body holds it.
fn attachment_header_len(body: &[u8]) -> Option<usize> {
    let mut p = 16usize; // log time, create time
    for _ in 0..2 {
        let n = body.get(p..p.checked_add(4)?)?;
        let n = u32::from_le_bytes([n[0], n[1], n[2], n[3]]) as usize;
        p = p.checked_add(4)?.checked_add(n)?;
    }
    let end = p.checked_add(8)?;
    (end <= body.len()).then_some(end)
}

/// The decompressed records of a chunk, all of them well formed, or why the chunk is dropped.
fn chunk_records(body: &[u8]) -> Result<Vec<Record<'static>>, String> {
    let (header, data) = match mcap::parse_record(op::CHUNK, body) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return Err("not a chunk".into()),
        Err(e) => return Err(format!("unreadable chunk header: {e}")),
    };
    if header.uncompressed_size > MAX_RECORD {
        return Err(format!(
            "states {} uncompressed bytes, more than the {MAX_RECORD} recovery reads",
            header.uncompressed_size
        ));
    }
    let size = header.uncompressed_size as usize;
    let plain: Cow<[u8]> = match header.compression.as_str() {
        "" => data,
        "zstd" => {
            Cow::Owned(zstd::bulk::decompress(&data, size).map_err(|e| format!("zstd: {e}"))?)
        }
        "lz4" => {
            let mut d = lz4::Decoder::new(&data[..]).map_err(|e| format!("lz4: {e}"))?;
            let mut v = Vec::new();
            (&mut d)
                .take(header.uncompressed_size.saturating_add(1))
                .read_to_end(&mut v)
                .map_err(|e| format!("lz4: {e}"))?;
            Cow::Owned(v)
        }
        other => return Err(format!("unsupported compression `{other}`")),
    };
    if plain.len() != size {
        return Err(format!(
            "decompresses to {} bytes, its header states {size}",
            plain.len()
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&plain);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC mismatch (stored {:08x}, computed {crc:08x})",
                header.uncompressed_crc
            ));
        }
    }
    let mut records = Vec::new();
    let mut p = 0usize;
    while p < plain.len() {
        let head = plain
            .get(p..p + 9)
            .ok_or_else(|| format!("torn record header inside the chunk at byte {p}"))?;
        let opcode = head[0];
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&head[1..]);
        let len = u64::from_le_bytes(len_bytes);
        let start = p + 9;
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| start.checked_add(l))
            .filter(|&e| e <= plain.len())
            .ok_or_else(|| format!("record at byte {p} runs past the chunk's end"))?;
        let r = mcap::parse_record(opcode, &plain[start..end])
            .map_err(|e| format!("{} at byte {p} inside the chunk: {e}", kind(opcode)))?;
        records.push(r.into_owned());
        p = end;
    }
    Ok(records)
}

/// Read `r` (`len` bytes) and write what is whole to `out`.
fn scan<R: Read, W: Write + Seek>(
    r: R,
    len: u64,
    name: &str,
    out: W,
) -> Result<(W, RecoverReport), Error> {
    let log_err = |message: String| Error::Log {
        path: name.to_string(),
        message,
    };
    let io_err = |source| Error::Io {
        path: name.to_string(),
        source,
    };
    if len == 0 {
        return Err(log_err("empty file: not an MCAP file".into()));
    }
    let mut s = Scanner {
        r,
        pos: 0,
        len,
        body: Vec::new(),
    };
    let n = len.min(mcap::MAGIC.len() as u64) as usize;
    let mut magic = [0u8; 8];
    s.read(&mut magic[..n]).map_err(io_err)?;
    if magic[..n] != mcap::MAGIC[..n] {
        return Err(log_err(
            "not an MCAP file (it does not start with the MCAP magic bytes)".into(),
        ));
    }
    if n < mcap::MAGIC.len() {
        return Err(log_err(format!(
            "only {len} bytes, cut inside the MCAP magic: nothing to recover"
        )));
    }
    let mut report = RecoverReport {
        input: name.to_string(),
        input_bytes: len,
        valid_bytes: s.pos,
        ..Default::default()
    };
    // The header record names the profile and the writing library; keep them.
    let mut first = s.next(&mut report).map_err(io_err)?;
    let mut profile = String::new();
    let mut library = format!("flexair {}", env!("CARGO_PKG_VERSION"));
    if let Next::Record {
        opcode: op::HEADER, ..
    } = first
    {
        if let Ok(Record::Header(h)) = mcap::parse_record(op::HEADER, &s.body) {
            profile = h.profile;
            library = h.library;
        }
        report.valid_bytes = s.pos;
        first = s.next(&mut report).map_err(io_err)?;
    }
    let w = write_options()
        .profile(profile)
        .library(library)
        .create(out)
        .map_err(|e| log_err(format!("writing the recovered file: {e}")))?;
    let mut o = Out {
        w,
        name: name.to_string(),
        topics: BTreeMap::new(),
        report,
    };
    let mut next = first;
    // `End` and `Stop` (already reported) both end the loop.
    while let Next::Record { offset, opcode } = next {
        o.report.valid_bytes = s.pos;
        let body = std::mem::take(&mut s.body);
        let bytes = 9 + body.len() as u64;
        match opcode {
            op::DATA_END | op::FOOTER => {
                o.report.complete = true;
                break;
            }
            op::CHUNK => o.chunk(&body, offset)?,
            op::ATTACHMENT => o.attachment(&body, offset)?,
            op::METADATA => o.metadata(&body, offset)?,
            op::SCHEMA | op::CHANNEL | op::MESSAGE => match mcap::parse_record(opcode, &body) {
                Ok(r) => o.apply(r, offset, bytes)?,
                Err(e) => o.drop_record(offset, bytes, kind(opcode), e.to_string()),
            },
            // Indexes, statistics and summary offsets are written anew; a second header and
            // private records are not kept.
            _ => {}
        }
        s.body = body;
        next = s.next(&mut o.report).map_err(io_err)?;
    }
    let report = o.report;
    if report.total_messages() == 0 {
        let why = match report.dropped.first() {
            Some(d) => format!(
                "; at byte {} of {}: {} {}",
                d.offset, report.input_bytes, d.what, d.reason
            ),
            None => String::new(),
        };
        return Err(log_err(format!(
            "nothing to recover: no complete message in {} bytes{why}",
            report.input_bytes
        )));
    }
    let mut meta = BTreeMap::new();
    meta.insert("source".to_string(), name.to_string());
    meta.insert("input_bytes".into(), report.input_bytes.to_string());
    meta.insert("valid_bytes".into(), report.valid_bytes.to_string());
    meta.insert("complete".into(), report.complete.to_string());
    meta.insert("messages".into(), report.total_messages().to_string());
    meta.insert(
        "messages_per_topic".into(),
        serde_json::to_string(&report.messages).unwrap_or_default(),
    );
    meta.insert("chunks".into(), report.chunks.to_string());
    meta.insert(
        "dropped".into(),
        serde_json::to_string(&report.dropped).unwrap_or_default(),
    );
    if let Some(t) = report.last_log_time_s {
        meta.insert("last_log_time_s".into(), t.to_string());
    }
    meta.insert(
        "recovered_by".into(),
        format!("flexair {}", env!("CARGO_PKG_VERSION")),
    );
    let mut w = o.w;
    let fatal = |e: mcap::McapError| log_err(format!("writing the recovered file: {e}"));
    w.write_metadata(&mcap::records::Metadata {
        name: "recovered".into(),
        metadata: meta,
    })
    .map_err(fatal)?;
    w.finish().map_err(fatal)?;
    Ok((w.into_inner(), report))
}
