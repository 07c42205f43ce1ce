//! The study file (`flexair study STUDY.toml`): parsed into a typed [`StudySpec`] at the edge,
//! every problem reported with file, line, column and field path (docs/studies.md).
//!
//! ```toml
//! aircraft = "../aircraft/transport_rigid.toml"   # relative to the study file
//! task = "trim"                                    # trim | linearize | flutter | gust | simulate
//! [options]                                        # keywords common to every case
//! outputs = ["alpha", "nz"]
//! [grid]                                           # every combination, first key slowest
//! airspeed = [150.0, 200.0]
//! altitude = [0.0, 6000.0]
//! [[cases]]                                        # each case (times the grid, if both)
//! "mass.mass_kg" = 140000.0
//! ```
//!
//! The cases are those `flexair.study.run_file` builds from the same file: the `[[cases]]` in
//! order, each combined with every grid point (`itertools.product` order); the grid alone
//! without `[[cases]]`, the cases alone without `[grid]`. A key with a `.` (or one the
//! aircraft's `params` lists) is a parameter path (a number); every other key is a condition of
//! the task, checked here for its type.

use flexair_core::spec::tree::{Entry, Kind, Node, parse_toml};
use flexair_core::{ConfigErrors, Diagnostic, Error};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// A value of a case (a column of the table) or of an option.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Missing (also NaN).
    Null,
    /// Boolean.
    Bool(bool),
    /// Integer.
    Int(i64),
    /// Float.
    Float(f64),
    /// String.
    Str(String),
    /// Array (options only: `speeds`, `outputs`, `wind_n`, `worst_case`).
    List(Vec<Cell>),
}

impl Cell {
    /// The number, for integers and floats.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Int(i) => Some(*i as f64),
            Cell::Float(f) => Some(*f),
            _ => None,
        }
    }
    /// A float cell (NaN: null).
    pub fn float(x: f64) -> Cell {
        if x.is_nan() {
            Cell::Null
        } else {
            Cell::Float(x)
        }
    }
    /// An optional float cell.
    pub fn opt(x: Option<f64>) -> Cell {
        x.map_or(Cell::Null, Cell::float)
    }
}

/// The task of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// `trim` columns.
    Trim,
    /// Trim, then linearize at the point.
    Linearize,
    /// A flutter sweep.
    Flutter,
    /// A discrete-gust family from a trim.
    Gust,
    /// Trim, then simulate from the point.
    Simulate,
}

impl Task {
    /// The name in the study file (and in `flexair.study.run`).
    pub fn name(self) -> &'static str {
        match self {
            Task::Trim => "trim",
            Task::Linearize => "linearize",
            Task::Flutter => "flutter",
            Task::Gust => "gust",
            Task::Simulate => "simulate",
        }
    }
}

/// What a condition key takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    Number,
    Bool,
    Str,
    Int,
    /// Three numbers (north, east, down).
    Vec3,
    /// `"START:STOP:STEP"`, a number or an array of numbers.
    Sweep,
    /// An array of strings.
    Strings,
    /// An array of numbers.
    Numbers,
    /// The CS-25 aircraft data (a table).
    Cs25,
    /// Input signals: strings `INPUT:KIND:key=value,...` or tables (scenario format).
    Inputs,
}

const TRIM_KEYS: [(&str, Ty); 11] = [
    ("airspeed", Ty::Number),
    ("altitude", Ty::Number),
    ("gamma_deg", Ty::Number),
    ("bank_deg", Ty::Number),
    ("turn_rate_deg_s", Ty::Number),
    ("load_factor", Ty::Number),
    ("sideslip_deg", Ty::Number),
    ("eas", Ty::Number),
    ("mach", Ty::Number),
    ("heading_deg", Ty::Number),
    ("wind_n", Ty::Vec3),
];

const FLUTTER_KEYS: [(&str, Ty); 14] = [
    ("altitude", Ty::Number),
    ("speeds", Ty::Sweep),
    ("mach", Ty::Sweep),
    ("clamped", Ty::Bool),
    ("open_loop", Ty::Bool),
    ("method", Ty::Str),
    ("gain_sweep", Ty::Sweep),
    ("law", Ty::Str),
    ("worst_case", Ty::Strings),
    ("tolerance", Ty::Number),
    ("threads", Ty::Int),
    ("eigensolver", Ty::Str),
    ("strict", Ty::Bool),
    ("wind_n", Ty::Vec3),
];

const GUST_KEYS: [(&str, Ty); 15] = [
    ("airspeed", Ty::Number),
    ("altitude", Ty::Number),
    ("eas", Ty::Number),
    ("mach", Ty::Number),
    ("gradients", Ty::Numbers),
    ("amplitude_m_s", Ty::Number),
    ("design", Ty::Str),
    ("cs25", Ty::Cs25),
    ("lateral", Ty::Bool),
    ("duration", Ty::Number),
    ("dt", Ty::Number),
    ("solver", Ty::Str),
    ("start", Ty::Number),
    ("threads", Ty::Int),
    ("wind_n", Ty::Vec3),
];

const SIM_KEYS: [(&str, Ty); 19] = [
    ("airspeed", Ty::Number),
    ("altitude", Ty::Number),
    ("gamma_deg", Ty::Number),
    ("bank_deg", Ty::Number),
    ("turn_rate_deg_s", Ty::Number),
    ("load_factor", Ty::Number),
    ("sideslip_deg", Ty::Number),
    ("eas", Ty::Number),
    ("mach", Ty::Number),
    ("heading_deg", Ty::Number),
    ("wind_n", Ty::Vec3),
    ("duration", Ty::Number),
    ("dt", Ty::Number),
    ("solver", Ty::Str),
    ("inputs", Ty::Inputs),
    ("log_every", Ty::Int),
    ("rtol", Ty::Number),
    ("atol", Ty::Number),
    ("force", Ty::Bool),
];

/// The conditions task `task` takes, with their types (the keywords of `flexair.study.TASKS`
/// except `environment`).
fn keys(task: Task) -> &'static [(&'static str, Ty)] {
    match task {
        Task::Trim | Task::Linearize => &TRIM_KEYS,
        Task::Flutter => &FLUTTER_KEYS,
        Task::Gust => &GUST_KEYS,
        Task::Simulate => &SIM_KEYS,
    }
}

/// The names of the conditions of `task` (for `--resume`: the input columns).
pub fn condition_names(task: Task) -> Vec<&'static str> {
    keys(task).iter().map(|(k, _)| *k).collect()
}

/// The conditions of one case (its own values over the options), typed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Conditions {
    /// Numbers by key (`airspeed`, `altitude`, ..., `tolerance`; `mach` of the trim tasks).
    pub numbers: Vec<(String, f64)>,
    /// Booleans by key.
    pub bools: Vec<(String, bool)>,
    /// Strings by key.
    pub strings: Vec<(String, String)>,
    /// Non-negative integers by key (`threads`, `log_every`).
    pub ints: Vec<(String, usize)>,
    /// `wind_n` (m/s).
    pub wind_n: Option<[f64; 3]>,
    /// Sweeps by key (`speeds`, `mach`, `gain_sweep` of flutter), as numbers.
    pub sweeps: Vec<(String, Vec<f64>)>,
    /// `worst_case` ranges.
    pub worst_case: Vec<String>,
    /// `cs25` (gust).
    pub cs25: Option<flexair_core::sim::scenario::Cs25Spec>,
    /// `inputs` (simulate).
    pub inputs: Vec<flexair_core::sim::InputSignalSpec>,
}

impl Conditions {
    /// A number condition.
    pub fn number(&self, k: &str) -> Option<f64> {
        self.numbers.iter().find(|(n, _)| n == k).map(|(_, v)| *v)
    }
    /// A boolean condition.
    pub fn flag(&self, k: &str) -> Option<bool> {
        self.bools.iter().find(|(n, _)| n == k).map(|(_, v)| *v)
    }
    /// A string condition.
    pub fn string(&self, k: &str) -> Option<&str> {
        self.strings
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    /// An integer condition.
    pub fn int(&self, k: &str) -> Option<usize> {
        self.ints.iter().find(|(n, _)| n == k).map(|(_, v)| *v)
    }
    /// A sweep condition.
    pub fn sweep(&self, k: &str) -> Option<&[f64]> {
        self.sweeps
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_slice())
    }
}

/// One case: its own columns (in order), its parameters and its conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The case's keys and values as given (the table's input columns).
    pub values: Vec<(String, Cell)>,
    /// Parameter paths and values, in order.
    pub params: Vec<(String, f64)>,
    /// The options merged with the case's conditions.
    pub conditions: Conditions,
}

/// A study file, checked.
#[derive(Debug, Clone)]
pub struct StudySpec {
    /// The task.
    pub task: Task,
    /// `options.outputs` (trim, linearize).
    pub outputs: Option<Vec<String>>,
    /// The cases, in order.
    pub cases: Vec<Case>,
}

/// The file's top-level structure before the keys are classified (they need the aircraft's
/// parameter list).
#[derive(Debug)]
pub struct RawStudy {
    file: String,
    /// The aircraft file (resolved against the study file's folder).
    pub aircraft: PathBuf,
    task: Task,
    options: Vec<Located>,
    /// Grid axes: key, values.
    grid: Vec<(Located, Vec<Node>)>,
    /// Explicit cases (index, entries).
    cases: Vec<Vec<Located>>,
}

/// A key with its value and the path/position of the key in the file.
#[derive(Debug, Clone)]
struct Located {
    key: String,
    path: String,
    line: usize,
    column: usize,
    value: Node,
}

struct Diags {
    file: String,
    list: Vec<Diagnostic>,
}

impl Diags {
    fn at(&mut self, line: usize, column: usize, path: &str, message: impl Into<String>) {
        self.list.push(Diagnostic {
            file: self.file.clone(),
            line,
            column,
            path: path.to_string(),
            message: message.into(),
        });
    }
    fn node(&mut self, n: &Node, path: &str, message: impl Into<String>) {
        self.at(n.line, n.column, path, message);
    }
    fn finish(self) -> Result<(), Error> {
        if self.list.is_empty() {
            Ok(())
        } else {
            Err(Error::Config(ConfigErrors {
                file: self.file,
                diagnostics: self.list,
            }))
        }
    }
}

/// The entries of a table in file order (the located tree's maps are sorted by key; the
/// order of the keys is that of the table's columns, as Python's `tomllib` keeps it).
fn entries(n: &Node) -> Option<Vec<Entry>> {
    match &n.kind {
        Kind::Map(e) => {
            let mut e = e.clone();
            e.sort_by_key(|x| (x.line, x.column));
            Some(e)
        }
        _ => None,
    }
}

fn located(e: &Entry, path: String) -> Located {
    Located {
        key: e.key.clone(),
        path,
        line: e.line,
        column: e.column,
        value: e.value.clone(),
    }
}

/// Read and check the structure of the study file at `path`.
pub fn read(path: &Path) -> Result<RawStudy, Error> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: file.clone(),
        source,
    })?;
    let text = flexair_core::spec::load::decode_utf8(&file, &bytes)?;
    let base = path.parent().unwrap_or(Path::new(""));
    parse(&file, text, base)
}

/// Check the structure of a study file's `text` (named `file`; relative paths from `base`).
pub fn parse(file: &str, text: &str, base: &Path) -> Result<RawStudy, Error> {
    let root = parse_toml(file, text).map_err(|diagnostics| {
        Error::Config(ConfigErrors {
            file: file.to_string(),
            diagnostics,
        })
    })?;
    let mut d = Diags {
        file: file.to_string(),
        list: Vec::new(),
    };
    let mut aircraft = None;
    let mut task = None;
    let mut options = Vec::new();
    let mut grid = Vec::new();
    let mut cases = Vec::new();
    let mut seen_grid = false;
    for e in &entries(&root).unwrap_or_default() {
        match e.key.as_str() {
            "aircraft" => match &e.value.kind {
                Kind::Str(s) if !s.is_empty() => aircraft = Some(base.join(s)),
                k => d.node(
                    &e.value,
                    "aircraft",
                    format!(
                        "expected the aircraft file (a path relative to the study file), found {}",
                        k.type_name()
                    ),
                ),
            },
            "task" => match &e.value.kind {
                Kind::Str(s) => match s.as_str() {
                    "trim" => task = Some(Task::Trim),
                    "linearize" => task = Some(Task::Linearize),
                    "flutter" => task = Some(Task::Flutter),
                    "gust" => task = Some(Task::Gust),
                    "simulate" => task = Some(Task::Simulate),
                    _ => d.node(
                        &e.value,
                        "task",
                        format!(
                            "expected \"trim\", \"linearize\", \"flutter\", \"gust\" or \"simulate\", found {s:?}"
                        ),
                    ),
                },
                k => d.node(
                    &e.value,
                    "task",
                    format!("expected a string, found {}", k.type_name()),
                ),
            },
            "options" => match entries(&e.value) {
                Some(es) => {
                    options = es
                        .iter()
                        .map(|x| located(x, format!("options.{}", x.key)))
                        .collect()
                }
                None => d.node(&e.value, "options", "expected a table of task keywords"),
            },
            "grid" => {
                seen_grid = true;
                match entries(&e.value) {
                    Some(es) => {
                        for x in &es {
                            let path = format!("grid.{}", x.key);
                            match &x.value.kind {
                                Kind::Seq(v) if !v.is_empty() => {
                                    grid.push((located(x, path), v.clone()))
                                }
                                Kind::Seq(_) => {
                                    d.node(&x.value, &path, "expected a non-empty array of values")
                                }
                                k => d.node(
                                    &x.value,
                                    &path,
                                    format!("expected an array of values, found {}", k.type_name()),
                                ),
                            }
                        }
                        if es.is_empty() {
                            d.node(&e.value, "grid", "an empty grid has no cases");
                        }
                    }
                    None => d.node(&e.value, "grid", "expected a table of arrays"),
                }
            }
            "cases" => match &e.value.kind {
                Kind::Seq(items) => {
                    for (i, it) in items.iter().enumerate() {
                        match entries(it) {
                            Some(es) => cases.push(
                                es.iter()
                                    .map(|x| located(x, format!("cases[{i}].{}", x.key)))
                                    .collect(),
                            ),
                            None => d.node(
                                it,
                                &format!("cases[{i}]"),
                                "expected a table of conditions and parameter paths",
                            ),
                        }
                    }
                }
                _ => d.node(&e.value, "cases", "expected an array of tables ([[cases]])"),
            },
            other => d.at(
                e.line,
                e.column,
                other,
                "unknown key (expected aircraft, task, options, grid, cases)",
            ),
        }
    }
    if aircraft.is_none() && !d.list.iter().any(|x| x.path == "aircraft") {
        d.at(1, 1, "aircraft", "missing: the aircraft file");
    }
    if task.is_none() && !d.list.iter().any(|x| x.path == "task") {
        d.at(
            1,
            1,
            "task",
            "missing: \"trim\", \"linearize\", \"flutter\", \"gust\" or \"simulate\"",
        );
    }
    if !seen_grid && cases.is_empty() && !d.list.iter().any(|x| x.path.starts_with("cases")) {
        d.at(1, 1, "", "no cases: give a [grid] and/or [[cases]]");
    }
    d.finish()?;
    Ok(RawStudy {
        file: file.to_string(),
        aircraft: aircraft.unwrap_or_default(),
        task: task.unwrap_or(Task::Trim),
        options,
        grid,
        cases,
    })
}

fn scalar(n: &Node) -> Option<Cell> {
    Some(match &n.kind {
        Kind::Bool(b) => Cell::Bool(*b),
        Kind::Int(i) => Cell::Int(*i),
        Kind::Float(f) => Cell::Float(*f),
        Kind::Str(s) => Cell::Str(s.clone()),
        _ => return None,
    })
}

/// A located value as JSON (for the typed structs of the core).
fn json_of(n: &Node) -> serde_json::Value {
    use serde_json::Value;
    match &n.kind {
        Kind::Null => Value::Null,
        Kind::Bool(b) => Value::Bool(*b),
        Kind::Int(i) => Value::from(*i),
        Kind::Float(f) => serde_json::Number::from_f64(*f).map_or(Value::Null, Value::Number),
        Kind::Str(s) => Value::String(s.clone()),
        Kind::Seq(v) => Value::Array(v.iter().map(json_of).collect()),
        Kind::Map(e) => Value::Object(
            e.iter()
                .map(|x| (x.key.clone(), json_of(&x.value)))
                .collect(),
        ),
    }
}

fn number(n: &Node) -> Option<f64> {
    match &n.kind {
        Kind::Int(i) => Some(*i as f64),
        Kind::Float(f) => Some(*f),
        _ => None,
    }
}

impl RawStudy {
    /// Classify every key (parameter path or condition of the task, `param_paths` being the
    /// aircraft's parameters), check the types and build the cases.
    pub fn finish(self, param_paths: &HashSet<String>) -> Result<StudySpec, Error> {
        let mut d = Diags {
            file: self.file.clone(),
            list: Vec::new(),
        };
        let task = self.task;
        let is_param = |k: &str| k.contains('.') || param_paths.contains(k);
        let accepted = keys(task)
            .iter()
            .map(|(k, _)| *k)
            .collect::<Vec<_>>()
            .join(", ");
        // Options: conditions of the task (or outputs), never parameters.
        let mut outputs = None;
        let mut base = Conditions::default();
        for o in &self.options {
            if o.key == "outputs" && matches!(task, Task::Trim | Task::Linearize | Task::Simulate) {
                match &o.value.kind {
                    Kind::Seq(v) if v.iter().all(|x| matches!(x.kind, Kind::Str(_))) => {
                        outputs = Some(
                            v.iter()
                                .filter_map(|x| match &x.kind {
                                    Kind::Str(s) => Some(s.clone()),
                                    _ => None,
                                })
                                .collect(),
                        )
                    }
                    _ => d.node(&o.value, &o.path, "expected an array of output names"),
                }
            } else if is_param(&o.key) {
                d.at(
                    o.line,
                    o.column,
                    &o.path,
                    "a parameter path belongs in [grid] or [[cases]], not in [options]",
                );
            } else {
                condition(&mut d, task, &accepted, o, &mut base, true);
            }
        }
        // Grid points (product order: the first key varies slowest).
        let mut grid_points: Vec<Vec<(Located, Node)>> = vec![Vec::new()];
        for (k, values) in &self.grid {
            let mut next = Vec::with_capacity(grid_points.len() * values.len());
            for p in &grid_points {
                for v in values {
                    let mut q = p.clone();
                    q.push((k.clone(), v.clone()));
                    next.push(q);
                }
            }
            grid_points = next;
        }
        let explicit: Vec<Vec<(Located, Node)>> = if self.cases.is_empty() {
            vec![Vec::new()]
        } else {
            self.cases
                .iter()
                .map(|c| c.iter().map(|l| (l.clone(), l.value.clone())).collect())
                .collect()
        };
        for (k, _) in &self.grid {
            for (ci, c) in self.cases.iter().enumerate() {
                if let Some(l) = c.iter().find(|l| l.key == k.key) {
                    d.at(
                        l.line,
                        l.column,
                        &l.path,
                        format!("also a [grid] key (cases[{ci}] and the grid would set it both)"),
                    );
                }
            }
        }
        let mut cases = Vec::new();
        let mut reported: HashSet<String> = HashSet::new();
        for e in &explicit {
            for g in &grid_points {
                let mut values = Vec::new();
                let mut params = Vec::new();
                let mut conditions = base.clone();
                for (l, v) in e.iter().chain(g.iter()) {
                    // A problem of a grid value is reported once, not once per grid point.
                    let report = reported.insert(format!("{}:{}:{}", l.path, v.line, v.column));
                    let mut local = Diags {
                        file: d.file.clone(),
                        list: Vec::new(),
                    };
                    let Some(cell) = scalar(v) else {
                        local.node(
                            v,
                            &l.path,
                            format!(
                                "expected a number, string or boolean, found {}",
                                v.kind.type_name()
                            ),
                        );
                        if report {
                            d.list.append(&mut local.list);
                        }
                        continue;
                    };
                    if is_param(&l.key) {
                        match number(v) {
                            Some(x) => params.push((l.key.clone(), x)),
                            None => local.node(
                                v,
                                &l.path,
                                format!(
                                    "a parameter path takes a number, found {}",
                                    v.kind.type_name()
                                ),
                            ),
                        }
                    } else {
                        let one = Located {
                            value: v.clone(),
                            ..l.clone()
                        };
                        condition(&mut local, task, &accepted, &one, &mut conditions, false);
                    }
                    if report {
                        d.list.append(&mut local.list);
                    }
                    values.push((l.key.clone(), cell));
                }
                if task == Task::Flutter && conditions.number("altitude").is_none() {
                    let key = "flutter-altitude".to_string();
                    if reported.insert(key) {
                        d.at(
                            1,
                            1,
                            "",
                            "flutter: every case (or [options]) needs an `altitude`",
                        );
                    }
                }
                cases.push(Case {
                    values,
                    params,
                    conditions,
                });
            }
        }
        d.finish()?;
        Ok(StudySpec {
            task,
            outputs,
            cases,
        })
    }
}

/// Check condition `l` of `task` and set it in `c` (a case's value replaces an option's).
fn condition(
    d: &mut Diags,
    task: Task,
    accepted: &str,
    l: &Located,
    c: &mut Conditions,
    in_options: bool,
) {
    let Some((_, ty)) = keys(task).iter().find(|(k, _)| *k == l.key) else {
        let what = if l.key == "environment" {
            "`environment` is not available in a study file (use flexair.study.run with environment=...)".to_string()
        } else if l.key == "outputs" {
            "`outputs` belongs in [options]".to_string()
        } else {
            format!(
                "neither a parameter path of the aircraft nor a condition of task \"{}\" (accepted: {accepted})",
                task.name()
            )
        };
        d.at(l.line, l.column, &l.path, what);
        return;
    };
    let v = &l.value;
    let k = l.key.clone();
    let found = v.kind.type_name();
    let set = |list: &mut Vec<(String, f64)>, x: f64| {
        list.retain(|(n, _)| *n != k);
        list.push((k.clone(), x));
    };
    match ty {
        Ty::Number => match number(v) {
            Some(x) if x.is_finite() => set(&mut c.numbers, x),
            Some(x) => d.node(v, &l.path, format!("expected a finite number, found {x}")),
            None => d.node(v, &l.path, format!("expected a number, found {found}")),
        },
        Ty::Bool => match v.kind {
            Kind::Bool(b) => {
                c.bools.retain(|(n, _)| *n != k);
                c.bools.push((k.clone(), b));
            }
            _ => d.node(v, &l.path, format!("expected true or false, found {found}")),
        },
        Ty::Str => match &v.kind {
            Kind::Str(s) => {
                c.strings.retain(|(n, _)| *n != k);
                c.strings.push((k.clone(), s.clone()));
            }
            _ => d.node(v, &l.path, format!("expected a string, found {found}")),
        },
        Ty::Int => match v.kind {
            Kind::Int(i) if i >= 0 => {
                c.ints.retain(|(n, _)| *n != k);
                c.ints.push((k.clone(), i as usize));
            }
            _ => d.node(
                v,
                &l.path,
                format!("expected a non-negative integer, found {found}"),
            ),
        },
        Ty::Vec3 => {
            let xs: Option<Vec<f64>> = match &v.kind {
                Kind::Seq(s) => s.iter().map(number).collect(),
                _ => None,
            };
            match xs {
                Some(x) if x.len() == 3 && x.iter().all(|v| v.is_finite()) && in_options => {
                    c.wind_n = Some([x[0], x[1], x[2]])
                }
                _ if !in_options => d.node(
                    v,
                    &l.path,
                    "`wind_n` belongs in [options] (a case's columns are scalars)",
                ),
                _ => d.node(
                    v,
                    &l.path,
                    "expected three finite numbers [north, east, down] in m/s",
                ),
            }
        }
        Ty::Sweep => {
            let r = match &v.kind {
                Kind::Str(s) => {
                    flexair_core::flutter::job::parse_range(&k, s).map_err(|e| e.to_string())
                }
                Kind::Int(_) | Kind::Float(_) => Ok(vec![number(v).unwrap_or(f64::NAN)]),
                Kind::Seq(s) => s
                    .iter()
                    .map(number)
                    .collect::<Option<Vec<f64>>>()
                    .ok_or_else(|| "expected numbers".to_string()),
                _ => Err(format!(
                    "expected \"START:STOP:STEP\", a number or an array of numbers, found {found}"
                )),
            };
            match r {
                Ok(x) if x.iter().all(|v| v.is_finite()) => {
                    c.sweeps.retain(|(n, _)| *n != k);
                    c.sweeps.push((k.clone(), x));
                }
                Ok(_) => d.node(v, &l.path, "expected finite numbers"),
                Err(m) => d.node(v, &l.path, m),
            }
        }
        Ty::Numbers => match &v.kind {
            Kind::Seq(xs) if in_options => {
                match xs.iter().map(number).collect::<Option<Vec<f64>>>() {
                    Some(x) if x.iter().all(|v| v.is_finite()) => {
                        c.sweeps.retain(|(n, _)| *n != k);
                        c.sweeps.push((k.clone(), x));
                    }
                    _ => d.node(v, &l.path, "expected an array of finite numbers"),
                }
            }
            _ if !in_options => d.node(
                v,
                &l.path,
                format!("`{k}` belongs in [options] (a case's columns are scalars)"),
            ),
            _ => d.node(
                v,
                &l.path,
                format!("expected an array of numbers, found {found}"),
            ),
        },
        Ty::Cs25 => {
            let r = match (&v.kind, in_options) {
                (Kind::Map(_), true) => {
                    serde_json::from_value(json_of(v)).map_err(|e| e.to_string())
                }
                (_, false) => {
                    Err("`cs25` belongs in [options] (a case's columns are scalars)".into())
                }
                _ => Err(format!("expected a table, found {found}")),
            };
            match r {
                Ok(x) => c.cs25 = Some(x),
                Err(m) => d.node(
                    v,
                    &l.path,
                    format!("expected a table with z_mo_m, mlw_kg, mtow_kg, mzfw_kg (and optionally vc_eas_m_s, vd_eas_m_s): {m}"),
                ),
            }
        }
        Ty::Inputs => {
            use flexair_core::sim::schedule::{parse_cli_signal, spec_from_value};
            let Kind::Seq(items) = &v.kind else {
                d.node(
                    v,
                    &l.path,
                    if in_options {
                        format!("expected an array of input signals, found {found}")
                    } else {
                        "`inputs` belongs in [options] (a case's columns are scalars)".to_string()
                    },
                );
                return;
            };
            let mut list = Vec::new();
            for (i, it) in items.iter().enumerate() {
                let at = format!("{}[{i}]", l.path);
                let r = match &it.kind {
                    Kind::Str(s) => parse_cli_signal(s),
                    Kind::Map(_) => spec_from_value(json_of(it), &at),
                    _ => {
                        d.node(
                            it,
                            &at,
                            "expected a string INPUT:KIND[:key=value,...] or a table (input, kind, start_s, ...)",
                        );
                        continue;
                    }
                };
                match r {
                    Ok(x) => list.push(x),
                    Err(e) => d.node(it, &at, e.to_string()),
                }
            }
            if in_options {
                c.inputs = list;
            } else {
                d.node(
                    v,
                    &l.path,
                    "`inputs` belongs in [options] (a case's columns are scalars)",
                );
            }
        }
        Ty::Strings => match &v.kind {
            Kind::Seq(s) if s.iter().all(|x| matches!(x.kind, Kind::Str(_))) => {
                c.worst_case = s
                    .iter()
                    .filter_map(|x| match &x.kind {
                        Kind::Str(s) => Some(s.clone()),
                        _ => None,
                    })
                    .collect()
            }
            _ => d.node(v, &l.path, "expected an array of strings"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<StudySpec, Error> {
        let params: HashSet<String> = ["mass.mass_kg".to_string()].into();
        parse("s.toml", text, Path::new("/base"))?.finish(&params)
    }

    #[test]
    fn grid_times_cases_in_product_order() {
        let s = spec(
            r#"aircraft = "a.toml"
task = "trim"
[options]
outputs = ["alpha"]
gamma_deg = 1.0
[grid]
airspeed = [150, 170.5]
altitude = [0.0, 1000.0, 2000.0]
[[cases]]
"mass.mass_kg" = 1.0e5
[[cases]]
"mass.mass_kg" = 1.2e5
altitude_unused_here = 1
"#,
        );
        let e = spec_err(s);
        assert!(
            e.contains("s.toml:13:1: cases[1].altitude_unused_here: neither a parameter path"),
            "{e}"
        );
        let s = spec(
            r#"aircraft = "a.toml"
task = "trim"
[options]
outputs = ["alpha"]
gamma_deg = 1.0
[grid]
airspeed = [150, 170.5]
altitude = [0.0, 1000.0, 2000.0]
[[cases]]
"mass.mass_kg" = 1.0e5
[[cases]]
"mass.mass_kg" = 1.2e5
"#,
        )
        .unwrap();
        // Keys in file order, not sorted: the grid's first key varies slowest.
        let t = spec("aircraft = \"a.toml\"\ntask = \"trim\"\n[grid]\nz_alt = 1\n")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(t.contains("grid.z_alt"), "{t}");
        let o = spec(
            "aircraft = \"a.toml\"\ntask = \"trim\"\n[grid]\naltitude = [1.0, 2.0]\nairspeed = [3.0, 4.0]\n",
        )
        .unwrap();
        let keys: Vec<&str> = o.cases[1].values.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["altitude", "airspeed"]);
        assert_eq!(o.cases[1].values[1].1, Cell::Float(4.0));
        assert_eq!(s.cases.len(), 12);
        let c5 = &s.cases[5];
        assert_eq!(
            c5.values,
            vec![
                ("mass.mass_kg".into(), Cell::Float(1.0e5)),
                ("airspeed".into(), Cell::Float(170.5)),
                ("altitude".into(), Cell::Float(2000.0)),
            ]
        );
        assert_eq!(s.cases[0].values[1].1, Cell::Int(150));
        assert_eq!(c5.params, vec![("mass.mass_kg".into(), 1.0e5)]);
        assert_eq!(c5.conditions.number("gamma_deg"), Some(1.0));
        assert_eq!(c5.conditions.number("airspeed"), Some(170.5));
        assert_eq!(s.outputs, Some(vec!["alpha".to_string()]));
    }

    fn spec_err(r: Result<StudySpec, Error>) -> String {
        match r {
            Err(e) => e.to_string(),
            Ok(_) => panic!("expected an error"),
        }
    }

    #[test]
    fn located_errors() {
        let e = spec_err(spec("task = \"fly\"\n[grid]\nairspeed = 3\n"));
        assert!(e.contains("s.toml:1:8: task: expected \"trim\""), "{e}");
        assert!(e.contains("aircraft: missing"), "{e}");
        assert!(
            e.contains("s.toml:3:12: grid.airspeed: expected an array"),
            "{e}"
        );
        let e = spec_err(spec(
            "aircraft = \"a.toml\"\ntask = \"flutter\"\n[options]\nspeeds = \"100:50:5\"\n[grid]\nmach = [true]\n",
        ));
        assert!(e.contains("s.toml:4:10: options.speeds: "), "{e}");
        assert!(e.contains("grid.mach: expected \"START:STOP:STEP\""), "{e}");
        assert!(e.contains("needs an `altitude`"), "{e}");
        let e = spec_err(spec(
            "aircraft = \"a.toml\"\ntask = \"trim\"\n[[cases]]\n\"mass.mass_kg\" = \"heavy\"\nairspeed = [1]\n",
        ));
        assert!(
            e.contains("s.toml:4:18: cases[0].mass.mass_kg: a parameter path takes a number"),
            "{e}"
        );
        // In file order.
        assert!(e.find("4:18").unwrap() < e.find("5:12").unwrap(), "{e}");
        assert!(
            e.contains("s.toml:5:12: cases[0].airspeed: expected a number, string or boolean"),
            "{e}"
        );
        let e = spec_err(spec(
            "aircraft = \"a.toml\"\ntask = \"trim\"\n[grid]\nairspeed = [1, \"x\"]\naltitude = [1, 2]\n",
        ));
        assert_eq!(e.matches("grid.airspeed").count(), 1, "{e}");
    }
}
