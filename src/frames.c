/* frames.c: frame times and names for --frames (frames.h). */
#include "frames.h"

#include <stdio.h>
#include <string.h>

float frame_time(int k, int fps)
{
    return (float)k / (float)fps;
}

/* The conversion at p (just after a '%'): its width digits in *width
 * (0: none) and its length; 0 when it is not %d or %0Nd. */
static size_t frame_spec(const char *p, int *width)
{
    size_t n = 0;
    *width = 0;
    if (p[0] == '0' && p[1] >= '1' && p[1] <= '9') {
        *width = p[1] - '0';
        n = 2;
    }
    return p[n] == 'd' ? n + 1 : 0;
}

bool frame_pattern_ok(const char *pattern, char *why, size_t whylen)
{
    int found = 0;
    for (const char *p = pattern; *p; p++) {
        if (*p != '%')
            continue;
        if (p[1] == '%') {
            p++;
            continue;
        }
        int width;
        size_t n = frame_spec(p + 1, &width);
        if (n == 0) {
            snprintf(why, whylen, "-o '%s': with --frames the only conversion is %%d or %%0Nd "
                     "(N from 1 to 9) for the frame number, and %%%% for a percent sign", pattern);
            return false;
        }
        found++;
        p += n;
    }
    if (found != 1) {
        snprintf(why, whylen, "-o '%s': --frames needs the frame number in the name, once: "
                 "%s (for example out_%%04d.png)", pattern,
                 found ? "found more than one %d" : "no %d or %0Nd in it");
        return false;
    }
    return true;
}

bool frame_name(const char *pattern, int k, char *out, size_t outlen)
{
    size_t len = 0;
    for (const char *p = pattern; *p; p++) {
        char piece[32];
        const char *add = piece;
        if (*p == '%' && p[1] == '%') {
            strcpy(piece, "%");
            p++;
        } else if (*p == '%') {
            int width;
            size_t n = frame_spec(p + 1, &width);
            if (n == 0)
                return false;
            snprintf(piece, sizeof piece, "%0*d", width, k);
            p += n;
        } else {
            piece[0] = *p;
            piece[1] = 0;
        }
        size_t m = strlen(add);
        if (len + m + 1 > outlen)
            return false;
        memcpy(out + len, add, m);
        len += m;
    }
    if (len >= outlen)
        return false;
    out[len] = 0;
    return true;
}
