//! What the commands write: standard output (whose write errors are errors), output files
//! (checked before any work, written whole under a temporary name and renamed), and numbers
//! for people (text output; JSON keeps every digit).

use flexair_core::Error;
use std::path::Path;

/// The name standard output goes by in error messages.
pub const STDOUT: &str = "standard output";

/// A failed write to standard output as the command's error.
pub fn stdout_error(source: std::io::Error) -> Error {
    Error::Io {
        path: STDOUT.into(),
        source,
    }
}

/// Whether `e` is a write to standard output whose reader has gone (`flexair ... | head`).
pub fn is_broken_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { path, source } if path == STDOUT && source.kind() == std::io::ErrorKind::BrokenPipe)
}

/// Check an output file of `flag` before any work: its extension is one of `extensions`
/// (lower case, without the dot) and it can be written without harm
/// ([`flexair_core::run::check_output`]: not a folder, not through a file, none of `protected`).
pub fn check_file(
    flag: &str,
    path: &Path,
    extensions: &[&str],
    protected: &[(&Path, &str)],
) -> Result<(), Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        return Err(Error::invalid(
            flag,
            format!(
                "`{}`: expected a file name ending in {}",
                path.display(),
                or_list(&list)
            ),
        ));
    }
    flexair_core::run::check_output(flag, path, protected)
}

/// `a`, `a or b`, `a, b or c`.
fn or_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Write `text` to `path` whole or not at all ([`flexair_core::run::write_atomic`]).
pub fn write(path: &Path, text: &str) -> Result<(), Error> {
    flexair_core::run::write_atomic(path, text.as_bytes())
}

/// A number for people: at most 10 significant digits, so that rounding noise does not show
/// (`3.5000000000000004` prints as `3.5`, `0.1 + 0.2` as `0.3`); exponent notation below 1e-4
/// and from 1e10; a negative zero prints as `0`.
pub fn num(x: f64) -> String {
    flexair_core::flutter::job::num(x)
}

/// `{:.prec$e}` with a clean zero (`0`, not `-0.0000e0`).
pub fn sci(x: f64, prec: usize) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.prec$e}")
    }
}

#[cfg(test)]
mod tests {
    use super::{num, sci};

    #[test]
    fn numbers_for_people() {
        assert_eq!(num(3.5000000000000004), "3.5");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(230.0), "230");
        assert_eq!(num(1e-12), "1e-12");
        assert_eq!(num(2.5e300), "2.5e300");
        assert_eq!(num(-123.456), "-123.456");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(sci(-0.0, 4), "0");
        assert_eq!(sci(1234.5, 4), "1.2345e3");
    }
}
