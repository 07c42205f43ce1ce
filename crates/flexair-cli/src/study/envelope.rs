//! Envelope pictures of a study's table (`flexair study ... --plot FILE.svg`), drawn with the
//! core's SVG line charts ([`flexair_core::plot`]); the same selections as `flexair.plots`:
//!
//! - **trim map** (task `trim` or `linearize`): one panel each for `output.alpha`,
//!   `input.elevator` and `input.throttle` (those the table has; angles in degrees) over
//!   `airspeed` (else `eas`, else `mach`), one line per altitude (and per set of parameter
//!   values);
//! - **flutter boundary** (task `flutter`): `altitude` over the onset Mach number
//!   (`flutter_mach`) and over the onset true airspeed (`flutter_speed`), one line per set of
//!   parameter values (the mass cases), points sorted by altitude.
//!
//! Failed cases and cases without the plotted values are left out.

use super::spec::{Cell, Task};
use super::table::Table;
use flexair_core::Error;
use flexair_core::plot::{Chart, Series, figure};

fn num(c: &Cell) -> Option<f64> {
    c.as_f64().filter(|x| x.is_finite())
}

fn label(c: &Cell) -> String {
    match c {
        Cell::Float(x) => flexair_core::flutter::job::num(*x),
        Cell::Int(i) => i.to_string(),
        Cell::Str(s) => s.clone(),
        Cell::Bool(b) => b.to_string(),
        _ => "-".into(),
    }
}

/// Rows that succeeded, grouped by the values of `keys` (in order of first appearance).
fn groups<'a>(t: &'a Table, keys: &[usize]) -> Vec<(String, Vec<&'a Vec<Cell>>)> {
    let err = t.columns.iter().position(|c| c == "error_type");
    let mut out: Vec<(String, Vec<&Vec<Cell>>)> = Vec::new();
    for r in &t.rows {
        if err.is_some_and(|e| !matches!(r[e], Cell::Null)) {
            continue;
        }
        let name = keys
            .iter()
            .map(|&k| format!("{} {}", t.columns[k], label(&r[k])))
            .collect::<Vec<_>>()
            .join(", ");
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some((_, v)) => v.push(r),
            None => out.push((name, vec![r])),
        }
    }
    out
}

/// The parameter columns of the table (input columns with a `.`) among the `n_inputs` after
/// `case_id`.
fn param_columns(t: &Table, n_inputs: usize) -> Vec<usize> {
    (1..=n_inputs)
        .filter(|&i| t.columns[i].contains('.'))
        .collect()
}

/// The SVG of the study's table; `n_inputs` is the number of case columns.
pub fn svg(t: &Table, task: Task, n_inputs: usize) -> Result<String, Error> {
    let col = |n: &str| t.columns.iter().position(|c| c == n);
    match task {
        Task::Gust | Task::Simulate => Err(Error::invalid(
            "--plot",
            "draws trim maps (trim, linearize) and flutter boundaries (flutter), not gust or simulate studies",
        )),
        Task::Trim | Task::Linearize => {
            let (xi, x_label) = [
                ("airspeed", "true airspeed [m/s]"),
                ("eas", "equivalent airspeed [m/s]"),
                ("mach", "Mach number [-]"),
            ]
            .iter()
            .find_map(|(n, l)| col(n).filter(|&i| i <= n_inputs).map(|i| (i, *l)))
            .ok_or_else(|| {
                Error::invalid(
                    "--plot",
                    "a trim map needs cases over `airspeed`, `eas` or `mach`",
                )
            })?;
            let mut keys: Vec<usize> = col("altitude")
                .filter(|&i| i <= n_inputs)
                .into_iter()
                .collect();
            keys.extend(param_columns(t, n_inputs));
            let panels = [
                ("output.alpha", "angle of attack", "alpha [deg]", true),
                ("input.elevator", "elevator", "elevator [deg]", true),
                ("input.throttle", "throttle", "throttle [-]", false),
            ];
            let mut charts = Vec::new();
            for (name, title, y_label, deg) in panels {
                let Some(yi) = col(name) else { continue };
                let series = groups(t, &keys)
                    .into_iter()
                    .map(|(g, rows)| {
                        let mut points: Vec<(f64, f64)> = rows
                            .iter()
                            .filter_map(|r| {
                                let y = num(&r[yi])?;
                                Some((num(&r[xi])?, if deg { y.to_degrees() } else { y }))
                            })
                            .collect();
                        points.sort_by(|a, b| a.0.total_cmp(&b.0));
                        Series {
                            name: if g.is_empty() { name.to_string() } else { g },
                            points,
                            dots: true,
                            line: true,
                            start: false,
                        }
                    })
                    .filter(|s| !s.points.is_empty())
                    .collect();
                charts.push(Chart {
                    title: format!("trim map: {title}"),
                    x_label: x_label.into(),
                    y_label: y_label.into(),
                    series,
                    ..Default::default()
                });
            }
            if charts.is_empty() {
                return Err(Error::invalid(
                    "--plot",
                    "the table has none of output.alpha, input.elevator, input.throttle",
                ));
            }
            Ok(figure(&charts))
        }
        Task::Flutter => {
            let hi = col("altitude").ok_or_else(|| {
                Error::invalid("--plot", "a flutter boundary needs the `altitude` column")
            })?;
            let keys = param_columns(t, n_inputs);
            let mut charts = Vec::new();
            for (name, title, x_label) in [
                (
                    "flutter_mach",
                    "flutter boundary: onset Mach number",
                    "flutter onset Mach number [-]",
                ),
                (
                    "flutter_speed",
                    "flutter boundary: onset true airspeed",
                    "flutter onset true airspeed [m/s]",
                ),
            ] {
                let Some(xi) = col(name) else { continue };
                let series = groups(t, &keys)
                    .into_iter()
                    .map(|(g, rows)| {
                        let mut points: Vec<(f64, f64)> = rows
                            .iter()
                            .filter_map(|r| Some((num(&r[xi])?, num(&r[hi])?)))
                            .collect();
                        points.sort_by(|a, b| a.1.total_cmp(&b.1));
                        Series {
                            name: if g.is_empty() { "onset".into() } else { g },
                            points,
                            dots: true,
                            line: true,
                            start: false,
                        }
                    })
                    .filter(|s| !s.points.is_empty())
                    .collect();
                charts.push(Chart {
                    title: title.into(),
                    x_label: x_label.into(),
                    y_label: "altitude [m]".into(),
                    series,
                    ..Default::default()
                });
            }
            Ok(figure(&charts))
        }
    }
}
