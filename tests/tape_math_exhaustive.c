/* tape_math_exhaustive.c: every float through src/tape_math.h's sin and
 * cos (|x| < 2^20, where their own reduction is used: 2,466,250,752
 * floats each) and atan (all 2^32 bit patterns), against libm's double
 * function rounded once.  Prints the largest error in ulps and how many
 * results are not the correctly rounded float.  Not part of the suite
 * (a few minutes per function); docs/internals.md, "Math functions",
 * gives its last results.  Build and run from the repository's root:
 *
 *   cc -O2 -march=native -ffp-contract=off -fno-math-errno -fno-trapping-math \
 *      -Isrc -Itests/unit -o /tmp/tme tests/tape_math_exhaustive.c -lm && /tmp/tme
 */
#include "tape_math.h"
#include "test_values.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

int main(void)
{
    static const char *const name[] = { "sin", "cos", "atan" };
    for (int f = 0; f < 3; f++) {
        double max = 0;
        float worst = 0;
        long n = 0, wrong = 0;
        for (uint64_t b = 0; b < 0x100000000ull; b++) {
            uint32_t u = (uint32_t)b;
            float x;
            memcpy(&x, &u, sizeof x);
            if (f < 2 && sdfc_trig_far(x))
                continue;
            float got = f == 0 ? sdfc_sinf(x) : f == 1 ? sdfc_cosf(x) : sdfc_atanf(x);
            double want = f == 0 ? sin((double)x) : f == 1 ? cos((double)x) : atan((double)x);
            double e = ulp_error(got, want);
            n++;
            if (e > max) {
                max = e;
                worst = x;
            }
            if (got != (float)want && !(isnan(got) && isnan(want)))
                wrong++;
        }
        printf("%-4s %ld floats: max %.4f ulp (at %a), %ld not correctly rounded\n", name[f], n,
               max, (double)worst, wrong);
        fflush(stdout);
    }
    return 0;
}
