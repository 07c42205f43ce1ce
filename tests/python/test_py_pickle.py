"""Every flexair object pickles and unpickles to an equal object: `Aircraft` as its validated
spec with its parameters (it unpickles in a process where the file no longer exists), the
results as their own state. The pickle names real module paths (`flexair.Aircraft`), and bytes
of an unknown format version are refused with a clear message."""
import pickle
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import flexair


@pytest.fixture(scope="module")
def small(root):
    return flexair.Aircraft.from_file(str(root / "tests" / "fixtures" / "small.toml"))


@pytest.fixture(scope="module")
def op(small):
    return small.trim(airspeed=110.0, altitude=2500.0)


def roundtrip(obj):
    for protocol in (2, pickle.DEFAULT_PROTOCOL, pickle.HIGHEST_PROTOCOL):
        back = pickle.loads(pickle.dumps(obj, protocol=protocol))
        assert type(back) is type(obj)
        assert back == obj and not (back != obj)
        if not isinstance(obj, flexair.SimResult):  # arrays inside: unhashable, as numpy's
            assert hash(back) == hash(obj)
    return back


def test_classes_have_real_module_paths():
    for cls in (flexair.Aircraft, flexair.OperatingPoint, flexair.LinearModel, flexair.SimResult,
                flexair.FlutterResult):
        assert cls.__module__ == "flexair", cls
        assert getattr(flexair, cls.__name__) is cls
        assert pickle.loads(pickle.dumps(cls)) is cls


def test_aircraft_roundtrip(small, root):
    back = roundtrip(small)
    assert back.source == small.source and back.file == small.file and back.name == small.name
    assert back.state_names == small.state_names and back.output_units == small.output_units
    # The rebuilt model computes the same numbers.
    assert back.trim(airspeed=110.0, altitude=2500.0) == small.trim(airspeed=110.0, altitude=2500.0)
    for p in ("transport.toml", "transport.yaml"):
        path = root / "aircraft" / p
        if path.exists():
            a = flexair.Aircraft.from_file(str(path))
            assert roundtrip(a).params() == a.params()
    ts = flexair.Aircraft.from_file(str(root / "tests" / "fixtures" / "typical_section.toml"))
    assert roundtrip(ts).flutter(altitude=0.0, speeds="120:160:20", clamped=True) == \
        ts.flutter(altitude=0.0, speeds="120:160:20", clamped=True)


def test_aircraft_from_str_and_dict_roundtrip(root):
    text = (root / "tests" / "fixtures" / "small.toml").read_text()
    a = roundtrip(flexair.Aircraft.from_str(text, "toml", name="mine.toml"))
    assert a.file == "mine.toml" and a.format == "toml"
    tomllib = pytest.importorskip("tomllib")
    d = roundtrip(flexair.Aircraft.from_dict(tomllib.loads(text)))
    assert d.state_names == a.state_names


def test_aircraft_with_params_roundtrip(small):
    mass = next(p["value"] for p in small.params() if p["path"] == "mass.mass_kg")
    changed = small.with_params({"mass.mass_kg": 1.05 * mass})
    assert changed != small
    back = roundtrip(changed)
    assert back.changed_params == changed.changed_params and back.changed_params
    assert back.params() == changed.params()
    assert back.trim(airspeed=110.0, altitude=2500.0) == changed.trim(airspeed=110.0, altitude=2500.0)


def test_aircraft_unpickles_where_the_file_no_longer_exists(root, tmp_path):
    path = tmp_path / "gone.toml"
    shutil.copy(root / "tests" / "fixtures" / "small.toml", path)
    a = flexair.Aircraft.from_file(str(path)).with_params({"mass.mass_kg": 1234.5})
    op = a.trim(airspeed=110.0, altitude=2500.0)
    blob = tmp_path / "a.pkl"
    blob.write_bytes(pickle.dumps((a, op.x.tolist())))
    path.unlink()
    script = textwrap.dedent(f"""
        import pickle, sys, numpy as np
        a, x = pickle.loads(open({str(blob)!r}, "rb").read())
        assert a.changed_params == [("mass.mass_kg", 1234.5)], a.changed_params
        op = a.trim(airspeed=110.0, altitude=2500.0)
        assert np.array_equal(op.x, x), "different trim"
        print("ok", a.name)
    """)
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("ok")


def test_operating_point_roundtrip(small, op):
    back = roundtrip(op)
    assert np.array_equal(back.x, op.x) and np.array_equal(back.u, op.u) and np.array_equal(back.y, op.y)
    assert back.to_dict() == op.to_dict() and back.environment == op.environment
    assert np.array_equal(back.wind_n, op.wind_n)
    # An unpickled point starts a run like the original.
    a = small.simulate(start=op, duration=0.2, dt=0.01)
    b = small.simulate(start=back, duration=0.2, dt=0.01)
    assert np.array_equal(a.states, b.states)
    # In a wind and an environment.
    opw = small.trim(airspeed=110.0, altitude=2500.0, wind_n=[5.0, -2.0, 0.0])
    assert roundtrip(opw).wind_n.tolist() == [5.0, -2.0, 0.0]
    assert opw != op


def test_linear_model_roundtrip(small, op):
    lin = small.linearize(op)
    back = roundtrip(lin)
    for k in ("A", "B", "C", "D", "B_w", "D_w", "x0", "u0", "y0", "disturbance_x_m", "disturbance_delay_s"):
        assert np.array_equal(getattr(back, k), getattr(lin, k)), k
    assert back.to_dict() == lin.to_dict() and back.modes == lin.modes
    assert back.disturbance_names == lin.disturbance_names and back.state_units == lin.state_units


def test_sim_result_roundtrip(small, op):
    res = small.simulate(start=op, duration=0.3, dt=0.01, inputs=[
        {"input": "elevator", "kind": "doublet", "start_s": 0.05, "duration_s": 0.1, "amplitude_deg": 1.0}])
    back = roundtrip(res)
    for k in ("t", "states", "outputs", "inputs", "loads"):
        assert np.array_equal(getattr(back, k), getattr(res, k), equal_nan=True), k
    assert back.summary == res.summary and back.final_state == res.final_state
    assert back.output_names == res.output_names and back.load_units == res.load_units
    assert (back.solver, back.dt, back.log) == (res.solver, res.dt, res.log)
    other = small.simulate(start=op, duration=0.3, dt=0.01)
    assert other != res


def test_results_of_gust_and_turbulence_pickle(root):
    """Gust and turbulence results are plain dicts of numbers and lists."""
    ac = flexair.Aircraft.from_file(str(root / "tests" / "fixtures" / "gust_loads.toml"))
    t = ac.turbulence(frequencies=(0.1, 5.0, 20), u_sigma_m_s=10.0)
    assert pickle.loads(pickle.dumps(t)) == t


def test_flutter_result_roundtrip(root):
    ts = flexair.Aircraft.from_file(str(root / "tests" / "fixtures" / "typical_section.toml"))
    r = ts.flutter(altitude=0.0, speeds="100:200:20", method="both")
    back = roundtrip(r)
    assert back.to_json() == r.to_json()
    assert np.array_equal(back.damping_ratio, r.damping_ratio, equal_nan=True)
    assert back.pk == r.pk


def test_unknown_pickle_version_is_refused(small, op):
    for obj in (small, op):
        fn, (cls, data) = obj.__reduce__()
        assert fn is flexair._unpickle and data[0] == 1
        with pytest.raises(flexair.FlexairError, match=r"pickle format version 99.*reads version 1"):
            fn(cls, bytes([99]) + data[1:])
        with pytest.raises(flexair.FlexairError, match="damaged"):
            fn(cls, data[:1] + b"\xff\x00")
        with pytest.raises(flexair.FlexairError, match="no data"):
            fn(cls, b"")


def test_objects_pickle_through_a_process_pool(small, op):
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as ex:
        back_op = ex.submit(_trim_in_worker, small).result()
    assert back_op == op


def _trim_in_worker(aircraft):
    return aircraft.trim(airspeed=110.0, altitude=2500.0)
