//! `[[masses]]` and `[[stations]]`: lumped masses at points and the monitoring stations, with
//! their outputs after every other output (docs/loads.md).

use super::convert::{DEG, euler_321, frame_rotation, to_body_position};
use super::structure::point_at;
use super::{Ctx, Layouts, unique};
use crate::components::stations::{COMPONENTS, LumpedMass, Station, StationMethod, Stations};
use crate::model::{OutputRole, Propulsion, Structure};
use crate::spec::{self, AircraftSpec, FrameSpec};
use nalgebra::Matrix3;
use std::collections::BTreeMap;

/// The lumped masses and stations of `s`; their outputs are appended to `lay` (none without
/// stations). `notes` gets the comparison of the lumped masses with `[mass]`.
pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    st: &Structure,
    prop: &Propulsion,
    zones: &crate::components::zones::Zones,
    lay: &mut Layouts,
    notes: &mut Vec<String>,
) -> Stations {
    let frame = s.reference().frame;
    let mut masses = Vec::new();
    for (i, m) in s.masses.iter().enumerate() {
        let p = format!("masses[{i}]");
        let point = point_at(cx, s, &format!("{p}.point"), &m.point);
        if !(m.mass_kg > 0.0 && m.mass_kg.is_finite()) {
            cx.err(
                format!("{p}.mass_kg"),
                format!("expected a positive mass, found {}", m.mass_kg),
            );
        }
        masses.push(LumpedMass {
            point,
            mass: m.mass_kg,
        });
    }
    if !s.masses.is_empty() && s.mass().mass_kg > 0.0 {
        let total: f64 = s.masses.iter().map(|m| m.mass_kg).sum();
        if (total - s.mass().mass_kg).abs() > 1e-6 * s.mass().mass_kg {
            notes.push(format!(
                "the lumped masses ([[masses]]) sum to {total} kg and [mass] gives {} kg: the rigid-body motion uses [mass], the station force summation the lumped masses",
                s.mass().mass_kg
            ));
        }
    }
    unique(
        cx,
        "stations",
        s.stations.iter().map(|x| x.name.as_str()),
        &mut BTreeMap::new(),
    );
    let mut stations = Vec::new();
    for (i, sp) in s.stations.iter().enumerate() {
        if let Some(station) = station(cx, s, st, (prop, zones), &masses, i, sp, frame) {
            stations.push(station);
        }
    }
    if !s.stations.is_empty() {
        let b0 = lay.outputs.len();
        for (i, sp) in s.stations.iter().enumerate() {
            for (c, (n, u)) in COMPONENTS.into_iter().enumerate() {
                lay.output(
                    format!("load.{}.{n}", sp.name),
                    u,
                    OutputRole::Station {
                        station: i,
                        component: c,
                    },
                );
            }
        }
        lay.output_blocks.stations = b0..lay.outputs.len();
    } else {
        let n = lay.outputs.len();
        lay.output_blocks.stations = n..n;
    }
    Stations { masses, stations }
}

/// One station, checked.
#[allow(clippy::too_many_arguments)]
fn station(
    cx: &mut Ctx,
    s: &AircraftSpec,
    st: &Structure,
    (prop, zones): (&Propulsion, &crate::components::zones::Zones),
    masses: &[LumpedMass],
    i: usize,
    sp: &spec::StationSpec,
    frame: FrameSpec,
) -> Option<Station> {
    let p = format!("stations[{i}]");
    let c_sb = match sp.axes_deg {
        Some([r, pi, y]) => {
            // As a point's orientation: relative to the file frame's axes.
            let c = euler_321(r * DEG, pi * DEG, y * DEG);
            let t = frame_rotation(frame);
            let c_bs = match frame {
                FrameSpec::Body => c,
                FrameSpec::Structural => t * c * t.transpose(),
            };
            c_bs.transpose()
        }
        None => Matrix3::identity(),
    };
    let cut = to_body_position(frame, sp.position_m, s.mass().cg_m);
    let method = match sp.method {
        spec::StationMethod::ForceSummation => {
            if !sp.mode_loads.is_empty() {
                cx.err(
                    format!("{p}.mode_loads"),
                    format!(
                        "station `{}` uses force summation, which reads no mode loads; set `method = \"mode_displacement\"` or remove them",
                        sp.name
                    ),
                );
            }
            if sp.points.is_empty() && sp.zones.is_empty() && !sp.whole_aero {
                cx.err(
                    format!("{p}.points"),
                    format!(
                        "station `{}` sums nothing: list the points (and aerodynamic zones) on its summed side in `points` (and `zones`), or set `whole_aero = true`",
                        sp.name
                    ),
                );
            }
            let mut side = Vec::new();
            for (j, name) in sp.points.iter().enumerate() {
                let path = format!("{p}.points[{j}]");
                let before = cx.diags.len();
                let ix = point_at(cx, s, &path, name);
                if cx.diags.len() > before {
                    continue;
                }
                if side.contains(&ix) {
                    cx.err(path, format!("point `{name}` is listed twice"));
                } else {
                    side.push(ix);
                }
            }
            let mut zone_side: Vec<usize> = Vec::new();
            for (j, z) in sp.zones.iter().enumerate() {
                match zones.zones.iter().position(|d| d.name == *z) {
                    Some(k) if zone_side.contains(&k) => {
                        cx.err(
                            format!("{p}.zones[{j}]"),
                            format!("zone `{z}` is listed twice"),
                        );
                    }
                    Some(k) => zone_side.push(k),
                    None => {
                        let known: Vec<&str> =
                            zones.zones.iter().map(|d| d.name.as_str()).collect();
                        cx.err(
                            format!("{p}.zones[{j}]"),
                            if known.is_empty() {
                                format!("unknown aerodynamic zone `{z}`; the aircraft has no zones ([[aero.zones]])")
                            } else {
                                format!("unknown aerodynamic zone `{z}`; the zones are {}", known.join(", "))
                            },
                        );
                    }
                }
            }
            if sp.whole_aero && !sp.zones.is_empty() {
                cx.err(
                    format!("{p}.whole_aero"),
                    "`whole_aero` and `zones` exclude each other: the whole aerodynamic force already holds the zones' forces",
                );
            }
            StationMethod::ForceSummation {
                masses: (0..masses.len())
                    .filter(|&m| side.contains(&masses[m].point))
                    .collect(),
                engines: (0..prop.engines.len())
                    .filter(|&e| side.contains(&prop.engines[e].point))
                    .collect(),
                zones: zone_side,
                whole_aero: sp.whole_aero,
            }
        }
        spec::StationMethod::ModeDisplacement => {
            for (key, given) in [
                ("points", !sp.points.is_empty()),
                ("zones", !sp.zones.is_empty()),
                ("whole_aero", sp.whole_aero),
            ] {
                if given {
                    cx.err(
                        format!("{p}.{key}"),
                        format!(
                            "station `{}` uses mode displacement, which sums no forces; remove `{key}` or set `method = \"force_summation\"`",
                            sp.name
                        ),
                    );
                }
            }
            for name in sp.mode_loads.keys() {
                if !s.modes.iter().any(|m| &m.name == name) {
                    let known: Vec<&str> = s.modes.iter().map(|m| m.name.as_str()).collect();
                    cx.err(
                        format!("{p}.mode_loads.{name}"),
                        format!("unknown mode `{name}`; modes are: {}", known.join(", ")),
                    );
                }
            }
            let missing: Vec<&str> = st
                .modes
                .iter()
                .filter(|m| !sp.mode_loads.contains_key(&m.name))
                .map(|m| m.name.as_str())
                .collect();
            if !missing.is_empty() {
                cx.err(
                    format!("{p}.mode_loads"),
                    format!(
                        "station `{}` uses mode displacement and needs the loads of every kept mode; missing: {}",
                        sp.name,
                        missing.join(", ")
                    ),
                );
            }
            for (name, l) in &sp.mode_loads {
                if l.iter().any(|v| !v.is_finite()) {
                    cx.err(
                        format!("{p}.mode_loads.{name}"),
                        format!("expected finite values, found {l:?}"),
                    );
                }
            }
            StationMethod::ModeDisplacement {
                coefficients: st
                    .modes
                    .iter()
                    .map(|m| sp.mode_loads.get(&m.name).copied().unwrap_or([0.0; 6]))
                    .collect(),
            }
        }
    };
    Some(Station {
        name: sp.name.clone(),
        cut,
        c_sb,
        method,
    })
}
