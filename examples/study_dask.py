"""A trim study over a grid on a local Dask cluster, with a trim map.

    python examples/study_dask.py [--out DIR] [--quick]

Trims the example transport over airspeed x altitude x mass (a parameter path,
``mass.mass_kg``) with ``flexair.study.run`` on a ``dask.distributed.LocalCluster`` of two
worker processes (the aircraft travels to the workers pickled; each worker caches the models
it builds). The same study on local threads must give the identical table. Checks: at fixed
altitude and mass the trim angle of attack falls with airspeed, and a heavier aircraft trims
at a higher angle of attack. Writes ``study_trim_map.png`` (alpha and elevator against airspeed,
one line per altitude and mass) and ``study_trims.jsonl`` (the table) to DIR.

The same call runs on any cluster: ``Client("tcp://scheduler:8786")`` in place of the local
one (docs/python.md, *Studies*).
"""

from __future__ import annotations

import numpy as np

import flexair
from flexair import study
from _common import TRANSPORT, check, parse_args, pyplot


def main():
    args = parse_args(__doc__.splitlines()[0])
    from dask.distributed import Client, LocalCluster

    if args.quick:
        speeds, altitudes, masses = (190.0, 220.0, 250.0), (3000.0, 10000.0), (2.2e5, 2.6e5)
    else:
        speeds = tuple(np.arange(180.0, 261.0, 5.0))
        altitudes, masses = (0.0, 3000.0, 6000.0, 10000.0), (2.0e5, 2.3e5, 2.6e5)
    cases = [{"airspeed": v, "altitude": h, "mass.mass_kg": m} for m in masses for h in altitudes for v in speeds]

    ac = flexair.Aircraft.from_file(TRANSPORT)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        df = study.run(ac, cases, "trim", executor=client)
    print(f"{len(df)} cases, {int(df.error_type.notna().sum())} failed")
    out = args.out / "study_trims.jsonl"
    local = study.run(ac, cases, "trim", out=out)  # the same study on local threads, written out
    check(df.equals(local), "the Dask cluster and local threads give identical tables")

    ok = df[df.error_type.isna()]
    for (h, m), g in ok.groupby(["altitude", "mass.mass_kg"]):
        g = g.sort_values("airspeed")
        check(bool(np.all(np.diff(g["output.alpha"].to_numpy()) < 0.0)),
              f"alpha falls with airspeed at {h:.0f} m, {m:.0f} kg")
    light, heavy = (ok[ok["mass.mass_kg"] == m].set_index(["altitude", "airspeed"]) for m in (masses[0], masses[-1]))
    both = light.index.intersection(heavy.index)
    check(len(both) > 0 and bool(np.all(heavy.loc[both, "output.alpha"] > light.loc[both, "output.alpha"])),
          "the heavier aircraft trims at a higher angle of attack")

    plt = pyplot()
    fig, (ax_a, ax_e) = plt.subplots(1, 2, figsize=(12, 5))
    for (h, m), g in ok.groupby(["altitude", "mass.mass_kg"]):
        g = g.sort_values("airspeed")
        label = f"{h / 1000:.0f} km, {m / 1000:.0f} t"
        ax_a.plot(g["airspeed"], np.degrees(g["output.alpha"]), marker=".", label=label)
        ax_e.plot(g["airspeed"], np.degrees(g["input.elevator"]), marker=".", label=label)
    ax_a.set_ylabel("trim angle of attack (deg)")
    ax_e.set_ylabel("trim elevator (deg)")
    for ax in (ax_a, ax_e):
        ax.set_xlabel("true airspeed (m/s)")
        ax.grid(True)
    ax_a.legend(fontsize=7)
    fig.suptitle(f"{ac.name}: trim map ({len(df)} cases on a 2-process LocalCluster)")
    fig.tight_layout()
    path = args.out / "study_trim_map.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path} and {out}")


if __name__ == "__main__":  # Dask's worker processes import this file: run only as a script
    main()
