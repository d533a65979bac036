#!/usr/bin/env python3
"""Generates luts/filmic.spi1d, the tone curve of the "Filmic" views in config.ocio.

    python3 pipeline/ocio/make_filmic_lut.py          # rewrites pipeline/ocio/luts/filmic.spi1d

The view is  lin_rec709 --(AllocationTransform lg2, [LO, HI])--> s in [0, 1] --(this LUT)--> display
code value (sRGB transfer). LO/HI are middle grey (0.18) -10 and +6.5 stops; the curve is John Hable's
filmic curve ("Uncharted 2", GDC 2010: toe and shoulder) with the exposure bias chosen so that
middle grey lands on display-linear 0.18 (code 0.4614, as in Standard), rescaled so that the
domain's ends map exactly to 0 and 1. Pure Python, no dependencies; deterministic output.
"""
import math
import os

LO = math.log2(0.18) - 10.0   # -12.4739...; also in config.ocio's AllocationTransform vars
HI = math.log2(0.18) + 6.5    #   4.0260...
N = 4096

A, B, C, D, E, F = 0.15, 0.50, 0.10, 0.20, 0.02, 0.30   # Hable's constants


def hable(x):
    return (x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F) - E / F


def curve(x, bias):
    lo, hi = hable(bias * 2.0 ** LO), hable(bias * 2.0 ** HI)
    return (hable(bias * x) - lo) / (hi - lo)


def srgb_encode(y):
    y = min(max(y, 0.0), 1.0)
    return 12.92 * y if y <= 0.0031308 else 1.055 * y ** (1.0 / 2.4) - 0.055


def solve_bias():
    # curve(0.18) is increasing in the bias; bisect on log(bias) for curve(0.18) = 0.18.
    a, b = math.log(0.01), math.log(100.0)
    for _ in range(200):
        m = 0.5 * (a + b)
        if curve(0.18, math.exp(m)) < 0.18:
            a = m
        else:
            b = m
    return math.exp(0.5 * (a + b))


def main():
    bias = solve_bias()
    values = []
    for i in range(N):
        s = i / (N - 1)
        x = 2.0 ** (LO + s * (HI - LO))
        values.append(0.0 if i == 0 else 1.0 if i == N - 1 else srgb_encode(curve(x, bias)))
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "luts", "filmic.spi1d")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write("Version 1\nFrom 0.0 1.0\nLength %d\nComponents 1\n{\n" % N)
        for v in values:
            f.write("  %.9f\n" % v)
        f.write("}\n")
    os.replace(tmp, out)
    print("wrote %s: bias %.6f, LO %.9f, HI %.9f, 0.18 -> %.4f (code)" % (out, bias, LO, HI, srgb_encode(curve(0.18, bias))))


if __name__ == "__main__":
    main()
