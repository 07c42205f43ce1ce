//! `flexair params` and `--set` through the built binary.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn flexair(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flexair"))
        .args(args)
        .output()
        .expect("run flexair")
}

#[test]
fn params_json_is_a_list_of_path_value_unit() {
    let file = root("aircraft/transport.toml");
    let out = flexair(&["params", file.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let list = v.as_array().expect("a list");
    assert!(list.len() > 1000, "{}", list.len());
    for item in list {
        let o = item.as_object().expect("objects");
        let mut keys: Vec<&str> = o.keys().map(String::as_str).collect();
        keys.sort();
        assert_eq!(keys, ["path", "unit", "value"]);
        assert!(o["path"].is_string() && o["value"].is_number() && o["unit"].is_string());
        assert!(!o["unit"].as_str().unwrap().is_empty());
    }
    let mass = list
        .iter()
        .find(|p| p["path"] == "mass.mass_kg")
        .expect("mass.mass_kg");
    assert_eq!(mass["value"], 260000.0);
    assert_eq!(mass["unit"], "kg");
    // The table has the same rows, and `--set` shows in it.
    let out = flexair(&[
        "params",
        file.to_str().unwrap(),
        "--set",
        "mass.mass_kg=250000",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), list.len() + 1);
    let row = text
        .lines()
        .find(|l| l.starts_with("mass.mass_kg "))
        .unwrap();
    assert_eq!(
        row.split_whitespace().collect::<Vec<_>>(),
        ["mass.mass_kg", "250000.0", "kg"]
    );
}

#[test]
fn check_with_set_reports_the_rule_and_the_argument() {
    let file = root("tests/fixtures/small.toml");
    let f = file.to_str().unwrap();
    let out = flexair(&["check", f, "--set", "mass.mass_kg=6000"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("mass 6000.0 kg"));
    // A broken rule: exit code 2 like a bad file, the line of the field, the argument.
    let out = flexair(&["check", f, "--set", "mass.mass_kg=-1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("small.toml:16:1: mass.mass_kg: expected a positive value"),
        "{err}"
    );
    assert!(err.contains("(set by mass.mass_kg=-1)"), "{err}");
    // An unknown path names the nearest ones.
    let out = flexair(&["check", f, "--set", "mass.mas=1"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown parameter `mass.mas`; nearest: `mass.mass_kg`"),
        "{err}"
    );
    // Not PATH=VALUE: clap names the argument.
    let out = flexair(&["check", f, "--set", "mass.mass_kg"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--set") && err.contains("expected PATH=VALUE"),
        "{err}"
    );
}
