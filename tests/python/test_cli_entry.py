"""The `flexair` command of the Python package (issue 17, item 4): the console script
`flexair._cli:main` runs the CLI from the extension module. It must behave as the cargo-built
binary: the same standard output, the same exit status, for successful commands, bad input
and argument errors."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXAIR_BIN", str(ROOT / "target" / "debug" / "flexair"))
SCRIPT = pathlib.Path(sys.executable).parent / "flexair"

CASES = [
    ["check", "aircraft/transport.toml"],
    ["params", "aircraft/transport.toml", "--json"],
    ["trim", "aircraft/transport.toml", "--airspeed", "230", "--altitude", "5000", "--json"],
    ["simulate", "--solver", "help"],
    ["check", "aircraft/does_not_exist.toml"],
    ["trim", "aircraft/transport.toml", "--airspeed", "-5"],
    ["no_such_command"],
    [],
]


def run(cmd):
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


@pytest.mark.parametrize("args", CASES, ids=lambda a: " ".join(a) or "(none)")
def test_console_script_equals_the_binary(args):
    assert SCRIPT.is_file(), f"{SCRIPT}: the package's console script is not installed"
    assert pathlib.Path(BIN).is_file(), f"{BIN}: build the CLI first (cargo build -p flexair-cli)"
    code_b, out_b, err_b = run([BIN, *args])
    code_s, out_s, err_s = run([str(SCRIPT), *args])
    assert (code_s, out_s) == (code_b, out_b)
    # Messages name the program the same way (clap prints the name from argv[0]).
    assert err_s.replace(str(SCRIPT), "flexair") == err_b.replace(BIN, "flexair")


def test_module_entry_point_runs_the_cli():
    code, out, _ = run([sys.executable, "-m", "flexair._cli", "check", "aircraft/transport.toml"])
    assert code == 0 and out.startswith("aircraft/transport.toml: OK")
    from flexair import _cli

    assert _cli.main(["flexair", "no_such_command"]) == 2
