"""The worked examples (examples/*.py) run in quick mode, each in its own interpreter.

Each example checks its own physics (it exits non-zero when a check fails: see the `check(...)`
calls in the scripts); here every example must exit 0 and write its figures (non-empty PNG
files) to the output folder given with --out.
"""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

FIGURES = {
    "trimmed_doublet.py": ["trimmed_doublet.png"],
    "flutter_check.py": ["flutter_typical_section.png", "flutter_transport.png"],
    "study_dask.py": ["study_trim_map.png", "study_trims.jsonl"],
    "pitch_damper.py": ["pitch_damper_root_locus.png", "pitch_damper_doublet.png"],
}
NEEDS = {
    "trimmed_doublet.py": ["matplotlib"],
    "flutter_check.py": ["matplotlib"],
    "study_dask.py": ["matplotlib", "pandas", "distributed"],
    "pitch_damper.py": ["matplotlib", "control"],
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("[!_]*.py")) == sorted(FIGURES)


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_example_runs_in_quick_mode(name, tmp_path):
    for mod in NEEDS[name]:
        pytest.importorskip(mod)
    env = dict(os.environ, FLEXAIR_EXAMPLES_QUICK="1", MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    out = tmp_path / "out"
    # run from another folder: the examples must not depend on the working directory
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--out", str(out)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )
    assert p.returncode == 0, f"{name} failed\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    assert "check failed" not in p.stdout + p.stderr
    for f in FIGURES[name]:
        path = out / f
        assert path.is_file() and path.stat().st_size > 0, f"{name} did not write {f}"
        if f.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_quick_switch_on_the_command_line(tmp_path):
    pytest.importorskip("matplotlib")
    env = {k: v for k, v in os.environ.items() if k != "FLEXAIR_EXAMPLES_QUICK"}
    env["MPLBACKEND"] = "Agg"
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / "trimmed_doublet.py"), "--quick", "--out", str(tmp_path)],
        env=env, capture_output=True, text=True, timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "trimmed_doublet.png").is_file()
