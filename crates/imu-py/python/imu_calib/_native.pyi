from typing import Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str
SETTINGS: Dict[str, str]  # each setting's JSON name and its words

def calibrate_arrays(
    t: npt.NDArray[np.int64],
    acc: npt.NDArray[np.float64],
    gyro_t: Optional[npt.NDArray[np.int64]] = None,
    gyro: Optional[npt.NDArray[np.float64]] = None,
    options_json: str = "{}",
) -> str: ...

class NativeRecording:
    """A recording as read, for calibrate_recording."""

def calibrate_recording(recording: NativeRecording, options_json: str = "{}") -> str: ...
def calibrate_log(
    path: str, options_json: str = "{}", html_call: Optional[str] = None
) -> Tuple[str, Optional[str]]: ...
def read_log(path: str, options_json: str = "{}") -> Tuple[
    List[Tuple[str, npt.NDArray[np.int64], npt.NDArray[np.float64]]],
    List[str],
    List[Tuple[int, float, float, Optional[float]]],
    str,
    Tuple[Tuple[Optional[str], str], Tuple[Optional[str], str]],
    NativeRecording,
]: ...
def apply(
    calibration_json: str,
    values: npt.NDArray[np.float64],
    sensor: str = "accel",
    specific_force: Optional[npt.NDArray[np.float64]] = None,
) -> npt.NDArray[np.float64]: ...
def device_file(report_json: str, noise_from: Optional[str] = None) -> str: ...
def export(
    calibration_json: str,
    to: str,
    noise_from: Optional[str] = None,
    rostopic: Optional[str] = None,
    update_rate: Optional[float] = None,
) -> Tuple[str, List[Tuple[Optional[str], str, Optional[Tuple[str, Optional[str], List[str]]]]]]: ...
def still_noise(
    path: str, calibration: Optional[str] = None, options_json: str = "{}"
) -> Tuple[str, Optional[str]]: ...
def normalize_calibration(text: str) -> str: ...
def denoise(
    x: npt.NDArray[np.float64],
    wavelet: str = "db4",
    level: Optional[int] = None,
    mode: str = "symmetric",
    threshold: str = "soft",
) -> Tuple[npt.NDArray[np.float64], List[float]]: ...
def allan(
    x: npt.NDArray[np.float64],
    rate: float,
    taus: str = "octave",
    given: Optional[List[float]] = None,
) -> Tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
    Tuple[float, float, float, bool, Optional[float]],
]: ...
def stability(
    x: npt.NDArray[np.float64],
    rate: float,
    kind: str,
    taus: str = "octave",
    given: Optional[List[float]] = None,
) -> Tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint64],
]: ...
def edf_simple(n: float, m: List[float], alpha: int) -> List[float]: ...
def confidence_interval(dev: List[float], edf: List[float], ci: float) -> List[Tuple[float, float]]: ...
def wavedec(
    x: npt.NDArray[np.float64], wavelet: str, mode: str = "symmetric", level: Optional[int] = None
) -> List[npt.NDArray[np.float64]]: ...
def waverec(coeffs: List[List[float]], wavelet: str, mode: str = "symmetric") -> npt.NDArray[np.float64]: ...
def sensor_matrices(
    calibration_json: str, sensor: str
) -> Tuple[List[List[float]], List[float], Optional[List[List[float]]], str]: ...
