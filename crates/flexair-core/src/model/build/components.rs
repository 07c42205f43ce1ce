//! `[components]`: registered components ([`crate::components::Registry`]), built by their
//! factories and placed after the built-in states, inputs and outputs.

use super::structure::point_index;
use super::{Ctx, Layouts};
use crate::components::{Installed, Registry};
use crate::model::{InputRole, OutputRole, StateRole, Structure};
use crate::spec::AircraftSpec;
use std::collections::BTreeMap;

pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    registry: &Registry,
    st: &Structure,
    lay: &mut Layouts,
) -> Vec<Installed> {
    let mut out = Vec::new();
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    let (s0, o0, mut source) = (lay.states.len(), lay.outputs.len(), 2);
    for (kind, entries) in &s.components {
        let Some(factory) = registry.factory(kind) else {
            let known = registry.kinds();
            cx.err(
                format!("components.{kind}"),
                format!(
                    "unknown component kind `{kind}`; known: {}",
                    if known.is_empty() {
                        "none (register a factory with flexair_core::components::Registry)".into()
                    } else {
                        known.join(", ")
                    }
                ),
            );
            continue;
        };
        for (i, entry) in entries.iter().enumerate() {
            let p = format!("components.{kind}[{i}]");
            let component = match factory.build(entry) {
                Ok(c) => c,
                Err(errs) => {
                    for (path, msg) in errs {
                        let at = if path.is_empty() {
                            p.clone()
                        } else {
                            format!("{p}.{path}")
                        };
                        cx.err(at, msg);
                    }
                    continue;
                }
            };
            let name = component.name().to_string();
            if let Some(prev) = names.insert(name.clone(), p.clone()) {
                cx.err(
                    format!("{p}.name"),
                    format!("name `{name}` is already used by {prev}"),
                );
            }
            let d = component.declare();
            let index = out.len();
            let mut points = Vec::new();
            for pn in &d.points {
                match point_index(s, pn) {
                    Some(ix) => points.push(ix),
                    None => cx.err(
                        p.clone(),
                        format!(
                            "component `{name}` needs point `{pn}`, which the aircraft does not have; points are: {}",
                            st.points.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ")
                        ),
                    ),
                }
            }
            let states = lay.states.len()..lay.states.len() + d.states.len();
            for (k, (n, u)) in d.states.iter().enumerate() {
                lay.state(
                    n.clone(),
                    u,
                    StateRole::Component {
                        component: index,
                        index: k,
                    },
                );
            }
            let inputs = lay.inputs.len()..lay.inputs.len() + d.inputs.len();
            for (k, inp) in d.inputs.iter().enumerate() {
                if lay.inputs.index(&inp.name).is_some() {
                    cx.err(
                        p.clone(),
                        format!(
                            "input name `{}` of component `{name}` is already used",
                            inp.name
                        ),
                    );
                }
                let role = InputRole::Component {
                    component: index,
                    index: k,
                };
                lay.input(inp.name.clone(), &inp.unit, role, (inp.min, inp.max));
            }
            let outputs = lay.outputs.len()..lay.outputs.len() + d.outputs.len();
            for (k, (n, u)) in d.outputs.iter().enumerate() {
                lay.output(
                    n.clone(),
                    u,
                    OutputRole::Component {
                        component: index,
                        index: k,
                    },
                );
            }
            let load_source = d.loads.then(|| {
                source += 1;
                source - 1
            });
            out.push(Installed {
                component,
                states,
                inputs,
                outputs,
                points,
                load_source,
            });
        }
    }
    lay.blocks.components = s0..lay.states.len();
    lay.output_blocks.components = o0..lay.outputs.len();
    out
}
