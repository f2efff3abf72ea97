"""Writes src/filters.rs: the four filters of every wavelet imu-wavelet offers, exactly as
PyWavelets holds them (dec_lo, dec_hi, rec_lo, rec_hi), printed with repr() so each f64
round-trips.

Run through `cargo xtask gen-wavelets` (or: python3 crates/imu-wavelet/scripts/generate_filters.py).
Needs PyWavelets.
"""
import pathlib

import pywt

NAMES = (
    ["haar"]
    + [f"db{i}" for i in range(1, 21)]
    + [f"sym{i}" for i in range(2, 21)]
    + [f"coif{i}" for i in range(1, 6)]
    # Biorthogonal: separate decomposition and reconstruction filters (the transform uses
    # the four as given).
    + pywt.wavelist("bior")
    + pywt.wavelist("rbio")
)


def arr(v):
    return "&[" + ", ".join(repr(float(x)) for x in v) + "]"


def main():
    out = [
        "//! Wavelet filter banks, generated from PyWavelets by",
        "//! `crates/imu-wavelet/scripts/generate_filters.py` (run `cargo xtask gen-wavelets`).",
        "//! Do not edit by hand.",
        f"//! PyWavelets {pywt.__version__}.",
        "",
        '#![allow(clippy::approx_constant, reason = "generated: exactly the values PyWavelets holds")]',
        "",
        "/// `(name, [dec_lo, dec_hi, rec_lo, rec_hi])` for every wavelet.",
        "#[rustfmt::skip]",
        "pub(crate) static FILTERS: &[(&str, [&[f64]; 4])] = &[",
    ]
    for n in NAMES:
        w = pywt.Wavelet(n)
        out.append(f'    ("{n}", [{arr(w.dec_lo)}, {arr(w.dec_hi)}, {arr(w.rec_lo)}, {arr(w.rec_hi)}]),')
    out.append("];")
    path = pathlib.Path(__file__).resolve().parent.parent / "src" / "filters.rs"
    path.write_text("\n".join(out) + "\n")
    print("wrote", path, len(NAMES), "wavelets")


if __name__ == "__main__":
    main()
