"""flexair.study.run: the same study gives the same table inline, on threads and on a Dask
process cluster; failing cases are recorded; resume reruns only what is missing; Parquet and
JSON Lines round trips.

The cross-executor study is 40 trims of aircraft/transport_rigid.toml (8 airspeeds x 5
altitudes), not the issue's 200, to keep the debug-build test run short. The expected values of
each row are the direct `Aircraft.trim` calls (the study must not change any number)."""

import concurrent.futures
import math
import threading

import pytest

import flexair
from flexair import study

pd = pytest.importorskip("pandas")


class InlineExecutor(concurrent.futures.Executor):
    """Runs every task in the submitting thread, at submit (the sequential reference)."""

    def submit(self, fn, /, *args, **kwargs):
        f = concurrent.futures.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001
            f.set_exception(e)
        return f


@pytest.fixture(scope="module")
def ac(root):
    return flexair.Aircraft.from_file(root / "aircraft" / "transport_rigid.toml")


def grid():
    return [
        {"airspeed": v, "altitude": h}
        for v in (150.0, 170.0, 190.0, 210.0, 230.0, 250.0, 270.0, 290.0)
        for h in (0.0, 3000.0, 6000.0, 9000.0, 11000.0)
    ]


@pytest.fixture(scope="module")
def inline_table(ac):
    return study.run(ac, grid(), "trim", executor=InlineExecutor())


def test_trim_rows_equal_direct_trims(ac, inline_table):
    df = inline_table
    assert list(df["case_id"]) == list(range(40))
    assert list(df.columns[:3]) == ["case_id", "airspeed", "altitude"]
    assert list(df.columns[-2:]) == ["error_type", "error"]
    ok = 0
    for c, row in zip(grid(), df.to_dict("records")):
        assert row["airspeed"] == c["airspeed"] and row["altitude"] == c["altitude"]
        try:
            op = ac.trim(**c)
        except flexair.TrimError as e:  # a slow, high case beyond the stall: recorded
            assert row["error_type"] == "TrimError" and row["error"] == str(e)
            assert row["converged"] is False and row["iterations"] == e.iterations
            continue
        ok += 1
        assert row["error_type"] is None and row["error"] is None
        assert row["converged"] is True
        assert row["iterations"] == op.iterations
        assert row["residual_norm"] == op.residual_norm
        for n, v in op.inputs.items():
            assert row[f"input.{n}"] == v
        assert row["output.alpha"] == op.outputs["alpha"]
    assert ok >= 30


def test_thread_pool_equals_inline(ac, inline_table):
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        df = study.run(ac, grid(), "trim", executor=pool)
    pd.testing.assert_frame_equal(df, inline_table)
    # The default executor (local threads) and a file path for the aircraft.
    df2 = study.run(ac.file, grid(), "trim")
    pd.testing.assert_frame_equal(df2, inline_table)


def test_dask_process_cluster_equals_inline(ac, inline_table):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        df = study.run(ac, pd.DataFrame(grid()), "trim", executor=client)
    pd.testing.assert_frame_equal(df, inline_table)


def failing_cases():
    return [
        {"airspeed": 230.0, "altitude": 9000.0},
        {"airspeed": 20.0, "altitude": 0.0},  # far below the stall: untrimmable
        {"airspeed": 200.0, "altitude": 3000.0, "mass.mass_kg": -5.0},  # invalid parameter
        {"airspeed": 200.0, "altitude": 3000.0, "mass.mass_kg": 150000.0},
    ]


def test_failures_are_recorded_and_the_rest_completes(ac):
    df = study.run(ac, failing_cases(), "trim", executor=InlineExecutor())
    assert list(df["case_id"]) == [0, 1, 2, 3]
    rows = df.to_dict("records")
    assert rows[0]["error_type"] is None and rows[0]["converged"] is True
    assert rows[1]["error_type"] == "TrimError" and rows[1]["converged"] is False
    with pytest.raises(flexair.TrimError) as e:
        ac.trim(airspeed=20.0, altitude=0.0)
    assert rows[1]["error"] == str(e.value)
    assert rows[2]["error_type"] == "ConfigError" and "mass.mass_kg" in rows[2]["error"]
    assert rows[3]["error_type"] is None
    heavy = ac.with_params({"mass.mass_kg": 150000.0}).trim(airspeed=200.0, altitude=3000.0)
    assert rows[3]["input.elevator"] == heavy.inputs["elevator"]
    assert rows[3]["mass.mass_kg"] == 150000.0 and math.isnan(rows[0]["mass.mass_kg"])


def test_unknown_case_key_is_refused_before_running(ac):
    with pytest.raises(flexair.InputError, match="airspeeed"):
        study.run(ac, [{"airspeeed": 200.0}], "trim")
    with pytest.raises(flexair.InputError, match="task"):
        study.run(ac, [{}], "trimm")


def counting_task():
    calls = []
    lock = threading.Lock()

    def task(aircraft, airspeed, altitude):
        with lock:
            calls.append((airspeed, altitude))
        if airspeed < 0:
            raise ValueError("negative airspeed")
        return {"q_pa": 0.5 * 1.225 * airspeed**2, "name": aircraft.name}

    return task, calls


@pytest.mark.parametrize("ext", ["jsonl", "parquet"])
def test_resume_reruns_only_missing_and_failed(ac, tmp_path, ext):
    if ext == "parquet":
        pytest.importorskip("pyarrow")
    out = tmp_path / f"r.{ext}"
    cases = [{"airspeed": float(v), "altitude": 0.0} for v in (100, -1, 120, 140)]
    task, calls = counting_task()
    first = study.run(ac, cases[:3], task, out=out)
    assert len(calls) == 3
    assert list(first["error_type"]) == [None, "ValueError", None]
    assert first["q_pa"][0] == 0.5 * 1.225 * 100.0**2
    # Second run over 4 cases: case 1 failed and case 3 is new; 0 and 2 are kept.
    calls.clear()
    cases[1]["airspeed"] = 110.0
    second = study.run(ac, cases, task, out=out, resume=True)
    assert sorted(calls) == [(110.0, 0.0), (140.0, 0.0)]
    assert list(second["case_id"]) == [0, 1, 2, 3]
    assert list(second["error_type"]) == [None] * 4
    assert list(second["q_pa"]) == [0.5 * 1.225 * v**2 for v in (100.0, 110.0, 120.0, 140.0)]
    pd.testing.assert_frame_equal(study.read_results(out), second)
    # Nothing missing: nothing runs; a changed case value runs again.
    calls.clear()
    study.run(ac, cases, task, out=out, resume=True)
    assert calls == []
    cases[2]["airspeed"] = 125.0
    study.run(ac, cases, task, out=out, resume=True)
    assert calls == [(125.0, 0.0)]


@pytest.mark.parametrize("ext", ["jsonl", "parquet"])
def test_round_trip(ac, tmp_path, ext):
    if ext == "parquet":
        pytest.importorskip("pyarrow")
    out = tmp_path / f"t.{ext}"
    df = study.run(ac, failing_cases(), "trim", out=out)
    back = study.read_results(out)
    pd.testing.assert_frame_equal(back, df)


def test_model_cache_by_content_hash(ac):
    study._cache.clear()
    cases = [{"mass.mass_kg": m, "airspeed": 220.0} for m in (140000.0, 150000.0)] * 3
    df = study.run(ac, cases, "trim", executor=InlineExecutor())
    assert list(df["error_type"]) == [None] * 6
    assert len(study._cache) == 3  # the base aircraft and two parameter sets


def test_linearize_row(ac):
    df = study.run(ac, [{"airspeed": 230.0, "altitude": 9000.0}], "linearize")
    row = df.to_dict("records")[0]
    lin = ac.linearize(ac.trim(airspeed=230.0, altitude=9000.0))
    assert row["error_type"] is None
    assert row["n_states"] == len(lin.state_names)
    assert row["max_real_eig"] == max(m["re"] for m in lin.modes)
    m = next(m for m in lin.modes if m["im"] > 0)
    assert row[f"mode.{m['mode']}.frequency_hz"] == m["frequency_hz"]


def test_simulate_row(ac):
    opts = {"duration": 0.5, "dt": 0.01}
    df = study.run(ac, [{"airspeed": 230.0, "altitude": 9000.0}], "simulate", options=opts)
    row = df.to_dict("records")[0]
    res = ac.simulate(start=ac.trim(airspeed=230.0, altitude=9000.0), **opts)
    assert row["error_type"] is None, row["error"]
    assert row["steps"] == res.summary["steps"] and row["nz_max"] == res.summary["nz_max"]
    assert row["final.output.alpha"] == res.final_outputs["alpha"]


def test_parquet_without_pyarrow_is_a_clear_error(ac, tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pyarrow(name, *a, **k):
        if name == "pyarrow" or name.startswith("pyarrow."):
            raise ImportError("No module named 'pyarrow'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    with pytest.raises(ImportError, match="needs pyarrow"):
        study.run(ac, [{}], "trim", out=tmp_path / "x.parquet")


def test_flutter_rows_equal_direct_flutter(root):
    ts = flexair.Aircraft.from_file(root / "tests" / "fixtures" / "typical_section.toml")
    opts = {"speeds": "30:200:5", "clamped": True}
    df = study.run(ts, [{"altitude": 0.0}, {"altitude": 1000.0}], "flutter", options=opts)
    for row in df.to_dict("records"):
        r = ts.flutter(altitude=row["altitude"], threads=1, **opts)
        assert row["error_type"] is None, row["error"]
        assert row["flutter_speed"] == r.flutter_speed and row["flutter_mode"] == r.mode
        assert row["divergence_speed"] == r.divergence_speed and row["n_points"] == len(r)


def test_gust_row_equals_direct_gust(root):
    g = flexair.Aircraft.from_file(root / "tests" / "fixtures" / "gust_loads.toml")
    opts = {"gradients": [30.0], "duration": 2.0, "dt": 0.01, "amplitude_m_s": 5.0}
    row = study.run(g, [{}], "gust", options=opts).to_dict("records")[0]
    d = g.gust(threads=1, **opts)
    assert row["error_type"] is None, row["error"]
    assert row["nz_max"] == d["nz"]["max"] and row["n_cases"] == len(d["cases"])
    for st, comps in d["stations"].items():
        for comp, e in comps.items():
            assert row[f"load.{st}.{comp}.max"] == e["max"]
            assert row[f"load.{st}.{comp}.min"] == e["min"]
