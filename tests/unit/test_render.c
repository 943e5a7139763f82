/* test_render.c: camera, marcher, shading pipeline and threads, on scenes
 * built by hand (tapes from the TapeBuilder, a Scene struct filled here),
 * checked against closed forms.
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

#include "render.h"
#include "test_fixtures.h"

/* length(p - c) - r */
static TNode sphere_node(TapeBuilder *b, const float c[3], float r)
{
    TNode sum = -1;
    for (int a = 0; a < 3; a++) {
        TNode q = tb_op2(b, TOP_SUB, tb_input(b, a), tb_const(b, c[a]));
        TNode sq = tb_op2(b, TOP_MUL, q, q);
        sum = sum < 0 ? sq : tb_op2(b, TOP_ADD, sum, sq);
    }
    return tb_op2(b, TOP_SUB, tb_op1(b, TOP_SQRT, sum), tb_const(b, r));
}

typedef struct TestScene {
    Arena *arena;
    Scene s;
    Light lights[2];
} TestScene;

static void defaults(RenderSettings *r, int w, int h)
{
    memset(r, 0, sizeof *r);
    r->width = w;
    r->height = h;
    r->aa = 1;
    r->ao_radius = 0.5f;
    r->background[0] = 0.7f, r->background[1] = 0.8f, r->background[2] = 1.0f;
    memcpy(r->fog_color, r->background, sizeof r->fog_color);
    r->ambient[0] = 0.08f, r->ambient[1] = 0.09f, r->ambient[2] = 0.11f;
    r->bounces = 1;
    r->eps = 0.5f;
    r->eps_floor = 1e-5f;
    r->max_steps = 256;
    r->relax = 1;
    r->max_dist = 100;
    r->normals = NORMALS_CENTRAL;
}

/* A unit sphere at the origin (optionally on a floor plane y = -1), camera
 * at (0, 0, 5) looking at the origin, one directional light. */
static TestScene *scene_new(bool with_floor, bool bounded)
{
    TestScene *ts = calloc(1, sizeof *ts);
    ts->arena = arena_new();
    Scene *s = &ts->s;
    s->arena = ts->arena;
    s->tb = tb_new(ts->arena);
    const float c0[3] = { 0, 0, 0 };
    TNode d = sphere_node(s->tb, c0, 1.0f);
    if (with_floor)
        d = tb_op2(s->tb, TOP_MIN, d, tb_op2(s->tb, TOP_ADD, tb_input(s->tb, 1), tb_const(s->tb, 1)));
    s->dist = tape_compile(s->tb, &d, 1, ts->arena);
    s->lipschitz = 1;
    s->camera.from[2] = 5;
    s->camera.up[1] = 1;
    s->camera.fov = 45;
    ts->lights[0].kind = LIGHT_DIRECTIONAL;
    ts->lights[0].dir[0] = -1 / sqrtf(6), ts->lights[0].dir[1] = -2 / sqrtf(6),
    ts->lights[0].dir[2] = -1 / sqrtf(6);
    ts->lights[0].color[0] = ts->lights[0].color[1] = ts->lights[0].color[2] = 1;
    ts->lights[0].intensity = 1;
    s->lights = ts->lights;
    s->nlights = 1;
    defaults(&s->render, 33, 25);
    s->bounds_ready = true;     /* the bounds cache (scene_bounds): set here, unbounded or not */
    if (bounded) {
        float lo[3] = { -1e3f, -1e3f, -1e3f }, hi[3] = { 1e3f, 1e3f, 1e3f };
        s->bounded = tape_bounds(s->dist, lo, hi, 10, s->bounds_lo, s->bounds_hi);
        for (int i = 0; i < 3; i++)
            if (s->bounds_lo[i] <= -1e3f || s->bounds_hi[i] >= 1e3f)
                s->bounded = false;
    }
    return ts;
}

static void scene_free(TestScene *ts)
{
    arena_free(ts->arena);
    free(ts);
}

static float *render(TestScene *ts, int threads, RenderStats *st)
{
    const RenderSettings *r = &ts->s.render;
    float *rgb = malloc(sizeof(float) * 3 * (size_t)r->width * (size_t)r->height);
    render_image(&ts->s, r, threads, rgb, st, NULL, NULL);
    return rgb;
}

static void test_camera_closed_form(void **state)
{
    (void)state;
    Camera cam = { { 1, 2, 3 }, { -1, 0, 0 }, { 0, 1, 0 }, 60 };
    int W = 40, H = 30;
    double fw[3] = { -2, -2, -3 }, l = sqrt(17.0);
    for (int a = 0; a < 3; a++)
        fw[a] /= l;
    double rt[3] = { fw[1] * 0 - fw[2] * 1, fw[2] * 0 - fw[0] * 0, fw[0] * 1 - fw[1] * 0 };
    double rl = sqrt(rt[0] * rt[0] + rt[1] * rt[1] + rt[2] * rt[2]);
    for (int a = 0; a < 3; a++)
        rt[a] /= rl;
    double up[3] = { rt[1] * fw[2] - rt[2] * fw[1], rt[2] * fw[0] - rt[0] * fw[2],
                     rt[0] * fw[1] - rt[1] * fw[0] };
    int i = 7, j = 21;
    double tf = tan(30.0 * M_PI / 180.0);
    double x = (2 * (i + 0.5) / W - 1) * ((double)W / H) * tf, y = (1 - 2 * (j + 0.5) / H) * tf;
    double d[3], dl = 0;
    for (int a = 0; a < 3; a++) {
        d[a] = fw[a] + x * rt[a] + y * up[a];
        dl += d[a] * d[a];
    }
    float o[3], dir[3];
    camera_ray(&cam, W, H, (float)i + 0.5f, (float)j + 0.5f, o, dir);
    for (int a = 0; a < 3; a++) {
        assert_true(o[a] == cam.from[a]);
        assert_near(dir[a], d[a] / sqrt(dl), 1e-6);
    }
    /* pixel (0, 0) is the top left: up and to the left of the view */
    camera_ray(&cam, W, H, 0.5f, 0.5f, o, dir);
    assert_true(dir[0] * rt[0] + dir[1] * rt[1] + dir[2] * rt[2] < 0);
    assert_true(dir[0] * up[0] + dir[1] * up[1] + dir[2] * up[2] > 0);
    /* degenerate cameras still give unit, finite directions */
    Camera same = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 1, 0 }, 45 };
    Camera vertical = { { 0, 5, 0 }, { 0, 0, 0 }, { 0, 1, 0 }, 45 };
    camera_ray(&same, W, H, 3, 4, o, dir);
    assert_true(fabsf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] - 1) < 1e-5f);
    camera_ray(&vertical, W, H, 3, 4, o, dir);
    assert_true(fabsf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] - 1) < 1e-5f);
}

static void test_centre_ray_hits_closed_form(void **state)
{
    (void)state;
    TestScene *ts = scene_new(false, false);
    Scene *s = &ts->s;
    s->render.width = 33;
    s->render.height = 33;
    MarchParams mp = march_params(s, &s->render);
    float footprint = 2 * tanf(22.5f * (float)M_PI / 180) / 33;
    assert_true(fabsf(mp.eps - 0.5f * footprint) < 1e-7f);
    float o[3], d[3];
    camera_ray(&s->camera, 33, 33, 16.5f, 16.5f, o, d);
    assert_true(d[0] == 0 && d[1] == 0 && d[2] == -1);
    TapeScratch *sc = tape_scratch_new(s->dist);
    for (int k = 0; k < 2; k++) {
        mp.relax = k ? 1.6f : 1.0f;
        MarchStep trace[64];
        MarchResult r = march_ray(s->dist, sc, &mp, o, d, NORMALS_CENTRAL, trace, 64);
        assert_int_equal(r.outcome, MARCH_HIT);
        float thr = fmaxf(mp.eps * 4, mp.eps_floor);
        assert_true(r.t <= 4.0f + 1e-6f && r.t >= 4.0f - thr);
        assert_true(fabsf(r.n[2] - 1) < 1e-3f);
        /* the trace is t_n, f(r(t_n)) with f -> 0 */
        assert_true(trace[0].t == 0 && fabsf(trace[0].d - 4) < 1e-6f);
        assert_true(fabsf(trace[r.steps - 1].d) < thr);
        if (k == 0)
            assert_int_equal(r.steps, 2);   /* exact sphere head-on: one step of 4 */
    }
    /* a miss: straight up */
    float up[3] = { 0, 1, 0 };
    MarchResult miss = march_ray(s->dist, sc, &mp, o, up, NORMALS_CENTRAL, NULL, 0);
    assert_int_equal(miss.outcome, MARCH_MISS_FAR);
    /* too few steps: stuck */
    MarchParams few = mp;
    few.max_steps = 1;
    few.relax = 1;
    float grazing[3] = { 0, 0.19f, -1 };
    MarchResult stuck = march_ray(s->dist, sc, &few, o, grazing, NORMALS_CENTRAL, NULL, 0);
    assert_int_equal(stuck.outcome, MARCH_MISS_STEPS);
    tape_scratch_free(sc);
    scene_free(ts);
}

static void test_normals_methods(void **state)
{
    (void)state;
    TestScene *ts = scene_new(false, false);
    TapeScratch *sc = tape_scratch_new(ts->s.dist);
    float p[3] = { 0.48f, -0.6f, 0.64f };   /* on the unit sphere */
    NormalMethod ms[3] = { NORMALS_CENTRAL, NORMALS_TETRA, NORMALS_DUAL };
    for (int k = 0; k < 3; k++) {
        float g[3];
        field_gradient(ts->s.dist, sc, p, ms[k], 1e-3f, g);
        for (int a = 0; a < 3; a++)
            assert_true(fabsf(g[a] - p[a]) < 2e-3f);
    }
    tape_scratch_free(sc);
    scene_free(ts);
}

static bool is_background(const float *px, const RenderSettings *r)
{
    return px[0] == r->background[0] && px[1] == r->background[1] && px[2] == r->background[2];
}

static void test_background_exact_and_threads(void **state)
{
    (void)state;
    for (int variant = 0; variant < 3; variant++) {
        TestScene *ts = scene_new(variant == 2, variant == 1);
        RenderSettings *r = &ts->s.render;
        r->width = 41;
        r->height = 29;
        if (variant == 2) {
            ts->lights[0].shadow = SHADOW_SOFT;
            ts->lights[0].shadow_k = 8;
            r->ao = 3;
            r->aa = 2;
        }
        RenderStats s1, s2, s3;
        float *a = render(ts, 1, &s1), *b = render(ts, 2, &s2), *c = render(ts, 3, &s3);
        size_t n = (size_t)r->width * r->height * 3;
        assert_memory_equal(a, b, n * sizeof(float));
        assert_memory_equal(a, c, n * sizeof(float));
        s1.time_ms = s2.time_ms = s3.time_ms = 0;
        s1.cpu_ms = s2.cpu_ms = s3.cpu_ms = 0;
        assert_memory_equal(&s1, &s2, sizeof s1);
        assert_memory_equal(&s1, &s3, sizeof s1);
        assert_int_equal(s1.rays, (uint64_t)r->width * r->height * r->aa * r->aa);
        assert_true(s1.evals_total == s1.evals_primary + s1.evals_normal + s1.evals_shadow +
                                      s1.evals_ao + s1.evals_reflect + s1.evals_material);
        assert_true(s1.steps_mean > 0 && s1.steps_p99 >= 1 && s1.steps_p99 <= 256);
        int hits = 0, bgs = 0;
        for (size_t k = 0; k < n; k++)
            assert_true(isfinite(a[k]));
        for (int j = 0; j < r->height; j++)
            for (int i = 0; i < r->width; i++) {
                const float *px = a + 3 * ((size_t)j * r->width + i);
                /* the closed form: does the ray through the centre hit the unit sphere? */
                float o[3], d[3];
                camera_ray(&ts->s.camera, r->width, r->height, i + 0.5f, j + 0.5f, o, d);
                double b2 = (double)o[0] * d[0] + (double)o[1] * d[1] + (double)o[2] * d[2];
                double disc = b2 * b2 - (25.0 - 1.0);
                if (variant != 2 && disc < -0.35) {   /* further than 2 hit thresholds */
                    assert_true(is_background(px, r));
                    bgs++;
                }
                if (disc > 0.05) {
                    assert_false(is_background(px, r));
                    hits++;
                }
            }
        assert_true(hits > 20);
        if (variant != 2)
            assert_true(bgs > 150);
        if (variant == 1) {
            /* the box clip saves the background rays' evaluations */
            TestScene *un = scene_new(false, false);
            un->s.render.width = 41;
            un->s.render.height = 29;
            RenderStats su;
            float *u = render(un, 1, &su);
            assert_true(s1.evals_primary < su.evals_primary);
            for (int j = 0; j < r->height; j++)   /* same picture either way */
                for (int i = 0; i < r->width; i++)
                    assert_int_equal(is_background(u + 3 * (j * r->width + i), r),
                                     is_background(a + 3 * (j * r->width + i), r));
            free(u);
            scene_free(un);
        }
        free(a);
        free(b);
        free(c);
        scene_free(ts);
    }
}

/* Each thread is given a run of tiles and the idle ones steal from the far
 * end of the others' (render.c, take_tile): with 70 tiles and 1 to 71
 * threads (more than the tiles: as many as the tiles), every tile is
 * rendered once (the rays are counted once each) and the image is the one
 * thread's. */
static void test_every_tile_once_for_any_thread_count(void **state)
{
    (void)state;
    TestScene *ts = scene_new(true, false);
    RenderSettings *r = &ts->s.render;
    r->width = 300;
    r->height = 200;
    size_t n = (size_t)r->width * r->height * 3;
    RenderStats s1;
    float *a = render(ts, 1, &s1);
    assert_int_equal(s1.rays, (uint64_t)r->width * r->height);
    const int counts[] = { 2, 3, 5, 8, 69, 70, 71 };
    for (size_t k = 0; k < sizeof counts / sizeof counts[0]; k++) {
        RenderStats sk;
        float *b = render(ts, counts[k], &sk);
        assert_int_equal(sk.rays, s1.rays);
        assert_int_equal(sk.evals_total, s1.evals_total);
        assert_memory_equal(a, b, n * sizeof(float));
        free(b);
    }
    free(a);
    scene_free(ts);
}

static void test_effects_cost_only_when_declared(void **state)
{
    (void)state;
    TestScene *ts = scene_new(true, false);
    RenderSettings *r = &ts->s.render;
    RenderStats st;
    float *img = render(ts, 2, &st);
    assert_true(st.evals_shadow == 0 && st.evals_ao == 0 && st.evals_reflect == 0);
    assert_true(st.evals_material == 0);   /* no material nodes: defaults, no tape */
    assert_true(st.evals_normal > 0 && st.evals_primary > 0);
    /* central differences: 6 evaluations per hit, and one more (dual
     * numbers) for each hit where the field is far from linear across the
     * step (docs/rendering.md, "Normals"): at 33x25 pixels the sphere is
     * curved within a few steps, so about a quarter of the hits */
    size_t npx = (size_t)r->width * (size_t)r->height;
    float *depth = malloc(npx * sizeof *depth), *rgb2 = malloc(3 * npx * sizeof *rgb2);
    RenderAov aov = { depth, NULL, NULL, NULL };
    RenderStats sn;
    render_image_aov(&ts->s, r, 2, rgb2, &sn, NULL, NULL, &aov);
    uint64_t nhits = 0;
    for (size_t k = 0; k < npx; k++)
        nhits += depth[k] != INFINITY;
    assert_true(nhits > 0);
    assert_true(sn.evals_normal >= 6 * nhits && sn.evals_normal <= 7 * nhits &&
                sn.evals_normal > 6 * nhits);
    assert_true(sn.evals_normal == st.evals_normal);
    free(depth);
    free(rgb2);
    free(img);

    ts->lights[0].shadow = SHADOW_HARD;
    RenderStats sh;
    float *shadowed = render(ts, 2, &sh);
    assert_true(sh.evals_shadow > 0 && sh.evals_ao == 0);
    assert_true(sh.evals_primary == st.evals_primary);
    /* the shadow only darkens: under the sphere the floor gets ambient only */
    ts->lights[0].shadow = SHADOW_NONE;
    float *unshadowed = render(ts, 2, &st);
    int darker = 0;
    for (int k = 0; k < r->width * r->height * 3; k++) {
        assert_true(shadowed[k] <= unshadowed[k] + 1e-6f);
        darker += shadowed[k] < unshadowed[k] - 0.05f;
    }
    assert_true(darker > 10);
    free(shadowed);
    free(unshadowed);

    r->ao = 4;
    RenderStats sa;
    float *ao = render(ts, 1, &sa);
    assert_true(sa.evals_ao > 0 && sa.evals_shadow == 0);
    /* one sample batch per AO step per hit */
    assert_true(sa.evals_ao == 4 * nhits);
    free(ao);
    r->ao = 0;

    r->normals = NORMALS_TETRA;
    RenderStats stt;
    free(render(ts, 1, &stt));
    assert_true(stt.evals_normal > 4 * nhits && stt.evals_normal <= 5 * nhits);
    r->normals = NORMALS_DUAL;
    RenderStats sd;
    free(render(ts, 1, &sd));
    assert_true(sd.evals_normal == nhits);
    scene_free(ts);
}

static void test_fog_and_aa(void **state)
{
    (void)state;
    TestScene *ts = scene_new(false, true);
    RenderSettings *r = &ts->s.render;
    r->fog = 0.5f;
    r->fog_color[0] = 0.2f, r->fog_color[1] = 0.3f, r->fog_color[2] = 0.4f;
    r->aa = 3;
    RenderStats st;
    float *img = render(ts, 2, &st);
    assert_int_equal(st.rays, (uint64_t)r->width * r->height * 9);
    /* a corner pixel misses: the fog colour exactly; the centre is fogged
     * by exp(-0.5 * 4) towards it */
    assert_true(img[0] == 0.2f && img[1] == 0.3f && img[2] == 0.4f);
    const float *c = img + 3 * (12 * r->width + 16);
    float f = expf(-0.5f * 4.0f);
    for (int a = 0; a < 3; a++)
        assert_true(c[a] >= r->fog_color[a] * (1 - f) - 1e-4f);
    free(img);
    scene_free(ts);
}

static void test_no_nan_hard_cases(void **state)
{
    (void)state;
    for (int variant = 0; variant < 4; variant++) {
        TestScene *ts = scene_new(variant == 3, false);
        Scene *s = &ts->s;
        if (variant == 0)
            s->camera.from[2] = 0;          /* inside the sphere */
        if (variant == 1) {
            /* a zero-size sphere and a field that is NaN for x < 0 */
            const float c0[3] = { 0, 0, 0 };
            TNode d = tb_op2(s->tb, TOP_MIN, sphere_node(s->tb, c0, 0.0f),
                             tb_op2(s->tb, TOP_SUB, tb_op1(s->tb, TOP_SQRT, tb_input(s->tb, 0)),
                                    tb_const(s->tb, 0.5f)));
            s->dist = tape_compile(s->tb, &d, 1, ts->arena);
        }
        if (variant == 2) {
            s->camera.from[0] = 0, s->camera.from[1] = 0, s->camera.from[2] = 5;
            s->camera.at[2] = 5;            /* from == at */
            s->render.relax = 1.9f;
        }
        if (variant == 3) {
            /* grazing rays along the floor, a point light on the surface */
            s->camera.from[1] = -0.999f;
            s->camera.at[1] = -0.999f;
            ts->lights[0].kind = LIGHT_POINT;
            ts->lights[0].pos[1] = -1;
            ts->lights[0].shadow = SHADOW_SOFT;
            ts->lights[0].shadow_k = 4;
            s->render.ao = 2;
            s->render.normals = NORMALS_DUAL;
        }
        RenderStats st;
        float *img = render(ts, 2, &st);
        for (int k = 0; k < s->render.width * s->render.height * 3; k++)
            assert_true(isfinite(img[k]));
        free(img);
        scene_free(ts);
    }
}

/* A camera just above a floor, looking along it: the rays that climb away
 * from the floor slowly run out of steps close to it, but they are leaving
 * it, so they are sky (exactly the background), not a floor seen from
 * below; the rays below the horizon still hit the floor. */
static void test_stuck_rays_leaving_a_floor_are_sky(void **state)
{
    (void)state;
    TestScene *ts = scene_new(false, false);
    Scene *s = &ts->s;
    TNode d = tb_input(s->tb, 1);                     /* the floor y = 0 */
    s->dist = tape_compile(s->tb, &d, 1, ts->arena);
    s->camera.from[1] = 1e-4f;
    s->camera.at[1] = 1e-4f;
    RenderSettings *r = &s->render;
    r->width = 8;
    r->height = 240;
    RenderStats st;
    float *img = render(ts, 2, &st);
    assert_true(st.rays_stuck > 0);                   /* the case is exercised */
    for (int j = 0; j < r->height; j++) {
        const float *px = img + 3 * ((size_t)j * r->width + r->width / 2);
        if (j < r->height / 2)
            assert_true(is_background(px, r));
        else
            assert_false(is_background(px, r));
    }
    free(img);
    scene_free(ts);
}

static int progress_calls, progress_last, progress_total;

static void on_progress(void *user, int done, int total)
{
    (void)user;
    progress_calls++;
    assert_true(done > progress_last);
    progress_last = done;
    progress_total = total;
}

static void test_progress_and_stats_print(void **state)
{
    (void)state;
    TestScene *ts = scene_new(false, false);
    RenderSettings *r = &ts->s.render;
    r->width = 40;
    r->height = 20;
    float *rgb = malloc(sizeof(float) * 3 * 40 * 20);
    RenderStats st;
    render_image(&ts->s, r, 2, rgb, &st, on_progress, NULL);
    int tx = (40 + RENDER_TILE - 1) / RENDER_TILE, ty = (20 + RENDER_TILE - 1) / RENDER_TILE;
    assert_int_equal(progress_total, tx * ty);
    assert_int_equal(progress_calls, progress_total);
    assert_int_equal(progress_last, progress_total);
    char buf[2048];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    render_stats_print(&st, f);
    fclose(f);
    const char *names[] = { "rays: ", "steps.mean: ", "steps.p99: ", "rays.stuck: ",
                            "evals.primary: ", "evals.normal: ", "evals.shadow: ", "evals.ao: ",
                            "evals.reflect: ", "evals.total: ", "time.ms: " };
    const char *at = buf;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        const char *p = strstr(at, names[k]);
        assert_non_null(p);
        assert_true(p == at);           /* in this order, one per line */
        at = strchr(p, '\n') + 1;
    }
    assert_non_null(strstr(buf, "rays: 800\n"));
    free(rgb);
    scene_free(ts);
}

static void test_reflection(void **state)
{
    (void)state;
    TestScene *ts = scene_new(true, false);
    Scene *s = &ts->s;
    /* a material tape: distance, then channels; the floor reflects */
    TapeBuilder *b = s->tb;
    const float c0[3] = { 0, 0, 0 };
    TNode sph = sphere_node(b, c0, 1.0f);
    TNode flo = tb_op2(b, TOP_ADD, tb_input(b, 1), tb_const(b, 1));
    TNode d = tb_op2(b, TOP_MIN, sph, flo);
    TNode on_floor = tb_op2(b, TOP_LT, flo, sph);
    TNode outs[1 + MAT_CHANNELS];
    outs[0] = d;
    for (int k = 0; k < MAT_CHANNELS; k++) {
        float v = k == MAT_REFLECT ? 0.0f : material_default.v[k];
        float fv = k == MAT_REFLECT ? 0.5f : v;
        outs[1 + k] = tb_op3(b, TOP_SELECT, on_floor, tb_const(b, fv), tb_const(b, v));
    }
    s->mat = tape_compile(b, outs, 1 + MAT_CHANNELS, ts->arena);
    s->has_material = true;
    s->camera.from[1] = 1;
    RenderStats off, on;
    float *a = render(ts, 2, &off);
    assert_true(off.evals_reflect == 0);   /* has_reflect false: no reflection rays */
    s->has_reflect = true;
    float *r = render(ts, 2, &on);
    assert_true(on.evals_reflect > 0 && on.evals_material > off.evals_material);
    s->render.bounces = 0;
    RenderStats zero;
    free(render(ts, 2, &zero));
    assert_true(zero.evals_reflect == 0);
    int differ = 0;
    for (int k = 0; k < s->render.width * s->render.height * 3; k++)
        differ += a[k] != r[k];
    assert_true(differ > 0);
    free(a);
    free(r);
    scene_free(ts);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_closed_form),
        cmocka_unit_test(test_centre_ray_hits_closed_form),
        cmocka_unit_test(test_normals_methods),
        cmocka_unit_test(test_background_exact_and_threads),
        cmocka_unit_test(test_every_tile_once_for_any_thread_count),
        cmocka_unit_test(test_effects_cost_only_when_declared),
        cmocka_unit_test(test_fog_and_aa),
        cmocka_unit_test(test_no_nan_hard_cases),
        cmocka_unit_test(test_stuck_rays_leaving_a_floor_are_sky),
        cmocka_unit_test(test_progress_and_stats_print),
        cmocka_unit_test(test_reflection),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
