//! Quick timing of one RHS evaluation of an aircraft file (for profiling with perf).
//! `cargo run --release -p flexair-core --example rhs_timing -- aircraft/transport.toml`, or
//! `-- synthetic:100` for the 100-mode, 4-lag synthetic model; an optional second argument sets
//! the number of evaluations. With `FLEXAIR_RK4_STEPS=1` set, whole RK4 steps (dt = 1 ms) of the
//! simulator are timed instead.

use flexair_core::ode::OdeSystem;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tests/fixtures/small.toml".into());
    // FLEXAIR_PAD=seed: a different heap layout (blocks of random sizes allocated, half of
    // them freed) before loading, to sample how the timing depends on where things land.
    let _pad: Vec<Vec<u8>> = match std::env::var("FLEXAIR_PAD")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
    {
        Some(seed) => {
            let mut r = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let mut next = move || {
                r = r
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (r >> 33) as usize
            };
            let n = 20 + next() % 200;
            let mut v: Vec<Vec<u8>> = (0..n).map(|_| vec![1u8; 8 + next() % 1500]).collect();
            v.retain(|_| next() % 2 == 0);
            v
        }
        None => Vec::new(),
    };
    let loaded = if let Some(n) = path.strip_prefix("synthetic:") {
        let n: usize = n.parse().unwrap_or(100);
        let text = flexair_core::synthetic::aircraft_toml(n, 4);
        flexair_core::load_aircraft_str(
            "synthetic.toml",
            &text,
            flexair_core::spec::load::Format::Toml,
        )
    } else {
        flexair_core::load_aircraft(std::path::Path::new(&path))
    }
    .unwrap_or_else(|e| panic!("{e}"));
    let m = loaded.model.clone();
    let mut e = flexair_core::dynamics::Evaluator::new(m.clone());
    let x = e.initial_state();
    let u = m.initial.inputs.clone();
    let mut dx = vec![0.0; m.n_states()];
    // Optional second argument: the number of evaluations (small for callgrind).
    let n = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(if m.n_states() > 200 {
            20_000
        } else {
            2_000_000
        });
    if std::env::var_os("FLEXAIR_RK4_STEPS").is_some() {
        // RK4 steps of the simulator at dt = 1 ms instead of bare evaluations.
        let mut s = flexair_core::sim::Simulator::new(e, x, 0.001, "rk4", &Default::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let t0 = std::time::Instant::now();
        for _ in 0..n {
            s.step(&u).unwrap_or_else(|e| panic!("{e}"));
        }
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{} states: {:.1} ns per RK4 step, {:.0} steps/s",
            m.n_states(),
            dt / n as f64 * 1e9,
            n as f64 / dt
        );
        return;
    }
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        e.rhs(i as f64, &x, &u, &mut dx);
        acc += dx[7];
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{} states: {:.1} ns per rhs ({acc:.3})",
        m.n_states(),
        dt / n as f64 * 1e9
    );
}
