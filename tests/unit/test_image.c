/* test_image.c: image files through the OpenImageIO plugin.
 *
 * The test binary lives in BUILD/tests/, the plugin in BUILD/, so the test
 * points SDFC_IMAGE_PLUGIN at it (unless the caller already did).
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
#include <sys/stat.h>
#include <unistd.h>

#include "image.h"
#include "mem.h"
#include "test_fixtures.h"
#include "test_plugin.h"

static char tmpdir[256];

static int setup(void **state)
{
    (void)state;
    use_build_plugin();
    return tmpdir_make(tmpdir, sizeof tmpdir, "image") ? 0 : -1;
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

static int teardown(void **state)
{
    (void)state;
    return tmpdir_remove(tmpdir);
}

enum { W = 7, H = 5 };

static void gradient(float *rgb)
{
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            float *p = rgb + 3 * (j * W + i);
            p[0] = (float)i / (W - 1);
            p[1] = (float)j / (H - 1);
            p[2] = 0.001f + 0.3f * (float)((i + j) % 3);
        }
    rgb[0] = 2.0f;                       /* out of range: clamped in 8 bits */
}

/* The gradient written to tmpdir/name (path receives it). */
static void write_gradient(const char *name, float rgb[W * H * 3], char path[400])
{
    gradient(rgb);
    char err[512] = "";
    snprintf(path, 400, "%s/%s", tmpdir, name);
    if (!image_write(path, rgb, W, H, err, sizeof err))
        fail_msg("writing %s: %s", path, err);
}

static float srgb_round_trip(float v)
{
    if (v <= 0) return 0;
    if (v >= 1) return 1;
    float e = v <= 0.0031308f ? 12.92f * v : 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
    e = roundf(e * 255.0f) / 255.0f;
    return e <= 0.04045f ? e / 12.92f : powf((e + 0.055f) / 1.055f, 2.4f);
}

static void test_png_round_trip(void **state)
{
    (void)state;
    float rgb[W * H * 3];
    char path[400], err[512] = "";
    write_gradient("out.png", rgb, path);
    float *back;
    int w, h;
    assert_true(image_read(path, &back, &w, &h, err, sizeof err));
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    for (int k = 0; k < W * H * 3; k++)
        assert_true(fabsf(back[k] - srgb_round_trip(rgb[k])) < 1e-5f);
    /* the sRGB curve, not a gamma: mid-grey 0.5 linear encodes to 188 */
    assert_true(fabsf(back[3 * 3 + 0] - srgb_round_trip(0.5f)) < 1e-5f);
    mem_free(back);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    mode_t mask = umask(0);
    umask(mask);
    assert_int_equal(st.st_mode & 0777, 0666 & ~mask);   /* not mkstemp's 0600 */
}

/* The PNG writer is libpng in the executable (image_png.c): OpenImageIO,
 * reading the file through the plugin, sees 8-bit RGB with exactly the
 * values image_srgb8 gives. */
static void test_png_read_by_plugin(void **state)
{
    (void)state;
    float rgb[W * H * 3];
    char path[400], err[512] = "";
    write_gradient("native.png", rgb, path);
    ImageChannels c = { 0 };
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.width, W);
    assert_int_equal(c.height, H);
    assert_int_equal(c.nchannels, 3);
    assert_string_equal(c.formats[0], "uint8");
    for (int k = 0; k < W * H * 3; k++)
        assert_int_equal((int)lroundf(c.data[k] * 255.0f), image_srgb8(rgb[k]));
    image_channels_free(&c);
}

static void test_exr_round_trip(void **state)
{
    (void)state;
    float rgb[W * H * 3];
    char path[400], err[512] = "";
    write_gradient("out.exr", rgb, path);
    float *back;
    int w, h;
    assert_true(image_read(path, &back, &w, &h, err, sizeof err));
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    for (int k = 0; k < W * H * 3; k++)  /* half precision, linear, unclamped */
        assert_true(fabsf(back[k] - rgb[k]) <= 1e-3f * fmaxf(1.0f, fabsf(rgb[k])));
    assert_true(back[0] > 1.99f);
    mem_free(back);
}

static void test_missing_folder(void **state)
{
    (void)state;
    float rgb[W * H * 3];
    gradient(rgb);
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/no/such/folder/out.png", tmpdir);
    int before = count_entries(tmpdir);
    assert_false(image_write(path, rgb, W, H, err, sizeof err));
    assert_true(strlen(err) > 0);
    assert_non_null(strstr(err, "folder") ? strstr(err, "folder") : strstr(err, "No such"));
    assert_int_equal(count_entries(tmpdir), before);
}

static void test_existing_file_kept_on_failure(void **state)
{
    (void)state;
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/keep.png", tmpdir);
    FILE *f = fopen(path, "w");
    fputs("precious", f);
    fclose(f);
    float rgb[3] = { 0.5f, 0.5f, 0.5f };
    assert_false(image_write(path, rgb, 0, 0, err, sizeof err));  /* empty image fails */
    f = fopen(path, "r");
    char buf[16] = "";
    assert_non_null(fgets(buf, sizeof buf, f));
    fclose(f);
    assert_string_equal(buf, "precious");
    assert_false(image_format_supported("x.bmp"));
    assert_true(image_format_supported("dir.v2/x.JPG"));
    assert_false(image_format_supported("dir.png/x"));
    assert_false(image_write("out.bmp", rgb, 1, 1, err, sizeof err));
}

/* ---- AOVs ------------------------------------------------------------------ */

/* float -> half -> float as the writer stores it: round to nearest even,
 * finite values beyond the largest half (65504) clamped to it, non-finite
 * ones as 0 (image.h). */
static float half_round(float v)
{
    if (!isfinite(v))
        return 0.0f;
    if (fabsf(v) > 65504.0f)
        return v > 0 ? 65504.0f : -65504.0f;
    if (v == 0.0f)
        return v;
    int e;
    frexpf(v, &e);                       /* |v| = m 2^e, m in [0.5, 1) */
    int shift = e < -13 ? 24 : 11 - e;   /* 11 significant bits; subnormals: 2^-24 steps */
    return ldexpf(nearbyintf(ldexpf(v, shift)), -shift);
}

static uint32_t bits_of(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* The known arrays of a W x H AOV render. */
typedef struct Aov {
    float rgb[W * H * 3], depth[W * H], normal[W * H * 3], steps[W * H], stuck[W * H];
} Aov;

static void make_aov(Aov *a)
{
    gradient(a->rgb);
    a->rgb[5] = NAN;                     /* non-finite colour: stored as 0 */
    a->rgb[7] = 1.0f / 3.0f;             /* needs rounding to half */
    a->rgb[8] = 1e-6f;                   /* a half subnormal */
    a->rgb[9] = 1e38f;                   /* finite in float, not in half: 65504 */
    a->rgb[10] = -70000.0f;              /* -65504 */
    a->rgb[11] = INFINITY;               /* non-finite: 0 */
    for (int p = 0; p < W * H; p++) {
        a->depth[p] = 1.0f + (float)p / 7.0f;                  /* not representable in half */
        float n[3] = { sinf((float)p), cosf((float)p), 0.1f * (float)p };
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int c = 0; c < 3; c++)
            a->normal[3 * p + c] = n[c] / len;
        a->steps[p] = (float)(3 * p + 1);
        a->stuck[p] = (float)(p % 4 == 3);
    }
    a->depth[2] = INFINITY;              /* a miss */
    a->depth[3] = 3.0e38f;
    a->depth[4] = 1.0e-40f;              /* a float subnormal */
    a->depth[6] = -0.0f;
    a->normal[3 * 2 + 0] = a->normal[3 * 2 + 1] = a->normal[3 * 2 + 2] = 0.0f;
    a->steps[5] = 16777216.0f;
}

static void aov_channels(const Aov *a, ImageAovChannel ch[6])
{
    ch[0] = (ImageAovChannel){ "depth", a->depth, 1 };
    ch[1] = (ImageAovChannel){ "normal.X", a->normal + 0, 3 };
    ch[2] = (ImageAovChannel){ "normal.Y", a->normal + 1, 3 };
    ch[3] = (ImageAovChannel){ "normal.Z", a->normal + 2, 3 };
    ch[4] = (ImageAovChannel){ "steps", a->steps, 0 };       /* 0: stride 1 */
    ch[5] = (ImageAovChannel){ "stuck", a->stuck, 1 };
}

static void test_exr_aov_round_trip(void **state)
{
    (void)state;
    static Aov a;
    make_aov(&a);
    ImageAovChannel ch[6];
    aov_channels(&a, ch);
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/aov.exr", tmpdir);
    assert_true(image_write_exr_aov(path, a.rgb, W, H, ch, 6, err, sizeof err));

    ImageChannels c;
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.width, W);
    assert_int_equal(c.height, H);
    assert_int_equal(c.nchannels, 9);
    /* OpenEXR keeps channels sorted by name; OpenImageIO gives R, G, B
     * first, then the rest by layer: here the order they were given in. */
    static const char *const order[9] = { "R", "G", "B", "depth", "steps", "stuck",
                                          "normal.X", "normal.Y", "normal.Z" };
    for (int k = 0; k < 9; k++) {
        assert_string_equal(c.names[k], order[k]);
        assert_string_equal(c.formats[k], k < 3 ? "half" : "float");
    }
    const float *src[9] = { a.rgb, a.rgb + 1, a.rgb + 2, a.depth, a.steps, a.stuck,
                            a.normal, a.normal + 1, a.normal + 2 };
    const int stride[9] = { 3, 3, 3, 1, 1, 1, 3, 3, 3 };
    for (int p = 0; p < W * H; p++)
        for (int k = 0; k < 9; k++) {
            float want = src[k][p * stride[k]];
            float got = c.data[p * 9 + k];
            if (k < 3)
                assert_int_equal(bits_of(got), bits_of(half_round(want)));
            else
                assert_int_equal(bits_of(got), bits_of(want));    /* bit for bit */
        }
    assert_true(isinf(c.data[2 * 9 + channel_index(&c, "depth")]));
    assert_true(c.data[0] > 1.99f);      /* half, unclamped */
    assert_true(c.data[3 * 9 + 0] == 65504.0f && c.data[3 * 9 + 1] == -65504.0f &&
                c.data[3 * 9 + 2] == 0.0f);
    image_channels_free(&c);
    assert_null(c.data);

    /* image_read sees the colour of the AOV file */
    float *back;
    int w, h;
    assert_true(image_read(path, &back, &w, &h, err, sizeof err));
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    for (int k = 0; k < W * H * 3; k++)
        assert_int_equal(bits_of(back[k]), bits_of(half_round(a.rgb[k])));
    mem_free(back);

    /* no colour: only the channels; also no channel at all next to RGB */
    assert_true(image_write_exr_aov(path, NULL, W, H, ch, 1, err, sizeof err));
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.nchannels, 1);
    assert_string_equal(c.names[0], "depth");
    for (int p = 0; p < W * H; p++)
        assert_int_equal(bits_of(c.data[p]), bits_of(a.depth[p]));
    image_channels_free(&c);
    assert_true(image_write_exr_aov(path, a.rgb, W, H, NULL, 0, err, sizeof err));
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.nchannels, 3);
    image_channels_free(&c);
}

static void test_exr_aov_errors(void **state)
{
    (void)state;
    static Aov a;
    make_aov(&a);
    ImageAovChannel ch[6];
    aov_channels(&a, ch);
    char path[400], err[512];
    snprintf(path, sizeof path, "%s/keep.exr", tmpdir);
    FILE *f = fopen(path, "w");
    fputs("precious", f);
    fclose(f);
    int before = count_entries(tmpdir);

    char png[400];
    snprintf(png, sizeof png, "%s/aov.png", tmpdir);
    err[0] = '\0';
    assert_false(image_write_exr_aov(png, a.rgb, W, H, ch, 6, err, sizeof err));
    assert_non_null(strstr(err, "EXR"));

    ImageAovChannel bad[2] = { ch[0], ch[0] };
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, W, H, bad, 2, err, sizeof err));
    assert_non_null(strstr(err, "twice"));
    bad[1].name = "G";
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, W, H, bad, 2, err, sizeof err));
    assert_non_null(strstr(err, "'G'"));
    assert_true(image_write_exr_aov(path, NULL, W, H, bad, 2, err, sizeof err)); /* no clash */
    f = fopen(path, "w");
    fputs("precious", f);
    fclose(f);
    bad[1].name = "";
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, W, H, bad, 2, err, sizeof err));
    assert_true(strlen(err) > 0);
    bad[1].name = "x";
    bad[1].data = NULL;
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, W, H, bad, 2, err, sizeof err));
    assert_true(strlen(err) > 0);
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, NULL, W, H, NULL, 0, err, sizeof err));
    assert_true(strlen(err) > 0);
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, 0, H, ch, 6, err, sizeof err));
    assert_true(strlen(err) > 0);

    /* the failures above left the old file alone and no temporary */
    f = fopen(path, "r");
    char buf[16] = "";
    assert_non_null(fgets(buf, sizeof buf, f));
    fclose(f);
    assert_string_equal(buf, "precious");
    assert_int_equal(count_entries(tmpdir), before);
    unlink(path);
}

static void test_aov_unwritable(void **state)
{
    (void)state;
    static Aov a;
    make_aov(&a);
    ImageAovChannel ch[6];
    aov_channels(&a, ch);
    char path[400], err[512] = "";
    int before = count_entries(tmpdir);

    snprintf(path, sizeof path, "%s/no/such/folder/aov.exr", tmpdir);
    assert_false(image_write_exr_aov(path, a.rgb, W, H, ch, 6, err, sizeof err));
    assert_non_null(strstr(err, "No such"));
    assert_int_equal(count_entries(tmpdir), before);
    snprintf(path, sizeof path, "%s/no/such/folder/heat.png", tmpdir);
    err[0] = '\0';
    assert_false(image_write_heatmap(path, a.depth, 1, W, H, "depth", err, sizeof err));
    assert_non_null(strstr(err, "No such"));
    assert_int_equal(count_entries(tmpdir), before);

    /* a folder where the file should go: refused before anything is
     * written (works as root too, where permissions would not stop it) */
    snprintf(path, sizeof path, "%s/taken.exr", tmpdir);
    assert_int_equal(mkdir(path, 0755), 0);
    err[0] = '\0';
    assert_false(image_write_exr_aov(path, a.rgb, W, H, ch, 6, err, sizeof err));
    assert_non_null(strstr(err, "is a directory"));
    assert_int_equal(count_entries(tmpdir), before + 1);
    assert_int_equal(count_entries(path), 0);
    rmdir(path);
    snprintf(path, sizeof path, "%s/taken.png", tmpdir);
    assert_int_equal(mkdir(path, 0755), 0);
    err[0] = '\0';
    assert_false(image_write_heatmap(path, a.depth, 1, W, H, "depth", err, sizeof err));
    assert_non_null(strstr(err, "is a directory"));
    assert_int_equal(count_entries(tmpdir), before + 1);
    rmdir(path);
}

/* ---- heatmaps ---------------------------------------------------------------- */

/* A radial gradient, rising from the centre, with a hole of INFINITY there
 * and one NaN. */
static float *radial(int w, int h, int stride)
{
    float *v = mem_alloc((size_t)w * (size_t)h * (size_t)stride * sizeof(float));
    float r0 = 0.15f * (float)(w < h ? w : h);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            float dx = (float)i + 0.5f - 0.5f * (float)w, dy = (float)j + 0.5f - 0.5f * (float)h;
            float r = sqrtf(dx * dx + dy * dy);
            v[((size_t)j * (size_t)w + (size_t)i) * (size_t)stride] = r < r0 ? INFINITY : r * 0.25f - 2.0f;
        }
    v[(size_t)(w - 1) * (size_t)stride] = NAN;
    return v;
}

static void pixel(const ImageChannels *c, int x, int y, unsigned char out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = (unsigned char)lroundf(c->data[((size_t)y * (size_t)c->width + (size_t)x) * 3 + (size_t)k] * 255.0f);
}

static bool same(const unsigned char a[3], const unsigned char b[3])
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Writes and checks the heatmap of radial(w, h); returns the strip height. */
static int check_heatmap(int w, int h, int stride, const char *name, const char *file)
{
    float *v = radial(w, h, stride);
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/%s", tmpdir, file);
    assert_true(image_write_heatmap(path, v, stride, w, h, name, err, sizeof err));
    ImageChannels c;
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.nchannels, 3);
    assert_string_equal(c.formats[0], "uint8");
    assert_int_equal(c.width, w);
    int k = w / 256 < h / 128 ? w / 256 : h / 128;
    k = k < 1 ? 1 : k > 4 ? 4 : k;
    int strip = c.height - h;
    assert_true(strip == 17 * k || strip == 24 * k || strip == 31 * k);

    double lo = INFINITY, hi = -INFINITY;
    int nonfinite = 0;
    for (int p = 0; p < w * h; p++) {
        float x = v[(size_t)p * (size_t)stride];
        if (isfinite(x)) {
            lo = fmin(lo, x);
            hi = fmax(hi, x);
        } else {
            nonfinite++;
        }
    }
    assert_true(nonfinite > 1 && lo < hi);
    unsigned char first[3], last[3], miss[3], got[3], want[3];
    image_heatmap_colour(0.0, first);
    image_heatmap_colour(1.0, last);
    image_heatmap_colour(NAN, miss);
    unsigned char miss2[3];
    image_heatmap_colour(INFINITY, miss2);
    assert_true(same(miss, miss2));
    for (int s = 0; s <= 1000; s++) {    /* the miss colour is not on the map */
        unsigned char m[3];
        image_heatmap_colour(s / 1000.0, m);
        assert_true(abs(m[0] - miss[0]) + abs(m[1] - miss[1]) + abs(m[2] - miss[2]) > 60);
    }
    int seen_first = 0, seen_last = 0, seen_miss = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float val = v[((size_t)y * (size_t)w + (size_t)x) * (size_t)stride];
            pixel(&c, x, y, got);
            if (!isfinite(val)) {
                assert_true(same(got, miss));
                seen_miss++;
                continue;
            }
            image_heatmap_colour((val - lo) / (hi - lo), want);
            assert_true(same(got, want));
            seen_first += val == lo && same(got, first);
            seen_last += val == hi && same(got, last);
        }
    assert_true(seen_first > 0 && seen_last > 0 && seen_miss == nonfinite);

    /* the strip: a bar from the first colour to the last, then light text */
    int bar = -1;
    for (int y = h; y < c.height && bar < 0; y++) {
        int x0 = -1, x1 = -1;
        for (int x = 0; x < w; x++) {
            pixel(&c, x, y, got);
            if (x0 < 0 && same(got, first))
                x0 = x;
            if (same(got, last))
                x1 = x;
        }
        if (x0 >= 0 && x1 > x0 + w / 2)
            bar = y;
    }
    assert_true(bar >= h);
    int ink = 0;
    for (int y = bar + 1; y < c.height; y++)
        for (int x = 0; x < w; x++) {
            pixel(&c, x, y, got);
            ink += got[0] == 235 && got[1] == 235 && got[2] == 235;
        }
    assert_true(ink > 20);
    image_channels_free(&c);
    mem_free(v);
    return strip;
}

static void test_heatmap(void **state)
{
    (void)state;
    assert_int_equal(check_heatmap(64, 48, 1, "depth", "heat_small.png"), 24);
    assert_int_equal(check_heatmap(640, 480, 3, "normal.X", "heat_large.png"), 2 * 17);
    assert_int_equal(check_heatmap(1600, 300, 1, "error", "heat_wide.png"), 2 * 17);
    assert_int_equal(check_heatmap(1100, 1100, 2, "steps", "heat_big.png"), 4 * 17);
}

static void test_heatmap_edge_cases(void **state)
{
    (void)state;
    enum { N = 8 * 6 };
    float v[N];
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/edge.png", tmpdir);
    unsigned char mid[3], miss[3], got[3];
    image_heatmap_colour(0.5, mid);
    image_heatmap_colour(NAN, miss);

    for (int p = 0; p < N; p++)          /* constant: the middle colour */
        v[p] = 4.0f;
    assert_true(image_write_heatmap(path, v, 1, 8, 6, "steps", err, sizeof err));
    ImageChannels c;
    assert_true(image_read_channels(path, &c, err, sizeof err));
    assert_int_equal(c.width, 8);
    assert_true(c.height > 6);
    for (int p = 0; p < N; p++) {
        pixel(&c, p % 8, p / 8, got);
        assert_true(same(got, mid));
    }
    image_channels_free(&c);

    for (int p = 0; p < N; p++)          /* nothing finite: all the miss colour */
        v[p] = p % 2 ? INFINITY : -INFINITY;
    assert_true(image_write_heatmap(path, v, 1, 8, 6, "depth", err, sizeof err));
    assert_true(image_read_channels(path, &c, err, sizeof err));
    for (int p = 0; p < N; p++) {
        pixel(&c, p % 8, p / 8, got);
        assert_true(same(got, miss));
    }
    image_channels_free(&c);

    /* tiny pictures still get their strip (the text clipped), without harm */
    float ramp[6] = { 0, 1, 2, 3, 4, 5 };
    for (int w = 1; w <= 3; w++) {
        assert_true(image_write_heatmap(path, ramp, 1, w, 6 / w, "a long channel name",
                                        err, sizeof err));
        assert_true(image_read_channels(path, &c, err, sizeof err));
        assert_int_equal(c.width, w);
        assert_int_equal(c.height, 6 / w + 31);
        image_channels_free(&c);
    }

    /* the map's ends and clamping */
    unsigned char a[3], b[3];
    image_heatmap_colour(-5.0, a);
    image_heatmap_colour(0.0, b);
    assert_true(same(a, b));
    image_heatmap_colour(7.0, a);
    image_heatmap_colour(1.0, b);
    assert_true(same(a, b));
    assert_false(same(a, miss));

    /* 8-bit formats only */
    char exr[400];
    snprintf(exr, sizeof exr, "%s/heat.exr", tmpdir);
    int before = count_entries(tmpdir);
    err[0] = '\0';
    assert_false(image_write_heatmap(exr, v, 1, 8, 6, "depth", err, sizeof err));
    assert_non_null(strstr(err, "8-bit"));
    err[0] = '\0';
    assert_false(image_write_heatmap(path, v, 1, 0, 6, "depth", err, sizeof err));
    assert_true(strlen(err) > 0);
    assert_int_equal(count_entries(tmpdir), before);
    unlink(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_round_trip),
        cmocka_unit_test(test_png_read_by_plugin),
        cmocka_unit_test(test_exr_round_trip),
        cmocka_unit_test(test_missing_folder),
        cmocka_unit_test(test_existing_file_kept_on_failure),
        cmocka_unit_test(test_exr_aov_round_trip),
        cmocka_unit_test(test_exr_aov_errors),
        cmocka_unit_test(test_aov_unwritable),
        cmocka_unit_test(test_heatmap),
        cmocka_unit_test(test_heatmap_edge_cases),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
