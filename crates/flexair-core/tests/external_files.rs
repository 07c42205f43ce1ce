//! External matrix files (issue 15, item 3): matrices of the aircraft file given as
//! `{ file = ... }` references to OP4, NPY and CSV files, written here at test time by writers
//! of this file (an NPY writer from the format description, CSV text, ASCII OP4 text).
//!
//! - The same model written inline and through references (TOML and YAML, every file kind,
//!   every NPY variant) gives the same spec, number for number, and so the same flutter
//!   eigenvalues.
//! - Bad input: a missing file, a name not in the OP4 file, a matrix of the wrong size, complex
//!   data where a real matrix is needed, a `..` escape, an absolute path, a symbolic link out,
//!   the size bounds: each a located error at the referencing line naming the file; the allow
//!   option lets the escapes through.
//! - Logs: small files are attached, large ones recorded by SHA-256 in the metadata.

use flexair_core::flutter::{self, FlutterOptions, SweepParameter};
use flexair_core::log::{LogInfo, McapLogger};
use flexair_core::spec::external::ExternalOptions;
use flexair_core::spec::load::Format;
use flexair_core::{LoadedAircraft, load_aircraft, load_aircraft_opts, load_aircraft_str};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

type Mat = Vec<Vec<f64>>;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-external-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The typical section's GAF (tests/fixtures/typical_section_clamped.toml) and a full,
/// coupled structure over its two modes.
struct Data {
    m: Mat,
    k: Mat,
    c: Mat,
    kk: Vec<f64>,
    real: Vec<Mat>,
    imag: Vec<Mat>,
    a0: Mat,
    a1: Mat,
    a2: Mat,
    roots: Vec<f64>,
    lags: Vec<Mat>,
}

fn data() -> Data {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/typical_section_clamped.toml");
    let a = load_aircraft(&p).unwrap();
    let s = &a.source.spec;
    let u = s.gaf.as_ref().unwrap().unsteady.as_ref().unwrap();
    let (t, m) = (&u.tabulated[0], &u.models[0]);
    let mass: Vec<f64> = s
        .modes
        .iter()
        .map(|m| m.generalized_mass_kg.unwrap())
        .collect();
    let w: Vec<f64> = s
        .modes
        .iter()
        .map(|m| 2.0 * PI * m.frequency_hz.unwrap())
        .collect();
    let cm = 0.05 * (mass[0] * mass[1]).sqrt();
    let ck = 0.03 * (mass[0] * w[0] * w[0] * mass[1] * w[1] * w[1]).sqrt();
    Data {
        m: vec![vec![mass[0], cm], vec![cm, mass[1]]],
        k: vec![
            vec![mass[0] * w[0] * w[0], ck],
            vec![ck, mass[1] * w[1] * w[1]],
        ],
        c: vec![vec![2.0, 0.5], vec![0.5, 1.0]],
        kk: t.k.clone(),
        real: t.real.clone(),
        imag: t.imag.clone(),
        a0: m.a0.clone(),
        a1: m.a1.clone().unwrap(),
        a2: m.a2.clone().unwrap(),
        roots: m.lag_roots.clone().unwrap(),
        lags: m.lag_matrices.clone().unwrap(),
    }
}

/// A field's text: numbers inline, or a reference.
fn inline_mat(m: &Mat) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| {
            let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}
fn inline_list(l: &[Mat]) -> String {
    let v: Vec<String> = l.iter().map(inline_mat).collect();
    format!("[{}]", v.join(", "))
}
fn inline_vec(v: &[f64]) -> String {
    let v: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", v.join(", "))
}

/// A reference `{ file = ..., key = value }` in `format` (values: strings quoted by the caller
/// when they are strings).
fn reference(format: Format, keys: &[(&str, &str)]) -> String {
    let sep = if format == Format::Toml { " = " } else { ": " };
    let v: Vec<String> = keys.iter().map(|(k, v)| format!("{k}{sep}{v}")).collect();
    format!("{{ {} }}", v.join(", "))
}

/// The fields of one aircraft file.
#[derive(Clone)]
struct Fields {
    m: String,
    k: String,
    c: String,
    kk: String,
    real: String,
    imag: String,
    a0: String,
    a1: String,
    a2: String,
    roots: String,
    lags: String,
}

impl Fields {
    fn inline(d: &Data) -> Self {
        Self {
            m: inline_mat(&d.m),
            k: inline_mat(&d.k),
            c: inline_mat(&d.c),
            kk: inline_vec(&d.kk),
            real: inline_list(&d.real),
            imag: inline_list(&d.imag),
            a0: inline_mat(&d.a0),
            a1: inline_mat(&d.a1),
            a2: inline_mat(&d.a2),
            roots: inline_vec(&d.roots),
            lags: inline_list(&d.lags),
        }
    }
    fn text(&self, format: Format) -> String {
        let f = self;
        match format {
            Format::Toml => format!(
                r#"kind = "clamped"

[metadata]
name = "typical_section"
provenance = "crates/flexair-core/tests/external_files.rs"

[[modes]]
name = "plunge"
symmetry = "symmetric"

[[modes]]
name = "pitch"
symmetry = "symmetric"

[structure]
generalized_mass_kg = {}
generalized_stiffness_n_per_m = {}
generalized_damping_n_s_per_m = {}

[gaf]
reference_semichord_m = 1.0
outputs = ["plunge", "pitch"]
inputs = ["plunge", "pitch"]

[gaf.unsteady]
kind = "roger"

[[gaf.unsteady.tabulated]]
mach = 0.3
k = {}
real = {}
imag = {}

[[gaf.unsteady.models]]
mach = 0.3
a0 = {}
a1 = {}
a2 = {}
lag_roots = {}
lag_matrices = {}
"#,
                f.m, f.k, f.c, f.kk, f.real, f.imag, f.a0, f.a1, f.a2, f.roots, f.lags
            ),
            Format::Yaml => format!(
                r#"kind: clamped
metadata:
  name: typical_section
  provenance: crates/flexair-core/tests/external_files.rs
modes:
  - {{ name: plunge, symmetry: symmetric }}
  - {{ name: pitch, symmetry: symmetric }}
structure:
  generalized_mass_kg: {}
  generalized_stiffness_n_per_m: {}
  generalized_damping_n_s_per_m: {}
gaf:
  reference_semichord_m: 1.0
  outputs: [plunge, pitch]
  inputs: [plunge, pitch]
  unsteady:
    kind: roger
    tabulated:
      - mach: 0.3
        k: {}
        real: {}
        imag: {}
    models:
      - mach: 0.3
        a0: {}
        a1: {}
        a2: {}
        lag_roots: {}
        lag_matrices: {}
"#,
                f.m, f.k, f.c, f.kk, f.real, f.imag, f.a0, f.a1, f.a2, f.roots, f.lags
            ),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Independent writers.

/// An NPY file (numpy.lib.format): `shape`, row-major values `re` (and `im` for complex
/// types), type `descr` (`<f8`, `>f4`, `<c16`, ...), C or Fortran order, format `version`.
fn npy(
    shape: &[usize],
    re: &[f64],
    im: Option<&[f64]>,
    descr: &str,
    fortran: bool,
    version: u8,
) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let tuple = if shape.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {tuple}, }}",
        if fortran { "True" } else { "False" }
    );
    let pre = if version == 1 { 10 } else { 12 };
    while (pre + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY".to_vec();
    out.push(version);
    out.push(0);
    if version == 1 {
        out.extend((header.len() as u16).to_le_bytes());
    } else {
        out.extend((header.len() as u32).to_le_bytes());
    }
    out.extend(header.as_bytes());
    // The order the values are stored in: row-major indices, or the first index fastest.
    let n: usize = shape.iter().product();
    let mut order: Vec<usize> = (0..n).collect();
    if fortran {
        order = (0..n)
            .map(|f| {
                // Fortran linear index f -> multi-index -> row-major index.
                let mut rest = f;
                let mut idx = vec![0; shape.len()];
                for (d, &len) in shape.iter().enumerate() {
                    idx[d] = rest % len;
                    rest /= len;
                }
                idx.iter()
                    .zip(shape)
                    .fold(0, |acc, (&i, &len)| acc * len + i)
            })
            .collect();
    }
    let big = descr.starts_with('>');
    let ty = &descr[1..];
    let put = |out: &mut Vec<u8>, x: f64, single: bool| {
        if single {
            let v = x as f32;
            out.extend(if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            });
        } else {
            out.extend(if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            });
        }
    };
    for i in order {
        match ty {
            "f8" => put(&mut out, re[i], false),
            "f4" => put(&mut out, re[i], true),
            "c16" => {
                put(&mut out, re[i], false);
                put(&mut out, im.map_or(0.0, |v| v[i]), false);
            }
            "c8" => {
                put(&mut out, re[i], true);
                put(&mut out, im.map_or(0.0, |v| v[i]), true);
            }
            _ => panic!("{descr}"),
        }
    }
    out
}

fn flat(l: &[Mat]) -> Vec<f64> {
    l.iter().flat_map(|m| m.iter().flatten().copied()).collect()
}

fn npy_mat(m: &Mat, descr: &str, fortran: bool, version: u8) -> Vec<u8> {
    npy(
        &[m.len(), m[0].len()],
        &flat(std::slice::from_ref(m)),
        None,
        descr,
        fortran,
        version,
    )
}

fn csv(m: &Mat, header: bool) -> String {
    let mut s = if header {
        "# a matrix\n".to_string()
    } else {
        String::new()
    };
    for r in m {
        let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
        s += &v.join(", ");
        s += "\n";
    }
    s
}

/// ASCII OP4 (dense, double precision, format 1P,3E23.16): (name, real parts, imaginary parts).
fn op4(ms: &[(&str, &Mat, Option<&Mat>)]) -> String {
    let mut s = String::new();
    let lines = |r: &[f64]| -> String {
        r.chunks(3)
            .map(|c| {
                c.iter()
                    .map(|v| format!("{:>23}", format!("{v:.16E}")))
                    .collect::<String>()
                    + "\n"
            })
            .collect()
    };
    for (name, re, im) in ms {
        let (rows, cols) = (re.len(), re[0].len());
        let ntype = if im.is_some() { 4 } else { 2 };
        s += &format!("{cols:8}{rows:8}{:8}{ntype:8}{name:<8}1P,3E23.16\n", 2);
        for j in 0..cols {
            let vals: Vec<f64> = (0..rows)
                .flat_map(|i| match im {
                    Some(im) => vec![re[i][j], im[i][j]],
                    None => vec![re[i][j]],
                })
                .collect();
            s += &format!("{:8}{:8}{:8}\n", j + 1, 1, 2 * vals.len());
            s += &lines(&vals);
        }
        s += &format!("{:8}{:8}{:8}\n", cols + 1, 1, 1);
        s += &lines(&[1.0]);
    }
    s
}

fn scaled(m: &Mat, f: f64) -> Mat {
    m.iter()
        .map(|r| r.iter().map(|x| x * f + 1.0).collect())
        .collect()
}

/// Write every file the references of [`ref_fields`] use into `d`.
fn write_files(d: &Path, x: &Data) {
    std::fs::create_dir_all(d.join("data")).unwrap();
    std::fs::write(d.join("m.npy"), npy_mat(&x.m, "<f8", false, 1)).unwrap();
    std::fs::write(d.join("k.csv"), csv(&x.k, true)).unwrap();
    std::fs::write(d.join("data/c.npy"), npy_mat(&x.c, ">f8", true, 2)).unwrap();
    let junk = scaled(&x.a0, 3.0);
    let mut ms: Vec<(&str, &Mat, Option<&Mat>)> = x.real.iter().map(|m| ("QR", m, None)).collect();
    ms.push(("A0", &x.a0, None));
    ms.push(("LAG", &junk, None));
    ms.push(("LAG", &x.lags[2], None));
    ms.push(("QC", &junk, Some(&x.lags[3])));
    std::fs::write(d.join("qhh.op4"), op4(&ms)).unwrap();
    let n = x.real.len();
    std::fs::write(
        d.join("qhh.npy"),
        npy(
            &[n, 2, 2],
            &flat(&x.real),
            Some(&flat(&x.imag)),
            "<c16",
            false,
            3,
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("a.npy"),
        npy(
            &[2, 2, 2],
            &flat(&[x.a1.clone(), x.a2.clone()]),
            None,
            "<f8",
            true,
            1,
        ),
    )
    .unwrap();
    std::fs::write(d.join("l0.csv"), csv(&x.lags[0], false)).unwrap();
    std::fs::write(d.join("lag1.npy"), npy_mat(&x.lags[1], "<f8", true, 1)).unwrap();
}

/// The fields as references to the files of [`write_files`].
fn ref_fields(x: &Data, f: Format) -> Fields {
    let q = |s: &str| format!("\"{s}\"");
    let r = |keys: &[(&str, &str)]| reference(f, keys);
    let mut out = Fields::inline(x);
    out.m = r(&[("file", &q("m.npy"))]);
    out.k = r(&[("file", &q("k.csv"))]);
    out.c = r(&[("file", &q("data/c.npy"))]);
    out.real = r(&[("file", &q("qhh.op4")), ("name", &q("QR"))]);
    out.imag = r(&[("file", &q("qhh.npy")), ("part", &q("imag"))]);
    out.a0 = r(&[("file", &q("qhh.op4")), ("name", &q("A0"))]);
    out.a1 = r(&[("file", &q("a.npy")), ("index", "0")]);
    out.a2 = r(&[("file", &q("a.npy")), ("index", "1")]);
    out.lags = format!(
        "[{}, {}, {}, {}]",
        r(&[("file", &q("l0.csv"))]),
        r(&[("file", &q("lag1.npy"))]),
        r(&[("file", &q("qhh.op4")), ("name", &q("LAG")), ("index", "1")]),
        r(&[
            ("file", &q("qhh.op4")),
            ("name", &q("QC")),
            ("part", &q("imag"))
        ]),
    );
    out
}

fn write_aircraft(d: &Path, name: &str, f: &Fields, format: Format) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, f.text(format)).unwrap();
    p
}

fn sweep(a: &LoadedAircraft) -> flutter::FlutterResult {
    let speeds: Vec<f64> = (0..30).map(|i| 60.0 + 4.0 * i as f64).collect();
    flutter::sweep(
        a,
        &SweepParameter::Airspeed,
        &speeds,
        &FlutterOptions::at_altitude(0.0),
    )
    .unwrap()
}

#[test]
fn references_give_the_inline_model_exactly() {
    let d = dir("same");
    let x = data();
    write_files(&d, &x);
    let inline = load_aircraft(&write_aircraft(
        &d,
        "inline.toml",
        &Fields::inline(&x),
        Format::Toml,
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(inline.source.external.is_empty());
    for format in [Format::Toml, Format::Yaml] {
        let name = if format == Format::Toml {
            "refs.toml"
        } else {
            "refs.yaml"
        };
        let p = write_aircraft(&d, name, &ref_fields(&x, format), format);
        let refs = load_aircraft(&p).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(refs.source.spec, inline.source.spec, "{name}");
        // Every file is recorded once, with the fields it gave.
        let ext = &refs.source.external;
        let names: Vec<&str> = ext.files.iter().map(|f| f.reference.as_str()).collect();
        assert_eq!(
            names,
            [
                "m.npy",
                "k.csv",
                "data/c.npy",
                "qhh.op4",
                "qhh.npy",
                "a.npy",
                "l0.csv",
                "lag1.npy"
            ]
        );
        let op4 = &ext.files[3];
        assert_eq!(
            op4.fields,
            [
                "gaf.unsteady.tabulated[0].real",
                "gaf.unsteady.models[0].a0",
                "gaf.unsteady.models[0].lag_matrices[2]",
                "gaf.unsteady.models[0].lag_matrices[3]"
            ]
        );
        assert_eq!(
            op4.size,
            std::fs::metadata(d.join("qhh.op4")).unwrap().len()
        );
        assert!(
            ext.files
                .iter()
                .all(|f| f.data.is_some() && f.sha256.len() == 64)
        );
        // The named parameters see the numbers (a rebuilt spec needs no file).
        let params = refs.params();
        let p = params
            .iter()
            .find(|p| p.path.starts_with("structure.generalized_mass_kg"))
            .unwrap_or_else(|| {
                panic!(
                    "{:?}",
                    params.iter().map(|p| &p.path).take(20).collect::<Vec<_>>()
                )
            });
        assert_eq!(p.value, x.m[0][0]);
        let changed = refs
            .with_params(&[(p.path.clone(), 80.0)])
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            changed
                .source
                .spec
                .structure
                .as_ref()
                .unwrap()
                .generalized_mass_kg[0][0],
            80.0
        );
        // Positions without the files (a spec rebuilt elsewhere): the reference's line.
        let text = std::fs::read_to_string(d.join(name)).unwrap();
        let loc = flexair_core::spec::load::locator_of(name, &text, format).unwrap();
        assert_eq!(
            loc.locate("structure.generalized_mass_kg[1][0]").0,
            line_of(&text, "generalized_mass_kg")
        );
        // The same model: the same flutter eigenvalues, number for number.
        let (ra, rb) = (sweep(&inline), sweep(&refs));
        for (ma, mb) in ra.modes.iter().zip(&rb.modes) {
            assert_eq!(ma.values, mb.values);
        }
        assert_eq!(
            ra.flutter().map(|f| f.airspeed),
            rb.flutter().map(|f| f.airspeed)
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_npy_variant_reads_the_same_numbers() {
    let d = dir("npy");
    let x = data();
    let n = x.lags.len();
    for descr in ["<f8", ">f8", "<f4", ">f4", "<c16", ">c16", "<c8", ">c8"] {
        for fortran in [false, true] {
            for version in [1u8, 2, 3] {
                let single = descr.ends_with("f4") || descr.ends_with("c8");
                let round = |l: &[Mat]| -> Vec<Mat> {
                    l.iter()
                        .map(|m| {
                            m.iter()
                                .map(|r| {
                                    r.iter()
                                        .map(|&v| if single { v as f32 as f64 } else { v })
                                        .collect()
                                })
                                .collect()
                        })
                        .collect()
                };
                let lags = round(&x.lags);
                let im: Vec<f64> = flat(&x.lags).iter().map(|v| -v).collect();
                std::fs::write(
                    d.join("lags.npy"),
                    npy(
                        &[n, 2, 2],
                        &flat(&x.lags),
                        Some(&im),
                        descr,
                        fortran,
                        version,
                    ),
                )
                .unwrap();
                let mut want = Fields::inline(&x);
                want.lags = inline_list(&lags);
                let mut got = Fields::inline(&x);
                got.lags = if descr.contains('c') {
                    r#"{ file = "lags.npy", part = "real" }"#.into()
                } else {
                    r#"{ file = "lags.npy" }"#.into()
                };
                let a =
                    load_aircraft(&write_aircraft(&d, "want.toml", &want, Format::Toml)).unwrap();
                let b = load_aircraft(&write_aircraft(&d, "got.toml", &got, Format::Toml))
                    .unwrap_or_else(|e| panic!("{descr} {fortran} {version}: {e}"));
                assert_eq!(
                    a.source.spec, b.source.spec,
                    "{descr} fortran={fortran} v{version}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

/// Load `fields` from `d/name` and return the error message, checked to name the file and the
/// line of `key` (and `file`, the referenced file).
fn located_error(
    d: &Path,
    fields: &Fields,
    key: &str,
    referenced: &str,
    opts: ExternalOptions,
) -> String {
    let p = write_aircraft(d, "ac.toml", fields, Format::Toml);
    let text = std::fs::read_to_string(&p).unwrap();
    let e = match load_aircraft_opts(&p, opts) {
        Ok(_) => panic!("expected an error for {key} = {referenced}"),
        Err(e) => e.to_string(),
    };
    let at = format!("ac.toml:{}:", line_of(&text, &format!("{key} =")));
    assert!(e.contains(&at), "{e}\n(expected {at})");
    assert!(e.contains(referenced), "{e}\n(expected {referenced})");
    e
}

#[test]
fn bad_references_are_located_errors() {
    let root = dir("bad");
    let d = root.join("ac");
    let x = data();
    write_files(&d, &x);
    let opts = ExternalOptions::default();
    let with = |f: &dyn Fn(&mut Fields)| {
        let mut v = Fields::inline(&x);
        f(&mut v);
        v
    };
    // A missing file.
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ file = "nope.npy" }"#.into()),
        "generalized_mass_kg",
        "nope.npy",
        opts,
    );
    assert!(e.contains("file not found"), "{e}");
    // A name not in the OP4 file (the names it holds are listed).
    let e = located_error(
        &d,
        &with(&|f| f.a0 = r#"{ file = "qhh.op4", name = "QHX" }"#.into()),
        "a0",
        "qhh.op4",
        opts,
    );
    assert!(
        e.contains("no matrix named `QHX`") && e.contains("QR (23)") && e.contains("LAG (2)"),
        "{e}"
    );
    // Several matrices of that name and no index; an index out of range.
    let e = located_error(
        &d,
        &with(&|f| f.a0 = r#"{ file = "qhh.op4", name = "LAG" }"#.into()),
        "a0",
        "qhh.op4",
        opts,
    );
    assert!(
        e.contains("2 matrices named `LAG`") && e.contains("index"),
        "{e}"
    );
    let e = located_error(
        &d,
        &with(&|f| f.a0 = r#"{ file = "qhh.op4", name = "LAG", index = 2 }"#.into()),
        "a0",
        "qhh.op4",
        opts,
    );
    assert!(e.contains("`index = 2`"), "{e}");
    // A matrix of the wrong size: found by the model build, located at the reference and
    // naming the file.
    let m3 = vec![
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
    ];
    std::fs::write(d.join("m3.npy"), npy_mat(&m3, "<f8", false, 1)).unwrap();
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ file = "m3.npy" }"#.into()),
        "generalized_mass_kg",
        "m3.npy",
        opts,
    );
    assert!(e.contains("the numbers come from `m3.npy`"), "{e}");
    // Complex data where a real matrix is needed.
    let e = located_error(
        &d,
        &with(&|f| f.imag = r#"{ file = "qhh.npy" }"#.into()),
        "imag",
        "qhh.npy",
        opts,
    );
    assert!(
        e.contains("complex data where a real matrix is needed"),
        "{e}"
    );
    let e = located_error(
        &d,
        &with(&|f| f.a0 = r#"{ file = "qhh.op4", name = "QC" }"#.into()),
        "a0",
        "qhh.op4",
        opts,
    );
    assert!(
        e.contains("complex data where a real matrix is needed"),
        "{e}"
    );
    // A 3-D array where a matrix is needed, a matrix where a list is needed.
    let e = located_error(
        &d,
        &with(&|f| f.a1 = r#"{ file = "a.npy" }"#.into()),
        "a1",
        "a.npy",
        opts,
    );
    assert!(e.contains("choose one matrix"), "{e}");
    let e = located_error(
        &d,
        &with(&|f| f.lags = r#"{ file = "l0.csv" }"#.into()),
        "lag_matrices",
        "l0.csv",
        opts,
    );
    assert!(e.contains("list of references"), "{e}");
    // An unreadable NPY file, a CSV with a bad number, a reference where a vector is needed.
    std::fs::write(d.join("bad.npy"), &npy_mat(&x.m, "<f8", false, 1)[..140]).unwrap();
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ file = "bad.npy" }"#.into()),
        "generalized_mass_kg",
        "bad.npy",
        opts,
    );
    assert!(e.contains("data are"), "{e}");
    std::fs::write(d.join("bad.csv"), "1.0, 2.0\n3.0, x\n").unwrap();
    let e = located_error(
        &d,
        &with(&|f| f.k = r#"{ file = "bad.csv" }"#.into()),
        "generalized_stiffness_n_per_m",
        "bad.csv",
        opts,
    );
    assert!(e.contains("line 2, column 2"), "{e}");
    let e = located_error(
        &d,
        &with(&|f| f.kk = r#"{ file = "k.csv" }"#.into()),
        "k",
        "k.csv",
        opts,
    );
    assert!(e.contains("vector"), "{e}");
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ file = "m.npy", transpose = true }"#.into()),
        "generalized_mass_kg",
        "transpose",
        opts,
    );
    assert!(e.contains("unknown key"), "{e}");
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ name = "M" }"#.into()),
        "generalized_mass_kg",
        "missing key `file`",
        opts,
    );
    assert!(e.contains("reference to an external file"), "{e}");

    // Out of the folder: `..`, an absolute path, a symbolic link out. Refused by default,
    // accepted when allowed (and then the same model).
    std::fs::write(root.join("outside.csv"), csv(&x.m, false)).unwrap();
    let inline = load_aircraft(&write_aircraft(
        &d,
        "inline.toml",
        &Fields::inline(&x),
        Format::Toml,
    ))
    .unwrap();
    let allow = ExternalOptions::allowing_outside(true);
    let abs = root.join("outside.csv").canonicalize().unwrap();
    let mut cases = vec![
        ("../outside.csv".to_string(), "`..` is refused"),
        (
            abs.display().to_string().replace('\\', "\\\\"),
            "absolute path is refused",
        ),
    ];
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(root.join("outside.csv"), d.join("link.csv")).unwrap();
        cases.push(("link.csv".to_string(), "outside the aircraft file's folder"));
    }
    for (path, msg) in cases {
        let fields = with(&|f| f.m = format!(r#"{{ file = "{path}" }}"#));
        let e = located_error(&d, &fields, "generalized_mass_kg", &path, opts);
        assert!(
            e.contains(msg) && e.contains("--allow-external-files"),
            "{e}"
        );
        let p = write_aircraft(&d, "ac.toml", &fields, Format::Toml);
        let a = load_aircraft_opts(&p, allow).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.source.spec, inline.source.spec, "{path}");
    }

    // The size bounds: per file and in total.
    let small = ExternalOptions {
        max_file_bytes: 100,
        ..opts
    };
    let e = located_error(
        &d,
        &with(&|f| f.m = r#"{ file = "m.npy" }"#.into()),
        "generalized_mass_kg",
        "m.npy",
        small,
    );
    assert!(e.contains("limit of 100 bytes per external file"), "{e}");
    let total = ExternalOptions {
        max_total_bytes: 300,
        ..opts
    };
    let two = with(&|f| {
        f.m = r#"{ file = "m.npy" }"#.into();
        f.c = r#"{ file = "data/c.npy" }"#.into();
    });
    // (The files are read in the order of the keys of the tree, sorted for TOML.)
    let e = located_error(&d, &two, "generalized_mass_kg", "m.npy", total);
    assert!(e.contains("limit of 300 bytes in total"), "{e}");

    // Several problems are reported together.
    let p = write_aircraft(
        &d,
        "ac.toml",
        &with(&|f| {
            f.m = r#"{ file = "nope.npy" }"#.into();
            f.a0 = r#"{ file = "qhh.op4", name = "QHX" }"#.into();
        }),
        Format::Toml,
    );
    match load_aircraft(&p) {
        Err(flexair_core::Error::Config(c)) => assert_eq!(c.diagnostics.len(), 2, "{c}"),
        other => panic!("{other:?}"),
    }

    // Text without a folder cannot reference files.
    let text = with(&|f| f.m = r#"{ file = "m.npy" }"#.into()).text(Format::Toml);
    let e = load_aircraft_str("text.toml", &text, Format::Toml)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not loaded from a file") && e.contains("text.toml:"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn logs_attach_small_files_and_record_large_ones() {
    let d = dir("log");
    let x = data();
    write_files(&d, &x);
    let c_text = "# damping, N s/m\n2.0,0.5\n0.5,1.0\n";
    std::fs::write(d.join("c.csv"), c_text).unwrap();
    let mut f = ref_fields(&x, Format::Toml);
    f.c = r#"{ file = "c.csv" }"#.into();
    let p = write_aircraft(&d, "refs.toml", &f, Format::Toml);
    // Files above 400 bytes are recorded by SHA-256 only.
    let opts = ExternalOptions {
        attach_max_bytes: 400,
        ..ExternalOptions::default()
    };
    let a = load_aircraft_opts(&p, opts).unwrap();
    let info = LogInfo {
        aircraft_name: "refs.toml".into(),
        aircraft_text: a.source.source.clone(),
        aircraft_media_type: "application/toml".into(),
        external: a.source.external.clone(),
        ..Default::default()
    };
    let log = d.join("run.mcap");
    McapLogger::create(&log, &a.model, &info)
        .unwrap()
        .finish()
        .unwrap();
    let bytes = std::fs::read(&log).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let mut attached = std::collections::BTreeMap::new();
    for i in &summary.attachment_indexes {
        let at = mcap::read::attachment(&bytes, i).unwrap();
        attached.insert(at.name.clone(), at.data.to_vec());
    }
    assert_eq!(attached["refs.toml"], std::fs::read(&p).unwrap());
    assert_eq!(attached["c.csv"], c_text.as_bytes());
    assert_eq!(attached["m.npy"], std::fs::read(d.join("m.npy")).unwrap());
    assert!(!attached.contains_key("qhh.op4"), "larger than the bound");
    let md = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .find(|m| m.name == "flexair")
        .unwrap();
    let records: serde_json::Value = serde_json::from_str(&md.metadata["external_files"]).unwrap();
    let rec = |name: &str| {
        records
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["file"] == name)
            .unwrap()
            .clone()
    };
    let op4 = rec("qhh.op4");
    assert_eq!(op4["attached"], false);
    assert_eq!(
        op4["size_bytes"],
        std::fs::metadata(d.join("qhh.op4")).unwrap().len()
    );
    assert_eq!(op4["fields"][0], "gaf.unsteady.tabulated[0].real");
    // SHA-256 of the damping file's text (computed independently with sha256sum).
    let c = rec("c.csv");
    assert_eq!(
        c["sha256"],
        "00df5cf535f6827174dd8993614687d982f80032c09edeba76af957c98eb2df4"
    );
    assert_eq!(c["attached"], true);
    let _ = std::fs::remove_dir_all(&d);
}
