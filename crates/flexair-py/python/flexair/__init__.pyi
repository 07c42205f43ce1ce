"""Type stubs of the flexair Python module (see the module docstring and docs/python.md)."""

from __future__ import annotations

import os
from typing import Any, Callable, Literal, Mapping, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[npt.ArrayLike, Sequence[float]]
PathLike = Union[str, os.PathLike[str]]

class Diagnostic(TypedDict):
    file: str
    line: int
    column: int
    path: str
    message: str

class ModeDict(TypedDict):
    re: float
    im: float
    frequency_hz: float
    damping_ratio: float
    time_to_half_s: float | None
    time_to_double_s: float | None
    mode: str

class SignalSpec(TypedDict, total=False):
    """One input signal, keys as `[[inputs]]` of a scenario file."""

    input: str
    kind: Literal["step", "doublet", "ramp", "sine", "chirp", "table"]
    start_s: float
    duration_s: float
    amplitude: float
    amplitude_deg: float
    frequency_hz: float
    f0_hz: float
    f1_hz: float
    time_s: Sequence[float]
    values: Sequence[float]

Controller = Callable[[float, FloatArray], ArrayLike]
"""`u = f(t, y)`: absolute inputs held over the next step from the outputs at time t."""

Inputs = Union[None, SignalSpec, str, Sequence[Union[SignalSpec, str]], ArrayLike, Controller]

class FlexairError(Exception):
    """Base class of every error raised by flexair."""

class ConfigError(FlexairError):
    """An aircraft, scenario or input-schedule text is invalid; every problem is listed."""

    file: str
    diagnostics: list[Diagnostic]
    def __init__(self, message: str, file: str = ..., diagnostics: list[Diagnostic] | None = ...) -> None: ...

class TrimError(FlexairError):
    """Trim did not converge; the attributes say why."""

    reason: str
    iterations: int
    residual_norm: float
    worst_residual: dict[str, Any]
    """{"name": str, "value": float, "unit": str}"""
    saturated: list[dict[str, Any]]
    """[{"name": str, "limit": float, "unit": str}, ...]"""
    log: list[dict[str, Any]]

class SimulationError(FlexairError):
    """The integration failed (non-finite state, Newton failure, step too small)."""

    time: float
    solver: str

class InputError(FlexairError, ValueError):
    """A bad argument (shape, non-finite value, unknown name or solver, setting out of range)."""

class FileError(FlexairError, OSError):
    """A file could not be read or written (also an OSError; `filename` is the path)."""

class OperatingPoint:
    """A converged trim (from `Aircraft.trim`; pickles, compares with ==)."""

    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

    @property
    def states(self) -> dict[str, float]:
        """State values by name."""
    @property
    def inputs(self) -> dict[str, float]:
        """Input values by name."""
    @property
    def outputs(self) -> dict[str, float]:
        """Output values by name."""
    @property
    def x(self) -> FloatArray:
        """Full state vector."""
    @property
    def u(self) -> FloatArray:
        """Input vector."""
    @property
    def y(self) -> FloatArray:
        """Output vector."""
    @property
    def dx(self) -> FloatArray:
        """State derivative at the point."""
    @property
    def wind_n(self) -> FloatArray:
        """Wind (N, E, D) m/s the point was trimmed in."""
    @property
    def environment(self) -> dict[str, Any]:
        """The environment the point was trimmed in (keys of a scenario's [environment])."""
    @property
    def residual_norm(self) -> float:
        """max |scaled residual|."""
    @property
    def iterations(self) -> int:
        """Iterations used."""
    @property
    def converged(self) -> bool:
        """Always True (a failed trim raises TrimError)."""
    @property
    def log(self) -> list[dict[str, Any]]:
        """Per-iteration log."""
    @property
    def saturated(self) -> list[dict[str, Any]]:
        """Inputs on a limit: [{"input": str, "value": float}, ...]."""
    def to_dict(self) -> dict[str, Any]:
        """The dict `flexair trim --json` prints."""

class LinearModel:
    """dx = A x + B u + B_w w, y = C x + D u + D_w w about an operating point, with names,
    units and modes (w: the disturbance inputs, held at zero by trim). Pickles, compares
    with == (every array and name, bit for bit)."""

    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

    @property
    def A(self) -> FloatArray: ...
    @property
    def B(self) -> FloatArray: ...
    @property
    def C(self) -> FloatArray: ...
    @property
    def D(self) -> FloatArray: ...
    @property
    def B_w(self) -> FloatArray:
        """d(dx)/dw, shape (n, n_w): the disturbance inputs (gust velocities at the zones, m/s)."""
        ...
    @property
    def D_w(self) -> FloatArray:
        """dy/dw, shape (p, n_w)."""
        ...
    @property
    def disturbance_names(self) -> list[str]: ...
    @property
    def disturbance_units(self) -> list[str]: ...
    @property
    def disturbance_x_m(self) -> FloatArray:
        """Body x (m) of each disturbance's zone relative to the CG (the delays' reference)."""
        ...
    @property
    def disturbance_delay_s(self) -> FloatArray:
        """Penetration delay -x/V0 (s) of each disturbance column."""
        ...
    @property
    def x0(self) -> FloatArray: ...
    @property
    def u0(self) -> FloatArray: ...
    @property
    def y0(self) -> FloatArray: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def output_units(self) -> list[str]: ...
    @property
    def modes(self) -> list[ModeDict]:
        """Eigenvalues with frequency, damping and classification."""
    @property
    def eigenvalues(self) -> npt.NDArray[np.complex128]: ...
    def to_control(self) -> Any:
        """A `control.StateSpace`, names with '.' -> '_' (needs python-control; ImportError otherwise)."""
    def to_dict(self) -> dict[str, Any]:
        """The dict `flexair linearize --json` prints, without "trim"."""

class SimResult:
    """Sampled time histories of `Aircraft.simulate` (rows = samples)."""

    @property
    def t(self) -> FloatArray:
        """Sample times (s), shape (k,)."""
    @property
    def states(self) -> FloatArray:
        """Shape (k, n_states)."""
    @property
    def outputs(self) -> FloatArray:
        """Shape (k, n_outputs)."""
    @property
    def inputs(self) -> FloatArray:
        """Inputs held from each sample time, shape (k, n_inputs)."""
    @property
    def loads(self) -> FloatArray:
        """Shape (k, n_loads)."""
    @property
    def solver(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def log(self) -> str | None:
        """The MCAP log written, or None."""
    @property
    def state_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def output_units(self) -> list[str]: ...
    @property
    def load_names(self) -> list[str]: ...
    @property
    def load_units(self) -> list[str]: ...
    @property
    def summary(self) -> dict[str, Any]:
        """steps, final_time, nz_min, nz_max, wall_time_s, real_time_factor, stats."""
    @property
    def final_state(self) -> dict[str, float]: ...
    @property
    def final_outputs(self) -> dict[str, float]: ...
    def to_pandas(self) -> Any:
        """A pandas.DataFrame indexed by t, columns (group, name) (needs pandas); units in
        `df.attrs["units"][group][name]` (and `["t"]`)."""
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

class Simulator:
    """Step-by-step simulation (from `Aircraft.simulator`)."""

    def step(self, u: ArrayLike | None = None) -> None:
        """Advance one dt with absolute inputs u held (None: the last inputs)."""
    def evaluate_outputs(self, u: ArrayLike | None = None) -> FloatArray:
        """Outputs at the current time and state with inputs u (u becomes current)."""
    def reset(self, state: OperatingPoint | ArrayLike | None = None) -> None:
        """Back to t = 0 at the start state (or at `state`, the new start)."""
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def solver(self) -> str: ...
    @property
    def state(self) -> FloatArray: ...
    @property
    def inputs(self) -> FloatArray: ...
    @property
    def outputs(self) -> FloatArray:
        """Outputs at the current time and state with the current inputs."""
    @property
    def loads(self) -> FloatArray: ...
    @property
    def initial_inputs(self) -> FloatArray: ...
    @property
    def stats(self) -> dict[str, int]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def load_names(self) -> list[str]: ...

class FlutterResult:
    """The result of `Aircraft.flutter`: the `flexair flutter --json` report with the sweep as
    arrays (k points x n tracked modes)."""

    def to_dict(self) -> dict[str, Any]:
        """The dict `flexair flutter --json` prints."""
    def to_json(self, indent: int | None = 2) -> str:
        """The text `flexair flutter --json` prints (indent=None: one line)."""
    def to_pandas(self) -> Any:
        """One row per (point, mode): point, airspeed_m_s, mach, qbar_pa, [gain], mode,
        frequency_hz, damping_ratio, re, im; units in `df.attrs["units"]` (needs pandas)."""
    @property
    def method(self) -> str: ...
    @property
    def clamped(self) -> bool: ...
    @property
    def loop(self) -> str: ...
    @property
    def altitude_m(self) -> float: ...
    @property
    def flutter_speed(self) -> float | None: ...
    @property
    def flutter_mach(self) -> float | None: ...
    @property
    def flutter_frequency_hz(self) -> float | None: ...
    @property
    def flutter_gain(self) -> float | None: ...
    @property
    def mode(self) -> str | None: ...
    @property
    def divergence_speed(self) -> float | None: ...
    @property
    def message(self) -> str: ...
    @property
    def onsets(self) -> list[dict[str, Any]]:
        """Every flutter and divergence onset (the report's "instabilities")."""
    @property
    def warnings(self) -> list[str]: ...
    @property
    def skipped(self) -> list[dict[str, Any]]: ...
    @property
    def worst_case(self) -> dict[str, Any] | None: ...
    @property
    def verify(self) -> list[dict[str, Any]] | None: ...
    @property
    def logs(self) -> list[str]: ...
    @property
    def pk(self) -> FlutterResult | None:
        """The p-k result of method="both"."""
    @property
    def mode_names(self) -> list[str]: ...
    @property
    def airspeed_m_s(self) -> FloatArray: ...
    @property
    def mach(self) -> FloatArray: ...
    @property
    def qbar_pa(self) -> FloatArray: ...
    @property
    def gain(self) -> FloatArray | None: ...
    @property
    def frequency_hz(self) -> FloatArray:
        """Shape (k, n_modes)."""
    @property
    def damping_ratio(self) -> FloatArray:
        """Shape (k, n_modes)."""
    @property
    def eigenvalues(self) -> Any:
        """complex128, shape (k, n_modes)."""
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

class Aircraft:
    """An aircraft loaded and validated (immutable, thread-safe; pickles as its spec)."""

    def __eq__(self, other: object) -> bool: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def flutter(
        self,
        altitude: float,
        speeds: str | float | Sequence[float] | None = None,
        mach: str | float | Sequence[float] | None = None,
        clamped: bool = False,
        open_loop: bool = False,
        method: Literal["ss", "pk", "both"] = "ss",
        gain_sweep: str | float | Sequence[float] | None = None,
        law: str | None = None,
        worst_case: Sequence[str] | None = None,
        verify: bool = False,
        verify_prefix: str = "flutter-verify",
        verify_dt: float = 1e-3,
        tolerance: float = 1e-4,
        threads: int = 0,
        eigensolver: Literal["auto", "dense", "decoupled"] = "auto",
        strict: bool = False,
        plot: PathLike | None = None,
        root_locus: PathLike | None = None,
        environment: Mapping[str, Any] | None = None,
        wind_n: ArrayLike | None = None,
    ) -> FlutterResult:
        """Flutter sweep as `flexair flutter` (every flag a keyword)."""
    def fit_aero(
        self,
        lags: int | None = None,
        out: PathLike | None = None,
        format: Literal["toml", "yaml"] | None = None,
    ) -> dict[str, Any]:
        """GAF fit as `flexair fit-aero`: {"reports", "models", "aircraft", "text", "out"}."""

    @staticmethod
    def from_file(path: PathLike, allow_external_files: bool = False) -> Aircraft:
        """Load a .toml, .yaml or .yml file; `allow_external_files` accepts external matrix
        files outside its folder."""
    @staticmethod
    def from_str(text: str, format: Literal["toml", "yaml", "yml"] = "toml", name: str = "<string>") -> Aircraft:
        """Load aircraft text."""
    @staticmethod
    def from_dict(d: Mapping[str, Any], name: str = "<dict>") -> Aircraft:
        """Load a dict with the file's structure (errors name the dict path)."""
    @property
    def external_files(self) -> list[dict[str, Any]]:
        """The external matrix files read: `file`, `path`, `fields`, `size_bytes`, `sha256`,
        `attached`."""
    def with_params(self, changes: Mapping[str, float]) -> Aircraft:
        """A new aircraft with named parameters set (paths as `params()` lists them)."""
    def params(self) -> list[dict[str, Any]]:
        """Every numeric field: dicts with keys `path`, `value`, `unit`."""
    @property
    def changed_params(self) -> list[tuple[str, float]]: ...
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def format(self) -> Literal["toml", "yaml"]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def output_units(self) -> list[str]: ...
    @property
    def load_names(self) -> list[str]: ...
    @property
    def load_units(self) -> list[str]: ...
    @property
    def mode_names(self) -> list[str]: ...
    @property
    def point_names(self) -> list[str]: ...
    @property
    def initial_state(self) -> FloatArray: ...
    @property
    def initial_inputs(self) -> FloatArray: ...
    def trim(
        self,
        airspeed: float | None = None,
        altitude: float | None = None,
        gamma_deg: float = 0.0,
        bank_deg: float | None = None,
        turn_rate_deg_s: float | None = None,
        load_factor: float | None = None,
        sideslip_deg: float | None = None,
        eas: float | None = None,
        mach: float | None = None,
        heading_deg: float = 0.0,
        wind_n: ArrayLike | None = None,
        environment: Mapping[str, Any] | None = None,
    ) -> OperatingPoint:
        """Trim as `flexair trim` (speed and altitude default to the file's initial condition)."""
    def linearize(
        self,
        op: OperatingPoint | None = None,
        environment: Mapping[str, Any] | None = None,
    ) -> LinearModel:
        """Linearize as `flexair linearize` (op=None: trim at the file's initial condition)."""
    def gust(
        self,
        airspeed: float | None = None,
        altitude: float | None = None,
        eas: float | None = None,
        mach: float | None = None,
        gradients: Sequence[float] | None = None,
        amplitude_m_s: float | None = None,
        design: str | None = None,
        cs25: Mapping[str, float] | None = None,
        lateral: bool = False,
        duration: float = 10.0,
        dt: float = 0.001,
        solver: str = "rk4",
        start: float = 0.0,
        threads: int = 0,
        environment: Mapping[str, Any] | None = None,
        wind_n: ArrayLike | None = None,
    ) -> dict[str, Any]:
        """A 1 - cosine gust family from a trim as `flexair gust --json` (stations, nz, cases)."""
    def turbulence(
        self,
        airspeed: float | None = None,
        altitude: float | None = None,
        eas: float | None = None,
        mach: float | None = None,
        frequencies: tuple[float, float, int] = (0.01, 20.0, 1000),
        u_sigma_m_s: float | None = None,
        cs25: Mapping[str, float] | None = None,
        lateral: bool = False,
        scale_length_m: float = 762.0,
        environment: Mapping[str, Any] | None = None,
        wind_n: ArrayLike | None = None,
    ) -> dict[str, Any]:
        """Continuous-turbulence loads as `flexair turbulence --json` (A-bar, N0, limit loads)."""
    def simulate(
        self,
        start: OperatingPoint | ArrayLike | None = None,
        duration: float = 10.0,
        dt: float = 0.001,
        solver: str = "rk4",
        inputs: Inputs = None,
        log: PathLike | None = None,
        log_every: int = 1,
        wind_n: ArrayLike | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        environment: Mapping[str, Any] | None = None,
        force: bool = False,
    ) -> SimResult:
        """Simulate as `flexair simulate` (`force=True`: beyond the work limits, as `--force`)."""
    def simulator(
        self,
        start: OperatingPoint | ArrayLike | None = None,
        dt: float = 0.001,
        solver: str = "rk4",
        wind_n: ArrayLike | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        environment: Mapping[str, Any] | None = None,
    ) -> Simulator:
        """A step-by-step simulator."""

class Log(dict[str, Any]):
    """What `read_log` returns (a dict) with the units of every column."""

    units: dict[str, dict[str, str]]
    """{topic: {"t": "s", "<signal>": unit}}."""

def read_log(path: PathLike, tolerant: bool = False) -> Log:
    """{topic: {"t": array, "<signal>": array}} of a flexair MCAP log, plus "/events" (a list of
    dicts {"t", "kind", "message", ...}) when the log has events; `.units` gives every column's
    unit. `tolerant=True` reads the complete chunks of a truncated log instead of raising
    FileError."""

def read_op4(path: PathLike) -> dict[str, Any]:
    """{name: array} of every matrix of a Nastran OUTPUT4 (OP4) file, ASCII or binary, dense or
    sparse (BIGMAT too): float64 arrays for real types, complex128 for complex ones, shape
    (rows, columns). Raises ConfigError (line, or byte offset) for a malformed file."""

# Studies (pure Python, typed in flexair/study.py; docs/python.md "Studies"):
# flexair.study.run(aircraft, cases, task, executor=None, out=None, resume=False,
# progress=False, options=None) -> pandas.DataFrame, flexair.study.read_results(path),
# flexair.study.run_file(path, executor=None, out=None, resume=False, progress=False) (the study
# files of `flexair study`, docs/studies.md), flexair.study.read_study(path).
from . import study as study
# Envelope pictures (pure Python, typed in flexair/plots.py; matplotlib needed when called):
# flexair.plots.trim_map(df, x=None, by=None) and flexair.plots.flutter_boundary(df, by=None)
# return matplotlib Figures.
from . import plots as plots

# Nastran import (typed in flexair/nastran.py; docs/nastran.md "Python"):
# flexair.nastran.from_nastran(out, *, f06=None, op2=None, bdf=None, op4=None, op4_name="QHH",
# mkaero=None, grids=None, grid_xyz=None, refc=None, rigid_modes=None, damping=0.0,
# symmetry="symmetric", basic_frame="structural", name=None, subcase=None) -> dict.
from . import nastran as nastran

__all__: list[str]
