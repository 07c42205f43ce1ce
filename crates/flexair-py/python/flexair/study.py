"""Studies: one flexair task over many cases, on local threads, any executor or a Dask cluster.

``run(aircraft, cases, task, executor=None, out=None, resume=False, progress=False,
options=None)`` applies each case (conditions such as ``airspeed``, ``altitude``, ``mach`` and
parameter paths such as ``mass.mass_kg``) to one aircraft, runs the task ("trim",
"linearize", "flutter", "simulate", "gust" or a callable) and returns a pandas DataFrame with
one row per case, in the order of ``cases``: ``case_id``, the case's own columns, the task's
result columns, then ``error_type`` and ``error`` (None on success). A failing case records its
error and never stops the study. The table can be written to Parquet (pyarrow) or JSON Lines,
and ``resume=True`` reruns only the cases missing (or failed) in an existing output.

``run_file("study.toml", executor=None, ...)`` runs the study file of ``flexair study``
(docs/studies.md) on any executor, a Dask cluster included; ``read_study`` returns what it
runs (aircraft path, cases, task, options).

This module is pure Python over the extension: the Rust calls release the GIL, so the default
thread pool runs cases in parallel. Cases go to the executor in batches (several per task) to
spread the cost of a task (a future; for Dask, scheduler messages). Workers (threads of one
process share them) keep the models they built in a module-level cache keyed by the SHA-256 of
the pickled aircraft and the parameters of the case. See docs/python.md, section "Studies", for the columns of each task.

pandas is required; pyarrow (Parquet), tqdm (progress bar) and dask.distributed are optional
and imported only when used.
"""

from __future__ import annotations

import collections
import concurrent.futures
import hashlib
import json
import math
import os
import pickle
import sys
import threading
from typing import Any, Callable, Mapping, Sequence

from ._errors import InputError, TrimError
from ._flexair import Aircraft

__all__ = ["run", "run_file", "read_study", "read_results", "TASKS"]

_TRIM_KEYS = (
    "airspeed",
    "altitude",
    "gamma_deg",
    "bank_deg",
    "turn_rate_deg_s",
    "load_factor",
    "sideslip_deg",
    "eas",
    "mach",
    "heading_deg",
    "wind_n",
    "environment",
)
_SIM_KEYS = (
    "duration",
    "dt",
    "solver",
    "inputs",
    "log_every",
    "rtol",
    "atol",
    "force",
)
_FLUTTER_KEYS = (
    "altitude",
    "speeds",
    "mach",
    "clamped",
    "open_loop",
    "method",
    "gain_sweep",
    "law",
    "worst_case",
    "tolerance",
    "threads",
    "eigensolver",
    "strict",
    "environment",
    "wind_n",
)
_GUST_KEYS = (
    "airspeed",
    "altitude",
    "eas",
    "mach",
    "gradients",
    "amplitude_m_s",
    "design",
    "cs25",
    "lateral",
    "duration",
    "dt",
    "solver",
    "start",
    "threads",
    "environment",
    "wind_n",
)
# Keyword arguments each built-in task accepts (in a case or in `options`), besides "outputs"
# (trim, linearize, simulate: the outputs reported as columns).
TASKS: dict[str, tuple[str, ...]] = {
    "trim": _TRIM_KEYS,
    "linearize": _TRIM_KEYS,
    "simulate": _TRIM_KEYS + _SIM_KEYS,
    "flutter": _FLUTTER_KEYS,
    "gust": _GUST_KEYS,
}
# Outputs reported by trim, linearize and simulate unless options["outputs"] names others
# (those the aircraft lacks are left out).
DEFAULT_OUTPUTS = ("alpha", "beta", "theta", "nz", "mach", "qbar", "eas")


# ---------------------------------------------------------------------------------------------
# Worker side: model cache and one case.

_CACHE_SIZE = 64
_cache: "collections.OrderedDict[Any, Aircraft]" = collections.OrderedDict()
_cache_lock = threading.Lock()


def _cached(key, build: Callable[[], Aircraft]) -> Aircraft:
    with _cache_lock:
        ac = _cache.get(key)
        if ac is not None:
            _cache.move_to_end(key)
            return ac
    ac = build()  # outside the lock: other threads go on (two may build the same model once)
    with _cache_lock:
        _cache[key] = ac
        _cache.move_to_end(key)
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    return ac


def _model(blob: bytes, base_hash: str, params: Mapping[str, float]) -> Aircraft:
    """The aircraft of `blob` (a pickled Aircraft whose SHA-256 is `base_hash`) with `params`
    set, from this process's cache when an equal model was built before."""
    base = _cached(base_hash, lambda: pickle.loads(blob))
    if not params:
        return base
    # the exact values (float.hex tells -0.0 from 0.0); a tuple key, hashed by the dict itself,
    # costs less per case than a digest of a JSON text
    key = (base_hash, tuple(sorted((k, float(v).hex()) for k, v in params.items())))
    return _cached(key, lambda: base.with_params(dict(params)))


_PLAIN = (float, int, bool, str, type(None))


def _scalar(v: Any) -> Any:
    if type(v) in _PLAIN:  # the common case, first
        return v
    if hasattr(v, "item") and callable(v.item):  # numpy scalars
        try:
            v = v.item()
        except (ValueError, TypeError):
            pass
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    raise TypeError(f"result values must be scalars (bool, int, float, str or None), got {type(v).__name__}")


def _outputs(ac: Aircraft, values: Mapping[str, float], wanted) -> dict[str, Any]:
    # (`ac.output_names` builds a list: read only for the error message.)
    chosen = DEFAULT_OUTPUTS if wanted is None else wanted
    row = {}
    for n in chosen:
        if n in values:
            row[f"output.{n}"] = values[n]
        elif wanted is not None:
            raise InputError(f"options['outputs']: unknown output {n!r} (the aircraft has {list(ac.output_names)[:8]}...)")
    return row


def _trim_row(ac: Aircraft, op, wanted) -> dict[str, Any]:
    row: dict[str, Any] = {
        "converged": True,
        "iterations": op.iterations,
        "residual_norm": op.residual_norm,
    }
    for n, v in op.inputs.items():
        row[f"input.{n}"] = v
    row.update(_outputs(ac, op.outputs, wanted))
    return row


def _trim(ac: Aircraft, kw: dict[str, Any]):
    return ac.trim(**{k: kw[k] for k in _TRIM_KEYS if k in kw})


def _task_trim(ac, kw, wanted):
    return _trim_row(ac, _trim(ac, kw), wanted)


def _task_linearize(ac, kw, wanted):
    op = _trim(ac, kw)
    row = _trim_row(ac, op, wanted)
    lin = ac.linearize(op)
    modes = lin.modes
    re = [m["re"] for m in modes]
    row["n_states"] = len(lin.state_names)
    row["n_unstable"] = sum(1 for r in re if r > 0.0)
    row["max_real_eig"] = max(re) if re else None
    damped = [m["damping_ratio"] for m in modes if m["im"] != 0.0]
    row["min_damping_ratio"] = min(damped) if damped else None
    seen = set()
    for m in modes:
        if m["im"] < 0.0 or m["mode"] in seen:
            continue
        seen.add(m["mode"])
        row[f"mode.{m['mode']}.frequency_hz"] = m["frequency_hz"]
        row[f"mode.{m['mode']}.damping_ratio"] = m["damping_ratio"]
    return row


def _task_simulate(ac, kw, wanted):
    op = _trim(ac, kw)
    res = ac.simulate(start=op, **{k: kw[k] for k in _SIM_KEYS if k in kw})
    s = res.summary
    row = {
        "steps": s["steps"],
        "final_time": s["final_time"],
        "nz_min": s["nz_min"],
        "nz_max": s["nz_max"],
    }
    row.update({f"final.{k}": v for k, v in _outputs(ac, res.final_outputs, wanted).items()})
    return row


def _task_flutter(ac, kw, wanted):
    if "altitude" not in kw:
        raise InputError("flutter: every case (or options) needs an 'altitude'")
    kw = {k: kw[k] for k in _FLUTTER_KEYS if k in kw}
    kw.setdefault("threads", 1)
    r = ac.flutter(**kw)
    return {
        "flutter_speed": r.flutter_speed,
        "flutter_mach": r.flutter_mach,
        "flutter_frequency_hz": r.flutter_frequency_hz,
        "flutter_gain": r.flutter_gain,
        "flutter_mode": r.mode,
        "divergence_speed": r.divergence_speed,
        "n_onsets": len(r.onsets),
        "n_points": len(r),
    }


def _task_gust(ac, kw, wanted):
    kw = {k: kw[k] for k in _GUST_KEYS if k in kw}
    kw.setdefault("threads", 1)
    d = ac.gust(**kw)
    nz = d["nz"]
    row = {
        "n_cases": len(d["cases"]),
        "nz_max": nz["max"],
        "nz_min": nz["min"],
        "nz_gradient_m_max": nz.get("gradient_m_max"),
        "nz_gradient_m_min": nz.get("gradient_m_min"),
    }
    for st in sorted(d["stations"]):
        for comp in sorted(d["stations"][st]):
            e = d["stations"][st][comp]
            row[f"load.{st}.{comp}.max"] = e["max"]
            row[f"load.{st}.{comp}.min"] = e["min"]
    return row


_BUILTIN = {
    "trim": _task_trim,
    "linearize": _task_linearize,
    "simulate": _task_simulate,
    "flutter": _task_flutter,
    "gust": _task_gust,
}


def _run_case(blob, base_hash, task, conditions, params, options):
    """One case on a worker: (result columns, error_type, error). Never raises an Exception."""
    kw = dict(options)
    wanted = kw.pop("outputs", None)
    kw.update(conditions)
    try:
        ac = _model(blob, base_hash, params)
        if callable(task):
            out = task(ac, **kw)
            if not isinstance(out, Mapping):
                raise TypeError(f"the task returned {type(out).__name__}, expected a dict of scalars")
        else:
            out = _BUILTIN[task](ac, kw, wanted)
        return {str(k): _scalar(v) for k, v in out.items()}, None, None
    except Exception as e:  # noqa: BLE001 (a failing case is recorded, never raised)
        cols: dict[str, Any] = {}
        if isinstance(e, TrimError) and task in ("trim", "linearize", "simulate"):
            cols = {"converged": False, "iterations": e.iterations, "residual_norm": e.residual_norm}
        return cols, type(e).__name__, str(e)


def _run_batch(blob, base_hash, task, items, options):
    """Several cases in one Dask task: [(columns, error_type, error), ...] in the order of
    `items` ((conditions, params) pairs). Never raises an Exception."""
    return [_run_case(blob, base_hash, task, c, p, options) for c, p in items]


# ---------------------------------------------------------------------------------------------
# Client side.

# Cases per task, for every executor (threads, concurrent.futures, Dask): None chooses it from
# the study size and the number of worker threads (_batch_size); 1 submits one task per case.
_BATCH: int | None = None
# Auto batches: about this many tasks per worker thread (load balance, progress), and at most
# _BATCH_MAX cases per task.
_TASKS_PER_THREAD = 8
_BATCH_MAX = 64


def _batch_size(n: int, threads: int) -> int:
    """Cases per task for `n` cases on `threads` worker threads: about _TASKS_PER_THREAD
    tasks per thread, at most _BATCH_MAX cases per task (_BATCH overrides)."""
    if _BATCH is not None:
        return max(1, int(_BATCH))
    return max(1, min(_BATCH_MAX, n // (max(threads, 1) * _TASKS_PER_THREAD)))


def _dask_batch(client, n: int) -> int:
    """Cases per Dask task. A Dask task costs about a millisecond of scheduler, client and
    worker time (serialisation, messages, bookkeeping), more than a cheap case (a trim is
    ~0.3 ms): cases are sent in batches so that each thread still gets about
    _TASKS_PER_THREAD tasks."""
    try:
        threads = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
    except Exception:  # noqa: BLE001 (an executor look-alike without scheduler_info)
        threads = 1
    return _batch_size(n, threads)


def _is_dask(executor) -> bool:
    return (
        not isinstance(executor, concurrent.futures.Executor)
        and hasattr(executor, "submit")
        and (hasattr(executor, "gather") or hasattr(executor, "scheduler_info"))
    )


def _case_list(cases) -> list[dict[str, Any]]:
    if hasattr(cases, "to_dict") and hasattr(cases, "columns"):  # a pandas DataFrame
        records = cases.to_dict("records")
        out = []
        for r in records:  # a NaN cell is "not set" (ragged grids)
            r = {str(k): _plain(v) for k, v in r.items()}
            out.append({k: v for k, v in r.items() if not _is_missing(v)})
        return out
    out = []
    for i, c in enumerate(cases):
        if not isinstance(c, Mapping):
            raise InputError(f"cases[{i}]: expected a dict of conditions and parameter paths, got {type(c).__name__}")
        out.append({str(k): _plain(v) for k, v in c.items()})
    return out


def _split(case: dict[str, Any], param_paths: set, task, i: int):
    conditions, params = {}, {}
    allowed = None if callable(task) else set(TASKS[task]) | {"outputs"}
    for k, v in case.items():
        if "." in k or k in param_paths:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InputError(f"cases[{i}][{k!r}]: a parameter path takes a number, got {v!r}")
            params[k] = float(v)
        elif allowed is not None and k not in allowed:
            raise InputError(
                f"cases[{i}]: {k!r} is neither a parameter path of the aircraft nor a condition of "
                f"task {task!r} (accepted: {', '.join(TASKS[task])})"
            )
        else:
            conditions[k] = v
    return conditions, params


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple, dict)) or isinstance(b, (list, tuple, dict)):
        return json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)
    return a == b


def _plain(v: Any) -> Any:
    """A value read back from a table as plain Python (numpy scalars and arrays included)."""
    return v.tolist() if hasattr(v, "tolist") and callable(v.tolist) else v


def _is_missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _previous(out, cases, input_keys) -> dict[int, dict[str, Any]]:
    """Rows of an existing output that match a case (same case_id, same case values, no other
    input set: `input_keys` are the parameter paths and conditions) and succeeded."""
    if out is None or not os.path.exists(out):
        return {}
    df = read_results(out)
    if "case_id" not in df.columns:
        return {}
    keep = {}
    for rec in df.to_dict("records"):
        rec = {k: _plain(v) for k, v in rec.items()}
        i = rec.get("case_id")
        if not isinstance(i, int) or not 0 <= i < len(cases) or not _is_missing(rec.get("error_type")):
            continue
        case = cases[i]
        extra = [k for k in rec if k in input_keys and k not in case and not _is_missing(rec[k])]
        if not extra and all(k in rec and _same(rec[k], v) for k, v in case.items()):
            keep[i] = rec
    return keep


class _Counter:
    def __init__(self, total):
        self.total, self.n = total, 0

    def update(self, k=1):
        self.n += k
        sys.stderr.write(f"\rflexair.study: {self.n}/{self.total}")
        if self.n >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def close(self):
        pass


def _bar(total):
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return _Counter(total)
    return tqdm(total=total, desc="flexair.study")


def _table(cases, results: dict[int, tuple], previous: dict[int, dict]):
    import pandas as pd

    # Column order: first appearance (dicts keep insertion order; sets make the look-ups cheap
    # for studies of many thousands of rows).
    in_cols = list(dict.fromkeys(k for c in cases for k in c))
    seen = set(in_cols) | {"case_id", "error_type", "error"}
    res_cols: list[str] = []
    rows = []
    for i, case in enumerate(cases):
        if i in results:
            cols, et, msg = results[i]
            row = {"case_id": i, **case, **cols, "error_type": et, "error": msg}
        elif i in previous:
            row = previous[i]
        else:
            continue  # not run (interrupted study): left out, resume runs it
        rows.append(row)
        for k in row:
            if k not in seen:
                seen.add(k)
                res_cols.append(k)
    columns = ["case_id"] + in_cols + res_cols + ["error_type", "error"]
    records = [[r.get(k) for k in columns] for r in rows]
    df = pd.DataFrame.from_records(records, columns=columns)
    for k in ("error_type", "error"):
        df[k] = df[k].astype(object).where(df[k].notna(), None)
    return df


def _write(df, out) -> None:
    out = os.fspath(out)
    if out.endswith(".parquet"):
        try:
            import pyarrow  # noqa: F401
        except ImportError as e:
            raise ImportError(
                f"writing {out!r} needs pyarrow (pip install pyarrow), or use a .jsonl output ({e})"
            ) from e
        tmp = out + ".tmp"
        df.to_parquet(tmp, engine="pyarrow", index=False)
    elif out.endswith(".jsonl"):
        tmp = out + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            for rec in df.to_dict("records"):
                rec = {k: (None if _is_missing(v) else _plain(v)) for k, v in rec.items()}
                f.write(json.dumps(rec, allow_nan=False) + "\n")
    else:
        raise InputError(f"out={out!r}: expected a .parquet or .jsonl file name")
    os.replace(tmp, out)


def read_results(path):
    """The table a study wrote (`.parquet` or `.jsonl`) as a pandas DataFrame."""
    import pandas as pd

    path = os.fspath(path)
    if path.endswith(".parquet"):
        try:
            import pyarrow  # noqa: F401
        except ImportError as e:
            raise ImportError(f"reading {path!r} needs pyarrow (pip install pyarrow) ({e})") from e
        df = pd.read_parquet(path, engine="pyarrow")
    elif path.endswith(".jsonl"):
        columns: list[str] = []
        records = []
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.strip():
                    rec = json.loads(line)
                    records.append(rec)
                    for k in rec:
                        if k not in columns:
                            columns.append(k)
        df = pd.DataFrame.from_records([[r.get(k) for k in columns] for r in records], columns=columns)
    else:
        raise InputError(f"{path!r}: expected a .parquet or .jsonl file name")
    for k in ("error_type", "error"):
        if k in df.columns:
            df[k] = df[k].astype(object).where(df[k].notna(), None)
    return df


def run(
    aircraft,
    cases,
    task,
    executor=None,
    out=None,
    resume: bool = False,
    progress: bool = False,
    options: Mapping[str, Any] | None = None,
):
    """Run `task` over `cases` and return a pandas DataFrame, one row per case in order
    (docs/python.md, "Studies")."""
    import pandas  # noqa: F401  (required: fail before any work)

    if not isinstance(aircraft, Aircraft):
        aircraft = Aircraft.from_file(os.fspath(aircraft))
    if not callable(task) and task not in _BUILTIN:
        raise InputError(f"task={task!r}: expected one of {', '.join(_BUILTIN)} or a callable(aircraft, **conditions) -> dict")
    options = dict(options or {})
    if not callable(task):
        bad = [k for k in options if k not in TASKS[task] and k != "outputs"]
        if bad:
            raise InputError(f"options: {bad} not accepted by task {task!r} (accepted: {', '.join(TASKS[task])}, outputs)")
    if out is not None:
        out = os.fspath(out)
        if not (out.endswith(".parquet") or out.endswith(".jsonl")):
            raise InputError(f"out={out!r}: expected a .parquet or .jsonl file name")
        if out.endswith(".parquet"):
            try:
                import pyarrow  # noqa: F401
            except ImportError as e:
                raise ImportError(f"out={out!r} needs pyarrow (pip install pyarrow), or use a .jsonl output ({e})") from e

    cases = _case_list(cases)
    param_paths = {p["path"] for p in aircraft.params()}
    split = [_split(c, param_paths, task, i) for i, c in enumerate(cases)]
    input_keys = param_paths | (set() if callable(task) else set(TASKS[task]))
    previous = _previous(out, cases, input_keys) if resume else {}
    todo = [i for i in range(len(cases)) if i not in previous]

    blob = pickle.dumps(aircraft)
    base_hash = hashlib.sha256(blob).hexdigest()
    results: dict[int, tuple] = {}

    try:
        if todo and _is_dask(executor):
            client = executor
            # hash=False: a key of its own per run (with the content hash as key, a second run on the
            # same client could share the key of a finished run, whose release then cancels it)
            [blob_f] = client.scatter([blob], broadcast=True, hash=False)
            size = _dask_batch(client, len(todo))
            batches = [todo[j : j + size] for j in range(0, len(todo), size)]
            futures = [
                client.submit(_run_batch, blob_f, base_hash, task, [split[i] for i in b], options, pure=False)
                for b in batches
            ]
            if progress:
                from distributed import progress as dask_progress

                dask_progress(futures)
            for b, rs in zip(batches, client.gather(futures)):
                for i, r in zip(b, rs):
                    results[i] = tuple(r)
        elif todo:
            own = executor is None
            pool = concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) if own else executor
            try:
                workers = getattr(pool, "_max_workers", None) or os.cpu_count() or 1
                size = _batch_size(len(todo), workers)
                batches = [todo[j : j + size] for j in range(0, len(todo), size)]
                fut = {
                    pool.submit(_run_batch, blob, base_hash, task, [split[i] for i in b], options): b
                    for b in batches
                }
                bar = _bar(len(todo)) if progress else None
                for f in concurrent.futures.as_completed(fut):
                    for i, r in zip(fut[f], f.result()):
                        results[i] = r
                    if bar is not None:
                        bar.update(len(fut[f]))
                if bar is not None:
                    bar.close()
            finally:
                if own:
                    pool.shutdown(wait=False, cancel_futures=True)
    finally:
        table = _table(cases, results, previous)
        if out is not None:
            _write(table, out)
    return table


# ---------------------------------------------------------------------------------------------
# Study files (the format of `flexair study STUDY.toml`, docs/studies.md).

_STUDY_KEYS = ("aircraft", "task", "options", "grid", "cases")


def read_study(path) -> dict[str, Any]:
    """The study file at `path` as the arguments of `run`: a dict with ``aircraft`` (the
    aircraft file, resolved against the study file's folder), ``task``, ``options`` and
    ``cases`` (each ``[[cases]]`` entry combined with every ``[grid]`` point, the first grid
    key varying slowest; the grid alone or the cases alone when only one is given), the cases
    `flexair study` runs from the same file."""
    import itertools

    try:
        import tomllib
    except ImportError:  # Python < 3.11
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ImportError as e:
            raise ImportError("reading a study file needs Python >= 3.11 or the tomli package") from e
    path = os.fspath(path)
    with open(path, "rb") as f:
        try:
            doc = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise InputError(f"{path}: TOML syntax error: {e}") from e
    unknown = [k for k in doc if k not in _STUDY_KEYS]
    if unknown:
        raise InputError(f"{path}: {unknown[0]}: unknown key (expected {', '.join(_STUDY_KEYS)})")
    for k in ("aircraft", "task"):
        if not isinstance(doc.get(k), str) or not doc.get(k):
            raise InputError(f"{path}: {k}: missing or not a string")
    grid = doc.get("grid", {})
    cases = doc.get("cases", [])
    options = doc.get("options", {})
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise InputError(f"{path}: grid: expected a table of non-empty arrays")
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise InputError(f"{path}: cases: expected an array of tables ([[cases]])")
    if not isinstance(options, dict):
        raise InputError(f"{path}: options: expected a table of task keywords")
    if "grid" not in doc and not cases:
        raise InputError(f"{path}: no cases: give a [grid] and/or [[cases]]")
    for i, c in enumerate(cases):
        both = [k for k in c if k in grid]
        if both:
            raise InputError(f"{path}: cases[{i}].{both[0]}: also a [grid] key")
    points = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    combined = [{**c, **g} for c in (cases or [{}]) for g in points]
    aircraft = os.path.join(os.path.dirname(path), doc["aircraft"])
    return {"aircraft": aircraft, "task": doc["task"], "options": options, "cases": combined}


def run_file(path, executor=None, out=None, resume: bool = False, progress: bool = False):
    """Run the study file at `path` (the format of `flexair study`, docs/studies.md) with
    `run`: the same cases, task and options, on `executor` (local threads by default, any
    `concurrent.futures.Executor` or a `dask.distributed.Client`). Returns the DataFrame that
    `flexair study --out` writes (same columns, same values)."""
    s = read_study(path)
    return run(
        s["aircraft"],
        s["cases"],
        s["task"],
        executor=executor,
        out=out,
        resume=resume,
        progress=progress,
        options=s["options"],
    )
