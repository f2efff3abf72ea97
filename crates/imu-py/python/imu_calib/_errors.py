"""The exceptions of imu_calib, defined in Python so that they pickle (multiprocessing and
joblib carry them between processes), show as ``imu_calib.BadInputError`` in tracebacks,
and are caught as the built-in exceptions they mean (``ValueError``, ``FileNotFoundError``).

Each carries ``code`` (the library's error code, as in the JSON reports), and where a
keyword would address it ``setting`` (the keyword's name) and ``value`` (what to pass)."""

from __future__ import annotations

from typing import Optional

__all__ = [
    "ImuCalibError",
    "BadInputError",
    "MissingFileError",
    "NotEnoughPosesError",
    "NotConvergedError",
]


class ImuCalibError(Exception):
    """Every error of imu-calib."""

    code: Optional[str] = None
    """The library's error code (``units``, ``file``, ``not_enough_poses``, ...)."""
    setting: Optional[str] = None
    """The keyword argument that would address it (``accel_units``, ``rate``, ...)."""
    value: Optional[str] = None
    """The value to give it, where known (``"g"``)."""


class BadInputError(ImuCalibError, ValueError):
    """Samples, files or settings that cannot be used (lengths, units, ranges, formats)."""


class MissingFileError(BadInputError, FileNotFoundError):
    """A log or another input file that does not exist (``filename`` names it)."""

    def __reduce__(self):  # type: ignore[no-untyped-def]
        # ``filename`` is a slot of OSError, not in ``__dict__``: carried explicitly.
        return (type(self), self.args, {**self.__dict__, "filename": self.filename})


class NotEnoughPosesError(ImuCalibError, ValueError):
    """Too few still poses, or too few distinct ones, for the model."""


class NotConvergedError(ImuCalibError, RuntimeError):
    """An iterated fit did not converge, or gave numbers that are not finite."""


for _cls in (ImuCalibError, BadInputError, MissingFileError, NotEnoughPosesError, NotConvergedError):
    # Shown and pickled as imu_calib.X, the name users import.
    _cls.__module__ = "imu_calib"
