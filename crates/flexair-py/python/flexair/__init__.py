"""flexair: flexible-aircraft flight mechanics (simulation, trim, linearization).

The same core as the ``flexair`` command line: for the same case, Python and CLI give
identical numbers. SI units throughout, angles in rad (keywords in other units carry the unit
in their name: ``gamma_deg``, ``frequency_hz``).

Quick start::

    import flexair

    ac = flexair.Aircraft.from_file("aircraft/transport.toml")
    op = ac.trim(airspeed=230.0, altitude=10000.0)      # OperatingPoint
    print(op.inputs, op.outputs["alpha"])

    lin = ac.linearize(op)                              # LinearModel: A, B, C, D, modes
    for m in lin.modes:
        print(m["mode"], m["frequency_hz"], m["damping_ratio"])

    res = ac.simulate(start=op, duration=10.0, dt=0.001, inputs=[
        {"input": "elevator", "kind": "doublet", "start_s": 1.0, "duration_s": 1.0,
         "amplitude_deg": 1.0},
    ], log="run.mcap")                                  # SimResult: t, states, outputs, ...
    q = res.outputs[:, res.output_names.index("q")]

    # Closed loop: a pitch-rate damper, u = f(t, y) called once per step.
    iq = ac.output_names.index("cockpit_gyro.q")
    ie = ac.input_names.index("elevator")
    def damper(t, y):
        u = op.u.copy()
        u[ie] += 0.5 * y[iq]
        return u
    res = ac.simulate(start=op, duration=10.0, inputs=damper)

    # Step by step.
    sim = ac.simulator(start=op, dt=0.001)
    for _ in range(1000):
        sim.step(op.u)
    print(sim.time, sim.outputs)

    logs = flexair.read_log("run.mcap")                 # {"/state": {"t": ..., "u": ...}, ...}

    # A study: one row per case in a pandas DataFrame (local threads, any Executor or Dask).
    df = flexair.study.run(ac, [{"airspeed": v, "altitude": h} for v in (200.0, 230.0)
                                for h in (5000.0, 9000.0)], "trim")

Errors derive from ``FlexairError``: ``ConfigError`` (file problems with line, column and
field path), ``TrimError`` (why a trim failed), ``SimulationError`` (integration failure),
``InputError`` (bad arguments; also a ``ValueError``) and ``FileError`` (also an ``OSError``).
"""

from ._errors import (
    ConfigError,
    FileError,
    FlexairError,
    InputError,
    SimulationError,
    TrimError,
)
from ._flexair import (
    Aircraft,
    FlutterResult,
    LinearModel,
    OperatingPoint,
    SimResult,
    Simulator,
    __version__,
    read_op4,
)

from . import _flexair
from . import study  # noqa: E402  (flexair.study.run: studies over many cases)
from . import plots  # noqa: E402  (flexair.plots: envelope pictures; matplotlib when called)
from . import nastran  # noqa: E402  (flexair.nastran.from_nastran: Nastran import)


class Log(dict):
    """What ``read_log`` returns: ``{topic: {"t": array, "<signal>": array}}`` (and
    ``"/events"``), with ``units``: ``{topic: {"t": "s", "<signal>": unit}}``, read from the
    channels' JSON schemas (``log.units["/outputs"]["alpha"] == "rad"``)."""

    def __init__(self, topics=(), units=None):
        super().__init__(topics)
        self.units = dict(units or {})


def read_log(path, tolerant=False):
    d = _flexair.read_log(path, tolerant)
    units = d.pop("/units", {})
    return Log(d, units)


read_log.__doc__ = _flexair.read_log.__doc__


def _unpickle(cls, data):
    """The target of every flexair object's pickle (``__reduce__``); not part of the API."""
    return _flexair._unpickle(cls, data)

# Test-only (tests/python/test_py_errors.py): `_testing_panic(message, detached=False)` panics
# in Rust so that the tests can check that a panic arrives as FlexairError. Not part of the API.
from ._flexair import _testing_panic  # noqa: E402,F401

__all__ = [
    "Aircraft",
    "OperatingPoint",
    "LinearModel",
    "SimResult",
    "Simulator",
    "FlutterResult",
    "study",
    "plots",
    "nastran",
    "read_log",
    "Log",
    "read_op4",
    "FlexairError",
    "ConfigError",
    "TrimError",
    "SimulationError",
    "InputError",
    "FileError",
    "__version__",
]
