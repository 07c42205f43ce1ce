//! `flexair import nastran` through the built binary: an F06 listing and OP4 files of QHH
//! written here, imported, loaded with `flexair_core::load_aircraft` and checked with `flexair
//! check`; modes, frequencies (sqrt(eigenvalue) / 2 pi, computed here), shapes and Q(ik)
//! compared with the numbers written.

use std::path::{Path, PathBuf};
use std::process::Command;

fn flexair(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexair"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run flexair")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-nastran-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const F06: &str = "1    WING                                                      DECEMBER  18, 2026  MSC Nastran   PAGE     3
0                                                                                                SUBCASE 1
                                              R E A L   E I G E N V A L U E S
   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED         GENERALIZED
    NO.       ORDER                                                                       MASS              STIFFNESS
        1         1        -2.345678E-06        1.531561E-03        2.437548E-04        1.000000E+00       -2.345678E-06
        2         2         3.947842E+03        6.283185E+01        1.000000E+01        1.000000E+00        3.947842E+03
        3         3         1.579137E+04        1.256637E+02        2.000000E+01        2.500000E+00        3.947842E+04
1    WING                                                                                                         PAGE     4
      EIGENVALUE = -2.345678E-06
          CYCLES =  2.437548E-04         R E A L   E I G E N V E C T O R   N O .          1
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0            1.000000E+00   0.0            0.0            0.0
             1002      G      0.0            0.0            1.000000E+00   0.0            0.0            0.0
      EIGENVALUE =  3.947842E+03
          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0            1.000000E+00   0.0           -2.500000E-02   0.0
1    WING                                                                                                         PAGE     5
      EIGENVALUE =  3.947842E+03
          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1002      G      1.234567E-03  -4.000000E-04   8.000000E-01   1.000000E-02  -3.000000E-02   0.0
      EIGENVALUE =  1.579137E+04
          CYCLES =  2.000000E+01         R E A L   E I G E N V E C T O R   N O .          3
      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3
             1001      G      0.0            0.0           -1.000000E+00   0.0            5.000000E-02   0.0
             1002      G      0.0            0.0            2.000000E-01   0.0            7.000000E-02   0.0
";

type Mat = Vec<Vec<f64>>;

/// A smooth Q(ik) = A0 + ik A1 - k^2 A2 over n modes (a Roger form without lags).
fn q(n: usize, k: f64, mach: f64) -> (Mat, Mat) {
    let re = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (1.0 + mach) * (0.3 * i as f64 - 0.7 * j as f64 + 0.1)
                        - k * k * (0.2 + 0.05 * (i + j) as f64)
                })
                .collect()
        })
        .collect();
    let im = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| k * (0.5 - 0.25 * i as f64 + 0.125 * j as f64))
                .collect()
        })
        .collect();
    (re, im)
}

/// ASCII OP4, dense complex double, 1P,3E23.16 (one column record per column).
fn op4(ms: &[(&str, &Mat, &Mat)]) -> String {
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
        s += &format!("{cols:8}{rows:8}{:8}{:8}{name:<8}1P,3E23.16\n", 2, 4);
        for j in 0..cols {
            let vals: Vec<f64> = (0..rows).flat_map(|i| [re[i][j], im[i][j]]).collect();
            s += &format!("{:8}{:8}{:8}\n", j + 1, 1, 2 * vals.len());
            s += &lines(&vals);
        }
        s += &format!("{:8}{:8}{:8}\n", cols + 1, 1, 1);
        s += &lines(&[1.0]);
    }
    s
}

const KS: [f64; 8] = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0];

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn mkaero(mach: f64) -> String {
    format!("{mach}:{}", KS.map(|k| k.to_string()).join(","))
}

/// The modes, frequencies, generalized masses (and so stiffnesses) and shapes of the F06 (the
/// rigid mode 1 dropped); the basic frame x aft, y right, z up is written in body axes,
/// (x, y, z) -> (-x, y, -z).
fn check_structure(d: &Path) -> flexair_core::LoadedAircraft {
    let ac = flexair_core::load_aircraft(&d.join("ac.toml")).unwrap();
    let s = &ac.source.spec;
    assert!(s.is_clamped());
    assert!(s.reference.is_none() && s.mass.is_none());
    let names: Vec<&str> = s.modes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["mode_2", "mode_3"]);
    let two_pi = 2.0 * std::f64::consts::PI;
    let lambda = [3.947842E+03_f64, 1.579137E+04];
    let gm = [1.0, 2.5];
    let gk = [3.947842E+03, 3.947842E+04];
    for i in 0..2 {
        let m = &s.modes[i];
        assert_eq!(m.frequency_hz, Some(lambda[i].sqrt() / two_pi));
        assert_eq!(m.generalized_mass_kg, Some(gm[i]));
        assert_eq!(m.damping_ratio, Some(0.0));
        // K = M omega^2 is the F06's GENERALIZED STIFFNESS (to its 7 digits).
        let w = two_pi * m.frequency_hz.unwrap();
        let k = m.generalized_mass_kg.unwrap() * w * w;
        assert!((k - gk[i]).abs() < 1e-6 * gk[i], "{k} vs {}", gk[i]);
    }
    let sh = &s.modes[0].shapes["grid_1002"];
    assert_eq!(sh.translation, [-1.234567E-03, -4.0E-04, -0.8]);
    assert_eq!(sh.rotation, [-1.0E-02, -3.0E-02, 0.0]);
    assert_eq!(s.modes[0].shapes["grid_1001"].translation, [0.0, 0.0, -1.0]);
    assert_eq!(s.modes[0].shapes["grid_1001"].rotation, [0.0, -0.025, 0.0]);
    assert_eq!(s.modes[1].shapes["grid_1001"].translation, [0.0, 0.0, 1.0]);
    assert_eq!(s.modes[1].shapes["grid_1001"].rotation, [0.0, 0.05, 0.0]);
    assert_eq!(s.modes[1].shapes["grid_1002"].translation, [0.0, 0.0, -0.2]);
    assert_eq!(s.modes[1].shapes["grid_1002"].rotation, [0.0, 0.07, 0.0]);
    assert_eq!(s.points["grid_1001"].position_m, [-1.5, -2.0, -0.25]);
    assert_eq!(s.points["grid_1002"].position_m, [-3.0, 4.0, 0.0]);
    ac
}

fn check_gaf(ac: &flexair_core::LoadedAircraft, machs: &[f64]) {
    let g = ac.source.spec.gaf.as_ref().unwrap();
    assert_eq!(g.reference_semichord_m, 0.9, "b = REFC / 2");
    let u = g.unsteady.as_ref().unwrap();
    assert_eq!(u.tabulated.len(), machs.len());
    for (t, &mach) in u.tabulated.iter().zip(machs) {
        assert_eq!(t.mach, mach);
        assert_eq!(
            t.k, KS,
            "Nastran's k = w c / 2V is flexair's k = w b / V with b = c / 2"
        );
        for (i, &k) in KS.iter().enumerate() {
            // Only the elastic modes' block of the 3 x 3 written (or the 2 x 2 itself).
            let (re, im) = q(3, k, mach);
            let want = |m: &Mat| -> Mat { (1..3).map(|r| m[r][1..3].to_vec()).collect() };
            assert_eq!(t.real[i], want(&re), "k = {k}");
            assert_eq!(t.imag[i], want(&im), "k = {k}");
        }
    }
}

#[test]
fn imports_modes_shapes_and_referenced_qhh() {
    let d = dir("ref");
    std::fs::write(d.join("wing.f06"), F06).unwrap();
    // One 2 x 2 QHH per k, elastic modes only: referenced by index.
    let qs: Vec<(Mat, Mat)> = KS
        .iter()
        .map(|&k| {
            let (re, im) = q(3, k, 0.3);
            let cut = |m: &Mat| -> Mat { (1..3).map(|r| m[r][1..3].to_vec()).collect() };
            (cut(&re), cut(&im))
        })
        .collect();
    let ms: Vec<(&str, &Mat, &Mat)> = qs.iter().map(|(r, i)| ("QHH", r, i)).collect();
    std::fs::write(d.join("qhh.op4"), op4(&ms)).unwrap();
    let o = flexair(
        &d,
        &[
            "import",
            "nastran",
            "--f06",
            "wing.f06",
            "--op4",
            "qhh.op4",
            "--mkaero",
            &mkaero(0.3),
            "--refc",
            "1.8",
            "--grid-xyz",
            "1001=1.5,-2,0.25",
            "--grid-xyz",
            "1002=3,4,0",
            "--out",
            "ac.toml",
        ],
    );
    ok(&o);
    let text = std::fs::read_to_string(d.join("ac.toml")).unwrap();
    assert!(
        text.contains(r#"{ file = "qhh.op4", name = "QHH", index = 7, part = "imag" }"#),
        "{text}"
    );
    assert!(text.contains("kind = \"clamped\"") && !text.contains("[reference]"));
    // The k convention, in the header.
    assert!(
        text.contains("Nastran's k = omega c / (2V) with REFC c = 1.8 m is flexair's")
            && text.contains("k = omega b / V with b = c / 2 = reference_semichord_m"),
        "{text}"
    );
    let ac = check_structure(&d);
    check_gaf(&ac, &[0.3]);
    // The written file passes `flexair check` (the table is fitted on load).
    ok(&flexair(&d, &["check", "ac.toml"]));
}

#[test]
fn nastran_column_blocks_with_rigid_rows_are_written_inline() {
    let d = dir("blocks");
    std::fs::write(d.join("wing.f06"), F06).unwrap();
    // The AMP module's layout: one 3 x (3 n_k) matrix, all modes, Mach 0.3 then 0.6.
    let (mut re, mut im): (Mat, Mat) = (vec![Vec::new(); 3], vec![Vec::new(); 3]);
    for mach in [0.3, 0.6] {
        for &k in &KS {
            let (r, i) = q(3, k, mach);
            for row in 0..3 {
                re[row].extend(&r[row]);
                im[row].extend(&i[row]);
            }
        }
    }
    std::fs::create_dir_all(d.join("out")).unwrap();
    std::fs::write(d.join("qhh.op4"), op4(&[("QHH", &re, &im)])).unwrap();
    let o = flexair(
        &d,
        &[
            "import",
            "nastran",
            "--f06",
            "wing.f06",
            "--op4",
            "qhh.op4",
            "--mkaero",
            &mkaero(0.3),
            "--mkaero",
            &mkaero(0.6),
            "--refc",
            "1.8",
            "--grids",
            "1001,1002",
            "--grid-xyz",
            "1001=1.5,-2,0.25",
            "--grid-xyz",
            "1002=3,4,0",
            "--out",
            "out/ac.toml",
        ],
    );
    ok(&o);
    // The OP4 file is outside the output's folder: the numbers are written inline.
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("GAF written inline"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let ac = check_structure(&d.join("out"));
    check_gaf(&ac, &[0.3, 0.6]);
    ok(&flexair(&d, &["check", "out/ac.toml"]));

    // Next to it: referenced, the elastic rows and each k's columns cut by ranges.
    std::fs::copy(d.join("qhh.op4"), d.join("out/qhh.op4")).unwrap();
    std::fs::copy(d.join("wing.f06"), d.join("out/wing.f06")).unwrap();
    let o = flexair(
        &d.join("out"),
        &[
            "import",
            "nastran",
            "--f06",
            "wing.f06",
            "--op4",
            "qhh.op4",
            "--mkaero",
            &mkaero(0.3),
            "--mkaero",
            &mkaero(0.6),
            "--refc",
            "1.8",
            "--grid-xyz",
            "1001=1.5,-2,0.25",
            "--grid-xyz",
            "1002=3,4,0",
            "--out",
            "ac.toml",
        ],
    );
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("GAF referencing the OP4 file"));
    let text = std::fs::read_to_string(d.join("out/ac.toml")).unwrap();
    // Block 15 (Mach 0.6, k = 1.0) of 3 columns, its rows and columns of the elastic modes.
    assert!(
        text.contains(
            r#"{ file = "qhh.op4", name = "QHH", part = "imag", rows = [1, 3], columns = [46, 48] }"#
        ),
        "{text}"
    );
    let ac = check_structure(&d.join("out"));
    check_gaf(&ac, &[0.3, 0.6]);
    ok(&flexair(&d, &["check", "out/ac.toml"]));

    // A QHH of the wrong size is refused with what was expected.
    std::fs::write(
        d.join("bad.op4"),
        op4(&[("QHH", &re, &im)]).replacen("QHH", "QXX", 1),
    )
    .unwrap();
    let o = flexair(
        &d,
        &[
            "import",
            "nastran",
            "--f06",
            "wing.f06",
            "--op4",
            "bad.op4",
            "--mkaero",
            &mkaero(0.3),
            "--refc",
            "1.8",
            "--out",
            "out/bad.toml",
        ],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds no matrix named QHH"));
}

fn fails(o: &std::process::Output, want: &[&str]) {
    assert!(!o.status.success(), "expected a failure");
    let e = String::from_utf8_lossy(&o.stderr);
    for w in want {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn bad_input_gives_located_errors() {
    let d = dir("bad");
    std::fs::write(d.join("wing.f06"), F06).unwrap();
    let base = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["import", "nastran", "--f06", "wing.f06", "--out", "ac.toml"]
            .map(String::from)
            .to_vec();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let run = |extra: &[&str]| {
        let v = base(extra);
        let a: Vec<&str> = v.iter().map(|s| s.as_str()).collect();
        flexair(&d, &a)
    };
    // A grid the eigenvectors do not hold: the eigenvector's line in the F06.
    fails(
        &run(&[
            "--grids",
            "1001,1003",
            "--grid-xyz",
            "1001=0,0,0",
            "--grid-xyz",
            "1003=1,0,0",
        ]),
        &["wing.f06:16:1:", "eigenvector 2 has no grid 1003"],
    );
    // A grid without a position.
    fails(
        &run(&["--grids", "1001", "--grid-xyz", "1002=0,0,0"]),
        &["grid 1001 has no position", "--grid-xyz 1001=x,y,z"],
    );
    // A listing without the eigenvalue table.
    std::fs::write(d.join("empty.f06"), "1    WING   PAGE 1\n   nothing here\n").unwrap();
    let o = flexair(
        &d,
        &["import", "nastran", "--f06", "empty.f06", "--out", "e.toml"],
    );
    fails(&o, &["empty.f06", "R E A L   E I G E N V A L U E S"]);
    // A rigid-body mode kept: its line.
    fails(
        &run(&["--rigid-modes", "0"]),
        &["wing.f06:6:1:", "mode 1", "must be positive"],
    );
    // A generalized stiffness that is not eigenvalue x mass.
    std::fs::write(
        d.join("stiff.f06"),
        F06.replace("3.947842E+04", "3.000000E+04"),
    )
    .unwrap();
    let o = flexair(
        &d,
        &["import", "nastran", "--f06", "stiff.f06", "--out", "s.toml"],
    );
    fails(&o, &["stiff.f06:8:1:", "GENERALIZED STIFFNESS"]);

    // QHH problems: the name, the size, real data, a missing REFC or MKAERO.
    let (re, im) = q(2, 0.1, 0.3);
    std::fs::write(d.join("one.op4"), op4(&[("QHH", &re, &im)])).unwrap();
    let mk = format!("0.3:{}", KS.map(|k| k.to_string()).join(","));
    fails(
        &run(&[
            "--op4",
            "one.op4",
            "--op4-name",
            "QKK",
            "--mkaero",
            &mk,
            "--refc",
            "1",
        ]),
        &["one.op4", "holds no matrix named QKK", "it holds: QHH"],
    );
    fails(
        &run(&["--op4", "one.op4", "--mkaero", &mk, "--refc", "1"]),
        &["one.op4", "QHH", "1 matrices of 2 x 2; expected 8 of 2 x 2"],
    );
    let (re4, im4) = q(4, 0.1, 0.3);
    std::fs::write(d.join("four.op4"), op4(&[("QHH", &re4, &im4)])).unwrap();
    fails(
        &run(&["--op4", "four.op4", "--mkaero", "0.3:0.1", "--refc", "1"]),
        &[
            "four.op4",
            "has 4 rows; expected one per mode of wing.f06 (3) or per elastic mode (2)",
        ],
    );
    fails(
        &run(&["--op4", "one.op4", "--mkaero", "0.3:0.1"]),
        &["refc", "required"],
    );
    fails(
        &run(&["--op4", "one.op4", "--refc", "1"]),
        &["mkaero", "required"],
    );
    fails(
        &run(&["--op4", "missing.op4", "--mkaero", "0.3:0.1", "--refc", "1"]),
        &["missing.op4"],
    );
    fails(&run(&["--mkaero", "0.3:a"]), &["`0.3:a`", "MACH:k1,k2"]);
    assert!(!d.join("ac.toml").exists(), "nothing written on an error");
}
