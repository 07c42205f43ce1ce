//! External matrix files through the built binary: `--allow-external-files` on the
//! subcommands that load an aircraft, and the referenced files in a simulation log.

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
    let d = std::env::temp_dir().join(format!("flexair-ext-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("ac")).unwrap();
    d
}

/// The clamped typical section with an initial condition, `a0` and `a1` of its model replaced
/// by references (`a0` to `a0.csv` next to it, `a1` to `a1_path`); the CSV files are written.
fn write(d: &Path, a1_path: &str) -> PathBuf {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/typical_section_clamped.toml");
    let text = std::fs::read_to_string(fixture).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        if let Some(m) = line.strip_prefix("a0 = ").or(line.strip_prefix("a1 = ")) {
            let which = &line[..2];
            // [[a, b], [c, d]] -> CSV rows.
            let rows: Vec<String> = m
                .trim_start_matches("[[")
                .trim_end_matches("]]")
                .split("], [")
                .map(|r| format!("{r}\n"))
                .collect();
            let target = if which == "a0" {
                d.join("ac/a0.csv")
            } else {
                d.join("ac").join(a1_path)
            };
            std::fs::write(target, format!("# {which}\n{}", rows.concat())).unwrap();
            let rel = if which == "a0" { "a0.csv" } else { a1_path };
            out += &format!("{which} = {{ file = \"{rel}\" }}\n");
        } else {
            out += line;
            out += "\n";
        }
    }
    out += "\n[initial]\naltitude_m = 0.0\nairspeed_m_s = 100.0\neta = { pitch = 0.01 }\n";
    let p = d.join("ac/ac.toml");
    std::fs::write(&p, out).unwrap();
    p
}

#[test]
fn simulate_log_attaches_the_referenced_files() {
    let d = dir("log");
    write(&d, "a1.csv");
    let ac = d.join("ac");
    let o = flexair(
        &ac,
        &[
            "simulate",
            "ac.toml",
            "--duration",
            "0.01",
            "--dt",
            "0.001",
            "--log",
            "o.mcap",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(ac.join("o.mcap")).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let mut names = Vec::new();
    for i in &summary.attachment_indexes {
        let a = mcap::read::attachment(&bytes, i).unwrap();
        if a.name.ends_with(".csv") {
            assert_eq!(
                *a.data,
                std::fs::read(ac.join(&a.name)).unwrap()[..],
                "{}",
                a.name
            );
            assert_eq!(a.media_type, "text/csv");
        }
        names.push(a.name.clone());
    }
    names.sort();
    assert_eq!(names, ["a0.csv", "a1.csv", "ac.toml"]);
    let md = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .find(|m| m.name == "flexair")
        .unwrap();
    let rec: serde_json::Value = serde_json::from_str(&md.metadata["external_files"]).unwrap();
    let rec = rec.as_array().unwrap();
    assert_eq!(rec.len(), 2);
    assert_eq!(rec[0]["file"], "a0.csv");
    assert_eq!(rec[0]["fields"][0], "gaf.unsteady.models[0].a0");
    assert_eq!(rec[0]["attached"], true);
    assert_eq!(rec[0]["sha256"].as_str().unwrap().len(), 64);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_reference_out_of_the_folder_needs_the_flag() {
    let d = dir("allow");
    write(&d, "../a1.csv");
    let ac = d.join("ac");
    for cmd in [
        vec!["check", "ac.toml"],
        vec!["params", "ac.toml"],
        vec![
            "flutter",
            "ac.toml",
            "--speeds",
            "100:120:10",
            "--altitude",
            "0",
        ],
        vec![
            "simulate",
            "ac.toml",
            "--duration",
            "0.002",
            "--log",
            "o.mcap",
        ],
    ] {
        let o = flexair(&ac, &cmd);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {err}");
        assert!(
            err.contains("ac.toml:")
                && err.contains("../a1.csv")
                && err.contains("--allow-external-files"),
            "{cmd:?}: {err}"
        );
        let mut with = cmd.clone();
        with.push("--allow-external-files");
        let o = flexair(&ac, &with);
        assert!(
            o.status.success(),
            "{with:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
