#!/usr/bin/env python3
"""tape_math_constants.py: derives the constants of src/tape_math.h.

Prints, as C hexadecimal doubles, the three-part split of pi/2 used by the
Cody-Waite reduction (C1 and C2 of 33 bits, so n*C1 and n*C2 are exact for
|n| < 2^20; C3 the next 53 bits), the polynomial coefficients (Chebyshev
fits, near-minimax, by mpmath.chebyfit) and their approximation errors:

  sin r = r (1 + s P(s)),  cos r = 1 (1 + s Q(s)),  s = r^2, |r| <= pi/4
  atan u = u (1 + s A(s)), s = u^2, |u| <= tan(pi/8)

Run it with python3 (needs mpmath); docs/internals.md, "Math functions",
explains how the numbers are used.
"""
import mpmath as mp

mp.mp.prec = 256
pi = mp.pi


def to_bits(x, bits):
    """x rounded to `bits` significant bits."""
    e = mp.floor(mp.log(abs(x), 2))
    scale = mp.mpf(2) ** (bits - 1 - e)
    return mp.nint(x * scale) / scale


def hexd(x):
    return float(x).hex()


def fit(f, hi, deg):
    """Coefficients (ascending) of a degree-deg polynomial near f on [0, hi]."""
    p, err = mp.chebyfit(f, [mp.mpf(0), hi], deg + 1, error=True)
    return [hexd(c) for c in p[::-1]], err


def main():
    half = pi / 2
    c1 = to_bits(half, 33)
    c2 = to_bits(half - c1, 33)
    c3 = to_bits(half - c1 - c2, 53)
    print("pi/2 = C1 + C2 + C3 + %s" % mp.nstr(half - c1 - c2 - c3, 3))
    for name, v in (("C1", c1), ("C2", c2), ("C3", c3), ("2/pi", 2 / pi),
                    ("pi/4", pi / 4), ("pi/2", pi / 2), ("pi", pi),
                    ("tan(pi/8)", mp.tan(pi / 8))):
        print("%-10s %s" % (name, hexd(v)))
    # a little past the ends: n is rounded in double, and so is u
    r2 = (pi / 4 * mp.mpf("1.0001")) ** 2
    u2 = (mp.tan(pi / 8) * mp.mpf("1.0001")) ** 2
    small = mp.mpf(2) ** -120
    def sinp(s):
        if s < small:
            return mp.mpf(-1) / 6
        return (mp.sin(mp.sqrt(s)) / mp.sqrt(s) - 1) / s
    def cosp(s):
        if s < small:
            return mp.mpf(-1) / 2
        return (mp.cos(mp.sqrt(s)) - 1) / s
    def atanp(s):
        if s < small:
            return mp.mpf(-1) / 3
        return (mp.atan(mp.sqrt(s)) / mp.sqrt(s) - 1) / s
    for name, f, hi, deg in (("P", sinp, r2, 6), ("Q", cosp, r2, 6), ("A", atanp, u2, 9)):
        c, err = fit(f, hi, deg)
        print("%s (error %s, times s): %s" % (name, mp.nstr(err, 3), ", ".join(c)))


if __name__ == "__main__":
    main()
