//! Named parameters: every numeric field of an aircraft addressed by a path, listed with its
//! unit ([`list`]) and changed on a loaded aircraft without re-parsing text ([`apply`]).
//! The reference is docs/aircraft-format.md, *Named parameters*.
//!
//! **Paths** follow the file: table keys joined by `.`; the items of the lists `modes`,
//! `surfaces`, `engines`, `sensors`, `control_laws`, `stations`, `aero.zones` and
//! `components.KIND` by their `name`
//! (`modes.wing_bend_1.frequency_hz`, `control_laws.q_damper.gain`); map entries by their key
//! (`points.nose.position_m[0]`, `initial.controls.throttle`); the items of every other list,
//! and vector and matrix entries, by index (`aero.CL[1].table.values[3]`,
//! `gaf.quasi_steady.a0[3][2]`). Keys and names that are not plain identifiers are quoted, as
//! in the diagnostics (`points."a.b".position_m[0]`). The parameters are the numbers the typed
//! spec holds: a field the file leaves at its default is one (`mass.inertia.ixy_kg_m2`, 0), an
//! optional field the file does not give is not. Integers (`gaf.unsteady.fit.lags`) are
//! parameters too. The list is in file order: by the position of the field in the file, a
//! field at its default after the fields the file gives in the same table.
//!
//! **Units** come from the key's suffix (`_kg`, `_m`, `_m2`, `_hz`, `_deg`, `_deg_s`, `_s`,
//! `_n`, `_kg_m2`, `_m_s`, ...) or, for keys without one, from what the format defines
//! (docs/aircraft-format.md): damping ratios, thrust axes and lag roots `-`; mode shapes
//! `m per unit η` (translation) and `rad per unit η` (rotation); a coefficient term's
//! `constant` and table `values` in the unit of the term (1 over the units of its factors, e.g.
//! `1/rad` for a term with the factor `alpha`); table breakpoints in the unit of their
//! variable; GAF matrix entries per unit q̄ (`m^2` for the force rows `fx` `fy` `fz`, `m^3`
//! for the moment and modal rows, per rad for angle and surface columns, per unit η for modal
//! columns); a control-law `gain` in command unit per output unit from the model's signal
//! units (e.g. `rad/(rad/s)`), its transfer-function coefficient of s^k in `s^k`;
//! `initial.controls.INPUT` in the unit of the input. `-` is dimensionless; `?` marks a field
//! of a registered component whose key has no unit suffix (its factory knows the unit).
//!
//! **Changes** are set on a copy of the typed spec, through its JSON value (the path is followed
//! in the value: no code per field), and the copy is validated by
//! [`crate::model::build_with`], the rules of a file. Refused: an unknown path ([`Error::UnknownParameter`], with the nearest existing
//! paths by an edit distance on the path segments), a non-finite value, a non-integer (or a
//! negative value) for an integer field, and every value that breaks a rule of the format
//! (a negative mass, a frequency of 0). These are [`Error::Config`] diagnostics like a file's,
//! located at the field in the original file, and their messages say which `PATH=VALUE` set
//! them. When a path is given more than once, the last value counts. When only control-law
//! gains change, the model is not rebuilt: the build copies a gain into the model and nothing
//! else depends on it, so the gains are set in a copy of the spec and patched into a copy of
//! the model after the same finiteness rule (exactly what the rebuild gives; the tests compare
//! the evaluations bit for bit).

use crate::LoadedAircraft;
use crate::components::Registry;
use crate::error::{ConfigErrors, Diagnostic, Error};
use crate::model::Model;
use crate::spec::AircraftSpec;
use crate::spec::load::Located;
use crate::spec::tree::{Locator, join};
use serde_json::Value;
use std::sync::Arc;

/// One numeric field of an aircraft.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Parameter {
    /// Path, e.g. `modes.wing_bend_1.frequency_hz` (module docs).
    pub path: String,
    /// Current value.
    pub value: f64,
    /// Unit, e.g. `Hz`, `rad/(rad/s)`; `-` for dimensionless.
    pub unit: String,
}

/// Every numeric field of `a` in file order (module docs).
pub fn list(a: &LoadedAircraft) -> Vec<Parameter> {
    let ix = Index::new(&a.source.spec);
    let order = file_order(&ix.leaves, &a.source.locator);
    order
        .into_iter()
        .map(|k| {
            let l = &ix.leaves[k];
            Parameter {
                path: l.path.clone(),
                value: l.value,
                unit: unit(&l.segs, &ix.root, &a.model),
            }
        })
        .collect()
}

/// Leaf indices in file order: the fields the file gives by their position; a field at its
/// default after the last given field of the nearest table (or list item) the file has.
fn file_order(leaves: &[Leaf], locator: &Locator) -> Vec<usize> {
    let given: Vec<bool> = leaves
        .iter()
        .map(|l| locator.contains(&l.spec_path))
        .collect();
    let mut keys: Vec<((usize, usize), bool, usize)> = Vec::with_capacity(leaves.len());
    for (k, l) in leaves.iter().enumerate() {
        if given[k] {
            keys.push((locator.locate(&l.spec_path), false, k));
            continue;
        }
        let mut holder = l.spec_path.as_str();
        while !holder.is_empty() && !locator.contains(holder) {
            holder = holder.rfind(['.', '[']).map_or("", |i| &holder[..i]);
        }
        let last = leaves
            .iter()
            .zip(&given)
            .filter(|(m, g)| **g && within(&m.spec_path, holder))
            .map(|(m, _)| locator.locate(&m.spec_path))
            .max()
            .unwrap_or_else(|| locator.locate(holder));
        keys.push((last, true, k));
    }
    keys.sort();
    keys.into_iter().map(|(_, _, k)| k).collect()
}

/// `a` with `changes` (path, value) applied and validated (module docs), with the built-in
/// component factories.
pub fn apply(a: &LoadedAircraft, changes: &[(String, f64)]) -> Result<LoadedAircraft, Error> {
    apply_with(a, changes, &Registry::builtin())
}

/// [`apply`] with the component factories of `registry` (for an aircraft loaded with
/// [`crate::load_aircraft_with`]).
pub fn apply_with(
    a: &LoadedAircraft,
    changes: &[(String, f64)],
    registry: &Registry,
) -> Result<LoadedAircraft, Error> {
    if changes.is_empty() {
        return Ok(a.clone());
    }
    let mut done = match gains_only(a, changes) {
        Some(done) => done?,
        None => rebuild(a, changes, registry)?,
    };
    done.parameters = a.parameters.iter().chain(changes).cloned().collect();
    Ok(done)
}

/// The spec with `changes` set, validated into a new model.
fn rebuild(
    a: &LoadedAircraft,
    changes: &[(String, f64)],
    registry: &Registry,
) -> Result<LoadedAircraft, Error> {
    let (source, set) = set_values(&a.source, changes)?;
    match crate::model::build_with(&source, registry) {
        Ok(model) => Ok(LoadedAircraft {
            model: Arc::new(model),
            source,
            parameters: vec![],
        }),
        Err(Error::Config(mut errors)) => {
            annotate(&mut errors, &set);
            Err(Error::Config(errors))
        }
        Err(e) => Err(e),
    }
}

/// The spec of `src` with `changes` set, without the model's validation: only the paths, the
/// finiteness and the integer fields are checked. For tools that work on the spec itself
/// (`flexair fit-aero`); [`apply`] is the checked route.
pub fn set(
    src: &Located<AircraftSpec>,
    changes: &[(String, f64)],
) -> Result<Located<AircraftSpec>, Error> {
    set_values(src, changes).map(|(s, _)| s)
}

/// The path of `field` of the item `name` of the named list `list`, e.g.
/// `named("control_laws", "q_damper", "gain")` is `control_laws.q_damper.gain`.
pub fn named(list: &str, name: &str, field: &str) -> String {
    join(&join(list, name), field)
}

/// One step of a path into the spec's JSON value.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// How a number is stored.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Num {
    /// A floating-point field.
    Float,
    /// An integer field of the typed spec (`usize`): whole numbers only.
    Integer { signed: bool },
    /// An integer written in a registered component's entry (untyped here): kept an integer
    /// when the new value is whole, the factory checks the rest.
    Loose,
}

/// A numeric leaf of the spec.
#[derive(Debug, Clone)]
struct Leaf {
    /// Parameter path.
    path: String,
    /// Field path as the validation reports it (`modes[2].frequency_hz`).
    spec_path: String,
    /// JSON pointer into the spec's value.
    pointer: String,
    /// The steps of the value path.
    segs: Vec<Seg>,
    /// Current value.
    value: f64,
    /// Storage.
    num: Num,
}

/// The spec as a JSON value and its numeric leaves in walk order.
struct Index {
    root: Value,
    leaves: Vec<Leaf>,
}

impl Index {
    fn new(spec: &AircraftSpec) -> Self {
        let root = serde_json::to_value(spec).unwrap_or(Value::Null);
        let mut leaves = Vec::new();
        walk(&root, &mut Vec::new(), &Paths::default(), &mut leaves);
        Self { root, leaves }
    }
}

/// The three spellings of the current position.
#[derive(Default)]
struct Paths {
    param: String,
    spec: String,
    pointer: String,
}

/// Lists whose items are addressed by name (besides `components.KIND`).
const NAMED: [&str; 6] = [
    "modes",
    "surfaces",
    "engines",
    "sensors",
    "control_laws",
    "stations",
];

/// The label of each item of a named list: its name when that is a non-empty string no other
/// item of the list has (the others are addressed by index).
fn unique_names(names: &[Option<&str>]) -> Vec<Option<String>> {
    names
        .iter()
        .map(|n| match n {
            Some(s) if !s.is_empty() && names.iter().filter(|m| *m == n).count() == 1 => {
                Some(s.to_string())
            }
            _ => None,
        })
        .collect()
}

/// Labels of the items of the list at `segs` ([`unique_names`] where the list is a named one).
fn item_names(segs: &[Seg], items: &[Value]) -> Vec<Option<String>> {
    let named = match segs {
        [Seg::Key(k)] => NAMED.contains(&k.as_str()),
        [Seg::Key(c), Seg::Key(z)] => c == "components" || (c == "aero" && z == "zones"),
        _ => false,
    };
    if !named {
        return vec![None; items.len()];
    }
    let names: Vec<Option<&str>> = items
        .iter()
        .map(|it| it.get("name").and_then(Value::as_str))
        .collect();
    unique_names(&names)
}

/// How the number `n` at `segs` is stored.
fn num_kind(n: &serde_json::Number, segs: &[Seg]) -> Num {
    if n.is_f64() {
        Num::Float
    } else if matches!(segs.first(), Some(Seg::Key(k)) if k == "components") {
        Num::Loose
    } else {
        Num::Integer {
            signed: !n.is_u64(),
        }
    }
}

/// JSON-pointer spelling of a key.
fn pointer_key(k: &str) -> String {
    k.replace('~', "~0").replace('/', "~1")
}

/// The leaf at parameter path `path` of `root`, found by following the path (the same labels
/// as [`walk`]; a path must be spelled as [`list`] spells it).
fn resolve(root: &Value, path: &str) -> Option<Leaf> {
    let mut v = root;
    let mut segs: Vec<Seg> = Vec::new();
    let mut at = Paths::default();
    for piece in segments(path) {
        let index = piece
            .strip_prefix('[')
            .and_then(|p| p.strip_suffix(']'))
            .and_then(|p| p.parse::<usize>().ok());
        let (next, seg, param) = match (v, index) {
            (Value::Array(items), Some(i)) => {
                let item = items.get(i)?;
                if item_names(&segs, items)[i].is_some() {
                    return None; // addressed by its name
                }
                (item, Seg::Index(i), format!("{}[{i}]", at.param))
            }
            (Value::Object(map), None) => {
                let key = piece
                    .strip_prefix('"')
                    .and_then(|p| p.strip_suffix('"'))
                    .unwrap_or(piece);
                let (k, item) = map.get_key_value(key)?;
                (item, Seg::Key(k.clone()), join(&at.param, k))
            }
            (Value::Array(items), None) => {
                let key = piece
                    .strip_prefix('"')
                    .and_then(|p| p.strip_suffix('"'))
                    .unwrap_or(piece);
                let i = item_names(&segs, items)
                    .iter()
                    .position(|n| n.as_deref() == Some(key))?;
                (&items[i], Seg::Index(i), join(&at.param, key))
            }
            _ => return None,
        };
        at = match &seg {
            Seg::Key(k) => Paths {
                param,
                spec: join(&at.spec, k),
                pointer: format!("{}/{}", at.pointer, pointer_key(k)),
            },
            Seg::Index(i) => Paths {
                param,
                spec: format!("{}[{i}]", at.spec),
                pointer: format!("{}/{i}", at.pointer),
            },
        };
        segs.push(seg);
        v = next;
    }
    let Value::Number(n) = v else {
        return None;
    };
    if at.param != path {
        return None; // another spelling (quotes where none are needed, `[01]`, ...)
    }
    Some(Leaf {
        path: at.param,
        spec_path: at.spec,
        pointer: at.pointer,
        num: num_kind(n, &segs),
        segs,
        value: n.as_f64().unwrap_or(f64::NAN),
    })
}

fn walk(v: &Value, segs: &mut Vec<Seg>, at: &Paths, out: &mut Vec<Leaf>) {
    match v {
        Value::Number(n) => {
            let num = num_kind(n, segs);
            out.push(Leaf {
                path: at.param.clone(),
                spec_path: at.spec.clone(),
                pointer: at.pointer.clone(),
                segs: segs.clone(),
                value: n.as_f64().unwrap_or(f64::NAN),
                num,
            });
        }
        Value::Array(items) => {
            let names = item_names(segs, items);
            for (i, (item, name)) in items.iter().zip(names).enumerate() {
                let next = Paths {
                    param: match name {
                        Some(n) => join(&at.param, &n),
                        None => format!("{}[{i}]", at.param),
                    },
                    spec: format!("{}[{i}]", at.spec),
                    pointer: format!("{}/{i}", at.pointer),
                };
                segs.push(Seg::Index(i));
                walk(item, segs, &next, out);
                segs.pop();
            }
        }
        Value::Object(map) => {
            for (k, item) in map {
                let next = Paths {
                    param: join(&at.param, k),
                    spec: join(&at.spec, k),
                    pointer: format!("{}/{}", at.pointer, pointer_key(k)),
                };
                segs.push(Seg::Key(k.clone()));
                walk(item, segs, &next, out);
                segs.pop();
            }
        }
        Value::Null | Value::Bool(_) | Value::String(_) => {}
    }
}

/// A change that was set.
#[derive(Debug, Clone)]
struct Applied {
    path: String,
    spec_path: String,
    value: f64,
}

/// Largest integer every f64 up to which is exact.
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

/// The changes with the last value of each path, in the order of first appearance.
fn last_values(changes: &[(String, f64)]) -> Vec<(&str, f64)> {
    let mut out: Vec<(&str, f64)> = Vec::with_capacity(changes.len());
    for (p, v) in changes {
        match out.iter_mut().find(|(q, _)| q == p) {
            Some(c) => c.1 = *v,
            None => out.push((p.as_str(), *v)),
        }
    }
    out
}

/// The rule a value breaks before the model's validation (finite; whole numbers for integer
/// fields), as a diagnostic at the field.
fn check_value(
    src: &Located<AircraftSpec>,
    path: &str,
    spec_path: &str,
    num: Num,
    v: f64,
) -> Option<Diagnostic> {
    let problem = if !v.is_finite() {
        "expected a finite number"
    } else {
        match num {
            Num::Integer { .. } if v.fract() != 0.0 || v.abs() > MAX_EXACT => {
                "expected a whole number"
            }
            Num::Integer { signed: false } if v < 0.0 => "expected a whole number >= 0",
            _ => return None,
        }
    };
    Some(src.diag(
        spec_path,
        format!("{problem}, found {v} (set by {path}={v})"),
    ))
}

/// All problems of one file.
fn config(src: &Located<AircraftSpec>, mut diagnostics: Vec<Diagnostic>) -> Error {
    diagnostics.sort_by_key(|d| (d.line, d.column));
    Error::Config(ConfigErrors {
        file: src.file.clone(),
        diagnostics,
    })
}

/// The spec of `src` with `changes` set, and what was set.
fn set_values(
    src: &Located<AircraftSpec>,
    changes: &[(String, f64)],
) -> Result<(Located<AircraftSpec>, Vec<Applied>), Error> {
    let mut root = serde_json::to_value(&src.spec).unwrap_or(Value::Null);
    let mut chosen: Vec<(Leaf, f64)> = Vec::new();
    for (path, v) in last_values(changes) {
        let Some(leaf) = resolve(&root, path) else {
            return Err(Error::UnknownParameter {
                path: path.to_string(),
                nearest: nearest(&Index::new(&src.spec).leaves, path, 3),
            });
        };
        chosen.push((leaf, v));
    }
    let diags: Vec<Diagnostic> = chosen
        .iter()
        .filter_map(|(l, v)| check_value(src, &l.path, &l.spec_path, l.num, *v))
        .collect();
    if !diags.is_empty() {
        return Err(config(src, diags));
    }
    let mut applied = Vec::with_capacity(chosen.len());
    for (l, v) in chosen {
        let slot = root
            .pointer_mut(&l.pointer)
            .ok_or_else(|| Error::invalid(format!("parameter `{}`", l.path), "not found"))?;
        *slot = match l.num {
            Num::Float => Value::from(v),
            Num::Integer { signed: false } => Value::from(v as u64),
            Num::Integer { signed: true } => Value::from(v as i64),
            Num::Loose if v.fract() == 0.0 && v.abs() <= MAX_EXACT => Value::from(v as i64),
            Num::Loose => Value::from(v),
        };
        applied.push(Applied {
            path: l.path,
            spec_path: l.spec_path,
            value: v,
        });
    }
    let spec: AircraftSpec = serde_json::from_value(root).map_err(|e| {
        Error::invalid(
            "parameters",
            format!("the changed aircraft could not be rebuilt: {e}"),
        )
    })?;
    let source = Located {
        spec,
        locator: src.locator.clone(),
        file: src.file.clone(),
        source: src.source.clone(),
        format: src.format,
        external: src.external.clone(),
    };
    Ok((source, applied))
}

/// The fast path (module docs): when every path is `control_laws.NAME.gain` (spelled as
/// [`list`] spells it), the gains are set in a copy of the spec and of the model, after the
/// same finiteness rule; `None` when something else changes.
fn gains_only(
    a: &LoadedAircraft,
    changes: &[(String, f64)],
) -> Option<Result<LoadedAircraft, Error>> {
    let laws = &a.source.spec.control_laws;
    let model_laws = &a.model.control_laws.laws;
    if model_laws.len() != laws.len() || model_laws.iter().zip(laws).any(|(m, s)| m.name != s.name)
    {
        return None;
    }
    let names: Vec<Option<&str>> = laws.iter().map(|l| Some(l.name.as_str())).collect();
    let paths: Vec<String> = unique_names(&names)
        .into_iter()
        .enumerate()
        .map(|(i, n)| match n {
            Some(n) => named("control_laws", &n, "gain"),
            None => format!("control_laws[{i}].gain"),
        })
        .collect();
    let mut set: Vec<(usize, f64)> = Vec::new();
    for (p, v) in last_values(changes) {
        set.push((paths.iter().position(|q| q == p)?, v));
    }
    let diags: Vec<Diagnostic> = set
        .iter()
        .filter_map(|&(i, v)| {
            check_value(
                &a.source,
                &paths[i],
                &format!("control_laws[{i}].gain"),
                Num::Float,
                v,
            )
        })
        .collect();
    if !diags.is_empty() {
        return Some(Err(config(&a.source, diags)));
    }
    let mut source = a.source.clone();
    let mut model = Model::clone(&a.model);
    for (i, v) in set {
        source.spec.control_laws[i].gain = v;
        model.control_laws.laws[i].gain = v;
    }
    Some(Ok(LoadedAircraft {
        model: Arc::new(model),
        source,
        parameters: vec![],
    }))
}

/// Whether field path `inner` is `outer` or below it.
fn within(inner: &str, outer: &str) -> bool {
    outer.is_empty()
        || inner == outer
        || (inner.starts_with(outer)
            && matches!(inner.as_bytes().get(outer.len()), Some(b'.' | b'[')))
}

/// Whether `a` is `b` or one contains the other (field paths).
fn related(a: &str, b: &str) -> bool {
    within(a, b) || within(b, a)
}

/// Say in every diagnostic which `PATH=VALUE` set it (or, for one elsewhere, after which).
fn annotate(errors: &mut ConfigErrors, set: &[Applied]) {
    let show = |s: &[&Applied]| {
        s.iter()
            .map(|a| format!("{}={}", a.path, a.value))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let all: Vec<&Applied> = set.iter().collect();
    for d in &mut errors.diagnostics {
        let by: Vec<&Applied> = set
            .iter()
            .filter(|s| related(&d.path, &s.spec_path))
            .collect();
        if by.is_empty() {
            d.message = format!("{} (after setting {})", d.message, show(&all));
        } else {
            d.message = format!("{} (set by {})", d.message, show(&by));
        }
    }
}

// ---- nearest paths ----

/// The segments of a path: keys and `[i]` indices (quoted keys kept whole).
fn segments(p: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let (mut start, mut quoted) = (0, false);
    for (i, c) in p.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '.' if !quoted => {
                if i > start {
                    out.push(&p[start..i]);
                }
                start = i + 1;
            }
            '[' if !quoted => {
                if i > start {
                    out.push(&p[start..i]);
                }
                start = i;
            }
            _ => {}
        }
    }
    if start < p.len() {
        out.push(&p[start..]);
    }
    out
}

/// Levenshtein distance over characters.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (up + 1).min(row[j] + 1).min(diag + usize::from(ca != *cb));
            diag = up;
        }
    }
    row[b.len()]
}

/// Edit distance from the segments `a` (the given path) to `b` (an existing one): deleting a
/// segment of `a` costs 1, inserting one of `b` (a part left out) 1/2, replacing one its
/// character distance over its length (0 to 1); operations on the first segment (the section)
/// count twice, so that a near miss inside the right section ranks first.
fn segment_distance(a: &[&str], b: &[&str]) -> f64 {
    let w = |i: usize| if i == 0 { 2.0 } else { 1.0 };
    let ins = |j: usize| 0.5 * w(j);
    let mut row: Vec<f64> = vec![0.0; b.len() + 1];
    for j in 0..b.len() {
        row[j + 1] = row[j] + ins(j);
    }
    for (i, sa) in a.iter().enumerate() {
        let mut diag = row[0];
        row[0] += w(i);
        for (j, sb) in b.iter().enumerate() {
            let up = row[j + 1];
            let len = sa.chars().count().max(sb.chars().count()).max(1);
            let sub = levenshtein(sa, sb) as f64 / len as f64 * w(i).max(w(j));
            row[j + 1] = (up + w(i)).min(row[j] + ins(j)).min(diag + sub);
            diag = up;
        }
    }
    row[b.len()]
}

/// The `n` paths nearest to `path` (segment distance, then character distance, then order).
fn nearest(leaves: &[Leaf], path: &str, n: usize) -> Vec<String> {
    let q = segments(path);
    let mut scored: Vec<(f64, usize, usize)> = leaves
        .iter()
        .enumerate()
        .map(|(k, l)| {
            (
                segment_distance(&q, &segments(&l.path)),
                levenshtein(path, &l.path),
                k,
            )
        })
        .collect();
    scored.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    scored
        .into_iter()
        .take(n)
        .map(|(_, _, k)| leaves[k].path.clone())
        .collect()
}

// ---- units ----

/// A borrowed step, for matching.
#[derive(Debug, Clone, Copy)]
enum P<'a> {
    K(&'a str),
    I(usize),
}

/// Key suffixes and their units, longest first where one ends another.
const SUFFIXES: [(&str, &str); 18] = [
    ("_n_s_per_m", "N s/m"),
    ("_n_per_m", "N/m"),
    ("_kg_m2", "kg m^2"),
    ("_kg_m", "kg m"),
    ("_deg_s", "deg/s"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_n_m", "N m"),
    ("_m2", "m^2"),
    ("_m3", "m^3"),
    ("_kg", "kg"),
    ("_hz", "Hz"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_pa", "Pa"),
    ("_n", "N"),
    ("_s", "s"),
    ("_m", "m"),
];

/// The unit of the leaf at `segs` (module docs); `root` is the spec's JSON value.
fn unit(segs: &[Seg], root: &Value, model: &Model) -> String {
    use P::{I, K};
    let s: Vec<P> = segs
        .iter()
        .map(|g| match g {
            Seg::Key(k) => K(k.as_str()),
            Seg::Index(i) => I(*i),
        })
        .collect();
    let fixed = |u: &str| u.to_string();
    match s.as_slice() {
        [K("modes"), I(_), K("shapes"), K(_), K("translation"), I(_)] => fixed("m per unit η"),
        [K("modes"), I(_), K("shapes"), K(_), K("rotation"), I(_)] => fixed("rad per unit η"),
        [K("stations"), I(_), K("mode_loads"), K(_), I(c)] => fixed(if *c < 3 {
            "N per unit η"
        } else {
            "N m per unit η"
        }),
        [K("aero"), K("zones"), I(_), K("cl_alpha" | "cy_beta")] => fixed("1/rad"),
        [K("aero"), K("zones"), I(_), K("cl0")] => fixed("-"),
        [K("modes"), I(_), K("damping_ratio")]
        | [K("surfaces"), I(_), K("actuator"), K("damping_ratio")]
        | [K("engines"), I(_), K("thrust_axis"), I(_)]
        | [K("engines"), I(_), K("thrust_table"), K("values"), I(_)]
        | [K("initial"), K("eta"), K(_)] => fixed("-"),
        [
            K("engines"),
            I(e),
            K("thrust_table"),
            K("breakpoints"),
            I(a),
            I(_),
        ] => variable_unit(root, &root["engines"][*e]["thrust_table"]["variables"][*a]),
        [K("aero"), K(c), I(t), K("constant")]
        | [K("aero"), K(c), I(t), K("table"), K("values"), I(_)] => {
            term_unit(root, &root["aero"][*c][*t]["factors"])
        }
        [
            K("aero"),
            K(c),
            I(t),
            K("table"),
            K("breakpoints"),
            I(a),
            I(_),
        ] => variable_unit(root, &root["aero"][*c][*t]["table"]["variables"][*a]),
        [K("gaf"), K("quasi_steady"), K(_), I(r), I(c)]
        | [
            K("gaf"),
            K("unsteady"),
            K("tabulated"),
            I(_),
            K("real" | "imag"),
            I(_),
            I(r),
            I(c),
        ]
        | [
            K("gaf"),
            K("unsteady"),
            K("models"),
            I(_),
            K("a0" | "a1" | "a2"),
            I(r),
            I(c),
        ]
        | [
            K("gaf"),
            K("unsteady"),
            K("models"),
            I(_),
            K("lag_matrices"),
            I(_),
            I(r),
            I(c),
        ] => gaf_unit(root, Some(*r), Some(*c)),
        [
            K("gaf"),
            K("unsteady"),
            K("models"),
            I(_),
            K("d"),
            I(r),
            I(_),
        ] => gaf_unit(root, Some(*r), None),
        [
            K("gaf"),
            K("unsteady"),
            K("models"),
            I(_),
            K("e"),
            I(_),
            I(c),
        ] => gaf_unit(root, None, Some(*c)),
        // Mach numbers, reduced frequencies, lag roots, R, fit options.
        [K("gaf"), K("unsteady"), ..] => fixed("-"),
        [K("control_laws"), I(i), K("gain")] => {
            let law = &root["control_laws"][*i];
            let of = |v: &Value, sig: &crate::model::Signals| {
                v.as_str()
                    .and_then(|n| sig.index(n))
                    .map(|k| sig.signals[k].unit.clone())
            };
            match (
                of(&law["command"], &model.inputs),
                of(&law["output"], &model.outputs),
            ) {
                (Some(c), Some(o)) => ratio(&c, &o),
                _ => fixed("?"),
            }
        }
        [
            K("control_laws"),
            I(i),
            K(tf @ ("numerator" | "denominator")),
            I(j),
        ] => {
            let n = root["control_laws"][*i][*tf].as_array().map_or(0, Vec::len);
            match n.saturating_sub(j + 1) {
                0 => fixed("-"),
                1 => fixed("s"),
                k => format!("s^{k}"),
            }
        }
        [K("initial"), K("controls"), K(name)] => model
            .inputs
            .index(name)
            .map_or_else(|| fixed("?"), |k| model.inputs.signals[k].unit.clone()),
        _ => {
            let key = s.iter().rev().find_map(|p| match p {
                K(k) => Some(*k),
                I(_) => None,
            });
            key.and_then(|k| SUFFIXES.iter().find(|(suf, _)| k.ends_with(suf)))
                .map_or_else(|| fixed("?"), |(_, u)| fixed(u))
        }
    }
}

/// `command/output` as a unit: `rad/(rad/s)`, `rad` per `-` is `rad`.
fn ratio(command: &str, output: &str) -> String {
    match (command, output) {
        (c, "-") => c.to_string(),
        (c, o) => {
            let num = if c == "-" { "1" } else { c };
            if o.contains(['/', ' ']) {
                format!("{num}/({o})")
            } else {
                format!("{num}/{o}")
            }
        }
    }
}

/// Whether `name` is a control surface of the spec.
fn is_surface(root: &Value, name: &str) -> bool {
    root["surfaces"]
        .as_array()
        .is_some_and(|s| s.iter().any(|x| x["name"].as_str() == Some(name)))
}

/// Unit of an aerodynamic variable (a table axis or a factor).
fn variable_unit(root: &Value, v: &Value) -> String {
    match v.as_str() {
        Some("alpha" | "beta") => "rad",
        Some("mach" | "p_hat" | "q_hat" | "r_hat") => "-",
        Some("altitude") => "m",
        Some("airspeed") => "m/s",
        Some("qbar") => "Pa",
        Some(n) if is_surface(root, n) => "rad",
        _ => "?",
    }
    .to_string()
}

/// Unit of a term's value: 1 over the product of its factors' units.
fn term_unit(root: &Value, factors: &Value) -> String {
    let mut powers: Vec<(String, usize)> = Vec::new();
    for f in factors.as_array().map(Vec::as_slice).unwrap_or(&[]) {
        let u = variable_unit(root, f);
        if u == "-" {
            continue;
        }
        match powers.iter_mut().find(|(v, _)| *v == u) {
            Some(p) => p.1 += 1,
            None => powers.push((u, 1)),
        }
    }
    if powers.is_empty() {
        return "-".into();
    }
    let product = powers
        .iter()
        .map(|(u, n)| match n {
            1 => u.clone(),
            n => format!("{u}^{n}"),
        })
        .collect::<Vec<_>>()
        .join(" ");
    if powers.len() == 1 && !product.contains('/') {
        format!("1/{product}")
    } else {
        format!("1/({product})")
    }
}

/// Unit of a GAF entry at row `r` and column `c` (either may be absent: the D and E of a
/// minimum-state model): Q / q̄ per unit input.
fn gaf_unit(root: &Value, r: Option<usize>, c: Option<usize>) -> String {
    let row = r.map(|r| match root["gaf"]["outputs"][r].as_str() {
        Some("fx" | "fy" | "fz") => "m^2",
        _ => "m^3",
    });
    enum Col {
        Rad,
        None,
        Eta,
    }
    let col = c.map(|c| match root["gaf"]["inputs"][c].as_str() {
        Some("alpha" | "beta") => Col::Rad,
        Some(n) if is_surface(root, n) => Col::Rad,
        // gust angles alpha_g = -w_g,z/V, beta_g = -w_g,y/V (rad)
        Some(n) if n.starts_with("gust_w.") || n.starts_with("gust_v.") => Col::Rad,
        Some("p_nd" | "q_nd" | "r_nd") => Col::None,
        _ => Col::Eta,
    });
    match (row, col) {
        (Some(u), Some(Col::Rad)) => format!("{u}/rad"),
        (Some(u), Some(Col::Eta)) => format!("{u} per unit η"),
        (Some(u), Some(Col::None) | None) => u.to_string(),
        (None, Some(Col::Rad)) => "1/rad".into(),
        (None, Some(Col::Eta)) => "per unit η".into(),
        (None, Some(Col::None) | None) => "-".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_segments_and_distance() {
        assert_eq!(
            segments("modes.\"a.b\".shapes[2][3]"),
            ["modes", "\"a.b\"", "shapes", "[2]", "[3]"]
        );
        assert_eq!(levenshtein("gain", "gains"), 1);
        let d = segment_distance(
            &segments("modes.x.frequency_hz"),
            &segments("modes.y.frequency_hz"),
        );
        assert!((d - 1.0).abs() < 1e-15, "{d}");
        // A part left out costs less than a wrong one.
        let d = segment_distance(&segments("frequency_hz"), &segments("modes.x.frequency_hz"));
        assert!((d - 1.5).abs() < 1e-15, "{d}");
        assert!(related("modes[2]", "modes[2].frequency_hz"));
        assert!(related("mass.inertia.ixx_kg_m2", "mass.inertia"));
        assert!(!related("modes[2]", "modes[20].frequency_hz"));
    }

    #[test]
    fn every_listed_path_resolves_to_its_leaf() {
        let root_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for rel in [
            "aircraft/transport.toml",
            "tests/fixtures/typical_section.toml",
            "tests/fixtures/small.toml",
        ] {
            let a = crate::load_aircraft(&root_dir.join(rel)).unwrap();
            let ix = Index::new(&a.source.spec);
            for l in &ix.leaves {
                let r = resolve(&ix.root, &l.path).unwrap_or_else(|| panic!("{rel}: {}", l.path));
                assert_eq!(r.spec_path, l.spec_path);
                assert_eq!(r.pointer, l.pointer);
                assert_eq!(r.segs, l.segs);
            }
        }
        // Names and keys that need quotes; items without a unique name go by index.
        let root = serde_json::json!({
            "modes": [
                { "name": "a.b", "frequency_hz": 1.0 },
                { "name": "x", "f": 2.0 },
                { "name": "x", "f": 3 },
            ],
            "points": { "p q": { "position_m": [1.0] } },
        });
        let mut leaves = Vec::new();
        walk(&root, &mut Vec::new(), &Paths::default(), &mut leaves);
        let paths: Vec<&str> = leaves.iter().map(|l| l.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "modes.\"a.b\".frequency_hz",
                "modes[1].f",
                "modes[2].f",
                "points.\"p q\".position_m[0]"
            ]
        );
        assert_eq!(leaves[2].num, Num::Integer { signed: false });
        for l in &leaves {
            assert_eq!(resolve(&root, &l.path).unwrap().pointer, l.pointer);
        }
        for bad in [
            "modes.x.f",
            "modes[0].frequency_hz",
            "modes.\"x\"",
            "points.\"p q\".position_m[00]",
            "points.p q.position_m[0]",
            "modes",
            "",
        ] {
            assert!(resolve(&root, bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn units() {
        assert_eq!(ratio("rad", "rad/s"), "rad/(rad/s)");
        assert_eq!(ratio("rad", "-"), "rad");
        assert_eq!(ratio("-", "Pa"), "1/Pa");
        let root = serde_json::json!({ "surfaces": [{ "name": "elevator" }] });
        let f = serde_json::json!(["alpha", "elevator", "mach"]);
        assert_eq!(term_unit(&root, &f), "1/rad^2");
        let f = serde_json::json!(["alpha", "airspeed"]);
        assert_eq!(term_unit(&root, &f), "1/(rad m/s)");
        assert_eq!(term_unit(&root, &serde_json::json!(["q_hat"])), "-");
    }
}
