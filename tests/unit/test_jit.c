/* test_jit.c: the tape as C (src/jit.c), compiled by the system compiler,
 * gives the interpreter's bits.
 *
 * Every op of the tape, alone on random operands (mostly moderate values,
 * with zeros, signed zeros, integers, halves, huge and tiny ones), in one
 * tape of one output per op, compiled through jit_load and compared bit for
 * bit (NaN with NaN) with tape_eval over 509 points: an odd count, so the
 * compiled loop's vector body and its remainder both run.  Then a field of
 * chained ops, and the cache: a second load of the same tape finds the
 * object and compiles nothing.  Without a C compiler on the machine the
 * test skips, saying so (the CI machine has gcc, so there it runs).
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "jit.h"
#include "tape.h"
#include "test_fixtures.h"
#include "test_values.h"

enum { NPTS = 509 };

static char cache[256];

static int setup(void **state)
{
    (void)state;
    /* a cache of the test's own, so that the first load compiles */
    if (!tmpdir_make(cache, sizeof cache, "jit"))
        return -1;
    setenv("XDG_CACHE_HOME", cache, 1);
    rng_state = 0x2545f4914f6cdd1dull;   /* values of its own, not test_tape's */
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tmpdir_remove(cache);
}

static bool have_compiler(void)
{
    return system("command -v cc >/dev/null 2>&1") == 0;
}

/* Compiles t and compares it with the interpreter at the points. */
static void check_tape(const Tape *t, const float *x, const float *y, const float *z,
                       const char *what)
{
    char err[512] = "";
    JitStats js;
    TapeNativeFn fn = jit_load(t, &js, err, sizeof err);
    if (!fn)
        fail_msg("%s: jit_load: %s", what, err);
    float want[NPTS], got[NPTS];
    TapeScratch *s = tape_scratch_new(t);
    float *outs[1] = { want };
    tape_eval(t, s, x, y, z, NPTS, outs);
    tape_scratch_free(s);
    fn(x, y, z, NPTS, got);
    for (int i = 0; i < NPTS; i++)
        if (!same_bits(want[i], got[i]))
            fail_msg("%s at (%g, %g, %g): interpreter %a, compiled %a", what, (double)x[i],
                     (double)y[i], (double)z[i], (double)want[i], (double)got[i]);
}

static void test_every_op(void **state)
{
    (void)state;
    if (!have_compiler())
        skip();                          /* "no C compiler here": cmocka prints the skip */
    float x[NPTS], y[NPTS], z[NPTS];
    for (int i = 0; i < NPTS; i++) {
        x[i] = rng_value();
        y[i] = rng_value();
        z[i] = rng_value();
    }
    for (int op = TOP_NEG; op < TOP_COUNT; op++) {
        Arena *a = arena_new();
        TapeBuilder *b = tb_new(a);
        TNode args[3] = { tb_input(b, 0), tb_input(b, 1), tb_input(b, 2) };
        int ar = tape_op_arity((TapeOp)op);
        TNode n = tb_op(b, (TapeOp)op, args[0], ar > 1 ? args[1] : -1, ar > 2 ? args[2] : -1);
        Tape *t = tape_compile(b, &n, 1, a);
        assert_non_null(t);
        check_tape(t, x, y, z, tape_op_name((TapeOp)op));
        arena_free(a);
    }
}

/* sin, cos, atan and atan2 (src/tape_math.h) in one field, at points
 * where sin and cos take their second pass (|x| >= 2^20, inf, NaN) among
 * ordinary ones, over two blocks of the native loop (509 points): the
 * interpreter's bits at every point. */
static void test_math_far_points(void **state)
{
    (void)state;
    if (!have_compiler())
        skip();
    static const float odd[] = { 1e8f, -3e30f, 0x1p20f, 0x1.fffffep19f, __builtin_inff(),
                                 -__builtin_inff(), __builtin_nanf(""), 0.0f, -0.0f,
                                 0x1p-149f, 1e-30f };
    enum { NODD = sizeof odd / sizeof odd[0] };
    float x[NPTS], y[NPTS], z[NPTS];
    for (int i = 0; i < NPTS; i++) {
        x[i] = i % 5 == 0 ? odd[(i / 5) % NODD] : rng_value();
        y[i] = i % 7 == 3 ? odd[(i / 7) % NODD] : rng_value();
        z[i] = i % 3 == 1 ? odd[(i / 3) % NODD] : rng_value();
    }
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode px = tb_input(b, 0), py = tb_input(b, 1), pz = tb_input(b, 2);
    TNode s1 = tb_op2(b, TOP_MUL, tb_op1(b, TOP_SIN, px), tb_op1(b, TOP_COS, py));
    TNode s2 = tb_op2(b, TOP_ADD, tb_op2(b, TOP_ATAN2, pz, px), tb_op1(b, TOP_ATAN, py));
    TNode n = tb_op2(b, TOP_ADD, s1, tb_op2(b, TOP_MUL, s2, tb_op1(b, TOP_SIN, pz)));
    Tape *t = tape_compile(b, &n, 1, a);
    assert_non_null(t);
    check_tape(t, x, y, z, "sin, cos, atan, atan2 at far points");
    arena_free(a);
}

/* A field of chained ops with constants, and the cache on a second load. */
static void test_field_and_cache(void **state)
{
    (void)state;
    if (!have_compiler())
        skip();
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode px = tb_input(b, 0), py = tb_input(b, 1), pz = tb_input(b, 2);
    /* a smooth union of a sphere and a box, as the stdlib writes them */
    TNode r2 = tb_op2(b, TOP_ADD, tb_op2(b, TOP_ADD, tb_op1(b, TOP_SQUARE, px), tb_op1(b, TOP_SQUARE, py)),
                      tb_op1(b, TOP_SQUARE, pz));
    TNode sph = tb_op2(b, TOP_SUB, tb_op1(b, TOP_SQRT, r2), tb_const(b, 0.7f));
    TNode qx = tb_op2(b, TOP_SUB, tb_op1(b, TOP_ABS, tb_op2(b, TOP_SUB, px, tb_const(b, 0.6f))),
                      tb_const(b, 0.3f));
    TNode qy = tb_op2(b, TOP_SUB, tb_op1(b, TOP_ABS, py), tb_const(b, 0.3f));
    TNode box = tb_op2(b, TOP_MAX, qx, qy);
    TNode k = tb_const(b, 0.2f);
    TNode h = tb_op3(b, TOP_CLAMP,
                     tb_op2(b, TOP_ADD, tb_const(b, 0.5f),
                            tb_op2(b, TOP_DIV, tb_op2(b, TOP_SUB, box, sph), tb_op2(b, TOP_MUL, tb_const(b, 2.0f), k))),
                     tb_const(b, 0.0f), tb_const(b, 1.0f));
    TNode blend = tb_op2(b, TOP_SUB, tb_op3(b, TOP_MIX, box, sph, h),
                         tb_op2(b, TOP_MUL, k, tb_op2(b, TOP_MUL, h, tb_op2(b, TOP_SUB, tb_const(b, 1.0f), h))));
    TNode wave = tb_op2(b, TOP_ADD, blend, tb_op2(b, TOP_MUL, tb_const(b, 0.05f),
                                                  tb_op1(b, TOP_SIN, tb_op2(b, TOP_MUL, px, tb_const(b, 9.0f)))));
    Tape *t = tape_compile(b, &wave, 1, a);
    assert_non_null(t);
    float x[NPTS], y[NPTS], z[NPTS];
    for (int i = 0; i < NPTS; i++) {
        x[i] = rng_value() * 0.5f;
        y[i] = rng_value() * 0.5f;
        z[i] = rng_value() * 0.5f;
    }
    check_tape(t, x, y, z, "smooth union");
    char err[512] = "";
    JitStats js;
    assert_non_null(jit_load(t, &js, err, sizeof err));
    assert_true(js.cached);
    assert_true(js.compile_ms == 0.0);
    assert_int_equal(access(js.path, R_OK), 0);
    arena_free(a);
}

/* A compiler that cannot run: NULL and the reason, never a crash. */
static void test_no_compiler(void **state)
{
    (void)state;
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode n = tb_op2(b, TOP_ADD, tb_input(b, 0), tb_const(b, 0.125f));
    Tape *t = tape_compile(b, &n, 1, a);
    setenv("SDFC_CC", "/nonexistent/cc", 1);
    char err[512] = "";
    JitStats js;
    assert_null(jit_load(t, &js, err, sizeof err));
    unsetenv("SDFC_CC");
    assert_non_null(strstr(err, "no C compiler"));
    arena_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_op),
        cmocka_unit_test(test_math_far_points),
        cmocka_unit_test(test_field_and_cache),
        cmocka_unit_test(test_no_compiler),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
