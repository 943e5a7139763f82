/* test_tape_math.c: sdfc's own sin, cos, atan and atan2 (src/tape_math.h)
 * as every evaluator computes them.
 *
 *   - accuracy: millions of floats (linear and logarithmic steps over
 *     [-1e6, 1e6], every float next to a multiple of pi/2 below the
 *     reduction's limit, special values) against libm's double function:
 *     at most 1 ulp from it, and the fraction not correctly rounded (the
 *     double rounded once) printed and bounded;
 *   - the lane loops (tape_eval, batches of odd sizes) give the scalar
 *     function's bits (tape_fold, what the folder and tape_eval1 use);
 *   - past the limit (|x| >= 2^20), inf and NaN: libm's sinf and cosf;
 *   - atan2 over a grid of special values: atan2f's results, bit for bit
 *     (where one argument is 0, inf or NaN, or the magnitudes are equal;
 *     elsewhere the correctly rounded value);
 *   - interval enclosures over random and narrow boxes, every float of a
 *     narrow box checked.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tape.h"
#include "tape_math.h"
#include "test_values.h"

/* A tape of op(x) or op(x, y). */
static Tape *op_tape(Arena *arena, TapeOp op)
{
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1);
    TNode r = tb_op(b, op, x, tape_op_arity(op) == 2 ? y : -1, -1);
    return tape_compile(b, &r, 1, arena);
}

static double ref(TapeOp op, float a, float b)
{
    switch (op) {
    case TOP_SIN: return sin((double)a);
    case TOP_COS: return cos((double)a);
    case TOP_ATAN: return atan((double)a);
    case TOP_ATAN2: return atan2((double)a, (double)b);
    default: return NAN;
    }
}

typedef struct Tally {
    long n, not_rounded;
    double max_ulp;
    float worst_a, worst_b;
} Tally;

/* Evaluates op on n points in lanes (odd batch sizes), checks each lane
 * against tape_fold and, where check_ref, against libm's double value. */
static void check_points(TapeOp op, const float *a, const float *b, int n, bool check_ref,
                         Tally *tally)
{
    Arena *arena = arena_new();
    Tape *t = op_tape(arena, op);
    TapeScratch *s = tape_scratch_new(t);
    float *out = malloc((size_t)n * sizeof *out), *zero = calloc((size_t)n, sizeof *zero);
    float *outs[1] = { out };
    const float *bb = b ? b : zero;
    /* batch sizes 1, 7, 13, ... 253: never a multiple of 8 or 16 */
    for (int base = 0, step = 1; base < n; base += step, step = (step + 6) % 256) {
        int m = n - base < step ? n - base : step;
        tape_eval(t, s, a + base, bb + base, zero + base, m, outs);   /* out[0..m) */
        for (int i = 0; i < m; i++) {
            float x = a[base + i], y = bb[base + i];
            float lane = out[i], scalar = tape_fold(op, x, y, 0.0f);
            if (!same_bits(lane, scalar))
                fail_msg("%s(%a, %a): lane %a, scalar %a", tape_op_name(op), (double)x,
                         (double)y, (double)lane, (double)scalar);
            if (!check_ref)
                continue;
            double want = ref(op, x, y);
            double e = ulp_error(lane, want);
            tally->n++;
            if (!same_bits(lane, (float)want) && !(isnan(lane) && isnan(want)))
                tally->not_rounded++;
            if (e > tally->max_ulp) {
                tally->max_ulp = e;
                tally->worst_a = x;
                tally->worst_b = y;
            }
        }
    }
    free(out);
    free(zero);
    tape_scratch_free(s);
    arena_free(arena);
}

static void report(const char *name, const Tally *t)
{
    printf("    %-6s %9ld values: max %.3f ulp (at %a, %a), not correctly rounded %ld (%.2g)\n",
           name, t->n, t->max_ulp, (double)t->worst_a, (double)t->worst_b, t->not_rounded,
           (double)t->not_rounded / (double)t->n);
    if (t->max_ulp > 1.0)
        fail_msg("%s: %.3f ulp from libm's double at (%a, %a)", name, t->max_ulp,
                 (double)t->worst_a, (double)t->worst_b);
    /* the double result is within a few double ulps, so a float not
     * correctly rounded is a value within about 2^-50 of a tie: none in
     * these samples (and none in an exhaustive run over every float below
     * 2^20 for sin and cos, every float for atan: docs/internals.md).
     * Dropping C3 from the reduction (an error of 2^20 2^-69 in r) gives
     * 2 in the 6.7 million floats next to k pi/2; this catches it. */
    if ((double)t->not_rounded > 1e-7 * (double)t->n)
        fail_msg("%s: %ld of %ld not correctly rounded", name, t->not_rounded, t->n);
}

/* Values for one-argument functions: linear steps over [-1e6, 1e6],
 * logarithmic ones over [1e-45, 1e6] of both signs, then specials. */
static int sample_line(float *v, int cap, float top)
{
    int n = 0;
    const int lin = cap / 2;
    for (int i = 0; i < lin; i++)
        v[n++] = -top + 2.0f * top * (float)((double)i / (lin - 1));
    double lo = log(1e-45), hi = log((double)top);
    int half = (cap - lin - 64) / 2;
    for (int i = 0; i < half; i++) {
        float x = (float)exp(lo + (hi - lo) * i / (half - 1));
        v[n++] = x;
        v[n++] = -x;
    }
    static const float special[] = { 0.0f, -0.0f, 0x1p-149f, -0x1p-149f, 0x1p-126f, 0x1.fffffcp-127f,
                                     1.0f, -1.0f, 0.5f, 0x1.921fb6p+0f, 0x1.921fb4p+0f, 0x1.921fb6p+1f,
                                     0x1.fffffep19f, -0x1.fffffep19f, 1e-30f, -1e-30f };
    for (size_t i = 0; i < sizeof special / sizeof special[0] && n < cap; i++)
        v[n++] = special[i];
    return n;
}

static void test_sin_cos_accuracy(void **state)
{
    (void)state;
    enum { CAP = 3000000 };
    float *v = malloc(CAP * sizeof *v);
    int n = sample_line(v, CAP, 1e6f);
    Tally ts = { 0 }, tc = { 0 };
    check_points(TOP_SIN, v, NULL, n, true, &ts);
    check_points(TOP_COS, v, NULL, n, true, &tc);
    /* every float within 2 ulps of k pi/2 below the limit: where the
     * reduction cancels most (|k| < 2^20 2/pi) */
    n = 0;
    Tally ts2 = { 0 }, tc2 = { 0 };
    const double halfpi = 1.5707963267948966;
    for (int k = 0; k <= 667000; k++) {
        float c = (float)(k * halfpi);
        if (!(fabsf(c) < SDFC_TRIG_LIMIT))
            break;
        float lo = nextafterf(nextafterf(c, -INFINITY), -INFINITY);
        for (int j = 0; j < 5; j++, lo = nextafterf(lo, INFINITY)) {
            if (n + 2 > CAP) {
                check_points(TOP_SIN, v, NULL, n, true, &ts2);
                check_points(TOP_COS, v, NULL, n, true, &tc2);
                n = 0;
            }
            v[n++] = lo;
            v[n++] = -lo;
        }
    }
    check_points(TOP_SIN, v, NULL, n, true, &ts2);
    check_points(TOP_COS, v, NULL, n, true, &tc2);
    printf("    over [-1e6, 1e6], linear and logarithmic:\n");
    report("sin", &ts);
    report("cos", &tc);
    printf("    within 2 ulps of k pi/2, |k pi/2| < 2^20:\n");
    report("sin", &ts2);
    report("cos", &tc2);
    free(v);
}

static void test_atan_accuracy(void **state)
{
    (void)state;
    enum { CAP = 3000000 };
    float *v = malloc(CAP * sizeof *v), *w = malloc(CAP * sizeof *w);
    int n = sample_line(v, CAP - 8, 3e38f);
    v[n++] = INFINITY;
    v[n++] = -INFINITY;
    v[n++] = NAN;
    v[n++] = FLT_MAX;
    v[n++] = 0x1.a8279ap-2f;             /* tan(pi/8) and beside it */
    v[n++] = 0x1.a82798p-2f;
    Tally ta = { 0 };
    check_points(TOP_ATAN, v, NULL, n, true, &ta);
    /* atan2: magnitudes over the whole range, all four quadrants, and
     * ratios near 1 and near tan(pi/8) */
    rng_state = 0x243f6a8885a308d3ull;
    n = 0;
    while (n < CAP) {
        uint32_t k = rng_next() % 4;
        float y, x;
        if (k == 0) {
            y = from_bits(rng_next() % 0x7f800000u);
            x = from_bits(rng_next() % 0x7f800000u);
        } else if (k == 1) {
            x = rng_uniform(-1e3f, 1e3f);
            y = rng_uniform(-1e3f, 1e3f);
        } else {
            x = from_bits(0x30000000u + rng_next() % 0x1e000000u);
            float r = k == 2 ? 1.0f : 0.41421356f;
            y = x * r * (1.0f + (float)((int)(rng_next() % 2001) - 1000) * 0x1p-20f);
        }
        v[n] = rng_next() % 2 ? -y : y;
        w[n] = rng_next() % 2 ? -x : x;
        n++;
    }
    Tally t2 = { 0 };
    check_points(TOP_ATAN2, v, w, n, true, &t2);
    report("atan", &ta);
    report("atan2", &t2);
    free(v);
    free(w);
}

/* Past the reduction: libm's float functions, in the lanes and the folder. */
static void test_trig_fallback(void **state)
{
    (void)state;
    enum { N = 200000 };
    float *v = malloc(N * sizeof *v);
    int n = 0;
    v[n++] = INFINITY;
    v[n++] = -INFINITY;
    v[n++] = NAN;
    v[n++] = -NAN;
    v[n++] = SDFC_TRIG_LIMIT;
    v[n++] = -SDFC_TRIG_LIMIT;
    v[n++] = FLT_MAX;
    v[n++] = -FLT_MAX;
    const uint32_t step = (0x7f7fffffu - 0x49800000u) / (N / 2);    /* 2^20 .. FLT_MAX */
    for (uint32_t u = 0x49800000u; n < N; u += step) {
        v[n++] = from_bits(u);
        if (n < N)
            v[n++] = -from_bits(u);
    }
    for (int pass = 0; pass < 2; pass++) {
        TapeOp op = pass ? TOP_COS : TOP_SIN;
        Arena *arena = arena_new();
        Tape *t = op_tape(arena, op);
        TapeScratch *s = tape_scratch_new(t);
        float *out = malloc(N * sizeof *out), *zero = calloc(N, sizeof *zero);
        float *outs[1] = { out };
        /* far lanes among near ones: the patch touches only those */
        for (int i = 0; i < N; i += 3)
            v[i] = (float)i * 0.37f;
        tape_eval(t, s, v, zero, zero, N, outs);
        for (int i = 0; i < N; i++) {
            float want = sdfc_trig_far(v[i]) ? (pass ? cosf(v[i]) : sinf(v[i]))
                                             : (pass ? sdfc_cos_fast(v[i]) : sdfc_sin_fast(v[i]));
            if (!same_bits(out[i], want) && !(isnan(out[i]) && isnan(want)))
                fail_msg("%s(%a) = %a, want %a", tape_op_name(op), (double)v[i],
                         (double)out[i], (double)want);
            float folded = tape_fold(op, v[i], 0.0f, 0.0f);
            if (!same_bits(folded, out[i]))
                fail_msg("%s(%a): folded %a, lane %a", tape_op_name(op), (double)v[i],
                         (double)folded, (double)out[i]);
        }
        free(out);
        free(zero);
        tape_scratch_free(s);
        arena_free(arena);
    }
    /* the limit is where the fast form stops being used */
    assert_true(sdfc_trig_far(SDFC_TRIG_LIMIT) && !sdfc_trig_far(nextafterf(SDFC_TRIG_LIMIT, 0)));
    assert_true(sdfc_trig_far(NAN) && sdfc_trig_far(-INFINITY));
    free(v);
}

/* Signed zeros, denormals, the ends of the range, infinities, NaN: every
 * special pair gives atan2f's bits, and atan's values are atanf's. */
static void test_atan2_special_grid(void **state)
{
    (void)state;
    static const float g[] = { 0.0f, -0.0f, 0x1p-149f, -0x1p-149f, 0x1p-126f, -0x1p-126f,
                               1.0f, -1.0f, 3.0f, -3.0f, FLT_MAX, -FLT_MAX, INFINITY,
                               -INFINITY, NAN, 1e30f, -1e-30f };
    enum { G = sizeof g / sizeof g[0] };
    float a[G * G], b[G * G];
    for (int i = 0; i < G; i++)
        for (int j = 0; j < G; j++) {
            a[i * G + j] = g[i];
            b[i * G + j] = g[j];
        }
    Tally t = { 0 };
    check_points(TOP_ATAN2, a, b, G * G, false, &t);   /* lanes = scalar */
    for (int i = 0; i < G * G; i++) {
        /* a special case (a zero, an infinity, a NaN, equal magnitudes):
         * atan2f's own bits; otherwise the correctly rounded value, which
         * atan2f misses for some (atan2(2^-126, -2^-149) is 0x1.921fb8p+0,
         * 1.5707964460 rounded; atan2f gives 0x1.921fb6p+0) */
        float x = a[i], y = b[i];
        bool special = x == 0 || y == 0 || isinf(x) || isinf(y) || isnan(x) || isnan(y) ||
                       fabsf(x) == fabsf(y);
        float got = tape_fold(TOP_ATAN2, x, y, 0.0f);
        float want = special ? atan2f(x, y) : (float)atan2((double)x, (double)y);
        if (!same_bits(got, want) && !(isnan(got) && isnan(want)))
            fail_msg("atan2(%a, %a) = %a, want %a", (double)x, (double)y, (double)got,
                     (double)want);
    }
    for (int i = 0; i < G; i++) {
        float got = tape_fold(TOP_ATAN, g[i], 0.0f, 0.0f), want = atanf(g[i]);
        if (!same_bits(got, want) && !(isnan(got) && isnan(want)))
            fail_msg("atan(%a) = %a, atanf %a", (double)g[i], (double)got, (double)want);
    }
    /* the cases by name */
    assert_true(same_bits(tape_fold(TOP_SIN, -0.0f, 0, 0), -0.0f));
    assert_true(same_bits(tape_fold(TOP_SIN, 0x1p-149f, 0, 0), 0x1p-149f));
    assert_true(same_bits(tape_fold(TOP_COS, -0.0f, 0, 0), 1.0f));
    assert_true(same_bits(tape_fold(TOP_ATAN2, -0.0f, -0.0f, 0), -0x1.921fb6p+1f));
    assert_true(same_bits(tape_fold(TOP_ATAN2, 0.0f, -1.0f, 0), 0x1.921fb6p+1f));
    assert_true(same_bits(tape_fold(TOP_ATAN2, -INFINITY, INFINITY, 0), -0x1.921fb6p-1f));
}

/* A box, narrow or wide, where the op is interesting: around extrema and
 * zero crossings of sin (k pi/2), around 0 and 1 for atan. */
static Interval math_box(TapeOp op)
{
    float c;
    uint32_t k = rng_next() % 4;
    if (op == TOP_SIN || op == TOP_COS)
        c = k == 0 ? rng_uniform(-1e4f, 1e4f)
                   : (float)((int)(rng_next() % 4001) - 2000) * 1.5707963267948966f;
    else
        c = k == 0 ? rng_uniform(-1e4f, 1e4f) : k == 1 ? 0.0f : rng_uniform(-3.0f, 3.0f);
    float lo = c, hi = c;
    int spread = rng_next() % 3;
    int ulps = spread == 0 ? (int)(rng_next() % 8) : spread == 1 ? (int)(rng_next() % 200) : 0;
    for (int i = 0; i < ulps; i++) {
        if (rng_next() % 2)
            lo = nextafterf(lo, -INFINITY);
        else
            hi = nextafterf(hi, INFINITY);
    }
    if (spread == 2) {
        float w = rng_uniform(0.0f, 7.0f);
        lo -= w * rng_uniform(0.0f, 1.0f);
        hi += w * rng_uniform(0.0f, 1.0f);
    }
    Interval r = { lo, hi };
    return r;
}

static void test_math_enclosures(void **state)
{
    (void)state;
    static const TapeOp ops[] = { TOP_SIN, TOP_COS, TOP_ATAN, TOP_ATAN2 };
    rng_state = 0x13198a2e03707344ull;
    long checked = 0;
    for (size_t o = 0; o < sizeof ops / sizeof ops[0]; o++) {
        TapeOp op = ops[o];
        Arena *arena = arena_new();
        Tape *t = op_tape(arena, op);
        TapeScratch *s = tape_scratch_new(t);
        for (int box = 0; box < 3000; box++) {
            Interval a = math_box(op), b = math_box(op);
            Interval out;
            tape_eval_interval(t, a, b, b, &out);
            /* the first 300 floats of the box (all of a narrow one), then
             * 300 more anywhere in it */
            float p = a.lo;
            for (int k = 0; k < 600; k++) {
                float q = op == TOP_ATAN2 ? sample_between(b, k % 7) : 0.0f;
                float v = tape_fold(op, p, q, 0.0f);
                checked++;
                if (!isnan(v) && !(out.lo <= v && v <= out.hi))
                    fail_msg("%s over [%a, %a] x [%a, %a] gave [%a, %a] but (%a, %a) -> %a",
                             tape_op_name(op), (double)a.lo, (double)a.hi, (double)b.lo,
                             (double)b.hi, (double)out.lo, (double)out.hi, (double)p,
                             (double)q, (double)v);
                if (k < 300 && p < a.hi)
                    p = nextafterf(p, INFINITY);
                else if (k < 300)
                    k = 299;             /* every float done: the samples */
                else
                    p = sample_between(a, k % 5);
            }
        }
        tape_scratch_free(s);
        arena_free(arena);
    }
    printf("    %ld values inside their boxes' enclosures\n", checked);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sin_cos_accuracy),
        cmocka_unit_test(test_atan_accuracy),
        cmocka_unit_test(test_trig_fallback),
        cmocka_unit_test(test_atan2_special_grid),
        cmocka_unit_test(test_math_enclosures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
