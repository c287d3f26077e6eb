"""Type stubs of the quadsim module (python/quadsim_module.cpp)."""

import os
import pathlib
from typing import Any, Callable, Iterable, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt
import pandas
import xarray

__version__: str
CHANNELS: tuple[str, ...]
"""Channel names, index = the events' channel column: phi, theta, psi, x, y, z."""
EVENT_KINDS: tuple[str, ...]
"""Event kinds, index = the events' kind column: cross, enter_sliding, leave_sliding."""
STATUS_NAMES: tuple[str, ...]
"""Status names, index = Status.code: ok, MAX_STEPS, ..."""

FloatArray = npt.NDArray[np.float64]
Value = Union[float, int, str, bool, list[float], tuple[float, ...], FloatArray]
PathLike = Union[str, os.PathLike[str]]

class ConfigError(ValueError):
    """Bad configuration: the message names the key, the value and what was expected."""

class ResultsFileError(OSError):
    """A results file could not be checked, written, committed or read."""

class KeyInfo:
    """One configuration key, as simulate --list-keys prints it."""

    @property
    def name(self) -> str:
        """section.key"""
    @property
    def type(self) -> str: ...
    @property
    def default(self) -> str:
        """the default as TOML text"""
    @property
    def doc(self) -> str: ...
    @property
    def alias(self) -> bool:
        """a documented alias (it sets alias_of's key; never written)"""
    @property
    def alias_of(self) -> str: ...

def list_keys() -> list[KeyInfo]:
    """Every configuration key in documentation order."""

class Config:
    """A scenario configuration: the keys of the command line's TOML files.

    Config() is the paper scenario; Config(path) reads a TOML file; Config(dict) takes
    {"section": {"key": value}} or {"section.key": value}. Bad input raises ConfigError.
    """

    def __init__(self, source: Union[None, PathLike, Mapping[str, Any]] = None) -> None: ...
    @staticmethod
    def from_file(path: PathLike) -> Config: ...
    @staticmethod
    def from_toml(text: str) -> Config: ...
    @staticmethod
    def from_dict(values: Mapping[str, Any]) -> Config: ...
    def set(self, key: str, value: Value) -> None:
        """Sets one key ("controller.epsilon"); relations between keys are checked by validate()."""
    def get(self, key: str) -> Union[float, int, str, list[float]]: ...
    def __getitem__(self, key: str) -> Union[float, int, str, list[float]]: ...
    def __setitem__(self, key: str, value: Value) -> None: ...
    def validate(self) -> None: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, dict[str, Union[float, int, str, list[float]]]]: ...
    @property
    def source(self) -> str:
        """What the configuration was made from (the configuration_source attribute)."""
    def copy(self) -> Config: ...
    def __copy__(self) -> Config: ...
    def __deepcopy__(self, memo: dict[int, Any]) -> Config: ...
    def __eq__(self, other: object) -> bool: ...

class Status:
    """How a run ended."""

    @property
    def code(self) -> int:
        """0 ok, 1 MAX_STEPS, 2 STEP_SIZE_UNDERFLOW, 3 NON_FINITE, 4 SOLVER_FAILURE, 5 EVENT_RATE, 6 ZENO,
        7 ENVELOPE, 8 TIME_BUDGET, 9 INTERRUPTED"""
    @property
    def name(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def t_reached(self) -> float: ...
    @property
    def ok(self) -> bool: ...

class Run:
    """The recorded signals of one run; arrays are read-only views (no copies)."""

    @property
    def t(self) -> FloatArray:
        """output times (s), shape (N,)"""
    @property
    def state(self) -> FloatArray:
        """plant state, (N, 12)"""
    @property
    def aux_state(self) -> FloatArray:
        """appended states, (N, n_aux)"""
    @property
    def control(self) -> FloatArray:
        """applied U1..U4, (N, 4)"""
    @property
    def surface(self) -> FloatArray:
        """S_j, (N, 6)"""
    @property
    def gain(self) -> FloatArray:
        """q_j, (N, 6)"""
    @property
    def reference(self) -> FloatArray:
        """phi_d, theta_d, psi_d, x_d, y_d, z_d, (N, 6)"""
    @property
    def events(self) -> FloatArray:
        """time, channel, kind, (M, 3)"""
    @property
    def steps(self) -> Optional[dict[str, FloatArray]]:
        """{'t', 'control', 'surface', 'surface_rate'} at every accepted step, or None"""
    @property
    def columns(self) -> dict[str, list[str]]: ...
    @property
    def units(self) -> dict[str, list[str]]: ...
    @property
    def status(self) -> Status: ...
    @property
    def stats(self) -> dict[str, Union[int, float]]: ...
    @property
    def metrics(self) -> dict[str, float]: ...
    @property
    def metric_reasons(self) -> dict[str, str]: ...
    @property
    def config(self) -> Config: ...
    @property
    def name(self) -> Optional[str]: ...
    def summary(self) -> str: ...
    def dataframe(self, dataset: str = "state") -> pandas.DataFrame:
        """One dataset indexed by t (steps/...: steps/t); attrs["units"] is {column: unit}."""
    def to_xarray(self, steps: bool = False) -> xarray.Dataset:
        """The run as xr.open_dataset(path, group="runs/<name>", engine="h5netcdf") gives its saved
        file (steps=True: group "runs/<name>/steps"): variables with dims t and <name>_column,
        coordinates t, <name>_column and <name>_unit, the run attributes. Needs xarray."""
    def position(self) -> FloatArray:
        """x, y, z (m), (N, 3): state columns 6, 8, 10 (a read-only view)"""
    def velocity(self) -> FloatArray:
        """x_dot, y_dot, z_dot (m/s), (N, 3): state columns 7, 9, 11 (a read-only view)"""
    def attitude(self) -> FloatArray:
        """phi, theta, psi (rad), (N, 3): state columns 0, 2, 4 (a read-only view)"""
    def reference_position(self) -> FloatArray:
        """x_d, y_d, z_d (m), (N, 3): reference columns 3..5 (a read-only view)"""
    def position_error(self) -> FloatArray:
        """e = reference_position() - position(), (N, 3) (m): e_x, e_y, e_z"""
    def error_norm(self) -> FloatArray:
        """|e| at every output sample, (N,) (m)"""
    def rms_position_error(self, window: Optional[tuple[float, float]] = None) -> float:
        """RMS of |e| (m) on window (t_a, t_b) (s); default the metrics window (= metrics["rms_position_error"])"""
    def signal(self, name: str) -> FloatArray:
        """One column by name ("x", "U2", "S_z", "q_phi", "aux_state/q_phi"), (N,) (a read-only view)"""
    def __getitem__(self, name: str) -> FloatArray:
        """run["U2"] is run.signal("U2")"""
    def save(self, path: PathLike, name: Optional[str] = None, overwrite: bool = False) -> None: ...

ConfigSource = Union[Config, Mapping[str, Any], PathLike]
Progress = Union[None, bool, Callable[[float, float], Any]]

def simulate(
    config: ConfigSource,
    overrides: Optional[Mapping[str, Any]] = None,
    *,
    record_steps: bool = False,
    progress: Progress = None,
) -> Run:
    """Runs one scenario; the GIL is released while integrating.

    config is a Config, a dict (as Config(dict)), a TOML file path (os.PathLike, or a str
    without a line break) or TOML text (a str with a line break); overrides
    {"section.key": value} are set on top (checked as Config.set). progress: a callable
    progress(t, t_final) called about 4 times a second and at the end, or True for a tqdm
    bar. Ctrl-C stops the run at its next step and raises KeyboardInterrupt, whose
    attribute run is the run so far (status INTERRUPTED).
    """

def plot(
    run: Union[Run, PathLike, Any], out: Optional[PathLike] = None, *, run_name: Optional[str] = None
) -> list[pathlib.Path]:
    """The figures of scripts/plot_run.py as PNG files in out (default: results/figures/<name>
    for a Run, <folder>/figures/<stem> for a results file); their paths."""

def load(path: PathLike) -> Union[dict[str, Run], "pandas.DataFrame"]:
    """The runs of a results file, by name; a sweep file's summary table (read_sweep)."""

def read_runs(path: PathLike) -> dict[str, Run]:
    """The runs under /runs of any results file (a sweep's kept trajectories too), by name."""

def read_sweep(path: PathLike) -> "pandas.DataFrame":
    """A sweep file's summary table: str columns, units and docs in attrs, the sweep.* attributes."""

def save(path: PathLike, runs: Union[Mapping[str, Run], Iterable[Run]], overwrite: bool = False) -> None:
    """Writes several runs into one file."""

def sweep(
    spec: Union[PathLike, Mapping[str, Any]],
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    progress: bool = False,
    overwrite: bool = False,
    resume: bool = False,
) -> pandas.DataFrame:
    """Runs a sweep as the sweep binary does; its summary table, one row per run by index.

    spec is a TOML file path (os.PathLike, or a str without a line break), TOML text (a
    str with a line break) or a nested dict with a "sweep" table. threads=None (or 0) uses every
    core; out= also writes the binary's HDF5 file (the DataFrame is read back from it;
    an existing file needs overwrite=True or resume=True, else FileExistsError);
    progress=True prints the binary's progress lines on sys.stderr. A bad specification
    raises ConfigError with the binary's message before any run. Columns: int64, float64
    or str (object); units and docs in DataFrame.attrs. Ctrl-C stops after the runs in
    progress (KeyboardInterrupt); with out= the file keeps the finished rows.
    """
