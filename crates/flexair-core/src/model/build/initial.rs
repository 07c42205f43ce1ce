//! The `/loads` signals and `[initial]`: the initial condition.

use super::convert::DEG;
use super::{Ctx, Layouts};
use crate::components::Installed;
use crate::model::{InitialCondition, InputRole, ModeRole, Signals, Stations, Structure};
use crate::spec::AircraftSpec;
use nalgebra::Vector3;

/// Aerodynamic and thrust forces and moments, the generalized forces, the loads of the
/// registered components that apply any, then the station loads (`load.STATION.fx` ...).
pub(super) fn loads(st: &Structure, components: &[Installed], stations: &Stations) -> Signals {
    const PARTS: [(&str, &str); 6] = [
        ("fx", "N"),
        ("fy", "N"),
        ("fz", "N"),
        ("mx", "N m"),
        ("my", "N m"),
        ("mz", "N m"),
    ];
    let mut loads = Signals::default();
    let push = |loads: &mut Signals, src: &str| {
        for (n, u) in PARTS {
            loads.push(format!("{src}.{n}"), u);
        }
    };
    push(&mut loads, "aero");
    push(&mut loads, "thrust");
    for m in &st.modes {
        loads.push(format!("Q.{}", m.name), "N");
    }
    for c in components.iter().filter(|c| c.load_source.is_some()) {
        push(&mut loads, c.component.name());
    }
    for s in &stations.stations {
        push(&mut loads, &format!("load.{}", s.name));
    }
    loads
}

/// An initial input must lie within the limits of its input (a surface's deflection limits, a
/// throttle's 0..1, a component input's range): the model would clamp it silently. Limits that
/// are themselves refused (max_deg not above min_deg) are not used.
fn within_limits(cx: &mut Ctx, s: &AircraftSpec, lay: &Layouts, name: &str, ix: usize, v: f64) {
    let (lo, hi) = lay.input_limits[ix];
    if !(lo < hi) {
        return;
    }
    // Commands given in radians from limits in degrees: a rounding of the limit passes.
    let tol = 1e-9 * hi.abs().max(lo.abs()).max(1.0);
    if v >= lo - tol && v <= hi + tol {
        return;
    }
    let path = format!("initial.controls.{name}");
    let message = match lay.input_roles[ix] {
        InputRole::SurfaceCommand { surface } => {
            let sf = &s.surfaces[surface];
            format!(
                "expected a command within the limits of surface `{name}` ({} to {} deg, i.e. {lo:.6} to {hi:.6} rad), found {v} rad ({:.4} deg)",
                sf.min_deg,
                sf.max_deg,
                v / DEG
            )
        }
        InputRole::Throttle => {
            format!("expected a throttle setting within 0 to 1, found {v}")
        }
        InputRole::Component { .. } => format!(
            "expected a value within the limits of input `{name}` ({lo} to {hi} {}), found {v}",
            lay.inputs.signals[ix].unit
        ),
    };
    cx.err(path, message);
}

pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    st: &Structure,
    lay: &Layouts,
) -> InitialCondition {
    let ic = &s.initial();
    let inputs = &lay.inputs;
    // An aircraft without aerodynamics (no build-up terms, no GAF: a check case in vacuum or
    // without air loads) may start at rest relative to the air.
    let a = &s.aero();
    let no_aero = s.gaf.is_none()
        && [
            &a.cl, &a.cd, &a.cy, &a.cx, &a.cz, &a.croll, &a.cpitch, &a.cyaw,
        ]
        .iter()
        .all(|t| t.is_empty());
    if s.initial.is_none() {
        // No `[initial]`: a clamped model (an aircraft's missing section is reported by the
        // kind check); it is simulated only with one (crate::run).
    } else if no_aero {
        if !(ic.airspeed_m_s >= 0.0 && ic.airspeed_m_s.is_finite()) {
            cx.err(
                "initial.airspeed_m_s",
                format!(
                    "expected a non-negative airspeed (the aircraft has no aerodynamics), found {}",
                    ic.airspeed_m_s
                ),
            );
        }
    } else if ic.airspeed_m_s == 0.0 {
        cx.err(
            "initial.airspeed_m_s",
            "expected a positive airspeed: zero airspeed is allowed only for an aircraft without aerodynamics (no aero terms and no gaf)",
        );
    } else {
        cx.positive("initial.airspeed_m_s", ic.airspeed_m_s);
    }
    if !(-5000.0..=86_000.0).contains(&ic.altitude_m) {
        cx.err(
            "initial.altitude_m",
            format!(
                "expected an altitude within the atmosphere model (-5000 to 86000 m), found {}",
                ic.altitude_m
            ),
        );
    }
    let mut init_inputs = vec![0.0; inputs.len()];
    for (name, v) in &ic.controls {
        match inputs.index(name) {
            Some(ix) => {
                init_inputs[ix] = *v;
                within_limits(cx, s, lay, name, ix, *v);
            }
            None => cx.err(
                format!("initial.controls.{name}"),
                format!(
                    "unknown input `{name}`; inputs are: {}",
                    inputs.names().join(", ")
                ),
            ),
        }
    }
    let modes = &st.modes;
    let truncated = &st.truncated;
    let mut init_eta = vec![0.0; modes.len()];
    for (name, v) in &ic.eta {
        match modes.iter().position(|m| &m.name == name) {
            Some(k) if matches!(modes[k].role, ModeRole::Dynamic { .. }) => init_eta[k] = *v,
            // A zero is harmless (files may list every mode); a non-zero value would be lost.
            Some(_) if *v == 0.0 => {}
            None if *v == 0.0 && truncated.contains(name) => {}
            Some(_) => cx.err(
                format!("initial.eta.{name}"),
                format!(
                    "mode `{name}` is residualized; its displacement is not a state (expected 0)"
                ),
            ),
            None if truncated.contains(name) => cx.err(
                format!("initial.eta.{name}"),
                format!("mode `{name}` is truncated (expected 0)"),
            ),
            None => cx.err(
                format!("initial.eta.{name}"),
                format!("unknown mode `{name}`"),
            ),
        }
    }
    InitialCondition {
        pos_n: Vector3::new(ic.north_m, ic.east_m, -ic.altitude_m),
        airspeed: ic.airspeed_m_s,
        alpha: ic.alpha_deg * DEG,
        beta: ic.beta_deg * DEG,
        euler: [ic.phi_deg * DEG, ic.theta_deg * DEG, ic.psi_deg * DEG],
        omega_b: Vector3::from(ic.rates_deg_s) * DEG,
        inputs: init_inputs,
        eta: init_eta,
    }
}
