//! `[[control_laws]]`: the fed-back outputs, the commands, and the controllable canonical
//! realisation of each transfer function (docs/physics.md, *Control laws*).

use super::{Ctx, Layouts, unique};
use crate::model::{
    Actuator, Actuators, ControlLaw, ControlLaws, FeedbackSignal, InputRole, OutputRole,
    Propulsion, SensorKind, Sensors, StateRole, out,
};
use crate::spec::{AircraftSpec, ControlLawSpec};
use std::collections::BTreeMap;

/// The feedback signal of output `output`, or a diagnostic when it cannot be fed back.
fn signal(
    cx: &mut Ctx,
    p: &str,
    cl: &ControlLawSpec,
    sensors: &Sensors,
    role: OutputRole,
) -> Option<FeedbackSignal> {
    match role {
        OutputRole::Standard { index } => {
            if [out::NX, out::NY, out::NZ].contains(&index) {
                cx.err(format!("{p}.output"), format!("`{}` depends on the accelerations (an algebraic loop); feed back a rate, angle or air-data output", cl.output));
                return None;
            }
            Some(FeedbackSignal::Standard(index))
        }
        OutputRole::Surface { surface } => Some(FeedbackSignal::Surface(surface)),
        OutputRole::Thrust { engine } => Some(FeedbackSignal::Thrust(engine)),
        OutputRole::Sensor { sensor, channel } => {
            if sensors.sensors[sensor].kind == SensorKind::Accelerometer {
                cx.err(format!("{p}.output"), format!("accelerometer output `{}` depends on the accelerations (an algebraic loop); feed back a rate gyro, vane or pitot output", cl.output));
                return None;
            }
            Some(FeedbackSignal::Sensor { sensor, channel })
        }
        OutputRole::Station { .. } => {
            cx.err(format!("{p}.output"), format!("station load `{}` depends on the accelerations (an algebraic loop); feed back a rate, angle or air-data output", cl.output));
            None
        }
        OutputRole::ResidualizedMode { .. }
        | OutputRole::Component { .. }
        | OutputRole::Environment { .. } => {
            cx.err(format!("{p}.output"), format!("`{}` cannot be fed back (residualized modal displacements depend on the loads)", cl.output));
            None
        }
    }
}

/// Whether input `command` drives a state (an actuator, or engines that all have a spool lag).
fn has_state(act: &Actuators, prop: &Propulsion, lay: &Layouts, command: usize) -> bool {
    match lay.input_roles[command] {
        InputRole::SurfaceCommand { surface } => {
            !matches!(act.surfaces[surface].actuator, Actuator::None)
        }
        InputRole::Throttle => prop
            .engines
            .iter()
            .filter(|e| e.throttle == command)
            .all(|e| e.spool.is_some()),
        InputRole::Component { .. } => false,
    }
}

/// The controllable canonical realisation (a, c, d) of numerator/denominator, or a diagnostic.
fn realisation(cx: &mut Ctx, p: &str, cl: &ControlLawSpec) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let num = cl.numerator.clone().unwrap_or_else(|| vec![1.0]);
    let den = cl.denominator.clone().unwrap_or_else(|| vec![1.0]);
    let strip = |v: &[f64]| -> Vec<f64> { v.iter().copied().skip_while(|x| *x == 0.0).collect() };
    let (num, den) = (strip(&num), strip(&den));
    if den.is_empty() {
        cx.err(
            format!("{p}.denominator"),
            "the denominator must not be zero",
        );
        return None;
    }
    let num = if num.is_empty() { vec![0.0] } else { num };
    let n = den.len() - 1;
    if num.len() - 1 > n {
        cx.err(
            format!("{p}.numerator"),
            format!("the transfer function is not proper: numerator degree {} exceeds denominator degree {n}", num.len() - 1),
        );
        return None;
    }
    let a: Vec<f64> = den[1..].iter().map(|v| v / den[0]).collect();
    let mut b = vec![0.0; n + 1 - num.len()];
    b.extend(num.iter().map(|v| v / den[0]));
    let d = b[0];
    // c_i for x_1..x_n: b_{n-i+1} - a_{n-i+1} d (1-based), see the module docs.
    let c: Vec<f64> = (1..=n).map(|i| b[n - i + 1] - a[n - i] * d).collect();
    Some((a, c, d))
}

pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    act: &Actuators,
    prop: &Propulsion,
    sensors: &Sensors,
    lay: &mut Layouts,
) -> ControlLaws {
    let b0 = lay.states.len();
    let mut laws = Vec::new();
    for (i, cl) in s.control_laws.iter().enumerate() {
        let p = format!("control_laws[{i}]");
        let Some(output) = lay.outputs.index(&cl.output) else {
            // Station loads are outputs too, added after the control laws' states.
            let station_load = s.stations.iter().any(|st| {
                crate::components::stations::COMPONENTS
                    .iter()
                    .any(|(c, _)| cl.output == format!("load.{}.{c}", st.name))
            });
            if station_load {
                cx.err(format!("{p}.output"), format!("station load `{}` depends on the accelerations (an algebraic loop); feed back a rate, angle or air-data output", cl.output));
                continue;
            }
            cx.err(
                format!("{p}.output"),
                format!(
                    "unknown output `{}`; outputs are: {}",
                    cl.output,
                    lay.outputs.names().join(", ")
                ),
            );
            continue;
        };
        let Some(signal) = signal(cx, &p, cl, sensors, lay.output_roles[output]) else {
            continue;
        };
        let Some(command) = lay.inputs.index(&cl.command) else {
            cx.err(
                format!("{p}.command"),
                format!(
                    "unknown input `{}`; inputs are: {}",
                    cl.command,
                    lay.inputs.names().join(", ")
                ),
            );
            continue;
        };
        if !has_state(act, prop, lay, command) {
            cx.err(format!("{p}.command"), format!("`{}` has no actuator or spool state, so the loop would be algebraic; give the surface an actuator (or the engines a spool time constant)", cl.command));
        }
        if !cl.gain.is_finite() {
            cx.err(format!("{p}.gain"), "expected a finite number");
        }
        let Some((a, c, d)) = realisation(cx, &p, cl) else {
            continue;
        };
        let state = lay.states.len();
        let law = laws.len();
        for k in 0..a.len() {
            lay.state(
                format!("law.{}.x{}", cl.name, k + 1),
                "-",
                StateRole::ControlLaw { law, index: k },
            );
        }
        laws.push(ControlLaw {
            name: cl.name.clone(),
            signal,
            output,
            command,
            gain: cl.gain,
            a,
            c,
            d,
            state,
        });
    }
    lay.blocks.laws = b0..lay.states.len();
    unique(
        cx,
        "control_laws",
        s.control_laws.iter().map(|m| m.name.as_str()),
        &mut BTreeMap::new(),
    );
    ControlLaws { laws }
}
