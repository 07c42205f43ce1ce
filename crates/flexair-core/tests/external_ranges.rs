//! `rows = [start, end]` and `columns = [start, end]` of an external matrix reference (0-based,
//! end excluded): a sub-matrix of a CSV file and the column blocks of an OP4 matrix (the layout
//! of Nastran's QHH, which `flexair import nastran` references this way) give the numbers cut
//! here by hand; bad ranges are located errors at the referencing line.

use flexair_core::load_aircraft;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-ranges-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const HEAD: &str = r#"kind = "clamped"

[metadata]
name = "ranges"
provenance = "crates/flexair-core/tests/external_ranges.rs"

[[modes]]
name = "a"
frequency_hz = 2.0
damping_ratio = 0.0
generalized_mass_kg = 1.0
symmetry = "symmetric"

[[modes]]
name = "b"
frequency_hz = 3.0
damping_ratio = 0.0
generalized_mass_kg = 1.0
symmetry = "symmetric"

[gaf]
reference_semichord_m = 1.0
outputs = ["a", "b"]
inputs = ["a", "b"]
"#;

/// Number of column blocks (reduced frequencies) of the OP4 matrix.
const NK: usize = 4;

/// Entry (i, j) of the 3 x 4 CSV matrix.
fn big(i: usize, j: usize) -> f64 {
    10.0 * i as f64 + j as f64 + 0.5
}

/// Q(ik) of block `b` (k index) of the 2 x (2 NK) complex OP4 matrix: (re, im) at (i, j).
fn qhh(b: usize, i: usize, j: usize) -> (f64, f64) {
    (
        1.0 + i as f64 - 0.5 * j as f64 + 0.25 * b as f64,
        0.1 * b as f64 * (1.0 + i as f64 + 2.0 * j as f64),
    )
}

/// ASCII OP4, one dense complex double matrix.
fn op4(name: &str, rows: usize, cols: usize, f: impl Fn(usize, usize) -> (f64, f64)) -> String {
    let mut s = format!("{cols:8}{rows:8}{:8}{:8}{name:<8}1P,3E23.16\n", 2, 4);
    for j in 0..cols {
        let vals: Vec<f64> = (0..rows)
            .flat_map(|i| {
                let (r, m) = f(i, j);
                [r, m]
            })
            .collect();
        s += &format!("{:8}{:8}{:8}\n", j + 1, 1, vals.len());
        for c in vals.chunks(3) {
            for v in c {
                s += &format!("{:>23}", format!("{v:.16E}"));
            }
            s += "\n";
        }
    }
    s += &format!(
        "{:8}{:8}{:8}\n{:>23}\n",
        cols + 1,
        1,
        1,
        "1.0000000000000000E+00"
    );
    s
}

fn setup(name: &str, a0: &str) -> PathBuf {
    let d = dir(name);
    let csv: String = (0..3)
        .map(|i| {
            (0..4)
                .map(|j| format!("{:?}", big(i, j)))
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect();
    std::fs::write(d.join("big.csv"), csv).unwrap();
    std::fs::write(
        d.join("q.op4"),
        op4("QHH", 2, 2 * NK, |i, j| qhh(j / 2, i, j % 2)),
    )
    .unwrap();
    let qs = format!("{HEAD}\n[gaf.quasi_steady]\na0 = {a0}\n");
    std::fs::write(d.join("ac.toml"), qs).unwrap();
    let refs = |part: &str| -> String {
        (0..NK)
            .map(|b| {
                format!(
                    "{{ file = \"q.op4\", name = \"QHH\", part = \"{part}\", columns = [{}, {}] }}",
                    2 * b,
                    2 * b + 2
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let tab = format!(
        "{HEAD}\n[gaf.unsteady]\nkind = \"roger\"\nfit = {{ lags = 1 }}\n\n[[gaf.unsteady.tabulated]]\nmach = 0.0\nk = [0.0, 0.25, 0.5, 1.0]\nreal = [{}]\nimag = [{}]\n",
        refs("real"),
        refs("imag")
    );
    std::fs::write(d.join("tab.toml"), tab).unwrap();
    d.join("ac.toml")
}

#[test]
fn ranges_cut_the_referenced_matrices() {
    let p = setup(
        "ok",
        r#"{ file = "big.csv", rows = [1, 3], columns = [2, 4] }"#,
    );
    let a = load_aircraft(&p).unwrap();
    let g = a.source.spec.gaf.as_ref().unwrap();
    let a0 = &g.quasi_steady.as_ref().unwrap().a0;
    let want: Vec<Vec<f64>> = (1..3)
        .map(|i| (2..4).map(|j| big(i, j)).collect())
        .collect();
    assert_eq!(*a0, want);
    let a = load_aircraft(&p.with_file_name("tab.toml")).unwrap();
    let g = a.source.spec.gaf.as_ref().unwrap();
    let t = &g.unsteady.as_ref().unwrap().tabulated[0];
    for b in 0..NK {
        let re: Vec<Vec<f64>> = (0..2)
            .map(|i| (0..2).map(|j| qhh(b, i, j).0).collect())
            .collect();
        let im: Vec<Vec<f64>> = (0..2)
            .map(|i| (0..2).map(|j| qhh(b, i, j).1).collect())
            .collect();
        assert_eq!(t.real[b], re, "block {b}");
        assert_eq!(t.imag[b], im, "block {b}");
    }
}

fn error_of(p: &Path) -> String {
    match load_aircraft(p) {
        Ok(_) => panic!("{}: expected an error", p.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_ranges_are_located_errors() {
    // The line of `a0 = ...`.
    let line = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .position(|l| l.starts_with("a0 = "))
            .unwrap()
            + 1
    };
    for (name, a0, want) in [
        (
            "rows_out",
            r#"{ file = "big.csv", rows = [1, 4], columns = [2, 4] }"#,
            "`rows = [1, 4]` but the matrix has 3 rows",
        ),
        (
            "cols_out",
            r#"{ file = "big.csv", rows = [0, 2], columns = [3, 5] }"#,
            "`columns = [3, 5]` but the matrix has 4 columns",
        ),
        (
            "empty",
            r#"{ file = "big.csv", rows = [2, 2], columns = [0, 2] }"#,
            "`rows` of an external matrix must be [start, end]",
        ),
        (
            "not_pair",
            r#"{ file = "big.csv", rows = 1, columns = [0, 2] }"#,
            "`rows` of an external matrix must be [start, end]",
        ),
        (
            "size",
            r#"{ file = "big.csv", rows = [0, 3], columns = [0, 2] }"#,
            "expected 2 rows",
        ),
    ] {
        let p = setup(name, a0);
        let e = error_of(&p);
        let at = format!("ac.toml:{}:", line(&p));
        assert!(
            e.contains(&at) && e.contains(want),
            "{name}: `{at}` and `{want}` not in: {e}"
        );
        assert!(e.contains("gaf.quasi_steady.a0"), "{name}: {e}");
    }
}
