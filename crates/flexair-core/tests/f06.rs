//! The F06 parser (`flexair_core::nastran::f06`) on listing text written here in Nastran's
//! layout: an eigenvalue table with rigid and elastic modes over a page break, eigenvectors of
//! a few grids over a page break, values compared exactly with the numbers written.

use flexair_core::Error;
use flexair_core::nastran::f06::parse_f06;

const PAGE: &str = "1    FLEXAIR TEST WING                                            DECEMBER  18, 2026  MSC Nastran  1/ 1/26   PAGE     ";

fn listing() -> String {
    let mut s = String::new();
    s += &format!("{PAGE}  12\n");
    s += "      NORMAL MODES\n";
    s += "0                                                                                                            SUBCASE 1\n";
    s += " \n";
    s += "                                              R E A L   E I G E N V A L U E S\n";
    s += "   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED         GENERALIZED\n";
    s += "    NO.       ORDER                                                                       MASS              STIFFNESS\n";
    s += "        1         1        -2.345678E-06        1.531561E-03        2.437548E-04        1.000000E+00       -2.345678E-06\n";
    s += "        2         2         3.947842E+03        6.283185E+01        1.000000E+01        1.000000E+00        3.947842E+03\n";
    // A page break inside the table: page header, the title and headings again.
    s += &format!("\u{c}{PAGE}  13\n");
    s += "      NORMAL MODES\n";
    s += "0                                                                                                            SUBCASE 1\n";
    s += "                                              R E A L   E I G E N V A L U E S\n";
    s += "   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED         GENERALIZED\n";
    s += "    NO.       ORDER                                                                       MASS              STIFFNESS\n";
    s += "        3         3         1.579137E+04        1.256637E+02        2.000000E+01        2.500000E+00        3.947842E+04\n";
    s += "1    ELSEWHERE                                                                                                  PAGE    14\n";
    s += "0                                                                                                            SUBCASE 1\n";
    s += "      EIGENVALUE =  3.947842E+03\n";
    s += "          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2\n";
    s += " \n";
    s += "      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3\n";
    s += "0         1001      G      0.0            0.0            1.000000E+00   0.0           -2.500000E-02   0.0\n";
    s += "          1002      G      1.234567E-03  -4.000000E-04   8.000000E-01   1.000000E-02  -3.000000E-02   0.0\n";
    s += "          2001      S      5.000000E-01\n";
    s += &format!("{PAGE}  15\n");
    s += "0                                                                                                            SUBCASE 1\n";
    s += "      EIGENVALUE =  3.947842E+03\n";
    s += "          CYCLES =  1.000000E+01         R E A L   E I G E N V E C T O R   N O .          2\n";
    s += "      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3\n";
    s += "          1003      G     -1.000000-100   0.0            6.000000E-01   0.0           -1.500000E-02   0.0\n";
    s += "      EIGENVALUE =  1.579137E+04\n";
    s += "          CYCLES =  2.000000E+01         R E A L   E I G E N V E C T O R   N O .          3\n";
    s += "      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3\n";
    s += "          1001      G      0.0            0.0           -1.000000E+00   0.0            5.000000E-02   0.0\n";
    s += "          1002      G      0.0            0.0            2.000000E-01   0.0            7.000000E-02   0.0\n";
    s += "          1003      G      0.0            0.0            9.000000E-01   0.0           -4.000000E-02   0.0\n";
    s += "1    ELSEWHERE                                                                                                  PAGE    16\n";
    s += "                                   * * * END OF JOB * * *\n";
    s
}

#[test]
fn eigenvalues_and_eigenvectors_over_page_breaks() {
    let m = parse_f06("wing.f06", &listing()).unwrap();
    let modes: Vec<u64> = m.eigenvalues.iter().map(|e| e.mode).collect();
    assert_eq!(modes, [1, 2, 3]);
    let e = &m.eigenvalues[0];
    assert_eq!(
        (e.extraction_order, e.eigenvalue, e.radians, e.cycles),
        (1, -2.345678E-06, 1.531561E-03, 2.437548E-04)
    );
    assert_eq!(
        (e.generalized_mass, e.generalized_stiffness),
        (1.0, -2.345678E-06)
    );
    let e = &m.eigenvalues[2];
    assert_eq!(
        (
            e.extraction_order,
            e.eigenvalue,
            e.radians,
            e.cycles,
            e.generalized_mass,
            e.generalized_stiffness
        ),
        (3, 1.579137E+04, 1.256637E+02, 2.0E+01, 2.5, 3.947842E+04)
    );
    assert_eq!(e.line, 16);

    assert_eq!(m.eigenvectors.len(), 2);
    let v = m.eigenvector(2).unwrap();
    assert_eq!(v.eigenvalue, Some(3.947842E+03));
    let ids: Vec<u64> = v.grids.iter().map(|g| g.id).collect();
    assert_eq!(
        ids,
        [1001, 1002, 1003],
        "the scalar point is skipped, the page continues"
    );
    assert_eq!(v.grids[0].values, [0.0, 0.0, 1.0, 0.0, -2.5E-02, 0.0]);
    assert_eq!(
        v.grids[1].values,
        [1.234567E-03, -4.0E-04, 8.0E-01, 1.0E-02, -3.0E-02, 0.0]
    );
    assert_eq!(v.grids[2].values, [-1.0E-100, 0.0, 0.6, 0.0, -1.5E-02, 0.0]);
    let v = m.eigenvector(3).unwrap();
    assert_eq!(v.eigenvalue, Some(1.579137E+04));
    assert_eq!(v.grids[2].values, [0.0, 0.0, 0.9, 0.0, -4.0E-02, 0.0]);
}

fn diagnostics(text: &str) -> Vec<String> {
    match parse_f06("bad.f06", text) {
        Err(Error::Config(c)) => c.diagnostics.iter().map(|d| d.to_string()).collect(),
        other => panic!("expected located errors, got {other:?}"),
    }
}

#[test]
fn malformed_rows_are_located() {
    let text = listing()
        .replace(
            "        3         3         1.579137E+04",
            "        3         3         1.5791x7E+04",
        )
        .replace(
            "          1002      G      1.234567E-03  -4.000000E-04 ",
            "          1002      G      1.234567E-03 ",
        );
    let d = diagnostics(&text);
    assert_eq!(d.len(), 2, "{d:?}");
    assert!(
        d[0].starts_with("bad.f06:16:1: eigenvalue row of mode 3: EIGENVALUE `1.5791x7E+04`"),
        "{d:?}"
    );
    assert!(
        d[1].starts_with("bad.f06:24:1: eigenvector 2, grid 1002: expected 8 fields"),
        "{d:?}"
    );
    // A repeated mode (a second subcase) and a listing without the table.
    let twice = listing().replace("        3         3 ", "        2         3 ");
    let d = diagnostics(&twice);
    assert!(
        d[0].contains(
            "bad.f06:16:1: mode 2 is listed twice in the eigenvalue table (first at line 9)"
        ),
        "{d:?}"
    );
    let d = diagnostics("1  NOTHING HERE\n");
    assert!(
        d[0].contains("no `R E A L   E I G E N V A L U E S` table"),
        "{d:?}"
    );
}
