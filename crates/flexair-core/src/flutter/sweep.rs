//! The sweep itself: checks of the request, operating states, the point-to-point tracker, the
//! onset search in a bracket and the result (module docs of [`crate::flutter`]).

use super::labels::{closed_loop_labels, dominant_mode, labels, make_unique};
use super::*;

/// A bracket end: parameter, eigenvalue, unit eigenvector, operating state (lower end).
#[derive(Clone)]
struct End {
    p: f64,
    val: C,
    vec: Vec<C>,
    trim: Option<OperatingPoint>,
}

/// Values finite and strictly increasing, positive airspeeds, a known law (module docs).
fn check_sweep(
    aircraft: &LoadedAircraft,
    parameter: &SweepParameter,
    values: &[f64],
    opts: &FlutterOptions,
) -> Result<(), Error> {
    opts.validate()?;
    if values.is_empty() {
        return Err(Error::invalid("sweep", "no sweep values"));
    }
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() || (i > 0 && !(v > values[i - 1])) {
            return Err(Error::invalid(
                "sweep",
                format!("values must be finite and strictly increasing (value {i}: {v})"),
            ));
        }
    }
    match parameter {
        SweepParameter::Airspeed => {
            if !(values[0] > 0.0) {
                return Err(Error::invalid(
                    "sweep",
                    format!("airspeeds must be positive, found {}", values[0]),
                ));
            }
        }
        SweepParameter::Gain { law, airspeed } => {
            law_index(aircraft, law)?;
            if !(airspeed.is_finite() && *airspeed > 0.0) {
                return Err(Error::invalid(
                    "gain sweep",
                    format!("airspeed must be positive, found {airspeed}"),
                ));
            }
        }
    }
    Ok(())
}

/// The operating states of the sweep points that can be trimmed (sequential, each
/// warm-started from the last trimmed point) with their parameter values. A point that cannot
/// be trimmed is skipped and listed in `skipped` (with [`FlutterOptions::strict`], it is the
/// error); when no point can be trimmed, the first point's error is returned.
#[allow(clippy::type_complexity)]
fn operating_states(
    fam: &Family,
    values: &[f64],
    skipped: &mut Vec<SkippedPoint>,
) -> Result<(Vec<f64>, Vec<(Arc<Model>, f64, OperatingState)>), Error> {
    let mut kept = Vec::with_capacity(values.len());
    let mut states: Vec<(Arc<Model>, f64, OperatingState)> = Vec::with_capacity(values.len());
    let mut first_err = None;
    for &p in values {
        let warm = states.last().and_then(|s| s.2.trim.as_ref());
        // The model at p: an error there is the request's (e.g. a bad gain), never skipped.
        let (m, v) = fam.at(p)?;
        match operating_state(&m, v, fam.opts, warm) {
            Ok(st) => {
                kept.push(p);
                states.push((m, v, st));
            }
            Err(e) if fam.opts.strict => return Err(e),
            Err(e) => {
                skipped.push(SkippedPoint {
                    parameter: p,
                    airspeed: v,
                    reason: e.to_string(),
                });
                first_err.get_or_insert(e);
            }
        }
    }
    match first_err {
        Some(e) if states.is_empty() => Err(e),
        _ => Ok((kept, states)),
    }
}

/// The warning of the skipped points: how many, which, and the range analysed.
fn skipped_warning(
    skipped: &[SkippedPoint],
    total: usize,
    kept: &[f64],
    unit: &str,
) -> Option<String> {
    let first = skipped.first()?;
    let list: Vec<String> = skipped.iter().map(|s| format!("{}", s.parameter)).collect();
    let range = match (kept.first(), kept.last()) {
        (Some(a), Some(b)) => format!("{a} to {b}{unit}"),
        _ => "nothing".into(),
    };
    Some(format!(
        "{} of {total} points cannot be trimmed and were skipped ({}{unit}); analysed {range} \
         ({} points); first reason: {}",
        skipped.len(),
        list.join(", "),
        kept.len(),
        first.reason
    ))
}

/// The sweep point of parameter `p` at airspeed `v` and the analysis altitude.
fn sweep_point(air: &crate::atmosphere::AirState, p: f64, v: f64) -> SweepPoint {
    SweepPoint {
        parameter: p,
        airspeed: v,
        mach: v / air.speed_of_sound,
        qbar: 0.5 * air.density * v * v,
    }
}

/// The tracking of the eigenvalues from point to point (module docs).
#[derive(Default)]
struct Tracker {
    tracks: Vec<Vec<C>>,
    /// Vectors of the tracks at the last point: track t has row `cur_row[t]` of `cur_shapes`.
    cur_shapes: track::Shapes,
    cur_row: Vec<usize>,
    label: Vec<String>,
    state_names: Vec<String>,
    state_roles: Vec<StateRole>,
    /// Crossings: track -> (lo end, hi end).
    crossing: Vec<Option<(End, End)>>,
    start_growing: Vec<bool>,
    prev_trim: Option<OperatingPoint>,
}

impl Tracker {
    /// The first point: labels (from the open loop for a closed-loop model) and one track per
    /// eigenvalue.
    fn first(&mut self, fam: &Family, p0: f64, m: &Model, ev: &Evaluated) -> Result<(), Error> {
        let n = ev.vals.len();
        self.label = labels(m, ev)?;
        if !m.control_laws.is_empty() {
            let open = std::mem::take(&mut self.label);
            self.label = closed_loop_labels(fam, p0, ev, open)?;
        }
        self.state_names = ev.sys.states().names();
        self.state_roles = ev.sys.roles();
        self.tracks = ev.vals.iter().map(|&l| vec![l]).collect();
        self.crossing = vec![None; n];
        self.start_growing = ev.vals.iter().map(|&l| growing(l)).collect();
        self.cur_shapes = track::Shapes::new(&ev.vecs);
        self.cur_row = (0..n).collect();
        self.prev_trim = ev.sys.state.trim.clone();
        Ok(())
    }

    /// Point `i` (> 0) of `values`: assign its eigenpairs to the tracks and note the first
    /// interval where a track starts to grow.
    fn next(&mut self, values: &[f64], i: usize, mut ev: Evaluated) -> Result<(), Error> {
        if ev.vals.len() != self.tracks.len() {
            return Err(Error::invalid(
                "sweep",
                format!(
                    "the number of states changed along the sweep ({} -> {})",
                    self.tracks.len(),
                    ev.vals.len()
                ),
            ));
        }
        let prev_vals: Vec<C> = self.tracks.iter().map(|t| t[t.len() - 1]).collect();
        let shapes = ev
            .shapes
            .take()
            .ok_or_else(|| Error::invalid("sweep", "internal: a point without tracking shapes"))?;
        let perm = track::assign_shapes(
            &prev_vals,
            &self.cur_shapes,
            &self.cur_row,
            &ev.vals,
            &shapes,
        );
        for (t, &j) in perm.iter().enumerate() {
            let val = ev.vals[j];
            if self.crossing[t].is_none()
                && !self.start_growing[t]
                && growing(val)
                && !growing(prev_vals[t])
                && !not_searched(&self.label[t])
            {
                self.crossing[t] = Some((
                    End {
                        p: values[i - 1],
                        val: prev_vals[t],
                        vec: self.cur_shapes.vector(self.cur_row[t]),
                        trim: self.prev_trim.clone(),
                    },
                    End {
                        p: values[i],
                        val,
                        vec: shapes.vector(j),
                        trim: None,
                    },
                ));
            }
            self.tracks[t].push(val);
        }
        self.cur_shapes = shapes;
        self.cur_row = perm;
        self.prev_trim = ev.sys.state.trim.clone();
        Ok(())
    }
}

/// Stability sweep of `aircraft` over `values` of `parameter` (module docs).
pub fn sweep(
    aircraft: &LoadedAircraft,
    parameter: &SweepParameter,
    values: &[f64],
    opts: &FlutterOptions,
) -> Result<FlutterResult, Error> {
    // A clamped model (`kind = "clamped"`) is always analysed clamped.
    let forced;
    let opts = if aircraft.model.clamped && !opts.clamped {
        forced = FlutterOptions {
            clamped: true,
            ..opts.clone()
        };
        &forced
    } else {
        opts
    };
    check_sweep(aircraft, parameter, values, opts)?;
    let fam = Family {
        base: aircraft,
        parameter,
        opts,
    };
    let mut warnings = Vec::new();
    let mut count = EigenCount::default();
    let mut skipped = Vec::new();
    let (kept, states) = operating_states(&fam, values, &mut skipped)?;
    let unit = match parameter {
        SweepParameter::Airspeed => " m/s",
        SweepParameter::Gain { .. } => "",
    };
    warnings.extend(skipped_warning(&skipped, values.len(), &kept, unit));
    let values = &kept[..];
    let np = states.len();
    let threads = opts.n_threads();
    let air = opts.environment.atmosphere.at_geometric(opts.altitude);
    let mut points = Vec::with_capacity(np);
    let mut tr = Tracker::default();
    let batch = CHAINS_PER_BATCH * CHAIN_POINTS;
    // Batches of consecutive points are evaluated in parallel chains; while the workers
    // evaluate batch b + 1, this thread tracks batch b. Every chain of a batch starts from
    // where the last chain of the batch before ended (a fixed rule, so the thread count does
    // not change a digit).
    let mut warm = WarmStart::default();
    let eval_batch = |range: std::ops::Range<usize>, warm: &mut WarmStart| {
        let items: Vec<usize> = range.collect();
        let (evs, last) = chain_map(&items, warm, threads, |&i, warm: &mut WarmStart| {
            let (m, v, st) = &states[i];
            let mut ev = evaluate(m, *v, st.clone(), opts, warm)?;
            if i > 0 {
                // Past the first point the tracking needs the eigenpairs and the trim only:
                // free the matrices (about 6 MB per point at 606 states) while the batch waits.
                for mat in [
                    &mut ev.sys.a,
                    &mut ev.sys.lin.a,
                    &mut ev.sys.lin.b,
                    &mut ev.sys.lin.c,
                    &mut ev.sys.lin.d,
                ] {
                    *mat = Vec::new();
                }
                // The tracking shapes, built here on the worker rather than on the tracking
                // thread.
                ev.shapes = Some(track::Shapes::new(&std::mem::take(&mut ev.vecs)));
            }
            Ok(ev)
        });
        *warm = last;
        evs
    };
    let mut idx = 0;
    let mut pending = Some(eval_batch(0..batch.min(np), &mut warm));
    while let Some(evs) = pending.take() {
        let end = idx + evs.len();
        let next = end..(end + batch).min(np);
        let (next_evs, tracked) = std::thread::scope(|s| {
            let worker = (!next.is_empty()).then(|| s.spawn(|| eval_batch(next, &mut warm)));
            let tracked = (|| -> Result<(), Error> {
                for (k, ev) in evs.into_iter().enumerate() {
                    let i = idx + k;
                    let ev = ev?;
                    count.add(ev.decoupled);
                    let (ref m, v, _) = states[i];
                    points.push(sweep_point(&air, values[i], v));
                    if i == 0 {
                        tr.first(&fam, values[0], m, &ev)?;
                    } else {
                        tr.next(values, i, ev)?;
                    }
                }
                Ok(())
            })();
            let next_evs =
                worker.map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
            (next_evs, tracked)
        });
        tracked?;
        pending = next_evs;
        idx = end;
    }
    tr.cur_shapes = track::Shapes::default();
    finish_sweep(&fam, tr, points, (warnings, skipped), count, &air)
}

/// The reported tracks, the refined onsets and the result of a tracked sweep.
fn finish_sweep(
    fam: &Family,
    mut tr: Tracker,
    points: Vec<SweepPoint>,
    (warnings, skipped): (Vec<String>, Vec<SkippedPoint>),
    mut count: EigenCount,
    air: &crate::atmosphere::AirState,
) -> Result<FlutterResult, Error> {
    let (parameter, opts) = (fam.parameter, fam.opts);
    let reported: Vec<bool> = tr
        .tracks
        .iter()
        .map(|t| t[0].1 >= 0.0 || t.iter().any(|v| v.1 == 0.0))
        .collect();
    let mut names: Vec<String> = tr.label.clone();
    make_unique(&mut names);
    let unstable_at_start: Vec<String> = (0..tr.tracks.len())
        .filter(|&t| reported[t] && tr.start_growing[t])
        .map(|t| names[t].clone())
        .collect();
    let mut instabilities = Vec::new();
    for t in 0..tr.tracks.len() {
        if !reported[t] {
            continue;
        }
        let Some((lo, hi)) = tr.crossing[t].clone() else {
            continue;
        };
        let (lo, hi, steps) = refine(fam, lo, hi, opts, &mut count)?;
        let (m, vh) = fam.at(hi.p)?;
        let onset = Onset {
            lo,
            hi,
            steps,
            name: names[t].clone(),
            label: &tr.label[t],
        };
        instabilities.push(onset.instability(parameter, &m, vh, &tr.state_roles, air));
    }
    instabilities.sort_by(|a, b| a.parameter.total_cmp(&b.parameter));
    let modes = (0..tr.tracks.len())
        .filter(|&t| reported[t])
        .map(|t| TrackedMode {
            name: names[t].clone(),
            values: std::mem::take(&mut tr.tracks[t]),
        })
        .collect();
    Ok(FlutterResult {
        parameter: parameter.clone(),
        clamped: opts.clamped,
        altitude: opts.altitude,
        tolerance: opts.tolerance,
        points,
        modes,
        instabilities,
        unstable_at_start,
        states: tr.state_names,
        warnings,
        skipped,
        eigensolver: count,
    })
}

/// A refined bracket of one track.
struct Onset<'a> {
    lo: End,
    hi: End,
    steps: usize,
    name: String,
    label: &'a str,
}

impl Onset<'_> {
    /// The instability: the zero of Re interpolated linearly in the bracket (module docs).
    fn instability(
        self,
        parameter: &SweepParameter,
        m: &Model,
        vh: f64,
        roles: &[StateRole],
        air: &crate::atmosphere::AirState,
    ) -> Instability {
        let (lo, hi) = (&self.lo, &self.hi);
        let tt = if hi.val.0 != lo.val.0 {
            (-lo.val.0 / (hi.val.0 - lo.val.0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let p = lo.p + tt * (hi.p - lo.p);
        let v = match parameter {
            SweepParameter::Airspeed => p,
            SweepParameter::Gain { .. } => vh,
        };
        let im = lo.val.1.abs() + tt * (hi.val.1.abs() - lo.val.1.abs());
        let kind = if hi.val.1 == 0.0 {
            InstabilityKind::Divergence
        } else {
            InstabilityKind::Flutter
        };
        let flutter = kind == InstabilityKind::Flutter;
        let sp = sweep_point(air, p, v);
        let dominant = dominant_mode(m, roles, &hi.vec);
        let mode = match (&dominant, flutter) {
            (Some(d), false) => format!("elastic: {d}"),
            _ => self.name.clone(),
        };
        Instability {
            kind,
            mode,
            track: self.name,
            parameter: p,
            airspeed: v,
            mach: sp.mach,
            qbar: sp.qbar,
            frequency_hz: if flutter {
                im / (2.0 * std::f64::consts::PI)
            } else {
                0.0
            },
            eigenvalue: (0.0, if flutter { im } else { 0.0 }),
            bracket: (lo.p, hi.p),
            bisections: self.steps,
            flight_mechanics: is_flight_mechanics(self.label),
            dominant_mode: dominant,
            eigenvector: self.hi.vec,
        }
    }
}

/// Bisect a bracket (lo not growing, hi growing) to the tolerance.
fn refine(
    fam: &Family,
    mut lo: End,
    mut hi: End,
    opts: &FlutterOptions,
    count: &mut EigenCount,
) -> Result<(End, End, usize), Error> {
    let mut steps = 0;
    while hi.p - lo.p > opts.tolerance * lo.p.abs().max(hi.p.abs()) && steps < 60 {
        let mid = 0.5 * (lo.p + hi.p);
        let (m, v, st) = fam.state(mid, lo.trim.as_ref())?;
        let trim_mid = st.trim.clone();
        let ev = evaluate(&m, v, st, opts, &mut WarmStart::default())?;
        count.add(ev.decoupled);
        let j = track::best_match(&lo.vec, lo.val, &ev.vals, &ev.vecs);
        let e = End {
            p: mid,
            val: ev.vals[j],
            vec: ev.vecs[j].clone(),
            trim: trim_mid,
        };
        if growing(e.val) {
            hi = e;
        } else {
            lo = e;
        }
        steps += 1;
    }
    Ok((lo, hi, steps))
}
