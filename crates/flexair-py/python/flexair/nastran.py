"""Nastran import from Python: ``from_nastran`` writes the clamped aircraft file that
``flexair import nastran`` writes, from an F06 listing or from OP2/BDF files read with pyNastran
(the optional extra ``flexair[nastran]``). docs/nastran.md describes the mapping.

Both routes end in the same Rust code (``flexair_core::nastran::import``): the modes, grid
positions and options below are handed to it unchanged, so for the same data the file is the
same byte for byte (tested: ``tests/python/test_nastran.py``).
"""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence

from . import _flexair
from ._errors import InputError

__all__ = ["from_nastran", "modes_from_op2", "grid_positions_from_bdf"]


def _need_pynastran(what: str):
    try:
        import pyNastran  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"flexair.nastran.from_nastran({what}=...) needs pyNastran: "
            "pip install 'flexair[nastran]' (or pip install pyNastran)"
        ) from e


def modes_from_op2(op2: Any, subcase: Optional[int] = None):
    """The real eigenvalue rows and eigenvectors of a pyNastran ``OP2`` object (or any object
    with its ``eigenvalues`` and ``eigenvectors`` dicts): ``(rows, vectors)`` with rows
    ``(mode, extraction_order, eigenvalue, radians, cycles, generalized_mass,
    generalized_stiffness)`` and vectors ``(mode, [(grid, [T1, T2, T3, R1, R2, R3]), ...])``
    of the grid points (type G). ``subcase``: the eigenvectors' subcase key when there are
    several."""
    if not getattr(op2, "eigenvalues", None):
        raise InputError("op2: the OP2 file holds no real eigenvalue table (LAMA)")
    if len(op2.eigenvalues) != 1:
        raise InputError(
            f"op2: {len(op2.eigenvalues)} eigenvalue tables ({list(op2.eigenvalues)}); "
            "several subcases are not supported"
        )
    lama = next(iter(op2.eigenvalues.values()))
    rows = [
        (
            int(lama.mode[i]),
            int(lama.extraction_order[i]),
            float(lama.eigenvalues[i]),
            float(lama.radians[i]),
            float(lama.cycles[i]),
            float(lama.generalized_mass[i]),
            float(lama.generalized_stiffness[i]),
        )
        for i in range(len(lama.mode))
    ]
    vectors = []
    evs = getattr(op2, "eigenvectors", None) or {}
    if evs:
        if subcase is None:
            if len(evs) != 1:
                raise InputError(
                    f"op2: eigenvectors of {len(evs)} subcases ({list(evs)}); give subcase="
                )
            ev = next(iter(evs.values()))
        else:
            if subcase not in evs:
                raise InputError(f"op2: no eigenvectors of subcase {subcase} (have {list(evs)})")
            ev = evs[subcase]
        modes = getattr(ev, "modes", None)
        if modes is None:
            modes = ev._times
        ids = ev.node_gridtype[:, 0]
        types = ev.node_gridtype[:, 1]
        for j, mode in enumerate(modes):
            vectors.append(
                (
                    int(mode),
                    [
                        (int(ids[g]), [float(v) for v in ev.data[j, g, :6]])
                        for g in range(len(ids))
                        if int(types[g]) == 1  # grid points; scalar and extra points skipped
                    ],
                )
            )
    return rows, vectors


def grid_positions_from_bdf(bdf: Any) -> dict:
    """``{grid: [x, y, z]}`` in the basic system of every GRID of a pyNastran ``BDF`` object (or a
    BDF file name, read with ``xref=True``)."""
    if isinstance(bdf, (str, os.PathLike)):
        _need_pynastran("bdf")
        from pyNastran.bdf.bdf import read_bdf

        bdf = read_bdf(os.fspath(bdf), xref=True, debug=None)
    return {int(nid): [float(x) for x in node.get_position()] for nid, node in bdf.nodes.items()}


def from_nastran(
    out,
    *,
    f06=None,
    op2=None,
    bdf=None,
    op4=None,
    op4_name: str = "QHH",
    mkaero: Optional[Sequence[tuple]] = None,
    grids: Optional[Sequence[int]] = None,
    grid_xyz: Optional[Mapping[int, Sequence[float]]] = None,
    refc: Optional[float] = None,
    rigid_modes: Optional[int] = None,
    damping: float = 0.0,
    symmetry: str = "symmetric",
    basic_frame: str = "structural",
    name: Optional[str] = None,
    subcase: Optional[int] = None,
) -> dict:
    """Write a clamped flexair aircraft file ``out`` from Nastran results; the Python twin of
    ``flexair import nastran`` (same options, same file for the same data).

    - Modes: ``f06=`` (a SOL 103 listing, parsed by flexair) or ``op2=`` (an OP2 file name or a
      pyNastran ``OP2`` object: its LAMA eigenvalue table and eigenvectors).
    - Grid positions (basic frame, m): ``bdf=`` (a BDF file name or a pyNastran ``BDF``: its
      GRID cards) and/or ``grid_xyz={id: (x, y, z)}`` (these win). ``grids``: the grids kept as
      points (default: every grid of the eigenvectors with a position); each needs a position.
    - Aerodynamics: ``op4=`` (OUTPUT4 file of the complex QHH, matrix ``op4_name``),
      ``mkaero=[(mach, [k1, k2, ...]), ...]`` in the order of the matrices (Nastran's
      k = omega c / 2V, written unchanged), ``refc=`` REFC of the AERO card (flexair's
      semichord is refc / 2). With ``bdf=``, a missing ``refc`` is the AERO card's REFC, and a
      missing ``mkaero`` the reduced frequencies of the BDF's MKAERO1 card when it is the only
      one and has a single Mach number (otherwise the order of the QHH matrices is not known
      here: give ``mkaero``).
    - ``rigid_modes`` (default: the leading modes below 0.1 Hz), ``damping``, ``symmetry``,
      ``basic_frame`` (``"structural"``: x aft, y right, z up; or ``"body"``), ``name``
      (default: the F06/OP2 file's stem).

    Returns ``{"out", "modes", "rigid_dropped", "points", "gaf", "inline_reason"}`` (``gaf``:
    ``"none"``, ``"referenced"`` or ``"inline"``). Errors: ``ConfigError`` with the file and line
    (a missing grid, no eigenvalue table, a QHH of the wrong size or name), ``InputError``
    (options), ``FileError``.
    """
    if (f06 is None) == (op2 is None):
        raise InputError("from_nastran: give exactly one of f06= and op2=")
    positions: dict = {}
    positions_source = None
    if bdf is not None:
        _need_pynastran("bdf")
        bdf_name = os.fspath(bdf) if isinstance(bdf, (str, os.PathLike)) else "the BDF"
        model = bdf
        if isinstance(bdf, (str, os.PathLike)):
            from pyNastran.bdf.bdf import read_bdf

            model = read_bdf(os.fspath(bdf), xref=True, debug=None)
        positions.update(grid_positions_from_bdf(model))
        positions_source = f"the GRID cards of {bdf_name}"
        if refc is None and getattr(model, "aero", None) is not None:
            refc = float(model.aero.cref)
        cards = list(getattr(model, "mkaeros", []))
        if mkaero is None and op4 is not None and len(cards) == 1 and len(cards[0].machs) == 1:
            mkaero = [(float(cards[0].machs[0]), [float(k) for k in cards[0].reduced_freqs])]
    if grid_xyz:
        for gid, p in grid_xyz.items():
            positions[int(gid)] = [float(x) for x in p]
        if positions_source is not None:
            positions_source += " and grid_xyz="
    kwargs: dict = {}
    if op2 is not None:
        src = "the OP2 object"
        if isinstance(op2, (str, os.PathLike)):
            _need_pynastran("op2")
            from pyNastran.op2.op2 import read_op2

            src = os.fspath(op2)
            op2 = read_op2(src, build_dataframe=False, debug=None)
        rows, vectors = modes_from_op2(op2, subcase)
        kwargs.update(eigenvalues=rows, eigenvectors=vectors, modes_source=src)
        if name is None and src != "the OP2 object":
            name = os.path.splitext(os.path.basename(src))[0]
    else:
        kwargs["f06"] = os.fspath(f06)
    return _flexair._import_nastran(
        os.fspath(out),
        grid_positions=positions,
        positions_source=positions_source,
        grids=None if grids is None else [int(g) for g in grids],
        op4=None if op4 is None else os.fspath(op4),
        op4_name=op4_name,
        mkaero=None if mkaero is None else [(float(m), [float(k) for k in ks]) for m, ks in mkaero],
        refc=None if refc is None else float(refc),
        rigid_modes=rigid_modes,
        damping=float(damping),
        symmetry=symmetry,
        basic_frame=basic_frame,
        name=name,
        **kwargs,
    )
