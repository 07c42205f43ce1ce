"""`flexair study STUDY.toml` against `flexair.study.run_file` on the same file: equal tables
(JSON Lines parsed row by row, key order included; Parquet read back with pandas and the
Parquet column types compared); located errors of bad study files; `--resume` reruns only the
missing rows; the envelope pictures: the CLI's SVG (parsed as XML, the drawn coordinates
compared with the table's values mapped through the axes recovered from the tick labels) and
the matplotlib figures of `flexair.plots` (line data equal to the table's values)."""

import json
import math
import os
import subprocess
import xml.etree.ElementTree as ET

import pytest

from flexair import study

import pandas as pd
import pyarrow.parquet as pq

SVG = "{http://www.w3.org/2000/svg}"


def write_study(tmp_path, root, aircraft, body, name="study.toml"):
    rel = os.path.relpath(root / aircraft, tmp_path)
    p = tmp_path / name
    p.write_text(f'aircraft = "{rel}"\n' + body)
    return p


def cli(flexair_bin, *args, check=True):
    r = subprocess.run([flexair_bin, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"flexair {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r


def jsonl(path):
    return [json.loads(line, object_pairs_hook=list) for line in open(path) if line.strip()]


def same_tables(a_path, b_path):
    """Two tables written by the two routes are equal: JSON Lines row by row (keys in order,
    values exactly), Parquet through pandas (dtypes included) and by Parquet column types."""
    if str(a_path).endswith(".jsonl"):
        assert jsonl(a_path) == jsonl(b_path)
    else:
        ta, tb = pq.read_table(a_path), pq.read_table(b_path)
        assert ta.column_names == tb.column_names
        for name in ta.column_names:
            fa, fb = ta.schema.field(name).type, tb.schema.field(name).type
            assert fa == fb or {str(fa), str(fb)} <= {"string", "large_string"}, (name, fa, fb)
    pd.testing.assert_frame_equal(study.read_results(a_path), study.read_results(b_path))


TRIM_STUDY = """task = "trim"
[options]
outputs = ["alpha", "nz", "mach"]
gamma_deg = 0.0
[grid]
airspeed = [60, 150.0, 200.0, 250.0]
altitude = [0, 6000.0, 11000.0]
[[cases]]
"mass.mass_kg" = 1.6e5
[[cases]]
"mass.mass_kg" = 2.0e5
[[cases]]
"mass.mass_kg" = -1.0
"""


@pytest.fixture(scope="module")
def trim_tables(tmp_path_factory, root, flexair_bin):
    tmp = tmp_path_factory.mktemp("trimstudy")
    p = write_study(tmp, root, "aircraft/transport_rigid.toml", TRIM_STUDY)
    out = {}
    for ext in ("jsonl", "parquet"):
        out[f"cli.{ext}"] = tmp / f"cli.{ext}"
        cli(flexair_bin, "study", p, "--out", out[f"cli.{ext}"], "--threads", "2", "--quiet")
        out[f"py.{ext}"] = tmp / f"py.{ext}"
        study.run_file(p, out=out[f"py.{ext}"])
    out["study"] = p
    return out


@pytest.mark.parametrize("ext", ["jsonl", "parquet"])
def test_trim_study_cli_equals_python(trim_tables, ext):
    same_tables(trim_tables[f"cli.{ext}"], trim_tables[f"py.{ext}"])


def test_trim_study_rows(trim_tables, root):
    import flexair

    df = study.read_results(trim_tables["cli.parquet"])
    assert len(df) == 36 and list(df["case_id"]) == list(range(36))
    assert list(df.columns[:4]) == ["case_id", "mass.mass_kg", "airspeed", "altitude"]
    assert list(df.columns[-2:]) == ["error_type", "error"]
    # Case order: [[cases]] outer, grid inner (airspeed slowest).
    assert list(df["airspeed"][:12]) == [60, 60, 60, 150, 150, 150, 200, 200, 200, 250, 250, 250]
    assert list(df["altitude"][:3]) == [0, 6000, 11000]
    # Independent reference: the direct Aircraft.trim of each case.
    ac = flexair.Aircraft.from_file(root / "aircraft" / "transport_rigid.toml")
    ok = 0
    for rec in df.to_dict("records")[:24]:
        a = ac.with_params({"mass.mass_kg": rec["mass.mass_kg"]})
        try:
            op = a.trim(airspeed=rec["airspeed"], altitude=rec["altitude"])
        except flexair.TrimError as e:
            assert rec["error_type"] == "TrimError" and rec["error"] == str(e)
            assert rec["converged"] is False
            continue
        ok += 1
        assert rec["error_type"] is None
        assert rec["iterations"] == op.iterations
        assert rec["output.alpha"] == op.outputs["alpha"]
        assert rec["input.elevator"] == op.inputs["elevator"]
    assert ok >= 12
    # The negative mass: every case of it failed with the core's message, the study went on.
    bad = df[df["mass.mass_kg"] < 0]
    assert len(bad) == 12
    assert len(set(bad["error_type"])) == 1 and set(bad["error_type"]) <= {"InputError", "ConfigError"}
    assert all("mass" in m for m in bad["error"])


def test_stdout_is_jsonl_and_linearize_parity(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        # Keys not in alphabetical order: the columns and the product follow the file.
        'task = "linearize"\n[grid]\naltitude = [3000.0, 10000.0]\nairspeed = [180.0, 240.0]\n',
    )
    r = cli(flexair_bin, "study", p, "--quiet")
    (tmp_path / "stdout.jsonl").write_text(r.stdout)
    study.run_file(p, out=tmp_path / "py.jsonl")
    same_tables(tmp_path / "stdout.jsonl", tmp_path / "py.jsonl")
    rows = jsonl(tmp_path / "py.jsonl")
    assert len(rows) == 4 and all(dict(r)["n_states"] > 0 for r in rows)
    assert [k for k, _ in rows[0][:3]] == ["case_id", "altitude", "airspeed"]
    assert [dict(r)["airspeed"] for r in rows] == [180.0, 240.0, 180.0, 240.0]


def test_flutter_study_cli_equals_python(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "tests/fixtures/typical_section.toml",
        'task = "flutter"\n[options]\nspeeds = "20:200:10"\nclamped = true\n'
        "[grid]\naltitude = [0.0, 2000.0, 4000.0]\n",
    )
    for ext in ("jsonl", "parquet"):
        cli(flexair_bin, "study", p, "--out", tmp_path / f"cli.{ext}", "--quiet")
        study.run_file(p, out=tmp_path / f"py.{ext}")
        same_tables(tmp_path / f"cli.{ext}", tmp_path / f"py.{ext}")
    df = study.read_results(tmp_path / "cli.parquet")
    assert df["error_type"].isna().all()


def test_gust_study_cli_equals_python(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "tests/fixtures/gust_loads.toml",
        'task = "gust"\n[options]\ngradients = [30.0, 90.0]\nduration = 1.0\ndt = 0.01\ndesign = "cs25"\n'
        "cs25 = { z_mo_m = 12000.0, mlw_kg = 19000.0, mtow_kg = 21000.0, mzfw_kg = 18000.0 }\n"
        '[grid]\n"mass.mass_kg" = [18000.0, 20000.0]\naltitude = [1000.0, 3000.0]\n',
    )
    for ext in ("jsonl", "parquet"):
        cli(flexair_bin, "study", p, "--out", tmp_path / f"cli.{ext}", "--quiet")
        study.run_file(p, out=tmp_path / f"py.{ext}")
        same_tables(tmp_path / f"cli.{ext}", tmp_path / f"py.{ext}")
    df = study.read_results(tmp_path / "cli.parquet")
    assert df["error_type"].isna().all(), df["error"]
    assert any(c.startswith("load.") for c in df.columns) and (df["n_cases"] == 4).all()
    r = cli(flexair_bin, "study", p, "--plot", tmp_path / "g.svg", check=False)
    assert r.returncode == 1 and "not gust or simulate studies" in r.stderr and not (tmp_path / "g.svg").exists()


def test_simulate_study_cli_equals_python(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        'task = "simulate"\n[options]\nduration = 1.0\ndt = 0.01\nlog_every = 10\noutputs = ["alpha", "nz"]\n'
        'inputs = ["elevator:doublet:start_s=0.2,duration_s=0.4,amplitude_deg=1",\n'
        '  { input = "throttle", kind = "step", start_s = 0.5, amplitude = 0.05 }]\n'
        "[grid]\nairspeed = [200.0, 240.0]\naltitude = [5000.0]\n",
    )
    for ext in ("jsonl", "parquet"):
        cli(flexair_bin, "study", p, "--out", tmp_path / f"cli.{ext}", "--quiet")
        study.run_file(p, out=tmp_path / f"py.{ext}")
        same_tables(tmp_path / f"cli.{ext}", tmp_path / f"py.{ext}")
    df = study.read_results(tmp_path / "cli.parquet")
    assert df["error_type"].isna().all(), df["error"]
    assert (df["steps"] == 100).all() and "final.output.alpha" in df.columns


def test_located_errors(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        'task = "trim"\n[grid]\nairspeed = [150.0, "fast"]\naltitude = 3\n[[cases]]\nbogus = 1\n',
    )
    r = cli(flexair_bin, "study", p, check=False)
    assert r.returncode == 2, r.stderr
    assert f"{p}:5:12: grid.altitude: expected an array of values, found an integer" in r.stderr, r.stderr
    p2 = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        'task = "trim"\n[grid]\nairspeed = [150.0]\n[[cases]]\nbogus = 1\n"mass.mass_kg" = "heavy"\n',
        name="bad2.toml",
    )
    r = cli(flexair_bin, "study", p2, check=False)
    assert r.returncode == 2
    assert f"{p2}:6:1: cases[0].bogus: neither a parameter path of the aircraft nor a condition of task \"trim\"" in r.stderr, r.stderr
    assert f"{p2}:7:18: cases[0].mass.mass_kg: a parameter path takes a number" in r.stderr, r.stderr
    r = cli(flexair_bin, "study", p2, "--out", tmp_path / "x.csv", check=False)
    assert r.returncode == 1 and "--out" in r.stderr and ".parquet or .jsonl" in r.stderr


def test_resume_runs_only_missing_rows(tmp_path, root, flexair_bin):
    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        'task = "trim"\n[grid]\nairspeed = [160.0, 200.0, 240.0]\naltitude = [0.0, 5000.0]\n',
    )
    out = tmp_path / "r.jsonl"
    cli(flexair_bin, "study", p, "--out", out, "--quiet")
    full = jsonl(out)
    # Keep rows 0 and 2 (row 2 marked, so that a rerun would show), drop the rest.
    marked = [list(kv) for kv in full[2]]
    for kv in marked:
        if kv[0] == "output.alpha":
            kv[1] = 123.0
    out.write_text(json.dumps(dict(full[0])) + "\n" + json.dumps(dict(marked)) + "\n")
    cli(flexair_bin, "study", p, "--out", out, "--resume", "--quiet")
    again = jsonl(out)
    assert len(again) == 6
    assert dict(again[2])["output.alpha"] == 123.0  # kept, not rerun
    assert [again[i] for i in (0, 1, 3, 4, 5)] == [full[i] for i in (0, 1, 3, 4, 5)]
    for ext in ("parquet",):
        o = tmp_path / f"r.{ext}"
        cli(flexair_bin, "study", p, "--out", o, "--quiet")
        before = study.read_results(o)
        cli(flexair_bin, "study", p, "--out", o, "--resume", "--quiet")
        pd.testing.assert_frame_equal(study.read_results(o), before)


def test_interrupt_writes_finished_rows_and_resume_completes(tmp_path, root, flexair_bin):
    import signal
    import time

    n = 800
    speeds = ", ".join(str(150.0 + 0.1 * i) for i in range(n))
    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        f'task = "trim"\n[grid]\nairspeed = [{speeds}]\naltitude = [3000.0]\n',
    )
    out = tmp_path / "i.parquet"
    # Interrupt once some cases have finished: a later interrupt when none had (the file and the
    # aircraft still loading: nothing is written).
    for delay in (1.5, 3.0, 6.0):
        proc = subprocess.Popen(
            [flexair_bin, "study", str(p), "--out", str(out), "--threads", "1", "--quiet"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 130, err
        if out.exists():
            break
    assert out.exists(), err
    assert "interrupted after" in err and "--resume" in err
    part = study.read_results(out)
    assert 0 < len(part) < n
    assert list(part["case_id"]) == sorted(part["case_id"])
    assert sorted(f.name for f in tmp_path.iterdir()) == ["i.parquet", "study.toml"]
    cli(flexair_bin, "study", p, "--out", out, "--resume", "--quiet")
    full = study.read_results(out)
    assert list(full["case_id"]) == list(range(n))
    pd.testing.assert_frame_equal(full.iloc[: len(part)].reset_index(drop=True), part[full.columns])


def test_run_file_on_executors(trim_tables):
    import concurrent.futures

    ref = study.read_results(trim_tables["py.parquet"])
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        df = study.run_file(trim_tables["study"], executor=pool)
    pd.testing.assert_frame_equal(df, ref)
    import distributed

    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        df = study.run_file(trim_tables["study"], executor=client)
    pd.testing.assert_frame_equal(df, ref)


# ---------------------------------------------------------------------------------------------
# Envelope pictures.


def svg_panels(path):
    """Per panel of a flexair SVG figure: (title, x map, y map, paths) where the maps turn data
    into pixels (fitted to the tick labels) and paths are lists of (x, y) pixel points."""
    root = ET.parse(path).getroot()
    panels = []
    items = list(root)
    i = 0
    while i < len(items):
        el = items[i]
        if el.tag == SVG + "text" and el.get("font-weight") == "bold":
            panels.append({"title": el.text, "xt": [], "yt": [], "paths": []})
        elif panels and el.tag == SVG + "line" and el.get("stroke") == "#ddd":
            label = items[i + 2]
            assert label.tag == SVG + "text"
            v = float(label.text)
            if el.get("x1") == el.get("x2"):
                panels[-1]["xt"].append((v, float(el.get("x1"))))
            else:
                panels[-1]["yt"].append((v, float(el.get("y1"))))
        elif panels and el.tag == SVG + "g":
            for p in el:
                if p.tag == SVG + "path":
                    pts = [tuple(map(float, t[1:].split(","))) for t in p.get("d").split()]
                    panels[-1]["paths"].append(pts)
        i += 1

    def fit(ticks):
        (v0, p0), (v1, p1) = ticks[0], ticks[-1]
        return lambda v: p0 + (v - v0) * (p1 - p0) / (v1 - v0)

    return [(p["title"], fit(p["xt"]), fit(p["yt"]), p["paths"]) for p in panels]


def close_points(drawn, expected, tol=0.15):
    assert len(drawn) == len(expected), (drawn, expected)
    for (a, b), (c, d) in zip(drawn, expected):
        assert abs(a - c) < tol and abs(b - d) < tol, ((a, b), (c, d))


def trim_groups(df):
    """Expected trim-map lines: by (mass, altitude) in order of first appearance, points of
    the successful cases sorted by airspeed."""
    ok = df[df["error_type"].isna()]
    groups = {}
    for rec in ok.to_dict("records"):
        groups.setdefault((rec["altitude"], rec["mass.mass_kg"]), []).append(rec)
    return [sorted(g, key=lambda r: r["airspeed"]) for g in groups.values()]


def test_trim_map_svg(tmp_path, trim_tables, flexair_bin):
    svg = tmp_path / "trim.svg"
    cli(flexair_bin, "study", trim_tables["study"], "--out", tmp_path / "t.jsonl", "--plot", svg, "--quiet")
    df = study.read_results(tmp_path / "t.jsonl")
    panels = svg_panels(svg)
    assert [p[0] for p in panels] == ["trim map: angle of attack", "trim map: elevator", "trim map: throttle"]
    expected = trim_groups(df)
    for (title, fx, fy, paths), (col, deg) in zip(
        panels, [("output.alpha", True), ("input.elevator", True), ("input.throttle", False)]
    ):
        assert len(paths) == len(expected), title
        for drawn, rows in zip(paths, expected):
            pts = [(fx(r["airspeed"]), fy(math.degrees(r[col]) if deg else r[col])) for r in rows]
            close_points(drawn, pts)


def test_flutter_boundary_svg_and_matplotlib(tmp_path, root, flexair_bin):
    import matplotlib

    matplotlib.use("Agg")
    from flexair import plots

    p = write_study(
        tmp_path,
        root,
        "tests/fixtures/typical_section.toml",
        'task = "flutter"\n[options]\nspeeds = "20:250:10"\nclamped = true\n'
        "[grid]\naltitude = [0.0, 3000.0, 6000.0]\n"
        '[[cases]]\n"modes.pitch.generalized_mass_kg" = 17.7\n[[cases]]\n"modes.pitch.generalized_mass_kg" = 22.0\n',
    )
    svg = tmp_path / "flutter.svg"
    cli(flexair_bin, "study", p, "--out", tmp_path / "f.parquet", "--plot", svg, "--quiet")
    df = study.read_results(tmp_path / "f.parquet")
    assert df["flutter_speed"].notna().sum() >= 4, df[["flutter_speed", "error"]]
    groups = {}
    for rec in df[df["flutter_speed"].notna()].to_dict("records"):
        groups.setdefault(rec["modes.pitch.generalized_mass_kg"], []).append(rec)
    expected = [sorted(g, key=lambda r: r["altitude"]) for g in groups.values()]
    panels = svg_panels(svg)
    assert [t for t, *_ in panels] == [
        "flutter boundary: onset Mach number",
        "flutter boundary: onset true airspeed",
    ]
    for (title, fx, fy, paths), col in zip(panels, ["flutter_mach", "flutter_speed"]):
        assert len(paths) == len(expected)
        for drawn, rows in zip(paths, expected):
            close_points(drawn, [(fx(r[col]), fy(r["altitude"])) for r in rows])
    fig = plots.flutter_boundary(df)
    for ax, col in zip(fig.axes, ["flutter_mach", "flutter_speed"]):
        assert len(ax.lines) == len(expected)
        for line, rows in zip(ax.lines, expected):
            assert list(line.get_xdata()) == [r[col] for r in rows]
            assert list(line.get_ydata()) == [r["altitude"] for r in rows]
    matplotlib.pyplot.close(fig)


def test_trim_map_matplotlib(trim_tables):
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    from flexair import plots

    df = study.read_results(trim_tables["py.parquet"])
    fig = plots.trim_map(df)
    expected = trim_groups(df)
    assert [ax.get_title() for ax in fig.axes] == [
        "trim map: angle of attack",
        "trim map: elevator",
        "trim map: throttle",
    ]
    for ax, (col, deg) in zip(fig.axes, [("output.alpha", True), ("input.elevator", True), ("input.throttle", False)]):
        assert len(ax.lines) == len(expected)
        for line, rows in zip(ax.lines, expected):
            ys = np.array([r[col] for r in rows])
            assert list(line.get_xdata()) == [r["airspeed"] for r in rows]
            assert list(line.get_ydata()) == list(np.degrees(ys) if deg else ys)
    matplotlib.pyplot.close(fig)


def test_read_study_cases_and_errors(tmp_path, root):
    import flexair

    p = write_study(
        tmp_path,
        root,
        "aircraft/transport_rigid.toml",
        'task = "trim"\n[options]\ngamma_deg = 1.0\n[grid]\naltitude = [0.0, 1000.0]\nairspeed = [200.0, 210.0, 220.0]\n'
        '[[cases]]\n"mass.mass_kg" = 1.5e5\n',
    )
    s = study.read_study(p)
    assert s["task"] == "trim" and s["options"] == {"gamma_deg": 1.0}
    assert os.path.samefile(s["aircraft"], root / "aircraft" / "transport_rigid.toml")
    assert s["cases"] == [
        {"mass.mass_kg": 1.5e5, "altitude": h, "airspeed": v} for h in (0.0, 1000.0) for v in (200.0, 210.0, 220.0)
    ]
    for body, message in [
        ('task = "trim"\nbogus = 1\n[grid]\naltitude = [0.0]\n', "bogus: unknown key"),
        ('task = "trim"\n', "no cases"),
        ('task = "trim"\n[grid]\naltitude = 3\n', "grid: expected a table of non-empty arrays"),
        ('task = "trim"\n[grid]\naltitude = [1.0]\n[[cases]]\naltitude = 2.0\n', "cases[0].altitude: also a [grid] key"),
    ]:
        bad = write_study(tmp_path, root, "aircraft/transport_rigid.toml", body, name="bad.toml")
        with pytest.raises(flexair.InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
            study.read_study(bad)
