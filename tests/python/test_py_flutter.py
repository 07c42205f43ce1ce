"""`Aircraft.flutter` and `Aircraft.fit_aero` give what `flexair flutter --json` and
`flexair fit-aero --json` print (the same core job), the sweep arrays are the report's numbers,
and `to_pandas()` carries the units."""
import json
import subprocess

import numpy as np
import pytest

import flexair


def cli_json(flexair_bin, *args):
    res = subprocess.run([flexair_bin, *map(str, args)], check=True, capture_output=True, text=True)
    return json.loads(res.stdout), res.stdout


@pytest.fixture(scope="module")
def typical(root):
    return root / "tests" / "fixtures" / "typical_section.toml"


@pytest.fixture(scope="module")
def transport(root):
    return root / "aircraft" / "transport.toml"


def without_timing(j):
    """The report without wall-clock numbers (none today; kept for the comparison's sake)."""
    return j


def test_typical_section_flutter_equals_the_cli(flexair_bin, typical):
    j, text = cli_json(flexair_bin, "flutter", typical, "--altitude", 0, "--speeds", "100:200:5", "--clamped", "--json")
    ac = flexair.Aircraft.from_file(str(typical))
    r = ac.flutter(altitude=0.0, speeds="100:200:5", clamped=True)
    assert isinstance(r, flexair.FlutterResult)
    assert r.to_dict() == j
    # The very text the CLI prints (the same serializer on the same report).
    assert r.to_json() == text.rstrip("\n")
    assert r.flutter_speed == j["flutter_speed"] and r.flutter_speed is not None
    assert r.flutter_frequency_hz == j["flutter_frequency_hz"]
    assert r.onsets == j["instabilities"] and r.message == j["message"]
    assert r.clamped is True and r.method == "ss" and r.loop == "open"
    # The sweep arrays are the report's numbers, point by point and mode by mode.
    k = len(j["sweep"])
    names = [m["mode"] for m in j["sweep"][0]["modes"]]
    assert len(r) == k and r.mode_names == names
    assert np.array_equal(r.airspeed_m_s, [p["airspeed_m_s"] for p in j["sweep"]])
    assert np.array_equal(r.airspeed_m_s, 100.0 + 5.0 * np.arange(21))
    assert np.array_equal(r.mach, [p["mach"] for p in j["sweep"]])
    assert np.array_equal(r.qbar_pa, [p["qbar_pa"] for p in j["sweep"]])
    assert r.gain is None
    for key, arr in (("frequency_hz", r.frequency_hz), ("damping_ratio", r.damping_ratio)):
        assert arr.shape == (k, len(names))
        assert np.array_equal(arr, [[m[key] for m in p["modes"]] for p in j["sweep"]], equal_nan=True), key
    ev = r.eigenvalues
    assert ev.dtype == np.complex128
    assert np.array_equal(ev.real, [[m["re"] for m in p["modes"]] for p in j["sweep"]])
    assert np.array_equal(ev.imag, [[m["im"] for m in p["modes"]] for p in j["sweep"]])
    # The arrays' meaning (docs/flutter.md): f = |Im lambda| / 2 pi, zeta = -Re lambda / |lambda|.
    osc = ev.imag != 0
    assert np.allclose(r.frequency_hz[osc], np.abs(ev.imag[osc]) / (2 * np.pi), rtol=1e-12)
    assert np.allclose(r.damping_ratio[osc], -ev.real[osc] / np.abs(ev[osc]), rtol=1e-12)


def test_the_same_flutter_with_a_list_of_speeds(typical):
    ac = flexair.Aircraft.from_file(str(typical))
    a = ac.flutter(altitude=0.0, speeds="100:200:5", clamped=True)
    b = ac.flutter(altitude=0.0, speeds=[100.0 + 5.0 * i for i in range(21)], clamped=True)
    assert a == b


def test_method_both_and_pk_equal_the_cli(flexair_bin, typical, tmp_path):
    j, _ = cli_json(flexair_bin, "flutter", typical, "--altitude", 0, "--speeds", "100:200:10", "--method", "both", "--json")
    ac = flexair.Aircraft.from_file(str(typical))
    vg = tmp_path / "vg.svg"
    r = ac.flutter(altitude=0.0, speeds="100:200:10", method="both", plot=vg)
    assert r.to_dict() == j
    assert r.pk is not None and r.pk.to_dict() == j["pk"] and r.pk.method == "pk"
    assert vg.read_text().startswith("<svg") or "<svg" in vg.read_text()[:200]


def test_transport_flutter_equals_the_cli(flexair_bin, transport):
    args = ("--altitude", 3000, "--speeds", "150:250:50")
    j, _ = cli_json(flexair_bin, "flutter", transport, *args, "--json")
    ac = flexair.Aircraft.from_file(str(transport))
    r = ac.flutter(altitude=3000.0, speeds="150:250:50")
    assert r.to_dict() == j
    assert np.array_equal(r.airspeed_m_s, [150.0, 200.0, 250.0])
    assert r.clamped is False


def test_flutter_with_parameters_equals_the_cli_with_set(flexair_bin, typical):
    j, _ = cli_json(flexair_bin, "flutter", typical, "--altitude", 0, "--speeds", "120:180:20", "--clamped",
                    "--set", "modes.pitch.frequency_hz=9.5", "--json")
    ac = flexair.Aircraft.from_file(str(typical)).with_params({"modes.pitch.frequency_hz": 9.5})
    assert ac.flutter(altitude=0.0, speeds="120:180:20", clamped=True).to_dict() == j


def test_flutter_arguments_are_checked(typical):
    ac = flexair.Aircraft.from_file(str(typical))
    with pytest.raises(flexair.InputError, match="speeds or mach"):
        ac.flutter(altitude=0.0)
    with pytest.raises(flexair.InputError, match="speeds or mach"):
        ac.flutter(altitude=0.0, speeds=100.0, mach=0.3)
    with pytest.raises(flexair.InputError, match="STEP must be positive"):
        ac.flutter(altitude=0.0, speeds="100:200:0")
    with pytest.raises(flexair.InputError, match="method"):
        ac.flutter(altitude=0.0, speeds=100.0, method="xx")
    with pytest.raises(flexair.InputError, match="eigensolver"):
        ac.flutter(altitude=0.0, speeds=100.0, eigensolver="magic")
    with pytest.raises(flexair.InputError, match="law"):
        ac.flutter(altitude=0.0, speeds=100.0, gain_sweep="0:1:0.5")
    with pytest.raises(flexair.InputError, match=".svg"):
        ac.flutter(altitude=0.0, speeds=100.0, plot="vg.png")


def test_flutter_to_pandas_carries_units(typical):
    pd = pytest.importorskip("pandas")
    r = flexair.Aircraft.from_file(str(typical)).flutter(altitude=0.0, speeds="100:200:50", clamped=True)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    n = len(r.mode_names)
    assert len(df) == len(r) * n
    assert list(df.columns) == ["point", "airspeed_m_s", "mach", "qbar_pa", "mode", "frequency_hz",
                                "damping_ratio", "re", "im"]
    assert df.attrs["units"] == {"point": "-", "airspeed_m_s": "m/s", "mach": "-", "qbar_pa": "Pa", "mode": "",
                                 "frequency_hz": "Hz", "damping_ratio": "-", "re": "1/s", "im": "rad/s"}
    # The rows are the arrays, point-major.
    assert np.array_equal(df["frequency_hz"].to_numpy(), r.frequency_hz.reshape(-1), equal_nan=True)
    assert np.array_equal(df["airspeed_m_s"].to_numpy(), np.repeat(r.airspeed_m_s, n))
    assert list(df["mode"][:n]) == r.mode_names
    # A column taken out keeps the units (pandas copies attrs).
    assert df["qbar_pa"].attrs["units"]["qbar_pa"] == "Pa"


def test_fit_aero_equals_the_cli(flexair_bin, typical, tmp_path):
    out_cli = tmp_path / "cli_fitted.toml"
    j, _ = cli_json(flexair_bin, "fit-aero", typical, "--out", out_cli, "--lags", 4, "--json")
    ac = flexair.Aircraft.from_file(str(typical))
    out = tmp_path / "py_fitted.toml"
    r = ac.fit_aero(lags=4, out=out)
    # `fit-aero --json` reports the nodes under "nodes" (with the lag choice and the in-place
    # edit beside them).
    assert r["reports"] == j["nodes"]
    assert r["out"] == str(out) and out.read_text() == r["text"]
    fitted = r["aircraft"]
    assert isinstance(fitted, flexair.Aircraft)
    assert fitted == flexair.Aircraft.from_file(str(out))
    assert len(r["models"]) == len(j["nodes"]) and all(m for m in r["models"])
    # The same fitted models as the CLI's file (which the CLI edits in place, keeping the
    # input's text): identical state-space flutter results.
    kw = dict(altitude=0.0, speeds="100:200:50", clamped=True)
    cli_fitted = flexair.Aircraft.from_file(str(out_cli))
    a, b = fitted.flutter(**kw).to_dict(), cli_fitted.flutter(**kw).to_dict()
    a.pop("file"), b.pop("file")
    assert a == b
    # Without `out` nothing is written; the aircraft's own file is protected.
    assert ac.fit_aero(lags=4)["reports"] == j["nodes"]
    with pytest.raises(flexair.InputError):
        ac.fit_aero(out=tmp_path / "x.txt")
    with pytest.raises((flexair.InputError, flexair.FileError)):
        ac.fit_aero(out=typical)
    with pytest.raises(flexair.InputError, match="gaf"):
        flexair.Aircraft.from_file(str(typical).replace("typical_section", "small")).fit_aero()


def test_worst_case_equals_the_cli(flexair_bin, typical):
    ranges = ["mode:pitch:frequency_hz=9.5:10.5", "mode:plunge:damping_ratio=0:0.02"]
    j, _ = cli_json(flexair_bin, "flutter", typical, "--altitude", 0, "--speeds", "100:200:20", "--clamped",
                    "--worst-case", *ranges, "--json")
    r = flexair.Aircraft.from_file(str(typical)).flutter(altitude=0.0, speeds="100:200:20", clamped=True,
                                                         worst_case=ranges)
    assert r.to_dict() == j
    assert r.worst_case == j["worst_case"] and r.worst_case["parameters"]


def test_gain_sweep_equals_the_cli(flexair_bin, transport, tmp_path):
    """The closed-loop transport of docs/flutter.md (a cockpit pitch-rate law)."""
    q = tmp_path / "transport_q.toml"
    q.write_text(transport.read_text() + '\n[[control_laws]]\nname = "q_damper"\noutput = "cockpit_gyro.q"\n'
                 'command = "elevator"\ngain = 0.9\n')
    j, _ = cli_json(flexair_bin, "flutter", q, "--altitude", 10000, "--speeds", 240, "--gain-sweep", "0:1:0.5",
                    "--law", "q_damper", "--json")
    r = flexair.Aircraft.from_file(str(q)).flutter(altitude=10000.0, speeds=240.0, gain_sweep="0:1:0.5",
                                                   law="q_damper")
    assert r.to_dict() == j
    assert r.loop == "closed" and np.array_equal(r.gain, [0.0, 0.5, 1.0])
    assert np.array_equal(r.airspeed_m_s, [240.0, 240.0, 240.0])
    assert "gain" in r.to_pandas().columns if _has_pandas() else True


def _has_pandas():
    try:
        import pandas  # noqa: F401
        return True
    except ImportError:
        return False


def test_verify_equals_the_cli_and_writes_readable_logs(flexair_bin, typical, tmp_path):
    j, _ = cli_json(flexair_bin, "flutter", typical, "--altitude", 0, "--speeds", "100:200:10", "--clamped",
                    "--verify", "--verify-prefix", tmp_path / "cli", "--verify-dt", 0.002, "--json")
    r = flexair.Aircraft.from_file(str(typical)).flutter(
        altitude=0.0, speeds="100:200:10", clamped=True, verify=True, verify_prefix=str(tmp_path / "py"),
        verify_dt=0.002)
    assert r.to_dict() == j and len(r.verify) == 2
    assert r.logs == [str(tmp_path / "py-below.mcap"), str(tmp_path / "py-above.mcap")]
    a, b = flexair.read_log(tmp_path / "cli-below.mcap"), flexair.read_log(r.logs[0])
    assert a.keys() == b.keys()
    for topic in a:
        for k in a[topic]:
            assert np.array_equal(a[topic][k], b[topic][k], equal_nan=True), (topic, k)
    with pytest.raises(flexair.InputError, match="verify_dt"):
        flexair.Aircraft.from_file(str(typical)).flutter(altitude=0.0, speeds=150.0, verify=True, verify_dt=1e-9)
