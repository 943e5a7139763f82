/* test_scene.c: the compile-time evaluator and its lowering to tapes.
 *
 * Each test builds a scene from source text (with the real prelude) and
 * checks the distance tape, the material tape, the shape tree and the
 * bounds against values worked out by hand. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "render.h"
#include "scene.h"
#include "test_fixtures.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The scene's distance at a point. */
static float at(Scene *s, float x, float y, float z)
{
    return dist_at(s->dist, x, y, z);
}

static void test_sphere_distance(void **state)
{
    (void)state;
    Built b = build("scene sphere(1.5);");
    assert_non_null(b.scene);
    assert_float_equal(at(b.scene, 3, 0, 0), 1.5f, 1e-6);
    assert_float_equal(at(b.scene, 0, 0, 0), -1.5f, 1e-6);
    assert_float_equal(at(b.scene, 1, 2, 2), 1.5f, 1e-6);
    assert_int_equal(b.scene->root->field, FIELD_EXACT);
    assert_float_equal(b.scene->lipschitz, 1.0f, 0);
    done(&b);
}

static void test_constants_fold(void **state)
{
    (void)state;
    /* everything but the point folds: the tape is small */
    Built b = build("let r = 0.25 * 4.0 + sin(0.0);\n"
                    "fn radius(k: float) -> float { var a = 0.0; for i in 0..4 { a = a + k; } return a; }\n"
                    "scene sphere(r * radius(0.5));");
    assert_non_null(b.scene);
    assert_float_equal(at(b.scene, 5, 0, 0), 3.0f, 1e-6);
    assert_true(b.scene->dist->ncode < 12);
    done(&b);
}

static void test_point_dependent_if_and_break(void **state)
{
    (void)state;
    /* f = the number of i in 0..8 with i < 3 + x, stopped by break */
    Built b = build("fn count(p: vec3) -> float {\n"
                    "    var n = 0.0;\n"
                    "    for i in 0..8 {\n"
                    "        if float(i) >= 3.0 + p.x { break; }\n"
                    "        n = n + 1.0;\n"
                    "    }\n"
                    "    return n;\n"
                    "}\n"
                    "scene sdf(p) { if p.y > 0.0 { return count(p); } else { return -count(p); } };");
    assert_non_null(b.scene);
    assert_float_equal(at(b.scene, 0, 1, 0), 3.0f, 0);
    assert_float_equal(at(b.scene, 2, 1, 0), 5.0f, 0);
    assert_float_equal(at(b.scene, 1.5f, -1, 0), -5.0f, 0);
    assert_float_equal(at(b.scene, 100, 1, 0), 8.0f, 0);
    done(&b);
}

static void test_union_and_bounds(void **state)
{
    (void)state;
    Built b = build("scene sphere(1).translate([2, 0, 0]) | sphere(0.5).translate([-2, 0, 0]);");
    assert_non_null(b.scene);
    assert_float_equal(at(b.scene, 0, 0, 0), 1.0f, 1e-6);
    assert_float_equal(at(b.scene, -2, 0, 0), -0.5f, 1e-6);
    /* bounds enclose both spheres, and not much more */
    scene_compute_bounds(b.scene);
    assert_true(b.scene->bounds_lo[0] <= -2.5f && b.scene->bounds_lo[0] > -3.5f);
    assert_true(b.scene->bounds_hi[0] >= 3.0f && b.scene->bounds_hi[0] < 4.0f);
    assert_true(b.scene->bounds_hi[1] >= 1.0f && b.scene->bounds_hi[1] < 2.0f);
    assert_true(b.scene->bounded);
    done(&b);
}

static void test_lipschitz_annotations(void **state)
{
    (void)state;
    Built b = build("let w = sdf(p) { return p.y - 0.5 * sin(3.0 * p.x); }.lipschitz(2.5);\n"
                    "scene w | sphere(1);");
    assert_non_null(b.scene);
    assert_float_equal(b.scene->lipschitz, 2.5f, 0);
    assert_int_equal(b.scene->root->field, FIELD_LIPSCHITZ);
    done(&b);
}

static void test_material_follows_min(void **state)
{
    (void)state;
    Built b = build("scene sphere(1).translate([2, 0, 0]).color([1, 0, 0]) | "
                    "sphere(1).translate([-2, 0, 0]).color([0, 0, 1]);");
    assert_non_null(b.scene);
    assert_true(b.scene->has_material);
    TapeScratch *scr = tape_scratch_new(b.scene->mat);
    float x[2] = {2, -2}, y[2] = {0, 0}, z[2] = {0, 0};
    float o[1 + MAT_CHANNELS][2];
    float *outs[1 + MAT_CHANNELS];
    for (int i = 0; i < 1 + MAT_CHANNELS; i++)
        outs[i] = o[i];
    tape_eval(b.scene->mat, scr, x, y, z, 2, outs);
    tape_scratch_free(scr);
    assert_float_equal(o[1 + MAT_R][0], 1, 0);
    assert_float_equal(o[1 + MAT_B][0], 0, 0);
    assert_float_equal(o[1 + MAT_R][1], 0, 0);
    assert_float_equal(o[1 + MAT_B][1], 1, 0);
    done(&b);
}

static void test_blocks(void **state)
{
    (void)state;
    Built b = build("camera { from: [1, 2, 3]; at: [0, 1, 0]; fov: 60; }\n"
                    "light { dir: [0, -1, 0]; shadow: soft(8); }\n"
                    "light { pos: [0, 5, 0]; color: [1, 0.5, 0.25]; intensity: 2; }\n"
                    "render { size: [320, 200]; ao: 4; fog: 0.1; background: [0, 0, 0]; }\n"
                    "scene sphere(1);");
    assert_non_null(b.scene);
    assert_float_equal(b.scene->camera.fov, 60, 0);
    assert_float_equal(b.scene->camera.from[2], 3, 0);
    assert_int_equal(b.scene->nlights, 2);
    assert_int_equal(b.scene->lights[0].shadow, SHADOW_SOFT);
    assert_float_equal(b.scene->lights[0].shadow_k, 8, 0);
    assert_float_equal(b.scene->lights[0].dir[1], -1, 0);
    assert_int_equal(b.scene->lights[1].kind, LIGHT_POINT);
    assert_int_equal(b.scene->render.width, 320);
    assert_int_equal(b.scene->render.height, 200);
    assert_int_equal(b.scene->render.ao, 4);
    done(&b);
}

static void test_out_of_range(void **state)
{
    (void)state;
    Built b = build("render { size: [0, 10]; }\nscene sphere(1);");
    assert_null(b.scene);
    assert_non_null(strstr(first_error(&b), "size"));
    done(&b);
    Built c = build("fn ball(r: float) -> shape { require(r >= 0.0, \"radius must not be negative\");"
                    " return sphere(r); }\nscene ball(-1);");
    assert_null(c.scene);
    assert_string_equal(first_error(&c), "radius must not be negative");
    /* reported at the user's call, line 2 */
    assert_int_equal(diag_get(c.diag, 0)->loc.line, 2);
    done(&c);
}

static void test_repl_eval(void **state)
{
    (void)state;
    Built b = build("let s = sphere(1);\nscene s;");
    assert_non_null(b.scene);
    Arena *a = b.arena;
    ReplInput in = {0};
    bool incomplete = false;
    assert_true(parse_repl_input(a, b.diag, "<repl>", "s([3, 0, 0])", &in, &incomplete));
    assert_non_null(in.expr);
    assert_true(sema_check_expr(b.scene->prog, b.diag, in.expr));
    Value v;
    assert_true(scene_eval_expr(b.scene, b.diag, in.expr, &v));
    float c[TYPE_MAX_WIDTH];
    assert_true(value_const(b.scene, &v, c));
    assert_float_equal(c[0], 2.0f, 1e-6);
    done(&b);
}

/* docs/language.md, "Matrices": column-major products, as GLSL has them. */
static void test_matrices(void **state)
{
    (void)state;
    static const struct { const char *expr; int n; float want[9]; } cases[] = {
        /* columns (1, 2) and (3, 4): m v = 5 (1, 2) + 6 (3, 4) */
        {"mat2(1, 2, 3, 4) * [5, 6]", 2, {23, 34}},
        /* v m = (v . column 0, v . column 1) */
        {"[5, 6] * mat2(1, 2, 3, 4)", 2, {17, 39}},
        {"mat2([1, 2], [3, 4]) * mat2(0, 1, 1, 0)", 4, {3, 4, 1, 2}},
        {"transpose(mat2(1, 2, 3, 4))", 4, {1, 3, 2, 4}},
        {"mat3(2) * [1, 2, 3]", 3, {2, 4, 6}},
        {"mat3([0, 1, 0], [-1, 0, 0], [0, 0, 1]) * [1, 0, 0]", 3, {0, 1, 0}},
        {"mat3(1, 2, 3, 4, 5, 6, 7, 8, 9)[1]", 3, {4, 5, 6}},
        {"(mat2(1, 2, 3, 4) + 1.0) * 2.0", 4, {4, 6, 8, 10}},
        {"-mat2(1, 0, 0, 1)", 4, {-1, 0, 0, -1}},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        Built b = build_ok("scene sphere(1);\n");
        Arena *a = b.arena;
        ReplInput in = {0};
        bool incomplete = false;
        assert_true(parse_repl_input(a, b.diag, "<repl>", cases[i].expr, &in, &incomplete));
        assert_non_null(in.expr);
        assert_true(sema_check_expr(b.scene->prog, b.diag, in.expr));
        Value v;
        assert_true(scene_eval_expr(b.scene, b.diag, in.expr, &v));
        assert_int_equal(type_width(v.type), cases[i].n);
        float c[TYPE_MAX_WIDTH];
        assert_true(value_const(b.scene, &v, c));
        for (int k = 0; k < cases[i].n; k++)
            assert_float_equal(c[k], cases[i].want[k], 1e-6);
        done(&b);
    }
}

static void test_int_division_truncates(void **state)
{
    (void)state;
    /* as GLSL: 7 / 2 == 3 and -7 / 2 == -3, even when not folded */
    Built b = build("fn f(p: vec3) -> float { let n = int(p.x); return float(n / 2); }\n"
                    "scene sdf(p) { return f(p); };");
    assert_non_null(b.scene);
    assert_float_equal(at(b.scene, 7, 0, 0), 3, 0);
    assert_float_equal(at(b.scene, -7, 0, 0), -3, 0);
    done(&b);
}

static void test_nearest_name_counts_a_swap_once(void **state)
{
    (void)state;
    const char *names[] = {"fov", "from", "at", "up"};
    assert_string_equal(diag_nearest("fvo", names, 4), "fov");
    assert_null(diag_nearest("zzz", names, 4));
}

static void test_camera_inside(void **state)
{
    (void)state;
    /* only a camera inside a solid flips back-facing normals */
    Built in = build("camera { from: [0, 0, 0]; at: [0, 0, -1]; }\nscene sphere(5);");
    Built out = build("camera { from: [0, 0, 9]; at: [0, 0, 0]; }\nscene sphere(5);");
    assert_non_null(in.scene);
    assert_non_null(out.scene);
    assert_true(camera_inside(in.scene));
    assert_false(camera_inside(out.scene));
    done(&in);
    done(&out);
}

/* A unit sphere far from the origin, on each axis and side: the bounds
 * hold it, tightly (floats at 1e6 are 1/16 apart). */
/* docs/rendering.md, "Local bounds": a union whose part has L > 1 gets a
 * step field that keeps the other parts at their own L = 1 and steps the
 * twist by its own L inside its box, by the box distance outside. */
static float step_at(Scene *s, float x, float y, float z)
{
    return dist_at(s->step, x, y, z);
}

static void test_local_step_field(void **state)
{
    (void)state;
    /* displace: L = 1 + 0.5 sqrt(3), box [-0.52, 0.52]^3 by intervals */
    Built b = build("let t = displace(sphere(0.5), 0.1, 5);\n"
                    "scene t | plane([0, 1, 0], 2);");
    assert_non_null(b.scene);
    Scene *s = b.scene;
    float L = s->lipschitz;
    assert_true(L > 1.8f && L < 1.9f);
    assert_non_null(s->step);
    /* far from it, on the plane's side: the plane's exact distance, not / L */
    assert_float_equal(step_at(s, 20, -1.5f, 3), 0.5f, 1e-6f);
    assert_float_equal(at(s, 20, -1.5f, 3), 0.5f, 1e-6f);
    /* beside it, outside its box by more than the margin: the distance to
     * the box (1.48), below the field's 1.5 and far above 1.5 / L */
    float d = step_at(s, 2, 0, 0);
    assert_true(d > 1.47f && d < 1.49f);
    /* inside its box: its field over its own bound (with the margin's 5%) */
    float f = at(s, 0.55f, 0.1f, 0), g = step_at(s, 0.55f, 0.1f, 0);
    assert_true(f > 0 && g > 0);
    assert_float_equal(g, f / (L * 1.05f), 1e-6f);
    /* same sign and zero set: inside, negative */
    assert_true(step_at(s, 0, 0, 0) < 0 && at(s, 0, 0, 0) < 0);
    done(&b);

    /* a twist: the bounds search proves its box (over slabs a leaf thick
     * in y, where its angle hardly varies), so inside it the twist is
     * stepped by f / L with the margin's 5%, the plane still at L = 1 */
    Built w = build("let t = twist(box([0.3, 1, 0.3]), 3);\n"
                    "scene t | plane([0, 1, 0], 2);");
    assert_non_null(w.scene);
    assert_non_null(w.scene->step);
    assert_float_equal(step_at(w.scene, 20, -1.5f, 3), 0.5f, 1e-6f);
    float ft = at(w.scene, 0.4f, 0.2f, 0.1f);
    assert_float_equal(step_at(w.scene, 0.4f, 0.2f, 0.1f), ft / (w.scene->lipschitz * 1.05f), 1e-6f);
    done(&w);

    /* a twisted column has no box: its f / L where it is */
    Built c = build("let t = twist(infinite_cylinder(0.2).translate([0.5, 0, 0]), 3);\n"
                    "scene t | plane([0, 1, 0], 2);");
    assert_non_null(c.scene);
    assert_non_null(c.scene->step);
    assert_float_equal(step_at(c.scene, 20, -1.5f, 3), 0.5f, 1e-6f);
    float fc = at(c.scene, 0.4f, 0.2f, 0.1f);
    assert_float_equal(step_at(c.scene, 0.4f, 0.2f, 0.1f), fc / c.scene->lipschitz, 1e-6f);
    done(&c);

    /* nothing with L > 1, or a root that is no union: no step field */
    Built e = build("scene sphere(1) | plane([0, 1, 0], 2);");
    assert_non_null(e.scene);
    assert_null(e.scene->step);
    done(&e);
    Built t = build("scene twist(box([0.3, 1, 0.3]), 3);");
    assert_non_null(t.scene);
    assert_null(t.scene->step);
    done(&t);
}

static void test_far_bounds(void **state)
{
    (void)state;
    static const float offsets[] = {2000, 1e5f, 1e6f};
    for (int k = 0; k < 3; k++)
        for (int axis = 0; axis < 3; axis++)
            for (int sign = -1; sign <= 1; sign += 2) {
                float c[3] = {0, 0, 0};
                c[axis] = sign * offsets[k];
                char src[200];
                snprintf(src, sizeof src, "scene sphere(1).translate([%.9g, %.9g, %.9g]);",
                         (double)c[0], (double)c[1], (double)c[2]);
                Built b = build(src);
                assert_non_null(b.scene);
                scene_compute_bounds(b.scene);
                const float *lo = b.scene->bounds_lo, *hi = b.scene->bounds_hi;
                if (!b.scene->bounded)
                    fail_msg("%s: not bounded", src);
                for (int i = 0; i < 3; i++)
                    if (!(lo[i] <= c[i] - 1 && hi[i] >= c[i] + 1 && lo[i] > c[i] - 1.2f &&
                          hi[i] < c[i] + 1.2f))
                        fail_msg("%s: axis %d bounds [%.9g, %.9g]", src, i, (double)lo[i],
                                 (double)hi[i]);
                done(&b);
            }
}

/* The bounds never clip a shape away: a far one beside a near one is in
 * them; nothing found (an empty field, a sphere beyond ±1e7) or a far plane
 * is unbounded, not a small box. */
static void test_bounds_never_clip(void **state)
{
    (void)state;
    Built two = build("scene sphere(1) | sphere(1).translate([5000, 0, 0]);");
    assert_non_null(two.scene);
    scene_compute_bounds(two.scene);
    assert_true(two.scene->bounded);
    assert_true(two.scene->bounds_lo[0] <= -1 && two.scene->bounds_hi[0] >= 5001);
    assert_true(two.scene->bounds_lo[1] <= -1 && two.scene->bounds_hi[1] >= 1);
    done(&two);
    static const char *const unbounded[] = {
        "scene sdf(p) { return 1.0; };",
        "scene sphere(1).translate([3e7, 0, 0]);",
        "scene sphere(1) | plane([0, 1, 0], 5000);",
        "scene plane([0, 1, 0], 0);",
    };
    for (size_t i = 0; i < sizeof unbounded / sizeof unbounded[0]; i++) {
        Built b = build(unbounded[i]);
        assert_non_null(b.scene);
        scene_compute_bounds(b.scene);
        if (b.scene->bounded)
            fail_msg("%s: bounded [%g %g %g]..[%g %g %g]", unbounded[i],
                     (double)b.scene->bounds_lo[0], (double)b.scene->bounds_lo[1],
                     (double)b.scene->bounds_lo[2], (double)b.scene->bounds_hi[0],
                     (double)b.scene->bounds_hi[1], (double)b.scene->bounds_hi[2]);
        done(&b);
    }
    /* bounds_lo/bounds_hi in the language find a far shape too, so twist
     * about the y axis states the bound of a shape 1e5 away from it */
    Built h = build("let s = sphere(1).translate([0, 1e5, 0]);\n"
                    "let l = bounds_lo(s);\nlet u = bounds_hi(s);\n"
                    "scene sdf(p) { return l.y + u.y + 0.0 * p.x; };");
    assert_non_null(h.scene);
    float sum = at(h.scene, 0, 0, 0);
    assert_true(sum > 2e5f - 0.2f && sum < 2e5f + 0.2f);
    done(&h);
    Built tw = build("scene twist(sphere(1).translate([1e5, 0, 0]), 1.0);");
    assert_non_null(tw.scene);
    assert_true(tw.scene->lipschitz >= 1e5f);
    done(&tw);
}

/* The bounds hold the set {d <= 0}: points sampled where each scene's
 * shapes are (boxes worked out by hand, the extreme points of spheres
 * among them) that the distance tape puts inside are inside the bounds,
 * and the bounds are not far looser than the shapes.  The scenes are the
 * search's cases (src/scene.c, field_bounds_in): many parts, each found
 * from ±1e3 (a sphere on the octree's first cuts among them) or from ±1e4;
 * a twist, bounded only by intervals over thin slabs; a rotated box. */
typedef struct SampleBox {
    float lo[3], hi[3];
} SampleBox;

static unsigned rng_next(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* Checks src's bounds against n boxes of samples; the hull of the boxes
 * padded by `slack` must hold the bounds. */
static void check_bounds_hold(const char *src, const SampleBox *boxes, int n, float slack)
{
    Built b = build(src);
    assert_non_null(b.scene);
    scene_compute_bounds(b.scene);
    if (!b.scene->bounded)
        fail_msg("%.60s: not bounded", src);
    const float *lo = b.scene->bounds_lo, *hi = b.scene->bounds_hi;
    float hlo[3] = {INFINITY, INFINITY, INFINITY}, hhi[3] = {-INFINITY, -INFINITY, -INFINITY};
    TapeScratch *scr = tape_scratch_new(b.scene->dist);
    unsigned seed = 12345;
    long inside = 0;
    for (int k = 0; k < n; k++) {
        const SampleBox *x = &boxes[k];
        for (int i = 0; i < 3; i++) {
            hlo[i] = fminf(hlo[i], x->lo[i]);
            hhi[i] = fmaxf(hhi[i], x->hi[i]);
        }
        for (int j = 0; j < 400; j++) {
            float p[3];
            for (int i = 0; i < 3; i++) {
                /* the box's corners and face centres first, then at random */
                float u = j < 27 ? (float)((j / (i == 0 ? 1 : i == 1 ? 3 : 9)) % 3) * 0.5f
                                 : (float)rng_next(&seed) / 16777216.0f;
                p[i] = x->lo[i] + (x->hi[i] - x->lo[i]) * u;
            }
            if (!(tape_eval1(b.scene->dist, scr, p[0], p[1], p[2]) <= 0))
                continue;
            inside++;
            for (int i = 0; i < 3; i++)
                if (!(lo[i] <= p[i] && p[i] <= hi[i]))
                    fail_msg("%.60s: (%.9g, %.9g, %.9g) has d <= 0 outside the bounds, axis %d [%.9g, %.9g]",
                             src, (double)p[0], (double)p[1], (double)p[2], i, (double)lo[i], (double)hi[i]);
        }
    }
    tape_scratch_free(scr);
    if (inside < 20 * n)
        fail_msg("%.60s: only %ld samples inside: the test proves little", src, inside);
    for (int i = 0; i < 3; i++)
        if (!(lo[i] >= hlo[i] - slack && hi[i] <= hhi[i] + slack))
            fail_msg("%.60s: axis %d bounds [%.9g, %.9g], the shapes [%.9g, %.9g]", src, i,
                     (double)lo[i], (double)hi[i], (double)hlo[i], (double)hhi[i]);
    done(&b);
}

static void test_bounds_hold_the_set(void **state)
{
    (void)state;
    enum { N = 200 };
    static char src[N * 64 + 64];
    static SampleBox boxes[N];
    /* spheres of 0.4 at x = 0, 7, ..., 1393: from ±1e3 and, past 1000.4,
     * from ±1e4; the one at the origin straddles the octree's first cuts.
     * Samples: each sphere's cube, whose face centres are its extremes. */
    int len = snprintf(src, sizeof src, "scene union(");
    for (int k = 0; k < N; k++) {
        float c[3] = {7.0f * (float)k, k % 3 == 0 ? 0.0f : 0.4f, k % 2 ? -0.25f : 0.0f};
        len += snprintf(src + len, sizeof src - (size_t)len, "%ssphere(0.4).translate([%g, %g, %g])",
                        k ? ", " : "", (double)c[0], (double)c[1], (double)c[2]);
        for (int i = 0; i < 3; i++)
            boxes[k].lo[i] = c[i] - 0.4f, boxes[k].hi[i] = c[i] + 0.4f;
    }
    snprintf(src + len, sizeof src - (size_t)len, ");");
    check_bounds_hold(src, boxes, N, 0.5f);

    /* a twisted bar: within the radius of its section, sqrt(0.5) */
    SampleBox bar = {{-0.71f, -1.2f, -0.71f}, {0.71f, 1.2f, 0.71f}};
    check_bounds_hold("scene twist(box([0.5, 1.2, 0.5]), 2.0);", &bar, 1, 0.2f);
    SampleBox moved = {{-0.71f, 0.0f, -0.71f}, {0.71f, 2.4f, 0.71f}};
    check_bounds_hold("scene twist(box([0.5, 1.2, 0.5]), 2.0).translate([0, 1.2, 0]);", &moved, 1, 0.2f);

    /* a box turned 30 degrees about z and one about y, apart */
    SampleBox turned[2] = {{{-0.84f, -0.84f, -0.3f}, {0.84f, 0.84f, 0.3f}},
                           {{2.42f, -0.3f, -0.42f}, {3.58f, 0.3f, 0.42f}}};
    check_bounds_hold("scene box([0.6, 0.4, 0.3]).rotate_z(30) | "
                      "box([0.5, 0.3, 0.2]).rotate_y(20).translate([3, 0, 0]);",
                      turned, 2, 0.3f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_distance),
        cmocka_unit_test(test_constants_fold),
        cmocka_unit_test(test_point_dependent_if_and_break),
        cmocka_unit_test(test_union_and_bounds),
        cmocka_unit_test(test_lipschitz_annotations),
        cmocka_unit_test(test_material_follows_min),
        cmocka_unit_test(test_blocks),
        cmocka_unit_test(test_out_of_range),
        cmocka_unit_test(test_repl_eval),
        cmocka_unit_test(test_int_division_truncates),
        cmocka_unit_test(test_matrices),
        cmocka_unit_test(test_nearest_name_counts_a_swap_once),
        cmocka_unit_test(test_camera_inside),
        cmocka_unit_test(test_local_step_field),
        cmocka_unit_test(test_far_bounds),
        cmocka_unit_test(test_bounds_never_clip),
        cmocka_unit_test(test_bounds_hold_the_set),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
