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

static char tmpdir[256];

static int setup(void **state)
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
        setenv("SDFC_IMAGE_PLUGIN", plugin, 1);
    }
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sdfc-test-image.XXXXXX");
    assert_non_null(mkdtemp(tmpdir));
    return 0;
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
    DIR *d = opendir(tmpdir);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        char p[600];
        snprintf(p, sizeof p, "%s/%s", tmpdir, e->d_name);
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            unlink(p);
    }
    if (d)
        closedir(d);
    rmdir(tmpdir);
    return 0;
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
    gradient(rgb);
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/out.png", tmpdir);
    assert_true(image_write(path, rgb, W, H, err, sizeof err));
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

static void test_exr_round_trip(void **state)
{
    (void)state;
    float rgb[W * H * 3];
    gradient(rgb);
    char path[400], err[512] = "";
    snprintf(path, sizeof path, "%s/out.exr", tmpdir);
    assert_true(image_write(path, rgb, W, H, err, sizeof err));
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_round_trip),
        cmocka_unit_test(test_exr_round_trip),
        cmocka_unit_test(test_missing_folder),
        cmocka_unit_test(test_existing_file_kept_on_failure),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
