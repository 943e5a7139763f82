/* test_tape.c: the tape builder, compiler and evaluators.
 *
 * Every op is checked on floats against a reference written here from libm
 * and the GLSL definitions; constant folding against evaluation bit for
 * bit; every interval op for enclosure on random boxes; bounds of a sphere;
 * register reuse on a long chain; tapes with more live values than 16 bits
 * can number, and the register limit.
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

#include "tape.h"
#include "test_values.h"

/* The reference semantics, from libm and the definitions in tape.h.  sin,
 * cos, atan and atan2 are sdfc's own (src/tape_math.h), correctly rounded
 * where tests/unit/test_tape_math.c finds them so, which is everywhere it
 * looks: here, the double function rounded once, and libm's float sinf and
 * cosf past the reduction's range (SDFC_TRIG_LIMIT, 2^20). */
static float ref_op(TapeOp op, float a, float b, float c)
{
    switch (op) {
    case TOP_NEG: return -a;
    case TOP_ABS: return fabsf(a);
    case TOP_SQRT: return sqrtf(a);
    case TOP_INVSQRT: return 1.0f / sqrtf(a);
    case TOP_SQUARE: return a * a;
    case TOP_SIN: return fabsf(a) < 0x1p20f ? (float)sin((double)a) : sinf(a);
    case TOP_COS: return fabsf(a) < 0x1p20f ? (float)cos((double)a) : cosf(a);
    case TOP_TAN: return tanf(a);
    case TOP_ASIN: return asinf(a);
    case TOP_ACOS: return acosf(a);
    case TOP_ATAN: return (float)atan((double)a);
    case TOP_EXP: return expf(a);
    case TOP_LOG: return logf(a);
    case TOP_EXP2: return exp2f(a);
    case TOP_LOG2: return log2f(a);
    case TOP_FLOOR: return floorf(a);
    case TOP_CEIL: return ceilf(a);
    case TOP_FRACT: return a - floorf(a);
    case TOP_ROUND: return floorf(a + 0.5f);
    case TOP_SIGN: return a > 0 ? 1.0f : a < 0 ? -1.0f : 0.0f;
    case TOP_NOT: return a == 0 ? 1.0f : 0.0f;
    case TOP_ADD: return a + b;
    case TOP_SUB: return a - b;
    case TOP_MUL: return a * b;
    case TOP_DIV: return a / b;
    case TOP_MIN: return b < a ? b : a;
    case TOP_MAX: return a < b ? b : a;
    case TOP_POW: return powf(a, b);
    case TOP_ATAN2: return (float)atan2((double)a, (double)b);
    case TOP_MOD: return a - b * floorf(a / b);
    case TOP_STEP: return b < a ? 0.0f : 1.0f;
    case TOP_LT: return a < b;
    case TOP_LE: return a <= b;
    case TOP_GT: return a > b;
    case TOP_GE: return a >= b;
    case TOP_EQ: return a == b;
    case TOP_NE: return a != b;
    case TOP_AND: return a != 0 && b != 0;
    case TOP_OR: return a != 0 || b != 0;
    case TOP_SELECT: return a != 0 ? b : c;
    case TOP_CLAMP: { float m = a < b ? b : a; return c < m ? c : m; }
    case TOP_MIX: return a + (b - a) * c;
    case TOP_FMA_UNUSED: return a * b + c;
    default: return 0.0f;
    }
}

/* A tape computing op(x, y, z) (as many operands as the op takes). */
static Tape *op_tape(Arena *arena, TapeOp op)
{
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1), z = tb_input(b, 2);
    TNode r = tb_op(b, op, x, tape_op_arity(op) >= 2 ? y : -1, tape_op_arity(op) >= 3 ? z : -1);
    return tape_compile(b, &r, 1, arena);
}

enum { NPTS = 1000 };

static void test_ops_vs_libm(void **state)
{
    (void)state;
    static float x[NPTS], y[NPTS], z[NPTS], out[NPTS];
    for (int op = TOP_NEG; op < TOP_COUNT; op++) {
        Arena *arena = arena_new();
        Tape *t = op_tape(arena, (TapeOp)op);
        for (int i = 0; i < NPTS; i++) {
            x[i] = rng_value();
            y[i] = rng_value();
            z[i] = rng_value();
            if (op == TOP_SELECT && i % 3 == 0)
                x[i] = 0.0f;
            if (op == TOP_ASIN || op == TOP_ACOS)
                x[i] = rng_uniform(-1.1f, 1.1f);
        }
        float *outs[1] = { out };
        TapeScratch *s = tape_scratch_new(t);
        tape_eval(t, s, x, y, z, NPTS, outs);
        for (int i = 0; i < NPTS; i++) {
            float want = ref_op((TapeOp)op, x[i], y[i], z[i]);
            if (!same_bits(out[i], want))
                fail_msg("%s(%.9g, %.9g, %.9g) = %.9g, want %.9g", tape_op_name((TapeOp)op),
                         (double)x[i], (double)y[i], (double)z[i], (double)out[i], (double)want);
            if (i < 20)
                assert_true(same_bits(tape_eval1(t, s, x[i], y[i], z[i]), want));
        }
        tape_scratch_free(s);
        arena_free(arena);
    }
}

/* A binary op with one constant operand reads it as the instruction's
 * imm (TapeInstr.imm_operand) and the constant's row is not filled
 * (TAPE_RUN_SKIP): the same bits as the op on two rows, in float and double, for
 * the constant on either side, and an unread constant that is also an
 * output is still written. */
static void test_constant_operands(void **state)
{
    (void)state;
    enum { N = 600 };
    static float x[N], y[N], z[N], out[N], out_k[N];
    static double xd[N], yd[N], zd[N], outd[N];
    for (int op = TOP_ADD; op < TOP_COUNT; op++) {
        if (tape_op_arity((TapeOp)op) != 2)
            continue;
        for (int side = 1; side <= 2; side++) {
            Arena *arena = arena_new();
            float k = rng_value();
            TapeBuilder *b = tb_new(arena);
            TNode vx = tb_input(b, 0), kc = tb_const(b, k);
            TNode r = side == 1 ? tb_op2(b, (TapeOp)op, kc, vx) : tb_op2(b, (TapeOp)op, vx, kc);
            Tape *t = tape_compile(b, &r, 1, arena);
            Tape *t2 = op_tape(arena, (TapeOp)op);   /* op(x, y): both rows */
            int uses = 0;
            for (int j = 0; j < t->ncode; j++) {
                if (t->code[j].op == op)
                    uses += t->code[j].imm_operand == side && same_bits(t->code[j].imm, k);
                if (t->code[j].op == TOP_CONST)
                    assert_int_equal(t->code[j].run, TAPE_RUN_SKIP);
            }
            if (t->ncode == 1)
                continue;                /* simplified away (x * 1, x - 0) */
            assert_int_equal(uses, 1);
            for (int i = 0; i < N; i++) {
                float v = rng_value();
                x[i] = side == 1 ? k : v;
                y[i] = side == 1 ? v : k;
                z[i] = v;
                xd[i] = v;
                yd[i] = zd[i] = 0;
            }
            TapeScratch *s = tape_scratch_new(t), *s2 = tape_scratch_new(t2);
            float *outs[1] = { out }, *outs_k[1] = { out_k };
            tape_eval(t2, s2, x, y, z, N, outs);
            tape_eval(t, s, z, z, z, N, outs_k);
            double *outsd[1] = { outd };
            tape_eval_double(t, s, xd, yd, zd, N, outsd);
            for (int i = 0; i < N; i++) {
                if (!same_bits(out[i], out_k[i]))
                    fail_msg("%s with a constant %s: %.9g, want %.9g", tape_op_name((TapeOp)op),
                             side == 1 ? "a" : "b", (double)out_k[i], (double)out[i]);
                double a = side == 1 ? (double)k : xd[i], bb = side == 1 ? xd[i] : (double)k;
                double want = 0;
                double *wants[1] = { &want };
                double pa[1] = { a }, pb[1] = { bb }, pz[1] = { 0 };
                if (i < 40) {            /* the double path against two rows */
                    tape_eval_double(t2, NULL, pa, pb, pz, 1, wants);
                    assert_memory_equal(&want, &outd[i], sizeof want);
                }
            }
            tape_scratch_free(s);
            tape_scratch_free(s2);
            arena_free(arena);
        }
    }
    /* a constant both taken as imm and an output keeps its row */
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode kc = tb_const(b, 2.5f);
    TNode outs2[2] = { tb_op2(b, TOP_MUL, tb_input(b, 0), kc), kc };
    Tape *t = tape_compile(b, outs2, 2, arena);
    for (int j = 0; j < t->ncode; j++)
        if (t->code[j].op == TOP_CONST)
            assert_int_not_equal(t->code[j].run, TAPE_RUN_SKIP);
    TapeScratch *s = tape_scratch_new(t);
    float px[3] = { 1, 2, 3 }, o0[3], o1[3];
    float *o[2] = { o0, o1 };
    tape_eval(t, s, px, px, px, 3, o);
    for (int i = 0; i < 3; i++) {
        assert_true(o0[i] == px[i] * 2.5f);
        assert_true(o1[i] == 2.5f);
    }
    tape_scratch_free(s);
    arena_free(arena);
}

/* Every pair the interpreter fuses (TAPE_FUSED_PAIRS), with each operand
 * a row or a constant and the producer's value on either side of the
 * consumer: the pair is fused (TapeInstr.run), and gives the bits of the
 * same code run unannotated (one instruction at a time, every operand a
 * row) and of the reference ops, in float and double. */
static void test_fused_pairs(void **state)
{
    (void)state;
    enum { N = 300 };
    static float x[N], y[N], z[N], out[N], plain[N];
    static double xd[N], yd[N], zd[N], outd[N], plaind[N];
    struct { TapeOp p, c; int par, car; } pairs[] = {
#define PAIR(index, P, par, C, car) { TOP_##P, TOP_##C, par, car },
        TAPE_FUSED_PAIRS(PAIR)
#undef PAIR
    };
    int npairs = (int)(sizeof pairs / sizeof pairs[0]);
    for (int q = 0; q < npairs; q++)
        for (int pk = 0; pk < (pairs[q].par == 2 ? 3 : 1); pk++)
            for (int mode = 0; mode < (pairs[q].car == 2 ? 4 : 1); mode++) {
                int tpos = 1 + (mode >> 1), ck = mode & 1;
                Arena *arena = arena_new();
                TapeBuilder *b = tb_new(arena);
                TNode vx = tb_input(b, 0), vy = tb_input(b, 1), vz = tb_input(b, 2);
                float k1 = rng_uniform(0.3f, 3.0f), k2 = rng_uniform(0.3f, 3.0f);
                TNode c1 = tb_const(b, k1), c2 = tb_const(b, k2);
                TNode pn = pairs[q].par == 1 ? tb_op1(b, pairs[q].p, vx)
                         : tb_op2(b, pairs[q].p, pk == 1 ? c1 : vx, pk == 2 ? c1 : vy);
                TNode other = ck ? c2 : vz;
                TNode r = pairs[q].car == 1 ? tb_op1(b, pairs[q].c, pn)
                        : tpos == 1 ? tb_op2(b, pairs[q].c, pn, other)
                                    : tb_op2(b, pairs[q].c, other, pn);
                Tape *t = tape_compile(b, &r, 1, arena);
                int fused = 0;
                for (int j = 0; j < t->ncode; j++)
                    fused += t->code[j].run >= TAPE_RUN_PAIR;
                if (fused != 1)
                    fail_msg("%s then %s (pk %d, mode %d) is not fused", tape_op_name(pairs[q].p),
                             tape_op_name(pairs[q].c), pk, mode);
                /* the same code unannotated */
                Tape u = *t;
                u.code = arena_alloc(arena, (size_t)t->ncode * sizeof *u.code);
                memcpy(u.code, t->code, (size_t)t->ncode * sizeof *u.code);
                for (int j = 0; j < u.ncode; j++) {
                    u.code[j].run = 0;
                    u.code[j].imm_operand = 0;
                }
                for (int i = 0; i < N; i++) {
                    x[i] = rng_value();
                    y[i] = rng_value();
                    z[i] = rng_value();
                    xd[i] = x[i];
                    yd[i] = y[i];
                    zd[i] = z[i];
                }
                TapeScratch *s = tape_scratch_new(t);
                float *o1[1] = { out }, *o2[1] = { plain };
                double *d1[1] = { outd }, *d2[1] = { plaind };
                tape_eval(t, s, x, y, z, N, o1);
                tape_eval(&u, s, x, y, z, N, o2);
                tape_eval_double(t, s, xd, yd, zd, N, d1);
                tape_eval_double(&u, s, xd, yd, zd, N, d2);
                for (int i = 0; i < N; i++) {
                    float pa = pk == 1 ? k1 : x[i], pb = pk == 2 ? k1 : y[i];
                    float tv = ref_op(pairs[q].p, pa, pb, 0), ov = ck ? k2 : z[i];
                    float want = pairs[q].car == 1 ? ref_op(pairs[q].c, tv, 0, 0)
                               : tpos == 1 ? ref_op(pairs[q].c, tv, ov, 0)
                                           : ref_op(pairs[q].c, ov, tv, 0);
                    if (!same_bits(out[i], plain[i]) || !same_bits(out[i], want))
                        fail_msg("%s then %s (pk %d, mode %d) at %.9g %.9g %.9g: %.9g, "
                                 "unfused %.9g, want %.9g", tape_op_name(pairs[q].p),
                                 tape_op_name(pairs[q].c), pk, mode, (double)x[i], (double)y[i],
                                 (double)z[i], (double)out[i], (double)plain[i], (double)want);
                    assert_memory_equal(&outd[i], &plaind[i], sizeof outd[i]);
                }
                tape_scratch_free(s);
                arena_free(arena);
            }
}

static void test_double_eval(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1), z = tb_input(b, 2);
    TNode len = tb_op1(b, TOP_SQRT, tb_op2(b, TOP_ADD, tb_op2(b, TOP_ADD,
                    tb_op2(b, TOP_MUL, x, x), tb_op2(b, TOP_MUL, y, y)), tb_op2(b, TOP_MUL, z, z)));
    TNode d = tb_op2(b, TOP_SUB, len, tb_const(b, 1.0f));
    Tape *t = tape_compile(b, &d, 1, arena);
    double px[300], py[300], pz[300], out[300];
    for (int i = 0; i < 300; i++) {
        px[i] = rng_uniform(-3, 3);
        py[i] = rng_uniform(-3, 3);
        pz[i] = rng_uniform(-3, 3);
    }
    double *outs[1] = { out };
    tape_eval_double(t, NULL, px, py, pz, 300, outs);
    for (int i = 0; i < 300; i++) {
        double want = sqrt(px[i] * px[i] + py[i] * py[i] + pz[i] * pz[i]) - 1.0;
        assert_true(out[i] == want);
    }
    arena_free(arena);
}

static void test_fold_equals_eval(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    for (int op = TOP_NEG; op < TOP_COUNT; op++) {
        Tape *t = op_tape(arena, (TapeOp)op);
        TapeScratch *s = tape_scratch_new(t);
        for (int k = 0; k < 300; k++) {
            TapeBuilder *b = tb_new(arena);
            float va = rng_value(), vb = rng_value(), vc = rng_value();
            if (op == TOP_SELECT && k % 2)
                va = 0.0f;
            TNode r = tb_op(b, (TapeOp)op, tb_const(b, va), tb_const(b, vb), tb_const(b, vc));
            float folded;
            assert_true(tb_is_const(b, r, &folded));
            float evaluated = tape_eval1(t, s, va, vb, vc);
            if (!same_bits(folded, evaluated))
                fail_msg("fold %s(%.9g, %.9g, %.9g) = %.9g, eval %.9g", tape_op_name((TapeOp)op),
                         (double)va, (double)vb, (double)vc, (double)folded, (double)evaluated);
            /* a compiled constant output is the folded value */
            Tape *tc = tape_compile(b, &r, 1, arena);
            assert_int_equal(tc->ncode, 1);
            assert_int_equal(tc->code[0].op, TOP_CONST);
            TapeScratch *sc = tape_scratch_new(tc);
            assert_true(same_bits(tape_eval1(tc, sc, 0, 0, 0), folded));
            tape_scratch_free(sc);
        }
        tape_scratch_free(s);
    }
    arena_free(arena);
}

/* A random box: narrow or wide, around 0 or away from it, sometimes a point. */
static Interval rng_box(TapeOp op, int arg)
{
    float c = rng_value(), w;
    switch (rng_next() % 5) {
    case 0: w = 0.0f; break;
    case 1: w = rng_uniform(0.0f, 0.01f); break;
    case 2: w = rng_uniform(0.0f, 1.0f); break;
    case 3: w = rng_uniform(0.0f, 10.0f); break;
    default: w = rng_uniform(0.0f, 200.0f); break;
    }
    if (op == TOP_POW && arg == 1 && rng_next() % 3 == 0) {
        c = (float)((int)(rng_next() % 9) - 4);   /* integer exponents */
        w = 0.0f;
    }
    if ((op == TOP_MOD) && arg == 1 && rng_next() % 2 == 0)
        w = 0.0f;                                 /* a constant period */
    if (op == TOP_MIX && arg == 2 && rng_next() % 2 == 0) {
        /* a weight within [0, 1] (the tight case of iv_mix), ends included */
        float t0 = rng_next() % 4 == 0 ? 0.0f : rng_uniform(0.0f, 1.0f);
        float t1 = rng_next() % 4 == 0 ? 1.0f : rng_uniform(t0, 1.0f);
        Interval r = { t0, t1 < t0 ? t0 : t1 };
        if (rng_next() % 5 == 0)
            r.lo = r.hi;                          /* a point, 1 or inside */
        return r;
    }
    Interval r = { c - w, c + w };
    if (rng_next() % 4 == 0)
        r.lo = c;                                 /* one end exactly on a value */
    return r;
}

static void test_interval_enclosure(void **state)
{
    (void)state;
    for (int op = TOP_NEG; op < TOP_COUNT; op++) {
        Arena *arena = arena_new();
        Tape *t = op_tape(arena, (TapeOp)op);
        TapeScratch *s = tape_scratch_new(t);
        int ar = tape_op_arity((TapeOp)op);
        for (int box = 0; box < 400; box++) {
            Interval in[3];
            for (int j = 0; j < 3; j++)
                in[j] = rng_box((TapeOp)op, j);
            if ((op == TOP_SELECT || op == TOP_NOT || op == TOP_AND || op == TOP_OR) &&
                box % 3 == 0) {
                in[0].lo = 0.0f;
                in[0].hi = box % 2 ? 0.0f : 1.0f;
            }
            Interval out;
            tape_eval_interval(t, in[0], in[1], in[2], &out);
            assert_false(isnan(out.lo) || isnan(out.hi));
            assert_true(out.lo <= out.hi);
            for (int k = 0; k < 40; k++) {
                float p[3];
                for (int j = 0; j < 3; j++)
                    p[j] = j < ar ? sample_between(in[j], (k + j) % 40) : in[j].lo;
                float v = tape_eval1(t, s, p[0], p[1], p[2]);
                if (isnan(v))
                    continue;            /* intervals enclose the non-NaN values */
                if (!(out.lo <= v && v <= out.hi))
                    fail_msg("%s over [%.9g,%.9g] [%.9g,%.9g] [%.9g,%.9g] gave [%.9g,%.9g] "
                             "but (%.9g, %.9g, %.9g) -> %.9g",
                             tape_op_name((TapeOp)op), (double)in[0].lo, (double)in[0].hi,
                             (double)in[1].lo, (double)in[1].hi, (double)in[2].lo,
                             (double)in[2].hi, (double)out.lo, (double)out.hi,
                             (double)p[0], (double)p[1], (double)p[2], (double)v);
            }
        }
        tape_scratch_free(s);
        arena_free(arena);
    }
}

static void test_interval_tight_cases(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    Interval out;
    Interval a = { 0.1f, 0.2f }, wide = { -1.0f, 1.0f }, pos = { 1.0f, 2.0f };
    tape_eval_interval(op_tape(arena, TOP_SIN), (Interval){ 1.0f, 2.0f }, a, a, &out);
    assert_true(out.hi == 1.0f && out.lo > 0.84f && out.lo < 0.842f);
    tape_eval_interval(op_tape(arena, TOP_DIV), pos, wide, a, &out);
    assert_true(isinf(out.lo) && isinf(out.hi));
    tape_eval_interval(op_tape(arena, TOP_LT), a, pos, a, &out);
    assert_true(out.lo == 1.0f && out.hi == 1.0f);
    tape_eval_interval(op_tape(arena, TOP_LT), pos, a, a, &out);
    assert_true(out.lo == 0.0f && out.hi == 0.0f);
    tape_eval_interval(op_tape(arena, TOP_LT), a, wide, a, &out);
    assert_true(out.lo == 0.0f && out.hi == 1.0f);
    tape_eval_interval(op_tape(arena, TOP_SELECT), (Interval){ 1, 1 }, a, pos, &out);
    assert_true(out.lo == a.lo && out.hi == a.hi);
    tape_eval_interval(op_tape(arena, TOP_SELECT), (Interval){ 0, 0 }, a, pos, &out);
    assert_true(out.lo == pos.lo && out.hi == pos.hi);
    tape_eval_interval(op_tape(arena, TOP_SELECT), (Interval){ 0, 1 }, a, pos, &out);
    assert_true(out.lo == a.lo && out.hi == pos.hi);
    tape_eval_interval(op_tape(arena, TOP_FLOOR), (Interval){ 0.5f, 2.5f }, a, a, &out);
    assert_true(out.lo == 0.0f && out.hi == 2.0f);
    tape_eval_interval(op_tape(arena, TOP_SQUARE), wide, a, a, &out);
    assert_true(out.lo == 0.0f && out.hi == 1.0f);
    /* mix with a weight in [0, 1] stays between its ends (as tight as the
     * exact range, up to the rounding slack), however wide the boxes */
    Interval ma = { 10.0f, 11.0f }, mb = { 20.0f, 22.0f };
    tape_eval_interval(op_tape(arena, TOP_MIX), ma, mb, (Interval){ 1, 1 }, &out);
    assert_true(out.lo > 19.999f && out.lo <= 20.0f && out.hi >= 22.0f && out.hi < 22.001f);
    tape_eval_interval(op_tape(arena, TOP_MIX), ma, mb, (Interval){ 0.25f, 0.5f }, &out);
    assert_true(out.lo > 12.499f && out.lo <= 12.5f && out.hi >= 16.5f && out.hi < 16.501f);
    Interval far_a = { 1000.0f, 3000.0f }, far_b = { 1500.0f, 5000.0f };
    tape_eval_interval(op_tape(arena, TOP_MIX), far_a, far_b, (Interval){ 0, 1 }, &out);
    assert_true(out.lo > 999.0f && out.lo <= 1000.0f);   /* the composition alone: -1000 */
    arena_free(arena);
}

static Tape *sphere_tape(Arena *arena, float r)
{
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1), z = tb_input(b, 2);
    TNode s = tb_op2(b, TOP_ADD, tb_op2(b, TOP_ADD, tb_op2(b, TOP_MUL, x, x),
                                        tb_op2(b, TOP_MUL, y, y)), tb_op2(b, TOP_MUL, z, z));
    TNode d = tb_op2(b, TOP_SUB, tb_op1(b, TOP_SQRT, s), tb_const(b, r));
    return tape_compile(b, &d, 1, arena);
}

static void test_bounds_sphere(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    Tape *t = sphere_tape(arena, 1.0f);
    float lo[3] = { -4, -4, -4 }, hi[3] = { 4, 4, 4 }, blo[3], bhi[3];
    assert_true(tape_bounds(t, lo, hi, 7, blo, bhi));
    float cell = 8.0f / 128.0f;
    for (int i = 0; i < 3; i++) {
        assert_true(blo[i] <= -1.0f && blo[i] >= -1.0f - 2 * cell);
        assert_true(bhi[i] >= 1.0f && bhi[i] <= 1.0f + 2 * cell);
    }
    /* a sphere outside the search box: empty */
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0);
    TNode d = tb_op2(b, TOP_SUB, tb_op1(b, TOP_ABS, tb_op2(b, TOP_SUB, x, tb_const(b, 10))),
                     tb_const(b, 1));
    Tape *far = tape_compile(b, &d, 1, arena);
    assert_false(tape_bounds(far, lo, hi, 5, blo, bhi));
    arena_free(arena);
}

/* Dual numbers against finite differences of the double evaluator. */
static void test_gradient_dual(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1), z = tb_input(b, 2), one = tb_const(b, 1);
    TNode terms[] = {
        tb_op2(b, TOP_MUL, tb_op1(b, TOP_SIN, x), y),
        tb_op2(b, TOP_DIV, tb_op1(b, TOP_EXP, tb_op2(b, TOP_MUL, z, tb_const(b, 0.3f))),
               tb_op2(b, TOP_ADD, one, tb_op2(b, TOP_MUL, x, x))),
        tb_op2(b, TOP_POW, tb_op2(b, TOP_ADD, tb_op1(b, TOP_SQUARE, y), one), tb_const(b, 1.5f)),
        tb_op2(b, TOP_ATAN2, y, tb_op2(b, TOP_ADD, x, tb_const(b, 3))),
        tb_op3(b, TOP_MIX, x, y, tb_op1(b, TOP_COS, z)),
        tb_op1(b, TOP_SQRT, tb_op2(b, TOP_ADD, tb_op2(b, TOP_ADD, tb_op2(b, TOP_MUL, x, x),
               tb_op1(b, TOP_SQUARE, y)), tb_op2(b, TOP_ADD, tb_op1(b, TOP_SQUARE, z), one))),
        tb_op1(b, TOP_LOG, tb_op2(b, TOP_ADD, tb_op1(b, TOP_ABS, z), tb_const(b, 2))),
        tb_op2(b, TOP_MIN, tb_op2(b, TOP_SUB, x, y), tb_op2(b, TOP_MUL, z, tb_const(b, 2))),
    };
    TNode f = terms[0];
    for (size_t i = 1; i < sizeof terms / sizeof terms[0]; i++)
        f = tb_op2(b, TOP_ADD, f, terms[i]);
    Tape *t = tape_compile(b, &f, 1, arena);
    TapeScratch *s = tape_scratch_new(t);
    enum { N = 300 };
    static float px[N], py[N], pz[N], v[N], g[3][N], plain[N];
    for (int i = 0; i < N; i++) {
        px[i] = rng_uniform(-2, 2);
        py[i] = rng_uniform(-2, 2);
        pz[i] = rng_uniform(-2, 2);
    }
    tape_eval_grad(t, s, px, py, pz, N, v, g[0], g[1], g[2]);
    float *outs[1] = { plain };
    tape_eval(t, s, px, py, pz, N, outs);
    int checked = 0;
    for (int i = 0; i < N; i++) {
        assert_true(same_bits(v[i], plain[i]));      /* the value is the evaluator's */
        double xs[7], ys[7], zs[7], o[7];
        const double h = 1e-5;
        for (int k = 0; k < 7; k++) {
            xs[k] = px[i] + (k == 1 ? h : k == 2 ? -h : 0);
            ys[k] = py[i] + (k == 3 ? h : k == 4 ? -h : 0);
            zs[k] = pz[i] + (k == 5 ? h : k == 6 ? -h : 0);
        }
        double *od[1] = { o };
        tape_eval_double(t, NULL, xs, ys, zs, 7, od);
        if (fabs((double)px[i] - py[i] - 2 * pz[i]) < 1e-2 || fabs(pz[i]) < 1e-2)
            continue;                    /* near a kink of min or abs */
        for (int c = 0; c < 3; c++) {
            double fd = (o[1 + 2 * c] - o[2 + 2 * c]) / (2 * h);
            if (fabs(fd - g[c][i]) > 1e-3 * (1 + fabs(fd)))
                fail_msg("gradient %d at (%g, %g, %g): dual %.9g, differences %.9g", c,
                         (double)px[i], (double)py[i], (double)pz[i], (double)g[c][i], fd);
        }
        checked++;
    }
    assert_true(checked > N / 2);
    /* a sphere: the gradient is p / |p| */
    Tape *sp = sphere_tape(arena, 1.0f);
    TapeScratch *ss = tape_scratch_new(sp);
    float qx = 0.3f, qy = -1.2f, qz = 2.0f, gv[3];
    tape_eval_grad(sp, ss, &qx, &qy, &qz, 1, NULL, &gv[0], &gv[1], &gv[2]);
    float len = sqrtf(qx * qx + qy * qy + qz * qz);
    assert_true(fabsf(gv[0] - qx / len) < 1e-6f && fabsf(gv[1] - qy / len) < 1e-6f &&
                fabsf(gv[2] - qz / len) < 1e-6f);
    tape_scratch_free(ss);
    tape_scratch_free(s);
    arena_free(arena);
}

/* The exhaustive walk tape_bounds must agree with: keep a cell whole when
 * output 0 is surely <= 0 on it or at the depth limit, drop it when surely
 * > 0, else split in 8. */
static void naive_walk(const Tape *t, const float lo[3], const float hi[3], int depth,
                       bool *found, float blo[3], float bhi[3])
{
    Interval d;
    tape_eval_interval(t, (Interval){ lo[0], hi[0] }, (Interval){ lo[1], hi[1] },
                       (Interval){ lo[2], hi[2] }, &d);
    if (d.lo > 0)
        return;
    if (depth == 0 || d.hi <= 0) {
        for (int i = 0; i < 3; i++) {
            blo[i] = *found ? fminf(blo[i], lo[i]) : lo[i];
            bhi[i] = *found ? fmaxf(bhi[i], hi[i]) : hi[i];
        }
        *found = true;
        return;
    }
    for (int k = 0; k < 8; k++) {
        float clo[3], chi[3];
        for (int i = 0; i < 3; i++) {
            float mid = lo[i] + (hi[i] - lo[i]) * 0.5f;
            clo[i] = (k >> i) & 1 ? mid : lo[i];
            chi[i] = (k >> i) & 1 ? hi[i] : mid;
        }
        naive_walk(t, clo, chi, depth - 1, found, blo, bhi);
    }
}

static void test_bounds_match_exhaustive_walk(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    for (int k = 0; k < 6; k++) {
        TapeBuilder *b = tb_new(arena);
        TNode x = tb_input(b, 0), y = tb_input(b, 1), z = tb_input(b, 2), d;
        float c[3] = { rng_uniform(-2, 2), rng_uniform(-2, 2), rng_uniform(-2, 2) };
        TNode q[3];
        for (int a = 0; a < 3; a++)
            q[a] = tb_op2(b, TOP_SUB, tb_input(b, a), tb_const(b, c[a]));
        if (k % 3 == 0) {                 /* sphere */
            d = tb_op2(b, TOP_SUB, tb_op1(b, TOP_SQRT, tb_op2(b, TOP_ADD, tb_op2(b, TOP_ADD,
                    tb_op1(b, TOP_SQUARE, q[0]), tb_op1(b, TOP_SQUARE, q[1])),
                    tb_op1(b, TOP_SQUARE, q[2]))), tb_const(b, rng_uniform(0.2f, 1.5f)));
        } else if (k % 3 == 1) {          /* box union a slab */
            TNode bx = tb_op2(b, TOP_MAX, tb_op2(b, TOP_MAX, tb_op1(b, TOP_ABS, q[0]),
                                                 tb_op1(b, TOP_ABS, q[1])), tb_op1(b, TOP_ABS, q[2]));
            d = tb_op2(b, TOP_MIN, tb_op2(b, TOP_SUB, bx, tb_const(b, 0.7f)),
                       tb_op2(b, TOP_SUB, tb_op1(b, TOP_ABS, tb_op2(b, TOP_ADD, y, tb_const(b, 3))),
                              tb_const(b, 0.1f)));
        } else {                          /* a wavy, non-convex field */
            d = tb_op2(b, TOP_ADD, tb_op2(b, TOP_SUB, tb_op2(b, TOP_ADD, tb_op1(b, TOP_SQUARE, x),
                       tb_op1(b, TOP_SQUARE, z)), tb_const(b, 2)),
                       tb_op2(b, TOP_MUL, tb_op1(b, TOP_SIN, tb_op2(b, TOP_MUL, y, tb_const(b, 3))),
                              tb_const(b, 1.5f)));
        }
        Tape *t = tape_compile(b, &d, 1, arena);
        float lo[3] = { -4, -4, -4 }, hi[3] = { 4, 4, 4 }, alo[3], ahi[3], nlo[3], nhi[3];
        bool nf = false;
        naive_walk(t, lo, hi, 5, &nf, nlo, nhi);
        bool af = tape_bounds(t, lo, hi, 5, alo, ahi);
        assert_int_equal(af, nf);
        for (int i = 0; i < 3 && af; i++) {
            assert_true(alo[i] == nlo[i]);
            assert_true(ahi[i] == nhi[i]);
        }
    }
    /* a plane through a big box at depth 10 is found quickly and reaches the box */
    TapeBuilder *b = tb_new(arena);
    TNode d = tb_input(b, 1);
    Tape *plane = tape_compile(b, &d, 1, arena);
    float lo[3] = { -1e3f, -1e3f, -1e3f }, hi[3] = { 1e3f, 1e3f, 1e3f }, blo[3], bhi[3];
    assert_true(tape_bounds(plane, lo, hi, 10, blo, bhi));
    assert_true(blo[0] == -1e3f && bhi[0] == 1e3f && blo[2] == -1e3f && bhi[2] == 1e3f);
    assert_true(blo[1] == -1e3f && bhi[1] > 0 && bhi[1] < 3.0f);
    arena_free(arena);
}

static void test_register_reuse(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1);
    TNode acc = x;
    for (int i = 0; i < 2000; i++) {
        TNode term = tb_op1(b, TOP_SIN, tb_op2(b, TOP_MUL, acc, tb_const(b, 1.0f + (float)i * 1e-3f)));
        acc = tb_op2(b, TOP_ADD, tb_op2(b, TOP_MAX, acc, term), y);
    }
    Tape *t = tape_compile(b, &acc, 1, arena);
    assert_true(t->ncode > 8000);
    assert_true(t->nregs <= 6);
    /* the chain still computes the same thing as a direct loop */
    TapeScratch *s = tape_scratch_new(t);
    float vx = 0.3f, vy = 0.01f, want = vx;
    for (int i = 0; i < 2000; i++) {
        float term = sinf(want * (1.0f + (float)i * 1e-3f));
        float m = want < term ? term : want;
        want = m + vy;
    }
    assert_true(same_bits(tape_eval1(t, s, vx, vy, 0), want));
    tape_scratch_free(s);
    /* a scratch made for a smaller tape grows to fit */
    TapeBuilder *b1 = tb_new(arena);
    TNode one = tb_input(b1, 0);
    TapeScratch *small = tape_scratch_new(tape_compile(b1, &one, 1, arena));
    assert_true(same_bits(tape_eval1(t, small, vx, vy, 0), want));
    tape_scratch_free(small);
    arena_free(arena);
}

/* n distinct terms sqrt(x + i), summed forwards and then again backwards:
 * after the forward sum every term is still needed, so the tape keeps n
 * values live at once. */
static TNode many_terms(TapeBuilder *b, int n)
{
    TNode x = tb_input(b, 0);
    TNode *term = malloc((size_t)n * sizeof *term);
    TNode fwd = tb_const(b, 0.0f), bwd = tb_const(b, 0.0f);
    for (int i = 0; i < n; i++) {
        term[i] = tb_op1(b, TOP_SQRT, tb_op2(b, TOP_ADD, x, tb_const(b, (float)i)));
        fwd = tb_op2(b, TOP_ADD, fwd, term[i]);
    }
    for (int i = n - 1; i >= 0; i--)
        bwd = tb_op2(b, TOP_ADD, bwd, term[i]);
    free(term);
    return tb_op2(b, TOP_ADD, fwd, bwd);
}

static float many_terms_direct(int n, float x)
{
    float fwd = 0.0f, bwd = 0.0f;
    for (int i = 0; i < n; i++)
        fwd = fwd + sqrtf(x + (float)i);
    for (int i = n - 1; i >= 0; i--)
        bwd = bwd + sqrtf(x + (float)i);
    return fwd + bwd;
}

/* More registers than 16 bits can number: every one keeps its own value. */
static void test_many_live_registers(void **state)
{
    (void)state;
    enum { N = 70000 };
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode out = many_terms(b, N);
    TapeCompileError err = { 0 };
    Tape *t = tape_compile_checked(b, &out, 1, arena, &err);
    assert_non_null(t);
    assert_true(t->nregs > 65535 && t->nregs <= N + 8);
    for (int k = 0; k < t->ncode; k++)
        assert_true(t->code[k].out < (TapeReg)t->nregs);
    TapeScratch *s = tape_scratch_new(t);
    enum { P = 300 };                    /* over a batch boundary */
    float px[P], py[P], pz[P], v[P];
    for (int i = 0; i < P; i++) {
        px[i] = 0.25f * (float)i;
        py[i] = pz[i] = 0;
    }
    float *outs[1] = { v };
    tape_eval(t, s, px, py, pz, P, outs);
    for (int i = 0; i < P; i += 37)
        if (!same_bits(v[i], many_terms_direct(N, px[i])))
            fail_msg("x = %g: tape %.9g, direct %.9g", (double)px[i], (double)v[i],
                     (double)many_terms_direct(N, px[i]));
    assert_true(same_bits(tape_eval1(t, s, 0.5f, 0, 0), many_terms_direct(N, 0.5f)));
    Interval iv;
    tape_eval_interval(t, (Interval){ 0.5f, 0.5f }, (Interval){ 0, 0 }, (Interval){ 0, 0 }, &iv);
    float want = many_terms_direct(N, 0.5f);
    assert_true(iv.lo <= want && want <= iv.hi);
    tape_scratch_free(s);
    arena_free(arena);
}

/* Over TAPE_MAX_REGS: no tape, and the reason, never a wrong one. */
static void test_register_limit(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode out = many_terms(b, TAPE_MAX_REGS + 10);
    assert_null(tape_compile(b, &out, 1, arena));
    TapeCompileError err = { 0 };
    assert_null(tape_compile_checked(b, &out, 1, arena, &err));
    assert_true(err.regs_needed > TAPE_MAX_REGS && err.regs_needed <= TAPE_MAX_REGS + 20);
    assert_int_equal(err.regs_limit, TAPE_MAX_REGS);
    char want[64];
    snprintf(want, sizeof want, "needs %ld live registers", err.regs_needed);
    assert_non_null(strstr(err.msg, want));
    snprintf(want, sizeof want, "the limit is %d", TAPE_MAX_REGS);
    assert_non_null(strstr(err.msg, want));
    /* just under the limit still compiles */
    TapeBuilder *b2 = tb_new(arena);
    TNode out2 = many_terms(b2, TAPE_MAX_REGS - 10);
    Tape *t = tape_compile_checked(b2, &out2, 1, arena, &err);
    assert_non_null(t);
    assert_true(t->nregs <= TAPE_MAX_REGS && t->nregs > TAPE_MAX_REGS - 20);
    arena_free(arena);
}

static void test_builder_sharing_and_dce(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1);
    TNode a1 = tb_op2(b, TOP_ADD, x, y), a2 = tb_op2(b, TOP_ADD, x, y);
    assert_int_equal(a1, a2);
    assert_int_equal(tb_const(b, 2.0f), tb_const(b, 2.0f));
    assert_int_not_equal(tb_const(b, 0.0f), tb_const(b, -0.0f));
    /* exact simplifications */
    assert_int_equal(tb_op2(b, TOP_MUL, x, tb_const(b, 1.0f)), x);
    assert_int_equal(tb_op2(b, TOP_SUB, x, tb_const(b, 0.0f)), x);
    assert_int_not_equal(tb_op2(b, TOP_ADD, x, tb_const(b, 0.0f)), x);  /* -0 + 0 = +0 */
    assert_int_equal(tb_op2(b, TOP_MIN, x, x), x);
    assert_int_equal(tb_op3(b, TOP_SELECT, tb_const(b, 1.0f), x, y), x);
    assert_int_equal(tb_op3(b, TOP_SELECT, tb_const(b, 0.0f), x, y), y);
    assert_int_equal(tb_op1(b, TOP_NEG, tb_op1(b, TOP_NEG, x)), x);
    /* folding: sqrt(2) * sqrt(2) is the float product, not 2 */
    TNode r2 = tb_op1(b, TOP_SQRT, tb_const(b, 2.0f));
    float v;
    assert_true(tb_is_const(b, tb_op2(b, TOP_MUL, r2, r2), &v));
    assert_true(v == sqrtf(2.0f) * sqrtf(2.0f));
    /* dead code: an unused node does not reach the tape */
    tb_op1(b, TOP_COS, y);
    TNode out[2] = { a1, tb_const(b, 5.0f) };
    Tape *t = tape_compile(b, out, 2, arena);
    assert_int_equal(t->ncode, 4);       /* x, y, add, const */
    char *dis = tape_disassemble(t, arena);
    assert_non_null(strstr(dis, "add"));
    assert_non_null(strstr(dis, "const 5"));
    assert_non_null(strstr(dis, "out1 = r"));
    assert_null(strstr(dis, "cos"));
    TapeScratch *s = tape_scratch_new(t);
    float px[700], py[700], pz[700], o0[700], o1[700];
    for (int i = 0; i < 700; i++) {
        px[i] = (float)i;
        py[i] = 0.5f;
        pz[i] = 0;
    }
    float *outs[2] = { o0, o1 };
    tape_eval(t, s, px, py, pz, 700, outs);
    for (int i = 0; i < 700; i++) {
        assert_true(o0[i] == (float)i + 0.5f);
        assert_true(o1[i] == 5.0f);
    }
    float *only1[2] = { NULL, o1 };
    tape_eval(t, s, px, py, pz, 3, only1);
    tape_scratch_free(s);
    arena_free(arena);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ops_vs_libm),
        cmocka_unit_test(test_constant_operands),
        cmocka_unit_test(test_fused_pairs),
        cmocka_unit_test(test_double_eval),
        cmocka_unit_test(test_fold_equals_eval),
        cmocka_unit_test(test_interval_enclosure),
        cmocka_unit_test(test_interval_tight_cases),
        cmocka_unit_test(test_bounds_sphere),
        cmocka_unit_test(test_bounds_match_exhaustive_walk),
        cmocka_unit_test(test_gradient_dual),
        cmocka_unit_test(test_register_reuse),
        cmocka_unit_test(test_many_live_registers),
        cmocka_unit_test(test_register_limit),
        cmocka_unit_test(test_builder_sharing_and_dce),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
