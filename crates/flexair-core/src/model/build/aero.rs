//! `[aero]`: the rigid coefficient build-up.

use super::Ctx;
use super::convert::table;
use super::convert::to_body_position;
use super::mass::Body;
use crate::components::aero::rigid::RigidAero;
use crate::model::{DisturbanceRole, ForceAxes, Sensors, Signals, Structure, Zone, Zones, var};
use crate::spec::{AircraftSpec, TermSpec};
use flexair_aero::buildup::{BuildUp, Coefficient, Term, TermValue};

/// Resolves the aerodynamic variable names (the fixed variables and the surfaces).
struct Vars<'a> {
    surfaces: Vec<&'a str>,
    allowed: String,
}

impl Vars<'_> {
    fn resolve(&self, n: &str) -> Option<usize> {
        var::NAMES.iter().position(|v| *v == n).or_else(|| {
            self.surfaces
                .iter()
                .position(|v| *v == n)
                .map(|i| var::SURFACE0 + i)
        })
    }
}

/// One coefficient: its terms with resolved factors and tables.
fn coefficient(cx: &mut Ctx, vars: &Vars, name: &str, terms: &[TermSpec]) -> Coefficient {
    let mut out = Coefficient::default();
    let resolve = |n: &str| vars.resolve(n);
    for (i, t) in terms.iter().enumerate() {
        let p = format!("aero.{name}[{i}]");
        let mut factors = Vec::new();
        for (k, f) in t.factors.iter().enumerate() {
            match vars.resolve(f) {
                Some(ix) => factors.push(ix),
                None => cx.err(
                    format!("{p}.factors[{k}]"),
                    format!("unknown factor `{f}`; expected one of: {}", vars.allowed),
                ),
            }
        }
        let value = match (&t.constant, &t.table) {
            (Some(c), None) => Some(TermValue::Constant(*c)),
            (None, Some(tb)) => {
                table(cx, &format!("{p}.table"), tb, &resolve, &vars.allowed).map(TermValue::Table)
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
}

pub(super) fn build(cx: &mut Ctx, s: &AircraftSpec, body: &Body) -> RigidAero {
    let surfaces: Vec<&str> = s.surfaces.iter().map(|x| x.name.as_str()).collect();
    let allowed = {
        let mut v: Vec<&str> = var::NAMES.to_vec();
        v.extend(surfaces.iter());
        v.join(", ")
    };
    let vars = Vars { surfaces, allowed };
    let ax = s.aero().force_axes;
    let (f_names, f_terms): ([&str; 3], [&Vec<TermSpec>; 3]) = match ax {
        ForceAxes::Wind | ForceAxes::Stability => (
            ["CL", "CD", "CY"],
            [&s.aero().cl, &s.aero().cd, &s.aero().cy],
        ),
        ForceAxes::Body => (
            ["CX", "CY", "CZ"],
            [&s.aero().cx, &s.aero().cy, &s.aero().cz],
        ),
    };
    let unused: &[(&str, &Vec<TermSpec>)] = match ax {
        ForceAxes::Wind | ForceAxes::Stability => &[("CX", &s.aero().cx), ("CZ", &s.aero().cz)],
        ForceAxes::Body => &[("CL", &s.aero().cl), ("CD", &s.aero().cd)],
    };
    for (n, v) in unused {
        if !v.is_empty() {
            let axes = match ax {
                ForceAxes::Wind => "wind",
                ForceAxes::Body => "body",
                ForceAxes::Stability => "stability",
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
    let buildup = BuildUp::new(
        [
            coefficient(cx, &vars, f_names[0], f_terms[0]),
            coefficient(cx, &vars, f_names[1], f_terms[1]),
            coefficient(cx, &vars, f_names[2], f_terms[2]),
        ],
        [
            coefficient(cx, &vars, "Cl", &s.aero().croll),
            coefficient(cx, &vars, "Cm", &s.aero().cpitch),
            coefficient(cx, &vars, "Cn", &s.aero().cyaw),
        ],
    );
    RigidAero {
        force_axes: ax,
        buildup,
        reference: body.reference,
    }
}

/// `aero.zones`: names unique, positions in body axes from the CG, finite slopes.
pub(super) fn zones(cx: &mut Ctx, s: &AircraftSpec) -> Zones {
    let mut taken = std::collections::BTreeMap::new();
    super::unique(
        cx,
        "aero.zones",
        s.aero().zones.iter().map(|z| z.name.as_str()),
        &mut taken,
    );
    let mut zones = Vec::new();
    for (i, z) in s.aero().zones.iter().enumerate() {
        let p = format!("aero.zones[{i}]");
        if z.position_m.iter().any(|v| !v.is_finite()) {
            cx.err(
                format!("{p}.position_m"),
                format!("expected a finite position, found {:?}", z.position_m),
            );
        }
        for (k, v) in [("cl_alpha", z.cl_alpha), ("cy_beta", z.cy_beta)] {
            if !v.is_finite() {
                cx.err(
                    format!("{p}.{k}"),
                    format!("expected a finite value, found {v}"),
                );
            }
        }
        zones.push(Zone {
            name: z.name.clone(),
            position_b: to_body_position(s.reference().frame, z.position_m, s.mass().cg_m),
            cl_alpha: z.cl_alpha,
            cy_beta: z.cy_beta,
            cl0: z.cl0,
        });
    }
    Zones {
        zones,
        ..Default::default()
    }
}

/// The sensors' sampling points (with zones): their body x and the zone nearest in x.
pub(super) fn sensor_points(zones: &mut Zones, sensors: &Sensors, st: &Structure) {
    if !zones.any() {
        return;
    }
    for se in &sensors.sensors {
        let x = st.points[se.point].position.x;
        let nearest = (0..zones.zones.len())
            .min_by(|&a, &b| {
                let da = (zones.zones[a].position_b.x - x).abs();
                let db = (zones.zones[b].position_b.x - x).abs();
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        zones.sensor_x.push(x);
        zones.sensor_zone.push(nearest);
    }
    zones.index_samples();
}

/// The disturbance inputs of `zones` with their roles (`components::zones`).
pub(super) fn disturbances(zones: &Zones) -> (Signals, Vec<DisturbanceRole>) {
    let mut sig = Signals::default();
    let mut roles = Vec::new();
    if zones.any() {
        sig.push("gust_u", "m/s");
        roles.push(DisturbanceRole::Gust {
            zone: None,
            axis: 0,
        });
        for (z, zone) in zones.zones.iter().enumerate() {
            for (axis, c) in [(1, "v"), (2, "w")] {
                sig.push(format!("gust_{c}.{}", zone.name), "m/s");
                roles.push(DisturbanceRole::Gust {
                    zone: Some(z),
                    axis,
                });
            }
        }
    } else {
        for (axis, c) in ["u", "v", "w"].iter().enumerate() {
            sig.push(format!("gust_{c}"), "m/s");
            roles.push(DisturbanceRole::Gust { zone: None, axis });
        }
    }
    (sig, roles)
}
