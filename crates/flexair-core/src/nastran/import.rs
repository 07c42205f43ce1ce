//! A clamped flexair aircraft file from Nastran results: the modes of a SOL 103 run (the real
//! eigenvalue table and the eigenvectors, from an F06 listing or, through the Python route,
//! from an OP2 file read by pyNastran) and, optionally, the modal aerodynamic matrices QHH of a
//! SOL 145/146 run written by `OUTPUT4` (an OP4 file). The `flexair import nastran` command and
//! `flexair.nastran.from_nastran` both call [`import`], so the same data give the same file.
//!
//! Mapping (docs/nastran.md):
//!
//! - one `[[modes]]` entry `mode_N` per elastic mode: `frequency_hz = sqrt(EIGENVALUE) / 2 pi`,
//!   `generalized_mass_kg` = GENERALIZED MASS (GENERALIZED STIFFNESS is checked against
//!   EIGENVALUE x GENERALIZED MASS); the leading rigid-body modes are dropped: the file is a
//!   clamped model (`kind = "clamped"`), because a free-flying flexair aircraft needs mass
//!   properties, a rigid-body aerodynamic build-up and a flight state that SOL 103/145 results
//!   do not hold;
//! - every kept grid is a point `grid_ID` (position from the caller: `--grid-xyz` or the BDF),
//!   its shape in mode N the eigenvector's T1-T3, R1-R3; Nastran's basic frame is taken as
//!   flexair's `structural` frame (x aft, y right, z up; converted to body axes here, so the
//!   file has no `[reference]`) or as body axes;
//! - QHH: `[gaf]` over the kept modes with one `[[gaf.unsteady.tabulated]]` node per Mach number
//!   of MKAERO. Nastran's reduced frequency k = omega c / (2V), c = REFC, equals flexair's
//!   k = omega b / V with b = `reference_semichord_m` = REFC / 2: the k values are written
//!   unchanged. The matrices are referenced from the OP4 file (by `index` per (Mach, k), or
//!   by `rows`/`columns` ranges for column blocks and dropped rigid-body rows) when it is in
//!   the output's folder; otherwise they are written inline.

use crate::error::{ConfigErrors, Diagnostic, Error};
use crate::nastran::f06::{F06Modes, parse_f06};
use crate::spec::op4::{Op4Matrix, read_op4};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Leading modes below this frequency are taken as rigid-body modes unless `rigid_modes`.
pub const RIGID_BELOW_HZ: f64 = 0.1;

/// `positions_source` for positions given one by one (`--grid-xyz`, `grid_xyz=`).
pub const GIVEN_POSITIONS: &str = "the given grid positions (--grid-xyz, grid_xyz=)";

/// Relative tolerance of GENERALIZED STIFFNESS against EIGENVALUE x GENERALIZED MASS (the F06
/// prints 7 significant digits).
const STIFFNESS_TOL: f64 = 1e-4;

/// What Nastran's basic coordinate system is in flexair's terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BasicFrame {
    /// x aft, y right, z up (flexair's `structural` frame; the usual aircraft FE frame).
    #[default]
    Structural,
    /// x forward, y right, z down (flexair's body axes).
    Body,
}

/// One import: the modes, the grids, the QHH file and the options.
#[derive(Debug, Clone)]
pub struct NastranImport {
    /// The eigenvalues and eigenvectors (from [`read_f06`] or built from an OP2 file).
    pub modes: F06Modes,
    /// The file the modes come from, as it is to be named in the written file.
    pub modes_source: String,
    /// Grid positions in the basic frame (m), from `--grid-xyz` or the BDF's GRID cards.
    pub grid_positions: BTreeMap<u64, [f64; 3]>,
    /// Where the positions come from (named in the header).
    pub positions_source: String,
    /// The grids kept as points, in this order; empty: every grid of the first kept mode's
    /// eigenvector that has a position.
    pub grids: Vec<u64>,
    /// The OUTPUT4 file with the complex QHH.
    pub op4: Option<PathBuf>,
    /// The matrix name in the OP4 file.
    pub op4_name: String,
    /// (Mach, reduced frequencies) of MKAERO, in the order of the QHH matrices (k fastest).
    pub mkaero: Vec<(f64, Vec<f64>)>,
    /// REFC of the AERO/AEROS card, m (needed with `op4`).
    pub refc: Option<f64>,
    /// Number of leading rigid-body modes (default: the leading modes below 0.1 Hz).
    pub rigid_modes: Option<usize>,
    /// Damping ratio of every mode.
    pub damping: f64,
    /// Symmetry tag of every mode (`"symmetric"` or `"antisymmetric"`).
    pub symmetry: String,
    /// Nastran's basic frame.
    pub basic_frame: BasicFrame,
    /// Model name.
    pub name: String,
    /// The aircraft file to write.
    pub out: PathBuf,
}

/// How the GAF was written.
#[derive(Debug, Clone, PartialEq)]
pub enum GafWritten {
    /// No QHH given: the structure in vacuo.
    None,
    /// References to the OP4 file (with `rows`/`columns` ranges where needed).
    Referenced,
    /// Inline numbers, with the reason.
    Inline(String),
}

/// What [`import`] wrote.
#[derive(Debug, Clone)]
pub struct ImportSummary {
    /// Kept (elastic) modes.
    pub modes: usize,
    /// Rigid-body modes dropped.
    pub rigid_dropped: usize,
    /// Points written.
    pub points: usize,
    /// How the GAF was written.
    pub gaf: GafWritten,
    /// The text of the file.
    pub text: String,
}

/// Read and parse an F06 listing.
pub fn read_f06(path: &Path) -> Result<F06Modes, Error> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    parse_f06(&path.display().to_string(), &text)
}

fn bad(what: &str, message: String) -> Error {
    Error::InvalidArgument {
        what: what.to_string(),
        message,
    }
}

/// One located problem in `file` (line 0: the whole file; `path`: the matrix or table).
fn located(file: &str, line: usize, path: &str, message: String) -> Error {
    Error::Config(ConfigErrors {
        file: file.to_string(),
        diagnostics: vec![Diagnostic {
            file: file.to_string(),
            line,
            column: if line == 0 { 0 } else { 1 },
            path: path.to_string(),
            message,
        }],
    })
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// TOML basic string (JSON escapes are valid TOML).
fn q(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

/// Shortest round-trip form of a number (TOML accepts it).
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn vec3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

/// A vector of the basic frame in body axes (exact; no -0.0 written).
fn to_body(frame: BasicFrame, v: [f64; 3]) -> [f64; 3] {
    match frame {
        BasicFrame::Body => v,
        BasicFrame::Structural => [0.0 - v[0], v[1], 0.0 - v[2]],
    }
}

/// Parse `MACH:k1,k2,...` (the `--mkaero` argument).
pub fn parse_mkaero(s: &str) -> Result<(f64, Vec<f64>), Error> {
    let err = || {
        bad(
            "mkaero",
            format!("`{s}`: expected `MACH:k1,k2,...` (numbers)"),
        )
    };
    let (m, ks) = s.split_once(':').ok_or_else(err)?;
    let mach: f64 = m.trim().parse().map_err(|_| err())?;
    let k = ks
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| err()))
        .collect::<Result<Vec<_>, _>>()?;
    if !mach.is_finite() || k.iter().any(|x| !x.is_finite()) {
        return Err(err());
    }
    Ok((mach, k))
}

/// Parse `ID=x,y,z` (the `--grid-xyz` argument).
pub fn parse_grid_xyz(s: &str) -> Result<(u64, [f64; 3]), Error> {
    let err = || bad("grid-xyz", format!("`{s}`: expected `ID=x,y,z` (m)"));
    let (id, xyz) = s.split_once('=').ok_or_else(err)?;
    let id: u64 = id.trim().parse().map_err(|_| err())?;
    let v = xyz
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| err()))
        .collect::<Result<Vec<_>, _>>()?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(err());
    }
    Ok((id, [v[0], v[1], v[2]]))
}

/// A real matrix as rows.
type Rows = Vec<Vec<f64>>;

/// The QHH matrices kept: references, or (real, imaginary) per (Mach, k) with the reason they
/// are inline.
enum Gaf {
    /// References to `file`: one matrix per (Mach, k) (`per_k`) or one of column blocks, each
    /// nh x nh, the rows and columns from `first` on kept (`rows`/`columns` ranges when
    /// `first > 0` or for column blocks).
    Reference {
        file: String,
        name: String,
        per_k: bool,
        nh: usize,
        first: usize,
    },
    Inline(Vec<(Rows, Rows)>, String),
}

/// Build the aircraft file of `req` and write it to `req.out`.
pub fn import(req: &NastranImport) -> Result<ImportSummary, Error> {
    let summary = aircraft_text(req)?;
    // Whole or not at all: an interrupted or failed write leaves no half-written file.
    crate::run::write_atomic(&req.out, summary.text.as_bytes())?;
    Ok(summary)
}

/// Build the aircraft file of `req` (reads the OP4 file; writes nothing).
pub fn aircraft_text(req: &NastranImport) -> Result<ImportSummary, Error> {
    let all = &req.modes.eigenvalues;
    let src = req.modes_source.as_str();
    if all.is_empty() {
        return Err(located(
            src,
            0,
            "",
            "no modes in the eigenvalue table".into(),
        ));
    }
    let rigid = match req.rigid_modes {
        Some(n) if n >= all.len() => {
            return Err(bad(
                "rigid-modes",
                format!(
                    "{n} would drop every one of the {} modes of {src}",
                    all.len()
                ),
            ));
        }
        Some(n) => n,
        None => all
            .iter()
            .take_while(|e| e.cycles.abs() < RIGID_BELOW_HZ)
            .count(),
    };
    let kept = &all[rigid..];
    if kept.is_empty() {
        return Err(located(
            src,
            0,
            "",
            format!("every mode is below {RIGID_BELOW_HZ} Hz (rigid); nothing to import"),
        ));
    }
    for e in kept {
        if !(e.eigenvalue > 0.0 && e.generalized_mass > 0.0) {
            return Err(located(
                src,
                e.line,
                "",
                format!(
                    "mode {}: EIGENVALUE {:e} and GENERALIZED MASS {:e} must be positive for an elastic mode (a rigid-body mode? give the number of rigid-body modes: --rigid-modes / rigid_modes)",
                    e.mode, e.eigenvalue, e.generalized_mass
                ),
            ));
        }
        let k = e.eigenvalue * e.generalized_mass;
        if (e.generalized_stiffness - k).abs() > STIFFNESS_TOL * k.abs() {
            return Err(located(
                src,
                e.line,
                "",
                format!(
                    "mode {}: GENERALIZED STIFFNESS {:e} is not EIGENVALUE x GENERALIZED MASS = {:e} (relative tolerance {STIFFNESS_TOL:e})",
                    e.mode, e.generalized_stiffness, k
                ),
            ));
        }
    }
    if !(req.damping.is_finite() && req.damping >= 0.0) {
        return Err(bad("damping", format!("{} is not >= 0", req.damping)));
    }
    if req.symmetry != "symmetric" && req.symmetry != "antisymmetric" {
        return Err(bad(
            "symmetry",
            format!(
                "`{}`: expected `symmetric` or `antisymmetric`",
                req.symmetry
            ),
        ));
    }

    // Points: the chosen grids, each with a position and in every kept mode's eigenvector.
    let first = req.modes.eigenvector(kept[0].mode);
    let grids: Vec<u64> = if !req.grids.is_empty() {
        req.grids.clone()
    } else {
        first
            .map(|v| {
                v.grids
                    .iter()
                    .map(|g| g.id)
                    .filter(|id| req.grid_positions.contains_key(id))
                    .collect()
            })
            .unwrap_or_default()
    };
    for (i, id) in grids.iter().enumerate() {
        if grids[..i].contains(id) {
            return Err(bad("grids", format!("grid {id} is given twice")));
        }
        if !req.grid_positions.contains_key(id) {
            return Err(bad(
                "grids",
                format!(
                    "grid {id} has no position in {} (give it as --grid-xyz {id}=x,y,z, or the BDF with its GRID card)",
                    req.positions_source
                ),
            ));
        }
    }
    let mut shapes: Vec<Vec<[f64; 6]>> = Vec::new();
    for e in kept {
        let mut row = Vec::new();
        if !grids.is_empty() {
            let v = req.modes.eigenvector(e.mode).ok_or_else(|| {
                located(
                    src,
                    e.line,
                    "",
                    format!(
                        "mode {} has no eigenvector (`R E A L   E I G E N V E C T O R   N O . {}`), which its points' shapes need (DISP(PRINT) output of the grids)",
                        e.mode, e.mode
                    ),
                )
            })?;
            for id in &grids {
                let g = v.grids.iter().find(|g| g.id == *id).ok_or_else(|| {
                    located(
                        src,
                        v.line,
                        "",
                        format!("eigenvector {} has no grid {id}", e.mode),
                    )
                })?;
                row.push(g.values);
            }
        }
        shapes.push(row);
    }

    // Aerodynamics.
    let gaf = match &req.op4 {
        None => {
            if !req.mkaero.is_empty() {
                return Err(bad("mkaero", "given without an OP4 file of QHH".into()));
            }
            None
        }
        Some(op4) => Some(read_qhh(req, op4, all.len(), rigid)?),
    };
    let refc = match (&gaf, req.refc) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(bad(
                "refc",
                "required with an OP4 file of QHH (REFC of the AERO card: flexair's reference semichord is REFC / 2)".into(),
            ));
        }
        (Some(_), Some(c)) if !(c.is_finite() && c > 0.0) => {
            return Err(bad("refc", format!("{c} is not a positive length (m)")));
        }
        (Some(_), Some(c)) => Some(c),
    };

    // Write.
    let mode_name = |m: u64| format!("mode_{m}");
    let op4_display = req
        .op4
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    let mut o = String::new();
    let w = &mut o;
    let _ = writeln!(
        w,
        "# Written by flexair's Nastran import (`flexair import nastran`, `flexair.nastran.from_nastran`)"
    );
    let _ = writeln!(
        w,
        "# from {src}{}; docs/nastran.md describes the mapping.",
        if req.op4.is_some() {
            format!(" and {op4_display}")
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        w,
        "# Modes: the real eigenvalue table; frequency_hz = sqrt(EIGENVALUE) / (2 pi), generalized_mass_kg = GENERALIZED MASS"
    );
    let _ = writeln!(
        w,
        "# (GENERALIZED STIFFNESS = EIGENVALUE x GENERALIZED MASS checked); damping_ratio and symmetry are not in the results:"
    );
    let _ = writeln!(
        w,
        "# set to {} and \"{}\" for every mode by the import options.",
        num(req.damping),
        req.symmetry
    );
    let _ = writeln!(
        w,
        "# Clamped model: {rigid} leading rigid-body mode(s) dropped (with their QHH rows and columns); a free-flying"
    );
    let _ = writeln!(
        w,
        "# flexair aircraft needs mass properties, a rigid-body aerodynamic build-up and a flight state the results lack."
    );
    if !grids.is_empty() {
        let _ = writeln!(
            w,
            "# Points grid_ID: positions from {}; shapes: the eigenvectors' T1-T3 (translation) and R1-R3 (rotation),",
            req.positions_source
        );
        match req.basic_frame {
            BasicFrame::Structural => {
                let _ = writeln!(
                    w,
                    "# Nastran's basic frame taken as x aft, y right, z up and written in body axes (x, y, z) -> (-x, y, -z)."
                );
            }
            BasicFrame::Body => {
                let _ = writeln!(
                    w,
                    "# Nastran's basic frame taken as body axes (x forward, y right, z down), written unchanged."
                );
            }
        }
        let _ = writeln!(
            w,
            "# The grids' output systems (CD) must be the basic system. Units: the model's, taken as SI (kg, m, s, N)."
        );
    } else {
        let _ = writeln!(
            w,
            "# No points (no grids chosen). Units: the model's, taken as SI (kg, m, s, N)."
        );
    }
    if let (Some(g), Some(c)) = (&gaf, refc) {
        let _ = writeln!(
            w,
            "# GAF: QHH from {op4_display}. Reduced frequency: Nastran's k = omega c / (2V) with REFC c = {} m is flexair's",
            num(c)
        );
        let _ = writeln!(
            w,
            "# k = omega b / V with b = c / 2 = reference_semichord_m: the MKAERO k values are written unchanged."
        );
        match g {
            Gaf::Reference { .. } => {
                let _ = writeln!(
                    w,
                    "# The matrices are referenced from the OP4 file (keep it next to this file)."
                );
            }
            Gaf::Inline(_, why) => {
                let _ = writeln!(w, "# The matrices are written inline: {why}.");
            }
        }
    }
    let _ = writeln!(w, "kind = \"clamped\"\n");
    let _ = writeln!(w, "[metadata]\nname = {}", q(&req.name));
    let _ = writeln!(
        w,
        "description = {}",
        q(if gaf.is_some() {
            "clamped model imported from Nastran (modes and shapes; QHH)"
        } else {
            "clamped model imported from Nastran (modes and shapes; no aerodynamics)"
        })
    );
    let _ = writeln!(
        w,
        "provenance = {}\n",
        q(&format!(
            "Nastran results {src}{}, imported by flexair",
            if req.op4.is_some() {
                format!(" and {op4_display}")
            } else {
                String::new()
            }
        ))
    );
    for id in &grids {
        let p = to_body(req.basic_frame, req.grid_positions[id]);
        let _ = writeln!(w, "[points.grid_{id}]\nposition_m = {}\n", vec3(p));
    }
    for (e, row) in kept.iter().zip(&shapes) {
        let _ = writeln!(w, "[[modes]]\nname = {}", q(&mode_name(e.mode)));
        let f = e.eigenvalue.sqrt() / (2.0 * std::f64::consts::PI);
        if e.line > 0 {
            let _ = writeln!(
                w,
                "frequency_hz = {}   # {src} line {}: CYCLES {:e}",
                num(f),
                e.line,
                e.cycles
            );
        } else {
            let _ = writeln!(w, "frequency_hz = {}   # CYCLES {:e}", num(f), e.cycles);
        }
        let _ = writeln!(w, "damping_ratio = {}", num(req.damping));
        let _ = writeln!(w, "generalized_mass_kg = {}", num(e.generalized_mass));
        let _ = writeln!(w, "symmetry = {}", q(&req.symmetry));
        for (id, v) in grids.iter().zip(row) {
            let t = to_body(req.basic_frame, [v[0], v[1], v[2]]);
            let r = to_body(req.basic_frame, [v[3], v[4], v[5]]);
            let _ = writeln!(
                w,
                "shapes.grid_{id} = {{ translation = {}, rotation = {} }}",
                vec3(t),
                vec3(r)
            );
        }
        let _ = writeln!(w);
    }
    if let (Some(g), Some(c)) = (&gaf, refc) {
        let names: Vec<String> = kept.iter().map(|e| q(&mode_name(e.mode))).collect();
        let _ = writeln!(
            w,
            "[gaf]\nreference_semichord_m = {}   # REFC / 2",
            num(c / 2.0)
        );
        let _ = writeln!(
            w,
            "outputs = [{}]\ninputs = [{}]\n",
            names.join(", "),
            names.join(", ")
        );
        let _ = writeln!(w, "[gaf.unsteady]\nkind = \"roger\"");
        if req.mkaero.iter().any(|(_, k)| k.first() != Some(&0.0)) {
            let _ = writeln!(
                w,
                "fit = {{ exact_at_zero = false }}   # k = 0 is not tabulated (MKAERO)"
            );
        }
        let _ = writeln!(w);
        let mut index = 0usize;
        for (mach, ks) in &req.mkaero {
            let _ = writeln!(w, "[[gaf.unsteady.tabulated]]\nmach = {}", num(*mach));
            let kl: Vec<String> = ks.iter().map(|k| num(*k)).collect();
            let _ = writeln!(w, "k = [{}]", kl.join(", "));
            match g {
                Gaf::Reference {
                    file,
                    name,
                    per_k,
                    nh,
                    first,
                } => {
                    let (nh, first) = (*nh, *first);
                    for part in ["real", "imag"] {
                        let refs: Vec<String> = (index..index + ks.len())
                            .map(|i| {
                                let head = format!("{{ file = {}, name = {}", q(file), q(name));
                                if *per_k && first == 0 {
                                    format!("{head}, index = {i}, part = \"{part}\" }}")
                                } else if *per_k {
                                    format!(
                                        "{head}, index = {i}, part = \"{part}\", rows = [{first}, {nh}], columns = [{first}, {nh}] }}"
                                    )
                                } else {
                                    format!(
                                        "{head}, part = \"{part}\", rows = [{first}, {nh}], columns = [{}, {}] }}",
                                        i * nh + first,
                                        (i + 1) * nh
                                    )
                                }
                            })
                            .collect();
                        let _ = writeln!(w, "{part} = [{}]", refs.join(", "));
                    }
                }
                Gaf::Inline(mats, _) => {
                    let fmt = |m: &Rows| {
                        let rows: Vec<String> = m
                            .iter()
                            .map(|r| {
                                let v: Vec<String> = r.iter().map(|x| num(*x)).collect();
                                format!("[{}]", v.join(", "))
                            })
                            .collect();
                        format!("[{}]", rows.join(", "))
                    };
                    let part = &mats[index..index + ks.len()];
                    let re: Vec<String> = part.iter().map(|(r, _)| fmt(r)).collect();
                    let im: Vec<String> = part.iter().map(|(_, i)| fmt(i)).collect();
                    let _ = writeln!(w, "real = [{}]", re.join(", "));
                    let _ = writeln!(w, "imag = [{}]", im.join(", "));
                }
            }
            index += ks.len();
            let _ = writeln!(w);
        }
    }
    Ok(ImportSummary {
        modes: kept.len(),
        rigid_dropped: rigid,
        points: grids.len(),
        gaf: match gaf {
            None => GafWritten::None,
            Some(Gaf::Reference { .. }) => GafWritten::Referenced,
            Some(Gaf::Inline(_, why)) => GafWritten::Inline(why),
        },
        text: o,
    })
}

/// Read the QHH matrices: one nh x nh matrix per (Mach, k) in MKAERO order, or one
/// nh x (nh n_k) matrix of column blocks (the layout of the AMP module's QHH).
fn read_qhh(req: &NastranImport, op4: &Path, n_all: usize, rigid: usize) -> Result<Gaf, Error> {
    let mk = &req.mkaero;
    if mk.is_empty() {
        return Err(bad(
            "mkaero",
            "required with an OP4 file of QHH (the Mach numbers and reduced frequencies of MKAERO1, in the order of the matrices)".into(),
        ));
    }
    for (m, ks) in mk {
        if ks.is_empty() || ks[0] < 0.0 || ks.windows(2).any(|p| p[1] <= p[0]) {
            return Err(bad(
                "mkaero",
                format!("Mach {m}: the reduced frequencies must be >= 0 and strictly increasing"),
            ));
        }
    }
    let nk: usize = mk.iter().map(|(_, k)| k.len()).sum();
    let bytes = std::fs::read(op4).map_err(io(op4))?;
    let file = op4.display().to_string();
    let all: Vec<Op4Matrix> = read_op4(&file, &bytes)?;
    let name = &req.op4_name;
    let mats: Vec<&Op4Matrix> = all
        .iter()
        .filter(|m| m.name.eq_ignore_ascii_case(name))
        .collect();
    if mats.is_empty() {
        let mut names: Vec<&str> = all.iter().map(|m| m.name.as_str()).collect();
        names.dedup();
        return Err(located(
            &file,
            0,
            "",
            format!(
                "holds no matrix named {name} (it holds: {})",
                if names.is_empty() {
                    "nothing".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    }
    let nh = mats[0].nrows;
    let n_kept = n_all - rigid;
    let first_row = if nh == n_all {
        rigid
    } else if nh == n_kept {
        0
    } else {
        return Err(located(
            &file,
            0,
            name,
            format!(
                "has {nh} rows; expected one per mode of {} ({n_all}) or per elastic mode ({n_kept})",
                req.modes_source
            ),
        ));
    };
    if mats.iter().any(|m| !m.is_complex()) {
        return Err(located(
            &file,
            0,
            name,
            "is real; QHH must be complex (Q(ik))".into(),
        ));
    }
    let per_k = mats.len() == nk && mats.iter().all(|m| m.nrows == nh && m.ncols == nh);
    let blocks = mats.len() == 1 && mats[0].ncols == nh * nk;
    if !per_k && !blocks {
        return Err(located(
            &file,
            0,
            name,
            format!(
                "{} matrices of {}; expected {nk} of {nh} x {nh} (one per MKAERO k) or one of {nh} x {} (column blocks)",
                mats.len(),
                mats.iter()
                    .map(|m| format!("{} x {}", m.nrows, m.ncols))
                    .collect::<Vec<_>>()
                    .join(", "),
                nh * nk
            ),
        ));
    }
    // A reference needs the OP4 file inside the output's folder and no rows to drop.
    let out_dir = req
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let rel = match (std::fs::canonicalize(out_dir), std::fs::canonicalize(op4)) {
        (Ok(d), Ok(f)) => f
            .strip_prefix(&d)
            .ok()
            .map(|r| r.to_string_lossy().replace('\\', "/")),
        _ => None,
    };
    if let Some(file) = rel {
        return Ok(Gaf::Reference {
            file,
            name: mats[0].name.clone(),
            per_k,
            nh,
            first: first_row,
        });
    }
    let why = "the OP4 file is not inside the output file's folder (a reference must stay in it)"
        .to_string();
    let mut out = Vec::with_capacity(nk);
    for i in 0..nk {
        let (m, c0) = if per_k {
            (mats[i], 0)
        } else {
            (mats[0], i * nh)
        };
        let pick = |f: &dyn Fn(usize, usize) -> f64| -> Rows {
            (first_row..nh)
                .map(|r| (first_row..nh).map(|c| f(r, c0 + c)).collect())
                .collect()
        };
        out.push((
            pick(&|r: usize, c: usize| m.re_at(r, c)),
            pick(&|r: usize, c: usize| m.im_at(r, c)),
        ));
    }
    Ok(Gaf::Inline(out, why))
}
