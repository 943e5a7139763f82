/* test_prune.c: tape_prune against the full tape.  A pruned tape must give
 * the full tape's bits at every float point of its box: random tapes over
 * every op (min and max of them, so that pruning happens) at random points
 * of random boxes, boxes' corners and signed zeros included; NaN cases by
 * construction; and every example's distance tape over boxes inside its
 * bounds.  A bad enclosure rule makes a pruned min pick the wrong side at
 * some point, and these fail.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "prune.h"
#include "tape.h"
#include "test_fixtures.h"
#include "test_values.h"

static Interval random_box_side(void)
{
    float c = rng_uniform(-6.0f, 6.0f);
    float w = (rng_next() % 3 == 0) ? rng_uniform(0.0f, 0.01f) : rng_uniform(0.0f, 3.0f);
    if (rng_next() % 8 == 0)
        c = (float)((int)(rng_next() % 5) - 2);  /* on whole numbers, zero */
    Interval r = { c - w, c + w };
    if (rng_next() % 6 == 0)
        r.lo = r.hi = c;
    return r;
}

/* pts random points of the box (corners and zeros among them): every
 * output of p equals t's, bit for bit; returns false (and prints) if not. */
static TapeScratch *scr;

static bool agrees(const Tape *t, const Tape *p, const Interval box[3], int pts)
{
    TapeScratch *st = tape_scratch_new(t), *sp = tape_scratch_new(p);
    bool ok = true;
    for (int k = 0; k < pts && ok; k++) {
        float q[3];
        for (int j = 0; j < 3; j++)
            q[j] = k < 8 ? ((k >> j) & 1 ? box[j].hi : box[j].lo)
                         : sample_between(box[j], (k + j) % 12);
        float vt = tape_eval1(t, st, q[0], q[1], q[2]);
        float vp = tape_eval1(p, sp, q[0], q[1], q[2]);
        if (!same_bits(vt, vp)) {
            printf("box [%.9g,%.9g] [%.9g,%.9g] [%.9g,%.9g] at (%.9g, %.9g, %.9g): "
                   "full %.9g, pruned %.9g\n",
                   (double)box[0].lo, (double)box[0].hi, (double)box[1].lo, (double)box[1].hi,
                   (double)box[2].lo, (double)box[2].hi, (double)q[0], (double)q[1],
                   (double)q[2], (double)vt, (double)vp);
            ok = false;
        }
    }
    tape_scratch_free(st);
    tape_scratch_free(sp);
    return ok;
}

/* A random tape: every op once per round on earlier nodes, the result a
 * tree of min and max over them (and a select), so that the pruner has
 * choices to make over every kind of operand. */
static Tape *random_tape(Arena *arena, int rounds)
{
    TapeBuilder *b = tb_new(arena);
    TNode nodes[512];
    int n = 0;
    nodes[n++] = tb_input(b, 0);
    nodes[n++] = tb_input(b, 1);
    nodes[n++] = tb_input(b, 2);
    for (int i = 0; i < 4; i++)
        nodes[n++] = tb_const(b, rng_value());
    for (int r = 0; r < rounds; r++)
        for (int op = TOP_NEG; op < TOP_COUNT && n < 400; op++) {
            TNode a[3];
            for (int j = 0; j < 3; j++)
                a[j] = nodes[rng_next() % (unsigned)n];
            int ar = tape_op_arity((TapeOp)op);
            nodes[n++] = tb_op(b, (TapeOp)op, a[0], ar > 1 ? a[1] : -1, ar > 2 ? a[2] : -1);
        }
    TNode acc = nodes[n - 1];
    for (int i = 0; i < 24; i++) {
        TNode o = nodes[3 + rng_next() % (unsigned)(n - 3)];
        switch (rng_next() % 5) {
        case 0: case 1: acc = tb_op2(b, TOP_MIN, acc, o); break;
        case 2: case 3: acc = tb_op2(b, TOP_MAX, o, acc); break;
        default: acc = tb_op3(b, TOP_SELECT, nodes[3 + rng_next() % (unsigned)(n - 3)], acc, o); break;
        }
    }
    return tape_compile(b, &acc, 1, arena);
}

static void test_prune_random_tapes(void **state)
{
    (void)state;
    rng_state = 0x2545f4914f6cdd1dull;
    int shortened = 0, boxes = 0;
    for (int trial = 0; trial < 300; trial++) {
        Arena *arena = arena_new();
        Tape *t = random_tape(arena, 1 + trial % 3);
        for (int k = 0; k < 20; k++) {
            Interval box[3];
            for (int j = 0; j < 3; j++)
                box[j] = random_box_side();
            const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], arena);
            boxes++;
            shortened += p->ncode < t->ncode;
            if (!agrees(t, p, box, 60))
                fail_msg("trial %d: the pruned tape (%d of %d instructions) differs:\n%s", trial,
                         p->ncode, t->ncode, tape_disassemble(t, arena));
        }
        arena_free(arena);
    }
    /* the test means something only if the pruner pruned */
    if (shortened * 4 < boxes)
        fail_msg("only %d of %d boxes pruned anything", shortened, boxes);
}

/* The enclosures' NaN flags, case by case: min(a, b) is a wherever a or b
 * is NaN, so b may replace it only where neither can be. */
static void test_prune_nan_cases(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1);
    TNode s = tb_op1(b, TOP_SQRT, x);               /* NaN for x < 0 */
    TNode outs[4] = { tb_op2(b, TOP_MIN, y, s), tb_op2(b, TOP_MIN, s, y),
                      tb_op2(b, TOP_MAX, s, tb_op1(b, TOP_NEG, y)),
                      tb_op3(b, TOP_SELECT, tb_op2(b, TOP_SUB, x, x), y, s) };
    Interval box[3] = { { -1, 1 }, { 5, 6 }, { 0, 0 } };
    for (int k = 0; k < 4; k++) {
        Tape *t = tape_compile(b, &outs[k], 1, arena);
        const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], arena);
        assert_true(agrees(t, p, box, 200));
        if (k == 1)
            assert_true(p->ncode < t->ncode);        /* a = sqrt x wins, NaN or not */
    }
    /* the same boxes with x >= 0: no NaN, and b may win */
    box[0] = (Interval){ 0, 1 };
    Tape *t = tape_compile(b, &outs[0], 1, arena);
    const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], arena);
    assert_true(p->ncode < t->ncode);
    assert_true(agrees(t, p, box, 200));
    arena_free(arena);
}

/* A cluster of mins: over x in [0, 1.5], a = x + 1 is [1, 2.5], b = x +
 * 2.5 is [2.5, 4] and c = x is [0, 1.5].  min(min(a, b), c) has no pair
 * whose enclosures part (a and b touch, min(a, b) = [1, 2.5] meets c), yet
 * b lies above c's upper end: the cluster drops b and keeps a.  With a NaN
 * possible in a leaf the cluster is left whole.  The value and the
 * dual-number gradient are the full tape's at every point. */
static void test_prune_clusters(void **state)
{
    (void)state;
    Arena *arena = arena_new();
    TapeBuilder *b = tb_new(arena);
    TNode x = tb_input(b, 0), y = tb_input(b, 1);
    TNode la = tb_op2(b, TOP_ADD, x, tb_const(b, 1.0f));
    TNode lb = tb_op2(b, TOP_ADD, tb_op2(b, TOP_MUL, x, y), tb_const(b, 2.5f));
    TNode out = tb_op2(b, TOP_MIN, tb_op2(b, TOP_MIN, la, lb), x);
    /* max mirrors min: -min(-u) */
    TNode neg = tb_op1(b, TOP_NEG, tb_op2(b, TOP_MAX, tb_op2(b, TOP_MAX, tb_op1(b, TOP_NEG, la),
                                                                tb_op1(b, TOP_NEG, lb)),
                                           tb_op1(b, TOP_NEG, x)));
    Interval box[3] = { { 0, 1.5f }, { 1, 1 }, { 0, 0 } };
    TNode outs[2] = { out, neg };
    for (int k = 0; k < 2; k++) {
        Tape *t = tape_compile(b, &outs[k], 1, arena);
        const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], arena);
        /* b's multiply and add are gone (and for max, its negation) */
        assert_true(p->ncode <= t->ncode - 2);
        assert_true(agrees(t, p, box, 400));
        TapeScratch *st = tape_scratch_new(t), *sp = tape_scratch_new(p);
        for (int i = 0; i <= 64; i++) {
            float q = 1.5f * (float)i / 64, g[2][3];
            tape_eval_grad(t, st, &q, &box[1].lo, &box[2].lo, 1, NULL, &g[0][0], &g[0][1], &g[0][2]);
            tape_eval_grad(p, sp, &q, &box[1].lo, &box[2].lo, 1, NULL, &g[1][0], &g[1][1], &g[1][2]);
            for (int j = 0; j < 3; j++)
                assert_true(same_bits(g[0][j], g[1][j]));
        }
        tape_scratch_free(st);
        tape_scratch_free(sp);
    }
    /* a leaf that may be NaN keeps the cluster whole: in min(min(b, s), c)
     * with s = sqrt(y - 1) + 0.5 over y in [0, 2], min(b, NaN) is b, and
     * the result c; with b dropped it would be min(NaN, c), NaN */
    TNode s = tb_op2(b, TOP_ADD, tb_op1(b, TOP_SQRT, tb_op2(b, TOP_SUB, y, tb_const(b, 1.0f))),
                     tb_const(b, 0.5f));
    TNode withnan = tb_op2(b, TOP_MIN, tb_op2(b, TOP_MIN, lb, s), x);
    Interval nbox[3] = { { 0, 1.5f }, { 0, 2 }, { 0, 0 } };
    Tape *t = tape_compile(b, &withnan, 1, arena);
    const Tape *p = tape_prune(t, scr, nbox[0], nbox[1], nbox[2], arena);
    assert_int_equal(p->ncode, t->ncode);
    assert_true(agrees(t, p, nbox, 400));
    arena_free(arena);
}

/* prune_eval over a grid of 144 spheres, as the renderer uses it: batches
 * of points that move a little from batch to batch along their rays, each
 * with the cell prune_eval gave it last as its hint; some hints made wrong
 * on purpose (another cell, past the last, -1); and the same points moved
 * 4 along x or z with their hints, so that one face of the hint's box is
 * what tells (with the footprint given, cells stop by their size, and
 * points take the quick path through their hint's leaf).  Every value is
 * tape_eval's, bit for bit: a hint only says where to start looking. */
static void test_prune_eval_hints(void **state)
{
    (void)state;
    char src[16384];
    int at = snprintf(src, sizeof src, "scene ");
    for (int i = 0; i < 144; i++)
        at += snprintf(src + at, sizeof src - (size_t)at, "%ssphere(0.4).translate([%d, 0.4, %d])",
                       i ? " | " : "", i % 12 - 6, i / 12 - 6);
    snprintf(src + at, sizeof src - (size_t)at, ";");
    Built bt = build_ok(src);
    const Tape *t = bt.scene->dist;
    float lo[3], hi[3], eye[3] = { 0, 12, 16 };
    assert_true(scene_bounds(bt.scene, lo, hi));
    setenv("SDFC_PRUNE_ALL", "1", 1);             /* (a tape this short is not pruned otherwise) */
    PruneCache *pc = prune_cache_new(t, lo, hi, eye, 0.002f);
    unsetenv("SDFC_PRUNE_ALL");
    assert_true(prune_active(pc));
    enum { N = 256 };
    float o[3][N], d[3][N], x[N], y[N], z[N], got[N], want[N];
    int hint[N];
    rng_state = 0x9e3779b97f4a7c15ull;
    for (int i = 0; i < N; i++) {
        /* down through the spheres' slab from above it, any way round */
        float from[3] = { rng_uniform(-6, 6), 0.9f, rng_uniform(-6, 6) };
        float dir[3] = { rng_uniform(-1, 1), -1, rng_uniform(-1, 1) };
        float len = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (int a = 0; a < 3; a++) {
            o[a][i] = from[a];
            d[a][i] = dir[a] / len;
        }
        hint[i] = -1;
    }
    TapeScratch *ts = tape_scratch_new(t);
    for (int step = 0; step < 40; step++) {
        float tt = 0.03f * (float)step;
        for (int i = 0; i < N; i++) {
            float ti = tt + 0.005f * (float)(i % 7);
            x[i] = o[0][i] + ti * d[0][i];
            y[i] = o[1][i] + ti * d[1][i];
            z[i] = o[2][i] + ti * d[2][i];
            if (i % 5 == step % 5)
                hint[i] = (int)(rng_next() % 400) - 2;  /* wrong, or past the cells */
        }
        float *outs[1] = { want };
        tape_eval(t, ts, x, y, z, N, outs);
        prune_eval(pc, ts, x, y, z, N, got, hint);
        for (int i = 0; i < N; i++)
            if (!same_bits(got[i], want[i]))
                fail_msg("step %d, point %d (%g, %g, %g): pruned %.9g, full %.9g", step, i,
                         (double)x[i], (double)y[i], (double)z[i], (double)got[i], (double)want[i]);
        /* the same points moved 4 along x or z, either way, each with the
         * hint of where it was: only that face of the hint's box tells */
        int moved[N];
        memcpy(moved, hint, sizeof moved);
        for (int i = 0; i < N; i++) {
            float by = (i + step) % 4 < 2 ? 4.0f : -4.0f;
            (i + step) % 2 ? (x[i] += by) : (z[i] += by);
        }
        tape_eval(t, ts, x, y, z, N, outs);
        prune_eval(pc, ts, x, y, z, N, got, moved);
        for (int i = 0; i < N; i++)
            if (!same_bits(got[i], want[i]))
                fail_msg("step %d, point %d moved to (%g, %g, %g): pruned %.9g, full %.9g", step,
                         i, (double)x[i], (double)y[i], (double)z[i], (double)got[i],
                         (double)want[i]);
    }
    PruneStats st = { 0 };
    prune_stats_add(pc, &st);
    assert_true(st.tapes > 40);                   /* it built cells (85 when written) */
    assert_true(st.instrs < st.points * (uint64_t)t->ncode);   /* and ran shorter tapes */
    tape_scratch_free(ts);
    prune_cache_free(pc);
    done(&bt);
}

/* Far apart spheres: over a box around one, the other is gone. */
static void test_prune_spheres(void **state)
{
    (void)state;
    Built bt = build_ok("scene sphere(1.0).translate([-3, 0, 0]) | sphere(1.0).translate([3, 0, 0])"
                        " | sphere(0.5).translate([0, 4, 0]);");
    const Tape *t = bt.scene->dist;
    Interval box[3] = { { -4, -2 }, { -1, 1 }, { -1, 1 } };
    const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], bt.arena);
    assert_true(p->ncode * 2 < t->ncode);
    assert_true(agrees(t, p, box, 2000));
    /* a box between them keeps them all */
    Interval mid[3] = { { -3, 3 }, { -1, 4 }, { -1, 1 } };
    assert_int_equal(tape_prune(t, scr, mid[0], mid[1], mid[2], bt.arena)->ncode, t->ncode);
    done(&bt);
}

/* Every example's distance tape over random boxes within its bounds (a
 * camera-sized box when unbounded), at sizes from a tile's to the whole. */
static void test_prune_examples(void **state)
{
    (void)state;
    const char *root = getenv("SDFC_ROOT");
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/examples", root && *root ? root : ".");
    DIR *d = opendir(dir);
    if (!d)
        fail_msg("no examples folder at %s", dir);
    int scenes = 0, shortened = 0;
    struct dirent *e;
    rng_state = 0x853c49e6748fea9bull;
    while ((e = readdir(d))) {
        size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 4, ".sdf") != 0)
            continue;
        char path[8192];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        char *src = read_text(path);
        assert_non_null(src);
        Built bt = build_ok(src);
        free(src);
        const Tape *t = bt.scene->dist;
        float lo[3] = { -8, -8, -8 }, hi[3] = { 8, 8, 8 };
        scene_bounds(bt.scene, lo, hi);
        for (int k = 0; k < 60; k++) {
            Interval box[3];
            float frac = k % 3 == 0 ? 0.02f : k % 3 == 1 ? 0.2f : 1.0f;
            for (int j = 0; j < 3; j++) {
                float l = fmaxf(lo[j], -20.0f), h = fminf(hi[j], 20.0f);
                float w = (h - l) * frac, a = rng_uniform(l, h - w);
                box[j] = (Interval){ a, a + w };
            }
            const Tape *p = tape_prune(t, scr, box[0], box[1], box[2], bt.arena);
            shortened += p->ncode < t->ncode;
            if (!agrees(t, p, box, 200))
                fail_msg("%s: the pruned tape differs", e->d_name);
        }
        scenes++;
        done(&bt);
    }
    closedir(d);
    assert_true(scenes >= 10);
    assert_true(shortened > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prune_random_tapes),
        cmocka_unit_test(test_prune_nan_cases),
        cmocka_unit_test(test_prune_clusters),
        cmocka_unit_test(test_prune_eval_hints),
        cmocka_unit_test(test_prune_spheres),
        cmocka_unit_test(test_prune_examples),
    };
    Arena *a = arena_new();
    TapeBuilder *b = tb_new(a);
    TNode x = tb_input(b, 0);
    scr = tape_scratch_new(tape_compile(b, &x, 1, a));
    int r = cmocka_run_group_tests(tests, NULL, NULL);
    tape_scratch_free(scr);
    arena_free(a);
    return r;
}
