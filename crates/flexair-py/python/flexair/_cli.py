"""The ``flexair`` console script of the Python package: the CLI, run by the extension module.

``pip install flexair`` installs a ``flexair`` command that calls :func:`main`; it runs the
same code as the ``flexair`` binary built by ``cargo`` (``flexair_cli::run``), so every
subcommand, option, output and exit status is the same.
"""

from __future__ import annotations

import sys

from . import _flexair


def main(argv: list[str] | None = None) -> int:
    """Run ``flexair`` with ``argv`` (default ``sys.argv``; the program name first)."""
    args = list(sys.argv if argv is None else argv)
    if not args:
        args = ["flexair"]
    sys.stdout.flush()
    code = _flexair._cli_main([str(a) for a in args])
    return int(code)


if __name__ == "__main__":  # python -m flexair._cli ...
    sys.exit(main())
