/* test_values.h: test values for unit tests of float code: a xorshift
 * generator (seeded by assigning rng_state), values mostly moderate with
 * the special ones mixed in, bit-for-bit float comparison, a float from its
 * bits and the error of a float in ulps.  Plain C (no cmocka), so that
 * tests/tape_math_exhaustive.c uses it too.
 */
#ifndef SDFC_TEST_VALUES_H
#define SDFC_TEST_VALUES_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

static uint64_t rng_state __attribute__((unused)) = 0x9e3779b97f4a7c15ull;

__attribute__((unused)) static uint32_t rng_next(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}

__attribute__((unused)) static float rng_uniform(float lo, float hi)
{
    return lo + (hi - lo) * (float)(rng_next() & 0xffffff) / (float)0xffffff;
}

/* A point of [a.lo, a.hi] (an Interval of tape.h): k 0 its low end, 1 its
 * high end, 2 a zero of either sign when it holds one, else uniform. */
#define sample_between(a, k) sample_lo_hi((a).lo, (a).hi, (k))
__attribute__((unused)) static float sample_lo_hi(float lo, float hi, int k)
{
    if (k == 0)
        return lo;
    if (k == 1)
        return hi;
    if (k == 2 && lo <= 0 && hi >= 0)
        return rng_next() % 2 ? 0.0f : -0.0f;
    float v = rng_uniform(lo, hi);
    return v < lo ? lo : v > hi ? hi : v;
}

/* A test value: mostly moderate, sometimes special (0, -0, integers, halves,
 * large, tiny). */
__attribute__((unused)) static float rng_value(void)
{
    static const float special[] = { 0.0f, -0.0f, 1.0f, -1.0f, 0.5f, -0.5f, 2.0f,
                                     3.0f, -2.5f, 1e-30f, 1e8f, -1e8f, 0.25f };
    uint32_t k = rng_next() % 10;
    if (k == 0)
        return special[rng_next() % (sizeof special / sizeof special[0])];
    if (k == 1)
        return rng_uniform(-1000.0f, 1000.0f);
    if (k == 2)
        return (float)((int)(rng_next() % 11) - 5);
    return rng_uniform(-4.0f, 4.0f);
}

__attribute__((unused)) static bool same_bits(float a, float b)
{
    if (isnan(a) && isnan(b))
        return true;
    uint32_t ua, ub;
    memcpy(&ua, &a, 4);
    memcpy(&ub, &b, 4);
    return ua == ub;
}

/* The float whose bits are u. */
__attribute__((unused)) static float from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* |got - want| in ulps of the float nearest want (below 2^-126: 2^-149). */
__attribute__((unused)) static double ulp_error(float got, double want)
{
    if (isnan(want))
        return isnan(got) ? 0.0 : INFINITY;
    if (isinf(want) || isinf(got))
        return (double)got == want ? 0.0 : INFINITY;
    int e;
    (void)frexp(want, &e);               /* |want| in [2^(e-1), 2^e) */
    double ulp = ldexp(1.0, (e - 24 < -149 ? -149 : e - 24));
    return fabs((double)got - want) / ulp;
}

#endif
