/* test_accuracy.c: src/accuracy.c on AOVs made by hand (planes seen by a
 * camera, with misses, depth steps and turned normals put in on purpose),
 * and its 8-bit sRGB encoding against the image plugin's. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "accuracy.h"
#include "image.h"
#include "test_fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

enum { W = 10, H = 10, N = W * H };

typedef struct Aovs {
    float depth[N], normal[3 * N], steps[N];
    unsigned char stuck[N];
    RenderAov aov;
} Aovs;

static void aovs_init(Aovs *a)
{
    memset(a, 0, sizeof *a);
    a->aov.depth = a->depth;
    a->aov.normal = a->normal;
    a->aov.steps = a->steps;
    a->aov.stuck = a->stuck;
}

/* The plane dot(p, n) = h seen by cam: exact depths and normals (misses
 * where the ray does not meet it in front of the camera). */
static void plane_aovs(const Camera *cam, const float n[3], float h, Aovs *a)
{
    aovs_init(a);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            int k = j * W + i;
            float o[3], d[3];
            camera_ray(cam, W, H, (float)i + 0.5f, (float)j + 0.5f, o, d);
            double dn = (double)d[0] * n[0] + (double)d[1] * n[1] + (double)d[2] * n[2];
            double on = (double)o[0] * n[0] + (double)o[1] * n[1] + (double)o[2] * n[2];
            double t = dn != 0 ? (h - on) / dn : -1;
            a->steps[k] = 3;
            if (t > 0) {
                a->depth[k] = (float)t;
                memcpy(a->normal + 3 * k, n, 3 * sizeof(float));
            } else {
                a->depth[k] = INFINITY;
            }
        }
}

static const Camera front = { { 0, 0, 5 }, { 0, 0, 0 }, { 0, 1, 0 }, 45 };
static const float nz[3] = { 0, 0, 1 };

static void test_identical_is_perfect(void **state)
{
    (void)state;
    Aovs a, r;
    plane_aovs(&front, nz, 0, &a);
    plane_aovs(&front, nz, 0, &r);
    float rgb[3 * N];
    for (int k = 0; k < 3 * N; k++)
        rgb[k] = 0.5f;
    AccuracyFigures f;
    accuracy_compare(&front, W, H, &a.aov, rgb, &r.aov, &f);
    assert_int_equal(f.pixels, N);
    assert_int_equal(f.hits, N);
    assert_int_equal(f.ref_hits, N);
    assert_int_equal(f.both, N);
    assert_int_equal(f.smooth, (W - 2) * (H - 2));   /* all but the border */
    assert_int_equal(f.wrong, 0);
    assert_int_equal(f.stuck, 0);
    assert_int_equal(f.nonfinite, 0);
    assert_true(f.depth_p99_px == 0 && f.normal_p99_deg == 0 && f.normal_max_deg == 0);
    assert_near(f.steps_mean, 3, 1e-12);
    assert_near(f.ref_steps_mean, 3, 1e-12);
    char msg[256];
    assert_int_equal(accuracy_check(&f, &accuracy_gates_default, msg, sizeof msg), 0);
    assert_string_equal(msg, "");
    char line[512];
    assert_true(accuracy_format(&f, line, sizeof line) > 0);
    assert_non_null(strstr(line, "10x10 wrong 0.000% stuck 0.000%"));
}

static void test_counts_and_percentiles(void **state)
{
    (void)state;
    Aovs a, r;
    plane_aovs(&front, nz, 0, &a);
    plane_aovs(&front, nz, 0, &r);
    float fp = render_footprint(&front, H);
    /* two depth errors: 0.5 and 0.3 footprints at the reference's depth */
    int k1 = 2 * W + 2, k2 = 7 * W + 6;
    a.depth[k1] = r.depth[k1] * (1 + 0.5f * fp);
    a.depth[k2] = r.depth[k2] * (1 - 0.3f * fp);
    /* one normal turned by 1 degree about y at an interior pixel */
    int k3 = 5 * W + 4;
    double ang = 1.0 * M_PI / 180;
    a.normal[3 * k3] = (float)sin(ang);
    a.normal[3 * k3 + 2] = (float)cos(ang);
    AccuracyFigures f;
    accuracy_compare(&front, W, H, &a.aov, NULL, &r.aov, &f);
    /* 100 depth errors: 98 zeros, 0.3, 0.5; nearest rank ceil(0.99 * 100) = 99 */
    assert_int_equal(f.both, N);
    assert_near(f.depth_max_px, 0.5, 1e-3);
    assert_near(f.depth_p99_px, 0.3, 1e-3);
    /* 64 smooth pixels, one at 1 degree: rank ceil(0.99 * 64) = 64, the largest */
    assert_int_equal(f.smooth, (W - 2) * (H - 2));
    assert_near(f.normal_p99_deg, 1.0, 1e-4);
    assert_near(f.normal_max_deg, 1.0, 1e-4);
    /* a miss where the reference hits, two stuck rays, NaN in the picture */
    int k4 = 0;
    a.depth[k4] = INFINITY;
    a.stuck[k4] = 1;
    a.stuck[k1] = 1;
    float rgb[3 * N] = { 0 };
    rgb[7] = NAN;
    rgb[8] = INFINITY;
    accuracy_compare(&front, W, H, &a.aov, rgb, &r.aov, &f);
    assert_int_equal(f.wrong, 1);
    assert_near(f.wrong_pct, 1.0, 1e-12);
    assert_int_equal(f.stuck, 2);
    assert_near(f.stuck_pct, 2.0, 1e-12);
    assert_int_equal(f.both, N - 1);
    assert_int_equal(f.nonfinite_rgb, 2);
    assert_int_equal(f.nonfinite, 2);
    /* 99 depth errors now: rank ceil(98.01) = 99, the largest */
    assert_near(f.depth_p99_px, 0.5, 1e-3);
    char msg[512];
    assert_int_equal(accuracy_check(&f, &accuracy_gates_default, msg, sizeof msg), 5);
    assert_non_null(strstr(msg, "nonfinite 2"));
    assert_non_null(strstr(msg, "wrong_pct 1.000"));
    assert_non_null(strstr(msg, "stuck_pct 2.000"));
    assert_non_null(strstr(msg, "depth_p99_px"));
    assert_non_null(strstr(msg, "normal_p99_deg"));
    /* a short buffer is cut, never overrun */
    char tiny[16];
    assert_int_equal(accuracy_check(&f, &accuracy_gates_default, tiny, sizeof tiny), 5);
    assert_true(strlen(tiny) < sizeof tiny);
    /* a NaN depth is a hit with a non-finite depth; a NaN normal of a hit counts too */
    a.depth[k2] = NAN;
    a.normal[3 * k3 + 1] = NAN;
    accuracy_compare(&front, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.wrong, 1);
    assert_int_equal(f.nonfinite_depth, 1);
    assert_int_equal(f.nonfinite_normal, 1);
    assert_int_equal(f.nonfinite, 2);
    assert_near(f.normal_max_deg, 180, 1e-9);
}

static void test_away_from_edges(void **state)
{
    (void)state;
    Aovs a, r;
    AccuracyFigures f;
    /* a reference miss takes its 3x3 neighbourhood out */
    plane_aovs(&front, nz, 0, &a);
    plane_aovs(&front, nz, 0, &r);
    r.depth[5 * W + 5] = INFINITY;
    memset(r.normal + 3 * (5 * W + 5), 0, 3 * sizeof(float));
    accuracy_compare(&front, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.wrong, 1);
    assert_int_equal(f.smooth, (W - 2) * (H - 2) - 9);
    /* a depth step (the right half on a parallel plane behind): columns 4
     * and 5 straddle it, although every normal is the same */
    plane_aovs(&front, nz, 0, &r);
    Aovs step;
    plane_aovs(&front, nz, -0.5f, &step);
    for (int j = 0; j < H; j++)
        for (int i = 5; i < W; i++)
            r.depth[j * W + i] = step.depth[j * W + i];
    memcpy(a.depth, r.depth, sizeof a.depth);
    accuracy_compare(&front, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.smooth, (W - 4) * (H - 2));
    /* a crease: the right half turned by 10 degrees about y, through the same points */
    Camera c = front;
    const float nt[3] = { (float)sin(10 * M_PI / 180), 0, (float)cos(10 * M_PI / 180) };
    plane_aovs(&c, nz, 0, &r);
    Aovs turned;
    plane_aovs(&c, nt, 0, &turned);
    for (int j = 0; j < H; j++)
        for (int i = 5; i < W; i++) {
            int k = j * W + i;
            r.depth[k] = turned.depth[k];
            memcpy(r.normal + 3 * k, nt, sizeof nt);
        }
    memcpy(a.depth, r.depth, sizeof a.depth);
    memcpy(a.normal, r.normal, sizeof a.normal);
    accuracy_compare(&c, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.smooth, (W - 4) * (H - 2));
    /* a floor seen at grazing angles: neighbouring depths differ a lot, yet
     * every pixel whose 3x3 neighbourhood is all floor is away from edges */
    const Camera low = { { 0, 0.2f, 0 }, { 0, 0.1f, -10 }, { 0, 1, 0 }, 45 };
    const float ny[3] = { 0, 1, 0 };
    plane_aovs(&low, ny, 0, &r);
    plane_aovs(&low, ny, 0, &a);
    long expect = 0;
    for (int j = 1; j < H - 1; j++)
        for (int i = 1; i < W - 1; i++) {
            bool all = true;
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++)
                    all = all && r.depth[(j + dj) * W + i + di] != INFINITY;
            expect += all;
        }
    assert_true(expect > 10);
    float span = r.depth[(H / 2 + 1) * W + W / 2] / r.depth[(H - 1) * W + W / 2];
    assert_true(span > 2);                 /* the depths along a column are far from constant */
    accuracy_compare(&low, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.smooth, expect);
    assert_int_equal(f.wrong, 0);
}

/* A sphere of radius r at the origin seen by cam: exact depths and normals. */
static void sphere_aovs(const Camera *cam, float rad, Aovs *a)
{
    aovs_init(a);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            int k = j * W + i;
            float o[3], d[3];
            camera_ray(cam, W, H, (float)i + 0.5f, (float)j + 0.5f, o, d);
            double b = 0, c = -(double)rad * rad;
            for (int x = 0; x < 3; x++) {
                b += (double)o[x] * d[x];
                c += (double)o[x] * o[x];
            }
            double disc = b * b - c;
            a->depth[k] = INFINITY;
            if (disc < 0)
                continue;
            double t = -b - sqrt(disc);
            a->depth[k] = (float)t;
            for (int x = 0; x < 3; x++)
                a->normal[3 * k + x] = (float)((o[x] + t * d[x]) / rad);
        }
}

/* Curvature is no edge: a sphere whose normal turns by ~7 degrees a pixel
 * keeps every pixel whose neighbourhood is on it, but the ring next to
 * the silhouette, where the normal turns faster and faster. */
static void test_curved_is_away_from_edges(void **state)
{
    (void)state;
    const Camera narrow = { { 0, 0, 5 }, { 0, 0, 0 }, { 0, 1, 0 }, 10 };
    Aovs a, r;
    sphere_aovs(&narrow, 0.6f, &r);
    sphere_aovs(&narrow, 0.6f, &a);
    int k = (H / 2) * W + W / 2, k1 = k + 1;
    double dot = 0;
    for (int x = 0; x < 3; x++)
        dot += (double)r.normal[3 * k + x] * r.normal[3 * k1 + x];
    assert_true(acos(dot) * 180 / M_PI > 5);   /* a pixel turns the normal by > 5 degrees */
    AccuracyFigures f;
    accuracy_compare(&narrow, W, H, &a.aov, NULL, &r.aov, &f);
    assert_int_equal(f.wrong, 0);
    assert_true(f.ref_hits == N);
    assert_true(f.smooth >= 16 && f.smooth < (W - 2) * (H - 2));
    assert_true(f.normal_max_deg < 1e-3);
}

static void test_srgb8_and_match(void **state)
{
    (void)state;
    assert_int_equal(accuracy_srgb8(0.0f), 0);
    assert_int_equal(accuracy_srgb8(-1.0f), 0);
    assert_int_equal(accuracy_srgb8(NAN), 0);
    assert_int_equal(accuracy_srgb8(1.0f), 255);
    assert_int_equal(accuracy_srgb8(7.0f), 255);
    assert_int_equal(accuracy_srgb8(0.5f), 188);        /* 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 */
    assert_int_equal(accuracy_srgb8(0.0031308f), 10);   /* the linear segment's end: 0.04045 */
    assert_int_equal(accuracy_srgb8(0.001f), 3);        /* 12.92 * 0.001 * 255 = 3.29 */
    float a[3 * 4], b[3 * 4];
    for (int k = 0; k < 12; k++)
        a[k] = b[k] = 0.2f + 0.05f * (float)k;
    assert_true(accuracy_rgb_match(a, b, 2, 2) == 1.0);
    /* one code apart still matches, two apart does not */
    float lo = 0.2f;
    int c = accuracy_srgb8(lo);
    float one = lo, two = lo;
    while (accuracy_srgb8(one) < c + 1)
        one = nextafterf(one, 1.0f);
    two = one;
    while (accuracy_srgb8(two) < c + 2)
        two = nextafterf(two, 1.0f);
    a[4] = lo, b[4] = one;
    assert_true(accuracy_rgb_match(a, b, 2, 2) == 1.0);
    a[10] = lo, b[10] = two;
    assert_true(accuracy_rgb_match(a, b, 2, 2) == 0.75);
}

/* accuracy_srgb8 gives the codes the PNG writer stores: a ramp written,
 * read back (decoded to linear) and encoded again gives its codes back. */
static void test_srgb8_is_the_png_encoding(void **state)
{
    (void)state;
    if (!getenv("SDFC_IMAGE_PLUGIN")) {
        char exe[1024];
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 64);
        assert_true(n > 0);
        exe[n] = '\0';
        *strrchr(exe, '/') = '\0';
        char plugin[1200];
        snprintf(plugin, sizeof plugin, "%s/../sdfc-image.so", exe);
        if (access(plugin, R_OK) != 0) {
            print_message("no image plugin at %s: skipped\n", plugin);
            skip();
        }
        setenv("SDFC_IMAGE_PLUGIN", plugin, 1);
    }
    enum { RW = 64, RH = 16 };
    float *rgb = malloc(sizeof(float) * 3 * RW * RH);
    for (int k = 0; k < 3 * RW * RH; k++)
        rgb[k] = (float)k / (3 * RW * RH - 1) * 1.1f - 0.05f;   /* below 0 to above 1 */
    char dir[96];
    assert_true(tmpdir_make(dir, sizeof dir, "accuracy"));
    char path[128], err[256];
    snprintf(path, sizeof path, "%s/ramp.png", dir);
    assert_true(image_write(path, rgb, RW, RH, err, sizeof err));
    float *back = NULL;
    int w = 0, h = 0;
    assert_true(image_read(path, &back, &w, &h, err, sizeof err));
    assert_int_equal(w, RW);
    assert_int_equal(h, RH);
    for (int k = 0; k < 3 * RW * RH; k++)
        if (accuracy_srgb8(back[k]) != accuracy_srgb8(rgb[k]))
            fail_msg("value %d: %g written as code %d, read back as %g (code %d)", k,
                     (double)rgb[k], accuracy_srgb8(rgb[k]), (double)back[k],
                     accuracy_srgb8(back[k]));
    assert_true(accuracy_rgb_match(rgb, back, RW, RH) == 1.0);
    mem_free(back);
    free(rgb);
    assert_int_equal(tmpdir_remove(dir), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical_is_perfect),
        cmocka_unit_test(test_counts_and_percentiles),
        cmocka_unit_test(test_away_from_edges),
        cmocka_unit_test(test_curved_is_away_from_edges),
        cmocka_unit_test(test_srgb8_and_match),
        cmocka_unit_test(test_srgb8_is_the_png_encoding),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
