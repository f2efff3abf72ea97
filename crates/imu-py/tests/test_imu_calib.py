"""imu_calib from Python against independent references: the CLI's own JSON (the same
numbers to 1e-12), a simulated truth, PyWavelets, allantools and imucal."""

import json
import math
import pathlib
import sqlite3
import subprocess
import tracemalloc

import numpy as np
import pytest

import imu_calib

FACES = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)
CORNERS = np.array([[a, b, c] for a in (1, -1) for b in (1, -1) for c in (1, -1)], float) / math.sqrt(3)
G = 9.80665
TRUTH_M = np.array([[0.9816, 0.0, 0.0], [0.0014, 0.9793, 0.0], [0.0150, -0.0239, 0.9917]])
TRUTH_B = np.array([0.0695, 0.0338, 0.0078])


def phone(dirs, still=500, turn=200, noise=0.01, seed=7, m=TRUTH_M, b=TRUTH_B):
    """A phone's accelerometer still in each direction (100 Hz), turning between them."""
    rng = np.random.default_rng(seed)
    vals = []
    for k, d in enumerate(dirs):
        vals.append(np.repeat(d[None, :], still, axis=0))
        if k + 1 < len(dirs):
            u = np.linspace(0, 1, turn)[:, None]
            path = d * (1 - u) + dirs[k + 1] * u + np.array([0.3, 0.2, 0.1]) * u * (1 - u)
            vals.append(path / np.linalg.norm(path, axis=1, keepdims=True))
    true = np.concatenate(vals) * G
    raw = true @ m.T + b + rng.normal(0, noise, true.shape)
    t = np.arange(len(raw), dtype=np.int64) * 10_000_000
    return t, raw


def test_the_log_gives_the_numbers_the_cli_prints(fixtures, cli):
    log = str(fixtures / "example.sqlite")
    for sensor, method in [("accel", "all"), ("gyro", "mp")]:
        out = subprocess.run(
            [cli, "calibrate", log, "--sensor", sensor, "--method", method, "--input", "all", "--json", "-q"],
            check=True, capture_output=True, text=True,
        ).stdout
        theirs = json.loads(out)
        ours = imu_calib.calibrate_log(log, sensor=sensor, method=method, input="all")
        assert len(ours["fits"]) == len(theirs["fits"]) > 0
        for a, b in zip(ours["fits"], theirs["fits"]):
            assert (a["method"], a["input"]) == (b["method"], b["input"])
            if "error" in b:
                assert a["error"] == b["error"]
                continue
            for key in ("parameters", "std"):
                for name, v in b[key].items():
                    assert a[key][name] == pytest.approx(v, rel=1e-12, abs=1e-300), (a["method"], key, name)
            np.testing.assert_allclose(a["correlation"]["matrix"], np.array(b["correlation"]["matrix"]), rtol=1e-12, atol=1e-15)
            assert a["sigma0"] == pytest.approx(b["sigma0"], rel=1e-12)
        assert ours["warnings"] == theirs["warnings"]


def test_arrays_in_declared_units_recover_a_simulated_truth():
    t, raw = phone(np.concatenate([FACES, CORNERS]))
    # Declared in g: the same numbers as in m/s^2.
    r_si = imu_calib.calibrate(t, raw, gravity=G, input="rd")
    r_g = imu_calib.calibrate(t, raw / G, gravity=G, input="rd", accel_units="g")
    e = r_si["fits"][0]
    assert r_si["input_units"] == "m/s^2" and r_g["input_units"] == "g"
    truth = dict(zip(["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"],
                     [*TRUTH_B, TRUTH_M[0, 0], TRUTH_M[1, 1], TRUTH_M[2, 2], TRUTH_M[1, 0], TRUTH_M[2, 0], TRUTH_M[2, 1]]))
    for name, v in truth.items():
        est, std = e["parameters"][name], e["std"][name]
        assert abs(est - v) < 4 * std, (name, est, v, std)
        assert r_g["fits"][0]["parameters"][name] == pytest.approx(est, rel=1e-9, abs=1e-12)
    assert e["covariance"]["matrix"].shape == (9, 9)
    np.testing.assert_allclose(np.sqrt(np.diag(e["covariance"]["matrix"])), list(e["std"].values()), rtol=1e-12)
    # The device file corrects readings back to |a| = g.
    dev = imu_calib.device_file(r_si)
    corrected = imu_calib.apply(dev, raw[:500])
    assert np.abs(np.linalg.norm(corrected, axis=1) - G).mean() < 0.02


def test_gyro_g_sensitivity_is_fitted_and_applied_with_the_specific_force():
    """A gyroscope with a known g-sensitivity: ``gyro_model="bias+g"`` finds G within its
    stds, and ``apply`` with the accelerometer's readings as the specific force brings the
    still poses to zero rate; without them it refuses rather than leave G a in."""
    t, raw = phone(np.concatenate([FACES, CORNERS]), m=np.eye(3), b=np.zeros(3))
    g_true = np.array([[1.2e-4, -3e-5, 5e-5], [2e-5, -9e-5, 4e-5], [-6e-5, 8e-5, 1.5e-4]])
    b_true = np.array([3e-3, -2e-3, 1e-3])
    rng = np.random.default_rng(11)
    gyro = b_true + raw @ g_true.T + rng.normal(0, 1e-3, raw.shape)
    r = imu_calib.calibrate(t, raw, t, gyro, sensor="gyro", gyro_model="bias+g")
    e = r["fits"][0]
    assert e["g_test"]["significant"], e["g_test"]
    names = [f"g{a}{b}" for a in "xyz" for b in "xyz"]
    for name, v in zip(["bx", "by", "bz", *names], [*b_true, *g_true.ravel()]):
        assert abs(e["parameters"][name] - v) < 4.5 * e["std"][name], name
    dev = imu_calib.device_file(r)
    assert dev["format_version"] == 3 and "gzz" in dev["gyroscope"]["parameters"]
    still = slice(100, 400)
    w = imu_calib.apply(dev, gyro[still], sensor="gyro", specific_force=raw[still])
    assert np.abs(w.mean(axis=0)).max() < 1.5e-4
    with pytest.raises(imu_calib.BadInputError, match="specific force"):
        imu_calib.apply(dev, gyro[still], sensor="gyro")


def test_c_contiguous_float64_is_read_in_place_and_both_sensors():
    """A C-contiguous float64 array reaches the native layer as it lies: calibrating makes no
    copy of it. numpy's data allocations are traced by tracemalloc (the Rust side's are
    not); the same arrays in Fortran order, which must be copied, show what a copy costs."""
    t, raw = phone(np.concatenate([FACES, CORNERS]), still=5000)
    gt = t[::2] + 123
    rng = np.random.default_rng(3)
    gyro = rng.normal(0, 1e-3, (len(gt), 3)) + [2e-3, -1e-3, 5e-4]
    assert raw.flags.c_contiguous and gyro.flags.c_contiguous and raw.dtype == gyro.dtype == np.float64

    def calibrate_traced(acc, gyr):
        tracemalloc.start()
        try:
            r = imu_calib.calibrate(t, acc, gt, gyr, sensor="gyro")
            return r, tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    r, in_place = calibrate_traced(raw, gyro)
    _, copied = calibrate_traced(np.asfortranarray(raw), np.asfortranarray(gyro))
    assert copied >= raw.nbytes + gyro.nbytes, (copied, raw.nbytes, gyro.nbytes)
    assert in_place < gyro.nbytes / 4, f"{in_place} bytes allocated by numpy: an input was copied"
    bias = [r["fits"][0]["parameters"][k] for k in ("bx", "by", "bz")]
    np.testing.assert_allclose(bias, [2e-3, -1e-3, 5e-4], atol=5e-5)


def test_denoise_equals_pywavelets():
    pywt = pytest.importorskip("pywt")
    rng = np.random.default_rng(11)
    for wavelet, mode, n, rule, level in [("db4", "symmetric", 1000, "soft", 6), ("sym8", "periodization", 777, "hard", 4), ("coif3", "reflect", 640, "garrote", 3)]:
        x = 9.8 + 0.2 * np.sin(np.arange(n) / 30.0) + rng.normal(size=n) * 0.05
        coeffs = pywt.wavedec(x, wavelet, mode, level=level)
        sigma = np.median(np.abs(coeffs[-1])) / 0.6744897501960817
        thr = sigma * np.sqrt(2 * np.log(n))
        want = pywt.waverec([coeffs[0]] + [pywt.threshold(c, thr, mode=rule) for c in coeffs[1:]], wavelet, mode)[:n]
        got = imu_calib.denoise(x, wavelet=wavelet, level=level, mode=mode, threshold=rule)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)


def test_allan_equals_allantools():
    allantools = pytest.importorskip("allantools")
    rng = np.random.default_rng(5)
    x = rng.normal(0, 0.01, 50_000) + np.cumsum(rng.normal(0, 1e-5, 50_000))
    taus, adev, err, n, figures = imu_calib.allan(x, 100.0)
    t2, d2, e2, n2 = allantools.oadev(x, rate=100.0, data_type="freq", taus="octave")
    np.testing.assert_allclose(taus, t2, rtol=1e-12)
    np.testing.assert_allclose(adev, d2, rtol=1e-9)
    np.testing.assert_allclose(err, e2, rtol=1e-9)
    np.testing.assert_array_equal(n, n2)
    assert figures["white_noise_density"] == pytest.approx(0.001, rel=0.1)


@pytest.mark.parametrize(
    "taus",
    ["decade", "all", [0.01, 0.013, 0.02, 0.02, 0.5, 0.0001, 3.33, 10.0, 1e6], np.array([0.05, 0.015])],
    ids=["decade", "all", "list", "array"],
)
def test_allan_takes_allantools_taus(taus):
    """`taus` as allantools takes it: its keywords and explicit cluster times (rounded to
    whole samples, out-of-range and repeated ones dropped), the same taus, deviations,
    errors and counts as allantools' oadev."""
    allantools = pytest.importorskip("allantools")
    rng = np.random.default_rng(11)
    x = rng.normal(0, 0.01, 3_000) + np.cumsum(rng.normal(0, 1e-5, 3_000))
    t1, d1, e1, n1, _ = imu_calib.allan(x, 100.0, taus=taus)
    t2, d2, e2, n2 = allantools.oadev(x, rate=100.0, data_type="freq", taus=taus)
    assert len(t1) == len(t2) > 1
    np.testing.assert_allclose(t1, t2, rtol=1e-12)
    np.testing.assert_allclose(d1, d2, rtol=1e-9)
    np.testing.assert_allclose(e1, e2, rtol=1e-9)
    np.testing.assert_array_equal(n1, n2)


@pytest.mark.parametrize("kind", ["oadev", "mdev", "tdev", "hdev", "ohdev"])
@pytest.mark.parametrize("taus", ["octave", "decade", [0.02, 0.03, 0.5, 2.0]], ids=["octave", "decade", "list"])
def test_deviations_equal_allantools(kind, taus):
    """Each deviation allantools gives, on a drifting signal (white noise, a random walk and
    a linear drift), with its taus, errors and counts; an (n, 3) array gives one row per
    axis, each the 1-d call's."""
    allantools = pytest.importorskip("allantools")
    rng = np.random.default_rng(21)
    n = 6_000
    xyz = (
        rng.normal(0, 0.01, (n, 3))
        + np.cumsum(rng.normal(0, 1e-4, (n, 3)), axis=0)
        + np.linspace(0, 0.05, n)[:, None] * [1, -2, 3]
    )
    ours = getattr(imu_calib, kind)
    for k in range(3):
        t1, d1, e1, n1 = ours(xyz[:, k], 100.0, taus=taus)
        t2, d2, e2, n2 = getattr(allantools, kind)(xyz[:, k], rate=100.0, data_type="freq", taus=taus)
        assert len(t1) == len(t2) > 2
        np.testing.assert_allclose(t1, t2, rtol=1e-12)
        np.testing.assert_allclose(d1, d2, rtol=1e-9)
        np.testing.assert_allclose(e1, e2, rtol=1e-9)
        np.testing.assert_array_equal(n1, n2)
    t3, d3, e3, n3 = ours(xyz, 100.0, taus=taus)
    assert d3.shape == (3, len(t3)) and e3.shape == d3.shape
    for k in range(3):
        np.testing.assert_array_equal(d3[k], ours(xyz[:, k], 100.0, taus=taus)[1])


def test_confidence_intervals_equal_allantools():
    """Equivalent degrees of freedom for every noise type and the chi-square interval at
    one sigma and at 95 %, as allantools computes them (scipy's chi-square inside)."""
    allantools = pytest.importorskip("allantools")
    rng = np.random.default_rng(3)
    x = rng.normal(0, 0.01, 20_000)
    taus, dev, _, _ = imu_calib.oadev(x, 100.0)
    m = np.round(taus * 100.0)
    N = len(x) + 1
    assert imu_calib.ONE_SIGMA_CI == pytest.approx(allantools.ci.ONE_SIGMA_CI, rel=1e-15)
    for alpha in (2, 1, 0, -1, -2):
        ours = imu_calib.edf_simple(N, m, alpha)
        theirs = np.array([allantools.edf_simple(N, int(mm), alpha) for mm in m])
        np.testing.assert_allclose(ours, theirs, rtol=1e-12)
        for ci in (imu_calib.ONE_SIGMA_CI, 0.95):
            lo, hi = imu_calib.confidence_interval(dev, ours, ci)
            want = np.array([allantools.confidence_interval(d, e, ci) for d, e in zip(dev, theirs)])
            np.testing.assert_allclose(lo, want[:, 0], rtol=1e-9)
            np.testing.assert_allclose(hi, want[:, 1], rtol=1e-9)
    assert imu_calib.edf_simple(N, 4, 0) == pytest.approx(allantools.edf_simple(N, 4, 0), rel=1e-12)
    with pytest.raises(imu_calib.BadInputError, match="alpha"):
        imu_calib.edf_simple(N, 4, 3)


@pytest.mark.parametrize("wavelet", ["haar", "db4", "sym8", "coif3", "bior1.3", "bior3.5", "bior6.8", "rbio2.4", "rbio4.4"])
@pytest.mark.parametrize("mode", ["symmetric", "periodization", "zero", "smooth"])
def test_wavedec_and_waverec_are_pywavelets(wavelet, mode):
    """The coefficients themselves, level None (the maximum) and 3, and the inverse, as
    PyWavelets gives them; and the thresholds denoise applied, from pywt's coefficients."""
    pywt = pytest.importorskip("pywt")
    rng = np.random.default_rng(8)
    x = np.sin(np.arange(777) * 0.05) + rng.normal(0, 0.2, 777)
    for level in (None, 3):
        ours = imu_calib.wavedec(x, wavelet, mode=mode, level=level)
        theirs = pywt.wavedec(x, wavelet, mode=mode, level=level)
        assert len(ours) == len(theirs)
        for a, b in zip(ours, theirs):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            imu_calib.waverec(ours, wavelet, mode=mode), pywt.waverec(theirs, wavelet, mode=mode), rtol=0, atol=1e-12
        )
    y, thresholds = imu_calib.denoise(x, wavelet=wavelet, level=3, mode=mode, return_thresholds=True)
    d1 = pywt.wavedec(x, wavelet, mode=mode, level=3)[-1]
    universal = np.median(np.abs(d1)) / 0.6744897501960817 * np.sqrt(2 * np.log(len(x)))
    np.testing.assert_allclose(thresholds, [universal] * 3, rtol=1e-12)
    np.testing.assert_array_equal(y, imu_calib.denoise(x, wavelet=wavelet, level=3, mode=mode))


def test_sps_on_six_faces_is_imucal_ferraris():
    imucal = pytest.importorskip("imucal")
    from imucal import FerrarisCalibration
    from imucal.ferraris_calibration import FerrarisSignalRegions

    m = TRUTH_M + np.array([[0, 0.004, -0.003], [0, 0, 0.002], [0, 0, 0]])  # a full M
    still, turn = 800, 150
    t, raw = phone(FACES, still=still, turn=turn, m=m, seed=9)
    # The same 6 s of each face for both (Ferraris's closed form averages each face with
    # equal weight: the least squares of SPS on RD does the same when the faces hold equal
    # numbers of samples).
    names = ["z_p", "z_a", "x_p", "x_a", "y_p", "y_a"]
    spans, regions = [], {}
    for k, face in enumerate(names):
        i0 = k * (still + turn) + 100
        spans.append((face, t[i0] * 1e-9, t[i0 + 599] * 1e-9))
        regions[f"acc_{face}"] = raw[i0 : i0 + 600]
        regions[f"gyr_{face}"] = np.zeros((600, 3))
    report = imu_calib.calibrate(t, raw, method="sps", input="rd", model=12, gravity=G, poses=spans)
    fit = report["fits"][0]
    assert fit["samples_used"] == 3600, fit
    for k, axis in enumerate("xyz"):
        # One turn of 360 deg about each axis in 10 s (imucal needs them for the gyroscope).
        w = np.zeros((1000, 3))
        w[:, k] = -36.0
        regions[f"acc_{axis}_rot"] = np.zeros((1000, 3))
        regions[f"gyr_{axis}_rot"] = w
    info = FerrarisCalibration(grav=G, expected_angle=-360).compute(
        FerrarisSignalRegions(**regions), 100.0, from_acc_unit="m/s^2", from_gyr_unit="deg/s"
    )
    theirs = info.K_a @ info.R_a
    p = fit["parameters"]
    ours = np.array([[p["sx"], p["mxy"], p["mxz"]], [p["myx"], p["sy"], p["myz"]], [p["mzx"], p["mzy"], p["sz"]]])
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)
    # The bias: least squares averages each axis over all six faces (sum of a = 0), where
    # Ferraris takes only the two faces along that axis (eq. 20): two estimators of it.
    b = np.array([p["bx"], p["by"], p["bz"]])
    six = np.mean([regions[f"acc_{f}"].mean(axis=0) for f in names], axis=0)
    np.testing.assert_allclose(b, six, rtol=0, atol=1e-12)
    std = np.array([fit["std"][k] for k in ("bx", "by", "bz")])
    assert np.all(np.abs(b - info.b_a) < 4 * std * np.sqrt(3)), (b, info.b_a, std)


def test_bad_input_raises_the_typed_exception():
    t, raw = phone(FACES[:2])
    with pytest.raises(imu_calib.BadInputError, match="int64 nanoseconds"):
        imu_calib.calibrate(t.astype(float), raw)
    with pytest.raises(imu_calib.BadInputError, match=r"\(n, 3\)"):
        imu_calib.calibrate(t, raw[:, :2])
    with pytest.raises(imu_calib.BadInputError, match="timestamps"):
        imu_calib.calibrate(t[:-1], raw)
    with pytest.raises(imu_calib.BadInputError, match="g"):
        imu_calib.calibrate(t, raw / G)  # in g, declared m/s^2: the unit check
    with pytest.raises(imu_calib.NotEnoughPosesError):
        imu_calib.calibrate(t, raw)  # two poses for nine parameters
    with pytest.raises(imu_calib.BadInputError, match="sensor"):
        imu_calib.calibrate(t, raw, sensor="magnetometer")
    with pytest.raises(imu_calib.ImuCalibError):
        imu_calib.calibrate_log("/no/such/log.sqlite")
    nan = raw.copy()
    nan[:] = np.nan
    with pytest.raises(imu_calib.BadInputError):
        imu_calib.calibrate(t, nan)
    assert issubclass(imu_calib.NotConvergedError, imu_calib.ImuCalibError)


def test_every_setting_of_the_library_is_worded_for_python():
    """Every setting a library hint can name is either a keyword some function of the
    package takes, or made by a function the hint names, or one only the command line
    takes (said here): a setting the library adds fails this until the package words it."""
    import inspect

    from imu_calib import _errors, _native

    command_line_only = {"init_still", "gyro_bias", "gyro_scale", "replace_outputs", "follow_idle"}
    names = set(_native.SETTINGS)
    assert "accel_units" in names and len(names) >= 20
    assert names == set(_errors._KEYWORDS) | set(_errors._MADE_BY) | command_line_only, (
        names ^ (set(_errors._KEYWORDS) | set(_errors._MADE_BY) | command_line_only)
    )
    keywords = {
        p
        for f in vars(imu_calib).values()
        if inspect.isfunction(f) and f.__module__ == "imu_calib"
        for p in inspect.signature(f).parameters
    }
    assert set(_errors._KEYWORDS.values()) <= keywords, set(_errors._KEYWORDS.values()) - keywords
    for made in _errors._MADE_BY.values():
        assert made.split("make it with ")[1].split("(")[0] in keywords | set(dir(imu_calib))
    # A setting without a keyword is worded by what it is, never as a flag.
    assert _errors._hint_words("init_still", None, []) == "set the initial still period"


def test_hints_are_worded_as_keywords_and_errors_carry_their_code(tmp_path):
    """The same g-unit log the CLI answers with ``--accel-units g``: here the keyword, and
    no flag; the exception's class, code and setting come from the library's error kind,
    not from its words."""
    t, raw = phone(np.concatenate([FACES, CORNERS]))
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.calibrate(t, raw / G)
    msg = str(e.value)
    assert "declare the accelerometer's units as g" in msg
    assert msg.endswith('(pass accel_units="g")'), msg
    assert "--" not in msg
    assert (e.value.code, e.value.setting, e.value.value) == ("units", "accel_units", "g")
    # With the keyword it says, the same samples calibrate.
    r = imu_calib.calibrate(t, raw / G, accel_units="g", gravity=G)
    assert r["input_units"] == "g"
    # A text log without a time column: the sample rate, as the keyword `rate`.
    text = tmp_path / "no_time.txt"
    np.savetxt(text, raw)
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.calibrate_log(text, columns="ax,ay,az")
    assert e.value.setting == "rate" and "pass rate=..." in str(e.value), str(e.value)
    # Without the columns either: both keywords in one message, the columns' likely value.
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.calibrate_log(text)
    assert 'pass columns="ax,ay,az" and rate=...' in str(e.value), str(e.value)
    # Two poses for nine parameters: the class by the error's code.
    with pytest.raises(imu_calib.NotEnoughPosesError) as e:
        imu_calib.calibrate(*phone(FACES[:2]))
    assert e.value.code == "not_enough_poses" and e.value.setting is None


KALIBR = """accelerometer_noise_density: {n}
accelerometer_random_walk: 1.0e-9
gyroscope_noise_density: 1.7e-4
gyroscope_random_walk: 2.0e-5
rostopic: /imu0
update_rate: 100.0
"""


def test_kalibr_noise_weighs_the_fit_and_reaches_the_device_file(tmp_path):
    """A Kalibr imu.yaml as the noise: with the simulator's true density (0.01 per sample
    at 100 Hz: N = 1e-3 /sqrt(Hz)) RD's sigma0 is near 1, with twice it near 1/2; the
    device file holds the file's figures."""
    t, raw = phone(np.concatenate([FACES, CORNERS]), noise=0.01, seed=11)
    log = tmp_path / "log.csv"
    np.savetxt(log, np.column_stack([t * 1e-9, raw]), delimiter=",", header="t,ax,ay,az", comments="")
    sigma0 = {}
    for n in (1e-3, 2e-3):
        yaml = tmp_path / f"imu_{n}.yaml"
        yaml.write_text(KALIBR.format(n=n))
        r = imu_calib.calibrate_log(log, input="rd", gravity=G, noise_from=yaml)
        sigma0[n] = r["fits"][0]["sigma0"]
        assert r["noise_from"] == str(yaml)
    # phone() draws normal noise of std 0.01 per sample: N sqrt(100 Hz) = 0.01.
    assert abs(sigma0[1e-3] - 1.0) < 0.05, sigma0
    assert abs(sigma0[2e-3] / sigma0[1e-3] - 0.5) < 1e-6, sigma0
    dev = imu_calib.device_file(r, noise_from=yaml)
    noise = dev["accelerometer"]["noise"]
    assert noise["white_noise_density"] == [2e-3] * 3
    assert noise["random_walk"] == [1e-9] * 3
    assert imu_calib.device_file(r)["accelerometer"]["noise"] is None


def test_still_noise_and_kalibr_yaml_recover_a_known_density(tmp_path):
    """A still log of white noise with a known density (N = sigma / sqrt(rate)): the
    per-axis white-noise density within 10 % of it, Kalibr's worst axis of both sensors in
    the imu.yaml, the random walk an upper bound said so (pure white noise has none)."""
    rng = np.random.default_rng(5)
    n, rate = 60_000, 200.0
    sigma_a = np.array([0.02, 0.03, 0.04])  # m/s^2 per sample
    sigma_g = np.array([0.002, 0.001, 0.003])  # rad/s per sample
    acc = rng.normal(0, 1, (n, 3)) * sigma_a + [0.0, 0.0, G]
    gyr = rng.normal(0, 1, (n, 3)) * sigma_g
    log = tmp_path / "still.csv"
    np.savetxt(log, np.column_stack([np.arange(n) / rate, acc, gyr]), delimiter=",",
               header="t,ax,ay,az,gx,gy,gz", comments="")
    noise = imu_calib.still_noise(log, "accel")
    for axis, s in zip("xyz", sigma_a):
        got = noise[axis]["white_noise_density"]
        assert abs(got / (s / math.sqrt(rate)) - 1) < 0.1, (axis, got)
    assert noise["samples"] == n and abs(noise["rate_hz"] - rate) < 1e-6
    yaml = imu_calib.kalibr_imu_yaml(log, rostopic="/imu1")
    fields = dict(
        line.split(": ", 1) for line in yaml.splitlines() if line and not line.startswith("#")
    )
    assert fields["rostopic"].strip("'\"") == "/imu1"
    n_acc = float(fields["accelerometer_noise_density"])
    n_gyr = float(fields["gyroscope_noise_density"])
    assert abs(n_acc / (sigma_a.max() / math.sqrt(rate)) - 1) < 0.1, n_acc
    assert abs(n_gyr / (sigma_g.max() / math.sqrt(rate)) - 1) < 0.1, n_gyr
    assert abs(float(fields["update_rate"]) - rate) < 1e-6
    assert "random walk is an upper bound" in yaml


def test_still_noise_of_counts_is_in_counts_and_si_with_a_calibration(tmp_path):
    """Raw counts (400 counts per m/s^2, 4000 per rad/s): the figures in counts and labelled
    so, no Kalibr figures; Kalibr's file refused without a calibration (in Python's words);
    with a calibration of those counts, SI figures within 10 % of the truth."""
    rng = np.random.default_rng(9)
    n, rate, ka, kg = 60_000, 100.0, 400.0, 4000.0
    acc = 33000 + ka * (rng.normal(0, 0.02, (n, 3)) + [0.0, 0.0, G])
    gyr = 32768 + kg * rng.normal(0, 0.001, (n, 3))
    log = tmp_path / "still.csv"
    np.savetxt(log, np.column_stack([np.arange(n) / rate, acc, gyr]), delimiter=",",
               header="t,ax,ay,az,gx,gy,gz", comments="")
    counts = dict(accel_units="counts", gyro_units="counts")
    noise = imu_calib.still_noise(log, "accel", **counts)
    assert noise["units"]["adev"] == "counts"
    assert abs(noise["x"]["white_noise_density"] / (0.02 * ka / math.sqrt(rate)) - 1) < 0.1
    assert noise["kalibr"] is None
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.kalibr_imu_yaml(log, **counts)
    assert "calibration=" in str(e.value) and "--" not in str(e.value)

    def entry(scale, offset, out):
        names = ["bx", "by", "bz", "sx", "sy", "sz", "myx", "mzx", "mzy"]
        return {"units_in": "counts", "units": "counts", "units_out": out, "model": "9",
                "parameters": dict(zip(names, [offset] * 3 + [scale] * 3 + [0.0] * 3))}
    dev = {"format": "imu-calib device calibration", "format_version": 3,
           "tool": {"name": "test", "version": "0"}, "created": "",
           "device": None, "comment": None,
           "accelerometer": entry(ka, 33000.0, "m/s^2"),
           "gyroscope": entry(kg, 32768.0, "rad/s")}
    si = imu_calib.still_noise(log, "gyro", calibration=dev, **counts)
    assert si["units"]["adev"] == "rad/s"
    for axis in "xyz":
        assert abs(si[axis]["white_noise_density"] / (0.001 / math.sqrt(rate)) - 1) < 0.1
    yaml = imu_calib.kalibr_imu_yaml(log, calibration=dev, **counts)
    fields = dict(
        line.split(": ", 1) for line in yaml.splitlines() if line and not line.startswith("#")
    )
    assert abs(float(fields["accelerometer_noise_density"]) / (0.02 / math.sqrt(rate)) - 1) < 0.1


def test_export_kalibr_takes_the_worst_axis_of_the_device_files_noise(tmp_path):
    """Kalibr's imu.yaml from a device file's own noise figures: each sensor's worst axis
    (the largest N and K); without the gyroscope's figures it is refused, with the
    Python way to make them."""
    t, raw = phone(np.concatenate([FACES, CORNERS]))
    dev = imu_calib.device_file(imu_calib.calibrate(t, raw, gravity=G))
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.export(dev, "kalibr", update_rate=100.0)
    assert "kalibr_imu_yaml(still_log)" in str(e.value) and "--" not in str(e.value)
    acc = dev["accelerometer"]
    acc["noise"] = {"white_noise_density": [1e-3, 3e-3, 2e-3], "random_walk": [4e-4, 1e-4, 2e-4],
                    "bias_instability": None, "source": "test"}
    gyr = dict(acc, units="rad/s", units_in="rad/s", units_out="rad/s")
    gyr["noise"] = {"white_noise_density": [2e-4, 1e-4, 5e-4], "random_walk": [1e-5, 3e-5, 2e-5],
                    "bias_instability": None, "source": "test"}
    dev["gyroscope"] = gyr
    yaml = imu_calib.export(dev, "kalibr", update_rate=200.0, rostopic="/imu3")
    fields = dict(l.split(": ", 1) for l in yaml.splitlines() if l and not l.startswith("#"))
    assert float(fields["accelerometer_noise_density"]) == 3e-3
    assert float(fields["accelerometer_random_walk"]) == 4e-4
    assert float(fields["gyroscope_noise_density"]) == 5e-4
    assert float(fields["gyroscope_random_walk"]) == 3e-5
    assert float(fields["update_rate"]) == 200.0 and fields["rostopic"].strip("'\"") == "/imu3"
    # From a still log of known white noise instead: each sensor's worst axis of its Allan
    # deviation, N = sigma / sqrt(rate) within 10 %.
    rng = np.random.default_rng(8)
    n, rate = 60_000, 200.0
    sa, sg = np.array([0.02, 0.04, 0.03]), np.array([0.001, 0.002, 0.003])
    still = tmp_path / "still.csv"
    np.savetxt(still, np.column_stack([np.arange(n) / rate,
                                      rng.normal(0, 1, (n, 3)) * sa + [0, 0, G],
                                      rng.normal(0, 1, (n, 3)) * sg]),
               delimiter=",", header="t,ax,ay,az,gx,gy,gz", comments="")
    yaml = imu_calib.export(dev, "kalibr", noise_from=still)
    fields = dict(l.split(": ", 1) for l in yaml.splitlines() if l and not l.startswith("#"))
    assert abs(float(fields["accelerometer_noise_density"]) / (0.04 / math.sqrt(rate)) - 1) < 0.1
    assert abs(float(fields["gyroscope_noise_density"]) / (0.003 / math.sqrt(rate)) - 1) < 0.1


def test_an_unknown_option_is_refused_by_the_native_layer():
    """The Python signatures refuse a misspelt keyword; the options beneath them too."""
    t, raw = phone(FACES)
    with pytest.raises(imu_calib.BadInputError, match="unknown field `gravty`"):
        imu_calib._native.calibrate_arrays(t, raw, None, None, '{"gravty": 9.8}')


def test_read_log_and_calibration_files(fixtures, tmp_path):
    path = fixtures / "example.sqlite"
    log = imu_calib.read_log(path)
    acc = log["streams"]["accelerometer"]
    assert acc["t"].dtype == np.int64 and acc["values"].shape == (len(acc["t"]), 3)
    # The same rows as Python's own sqlite3 reads from the file, less the rows the reader
    # says it dropped: those with a non-finite value and those repeating a timestamp.
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT timestamp_ns, x, y, z FROM accelerometer ORDER BY rowid").fetchall()
        fixes = db.execute("SELECT timestamp_ns, latitude_deg, longitude_deg, altitude_m FROM location").fetchall()
    # SQLite keeps a value it cannot read as a number ("NaN") as text.
    finite = [r for r in rows if all(isinstance(v, (int, float)) and math.isfinite(v) for v in r[1:])]
    kept, seen = [], set()
    for r in sorted(finite, key=lambda r: r[0]):
        if r[0] not in seen:
            seen.add(r[0])
            kept.append(r)
    assert len(rows) - len(finite) == 3 and len(finite) - len(kept) == 2
    np.testing.assert_array_equal(acc["t"], [r[0] for r in kept])
    np.testing.assert_array_equal(acc["values"], [r[1:] for r in kept])
    said = " ".join(str(f) for f in log["findings"])
    assert "3 rows with NaN/inf/NULL values dropped" in said and "2 rows repeating a timestamp dropped" in said, said
    assert [tuple(f) for f in log["location"]] == [tuple(f) for f in fixes]
    old = imu_calib.read_calibration(fixtures / "calibration/v1-accel.json")
    assert old["format_version"] == 3 and old["accelerometer"]["model"] == "9"
    imu_calib.write_calibration(old, tmp_path / "dev.json")
    with pytest.raises(FileExistsError):
        imu_calib.write_calibration(old, tmp_path / "dev.json")
    again = imu_calib.read_calibration(tmp_path / "dev.json")
    assert again["accelerometer"]["parameters"] == old["accelerometer"]["parameters"]
    corrected = imu_calib.apply(tmp_path / "dev.json", acc["values"][:10])
    assert corrected.shape == (10, 3)


def test_imucal_reads_the_file_we_write_and_corrects_alike(fixtures, cli, tmp_path):
    imucal = pytest.importorskip("imucal")
    src = fixtures / "calibration/v1-accel.json"
    out = tmp_path / "imucal.json"
    subprocess.run([cli, "export", str(src), "--to", "imucal", "--out", str(out), "-q"], check=True)
    info = imucal.FerrarisCalibrationInfo.from_json_file(out)
    rng = np.random.default_rng(2)
    acc = rng.normal(0, 9.8, (50, 3))
    gyr = rng.normal(0, 0.1, (50, 3))
    acc_c, _ = info.calibrate(acc, gyr, info.from_acc_unit, info.from_gyr_unit)
    np.testing.assert_allclose(acc_c, imu_calib.apply(src, acc), rtol=1e-12, atol=1e-12)


def test_export_warns_of_an_identity_written_for_a_missing_sensor(fixtures):
    """An accelerometer-only device file for imucal: the gyroscope is the identity, and a
    warning says so, with the library's code (a UserWarning, for filters that take those)."""
    src = fixtures / "calibration/v1-accel.json"
    with pytest.warns(imu_calib.ImuCalibWarning, match="no gyroscope calibration") as caught:
        text = imu_calib.export(src, "imucal")
    (w,) = caught
    assert issubclass(w.category, UserWarning)
    assert w.message.code == "identity_written", w.message.code
    assert w.message.__class__.__module__ == "imu_calib"
    assert json.loads(text)["K_g"][0][0] == 1.0


def test_a_logs_given_poses_give_the_clis_numbers(fixtures, cli):
    """Poses from a column of the log (imucal's annotated session), as the CLI takes them:
    the same fit, number for number; the log's options refuse an unknown key beneath the
    signature too."""
    session = str(fixtures / "imucal" / "turns_annotated.csv")
    out = subprocess.run(
        [cli, "calibrate", session, "--rate", "100", "--units", "counts", "--gravity", "9.81",
         "--poses-from-column", "part", "--sensor", "accel", "--method", "sps", "--model", "12",
         "--json", "-q"],
        check=True, capture_output=True, text=True,
    ).stdout
    theirs = json.loads(out)["fits"][0]
    ours = imu_calib.calibrate_log(
        session, rate=100, units="counts", gravity=9.81, poses_from_column="part",
        sensor="accel", method="sps", model=12,
    )["fits"][0]
    assert ours["parameters"] == pytest.approx(theirs["parameters"], rel=1e-12)
    assert ours["std"] == pytest.approx(theirs["std"], rel=1e-12)
    with pytest.raises(imu_calib.BadInputError, match="unknown field `colums`"):
        imu_calib._native.read_log(session, '{"colums": "t,ax,ay,az"}')
    with pytest.raises(imu_calib.BadInputError, match="unknown field `pose_fle`"):
        imu_calib._native.calibrate_log(session, '{"pose_fle": "x.json"}')


def test_ros_bags_are_read_with_their_imu_topic(fixtures):
    """A ROS 1 bag of two Imu topics (written by rosbags): the topic is asked for, in
    Python's words; named, its samples come back; a ROS 2 bag folder reads as it is."""
    bag = str(fixtures / "ros" / "two_imus.bag")
    with pytest.raises(imu_calib.BadInputError) as e:
        imu_calib.read_log(bag)
    assert "/imu0, /imu1" in str(e.value) and e.value.setting == "topic"
    log = imu_calib.read_log(bag, topic="/imu0")
    assert log["streams"]["accelerometer"]["values"].shape == (50, 3)
    rows = np.loadtxt(fixtures / "ros" / "session.csv", delimiter=",", skiprows=1, max_rows=200)
    ros2 = imu_calib.read_log(str(fixtures / "ros" / "short_db3"))
    np.testing.assert_array_equal(ros2["streams"]["accelerometer"]["values"], rows[:, 1:4])
    np.testing.assert_array_equal(ros2["streams"]["gyroscope"]["values"], rows[:, 4:7])


def test_report_html_is_the_page_the_cli_writes(fixtures, cli, tmp_path):
    """The page from Python is the CLI's `--report` page but for its provenance (the call,
    the time), its report is calibrate_log's, and a notebook shows it in an iframe."""
    import html
    import re

    log = str(fixtures / "example.sqlite")
    page = imu_calib.report_html(log, sensor="accel", method="all")
    out = tmp_path / "cli.html"
    subprocess.run(
        [cli, "-q", "calibrate", log, "--sensor", "accel", "--method", "all", "--report", str(out)],
        check=True, capture_output=True,
    )
    provenance = re.compile(r'<section id="provenance">.*?</section>', re.S)
    assert provenance.sub("", page) == provenance.sub("", out.read_text())
    # The provenance names the call and the log's digest (hashlib's).
    import hashlib

    assert "imu_calib.report_html(" in page
    assert hashlib.sha256((fixtures / "example.sqlite").read_bytes()).hexdigest() in page
    ours = imu_calib.calibrate_log(log, sensor="accel", method="all")
    assert [f["parameters"] for f in page.report["fits"] if "parameters" in f] == [
        f["parameters"] for f in ours["fits"] if "parameters" in f
    ]
    shown = page._repr_html_()
    assert shown.startswith("<iframe sandbox srcdoc=")
    assert html.unescape(re.search(r'srcdoc="([^"]*)"', shown).group(1)) == page
    # A page is written as a new file, never over one (nor over a link to one), and no
    # staged file is left behind.
    page.save(tmp_path / "page.html")
    assert (tmp_path / "page.html").read_text() == page
    with pytest.raises(FileExistsError):
        page.save(tmp_path / "page.html")
    (tmp_path / "link.html").symlink_to(tmp_path / "cli.html")
    before = out.read_text()
    with pytest.raises(FileExistsError):
        page.save(tmp_path / "link.html")
    assert out.read_text() == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".imu-calib-")]
    # calibrate_log's keywords, checked as there.
    with pytest.raises(TypeError):
        imu_calib.report_html(log, sensr="accel")


def test_errors_are_the_packages_own_picklable_and_builtin_kinds(tmp_path):
    """Exceptions live in imu_calib (tracebacks and pickle name them so), survive pickling
    with their attributes (multiprocessing, joblib), and are the built-ins they mean."""
    import pickle

    with pytest.raises(imu_calib.MissingFileError) as missing:
        imu_calib.calibrate_log(tmp_path / "no-such.sqlite")
    e = missing.value
    assert isinstance(e, FileNotFoundError) and isinstance(e, imu_calib.BadInputError)
    assert e.filename == str(tmp_path / "no-such.sqlite") and e.code == "file"
    assert type(e).__module__ == "imu_calib" and type(e).__qualname__ == "MissingFileError"
    back = pickle.loads(pickle.dumps(e))
    assert (type(back), str(back), back.filename, back.code) == (type(e), str(e), e.filename, e.code)

    t, raw = phone(FACES[:2])
    with pytest.raises(imu_calib.NotEnoughPosesError) as few:
        imu_calib.calibrate(t, raw)
    assert isinstance(few.value, ValueError)
    back = pickle.loads(pickle.dumps(few.value))
    assert type(back) is imu_calib.NotEnoughPosesError and str(back) == str(few.value)

    with pytest.raises(imu_calib.BadInputError) as units:
        imu_calib.calibrate(t, raw / G)  # readings in g, declared m/s^2
    assert isinstance(units.value, ValueError)
    back = pickle.loads(pickle.dumps(units.value))
    assert (back.code, back.setting, back.value) == (units.value.code, "accel_units", "g")
    assert issubclass(imu_calib.NotConvergedError, RuntimeError)
    # Raised by the Python layer itself, the same classes.
    with pytest.raises(ValueError):
        imu_calib.calibrate(t, raw[:, :2])


def test_defects_of_the_first_try_are_answered_in_their_own_words():
    """`all` is among the methods and inputs named; 32-bit timestamps (4.3 s of ns at most)
    are refused as not ns; an empty signal is empty."""
    t, raw = phone(FACES)
    with pytest.raises(imu_calib.BadInputError, match="turns or all"):
        imu_calib.calibrate(t, raw, method="foo")
    with pytest.raises(imu_calib.BadInputError, match="dd or all"):
        imu_calib.calibrate(t, raw, input="xx")
    for dtype in (np.int32, np.uint32, np.int16):
        with pytest.raises(imu_calib.BadInputError, match="not ns"):
            imu_calib.calibrate((t // 10_000_000).astype(dtype), raw)
    with pytest.raises(imu_calib.BadInputError, match="empty"):
        imu_calib.denoise([])
    # Unsigned 64-bit nanoseconds are nanoseconds.
    t, raw = phone(np.vstack([FACES, CORNERS]))
    assert imu_calib.calibrate(t.astype(np.uint64), raw)["fits"][0]["parameters"]


def test_the_gyroscope_alone_finds_its_poses_and_its_bias(fixtures):
    """The documented gyroscope-only call: the poses come from the gyroscope's own
    stillness, and the bias is the simulation's truth within 3 stds on every axis."""
    truth = json.loads((fixtures / "example.truth.json").read_text())["gyro"]["parameters"]
    g = imu_calib.read_log(fixtures / "example.sqlite")["streams"]["gyroscope"]
    r = imu_calib.calibrate(g["t"], g["values"], sensor="gyro")
    fit = r["fits"][0]
    assert len(r["poses"]) >= 20  # the example holds 24 attitudes
    for k, v in truth.items():
        assert abs(fit["parameters"][k] - v) < 3 * fit["std"][k], (k, fit["parameters"][k], v, fit["std"][k])


def test_a_recording_read_is_calibrated_whole_as_calibrate_log_does(fixtures, tmp_path):
    """read_log's Recording carries the log's fixes, units and events: calibrate(rec) gives
    calibrate_log's numbers bit for bit (the arrays alone, without the fixes, took 9.80665
    and differed by up to 1.25e-3); the old dict keys still read."""
    log = fixtures / "example.sqlite"
    rec = imu_calib.read_log(log)
    assert rec.units == {"accelerometer": "m/s^2", "gyroscope": "rad/s"}
    assert len(rec.location) > 0 and rec["streams"] is rec.streams
    for sensor in ("accel", "gyro"):
        ours = imu_calib.calibrate(rec, sensor=sensor, method="all", input="all")
        theirs = imu_calib.calibrate_log(log, sensor=sensor, method="all", input="all")
        assert ours["reference_magnitude"] == theirs["reference_magnitude"]
        assert ours["reference_source"] == theirs["reference_source"]
        for a, b in zip(ours["fits"], theirs["fits"]):
            assert ("parameters" in a) == ("parameters" in b)
            if "parameters" in b:
                assert a["parameters"] == b["parameters"] and a["std"] == b["std"]
    # The accelerometer's arrays alone (no fixes) are calibrated on standard gravity.
    a = rec.stream("accel")
    bare = imu_calib.calibrate(a["t"], a["values"])
    log_fit = imu_calib.calibrate(rec)
    assert bare["reference_magnitude"] == 9.80665 != log_fit["reference_magnitude"]
    assert bare["fits"][0]["parameters"] != log_fit["fits"][0]["parameters"]
    with pytest.raises(imu_calib.BadInputError, match="units it was read in"):
        imu_calib.calibrate(rec, accel_units="g")


def test_the_typed_names_are_the_librarys_own():
    """Every name the signatures' Literal types offer is one the library takes, and the
    signatures use them (so an editor completes them and mypy catches a misspelt one)."""
    import typing

    hints = typing.get_type_hints(imu_calib.calibrate)
    assert hints["method"] == imu_calib.Method and hints["input"] == imu_calib.Input
    assert hints["sensor"] == imu_calib.Sensor
    assert hints["accel_units"] == typing.Optional[imu_calib.AccelUnit]
    t, raw = phone(np.vstack([FACES, CORNERS]))

    def taken(unknown: str, **kw) -> None:
        # Taken: it runs, or fails for another reason than an unknown name (the turns
        # method needs turns, a unit may not fit these readings).
        try:
            imu_calib.calibrate(t, raw, **kw)
        except imu_calib.ImuCalibError as e:
            assert unknown not in str(e), (kw, e)

    for method in typing.get_args(imu_calib.Method):
        taken("unknown method", method=method)
    for name in typing.get_args(imu_calib.Input):
        taken("unknown input", input=name)
    for name in typing.get_args(imu_calib.Sensor):
        taken("give \"accel\" or \"gyro\"", sensor=name)
    for name in typing.get_args(imu_calib.AccelUnit):
        taken("use m/s^2, g or counts", accel_units=name)
    # And the unknown-name messages are what the checks look for.
    for kw, unknown in [({"method": "x"}, "unknown method"), ({"input": "x"}, "unknown input"),
                        ({"sensor": "x"}, "give \"accel\" or \"gyro\""), ({"accel_units": "x"}, "use m/s^2, g or counts")]:
        with pytest.raises(imu_calib.BadInputError, match=unknown.replace("^", "\\^")):
            imu_calib.calibrate(t, raw, **kw)


def test_a_calibration_object_as_imucal_has(tmp_path):
    """M and B as arrays of the model raw = M a + B, calibrate() inverting it, the JSON
    file round trip, and imucal's own files read into one. Truth: the simulated M and B."""
    dirs = np.vstack([FACES, CORNERS])
    t, raw = phone(dirs, noise=0.002)
    report = imu_calib.calibrate(t, raw)
    cal = imu_calib.Calibration.from_report(report)
    assert cal.gyro_M is None and cal.accel_units_in == "m/s^2"
    np.testing.assert_allclose(cal.accel_M, TRUTH_M, atol=3e-4)
    np.testing.assert_allclose(cal.accel_B, TRUTH_B, atol=3e-3)
    # calibrate() inverts the model: the truth's readings come back as the true forces.
    true = dirs * G
    acc, gyr = cal.calibrate(acc=true @ cal.accel_M.T + cal.accel_B)
    assert gyr is None
    np.testing.assert_allclose(acc, true, atol=1e-9)
    path = tmp_path / "cal.json"
    cal.to_json_file(path)
    back = imu_calib.Calibration.from_json_file(path)
    np.testing.assert_array_equal(back.accel_M, cal.accel_M)
    with pytest.raises(FileExistsError):
        cal.to_json_file(path)


def test_an_imucal_file_is_a_calibration_with_imucals_matrices(fixtures):
    """imucal's own JSON read into a Calibration: M and B are imucal's K_a R_a and b_a with
    the readings' unit (here g) turned into SI (imucal folds it into K_a), and calibrate()
    agrees with imucal's calibrate on the same readings."""
    imucal = pytest.importorskip("imucal")
    from imucal.management import load_calibration_info

    path = fixtures / "imucal" / "ferraris_physical.json"
    theirs = load_calibration_info(path)
    cal = imu_calib.Calibration.from_json_file(path)
    assert (cal.accel_units_in, theirs.from_acc_unit) == ("g", "g")
    np.testing.assert_allclose(cal.accel_M, theirs.K_a @ theirs.R_a * 9.80665, rtol=1e-12)
    np.testing.assert_allclose(cal.accel_B, theirs.b_a * 9.80665, rtol=1e-12)
    rng = np.random.default_rng(4)
    acc = rng.normal(0, 5, (50, 3))
    gyr = rng.normal(0, 1, (50, 3))
    ours_a, ours_g = cal.calibrate(acc=acc, gyr=gyr)
    want_a, want_g = theirs.calibrate(acc, gyr, theirs.from_acc_unit, theirs.from_gyr_unit)
    np.testing.assert_allclose(ours_a, want_a, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours_g, want_g, rtol=1e-9, atol=1e-12)


def test_the_typed_report_has_the_reports_keys_and_a_dataframe_holds_its_numbers(fixtures):
    """Report and Fit name every key a real report has (and Report only those), and
    to_dataframe holds every parameter and std of every fit that ran."""
    import typing

    r = imu_calib.calibrate_log(fixtures / "example.sqlite", method="all", input="all")
    assert set(r) == set(typing.get_type_hints(imu_calib.Report))
    fit_keys = set(typing.get_type_hints(imu_calib.Fit))
    for f in r["fits"]:
        assert set(f) <= fit_keys, set(f) - fit_keys
    ran = [f for f in r["fits"] if "parameters" in f]
    assert set().union(*(set(f) for f in ran)) | {"error"} == fit_keys
    pd = pytest.importorskip("pandas")
    df = imu_calib.to_dataframe(r)
    assert len(df) == sum(len(f["parameters"]) for f in ran)
    for f in ran:
        sub = df[(df.method == f["method"]) & (df.input == f["input"])].set_index("parameter")
        assert sub["value"].to_dict() == f["parameters"] and sub["std"].to_dict() == f["std"]
    table = df.pivot(index="parameter", columns=["method", "input"], values="value")
    assert table.shape == (9, len(ran))


def test_the_readmes_session_runs_as_it_stands(monkeypatch):
    """The README's notebook session, run from the repository's root as written."""
    import re

    root = pathlib.Path(__file__).resolve().parents[3]
    text = (root / "crates/imu-py/README.md").read_text()
    session = re.search(r"A session as in a notebook.*?```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.chdir(root)
    namespace: dict = {}
    exec(compile(session, "README.md", "exec"), namespace)
    assert namespace["low"].shape == namespace["dev"][0].shape
    assert np.all(namespace["low"] < namespace["dev"][0]) and np.all(namespace["dev"][0] < namespace["high"])
    assert abs(namespace["np"].linalg.norm(namespace["acc"], axis=1).mean() - 9.79) < 0.05


def _vm_flags(address: int) -> list:
    """The ``VmFlags`` of the mapping of this process that holds ``address``."""
    inside = False
    with open("/proc/self/smaps") as smaps:
        for line in smaps:
            first = line.split(maxsplit=1)[0] if line.strip() else ""
            if "-" in first and not first.endswith(":"):
                start, end = (int(h, 16) for h in first.split("-"))
                inside = start <= address < end
            elif inside and line.startswith("VmFlags:"):
                return line.split()[1:]
    raise AssertionError(f"no mapping holds {address:#x}")


@pytest.mark.skipif(
    not pathlib.Path("/sys/kernel/mm/transparent_hugepage").exists(),
    reason="no transparent huge pages on this system",
)
def test_the_arrays_the_module_returns_are_advised_as_huge_pages():
    """The native module's allocator (imu-alloc): a denoised 8 MiB signal is a block of the
    module's own, handed to numpy without a copy, and advised to the kernel as transparent
    huge pages, as numpy's own arrays of that size are."""
    x = np.sin(np.linspace(0.0, 50.0, 1 << 20))
    y = imu_calib.denoise(x, level=3)
    address = y.__array_interface__["data"][0]
    assert "hg" in _vm_flags(address + y.nbytes // 2)
