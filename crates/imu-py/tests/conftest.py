"""Shared fixtures of the Python tests: the repository's files and the CLI binary."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture
def fixtures() -> pathlib.Path:
    return ROOT / "fixtures"


@pytest.fixture
def cli() -> str:
    """The `imu-calib` binary the Rust tests built: IMU_CALIB_BIN, else debug/ or release/
    under CARGO_TARGET_DIR (default: the workspace's target/), else one on PATH."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
    for c in [os.environ.get("IMU_CALIB_BIN"), target / "debug/imu-calib", target / "release/imu-calib"]:
        if c and pathlib.Path(c).is_file():
            return str(c)
    found = shutil.which("imu-calib")
    if found is None:
        pytest.fail("no imu-calib binary: run `cargo build -p imu-cli` or set IMU_CALIB_BIN")
    return found
