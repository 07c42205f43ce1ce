//! `[points]` and `[[modes]]`: the structure, and the rigid-body and modal state blocks.

use super::convert::{DEG, euler_321, to_body_position, to_body_vector};
use super::{Ctx, Layouts, unique};
use crate::model::{Mode, ModeRole, Point, StateRole, Structure, var};
use crate::spec::{AircraftSpec, FrameSpec, ModeSpec, Treatment};
use nalgebra::Matrix3;
use std::collections::BTreeMap;

/// Unique names per section; surfaces take `taken` (the input namespace) and must not be
/// aerodynamic variable names.
pub(super) fn check_names(cx: &mut Ctx, s: &AircraftSpec, taken: &mut BTreeMap<String, String>) {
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
        taken,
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
}

/// The point names as the error messages list them.
pub(super) fn known_points(s: &AircraftSpec) -> String {
    s.points
        .keys()
        .map(|s| s.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Index of a point of `s` by name (the order of the file's `points` table).
pub(super) fn point_index(s: &AircraftSpec, name: &str) -> Option<usize> {
    s.points.keys().position(|p| p == name)
}

/// The point index of `name` at `path`, or a diagnostic (and 0).
pub(super) fn point_at(cx: &mut Ctx, s: &AircraftSpec, path: &str, name: &str) -> usize {
    match point_index(s, name) {
        Some(ix) => ix,
        None => {
            cx.err(
                path,
                format!("unknown point `{name}`; points are: {}", known_points(s)),
            );
            0
        }
    }
}

/// Checks of one mode; its role (states assigned later) or None when truncated.
fn mode_role(
    cx: &mut Ctx,
    s: &AircraftSpec,
    j: usize,
    m: &ModeSpec,
    n_res: &mut usize,
) -> Option<ModeRole> {
    let p = format!("modes[{j}]");
    if s.structure.is_some() {
        for (key, v) in [
            ("frequency_hz", m.frequency_hz),
            ("damping_ratio", m.damping_ratio),
            ("generalized_mass_kg", m.generalized_mass_kg),
        ] {
            if v.is_some() {
                cx.err(
                    format!("{p}.{key}"),
                    "not allowed with the full generalized matrices of `[structure]` (they give the mode's mass, stiffness and damping); remove it",
                );
            }
        }
        if m.treatment == Treatment::Residualized {
            cx.err(
                format!("{p}.treatment"),
                "`residualized` needs diagonal modal equations; with the full generalized matrices of `[structure]` a mode is `dynamic` or `truncated`",
            );
        }
    } else {
        let mut need = |key: &str, v: Option<f64>| -> f64 {
            v.unwrap_or_else(|| {
                cx.err(
                    format!("{p}.{key}"),
                    format!("missing `{key}` (required unless `[structure]` gives the full generalized matrices)"),
                );
                f64::NAN
            })
        };
        let (f, z, gm) = (
            need("frequency_hz", m.frequency_hz),
            need("damping_ratio", m.damping_ratio),
            need("generalized_mass_kg", m.generalized_mass_kg),
        );
        if m.frequency_hz.is_some() {
            cx.positive_at_most(
                &format!("{p}.frequency_hz"),
                f,
                super::MAX_FREQUENCY_HZ,
                "Hz",
                "the highest natural frequency of a mode",
            );
        }
        if m.generalized_mass_kg.is_some() {
            cx.positive(&format!("{p}.generalized_mass_kg"), gm);
        }
        if m.damping_ratio.is_some() && !(z >= 0.0) {
            cx.err(
                format!("{p}.damping_ratio"),
                format!("expected a value >= 0, found {z}"),
            );
        }
    }
    for key in m.shapes.keys() {
        if point_index(s, key).is_none() {
            cx.err(
                format!("{p}.shapes.{key}"),
                format!(
                    "shape given for unknown point `{key}`; points are: {}",
                    known_points(s)
                ),
            );
        }
    }
    let missing: Vec<&str> = s
        .points
        .keys()
        .filter(|n| !m.shapes.contains_key(n.as_str()))
        .map(|n| n.as_str())
        .collect();
    if !missing.is_empty() {
        cx.err(
            format!("{p}.shapes"),
            format!(
                "mode `{}` gives shapes for {} of {} points; missing: {} (every mode needs a shape at every point; use zeros where it does not move)",
                m.name,
                m.shapes.len() - m.shapes.keys().filter(|k| point_index(s, k).is_none()).count(),
                s.points.len(),
                missing.join(", ")
            ),
        );
    }
    match m.treatment {
        Treatment::Truncated => None,
        Treatment::Dynamic => Some(ModeRole::Dynamic { eta: 0, eta_dot: 0 }),
        Treatment::Residualized => {
            *n_res += 1;
            Some(ModeRole::Residualized { r: *n_res - 1 })
        }
    }
}

/// Points with the shapes of the kept modes `kept` (spec indices), in body axes.
fn points(s: &AircraftSpec, kept: &[usize], frame: FrameSpec, t: Matrix3<f64>) -> Vec<Point> {
    let cg = s.mass().cg_m;
    s.points
        .iter()
        .map(|(name, ps)| {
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
            let shape = |j: usize| s.modes[j].shapes.get(name);
            Point {
                name: name.clone(),
                position: to_body_position(frame, ps.position_m, cg),
                c_fix,
                phi: kept
                    .iter()
                    .map(|&j| {
                        shape(j)
                            .map(|x| to_body_vector(frame, x.translation))
                            .unwrap_or_default()
                    })
                    .collect(),
                psi: kept
                    .iter()
                    .map(|&j| {
                        shape(j)
                            .map(|x| to_body_vector(frame, x.rotation))
                            .unwrap_or_default()
                    })
                    .collect(),
            }
        })
        .collect()
}

/// The rigid-body blocks (position, quaternion, velocity, rates), then eta and eta' of the
/// dynamic modes (whose roles get their state indices).
fn rigid_and_modal_states(lay: &mut Layouts, modes: &mut [Mode]) {
    let b0 = lay.states.len();
    for (a, n) in ["x_n", "y_n", "z_n"].into_iter().enumerate() {
        lay.state(n, "m", StateRole::Position { axis: a });
    }
    lay.blocks.pos_n = b0..lay.states.len();
    let b0 = lay.states.len();
    for (a, n) in ["quat_w", "quat_x", "quat_y", "quat_z"]
        .into_iter()
        .enumerate()
    {
        lay.state(n, "-", StateRole::Quaternion { index: a });
    }
    lay.blocks.quat = b0..lay.states.len();
    let b0 = lay.states.len();
    for (a, n) in ["u", "v", "w"].into_iter().enumerate() {
        lay.state(n, "m/s", StateRole::Velocity { axis: a });
    }
    lay.blocks.vel_b = b0..lay.states.len();
    let b0 = lay.states.len();
    for (a, n) in ["p", "q", "r"].into_iter().enumerate() {
        lay.state(n, "rad/s", StateRole::Rate { axis: a });
    }
    lay.blocks.omega_b = b0..lay.states.len();
    let dynamic: Vec<usize> = (0..modes.len())
        .filter(|&k| matches!(modes[k].role, ModeRole::Dynamic { .. }))
        .collect();
    let eta0 = lay.states.len();
    for &k in &dynamic {
        lay.state(
            format!("eta.{}", modes[k].name),
            "-",
            StateRole::ModalDisplacement { mode: k },
        );
    }
    lay.blocks.eta = eta0..lay.states.len();
    let etad0 = lay.states.len();
    for &k in &dynamic {
        lay.state(
            format!("eta_dot.{}", modes[k].name),
            "1/s",
            StateRole::ModalRate { mode: k },
        );
    }
    lay.blocks.eta_dot = etad0..lay.states.len();
    for (i, &k) in dynamic.iter().enumerate() {
        modes[k].role = ModeRole::Dynamic {
            eta: eta0 + i,
            eta_dot: etad0 + i,
        };
    }
}

/// Modes, points and the rigid and modal state blocks.
pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    t: Matrix3<f64>,
    lay: &mut Layouts,
) -> Structure {
    let frame = s.reference().frame;
    let mut modes = Vec::new();
    let mut truncated = Vec::new();
    let mut kept_spec = Vec::new();
    let mut n_res = 0;
    for (j, m) in s.modes.iter().enumerate() {
        let Some(role) = mode_role(cx, s, j, m, &mut n_res) else {
            truncated.push(m.name.clone());
            continue;
        };
        modes.push(Mode {
            name: m.name.clone(),
            omega: 2.0 * std::f64::consts::PI * m.frequency_hz.unwrap_or(f64::NAN),
            zeta: m.damping_ratio.unwrap_or(f64::NAN),
            mass: m.generalized_mass_kg.unwrap_or(f64::NAN),
            symmetry: m.symmetry,
            role,
        });
        kept_spec.push(j);
    }
    let full = s
        .structure
        .as_ref()
        .and_then(|ss| super::matrices::build(cx, s, ss, &kept_spec));
    if let Some(mm) = &full {
        // Diagonal equivalents (components::structure module docs).
        let n = kept_spec.len();
        for (a, md) in modes.iter_mut().enumerate() {
            let (m, c, k) = (
                mm.mass[a * n + a],
                mm.damping[a * n + a],
                mm.stiffness[a * n + a],
            );
            md.mass = m;
            md.omega = (k / m).sqrt();
            md.zeta = c / (2.0 * (k * m).sqrt());
        }
    }
    let points = points(s, &kept_spec, frame, t);
    rigid_and_modal_states(lay, &mut modes);
    let st = Structure::new(modes, truncated, points);
    match full {
        Some(mm) => st.with_matrices(mm),
        None => st,
    }
}
