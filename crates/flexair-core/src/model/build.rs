//! Spec -> Model: unit conversion, frame transformation and every semantic check.

use super::*;
use crate::error::{ConfigErrors, Diagnostic, Error};
use crate::spec::load::Located;
use crate::spec::{
    ActuatorSpec, AircraftSpec, ExtrapolationSpec, FrameSpec, TableSpec, TermSpec, Treatment,
};
use flexair_aero::AeroError;
use flexair_aero::buildup::{Coefficient, Term, TermValue};
use flexair_aero::table::Extrapolation;
use std::collections::{BTreeMap, BTreeSet};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Collects diagnostics with positions.
struct Ctx<'a> {
    src: &'a Located<AircraftSpec>,
    diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn err(&mut self, path: impl Into<String>, msg: impl Into<String>) {
        let d = self.src.diag(path, msg);
        self.diags.push(d);
    }
    fn positive(&mut self, path: &str, v: f64) {
        if !(v > 0.0) {
            self.err(path, format!("expected a positive value, found {v}"));
        }
    }
}

/// Body-axes vector from a position in the file frame (CG subtracted).
fn to_body_position(frame: FrameSpec, p: [f64; 3], cg: [f64; 3]) -> Vector3<f64> {
    let d = Vector3::new(p[0] - cg[0], p[1] - cg[1], p[2] - cg[2]);
    to_body_vector(frame, d)
}

/// Body-axes components of a free vector given in the file frame.
fn to_body_vector(frame: FrameSpec, v: impl Into<Vector3<f64>>) -> Vector3<f64> {
    let v = v.into();
    match frame {
        FrameSpec::Body => v,
        FrameSpec::Structural => Vector3::new(-v.x, v.y, -v.z),
    }
}

/// C_bl for 3-2-1 Euler angles (roll, pitch, yaw) of the local axes relative to the body.
pub(crate) fn euler_321(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw).matrix()
}

fn aero_error_path(base: &str, e: &AeroError) -> String {
    match e {
        AeroError::NotIncreasing { axis, index, .. } => {
            format!("{base}.breakpoints[{axis}][{index}]")
        }
        AeroError::EmptyAxis { axis } => format!("{base}.breakpoints[{axis}]"),
        AeroError::ValueCount { .. } => format!("{base}.values"),
        AeroError::NonFiniteValue { .. } => format!("{base}.values"),
        AeroError::AxisCount { .. } => format!("{base}.breakpoints"),
        AeroError::TableDimension { .. } => format!("{base}.variables"),
        AeroError::MatrixShape { name, .. } => format!("{base}.{name}"),
        // Unsteady-aerodynamics errors (not raised by tables or quasi-steady GAFs): the item.
        AeroError::EmptyData { .. }
        | AeroError::FrequenciesNotIncreasing { .. }
        | AeroError::NegativeFrequency { .. }
        | AeroError::NonFinite { .. }
        | AeroError::LengthMismatch { .. }
        | AeroError::SizeMismatch { .. }
        | AeroError::NonPositiveLagRoot { .. }
        | AeroError::DuplicateLagRoot { .. }
        | AeroError::Underdetermined { .. }
        | AeroError::ZeroFrequencyMissing { .. }
        | AeroError::MatchFrequencyNotTabulated { .. }
        | AeroError::InvalidWeight { .. }
        | AeroError::InvalidParameter { .. }
        | AeroError::Singular { .. }
        | AeroError::EigenFailed { .. }
        | AeroError::NoConvergence { .. }
        | AeroError::NoCrossing { .. } => base.to_string(),
    }
}

fn table(
    cx: &mut Ctx,
    path: &str,
    t: &TableSpec,
    resolve: &dyn Fn(&str) -> Option<usize>,
    allowed: &str,
) -> Option<Table> {
    let mut vars = Vec::new();
    let mut ok = true;
    for (i, v) in t.variables.iter().enumerate() {
        match resolve(v) {
            Some(ix) => vars.push(ix),
            None => {
                cx.err(
                    format!("{path}.variables[{i}]"),
                    format!("unknown variable `{v}`; expected one of: {allowed}"),
                );
                ok = false;
            }
        }
    }
    if !ok {
        return None;
    }
    let ex = match t.extrapolation {
        ExtrapolationSpec::Clamp => Extrapolation::Clamp,
        ExtrapolationSpec::Linear => Extrapolation::Linear,
    };
    match Table::new(&vars, t.breakpoints.clone(), t.values.clone(), ex) {
        Ok(t) => Some(t),
        Err(e) => {
            cx.err(aero_error_path(path, &e), e.to_string());
            None
        }
    }
}

/// Validate `src` into a model. All problems are returned together.
pub fn build(src: &Located<AircraftSpec>) -> Result<Model, Error> {
    let mut cx = Ctx {
        src,
        diags: Vec::new(),
    };
    let model = build_inner(&mut cx, &src.spec);
    if cx.diags.is_empty()
        && let Some(m) = model
    {
        return Ok(m);
    }
    let mut diags = cx.diags;
    diags.sort_by_key(|d| (d.line, d.column));
    Err(Error::Config(ConfigErrors {
        file: src.file.clone(),
        diagnostics: diags,
    }))
}

fn unique<'a>(
    cx: &mut Ctx,
    section: &str,
    names: impl Iterator<Item = &'a str>,
    taken: &mut BTreeMap<String, String>,
) {
    for (i, n) in names.enumerate() {
        let path = format!("{section}[{i}].name");
        if n.is_empty() {
            cx.err(path, "expected a non-empty name");
        } else if let Some(prev) = taken.get(n) {
            cx.err(path, format!("name `{n}` is already used by {prev}"));
        } else {
            taken.insert(n.to_string(), format!("{section}[{i}]"));
        }
    }
}

fn build_inner(cx: &mut Ctx, s: &AircraftSpec) -> Option<Model> {
    let frame = s.reference.frame;
    cx.positive("reference.area_m2", s.reference.area_m2);
    cx.positive("reference.chord_m", s.reference.chord_m);
    cx.positive("reference.span_m", s.reference.span_m);
    cx.positive("mass.mass_kg", s.mass.mass_kg);
    let cg = s.mass.cg_m;

    // Inertia: tensor in the file frame, rotated to body axes (the structural -> body map is
    // the proper rotation diag(-1, 1, -1)).
    let i = &s.mass.inertia;
    let tensor = Matrix3::new(
        i.ixx_kg_m2,
        -i.ixy_kg_m2,
        -i.ixz_kg_m2, //
        -i.ixy_kg_m2,
        i.iyy_kg_m2,
        -i.iyz_kg_m2, //
        -i.ixz_kg_m2,
        -i.iyz_kg_m2,
        i.izz_kg_m2,
    );
    let t = match frame {
        FrameSpec::Body => Matrix3::identity(),
        FrameSpec::Structural => Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0)),
    };
    let inertia = t * tensor * t.transpose();
    let m1 = inertia[(0, 0)];
    let m2 = inertia.fixed_view::<2, 2>(0, 0).determinant();
    let m3 = inertia.determinant();
    let mut inertia_inv = Matrix3::identity();
    if !(m1 > 0.0 && m2 > 0.0 && m3 > 0.0) {
        cx.err(
            "mass.inertia",
            format!(
                "inertia tensor is not positive definite (leading minors {m1:.4e}, {m2:.4e}, {m3:.4e}); check the signs of the products (Ixy = integral of x y dm)"
            ),
        );
    } else if let Some(inv) = inertia.try_inverse() {
        inertia_inv = inv;
        // Physical tensors satisfy the triangle inequalities on the principal moments.
        let ev = inertia.symmetric_eigenvalues();
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        if a > b + c + 1e-9 * (a + b + c)
            || b > a + c + 1e-9 * (a + b + c)
            || c > a + b + 1e-9 * (a + b + c)
        {
            cx.err(
                "mass.inertia",
                format!("principal moments {a:.4e}, {b:.4e}, {c:.4e} violate the triangle inequality (no real body has them)"),
            );
        }
    }

    // Names share one namespace per kind of input so that commands are unambiguous.
    let mut taken: BTreeMap<String, String> = BTreeMap::new();
    unique(
        cx,
        "modes",
        s.modes.iter().map(|m| m.name.as_str()),
        &mut BTreeMap::new(),
    );
    unique(
        cx,
        "surfaces",
        s.surfaces.iter().map(|m| m.name.as_str()),
        &mut taken,
    );
    unique(
        cx,
        "engines",
        s.engines.iter().map(|m| m.name.as_str()),
        &mut BTreeMap::new(),
    );
    unique(
        cx,
        "sensors",
        s.sensors.iter().map(|m| m.name.as_str()),
        &mut BTreeMap::new(),
    );
    for (i, sf) in s.surfaces.iter().enumerate() {
        if var::NAMES.contains(&sf.name.as_str()) {
            cx.err(
                format!("surfaces[{i}].name"),
                format!("`{}` is a reserved aerodynamic variable name", sf.name),
            );
        }
    }

    // Points.
    let point_names: Vec<&String> = s.points.keys().collect();
    let point_index = |n: &str| point_names.iter().position(|p| p.as_str() == n);
    let known_points = point_names
        .iter()
        .map(|s| s.as_str())
        .collect::<Vec<_>>()
        .join(", ");

    // Modes.
    let mut modes = Vec::new();
    let mut truncated = Vec::new();
    let mut kept_spec = Vec::new();
    let mut n_dyn = 0;
    let mut n_res = 0;
    for (j, m) in s.modes.iter().enumerate() {
        let p = format!("modes[{j}]");
        cx.positive(&format!("{p}.frequency_hz"), m.frequency_hz);
        cx.positive(&format!("{p}.generalized_mass_kg"), m.generalized_mass_kg);
        if !(m.damping_ratio >= 0.0) {
            cx.err(
                format!("{p}.damping_ratio"),
                format!("expected a value >= 0, found {}", m.damping_ratio),
            );
        }
        for key in m.shapes.keys() {
            if point_index(key).is_none() {
                cx.err(
                    format!("{p}.shapes.{key}"),
                    format!("shape given for unknown point `{key}`; points are: {known_points}"),
                );
            }
        }
        let missing: Vec<&str> = point_names
            .iter()
            .filter(|n| !m.shapes.contains_key(n.as_str()))
            .map(|n| n.as_str())
            .collect();
        if !missing.is_empty() {
            cx.err(
                format!("{p}.shapes"),
                format!(
                    "mode `{}` gives shapes for {} of {} points; missing: {} (every mode needs a shape at every point; use zeros where it does not move)",
                    m.name,
                    m.shapes.len() - m.shapes.keys().filter(|k| point_index(k).is_none()).count(),
                    point_names.len(),
                    missing.join(", ")
                ),
            );
        }
        let role = match m.treatment {
            Treatment::Truncated => {
                truncated.push(m.name.clone());
                continue;
            }
            Treatment::Dynamic => {
                n_dyn += 1;
                ModeRole::Dynamic { eta: 0, eta_dot: 0 }
            }
            Treatment::Residualized => {
                n_res += 1;
                ModeRole::Residualized { r: n_res - 1 }
            }
        };
        modes.push(Mode {
            name: m.name.clone(),
            omega: 2.0 * std::f64::consts::PI * m.frequency_hz,
            zeta: m.damping_ratio,
            mass: m.generalized_mass_kg,
            symmetry: m.symmetry,
            role,
        });
        kept_spec.push(j);
    }

    let mut points = Vec::new();
    for (name, ps) in s.points.iter() {
        let c_fix = match ps.orientation_deg {
            Some([r, p, y]) => {
                // Orientation angles are given relative to the file frame's axes; in the
                // structural frame, transform as t C t^T.
                let c = euler_321(r * DEG, p * DEG, y * DEG);
                match frame {
                    FrameSpec::Body => c,
                    FrameSpec::Structural => t * c * t.transpose(),
                }
            }
            None => Matrix3::identity(),
        };
        let mut phi = Vec::new();
        let mut psi = Vec::new();
        for &j in &kept_spec {
            let sh = s.modes[j].shapes.get(name);
            phi.push(
                sh.map(|x| to_body_vector(frame, x.translation))
                    .unwrap_or_default(),
            );
            psi.push(
                sh.map(|x| to_body_vector(frame, x.rotation))
                    .unwrap_or_default(),
            );
        }
        points.push(Point {
            name: name.clone(),
            position: to_body_position(frame, ps.position_m, cg),
            c_fix,
            phi,
            psi,
        });
    }

    // State layout.
    let mut states = Signals::default();
    let mut blocks = StateBlocks::default();
    let b0 = states.len();
    for n in ["x_n", "y_n", "z_n"] {
        states.push(n, "m");
    }
    blocks.pos_n = b0..states.len();
    let b0 = states.len();
    for n in ["quat_w", "quat_x", "quat_y", "quat_z"] {
        states.push(n, "-");
    }
    blocks.quat = b0..states.len();
    let b0 = states.len();
    for n in ["u", "v", "w"] {
        states.push(n, "m/s");
    }
    blocks.vel_b = b0..states.len();
    let b0 = states.len();
    for n in ["p", "q", "r"] {
        states.push(n, "rad/s");
    }
    blocks.omega_b = b0..states.len();
    let eta0 = states.len();
    for m in modes
        .iter()
        .filter(|m| matches!(m.role, ModeRole::Dynamic { .. }))
    {
        states.push(format!("eta.{}", m.name), "-");
    }
    blocks.eta = eta0..states.len();
    let etad0 = states.len();
    for m in modes
        .iter()
        .filter(|m| matches!(m.role, ModeRole::Dynamic { .. }))
    {
        states.push(format!("eta_dot.{}", m.name), "1/s");
    }
    blocks.eta_dot = etad0..states.len();
    let mut k = 0;
    for m in modes.iter_mut() {
        if let ModeRole::Dynamic { eta, eta_dot } = &mut m.role {
            *eta = eta0 + k;
            *eta_dot = etad0 + k;
            k += 1;
        }
    }
    debug_assert_eq!(k, n_dyn);

    // Inputs: surface commands, then throttles (in order of first use).
    let mut inputs = Signals::default();
    let mut input_limits = Vec::new();
    for sf in &s.surfaces {
        inputs.push(sf.name.clone(), "rad");
        input_limits.push((sf.min_deg * DEG, sf.max_deg * DEG));
    }
    for e in &s.engines {
        if inputs.index(&e.throttle).is_none() {
            if taken.contains_key(&e.throttle) {
                continue; // reported below
            }
            inputs.push(e.throttle.clone(), "-");
            input_limits.push((0.0, 1.0));
        }
    }

    // Surfaces and actuators.
    let b0 = states.len();
    let mut surfaces = Vec::new();
    for (i, sf) in s.surfaces.iter().enumerate() {
        let p = format!("surfaces[{i}]");
        if !(sf.min_deg < sf.max_deg) {
            cx.err(
                format!("{p}.max_deg"),
                format!(
                    "expected max_deg > min_deg ({}), found {}",
                    sf.min_deg, sf.max_deg
                ),
            );
        }
        if let Some(r) = sf.rate_limit_deg_s {
            cx.positive(&format!("{p}.rate_limit_deg_s"), r);
        }
        if let Some(pt) = &sf.point
            && point_index(pt).is_none()
        {
            cx.err(
                format!("{p}.point"),
                format!("unknown point `{pt}`; points are: {known_points}"),
            );
        }
        let actuator = match &sf.actuator {
            ActuatorSpec::None => {
                if sf.rate_limit_deg_s.is_some() {
                    cx.err(
                        format!("{p}.rate_limit_deg_s"),
                        "a rate limit needs an actuator with a state (first_order or second_order)",
                    );
                }
                Actuator::None
            }
            ActuatorSpec::FirstOrder { time_constant_s } => {
                cx.positive(&format!("{p}.actuator.time_constant_s"), *time_constant_s);
                let pos = states.push(format!("surface.{}", sf.name), "rad");
                Actuator::FirstOrder {
                    tau: *time_constant_s,
                    pos,
                }
            }
            ActuatorSpec::SecondOrder {
                natural_frequency_hz,
                damping_ratio,
            } => {
                cx.positive(
                    &format!("{p}.actuator.natural_frequency_hz"),
                    *natural_frequency_hz,
                );
                cx.positive(&format!("{p}.actuator.damping_ratio"), *damping_ratio);
                let pos = states.push(format!("surface.{}", sf.name), "rad");
                let rate = states.push(format!("surface_rate.{}", sf.name), "rad/s");
                Actuator::SecondOrder {
                    omega: 2.0 * std::f64::consts::PI * natural_frequency_hz,
                    zeta: *damping_ratio,
                    pos,
                    rate,
                }
            }
        };
        surfaces.push(Surface {
            name: sf.name.clone(),
            min: sf.min_deg * DEG,
            max: sf.max_deg * DEG,
            rate_limit: sf
                .rate_limit_deg_s
                .map(|r| r * DEG)
                .unwrap_or(f64::INFINITY),
            actuator,
            input: i,
        });
    }
    blocks.actuators = b0..states.len();

    // Aero variable resolution.
    let surface_names: Vec<&str> = s.surfaces.iter().map(|x| x.name.as_str()).collect();
    let resolve_var = |n: &str| {
        var::NAMES.iter().position(|v| *v == n).or_else(|| {
            surface_names
                .iter()
                .position(|v| *v == n)
                .map(|i| var::SURFACE0 + i)
        })
    };
    let allowed_vars = {
        let mut v: Vec<&str> = var::NAMES.to_vec();
        v.extend(surface_names.iter());
        v.join(", ")
    };

    // Engines.
    let b0 = states.len();
    let mut engines = Vec::new();
    for (i, e) in s.engines.iter().enumerate() {
        let p = format!("engines[{i}]");
        let point = match point_index(&e.point) {
            Some(ix) => ix,
            None => {
                cx.err(
                    format!("{p}.point"),
                    format!("unknown point `{}`; points are: {known_points}", e.point),
                );
                0
            }
        };
        cx.positive(&format!("{p}.max_thrust_n"), e.max_thrust_n);
        let axis = Vector3::from(e.thrust_axis);
        let axis = if axis.norm() > 0.0 {
            axis / axis.norm()
        } else {
            cx.err(format!("{p}.thrust_axis"), "expected a non-zero direction");
            Vector3::x()
        };
        let throttle = match inputs.index(&e.throttle) {
            Some(ix) if ix >= s.surfaces.len() => ix,
            _ => {
                cx.err(
                    format!("{p}.throttle"),
                    format!(
                        "throttle name `{}` is already used by a control surface",
                        e.throttle
                    ),
                );
                0
            }
        };
        let spool = e.spool_time_constant_s.map(|tau| {
            cx.positive(&format!("{p}.spool_time_constant_s"), tau);
            (tau, states.push(format!("engine.{}.thrust", e.name), "N"))
        });
        let tbl = e.thrust_table.as_ref().and_then(|t| {
            let res = |n: &str| match n {
                "altitude" => Some(var::ALTITUDE),
                "mach" => Some(var::MACH),
                _ => None,
            };
            table(cx, &format!("{p}.thrust_table"), t, &res, "altitude, mach")
        });
        engines.push(Engine {
            name: e.name.clone(),
            point,
            max_thrust: e.max_thrust_n,
            throttle,
            axis,
            spool,
            table: tbl,
        });
    }
    blocks.engines = b0..states.len();

    // Rigid aero build-up.
    let ax = s.aero.force_axes;
    let (f_names, f_terms): ([&str; 3], [&Vec<TermSpec>; 3]) = match ax {
        ForceAxes::Wind => (["CL", "CD", "CY"], [&s.aero.cl, &s.aero.cd, &s.aero.cy]),
        ForceAxes::Body => (["CX", "CY", "CZ"], [&s.aero.cx, &s.aero.cy, &s.aero.cz]),
    };
    let unused: &[(&str, &Vec<TermSpec>)] = match ax {
        ForceAxes::Wind => &[("CX", &s.aero.cx), ("CZ", &s.aero.cz)],
        ForceAxes::Body => &[("CL", &s.aero.cl), ("CD", &s.aero.cd)],
    };
    for (n, v) in unused {
        if !v.is_empty() {
            let axes = match ax {
                ForceAxes::Wind => "wind",
                ForceAxes::Body => "body",
            };
            cx.err(
                format!("aero.{n}"),
                format!(
                    "`{n}` does not belong to force_axes = \"{axes}\"; use {}",
                    f_names.join(", ")
                ),
            );
        }
    }
    let coef = |cx: &mut Ctx, name: &str, terms: &[TermSpec]| -> Coefficient {
        let mut out = Coefficient::default();
        for (i, t) in terms.iter().enumerate() {
            let p = format!("aero.{name}[{i}]");
            let mut factors = Vec::new();
            for (k, f) in t.factors.iter().enumerate() {
                match resolve_var(f) {
                    Some(ix) => factors.push(ix),
                    None => cx.err(
                        format!("{p}.factors[{k}]"),
                        format!("unknown factor `{f}`; expected one of: {allowed_vars}"),
                    ),
                }
            }
            let value = match (&t.constant, &t.table) {
                (Some(c), None) => Some(TermValue::Constant(*c)),
                (None, Some(tb)) => {
                    table(cx, &format!("{p}.table"), tb, &resolve_var, &allowed_vars)
                        .map(TermValue::Table)
                }
                (Some(_), Some(_)) => {
                    cx.err(p.clone(), "give either `constant` or `table`, not both");
                    None
                }
                (None, None) => {
                    cx.err(p.clone(), "a term needs `constant` or `table`");
                    None
                }
            };
            if let Some(value) = value {
                out.terms.push(Term { value, factors });
            }
        }
        out
    };
    let aero = BuildUp {
        forces: [
            coef(cx, f_names[0], f_terms[0]),
            coef(cx, f_names[1], f_terms[1]),
            coef(cx, f_names[2], f_terms[2]),
        ],
        moments: [
            coef(cx, "Cl", &s.aero.croll),
            coef(cx, "Cm", &s.aero.cpitch),
            coef(cx, "Cn", &s.aero.cyaw),
        ],
    };

    // GAF.
    let gaf = s
        .gaf
        .as_ref()
        .and_then(|g| build_gaf(cx, g, &modes, &truncated, &surface_names, &mut states));
    blocks.lags = match &gaf {
        Some(g) => g.lag_start..g.lag_start + g.n_lag_states,
        None => states.len()..states.len(),
    };

    // Sensors and outputs.
    let mut outputs = Signals::default();
    for (n, u) in out::STANDARD {
        outputs.push(n, u);
    }
    for sf in &s.surfaces {
        outputs.push(format!("surface.{}", sf.name), "rad");
    }
    for e in &s.engines {
        outputs.push(format!("thrust.{}", e.name), "N");
    }
    for m in &modes {
        if matches!(m.role, ModeRole::Residualized { .. }) {
            outputs.push(format!("eta.{}", m.name), "-");
        }
    }
    let mut sensors = Vec::new();
    for (i, se) in s.sensors.iter().enumerate() {
        let point = match point_index(&se.point) {
            Some(ix) => ix,
            None => {
                cx.err(
                    format!("sensors[{i}].point"),
                    format!("unknown point `{}`; points are: {known_points}", se.point),
                );
                0
            }
        };
        let output = outputs.len();
        let chans: &[(&str, &str)] = match se.kind {
            SensorKind::Accelerometer => &[("ax", "m/s^2"), ("ay", "m/s^2"), ("az", "m/s^2")],
            SensorKind::RateGyro => &[("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s")],
            SensorKind::Vane => &[("alpha", "rad"), ("beta", "rad")],
            SensorKind::Pitot => &[("airspeed", "m/s"), ("qbar", "Pa")],
        };
        for (c, u) in chans {
            outputs.push(format!("{}.{c}", se.name), u);
        }
        sensors.push(Sensor {
            name: se.name.clone(),
            point,
            kind: se.kind,
            output,
        });
    }

    // Control laws (after the outputs exist).
    let b0 = states.len();
    let mut control_laws = Vec::new();
    for (i, cl) in s.control_laws.iter().enumerate() {
        let p = format!("control_laws[{i}]");
        let Some(output) = outputs.index(&cl.output) else {
            cx.err(
                format!("{p}.output"),
                format!(
                    "unknown output `{}`; outputs are: {}",
                    cl.output,
                    outputs.names().join(", ")
                ),
            );
            continue;
        };
        let signal = if output < out::STANDARD.len() {
            if [out::NX, out::NY, out::NZ].contains(&output) {
                cx.err(format!("{p}.output"), format!("`{}` depends on the accelerations (an algebraic loop); feed back a rate, angle or air-data output", cl.output));
                continue;
            }
            FeedbackSignal::Standard(output)
        } else if let Some(k) = s
            .surfaces
            .iter()
            .position(|x| format!("surface.{}", x.name) == cl.output)
        {
            FeedbackSignal::Surface(k)
        } else if let Some(k) = s
            .engines
            .iter()
            .position(|x| format!("thrust.{}", x.name) == cl.output)
        {
            FeedbackSignal::Thrust(k)
        } else if let Some(se) = sensors.iter().position(|x| {
            output >= x.output
                && output < x.output + 3
                && cl.output.starts_with(&format!("{}.", x.name))
        }) {
            if sensors[se].kind == SensorKind::Accelerometer {
                cx.err(format!("{p}.output"), format!("accelerometer output `{}` depends on the accelerations (an algebraic loop); feed back a rate gyro, vane or pitot output", cl.output));
                continue;
            }
            FeedbackSignal::Sensor {
                sensor: se,
                channel: output - sensors[se].output,
            }
        } else {
            cx.err(format!("{p}.output"), format!("`{}` cannot be fed back (residualized modal displacements depend on the loads)", cl.output));
            continue;
        };
        let Some(command) = inputs.index(&cl.command) else {
            cx.err(
                format!("{p}.command"),
                format!(
                    "unknown input `{}`; inputs are: {}",
                    cl.command,
                    inputs.names().join(", ")
                ),
            );
            continue;
        };
        let has_state = if command < surfaces.len() {
            !matches!(surfaces[command].actuator, Actuator::None)
        } else {
            engines
                .iter()
                .filter(|e| e.throttle == command)
                .all(|e| e.spool.is_some())
        };
        if !has_state {
            cx.err(format!("{p}.command"), format!("`{}` has no actuator or spool state, so the loop would be algebraic; give the surface an actuator (or the engines a spool time constant)", cl.command));
        }
        if !cl.gain.is_finite() {
            cx.err(format!("{p}.gain"), "expected a finite number");
        }
        let num = cl.numerator.clone().unwrap_or_else(|| vec![1.0]);
        let den = cl.denominator.clone().unwrap_or_else(|| vec![1.0]);
        let strip =
            |v: &[f64]| -> Vec<f64> { v.iter().copied().skip_while(|x| *x == 0.0).collect() };
        let (num, den) = (strip(&num), strip(&den));
        if den.is_empty() {
            cx.err(
                format!("{p}.denominator"),
                "the denominator must not be zero",
            );
            continue;
        }
        let num = if num.is_empty() { vec![0.0] } else { num };
        let n = den.len() - 1;
        if num.len() - 1 > n {
            cx.err(
                format!("{p}.numerator"),
                format!("the transfer function is not proper: numerator degree {} exceeds denominator degree {n}", num.len() - 1),
            );
            continue;
        }
        let a: Vec<f64> = den[1..].iter().map(|v| v / den[0]).collect();
        let mut b = vec![0.0; n + 1 - num.len()];
        b.extend(num.iter().map(|v| v / den[0]));
        let d = b[0];
        // c_i for x_1..x_n: b_{n-i+1} - a_{n-i+1} d (1-based), see the module docs.
        let c: Vec<f64> = (1..=n).map(|i| b[n - i + 1] - a[n - i] * d).collect();
        let state = states.len();
        for k in 0..n {
            states.push(format!("law.{}.x{}", cl.name, k + 1), "-");
        }
        control_laws.push(ControlLaw {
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
    blocks.laws = b0..states.len();
    unique(
        cx,
        "control_laws",
        s.control_laws.iter().map(|m| m.name.as_str()),
        &mut BTreeMap::new(),
    );

    let mut loads = Signals::default();
    for (n, u) in [
        ("aero.fx", "N"),
        ("aero.fy", "N"),
        ("aero.fz", "N"),
        ("aero.mx", "N m"),
        ("aero.my", "N m"),
        ("aero.mz", "N m"),
        ("thrust.fx", "N"),
        ("thrust.fy", "N"),
        ("thrust.fz", "N"),
        ("thrust.mx", "N m"),
        ("thrust.my", "N m"),
        ("thrust.mz", "N m"),
    ] {
        loads.push(n, u);
    }
    for m in &modes {
        loads.push(format!("Q.{}", m.name), "N");
    }

    // Initial condition.
    let ic = &s.initial;
    cx.positive("initial.airspeed_m_s", ic.airspeed_m_s);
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
            Some(ix) => init_inputs[ix] = *v,
            None => cx.err(
                format!("initial.controls.{name}"),
                format!(
                    "unknown input `{name}`; inputs are: {}",
                    inputs.names().join(", ")
                ),
            ),
        }
    }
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
    let initial = InitialCondition {
        pos_n: Vector3::new(ic.north_m, ic.east_m, -ic.altitude_m),
        airspeed: ic.airspeed_m_s,
        alpha: ic.alpha_deg * DEG,
        beta: ic.beta_deg * DEG,
        euler: [ic.phi_deg * DEG, ic.theta_deg * DEG, ic.psi_deg * DEG],
        omega_b: Vector3::from(ic.rates_deg_s) * DEG,
        inputs: init_inputs,
        eta: init_eta,
    };

    Some(Model {
        name: s.metadata.name.clone(),
        mass: s.mass.mass_kg,
        inertia,
        inertia_inv,
        area: s.reference.area_m2,
        chord: s.reference.chord_m,
        span: s.reference.span_m,
        arp: to_body_position(frame, s.reference.aero_reference_point_m, cg),
        modes,
        truncated,
        n_residualized: n_res,
        points,
        surfaces,
        engines,
        sensors,
        force_axes: ax,
        aero,
        gaf,
        initial,
        states,
        blocks,
        inputs,
        outputs,
        loads,
        input_limits,
        control_laws,
    })
}

/// Rows of numbers -> row-major matrix of the given shape, or a diagnostic at `path`.
fn matrix(cx: &mut Ctx, path: &str, m: &[Vec<f64>], rows: usize, cols: usize) -> Option<Vec<f64>> {
    if m.len() != rows {
        cx.err(
            path,
            format!(
                "expected {rows} rows (one per name in gaf.outputs), found {}",
                m.len()
            ),
        );
        return None;
    }
    for (i, r) in m.iter().enumerate() {
        if r.len() != cols {
            cx.err(
                format!("{path}[{i}]"),
                format!(
                    "expected {cols} columns (one per name in gaf.inputs), found {}",
                    r.len()
                ),
            );
            return None;
        }
    }
    Some(m.iter().flatten().copied().collect())
}

fn build_gaf(
    cx: &mut Ctx,
    g: &crate::spec::GafSpec,
    modes: &[Mode],
    truncated: &[String],
    surfaces: &[&str],
    states: &mut Signals,
) -> Option<Gaf> {
    use crate::spec::RfaKind;
    cx.positive("gaf.reference_semichord_m", g.reference_semichord_m);
    let mode_names = modes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>();
    // Resolve rows/cols; truncated modes are dropped (None), unknown names are errors.
    let mut rows: Vec<Option<GafRow>> = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, r) in g.outputs.iter().enumerate() {
        if !seen.insert(r.as_str()) {
            cx.err(
                format!("gaf.outputs[{i}]"),
                format!("duplicate output `{r}`"),
            );
        }
        let row = match r.as_str() {
            "fx" => Some(GafRow::Force(0)),
            "fy" => Some(GafRow::Force(1)),
            "fz" => Some(GafRow::Force(2)),
            "mx" => Some(GafRow::Moment(0)),
            "my" => Some(GafRow::Moment(1)),
            "mz" => Some(GafRow::Moment(2)),
            n => match mode_names.iter().position(|m| *m == n) {
                Some(k) => Some(GafRow::Mode(k)),
                None if truncated.iter().any(|t| t == n) => None,
                None => {
                    cx.err(format!("gaf.outputs[{i}]"), format!("unknown output `{n}`; expected fx, fy, fz, mx, my, mz or a mode name ({})", mode_names.join(", ")));
                    None
                }
            },
        };
        rows.push(row);
    }
    let mut cols: Vec<Option<GafCol>> = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, c) in g.inputs.iter().enumerate() {
        if !seen.insert(c.as_str()) {
            cx.err(format!("gaf.inputs[{i}]"), format!("duplicate input `{c}`"));
        }
        let col = match c.as_str() {
            "alpha" => Some(GafCol::Alpha),
            "beta" => Some(GafCol::Beta),
            "p_nd" => Some(GafCol::PNd),
            "q_nd" => Some(GafCol::QNd),
            "r_nd" => Some(GafCol::RNd),
            n => {
                if let Some(k) = surfaces.iter().position(|s| *s == n) {
                    Some(GafCol::Surface(k))
                } else if let Some(k) = mode_names.iter().position(|m| *m == n) {
                    Some(GafCol::Mode(k))
                } else if truncated.iter().any(|t| t == n) {
                    None
                } else {
                    cx.err(format!("gaf.inputs[{i}]"), format!("unknown input `{n}`; expected alpha, beta, p_nd, q_nd, r_nd, a surface ({}) or a mode ({})", surfaces.join(", "), mode_names.join(", ")));
                    None
                }
            }
        };
        cols.push(col);
    }
    let nr = g.outputs.len();
    let nc = g.inputs.len();
    let is_rigid_row = |r: usize| matches!(rows[r], Some(GafRow::Force(_) | GafRow::Moment(_)));
    let is_rigid_col = |c: usize| {
        matches!(
            cols[c],
            Some(GafCol::Alpha | GafCol::Beta | GafCol::PNd | GafCol::QNd | GafCol::RNd)
        )
    };
    let is_ctrl_col = |c: usize| matches!(cols[c], Some(GafCol::Surface(_)));
    // The RR block belongs to the build-up; rigid-motion columns take no A1/A2.
    let check_rules = |cx: &mut Ctx, path: &str, k: usize, m: &[f64], ncols: usize, lag: bool| {
        for r in 0..nr {
            for c in 0..ncols.min(nc) {
                let v = m[r * ncols + c];
                if v == 0.0 {
                    continue;
                }
                if is_rigid_row(r) && (is_rigid_col(c) || is_ctrl_col(c)) {
                    cx.err(
                        format!("{path}[{r}][{c}]"),
                        format!("rigid-force row `{}` x rigid/control input `{}` is the RR part: it belongs in the coefficient build-up (aero), not in the GAF; expected 0", g.outputs[r], g.inputs[c]),
                    );
                } else if !lag && k > 0 && is_rigid_col(c) {
                    cx.err(
                        format!("{path}[{r}][{c}]"),
                        format!("rigid-motion input `{}` enters through A0 (and lag terms) only (its rates are inputs p_nd, q_nd, r_nd); expected 0", g.inputs[c]),
                    );
                }
            }
        }
    };
    // Tabulated data (used by fit-aero and p-k) is checked here so that bad tables fail on load.
    if let Some(u) = &g.unsteady {
        for (i, t) in u.tabulated.iter().enumerate() {
            let p = format!("gaf.unsteady.tabulated[{i}]");
            if i > 0 && !(t.mach > u.tabulated[i - 1].mach) {
                cx.err(
                    format!("{p}.mach"),
                    format!(
                        "tabulated nodes must be sorted by strictly increasing Mach; {} follows {}",
                        t.mach,
                        u.tabulated[i - 1].mach
                    ),
                );
            }
            if t.k.is_empty() {
                cx.err(format!("{p}.k"), "expected at least one reduced frequency");
            }
            if t.k.first().is_some_and(|k| *k < 0.0) {
                cx.err(format!("{p}.k[0]"), "reduced frequencies must be >= 0");
            }
            for j in 1..t.k.len() {
                if !(t.k[j] > t.k[j - 1]) {
                    cx.err(format!("{p}.k[{j}]"), format!("reduced frequencies must be strictly increasing: {} does not exceed {}", t.k[j], t.k[j - 1]));
                    break;
                }
            }
            for (part, v) in [("real", &t.real), ("imag", &t.imag)] {
                if v.len() != t.k.len() {
                    cx.err(
                        format!("{p}.{part}"),
                        format!(
                            "expected one matrix per reduced frequency ({}), found {}",
                            t.k.len(),
                            v.len()
                        ),
                    );
                    continue;
                }
                for (j, m) in v.iter().enumerate() {
                    if matrix(cx, &format!("{p}.{part}[{j}]"), m, nr, nc).is_none() {
                        break;
                    }
                }
            }
        }
        if let Some(r) = &u.fit.lag_roots {
            for (l, b) in r.iter().enumerate() {
                if !(*b > 0.0) {
                    cx.err(
                        format!("gaf.unsteady.fit.lag_roots[{l}]"),
                        format!("lag roots must be positive, found {b}"),
                    );
                }
            }
        }
    }
    struct RawNode {
        mach: f64,
        a: [Vec<f64>; 3],
        lag: Vec<f64>,
    }
    let mut raw: Vec<RawNode> = Vec::new();
    let mut lag = Lag::None;
    match (
        &g.quasi_steady,
        g.unsteady.as_ref().filter(|u| !u.models.is_empty()),
    ) {
        (Some(_), Some(_)) => {
            cx.err(
                "gaf.quasi_steady",
                "give either `quasi_steady` or `unsteady.models`, not both",
            );
            return None;
        }
        (None, None) => {
            if g.unsteady.as_ref().is_none_or(|u| u.tabulated.is_empty()) {
                cx.err("gaf", "missing `quasi_steady` (or `unsteady.models`)");
            }
            // Only tabulated data: loadable so that `flexair fit-aero` can fit it; the model
            // then has no flexible aerodynamics.
            return None;
        }
        (Some(qs), None) => {
            let a0 = matrix(cx, "gaf.quasi_steady.a0", &qs.a0, nr, nc);
            let a1 = qs
                .a1
                .as_ref()
                .map(|m| matrix(cx, "gaf.quasi_steady.a1", m, nr, nc))
                .unwrap_or(Some(vec![0.0; nr * nc]));
            let a2 = qs
                .a2
                .as_ref()
                .map(|m| matrix(cx, "gaf.quasi_steady.a2", m, nr, nc))
                .unwrap_or(Some(vec![0.0; nr * nc]));
            let (Some(a0), Some(a1), Some(a2)) = (a0, a1, a2) else {
                return None;
            };
            for (k, m) in [&a0, &a1, &a2].iter().enumerate() {
                check_rules(cx, &format!("gaf.quasi_steady.a{k}"), k, m, nc, false);
            }
            raw.push(RawNode {
                mach: 0.0,
                a: [a0, a1, a2],
                lag: vec![],
            });
        }
        (None, Some(u)) => {
            for (i, md) in u.models.iter().enumerate() {
                let p = format!("gaf.unsteady.models[{i}]");
                if i > 0 && !(md.mach > u.models[i - 1].mach) {
                    cx.err(
                        format!("{p}.mach"),
                        format!(
                            "models must be sorted by strictly increasing Mach; {} follows {}",
                            md.mach,
                            u.models[i - 1].mach
                        ),
                    );
                }
                let a0 = matrix(cx, &format!("{p}.a0"), &md.a0, nr, nc);
                let a1 = md
                    .a1
                    .as_ref()
                    .map(|m| matrix(cx, &format!("{p}.a1"), m, nr, nc))
                    .unwrap_or(Some(vec![0.0; nr * nc]));
                let a2 = md
                    .a2
                    .as_ref()
                    .map(|m| matrix(cx, &format!("{p}.a2"), m, nr, nc))
                    .unwrap_or(Some(vec![0.0; nr * nc]));
                let (Some(a0), Some(a1), Some(a2)) = (a0, a1, a2) else {
                    continue;
                };
                for (k, m) in [&a0, &a1, &a2].iter().enumerate() {
                    check_rules(cx, &format!("{p}.a{k}"), k, m, nc, false);
                }
                let lagv = match u.kind {
                    RfaKind::Roger => {
                        let (Some(roots), Some(mats)) = (&md.lag_roots, &md.lag_matrices) else {
                            cx.err(
                                p.clone(),
                                "a Roger model needs `lag_roots` and `lag_matrices`",
                            );
                            continue;
                        };
                        if md.r.is_some() || md.d.is_some() || md.e.is_some() {
                            cx.err(
                                p.clone(),
                                "`r`, `d`, `e` belong to kind = \"minimum_state\"",
                            );
                        }
                        for (l, b) in roots.iter().enumerate() {
                            if !(*b > 0.0) {
                                cx.err(
                                    format!("{p}.lag_roots[{l}]"),
                                    format!("lag roots must be positive (reduced), found {b}"),
                                );
                            }
                        }
                        match &lag {
                            Lag::Roger { roots: r0 } if r0 != roots => cx.err(
                                format!("{p}.lag_roots"),
                                format!("lag roots {roots:?} differ from those of models[0] (Mach {}): {r0:?}; interpolation between flight conditions needs shared lag roots", u.models[0].mach),
                            ),
                            Lag::None => lag = Lag::Roger { roots: roots.clone() },
                            _ => {}
                        }
                        if mats.len() != roots.len() {
                            cx.err(
                                format!("{p}.lag_matrices"),
                                format!(
                                    "expected one matrix per lag root ({}), found {}",
                                    roots.len(),
                                    mats.len()
                                ),
                            );
                            continue;
                        }
                        let mut v = Vec::new();
                        for (l, m) in mats.iter().enumerate() {
                            if let Some(mm) =
                                matrix(cx, &format!("{p}.lag_matrices[{l}]"), m, nr, nc)
                            {
                                check_rules(
                                    cx,
                                    &format!("{p}.lag_matrices[{l}]"),
                                    3,
                                    &mm,
                                    nc,
                                    true,
                                );
                                v.extend(mm);
                            }
                        }
                        v
                    }
                    RfaKind::MinimumState => {
                        let (Some(r), Some(d), Some(e)) = (&md.r, &md.d, &md.e) else {
                            cx.err(p.clone(), "a minimum-state model needs `r`, `d` and `e`");
                            continue;
                        };
                        let nl = r.len();
                        for (l, b) in r.iter().enumerate() {
                            if !(*b < 0.0) {
                                cx.err(format!("{p}.r[{l}]"), format!("the diagonal of R must be negative (stable lags), found {b}"));
                            }
                        }
                        let Some(dm) = matrix(cx, &format!("{p}.d"), d, nr, nl) else {
                            continue;
                        };
                        if e.len() != nl || e.iter().any(|row| row.len() != nc) {
                            cx.err(
                                format!("{p}.e"),
                                format!("expected {nl} x {nc} (n_lag x inputs)"),
                            );
                            continue;
                        }
                        let em: Vec<f64> = e.iter().flatten().copied().collect();
                        match &lag {
                            Lag::MinimumState { r: r0, e: e0 } if r0 != r || *e0 != em => cx.err(
                                format!("{p}.r"),
                                format!("R and E differ from those of models[0] (Mach {}); interpolation between flight conditions needs shared R and E", u.models[0].mach),
                            ),
                            Lag::None => lag = Lag::MinimumState { r: r.clone(), e: em },
                            _ => {}
                        }
                        check_rules(cx, &format!("{p}.d"), 3, &dm, nl, true);
                        dm
                    }
                };
                raw.push(RawNode {
                    mach: md.mach,
                    a: [a0, a1, a2],
                    lag: lagv,
                });
            }
        }
    }
    if raw.is_empty() {
        return None;
    }
    // Keep only rows/cols that survive truncation.
    let keep_r: Vec<usize> = (0..nr).filter(|&r| rows[r].is_some()).collect();
    let keep_c: Vec<usize> = (0..nc).filter(|&c| cols[c].is_some()).collect();
    let sub = |m: &[f64], ncols: usize, cols_keep: &[usize]| -> Vec<f64> {
        let mut out = Vec::with_capacity(keep_r.len() * cols_keep.len());
        for &r in &keep_r {
            for &c in cols_keep {
                out.push(m[r * ncols + c]);
            }
        }
        out
    };
    let (krn, kcn) = (keep_r.len(), keep_c.len());
    let all_lag_cols: Vec<usize> = match &lag {
        Lag::MinimumState { r, .. } => (0..r.len()).collect(),
        _ => vec![],
    };
    let nodes: Vec<GafNode> = raw
        .iter()
        .map(|n| {
            let (a0, a1) = (sub(&n.a[0], nc, &keep_c), sub(&n.a[1], nc, &keep_c));
            // The lag blocks to the right of A0 and A1: Roger A3, A4, ... (rows x cols each, so
            // that row r applies all lags in one dot product), minimum-state D (rows x n_lag).
            let lag_blocks: Vec<(Vec<f64>, usize)> = match &lag {
                Lag::None => vec![],
                Lag::Roger { roots } => (0..roots.len())
                    .map(|l| {
                        let a = &n.lag[l * nr * nc..(l + 1) * nr * nc];
                        (sub(a, nc, &keep_c), kcn)
                    })
                    .collect(),
                Lag::MinimumState { r, .. } => vec![(sub(&n.lag, r.len(), &all_lag_cols), r.len())],
            };
            let mut blocks: Vec<(&[f64], usize)> = vec![(&a0, kcn), (&a1, kcn)];
            blocks.extend(lag_blocks.iter().map(|(b, c)| (b.as_slice(), *c)));
            let fused = fused_rows(krn, &blocks);
            GafNode {
                mach: n.mach,
                matrices: flexair_aero::gaf::QuasiSteadyGaf::from_row_major(
                    g.reference_semichord_m,
                    krn,
                    kcn,
                    a0,
                    a1,
                    sub(&n.a[2], nc, &keep_c),
                ),
                fused,
            }
        })
        .collect();
    let lag = match lag {
        Lag::MinimumState { r, e } => {
            let nl = r.len();
            let mut ek = Vec::with_capacity(nl * kcn);
            for l in 0..nl {
                for &c in &keep_c {
                    ek.push(e[l * nc + c]);
                }
            }
            Lag::MinimumState { r, e: ek }
        }
        other => other,
    };
    // Lag states.
    let lag_start = states.len();
    match &lag {
        Lag::None => {}
        Lag::Roger { roots } => {
            for l in 0..roots.len() {
                for &c in &keep_c {
                    states.push(format!("lag{}.{}", l + 1, g.inputs[c]), "-");
                }
            }
        }
        Lag::MinimumState { r, .. } => {
            for l in 0..r.len() {
                states.push(format!("lag{}", l + 1), "-");
            }
        }
    }
    let n_lag_states = states.len() - lag_start;
    Some(Gaf {
        rows: keep_r.iter().filter_map(|&r| rows[r]).collect(),
        cols: keep_c.iter().filter_map(|&c| cols[c]).collect(),
        semichord: g.reference_semichord_m,
        nodes,
        lag,
        lag_start,
        n_lag_states,
        static_consistency: g.static_consistency,
    })
}

/// The row-major blocks `(data, cols)` of `rows` rows each, side by side: [B1 | B2 | ...].
fn fused_rows(rows: usize, blocks: &[(&[f64], usize)]) -> flexair_aero::kernel::Dense {
    let cols: usize = blocks.iter().map(|b| b.1).sum();
    let mut v = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for &(b, bc) in blocks {
            v.extend_from_slice(&b[r * bc..(r + 1) * bc]);
        }
    }
    flexair_aero::kernel::Dense::from_row_major(rows, cols, v)
}
