"""Shared command line of the flexair examples (not an example itself).

Every example takes ``--out DIR`` (where its figures go, default ``examples-out`` in the
current directory) and ``--quick`` (short settings, as the test suite runs them; also set by the
environment variable ``FLEXAIR_EXAMPLES_QUICK=1``). Figures are written with matplotlib's
non-interactive Agg backend and never shown.
"""

from __future__ import annotations

import argparse
import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
TRANSPORT = ROOT / "aircraft" / "transport.toml"
TYPICAL_SECTION = ROOT / "tests" / "fixtures" / "typical_section.toml"


def parse_args(description: str) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", default="examples-out", help="folder for the figures (created if missing)")
    p.add_argument(
        "--quick",
        action="store_true",
        default=os.environ.get("FLEXAIR_EXAMPLES_QUICK", "") not in ("", "0"),
        help="short settings (also FLEXAIR_EXAMPLES_QUICK=1), as the test suite runs the examples",
    )
    args = p.parse_args()
    args.out = pathlib.Path(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no window)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def check(condition: bool, message: str) -> None:
    """A physics check of an example: raises (exit status 1) with the message when it fails."""
    if not condition:
        raise SystemExit(f"check failed: {message}")
    print(f"ok: {message}")
