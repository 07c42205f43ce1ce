"""Aircraft.gust and Aircraft.turbulence: the same numbers as `flexair gust --json` and
`flexair turbulence --json` (docs/load-cases.md), and their argument errors."""
import json
import subprocess

import pytest

import flexair

FIXTURE = "tests/fixtures/gust_loads.toml"
CS25 = {"z_mo_m": 12000.0, "mlw_kg": 19000.0, "mtow_kg": 21000.0, "mzfw_kg": 18000.0}


def cli(flexair_bin, root, *args):
    out = subprocess.run(
        [flexair_bin, *args], cwd=root, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def aircraft(root):
    return flexair.Aircraft.from_file(str(root / FIXTURE))


def test_gust_equals_the_cli_json(aircraft, flexair_bin, root):
    py = aircraft.gust(
        gradients=[30.0, 90.0], design="cs25", cs25=CS25, duration=2.0, dt=0.002, threads=1
    )
    j = cli(
        flexair_bin, root, "gust", FIXTURE, "--gradients", "30:90:2", "--design", "cs25",
        "--z-mo-m", "12000", "--mlw-kg", "19000", "--mtow-kg", "21000", "--mzfw-kg", "18000",
        "--duration", "2", "--dt", "0.002", "--json",
    )
    assert py == j
    assert set(py) == {"stations", "nz", "cases"}
    assert [c["sense"] for c in py["cases"]] == ["up", "down", "up", "down"]
    # A CS-25 gust grows with its gradient as (H/107)^(1/6).
    a30, a90 = py["cases"][0]["amplitude_m_s"], py["cases"][2]["amplitude_m_s"]
    assert a90 / a30 == pytest.approx((90.0 / 30.0) ** (1.0 / 6.0), rel=1e-12)


def test_turbulence_equals_the_cli_json(aircraft, flexair_bin, root):
    py = aircraft.turbulence(frequencies=(0.01, 10.0, 300))
    j = cli(flexair_bin, root, "turbulence", FIXTURE, "--frequencies", "0.01:10:300", "--json")
    assert py == j
    q = py["stations"]["wing_root_r"]["mx"]
    assert q["limit_max"] == pytest.approx(q["value_1g"] + py["u_sigma_m_s"] * q["a_bar"])


def test_bad_arguments_raise_input_errors(aircraft):
    with pytest.raises(flexair.InputError, match="amplitude_m_s"):
        aircraft.gust(gradients=[50.0])
    with pytest.raises(flexair.InputError, match="cs25"):
        aircraft.gust(gradients=[50.0], design="cs25")
    with pytest.raises(flexair.FlexairError, match="9 to 107"):
        aircraft.gust(gradients=[5.0], design="cs25", cs25=CS25)
    with pytest.raises(flexair.InputError, match="cs25"):
        aircraft.turbulence(cs25={"z_mo_m": 1.0})
    with pytest.raises(flexair.FlexairError, match="frequencies"):
        aircraft.turbulence(frequencies=(0.0, 10.0, 100))


def test_station_loads_are_outputs_and_loads_of_a_simulation(aircraft):
    op = aircraft.trim()
    gust = {
        "gusts": [
            {"kind": "one_minus_cosine", "start_s": 0.1, "gradient_m": 30.0, "amplitude_m_s": 5.0}
        ]
    }
    res = aircraft.simulate(start=op, duration=1.0, dt=0.002, environment=gust)
    names = res.output_names
    k = names.index("load.wing_root_r.mx")
    j = res.load_names.index("load.wing_root_r.mx")
    assert res.outputs[:, k] == pytest.approx(res.loads[:, j], rel=0, abs=0)
    # The gust moves the wing-root bending away from its 1 g value, and back.
    mx = res.outputs[:, k]
    assert mx[0] == pytest.approx(op.outputs["load.wing_root_r.mx"], rel=1e-9)
    assert abs(mx - mx[0]).max() > 1e3
    pytest.importorskip("pandas")
    df = res.to_pandas()
    assert ("outputs", "load.wing_root_r.mx") in df.columns
    assert ("loads", "load.wing_root_r.mx") in df.columns
