/* test_crosscheck.c: the GL harness on llvmpipe (no GPU), with hand-written
 * GLSL: a snippet evaluated at points against its closed form, a full
 * shader's picture and orientation, compile errors coming back as logs,
 * and the comparison that makes the cross-check report. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include "crosscheck.h"

#include "diag.h"
#include "mem.h"
#include "scene.h"
#include "sema.h"
#include "tape.h"
#include "test_fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char sphere_snippet[] =
    "// a sphere of radius 0.75 moved by +0.25 in x, with a helper\n"
    "float sdfc_len(vec3 q) { return sqrt(dot(q, q)); }\n"
    "float sdf(vec3 p) {\n"
    "    return sdfc_len(p - vec3(0.25, 0.0, 0.0)) - 0.75;\n"
    "}\n";

static GlHarness *open_or_fail(void)
{
    char err[512] = "";
    GlHarness *g = gl_open(err, sizeof err);
    if (!g)
        fail_msg("gl_open: %s", err);
    return g;
}

/* A snippet at many points (more than one chunk) against the closed form. */
static void test_eval_sphere(void **state)
{
    (void)state;
    GlHarness *g = open_or_fail();
    const int n = 300000;
    float *xyz = mem_alloc((size_t)n * 3 * sizeof(float));
    float *out = mem_alloc((size_t)n * sizeof(float));
    uint32_t seed = 12345;
    for (int i = 0; i < 3 * n; i++) {
        seed = seed * 1664525u + 1013904223u;
        xyz[i] = ((float)(seed >> 8) / 16777216.0f) * 6.0f - 3.0f;
    }
    char err[2048] = "";
    assert_true(gl_eval_points(g, sphere_snippet, "sdf", xyz, n, out, err, sizeof err));
    double worst = 0.0;
    int first_bad = -1;
    for (int i = 0; i < n; i++) {
        double x = xyz[3 * i] - 0.25, y = xyz[3 * i + 1], z = xyz[3 * i + 2];
        double want = sqrt(x * x + y * y + z * z) - 0.75;
        double d = fabs(out[i] - want);
        if (d > worst)
            worst = d;
        if (d > 1e-5 && first_bad < 0)
            first_bad = i;
    }
    if (first_bad >= 0)
        fail_msg("point %d: gl %g, expected about %g (worst %g)", first_bad,
                 (double)out[first_bad], worst, worst);
    /* The last point of the last chunk really was written. */
    assert_true(out[n - 1] > -0.76f && out[n - 1] < 5.0f);
    mem_free(xyz);
    mem_free(out);
    gl_close(g);
}

/* A renamed entry, and a second snippet after the first (program cache). */
static void test_eval_entry_name(void **state)
{
    (void)state;
    GlHarness *g = open_or_fail();
    const float xyz[] = { 1, 2, 3, -4, 0.5f, 0 };
    float out[2];
    char err[2048] = "";
    assert_true(gl_eval_points(g, "float myField(vec3 p) { return p.x + 2.0 * p.y - p.z; }\n",
                               "myField", xyz, 2, out, err, sizeof err));
    assert_float_equal(out[0], 2.0f, 0.0f);
    assert_float_equal(out[1], -3.0f, 0.0f);
    assert_true(gl_eval_points(g, sphere_snippet, NULL, xyz, 2, out, err, sizeof err));
    assert_float_equal(out[0], sqrtf(0.5625f + 4 + 9) - 0.75f, 1e-5f);
    gl_close(g);
}

/* A bad snippet: false, and the log names the snippet's own line. */
static void test_eval_compile_error(void **state)
{
    (void)state;
    GlHarness *g = open_or_fail();
    const float xyz[] = { 0, 0, 0 };
    float out[1];
    char err[2048] = "";
    const char *bad = "float sdf(vec3 p) {\n    return length(p) - undefined_r;\n}\n";
    assert_false(gl_eval_points(g, bad, "sdf", xyz, 1, out, err, sizeof err));
    assert_non_null(strstr(err, "undefined_r"));
    assert_non_null(strstr(err, "0:2"));        /* Mesa's "0:LINE(COL)" */
    /* A missing entry is a link/compile error too, not a crash. */
    assert_false(gl_eval_points(g, sphere_snippet, "nosuch", xyz, 1, out, err, sizeof err));
    assert_false(gl_eval_points(g, sphere_snippet, "bad name", xyz, 1, out, err, sizeof err));
    /* and the harness still works afterwards */
    assert_true(gl_eval_points(g, sphere_snippet, "sdf", xyz, 1, out, err, sizeof err));
    assert_float_equal(out[0], -0.5f, 1e-6f);
    gl_close(g);
}

/* A full shader: values come back as floats (beyond [0,1]), row 0 on top,
 * uResolution set. */
static void test_render_full(void **state)
{
    (void)state;
    GlHarness *g = open_or_fail();
    const char *shader =
        "#version 300 es\n"
        "precision highp float;\n"
        "uniform vec2 uResolution;\n"
        "out vec4 fragColor;\n"
        "void main() {\n"
        "    vec2 uv = gl_FragCoord.xy / uResolution;\n"
        "    fragColor = vec4(uv.x, uv.y, 2.5, 1.0);\n"
        "}\n";
    const int w = 64, h = 32;
    float *rgb = mem_alloc((size_t)w * h * 3 * sizeof(float));
    char err[2048] = "";
    assert_true(gl_render_full(g, shader, w, h, rgb, NULL, err, sizeof err));
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            const float *px = rgb + 3 * ((size_t)j * w + i);
            assert_float_equal(px[0], (i + 0.5f) / w, 1e-6f);
            assert_float_equal(px[1], (h - 1 - j + 0.5f) / h, 1e-6f);   /* top row: y near 1 */
            assert_float_equal(px[2], 2.5f, 0.0f);
        }
    assert_false(gl_render_full(g, "#version 300 es\nvoid main() { oops }\n", w, h, rgb, NULL,
                                err, sizeof err));
    assert_non_null(strstr(err, "fragment shader does not compile"));
    mem_free(rgb);
    gl_close(g);
}

static void test_compare(void **state)
{
    (void)state;
    const float xyz[] = { 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3 };
    const float cpu[] = { 0.5f, 100.0f, -2.0f, NAN };
    float gl[] = { 0.5f, 100.005f, -2.0001f, NAN };
    CrossCheckReport r;
    crosscheck_compare(xyz, gl, cpu, 4, 0.0, &r);
    assert_int_equal(r.npoints, 4);
    assert_true(r.tolerance == CROSSCHECK_TOLERANCE);
    assert_near(r.max_abs, 0.005, 1e-5);
    assert_near(r.max_scaled, 5e-5, 1e-6);       /* 0.005 / 100 */
    assert_true(r.worst[0] == 1.0f);
    assert_true(r.pass);
    gl[2] = -2.001f;                                      /* 1e-3 at |d| = 2: scaled 5e-4 */
    crosscheck_compare(xyz, gl, cpu, 4, 1e-4, &r);
    assert_false(r.pass);
    assert_true(r.worst[0] == 2.0f);
    assert_true(r.worst_gl == -2.001f && r.worst_cpu == -2.0f);   /* both answers there */
    assert_int_equal(r.nfailed, 1);
    gl[3] = 0.0f;                                         /* NaN against a number */
    crosscheck_compare(xyz, gl, cpu, 4, 1e-4, &r);
    assert_false(r.pass);
    assert_true(isinf(r.max_scaled));
}

/* The scene's points against the CPU tape and a hand-written snippet of
 * the same field: points near the surface are there, the grid covers the
 * bounds, and the comparison passes for the right radius only. */
static void test_scene_points(void **state)
{
    (void)state;
    static const char src[] =
        "camera { from: [0, 1, 5]; at: [0, 0, 0]; fov: 45; }\n"
        "render { size: [320, 240]; }\n"
        "scene sphere(0.75).translate([0.25, 0, 0]);\n";
    Built b = build_ok(src);
    Scene *s = b.scene;
    assert_true(s->bounded);
    float *xyz = NULL;
    int n = crosscheck_points(s, 4096, &xyz);
    assert_true(n >= 4096);
    float *x = mem_alloc((size_t)n * 3 * sizeof(float)), *y = x + n, *z = y + n;
    for (int i = 0; i < n; i++) {
        x[i] = xyz[3 * i];
        y[i] = xyz[3 * i + 1];
        z[i] = xyz[3 * i + 2];
    }
    float *cpu = mem_alloc((size_t)n * sizeof(float));
    TapeScratch *scratch = tape_scratch_new(s->dist);
    float *outs[] = { cpu };
    tape_eval(s->dist, scratch, x, y, z, n, outs);
    tape_scratch_free(scratch);
    /* a pixel at 5 units with fov 45 and 240 rows is about 0.017 */
    int near = 0, outside_box = 0, lo_corner = 0;
    for (int i = 0; i < n; i++) {
        near += fabsf(cpu[i]) < 0.05f;
        const float p[3] = { x[i], y[i], z[i] };
        for (int a = 0; a < 3; a++) {
            float pad = 0.1f * (s->bounds_hi[a] - s->bounds_lo[a]) + 1e-3f;
            outside_box += p[a] < s->bounds_lo[a] - pad - 0.02f || p[a] > s->bounds_hi[a] + pad + 0.02f;
        }
        lo_corner += x[i] < s->bounds_lo[0] && y[i] < s->bounds_lo[1] && z[i] < s->bounds_lo[2];
    }
    assert_true(near >= n / 3);                   /* the surface points */
    assert_true(near < n);                        /* and the grid is not on the surface */
    assert_int_equal(outside_box, 0);             /* bounds + 10% (+ a pixel) */
    assert_true(lo_corner > 0);                   /* the padding is sampled */

    GlHarness *g = open_or_fail();
    float *gl = mem_alloc((size_t)n * sizeof(float));
    char err[2048] = "";
    assert_true(gl_eval_points(g, sphere_snippet, "sdf", xyz, n, gl, err, sizeof err));
    CrossCheckReport r;
    crosscheck_compare(xyz, gl, cpu, n, 0.0, &r);
    if (!r.pass)
        fail_msg("right field: max_scaled %g at %g,%g,%g", r.max_scaled, (double)r.worst[0],
                 (double)r.worst[1], (double)r.worst[2]);
    assert_true(r.max_abs < 1e-5);
    const char *wrong = "float sdf(vec3 p) { return length(p - vec3(0.25, 0.0, 0.0)) - 0.7502; }\n";
    assert_true(gl_eval_points(g, wrong, "sdf", xyz, n, gl, err, sizeof err));
    crosscheck_compare(xyz, gl, cpu, n, 0.0, &r);
    assert_false(r.pass);
    assert_near(r.max_abs, 2e-4, 2e-5);
    gl_close(g);
    mem_free(gl);
    mem_free(cpu);
    mem_free(x);
    mem_free(xyz);
    done(&b);
}

/* Over a symmetric box no point lies on a plane of symmetry (x = 0, x = z,
 * x = -z, and the same with y), where repeat_polar's sectors and repeat's
 * cells meet and a field may jump: a grid of cell centres did, and two
 * right backends disagreed there (src/crosscheck.c). */
static void test_points_off_seams(void **state)
{
    (void)state;
    Built b = build_ok("camera { from: [0, 3, 4]; at: [0, 0, 0]; }\n"
                       "scene box(1);\n");
    float *xyz = NULL;
    int n = crosscheck_points(b.scene, 4096, &xyz);
    assert_true(n >= 4096);
    int on_seam = 0;
    for (int i = 0; i < n; i++) {
        const float *p = xyz + 3 * i;
        for (int a = 0; a < 3; a++) {
            on_seam += fabsf(p[a]) < 1e-6f;
            for (int c = a + 1; c < 3; c++)
                on_seam += fabsf(p[a] - p[c]) < 1e-6f || fabsf(p[a] + p[c]) < 1e-6f;
        }
    }
    assert_int_equal(on_seam, 0);
    mem_free(xyz);
    done(&b);
}

/* Without the libraries: a message that says what to install. */
static void test_missing_libraries(void **state)
{
    (void)state;
    char err[512] = "";
    setenv("SDFC_LIBEGL", "libEGL-not-here.so.1", 1);
    GlHarness *g = gl_open(err, sizeof err);
    unsetenv("SDFC_LIBEGL");
    assert_null(g);
    assert_non_null(strstr(err, "cannot load libEGL-not-here.so.1"));
    assert_non_null(strstr(err, "install libegl1 libegl-mesa0 libgles2 libgl1-mesa-dri"));
    setenv("SDFC_LIBGLES", "libGLES-not-here.so.2", 1);
    g = gl_open(err, sizeof err);
    unsetenv("SDFC_LIBGLES");
    assert_null(g);
    assert_non_null(strstr(err, "cannot load libGLES-not-here.so.2"));
    /* and the real ones still open afterwards */
    gl_close(open_or_fail());
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eval_sphere),
        cmocka_unit_test(test_eval_entry_name),
        cmocka_unit_test(test_eval_compile_error),
        cmocka_unit_test(test_render_full),
        cmocka_unit_test(test_compare),
        cmocka_unit_test(test_scene_points),
        cmocka_unit_test(test_points_off_seams),
        cmocka_unit_test(test_missing_libraries),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
