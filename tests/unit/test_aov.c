/* test_aov.c: `sdfc SCENE -o OUT.exr --aov ...` (docs/cli.md, "AOVs"),
 * through the binary ($SDFC, as tests/run.sh sets it), read back through
 * OpenImageIO (image_read_channels): the channel names, and values against
 * the closed form of a unit sphere seen head-on.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "image.h"
#include "test_fixtures.h"
#include "test_plugin.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[96];

static const char *sdfc_bin(void)
{
    const char *s = getenv("SDFC");
    return s && *s ? s : "build/sdfc";
}

/* Runs sdfc with the scene and args; its exit status. */
static int run(const char *scene_text, const char *args)
{
    char scene[256], cmd[1024];
    snprintf(scene, sizeof scene, "%s/s.sdf", dir);
    write_text(scene, scene_text);
    snprintf(cmd, sizeof cmd, "'%s' '%s' %s 2>%s/err", sdfc_bin(), scene, args, dir);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static const char ball[] = "camera { from: [0, 0, 5]; at: [0, 0, 0]; }\n"
                           "render { size: [33, 25]; }\n"
                           "scene sphere(1);\n";

static float at(const ImageChannels *c, int ch, int i, int j)
{
    return c->data[((size_t)j * c->width + i) * c->nchannels + ch];
}

static void test_exr_channels(void **state)
{
    (void)state;
    char args[512];
    snprintf(args, sizeof args, "-o %s/a.exr --aov depth,normal,steps,stuck,error", dir);
    assert_int_equal(run(ball, args), 0);
    snprintf(args, sizeof args, "%s/a.exr", dir);
    ImageChannels c;
    char err[256];
    if (!image_read_channels(args, &c, err, sizeof err))
        fail_msg("reading %s: %s", args, err);
    assert_int_equal(c.width, 33);
    assert_int_equal(c.height, 25);
    /* OpenEXR keeps channels sorted: RGB, then plain names, then layers */
    const char *want[] = {"R", "G", "B", "depth", "error", "steps", "stuck", "normal.X", "normal.Y",
                          "normal.Z"};
    assert_int_equal(c.nchannels, 10);
    for (int i = 0; i < 10; i++)
        assert_string_equal(c.names[i], want[i]);
    for (int i = 3; i < 10; i++)
        assert_string_equal(c.formats[i], "float");
    int depth = channel_index(&c, "depth"), nz = channel_index(&c, "normal.Z"), nx = channel_index(&c, "normal.X");
    int steps = channel_index(&c, "steps"), stuck = channel_index(&c, "stuck"), error = channel_index(&c, "error");
    /* the centre pixel's ray runs down -z: the sphere at t = 4, normal +z */
    assert_float_equal(at(&c, depth, 16, 12), 4.0f, 1e-4f);
    assert_float_equal(at(&c, nz, 16, 12), 1.0f, 1e-4f);
    assert_float_equal(at(&c, nx, 16, 12), 0.0f, 1e-4f);
    assert_true(at(&c, steps, 16, 12) >= 1);
    assert_true(at(&c, stuck, 16, 12) == 0);
    assert_true(at(&c, error, 16, 12) < 0.01f);
    /* a corner misses: depth INFINITY, normal 0, error 0 (both miss) */
    assert_true(isinf(at(&c, depth, 0, 0)));
    assert_true(at(&c, nz, 0, 0) == 0 && at(&c, error, 0, 0) == 0);
    /* every hit's depth is the ray-sphere distance, to 0.01 pixel */
    double tf = tan(22.5 * M_PI / 180), foot = 2 * tf / 25;
    for (int j = 0; j < 25; j++)
        for (int i = 0; i < 33; i++) {
            double x = (2 * (i + 0.5) / 33 - 1) * (33.0 / 25) * tf, y = (1 - 2 * (j + 0.5) / 25) * tf;
            double l = sqrt(x * x + y * y + 1), dz = -1 / l;
            double b = 5 * dz, disc = b * b - 24;   /* |o + t d|^2 = 1, o = (0, 0, 5) */
            float t = at(&c, depth, i, j);
            if (disc < -1e-3 || isinf(t))
                continue;
            double exact = -b - sqrt(disc > 0 ? disc : 0);
            assert_near(t, exact, 0.01 * foot * exact + 1e-4);
        }
    image_channels_free(&c);
}

static void test_png_heatmap_and_errors(void **state)
{
    (void)state;
    char args[512], path[300];
    snprintf(args, sizeof args, "-o %s/steps.png --aov steps", dir);
    assert_int_equal(run(ball, args), 0);
    snprintf(path, sizeof path, "%s/steps.png", dir);
    ImageChannels c;
    char err[256];
    if (!image_read_channels(path, &c, err, sizeof err))
        fail_msg("reading %s: %s", path, err);
    assert_int_equal(c.width, 33);
    assert_true(c.height > 25);          /* the picture and its colour scale below it */
    image_channels_free(&c);
    /* several AOVs need an EXR; an unknown one is a usage error; nothing written */
    snprintf(args, sizeof args, "-o %s/two.png --aov steps,depth", dir);
    assert_int_equal(run(ball, args), 2);
    snprintf(path, sizeof path, "%s/two.png", dir);
    assert_int_not_equal(access(path, F_OK), 0);
    snprintf(args, sizeof args, "-o %s/b.exr --aov depth,colour", dir);
    assert_int_equal(run(ball, args), 2);
    snprintf(path, sizeof path, "%s/b.exr", dir);
    assert_int_not_equal(access(path, F_OK), 0);
}

static int setup(void **state)
{
    (void)state;
    use_build_plugin();
    return tmpdir_make(dir, sizeof dir, "aov") ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    return tmpdir_remove(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exr_channels),
        cmocka_unit_test(test_png_heatmap_and_errors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
