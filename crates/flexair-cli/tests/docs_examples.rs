//! Every command shown in README.md and docs/*.md runs as written (issue 14, item 15).
//!
//! - A fenced ```sh block that holds a `flexair ...` command line (or `cargo run ... -p
//!   flexair-cli -- ...`, run as `flexair ...` with the test's build) is run command by command
//!   with `sh -c`, in order, in one scratch folder per file where `aircraft` and `tests` link to
//!   the repository's, with the built binary first on PATH. Lines ending in `\` continue;
//!   comments and blank lines are skipped; other commands of the block (`cp`, `printf`) run
//!   too. Every command must exit with status 0. Blocks without a flexair command (setting up
//!   Python, the benchmark harness) are not run.
//! - A ```text block is a synopsis (with placeholders such as FILE) and is not run, except its
//!   transcript lines: `$ COMMAND` followed by the output it prints (standard output and error),
//!   which is run and compared line by line.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The fenced blocks of a Markdown text: (language, first line number, lines).
fn blocks(text: &str) -> Vec<(String, usize, Vec<String>)> {
    let mut out = Vec::new();
    let mut open: Option<(String, usize, Vec<String>)> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match (&mut open, fence) {
            (None, true) => {
                let lang = line.trim_start().trim_start_matches('`').trim().to_string();
                open = Some((lang, i + 2, Vec::new()));
            }
            (Some(_), true) => out.push(open.take().unwrap()),
            (Some((_, _, lines)), false) => lines.push(line.to_string()),
            (None, false) => {}
        }
    }
    out
}

/// The commands of a shell block: continuation lines joined, comments and blank lines dropped,
/// with their line numbers.
fn commands(first_line: usize, lines: &[String]) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in lines.iter().enumerate() {
        let (start, mut text) = match current.take() {
            Some((n, t)) => (n, t + " " + line.trim()),
            None => {
                let t = line.trim();
                if t.is_empty() || t.starts_with('#') {
                    continue;
                }
                (first_line + i, t.to_string())
            }
        };
        if text.ends_with('\\') {
            text.pop();
            current = Some((start, text.trim_end().to_string()));
        } else {
            out.push((start, text));
        }
    }
    out
}

/// `cargo run [--release] -p flexair-cli -- ARGS` as `flexair ARGS`.
fn as_flexair(command: &str) -> Option<String> {
    if command.starts_with("flexair ") {
        return Some(command.to_string());
    }
    let rest = command.strip_prefix("cargo run ")?;
    let (opts, args) = rest.split_once(" -- ")?;
    opts.split_whitespace()
        .any(|w| w == "flexair-cli")
        .then(|| format!("flexair {args}"))
}

struct Sandbox {
    dir: PathBuf,
    path: String,
}

impl Sandbox {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("flexair-docs-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for link in ["aircraft", "tests"] {
            std::os::unix::fs::symlink(repo().join(link), dir.join(link)).unwrap();
        }
        let bin = Path::new(env!("CARGO_BIN_EXE_flexair")).parent().unwrap();
        let path = format!(
            "{}:{}",
            bin.display(),
            std::env::var("PATH").unwrap_or_default()
        );
        Self { dir, path }
    }

    /// `sh -c command`: (status, standard output and error interleaved as the shell wrote them).
    fn run(&self, command: &str) -> (std::process::ExitStatus, String) {
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!("{command} 2>&1"))
            .current_dir(&self.dir)
            .env("PATH", &self.path)
            .output()
            .expect("sh");
        (o.status, String::from_utf8_lossy(&o.stdout).to_string())
    }
}

impl Drop for Sandbox {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// The Markdown files whose commands are checked.
fn documents() -> Vec<PathBuf> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    docs.insert(0, repo().join("README.md"));
    docs
}

/// Run the commands of one document; returns (commands run, failures).
fn check_document(doc: &Path) -> (usize, Vec<String>) {
    let text = std::fs::read_to_string(doc).unwrap();
    let name = doc.file_name().unwrap().to_string_lossy().to_string();
    let sandbox = Sandbox::new(&name.replace('.', "_"));
    let (mut ran, mut failures) = (0, Vec::new());
    for (lang, first, lines) in blocks(&text) {
        match lang.as_str() {
            "sh" | "bash" | "shell" => {
                let cmds = commands(first, &lines);
                if !cmds.iter().any(|(_, c)| as_flexair(c).is_some()) {
                    continue;
                }
                for (line, c) in cmds {
                    let c = as_flexair(&c).unwrap_or(c);
                    let (status, out) = sandbox.run(&c);
                    ran += 1;
                    if !status.success() {
                        failures.push(format!("{name}:{line}: `{c}` failed ({status}):\n{out}"));
                    }
                }
            }
            "text" => {
                let mut i = 0;
                while i < lines.len() {
                    let Some(c) = lines[i].strip_prefix("$ ") else {
                        i += 1;
                        continue;
                    };
                    let line = first + i;
                    let mut expected = Vec::new();
                    i += 1;
                    while i < lines.len() && !lines[i].starts_with("$ ") {
                        expected.push(lines[i].trim_end().to_string());
                        i += 1;
                    }
                    let (_, out) = sandbox.run(c);
                    ran += 1;
                    let got: Vec<String> = out.lines().map(|l| l.trim_end().to_string()).collect();
                    if got != expected {
                        failures.push(format!(
                            "{name}:{line}: `{c}` printed\n{}\ninstead of\n{}",
                            got.join("\n"),
                            expected.join("\n")
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    (ran, failures)
}

#[test]
fn the_parser_finds_commands() {
    let md = "text\n```sh\n# comment\nflexair a \\\n    --b c\ncp x y\n```\n```text\n$ flexair d\nout\n```\n";
    let b = blocks(md);
    assert_eq!(b.len(), 2);
    assert_eq!(b[0].0, "sh");
    assert_eq!(
        commands(b[0].1, &b[0].2),
        [
            (4, "flexair a --b c".to_string()),
            (6, "cp x y".to_string())
        ]
    );
    assert_eq!(
        as_flexair("cargo run --release -p flexair-cli -- simulate f --trim").as_deref(),
        Some("flexair simulate f --trim")
    );
    assert_eq!(as_flexair("cargo build -p flexair-core"), None);
}

#[test]
fn every_command_in_the_docs_runs_as_written() {
    let mut total = 0;
    let mut failures = Vec::new();
    let mut per_doc = Vec::new();
    for doc in documents() {
        let (ran, f) = check_document(&doc);
        per_doc.push((doc.file_name().unwrap().to_string_lossy().to_string(), ran));
        total += ran;
        failures.extend(f);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // The README shows every subcommand; flutter.md its examples.
    let count = |n: &str| per_doc.iter().find(|(d, _)| d == n).map_or(0, |(_, r)| *r);
    assert!(count("README.md") >= 12, "{per_doc:?}");
    assert!(count("flutter.md") >= 6, "{per_doc:?}");
    assert!(count("aircraft-format.md") >= 2, "{per_doc:?}");
    assert!(total >= 20, "{per_doc:?}");
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    for sub in [
        "check",
        "schema",
        "params",
        "trim",
        "linearize",
        "simulate",
        "flutter",
        "fit-aero",
        "gust",
        "turbulence",
        "log",
    ] {
        assert!(
            readme.contains(&format!("\nflexair {sub} ")),
            "README shows no `flexair {sub}`"
        );
    }
}
