//! flexair side of the SciPy/NumPy comparison (`bench/compare/compare.py`, issue 5). Not part
//! of the test suite: a benchmark harness that prints JSON for the Python script.
//!
//! The problem is the synthetic aircraft `flexair_core::synthetic::aircraft_toml(n, 4)`
//! (13 + 2n + 4 (n + 1) + 2 states) from its initial state with the first mode displaced
//! (eta = 0.05) and the initial inputs held.
//!
//! ```text
//! cargo build --release -p flexair-core --example compare
//! compare --modes N --dump-toml                  # the aircraft file
//! compare --modes N --dump-rhs                   # {state_names, x0, u0, f0, x1, f1}
//! compare --modes N --rhs-only                   # {n_states, rhs_s, calls}
//! compare --modes N --solver NAME --dt S --duration S [--rtol R --atol A]
//!         [--sample S] [--reps K]                # {n_states, solver, wall_s, ...}
//! ```
//!
//! Integration uses `Simulator::step` once per output interval `dt` (for adaptive solvers the
//! interval is only a logging grid). Only the stepping loop is timed, best of `--reps`
//! repetitions; states are sampled every `--sample` seconds (default 0.1) on the grid.

use flexair_core::dynamics::Evaluator;
use flexair_core::integrate::SolverSettings;
use flexair_core::ode::OdeSystem;
use flexair_core::sim::Simulator;
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

/// Displacement of the first elastic mode added to the initial state.
const ETA0: f64 = 0.05;

#[derive(Debug)]
struct Args {
    modes: usize,
    solver: String,
    dt: f64,
    duration: f64,
    rtol: f64,
    atol: f64,
    sample: f64,
    reps: usize,
    dump_toml: bool,
    dump_rhs: bool,
    rhs_only: bool,
}

fn parse_args() -> Args {
    let mut a = Args {
        modes: 5,
        solver: "rk4".into(),
        dt: 1e-3,
        duration: 1.0,
        rtol: 1e-6,
        atol: 1e-9,
        sample: 0.1,
        reps: 3,
        dump_toml: false,
        dump_rhs: false,
        rhs_only: false,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let value = |i: usize| -> &str {
        argv.get(i + 1)
            .unwrap_or_else(|| fail(&format!("{} needs a value", argv[i])))
    };
    let num = |i: usize| -> f64 {
        value(i)
            .parse()
            .unwrap_or_else(|_| fail(&format!("{}: expected a number", argv[i])))
    };
    while i < argv.len() {
        match argv[i].as_str() {
            "--modes" => a.modes = num(i) as usize,
            "--solver" => a.solver = value(i).to_string(),
            "--dt" => a.dt = num(i),
            "--duration" => a.duration = num(i),
            "--rtol" => a.rtol = num(i),
            "--atol" => a.atol = num(i),
            "--sample" => a.sample = num(i),
            "--reps" => a.reps = (num(i) as usize).max(1),
            "--dump-toml" => {
                a.dump_toml = true;
                i += 1;
                continue;
            }
            "--dump-rhs" => {
                a.dump_rhs = true;
                i += 1;
                continue;
            }
            "--rhs-only" => {
                a.rhs_only = true;
                i += 1;
                continue;
            }
            other => fail(&format!("unknown argument `{other}`")),
        }
        i += 2;
    }
    a
}

fn fail(msg: &str) -> ! {
    eprintln!("compare: {msg}");
    std::process::exit(2)
}

fn main() {
    let args = parse_args();
    let text = flexair_core::synthetic::aircraft_toml(args.modes, 4);
    if args.dump_toml {
        print!("{text}");
        return;
    }
    let model = flexair_core::load_aircraft_str(
        "synthetic.toml",
        &text,
        flexair_core::spec::load::Format::Toml,
    )
    .unwrap_or_else(|e| fail(&e.to_string()))
    .model;
    let mut eval = Evaluator::new(model.clone());
    let mut x0 = eval.initial_state();
    if args.modes > 0 {
        x0[model.layout.blocks.eta.start] += ETA0;
    }
    let u0 = model.initial.inputs.clone();
    let n = model.n_states();

    if args.dump_rhs {
        let mut f0 = vec![0.0; n];
        eval.rhs(0.0, &x0, &u0, &mut f0);
        // A second, generic state: every component moved (rates, sideslip, a non-unit
        // quaternion), so that terms that vanish at x0 are checked too.
        let x1: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.01 * (1.7 * i as f64 + 0.3).sin() * v.abs().max(1.0))
            .collect();
        let mut f1 = vec![0.0; n];
        eval.rhs(0.0, &x1, &u0, &mut f1);
        let out = json!({
            "state_names": model.states.names(),
            "input_names": model.inputs.names(),
            "x0": x0, "u0": u0, "f0": f0, "x1": x1, "f1": f1,
        });
        println!("{out}");
        return;
    }

    if args.rhs_only {
        let mut dx = vec![0.0; n];
        // Calibrate to ~0.2 s per repetition, then keep the best of five.
        let mut calls = 1000usize;
        loop {
            let t = Instant::now();
            for i in 0..calls {
                eval.rhs(i as f64, black_box(&x0), &u0, &mut dx);
                black_box(&dx);
            }
            if t.elapsed().as_secs_f64() > 0.05 || calls > 100_000_000 {
                break;
            }
            calls *= 4;
        }
        calls *= 4;
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            for i in 0..calls {
                eval.rhs(i as f64, black_box(&x0), &u0, &mut dx);
                black_box(&dx);
            }
            best = best.min(t.elapsed().as_secs_f64() / calls as f64);
        }
        let out = json!({"n_states": n, "rhs_s": best, "calls": calls});
        println!("{out}");
        return;
    }

    let settings = SolverSettings {
        rtol: args.rtol,
        atol: args.atol,
        ..SolverSettings::default()
    };
    let n_steps = (args.duration / args.dt).round() as usize;
    let every = ((args.sample / args.dt).round() as usize).max(1);
    let mut best = f64::INFINITY;
    let mut result = None;
    for _ in 0..args.reps {
        let mut sim = Simulator::new(
            Evaluator::new(model.clone()),
            x0.clone(),
            args.dt,
            &args.solver,
            &settings,
        )
        .unwrap_or_else(|e| fail(&e.to_string()));
        let mut times = Vec::with_capacity(n_steps / every + 2);
        let mut states: Vec<Vec<f64>> = Vec::with_capacity(n_steps / every + 2);
        times.push(0.0);
        states.push(x0.clone());
        let t = Instant::now();
        for k in 1..=n_steps {
            sim.step(&u0).unwrap_or_else(|e| fail(&e.to_string()));
            if k % every == 0 {
                times.push(k as f64 * args.dt);
                states.push(sim.state().to_vec());
            }
        }
        let wall = t.elapsed().as_secs_f64();
        if wall < best {
            best = wall;
        }
        result = Some((times, states, sim.state().to_vec(), sim.stats()));
    }
    let (times, states, final_state, stats) = result.expect("at least one repetition");
    let out = json!({
        "n_states": n,
        "solver": args.solver,
        "dt": args.dt,
        "duration": n_steps as f64 * args.dt,
        "wall_s": best,
        "reps": args.reps,
        "steps": stats.steps,
        "rejected_steps": stats.rejected_steps,
        "rhs_evals": stats.rhs_evals,
        "jacobian_evals": stats.jacobian_evals,
        "lu_factorizations": stats.lu_factorizations,
        "final_state": final_state,
        "sample_times": times,
        "samples": states,
    });
    println!("{out}");
}
