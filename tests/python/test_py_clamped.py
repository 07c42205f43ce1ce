"""Clamped (structure-only) models and full generalized matrices from Python (issue 15 items 1
and 2): `Aircraft.from_file` and `Aircraft.from_dict` read `kind = "clamped"` like the CLI; a
clamped model simulates with its rigid body held; trim is refused; bad matrices are
`ConfigError`s with the field path."""

import math

import pytest

import flexair

tomllib = pytest.importorskip("tomllib")


@pytest.fixture(scope="module")
def clamped_dict(root):
    with open(root / "tests" / "fixtures" / "typical_section_clamped.toml", "rb") as f:
        return tomllib.load(f)


def test_a_clamped_file_and_dict_load(root, clamped_dict):
    ac = flexair.Aircraft.from_file(root / "tests" / "fixtures" / "typical_section_clamped.toml")
    assert ac.mode_names == ["plunge", "pitch"]
    d = flexair.Aircraft.from_dict(clamped_dict)
    assert d.state_names == ac.state_names


def test_a_clamped_model_simulates_with_the_rigid_body_held(clamped_dict):
    d = dict(clamped_dict)
    d["initial"] = {"altitude_m": 0.0, "airspeed_m_s": 100.0, "eta": {"pitch": 0.01}}
    ac = flexair.Aircraft.from_dict(d)
    res = ac.simulate(duration=0.2, dt=0.001)
    names = ac.state_names
    x = res.states
    for s in ["x_n", "z_n", "u", "w", "q"]:
        col = x[s] if isinstance(x, dict) else x[:, names.index(s)]
        assert all(v == col[0] for v in col)
    with pytest.raises(flexair.FlexairError, match="clamped"):
        ac.trim(airspeed=100.0, altitude=0.0)


def test_bad_full_matrices_are_config_errors(clamped_dict):
    d = dict(clamped_dict)
    d["modes"] = [
        {k: v for k, v in m.items() if k not in ("frequency_hz", "damping_ratio", "generalized_mass_kg")}
        for m in clamped_dict["modes"]
    ]
    d["structure"] = {
        "generalized_mass_kg": [[1.0, 0.0], [0.0, 1.0]],
        "generalized_stiffness_n_per_m": [[10.0, 1.0], [2.0, 10.0]],
    }
    with pytest.raises(flexair.ConfigError, match=r"generalized_stiffness_n_per_m\[0\]\[1\]"):
        flexair.Aircraft.from_dict(d)
    d["structure"]["generalized_stiffness_n_per_m"] = [[10.0, 1.0], [1.0, 10.0]]
    ac = flexair.Aircraft.from_dict(d)
    assert math.isfinite(len(ac.state_names))
