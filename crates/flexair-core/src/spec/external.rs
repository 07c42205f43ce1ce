//! External matrix files: a matrix (or a list of matrices) of the aircraft file given as a
//! reference to a file next to it instead of inline numbers (docs/aircraft-format.md,
//! *External matrix files*):
//!
//! ```toml
//! a0 = { file = "qhh.op4", name = "QHH", index = 3 }   # Nastran OUTPUT4 (spec::op4)
//! generalized_mass_kg = { file = "m.npy" }             # NumPy .npy, versions 1 to 3
//! generalized_stiffness_n_per_m = { file = "k.csv" }   # comma-separated numbers
//! ```
//!
//! [`resolve`] replaces every reference in the located tree by the numbers it names, before the
//! schema check and the typed deserialization, so that every consumer (the model build, the
//! named parameters, the Python bindings) sees plain numbers and nothing needs the files after
//! loading. The numbers keep the reference's position, so a later problem with them (a matrix
//! of the wrong size, found by the model build) is located at the referencing line;
//! [`annotate`] adds the file (and the OP4 matrix) to such messages.
//!
//! Where references are accepted is taken from the JSON Schema of the format: any field whose
//! schema is an array of arrays of numbers (a matrix) or an array of matrices (a list of
//! matrices); a list of matrices may also be a list of references, one per matrix.
//!
//! Safety: a path is relative to the aircraft file's folder and must stay inside it (no `..`,
//! no absolute path, no symbolic link leading out: the canonical paths are compared) unless
//! [`ExternalOptions::allow_outside`] is set; each file and all of them together are bounded in
//! size ([`ExternalOptions::max_file_bytes`], [`ExternalOptions::max_total_bytes`]). Only files
//! that were read as the matrices they are referenced for are recorded in [`ExternalFile`]s,
//! which the logs attach (or, above [`ATTACH_MAX_BYTES`], record by SHA-256).
//!
//! The NPY reader follows the format description of NumPy (`numpy.lib.format`): the magic
//! `\x93NUMPY`, versions 1.0 (2-byte header length), 2.0 and 3.0 (4-byte, 3.0 UTF-8), a
//! header dictionary with `descr`, `fortran_order` and `shape`, then the raw data; real
//! (`f4`, `f8`) and complex (`c8`, `c16`) types in either byte order, C or Fortran order.

use super::op4;
use super::tree::{Entry, Kind, Node, join};
use crate::error::{Diagnostic, Error};
use serde_json::Value;
use sha2::Digest as _;
use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// Default largest external file: 256 MiB.
pub const DEFAULT_MAX_FILE_BYTES: u64 = 256 << 20;

/// Default largest sum of the external files of one aircraft: 1 GiB.
pub const DEFAULT_MAX_TOTAL_BYTES: u64 = 1 << 30;

/// Files up to this size (16 MiB) are attached to logs; larger ones are recorded by their
/// SHA-256, size and path in the log's metadata only.
pub const ATTACH_MAX_BYTES: u64 = 16 << 20;

/// What an aircraft file may reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExternalOptions {
    /// Accept references that leave the aircraft file's folder (`..`, absolute paths,
    /// symbolic links out). Default false (`--allow-external-files`,
    /// `allow_external_files=True`).
    pub allow_outside: bool,
    /// Largest size of one file (bytes).
    pub max_file_bytes: u64,
    /// Largest total size of the distinct files (bytes).
    pub max_total_bytes: u64,
    /// Files up to this size are kept to be attached to logs (default [`ATTACH_MAX_BYTES`]);
    /// larger ones are recorded by SHA-256 only.
    pub attach_max_bytes: u64,
}

impl Default for ExternalOptions {
    fn default() -> Self {
        Self {
            allow_outside: false,
            max_file_bytes: DEFAULT_MAX_FILE_BYTES,
            max_total_bytes: DEFAULT_MAX_TOTAL_BYTES,
            attach_max_bytes: ATTACH_MAX_BYTES,
        }
    }
}

impl ExternalOptions {
    /// The defaults, with references out of the folder allowed or not.
    pub fn allowing_outside(allow: bool) -> Self {
        Self {
            allow_outside: allow,
            ..Self::default()
        }
    }
}

/// One external file an aircraft was loaded from (read, and parsed as the matrices it is
/// referenced for).
#[derive(Clone, PartialEq, Eq)]
pub struct ExternalFile {
    /// The path as the aircraft file writes it (first reference).
    pub reference: String,
    /// The canonical path that was read.
    pub path: PathBuf,
    /// The field paths it gave numbers to, in file order.
    pub fields: Vec<String>,
    /// Size in bytes.
    pub size: u64,
    /// SHA-256 of the contents, lower-case hexadecimal.
    pub sha256: String,
    /// Media type (`application/x-op4`, `application/x-npy`, `text/csv`).
    pub media_type: String,
    /// The contents, kept when at most [`ExternalOptions::attach_max_bytes`] (what logs
    /// attach).
    pub data: Option<Arc<[u8]>>,
}

impl std::fmt::Debug for ExternalFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The contents by their length only (up to 16 MiB).
        f.debug_struct("ExternalFile")
            .field("reference", &self.reference)
            .field("path", &self.path)
            .field("fields", &self.fields)
            .field("size", &self.size)
            .field("sha256", &self.sha256)
            .field("media_type", &self.media_type)
            .field(
                "data",
                &self.data.as_ref().map(|d| format!("{} bytes", d.len())),
            )
            .finish()
    }
}

impl ExternalFile {
    /// The record of this file in a log's metadata (`external_files`).
    pub fn record(&self) -> Value {
        serde_json::json!({
            "file": self.reference,
            "path": self.path.display().to_string(),
            "fields": self.fields,
            "size_bytes": self.size,
            "sha256": self.sha256,
            "attached": self.data.is_some(),
        })
    }
}

/// Where a field's numbers came from, for messages found after loading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    /// The field path of the reference.
    pub field: String,
    /// Line and column of the reference.
    pub position: (usize, usize),
    /// What it names: `` `qhh.op4`, matrix `QHH` `` and the like.
    pub what: String,
}

/// The external files of a loaded aircraft and the fields they gave numbers to.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExternalFiles {
    /// The files, in the order of their first reference.
    pub files: Vec<ExternalFile>,
    /// One per reference.
    pub origins: Vec<Origin>,
}

impl ExternalFiles {
    /// Whether the aircraft references no file.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
    /// The log metadata value `external_files`: a JSON array of [`ExternalFile::record`]s.
    pub fn metadata(&self) -> String {
        Value::Array(self.files.iter().map(ExternalFile::record).collect()).to_string()
    }
}

/// Add the file a field's numbers came from to every diagnostic at (or inside) such a field.
pub fn annotate(ext: &ExternalFiles, diags: &mut [Diagnostic]) {
    for d in diags {
        if let Some(o) = ext.origins.iter().find(|o| within(&d.path, &o.field)) {
            d.message = format!("{} (the numbers come from {})", d.message, o.what);
        }
    }
}

/// Whether `path` is `field` or inside it.
fn within(path: &str, field: &str) -> bool {
    path == field
        || path
            .strip_prefix(field)
            .is_some_and(|rest| rest.starts_with('[') || rest.starts_with('.'))
}

/// The keys of a reference.
const KEYS: [&str; 6] = ["file", "name", "index", "part", "rows", "columns"];

/// What a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// A vector (references are refused with a message).
    Vector,
    /// A matrix.
    Matrix,
    /// A list of matrices.
    List,
}

/// One matrix, row-major.
#[derive(Debug, Clone)]
struct Mat {
    rows: usize,
    cols: usize,
    re: Vec<f64>,
    im: Option<Vec<f64>>,
}

/// A file's contents once parsed.
#[derive(Debug)]
enum Parsed {
    /// OP4: the matrices in file order.
    Op4(Vec<op4::Op4Matrix>),
    /// NPY: shape and data (row-major, converted from Fortran order).
    Npy {
        shape: Vec<usize>,
        re: Vec<f64>,
        im: Option<Vec<f64>>,
    },
    /// CSV: one matrix.
    Csv(Mat),
}

/// A file read once for all its references.
struct Loaded {
    index: usize,
    parsed: Result<Parsed, String>,
}

/// The resolution of one aircraft file.
struct Resolver<'a> {
    file: &'a str,
    base: Option<PathBuf>,
    opts: ExternalOptions,
    root_schema: &'a Value,
    diags: Vec<Diagnostic>,
    out: ExternalFiles,
    cache: BTreeMap<PathBuf, Loaded>,
    total: u64,
}

/// Replace every external matrix reference in `root` by its numbers (module docs). `file`
/// names the aircraft file in messages, `base` is its folder (`None` for text or a value
/// without a file: a reference is then an error), `schema` the format's JSON Schema. All
/// problems are returned together.
pub fn resolve(
    file: &str,
    base: Option<&Path>,
    root: &mut Node,
    schema: &Value,
    opts: ExternalOptions,
) -> Result<ExternalFiles, Vec<Diagnostic>> {
    let mut r = Resolver {
        file,
        base: base.map(Path::to_path_buf),
        opts,
        root_schema: schema,
        diags: Vec::new(),
        out: ExternalFiles::default(),
        cache: BTreeMap::new(),
        total: 0,
    };
    r.walk(root, schema, "");
    if r.diags.is_empty() {
        // File order (the tree of a TOML file has its keys sorted).
        let mut out = r.out;
        out.origins.sort_by_key(|o| o.position);
        let pos = |f: &str| {
            out.origins
                .iter()
                .find(|o| o.field == f)
                .map_or((usize::MAX, 0), |o| o.position)
        };
        let mut files = std::mem::take(&mut out.files);
        for f in &mut files {
            f.fields.sort_by_key(|p| pos(p));
        }
        files.sort_by_key(|f| f.fields.first().map(|p| pos(p)));
        out.files = files;
        Ok(out)
    } else {
        Err(r.diags)
    }
}

/// Whether a tree holds a reference anywhere a matrix is accepted (cheap pre-check).
fn is_reference(n: &Node) -> bool {
    matches!(&n.kind, Kind::Map(e) if e.iter().any(|e| e.key == "file"))
}

impl<'a> Resolver<'a> {
    fn resolve_ref(&self, schema: &'a Value) -> &'a Value {
        let mut s = schema;
        for _ in 0..32 {
            match s.get("$ref").and_then(Value::as_str) {
                Some(r) => match r
                    .strip_prefix('#')
                    .and_then(|p| self.root_schema.pointer(p))
                {
                    Some(t) => s = t,
                    None => return s,
                },
                None => return s,
            }
        }
        s
    }

    /// The schema and its alternatives (`anyOf`, `oneOf`, `allOf`), references resolved.
    fn branches(&self, schema: &'a Value, out: &mut Vec<&'a Value>, depth: usize) {
        let s = self.resolve_ref(schema);
        out.push(s);
        if depth > 8 {
            return;
        }
        for key in ["anyOf", "oneOf", "allOf"] {
            if let Some(bs) = s.get(key).and_then(Value::as_array) {
                for b in bs {
                    self.branches(b, out, depth + 1);
                }
            }
        }
    }

    /// How many array levels down to numbers the schema has (0 for a number).
    fn array_depth(&self, schema: &'a Value, depth: usize) -> Option<usize> {
        if depth > 8 {
            return None;
        }
        let mut bs = Vec::new();
        self.branches(schema, &mut bs, 0);
        for s in bs {
            let tys: Vec<&str> = match s.get("type") {
                Some(Value::String(t)) => vec![t.as_str()],
                Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).collect(),
                _ => continue,
            };
            if tys.contains(&"array") {
                if let Some(items) = s.get("items").filter(|i| i.is_object())
                    && let Some(d) = self.array_depth(items, depth + 1)
                {
                    return Some(d + 1);
                }
            } else if tys.contains(&"number") || tys.contains(&"integer") {
                return Some(0);
            }
        }
        None
    }

    fn want(&self, schema: &'a Value) -> Option<Want> {
        match self.array_depth(schema, 0)? {
            1 => Some(Want::Vector),
            2 => Some(Want::Matrix),
            3 => Some(Want::List),
            _ => None,
        }
    }

    fn walk(&mut self, node: &mut Node, schema: &'a Value, path: &str) {
        // A table where a matrix is expected is a reference (its keys are checked); where a
        // vector is, only one with `file` (the schema check reports other tables).
        let table = matches!(node.kind, Kind::Map(_));
        if table
            && let Some(want) = self.want(schema)
            && (want != Want::Vector || is_reference(node))
        {
            match want {
                Want::Vector => {
                    let file = match &node.kind {
                        Kind::Map(e) => e
                            .iter()
                            .find(|e| e.key == "file")
                            .and_then(|e| match &e.value.kind {
                                Kind::Str(s) => Some(s.clone()),
                                _ => None,
                            })
                            .unwrap_or_default(),
                        _ => String::new(),
                    };
                    self.diag_at(
                        node,
                        path,
                        format!(
                            "`{file}`: an external file can give a matrix or a list of \
                             matrices; this field is a vector: write its numbers inline"
                        ),
                    )
                }
                Want::Matrix | Want::List => self.reference(node, path, want),
            }
            return;
        }
        let mut bs = Vec::new();
        self.branches(schema, &mut bs, 0);
        match &mut node.kind {
            Kind::Map(entries) => {
                for e in entries.iter_mut() {
                    let p = join(path, &e.key);
                    let sub = bs.iter().find_map(|s| {
                        s.get("properties")
                            .and_then(|m| m.get(&e.key))
                            .or_else(|| s.get("additionalProperties").filter(|a| a.is_object()))
                    });
                    if let Some(sub) = sub {
                        self.walk(&mut e.value, sub, &p);
                    }
                }
            }
            Kind::Seq(items) => {
                let sub = bs
                    .iter()
                    .find_map(|s| s.get("items").filter(|i| i.is_object()));
                // Rows of numbers hold no reference: not walked number by number.
                if let Some(sub) = sub
                    && self.array_depth(sub, 0) != Some(0)
                {
                    for (i, it) in items.iter_mut().enumerate() {
                        self.walk(it, sub, &format!("{path}[{i}]"));
                    }
                }
            }
            _ => {}
        }
    }

    fn diag_at(&mut self, node: &Node, path: &str, message: String) {
        self.diags.push(Diagnostic {
            file: self.file.to_string(),
            line: node.line,
            column: node.column,
            path: path.to_string(),
            message,
        });
    }

    /// Replace the reference `node` by the matrix (or list) it names.
    fn reference(&mut self, node: &mut Node, path: &str, want: Want) {
        let Kind::Map(entries) = &node.kind else {
            return;
        };
        let r = match parse_reference(entries) {
            Ok(r) => r,
            Err(m) => return self.diag_at(node, path, m),
        };
        let what = match &r.name {
            Some(n) => format!("`{}`, matrix `{n}`", r.file),
            None => format!("`{}`", r.file),
        };
        let mats = match self.read(&r.file).and_then(|k| {
            let l = &self.cache[&k];
            match &l.parsed {
                Ok(p) => select(p, &r, want)
                    .and_then(|m| cut(m, &r))
                    .map(|m| (m, l.index)),
                Err(e) => Err(e.clone()),
            }
        }) {
            Ok(m) => m,
            Err(m) => return self.diag_at(node, path, format!("{what}: {m}")),
        };
        let (mats, index) = mats;
        let (line, column) = (node.line, node.column);
        let num = |x: f64| Node {
            kind: Kind::Float(x),
            line,
            column,
        };
        let seq = |items: Vec<Node>| Node {
            kind: Kind::Seq(items),
            line,
            column,
        };
        let matrix = |m: &Mat, vals: &[f64]| {
            seq((0..m.rows)
                .map(|i| {
                    seq(vals[i * m.cols..(i + 1) * m.cols]
                        .iter()
                        .map(|&x| num(x))
                        .collect())
                })
                .collect())
        };
        let mut built = Vec::with_capacity(mats.len());
        for (k, m) in mats.iter().enumerate() {
            let vals = match (r.part, &m.im) {
                (Part::Imag, Some(im)) => im,
                (Part::Imag, None) => {
                    return self.diag_at(
                        node,
                        path,
                        format!("{what}: `part = \"imag\"` but the data are real"),
                    );
                }
                (Part::Unset, Some(_)) => {
                    return self.diag_at(
                        node,
                        path,
                        format!(
                            "{what}: complex data where a real matrix is needed; select \
                             `part = \"real\"` or `part = \"imag\"`"
                        ),
                    );
                }
                _ => &m.re,
            };
            if let Some(p) = vals.iter().position(|x| !x.is_finite()) {
                let at = if want == Want::List {
                    format!("matrix {k}, ")
                } else {
                    String::new()
                };
                return self.diag_at(
                    node,
                    path,
                    format!(
                        "{what}: {at}row {}, column {}: expected a finite number, found {}",
                        p / m.cols + 1,
                        p % m.cols + 1,
                        vals[p]
                    ),
                );
            }
            built.push(matrix(m, vals));
        }
        *node = match want {
            Want::List => seq(built),
            _ => built.pop().unwrap_or_else(|| seq(Vec::new())),
        };
        let f = &mut self.out.files[index];
        f.fields.push(path.to_string());
        self.out.origins.push(Origin {
            field: path.to_string(),
            position: (line, column),
            what,
        });
    }

    /// Read and parse `rel` once (path rules, size bounds); the cache key, or the message.
    fn read(&mut self, rel: &str) -> Result<PathBuf, String> {
        let Some(base) = self.base.clone() else {
            return Err(
                "an external file is relative to the aircraft file's folder, and this aircraft \
                 was not loaded from a file: load it from its file"
                    .into(),
            );
        };
        let p = Path::new(rel);
        if !self.opts.allow_outside {
            if p.is_absolute()
                || p.has_root()
                || p.components().any(|c| matches!(c, Component::Prefix(_)))
            {
                return Err(format!(
                    "an absolute path is refused: external files must be inside the aircraft \
                     file's folder `{}` (allow it explicitly with --allow-external-files or \
                     allow_external_files=True)",
                    base.display()
                ));
            }
            if p.components().any(|c| matches!(c, Component::ParentDir)) {
                return Err(format!(
                    "a path with `..` is refused: external files must be inside the aircraft \
                     file's folder `{}` (allow it explicitly with --allow-external-files or \
                     allow_external_files=True)",
                    base.display()
                ));
            }
        }
        let full = base.join(p);
        let canon = std::fs::canonicalize(&full).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => {
                format!("file not found (looked for `{}`)", full.display())
            }
            _ => format!("cannot open `{}`: {e}", full.display()),
        })?;
        if !self.opts.allow_outside {
            let canon_base = std::fs::canonicalize(&base).map_err(|e| {
                format!(
                    "cannot resolve the aircraft file's folder `{}`: {e}",
                    base.display()
                )
            })?;
            if !canon.starts_with(&canon_base) {
                return Err(format!(
                    "resolves to `{}`, outside the aircraft file's folder `{}` (a symbolic link \
                     out?); allow it explicitly with --allow-external-files or \
                     allow_external_files=True",
                    canon.display(),
                    canon_base.display()
                ));
            }
        }
        if self.cache.contains_key(&canon) {
            return Ok(canon);
        }
        let meta = std::fs::metadata(&canon)
            .map_err(|e| format!("cannot open `{}`: {e}", canon.display()))?;
        if !meta.is_file() {
            return Err(format!("`{}` is not a file", canon.display()));
        }
        let limit = self.opts.max_file_bytes;
        if meta.len() > limit {
            return Err(format!(
                "the file is {} bytes, more than the limit of {limit} bytes per external file",
                meta.len()
            ));
        }
        if self.total + meta.len() > self.opts.max_total_bytes {
            return Err(format!(
                "the file ({} bytes) takes the external files of this aircraft over the limit \
                 of {} bytes in total",
                meta.len(),
                self.opts.max_total_bytes
            ));
        }
        let mut bytes = Vec::with_capacity(meta.len() as usize);
        std::fs::File::open(&canon)
            .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
            .map_err(|e| format!("cannot read `{}`: {e}", canon.display()))?;
        if bytes.len() as u64 > limit {
            return Err(format!(
                "the file is more than the limit of {limit} bytes per external file"
            ));
        }
        self.total += bytes.len() as u64;
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let (parsed, media) = match ext.as_str() {
            "op4" => (
                op4::read_op4(rel, &bytes)
                    .map(Parsed::Op4)
                    .map_err(|e| op4_message(&e)),
                "application/x-op4",
            ),
            "npy" => (
                read_npy(&bytes).map(|(shape, re, im)| Parsed::Npy { shape, re, im }),
                "application/x-npy",
            ),
            "csv" => (read_csv(&bytes).map(Parsed::Csv), "text/csv"),
            _ => {
                return Err(format!(
                    "unknown file type `.{ext}`: expected .op4 (Nastran OUTPUT4), .npy (NumPy) \
                     or .csv"
                ));
            }
        };
        let index = self.out.files.len();
        if parsed.is_ok() {
            let sha = sha2::Sha256::digest(&bytes);
            let sha256: String = sha.iter().map(|b| format!("{b:02x}")).collect();
            let size = bytes.len() as u64;
            self.out.files.push(ExternalFile {
                reference: rel.to_string(),
                path: canon.clone(),
                fields: Vec::new(),
                size,
                sha256,
                media_type: media.to_string(),
                data: (size <= self.opts.attach_max_bytes)
                    .then(|| Arc::from(bytes.into_boxed_slice())),
            });
        }
        self.cache.insert(canon.clone(), Loaded { index, parsed });
        Ok(canon)
    }
}

/// The messages of an OP4 read error, with the line in the OP4 file where known.
fn op4_message(e: &Error) -> String {
    match e {
        Error::Config(c) => c
            .diagnostics
            .iter()
            .map(|d| {
                if d.line > 0 {
                    format!("line {}: {}", d.line, d.message)
                } else {
                    d.message.clone()
                }
            })
            .collect::<Vec<_>>()
            .join("; "),
        other => other.to_string(),
    }
}

/// `part` of a reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Unset,
    Real,
    Imag,
}

/// A reference's keys.
#[derive(Debug)]
struct Reference {
    file: String,
    name: Option<String>,
    index: Option<usize>,
    part: Part,
    /// `rows = [start, end]`: 0-based, end excluded.
    rows: Option<(usize, usize)>,
    /// `columns = [start, end]`: 0-based, end excluded.
    columns: Option<(usize, usize)>,
}

/// `[start, end]` of integers with 0 <= start < end.
fn range(key: &str, v: &Kind) -> Result<(usize, usize), String> {
    let err = || {
        format!(
            "`{key}` of an external matrix must be [start, end]: integers, 0-based, end excluded, start < end (e.g. [0, 4] for the first four)"
        )
    };
    let Kind::Seq(items) = v else {
        return Err(err());
    };
    match items.as_slice() {
        [a, b] => match (&a.kind, &b.kind) {
            (Kind::Int(a), Kind::Int(b)) if *a >= 0 && b > a => Ok((*a as usize, *b as usize)),
            _ => Err(err()),
        },
        _ => Err(err()),
    }
}

/// The `rows` and `columns` ranges of a reference applied to each matrix it selected.
fn cut(mats: Vec<Mat>, r: &Reference) -> Result<Vec<Mat>, String> {
    if r.rows.is_none() && r.columns.is_none() {
        return Ok(mats);
    }
    mats.into_iter()
        .map(|m| {
            let (r0, r1) = r.rows.unwrap_or((0, m.rows));
            let (c0, c1) = r.columns.unwrap_or((0, m.cols));
            if r1 > m.rows {
                return Err(format!(
                    "`rows = [{r0}, {r1}]` but the matrix has {} rows",
                    m.rows
                ));
            }
            if c1 > m.cols {
                return Err(format!(
                    "`columns = [{c0}, {c1}]` but the matrix has {} columns",
                    m.cols
                ));
            }
            let pick = |v: &[f64]| -> Vec<f64> {
                (r0..r1)
                    .flat_map(|i| v[i * m.cols + c0..i * m.cols + c1].iter().copied())
                    .collect()
            };
            Ok(Mat {
                rows: r1 - r0,
                cols: c1 - c0,
                re: pick(&m.re),
                im: m.im.as_deref().map(pick),
            })
        })
        .collect()
}

fn parse_reference(entries: &[Entry]) -> Result<Reference, String> {
    let mut r = Reference {
        file: String::new(),
        name: None,
        index: None,
        part: Part::Unset,
        rows: None,
        columns: None,
    };
    for e in entries {
        match (e.key.as_str(), &e.value.kind) {
            ("file", Kind::Str(s)) if !s.is_empty() => r.file = s.clone(),
            ("file", _) => {
                return Err("`file` of an external matrix must be a non-empty path".into());
            }
            ("name", Kind::Str(s)) => r.name = Some(s.clone()),
            ("name", _) => return Err("`name` of an external matrix must be a string".into()),
            ("index", Kind::Int(i)) if *i >= 0 => r.index = Some(*i as usize),
            ("index", _) => {
                return Err(
                    "`index` of an external matrix must be an integer >= 0 (0 is the first)".into(),
                );
            }
            ("part", Kind::Str(s)) if s == "real" => r.part = Part::Real,
            ("part", Kind::Str(s)) if s == "imag" => r.part = Part::Imag,
            ("part", _) => {
                return Err("`part` of an external matrix must be \"real\" or \"imag\"".into());
            }
            ("rows", v) => r.rows = Some(range("rows", v)?),
            ("columns", v) => r.columns = Some(range("columns", v)?),
            (k, _) => {
                return Err(format!(
                    "unknown key `{k}` in an external matrix reference; expected one of: {}",
                    KEYS.join(", ")
                ));
            }
        }
    }
    if r.file.is_empty() {
        return Err(
            "expected a matrix (an array of rows of numbers) or a reference to an external \
             file: `{ file = \"...\" }` (missing key `file`)"
                .into(),
        );
    }
    Ok(r)
}

/// The matrices a reference selects from a parsed file: one for a matrix field, the list for
/// a list field.
fn select(p: &Parsed, r: &Reference, want: Want) -> Result<Vec<Mat>, String> {
    match p {
        Parsed::Op4(all) => {
            let names: Vec<&str> = {
                let mut v: Vec<&str> = all.iter().map(|m| m.name.as_str()).collect();
                v.dedup();
                v
            };
            let listing = || {
                let mut counts: Vec<(String, usize)> = Vec::new();
                for m in all {
                    match counts.iter_mut().find(|(n, _)| *n == m.name) {
                        Some(c) => c.1 += 1,
                        None => counts.push((m.name.clone(), 1)),
                    }
                }
                counts
                    .iter()
                    .map(|(n, c)| {
                        if *c > 1 {
                            format!("{n} ({c})")
                        } else {
                            n.clone()
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let name = match &r.name {
                Some(n) => n.clone(),
                None => {
                    let mut distinct: Vec<&str> = names.clone();
                    distinct.sort_unstable();
                    distinct.dedup();
                    if distinct.len() == 1 {
                        distinct[0].to_string()
                    } else {
                        return Err(format!(
                            "the file holds several matrices ({}); choose one with `name`",
                            listing()
                        ));
                    }
                }
            };
            let found: Vec<&op4::Op4Matrix> = all
                .iter()
                .filter(|m| m.name.eq_ignore_ascii_case(name.trim()))
                .collect();
            if found.is_empty() {
                return Err(format!(
                    "no matrix named `{name}`; the file holds {}",
                    listing()
                ));
            }
            let conv = |m: &op4::Op4Matrix| Mat {
                rows: m.nrows,
                cols: m.ncols,
                re: m.re_rows().concat(),
                im: m.is_complex().then(|| m.im_rows().concat()),
            };
            match (want, r.index) {
                (Want::List, None) => Ok(found.into_iter().map(conv).collect()),
                (Want::List, Some(_)) => Err(
                    "`index` selects one matrix, and this field is a list of matrices: leave \
                     `index` out to take every matrix of that name in file order, or give a list \
                     of references"
                        .into(),
                ),
                (_, None) if found.len() == 1 => Ok(vec![conv(found[0])]),
                (_, None) => Err(format!(
                    "the file holds {} matrices named `{name}`; choose one with `index` (0 to {})",
                    found.len(),
                    found.len() - 1
                )),
                (_, Some(i)) => found.get(i).map(|m| vec![conv(m)]).ok_or_else(|| {
                    format!(
                        "`index = {i}` but the file holds {} matri{} named `{name}` (index 0 to {})",
                        found.len(),
                        if found.len() == 1 { "x" } else { "ces" },
                        found.len() - 1
                    )
                }),
            }
        }
        Parsed::Npy { shape, re, im } => {
            if r.name.is_some() {
                return Err(
                    "`name` selects a matrix of an OP4 file; a .npy file holds one array".into(),
                );
            }
            let slice = |k: usize, rows: usize, cols: usize| {
                let n = rows * cols;
                Mat {
                    rows,
                    cols,
                    re: re[k * n..(k + 1) * n].to_vec(),
                    im: im.as_ref().map(|im| im[k * n..(k + 1) * n].to_vec()),
                }
            };
            let dims = shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(" x ");
            match (shape.as_slice(), want, r.index) {
                (&[rows, cols], Want::Matrix, None) => Ok(vec![slice(0, rows, cols)]),
                (&[_, _], _, Some(_)) => Err(format!(
                    "`index` selects a matrix of a 3-D array; this array is {dims}"
                )),
                (&[n, rows, cols], Want::List, None) => {
                    Ok((0..n).map(|k| slice(k, rows, cols)).collect())
                }
                (&[_, _, _], Want::List, Some(_)) => Err(
                    "`index` selects one matrix, and this field is a list of matrices: leave \
                     `index` out to take the whole 3-D array"
                        .into(),
                ),
                (&[n, rows, cols], Want::Matrix, Some(i)) if i < n => {
                    Ok(vec![slice(i, rows, cols)])
                }
                (&[n, _, _], Want::Matrix, Some(i)) => Err(format!(
                    "`index = {i}` outside the first dimension of the {dims} array (0 to {})",
                    n.saturating_sub(1)
                )),
                (&[_, _, _], Want::Matrix, None) => Err(format!(
                    "a {dims} array where a matrix is needed: choose one matrix of the first \
                     dimension with `index`"
                )),
                (&[_, _], Want::List, None) => Err(format!(
                    "a {dims} matrix where a list of matrices is needed: give a 3-D array \
                     (matrices along the first dimension) or a list of references"
                )),
                _ => Err(format!(
                    "a {}-D array ({dims}); expected a 2-D array (a matrix) or a 3-D array (a \
                     list of matrices)",
                    shape.len()
                )),
            }
        }
        Parsed::Csv(m) => {
            if r.name.is_some() || r.index.is_some() {
                return Err(
                    "`name` and `index` select matrices of OP4 and .npy files; a CSV file holds \
                     one matrix"
                        .into(),
                );
            }
            if want == Want::List {
                return Err(
                    "a CSV file holds one matrix and this field is a list of matrices: give a \
                     list of references, one per matrix"
                        .into(),
                );
            }
            Ok(vec![m.clone()])
        }
    }
}

/// A CSV file: one row per line, numbers separated by commas; empty lines and lines starting
/// with `#` are skipped.
fn read_csv(bytes: &[u8]) -> Result<Mat, String> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| format!("not UTF-8 text (byte {})", e.valid_up_to()))?;
    let mut re = Vec::new();
    let mut cols = None;
    let mut rows = 0;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim().trim_start_matches('\u{feff}');
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let mut n = 0;
        for (j, field) in l.split(',').enumerate() {
            let f = field.trim();
            let x: f64 = f
                .parse()
                .map_err(|_| format!("line {}, column {}: `{f}` is not a number", i + 1, j + 1))?;
            re.push(x);
            n += 1;
        }
        match cols {
            None => cols = Some(n),
            Some(c) if c != n => {
                return Err(format!(
                    "line {}: {n} numbers, but the first row has {c}: every row must have the same \
                     length",
                    i + 1
                ));
            }
            _ => {}
        }
        rows += 1;
    }
    let Some(cols) = cols else {
        return Err("no numbers in the file".into());
    };
    Ok(Mat {
        rows,
        cols,
        re,
        im: None,
    })
}

/// An NPY file: (shape, real parts, imaginary parts), row-major (module docs).
type NpyData = (Vec<usize>, Vec<f64>, Option<Vec<f64>>);

fn read_npy(bytes: &[u8]) -> Result<NpyData, String> {
    const MAGIC: &[u8] = b"\x93NUMPY";
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err("not a NumPy .npy file (no `\\x93NUMPY` magic at the start)".into());
    }
    let major = bytes[6];
    let (hlen, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 => {
            let b = bytes.get(8..12).ok_or("truncated .npy header")?;
            (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize, 12)
        }
        v => {
            return Err(format!(
                ".npy format version {v}.{} is not supported (1 to 3)",
                bytes[7]
            ));
        }
    };
    let header = bytes
        .get(start..start.saturating_add(hlen))
        .ok_or("truncated .npy header")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
    let dict = parse_header(header)?;
    let descr = dict.descr.ok_or("the .npy header has no `descr`")?;
    let shape = dict.shape.ok_or("the .npy header has no `shape`")?;
    let fortran = dict.fortran_order.unwrap_or(false);
    let (big, kind, size) = {
        let (order, rest) = match descr.chars().next() {
            Some(c @ ('<' | '>' | '=' | '|')) => (c, &descr[1..]),
            _ => ('=', descr.as_str()),
        };
        let big = match order {
            '>' => true,
            '<' => false,
            _ => cfg!(target_endian = "big"),
        };
        match rest {
            "f8" => (big, 'f', 8),
            "f4" => (big, 'f', 4),
            "c16" => (big, 'c', 16),
            "c8" => (big, 'c', 8),
            _ => {
                return Err(format!(
                    "data type `{descr}` is not supported: expected float64 (f8), float32 (f4), \
                     complex128 (c16) or complex64 (c8)"
                ));
            }
        }
    };
    let n = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or("the .npy shape is too large")?;
    let data = &bytes[start + hlen..];
    let need = n.checked_mul(size).ok_or("the .npy shape is too large")?;
    if data.len() != need {
        return Err(format!(
            "the .npy data are {} bytes, but shape {:?} of `{descr}` needs {need}",
            data.len(),
            shape
        ));
    }
    let word = |b: &[u8]| -> f64 {
        match b.len() {
            8 => {
                let a: [u8; 8] = b.try_into().unwrap_or([0; 8]);
                if big {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            }
            _ => {
                let a: [u8; 4] = b.try_into().unwrap_or([0; 4]);
                (if big {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }) as f64
            }
        }
    };
    let (mut re, mut im) = (Vec::with_capacity(n), None);
    match kind {
        'f' => re.extend(data.chunks_exact(size).map(word)),
        _ => {
            let h = size / 2;
            let mut v = Vec::with_capacity(n);
            for c in data.chunks_exact(size) {
                re.push(word(&c[..h]));
                v.push(word(&c[h..]));
            }
            im = Some(v);
        }
    }
    if fortran && shape.len() > 1 {
        let reorder = |src: &[f64]| {
            let mut out = vec![0.0; src.len()];
            // Fortran order: the first index varies fastest. Walk the row-major output index.
            let nd = shape.len();
            let mut idx = vec![0usize; nd];
            for (o, slot) in out.iter_mut().enumerate() {
                let _ = o;
                let mut f = 0;
                let mut stride = 1;
                for d in 0..nd {
                    f += idx[d] * stride;
                    stride *= shape[d];
                }
                *slot = src[f];
                for d in (0..nd).rev() {
                    idx[d] += 1;
                    if idx[d] < shape[d] {
                        break;
                    }
                    idx[d] = 0;
                }
            }
            out
        };
        re = reorder(&re);
        im = im.map(|v| reorder(&v));
    }
    Ok((shape, re, im))
}

/// The keys of an NPY header.
#[derive(Debug, Default)]
struct Header {
    descr: Option<String>,
    fortran_order: Option<bool>,
    shape: Option<Vec<usize>>,
}

/// The header dictionary, e.g. `{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }`.
fn parse_header(h: &str) -> Result<Header, String> {
    let bad = || format!("malformed .npy header `{}`", h.trim());
    let body = h
        .trim()
        .strip_prefix('{')
        .and_then(|s| s.trim_end().strip_suffix('}'))
        .ok_or_else(bad)?;
    let mut out = Header::default();
    let mut rest = body.trim();
    while !rest.is_empty() {
        let q = rest.chars().next().ok_or_else(bad)?;
        if q != '\'' && q != '"' {
            return Err(bad());
        }
        let end = rest[1..].find(q).ok_or_else(bad)? + 1;
        let key = &rest[1..end];
        rest = rest[end + 1..]
            .trim_start()
            .strip_prefix(':')
            .ok_or_else(bad)?
            .trim_start();
        match key {
            "descr" => {
                let q = rest.chars().next().ok_or_else(bad)?;
                if q != '\'' && q != '"' {
                    return Err(format!(
                        "the .npy data type is not a plain number type (structured arrays are \
                         not supported): {}",
                        h.trim()
                    ));
                }
                let end = rest[1..].find(q).ok_or_else(bad)? + 1;
                out.descr = Some(rest[1..end].to_string());
                rest = &rest[end + 1..];
            }
            "fortran_order" => {
                if let Some(r) = rest.strip_prefix("True") {
                    out.fortran_order = Some(true);
                    rest = r;
                } else if let Some(r) = rest.strip_prefix("False") {
                    out.fortran_order = Some(false);
                    rest = r;
                } else {
                    return Err(bad());
                }
            }
            "shape" => {
                let r = rest.strip_prefix('(').ok_or_else(bad)?;
                let end = r.find(')').ok_or_else(bad)?;
                let dims: Result<Vec<usize>, _> = r[..end]
                    .split(',')
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .map(|s| s.parse::<usize>())
                    .collect();
                out.shape = Some(dims.map_err(|_| bad())?);
                rest = &r[end + 1..];
            }
            _ => return Err(bad()),
        }
        rest = rest.trim_start();
        rest = rest.strip_prefix(',').unwrap_or(rest).trim_start();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header() {
        let h = parse_header("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }   \n")
            .unwrap();
        assert_eq!(h.descr.as_deref(), Some("<f8"));
        assert_eq!(h.fortran_order, Some(false));
        assert_eq!(h.shape, Some(vec![3, 4]));
        let h = parse_header("{'descr': '>c16', 'fortran_order': True, 'shape': (5,), }").unwrap();
        assert_eq!(h.shape, Some(vec![5]));
        assert!(
            parse_header("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,)}")
                .is_err()
        );
    }

    #[test]
    fn csv() {
        let m = read_csv(b"# a, b\n1, 2\n\n3,4.5e1\n").unwrap();
        assert_eq!((m.rows, m.cols), (2, 2));
        assert_eq!(m.re, vec![1.0, 2.0, 3.0, 45.0]);
        assert!(read_csv(b"1,2\n3\n").unwrap_err().contains("line 2"));
        assert!(read_csv(b"1,x\n").unwrap_err().contains("`x`"));
    }

    #[test]
    fn within_paths() {
        assert!(within("a.b[1][2]", "a.b"));
        assert!(within("a.b", "a.b"));
        assert!(!within("a.bc", "a.b"));
    }
}
