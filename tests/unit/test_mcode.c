/* test_mcode.c: the in-process machine code (src/mcode.c) gives the
 * interpreter's bits.
 *
 * Every op, alone, with its operands in each place the code generator
 * puts values (the input rows, registers, the constant pool, the same
 * value twice), over special values (signed zeros, infinities, NaNs,
 * denormals, the largest floats, values at and next to integers and
 * halves) and random ones, for counts 1, 7, 8, 9, 15, 16, 17, 255 and
 * 1000 (the masked last group of 8 or 16): the output compared bit for
 * bit with tape_eval, a NaN with
 * any NaN.  (Which NaN a + b gives for two NaNs is the first operand's on
 * x86, and GCC, vectorising the interpreter's commutative a + b, picks
 * either order: the payload is no part of tape_ops.inc's semantics, and no
 * op turns a NaN's payload or sign into a number, so no image can differ.)  The inputs end at a page with no access, so a read
 * past n would crash the test, and a word after the output must stay as
 * it was; each tape is also compiled into one McodeHeap shared by the
 * run, and a tape longer than a chunk of it.  Then a tape with more live values than registers (spills)
 * around libm calls, and the distance and step tapes of every example and
 * hard case.
 *
 * Every test runs twice, once per form of the machine code (mcode.h): the
 * AVX-512 group with SDFC_MCODE_ISA unset, the AVX2 group with
 * SDFC_MCODE_ISA=avx2.  A group whose form this CPU (or OS) cannot run
 * skips its tests, saying so: the AVX-512 one without AVX-512, both
 * without AVX2.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "mcode.h"
#include "tape.h"
#include "test_fixtures.h"
#include "test_values.h"

enum { NMAX = 1000 };

static uint32_t bits_of(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* The special values, then random ones. */
static float test_value(int i)
{
    static const uint32_t special[] = {
        0x00000000u, 0x80000000u,                           /* +-0 */
        0x7f800000u, 0xff800000u,                           /* +-inf */
        0x7fc00000u, 0xffc00000u, 0x7fa00001u, 0x7fc12345u, /* NaNs, one signalling */
        0x00000001u, 0x80000001u, 0x007fffffu, 0x00400000u, /* denormals */
        0x7f7fffffu, 0xff7fffffu, 0x00800000u,              /* largest, smallest normal */
        0x3effffffu, 0x3f000000u, 0x3f000001u, 0xbf000000u, /* 0.5 and next to it */
        0x3f7fffffu, 0x3f800000u, 0x3f800001u, 0xbf800000u, /* 1 and next to it */
        0x3fc00000u, 0xbfc00000u, 0x40200000u, 0xc0200000u, /* +-1.5, +-2.5 */
        0x4b000000u, 0x4afffffeu, 0x4affffffu, 0xcaffffffu, /* 2^23 and next below */
        0x4b800001u, 0x3dcccccdu, 0x40490fdbu, 0xc0490fdbu, /* 2^24 + 2, 0.1, +-pi */
    };
    int ns = (int)(sizeof special / sizeof special[0]);
    if (i < ns)
        return from_bits(special[i]);
    return rng_value();
}

/* n floats ending where a page without access starts. */
typedef struct Guarded { void *map; size_t len; float *p; } Guarded;

static Guarded guarded(int n)
{
    long page = sysconf(_SC_PAGESIZE);
    size_t bytes = (size_t)n * sizeof(float);
    size_t pages = (bytes + (size_t)page - 1) / (size_t)page + 1;
    Guarded g;
    g.len = pages * (size_t)page;
    g.map = mmap(NULL, g.len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    assert_true(g.map != MAP_FAILED);
    uint8_t *end = (uint8_t *)g.map + (pages - 1) * (size_t)page;
    assert_int_equal(mprotect(end, (size_t)page, PROT_NONE), 0);
    g.p = (float *)(void *)(end - bytes);
    return g;
}

static void unguard(Guarded *g) { munmap(g->map, g->len); }

/* One heap for every tape of the run: code placed after other code, on
 * pages that were executable before. */
static McodeHeap *heap;

static void compare(const float *want, const float *got, const float *x, const float *y,
                    const float *z, int n, const char *what, const char *how)
{
    for (int i = 0; i < n; i++)
        if (bits_of(want[i]) != bits_of(got[i]) && !(isnan(want[i]) && isnan(got[i])))
            fail_msg("%s, n %d, point %d (%a, %a, %a): interpreter %a (0x%08x), %s %a "
                     "(0x%08x)", what, n, i, (double)x[i], (double)y[i], (double)z[i],
                     (double)want[i], bits_of(want[i]), how, (double)got[i], bits_of(got[i]));
    for (int i = n; i < n + 16; i++)
        if (bits_of(got[i]) != 0x7fbadbadu)
            fail_msg("%s, n %d: %s wrote out[%d]", what, n, how, i);
}

/* t through the machine code (its own and in the heap) and the
 * interpreter at n points, bit for bit. */
static void check_points(const Tape *t, const float *x, const float *y, const float *z, int n,
                         const char *what)
{
    Mcode *m = mcode_compile(t);
    if (!m)
        fail_msg("%s: mcode_compile refused the tape", what);
    if (!heap)
        heap = mcode_heap_new();
    TapeNativeFn in_heap = mcode_compile_into(heap, t);
    if (!in_heap)
        fail_msg("%s: mcode_compile_into refused the tape", what);
    Guarded gx = guarded(n), gy = guarded(n), gz = guarded(n);
    memcpy(gx.p, x, (size_t)n * sizeof(float));
    memcpy(gy.p, y, (size_t)n * sizeof(float));
    memcpy(gz.p, z, (size_t)n * sizeof(float));
    float *want = malloc((size_t)n * sizeof(float)), *got = malloc((size_t)(n + 16) * sizeof(float));
    for (int i = 0; i < n + 16; i++)
        got[i] = from_bits(0x7fbadbadu);
    TapeScratch *s = tape_scratch_new(t);
    float *outs[1] = { want };
    tape_eval(t, s, x, y, z, n, outs);
    tape_scratch_free(s);
    mcode_fn(m)(gx.p, gy.p, gz.p, n, got);
    compare(want, got, x, y, z, n, what, "machine code");
    for (int i = 0; i < n + 16; i++)
        got[i] = from_bits(0x7fbadbadu);
    in_heap(gx.p, gy.p, gz.p, n, got);
    compare(want, got, x, y, z, n, what, "machine code in a heap");
    free(want);
    free(got);
    unguard(&gx);
    unguard(&gy);
    unguard(&gz);
    mcode_free(m);
}

static const int counts[] = { 1, 7, 8, 9, 15, 16, 17, 255, 1000 };

/* The form the running group tests ("avx512", "avx2"), set by its setup. */
static const char *want_isa = "avx2";

static int group_avx512(void **state)
{
    (void)state;
    unsetenv("SDFC_MCODE_ISA");
    want_isa = "avx512";
    return 0;
}

static int group_avx2(void **state)
{
    (void)state;
    setenv("SDFC_MCODE_ISA", "avx2", 1);
    want_isa = "avx2";
    return 0;
}

/* The test skips (saying why) unless mcode_compile makes the group's form. */
static void need_form(void)
{
    const char *isa = mcode_isa();
    if (!isa || strcmp(isa, want_isa) != 0) {
        print_message("skipped: no %s machine code on this machine (mcode_isa: %s)\n", want_isa,
                      isa ? isa : "none");
        skip();
    }
}

/* Operand forms: the inputs themselves (memory), computed values
 * (registers), constants (the pool), one value in every place. */
enum { FORM_INPUTS, FORM_REGS, FORM_CONST_A, FORM_CONST_B, FORM_CONST_C, FORM_SAME, NFORMS };

static void test_every_op(void **state)
{
    (void)state;
    need_form();
    static float x[NMAX], y[NMAX], z[NMAX];
    rng_state = 0x2545f4914f6cdd1dull;
    /* every pair of special values in (x, y), z special too */
    int ns = 35;
    for (int i = 0; i < NMAX; i++) {
        x[i] = test_value(i < ns * ns ? i % ns : ns);
        y[i] = test_value(i < ns * ns ? i / ns : ns);
        z[i] = test_value(i < ns * ns ? (i * 7) % ns : ns);
    }
    const float consts[] = { 0.0f, -0.0f, 1.5f, -2.0f, 0.3f, from_bits(0x7fc00000u), INFINITY };
    for (int op = TOP_NEG; op < TOP_COUNT; op++) {
        int ar = tape_op_arity((TapeOp)op);
        for (int form = 0; form < NFORMS; form++) {
            if ((form == FORM_CONST_B && ar < 2) || (form == FORM_CONST_C && ar < 3))
                continue;
            for (size_t ci = 0; ci < sizeof consts / sizeof consts[0]; ci++) {
                if (form < FORM_CONST_A || form > FORM_CONST_C) {
                    if (ci > 0)
                        break;
                }
                Arena *a = arena_new();
                TapeBuilder *b = tb_new(a);
                TNode in[3] = { tb_input(b, 0), tb_input(b, 1), tb_input(b, 2) };
                if (form == FORM_REGS)
                    for (int j = 0; j < 3; j++)
                        in[j] = tb_op1(b, TOP_NEG, in[j]);
                if (form == FORM_SAME)
                    in[1] = in[2] = in[0];
                if (form >= FORM_CONST_A && form <= FORM_CONST_C)
                    in[form - FORM_CONST_A] = tb_const(b, consts[ci]);
                TNode n = tb_op(b, (TapeOp)op, in[0], ar > 1 ? in[1] : -1, ar > 2 ? in[2] : -1);
                Tape *t = tape_compile(b, &n, 1, a);
                assert_non_null(t);
                char what[96];
                snprintf(what, sizeof what, "%s, form %d, constant %a", tape_op_name((TapeOp)op),
                         form, (double)consts[ci]);
                for (size_t c = 0; c < sizeof counts / sizeof counts[0]; c++)
                    check_points(t, x, y, z, counts[c], what);
                arena_free(a);
            }
        }
    }
}

/* More live values than registers, kept across libm calls: spills, the
 * saved registers around a call, values read back from their slots. */
static void test_pressure(void **state)
{
    (void)state;
    need_form();
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode px = tb_input(b, 0), py = tb_input(b, 1), pz = tb_input(b, 2);
    enum { K = 40 };
    TNode v[K];
    for (int i = 0; i < K; i++)
        v[i] = tb_op2(b, TOP_ADD, tb_op2(b, TOP_MUL, px, tb_const(b, 0.25f + (float)i)),
                      i % 2 ? py : pz);
    TNode acc = tb_const(b, 0.0f);
    for (int i = 0; i < K; i++) {
        TNode s = i % 3 == 0 ? tb_op1(b, TOP_SIN, v[i])
                : i % 3 == 1 ? tb_op2(b, TOP_ATAN2, v[i], v[K - 1 - i]) : tb_op1(b, TOP_FLOOR, v[i]);
        acc = tb_op2(b, TOP_ADD, acc, tb_op2(b, TOP_MUL, s, v[K - 1 - i]));
        acc = tb_op2(b, TOP_MIN, acc, tb_op3(b, TOP_CLAMP, v[i], v[(i + 7) % K], v[(i + 3) % K]));
    }
    Tape *t = tape_compile(b, &acc, 1, a);
    assert_non_null(t);
    static float x[NMAX], y[NMAX], z[NMAX];
    for (int i = 0; i < NMAX; i++) {
        x[i] = rng_value();
        y[i] = rng_value();
        z[i] = rng_value();
    }
    for (size_t c = 0; c < sizeof counts / sizeof counts[0]; c++)
        check_points(t, x, y, z, counts[c], "forty live values");
    arena_free(a);
}

/* A tape whose code is longer than a chunk of the heap (1 MiB): a chunk
 * of its own, and the heap's code before it still runs. */
static void test_long_tape(void **state)
{
    (void)state;
    need_form();
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode px = tb_input(b, 0), py = tb_input(b, 1);
    TNode acc = px;
    for (int i = 0; i < 70000; i++)
        acc = tb_op2(b, i % 2 ? TOP_MAX : TOP_ADD, acc, tb_op2(b, TOP_MUL, py, tb_const(b, (float)i)));
    Tape *t = tape_compile(b, &acc, 1, a);
    assert_non_null(t);
    static float x[NMAX], y[NMAX], z[NMAX];
    for (int i = 0; i < NMAX; i++) {
        x[i] = rng_value();
        y[i] = rng_value() * 1e-3f;
    }
    size_t before = mcode_heap_bytes(heap);
    check_points(t, x, y, z, 77, "70000 adds and maxes");
    assert_true(mcode_heap_bytes(heap) - before > (1u << 20));
    arena_free(a);
}

/* The empty tape (no instruction: output 0) and a constant one. */
static void test_constant_tapes(void **state)
{
    (void)state;
    need_form();
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode k = tb_const(b, -3.25f);
    Tape *t = tape_compile(b, &k, 1, a);
    float x[9] = { 0 }, y[9] = { 0 }, z[9] = { 0 };
    check_points(t, x, y, z, 9, "a constant");
    TNode px = tb_input(b, 0);
    t = tape_compile(b, &px, 1, a);
    for (int i = 0; i < 9; i++)
        x[i] = (float)i - 4.5f;
    check_points(t, x, y, z, 9, "x itself");
    arena_free(a);
}

/* Inputs for sin, cos, atan and atan2, which the machine code computes
 * inline (src/mcode.c, tape_math.h's doubles): first every pair of the
 * special values (so atan2 meets each combination of signs, zeros,
 * infinities and NaNs, and equal magnitudes), then values within a few
 * ulps of multiples of pi/4 (small and up to 2^20, where the reduction
 * stops), then huge ones now and then (the far lanes: the helper's
 * path, in a group with near lanes) among random ones of every size.
 * Like every test, test_trig runs in both forms: the AVX-512 one's
 * sequences (zmm halves of 8 doubles, opmask selects) and the AVX2
 * one's. */
static void trig_inputs(float *x, float *y, int n)
{
    static const uint32_t special[] = {
        0x00000000u, 0x80000000u, 0x7f800000u, 0xff800000u,   /* +-0, +-inf */
        0x7fc00000u, 0xffc00000u, 0x7fa00001u,                /* NaNs */
        0x00000001u, 0x80000001u, 0x007fffffu, 0x807fffffu,   /* denormals */
        0x3f800000u, 0xbf800000u, 0x7f7fffffu, 0xff7fffffu,   /* +-1, +-largest */
        0x49800000u, 0xc9800000u, 0x497fffffu, 0x49800001u,   /* 2^20 and next to it */
        0x3fc90fdbu, 0x3f490fdbu, 0xbf490fdbu, 0x3ed413cdu,   /* pi/2, +-pi/4, tan(pi/8) */
        0x4e6e6b28u, 0x00800000u,                             /* 1e9, smallest normal */
    };
    int ns = (int)(sizeof special / sizeof special[0]);
    for (int i = 0; i < n; i++) {
        int j = i - ns * ns;
        if (j < 0) {
            x[i] = from_bits(special[i % ns]);
            y[i] = from_bits(special[i / ns]);
        } else if (j < 4000) {                /* k pi/4, a few ulps away */
            int k = j / 8 - 250;
            double m = j % 16 < 8 ? (double)k : (double)k * 4099.0;   /* up to ~2^20 */
            float v = (float)(m * 0.78539816339744830962);
            uint32_t b = bits_of(v) + (uint32_t)(j % 8) - 4u;
            x[i] = v == 0 ? from_bits((uint32_t)(j % 8)) : from_bits(b);
            y[i] = rng_value();
        } else {
            uint32_t kind = rng_next() % 16;
            x[i] = kind == 0 ? from_bits(rng_next())                /* any bits */
                 : kind == 1 ? rng_uniform(-2e6f, 2e6f)
                 : kind < 4 ? rng_uniform(-1e3f, 1e3f) : rng_value();
            y[i] = kind == 5 ? x[i] : kind == 6 ? -x[i] : rng_value();
        }
    }
}

static void test_trig(void **state)
{
    (void)state;
    need_form();
    enum { N = 8000 };
    static float x[N], y[N], z[N];
    rng_state = 0x9e3779b97f4a7c15ull;
    trig_inputs(x, y, N);
    for (int form = 0; form < 6; form++) {
        Arena *a = arena_new();
        TapeBuilder *b = tb_new(a);
        TNode px = tb_input(b, 0), py = tb_input(b, 1);
        if (form % 2)                    /* operands in registers, not the input rows */
            px = tb_op1(b, TOP_NEG, px), py = tb_op1(b, TOP_NEG, py);
        TNode s = tb_op1(b, TOP_SIN, px), c = tb_op1(b, TOP_COS, px);
        TNode outs[3] = {
            form < 2 ? s : form < 4 ? c : tb_op2(b, TOP_ATAN2, px, py),
            form < 2 ? tb_op1(b, TOP_ATAN, px) : form < 4 ? tb_op2(b, TOP_ATAN2, py, px)
                     : tb_op2(b, TOP_MUL, s, c),      /* sin and cos of one value */
            tb_op2(b, TOP_SUB, tb_op1(b, TOP_COS, s), tb_op1(b, TOP_SIN, c)),
        };
        for (int o = 0; o < 3; o++) {
            Tape *t = tape_compile(b, &outs[o], 1, a);
            assert_non_null(t);
            char what[64];
            snprintf(what, sizeof what, "trig form %d, output %d", form, o);
            for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++)
                check_points(t, x, y, z, counts[ci], what);
            check_points(t, x, y, z, N, what);
            check_points(t, x + 3, y + 5, z, N - 5, what);   /* other groupings, a tail of 3 */
        }
        arena_free(a);
    }
}

/* The renderer compiles a tape only when the machine code pays
 * (mcode.h): not with a libm helper in it, whatever op it is; in the
 * AVX2 form not with atan, atan2 or a sin or cos without its partner
 * either, with sin and cos of one value it does; in the AVX-512 form it
 * does with any of the four. */
static void test_pays(void **state)
{
    (void)state;
    need_form();
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode px = tb_input(b, 0), py = tb_input(b, 1);
    TNode plain = tb_op2(b, TOP_MIN, tb_op1(b, TOP_SQRT, px), tb_op1(b, TOP_FLOOR, py));
    assert_true(mcode_pays(tape_compile(b, &plain, 1, a)));
    const TapeOp calls[] = { TOP_TAN, TOP_ASIN, TOP_ACOS, TOP_EXP, TOP_LOG, TOP_EXP2, TOP_LOG2 };
    for (size_t k = 0; k < sizeof calls / sizeof calls[0]; k++) {
        TNode n = tb_op2(b, TOP_ADD, plain, tb_op1(b, calls[k], py));
        assert_false(mcode_pays(tape_compile(b, &n, 1, a)));
    }
    TNode pw = tb_op2(b, TOP_POW, px, py);
    assert_false(mcode_pays(tape_compile(b, &pw, 1, a)));
    /* sin, cos, atan and atan2 are computed inline: a sin and a cos of
     * one value pay, a lone sin or cos and atan, atan2 only in the
     * AVX-512 form */
    bool wide = strcmp(want_isa, "avx512") == 0;
    TNode q = tb_op2(b, TOP_MUL, px, py);
    TNode pair = tb_op2(b, TOP_ADD, plain, tb_op2(b, TOP_MUL, tb_op1(b, TOP_SIN, q), tb_op1(b, TOP_COS, q)));
    assert_true(mcode_pays(tape_compile(b, &pair, 1, a)));
    TNode two = tb_op2(b, TOP_SUB, pair, tb_op2(b, TOP_ADD, tb_op1(b, TOP_COS, px), tb_op1(b, TOP_SIN, px)));
    assert_true(mcode_pays(tape_compile(b, &two, 1, a)));
    const TapeOp inl[] = { TOP_SIN, TOP_COS, TOP_ATAN, TOP_EXP };
    for (size_t k = 0; k < sizeof inl / sizeof inl[0]; k++) {
        TNode n = tb_op2(b, TOP_ADD, pair, tb_op1(b, inl[k], py));
        assert_int_equal(mcode_pays(tape_compile(b, &n, 1, a)), wide && inl[k] != TOP_EXP);
    }
    TNode lone = tb_op2(b, TOP_ADD, tb_op1(b, TOP_SIN, px), tb_op1(b, TOP_COS, py));
    assert_int_equal(mcode_pays(tape_compile(b, &lone, 1, a)), wide);
    TNode at = tb_op2(b, TOP_ADD, pair, tb_op2(b, TOP_ATAN2, px, py));
    assert_int_equal(mcode_pays(tape_compile(b, &at, 1, a)), wide);
    arena_free(a);
}

/* Random points in a box around the scene (and some far outside). */
static void scene_points(const Scene *s, float *x, float *y, float *z, int n)
{
    float lo[3] = { -4, -4, -4 }, hi[3] = { 4, 4, 4 };
    if (s->bounded)
        for (int a = 0; a < 3; a++) {
            float pad = 0.25f * (s->bounds_hi[a] - s->bounds_lo[a]) + 0.1f;
            lo[a] = s->bounds_lo[a] - pad;
            hi[a] = s->bounds_hi[a] + pad;
        }
    for (int i = 0; i < n; i++) {
        x[i] = i % 50 == 0 ? rng_value() * 100 : rng_uniform(lo[0], hi[0]);
        y[i] = rng_uniform(lo[1], hi[1]);
        z[i] = rng_uniform(lo[2], hi[2]);
    }
}

static int check_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int done_n = 0;
    struct dirent *e;
    static float x[NMAX], y[NMAX], z[NMAX];
    while ((e = readdir(d))) {
        size_t l = strlen(e->d_name);
        if (l < 5 || strcmp(e->d_name + l - 4, ".sdf") != 0 || e->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        char *src = read_text(path);
        assert_non_null(src);
        Built bt = build(src);
        free(src);
        if (!bt.scene) {
            done(&bt);
            continue;                    /* (a scene that needs its own folder's imports) */
        }
        scene_compute_bounds(bt.scene);
        const Tape *tapes[2] = { bt.scene->dist, bt.scene->step };
        for (int k = 0; k < 2; k++) {
            if (!tapes[k])
                continue;
            scene_points(bt.scene, x, y, z, NMAX);
            char what[1200];
            snprintf(what, sizeof what, "%s, %s tape", path, k ? "step" : "distance");
            check_points(tapes[k], x, y, z, NMAX, what);
            check_points(tapes[k], x, y, z, 13, what);
        }
        done(&bt);
        done_n++;
    }
    closedir(d);
    return done_n;
}

static void test_scenes(void **state)
{
    (void)state;
    need_form();
    const char *root = getenv("SDFC_ROOT");
    char dir[512];
    int total = 0;
    const char *folders[] = { "examples", "tests/hard", "tests/scenes", "tests/bench" };
    for (int f = 0; f < 4; f++) {
        snprintf(dir, sizeof dir, "%s/%s", root && *root ? root : ".", folders[f]);
        total += check_folder(dir);
    }
    printf("test_mcode: %d scenes' tapes compared\n", total);
    assert_true(total >= 30);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_op),
        cmocka_unit_test(test_pressure),
        cmocka_unit_test(test_trig),
        cmocka_unit_test(test_constant_tapes),
        cmocka_unit_test(test_pays),
        cmocka_unit_test(test_long_tape),
        cmocka_unit_test(test_scenes),
    };
    int failed = cmocka_run_group_tests_name("avx512", tests, group_avx512, NULL);
    failed += cmocka_run_group_tests_name("avx2", tests, group_avx2, NULL);
    mcode_heap_free(heap);
    return failed;
}
