//! Issue 15, item 8 through the built binary: `flexair fit-aero` keeps the user's file
//! (comments, ordering, formatting) and replaces only `gaf.unsteady.models`; it reports the
//! lags it chose and the fit error at p-k's flutter reduced frequency.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-fitaero-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn flexair_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexair"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run flexair")
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// The typical section with only its table, and comments, odd spacing and a table after the
/// GAF that a rewrite from the parsed values would lose.
fn commented_table_only() -> String {
    let text = std::fs::read_to_string(root("tests/fixtures/typical_section.toml")).unwrap();
    let a = text.find("# Roger fit at Mach").unwrap();
    let b = text.find("[initial]").unwrap();
    let t = format!(
        "{}# the level state of the clamped analysis\n{}",
        &text[..a],
        &text[b..]
    );
    let t = t
        .replace("span_m = 1.0\n", "span_m   =  1.0   # one metre of span\n")
        .replace(
            "[gaf]\n",
            "# Generalized aerodynamic forces, in the normal modes.\n[gaf]\n",
        )
        .replace("fit = { lags = 4, exact_at_zero = true }\n", "")
        .replace(
            "[[gaf.unsteady.tabulated]]\n",
            "[[gaf.unsteady.tabulated]]   # the table, Mach 0.3\n",
        );
    assert_eq!(t.matches("# one metre").count(), 1);
    assert_eq!(t.matches("# the table, Mach 0.3").count(), 1);
    t
}

#[test]
fn fit_aero_keeps_the_files_comments_and_ordering() {
    let d = scratch("keep");
    let input = commented_table_only();
    std::fs::write(d.join("t.toml"), &input).unwrap();
    let json = ok(&flexair_in(
        &d,
        &["fit-aero", "t.toml", "--out", "f.toml", "--json"],
    ));
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["in_place"], true);
    assert_eq!(j["nodes"][0]["lag_choice"], "automatic");
    let roots: Vec<f64> = j["nodes"][0]["lag_roots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(roots.len() >= 2);
    let out = std::fs::read_to_string(d.join("f.toml")).unwrap();
    // The models are one block between the table and [initial]; without it, the output is
    // the input byte for byte.
    let start = out
        .find("\n# gaf.unsteady.models written by `flexair fit-aero t.toml`")
        .expect("the models' comment");
    let end = start
        + out[start..]
            .find("\n# the level state")
            .expect("[initial] kept");
    let block = &out[start..end];
    assert_eq!(format!("{}{}", &out[..start], &out[end..]), input);
    assert_eq!(block.matches("[[gaf.unsteady.models]]").count(), 1);
    // The block holds the chosen roots, and the file loads.
    let spec: toml::Value = toml::from_str(&out).unwrap();
    let written: Vec<f64> = spec["gaf"]["unsteady"]["models"][0]["lag_roots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    assert_eq!(written, roots);
    ok(&flexair_in(&d, &["check", "f.toml"]));

    // Fitting the fitted file again replaces the models in place: the same text.
    ok(&flexair_in(&d, &["fit-aero", "f.toml", "--out", "g.toml"]));
    let again = std::fs::read_to_string(d.join("g.toml")).unwrap();
    assert_eq!(
        again,
        out.replace("fit-aero t.toml`", "fit-aero f.toml`"),
        "a second fit-aero changes more than the models"
    );

    // --lags sets gaf.unsteady.fit.lags and uses the spaced roots.
    let json = ok(&flexair_in(
        &d,
        &[
            "fit-aero", "t.toml", "--out", "h.toml", "--lags", "3", "--json",
        ],
    ));
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["nodes"][0]["lag_choice"], "lags");
    assert_eq!(j["nodes"][0]["lag_roots"].as_array().unwrap().len(), 3);
    let h = std::fs::read_to_string(d.join("h.toml")).unwrap();
    assert!(h.contains("# one metre of span"));
    let spec: toml::Value = toml::from_str(&h).unwrap();
    assert_eq!(spec["gaf"]["unsteady"]["fit"]["lags"].as_integer(), Some(3));

    // YAML out: the spec written anew (documented), with its header.
    ok(&flexair_in(&d, &["fit-aero", "t.toml", "--out", "f.yaml"]));
    let y = std::fs::read_to_string(d.join("f.yaml")).unwrap();
    assert!(y.starts_with("# Written by `flexair fit-aero t.toml`"));
    assert!(!y.contains("one metre"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn fit_aero_reports_the_error_at_the_pk_flutter_frequency() {
    let d = scratch("pk");
    std::fs::write(d.join("t.toml"), commented_table_only()).unwrap();
    let json = ok(&flexair_in(
        &d,
        &[
            "fit-aero",
            "t.toml",
            "--out",
            "f.toml",
            "--pk-altitude",
            "0",
            "--pk-speeds",
            "100:200:5",
            "--json",
        ],
    ));
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    let pk = &j["pk_flutter"];
    let (k, v, f) = (
        pk["k"].as_f64().unwrap(),
        pk["airspeed_m_s"].as_f64().unwrap(),
        pk["frequency_hz"].as_f64().unwrap(),
    );
    // k = omega b / V with b = 1 m; the p-k flutter point of docs/flutter.md (137.2 m/s).
    assert!((k - 2.0 * std::f64::consts::PI * f / v).abs() < 1e-12);
    assert!((v / 137.2 - 1.0).abs() < 2e-3, "{v}");
    let focus = j["nodes"][0]["focus"].as_array().unwrap();
    assert_eq!(focus.len(), 1);
    assert_eq!(focus[0]["k"].as_f64().unwrap(), k);
    let e = focus[0]["error"].as_f64().unwrap();
    assert!(e > 0.0 && e < 1e-2, "{e}");
    // The text output names it.
    let text = ok(&flexair_in(
        &d,
        &[
            "fit-aero",
            "t.toml",
            "--out",
            "g.toml",
            "--pk-altitude",
            "0",
            "--pk-speeds",
            "100:200:5",
        ],
    ));
    assert!(text.contains("p-k on the table: flutter at"), "{text}");
    assert!(text.contains("error at k = "), "{text}");
    let _ = std::fs::remove_dir_all(&d);
}
