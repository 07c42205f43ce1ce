"""Named parameters from Python (issue 12): `Aircraft.params()` equals `flexair params --json`,
`with_params` changes the aircraft like `--set`, with the file's rules and nearest-path hints,
and a log of a changed aircraft records the changes."""

import json
import math
import subprocess

import pytest

import flexair


@pytest.fixture(scope="module")
def transport(root):
    return flexair.Aircraft.from_file(root / "aircraft" / "transport.toml")


def test_params_equal_the_cli_json(transport, flexair_bin, root):
    out = subprocess.run(
        [flexair_bin, "params", str(root / "aircraft" / "transport.toml"), "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    py = transport.params()
    assert py == cli
    assert all(set(p) == {"path", "value", "unit"} and p["unit"] for p in py)
    paths = {p["path"]: p for p in py}
    assert paths["mass.mass_kg"]["unit"] == "kg"


def test_with_params_changes_the_trim_like_set(transport, flexair_bin, root):
    m0 = next(p["value"] for p in transport.params() if p["path"] == "mass.mass_kg")
    heavy = transport.with_params({"mass.mass_kg": 1.1 * m0})
    assert heavy.changed_params == [("mass.mass_kg", 1.1 * m0)]
    assert transport.changed_params == []
    op0, op1 = transport.trim(airspeed=230.0, altitude=9000.0), heavy.trim(airspeed=230.0, altitude=9000.0)
    # Heavier at the same speed and altitude: more lift, so a larger angle of attack.
    assert op1.outputs["alpha"] > op0.outputs["alpha"]
    cli = subprocess.run(
        [flexair_bin, "trim", str(root / "aircraft" / "transport.toml"), "--airspeed", "230",
         "--altitude", "9000", "--set", f"mass.mass_kg={1.1 * m0!r}", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    assert json.loads(cli)["outputs"]["alpha"] == op1.outputs["alpha"]


def test_bad_parameters_are_clear_errors(transport):
    with pytest.raises(flexair.InputError, match="mass.mass_kg") as e:
        transport.with_params({"mass.mas_kg": 1.0})
    assert "nearest" in str(e.value) or "did you mean" in str(e.value)
    with pytest.raises(flexair.ConfigError, match=r"transport.toml:\d+:\d+: mass.mass_kg: expected a positive value") as e:
        transport.with_params({"mass.mass_kg": -5.0})
    assert "mass.mass_kg=-5" in str(e.value)
    with pytest.raises(flexair.FlexairError):
        transport.with_params({"mass.mass_kg": math.nan})
    with pytest.raises(flexair.InputError, match="expected a number"):
        transport.with_params({"mass.mass_kg": "heavy"})


def test_a_log_records_the_changed_parameters(transport, tmp_path):
    mcap = pytest.importorskip("mcap.reader")
    light = transport.with_params({"mass.mass_kg": 1.5e5})
    log = tmp_path / "light.mcap"
    light.simulate(duration=0.01, dt=0.001, log=log)
    with open(log, "rb") as f:
        meta = {m.name: m.metadata for m in mcap.make_reader(f).iter_metadata()}
    assert meta["flexair"]["parameters"] == "mass.mass_kg=150000"
