//! The message layout of logs (log format 2, issue 16 item 6): every signal is one field path
//! (dotted names as nested objects), the channel schemas describe the nesting with units, and
//! names that cannot be nested are refused before any file exists.
//!
//! Checked against the samples handed to the logger and against an independent JSON parser
//! (serde_json), never against the writer's own layout.

use flexair_core::Error;
use flexair_core::dynamics::Evaluator;
use flexair_core::integrate::SolverSettings;
use flexair_core::log::{LOG_FORMAT, LogInfo, McapLogger, TOPICS, ThreadedLogger, partial_path};
use flexair_core::model::Signals;
use flexair_core::sim::{Schedule, Simulator, run};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn loaded(name: &str) -> flexair_core::LoadedAircraft {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let p = root.join(name);
    flexair_core::load_aircraft(&p).unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-log-layout-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The value at the dotted path `name` through nested objects.
fn at<'a>(v: &'a Value, name: &str) -> Option<&'a Value> {
    name.split('.').try_fold(v, |cur, k| cur.get(k))
}

/// Every key at every level: none may contain a dot (Foxglove's message paths split at dots).
fn keys_without_dots(v: &Value, path: &str) {
    if let Value::Object(m) = v {
        for (k, child) in m {
            assert!(!k.contains('.'), "{path}: key `{k}` has a dot");
            keys_without_dots(child, &format!("{path}.{k}"));
        }
    }
}

/// Count of leaves (non-object values) under `v`.
fn leaves(v: &Value) -> usize {
    match v {
        Value::Object(m) => m.values().map(leaves).sum(),
        _ => 1,
    }
}

/// Log `aircraft` for 0.3 s at dt = 0.01 (threaded or not) and check every message against the
/// samples: each signal at its nested path, bit-identical, nothing else but `t`.
fn check_aircraft(aircraft: &str, threaded: bool) {
    let a = loaded(aircraft);
    let d = dir(&format!("{}-{threaded}", aircraft.replace('/', "_")));
    let path = d.join("run.mcap");
    let model = a.model.clone();
    let eval = Evaluator::new(model.clone());
    let x0 = eval.initial_state();
    let mut sim = Simulator::new(eval, x0, 0.01, "rk4", &SolverSettings::default()).unwrap();
    let logger = McapLogger::create(&path, &model, &LogInfo::default()).unwrap();
    let mut samples: Vec<[Vec<f64>; 4]> = Vec::new();
    let mut times = Vec::new();
    let base = model.initial.inputs.clone();
    let sched = Schedule::default();
    if threaded {
        let mut log = ThreadedLogger::new(logger, &model);
        run(&mut sim, 0.3, &base, &sched, 1, &mut |s| {
            times.push(s.t);
            samples.push([s.x.to_vec(), s.y.to_vec(), s.u.to_vec(), s.loads.to_vec()]);
            log.log(s)
        })
        .unwrap();
        log.finish().unwrap();
    } else {
        let mut log = logger;
        run(&mut sim, 0.3, &base, &sched, 1, &mut |s| {
            times.push(s.t);
            samples.push([s.x.to_vec(), s.y.to_vec(), s.u.to_vec(), s.loads.to_vec()]);
            log.log(s)
        })
        .unwrap();
        log.finish().unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    let sets: [&Signals; 4] = [&model.states, &model.outputs, &model.inputs, &model.loads];
    assert!(
        sets.iter()
            .any(|s| s.signals.iter().any(|x| x.name.contains('.'))),
        "{aircraft}: the test needs dotted names"
    );
    let mut seen = [0usize; 4];
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let Some(ti) = TOPICS.iter().position(|t| *t == m.channel.topic) else {
            continue;
        };
        let n = seen[ti];
        seen[ti] += 1;
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        keys_without_dots(&v, &m.channel.topic);
        assert_eq!(v["t"].as_f64().unwrap(), times[n]);
        assert_eq!(leaves(&v), sets[ti].len() + 1, "{}", m.channel.topic);
        for (s, want) in sets[ti].signals.iter().zip(&samples[n][ti]) {
            let got =
                at(&v, &s.name).unwrap_or_else(|| panic!("{}: no `{}`", m.channel.topic, s.name));
            if want.is_finite() {
                assert_eq!(
                    got.as_f64().unwrap().to_bits(),
                    want.to_bits(),
                    "{}",
                    s.name
                );
            } else {
                assert!(got.is_null(), "{}", s.name);
            }
        }
        // The schema has the same nesting, each signal with its unit.
        let schema: Value =
            serde_json::from_slice(&m.channel.schema.as_ref().unwrap().data).unwrap();
        for s in &sets[ti].signals {
            let mut p = &schema;
            for k in s.name.split('.') {
                p = &p["properties"][k];
            }
            assert_eq!(p["description"], format!("unit: {}", s.unit), "{}", s.name);
        }
    }
    assert_eq!(seen, [times.len(); 4]);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut formats = Vec::new();
    for i in &summary.metadata_indexes {
        let md = mcap::read::metadata(&bytes, i).unwrap();
        formats.push(md.metadata["log_format"].clone());
    }
    assert_eq!(formats, [LOG_FORMAT.to_string(), LOG_FORMAT.to_string()]);
    assert_eq!(LOG_FORMAT, 2);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_signal_is_a_nested_field_with_its_unit() {
    check_aircraft("tests/fixtures/small.toml", false);
    check_aircraft("tests/fixtures/small.toml", true);
    let transport = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../aircraft/transport.toml");
    if transport.exists() {
        check_aircraft("aircraft/transport.toml", true);
    }
}

#[test]
fn a_signal_named_like_a_group_is_refused_before_the_file_exists() {
    let a = loaded("tests/fixtures/small.toml");
    let group = a
        .model
        .outputs
        .signals
        .iter()
        .find_map(|s| s.name.split_once('.').map(|(g, _)| g.to_string()))
        .expect("small.toml has a dotted output");
    let member = a
        .model
        .outputs
        .signals
        .iter()
        .find(|s| s.name.starts_with(&format!("{group}.")))
        .unwrap()
        .name
        .clone();
    let mut m = (*a.model).clone();
    m.outputs.push(group.clone(), "rad");
    let d = dir("collision");
    let path = d.join("run.mcap");
    let e = McapLogger::create(&path, &m, &LogInfo::default()).unwrap_err();
    assert!(matches!(e, Error::Log { .. }), "{e}");
    let want = format!(
        "log {}: signals `{member}` and `{group}` on /outputs collide: `{group}` is also the group of `{member}`",
        path.display()
    );
    assert!(e.to_string().starts_with(&want), "{e}\nwanted: {want}");
    assert!(!path.exists() && !partial_path(&path).exists());
    assert!(flexair_core::log::check_signal_names(&path, &m).is_err());
    assert!(flexair_core::log::check_signal_names(&path, &a.model).is_ok());
    let _ = std::fs::remove_dir_all(&d);
}
