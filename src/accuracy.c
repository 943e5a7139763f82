/* accuracy.c: a render's AOVs against the accuracy reference's (accuracy.h). */
#include "accuracy.h"
#include "image.h"
#include "mem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const AccuracyGates accuracy_gates_default = {
    .wrong_pct = 0.2,
    .stuck_pct = 0.1,
    .depth_p99_px = 0.1,
    .normal_p99_deg = 0.1,
    .nonfinite_max = 0,
};

static const double RAD_TO_DEG = 57.295779513082320876798;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y ? 1 : 0;
}

/* Nearest rank: the smallest value with at least 99% of v[0..n) at or below it. */
static double p99(double *v, size_t n)
{
    if (n == 0)
        return 0.0;
    qsort(v, n, sizeof *v, cmp_double);
    size_t rank = (n * 99 + 99) / 100;  /* ceil(0.99 n), >= 1 */
    return v[rank - 1];
}

static bool is_hit(const float *depth, size_t k)
{
    return !(depth[k] == INFINITY);
}

/* a normalised in double; false when it is zero or not finite. */
static bool unit3(const float *a, double out[3])
{
    double l = 0;
    for (int i = 0; i < 3; i++) {
        if (!isfinite(a[i]))
            return false;
        out[i] = a[i];
        l += out[i] * out[i];
    }
    l = sqrt(l);
    if (!(l > 0))
        return false;
    for (int i = 0; i < 3; i++)
        out[i] /= l;
    return true;
}

/* The angle between two normals in degrees; 180 when either is unusable. */
static double angle_deg(const float *a, const float *b)
{
    double u[3], v[3];
    if (!unit3(a, u) || !unit3(b, v))
        return 180.0;
    double c[3] = { u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0] };
    double s = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    return atan2(s, u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) * RAD_TO_DEG;
}

/* Whether pixel (i, j) is away from edges in the reference (accuracy.h). */
static bool away_from_edges(const RenderAov *ref, const double *pts, int W, int H, int i, int j)
{
    if (i < 1 || j < 1 || i >= W - 1 || j >= H - 1)
        return false;
    const double cos_max = cos(ACCURACY_EDGE_MAX_DEG / RAD_TO_DEG);
    const double cos_bend = cos(ACCURACY_EDGE_BEND_DEG / RAD_TO_DEG);
    const double sin_bend = sin(ACCURACY_EDGE_BEND_DEG / RAD_TO_DEG);
    double n[9][3];
    for (int q = 0; q < 9; q++) {       /* q = 3 (dj + 1) + (di + 1); 4 is the centre */
        size_t k = (size_t)(j + q / 3 - 1) * (size_t)W + (size_t)(i + q % 3 - 1);
        if (!isfinite(ref->depth[k]) || !unit3(ref->normal + 3 * k, n[q]))
            return false;
    }
    size_t c = (size_t)j * (size_t)W + (size_t)i;
    const double *nc = n[4], *pc = pts + 3 * c;
    for (int q = 0; q < 9; q++) {
        if (q == 4)
            continue;
        const double *nk = n[q];
        if (nc[0] * nk[0] + nc[1] * nk[1] + nc[2] * nk[2] < cos_max)
            return false;
        /* the opposite pair's mean normal is the centre's on a smooth surface */
        if (q < 4) {
            const double *no = n[8 - q];
            double m[3] = { nk[0] + no[0], nk[1] + no[1], nk[2] + no[2] };
            double ml = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
            if (!(nc[0] * m[0] + nc[1] * m[1] + nc[2] * m[2] >= cos_bend * ml))
                return false;
        }
        /* the chord to the neighbour's point is perpendicular to the mean normal */
        size_t k = (size_t)(j + q / 3 - 1) * (size_t)W + (size_t)(i + q % 3 - 1);
        const double *pk = pts + 3 * k;
        double dp[3] = { pk[0] - pc[0], pk[1] - pc[1], pk[2] - pc[2] };
        double m[3] = { nc[0] + nk[0], nc[1] + nk[1], nc[2] + nk[2] };
        double len = sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]);
        double ml = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        double off = fabs(m[0] * dp[0] + m[1] * dp[1] + m[2] * dp[2]);
        if (!(off <= sin_bend * len * ml))
            return false;
    }
    return true;
}

void accuracy_compare(const Camera *cam, int width, int height, const RenderAov *test,
                      const float *rgb, const RenderAov *ref, AccuracyFigures *out)
{
    memset(out, 0, sizeof *out);
    int W = width > 0 ? width : 0, H = height > 0 ? height : 0;
    size_t n = (size_t)W * (size_t)H;
    out->width = W;
    out->height = H;
    out->pixels = (long)n;
    if (n == 0)
        return;
    double fp = render_footprint(cam, H);
    if (!(fp > 0))
        fp = 1.0;

    if (rgb)
        for (size_t k = 0; k < 3 * n; k++)
            out->nonfinite_rgb += !isfinite(rgb[k]);

    /* the reference's hit points, for the depth-continuity test */
    double *pts = mem_alloc(3 * n * sizeof *pts);
    CameraView view;
    camera_view(cam, W, H, &view);
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            size_t k = (size_t)j * (size_t)W + (size_t)i;
            float o[3], d[3];
            camera_view_ray(&view, (float)i + 0.5f, (float)j + 0.5f, o, d);
            double t = isfinite(ref->depth[k]) ? ref->depth[k] : 0.0;
            for (int a = 0; a < 3; a++)
                pts[3 * k + a] = (double)o[a] + t * (double)d[a];
        }

    double *derr = mem_alloc(n * sizeof *derr);
    double *dsm = mem_alloc(n * sizeof *dsm);
    double *nerr = mem_alloc(n * sizeof *nerr);
    size_t nd = 0, nsm = 0, nn = 0;
    double steps = 0, ref_steps = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            size_t k = (size_t)j * (size_t)W + (size_t)i;
            bool h = is_hit(test->depth, k), hr = is_hit(ref->depth, k);
            out->hits += h;
            out->ref_hits += hr;
            out->wrong += h != hr;
            if (test->stuck)
                out->stuck += test->stuck[k] != 0;
            if (ref->stuck)
                out->ref_stuck += ref->stuck[k] != 0;
            if (test->steps)
                steps += test->steps[k];
            if (ref->steps)
                ref_steps += ref->steps[k];
            if (h) {
                out->nonfinite_depth += !isfinite(test->depth[k]);
                for (int a = 0; a < 3; a++)
                    out->nonfinite_normal += !isfinite(test->normal[3 * k + a]);
            }
            if (!h || !hr)
                continue;
            out->both++;
            float t = test->depth[k], tr = ref->depth[k];
            if (!isfinite(t) || !isfinite(tr))
                continue;               /* counted in nonfinite */
            double e = fabs((double)t - (double)tr) / (fp * fmax((double)tr, 1e-6));
            derr[nd++] = e;
            if (e > out->depth_max_px)
                out->depth_max_px = e;
            if (!away_from_edges(ref, pts, W, H, i, j))
                continue;
            out->smooth++;
            dsm[nsm++] = e;
            double ang = angle_deg(test->normal + 3 * k, ref->normal + 3 * k);
            nerr[nn++] = ang;
            if (ang > out->normal_max_deg)
                out->normal_max_deg = ang;
        }
    out->nonfinite = out->nonfinite_rgb + out->nonfinite_depth + out->nonfinite_normal;
    out->wrong_pct = 100.0 * (double)out->wrong / (double)n;
    out->stuck_pct = 100.0 * (double)out->stuck / (double)n;
    out->depth_p99_px = p99(derr, nd);
    out->depth_smooth_p99_px = p99(dsm, nsm);
    out->normal_p99_deg = p99(nerr, nn);
    out->steps_mean = steps / (double)n;
    out->ref_steps_mean = ref_steps / (double)n;
    mem_free(pts);
    mem_free(derr);
    mem_free(dsm);
    mem_free(nerr);
}

/* Appends to msg (as snprintf would, never past len). */
static void append(char *msg, size_t len, size_t *used, const char *fmt, double v, double lim)
{
    if (!msg || *used >= len)
        return;
    int w = snprintf(msg + *used, len - *used, fmt, *used ? "; " : "", v, lim);
    if (w > 0)
        *used += (size_t)w < len - *used ? (size_t)w : len - *used - 1;
}

int accuracy_check(const AccuracyFigures *f, const AccuracyGates *g, char *msg, size_t msglen)
{
    int failed = 0;
    size_t used = 0;
    if (msg && msglen)
        msg[0] = '\0';
    if (f->nonfinite > g->nonfinite_max) {
        failed++;
        append(msg, msglen, &used, "%snonfinite %.0f (at most %.0f)", (double)f->nonfinite,
               (double)g->nonfinite_max);
    }
    if (!(f->wrong_pct < g->wrong_pct)) {
        failed++;
        append(msg, msglen, &used, "%swrong_pct %.3f (limit %g)", f->wrong_pct, g->wrong_pct);
    }
    if (!(f->stuck_pct < g->stuck_pct)) {
        failed++;
        append(msg, msglen, &used, "%sstuck_pct %.3f (limit %g)", f->stuck_pct, g->stuck_pct);
    }
    if (!(f->depth_p99_px < g->depth_p99_px)) {
        failed++;
        append(msg, msglen, &used, "%sdepth_p99_px %.4g (limit %g)", f->depth_p99_px,
               g->depth_p99_px);
    }
    if (!(f->normal_p99_deg < g->normal_p99_deg)) {
        failed++;
        append(msg, msglen, &used, "%snormal_p99_deg %.4g (limit %g)", f->normal_p99_deg,
               g->normal_p99_deg);
    }
    return failed;
}

int accuracy_format(const AccuracyFigures *f, char *buf, size_t len)
{
    return snprintf(buf, len,
                    "%dx%d wrong %.3f%% stuck %.3f%% depth_p99 %.4gpx (max %.3g, smooth %.4g) "
                    "normal_p99 %.4gdeg (max %.3g, n=%ld) nonfinite %ld "
                    "hits %ld/%ld ref_stuck %ld steps %.1f ref_steps %.1f",
                    f->width, f->height, f->wrong_pct, f->stuck_pct, f->depth_p99_px,
                    f->depth_max_px, f->depth_smooth_p99_px, f->normal_p99_deg, f->normal_max_deg,
                    f->smooth, f->nonfinite, f->hits, f->ref_hits, f->ref_stuck, f->steps_mean,
                    f->ref_steps_mean);
}

unsigned char accuracy_srgb8(float v) { return image_srgb8(v); }

double accuracy_rgb_match(const float *a, const float *b, int width, int height)
{
    if (width <= 0 || height <= 0)
        return 1.0;
    size_t n = (size_t)width * (size_t)height, ok = 0;
    for (size_t k = 0; k < n; k++) {
        bool same = true;
        for (int c = 0; c < 3; c++) {
            int d = (int)accuracy_srgb8(a[3 * k + c]) - (int)accuracy_srgb8(b[3 * k + c]);
            if (d < -1 || d > 1)
                same = false;
        }
        ok += same;
    }
    return (double)ok / (double)n;
}
