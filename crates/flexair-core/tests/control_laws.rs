//! Control laws in the aircraft file (issue 7): realisation, closed-loop effect, bad input.

use flexair_core::Error;
use flexair_core::dynamics::Evaluator;
use flexair_core::linearize::{linearize, modal_analysis};
use flexair_core::spec::load::Format;
use flexair_core::trim::{TrimRequest, TrimSettings, trim};

fn fixture() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/fixtures/small.toml"
    ))
    .unwrap()
}

fn with_law(law: &str) -> String {
    fixture().replace("[initial]", &format!("[[control_laws]]\n{law}\n[initial]"))
}

fn load(text: &str) -> Result<flexair_core::LoadedAircraft, Error> {
    flexair_core::load_aircraft_str("t.toml", text, Format::Toml)
}

#[test]
fn transfer_function_is_realised_in_controllable_canonical_form() {
    // v = (2 s + 3) / (s^2 + 4 s + 5) q, elevator command += g v; first-order actuator tau.
    let g = 0.7;
    let m = load(&with_law(&format!(
        "name = \"pd\"\noutput = \"nose_gyro.q\"\ncommand = \"elevator\"\ngain = {g}\nnumerator = [2.0, 3.0]\ndenominator = [1.0, 4.0, 5.0]"
    )))
    .unwrap()
    .model;
    assert_eq!(
        m.states.index("law.pd.x1"),
        Some(m.layout.blocks.laws.start)
    );
    let mut e = Evaluator::new(m.clone());
    let op = trim(
        &mut e,
        &TrimRequest::level(100.0, 3000.0),
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    let lin = linearize(&mut e, &op.x, &op.u).unwrap();
    let n = lin.n();
    let ix = |s: &str| lin.states.index(s).unwrap();
    let a = |r: &str, c: &str| lin.a[ix(r) * n + ix(c)];
    let close = |x: f64, y: f64| (x - y).abs() < 1e-8 * y.abs().max(1.0);
    assert!(close(a("law.pd.x1", "law.pd.x2"), 1.0));
    assert!(close(a("law.pd.x2", "law.pd.x1"), -5.0));
    assert!(close(a("law.pd.x2", "law.pd.x2"), -4.0));
    // The gyro at the nose reads q plus the elastic pitch rate psi_y eta_dot (psi_y = 0.01).
    assert!(close(a("law.pd.x2", "q"), 1.0));
    assert!(close(a("law.pd.x2", "eta_dot.bending_1"), 0.01));
    let tau = 0.05;
    assert!(close(a("surface.elevator", "law.pd.x1"), g * 3.0 / tau));
    assert!(close(a("surface.elevator", "law.pd.x2"), g * 2.0 / tau));
    // At the trim (q = 0) the law state is at rest.
    for i in m.layout.blocks.laws.clone() {
        assert!(op.dx[i].abs() < 1e-12);
    }
}

#[test]
fn pitch_rate_damper_on_the_cockpit_gyro_damps_the_short_period() {
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../aircraft/transport.toml"
    ))
    .unwrap();
    let damping = |gain: f64| {
        let text = base.replace(
            "\n[initial]",
            &format!("\n[[control_laws]]\nname = \"q_damper\"\noutput = \"cockpit_gyro.q\"\ncommand = \"elevator\"\ngain = {gain}\n\n[initial]"),
        );
        let m = load(&text).unwrap_or_else(|e| panic!("{e}")).model;
        let mut e = Evaluator::new(m.clone());
        let op = trim(
            &mut e,
            &TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z),
            &TrimSettings::default(),
            None,
        )
        .unwrap();
        let lin = linearize(&mut e, &op.x, &op.u).unwrap();
        let modes = modal_analysis(&m, &lin).unwrap();
        modes
            .iter()
            .find(|x| x.mode == "short period")
            .unwrap_or_else(|| panic!("{modes:#?}"))
            .damping_ratio
    };
    let open = damping(0.0);
    let closed = damping(0.5);
    eprintln!(
        "short-period damping: open loop {open:.3}, q damper K = 0.5 rad/(rad/s): {closed:.3}"
    );
    // Elevator trailing edge down (positive) pitches nose down: positive gain on q damps.
    assert!(closed > open + 0.1, "{open} -> {closed}");
}

#[test]
fn bad_control_laws_are_clear_errors() {
    let cases = [
        (
            "name = \"a\"\noutput = \"nose_gyro.w\"\ncommand = \"elevator\"\ngain = 1.0",
            "control_laws[0].output",
            "unknown output",
        ),
        (
            "name = \"a\"\noutput = \"nose_gyro.q\"\ncommand = \"elevator\"\ngain = 1.0\nnumerator = [1.0, 0.0, 0.0]\ndenominator = [1.0, 2.0]",
            "control_laws[0].numerator",
            "not proper",
        ),
        (
            "name = \"a\"\noutput = \"cg_accel.az\"\ncommand = \"elevator\"\ngain = 1.0",
            "control_laws[0].output",
            "algebraic loop",
        ),
        (
            "name = \"a\"\noutput = \"nose_gyro.q\"\ncommand = \"aileron\"\ngain = 1.0",
            "control_laws[0].command",
            "no actuator",
        ),
        (
            "name = \"a\"\noutput = \"nose_gyro.q\"\ncommand = \"flap\"\ngain = 1.0",
            "control_laws[0].command",
            "unknown input",
        ),
        (
            "name = \"a\"\noutput = \"nose_gyro.q\"\ncommand = \"elevator\"\ngain = 1.0\ndenominator = [0.0]",
            "control_laws[0].denominator",
            "must not be zero",
        ),
    ];
    for (law, path, msg) in cases {
        let Err(Error::Config(e)) = load(&with_law(law)) else {
            panic!("{law} loaded")
        };
        assert!(
            e.diagnostics
                .iter()
                .any(|d| d.path == path && d.message.contains(msg) && d.line > 0),
            "{path}: {msg}\n{e}"
        );
    }
}
