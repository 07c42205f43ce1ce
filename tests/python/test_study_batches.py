"""flexair.study in batches: cases go to the executor's workers several per task (threads,
any concurrent.futures executor, Dask), and one Dask client runs several studies in a row.

The reference is the inline (sequential) run of the same study; the batch size must change
neither a number nor the row order, including uneven last batches and failing cases inside a
batch."""

import concurrent.futures

import pytest

import flexair
from flexair import study

pd = pytest.importorskip("pandas")
distributed = pytest.importorskip("distributed")


class InlineExecutor(concurrent.futures.Executor):
    def submit(self, fn, /, *args, **kwargs):
        f = concurrent.futures.Future()
        f.set_result(fn(*args, **kwargs))
        return f


def cases():
    out = [
        {"airspeed": v, "altitude": h}
        for v in (150.0, 190.0, 230.0, 270.0)
        for h in (0.0, 6000.0, 11000.0)
    ]
    out.insert(5, {"airspeed": 20.0, "altitude": 0.0})  # untrimmable: recorded inside a batch
    out.append({"airspeed": 200.0, "altitude": 3000.0, "mass.mass_kg": -5.0})  # invalid parameter
    return out


def test_batch_size_rule():
    class FakeClient:
        def __init__(self, threads):
            self.threads = threads

        def scheduler_info(self):
            return {"workers": {f"w{i}": {"nthreads": 1} for i in range(self.threads)}}

    assert study._dask_batch(FakeClient(2), 10) == 1  # small studies: one case per task
    assert study._batch_size(160, 2) == 10 and study._batch_size(15, 2) == 1
    assert study._dask_batch(FakeClient(2), 160) == 10  # about 8 tasks per thread
    assert study._dask_batch(FakeClient(2), 100_000) == study._BATCH_MAX
    try:
        study._BATCH = 3
        assert study._dask_batch(FakeClient(2), 100_000) == 3
    finally:
        study._BATCH = None


def test_batches_give_the_inline_table_and_a_client_runs_studies_in_a_row(root):
    ac = flexair.Aircraft.from_file(root / "aircraft" / "transport_rigid.toml")
    ref = study.run(ac, cases(), "trim", executor=InlineExecutor())
    assert ref["error_type"].iloc[5] == "TrimError" and ref["error_type"].isna().sum() >= 9
    assert ref["error_type"].iloc[-1] == "ConfigError"
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        try:
            for batch in (1, 4, 5, None):  # 14 cases: 4 and 5 leave uneven last batches
                study._BATCH = batch
                # the same aircraft again on the same client (each run scatters it anew)
                df = study.run(ac, cases(), "trim", executor=client)
                pd.testing.assert_frame_equal(df, ref)
        finally:
            study._BATCH = None


def test_thread_batches_give_the_inline_table(root):
    ac = flexair.Aircraft.from_file(root / "aircraft" / "transport_rigid.toml")
    ref = study.run(ac, cases(), "trim", executor=InlineExecutor())
    try:
        for batch in (1, 3, 14, 100, None):
            study._BATCH = batch
            with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
                pd.testing.assert_frame_equal(study.run(ac, cases(), "trim", executor=pool), ref)
            pd.testing.assert_frame_equal(study.run(ac, cases(), "trim"), ref)  # the default pool
    finally:
        study._BATCH = None
