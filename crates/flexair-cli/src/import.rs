//! `flexair import nastran`: a clamped aircraft file from a Nastran SOL 103 listing (F06) and,
//! optionally, the modal aerodynamic matrices QHH of a SOL 145 run (OP4). The files are read
//! here; the parsing is `flexair_core::nastran::f06` and `flexair_core::spec::op4`.
//! docs/nastran.md describes the mapping.

use flexair_core::Error;
use flexair_core::nastran::f06::{F06Modes, parse_f06};
use flexair_core::spec::op4::{Op4Matrix, read_op4};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Leading modes below this frequency are taken as rigid-body modes unless `--rigid-modes`.
const RIGID_BELOW_HZ: f64 = 0.1;

/// `flexair import ...`
#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    #[command(subcommand)]
    what: ImportWhat,
}

#[derive(Debug, clap::Subcommand)]
enum ImportWhat {
    /// A clamped aircraft file from a Nastran SOL 103 F06 (modes, shapes) and a QHH OP4.
    Nastran(NastranArgs),
}

#[derive(Debug, clap::Args)]
pub struct NastranArgs {
    /// SOL 103 listing with the real eigenvalue table and the eigenvectors.
    #[arg(long)]
    f06: PathBuf,
    /// OUTPUT4 file with the complex modal aerodynamic matrices QHH (SOL 145).
    #[arg(long)]
    op4: Option<PathBuf>,
    /// Name of the matrix in the OP4 file.
    #[arg(long, default_value = "QHH")]
    op4_name: String,
    /// A Mach number and its reduced frequencies (Nastran k = omega c / 2V), `M:k1,k2,...`;
    /// repeat for several Mach numbers, in the order of the QHH matrices (k fastest).
    #[arg(long)]
    mkaero: Vec<String>,
    /// Grid points to keep as points (comma-separated IDs; default: every grid of the
    /// eigenvectors).
    #[arg(long, value_delimiter = ',')]
    grids: Vec<u64>,
    /// Position of a grid in the basic frame, `ID=x,y,z` (m); repeat. Default [0, 0, 0].
    #[arg(long = "grid-xyz")]
    grid_xyz: Vec<String>,
    /// Reference chord c of the AERO/AEROS card (REFC), m: flexair's b = c / 2.
    #[arg(long)]
    refc: Option<f64>,
    /// Number of leading rigid-body modes to drop (default: the leading modes below 0.1 Hz).
    #[arg(long)]
    rigid_modes: Option<usize>,
    /// Structural damping ratio of every mode.
    #[arg(long, default_value_t = 0.0)]
    damping: f64,
    /// Model name (default: the F06 file's stem).
    #[arg(long)]
    name: Option<String>,
    /// The aircraft file to write (.toml).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: ImportArgs) -> Result<(), Error> {
    match args.what {
        ImportWhat::Nastran(a) => nastran(a),
    }
}

fn bad(what: &str, message: String) -> Error {
    Error::InvalidArgument {
        what: what.to_string(),
        message,
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// TOML basic string (JSON escapes are valid TOML).
fn q(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

fn num(x: f64) -> String {
    format!("{x:?}")
}

fn vec3(v: &[f64]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

fn parse_mkaero(s: &str) -> Result<(f64, Vec<f64>), Error> {
    let err = || {
        bad(
            "--mkaero",
            format!("`{s}`: expected `MACH:k1,k2,...` (numbers)"),
        )
    };
    let (m, ks) = s.split_once(':').ok_or_else(err)?;
    let mach: f64 = m.trim().parse().map_err(|_| err())?;
    let k = ks
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| err()))
        .collect::<Result<Vec<_>, _>>()?;
    if !mach.is_finite() || k.iter().any(|x| !x.is_finite()) {
        return Err(err());
    }
    Ok((mach, k))
}

fn parse_xyz(s: &str) -> Result<(u64, [f64; 3]), Error> {
    let err = || bad("--grid-xyz", format!("`{s}`: expected `ID=x,y,z`"));
    let (id, xyz) = s.split_once('=').ok_or_else(err)?;
    let id: u64 = id.trim().parse().map_err(|_| err())?;
    let v = xyz
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| err()))
        .collect::<Result<Vec<_>, _>>()?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(err());
    }
    Ok((id, [v[0], v[1], v[2]]))
}

/// How the tabulated Q(ik) is written.
enum Gaf {
    /// One nh x nh matrix per k, every mode kept: references by index.
    Reference { file: String, name: String },
    /// Inline numbers: (real, imag) per (Mach, k), rows x cols of the kept modes.
    Inline(Vec<(Vec<Vec<f64>>, Vec<Vec<f64>>)>, String),
}

fn nastran(a: NastranArgs) -> Result<(), Error> {
    let text = std::fs::read_to_string(&a.f06).map_err(io(&a.f06))?;
    let modes: F06Modes = parse_f06(&a.f06.display().to_string(), &text)?;
    let all = &modes.eigenvalues;
    let rigid = match a.rigid_modes {
        Some(n) if n >= all.len() => {
            return Err(bad(
                "--rigid-modes",
                format!("{n} drops every one of the {} modes", all.len()),
            ));
        }
        Some(n) => n,
        None => all
            .iter()
            .take_while(|e| e.cycles.abs() < RIGID_BELOW_HZ)
            .count(),
    };
    let kept = &all[rigid..];
    if kept.is_empty() {
        return Err(bad(
            "F06",
            format!("every mode is below {RIGID_BELOW_HZ} Hz (rigid); nothing to import"),
        ));
    }
    for e in kept {
        if e.eigenvalue <= 0.0 || e.generalized_mass <= 0.0 {
            return Err(bad(
                "F06",
                format!(
                    "mode {} (line {}): eigenvalue {:e} and generalized mass {:e} must be positive for an elastic mode (a rigid-body mode? drop it with --rigid-modes)",
                    e.mode, e.line, e.eigenvalue, e.generalized_mass
                ),
            ));
        }
    }
    if !(a.damping.is_finite() && a.damping >= 0.0) {
        return Err(bad("--damping", format!("{} is not >= 0", a.damping)));
    }

    // Points: the chosen grids, each in every kept mode's eigenvector.
    let grids: Vec<u64> = if !a.grids.is_empty() {
        a.grids.clone()
    } else {
        match modes.eigenvector(kept[0].mode) {
            Some(v) => v.grids.iter().map(|g| g.id).collect(),
            None => Vec::new(),
        }
    };
    let mut shapes: Vec<Vec<[f64; 6]>> = Vec::new();
    for e in kept {
        let mut row = Vec::new();
        if !grids.is_empty() {
            let v = modes.eigenvector(e.mode).ok_or_else(|| {
                bad(
                    "F06",
                    format!("mode {} has no `R E A L   E I G E N V E C T O R` block (points need its shape)", e.mode),
                )
            })?;
            for id in &grids {
                let g = v.grids.iter().find(|g| g.id == *id).ok_or_else(|| {
                    bad(
                        "F06",
                        format!("eigenvector {} (line {}) has no grid {id}", e.mode, v.line),
                    )
                })?;
                row.push(g.values);
            }
        }
        shapes.push(row);
    }
    let mut xyz = std::collections::BTreeMap::new();
    for s in &a.grid_xyz {
        let (id, p) = parse_xyz(s)?;
        if !grids.contains(&id) {
            return Err(bad(
                "--grid-xyz",
                format!("grid {id} is not among the imported grids"),
            ));
        }
        xyz.insert(id, p);
    }

    // Aerodynamics.
    let mut mk: Vec<(f64, Vec<f64>)> = Vec::new();
    for s in &a.mkaero {
        mk.push(parse_mkaero(s)?);
    }
    let gaf = match &a.op4 {
        None => None,
        Some(op4) => Some(read_qhh(&a, op4, &mk, all.len(), rigid)?),
    };
    if gaf.is_some() && a.refc.is_none() {
        return Err(bad(
            "--refc",
            "required with --op4 (REFC of the AERO card)".into(),
        ));
    }
    let refc = a.refc.unwrap_or(0.0);
    if gaf.is_some() && !(refc.is_finite() && refc > 0.0) {
        return Err(bad("--refc", format!("{refc} is not a positive length")));
    }

    // Write.
    let name = a.name.clone().unwrap_or_else(|| {
        a.f06
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "nastran".into())
    });
    let mode_name = |m: u64| format!("mode_{m}");
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Written by `flexair import nastran` from {}.",
        a.f06.display()
    );
    let _ = writeln!(
        o,
        "# Modes: the SOL 103 real eigenvalues; frequency_hz = sqrt(EIGENVALUE)/(2 pi), generalized_mass_kg = GENERALIZED MASS,"
    );
    let _ = writeln!(
        o,
        "# damping_ratio = {} (--damping). {rigid} leading rigid-body mode(s) dropped (a clamped model has none).",
        num(a.damping)
    );
    let _ = writeln!(
        o,
        "# Shapes: eigenvector T1-T3, R1-R3 per grid, taken in the Nastran basic frame = flexair `structural` (x aft, y right, z up);"
    );
    let _ = writeln!(
        o,
        "# the grids' output coordinate systems (CD) must be the basic one. Units: the model's, taken as SI (kg, m, s, N)."
    );
    if let Some(g) = &gaf {
        let _ = writeln!(
            o,
            "# GAF: QHH from {}; Nastran k = omega c / (2V) with REFC c = {} m equals flexair's k = omega b / V with b = c/2,",
            a.op4
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            num(refc)
        );
        let _ = writeln!(
            o,
            "# so the k values are Nastran's unchanged and reference_semichord_m = REFC / 2."
        );
        if let Gaf::Inline(_, why) = g {
            let _ = writeln!(o, "# The matrices are written inline: {why}.");
        }
    }
    let _ = writeln!(o, "kind = \"clamped\"\n");
    let _ = writeln!(o, "[metadata]\nname = {}", q(&name));
    let _ = writeln!(
        o,
        "description = {}",
        q("clamped model imported from Nastran (SOL 103 modes, SOL 145 QHH)")
    );
    let _ = writeln!(
        o,
        "provenance = {}\n",
        q(&format!(
            "flexair import nastran --f06 {}{}",
            a.f06.display(),
            a.op4
                .as_ref()
                .map(|p| format!(" --op4 {}", p.display()))
                .unwrap_or_default()
        ))
    );
    let _ = writeln!(
        o,
        "[reference]   # only `frame` matters for a clamped model; the rest is required by the format\nframe = \"structural\"\narea_m2 = 1.0\nchord_m = {}\nspan_m = 1.0\naero_reference_point_m = [0.0, 0.0, 0.0]\n",
        num(a.refc.unwrap_or(1.0))
    );
    for id in &grids {
        let _ = writeln!(o, "[points.grid_{id}]");
        match xyz.get(id) {
            Some(p) => {
                let _ = writeln!(o, "position_m = {}\n", vec3(p));
            }
            None => {
                let _ = writeln!(
                    o,
                    "position_m = [0.0, 0.0, 0.0]   # not given (--grid-xyz)\n"
                );
            }
        }
    }
    for (e, row) in kept.iter().zip(&shapes) {
        let _ = writeln!(o, "[[modes]]\nname = {}", q(&mode_name(e.mode)));
        let _ = writeln!(
            o,
            "frequency_hz = {}   # F06 line {}: CYCLES {:e}",
            num(e.eigenvalue.sqrt() / (2.0 * std::f64::consts::PI)),
            e.line,
            e.cycles
        );
        let _ = writeln!(o, "damping_ratio = {}", num(a.damping));
        let _ = writeln!(o, "generalized_mass_kg = {}", num(e.generalized_mass));
        let _ = writeln!(o, "symmetry = \"symmetric\"");
        for (id, v) in grids.iter().zip(row) {
            let _ = writeln!(
                o,
                "shapes.grid_{id} = {{ translation = {}, rotation = {} }}",
                vec3(&v[0..3]),
                vec3(&v[3..6])
            );
        }
        let _ = writeln!(o);
    }
    if let Some(g) = &gaf {
        let names: Vec<String> = kept.iter().map(|e| q(&mode_name(e.mode))).collect();
        let _ = writeln!(o, "[gaf]\nreference_semichord_m = {}", num(refc / 2.0));
        let _ = writeln!(
            o,
            "outputs = [{}]\ninputs = [{}]\n",
            names.join(", "),
            names.join(", ")
        );
        let _ = writeln!(o, "[gaf.unsteady]\nkind = \"roger\"");
        if mk.iter().any(|(_, k)| k.first() != Some(&0.0)) {
            let _ = writeln!(
                o,
                "fit = {{ exact_at_zero = false }}   # k = 0 is not tabulated (MKAERO)"
            );
        }
        let _ = writeln!(o);
        let mut index = 0usize;
        for (mach, ks) in &mk {
            let _ = writeln!(o, "[[gaf.unsteady.tabulated]]\nmach = {}", num(*mach));
            let kl: Vec<String> = ks.iter().map(|k| num(*k)).collect();
            let _ = writeln!(o, "k = [{}]", kl.join(", "));
            match g {
                Gaf::Reference { file, name } => {
                    for part in ["real", "imag"] {
                        let refs: Vec<String> = (index..index + ks.len())
                            .map(|i| {
                                format!(
                                    "{{ file = {}, name = {}, index = {i}, part = \"{part}\" }}",
                                    q(file),
                                    q(name)
                                )
                            })
                            .collect();
                        let _ = writeln!(o, "{part} = [{}]", refs.join(", "));
                    }
                }
                Gaf::Inline(mats, _) => {
                    let fmt = |m: &Vec<Vec<f64>>| {
                        let rows: Vec<String> = m
                            .iter()
                            .map(|r| {
                                let v: Vec<String> = r.iter().map(|x| num(*x)).collect();
                                format!("[{}]", v.join(", "))
                            })
                            .collect();
                        format!("[{}]", rows.join(", "))
                    };
                    let re: Vec<String> = mats[index..index + ks.len()]
                        .iter()
                        .map(|(r, _)| fmt(r))
                        .collect();
                    let im: Vec<String> = mats[index..index + ks.len()]
                        .iter()
                        .map(|(_, i)| fmt(i))
                        .collect();
                    let _ = writeln!(o, "real = [{}]", re.join(", "));
                    let _ = writeln!(o, "imag = [{}]", im.join(", "));
                }
            }
            index += ks.len();
            let _ = writeln!(o);
        }
    }
    std::fs::write(&a.out, o).map_err(io(&a.out))?;
    say!(
        "{}: {} mode(s) ({} rigid dropped), {} point(s){}",
        a.out.display(),
        kept.len(),
        rigid,
        grids.len(),
        match &gaf {
            None => String::new(),
            Some(Gaf::Reference { .. }) => ", GAF referencing the OP4 file".to_string(),
            Some(Gaf::Inline(..)) => ", GAF written inline".to_string(),
        }
    );
    Ok(())
}

/// Read the QHH matrices: one nh x nh matrix per (Mach, k) in `--mkaero` order, or one
/// nh x (nh n_k) matrix of column blocks (the layout of the AMP module's QHH).
fn read_qhh(
    a: &NastranArgs,
    op4: &Path,
    mk: &[(f64, Vec<f64>)],
    n_all: usize,
    rigid: usize,
) -> Result<Gaf, Error> {
    if mk.is_empty() {
        return Err(bad("--mkaero", "required with --op4".into()));
    }
    let nk: usize = mk.iter().map(|(_, k)| k.len()).sum();
    let bytes = std::fs::read(op4).map_err(io(op4))?;
    let file = op4.display().to_string();
    let mats: Vec<Op4Matrix> = read_op4(&file, &bytes)?
        .into_iter()
        .filter(|m| m.name.eq_ignore_ascii_case(&a.op4_name))
        .collect();
    if mats.is_empty() {
        return Err(bad(
            "--op4",
            format!("{file} holds no matrix named {}", a.op4_name),
        ));
    }
    let nh = mats[0].nrows;
    let n_kept = n_all - rigid;
    let first_row = if nh == n_all {
        rigid
    } else if nh == n_kept {
        0
    } else {
        return Err(bad(
            "--op4",
            format!(
                "{} has {nh} rows; expected one per mode of the F06 ({n_all}) or per elastic mode ({n_kept})",
                a.op4_name
            ),
        ));
    };
    if mats.iter().any(|m| !m.is_complex()) {
        return Err(bad(
            "--op4",
            format!("{} must be complex (Q(ik))", a.op4_name),
        ));
    }
    let per_k = mats.len() == nk && mats.iter().all(|m| m.nrows == nh && m.ncols == nh);
    let blocks = mats.len() == 1 && mats[0].ncols == nh * nk;
    if !per_k && !blocks {
        return Err(bad(
            "--op4",
            format!(
                "{} holds {} matrices of {}; expected {nk} of {nh} x {nh} (one per --mkaero k) or one of {nh} x {}",
                a.op4_name,
                mats.len(),
                mats.iter()
                    .map(|m| format!("{} x {}", m.nrows, m.ncols))
                    .collect::<Vec<_>>()
                    .join(", "),
                nh * nk
            ),
        ));
    }
    // A reference needs the OP4 file inside the output's folder and no rows to drop.
    let out_dir = a
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let rel = match (std::fs::canonicalize(out_dir), std::fs::canonicalize(op4)) {
        (Ok(d), Ok(f)) => f
            .strip_prefix(&d)
            .ok()
            .map(|r| r.to_string_lossy().replace('\\', "/")),
        _ => None,
    };
    let why = if !per_k {
        Some("QHH is one matrix of column blocks, which a file reference cannot slice".to_string())
    } else if first_row != 0 {
        Some("the rigid-body modes' rows and columns of QHH are dropped".to_string())
    } else if rel.is_none() {
        Some("the OP4 file is not inside the output file's folder".to_string())
    } else {
        None
    };
    let Some(why) = why else {
        return Ok(Gaf::Reference {
            file: rel.unwrap_or_default(),
            name: mats[0].name.clone(),
        });
    };
    let mut out = Vec::with_capacity(nk);
    for i in 0..nk {
        let (m, c0) = if per_k {
            (&mats[i], 0)
        } else {
            (&mats[0], i * nh)
        };
        let pick = |f: &dyn Fn(usize, usize) -> f64| -> Vec<Vec<f64>> {
            (first_row..nh)
                .map(|r| (first_row..nh).map(|c| f(r, c0 + c)).collect())
                .collect()
        };
        out.push((
            pick(&|r: usize, c: usize| m.re_at(r, c)),
            pick(&|r: usize, c: usize| m.im_at(r, c)),
        ));
    }
    Ok(Gaf::Inline(out, why))
}
