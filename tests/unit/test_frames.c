/* test_frames.c: --frames' times and names (src/frames.h): frame k at N fps
 * is the float --time k/N and --time of the decimal k/N give, and the -o
 * pattern takes exactly one %d or %0Nd.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frames.h"

/* A decimal of k/N that is exact (N a product of 2s and 5s) reads back as
 * the frame's float: strtof rounds the same exact number. */
static void test_frame_time_is_the_decimal(void **state)
{
    (void)state;
    const int fps[] = {1, 2, 4, 5, 8, 10, 20, 25, 40, 50, 100, 125, 1000};
    for (size_t f = 0; f < sizeof fps / sizeof fps[0]; f++)
        for (int k = 0; k < 5000; k += 7) {
            char dec[64];
            long milli = (long)k * (1000 / fps[f]);     /* every fps here divides 1000 */
            snprintf(dec, sizeof dec, "%ld.%03ld", milli / 1000, milli % 1000);
            float want = strtof(dec, NULL);
            if (frame_time(k, fps[f]) != want)
                fail_msg("frame %d at %d fps: %.9g, --time %s gives %.9g", k, fps[f],
                         (double)frame_time(k, fps[f]), dec, (double)want);
        }
    assert_true(frame_time(1, 3) > 0.333333f && frame_time(1, 3) < 0.333334f);
    assert_true(frame_time(0, 24) == 0.0f);
}

static void test_pattern(void **state)
{
    (void)state;
    char why[256], name[64];
    assert_true(frame_pattern_ok("out_%04d.png", why, sizeof why));
    assert_true(frame_pattern_ok("%d.png", why, sizeof why));
    assert_true(frame_pattern_ok("100%%_%03d.exr", why, sizeof why));
    assert_false(frame_pattern_ok("out.png", why, sizeof why));
    assert_non_null(strstr(why, "no %d or %0Nd"));
    assert_false(frame_pattern_ok("a_%d_%d.png", why, sizeof why));
    assert_non_null(strstr(why, "more than one"));
    assert_false(frame_pattern_ok("a_%s.png", why, sizeof why));
    assert_false(frame_pattern_ok("a_%4d.png", why, sizeof why));    /* only %0Nd */
    assert_false(frame_pattern_ok("a_%.png", why, sizeof why));
    assert_true(frame_name("out_%04d.png", 7, name, sizeof name));
    assert_string_equal(name, "out_0007.png");
    assert_true(frame_name("100%%_%d.png", 12345, name, sizeof name));
    assert_string_equal(name, "100%_12345.png");
    assert_true(frame_name("f%02d", 123, name, sizeof name));
    assert_string_equal(name, "f123");
    assert_false(frame_name("%09d.png", 1, name, 8));              /* does not fit */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_time_is_the_decimal),
        cmocka_unit_test(test_pattern),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
