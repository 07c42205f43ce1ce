//! The environment section of a scenario ([`EnvironmentSpec`]) turned into the evaluator's
//! [`Environment`] (docs/environment.md).
//!
//! [`check`] finds every problem of the section (with the field path; [`super::scenario::read`]
//! adds file and line); [`steady`] builds the atmosphere, gravity and constant wind (what trim,
//! linearization and flutter use); [`build`] adds the gusts and turbulence, whose defaults
//! (airspeed, altitude, heading, position) come from the start of the run ([`Start`]).

use super::scenario::{
    AtmosphereSpec, Cs25Spec, EnvironmentSpec, GustDesign, GustDirection, GustKind, GustSpec,
    TurbulenceKind, TurbulenceSpec,
};
use crate::atmosphere::{AirState, AtmosphereModel, AtmosphereTable, GAMMA_AIR, R_AIR, RHO0};
use crate::components::wind::cs25::{self, AlleviationData};
use crate::components::wind::turbulence::{self, Turbulence, TurbulenceModel};
use crate::components::wind::{
    Gust, Profile, Trigger, TurbulenceField, WindField, heading_axis, heading_frame,
};
use crate::dynamics::{Environment, dcm_from_quat};
use crate::error::{ConfigErrors, Diagnostic, Error};
use crate::model::Model;
use nalgebra::Vector3;
use std::sync::Arc;

/// The flight condition at the start of a run: the defaults of gusts and turbulence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// True airspeed relative to the constant wind (m/s).
    pub airspeed: f64,
    /// Geometric altitude (m).
    pub altitude: f64,
    /// Heading psi (rad).
    pub heading: f64,
    /// CG position (NED, m).
    pub position_n: Vector3<f64>,
}

impl Start {
    /// The start condition of state `x` of `model` in the constant wind `wind_n`.
    pub fn of_state(model: &Model, wind_n: &Vector3<f64>, x: &[f64]) -> Start {
        let b = &model.layout.blocks;
        let c_nb = dcm_from_quat(&x[b.quat.clone()]);
        let v = Vector3::new(x[b.vel_b.start], x[b.vel_b.start + 1], x[b.vel_b.start + 2]);
        let v_air = v - c_nb.transpose() * wind_n;
        let e = crate::dynamics::euler_from_dcm(&c_nb);
        let pos = Vector3::new(x[b.pos_n.start], x[b.pos_n.start + 1], x[b.pos_n.start + 2]);
        Start {
            airspeed: v_air.norm(),
            altitude: -pos.z,
            heading: e[2],
            position_n: pos,
        }
    }
}

type Problems = Vec<(String, String)>;

fn finite(p: &mut Problems, path: String, v: f64) {
    if !v.is_finite() {
        p.push((path, format!("expected a finite number, found {v}")));
    }
}

fn positive(p: &mut Problems, path: String, v: f64) {
    if !(v > 0.0 && v.is_finite()) {
        p.push((path, format!("expected a positive value, found {v}")));
    }
}

fn non_negative(p: &mut Problems, path: String, v: f64, what: &str) {
    if !(v >= 0.0 && v.is_finite()) {
        p.push((path, format!("expected a non-negative {what}, found {v}")));
    }
}

fn increasing(p: &mut Problems, path: String, v: &[f64]) -> bool {
    if v.len() < 2 {
        p.push((
            path,
            format!("expected at least two values, found {}", v.len()),
        ));
        return false;
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        p.push((format!("{path}[{i}]"), "expected a finite number".into()));
        return false;
    }
    if let Some(i) = (1..v.len()).find(|&i| !(v[i] > v[i - 1])) {
        p.push((
            format!("{path}[{i}]"),
            format!(
                "expected strictly increasing values, found {} after {}",
                v[i],
                v[i - 1]
            ),
        ));
        return false;
    }
    true
}

fn same_len(p: &mut Problems, path: String, v: &[f64], n: usize, what: &str) {
    if v.len() != n {
        p.push((
            path,
            format!("expected {n} values (one per {what}), found {}", v.len()),
        ));
    }
}

fn altitude_in_range(p: &mut Problems, path: String, h: f64) {
    if !(h.is_finite() && (-5000.0..=86_000.0).contains(&h)) {
        p.push((
            path,
            format!("expected an altitude within -5000 to 86000 m, found {h}"),
        ));
    }
}

/// Every problem of the environment section, as (field path, message); `prefix` is put before
/// each path (`environment.` in a scenario file).
pub fn check(spec: &EnvironmentSpec, prefix: &str) -> Problems {
    let mut p = Problems::new();
    let at = |s: &str| format!("{prefix}{s}");
    for (i, w) in spec.wind_n_m_s.iter().enumerate() {
        finite(&mut p, at(&format!("wind_n_m_s[{i}]")), *w);
    }
    non_negative(
        &mut p,
        at("gravity_m_s2"),
        spec.gravity_m_s2,
        "acceleration (m/s^2)",
    );
    check_atmosphere(&mut p, &spec.atmosphere, &at("atmosphere."));
    for (i, g) in spec.gusts.iter().enumerate() {
        check_gust(&mut p, g, &at(&format!("gusts[{i}].")));
    }
    if let Some(t) = &spec.turbulence {
        check_turbulence(&mut p, t, &at("turbulence."));
    }
    p
}

fn check_atmosphere(p: &mut Problems, a: &AtmosphereSpec, pre: &str) {
    let at = |s: &str| format!("{pre}{s}");
    match a {
        AtmosphereSpec::Us1976 => {}
        AtmosphereSpec::Isa { delta_t_k } => {
            finite(p, at("delta_t_k"), *delta_t_k);
            // The coldest point of the standard below 86 km is 186.9 K (at the top).
            if delta_t_k.is_finite() && *delta_t_k <= -180.0 {
                p.push((
                    at("delta_t_k"),
                    format!(
                        "expected an offset above -180 K (the temperature must stay positive), found {delta_t_k}"
                    ),
                ));
            }
        }
        AtmosphereSpec::Constant {
            density_kg_m3,
            speed_of_sound_m_s,
            temperature_k,
            pressure_pa,
        } => {
            positive(p, at("density_kg_m3"), *density_kg_m3);
            positive(p, at("speed_of_sound_m_s"), *speed_of_sound_m_s);
            positive(p, at("temperature_k"), *temperature_k);
            if let Some(pr) = pressure_pa {
                positive(p, at("pressure_pa"), *pr);
            }
        }
        AtmosphereSpec::Table {
            altitude_m,
            density_kg_m3,
            temperature_k,
            speed_of_sound_m_s,
            pressure_pa,
        } => {
            increasing(p, at("altitude_m"), altitude_m);
            let n = altitude_m.len();
            let mut columns = vec![
                ("density_kg_m3", density_kg_m3),
                ("temperature_k", temperature_k),
            ];
            if let Some(a) = speed_of_sound_m_s {
                columns.push(("speed_of_sound_m_s", a));
            }
            if let Some(pr) = pressure_pa {
                columns.push(("pressure_pa", pr));
            }
            for (name, col) in columns {
                same_len(p, at(name), col, n, "altitude");
                for (i, v) in col.iter().enumerate() {
                    positive(p, at(&format!("{name}[{i}]")), *v);
                }
            }
        }
    }
}

fn check_gust(p: &mut Problems, g: &GustSpec, pre: &str) {
    let at = |s: &str| format!("{pre}{s}");
    let kind = match g.kind {
        GustKind::Step => "step",
        GustKind::Ramp => "ramp",
        GustKind::OneMinusCosine => "one_minus_cosine",
        GustKind::Table => "table",
    };
    let not_for = |p: &mut Problems, field: &str, given: bool| {
        if given {
            p.push((
                at(field),
                format!("`{field}` does not apply to a {kind} gust"),
            ));
        }
    };
    if g.start_s.is_some() && g.start_m.is_some() {
        p.push((
            at("start_m"),
            "give the start as a time (`start_s`) or as a distance (`start_m`), not both".into(),
        ));
    }
    if let Some(v) = g.start_s {
        finite(p, at("start_s"), v);
    }
    if let Some(v) = g.start_m {
        finite(p, at("start_m"), v);
    }
    let dirs = [
        g.direction.is_some(),
        g.angle_deg.is_some(),
        g.direction_n.is_some(),
    ];
    if dirs.iter().filter(|&&d| d).count() > 1 {
        p.push((
            at("direction"),
            "give at most one of `direction`, `angle_deg` and `direction_n`".into(),
        ));
    }
    if let Some(a) = g.angle_deg {
        finite(p, at("angle_deg"), a);
    }
    if let Some(d) = g.direction_n {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(n.is_finite() && n > 0.0) {
            p.push((
                at("direction_n"),
                format!("expected a non-zero finite vector (north, east, down), found {d:?}"),
            ));
        }
    }
    if let Some(h) = g.heading_deg {
        finite(p, at("heading_deg"), h);
    }
    if let Some(v) = g.airspeed_m_s {
        positive(p, at("airspeed_m_s"), v);
    }
    if let Some(h) = g.altitude_m {
        altitude_in_range(p, at("altitude_m"), h);
    }
    if let Some(a) = g.amplitude_m_s {
        finite(p, at("amplitude_m_s"), a);
    }
    let cs25 = g.design == Some(GustDesign::Cs25);
    if g.kind != GustKind::OneMinusCosine {
        not_for(p, "design", g.design.is_some());
        not_for(p, "gradient_m", g.gradient_m.is_some());
    }
    if !cs25 {
        not_for(p, "cs25", g.cs25.is_some());
        not_for(p, "altitude_m", g.altitude_m.is_some());
    }
    if g.kind != GustKind::Ramp {
        not_for(p, "length_m", g.length_m.is_some());
        not_for(p, "duration_s", g.duration_s.is_some());
    }
    if g.kind != GustKind::Table {
        not_for(p, "time_s", g.time_s.is_some());
        not_for(p, "distance_m", g.distance_m.is_some());
        not_for(p, "values_m_s", g.values_m_s.is_some());
    }
    match g.kind {
        GustKind::Step | GustKind::Ramp => {
            if g.amplitude_m_s.is_none() {
                p.push((
                    at("amplitude_m_s"),
                    format!("a {kind} gust needs `amplitude_m_s`"),
                ));
            }
            if g.kind == GustKind::Ramp {
                match (g.length_m, g.duration_s) {
                    (Some(l), None) => positive(p, at("length_m"), l),
                    (None, Some(d)) => positive(p, at("duration_s"), d),
                    _ => p.push((
                        at("length_m"),
                        "a ramp needs its rise as a distance (`length_m`) or a time (`duration_s`), one of them".into(),
                    )),
                }
            }
        }
        GustKind::OneMinusCosine => {
            match g.gradient_m {
                None => p.push((
                    at("gradient_m"),
                    "a one_minus_cosine gust needs its gradient H (`gradient_m`, the distance to the peak)".into(),
                )),
                Some(h) if cs25 => {
                    if !(h.is_finite() && (cs25::H_MIN..=cs25::H_MAX).contains(&h)) {
                        p.push((
                            at("gradient_m"),
                            format!(
                                "expected a gust gradient H from 9 to 107 m (30 to 350 ft, CS 25.341(a)(3)) under design = \"cs25\", found {h}"
                            ),
                        ));
                    }
                }
                Some(h) => positive(p, at("gradient_m"), h),
            }
            match (g.amplitude_m_s.is_some(), g.design.is_some()) {
                (true, true) => p.push((
                    at("design"),
                    "give the amplitude (`amplitude_m_s`) or a design rule (`design`), not both"
                        .into(),
                )),
                (false, false) => p.push((
                    at("amplitude_m_s"),
                    "a one_minus_cosine gust needs `amplitude_m_s` or `design = \"cs25\"`".into(),
                )),
                _ => {}
            }
            if cs25 {
                match &g.cs25 {
                    None => p.push((
                        at("cs25"),
                        "design = \"cs25\" needs the aircraft data `cs25 = { z_mo_m, mlw_kg, mtow_kg, mzfw_kg }`".into(),
                    )),
                    Some(c) => cs25_data(p, c, &format!("{pre}cs25.")),
                }
            }
        }
        GustKind::Table => {
            not_for(p, "amplitude_m_s", g.amplitude_m_s.is_some());
            let values = g.values_m_s.as_deref();
            match (&g.time_s, &g.distance_m) {
                (Some(t), None) => {
                    if g.start_m.is_some() {
                        p.push((
                            at("start_m"),
                            "a table over `time_s` starts at a time (`start_s`)".into(),
                        ));
                    }
                    if increasing(p, at("time_s"), t)
                        && let Some(v) = values
                    {
                        same_len(p, at("values_m_s"), v, t.len(), "breakpoint");
                    }
                }
                (None, Some(d)) => {
                    if g.start_s.is_some() {
                        p.push((
                            at("start_s"),
                            "a table over `distance_m` starts at a distance (`start_m`)".into(),
                        ));
                    }
                    if increasing(p, at("distance_m"), d)
                        && let Some(v) = values
                    {
                        same_len(p, at("values_m_s"), v, d.len(), "breakpoint");
                    }
                }
                _ => p.push((
                    at("time_s"),
                    "a table gust needs its breakpoints as `time_s` or `distance_m`, one of them"
                        .into(),
                )),
            }
            match values {
                None => p.push((at("values_m_s"), "a table gust needs `values_m_s`".into())),
                Some(v) => {
                    for (i, x) in v.iter().enumerate() {
                        finite(p, at(&format!("values_m_s[{i}]")), *x);
                    }
                }
            }
        }
    }
}

fn check_turbulence(p: &mut Problems, t: &TurbulenceSpec, pre: &str) {
    let at = |s: &str| format!("{pre}{s}");
    if let Some(s) = t.intensity_m_s {
        for (i, v) in s.iter().enumerate() {
            non_negative(p, at(&format!("intensity_m_s[{i}]")), *v, "intensity (m/s)");
        }
    }
    if let Some(l) = t.length_m {
        for (i, v) in l.iter().enumerate() {
            positive(p, at(&format!("length_m[{i}]")), *v);
        }
    }
    if let Some(w) = t.wind_20ft_m_s {
        non_negative(p, at("wind_20ft_m_s"), w, "wind speed (m/s)");
    }
    if let Some(s) = t.high_altitude_intensity_m_s {
        non_negative(p, at("high_altitude_intensity_m_s"), s, "intensity (m/s)");
    }
    if let Some(h) = t.altitude_m {
        altitude_in_range(p, at("altitude_m"), h);
    }
    if let Some(v) = t.airspeed_m_s {
        positive(p, at("airspeed_m_s"), v);
    }
    if let Some(h) = t.heading_deg {
        finite(p, at("heading_deg"), h);
    }
    positive(p, at("sample_interval_s"), t.sample_interval_s);
    if t.intensity_m_s.is_none()
        && t.wind_20ft_m_s.is_none()
        && t.high_altitude_intensity_m_s.is_none()
    {
        p.push((
            at("intensity_m_s"),
            "give the intensities (`intensity_m_s`) or the MIL-F-8785C inputs (`wind_20ft_m_s` below 2000 ft, `high_altitude_intensity_m_s` above 1000 ft)".into(),
        ));
    }
}

/// The diagnostics of `problems` without positions (file `file`), as one error.
pub fn unlocated(file: &str, problems: Problems) -> Error {
    Error::Config(ConfigErrors {
        file: file.to_string(),
        diagnostics: problems
            .into_iter()
            .map(|(path, message)| Diagnostic {
                file: file.to_string(),
                line: 0,
                column: 0,
                path,
                message,
            })
            .collect(),
    })
}

/// The atmosphere model of a (checked) spec.
pub fn atmosphere(a: &AtmosphereSpec) -> AtmosphereModel {
    match a {
        AtmosphereSpec::Us1976 => AtmosphereModel::default(),
        AtmosphereSpec::Isa { delta_t_k } => AtmosphereModel::isa(*delta_t_k),
        AtmosphereSpec::Constant {
            density_kg_m3,
            speed_of_sound_m_s,
            temperature_k,
            pressure_pa,
        } => AtmosphereModel::constant(
            *density_kg_m3,
            *speed_of_sound_m_s,
            *temperature_k,
            *pressure_pa,
        ),
        AtmosphereSpec::Table {
            altitude_m,
            density_kg_m3,
            temperature_k,
            speed_of_sound_m_s,
            pressure_pa,
        } => {
            let states = (0..altitude_m.len())
                .map(|i| {
                    let (rho, t) = (density_kg_m3[i], temperature_k[i]);
                    AirState {
                        temperature: t,
                        pressure: pressure_pa.as_ref().map_or(rho * R_AIR * t, |p| p[i]),
                        density: rho,
                        speed_of_sound: speed_of_sound_m_s
                            .as_ref()
                            .map_or((GAMMA_AIR * R_AIR * t).sqrt(), |a| a[i]),
                    }
                })
                .collect();
            AtmosphereModel::Table(AtmosphereTable {
                altitude: altitude_m.clone(),
                states,
            })
        }
    }
}

/// Atmosphere, gravity and constant wind of `spec` (checked here; errors name the field paths
/// under `environment.`): the environment of trim, linearization and flutter.
pub fn steady(spec: &EnvironmentSpec) -> Result<Environment, Error> {
    let problems = check(spec, "environment.");
    if !problems.is_empty() {
        return Err(unlocated("<environment>", problems));
    }
    Ok(steady_unchecked(spec))
}

fn steady_unchecked(spec: &EnvironmentSpec) -> Environment {
    Environment {
        wind_n: spec.wind_n_m_s.into(),
        gravity: if spec.gravity { spec.gravity_m_s2 } else { 0.0 },
        air: true,
        atmosphere: atmosphere(&spec.atmosphere),
        field: None,
    }
}

/// The complete environment of `spec` for a run starting at `start`: the steady part and the
/// wind field (gusts, turbulence) with the start's defaults.
pub fn build(spec: &EnvironmentSpec, start: &Start) -> Result<Environment, Error> {
    let mut env = steady(spec)?;
    if spec.has_field() {
        let mut field = WindField::default();
        for (i, g) in spec.gusts.iter().enumerate() {
            field.gusts.push(gust(
                g,
                start,
                &env.atmosphere,
                &format!("environment.gusts[{i}]"),
            )?);
        }
        if let Some(t) = &spec.turbulence {
            field.turbulence = Some(turbulence_field(t, start)?);
        }
        env.field = Some(Arc::new(field));
    }
    Ok(env)
}

/// The speed that converts between time and distance for a gust.
fn gust_speed(g: &GustSpec, start: &Start, path: &str, why: &str) -> Result<f64, Error> {
    let v = g.airspeed_m_s.unwrap_or(start.airspeed);
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(
            format!("{path}.airspeed_m_s"),
            format!(
                "{why} needs an airspeed to convert between distance and time, and the run starts at {v} m/s; give `airspeed_m_s`"
            ),
        ))
    }
}

/// The problems of the CS-25 aircraft data `c` (Z_mo, the weights, V_C and V_D), paths under
/// `prefix` (e.g. `gusts[0].cs25.`).
fn cs25_data(p: &mut Problems, c: &Cs25Spec, prefix: &str) {
    let cp = |s: &str| format!("{prefix}{s}");
    positive(p, cp("z_mo_m"), c.z_mo_m);
    if c.z_mo_m.is_finite() && c.z_mo_m >= 76_200.0 {
        p.push((
            cp("z_mo_m"),
            format!(
                "expected Z_mo below 76200 m (F_gz = 1 - Z_mo / 76200 m), found {}",
                c.z_mo_m
            ),
        ));
    }
    positive(p, cp("mlw_kg"), c.mlw_kg);
    positive(p, cp("mtow_kg"), c.mtow_kg);
    positive(p, cp("mzfw_kg"), c.mzfw_kg);
    for (name, m) in [("mlw_kg", c.mlw_kg), ("mzfw_kg", c.mzfw_kg)] {
        if m > c.mtow_kg {
            p.push((
                cp(name),
                format!("expected at most MTOW ({} kg), found {m}", c.mtow_kg),
            ));
        }
    }
    match (c.vc_eas_m_s, c.vd_eas_m_s) {
        (None, None) => {}
        (Some(vc), Some(vd)) => {
            positive(p, cp("vc_eas_m_s"), vc);
            positive(p, cp("vd_eas_m_s"), vd);
            if !(vd > vc) {
                p.push((
                    cp("vd_eas_m_s"),
                    format!("expected V_D above V_C ({vc} m/s), found {vd}"),
                ));
            }
        }
        _ => p.push((
            cp("vc_eas_m_s"),
            "give both V_C and V_D (`vc_eas_m_s`, `vd_eas_m_s`) or neither".into(),
        )),
    }
}

/// [`cs25_data`] alone: the checks of CS-25 aircraft data given outside a gust (the turbulence
/// intensity of `flexair turbulence`), paths under `prefix`.
pub fn check_cs25(c: &Cs25Spec, prefix: &str) -> Problems {
    let mut p = Problems::new();
    cs25_data(&mut p, c, prefix);
    p
}

/// F_g at altitude `h` (m) and the V_C-V_D speed factor at equivalent airspeed `v_eas` (m/s) of
/// the CS-25 data `c` (the speed factor is 1 without both V_C and V_D).
pub fn cs25_factors(c: &Cs25Spec, h: f64, v_eas: f64) -> (f64, f64) {
    let fg = AlleviationData {
        z_mo: c.z_mo_m,
        mlw: c.mlw_kg,
        mtow: c.mtow_kg,
        mzfw: c.mzfw_kg,
    }
    .at(h);
    let speed = match (c.vc_eas_m_s, c.vd_eas_m_s) {
        (Some(vc), Some(vd)) => cs25::speed_factor(v_eas, vc, vd),
        _ => 1.0,
    };
    (fg, speed)
}

/// The CS-25 design gust velocity (TAS, m/s) of a checked `design = "cs25"` gust for a run
/// starting at `start` in `atm` (docs/environment.md, *Discrete gusts*).
pub fn design_amplitude(g: &GustSpec, start: &Start, atm: &AtmosphereModel) -> Option<f64> {
    let c = g.cs25.as_ref()?;
    let h_gust = g.gradient_m?;
    let h = g.altitude_m.unwrap_or(start.altitude);
    let rho = atm.at_geometric(h).density;
    let v_eas = g.airspeed_m_s.unwrap_or(start.airspeed) * (rho / RHO0).sqrt();
    let (fg, speed) = cs25_factors(c, h, v_eas);
    Some(cs25::design_velocity_eas(h_gust, h, fg, speed) * (RHO0 / rho).sqrt())
}

fn gust(g: &GustSpec, start: &Start, atm: &AtmosphereModel, path: &str) -> Result<Gust, Error> {
    let psi = g.heading_deg.map_or(start.heading, f64::to_radians);
    let axis = heading_axis(psi);
    let right = Vector3::new(-psi.sin(), psi.cos(), 0.0);
    let up = Vector3::new(0.0, 0.0, -1.0);
    let direction_n = match (g.direction, g.angle_deg, g.direction_n) {
        (_, Some(a), _) => {
            let a = a.to_radians();
            up * a.cos() + right * a.sin()
        }
        (_, _, Some(d)) => Vector3::from(d).normalize(),
        (Some(GustDirection::Lateral), _, _) => right,
        (Some(GustDirection::Longitudinal), _, _) => -axis,
        _ => up,
    };
    // The profile's argument: time since the start, or distance beyond it.
    let distance = g.start_m.is_some() || g.distance_m.is_some();
    let trigger = if distance {
        Trigger::Distance {
            start: g.start_m.unwrap_or(0.0),
            axis_n: axis,
            origin_n: start.position_n,
        }
    } else {
        Trigger::Time {
            start: g.start_s.unwrap_or(0.0),
        }
    };
    let amplitude = g.amplitude_m_s.unwrap_or(0.0);
    let profile = match g.kind {
        GustKind::Step => Profile::Step { amplitude },
        GustKind::Ramp => {
            let length = match (g.length_m, g.duration_s, distance) {
                (Some(l), _, true) => l,
                (_, Some(d), false) => d,
                (Some(l), _, false) => {
                    l / gust_speed(
                        g,
                        start,
                        path,
                        "a ramp given by `length_m` that starts at a time",
                    )?
                }
                (_, Some(d), true) => {
                    d * gust_speed(
                        g,
                        start,
                        path,
                        "a ramp given by `duration_s` that starts at a distance",
                    )?
                }
                _ => 0.0,
            };
            Profile::Ramp { amplitude, length }
        }
        GustKind::OneMinusCosine => {
            let h = g.gradient_m.unwrap_or(0.0);
            let amplitude = match g.design {
                Some(GustDesign::Cs25) => design_amplitude(g, start, atm).unwrap_or(0.0),
                None => amplitude,
            };
            let gradient = if distance {
                h
            } else {
                h / gust_speed(g, start, path, "a gust that starts at a time")?
            };
            Profile::OneMinusCosine {
                amplitude,
                gradient,
            }
        }
        GustKind::Table => {
            // Breakpoints are times since `start_s` or distances beyond `start_m`.
            let x = g
                .time_s
                .clone()
                .or_else(|| g.distance_m.clone())
                .unwrap_or_default();
            let values = g.values_m_s.clone().unwrap_or_default();
            Profile::Table { x, values }
        }
    };
    Ok(Gust {
        profile,
        trigger,
        direction_n,
    })
}

fn turbulence_field(t: &TurbulenceSpec, start: &Start) -> Result<TurbulenceField, Error> {
    let path = "environment.turbulence";
    let model = match t.model {
        TurbulenceKind::Dryden => TurbulenceModel::Dryden,
        TurbulenceKind::VonKarman => TurbulenceModel::VonKarman,
    };
    let h = t.altitude_m.unwrap_or(start.altitude);
    let v = t.airspeed_m_s.unwrap_or(start.airspeed);
    if !(v > 0.0 && v.is_finite()) {
        return Err(Error::invalid(
            format!("{path}.airspeed_m_s"),
            format!(
                "turbulence needs a positive airspeed (the filters' time scale L / V), and the run starts at {v} m/s; give `airspeed_m_s`"
            ),
        ));
    }
    let length = t
        .length_m
        .unwrap_or_else(|| turbulence::mil_lengths(model, h));
    let sigma = match t.intensity_m_s {
        Some(s) => s,
        None => turbulence::mil_intensities(h, t.wind_20ft_m_s, t.high_altitude_intensity_m_s)
            .map_err(|missing| {
                Error::invalid(
                    format!("{path}.{missing}"),
                    format!(
                        "the MIL-F-8785C intensities at {h} m need `{missing}` (or give `intensity_m_s`)"
                    ),
                )
            })?,
    };
    let psi = t.heading_deg.map_or(start.heading, f64::to_radians);
    Ok(TurbulenceField {
        turbulence: Turbulence::new(model, sigma, length, v, t.sample_interval_s, t.seed),
        c_nt: heading_frame(psi),
    })
}
