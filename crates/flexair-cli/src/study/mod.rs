//! `flexair study STUDY.toml`: one task over the cases of a study file, on all cores, one row
//! per case in case order (docs/studies.md). The columns and values are those of
//! `flexair.study.run` (tests/python/test_study_cli.py runs both and compares the tables).
//!
//! The aircraft is loaded once; models with a case's parameters are built once and shared by
//! the worker threads ([`tasks::Models`]). A failing case records its error in its row and
//! never stops the study. Ctrl-C stops taking new cases: the rows finished so far are written
//! (as on success, whole or not at all) and `--resume` runs the rest.

mod envelope;
mod spec;
mod table;
mod tasks;

use clap::Args;
use flexair_core::Error;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use spec::Cell;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use tasks::{Outcome, Row};

#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Study file (.toml): the aircraft, the task, its options and the cases (docs/studies.md).
    pub file: PathBuf,
    /// Output table: a .parquet or .jsonl file (default: JSON Lines on standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Keep the rows of `--out` that match a case and succeeded; run only the others.
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Write the envelope picture (an .svg file): a trim map (trim, linearize) or the flutter
    /// boundary (flutter).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: StudyArgs) -> Result<(), Error> {
    // Installed first: a Ctrl-C while the file and the aircraft load stops the study too.
    let stop = crate::signals::stop_flag();
    let raw = spec::read(&a.file)?;
    let protected = [
        (a.file.as_path(), "the study file"),
        (raw.aircraft.as_path(), "the aircraft file"),
    ];
    if let Some(out) = &a.out {
        crate::output::check_file("--out", out, &["parquet", "jsonl"], &protected)?;
    }
    if let Some(p) = &a.plot {
        crate::output::check_file("--plot", p, &["svg"], &protected)?;
        if a.out.as_deref().is_some_and(|o| same_path(o, p)) {
            return Err(Error::invalid("--plot", "is the same file as --out"));
        }
    }
    if a.threads == Some(0) {
        return Err(Error::invalid("--threads", "expected at least 1"));
    }
    // As `flexair.Aircraft.from_file` (external matrix files only beside the aircraft file).
    let aircraft = flexair_core::load_aircraft_opts(
        &raw.aircraft,
        flexair_core::spec::external::ExternalOptions::allowing_outside(false),
    )?;
    let param_paths: HashSet<String> = aircraft.params().into_iter().map(|p| p.path).collect();
    let study = raw.finish(&param_paths)?;
    if a.plot.is_some() && matches!(study.task, spec::Task::Gust | spec::Task::Simulate) {
        return Err(Error::invalid(
            "--plot",
            "draws trim maps (trim, linearize) and flutter boundaries (flutter), not gust or simulate studies",
        ));
    }
    let case_rows: Vec<Row> = study.cases.iter().map(|c| c.values.clone()).collect();
    let previous = match (&a.out, a.resume) {
        (Some(out), true) if out.exists() => previous(out, &study, &param_paths)?,
        _ => HashMap::new(),
    };
    let todo: Vec<usize> = (0..study.cases.len())
        .filter(|i| !previous.contains_key(i))
        .collect();
    let models = tasks::Models::new(aircraft);
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(todo.len().max(1));
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let next = AtomicUsize::new(0);
    let mut results: Vec<Option<Outcome>> = vec![None; study.cases.len()];
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel::<(usize, Outcome)>();
        for _ in 0..threads {
            let tx = tx.clone();
            let (next, todo, models, study) = (&next, &todo, &models, &study);
            s.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = todo.get(k) else { break };
                    let o = tasks::run_case(models, study, &study.cases[i]);
                    if tx.send((i, o)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (i, o) in rx {
            results[i] = Some(o);
            bar.inc(1);
        }
    });
    bar.finish_and_clear();
    let t = table::build(&case_rows, &results, &previous);
    let ran = results.iter().any(Option::is_some);
    match &a.out {
        // Interrupted before any case finished: the output (if any) is left as it was.
        Some(out) if ran || !stop.load(Ordering::Relaxed) => table::write(&t, out)?,
        Some(_) => {}
        None if !stop.load(Ordering::Relaxed) => {
            use std::io::Write as _;
            std::io::stdout()
                .write_all(table::to_jsonl(&t).as_bytes())
                .map_err(crate::output::stdout_error)?;
        }
        None => {}
    }
    if stop.load(Ordering::Relaxed) {
        eprintln!(
            "flexair study: interrupted after {} of {} cases{}",
            t.rows.len(),
            study.cases.len(),
            a.out.as_ref().map_or(String::new(), |o| format!(
                "; their rows are in {} (--resume runs the rest)",
                o.display()
            ))
        );
        return Err(Error::Interrupted { time: 0.0 });
    }
    if let Some(p) = &a.plot {
        let n_inputs = {
            let mut keys: Vec<&str> = Vec::new();
            for c in &case_rows {
                for (k, _) in c {
                    if !keys.contains(&k.as_str()) {
                        keys.push(k);
                    }
                }
            }
            keys.len()
        };
        crate::output::write(p, &envelope::svg(&t, study.task, n_inputs)?)?;
    }
    let failed = t
        .column("error_type")
        .map_or(0, |c| c.iter().filter(|x| !matches!(x, Cell::Null)).count());
    if failed > 0 && !a.quiet {
        eprintln!(
            "flexair study: {failed} of {} cases failed (error_type and error in their rows)",
            t.rows.len()
        );
    }
    Ok(())
}

fn same_path(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Rows of the existing output that match a case (same `case_id`, same case values, no other
/// input set) and succeeded, by case index (as `flexair.study.run(resume=True)`).
fn previous(
    out: &Path,
    study: &spec::StudySpec,
    param_paths: &HashSet<String>,
) -> Result<HashMap<usize, Row>, Error> {
    // The input columns: parameter paths and the task's conditions (and `environment`, a
    // keyword of the Python route).
    let task_keys = spec::condition_names(study.task);
    let is_input =
        |k: &str| param_paths.contains(k) || task_keys.contains(&k) || k == "environment";
    let mut keep = HashMap::new();
    for row in table::read(out)? {
        let get = |k: &str| row.iter().find(|(n, _)| n == k).map(|(_, v)| v);
        let Some(&Cell::Int(i)) = get("case_id") else {
            continue;
        };
        let Some(idx) = usize::try_from(i).ok().filter(|&i| i < study.cases.len()) else {
            continue;
        };
        let case = &study.cases[idx];
        if !matches!(get("error_type"), None | Some(Cell::Null)) {
            continue;
        }
        let extra = row.iter().any(|(k, v)| {
            is_input(k) && !case.values.iter().any(|(n, _)| n == k) && !matches!(v, Cell::Null)
        });
        let equal = case
            .values
            .iter()
            .all(|(k, v)| get(k).is_some_and(|x| table::same(x, v)));
        if !extra && equal {
            keep.insert(idx, row);
        }
    }
    Ok(keep)
}
