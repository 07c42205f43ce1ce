"""Units travel with the data: `SimResult.to_pandas()` carries them in `DataFrame.attrs`, and
`read_log` returns the units of every column (from the log's channel schemas) and refuses MCAP
files that flexair did not write."""
import pickle

import numpy as np
import pytest

import flexair


@pytest.fixture(scope="module")
def small(root):
    return flexair.Aircraft.from_file(str(root / "tests" / "fixtures" / "small.toml"))


@pytest.fixture(scope="module")
def run(small, tmp_path_factory):
    log = tmp_path_factory.mktemp("units") / "run.mcap"
    return small.simulate(duration=0.1, dt=0.01, log=log)


def test_sim_result_to_pandas_units(small, run):
    pytest.importorskip("pandas")
    df = run.to_pandas()
    units = df.attrs["units"]
    assert units["t"] == "s"
    for group, names, unit_list in (("states", run.state_names, run.state_units),
                                    ("outputs", run.output_names, run.output_units),
                                    ("inputs", run.input_names, run.input_units),
                                    ("loads", run.load_names, run.load_units)):
        assert units[group] == dict(zip(names, unit_list)), group
        assert all(units[group][n] == u for n, u in zip(names, unit_list))
    # Known units, independent of the code under test.
    assert units["outputs"]["airspeed"] == "m/s" and units["outputs"]["alpha"] == "rad"
    # Every column of the frame has a unit, looked up by its (group, name) label.
    assert all(isinstance(units[g][n], str) for g, n in df.columns)
    # A column or sub-frame taken out keeps them (pandas copies attrs).
    assert df["outputs", "alpha"].attrs["units"]["outputs"]["alpha"] == "rad"
    assert df["outputs"].attrs["units"] == units
    # attrs stay JSON (pandas writes them into Parquet metadata).
    import json
    json.dumps(df.attrs)
    assert pickle.loads(pickle.dumps(df)).attrs == df.attrs


def test_read_log_returns_units(small, run):
    d = flexair.read_log(run.log)
    assert isinstance(d, dict) and isinstance(d, flexair.Log)
    assert set(d) == {"/state", "/outputs", "/inputs", "/loads"}
    u = d.units
    assert set(u) == set(d)
    for topic in d:
        assert list(u[topic]) == list(d[topic]), topic
        assert u[topic]["t"] == "s"
    assert u["/state"] == {"t": "s", **dict(zip(small.state_names, small.state_units))}
    assert u["/outputs"] == {"t": "s", **dict(zip(small.output_names, small.output_units))}
    assert u["/inputs"] == {"t": "s", **dict(zip(small.input_names, small.input_units))}
    assert u["/loads"] == {"t": "s", **dict(zip(small.load_names, small.load_units))}
    assert u["/outputs"]["airspeed"] == "m/s"
    assert np.array_equal(d["/state"]["t"], run.t)
    back = pickle.loads(pickle.dumps(d))
    assert back.units == d.units and set(back) == set(d)


def test_read_log_refuses_other_mcap_files(tmp_path):
    """A file of another writer (nested JSON fields, as other tools log) is refused by name,
    not with a parse error on its first nested field."""
    import json
    from mcap.writer import Writer

    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="some-robot-logger 1.0")
        sid = w.register_schema(name="pose", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=0, publish_time=0,
                      data=json.dumps({"position": {"x": 1.0, "y": 2.0}}).encode())
        w.finish()
    for tolerant in (False, True):
        with pytest.raises(flexair.FileError, match=r"not a flexair log \(written by \"some-robot-logger 1.0\"\)"):
            flexair.read_log(path, tolerant=tolerant)
    # A flexair-labelled file with a foreign channel is refused too, naming the channel.
    path2 = tmp_path / "mixed.mcap"
    with open(path2, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="flexair 0.1.0")
        sid = w.register_schema(name="pose", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=0, publish_time=0, data=b'{"t": 0, "x": {"y": 1}}')
        w.finish()
    with pytest.raises(flexair.FileError, match=r"channel `/pose` has schema \"pose\""):
        flexair.read_log(path2)


def test_read_log_reads_groups_written_as_nested_objects(tmp_path):
    """A log that writes a group as an object (`{"eta": {"wing_bend_1": ...}}`, addressable by
    Foxglove's message paths) reads as the dotted signal names, with the nested schema's units."""
    import json
    from mcap.writer import Writer

    schema = {"title": "flexair.outputs", "type": "object", "properties": {
        "t": {"type": "number", "description": "simulation time (s)"},
        "alpha": {"type": ["number", "null"], "description": "unit: rad"},
        "eta": {"type": "object", "properties": {
            "wing_bend_1": {"type": ["number", "null"], "description": "unit: m"}}},
        "load": {"type": "object", "properties": {"root": {"type": "object", "properties": {
            "mx": {"type": ["number", "null"], "description": "unit: N m"}}}}},
    }}
    path = tmp_path / "nested.mcap"
    rows = [(0.0, 0.01, 0.5, 1e5), (0.1, 0.02, None, -2.5e5)]
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="flexair 0.2.0")
        sid = w.register_schema(name="flexair.outputs", encoding="jsonschema", data=json.dumps(schema).encode())
        cid = w.register_channel(topic="/outputs", message_encoding="json", schema_id=sid)
        for t, a, e, mx in rows:
            msg = {"t": t, "alpha": a, "eta": {"wing_bend_1": e}, "load": {"root": {"mx": mx}}}
            w.add_message(channel_id=cid, log_time=int(t * 1e9), publish_time=int(t * 1e9),
                          data=json.dumps(msg).encode())
        w.finish()
    d = flexair.read_log(path)
    assert list(d["/outputs"]) == ["t", "alpha", "eta.wing_bend_1", "load.root.mx"]
    assert np.array_equal(d["/outputs"]["eta.wing_bend_1"], [0.5, np.nan], equal_nan=True)
    assert np.array_equal(d["/outputs"]["load.root.mx"], [1e5, -2.5e5])
    assert d.units["/outputs"] == {"t": "s", "alpha": "rad", "eta.wing_bend_1": "m", "load.root.mx": "N m"}
