/* reference.c: the accuracy reference render (render.h, docs/rendering.md
 * "The reference").
 *
 * What a render is measured against: the centre ray of every pixel, marched
 * in double precision by plain steps d / L (L the scene's declared bound,
 * which the stdlib derives for every operator), to a threshold a thousand
 * times tighter than a pixel, with the sign change bisected when a step
 * lands inside.  A ray that starts inside a solid marches out of it (on
 * -f) to the surface it leaves through, whose normal faces the ray.  A ray that passes within 1e-3 pixel of a surface and then
 * moves away again is a hit at its closest approach.  Normals are central
 * differences in double with a step far below a pixel.
 *
 * The rays of a row are evaluated together (one batch per step), but each
 * follows only the rules above.  It is deliberately separate from
 * render.c's marcher (no cone
 * threshold, no relaxation, no refinement, no clip box, no float path), so
 * that a bug in one does not hide in the other.  It shares only the camera
 * model (camera_ray) and the tape's double evaluator.  Shading is not
 * computed: only depth, normal, steps and stuck.
 */
#include "render.h"

#include "pool.h"

#include <math.h>
#include <pthread.h>
#include <string.h>

enum { REF_MAX_STEPS = 200000, REF_BISECT = 80 };

typedef struct RefJob {
    const Scene *s;
    const RenderSettings *rs;
    RenderAov *aov;
    CameraView view;
    double footprint, lipschitz, max_dist;
    int next_row;
    int y0, y1;                 /* the rows rendered (render_reference_rows) */
    pthread_mutex_t lock;
} RefJob;

static double field_at(const Tape *t, TapeScratch *scr, const double o[3], const double d[3],
                       double s)
{
    double x = o[0] + s * d[0], y = o[1] + s * d[1], z = o[2] + s * d[2], v;
    double *out[1] = { &v };
    tape_eval_double(t, scr, &x, &y, &z, 1, out);
    return v;
}

/* One ray of a row: plain sphere tracing, then (BISECT) the bracket
 * lo (outside) .. hi (inside) halved. */
typedef struct RefRay {
    double o[3], d[3];
    double t, t_prev, d_prev, t_min, d_min, sign, lo, hi, floor_abs;
    int steps, halvings;
    bool bisect, done, stuck, inside;
    double result;                       /* the hit's t, or INFINITY */
} RefRay;

static void ref_start(RefRay *r)
{
    double scale = fmax(fmax(fabs(r->o[0]), fabs(r->o[1])), fmax(fabs(r->o[2]), 1.0));
    r->floor_abs = 1e-13 * scale;
    r->t = r->t_prev = r->t_min = 0;
    r->d_prev = r->d_min = INFINITY;
    r->sign = 1;
    r->steps = r->halvings = 0;
    r->bisect = r->done = r->stuck = r->inside = false;
    r->result = INFINITY;
}

static void ref_end(RefRay *r, double t)
{
    r->done = true;
    r->result = t;
}

/* The update of a ray whose field at r->t is v. */
static void ref_update(const RefJob *job, RefRay *r, double v)
{
    r->steps++;
    if (v != v) {
        ref_end(r, INFINITY);
        return;
    }
    if (r->steps == 1 && v < 0) {
        r->sign = -1;                    /* the ray starts inside a solid: march out of it */
        r->inside = true;
    }
    v *= r->sign;
    if (r->bisect) {
        if (v < 0)
            r->hi = r->t;
        else
            r->lo = r->t;
        if (++r->halvings >= REF_BISECT || r->hi - r->lo <= 1e-7 * job->footprint * r->lo) {
            ref_end(r, r->lo);
            return;
        }
        r->t = 0.5 * (r->lo + r->hi);
        return;
    }
    if (v < 0) {                         /* f(t_prev) > 0 > f(t) */
        r->bisect = true;
        r->lo = r->t_prev;
        r->hi = r->t;
        r->t = 0.5 * (r->lo + r->hi);
        return;
    }
    double px = job->footprint * r->t;
    double tight = fmax(1e-6 * px, r->floor_abs), hit = fmax(1e-3 * px, r->floor_abs);
    if (v < tight) {
        ref_end(r, r->t);
        return;
    }
    if (v < r->d_min) {
        r->d_min = v;
        r->t_min = r->t;
    }
    if (v > r->d_prev && r->d_min < hit) {
        ref_end(r, r->t_min);            /* passed its closest approach within 1e-3 px */
        return;
    }
    if (r->steps >= REF_MAX_STEPS) {
        r->stuck = true;
        ref_end(r, r->d_min < fmax(1e-3 * job->footprint * r->t_min, r->floor_abs) ? r->t_min
                                                                                 : INFINITY);
        return;
    }
    r->t_prev = r->t;
    r->d_prev = v;
    r->t += v / job->lipschitz;
    if (r->t > job->max_dist)
        ref_end(r, INFINITY);
}

/* Marches the rays of one row together (one batched evaluation per step). */
static void ref_march_row(const RefJob *job, TapeScratch *scr, RefRay *rays, int n)
{
    int *act = mem_alloc((size_t)n * sizeof *act);
    double *x = mem_alloc((size_t)n * sizeof *x), *y = mem_alloc((size_t)n * sizeof *y);
    double *z = mem_alloc((size_t)n * sizeof *z), *v = mem_alloc((size_t)n * sizeof *v);
    int nact = 0;
    for (int i = 0; i < n; i++) {
        ref_start(&rays[i]);
        act[nact++] = i;
    }
    while (nact > 0) {
        for (int k = 0; k < nact; k++) {
            const RefRay *r = &rays[act[k]];
            x[k] = r->o[0] + r->t * r->d[0];
            y[k] = r->o[1] + r->t * r->d[1];
            z[k] = r->o[2] + r->t * r->d[2];
        }
        double *out[1] = { v };
        tape_eval_double(job->s->dist, scr, x, y, z, nact, out);
        int keep = 0;
        for (int k = 0; k < nact; k++) {
            RefRay *r = &rays[act[k]];
            ref_update(job, r, v[k]);
            if (!r->done)
                act[keep++] = act[k];
        }
        nact = keep;
    }
    mem_free(act);
    mem_free(x);
    mem_free(y);
    mem_free(z);
    mem_free(v);
}

static void ref_normal(const Tape *tape, TapeScratch *scr, const double p[3], double h, float n[3])
{
    double g[3], len = 0;
    for (int a = 0; a < 3; a++) {
        double q[3] = { p[0], p[1], p[2] }, zero[3] = { 0, 0, 0 };
        q[a] = p[a] + h;
        double f1 = field_at(tape, scr, q, zero, 0);
        q[a] = p[a] - h;
        double f0 = field_at(tape, scr, q, zero, 0);
        g[a] = (f1 - f0) / (2 * h);
        len += g[a] * g[a];
    }
    len = sqrt(len);
    for (int a = 0; a < 3; a++)
        n[a] = len > 0 && isfinite(len) ? (float)(g[a] / len) : 0.0f;
}

static void ref_row(RefJob *job, int j)
{
    const RenderSettings *rs = job->rs;
    RenderAov *av = job->aov;
    RefRay *rays = mem_alloc((size_t)rs->width * sizeof *rays);
    for (int i = 0; i < rs->width; i++) {
        float of[3], df[3];
        camera_view_ray(&job->view, (float)i + 0.5f, (float)j + 0.5f, of, df);
        for (int a = 0; a < 3; a++) {
            rays[i].o[a] = of[a];
            rays[i].d[a] = df[a];
        }
    }
    /* one scratch for the row's march and normals (registers allocated once) */
    TapeScratch *scr = job->s->dist ? tape_scratch_new(job->s->dist) : NULL;
    if (job->s->dist)
        ref_march_row(job, scr, rays, rs->width);
    for (int i = 0; i < rs->width; i++) {
        const RefRay *r = &rays[i];
        double t = job->s->dist ? r->result : INFINITY;
        size_t px = (size_t)(j - job->y0) * rs->width + i;
        float n[3] = { 0, 0, 0 };
        if (isfinite(t)) {
            double p[3], scale = 1;
            for (int a = 0; a < 3; a++) {
                p[a] = r->o[a] + t * r->d[a];
                scale = fmax(scale, fabs(p[a]));
            }
            ref_normal(job->s->dist, scr, p, fmax(1e-3 * job->footprint * fmax(t, 1e-3), 1e-10 * scale), n);
            if (r->inside && n[0] * r->d[0] + n[1] * r->d[1] + n[2] * r->d[2] > 0)
                for (int a = 0; a < 3; a++)
                    n[a] = -n[a];        /* seen from inside: the side facing the ray */
        }
        if (av->depth)
            av->depth[px] = isfinite(t) ? (float)t : INFINITY;
        if (av->normal)
            memcpy(av->normal + 3 * px, n, sizeof n);
        if (av->steps)
            av->steps[px] = job->s->dist ? (float)r->steps : 0.0f;
        if (av->stuck)
            av->stuck[px] = job->s->dist && r->stuck;
    }
    tape_scratch_free(scr);
    mem_free(rays);
}

static void *ref_worker(void *arg)
{
    RefJob *job = arg;
    for (;;) {
        pthread_mutex_lock(&job->lock);
        int j = job->next_row < job->y1 ? job->next_row++ : -1;
        pthread_mutex_unlock(&job->lock);
        if (j < 0)
            return NULL;
        ref_row(job, j);
    }
}

void render_reference(const Scene *scene, const RenderSettings *rs, int threads, RenderAov *aov)
{
    render_reference_rows(scene, rs, threads, 0, rs->height, aov);
}

void render_reference_rows(const Scene *scene, const RenderSettings *rs, int threads, int y0,
                           int y1, RenderAov *aov)
{
    RefJob job;
    memset(&job, 0, sizeof job);
    job.y0 = y0 < 0 ? 0 : y0;
    job.y1 = y1 > rs->height ? rs->height : y1;
    job.next_row = job.y0;
    job.s = scene;
    job.rs = rs;
    camera_view(&scene->camera, rs->width, rs->height, &job.view);
    job.aov = aov;
    job.footprint = render_footprint(&scene->camera, rs->height);
    job.lipschitz = scene->lipschitz >= 1 ? scene->lipschitz : 1.0;
    job.max_dist = rs->max_dist > 0 ? rs->max_dist : 100.0;
    pthread_mutex_init(&job.lock, NULL);
    if (threads <= 0)
        threads = pool_cores();
    if (threads > 64)
        threads = 64;
    pthread_t th[64];
    int started = 0;
    for (int k = 1; k < threads; k++)
        if (pthread_create(&th[started], NULL, ref_worker, &job) == 0)
            started++;
    ref_worker(&job);
    for (int k = 0; k < started; k++)
        pthread_join(th[k], NULL);
    pthread_mutex_destroy(&job.lock);
}
