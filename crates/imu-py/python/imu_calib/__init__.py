"""imu-calib from Python: calibrate a MEMS IMU (a phone's accelerometer and gyroscope)
from static poses, with the numbers the ``imu-calib`` command prints.

The core is Rust (the ``imu-calibrate`` crate); this package converts numpy arrays in and
the report out. ::

    import numpy as np, imu_calib
    report = imu_calib.calibrate_log("fixtures/example.sqlite", sensor="accel")
    fit = report["fits"][0]
    print(fit["parameters"], fit["std"])            # dicts of floats
    print(fit["correlation"]["matrix"].shape)       # numpy arrays

Errors are :class:`ImuCalibError`: :class:`BadInputError` (samples, files, settings; a
``ValueError``), :class:`MissingFileError` (a ``FileNotFoundError`` too),
:class:`NotEnoughPosesError` (a ``ValueError``), :class:`NotConvergedError` (a
``RuntimeError``); they pickle, and carry ``code``, ``setting`` and ``value``.
"""

from __future__ import annotations

import json
import warnings
import os
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, cast

import numpy as np

from . import _errors, _native, _types
from ._types import Fit, Report
from ._errors import (
    BadInputError,
    ImuCalibError,
    ImuCalibWarning,
    MissingFileError,
    NotConvergedError,
    NotEnoughPosesError,
)

__version__ = _native.__version__

__all__ = _errors.__all__ + _types.__all__ + [
    "Sensor",
    "Method",
    "Input",
    "AccelUnit",
    "GyroUnit",
    "Units",
    "Recording",
    "read_log",
    "calibrate",
    "calibrate_log",
    "to_dataframe",
    "report_html",
    "HtmlReport",
    "apply",
    "Calibration",
    "device_file",
    "read_calibration",
    "write_calibration",
    "denoise",
    "wavedec",
    "waverec",
    "allan",
    "oadev",
    "mdev",
    "tdev",
    "hdev",
    "ohdev",
    "edf_simple",
    "confidence_interval",
    "ONE_SIGMA_CI",
    "still_noise",
    "kalibr_imu_yaml",
    "export",
]

PathLike = Union[str, "os.PathLike[str]"]

# The names the library takes (editors complete them, mypy catches a misspelt one).
Sensor = Literal["accel", "accelerometer", "acc", "gyro", "gyroscope"]
Method = Literal["sps", "rls", "mp", "rotations", "turns", "all"]
Input = Literal["rd", "md", "dd", "all"]
AccelUnit = Literal["m/s^2", "g", "counts"]
GyroUnit = Literal["rad/s", "deg/s", "counts"]
Units = Literal["si", "counts"]


def _times(t: Any, what: str) -> np.ndarray:
    a = np.asarray(t)
    if a.ndim != 1:
        raise BadInputError(f"{what}: shape {a.shape}; give a 1-d array of timestamps")
    if a.dtype.kind not in "iu":
        raise BadInputError(
            f"{what}: dtype {a.dtype}; timestamps are int64 nanoseconds "
            f"(for seconds: (t * 1e9).round().astype(numpy.int64))"
        )
    if a.dtype.itemsize < 8:
        # 32 bits of nanoseconds span 4.3 s: such timestamps are in another unit.
        raise BadInputError(
            f"{what}: dtype {a.dtype}, which holds at most {np.iinfo(a.dtype).max / 1e9:.3g} s "
            f"of nanoseconds, so these are not ns; timestamps are int64 nanoseconds "
            f"(for milliseconds: t.astype(numpy.int64) * 1_000_000)"
        )
    return np.ascontiguousarray(a, dtype=np.int64)


def _xyz(v: Any, what: str) -> np.ndarray:
    a = np.asarray(v)
    if a.ndim != 2 or a.shape[1] != 3:
        raise BadInputError(f"{what}: shape {a.shape}; give an (n, 3) array of x, y, z")
    if a.dtype.kind not in "fiu":
        raise BadInputError(f"{what}: dtype {a.dtype}; give numbers")
    # No copy when it is C-contiguous float64 already.
    return np.ascontiguousarray(a, dtype=np.float64)


def _matrices(report: Dict[str, Any]) -> Report:
    """A report as parsed from the library's JSON, its covariance and correlation
    matrices as numpy arrays."""
    for fit in report.get("fits", []):
        for key in ("covariance", "correlation"):
            if key in fit:
                fit[key]["matrix"] = np.array(fit[key]["matrix"], dtype=np.float64)
    return cast(Report, report)


# The settings both calibrate functions take, by their keyword names.
_SETTINGS = (
    "sensor", "method", "input", "model", "gyro_model", "gravity", "latitude", "height", "accel_units",
    "gyro_units", "sample_noise", "robust", "wavelet", "threads", "poses",
)


_LOG_SETTINGS = ("format", "columns", "rate", "accel_units", "gyro_units", "units", "topic")
_FILE_SETTINGS = ("pose_file", "poses_from_column", "check", "noise_from", "accel_calibration")


def _options(args: Dict[str, Any], keys: Sequence[str] = _SETTINGS) -> str:
    """The native layer's options (JSON) from a function's keyword arguments: the library
    reads them into its own options type, refusing an unknown key."""
    out = {k: args[k] for k in keys if args.get(k) is not None}
    for k in ("sample_noise", "poses"):
        if k in out:
            out[k] = [list(p) if isinstance(p, (tuple, list)) else p for p in out[k]]
    for k in _FILE_SETTINGS:
        if k in out and not isinstance(out[k], str):
            out[k] = os.fspath(out[k])
    return json.dumps(out)


class Recording:
    """A log as :func:`read_log` read it: ``streams`` (by table name, ``{"t": int64 (n,),
    "values": float64 (n, 3)}``, readings in SI units after conversion, or counts), the
    ``findings``, the ``location`` fixes ``(t_ns, lat, lon, alt)``, the ``format``, and
    ``units``: for ``"accelerometer"`` and ``"gyroscope"`` the unit the readings were read in.
    :func:`calibrate` takes it whole (``calibrate(rec, sensor="gyro")``): the recording as
    read (its streams and units, local gravity from its fixes, the stretches its events
    mark), so that its numbers are :func:`calibrate_log`'s; the arrays are copies, and
    changing them changes no calibration (pass arrays to :func:`calibrate` for that).
    ``rec["streams"]`` reads as the attributes do."""

    __slots__ = ("streams", "findings", "location", "format", "units", "_used", "_native")

    def __init__(
        self,
        streams: Dict[str, Dict[str, np.ndarray]],
        findings: List[str],
        location: List[Tuple[int, float, float, Optional[float]]],
        format: str,
        used: Tuple[Tuple[Optional[str], str], Tuple[Optional[str], str]],
        native: Any,
    ) -> None:
        self.streams = streams
        self.findings = findings
        self.location = location
        self.format = format
        self.units = {"accelerometer": used[0][1], "gyroscope": used[1][1]}
        self._used = (used[0][0], used[1][0])
        # The recording as read, events and analysis included: what calibrate() runs on.
        self._native = native

    def __getitem__(self, key: str) -> Any:
        if key not in ("streams", "findings", "location", "format", "units"):
            raise KeyError(key)
        return getattr(self, key)

    def stream(self, sensor: str) -> Optional[Dict[str, np.ndarray]]:
        """The stream a calibration of ``sensor`` (``"accel"`` or ``"gyro"``) takes, if any."""
        name = self._used[0 if sensor.startswith("acc") else 1]
        return self.streams.get(name) if name else None

    def __repr__(self) -> str:
        sizes = ", ".join(f"{k}: {len(v['t'])}" for k, v in self.streams.items())
        return f"Recording({self.format}; {sizes}; {len(self.location)} fixes)"


def _write_new(path: PathLike, text: str) -> None:
    """Writes ``text`` to ``path``, a new file: complete or not at all (staged beside it and
    linked in place, which fails with ``FileExistsError`` where anything, a special file
    too, is there already), never over an existing one."""
    import tempfile

    target = os.fspath(path)
    fd, staged = tempfile.mkstemp(prefix=".imu-calib-", dir=os.path.dirname(os.path.abspath(target)))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.link(staged, target)
    finally:
        os.unlink(staged)


def read_log(
    path: PathLike,
    format: str = "auto",
    columns: Optional[str] = None,
    rate: Optional[float] = None,
    accel_units: Optional[AccelUnit] = None,
    gyro_units: Optional[GyroUnit] = None,
    units: Optional[Units] = None,
    topic: Optional[str] = None,
) -> Recording:
    """Reads a log (a ROS bag's Imu topic: ``topic``, needed where it has several) into a
    :class:`Recording`: its streams, findings, location fixes, format and units.
    ``units="counts"`` (or ``"si"``) declares both sensors at once."""
    streams, findings, fixes, fmt, used, native = _native.read_log(
        os.fspath(path), _options(locals(), _LOG_SETTINGS)
    )
    return Recording(
        {k: {"t": t, "values": v} for k, t, v in streams}, findings, fixes, fmt, used, native
    )


def calibrate(
    t: Any,
    values: Any = None,
    gyro_t: Any = None,
    gyro: Any = None,
    *,
    sensor: Sensor = "accel",
    method: Method = "mp",
    input: Input = "md",
    model: Union[None, str, int] = None,
    gyro_model: Optional[str] = None,
    gravity: Optional[float] = None,
    latitude: Optional[float] = None,
    height: Optional[float] = None,
    accel_units: Optional[AccelUnit] = None,
    gyro_units: Optional[GyroUnit] = None,
    sample_noise: Optional[Sequence[float]] = None,
    robust: Optional[str] = None,
    wavelet: Optional[str] = None,
    threads: Optional[int] = None,
    poses: Optional[Sequence[Tuple[str, float, float]]] = None,
) -> Report:
    """Calibrates a :class:`Recording` (from :func:`read_log`: its streams, units and
    location fixes, as :func:`calibrate_log` would), or arrays: ``t`` (int64 ns) and
    ``values`` ((n, 3)) of the
    accelerometer, or of the gyroscope with ``sensor="gyro"`` (then ``gyro_t``/``gyro`` are
    not needed, and the poses are found from the gyroscope's own stillness: the
    accelerometer, where you have it, judges stillness better, as a slow steady turn looks
    still to a gyroscope); with both sensors give the gyroscope as ``gyro_t``/``gyro``. ``poses``
    gives the still poses instead of the detector: ``(label, start_s, end_s)`` on ``t``'s
    clock, both ends in the pose (labels such as ``"x_p"`` name the six faces); each pose is
    its longest stretch the detector found still, and a pose with none is refused.
    ``gyro_model="bias+g"`` fits the
    gyroscope's g-sensitivity ``G`` with its bias (``raw = w + G a + B``). Returns the full report
    (``docs/json.md``) as dicts, with numpy matrices."""
    if isinstance(t, Recording):
        if values is not None or gyro_t is not None or gyro is not None:
            raise BadInputError("give a Recording alone, or arrays: not both")
        if accel_units is not None or gyro_units is not None:
            raise BadInputError(
                "a Recording's readings are in the units it was read in: declare "
                "accel_units and gyro_units to read_log"
            )
        return _matrices(json.loads(_native.calibrate_recording(t._native, _options(locals()))))
    opts = _options(locals())
    gt = _times(gyro_t, "gyro_t") if gyro_t is not None else None
    g = _xyz(gyro, "gyro") if gyro is not None else None
    text = _native.calibrate_arrays(_times(t, "t"), _xyz(values, "values"), gt, g, opts)
    return _matrices(json.loads(text))


def calibrate_log(
    path: PathLike,
    *,
    sensor: Sensor = "accel",
    method: Method = "mp",
    input: Input = "md",
    model: Union[None, str, int] = None,
    gyro_model: Optional[str] = None,
    format: str = "auto",
    columns: Optional[str] = None,
    rate: Optional[float] = None,
    noise_from: Optional[PathLike] = None,
    gravity: Optional[float] = None,
    latitude: Optional[float] = None,
    height: Optional[float] = None,
    accel_units: Optional[AccelUnit] = None,
    gyro_units: Optional[GyroUnit] = None,
    sample_noise: Optional[Sequence[float]] = None,
    robust: Optional[str] = None,
    wavelet: Optional[str] = None,
    threads: Optional[int] = None,
    units: Optional[Units] = None,
    topic: Optional[str] = None,
    pose_file: Optional[PathLike] = None,
    poses_from_column: Optional[str] = None,
    check: Optional[PathLike] = None,
    accel_calibration: Optional[PathLike] = None,
) -> Report:
    """Calibrates a log file (as ``imu-calib calibrate LOG --json``). ``noise_from`` weighs
    by the sensor's noise: a Kalibr ``imu.yaml`` (its white-noise density and random walk)
    or a still log (its Allan deviation). The poses are detected unless given: by
    ``pose_file`` (a pose list, or imucal's section list) or ``poses_from_column`` (a
    column of the log labelling each row, as imucal's annotated sessions have). ``check``
    is a second recording whose poses check the fits; ``accel_calibration`` a device file
    whose accelerometer gives the rotation method its frame."""
    opts = _options(locals(), _SETTINGS + _LOG_SETTINGS + _FILE_SETTINGS)
    text, _ = _native.calibrate_log(os.fspath(path), opts)
    return _matrices(json.loads(text))


class HtmlReport(str):
    """An HTML page (a ``str``) that a notebook shows inline: in a sandboxed ``iframe``, so
    that the page's style stays in the page. ``.report`` is the calibration's report, as
    :func:`calibrate_log` returns it."""

    report: Report

    def __new__(cls, page: str, report: Report) -> "HtmlReport":
        obj = super().__new__(cls, page)
        obj.report = report
        return obj

    def _repr_html_(self) -> str:
        import html as _html

        return (
            '<iframe sandbox srcdoc="' + _html.escape(str(self), quote=True) + '" '
            'style="width: 100%; height: 900px; border: 1px solid #dee2e6"></iframe>'
        )

    def save(self, path: PathLike) -> None:
        """Writes the page to ``path`` (a new file: an existing one is not replaced)."""
        _write_new(path, str(self))


def report_html(path: PathLike, **keywords: Any) -> HtmlReport:
    """The calibration of a log as one self-contained HTML page, as ``imu-calib calibrate
    LOG --report page.html`` writes it: the recording's timeline with every pose and every
    stretch kept out, the comparison table, the notes, each pose's residual and w-test, the
    figures and where it all came from; no script, no request. Takes
    :func:`calibrate_log`'s keywords and computes the same calibration (its report is the
    page's ``.report``). In a notebook the page shows inline; ``.save(path)`` writes it."""
    # The keywords are checked as calibrate_log checks them: its signature, then the library.
    import inspect as _inspect

    bound = _inspect.signature(calibrate_log).bind(path, **keywords)
    bound.apply_defaults()
    args = dict(bound.arguments)
    opts = _options(args, _SETTINGS + _LOG_SETTINGS + _FILE_SETTINGS)
    call = "imu_calib.report_html(" + ", ".join(
        [repr(os.fspath(path))] + [f"{k}={v!r}" for k, v in keywords.items()]
    ) + ")"
    text, page = _native.calibrate_log(os.fspath(path), opts, call)
    if page is None:
        raise ImuCalibError("the native layer made no page")
    return HtmlReport(page, _matrices(json.loads(text)))


def to_dataframe(report: Report) -> Any:
    """Every fit's parameters as one tidy ``pandas.DataFrame``: a row per fit and parameter
    (``method``, ``input``, ``parameter``, ``value``, ``std``, ``units``), fits that could not
    run left out; ``df.pivot(index="parameter", columns=["method", "input"], values="value")``
    gives the comparison table. pandas is needed for this function only."""
    try:
        import pandas as pd  # type: ignore[import-untyped]
    except ImportError as e:
        raise ImportError("to_dataframe needs pandas: pip install pandas") from e
    rows = [
        {
            "method": f["method"],
            "input": f["input"],
            "parameter": name,
            "value": value,
            "std": f["std"][name],
            "units": f["units"],
        }
        for f in report["fits"]
        if "parameters" in f
        for name, value in f["parameters"].items()
    ]
    return pd.DataFrame(rows, columns=["method", "input", "parameter", "value", "std", "units"])


def _report_json(report: Dict[str, Any]) -> str:
    def plain(o: Any) -> Any:
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(type(o))

    return json.dumps(report, default=plain)


def device_file(report: Dict[str, Any], noise_from: Optional[PathLike] = None) -> Dict[str, Any]:
    """The device calibration file (format 3) of a report's preferred fit; with
    ``noise_from`` (a Kalibr ``imu.yaml``, or a still log read in the report's units) the
    sensor's noise figures too, as ``imu-calib calibrate --noise-from F --out FILE`` writes
    them."""
    noise = os.fspath(noise_from) if noise_from is not None else None
    return cast(Dict[str, Any], json.loads(_native.device_file(_report_json(report), noise)))


def read_calibration(path: PathLike) -> Dict[str, Any]:
    """Reads a calibration file of any version (or imucal's JSON), as format 3."""
    with open(path, encoding="utf-8") as f:
        return cast(Dict[str, Any], json.loads(_native.normalize_calibration(f.read())))


def write_calibration(calibration: Dict[str, Any], path: PathLike) -> None:
    """Writes a device calibration file; never over an existing file."""
    _write_new(path, _native.normalize_calibration(json.dumps(calibration)))


class Calibration:
    """A device's calibration, as imucal's calibration objects are: for each sensor the
    model of its readings

    ``raw = M a + B`` (accelerometer, ``a`` the specific force in m/s^2), and
    ``raw = M w + G a + B`` (gyroscope, ``w`` in rad/s; ``G`` only where fitted),

    ``raw`` being the readings in SI (converted from ``*_units_in``, g or deg/s, first; in
    counts where they were counts: imucal folds that conversion into its ``K_a``), with ``accel_M``, ``accel_B``, ``gyro_M``, ``gyro_B``, ``gyro_G`` as numpy arrays (None
    for a sensor the file does not hold), the readings' units, and :meth:`calibrate` to
    correct readings, ``a = M^-1 (raw - B)``. ``.device`` is the device file (docs/json.md).
    """

    def __init__(self, device: Dict[str, Any]) -> None:
        self.device = device
        text = json.dumps(device)
        for sensor, key in (("accel", "accelerometer"), ("gyro", "gyroscope")):
            if device.get(key) is None:
                m = b = g = None
                unit: Optional[str] = None
            else:
                m_rows, b_vec, g_rows, unit = _native.sensor_matrices(text, sensor)
                m, b = np.array(m_rows), np.array(b_vec)
                g = None if g_rows is None else np.array(g_rows)
            setattr(self, f"{sensor}_M", m)
            setattr(self, f"{sensor}_B", b)
            setattr(self, f"{sensor}_units_in", unit)
            if sensor == "gyro":
                self.gyro_G = g

    accel_M: Optional[np.ndarray]
    accel_B: Optional[np.ndarray]
    accel_units_in: Optional[str]
    gyro_M: Optional[np.ndarray]
    gyro_B: Optional[np.ndarray]
    gyro_G: Optional[np.ndarray]
    gyro_units_in: Optional[str]

    @classmethod
    def from_report(cls, report: Dict[str, Any], noise_from: Optional[PathLike] = None) -> "Calibration":
        """The calibration of a report's preferred fit (:func:`device_file`)."""
        return cls(device_file(report, noise_from))

    @classmethod
    def from_json_file(cls, path: PathLike) -> "Calibration":
        """Reads a device file (any version) or imucal's JSON (:func:`read_calibration`)."""
        return cls(read_calibration(path))

    def to_json_file(self, path: PathLike) -> None:
        """Writes the device file to ``path``, a new file (an existing one is not replaced)."""
        write_calibration(self.device, path)

    def calibrate(self, acc: Any = None, gyr: Any = None) -> Tuple[Optional[np.ndarray], Optional[np.ndarray]]:
        """Corrects ``(n, 3)`` readings (in the units the calibration was made in) into SI:
        ``(acc, gyr)``, each None where not given. A gyroscope with a g-sensitivity needs
        the accelerometer's readings of the same moments (``acc``), corrected first."""
        a = None if acc is None else apply(self.device, acc, sensor="accel")
        g = None
        if gyr is not None:
            if self.gyro_G is not None and a is None:
                raise BadInputError(
                    "the gyroscope's calibration has a g-sensitivity: give acc, the accelerometer's readings of the same moments"
                )
            g = apply(self.device, gyr, sensor="gyro", specific_force=a if self.gyro_G is not None else None)
        return a, g

    def __repr__(self) -> str:
        held = [s for s in ("accelerometer", "gyroscope") if self.device.get(s) is not None]
        return f"Calibration({', '.join(held) or 'empty'})"


def apply(
    calibration: Union[Dict[str, Any], PathLike],
    values: Any,
    sensor: str = "accel",
    specific_force: Any = None,
) -> np.ndarray:
    """Corrects readings ``(n, 3)`` (in the calibration's ``units_in``) with a device
    calibration (a dict, or a file path); returns the corrected ``(n, 3)`` in SI.

    A gyroscope calibration with a g-sensitivity (parameters ``gxx .. gzz``) corrects
    ``M^-1 (raw - B - G a)``: give ``specific_force``, the accelerometer's corrected readings
    (m/s^2, ``(n, 3)``) at the same moments."""
    force = None if specific_force is None else _xyz(specific_force, "specific_force")
    return _native.apply(_calibration_text(calibration), _xyz(values, "values"), sensor, force)


def _calibration_text(calibration: Union[Dict[str, Any], PathLike]) -> str:
    """A device calibration given as a dict or a file path, as JSON text."""
    if isinstance(calibration, dict):
        return json.dumps(calibration)
    with open(calibration, encoding="utf-8") as f:
        return f.read()


def denoise(
    x: Any,
    wavelet: str = "db4",
    level: Optional[int] = None,
    mode: str = "symmetric",
    threshold: str = "soft",
    return_thresholds: bool = False,
) -> Any:
    """Wavelet denoising as ``pywt.waverec`` of the thresholded ``pywt.wavedec``: the
    universal threshold ``sigma * sqrt(2 ln n)`` on every detail level, with ``sigma =
    median(|d1|) / 0.6744897501960817`` (the standard normal's 0.75 quantile) from the finest
    level's details. ``level=None`` decomposes ``min(6, pywt.dwt_max_level(n, wavelet))``
    levels, where PyWavelets' ``wavedec(level=None)`` takes the maximum level: pass
    ``level=pywt.dwt_max_level(len(x), wavelet)`` for PyWavelets' result. An empty ``x`` is
    refused. With ``return_thresholds=True`` also the threshold applied to each detail level,
    finest first (``cD_1`` ... ``cD_n``: the reverse of :func:`wavedec`'s order)."""
    a = np.asarray(x)
    if a.ndim != 1:
        raise BadInputError(f"x: shape {a.shape}; give a 1-d signal")
    y, thresholds = _native.denoise(np.ascontiguousarray(a, dtype=np.float64), wavelet, level, mode, threshold)
    if return_thresholds:
        return y, np.asarray(thresholds)
    return y


def wavedec(x: Any, wavelet: str, mode: str = "symmetric", level: Optional[int] = None) -> List[np.ndarray]:
    """The multi-level discrete wavelet transform as ``pywt.wavedec(x, wavelet, mode,
    level)``: ``[cA_n, cD_n, ..., cD_1]``; ``level=None`` is the maximum level, as there
    (a level above it is refused, where PyWavelets warns)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise BadInputError(f"x: shape {a.shape}; give a 1-d signal")
    return _native.wavedec(np.ascontiguousarray(a), wavelet, mode, level)


def waverec(coeffs: Sequence[Any], wavelet: str, mode: str = "symmetric") -> np.ndarray:
    """The inverse of :func:`wavedec`, as ``pywt.waverec(coeffs, wavelet, mode)``."""
    lists = [np.asarray(c, dtype=np.float64) for c in coeffs]
    if any(c.ndim != 1 for c in lists):
        raise BadInputError("coeffs: give 1-d arrays, as wavedec returns them")
    return _native.waverec([c.tolist() for c in lists], wavelet, mode)


def allan(
    x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave"
) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
    """The overlapping Allan deviation as allantools' ``oadev(x, rate, data_type="freq",
    taus=taus)`` returns it: ``(taus, adev, errors, counts)``, plus the noise figures read
    off the curve. ``taus`` is allantools': ``"octave"`` (m = 1, 2, 4, ...), ``"decade"``
    (1, 2, 4, 10, 20, 40, ...), ``"all"`` (every m; O(n^2)), or cluster times in seconds
    (each rounded to a whole number of samples, duplicates and those out of range dropped)."""
    a = np.asarray(x)
    if a.ndim != 1:
        raise BadInputError(f"x: shape {a.shape}; give a 1-d signal")
    name, given = _taus_args(taus)
    t, d, e, n, (wn, bi, bi_tau, reached, rrw) = _native.allan(
        np.ascontiguousarray(a, dtype=np.float64), float(rate), name, given
    )
    figures = {
        "white_noise_density": wn,
        "bias_instability": bi,
        "bias_instability_tau": bi_tau,
        "bias_instability_is_upper_bound": not reached,
        "rate_random_walk": rrw,
    }
    return t, d, e, n, figures


def _taus_args(taus: Union[str, Sequence[float], np.ndarray]) -> Tuple[str, Optional[List[float]]]:
    if isinstance(taus, str):
        return taus, None
    given = np.asarray(taus, dtype=np.float64)
    if given.ndim != 1:
        raise BadInputError(f"taus: shape {given.shape}; give a 1-d array of cluster times in s")
    return "octave", [float(v) for v in given]


def _deviation(
    kind: str, x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray]
) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    a = np.asarray(x, dtype=np.float64)
    name, given = _taus_args(taus)
    if a.ndim == 1:
        return _native.stability(np.ascontiguousarray(a), float(rate), kind, name, given)
    if a.ndim != 2 or a.shape[1] != 3:
        raise BadInputError(f"x: shape {a.shape}; give a 1-d signal or an (n, 3) array of x, y, z")
    axes = [
        _native.stability(np.ascontiguousarray(a[:, k]), float(rate), kind, name, given)
        for k in range(3)
    ]
    # One length of signal: the same cluster times and counts on every axis.
    return axes[0][0], np.stack([c[1] for c in axes]), np.stack([c[2] for c in axes]), axes[0][3]


def oadev(x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave") -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Overlapping Allan deviation as ``allantools.oadev(x, rate, data_type="freq",
    taus=taus)``: ``(taus, dev, errors, n)``. ``x`` is one signal, or an ``(n, 3)`` array (then
    ``dev`` and ``errors`` are ``(3, k)``, one row per axis). ``taus`` as for :func:`allan`."""
    return _deviation("oadev", x, rate, taus)


def mdev(x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave") -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Modified Allan deviation (NIST SP 1065 eq. 14) as ``allantools.mdev``: it tells
    white from flicker phase noise. Arguments and results as :func:`oadev`."""
    return _deviation("mdev", x, rate, taus)


def tdev(x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave") -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Time deviation ``tau / sqrt(3) * mdev`` (eq. 15) as ``allantools.tdev``; in the
    signal's units times seconds. Arguments and results as :func:`oadev`."""
    return _deviation("tdev", x, rate, taus)


def hdev(x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave") -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hadamard deviation (eq. 18, non-overlapping) as ``allantools.hdev``: blind to a
    linear drift of the rate, for drifting sensors. Arguments and results as :func:`oadev`."""
    return _deviation("hdev", x, rate, taus)


def ohdev(x: Any, rate: float, taus: Union[str, Sequence[float], np.ndarray] = "octave") -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Overlapping Hadamard deviation (eq. 20) as ``allantools.ohdev``. Arguments and
    results as :func:`oadev`."""
    return _deviation("ohdev", x, rate, taus)


ONE_SIGMA_CI = 0.6826894921370859
"""The probability within one standard deviation of a normal's mean (allantools' name)."""


def edf_simple(N: float, m: Any, alpha: int) -> Union[float, np.ndarray]:
    """Equivalent degrees of freedom of an overlapping Allan variance at averaging factor
    ``m`` (a number or an array) from ``N`` phase points (samples + 1), for the power-law
    noise of exponent ``alpha`` (2 white phase, 1 flicker phase, 0 white frequency: a rate
    sensor's white noise, -1 flicker frequency, -2 random walk frequency), by Stein's
    formulas (NIST SP 1065 table 5) as ``allantools.edf_simple``."""
    ms = np.atleast_1d(np.asarray(m, dtype=np.float64))
    out = np.array(_native.edf_simple(float(N), [float(v) for v in ms], int(alpha)))
    return float(out[0]) if np.ndim(m) == 0 else out


def confidence_interval(dev: Any, edf: Any, ci: float = ONE_SIGMA_CI) -> Tuple[Any, Any]:
    """The confidence interval ``(low, high)`` of a deviation estimated with ``edf`` degrees
    of freedom (NIST SP 1065 eq. 45), holding the true deviation with probability ``ci``,
    as ``allantools.confidence_interval``; numbers or arrays. With :func:`oadev` and
    :func:`edf_simple`::

        taus, dev, err, n = oadev(x, rate)
        low, high = confidence_interval(dev, edf_simple(len(x) + 1, taus * rate, alpha=0))
    """
    d = np.atleast_1d(np.asarray(dev, dtype=np.float64))
    e = np.broadcast_to(np.asarray(edf, dtype=np.float64), d.shape)
    pairs = np.array(_native.confidence_interval([float(v) for v in d], [float(v) for v in e], float(ci)))
    if np.ndim(dev) == 0:
        return float(pairs[0, 0]), float(pairs[0, 1])
    return pairs[:, 0], pairs[:, 1]


def still_noise(
    path: PathLike,
    sensor: str = "gyro",
    *,
    format: str = "auto",
    columns: Optional[str] = None,
    rate: Optional[float] = None,
    per_octave: int = 1,
    accel_units: Optional[AccelUnit] = None,
    gyro_units: Optional[GyroUnit] = None,
    calibration: Optional[Union[Dict[str, Any], PathLike]] = None,
    topic: Optional[str] = None,
) -> Dict[str, Any]:
    """The noise of a still log's sensor, as ``imu-calib allan LOG --sensor S --json``:
    per axis (``"x"``, ``"y"``, ``"z"``) the Allan curve (``tau``, ``adev``, ``terms``) and
    its figures (``white_noise_density``, ``bias_instability``, ``rate_random_walk``), their
    units under ``"units"``, and Kalibr's worst-axis figures under ``"kalibr"``. Readings in
    raw counts (``accel_units="counts"``) give figures in counts and no Kalibr figures,
    unless ``calibration`` (a device calibration of those counts: a dict or a file path)
    converts them to SI first."""
    opts = {"sensor": sensor, "per_octave": per_octave, "log": json.loads(_options(locals(), _LOG_SETTINGS))}
    text, _ = _native.still_noise(
        os.fspath(path), None if calibration is None else _calibration_text(calibration), json.dumps(opts)
    )
    return cast(Dict[str, Any], json.loads(text))


def kalibr_imu_yaml(
    path: PathLike,
    *,
    rostopic: Optional[str] = None,
    update_rate: Optional[float] = None,
    format: str = "auto",
    columns: Optional[str] = None,
    rate: Optional[float] = None,
    accel_units: Optional[AccelUnit] = None,
    gyro_units: Optional[GyroUnit] = None,
    calibration: Optional[Union[Dict[str, Any], PathLike]] = None,
    topic: Optional[str] = None,
) -> str:
    """Kalibr's ``imu.yaml`` of a still log holding both sensors (the worst axis of each;
    a random walk no axis shows is an upper bound, said in the file's comment), as
    ``imu-calib allan LOG --kalibr imu.yaml`` writes it; ``update_rate`` defaults to the
    accelerometer's rate, ``rostopic`` to a ROS bag's Imu topic (else ``"/imu0"``). Kalibr's figures are SI: readings in raw counts need
    ``calibration`` (a device calibration of those counts) and are refused without it."""
    opts: Dict[str, Any] = {"kalibr": True, "log": json.loads(_options(locals(), _LOG_SETTINGS))}
    if rostopic is not None:
        opts["rostopic"] = rostopic
    if update_rate is not None:
        opts["update_rate"] = update_rate
    _, yaml = _native.still_noise(
        os.fspath(path), None if calibration is None else _calibration_text(calibration), json.dumps(opts)
    )
    assert yaml is not None
    return yaml


def export(
    calibration: Union[Dict[str, Any], PathLike],
    to: str,
    *,
    noise_from: Optional[PathLike] = None,
    rostopic: Optional[str] = None,
    update_rate: Optional[float] = None,
) -> str:
    """A device calibration (a dict, or a file path) in the file another tool reads, as
    ``imu-calib export --to TO`` writes it: ``"openvins"`` (``kalibr_imu_chain.yaml``),
    ``"kalibr"`` (``imu.yaml``) or ``"imucal"`` (its JSON). ``noise_from`` is a Kalibr
    ``imu.yaml`` or a still log of both sensors, as for :func:`calibrate_log` (else the
    device file's own noise figures, the worst axis of each sensor; then ``update_rate`` is
    needed)."""
    noise = os.fspath(noise_from) if noise_from is not None else None
    text, notes = _native.export(_calibration_text(calibration), to, noise, rostopic, update_rate)
    for note in notes:
        warnings.warn(_errors._warning(*note), stacklevel=2)
    return text
