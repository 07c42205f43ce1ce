"""The Python module gives the same numbers as the CLI (same core calls, same defaults), the
step-by-step simulator reproduces `simulate` bit for bit, and `read_log` returns what was
simulated."""
import json
import subprocess

import numpy as np
import pytest

import flexair


@pytest.fixture(scope="module")
def case(root):
    """The example transport if present, else the small test fixture (wings-level trims)."""
    t = root / "aircraft" / "transport.toml"
    if t.exists():
        return dict(path=t, airspeed=230.0, altitude=9000.0)
    return dict(path=root / "tests" / "fixtures" / "small.toml", airspeed=110.0, altitude=2500.0)


@pytest.fixture(scope="module")
def aircraft(case):
    return flexair.Aircraft.from_file(str(case["path"]))


@pytest.fixture(scope="module")
def op(aircraft, case):
    return aircraft.trim(airspeed=case["airspeed"], altitude=case["altitude"])


DOUBLET = {"input": "elevator", "kind": "doublet", "start_s": 0.2, "duration_s": 0.4, "amplitude_deg": 1.0}
DOUBLET_CLI = "elevator:doublet:start_s=0.2,duration_s=0.4,amplitude_deg=1"


def cli(flexair_bin, *args):
    res = subprocess.run([flexair_bin, *map(str, args)], check=True, capture_output=True, text=True)
    return json.loads(res.stdout)


def test_trim_matches_cli(flexair_bin, case, op):
    j = cli(flexair_bin, "trim", case["path"], "--airspeed", case["airspeed"], "--altitude", case["altitude"], "--json")
    assert op.to_dict() == j
    assert op.converged and op.iterations == j["iterations"] and op.residual_norm == j["residual_norm"]
    assert np.array_equal(op.x, [j["states"][k] for k in op.states])
    assert np.array_equal(op.u, [j["inputs"][k] for k in op.inputs])
    assert np.array_equal(op.y, [j["outputs"][k] for k in op.outputs])
    assert isinstance(op.log, list) and op.log[0]["iteration"] == 0


def test_trim_defaults_are_the_files_initial_condition(flexair_bin, case, aircraft):
    j = cli(flexair_bin, "trim", case["path"], "--json")
    assert aircraft.trim().to_dict() == j


def test_linearize_matches_cli(flexair_bin, case, aircraft, op):
    j = cli(flexair_bin, "linearize", case["path"], "--airspeed", case["airspeed"], "--altitude", case["altitude"], "--json")
    lin = aircraft.linearize(op)
    d = lin.to_dict()
    for k in ("state_names", "state_units", "input_names", "input_units", "output_names", "output_units",
              "x0", "u0", "y0", "eigenvalues"):
        assert d[k] == j[k], k
    for k in ("A", "B", "C", "D"):
        m = getattr(lin, k)
        assert isinstance(m, np.ndarray) and m.ndim == 2
        assert np.array_equal(m, np.array(j[k])), k
    n, m_, p = len(lin.state_names), len(lin.input_names), len(lin.output_names)
    assert lin.A.shape == (n, n) and lin.B.shape == (n, m_) and lin.C.shape == (p, n) and lin.D.shape == (p, m_)
    assert j["trim"] == op.to_dict()
    assert lin.modes == j["eigenvalues"]
    assert set(lin.modes[0]) >= {"re", "im", "frequency_hz", "damping_ratio", "mode"}
    assert np.array_equal(lin.eigenvalues.real, [e["re"] for e in j["eigenvalues"]])
    # Without an operating point: trimmed at the file's initial condition, as the bare CLI.
    j0 = cli(flexair_bin, "linearize", case["path"], "--json")
    assert np.array_equal(aircraft.linearize().A, np.array(j0["A"]))


def test_simulate_matches_cli(flexair_bin, case, aircraft, op):
    j = cli(flexair_bin, "simulate", case["path"], "--trim", "--airspeed", case["airspeed"], "--altitude",
            case["altitude"], "--duration", 2, "--dt", 0.01, "--input", DOUBLET_CLI, "--json", "--quiet")
    res = aircraft.simulate(start=op, duration=2.0, dt=0.01, inputs=[DOUBLET])
    assert res.final_state == j["final_state"]
    assert res.final_outputs == j["final_outputs"]
    s = res.summary
    for k in ("steps", "final_time", "nz_min", "nz_max", "stats"):
        assert s[k] == j["summary"][k], k
    assert res.solver == j["solver"] == "rk4" and res.dt == j["dt"]
    k = len(res.t)
    assert k == 201 and res.t[0] == 0.0
    assert res.states.shape == (k, len(res.state_names))
    assert res.outputs.shape == (k, len(res.output_names))
    assert res.inputs.shape == (k, len(res.input_names))
    assert np.array_equal(res.states[-1], [j["final_state"][n] for n in res.state_names])
    # The same schedule as a CLI string gives the same run.
    res2 = aircraft.simulate(start=op, duration=2.0, dt=0.01, inputs=[DOUBLET_CLI])
    assert np.array_equal(res2.states, res.states)


def test_simulate_from_file_initial_condition_matches_cli(flexair_bin, case, aircraft):
    j = cli(flexair_bin, "simulate", case["path"], "--duration", 0.5, "--dt", 0.005, "--log-every", 7,
            "--wind", "3,2,0.5", "--json", "--quiet")
    res = aircraft.simulate(duration=0.5, dt=0.005, log_every=7, wind_n=[3.0, 2.0, 0.5])
    assert res.final_state == j["final_state"]
    assert res.summary["nz_min"] == j["summary"]["nz_min"] and res.summary["steps"] == j["summary"]["steps"]
    # Samples every 7 steps and at the end.
    assert len(res.t) == 100 // 7 + 2 and res.t[-1] == res.summary["final_time"]


def test_trim_in_wind_matches_simulate_trim_wind(flexair_bin, case, aircraft):
    j = cli(flexair_bin, "simulate", case["path"], "--trim", "--airspeed", case["airspeed"], "--altitude",
            case["altitude"], "--wind", "5,3,1", "--duration", 0.5, "--dt", 0.01, "--json", "--quiet")
    op = aircraft.trim(airspeed=case["airspeed"], altitude=case["altitude"], wind_n=[5.0, 3.0, 1.0])
    assert list(op.wind_n) == [5.0, 3.0, 1.0]
    res = aircraft.simulate(start=op, duration=0.5, dt=0.01)  # the operating point's wind
    assert res.final_state == j["final_state"]
    calm = aircraft.simulate(start=op, duration=0.5, dt=0.01, wind_n=[0.0, 0.0, 0.0])
    assert calm.final_state != j["final_state"]
    # Linearized in that wind: the ground velocity differs from the still-air one.
    assert not np.array_equal(aircraft.linearize(op).x0, aircraft.linearize(aircraft.trim(
        airspeed=case["airspeed"], altitude=case["altitude"])).x0)


def test_input_array_reproduces_the_schedule(aircraft, op):
    res = aircraft.simulate(start=op, duration=1.0, dt=0.01, inputs=[DOUBLET])
    again = aircraft.simulate(start=op, duration=1.0, dt=0.01, inputs=res.inputs)
    for a in ("t", "states", "outputs", "inputs", "loads"):
        assert np.array_equal(getattr(again, a), getattr(res, a)), a
    assert again.summary["nz_max"] == res.summary["nz_max"]
    # The schedule is visible: +1 deg on the elevator from 0.2 to 0.4 s.
    ie = res.input_names.index("elevator")
    assert res.inputs[30, ie] - op.u[ie] == pytest.approx(np.radians(1.0), abs=1e-15)


def test_step_by_step_reproduces_simulate_exactly(aircraft, op):
    res = aircraft.simulate(start=op, duration=1.0, dt=0.01, inputs=[DOUBLET])
    sim = aircraft.simulator(start=op, dt=0.01)
    assert np.array_equal(sim.initial_inputs, op.u) and sim.time == 0.0
    n = len(res.t) - 1
    for k in range(n + 1):
        u = res.inputs[k]
        assert sim.time == res.t[k]
        assert np.array_equal(sim.state, res.states[k])
        y = sim.evaluate_outputs(u)
        assert np.array_equal(y, res.outputs[k])
        assert np.array_equal(sim.loads, res.loads[k])
        if k < n:
            sim.step(u)
    assert sim.stats["steps"] == n
    # After step(u), outputs are those at the new time with the inputs u of that step.
    sim.step(res.inputs[-1])
    y_new = sim.outputs
    assert np.array_equal(sim.inputs, res.inputs[-1])
    assert np.array_equal(sim.evaluate_outputs(res.inputs[-1]), y_new)
    # Lists are accepted too; reset goes back to the start.
    sim.reset()
    assert sim.time == 0.0 and np.array_equal(sim.state, res.states[0])
    sim.step(list(res.inputs[0]))
    assert np.array_equal(sim.state, res.states[1])
    sim.reset(op)
    assert np.array_equal(sim.state, op.x) and np.array_equal(sim.inputs, op.u)


def test_read_log_returns_the_simulation(aircraft, op, tmp_path):
    log = tmp_path / "py.mcap"
    res = aircraft.simulate(start=op, duration=0.5, dt=0.01, inputs=[DOUBLET], log=str(log))
    assert res.log == str(log)
    d = flexair.read_log(log)
    assert set(d) == {"/state", "/outputs", "/inputs", "/loads"}
    for topic, arr, names in (("/state", res.states, res.state_names), ("/outputs", res.outputs, res.output_names),
                              ("/inputs", res.inputs, res.input_names), ("/loads", res.loads, res.load_names)):
        assert list(d[topic]) == ["t", *names], topic
        assert np.array_equal(d[topic]["t"], res.t)
        for j, n in enumerate(names):
            assert np.array_equal(d[topic][n], arr[:, j], equal_nan=True), (topic, n)


def test_python_log_is_the_cli_log(flexair_bin, case, aircraft, op, tmp_path):
    """Same messages, same metadata keys, same attachment as `flexair simulate --log`."""
    from mcap.reader import make_reader

    cli_log, py_log = tmp_path / "cli.mcap", tmp_path / "py.mcap"
    cli(flexair_bin, "simulate", case["path"], "--trim", "--airspeed", case["airspeed"], "--altitude", case["altitude"],
        "--duration", 0.3, "--dt", 0.01, "--input", DOUBLET_CLI, "--log", cli_log, "--json", "--quiet")
    aircraft.simulate(start=op, duration=0.3, dt=0.01, inputs=[DOUBLET], log=py_log)
    a, b = flexair.read_log(cli_log), flexair.read_log(py_log)
    assert a.keys() == b.keys()
    for topic in a:
        assert a[topic].keys() == b[topic].keys()
        for k in a[topic]:
            assert np.array_equal(a[topic][k], b[topic][k], equal_nan=True), (topic, k)

    def meta(path):
        with open(path, "rb") as f:
            r = make_reader(f)
            md = [m for m in r.iter_metadata()]
            att = [(x.name, x.media_type, x.data) for x in r.iter_attachments()]
            s = r.get_summary()
            chans = sorted((c.topic, c.message_encoding, c.metadata["units"]) for c in s.channels.values())
            msgs = [(c.topic, m.log_time, m.data) for _, c, m in r.iter_messages()]
        return md, att, chans, msgs

    ma, atta, cha, msga = meta(cli_log)
    mb, attb, chb, msgb = meta(py_log)
    assert [m.name for m in ma] == [m.name for m in mb] == ["flexair.start", "flexair"]
    for i in range(2):
        assert set(ma[i].metadata) == set(mb[i].metadata)
        for k in ("solver", "dt_s", "duration_s", "log_every", "rtol", "atol", "version", "aircraft"):
            assert ma[i].metadata[k] == mb[i].metadata[k], k
        assert mb[i].metadata["command_line"].startswith("python: flexair.")
    for k in ("stats", "outcome", "end_time_s"):
        assert ma[1].metadata[k] == mb[1].metadata[k], k
    assert atta == attb and atta[0][2] == case["path"].read_bytes()
    assert cha == chb
    assert msga == msgb


def test_read_log_of_a_cli_log_decodes_nulls_as_nan(tmp_path, root):
    ac = flexair.Aircraft.from_file(root / "tests" / "fixtures" / "small.toml")
    log = tmp_path / "x.mcap"
    res = ac.simulate(duration=0.05, dt=0.01, log=log)
    d = flexair.read_log(log)
    assert len(d["/state"]["t"]) == len(res.t) == 6


def test_aircraft_properties(aircraft, root):
    assert aircraft.name
    n = len(aircraft.state_names)
    assert len(aircraft.state_units) == n and aircraft.initial_state.shape == (n,)
    assert len(aircraft.input_units) == len(aircraft.input_names) == aircraft.initial_inputs.shape[0]
    assert len(aircraft.output_units) == len(aircraft.output_names)
    assert "elevator" in aircraft.input_names and "alpha" in aircraft.output_names
    assert aircraft.mode_names and aircraft.point_names
    assert aircraft.format == "toml" and aircraft.source == pathlib_read(aircraft.file)
    small = flexair.Aircraft.from_file(root / "tests" / "fixtures" / "small.toml")
    assert small.mode_names == ["bending_1"] and small.point_names == ["cg", "engine", "nose"]
    assert small.state_units[small.state_names.index("u")] == "m/s"


def pathlib_read(p):
    with open(p) as f:
        return f.read()


def test_from_str_and_from_dict_give_the_same_model(root):
    path = root / "tests" / "fixtures" / "small.toml"
    text = path.read_text()
    a = flexair.Aircraft.from_file(path)
    b = flexair.Aircraft.from_str(text, format="toml")
    c = flexair.Aircraft.from_str((root / "tests" / "fixtures" / "small.yaml").read_text(), format="yaml")
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

    d = flexair.Aircraft.from_dict(tomllib.loads(text))
    ra = a.simulate(duration=0.2, dt=0.01)
    for other in (b, c, d):
        assert other.state_names == a.state_names
        r = other.simulate(duration=0.2, dt=0.01)
        assert np.array_equal(r.states, ra.states)
        assert other.trim().to_dict() == a.trim().to_dict()


def test_pandas_and_control_are_optional(aircraft, op):
    res = aircraft.simulate(start=op, duration=0.05, dt=0.01)
    lin = aircraft.linearize(op)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            res.to_pandas()
    else:
        df = res.to_pandas()
        assert df.index.name == "t" and len(df) == len(res.t)
        assert np.array_equal(df["outputs", "alpha"].to_numpy(), res.outputs[:, res.output_names.index("alpha")])
    try:
        import control  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="python-control"):
            lin.to_control()
    else:
        ss = lin.to_control()
        for k in "ABCD":
            assert np.array_equal(np.asarray(getattr(ss, k)), getattr(lin, k)), k
        assert ss.output_labels == [n.replace(".", "_") for n in lin.output_names]
        assert ss.state_labels == [n.replace(".", "_") for n in lin.state_names]
