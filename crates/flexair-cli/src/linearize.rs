//! `flexair linearize`.

use crate::trimflags::TrimFlags;
use clap::Args;
use flexair_core::Error;
use flexair_core::dynamics::Evaluator;
use flexair_core::linearize::{LinearModel, ModeInfo, linearize, modal_analysis};
use flexair_core::trim::{TrimSettings, trim};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// Aircraft file.
    pub file: PathBuf,
    #[command(flatten)]
    pub set: crate::setflags::SetFlags,
    #[command(flatten)]
    pub target: TrimFlags,
    /// Scenario file: its environment (atmosphere, gravity, constant wind) is used; its gusts
    /// and turbulence are disturbances held at zero.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Print the JSON on stdout (instead of the modal table).
    #[arg(long)]
    pub json: bool,
    /// Also write the model: .json, or .m (MATLAB/Octave script defining A, B, C, D and names);
    /// other extensions are refused. Written under a temporary name and renamed when complete.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn to_json(
    lin: &LinearModel,
    modes: &[ModeInfo],
    trim_json: serde_json::Value,
) -> serde_json::Value {
    let rows = |v: &[f64], r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| v[i * c..(i + 1) * c].to_vec()).collect()
    };
    let (n, m, p) = (lin.n(), lin.m(), lin.p());
    serde_json::json!({
        "state_names": lin.states.names(),
        "state_units": lin.states.units(),
        "input_names": lin.inputs.names(),
        "input_units": lin.inputs.units(),
        "output_names": lin.outputs.names(),
        "output_units": lin.outputs.units(),
        "A": rows(&lin.a, n, n),
        "B": rows(&lin.b, n, m),
        "C": rows(&lin.c, p, n),
        "D": rows(&lin.d, p, m),
        "disturbance_names": lin.disturbances.names(),
        "disturbance_units": lin.disturbances.units(),
        "B_w": rows(&lin.b_w, n, lin.n_w()),
        "D_w": rows(&lin.d_w, p, lin.n_w()),
        "disturbance_x_m": lin.disturbance_x_m,
        "disturbance_delay_s": lin.disturbance_delay_s,
        "x0": lin.x0,
        "u0": lin.u0,
        "y0": lin.y0,
        "eigenvalues": modes,
        "trim": trim_json,
    })
}

fn matlab(lin: &LinearModel) -> String {
    let mat = |name: &str, v: &[f64], r: usize, c: usize| {
        let mut s = format!("{name} = [\n");
        for i in 0..r {
            let row: Vec<String> = (0..c).map(|j| format!("{:e}", v[i * c + j])).collect();
            s.push_str(&format!("  {};\n", row.join(" ")));
        }
        s.push_str("];\n");
        s
    };
    let names = |name: &str, s: &flexair_core::model::Signals| {
        let q: Vec<String> = s.signals.iter().map(|x| format!("'{}'", x.name)).collect();
        let u: Vec<String> = s.signals.iter().map(|x| format!("'{}'", x.unit)).collect();
        format!(
            "{name}_names = {{{}}};\n{name}_units = {{{}}};\n",
            q.join(", "),
            u.join(", ")
        )
    };
    let (n, m, p) = (lin.n(), lin.m(), lin.p());
    format!(
        "% flexair linear model (SI units; angles in rad)\n{}{}{}{}{}{}{}{}{}{}{}",
        mat("A", &lin.a, n, n),
        mat("B", &lin.b, n, m),
        mat("C", &lin.c, p, n),
        mat("D", &lin.d, p, m),
        mat("Bw", &lin.b_w, n, lin.n_w()),
        mat("Dw", &lin.d_w, p, lin.n_w()),
        mat(
            "disturbance_delay_s",
            &lin.disturbance_delay_s,
            1,
            lin.n_w()
        ),
        names("state", &lin.states),
        names("input", &lin.inputs),
        names("output", &lin.outputs),
        names("disturbance", &lin.disturbances),
    )
}

pub fn print_modes(modes: &[ModeInfo]) -> Result<(), Error> {
    say!(
        "{:>12} {:>12} {:>10} {:>9} {:>12}  mode",
        "re [1/s]",
        "im [rad/s]",
        "f [Hz]",
        "zeta",
        "t_half [s]"
    );
    for md in modes {
        let t = match (md.time_to_half_s, md.time_to_double_s) {
            (Some(h), _) => format!("{h:.3}"),
            (_, Some(d)) => format!("x2 {d:.3}"),
            _ => "-".into(),
        };
        say!(
            "{:>12.5} {:>12.5} {:>10.4} {:>9.4} {:>12}  {}",
            md.re,
            md.im,
            md.frequency_hz,
            md.damping_ratio,
            t,
            md.mode
        );
    }
    Ok(())
}

pub fn run(a: LinearizeArgs) -> Result<(), Error> {
    if let Some(p) = &a.out {
        crate::output::check_file(
            "--out",
            p,
            &["json", "m"],
            &[(&a.file, "the aircraft file")],
        )?;
    }
    let loaded = a.set.load(&a.file)?;
    let m = loaded.model.clone();
    let req = a.target.targets().request(&m)?;
    let mut eval = Evaluator::new(m.clone());
    eval.env = crate::scenario::steady_environment(a.scenario.as_deref())?;
    let op = trim(&mut eval, &req, &TrimSettings::default(), None)?;
    let lin = linearize(&mut eval, &op.x, &op.u)?;
    let modes = modal_analysis(&m, &lin)?;
    let j = to_json(&lin, &modes, crate::trim::op_json(&m, &op));
    if let Some(p) = &a.out {
        let matlab_script = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("m"));
        let text = if matlab_script {
            matlab(&lin)
        } else {
            serde_json::to_string_pretty(&j).unwrap_or_default()
        };
        crate::output::write(p, &text)?;
    }
    if a.json {
        say!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
    } else {
        crate::trim::print_table(&m, &op)?;
        say!(
            "linear model: {} states, {} inputs, {} outputs",
            lin.n(),
            lin.m(),
            lin.p()
        );
        print_modes(&modes)?;
    }
    Ok(())
}
