"""The report's shape for editors and type checkers (docs/json.md says what each key
means): ``calibrate`` and ``calibrate_log`` return a :class:`Report`, each of its ``fits`` a
:class:`Fit`. A test checks these keys against real reports."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, TypedDict

import numpy as np

__all__ = ["Report", "Fit", "NamedMatrix", "WarningRecord", "ErrorRecord"]


class NamedMatrix(TypedDict):
    """A covariance or correlation: the parameters' ``names`` and the ``matrix``."""

    names: List[str]
    matrix: np.ndarray


class WarningRecord(TypedDict, total=False):
    """A warning: its ``code``, ``message`` and the ``hint`` that would address it."""

    code: str
    message: str
    hint: Dict[str, Any]


class ErrorRecord(TypedDict, total=False):
    """Why a fit could not run."""

    code: str
    message: str
    hint: Dict[str, Any]


class Fit(TypedDict, total=False):
    """One method on one input: its estimate (or ``error`` where it could not run)."""

    sensor: str
    method: str
    input: str
    model: str
    error: ErrorRecord
    units: str
    input_units: str
    reference_magnitude: Optional[float]
    reference_source: str
    parameters: Dict[str, float]
    std: Dict[str, float]
    covariance: NamedMatrix
    correlation: NamedMatrix
    sigma0: float
    redundancy: int
    iterations: int
    converged: bool
    condition_number: Optional[float]
    poses_used: int
    samples_used: int
    rmse_fit: float
    rmse_check: Optional[float]
    variance_test: Optional[Dict[str, float]]
    heading_free_std: Optional[Dict[str, float]]
    g_test: Optional[Dict[str, Any]]
    robust: str
    reliability: List[Dict[str, Any]]
    faces: List[Dict[str, str]]
    poses_left_out: List[str]
    warnings: List[WarningRecord]


class Report(TypedDict):
    """A calibration run: the recording, its poses and exclusions, and every fit."""

    format: str
    format_version: int
    tool: Dict[str, str]
    recording: str
    sensor: str
    model: str
    units: str
    input_units: str
    reference_magnitude: Optional[float]
    reference_source: str
    settings: Dict[str, Any]
    noise_from: Optional[str]
    poses: List[Dict[str, Any]]
    segmentation: Dict[str, int]
    exclusions: List[Dict[str, Any]]
    findings: List[Dict[str, Any]]
    warnings: List[WarningRecord]
    fits: List[Fit]
