"""Benchmarks of flexair.study (issue 16, "Performance"), in one run.

    OPENBLAS_NUM_THREADS=1 python scripts/bench_study.py [--json out.json] [--quick]

Use the release build of the extension (cd crates/flexair-py && maturin develop --release).

(a) 10,000 trims of the example transport over an airspeed x altitude x mass grid with
    ``flexair.study.run`` on local threads (the default executor, one thread per core), against
    the ideal: the mean single-trim time (measured sequentially on every 20th case of the same
    grid, the models prebuilt) x 10,000 / cores. Target: within 1.3x.
(b) Dask ``LocalCluster(n_workers=2, processes=True, threads_per_worker=1)``, per-case overhead:
    N cases of a trivial callable task (its own cost ~1 us) and N cheap trims; the overhead per
    case is (wall time on the cluster - sequential time / workers) / N, i.e. what the cluster
    adds to each case beyond a perfect split. Target: < 2 ms.
(c) A 1,000-case flutter study of the example transport (each case a free-free open-loop
    sweep at one altitude and mass, 5 airspeeds), on 1 and 2 workers: local threads and Dask
    process workers; time and speed-up.

The script prints a summary and, with --json, writes every number to a file.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import pathlib
import platform
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import flexair  # noqa: E402
from flexair import study  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
TRANSPORT = ROOT / "aircraft" / "transport.toml"


class InlineExecutor(concurrent.futures.Executor):
    """Runs each case at submit, in the calling thread: the sequential reference."""

    def submit(self, fn, /, *args, **kwargs):
        f = concurrent.futures.Future()
        f.set_result(fn(*args, **kwargs))
        return f


def trivial(ac, **kw):
    """A study task that does (almost) nothing: the cost of a case is then the overhead."""
    return {"x": kw.get("x", 0.0)}


def trim_grid(n: int):
    # 25 airspeeds x 20 altitudes x 20 masses = 10,000 (n < 10,000 takes the first n in a
    # strided order so that every mass and altitude appears).
    speeds = np.linspace(190.0, 250.0, 25)
    alts = np.linspace(0.0, 9500.0, 20)
    masses = np.linspace(2.0e5, 2.6e5, 20)
    cases = [{"airspeed": float(v), "altitude": float(h), "mass.mass_kg": float(m)}
             for m in masses for h in alts for v in speeds]
    if n < len(cases):
        step = len(cases) // n
        cases = cases[::step][:n]
    return cases


def timed(f):
    t = time.perf_counter()
    out = f()
    return time.perf_counter() - t, out


def bench_trims(ac, n_trims: int, cores: int):
    cases = trim_grid(n_trims)
    # Single-trim time: sequential, every 20th case, models prebuilt (as the study's cache has them).
    sample = cases[::20]
    models = {}
    for c in sample:
        m = c["mass.mass_kg"]
        if m not in models:
            models[m] = ac.with_params({"mass.mass_kg": m})
    t_single = []
    fails = 0
    cpu_s0 = time.process_time()
    for c in sample:
        a = models[c["mass.mass_kg"]]
        t = time.perf_counter()
        try:
            a.trim(airspeed=c["airspeed"], altitude=c["altitude"])
        except flexair.TrimError:
            fails += 1
        t_single.append(time.perf_counter() - t)
    single_cpu = (time.process_time() - cpu_s0) / len(sample)
    single = float(np.mean(t_single))
    ideal = single * len(cases) / cores
    study.run(ac, cases[:20], "trim")  # warm-up: the first run imports pandas (~0.5 s)
    cpu0 = time.process_time()
    wall, df = timed(lambda: study.run(ac, cases, "trim"))
    cpu = time.process_time() - cpu0
    # The same with one case per task (the study before batching, 2026-12-18).
    study._BATCH = 1
    try:
        cpu1 = time.process_time()
        wall_unbatched, _ = timed(lambda: study.run(ac, cases, "trim"))
        cpu_unbatched = time.process_time() - cpu1
    finally:
        study._BATCH = None
    # Control: the bare trims (no study layer, models prebuilt) on the same number of threads.
    # On a loaded machine this shows how much of the ideal the machine itself allows.
    for c in cases:
        m = c["mass.mass_kg"]
        if m not in models:
            models[m] = ac.with_params({"mass.mass_kg": m})

    def bare(c):
        try:
            models[c["mass.mass_kg"]].trim(airspeed=c["airspeed"], altitude=c["altitude"])
        except flexair.TrimError:
            pass

    with concurrent.futures.ThreadPoolExecutor(cores) as pool:
        cpu0 = time.process_time()
        wall_bare, _ = timed(lambda: list(pool.map(bare, cases)))
        cpu_bare = time.process_time() - cpu0
    # The same study on one thread: the study layer's own cost per case.
    seq_n = min(len(cases), 2000)
    wall_seq, _ = timed(lambda: study.run(ac, cases[:seq_n], "trim", executor=InlineExecutor()))
    return {
        "n_cases": len(cases),
        "failed_cases": int(df.error_type.notna().sum()),
        "single_trim_s_mean": single,
        "single_trim_s_median": float(np.median(t_single)),
        "single_sample": len(sample),
        "single_sample_failed": fails,
        "cores": cores,
        "ideal_s": ideal,
        "wall_threads_s": wall,
        "ratio": wall / ideal,
        "cpu_threads_s": cpu,
        "batch_size": study._batch_size(len(cases), cores),
        "wall_threads_one_case_per_task_s": wall_unbatched,
        "ratio_one_case_per_task": wall_unbatched / ideal,
        "cpu_ratio_one_case_per_task": cpu_unbatched / (single_cpu * len(cases)),
        "single_trim_cpu_s": single_cpu,
        "cpu_ratio": cpu / (single_cpu * len(cases)),
        "parallelism": cpu / wall,
        "wall_bare_trims_threads_s": wall_bare,
        "ratio_bare_trims": wall_bare / ideal,
        "cpu_ratio_bare_trims": cpu_bare / (single_cpu * len(cases)),
        "one_thread_study_per_case_s": wall_seq / seq_n,
    }


def bench_dask_overhead(ac, n: int, workers: int):
    from dask.distributed import Client, LocalCluster

    out = {"n_cases": n, "workers": workers}
    triv_cases = [{"x": float(i)} for i in range(n)]
    trim_cases = trim_grid(n)
    # sequential references (inline: the cases run at submit, in this thread)
    one = InlineExecutor()
    out["seq_trivial_s"], _ = timed(lambda: study.run(ac, triv_cases, trivial, executor=one))
    out["seq_trim_s"], _ = timed(lambda: study.run(ac, trim_cases, "trim", executor=one))
    with LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None) as cl, \
            Client(cl) as client:
        study.run(ac, triv_cases[:50], trivial, executor=client)  # warm the workers (imports, model)
        study.run(ac, trim_cases[:50], "trim", executor=client)
        for mode, batch in (("one_task_per_case", 1), ("batched", None)):
            study._BATCH = batch
            try:
                out[f"{mode}_batch_size"] = study._dask_batch(client, n)
                out[f"dask_trivial_{mode}_s"], _ = timed(lambda: study.run(ac, triv_cases, trivial, executor=client))
                out[f"dask_trim_{mode}_s"], _ = timed(lambda: study.run(ac, trim_cases, "trim", executor=client))
            finally:
                study._BATCH = None
    for mode in ("one_task_per_case", "batched"):
        for k in ("trivial", "trim"):
            out[f"overhead_{k}_{mode}_per_case_s"] = (out[f"dask_{k}_{mode}_s"] - out[f"seq_{k}_s"] / workers) / n
    return out


def flutter_cases(n: int):
    alts = np.linspace(6000.0, 11000.0, 25)
    masses = np.linspace(2.0e5, 2.6e5, 40)
    cases = [{"altitude": float(h), "mass.mass_kg": float(m)} for m in masses for h in alts]
    return cases[:n] if n <= len(cases) else cases


def bench_flutter(ac, n: int, speeds: str):
    from dask.distributed import Client, LocalCluster

    cases = flutter_cases(n)
    opts = {"speeds": speeds}
    out = {"n_cases": len(cases), "speeds": speeds}
    for w in (1, 2):
        cpu0 = time.process_time()
        out[f"threads_{w}_s"], df = timed(
            lambda: study.run(ac, cases, "flutter", executor=concurrent.futures.ThreadPoolExecutor(w), options=opts))
        out[f"threads_{w}_cpu_s"] = time.process_time() - cpu0
        out[f"threads_{w}_parallelism"] = out[f"threads_{w}_cpu_s"] / out[f"threads_{w}_s"]
        out[f"threads_{w}_failed"] = int(df.error_type.notna().sum())
    out["threads_speedup"] = out["threads_1_s"] / out["threads_2_s"]
    for w in (1, 2):
        with LocalCluster(n_workers=w, processes=True, threads_per_worker=1, dashboard_address=None) as cl, \
                Client(cl) as client:
            study.run(ac, cases[:4], "flutter", executor=client, options=opts)  # warm-up
            out[f"dask_{w}_s"], _ = timed(lambda: study.run(ac, cases, "flutter", executor=client, options=opts))
    out["dask_speedup"] = out["dask_1_s"] / out["dask_2_s"]
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", help="write the numbers to this file")
    p.add_argument("--quick", action="store_true", help="small sizes (a smoke run, not a measurement)")
    p.add_argument("--only", choices=("a", "b", "c"), action="append", help="run only these parts")
    args = p.parse_args()
    parts = set(args.only or ("a", "b", "c"))
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    ac = flexair.Aircraft.from_file(TRANSPORT)
    res = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": f"{platform.machine()}, {cores} cores, load average {os.getloadavg()}",
        "python": platform.python_version(),
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
    }
    if "a" in parts:
        res["trims"] = r = bench_trims(ac, 500 if args.quick else 10_000, cores)
        print(f"(a) {r['n_cases']} trims ({r['failed_cases']} failed): single {r['single_trim_s_mean'] * 1e3:.3f} ms "
              f"(median {r['single_trim_s_median'] * 1e3:.3f}), ideal {r['ideal_s']:.2f} s on {cores} cores, "
              f"threads {r['wall_threads_s']:.2f} s: ratio {r['ratio']:.3f} (target <= 1.3); CPU time "
              f"{r['cpu_threads_s']:.2f} s ({r['cpu_ratio']:.3f} x the trims' own, parallelism {r['parallelism']:.2f}); "
              f"one case per task {r['wall_threads_one_case_per_task_s']:.2f} s (ratio {r['ratio_one_case_per_task']:.3f}, "
              f"CPU {r['cpu_ratio_one_case_per_task']:.3f} x); "
              f"bare trims on {cores} threads {r['wall_bare_trims_threads_s']:.2f} s (ratio {r['ratio_bare_trims']:.3f}, "
              f"CPU {r['cpu_ratio_bare_trims']:.3f} x); "
              f"one-thread study {r['one_thread_study_per_case_s'] * 1e3:.3f} ms/case", flush=True)
    if "b" in parts:
        res["dask_overhead"] = r = bench_dask_overhead(ac, 200 if args.quick else 2000, 2)
        for mode in ("one_task_per_case", "batched"):
            print(f"(b) Dask 2 processes, {r['n_cases']} cases, {mode} ({r[mode + '_batch_size']} per task): "
                  f"trivial {r['dask_trivial_' + mode + '_s']:.2f} s (sequential {r['seq_trivial_s']:.3f} s) -> "
                  f"{r['overhead_trivial_' + mode + '_per_case_s'] * 1e3:.3f} ms/case; "
                  f"trim {r['dask_trim_' + mode + '_s']:.2f} s (sequential {r['seq_trim_s']:.2f} s) -> "
                  f"{r['overhead_trim_' + mode + '_per_case_s'] * 1e3:.3f} ms/case (target < 2 ms)", flush=True)
    if "c" in parts:
        res["flutter"] = r = bench_flutter(ac, 20 if args.quick else 1000, "170:250:20")
        print(f"(c) flutter study, {r['n_cases']} cases x speeds {r['speeds']}: threads 1 -> 2: "
              f"{r['threads_1_s']:.2f} s -> {r['threads_2_s']:.2f} s (x{r['threads_speedup']:.2f}; CPU "
              f"{r['threads_1_cpu_s']:.2f} s -> {r['threads_2_cpu_s']:.2f} s, parallelism {r['threads_1_parallelism']:.2f} -> "
              f"{r['threads_2_parallelism']:.2f}); "
              f"Dask 1 -> 2 processes: {r['dask_1_s']:.2f} s -> {r['dask_2_s']:.2f} s (x{r['dask_speedup']:.2f})",
              flush=True)
    res["load_average_end"] = os.getloadavg()
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    return res


if __name__ == "__main__":
    main()
