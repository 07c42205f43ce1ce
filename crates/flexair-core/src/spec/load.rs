//! Reading a file: syntax (TOML or YAML) -> located tree -> schema check -> typed spec.

use super::external::{self, ExternalFiles, ExternalOptions};
use super::tree::{self, Locator, Node};
use super::{AircraftSpec, schema_check};
use crate::error::{ConfigErrors, Diagnostic, Error};
use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Source syntax.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML 1.0.
    Toml,
    /// YAML 1.2.
    Yaml,
}

impl Format {
    /// From a file name's extension (`.toml`, `.yaml`, `.yml`).
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "toml" => Some(Format::Toml),
            "yaml" | "yml" => Some(Format::Yaml),
            _ => None,
        }
    }
    /// From a name (`toml`, `yaml`, `yml`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "toml" => Some(Format::Toml),
            "yaml" | "yml" => Some(Format::Yaml),
            _ => None,
        }
    }
}

/// Rules a typed spec checks on itself once deserialized, beyond what its JSON Schema says
/// (signs, ranges, orders): `(field path, message)` pairs, located like the schema's
/// problems. The aircraft's rules are those of [`crate::model::build()`] (they need the whole
/// model), so [`AircraftSpec`] has none here.
pub trait Rules {
    /// Whether its matrices may be given by external files ([`external`]): the aircraft's.
    const EXTERNAL_FILES: bool = false;
    /// Every problem, with its field path.
    fn rules(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

impl Rules for AircraftSpec {
    const EXTERNAL_FILES: bool = true;
}

/// A typed spec together with what is needed to point back at the source.
#[derive(Debug, Clone)]
pub struct Located<T> {
    /// The spec.
    pub spec: T,
    /// Field path -> position.
    pub locator: Locator,
    /// File name used in messages.
    pub file: String,
    /// The exact source text (attached to logs).
    pub source: String,
    /// Its syntax.
    pub format: Format,
    /// The external matrix files its numbers were read from ([`external`]; the spec holds the
    /// numbers, `source` the references).
    pub external: ExternalFiles,
}

impl<T> Located<T> {
    /// A diagnostic at `path`, positioned via the locator.
    pub fn diag(&self, path: impl Into<String>, message: impl Into<String>) -> Diagnostic {
        let path = path.into();
        let (line, column) = self.locator.locate(&path);
        Diagnostic {
            file: self.file.clone(),
            line,
            column,
            path,
            message: message.into(),
        }
    }
}

/// Read a file and parse it as `T` (format from the extension); external matrix files with
/// the default [`ExternalOptions`].
pub fn read_file<T: DeserializeOwned + JsonSchema + Rules>(
    path: &Path,
) -> Result<Located<T>, Error> {
    read_file_with(path, ExternalOptions::default())
}

/// [`read_file`] with the rules `opts` for external matrix files (relative to the file's
/// folder).
pub fn read_file_with<T: DeserializeOwned + JsonSchema + Rules>(
    path: &Path,
    opts: ExternalOptions,
) -> Result<Located<T>, Error> {
    let file = path.display().to_string();
    let format = Format::from_path(path).ok_or_else(|| {
        Error::Config(ConfigErrors {
            file: file.clone(),
            diagnostics: vec![Diagnostic {
                file: file.clone(),
                line: 0,
                column: 0,
                path: String::new(),
                message: "unknown file type: expected a .toml, .yaml or .yml extension".into(),
            }],
        })
    })?;
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: file.clone(),
        source,
    })?;
    let text = decode_utf8(&file, &bytes)?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    parse_str_in(&file, text, format, Some(&base), opts)
}

/// `bytes` as UTF-8 text, or a diagnostic at the first invalid byte: its line, its column (in
/// characters) and its byte offset. `file` is only used in messages.
pub fn decode_utf8<'a>(file: &str, bytes: &'a [u8]) -> Result<&'a str, Error> {
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        // The valid prefix locates the bad byte; its line starts after the last newline.
        let valid = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
        let line_start = valid.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line = valid.matches('\n').count() + 1;
        let column = valid[line_start..].chars().count() + 1;
        let bad: Vec<String> = bytes[at..]
            .iter()
            .take(e.error_len().unwrap_or(bytes.len() - at).max(1))
            .map(|b| format!("0x{b:02x}"))
            .collect();
        let what = match e.error_len() {
            Some(_) => format!("invalid byte sequence {}", bad.join(" ")),
            None => format!("incomplete character {} at the end", bad.join(" ")),
        };
        Error::Config(ConfigErrors {
            file: file.to_string(),
            diagnostics: vec![Diagnostic {
                file: file.to_string(),
                line,
                column,
                path: String::new(),
                message: format!(
                    "the file is not valid UTF-8: {what} at byte offset {at}; save it as UTF-8 text"
                ),
            }],
        })
    })
}

/// Parse file contents (`bytes`, which must be UTF-8) as `T`. `file` is only used in messages.
pub fn parse_bytes<T: DeserializeOwned + JsonSchema + Rules>(
    file: &str,
    bytes: &[u8],
    format: Format,
) -> Result<Located<T>, Error> {
    parse_str(file, decode_utf8(file, bytes)?, format)
}

/// Parse `text` as `T`. `file` is only used in messages. Without a folder, an external matrix
/// file is an error ([`parse_str_in`]).
pub fn parse_str<T: DeserializeOwned + JsonSchema + Rules>(
    file: &str,
    text: &str,
    format: Format,
) -> Result<Located<T>, Error> {
    parse_str_in(file, text, format, None, ExternalOptions::default())
}

/// [`parse_str`] with external matrix files relative to the folder `base` under the rules
/// `opts`.
pub fn parse_str_in<T: DeserializeOwned + JsonSchema + Rules>(
    file: &str,
    text: &str,
    format: Format,
    base: Option<&Path>,
    opts: ExternalOptions,
) -> Result<Located<T>, Error> {
    let node: Node = match format {
        Format::Toml => tree::parse_toml(file, text),
        Format::Yaml => tree::parse_yaml(file, text),
    }
    .map_err(|diagnostics| {
        Error::Config(ConfigErrors {
            file: file.to_string(),
            diagnostics,
        })
    })?;
    from_tree(file, node, text.to_string(), format, base, opts)
}

/// `T` from a value without source text (a Python dict, say): the same schema check and
/// typed deserialization as a file, with diagnostics that name the field path (no line).
/// `source` is the text kept for logs (e.g. the value as TOML or JSON).
pub fn from_value<T: DeserializeOwned + JsonSchema + Rules>(
    file: &str,
    value: &serde_json::Value,
    source: String,
    format: Format,
) -> Result<Located<T>, Error> {
    from_tree(
        file,
        tree::from_json(value),
        source,
        format,
        None,
        ExternalOptions::default(),
    )
}

/// External files resolved (for `T::EXTERNAL_FILES`), schema check and typed deserialization
/// of a located tree.
fn from_tree<T: DeserializeOwned + JsonSchema + Rules>(
    file: &str,
    mut node: Node,
    source: String,
    format: Format,
    base: Option<&Path>,
    opts: ExternalOptions,
) -> Result<Located<T>, Error> {
    let fail = |diagnostics: Vec<Diagnostic>| {
        Error::Config(ConfigErrors {
            file: file.to_string(),
            diagnostics,
        })
    };
    let schema = serde_json::to_value(schemars::schema_for!(T)).unwrap_or(serde_json::Value::Null);
    let ext = if T::EXTERNAL_FILES {
        external::resolve(file, base, &mut node, &schema, opts).map_err(fail)?
    } else {
        ExternalFiles::default()
    };
    let problems = schema_check::check(&node, &schema);
    if !problems.is_empty() {
        return Err(fail(
            problems
                .into_iter()
                .map(|p| Diagnostic {
                    file: file.to_string(),
                    line: p.line,
                    column: p.column,
                    path: p.path,
                    message: p.message,
                })
                .collect(),
        ));
    }
    let locator = Locator::new(&node);
    let json = tree::to_json(&node);
    let spec: T = serde_path_to_error::deserialize(json).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let (line, column) = locator.locate(&path);
        fail(vec![Diagnostic {
            file: file.to_string(),
            line,
            column,
            path,
            message: e.inner().to_string(),
        }])
    })?;
    let problems = spec.rules();
    if !problems.is_empty() {
        return Err(fail(
            problems
                .into_iter()
                .map(|(path, message)| {
                    let (line, column) = locator.locate(&path);
                    Diagnostic {
                        file: file.to_string(),
                        line,
                        column,
                        path,
                        message,
                    }
                })
                .collect(),
        ));
    }
    Ok(Located {
        spec,
        locator,
        file: file.to_string(),
        source,
        format,
        external: ext,
    })
}

/// Read an aircraft file.
pub fn read_aircraft(path: &Path) -> Result<Located<AircraftSpec>, Error> {
    read_file(path)
}

/// Read an aircraft file with the rules `opts` for its external matrix files.
pub fn read_aircraft_with(
    path: &Path,
    opts: ExternalOptions,
) -> Result<Located<AircraftSpec>, Error> {
    read_file_with(path, opts)
}

/// The positions of the field paths of `text` without checking or resolving anything (for a
/// spec rebuilt from elsewhere, e.g. unpickled, whose later diagnostics should still point at
/// the source): a path inside an external matrix is located at its reference. `None` on a
/// syntax error.
pub fn locator_of(file: &str, text: &str, format: Format) -> Option<Locator> {
    let node = match format {
        Format::Toml => tree::parse_toml(file, text),
        Format::Yaml => tree::parse_yaml(file, text),
    }
    .ok()?;
    Some(Locator::new(&node))
}
