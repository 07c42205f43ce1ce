//! Labels of the tracked eigenvalues at the first sweep point: the modal classification,
//! refined for aerodynamic-lag and control-law roots, made unique (module docs of
//! [`crate::flutter`]).

use super::*;

/// Labels of all eigenvalues at the first point (module docs).
pub(super) fn labels(model: &Model, ev: &Evaluated) -> Result<Vec<String>, Error> {
    let red = ev.sys.reduced_model();
    // The eigenpairs of the point are those of `red.a` (the analysed matrix).
    let infos = modal_analysis_of(model, &red, &ev.vals, &ev.vecs);
    let n = ev.vals.len();
    let names = red.states.names();
    let roles = &red.layout.states;
    let mut label = vec![String::new(); n];
    let mut used = vec![false; infos.len()];
    for i in 0..n {
        let (re, im) = ev.vals[i];
        if im < 0.0 {
            continue;
        }
        let best = (0..infos.len()).filter(|&k| !used[k]).min_by(|&a, &b| {
            let da = (infos[a].re - re).hypot(infos[a].im - im);
            let db = (infos[b].re - re).hypot(infos[b].im - im);
            da.total_cmp(&db)
        });
        let mut l = match best {
            Some(k) => {
                used[k] = true;
                infos[k].mode.clone()
            }
            None => "other".into(),
        };
        if l.starts_with("elastic") || l == "other" || l.is_empty() {
            l = refine_label(model, &names, roles, &ev.vecs[i], ev.vals[i]).unwrap_or(l);
        }
        label[i] = l;
    }
    // Conjugates: the label of the partner.
    for i in 0..n {
        let (re, im) = ev.vals[i];
        if im >= 0.0 {
            continue;
        }
        let partner = (0..n).filter(|&j| ev.vals[j].1 > 0.0).min_by(|&a, &b| {
            let da = (ev.vals[a].0 - re).hypot(ev.vals[a].1 + im);
            let db = (ev.vals[b].0 - re).hypot(ev.vals[b].1 + im);
            da.total_cmp(&db)
        });
        label[i] = partner
            .map(|j| format!("{} (2nd root)", label[j]))
            .unwrap_or_else(|| "other".into());
    }
    Ok(label)
}

/// Labels of a closed-loop system from the open loop at the same point: the open-loop
/// eigenvalues are classified ([`labels`]) and assigned to the closed-loop ones by eigenvector
/// correlation over the common states (Hungarian method); closed-loop roots without a good
/// open-loop partner (cost above 0.9, e.g. the control-law states) keep their own label.
pub(super) fn closed_loop_labels(
    fam: &Family,
    p0: f64,
    ev: &Evaluated,
    own: Vec<String>,
) -> Result<Vec<String>, Error> {
    let base = match fam.parameter {
        SweepParameter::Airspeed => fam.base.clone(),
        SweepParameter::Gain { law, .. } => with_gain(fam.base, law, p0)?,
    };
    let open = open_loop(&base)?;
    let (_, v) = fam.at(p0)?;
    let st = operating_state(&open.model, v, fam.opts, None)?;
    let oev = evaluate(&open.model, v, st, fam.opts, &mut WarmStart::default())?;
    let olab = labels(&open.model, &oev)?;
    let cn = ev.sys.roles();
    let on = oev.sys.roles();
    let common: Vec<(usize, usize)> = cn
        .iter()
        .enumerate()
        .filter_map(|(i, n)| on.iter().position(|o| o == n).map(|j| (i, j)))
        .collect();
    let restrict = |v: &[C], closed_side: bool| -> Vec<C> {
        track::normalized(
            &common
                .iter()
                .map(|&(i, j)| if closed_side { v[i] } else { v[j] })
                .collect::<Vec<_>>(),
        )
    };
    let cv: Vec<Vec<C>> = ev.vecs.iter().map(|v| restrict(v, true)).collect();
    let ov: Vec<Vec<C>> = oev.vecs.iter().map(|v| restrict(v, false)).collect();
    let n = cv.len();
    let no = ov.len();
    // All n x n MACs (hundreds of thousands at 606 states) by the tracking's kernel.
    let (cs, os) = (track::Shapes::new(&cv), track::Shapes::new(&ov));
    let floor = track::floor_of(&ev.vals);
    let mut c = vec![0.9; n * n];
    for i in 0..n {
        for j in 0..no.min(n) {
            c[i * n + j] = track::cost_with(cs.mac(i, &os, j), ev.vals[i], oev.vals[j], floor);
        }
    }
    let h = track::hungarian(&c, n);
    Ok((0..n)
        .map(|i| {
            let j = h[i];
            if j < no && c[i * n + j] < 0.9 {
                olab[j].clone()
            } else {
                own[i].clone()
            }
        })
        .collect())
}

/// Lag or control-law label when those states dominate the eigenvector.
fn refine_label(
    model: &Model,
    names: &[String],
    roles: &[StateRole],
    v: &[C],
    lam: C,
) -> Option<String> {
    let lam_abs = lam.0.hypot(lam.1).max(1e-9);
    let mut el = 0.0;
    let mut lag = (0.0, 0.0, usize::MAX);
    let mut law = 0.0;
    let mut law_best = (0.0, usize::MAX);
    for (i, role) in roles.iter().enumerate() {
        let m2 = v[i].0 * v[i].0 + v[i].1 * v[i].1;
        match role {
            StateRole::ModalDisplacement { .. } => el += m2,
            StateRole::ModalRate { .. } => el += m2 / (lam_abs * lam_abs),
            StateRole::Aerodynamic { .. } => {
                lag.0 += m2;
                if m2 > lag.1 {
                    lag.1 = m2;
                    lag.2 = i;
                }
            }
            StateRole::ControlLaw { .. } => {
                law += m2;
                if m2 > law_best.0 {
                    law_best = (m2, i);
                }
            }
            _ => {}
        }
    }
    let el = el.sqrt();
    if lag.0.sqrt() > 10.0 * el && lag.0 >= law && lag.2 != usize::MAX {
        return Some(format!("lag: {}", names[lag.2]));
    }
    if law.sqrt() > 10.0 * (el + lag.0.sqrt()) && law_best.1 != usize::MAX {
        let StateRole::ControlLaw { law: l, .. } = roles[law_best.1] else {
            return None;
        };
        return Some(format!("control law: {}", model.control_laws.laws[l].name));
    }
    None
}

/// The modal displacement with the largest share M_k |eta_k|^2 in the eigenvector `v` over
/// states with `roles`: (its position in `v`, the mode).
pub fn dominant_modal(model: &Model, roles: &[StateRole], v: &[C]) -> Option<(usize, usize)> {
    let mut best: Option<(f64, usize, usize)> = None;
    for (i, role) in roles.iter().enumerate() {
        if let StateRole::ModalDisplacement { mode } = *role {
            let e = model.structure.modes[mode].mass * (v[i].0 * v[i].0 + v[i].1 * v[i].1);
            if best.is_none_or(|(b, _, _)| e > b) {
                best = Some((e, i, mode));
            }
        }
    }
    best.map(|(_, i, k)| (i, k))
}

pub(super) fn dominant_mode(model: &Model, roles: &[StateRole], v: &[C]) -> Option<String> {
    dominant_modal(model, roles, v).map(|(_, k)| model.structure.modes[k].name.clone())
}

pub(super) fn make_unique(labels: &mut [String]) {
    let mut seen: std::collections::BTreeMap<String, usize> = Default::default();
    for l in labels.iter_mut() {
        let c = seen.entry(l.clone()).or_insert(0);
        *c += 1;
        if *c > 1 {
            *l = format!("{l} ({c})");
        }
    }
}
