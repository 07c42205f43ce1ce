//! Spec -> Model: unit conversion, frame transformation and every semantic check, one module
//! per section of the file, run in file order so that all problems are reported together.

mod aero;
mod components;
mod convert;
mod effectors;
mod gaf;
mod initial;
mod laws;
mod mass;
mod matrices;
mod sensors;
mod stations;
mod structure;

use super::*;
use crate::components::Registry;
use crate::error::{ConfigErrors, Diagnostic, Error};
use crate::spec::AircraftSpec;
use crate::spec::load::Located;
use std::collections::BTreeMap;

/// Collects diagnostics with positions.
pub(crate) struct Ctx<'a> {
    src: &'a Located<AircraftSpec>,
    diags: Vec<Diagnostic>,
    /// Notes for [`Model::notes`] from the section builders.
    notes: Vec<String>,
}

impl Ctx<'_> {
    fn note(&mut self, msg: impl Into<String>) {
        self.notes.push(msg.into());
    }
    fn err(&mut self, path: impl Into<String>, msg: impl Into<String>) {
        let d = self.src.diag(path, msg);
        self.diags.push(d);
    }
    fn has_errors(&self) -> bool {
        !self.diags.is_empty()
    }
    fn positive(&mut self, path: &str, v: f64) {
        if !(v > 0.0) {
            self.err(path, format!("expected a positive value, found {v}"));
        }
    }
    /// A positive value that is not above `max` (`what` names the bound in the message).
    fn positive_at_most(&mut self, path: &str, v: f64, max: f64, unit: &str, why: &str) {
        if !(v > 0.0) {
            self.err(path, format!("expected a positive value, found {v}"));
        } else if !(v <= max) {
            self.err(
                path,
                format!("expected at most {max:e} {unit} ({why}), found {v:e} {unit}"),
            );
        }
    }
}

/// The range of the total mass (kg): below it, or above it, the rigid-body equations divide
/// by a mass no aircraft has (1 g is an insect-sized drone, 1e9 kg a thousand times the
/// heaviest aircraft built), and forces over mass overflow or vanish.
pub(crate) const MASS_RANGE_KG: (f64, f64) = (1e-3, 1e9);

/// The highest natural frequency (Hz) of a mode or an actuator: above it the frequency is no
/// airframe's or servo's (100 kHz is ultrasound), and omega^2 overflows long before 1e308.
pub(crate) const MAX_FREQUENCY_HZ: f64 = 1e5;

/// Signals with their roles, as the sections add them.
#[derive(Default)]
struct Layouts {
    states: Signals,
    state_roles: Vec<StateRole>,
    blocks: StateBlocks,
    inputs: Signals,
    input_roles: Vec<InputRole>,
    input_limits: Vec<(f64, f64)>,
    outputs: Signals,
    output_roles: Vec<OutputRole>,
    output_blocks: OutputBlocks,
}

impl Layouts {
    fn state(&mut self, name: impl Into<String>, unit: &str, role: StateRole) -> usize {
        self.state_roles.push(role);
        self.states.push(name, unit)
    }
    fn input(&mut self, name: impl Into<String>, unit: &str, role: InputRole, lim: (f64, f64)) {
        self.input_roles.push(role);
        self.input_limits.push(lim);
        self.inputs.push(name, unit);
    }
    fn output(&mut self, name: impl Into<String>, unit: &str, role: OutputRole) -> usize {
        self.output_roles.push(role);
        self.outputs.push(name, unit)
    }
}

/// Validate `src` into a model with the built-in components. All problems are returned
/// together.
pub fn build(src: &Located<AircraftSpec>) -> Result<Model, Error> {
    build_with(src, &Registry::builtin())
}

/// [`build`] with the component factories of `registry` for the `[components]` section.
pub fn build_with(src: &Located<AircraftSpec>, registry: &Registry) -> Result<Model, Error> {
    let mut cx = Ctx {
        src,
        diags: Vec::new(),
        notes: Vec::new(),
    };
    let model = build_inner(&mut cx, &src.spec, registry);
    if cx.diags.is_empty()
        && let Some(m) = model
    {
        return Ok(m);
    }
    let mut diags = cx.diags;
    diags.sort_by_key(|d| (d.line, d.column));
    crate::spec::external::annotate(&src.external, &mut diags);
    Err(Error::Config(ConfigErrors {
        file: src.file.clone(),
        diagnostics: diags,
    }))
}

/// Names of one section must be unique and non-empty; `taken` is shared between sections
/// whose names share a namespace.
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

/// The sections a model kind needs or refuses (docs/aircraft-format.md, *Clamped models*).
fn check_kind(cx: &mut Ctx, s: &AircraftSpec) {
    if s.is_clamped() {
        let refuse = [
            ("mass", s.mass.is_some(), "mass properties"),
            ("aero", s.aero.is_some(), "rigid aerodynamics"),
            (
                "engines",
                !s.engines.is_empty(),
                "engines (thrust on the rigid body)",
            ),
        ];
        for (key, given, what) in refuse {
            if given {
                cx.err(
                    key,
                    format!("a clamped model (kind = \"clamped\") has no rigid body, so no {what}: remove `{key}` (or the `kind` line for a free-flying aircraft)"),
                );
            }
        }
        if let Some(st) = &s.structure {
            for (key, given) in [
                (
                    "rigid_translation_coupling_kg_m",
                    st.rigid_translation_coupling_kg_m.is_some(),
                ),
                (
                    "rigid_rotation_coupling_kg_m2",
                    st.rigid_rotation_coupling_kg_m2.is_some(),
                ),
            ] {
                if given {
                    cx.err(
                        format!("structure.{key}"),
                        "the mean-axes coupling applies to free-flying aircraft; a clamped model has no rigid-body modes",
                    );
                }
            }
        }
    } else {
        for (key, given) in [
            ("reference", s.reference.is_some()),
            ("mass", s.mass.is_some()),
            ("aero", s.aero.is_some()),
            ("initial", s.initial.is_some()),
        ] {
            if !given {
                cx.err(
                    "",
                    format!("missing required key `{key}` (required for a free-flying aircraft; write kind = \"clamped\" for a structure-only model)"),
                );
            }
        }
    }
}

fn build_inner(cx: &mut Ctx, s: &AircraftSpec, registry: &Registry) -> Option<Model> {
    check_kind(cx, s);
    let body = mass::build(cx, s);
    // Names share one namespace per kind of input so that commands are unambiguous.
    let mut taken: BTreeMap<String, String> = BTreeMap::new();
    structure::check_names(cx, s, &mut taken);
    let mut lay = Layouts::default();
    let st = structure::build(cx, s, body.frame_map, &mut lay);
    effectors::inputs(s, &taken, &mut lay);
    let actuators = effectors::surfaces(cx, s, &st, &mut lay);
    let propulsion = effectors::engines(cx, s, &st, &mut lay);
    let rigid = aero::build(cx, s, &body);
    let mut zones = aero::zones(cx, s);
    let mut notes = std::mem::take(&mut cx.notes);
    let gaf = s
        .gaf
        .as_ref()
        .and_then(|g| gaf::build(cx, g, &st, &s.surfaces, &zones, &mut lay, &mut notes));
    lay.blocks.lags = match &gaf {
        Some(g) => g.lag_start..g.lag_start + g.n_lag_states,
        None => lay.states.len()..lay.states.len(),
    };
    let sensors = sensors::build(cx, s, &st, &actuators, &propulsion, &mut lay);
    aero::sensor_points(&mut zones, &sensors, &st);
    let (disturbances, disturbance_roles) = aero::disturbances(&zones);
    let control_laws = laws::build(cx, s, &actuators, &propulsion, &sensors, &mut lay);
    let components = components::build(cx, s, registry, &st, &mut lay);
    sensors::environment_outputs(&mut lay);
    // Station outputs after the environment's: a model without stations keeps its outputs.
    let stations = stations::build(cx, s, &st, &propulsion, &zones, &mut lay, &mut notes);
    let loads = initial::loads(&st, &components, &stations);
    let initial = initial::build(cx, s, &st, &lay);
    let aero = BuildUpGaf::new(rigid, gaf, &st);
    Some(Model {
        name: s.metadata.name.clone(),
        mass: s.mass().mass_kg,
        inertia: body.inertia,
        inertia_inv: body.inertia_inv,
        reference: body.reference,
        structure: st,
        actuators,
        propulsion,
        sensors,
        aero: Aerodynamics::BuildUpGaf(Arc::new(aero)),
        control_laws,
        components,
        stations,
        initial,
        states: lay.states,
        inputs: lay.inputs,
        disturbances,
        zones,
        outputs: lay.outputs,
        loads,
        input_limits: lay.input_limits,
        layout: Layout {
            blocks: lay.blocks,
            states: lay.state_roles,
            inputs: lay.input_roles,
            output_blocks: lay.output_blocks,
            outputs: lay.output_roles,
            disturbances: disturbance_roles,
        },
        notes,
        clamped: s.is_clamped(),
    })
}
