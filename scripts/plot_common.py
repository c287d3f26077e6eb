"""What the plot scripts share: opening a results file, with the one-line reason when
it cannot be, and the exit of a script on bad input (one line on stderr, exit code 2;
docs/cli.md §8)."""
import os
import sys

import h5py


class PlotInputError(ValueError):
    """Input a plot script cannot draw, with a one-line message naming the file."""


def open_results(path, swmr=False):
    """The HDF5 file at path, open for reading (swmr: also a file a writer still holds
    or left open). Raises FileNotFoundError or PlotInputError with a one-line message
    when it is missing, not a regular file or not HDF5."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    if not os.path.isfile(path):
        raise PlotInputError(f"{path}: not a file")
    if not h5py.is_hdf5(path):
        raise PlotInputError(f"{path}: not an HDF5 file")
    try:
        return h5py.File(path, "r", swmr=swmr)
    except OSError as exc:
        raise PlotInputError(f"{path}: cannot be read as HDF5 ({exc})") from None


def fail(script, message):
    """Ends the script on bad input: `SCRIPT: MESSAGE` on stderr, exit code 2."""
    print(f"{script}: {message}", file=sys.stderr)
    sys.exit(2)


def open_or_fail(script, path, swmr=False):
    """open_results, or fail() with its reason."""
    try:
        return open_results(path, swmr)
    except (FileNotFoundError, PlotInputError) as exc:
        fail(script, str(exc))
