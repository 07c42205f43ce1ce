"""Envelope pictures of study tables (``flexair.study.run``, ``flexair study``) with matplotlib.

``trim_map(df)``: one axes each for ``output.alpha``, ``input.elevator`` and ``input.throttle``
(those the table has; angles in degrees) over ``airspeed`` (else ``eas``, else ``mach``), one
line per altitude and per set of parameter values. ``flutter_boundary(df)``: ``altitude``
over the onset Mach number (``flutter_mach``) and over the onset true airspeed
(``flutter_speed``), one line per set of parameter values (the mass cases), points sorted by
altitude. The selections are those of ``flexair study --plot`` (the SVG pictures of the CLI).
Failed cases (``error_type`` set) and missing values are left out.

matplotlib is an optional dependency (``pip install flexair[plot]``), imported when a function
is called; the figure is returned (nothing is shown or saved).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

__all__ = ["trim_map", "flutter_boundary", "parameter_columns"]

# Prefixes of the result columns of the built-in tasks (never parameter paths).
_RESULT_PREFIXES = ("input.", "output.", "mode.", "final.", "load.")

TRIM_PANELS = (
    ("output.alpha", "angle of attack", "alpha [deg]", True),
    ("input.elevator", "elevator", "elevator [deg]", True),
    ("input.throttle", "throttle", "throttle [-]", False),
)


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError("flexair.plots needs matplotlib (pip install flexair[plot] or pip install matplotlib)") from e
    return plt


def parameter_columns(df) -> list[str]:
    """The parameter-path columns of a study table (those with a `.` that are not result
    columns such as ``input.NAME`` or ``mode.NAME.frequency_hz``)."""
    return [c for c in df.columns if "." in c and not c.startswith(_RESULT_PREFIXES)]


def _number(v) -> float | None:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _label(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def _groups(df, keys: Sequence[str]) -> list[tuple[str, list[dict[str, Any]]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for rec in df.to_dict("records"):
        et = rec.get("error_type")
        if et is not None and not (isinstance(et, float) and math.isnan(et)):
            continue
        name = ", ".join(f"{k} {_label(rec[k])}" for k in keys)
        out.setdefault(name, []).append(rec)
    return list(out.items())


def trim_map(df, x: str | None = None, by: Sequence[str] | None = None, panels=TRIM_PANELS):
    """A trim map of a trim (or linearize) study table: returns a matplotlib Figure whose axes
    are the `panels` the table has (column, title, y label, in degrees), each with one line per
    group (`by`: default ``altitude`` and the parameter columns) over `x` (default
    ``airspeed``, else ``eas``, else ``mach``), points sorted by x."""
    import numpy as np

    plt = _pyplot()
    if x is None:
        x = next((c for c in ("airspeed", "eas", "mach") if c in df.columns), None)
        if x is None:
            raise ValueError("trim_map: the table has no airspeed, eas or mach column (give x=...)")
    if by is None:
        by = (["altitude"] if "altitude" in df.columns else []) + parameter_columns(df)
    shown = [p for p in panels if p[0] in df.columns]
    if not shown:
        raise ValueError(f"trim_map: the table has none of {[p[0] for p in panels]}")
    x_label = {"airspeed": "true airspeed [m/s]", "eas": "equivalent airspeed [m/s]", "mach": "Mach number [-]"}.get(x, x)
    fig, axes = plt.subplots(len(shown), 1, figsize=(8, 3.2 * len(shown)), squeeze=False)
    groups = _groups(df, list(by))
    for ax, (col, title, y_label, deg) in zip(axes[:, 0], shown):
        for name, rows in groups:
            pts = sorted((
                (xv, yv)
                for xv, yv in ((_number(r[x]), _number(r[col])) for r in rows)
                if xv is not None and yv is not None
            ), key=lambda p: p[0])
            if not pts:
                continue
            xs = np.array([p[0] for p in pts])
            ys = np.array([p[1] for p in pts])
            ax.plot(xs, np.degrees(ys) if deg else ys, marker="o", markersize=3, label=name or col)
        ax.set_title(f"trim map: {title}")
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def flutter_boundary(df, by: Sequence[str] | None = None):
    """The flutter boundary of a flutter study table: returns a matplotlib Figure with the
    altitude over the onset Mach number (``flutter_mach``) and over the onset true airspeed
    (``flutter_speed``), one line per group (`by`: default the parameter columns, the mass
    cases), points sorted by altitude. Cases without an onset are left out."""
    import numpy as np

    plt = _pyplot()
    if "altitude" not in df.columns:
        raise ValueError("flutter_boundary: the table has no altitude column")
    if by is None:
        by = parameter_columns(df)
    shown = [
        (c, t, lab)
        for c, t, lab in (
            ("flutter_mach", "flutter boundary: onset Mach number", "flutter onset Mach number [-]"),
            ("flutter_speed", "flutter boundary: onset true airspeed", "flutter onset true airspeed [m/s]"),
        )
        if c in df.columns
    ]
    if not shown:
        raise ValueError("flutter_boundary: the table has no flutter_mach or flutter_speed column")
    fig, axes = plt.subplots(len(shown), 1, figsize=(8, 3.2 * len(shown)), squeeze=False)
    groups = _groups(df, list(by))
    for ax, (col, title, x_label) in zip(axes[:, 0], shown):
        for name, rows in groups:
            pts = sorted(
                ((xv, hv) for xv, hv in ((_number(r[col]), _number(r["altitude"])) for r in rows) if xv is not None and hv is not None),
                key=lambda p: p[1],
            )
            if not pts:
                continue
            ax.plot(np.array([p[0] for p in pts]), np.array([p[1] for p in pts]), marker="o", markersize=3, label=name or "onset")
        ax.set_title(title)
        ax.set_xlabel(x_label)
        ax.set_ylabel("altitude [m]")
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(fontsize="small")
    fig.tight_layout()
    return fig
