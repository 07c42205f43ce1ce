"""The MCAP log read back by an independent reader (the `mcap` package)."""
import json
import subprocess

from mcap.reader import make_reader


def simulate(flexair_bin, root, tmp_path, aircraft, extra=()):
    log = tmp_path / "run.mcap"
    cmd = [flexair_bin, "simulate", str(root / aircraft), "--duration", "1", "--dt", "0.01",
           "--log", str(log), "--json", "--quiet", *extra]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return log, json.loads(res.stdout)


def at(msg, name):
    """The value of the signal `name` (dotted) in a message of nested objects."""
    for k in name.split("."):
        msg = msg[k]
    return msg


def flatten(msg, prefix=""):
    """(dotted names in message order, every key at every level) of a message."""
    names, keys = [], []
    for k, v in msg.items():
        keys.append(k)
        if isinstance(v, dict):
            n, ks = flatten(v, prefix + k + ".")
            names += n
            keys += ks
        else:
            names.append(prefix + k)
    return names, keys


def shape(msg):
    return {k: shape(v) if isinstance(v, dict) else None for k, v in msg.items()}


def shape_of_schema(schema):
    return {k: shape_of_schema(p) if p.get("type") == "object" else None
            for k, p in schema["properties"].items()}


def leaf_schemas(schema, prefix=""):
    """{dotted name: property schema} of the leaves of a nested schema."""
    out = {}
    for k, p in schema["properties"].items():
        if p.get("type") == "object":
            out.update(leaf_schemas(p, prefix + k + "."))
        else:
            out[prefix + k] = p
    return out


def test_log_has_topics_schemas_counts_metadata_and_attachment(flexair_bin, root, tmp_path):
    aircraft = "tests/fixtures/small.toml"
    log, summary = simulate(flexair_bin, root, tmp_path, aircraft,
                            ["--input", "elevator:doublet:start_s=0.2,duration_s=0.4,amplitude_deg=1"])
    with open(log, "rb") as f:
        reader = make_reader(f)
        s = reader.get_summary()
        topics = {c.topic: c for c in s.channels.values()}
        assert set(topics) == {"/state", "/outputs", "/inputs", "/loads", "/events"}
        for c in topics.values():
            assert c.message_encoding == "json"
            assert s.schemas[c.schema_id].encoding == "jsonschema"
        counts = {topics_by_id: n for topics_by_id, n in s.statistics.channel_message_counts.items()}
        # 1 s at 0.01 s: samples at t = 0, 0.01, ..., 1.0.
        # No events in a completed run.
        assert len(counts) == 4 and all(n == 101 for n in counts.values()), counts

        msgs = {}
        for schema, channel, message in reader.iter_messages():
            data = json.loads(message.data)
            msgs.setdefault(channel.topic, []).append((message.log_time, data))
            # Log format 2: groups are nested objects, described by the schema's nesting;
            # no key has a dot, so every signal is a Foxglove message path.
            assert shape(data) == shape_of_schema(json.loads(schema.data)), channel.topic
            assert not any("." in k for k in flatten(data)[1]), channel.topic
        # Log time = simulation time in ns.
        for topic, lst in msgs.items():
            assert [t for t, _ in lst] == [round(i * 1e7) for i in range(101)]
            assert all(abs(d["t"] - t * 1e-9) < 1e-12 for t, d in lst)
        # The input schedule is visible on /inputs: +1 deg between 0.2 and 0.4 s.
        el = {round(d["t"], 6): d["elevator"] for _, d in msgs["/inputs"]}
        assert abs(el[0.3] - 0.017453292519943295) < 1e-15 and el[0.5] == -el[0.3] and el[0.9] == 0.0
        # The last sample is the final state printed by the CLI.
        last = msgs["/state"][-1][1]
        for k, v in summary["final_state"].items():
            assert at(last, k) == v, k

        meta = list(reader.iter_metadata())
        assert [m.name for m in meta] == ["flexair.start", "flexair"]
        start, md = meta[0].metadata, meta[1].metadata
        assert start["solver"] == "rk4" and "stats" not in start and "outcome" not in start
        assert start["log_format"] == md["log_format"] == "2"
        assert md["outcome"] == "completed" and "error" not in md
        assert md["solver"] == "rk4" and float(md["dt_s"]) == 0.01
        assert "simulate" in md["command_line"] and md["version"]
        assert json.loads(md["stats"])["steps"] == 100

        atts = list(reader.iter_attachments())
        assert len(atts) == 1
        assert atts[0].name == "small.toml"
        assert atts[0].data == (root / aircraft).read_bytes()


def test_yaml_and_toml_give_identical_logs(flexair_bin, root, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    _, a = simulate(flexair_bin, root, tmp_path / "a", "tests/fixtures/small.toml")
    _, b = simulate(flexair_bin, root, tmp_path / "b", "tests/fixtures/small.yaml")
    assert a["final_state"] == b["final_state"]


def test_read_log_reads_the_old_flat_format_the_same(flexair_bin, root, tmp_path):
    """A format-1 log (flat dotted keys, flat schema, no `log_format` entry), rewritten by this
    test from a format-2 log of the example, reads as the same arrays and units."""
    import flexair
    import numpy as np
    from mcap.writer import Writer

    log, _ = simulate(flexair_bin, root, tmp_path, "tests/fixtures/small.toml")
    old = tmp_path / "old.mcap"
    with open(log, "rb") as f, open(old, "wb") as g:
        reader = make_reader(f)
        w = Writer(g)
        w.start(profile="", library="flexair 0.1.0")
        ids = {}
        for schema, channel, message in reader.iter_messages():
            data = json.loads(message.data)
            if channel.topic not in ids:
                if channel.topic == "/events":
                    props = json.loads(schema.data)["properties"]
                else:
                    props = leaf_schemas(json.loads(schema.data))
                sid = w.register_schema(name=schema.name, encoding="jsonschema", data=json.dumps(
                    {"title": schema.name, "type": "object", "properties": props}).encode())
                ids[channel.topic] = w.register_channel(
                    topic=channel.topic, message_encoding="json", schema_id=sid,
                    metadata=dict(channel.metadata))
            flat = data
            if channel.topic != "/events":
                names = flatten(data)[0]
                flat = {n: at(data, n) for n in names}
                assert any("." in n for n in names) or channel.topic == "/inputs"
            w.add_message(channel_id=ids[channel.topic], log_time=message.log_time,
                          publish_time=message.publish_time, data=json.dumps(flat).encode())
        w.add_metadata("flexair", {"version": "0.1.0"})
        w.finish()
    new, flat = flexair.read_log(log), flexair.read_log(old)
    assert set(new) == set(flat)
    for topic in ("/state", "/outputs", "/inputs", "/loads"):
        assert list(new[topic]) == list(flat[topic]), topic
        assert any("." in k for k in new[topic]) or topic == "/inputs"
        for k in new[topic]:
            assert np.array_equal(new[topic][k], flat[topic][k], equal_nan=True), (topic, k)
    assert new.units == flat.units


def test_read_log_refuses_a_newer_log_format(flexair_bin, root, tmp_path):
    import flexair
    import pytest
    from mcap.writer import Writer

    path = tmp_path / "future.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="flexair 9.0.0")
        sid = w.register_schema(name="flexair.state", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/state", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=0, publish_time=0, data=b'{"t": 0, "x": 1}')
        w.add_metadata("flexair", {"version": "9.0.0", "log_format": "3"})
        w.finish()
    with pytest.raises(flexair.FileError, match=r'log format "3" \(metadata record `flexair`, '
                       r'written by flexair 9.0.0\) is not one this flexair reads \(formats 1 to 2\)'):
        flexair.read_log(path)
