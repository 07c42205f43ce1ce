//! `flexair check`: validate an aircraft file (with `--set` changes) and print the model summary.

use crate::output::{num, sci};
use crate::setflags::SetFlags;
use flexair_core::Error;
use flexair_core::model::{Actuator, ModeRole};
use std::path::Path;

pub fn run(file: &Path, set: &SetFlags) -> Result<(), Error> {
    let loaded = set.load(file)?;
    let m = &loaded.model;
    say!("{}: OK — {}", file.display(), m.name);
    if !set.set.is_empty() {
        say!("  with {}", set.describe());
    }
    for n in &m.notes {
        say!("  note: {n}");
    }
    for f in &loaded.source.external.files {
        say!(
            "  external file {} ({} bytes, SHA-256 {}): {}",
            f.reference,
            f.size,
            f.sha256,
            f.fields.join(", ")
        );
    }
    if m.clamped {
        say!(
            "  clamped model (kind = \"clamped\"): the rigid-body states are held (a fictitious unit body; no mass properties, no rigid aerodynamics)"
        );
    } else {
        print_rigid(m)?;
    }
    print_rest(m)
}

fn print_rigid(m: &flexair_core::model::Model) -> Result<(), Error> {
    say!(
        "  mass {:.1} kg, reference area {:.2} m^2, chord {:.3} m, span {:.3} m; Ixx {}, Iyy {}, Izz {}, Ixz {} kg m^2",
        m.mass,
        m.reference.area,
        m.reference.chord,
        m.reference.span,
        sci(m.inertia[(0, 0)], 4),
        sci(m.inertia[(1, 1)], 4),
        sci(m.inertia[(2, 2)], 4),
        sci(-m.inertia[(0, 2)], 4)
    );
    Ok(())
}

fn print_rest(m: &flexair_core::model::Model) -> Result<(), Error> {
    say!(
        "  {} states, {} inputs, {} outputs",
        m.n_states(),
        m.n_inputs(),
        m.n_outputs()
    );
    say!("  states:  {}", m.states.names().join(", "));
    say!("  inputs:  {}", m.inputs.names().join(", "));
    say!("  outputs: {}", m.outputs.names().join(", "));
    if !m.structure.modes.is_empty() || !m.structure.truncated.is_empty() {
        say!("  modes:");
        say!(
            "    {:<24} {:>9} {:>8} {:>12} {:<14} {}",
            "name",
            "f [Hz]",
            "zeta",
            "M_gen",
            "symmetry",
            "treatment"
        );
        for md in &m.structure.modes {
            say!(
                "    {:<24} {:>9.3} {:>8.4} {:>12.4e} {:<14} {}",
                md.name,
                md.omega / (2.0 * std::f64::consts::PI),
                md.zeta,
                md.mass,
                format!("{:?}", md.symmetry).to_lowercase(),
                match md.role {
                    ModeRole::Dynamic { .. } => "dynamic",
                    ModeRole::Residualized { .. } => "residualized",
                }
            );
        }
        if m.structure.matrices.is_some() {
            say!(
                "    (full generalized matrices of [structure]: f, zeta and M_gen are the diagonal equivalents sqrt(K_jj/M_jj)/2pi, C_jj/(2 sqrt(K_jj M_jj)), M_jj)"
            );
        }
        for t in &m.structure.truncated {
            say!("    {t:<24} (truncated)");
        }
    }
    say!("  points:");
    for p in &m.structure.points {
        say!(
            "    {:<20} body [{:8.3} {:8.3} {:8.3}] m",
            p.name,
            p.position.x,
            p.position.y,
            p.position.z
        );
    }
    for s in &m.actuators.surfaces {
        let act = match s.actuator {
            Actuator::None => "no actuator".to_string(),
            Actuator::FirstOrder { tau, .. } => format!("first order, tau {} s", num(tau)),
            Actuator::SecondOrder { omega, zeta, .. } => format!(
                "second order, {:.2} Hz, zeta {}",
                omega / (2.0 * std::f64::consts::PI),
                num(zeta)
            ),
        };
        say!(
            "  surface {:<12} [{:.1}, {:.1}] deg, {act}",
            s.name,
            s.min.to_degrees(),
            s.max.to_degrees()
        );
    }
    for e in &m.propulsion.engines {
        say!(
            "  engine  {:<12} at {}, max thrust {:.0} N, throttle `{}`{}",
            e.name,
            m.structure.points[e.point].name,
            e.max_thrust,
            m.inputs.signals[e.throttle].name,
            e.spool
                .map(|(t, _)| format!(", spool {} s", num(t)))
                .unwrap_or_default()
        );
    }
    for s in &m.sensors.sensors {
        say!(
            "  sensor  {:<12} {:?} at {}",
            s.name,
            s.kind,
            m.structure.points[s.point].name
        );
    }
    if let Some(g) = m.gaf() {
        let kind = match &g.lag {
            flexair_core::model::Lag::None => "quasi-steady".to_string(),
            flexair_core::model::Lag::Roger { roots } => format!(
                "Roger RFA, lag roots {}",
                roots.iter().map(|r| num(*r)).collect::<Vec<_>>().join(", ")
            ),
            flexair_core::model::Lag::MinimumState { r, .. } => {
                format!("minimum-state RFA, {} lag states", r.len())
            }
        };
        say!(
            "  GAF: {kind}, {} rows x {} inputs, reference semichord {} m, {} Mach node(s), {} lag states{}",
            g.rows.len(),
            g.cols.len(),
            num(g.semichord),
            g.nodes.len(),
            g.n_lag_states,
            if g.static_consistency {
                ", static consistency on"
            } else {
                ""
            }
        );
    }
    Ok(())
}
