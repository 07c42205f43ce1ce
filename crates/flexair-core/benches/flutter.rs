//! Flutter sweep benchmarks (issue 7): a 200-point free-free sweep of the example transport
//! (32 analysed states: trim, linearize, eigen, tracking per point, plus the onset bisection of
//! the closed loop), and 200-point clamped sweeps of a synthetic 100-mode, 4-lag Roger model
//! ([`flexair_core::synthetic::aircraft_toml`]: 13 rigid + 200 modal + 404 lag + 2 subsystem
//! states, 606 analysed when clamped) on one thread and on all cores, each with the dense and
//! with the decoupled eigensolver (`flutter::decouple`), and (criterion) a 50-point sweep of
//! it and one eigendecomposition of its 606 x 606 matrix at 100 m/s, dense and decoupled.
//!
//! `cargo bench -p flexair-core --bench flutter`; the first lines printed are single timed runs.
//!
//! Under `cargo test --all-targets` (no `--bench` argument) criterion runs each function once
//! in an unoptimised build; there the bench only checks that it still runs, on 3-point sweeps
//! of the transport and of a 4-mode synthetic model, and skips the timed runs.

use criterion::{Criterion, criterion_group, criterion_main};
use flexair_core::flutter::{self, Eigensolver, FlutterOptions, SweepParameter};
use flexair_core::spec::load::Format;
use flexair_core::{LoadedAircraft, load_aircraft_str};
use std::hint::black_box;
use std::time::Instant;

fn transport(law: bool) -> LoadedAircraft {
    let mut text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../aircraft/transport.toml"
    ))
    .unwrap();
    if law {
        text = text.replace(
            "\n[initial]",
            "\n[[control_laws]]\nname = \"q_damper\"\noutput = \"cockpit_gyro.q\"\ncommand = \"elevator\"\ngain = 0.9\n\n[initial]",
        );
    }
    load_aircraft_str("transport.toml", &text, Format::Toml).unwrap()
}

/// True under `cargo bench` (criterion gets `--bench`), false under `cargo test --benches`.
fn bench_mode() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn synthetic(modes: usize) -> LoadedAircraft {
    let text = flexair_core::synthetic::aircraft_toml(modes, 4);
    load_aircraft_str("synthetic.toml", &text, Format::Toml).unwrap()
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

fn once(name: &str, f: impl Fn() -> flutter::FlutterResult) {
    let t = Instant::now();
    let r = f();
    println!(
        "{name}: {:.3} s ({} points, {} analysed states, {} tracked modes, {} onsets)",
        t.elapsed().as_secs_f64(),
        r.points.len(),
        r.states.len(),
        r.modes.len(),
        r.instabilities.len()
    );
}

fn bench(c: &mut Criterion) {
    let open = transport(false);
    let closed = transport(true);
    let full = bench_mode();
    let syn = synthetic(if full { 100 } else { 4 });
    let (n200, n50) = if full { (200, 50) } else { (3, 3) };
    let v_transport = linspace(170.0, 265.0, n200);
    let v_syn = linspace(50.0, 150.0, n200);
    let v_syn50 = linspace(50.0, 150.0, n50);
    let free = FlutterOptions::at_altitude(10_000.0);
    let one = FlutterOptions {
        threads: 1,
        ..free.clone()
    };
    let clamped = FlutterOptions {
        clamped: true,
        ..FlutterOptions::at_altitude(3000.0)
    };
    let clamped1 = FlutterOptions {
        threads: 1,
        ..clamped.clone()
    };
    let p = SweepParameter::Airspeed;
    if full {
        once(
            "transport 200 points free-free, open loop, 1 thread",
            || flutter::sweep(&open, &p, &v_transport, &one).unwrap(),
        );
        once(
            "transport 200 points free-free, closed loop (onset bisection), all cores",
            || flutter::sweep(&closed, &p, &v_transport, &free).unwrap(),
        );
        for (name, solver) in [
            ("dense", Eigensolver::Dense),
            ("decoupled", Eigensolver::Decoupled),
        ] {
            for (threads, opts) in [("1 thread", &clamped1), ("all cores", &clamped)] {
                let o = FlutterOptions {
                    eigensolver: solver,
                    ..opts.clone()
                };
                once(
                    &format!("synthetic 100 modes x 4 lags, 200 points clamped, {threads}, {name}"),
                    || flutter::sweep(&syn, &p, &v_syn, &o).unwrap(),
                );
            }
        }
    }
    let mut g = c.benchmark_group("flutter");
    g.sample_size(10);
    g.bench_function("transport_200pt_free_free_open_1thread", |b| {
        b.iter(|| black_box(flutter::sweep(&open, &p, &v_transport, &one).unwrap()))
    });
    g.bench_function("transport_200pt_free_free_closed_loop", |b| {
        b.iter(|| black_box(flutter::sweep(&closed, &p, &v_transport, &free).unwrap()))
    });
    g.bench_function("synthetic_100modes_4lags_50pt_clamped", |b| {
        b.iter(|| black_box(flutter::sweep(&syn, &p, &v_syn50, &clamped).unwrap()))
    });
    // One decomposition of the analysed matrix (606 x 606 at 100 modes), cold start.
    let sys = flutter::point_system(&syn.model, 100.0, &clamped1, None).unwrap();
    g.bench_function("synthetic_100modes_eigen_dense", |b| {
        b.iter(|| black_box(flexair_core::linearize::eigen(&sys.a, sys.n()).unwrap()))
    });
    g.bench_function("synthetic_100modes_eigen_decoupled", |b| {
        b.iter(|| {
            black_box(flutter::decouple::eigen(&sys.a, sys.n(), &sys.lag, None).unwrap());
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
