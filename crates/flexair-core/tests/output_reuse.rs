//! The output evaluation's derivatives as the next step's first stage, and the other savings
//! of the output path (docs/benchmarks.md, *Gust family*): each must leave every number
//! bit-identical to the plain path.
//!
//! - A step right after `Simulator::evaluate_outputs` with the same inputs takes f(t, x, u)
//!   from that evaluation (explicit Runge-Kutta methods: c_1 = 0): the trajectory equals, bit
//!   for bit, the one stepped without any output evaluation, with one right-hand-side
//!   evaluation fewer per such step; with other inputs, or with residualized modes (whose
//!   Newton solve starts from the last solution), nothing is reused.
//! - The zones and sensors sample the wind field once per distinct body x: the same gust
//!   family with the sampling index removed (every zone and sensor sampled on its own) gives
//!   the same JSON.

use flexair_core::dynamics::Evaluator;
use flexair_core::gust_family::{self, GustAmplitude, GustFamily};
use flexair_core::model::Model;
use flexair_core::run::TrimTargets;
use flexair_core::sim::scenario::{Cs25Spec, EnvironmentSpec};
use flexair_core::sim::{Schedule, Simulator, run};
use std::path::Path;
use std::sync::Arc;

fn transport_text() -> String {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    std::fs::read_to_string(Path::new(root).join("aircraft/transport.toml")).unwrap()
}

fn model_of(text: &str) -> Arc<Model> {
    flexair_core::load_aircraft_str(
        "transport.toml",
        text,
        flexair_core::spec::load::Format::Toml,
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .model
}

/// An elevator doublet and a throttle step, so that the inputs change during the run.
fn schedule(m: &Model) -> Schedule {
    let specs = [
        "elevator:doublet:start_s=0.01,duration_s=0.02,amplitude_deg=2",
        "throttle:step:start_s=0.03,amplitude=0.1",
    ]
    .map(|s| flexair_core::sim::schedule::parse_cli_signal(s).unwrap());
    Schedule::build(&specs, &m.inputs.names(), "inputs").unwrap()
}

/// Final state and right-hand-side count of `n` steps, outputs sampled every `every` steps.
fn stepped(m: &Arc<Model>, solver: &str, n: usize, every: usize) -> (Vec<f64>, u64) {
    let e = Evaluator::new(Arc::clone(m));
    let x0 = e.initial_state();
    let dt = 0.001;
    let mut sim = Simulator::new(e, x0, dt, solver, &Default::default()).unwrap();
    let u0 = m.initial.inputs.clone();
    let r = run(
        &mut sim,
        n as f64 * dt,
        &u0,
        &schedule(m),
        every,
        &mut |_| Ok(()),
    )
    .unwrap();
    (sim.state().to_vec(), r.stats.rhs_evals)
}

#[test]
fn steps_after_an_output_sample_reuse_its_derivatives_bit_for_bit() {
    let m = model_of(&transport_text());
    let n = 60;
    for (solver, stages) in [("euler", 1u64), ("heun", 2), ("rk4", 4)] {
        // Sampled at step 0 and at the end only: one reused first stage (step 0).
        let (x_plain, rhs_plain) = stepped(&m, solver, n, 1_000_000);
        assert_eq!(rhs_plain, stages * n as u64 - 1, "{solver}");
        // Sampled every step: every step reuses its first stage.
        let (x_every, rhs_every) = stepped(&m, solver, n, 1);
        assert_eq!(rhs_every, (stages - 1) * n as u64, "{solver}");
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&x_plain),
            bits(&x_every),
            "{solver}: trajectories differ"
        );
    }
}

#[test]
fn other_inputs_after_the_sample_are_not_served_the_stale_derivatives() {
    let m = model_of(&transport_text());
    let e = Evaluator::new(Arc::clone(&m));
    let x0 = e.initial_state();
    let u0 = m.initial.inputs.clone();
    let mut u1 = u0.clone();
    u1[m.inputs.index("elevator").unwrap()] += 0.02;
    let mut a = Simulator::new(e.clone(), x0.clone(), 0.001, "rk4", &Default::default()).unwrap();
    let mut b = Simulator::new(e, x0, 0.001, "rk4", &Default::default()).unwrap();
    a.evaluate_outputs(&u0).unwrap();
    a.step(&u1).unwrap();
    b.step(&u1).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(a.stats().rhs_evals, 4);
    // A change of the evaluator between the sample and the step (here: the wind) too.
    let mut c = a;
    c.evaluate_outputs(&u1).unwrap();
    c.evaluator_mut().env.wind_n = [0.0, 0.0, 3.0].into();
    c.step(&u1).unwrap();
    assert_eq!(c.stats().rhs_evals, 8);
}

#[test]
fn residualized_modes_keep_their_own_first_stage() {
    let text = transport_text().replace(
        "name = \"anti_wing_torsion_1\"\n",
        "name = \"anti_wing_torsion_1\"\ntreatment = \"residualized\"\n",
    );
    let m = model_of(&text);
    assert!(!m.structure.residualized.is_empty());
    let (_, rhs) = stepped(&m, "rk4", 20, 1);
    assert_eq!(rhs, 4 * 20, "no evaluation reused with residualized modes");
}

#[test]
fn the_wind_is_sampled_once_per_distinct_x_with_the_same_results() {
    let indexed = model_of(&transport_text());
    let z = &indexed.zones;
    // Seven zones in left/right pairs at four body x, plus the sensors' points.
    assert_eq!(z.zones.len(), 7);
    assert!(z.sample_x.len() < z.zones.len() + z.sensor_x.len());
    for (zone, &i) in z.zones.iter().zip(&z.zone_sample) {
        assert_eq!(zone.position_b.x.to_bits(), z.sample_x[i].to_bits());
    }
    for (&x, &i) in z.sensor_x.iter().zip(&z.sensor_sample) {
        assert_eq!(x.to_bits(), z.sample_x[i].to_bits());
    }
    let mut plain = (*indexed).clone();
    plain.zones.zone_sample.clear();
    plain.zones.sensor_sample.clear();
    assert!(!plain.zones.samples_indexed());
    let plain = Arc::new(plain);

    let family = GustFamily {
        duration_s: 0.6,
        threads: 1,
        ..GustFamily::new(
            GustFamily::gradients(9.0, 30.0, 2),
            GustAmplitude::Cs25(Cs25Spec {
                z_mo_m: 12_500.0,
                mlw_kg: 190_000.0,
                mtow_kg: 275_000.0,
                mzfw_kg: 180_000.0,
                vc_eas_m_s: None,
                vd_eas_m_s: None,
            }),
        )
    };
    let targets = TrimTargets {
        airspeed: Some(240.0),
        altitude: Some(10_000.0),
        ..TrimTargets::default()
    };
    let env = EnvironmentSpec::default();
    let steady = flexair_core::run::steady_environment(&env).unwrap();
    let op = flexair_core::run::trim_in(&indexed, &targets, &steady).unwrap();
    let result = |m: &Arc<Model>| {
        let channels = gust_family::station_channels(m);
        let r = gust_family::run_family(m, &env, &op.x, &op.u, &family, &channels).unwrap();
        serde_json::to_string(&r).unwrap()
    };
    let (a, b) = (result(&indexed), result(&plain));
    assert!(a.contains("wing_root_r"));
    assert_eq!(a, b);
}
