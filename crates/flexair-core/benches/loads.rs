//! Load-case benchmarks (issue 13, docs/load-cases.md):
//!
//! - `turbulence`: the frequency response of 24 load outputs (4 stations x 6 components) to 2
//!   delayed gust columns at 1 000 frequencies for the 606-state analysed matrix of the
//!   synthetic 100-mode, 4-lag model at 100 m/s ([`flexair_core::flutter::point_system`]),
//!   through the modal form (one eigendecomposition, then O(p n m) per frequency: the whole
//!   [`flexair_core::turbulence_loads::analyse`]) and, beside it, the dense complex LU per
//!   frequency ([`flexair_core::freqresp::dense_response`], timed over 10 frequencies and
//!   scaled to 1 000);
//! - `gust_family`: a CS-25 family of 20 gradients, up and down, 10 s each at 1 ms with RK4,
//!   on the example flexible transport, on all cores (a single timed run, printed).
//!
//! `cargo bench -p flexair-core --bench loads`. Under `cargo test --all-targets` (no `--bench`
//! argument) each runs once on small sizes (a 4-mode synthetic model, 2 gradients of 0.05 s).

use criterion::{Criterion, criterion_group, criterion_main};
use flexair_core::components::wind::TurbulenceModel;
use flexair_core::flutter::{self, FlutterOptions};
use flexair_core::freqresp::{StateSpace, dense_response};
use flexair_core::gust_family::{self, GustAmplitude, GustFamily};
use flexair_core::run::TrimTargets;
use flexair_core::sim::scenario::{Cs25Spec, EnvironmentSpec};
use flexair_core::spec::load::Format;
use flexair_core::turbulence_loads::{FrequencyGrid, TurbulenceSetup, analyse};
use flexair_core::{LoadedAircraft, load_aircraft_str};
use std::hint::black_box;
use std::time::Instant;

fn bench_mode() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn transport() -> LoadedAircraft {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../aircraft/transport.toml"
    ))
    .unwrap();
    load_aircraft_str("transport.toml", &text, Format::Toml).unwrap()
}

fn bench(c: &mut Criterion) {
    let full = bench_mode();
    // --- Turbulence: the 606-state analysed matrix of the synthetic model.
    let syn = load_aircraft_str(
        "synthetic.toml",
        &flexair_core::synthetic::aircraft_toml(if full { 100 } else { 4 }, 4),
        Format::Toml,
    )
    .unwrap();
    let opts = FlutterOptions {
        clamped: true,
        threads: 1,
        ..FlutterOptions::at_altitude(3000.0)
    };
    let sys = flutter::point_system(&syn.model, 100.0, &opts, None).unwrap();
    let n = sys.n();
    let (m, p) = (2, 24);
    // Deterministic B (2 gust columns) and C (24 load rows) with entries on every state.
    let b: Vec<f64> = (0..n * m)
        .map(|k| ((k * 7919) % 1000) as f64 / 1000.0 - 0.5)
        .collect();
    let cm: Vec<f64> = (0..p * n)
        .map(|k| ((k * 104_729) % 1000) as f64 / 1000.0 - 0.5)
        .collect();
    let d = vec![0.0; p * m];
    let ss = StateSpace {
        n,
        m,
        p,
        a: &sys.a,
        b: &b,
        c: &cm,
        d: &d,
    };
    let setup = TurbulenceSetup {
        model: TurbulenceModel::VonKarman,
        scale_length_m: 762.0,
        component: 2,
        airspeed: 100.0,
        grid: FrequencyGrid {
            start_hz: 0.01,
            stop_hz: 50.0,
            n: 1000,
        },
        columns: vec![(0, 0.0), (1, 0.2)],
        outputs: (0..p).collect(),
        u_sigma: 1.0,
    };
    let y0 = vec![0.0; p];
    let t = Instant::now();
    let r = analyse(&ss, &y0, &setup).unwrap();
    let modal = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let dense_freqs = 10;
    for k in 0..dense_freqs {
        black_box(dense_response(&ss, 0.1 + k as f64).unwrap());
    }
    let dense = t.elapsed().as_secs_f64() * 1000.0 / dense_freqs as f64;
    println!(
        "turbulence: {n} states, {p} outputs, {m} gust columns, 1000 frequencies: modal {modal:.3} s ({}; check error {:.1e}); dense LU per frequency {dense:.1} s (10 frequencies timed, scaled to 1000); ratio {:.0}",
        r.method,
        r.modal_check_error.unwrap_or(f64::NAN),
        dense / modal
    );
    let mut g = c.benchmark_group("loads");
    g.sample_size(10);
    g.bench_function("turbulence_606_states_1000_frequencies_modal", |bch| {
        bch.iter(|| black_box(analyse(&ss, &y0, &setup).unwrap()))
    });
    g.bench_function("turbulence_606_states_one_frequency_dense", |bch| {
        bch.iter(|| black_box(dense_response(&ss, 3.0).unwrap()))
    });
    g.finish();

    // --- Gust family on the transport.
    let ac = transport();
    let data = Cs25Spec {
        z_mo_m: 12_500.0,
        mlw_kg: 190_000.0,
        mtow_kg: 275_000.0,
        mzfw_kg: 180_000.0,
        vc_eas_m_s: None,
        vd_eas_m_s: None,
    };
    let (ng, dur) = if full { (20, 10.0) } else { (2, 0.05) };
    let fam = GustFamily::new(
        GustFamily::gradients(9.0, 107.0, ng),
        GustAmplitude::Cs25(data),
    );
    let fam = GustFamily {
        duration_s: dur,
        ..fam
    };
    let targets = TrimTargets {
        airspeed: Some(240.0),
        altitude: Some(10_000.0),
        ..TrimTargets::default()
    };
    let env = EnvironmentSpec::default();
    let steady = flexair_core::run::steady_environment(&env).unwrap();
    let op = flexair_core::run::trim_in(&ac.model, &targets, &steady).unwrap();
    let channels = gust_family::station_channels(&ac.model);
    let t = Instant::now();
    let r = gust_family::run_family(&ac.model, &env, &op.x, &op.u, &fam, &channels).unwrap();
    println!(
        "gust family: {} gusts x {dur} s at 1 ms (rk4), {} channels, all cores: {:.3} s wall (trim excluded); nz {:.3} .. {:.3}",
        r.cases.len(),
        channels.len() + 1,
        t.elapsed().as_secs_f64(),
        r.nz.min,
        r.nz.max
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
