//! A parser for the modal results of a Nastran SOL 103 `.f06` listing: the
//! `R E A L   E I G E N V A L U E S` table and the `R E A L   E I G E N V E C T O R   N O .  n`
//! blocks (SORT1, grid points). Pure text parsing: the caller reads the file.
//!
//! The listing is Fortran line-printer output: column 1 of every line is a carriage-control
//! character (`1` a new page, `0` a blank line before, blank otherwise; a form feed may precede
//! it), which is removed before a line is read. A table may continue over several pages: the
//! page header (title, date, subtitle, `SUBCASE`) and the table's title and column headings
//! repeat, and the rows continue. After a new page, lines are skipped until a table title; the
//! eigenvalue title continues the eigenvalue table, an eigenvector title with the number of the
//! vector being read continues that vector. Without a page break, the first text line that is
//! neither a row nor a column heading ends the table.
//!
//! Rows are read field by field (fields separated by blanks, as Nastran's fixed columns
//! always are): an eigenvalue row is MODE NO., EXTRACTION ORDER (integers) and EIGENVALUE,
//! RADIANS, CYCLES, GENERALIZED MASS, GENERALIZED STIFFNESS (reals, `-1.234567E-02`, `0.0`,
//! or the Fortran form without `E` for three-digit exponents, `1.0-100`); an eigenvector row is
//! POINT ID., TYPE, T1 T2 T3 R1 R2 R3. Rows of type `G` (grid points) are kept; `S` (scalar)
//! and `E` (extra) points are skipped. A malformed row, a mode or a grid given twice, and an
//! eigenvector table whose title has no vector number are errors located at their line
//! (`file:line:1: ...`), all reported together.

use crate::error::{ConfigErrors, Diagnostic, Error};

/// One row of the real eigenvalue table.
#[derive(Debug, Clone, PartialEq)]
pub struct F06Eigenvalue {
    /// MODE NO.
    pub mode: u64,
    /// EXTRACTION ORDER.
    pub extraction_order: u64,
    /// EIGENVALUE, omega^2 (rad^2/s^2).
    pub eigenvalue: f64,
    /// RADIANS, omega (rad/s).
    pub radians: f64,
    /// CYCLES, f (Hz).
    pub cycles: f64,
    /// GENERALIZED MASS.
    pub generalized_mass: f64,
    /// GENERALIZED STIFFNESS.
    pub generalized_stiffness: f64,
    /// 1-based line of the row.
    pub line: usize,
}

/// One grid point's row of an eigenvector.
#[derive(Debug, Clone, PartialEq)]
pub struct F06GridValues {
    /// POINT ID.
    pub id: u64,
    /// T1, T2, T3 (translations), R1, R2, R3 (rotations), in the grid's output system.
    pub values: [f64; 6],
    /// 1-based line of the row.
    pub line: usize,
}

/// One `R E A L   E I G E N V E C T O R   N O .` block (all its pages).
#[derive(Debug, Clone, PartialEq)]
pub struct F06Eigenvector {
    /// The vector number of the title (the mode number).
    pub mode: u64,
    /// The `EIGENVALUE =` before the title, if given.
    pub eigenvalue: Option<f64>,
    /// The grid points in the order of the listing.
    pub grids: Vec<F06GridValues>,
    /// 1-based line of the (first) title.
    pub line: usize,
}

/// The modal results of an F06 listing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct F06Modes {
    /// The eigenvalue table, in listing order.
    pub eigenvalues: Vec<F06Eigenvalue>,
    /// The eigenvectors, in listing order.
    pub eigenvectors: Vec<F06Eigenvector>,
}

impl F06Modes {
    /// The eigenvector of a mode number.
    pub fn eigenvector(&self, mode: u64) -> Option<&F06Eigenvector> {
        self.eigenvectors.iter().find(|v| v.mode == mode)
    }
}

const EIGENVALUE_TITLE: &str = "R E A L   E I G E N V A L U E S";
const EIGENVECTOR_TITLE: &str = "R E A L   E I G E N V E C T O R   N O .";

#[derive(Clone, Copy, PartialEq)]
enum State {
    Outside,
    Eigenvalues,
    /// Index into `eigenvectors`.
    Eigenvector(usize),
}

/// A Fortran real: Rust's syntax, or a mantissa followed by a signed exponent without `E`/`D`.
fn real(tok: &str) -> Option<f64> {
    let t = tok.replace(['D', 'd'], "E");
    if let Ok(v) = t.parse::<f64>() {
        return v.is_finite().then_some(v);
    }
    let b = t.as_bytes();
    let pos = (1..b.len()).rev().find(|&i| {
        (b[i] == b'+' || b[i] == b'-') && (b[i - 1].is_ascii_digit() || b[i - 1] == b'.')
    })?;
    let (m, e) = t.split_at(pos);
    format!("{m}E{e}")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

/// Remove a leading form feed and the carriage-control column; whether the line starts a page.
fn content(raw: &str) -> (&str, bool) {
    let mut s = raw.trim_end_matches('\r');
    let mut page = false;
    while let Some(r) = s.strip_prefix('\u{c}') {
        s = r;
        page = true;
    }
    match s.chars().next() {
        Some('1') => (&s[1..], true),
        Some(c @ (' ' | '0' | '+' | '-')) => (&s[c.len_utf8()..], page),
        _ => (s, page),
    }
}

fn is_heading(s: &str) -> bool {
    let t = s.trim_start();
    t.starts_with("MODE")
        || t.starts_with("NO.")
        || t.starts_with("POINT ID")
        || t.starts_with("EIGENVALUE =")
        || t.starts_with("CYCLES =")
}

/// Parse the eigenvalue table and the eigenvectors of an F06 text; `file` names it in errors.
pub fn parse_f06(file: &str, text: &str) -> Result<F06Modes, Error> {
    let mut out = F06Modes::default();
    let mut errors: Vec<Diagnostic> = Vec::new();
    let err = |line: usize, message: String| Diagnostic {
        file: file.to_string(),
        line,
        column: 1,
        path: String::new(),
        message,
    };
    let mut state = State::Outside;
    // After a page break: skip until a table title.
    let mut paused = false;
    let mut pending_eigenvalue: Option<f64> = None;

    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        let (s, page) = content(raw);
        if page {
            paused = true;
        }
        if s.contains(EIGENVALUE_TITLE) {
            // A second table (another subcase) is refused by its repeated mode numbers.
            state = State::Eigenvalues;
            paused = false;
            continue;
        }
        if let Some(pos) = s.find(EIGENVECTOR_TITLE) {
            let rest = &s[pos + EIGENVECTOR_TITLE.len()..];
            let Some(mode) = rest
                .split_whitespace()
                .next()
                .and_then(|t| t.parse::<u64>().ok())
            else {
                errors.push(err(
                    line_no,
                    format!("expected the eigenvector number after `{EIGENVECTOR_TITLE}`"),
                ));
                state = State::Outside;
                paused = false;
                continue;
            };
            let continues = matches!(state, State::Eigenvector(i) if paused && out.eigenvectors[i].mode == mode);
            if !continues {
                if let Some(prev) = out.eigenvector(mode) {
                    errors.push(err(
                        line_no,
                        format!(
                            "eigenvector {mode} is listed twice (first at line {}); several subcases are not supported",
                            prev.line
                        ),
                    ));
                    state = State::Outside;
                    paused = false;
                    continue;
                }
                out.eigenvectors.push(F06Eigenvector {
                    mode,
                    eigenvalue: pending_eigenvalue,
                    grids: Vec::new(),
                    line: line_no,
                });
                state = State::Eigenvector(out.eigenvectors.len() - 1);
            }
            pending_eigenvalue = None;
            paused = false;
            continue;
        }
        if let Some(pos) = s.find("EIGENVALUE =") {
            pending_eigenvalue = s[pos + "EIGENVALUE =".len()..]
                .split_whitespace()
                .next()
                .and_then(real);
        }
        if paused || state == State::Outside {
            continue;
        }
        let toks: Vec<&str> = s.split_whitespace().collect();
        if toks.is_empty() || is_heading(s) {
            continue;
        }
        let Ok(first) = toks[0].parse::<u64>() else {
            // A text line that is no heading: the table has ended.
            state = State::Outside;
            continue;
        };
        match state {
            State::Eigenvalues => {
                if toks.len() != 7 {
                    errors.push(err(
                        line_no,
                        format!(
                            "eigenvalue row of mode {first}: expected 7 fields (MODE NO., EXTRACTION ORDER, EIGENVALUE, RADIANS, CYCLES, GENERALIZED MASS, GENERALIZED STIFFNESS), found {}",
                            toks.len()
                        ),
                    ));
                    continue;
                }
                let Ok(order) = toks[1].parse::<u64>() else {
                    errors.push(err(
                        line_no,
                        format!("eigenvalue row of mode {first}: EXTRACTION ORDER `{}` is not an integer", toks[1]),
                    ));
                    continue;
                };
                let names = [
                    "EIGENVALUE",
                    "RADIANS",
                    "CYCLES",
                    "GENERALIZED MASS",
                    "GENERALIZED STIFFNESS",
                ];
                let mut v = [0.0; 5];
                let mut ok = true;
                for (k, name) in names.iter().enumerate() {
                    match real(toks[2 + k]) {
                        Some(x) => v[k] = x,
                        None => {
                            errors.push(err(
                                line_no,
                                format!("eigenvalue row of mode {first}: {name} `{}` is not a finite number", toks[2 + k]),
                            ));
                            ok = false;
                        }
                    }
                }
                if !ok {
                    continue;
                }
                if let Some(prev) = out.eigenvalues.iter().find(|e| e.mode == first) {
                    errors.push(err(
                        line_no,
                        format!(
                            "mode {first} is listed twice in the eigenvalue table (first at line {}); several subcases are not supported",
                            prev.line
                        ),
                    ));
                    continue;
                }
                out.eigenvalues.push(F06Eigenvalue {
                    mode: first,
                    extraction_order: order,
                    eigenvalue: v[0],
                    radians: v[1],
                    cycles: v[2],
                    generalized_mass: v[3],
                    generalized_stiffness: v[4],
                    line: line_no,
                });
            }
            State::Eigenvector(i) => {
                let mode = out.eigenvectors[i].mode;
                match toks.get(1).copied() {
                    Some("G") => {}
                    Some("S" | "E") => continue,
                    other => {
                        errors.push(err(
                            line_no,
                            format!(
                                "eigenvector {mode}, point {first}: expected TYPE `G`, `S` or `E`, found `{}`",
                                other.unwrap_or("")
                            ),
                        ));
                        continue;
                    }
                }
                if toks.len() != 8 {
                    errors.push(err(
                        line_no,
                        format!(
                            "eigenvector {mode}, grid {first}: expected 8 fields (POINT ID., TYPE, T1, T2, T3, R1, R2, R3), found {}",
                            toks.len()
                        ),
                    ));
                    continue;
                }
                let names = ["T1", "T2", "T3", "R1", "R2", "R3"];
                let mut v = [0.0; 6];
                let mut ok = true;
                for (k, name) in names.iter().enumerate() {
                    match real(toks[2 + k]) {
                        Some(x) => v[k] = x,
                        None => {
                            errors.push(err(
                                line_no,
                                format!("eigenvector {mode}, grid {first}: {name} `{}` is not a finite number", toks[2 + k]),
                            ));
                            ok = false;
                        }
                    }
                }
                if !ok {
                    continue;
                }
                let vec = &mut out.eigenvectors[i];
                if let Some(prev) = vec.grids.iter().find(|g| g.id == first) {
                    errors.push(err(
                        line_no,
                        format!(
                            "eigenvector {mode}: grid {first} is listed twice (first at line {})",
                            prev.line
                        ),
                    ));
                    continue;
                }
                vec.grids.push(F06GridValues {
                    id: first,
                    values: v,
                    line: line_no,
                });
            }
            State::Outside => {}
        }
    }
    if out.eigenvalues.is_empty() && errors.is_empty() {
        errors.push(err(
            0,
            format!("no `{EIGENVALUE_TITLE}` table found (a SOL 103 listing with real eigenvalues is expected)"),
        ));
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(Error::Config(ConfigErrors {
            file: file.to_string(),
            diagnostics: errors,
        }))
    }
}
