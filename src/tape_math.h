/* tape_math.h: sdfc's own float sin, cos, atan and atan2, written so that
 * GCC vectorises them in the interpreter's lane loops (src/tape_ops.inc).
 *
 * This one text is the implementation for every evaluator: tape.c includes
 * it (the folder, the interpreter, the dual numbers and the interval forms
 * call these through tape_ops.inc), and the build embeds it as a C string
 * (lang/embed_text.sh, build/gen/tape_math_text.c) that jit.c writes into
 * the C it emits, so the native field computes the same bits.  It needs
 * <math.h> only, and must compile with -ffp-contract=off and without
 * -ffast-math, as both the project and the native field are built.
 *
 * Each function computes in double from the float argument and rounds to
 * float once; the double result is within a few double ulps of the true
 * value, so the float is the correctly rounded one almost always and
 * always within 1 ulp.  Where the reduction below is not exact (|x| >=
 * SDFC_TRIG_LIMIT, inf, NaN), sin and cos are libm's sinf and cosf: the
 * _fast forms give garbage there and the callers replace those lanes
 * (sdfc_sinf is the reference of what every evaluator computes).
 * docs/internals.md, "Math functions", has the derivation and the tests;
 * tests/tape_math_constants.py prints every constant below.
 */
#ifndef SDFC_TAPE_MATH_H
#define SDFC_TAPE_MATH_H

#include <math.h>

/* |x| below this (2^20) is reduced exactly: n = round(x 2/pi) < 2^20. */
#define SDFC_TRIG_LIMIT 0x1p20f

/* sin(x + shift pi/2), shift 0 or 1, for |x| < SDFC_TRIG_LIMIT.
 * x = n pi/2 + r, |r| <= pi/4 (a hair more: n is rounded in double), with
 * pi/2 = C1 + C2 + C3: C1 and C2 have 33 bits, so n C1 and n C2 are exact,
 * and x - n C1 is exact (both are multiples of 2^-32 and it is below 1).
 * n is x 2/pi rounded to the nearest integer by adding and subtracting
 * 1.5 2^52 (exact below 2^51, one add where floor is a call or a long
 * sequence on plain x86-64; no float-to-int conversion, so a NaN is only
 * a NaN); so is k/4, giving q = k - 4 round(k/4) in -2..2, k = n + shift,
 * which is k mod 4 (-2 = 2, -1 = 3).  Odd q picks cos r, q of 2, -2 or -1
 * the minus sign.  Both are a (1 + s p(s)) with s = r^2, a = r or 1 and
 * the coefficients of p chosen per lane, so there is no branch;
 * sin(-0) = -0 (1 + 0) = -0. */
static inline float sdfc_sinus_fast(float xf, double shift)
{
    const double two_over_pi = 0x1.45f306dc9c883p-1;
    const double c1 = 0x1.921fb544p+0, c2 = 0x1.0b4611a6p-34, c3 = 0x1.3198a2e037073p-69;
    const double big = 0x1.8p52;        /* (v + big) - big: v to the nearest integer */
    double x = xf;
    double n = (x * two_over_pi + big) - big;
    double r = ((x - n * c1) - n * c2) - n * c3;
    double k = n + shift;
    double q = k - 4.0 * ((k * 0.25 + big) - big);   /* -2 .. 2 */
    int odd = fabs(q) == 1.0;            /* cos r */
    double s = r * r;
    double p = odd ? -0x1.8ff9a50ab914fp-37 : -0x1.ab17a79237a19p-41;
    p = p * s + (odd ? 0x1.1eea7ed58e4c6p-29 : 0x1.61217ec01749dp-33);
    p = p * s + (odd ? -0x1.27e4f8e43de29p-22 : -0x1.ae64541266378p-26);
    p = p * s + (odd ? 0x1.a01a019de0bd9p-16 : 0x1.71de3a54605eep-19);
    p = p * s + (odd ? -0x1.6c16c16c15d75p-10 : -0x1.a01a01a019936p-13);
    p = p * s + (odd ? 0x1.5555555555551p-5 : 0x1.1111111111110p-7);
    p = p * s + (odd ? -0x1.0000000000000p-1 : -0x1.5555555555555p-3);
    double v = (odd ? 1.0 : r) * (1.0 + s * p);
    int minus = (q < 0.0) | (q > 1.0);
    return (float)(minus ? -v : v);
}

static inline float sdfc_sin_fast(float x) { return sdfc_sinus_fast(x, 0.0); }
static inline float sdfc_cos_fast(float x) { return sdfc_sinus_fast(x, 1.0); }
/* Where _fast does not hold: huge, infinite or NaN x. */
static inline int sdfc_trig_far(float x) { return !(fabsf(x) < SDFC_TRIG_LIMIT); }

static inline float sdfc_sinf(float x) { return sdfc_trig_far(x) ? sinf(x) : sdfc_sin_fast(x); }
static inline float sdfc_cosf(float x) { return sdfc_trig_far(x) ? cosf(x) : sdfc_cos_fast(x); }

/* The angle of the point (ax, ay), ax, ay >= 0 (doubles of floats), in
 * [0, pi/2].  num/den = min/max of the two is in [0, 1]; above tan(pi/8)
 * atan t = pi/4 + atan((t - 1)/(t + 1)) (one division either way), so
 * |u| <= tan(pi/8) and atan u = u (1 + s A(s)), s = u^2.  Equal
 * magnitudes (both 0, both inf) are t = 0 or 1 before any 0/0 or inf/inf;
 * a NaN goes through as NaN. */
static inline double sdfc_angle(double ax, double ay)
{
    const double pi_4 = 0x1.921fb54442d18p-1, pi_2 = 0x1.921fb54442d18p+0;
    int swap = ay > ax;
    double num = swap ? ax : ay, den = swap ? ay : ax;
    int same = num == den;
    num = same ? (num != 0.0 ? 1.0 : 0.0) : num;
    den = same ? 1.0 : den;
    int red = num > 0x1.a827999fcef32p-2 * den;
    double u = red ? (num - den) / (num + den) : num / den;
    double s = u * u;
    double p = 0x1.74b14fbbd7088p-6;
    p = p * s - 0x1.6f4179ee88957p-5;
    p = p * s + 0x1.d5ea20bed209bp-5;
    p = p * s - 0x1.105e220382a7bp-4;
    p = p * s + 0x1.3b068c111827fp-4;
    p = p * s - 0x1.745c7f5ac5044p-4;
    p = p * s + 0x1.c71c6dd082a4ep-4;
    p = p * s - 0x1.2492491dd22d0p-3;
    p = p * s + 0x1.9999999990a62p-3;
    p = p * s - 0x1.5555555555546p-2;
    double a = (red ? pi_4 : 0.0) + u * (1.0 + s * p);
    return swap ? pi_2 - a : a;
}

/* atan2f's values, signed zeros, infinities and NaN included: the angle
 * of (|x|, |y|), reflected for x < 0 (or -0), with y's sign. */
static inline float sdfc_atan2f(float y, float x)
{
    const double pi = 0x1.921fb54442d18p+1;
    double a = sdfc_angle(fabs((double)x), fabs((double)y));
    a = copysign(1.0, (double)x) < 0 ? pi - a : a;
    return (float)copysign(a, (double)y);
}

static inline float sdfc_atanf(float x)
{
    return (float)copysign(sdfc_angle(1.0, fabs((double)x)), (double)x);
}

#endif
