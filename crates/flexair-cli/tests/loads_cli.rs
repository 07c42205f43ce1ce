//! `flexair gust` and `flexair turbulence` through the built binary (docs/load-cases.md).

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

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn fixture() -> String {
    root("tests/fixtures/gust_loads.toml").display().to_string()
}

#[test]
fn gust_json_has_the_envelope_per_station_and_component_and_every_case() {
    let dir = std::env::temp_dir().join(format!("flexair-gustcli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = dir.join("g").display().to_string();
    let f = fixture();
    let j = json(&flexair(&[
        "gust",
        &f,
        "--amplitude-m-s",
        "10",
        "--gradients",
        "20:100:3",
        "--duration",
        "2",
        "--dt",
        "0.002",
        "--json",
        "--plot",
        &prefix,
    ]));
    let cases = j["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 6);
    for (k, c) in cases.iter().enumerate() {
        assert_eq!(c["gradient_m"], [20.0, 60.0, 100.0][k / 2]);
        assert_eq!(c["sense"], if k % 2 == 0 { "up" } else { "down" });
    }
    for station in ["wing_root_r", "rear_fuselage"] {
        for comp in ["fx", "fy", "fz", "mx", "my", "mz"] {
            let e = &j["stations"][station][comp];
            for key in [
                "max",
                "min",
                "t_max",
                "t_min",
                "gradient_m_max",
                "gradient_m_min",
            ] {
                assert!(e[key].is_number(), "{station}.{comp}.{key}: {e}");
            }
            // The envelope is the extreme over the cases.
            let best = cases
                .iter()
                .map(|c| c["stations"][station][comp]["max"].as_f64().unwrap())
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(e["max"].as_f64().unwrap(), best);
            // The correlated loads at the maximum hold the component itself.
            assert_eq!(e["correlated_max"][comp], e["max"]);
        }
    }
    // An up gust raises the load factor.
    assert_eq!(j["nz"]["sense_max"], "up");
    assert!(j["nz"]["max"].as_f64().unwrap() > 1.1);
    for name in [
        "g.nz.svg",
        "g.wing_root_r.svg",
        "g.wing_root_r.potato.svg",
        "g.rear_fuselage.svg",
    ] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(text.starts_with("<svg") || text.contains("<svg"), "{name}");
    }
}

#[test]
fn gust_refuses_bad_settings_with_the_setting_named() {
    let f = fixture();
    let cs25 = [
        "--design",
        "cs25",
        "--z-mo-m",
        "12000",
        "--mlw-kg",
        "19000",
        "--mtow-kg",
        "21000",
        "--mzfw-kg",
        "18000",
    ];
    let mut args = vec!["gust", &f, "--gradients", "5:50:2"];
    args.extend(cs25);
    let out = flexair(&args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gradient_m") && err.contains("9 to 107"),
        "{err}"
    );
    let out = flexair(&["gust", &f]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--amplitude-m-s"));
    let out = flexair(&["gust", &f, "--amplitude-m-s", "5", "--gradients", "30:20:3"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("STOP must be >= START"));
}

#[test]
fn turbulence_json_gives_a_bar_n0_and_the_cs25_limit_loads() {
    let f = fixture();
    let j = json(&flexair(&["turbulence", &f, "--json"]));
    // CS 25.341(b): U_sigma,ref at 3000 m (the file's altitude), F_g = 1 without the data.
    let u = 27.43 + (24.08 - 27.43) * 3000.0 / 7315.0;
    let got = j["u_sigma_m_s"].as_f64().unwrap();
    assert!((got - u).abs() < 1e-12, "{got} vs {u}");
    for station in ["wing_root_r", "rear_fuselage"] {
        for comp in ["fx", "fz", "mx", "my"] {
            let q = &j["stations"][station][comp];
            let (a, p1, hi, lo) = (
                q["a_bar"].as_f64().unwrap(),
                q["value_1g"].as_f64().unwrap(),
                q["limit_max"].as_f64().unwrap(),
                q["limit_min"].as_f64().unwrap(),
            );
            assert!(a >= 0.0 && q["n0_hz"].as_f64().unwrap() >= 0.0);
            assert!((hi - (p1 + u * a)).abs() <= 1e-9 * hi.abs().max(1.0));
            assert!((lo - (p1 - u * a)).abs() <= 1e-9 * lo.abs().max(1.0));
        }
    }
    assert_eq!(j["method"], "modal");
    // The vertical gust inputs of the three zones with their delays -x/V.
    let inputs = j["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 3, "{inputs:?}");
    let delay = |name: &str| {
        inputs
            .iter()
            .find(|i| i[0] == name)
            .map(|i| i[1].as_f64().unwrap())
            .unwrap()
    };
    assert!((delay("gust_w.htp") - 12.0 / 120.0).abs() < 1e-9);
    assert!((delay("gust_w.wing_r") + 1.71 / 120.0).abs() < 1e-9);
    // The fixture's rigid aircraft has an unstable phugoid: said, not hidden.
    assert!(j["warnings"][0].as_str().unwrap().contains("unstable"));
    // A given intensity scales the limits.
    let j2 = json(&flexair(&[
        "turbulence",
        &f,
        "--json",
        "--u-sigma-m-s",
        "10",
    ]));
    let a = j2["stations"]["wing_root_r"]["fz"]["a_bar"]
        .as_f64()
        .unwrap();
    assert_eq!(
        a,
        j["stations"]["wing_root_r"]["fz"]["a_bar"]
            .as_f64()
            .unwrap()
    );
    let p1 = j2["stations"]["wing_root_r"]["fz"]["value_1g"]
        .as_f64()
        .unwrap();
    let hi = j2["stations"]["wing_root_r"]["fz"]["limit_max"]
        .as_f64()
        .unwrap();
    assert!((hi - (p1 + 10.0 * a)).abs() <= 1e-9 * hi.abs());
    let out = flexair(&["turbulence", &f, "--frequencies", "0:10:100"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("frequencies"));
}
