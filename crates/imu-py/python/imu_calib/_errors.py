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
    "ImuCalibWarning",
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


class ImuCalibWarning(UserWarning):
    """What a result's user should know (``code``: the library's warning code, as in the
    JSON reports; ``setting`` and ``value`` where a keyword would address it)."""

    code: Optional[str] = None
    setting: Optional[str] = None
    value: Optional[str] = None


for _cls in (ImuCalibError, BadInputError, MissingFileError, NotEnoughPosesError, NotConvergedError, ImuCalibWarning):
    # Shown and pickled as imu_calib.X, the name users import.
    _cls.__module__ = "imu_calib"


# The keyword argument that gives each of the library's settings (by its JSON name), where
# the package's functions take one; the others are worded by what they are.
_KEYWORDS = {
    "accel_units": "accel_units",
    "gyro_units": "gyro_units",
    "sample_rate": "rate",
    "columns": "columns",
    "format": "format",
    "latitude": "latitude",
    "height": "height",
    "gravity": "gravity",
    "model": "model",
    "sensor": "sensor",
    "method": "method",
    "update_rate": "update_rate",
    "gyro_model": "gyro_model",
    "still_calibration": "calibration",
    "accel_calibration": "accel_calibration",
    "ros_topic": "topic",
}
# Settings no keyword gives, and how a Python user gets them.
_MADE_BY = {
    "calibration_file": "make it with device_file(report)",
    "kalibr_noise": "make it with kalibr_imu_yaml(still_log)",
}
# The library's errors that have an exception of their own (by code); the rest are
# BadInputErrors (MissingFileError where a file is named missing).
_CLASSES = {"not_enough_poses": NotEnoughPosesError, "not_converged": NotConvergedError}


def _setting_words(setting: str) -> str:
    from . import _native

    return _MADE_BY.get(setting) or f"set {_native.SETTINGS.get(setting, setting)}"


def _hint_words(setting: str, value: Optional[str], also: "list[str]") -> str:
    """``pass accel_units="g"``: the library's hint in Python's words."""
    k = _KEYWORDS.get(setting)
    if k is None:
        words = _setting_words(setting)
    elif value is None:
        words = f"pass {k}=..."
    else:
        try:
            float(value)
            words = f"pass {k}={value}"
        except ValueError:
            words = f'pass {k}="{value}"'
    for s in also:
        words += f" and {_KEYWORDS[s]}=..." if s in _KEYWORDS else f" and {_setting_words(s)}"
    return words


def _from_native(
    code: Optional[str], message: str, hint: "Optional[tuple[str, Optional[str], list[str]]]", filename: Optional[str]
) -> ImuCalibError:
    """The exception of a library error (the native layer raises what this returns): its
    class by the error's code, its hint ``(setting, value, also)`` worded as keyword
    arguments."""
    cls = _CLASSES.get(code or "", MissingFileError if filename is not None else BadInputError)
    if hint is not None:
        message = f"{message} ({_hint_words(*hint)})"
    err = cls(message)
    if isinstance(err, MissingFileError):
        err.filename = filename
    _carry(err, code, hint)
    return err


def _warning(code: Optional[str], message: str, hint: "Optional[tuple[str, Optional[str], list[str]]]") -> ImuCalibWarning:
    """The warning of a library warning ``(code, message, hint)``, its hint worded as keywords."""
    w = ImuCalibWarning(f"{message} ({_hint_words(*hint)})" if hint else message)
    _carry(w, code, hint)
    return w


def _carry(obj: "ImuCalibError | ImuCalibWarning", code: Optional[str], hint: "Optional[tuple[str, Optional[str], list[str]]]") -> None:
    """Sets ``code``, and the keyword (``setting``) and ``value`` the hint names."""
    obj.code = code
    obj.setting = _KEYWORDS.get(hint[0]) if hint else None
    obj.value = hint[1] if hint else None
