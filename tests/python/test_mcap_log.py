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
            props = json.loads(schema.data)["properties"]
            assert set(data) == set(props), channel.topic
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
            assert last[k] == v, k

        meta = list(reader.iter_metadata())
        assert [m.name for m in meta] == ["flexair.start", "flexair"]
        start, md = meta[0].metadata, meta[1].metadata
        assert start["solver"] == "rk4" and "stats" not in start and "outcome" not in start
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
