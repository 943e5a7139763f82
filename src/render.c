/* render.c: the CPU renderer (see render.h).
 *
 * A render is a grid of 16x16 tiles taken by worker threads from a shared
 * counter.  A tile is shaded one sub-pixel sample at a time: its rays form
 * one packet, marched together (every step evaluates the distance tape once
 * for all still-active rays through tape_eval), then normals, materials,
 * shadow rays, AO samples and reflection rays are evaluated in batches for
 * the packet's hits.  Only what the scene declares is done.  Each pixel is
 * a function of its own rays only, and the counters are integers, so the
 * image and the stats are the same for every thread count.
 *
 * Numerics (docs/rendering.md, "Marching", where the guarantees are):
 *   - sphere tracing by relax * |d| / L, with the safe fallback of
 *     over-relaxed sphere tracing: when the ball at the new point and the
 *     ball at the previous point do not overlap (or the sign flipped), go
 *     back to the last safe point, take the plain step and stop relaxing;
 *     a ray whose distance grows is relaxed by 1.8 under the same check;
 *   - within the cone max(eps * footprint * t, eps_floor) of a surface
 *     (footprint the pixel size at unit distance, 2 tan(fov/2) / H) a ray
 *     is near it, not on it: probes along the secant, plain steps and the
 *     sign change bisected decide, to the silhouette threshold
 *     refine * footprint * t, whether the centre ray meets the surface
 *     (the phases MARCH, REFINE, POLISH, BISECT below);
 *   - rays are clipped to the scene's bounding box (padded by the cone at
 *     max_dist) when the scene is bounded: a ray that misses the box costs
 *     no evaluation;
 *   - a ray out of steps looks ahead once more; if that fails it is stuck
 *     (rays.stuck) and shaded as a hit where it stopped when its last d is
 *     within 64 cones and not growing, else as a miss;
 *   - a ray that starts inside a solid marches out of it, on -d;
 *   - a NaN distance ends the ray as a miss; normalize(0) falls back to
 *     facing the ray; every pixel is checked finite;
 *   - a scene whose coordinates outgrow float (needs_double) is marched
 *     and shaded in double: every stage fills double point batches
 *     (Ctx.xd..), evaluated by the float or the double tape.
 * Normals: central differences (6 evaluations), tetrahedron (4), or dual
 * numbers (tape_eval_grad: the exact derivative of the float code, one
 * evaluation), the step h = max(footprint(t) / 2, 4e-5 * max(1, |p|));
 * where the field is far from linear across h, dual numbers again.
 */
#include "render.h"

#include "pool.h"
#include "prune.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

enum { TILE = RENDER_TILE };
/* Rays marched at once: the batch of one pass through the tape. */
enum { MARCH_WINDOW = 256 };
/* Rays whose hits are shaded at a time (shade_hits). */
enum { SHADE_CHUNK = 256 };

enum { EV_PRIMARY, EV_NORMAL, EV_SHADOW, EV_AO, EV_REFLECT, EV_MATERIAL, EV_COUNT };

/* ---- small vector helpers ------------------------------------------------- */

static float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Normalises v; when v is zero or not finite, uses fallback instead. */
static void normalize_or(float v[3], const float fallback[3])
{
    float l = sqrtf(dot3(v, v));
    if (!(l > 0) || !isfinite(l)) {
        memcpy(v, fallback, 3 * sizeof(float));
        return;
    }
    for (int i = 0; i < 3; i++)
        v[i] /= l;
}

/* fmax without the libm call (GCC calls it for its NaN rule, which this
 * keeps: a NaN operand gives the other). */
static inline double maxd(double a, double b) { return ((a < b) | (a != a)) ? b : a; }

static float clampf(float v, float lo, float hi) { return v < lo ? lo : v > hi ? hi : v; }

/* ---- camera --------------------------------------------------------------- */

void camera_view(const Camera *cam, int width, int height, CameraView *v)
{
    camera_basis(cam, v->fw, v->rt, v->up);
    v->tf = camera_tan_half_fov(cam);
    v->w = width > 0 ? width : 1;
    v->h = height > 0 ? height : 1;
    memcpy(v->from, cam->from, sizeof v->from);
}

/* One loop over the rays, which the compiler vectorises (render.o is built
 * with the dynamic cost model; cloned per instruction set as
 * src/tape_ops.inc's loops are): camera_normalize's arithmetic, with its
 * fallback (a direction of zero or infinite length stays as it is) as a
 * select. */
SDFC_CLONES
static void view_rays(const CameraView *v, int n, const float *px, const float *py, float *dir)
{
    const double w = v->w, h = v->h, tf = v->tf, aspect = v->w / v->h;
    for (int k = 0; k < n; k++) {
        double x = (2.0 * px[k] / w - 1.0) * aspect * tf;
        double y = (1.0 - 2.0 * py[k] / h) * tf;
        double d0 = v->fw[0] + x * v->rt[0] + y * v->up[0];
        double d1 = v->fw[1] + x * v->rt[1] + y * v->up[1];
        double d2 = v->fw[2] + x * v->rt[2] + y * v->up[2];
        double l = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        bool ok = l > 0 && l < INFINITY;
        double s = ok ? l : 1.0;
        dir[3 * k] = (float)(d0 / s);
        dir[3 * k + 1] = (float)(d1 / s);
        dir[3 * k + 2] = (float)(d2 / s);
    }
}

void camera_view_rays(const CameraView *v, int n, const float *px, const float *py, float *dir)
{
    view_rays(v, n, px, py, dir);        /* static: see tape.c's eval_grad */
}

void camera_view_ray(const CameraView *v, float px, float py, float origin[3], float dir[3])
{
    camera_view_rays(v, 1, &px, &py, dir);
    for (int i = 0; i < 3; i++)
        origin[i] = v->from[i];
}

void camera_ray(const Camera *cam, int width, int height, float px, float py,
                float origin[3], float dir[3])
{
    CameraView v;
    camera_view(cam, width, height, &v);
    camera_view_ray(&v, px, py, origin, dir);
}

/* Size of a pixel at unit distance along the view. */
static float pixel_footprint(const Camera *cam, int height)
{
    return (float)(2.0 * camera_tan_half_fov(cam) / (height > 0 ? height : 1));
}

float render_footprint(const Camera *cam, int height) { return pixel_footprint(cam, height); }

MarchParams march_params(const Scene *s, const RenderSettings *given)
{
    RenderSettings rs = settings_resolved(given);
    MarchParams mp;
    mp.footprint = pixel_footprint(&s->camera, rs.height);
    mp.eps = rs.eps * mp.footprint;
    /* refine < 0: off (hit at the cone threshold) */
    float refine_px = rs.refine < 0 ? rs.eps : rs.refine;
    mp.eps_refine = refine_px < rs.eps ? refine_px * mp.footprint : 0.0f;
    mp.eps_floor = rs.eps_floor;
    mp.relax = rs.relax;
    mp.max_dist = rs.max_dist;
    mp.lipschitz = s->lipschitz >= 1 ? s->lipschitz : 1.0f;
    mp.max_steps = rs.max_steps;
    mp.camera_inside = false;
    return mp;
}

/* The field at the camera, in double. */
static double camera_field(const Scene *s)
{
    double x = s->camera.from[0], y = s->camera.from[1], z = s->camera.from[2], d;
    double *out[1] = { &d };
    tape_eval_double(s->dist, NULL, &x, &y, &z, 1, out);
    return d;
}

bool camera_inside(const Scene *s)
{
    return s->dist && camera_field(s) < 0;
}

/* Whether float runs out for this scene: its coordinates are so large
 * that one float ulp of them is more than 1/100 of a pixel at the nearest
 * surface (the camera's distance to the scene, from d_camera, the field at
 * the camera).  Such a scene is marched and shaded in double
 * (docs/rendering.md, "Far from the origin"). */
static bool needs_double(const Scene *s, float footprint, double d_camera)
{
    double m = 1;
    float lo[3], hi[3];
    bool bounded = scene_bounds(s, lo, hi);
    for (int i = 0; i < 3; i++) {
        m = maxd(m, fabs((double)s->camera.from[i]));
        if (bounded)
            m = maxd(m, maxd(fabs((double)lo[i]), fabs((double)hi[i])));
    }
    double near = fabs(d_camera) / (s->lipschitz >= 1 ? s->lipschitz : 1.0);
    if (!(near > 1e-3))
        near = 1e-3;
    return m * 0x1p-24 > 0.01 * footprint * near;
}

/* ---- per-thread context ------------------------------------------------------ */

/* The order of the overshoot points a render reports: the least by x, then
 * y, then z, so that the one it names does not depend on which thread
 * took which tile. */
static bool point_before(const double a[3], const double b[3])
{
    for (int i = 0; i < 3; i++)
        if (a[i] != b[i])
            return a[i] < b[i];
    return false;
}

typedef struct Counters {
    uint64_t evals[EV_COUNT];
    uint64_t rays, steps, stuck;
    uint64_t overshoot;                  /* plain steps that crossed the surface by > a pixel */
    double overshoot_p[3];               /* the least such point (point_before) */
    uint64_t *hist;                      /* primary rays by step count, max_steps + 1 bins */
} Counters;

/* Per ray of the primary packet of a tile, for the AOVs. */
typedef struct PrimaryRec {
    float depth[TILE * TILE], normal[TILE * TILE * 3], steps[TILE * TILE];
    unsigned char stuck[TILE * TILE];
} PrimaryRec;

typedef struct Ctx {
    const Scene *scene;
    const RenderSettings *rs;
    const Tape *dist;
    MarchParams mp;
    float footprint;
    bool dbl;                            /* evaluate in double (rs->double_precision or far scene) */
    bool clip;                           /* rays clipped to the box */
    double box_lo[3], box_hi[3];
    TapeScratch *ds, *ms;
    const Tape *mtape;                   /* what rays march by: Scene.step, else dist */
    TapeScratch *mscr;
    MarchParams mpm;                     /* mp with the L of mtape */
    Counters c;
    PrimaryRec *rec;                     /* NULL: no AOVs wanted */
    float *x, *y, *z, *v;                /* float point batch */
    int cap;
    double *xd, *yd, *zd, *vd;           /* the batch in double: every stage fills these */
    int capd;
    Stack *stk;                          /* per-packet buffers, reused from packet to packet */
    PruneCache *pdist, *pstep;           /* pruned dist and step tapes (NULL: --no-prune) */
    PruneStats ps;                       /* the unpruned evaluations' share of prune.* */
} Ctx;

/* n zeroed bytes from the thread's stack (released by the caller's mark). */
static void *salloc(Ctx *c, size_t n) { return stack_alloc(c->stk, n); }

/* The buffers of a Ctx (the point batches and the stack). */
static void ctx_buffers_free(Ctx *c)
{
    mem_free(c->x);
    mem_free(c->y);
    mem_free(c->z);
    mem_free(c->v);
    mem_free(c->xd);
    mem_free(c->yd);
    mem_free(c->zd);
    mem_free(c->vd);
    stack_free(c->stk);
}

static void ensure_points(Ctx *c, int n)
{
    if (n <= c->cap)
        return;
    int cap = c->cap ? c->cap : 256;
    while (cap < n)
        cap *= 2;
    c->x = mem_realloc(c->x, (size_t)cap * sizeof(float));
    c->y = mem_realloc(c->y, (size_t)cap * sizeof(float));
    c->z = mem_realloc(c->z, (size_t)cap * sizeof(float));
    c->v = mem_realloc(c->v, (size_t)cap * sizeof(float));
    c->cap = cap;
}

static void ensure_points_d(Ctx *c, int n)
{
    if (n <= c->capd)
        return;
    int cap = c->capd ? c->capd : 256;
    while (cap < n)
        cap *= 2;
    c->xd = mem_realloc(c->xd, (size_t)cap * sizeof(double));
    c->yd = mem_realloc(c->yd, (size_t)cap * sizeof(double));
    c->zd = mem_realloc(c->zd, (size_t)cap * sizeof(double));
    c->vd = mem_realloc(c->vd, (size_t)cap * sizeof(double));
    c->capd = cap;
}

/* Field t (scratch scr) at c->xd/yd/zd[0..n) into c->vd, counted under
 * purpose: in double when c->dbl, else on the float tape (points rounded
 * to float). */
static void eval_field(Ctx *c, const Tape *t, TapeScratch *scr, int n, int purpose, int *hint)
{
    if (n <= 0)
        return;
    if (c->dbl) {
        double *outs[1] = { c->vd };
        tape_eval_double(t, scr, c->xd, c->yd, c->zd, n, outs);
    } else {
        ensure_points(c, n);
        for (int i = 0; i < n; i++) {
            c->x[i] = (float)c->xd[i];
            c->y[i] = (float)c->yd[i];
            c->z[i] = (float)c->zd[i];
        }
        const Scene *s = c->scene;
        TapeNativeFn native = !s ? NULL : t == s->dist ? s->native_dist
                            : t == s->step ? s->native_step : NULL;
        PruneCache *pc = native || c->dbl ? NULL : t == c->dist ? c->pdist
                       : t == c->mtape ? c->pstep : NULL;
        /* the machine code (mcode.h) where the tape is not pruned */
        TapeNativeFn mcode = native || !s || prune_active(pc) ? NULL
                           : t == s->dist ? s->mcode_dist : t == s->step ? s->mcode_step : NULL;
        if (native) {
            native(c->x, c->y, c->z, n, c->v);
        } else if (mcode) {
            prune_stats_whole(&c->ps, t, n);
            mcode(c->x, c->y, c->z, n, c->v);
        } else if (pc) {
            prune_eval(pc, scr, c->x, c->y, c->z, n, c->v, hint);
        } else {
            if (t == c->dist || t == c->mtape)
                prune_stats_whole(&c->ps, t, n);
            float *out[1] = { c->v };
            tape_eval(t, scr, c->x, c->y, c->z, n, out);
        }
        for (int i = 0; i < n; i++)
            c->vd[i] = c->v[i];
    }
    c->c.evals[purpose] += (uint64_t)n;
}

/* The scene's distance (normals, shadows, AO). */
static void eval_points(Ctx *c, int n, int purpose) { eval_field(c, c->dist, c->ds, n, purpose, NULL); }

static void set_point(Ctx *c, int k, const double o[3], const float d[3], double t)
{
    c->xd[k] = o[0] + t * d[0];
    c->yd[k] = o[1] + t * d[1];
    c->zd[k] = o[2] + t * d[2];
}

static void ctx_init(Ctx *c, const Scene *s, const Tape *dist, const RenderSettings *rs,
                     const MarchParams *mp)
{
    memset(c, 0, sizeof *c);
    c->scene = s;
    c->rs = rs;
    c->dist = dist;
    c->mp = *mp;
    c->footprint = mp->footprint > 0 ? mp->footprint : mp->eps;
    c->ds = tape_scratch_new(dist);
    c->stk = stack_new();
    c->mtape = dist;
    c->mscr = c->ds;
    c->mpm = *mp;
    if (s && s->step) {                  /* march by the step field, 1-Lipschitz */
        c->mtape = s->step;
        c->mscr = tape_scratch_new(s->step);
        c->mpm.lipschitz = 1;
    }
    if (s && s->has_material && s->mat)
        c->ms = tape_scratch_new(s->mat);
    float blo[3], bhi[3];
    if (s && scene_bounds(s, blo, bhi)) {
        double pad = maxd((double)mp->eps * mp->max_dist, mp->eps_floor) * 2.0 + 1e-4;
        c->clip = true;
        for (int i = 0; i < 3; i++) {
            double ext = maxd(fabs((double)blo[i]), fabs((double)bhi[i]));
            c->box_lo[i] = blo[i] - pad - ext * 1e-5;
            c->box_hi[i] = bhi[i] + pad + ext * 1e-5;
        }
    }
    if (s && !rs->no_prune) {
        /* the cells' root: the clip box, or as far as a ray reaches */
        float lo[3], hi[3];
        for (int i = 0; i < 3; i++) {
            double reach = (double)mp->max_dist * 1.01 + 1;
            lo[i] = (float)(c->clip ? c->box_lo[i] : (double)s->camera.from[i] - reach);
            hi[i] = (float)(c->clip ? c->box_hi[i] : (double)s->camera.from[i] + reach);
        }
        c->pdist = prune_cache_new(dist, lo, hi, s->camera.from, c->footprint);
        if (c->mtape != dist)
            c->pstep = prune_cache_new(c->mtape, lo, hi, s->camera.from, c->footprint);
        /* cells' tapes as machine code where the whole tapes are (main.c) */
        prune_use_mcode(c->pdist, dist == s->dist && s->mcode_dist && !s->native_dist);
        if (c->pstep)
            prune_use_mcode(c->pstep, s->mcode_step && !s->native_step);
    }
}

static void ctx_free(Ctx *c)
{
    if (c->mscr != c->ds)
        tape_scratch_free(c->mscr);
    tape_scratch_free(c->ds);
    tape_scratch_free(c->ms);
    prune_cache_free(c->pdist);
    prune_cache_free(c->pstep);
    ctx_buffers_free(c);
    mem_free(c->c.hist);
    mem_free(c->rec);
}

/* One axis of clip_rays: narrows [*lo, *hi] to the slab [blo, bhi] of a
 * ray from o along d; where d is 0, the whole line or (*out) nothing. */
static inline void clip_slab(double blo, double bhi, double o, double d, double *lo, double *hi,
                             int *out)
{
    double a = (blo - o) / d, b = (bhi - o) / d;
    double near = a > b ? b : a, far = a > b ? a : b;
    int flat = d == 0;
    *out |= flat & ((o < blo) | (o > bhi));
    near = flat ? -INFINITY : near;
    far = flat ? INFINITY : far;
    *lo = near > *lo ? near : *lo;
    *hi = far < *hi ? far : *hi;
}

/* [t0[k], t1[k]] of ray k < n inside the clip box (t1 given as the
 * ray's end), t0[k] = +inf when it misses: one branch-free loop the
 * compiler vectorises. */
SDFC_CLONES
static void clip_rays(const double box_lo[3], const double box_hi[3], int n, const double *o,
                      const float *d, double *t0, double *t1)
{
    const double l0 = box_lo[0], l1 = box_lo[1], l2 = box_lo[2];
    const double h0 = box_hi[0], h1 = box_hi[1], h2 = box_hi[2];
    for (int k = 0; k < n; k++) {
        double lo = 0, hi = t1[k];
        int out = 0;
        clip_slab(l0, h0, o[3 * k], d[3 * k], &lo, &hi, &out);
        clip_slab(l1, h1, o[3 * k + 1], d[3 * k + 1], &lo, &hi, &out);
        clip_slab(l2, h2, o[3 * k + 2], d[3 * k + 2], &lo, &hi, &out);
        int miss = out | !(lo <= hi);
        t0[k] = miss ? INFINITY : lo;
        t1[k] = miss ? t1[k] : hi;
    }
}

/* The span [t0[i], t1[i]] of each of a packet's n rays: from 0 to its end
 * (tmax[i], or tend for all when tmax is NULL), clipped to the box when
 * the scene is bounded; t0[i] = +inf for a ray that misses it.  The
 * arrays come from the thread's stack. */
static void packet_spans(Ctx *c, int n, const double *o, const float *d, const float *tmax,
                         double tend, double **t0, double **t1)
{
    *t0 = salloc(c, (size_t)n * sizeof **t0);
    *t1 = salloc(c, (size_t)n * sizeof **t1);
    for (int i = 0; i < n; i++)
        (*t1)[i] = tmax ? tmax[i] : tend;
    if (c->clip)
        clip_rays(c->box_lo, c->box_hi, n, o, d, *t0, *t1);
}

/* ---- the packet marcher -------------------------------------------------------- */

typedef struct MarchOut {
    MarchOutcome outcome;
    double t;
    int steps;
    float d;                             /* the last distance */
    float d_prev;                        /* the one before it */
    bool overshoot;                      /* a plain step crossed the surface by > eps */
    float sign;                          /* d and d_prev are the field times this */
} MarchOut;

/* The phases of a ray (docs/rendering.md, "Marching"):
 *   MARCH   sphere tracing, relaxed by omega, until d < the cone threshold;
 *   REFINE  plain steps until d < the silhouette threshold (a hit) or d
 *           grows past the cone again (the ray passed the silhouette: MARCH);
 *   POLISH  from a hit at d > 0, secant probes ahead for the crossing;
 *   BISECT  a bracket lo (d > 0), hi (d < 0) narrowed by regula falsi. */
typedef enum { PH_MARCH, PH_REFINE, PH_POLISH, PH_BISECT } Phase;

enum { POLISH_EVALS = 6, BISECT_EVALS = 24, REFINE_STEPS = 64 };

/* The over-relaxation of a ray whose distance grows. */
static const double BOOST = 1.8, GLIDE = 1.9;

/* What a POLISH started from: a ray within the cone but not yet the
 * silhouette threshold; a hit (depth only); the rescue at the step limit. */
enum { POL_CONE, POL_HIT, POL_RESCUE };

typedef struct RayState {
    double t, t_prev, r_prev, step, omega, tmax;
    double d_prev;                       /* distance at t_prev (MARCH/REFINE/POLISH) */
    double lo, hi, d_lo, d_hi;           /* BISECT bracket */
    int side;                            /* Illinois: which end moved last */
    int steps, extra;                    /* evaluations; those of POLISH/BISECT */
    int mode;                            /* POLISH: POL_CONE, POL_HIT or POL_RESCUE */
    double sign;                         /* -1 when the ray started inside a solid */
    int refine_steps;                    /* plain steps in REFINE */
    bool boosted;                        /* the last step was boosted or glided */
    bool glide_failed;                   /* the last boost or glide failed: a plain step now */
    Phase phase;
} RayState;

/* max(eps t, eps_floor, 1e-30), the floor's two terms first: max is
 * associative, and a NaN eps t gives the other operand either way, so
 * this is the same value for every t; and in march_fast_steps' loop the
 * floor's maximum stays outside (a NaN test of the loop-invariant floor
 * inside the loop kept GCC from vectorising it). */
static inline double cone_thr(const MarchParams *mp, double t)
{
    return maxd((double)mp->eps * t, maxd((double)mp->eps_floor, 1e-30));
}

static double refine_thr(const MarchParams *mp, double t)
{
    return maxd(maxd((double)mp->eps_refine * t, (double)mp->eps_floor), 1e-30);
}

/* Close enough to stop refining: a thousandth of the silhouette
 * threshold, or a tenth of the absolute floor (float rounding). */
static double done_thr(const MarchParams *mp, double t)
{
    return maxd(refine_thr(mp, t) * 1e-3, (double)mp->eps_floor * 0.1);
}

static bool finish(MarchOut *out, MarchOutcome oc, double t)
{
    out->outcome = oc;
    out->t = t;
    return true;
}

/* Starts the bracket [lo, hi] (d_lo > 0 > d_hi); the next point to look at
 * is the regula-falsi estimate of the crossing. */
static void start_bisect(RayState *st, double lo, double d_lo, double hi, double d_hi)
{
    st->phase = PH_BISECT;
    st->lo = lo, st->d_lo = d_lo, st->hi = hi, st->d_hi = d_hi;
    st->side = 0;
    double f = d_lo / (d_lo - d_hi);
    st->t = lo + (hi - lo) * (f == f ? fmin(maxd(f, 0.01), 0.99) : 0.5);
}

/* Looks ahead from st->t (distance d > 0) for the crossing, along the
 * secant of the last two samples (exact for a plane, so a grazing ray does
 * not creep): the next point to evaluate.  At least two safe steps, at
 * most 256. */
static void probe_ahead(const MarchParams *mp, RayState *st, double d)
{
    double r = d / mp->lipschitz, ahead = 2 * r;
    if (st->d_prev > d && st->t > st->t_prev) {
        double s = d * (st->t - st->t_prev) / (st->d_prev - d) * 1.05;
        if (s > ahead)
            ahead = s;
    }
    if (ahead > 256 * r)
        ahead = 256 * r;
    st->t_prev = st->t;
    st->d_prev = d;
    st->t += ahead;
    if (st->t > st->tmax && st->t_prev < st->tmax)
        st->t = st->tmax;                /* look at the end of the ray, not past it */
}

/* Starts POLISH in the given mode from st->t, where the distance is d. */
static bool start_polish(const MarchParams *mp, RayState *st, double d, int mode, MarchOut *out)
{
    if (d < done_thr(mp, st->t))
        return finish(out, MARCH_HIT, st->t);
    st->phase = PH_POLISH;
    st->mode = mode;
    st->extra = 0;
    probe_ahead(mp, st, d);
    return false;
}

/* Back to plain steps from (t_prev, d_prev): a probe found nothing closer. */
static bool resume_refine(const MarchParams *mp, RayState *st, double t, double d)
{
    st->phase = PH_REFINE;
    st->omega = 1;
    st->t_prev = t;
    st->d_prev = d;
    st->r_prev = d / mp->lipschitz;
    st->step = st->r_prev;
    st->t = t + st->r_prev;
    return false;
}

static bool polish_update(const MarchParams *mp, RayState *st, double d, MarchOut *out)
{
    st->extra++;
    if (d < 0 && -d < done_thr(mp, st->t))
        return finish(out, MARCH_HIT, st->t);      /* on the surface, to rounding */
    if (d < 0) {                         /* crossed: bracket it */
        start_bisect(st, st->t_prev, st->d_prev, st->t, d);
        return false;
    }
    /* The probe may have leapt over a feature thinner than its step: it
     * counts only when the balls free of surface around the two points
     * cover the step (as for over-relaxation).  The rescue at the step
     * limit is a best guess either way. */
    bool covered = (st->d_prev + d) / mp->lipschitz >= (st->t - st->t_prev) * (1 - 1e-6);
    bool closer = d < st->d_prev && st->t <= st->tmax && (covered || st->mode == POL_RESCUE);
    if (closer && st->t >= st->tmax)
        /* the probe reached the end of the ray still outside and closing
         * in: the crossing lies beyond max_dist */
        return finish(out, MARCH_MISS_FAR, st->tmax);
    if (!closer) {
        /* nothing ahead: a hit stays where it was; a cone candidate creeps
         * on by plain steps; the rescue at the step limit gives up */
        if (st->mode == POL_CONE)
            return resume_refine(mp, st, st->t_prev, st->d_prev);
        return finish(out, st->mode == POL_HIT ? MARCH_HIT : MARCH_MISS_STEPS, st->t_prev);
    }
    if (d < refine_thr(mp, st->t))
        st->mode = POL_HIT;              /* within the silhouette threshold: a hit */
    if (d < done_thr(mp, st->t))
        return finish(out, MARCH_HIT, st->t);
    if (st->extra >= POLISH_EVALS) {
        if (st->mode == POL_CONE)
            return resume_refine(mp, st, st->t, d);
        return finish(out, st->mode == POL_HIT ? MARCH_HIT : MARCH_MISS_STEPS, st->t);
    }
    probe_ahead(mp, st, d);
    return false;
}

static bool bisect_update(const MarchParams *mp, RayState *st, double d, MarchOut *out)
{
    st->extra++;
    if (fabs(d) < done_thr(mp, st->t))
        return finish(out, MARCH_HIT, st->t);
    if (d < 0) {
        st->hi = st->t, st->d_hi = d;
        if (st->side == -1)
            st->d_lo *= 0.5;             /* Illinois: keep the estimate moving */
        st->side = -1;
    } else {
        st->lo = st->t, st->d_lo = d;
        if (st->side == 1)
            st->d_hi *= 0.5;
        st->side = 1;
    }
    double width = st->hi - st->lo;
    if (width < 1e-3 * (double)mp->footprint * st->t || width <= 0 || st->extra >= BISECT_EVALS)
        return finish(out, MARCH_HIT, st->lo);
    double f = st->d_lo / (st->d_lo - st->d_hi);
    st->t = st->lo + width * (f == f ? fmin(maxd(f, 0.001), 0.999) : 0.5);
    return false;
}

/* One evaluation's update of a ray whose distance at st->t is d; returns
 * true when the ray is finished (outcome in out). */
static bool march_update(const MarchParams *mp, RayState *st, double d, MarchOut *out)
{
    st->steps++;
    if (d != d)                          /* NaN: nothing sensible to follow */
        return finish(out, MARCH_MISS_FAR, st->t);
    if (st->steps == 1 && d < 0)
        st->sign = -1;                   /* the ray starts inside a solid: march out of it */
    d *= st->sign;
    out->sign = (float)st->sign;
    out->d_prev = out->d;
    out->d = (float)d;
    if (st->phase == PH_POLISH)
        return polish_update(mp, st, d, out);
    if (st->phase == PH_BISECT)
        return bisect_update(mp, st, d, out);
    double r = fabs(d) / mp->lipschitz;
    bool relaxed = st->step > st->r_prev * (1 + 1e-12);
    if (relaxed && (r + st->r_prev < st->step || d < 0)) {
        /* the balls do not overlap: back to the last safe point, plain step
         * (after a boost or a glide, for this step only; after the user's
         * over-relaxation, for the rest of the ray) */
        if (st->boosted)
            st->glide_failed = true;
        else
            st->omega = 1;
        st->step = st->r_prev;
        st->t = st->t_prev + st->r_prev;
    } else if (d < 0 && -d < done_thr(mp, st->t)) {
        return finish(out, MARCH_HIT, st->t);      /* on the surface, to rounding */
    } else if (d < 0) {
        /* a plain step from t_prev (d > 0) landed inside: the crossing is
         * in between.  Deeper than the cone means the field broke its bound. */
        if (-d > cone_thr(mp, st->t) * mp->lipschitz)
            out->overshoot = true;
        start_bisect(st, st->t_prev, st->d_prev, st->t, d);
        return false;
    } else {
        double thr = cone_thr(mp, st->t);
        if (d < thr && mp->eps_refine <= 0)
            return finish(out, MARCH_HIT, st->t);
        if (d < refine_thr(mp, st->t))
            return start_polish(mp, st, d, POL_HIT, out);
        if (st->phase == PH_MARCH && d < thr)
            return start_polish(mp, st, d, POL_CONE, out);
        if (st->phase == PH_REFINE && d > thr) {
            st->phase = PH_MARCH;        /* passed the silhouette: march on */
            st->refine_steps = 0;
        }
        if (st->phase == PH_REFINE) {
            if (++st->refine_steps % 8 == 0 && d < st->d_prev)
                /* creeping along a surface at a grazing angle: look ahead
                 * along the secant again */
                return start_polish(mp, st, d, POL_CONE, out);
        }
        if (st->steps >= mp->max_steps + (st->phase == PH_REFINE ? REFINE_STEPS : 0)) {
            /* Out of steps (a grazing ray creeping along a floor): one
             * last look ahead along the secant of the last two samples when
             * the ray is closing in on a surface; a crossing found there is
             * a hit, else the ray is stuck. */
            if (mp->eps_refine > 0 && d < st->d_prev && d < 64.0 * thr)
                return start_polish(mp, st, d, POL_RESCUE, out);
            return finish(out, MARCH_MISS_STEPS, st->t);
        }
        /* a ray whose distance grows is leaving the geometry (a ray above
         * the horizon, parallel to a floor): longer steps, checked as
         * over-relaxed ones are, until a check fails */
        double omega = st->omega;
        if (!st->glide_failed && d > st->d_prev && omega < BOOST)
            omega = BOOST;
        /* refining beside a silhouette, where d hardly changes from step to
         * step (a ray passing a surface closely): glide, relaxed by 1.9
         * under the same check; a failed check costs one plain step */
        if (st->phase == PH_REFINE && !st->glide_failed && d >= 0.8 * st->d_prev)
            omega = maxd(omega, GLIDE);
        st->boosted = omega > st->omega;
        st->glide_failed = false;
        st->t_prev = st->t;
        st->d_prev = d;
        st->r_prev = r;
        st->step = omega * r;
        st->t += st->step;
        if (st->t > st->tmax) {
            if (omega > 1 && st->t_prev + r < st->tmax) {
                st->omega = 1;           /* do not leap over the end unchecked */
                st->step = r;
                st->t = st->t_prev + r;
            } else {
                return finish(out, MARCH_MISS_FAR, st->tmax);
            }
        }
        return false;
    }
    if (st->steps >= mp->max_steps)
        return finish(out, MARCH_MISS_STEPS, st->t);
    return false;
}

/* The rays being marched, by slot (0..nact-1), structure of arrays: what
 * a plain MARCH step reads and writes, so that march_fast_steps can do
 * those steps for a whole batch in one loop the compiler vectorises (rows
 * of one array, which the compiler knows do not overlap).  A ray's
 * RayState and MarchOut hold the rest, and are brought up to date
 * (slot_to_state) before march_update takes any other step. */
enum { SL_OX, SL_OY, SL_OZ, SL_DX, SL_DY, SL_DZ, SL_T, SL_T_PREV, SL_R_PREV, SL_STEP, SL_OMEGA,
       SL_TMAX, SL_D_PREV, SL_OUT_D, SL_OUT_D_PREV, SL_STEPS, SL_FAST, SL_GLIDE_FAILED, SL_BOOSTED,
       SL_NDBL };
/* All doubles, so that the loop has one width: OUT_D, OUT_D_PREV are
 * MarchOut.d and d_prev (floats), STEPS a count, FAST (1: in MARCH,
 * marching forwards, not traced), GLIDE_FAILED and BOOSTED 0 or 1. */
typedef struct Slots {
    double v[SL_NDBL][MARCH_WINDOW];
    int ray[MARCH_WINDOW];               /* the ray's index in the packet */
    int cell[MARCH_WINDOW];              /* its last point's cell (prune_eval's hint) */
} Slots;

/* Slot j takes slot k's ray. */
static void slots_move(Slots *sl, int j, int k)
{
    for (int f = 0; f < SL_NDBL; f++)
        sl->v[f][j] = sl->v[f][k];
    sl->ray[j] = sl->ray[k];
    sl->cell[j] = sl->cell[k];
}

static void state_to_slot(Slots *sl, int k, const RayState *st, const MarchOut *out, bool trace)
{
    sl->v[SL_FAST][k] = !trace && st->phase == PH_MARCH && st->sign == 1;
    sl->v[SL_STEPS][k] = st->steps;
    sl->v[SL_GLIDE_FAILED][k] = st->glide_failed;
    sl->v[SL_BOOSTED][k] = st->boosted;
    sl->v[SL_T][k] = st->t, sl->v[SL_T_PREV][k] = st->t_prev, sl->v[SL_R_PREV][k] = st->r_prev;
    sl->v[SL_STEP][k] = st->step, sl->v[SL_OMEGA][k] = st->omega, sl->v[SL_TMAX][k] = st->tmax;
    sl->v[SL_D_PREV][k] = st->d_prev;
    sl->v[SL_OUT_D][k] = out->d, sl->v[SL_OUT_D_PREV][k] = out->d_prev;
}

static void slot_to_state(const Slots *sl, int k, RayState *st, MarchOut *out)
{
    st->steps = (int)sl->v[SL_STEPS][k];
    st->glide_failed = sl->v[SL_GLIDE_FAILED][k] != 0;
    st->boosted = sl->v[SL_BOOSTED][k] != 0;
    st->t = sl->v[SL_T][k], st->t_prev = sl->v[SL_T_PREV][k], st->r_prev = sl->v[SL_R_PREV][k];
    st->step = sl->v[SL_STEP][k], st->omega = sl->v[SL_OMEGA][k], st->tmax = sl->v[SL_TMAX][k];
    st->d_prev = sl->v[SL_D_PREV][k];
    out->d = (float)sl->v[SL_OUT_D][k], out->d_prev = (float)sl->v[SL_OUT_D_PREV][k];
}

/* march_update's plain MARCH step, for every slot where it is what
 * march_update would do with distance d[k]: d >= 0 (not NaN), the
 * over-relaxation check passes, d is at least the cone threshold (so at
 * least the silhouette one), steps remain and the new t is within tmax.
 * Those slots take the step, bit for bit as march_update takes it, and
 * ok[k] is 1; the others are left as they were for march_update. */
SDFC_CLONES
static void march_fast_steps(const MarchParams *mp, Slots *restrict sl, int n,
                             const double *restrict d, int *restrict ok)
{
    const double L = mp->lipschitz;
    const double max_steps = mp->max_steps;
    double (*v)[MARCH_WINDOW] = sl->v;
    for (int k = 0; k < n; k++) {
        double dk = d[k], t = v[SL_T][k], step = v[SL_STEP][k];
        double r_prev = v[SL_R_PREV][k], d_prev = v[SL_D_PREV][k], omega0 = v[SL_OMEGA][k];
        double r = fabs(dk) / L;
        bool relaxed = step > r_prev * (1 + 1e-12);
        double thr = cone_thr(mp, t);
        bool glide_failed = v[SL_GLIDE_FAILED][k] != 0;
        double omega = (!glide_failed & (dk > d_prev) & (omega0 < BOOST)) ? BOOST : omega0;
        double stp = omega * r, tn = t + stp;
        double steps = v[SL_STEPS][k] + 1;
        bool fast = (v[SL_FAST][k] != 0) & (dk >= 0) & !(relaxed & (r + r_prev < step))
                  & !(dk < thr) & (steps < max_steps) & !(tn > v[SL_TMAX][k]);
        ok[k] = fast;
        v[SL_T][k] = fast ? tn : t;
        v[SL_T_PREV][k] = fast ? t : v[SL_T_PREV][k];
        v[SL_D_PREV][k] = fast ? dk : d_prev;
        v[SL_R_PREV][k] = fast ? r : r_prev;
        v[SL_STEP][k] = fast ? stp : step;
        v[SL_STEPS][k] = fast ? steps : v[SL_STEPS][k];
        v[SL_BOOSTED][k] = fast ? (omega > omega0 ? 1.0 : 0.0) : v[SL_BOOSTED][k];
        v[SL_GLIDE_FAILED][k] = fast ? 0.0 : v[SL_GLIDE_FAILED][k];
        v[SL_OUT_D_PREV][k] = fast ? v[SL_OUT_D][k] : v[SL_OUT_D_PREV][k];
        v[SL_OUT_D][k] = fast ? (double)(float)dk : v[SL_OUT_D][k];
    }
}

/* The points of slots 0..n-1. */
SDFC_CLONES
static void slot_points(const Slots *restrict sl, int n, double *restrict x, double *restrict y,
                        double *restrict z)
{
    for (int k = 0; k < n; k++) {
        double t = sl->v[SL_T][k];
        x[k] = sl->v[SL_OX][k] + t * sl->v[SL_DX][k];
        y[k] = sl->v[SL_OY][k] + t * sl->v[SL_DY][k];
        z[k] = sl->v[SL_OZ][k] + t * sl->v[SL_DZ][k];
    }
}

/* Marches n rays (o: 3n doubles, d: 3n floats; tmax per ray or NULL for
 * max_dist) as one packet.  trace (single rays) records up to max_trace
 * steps.  The plain steps of MARCH are taken by march_fast_steps for the
 * whole batch, every other step by march_update, ray by ray. */
static void march_packet(Ctx *c, const MarchParams *mp, int n, const double *o, const float *d,
                         const float *tmax, int purpose, MarchOut *out,
                         MarchStep *trace, int max_trace)
{
    size_t mark = stack_mark(c->stk);
    RayState *st = salloc(c, (size_t)n * sizeof *st);
    double *t0s, *t1s;
    packet_spans(c, n, o, d, tmax, mp->max_dist, &t0s, &t1s);
    Slots *sl = salloc(c, sizeof *sl);
    int *ok = salloc(c, MARCH_WINDOW * sizeof *ok), *slow = salloc(c, MARCH_WINDOW * sizeof *slow);
    int nact = 0, next = 0;
    while (nact > 0 || next < n) {
        /* refill: rays start as others finish, so that every pass through
         * the tape has up to MARCH_WINDOW live rays (a pass has a cost per
         * instruction whatever its width: 16 rays cost 0.28 us a pass of
         * the typical scene's tape, 256 rays 1.4 us) */
        while (nact < MARCH_WINDOW && next < n) {
            int i = next++;
            double t0 = t0s[i], t1 = t1s[i];
            memset(&out[i], 0, sizeof out[i]);
            out[i].d = out[i].d_prev = INFINITY;
            if (t0 == INFINITY) {
                out[i].outcome = MARCH_MISS_FAR;
                out[i].t = t1;               /* a miss keeps the ray's end */
                continue;
            }
            memset(&st[i], 0, sizeof st[i]);
            st[i].t = st[i].t_prev = t0;
            st[i].d_prev = INFINITY;
            st[i].omega = mp->relax;
            st[i].tmax = t1;
            st[i].phase = PH_MARCH;
            st[i].sign = 1;
            int k = nact++;
            sl->ray[k] = i;
            sl->cell[k] = -1;
            for (int a = 0; a < 3; a++) {
                sl->v[SL_OX + a][k] = o[3 * i + a];
                sl->v[SL_DX + a][k] = d[3 * i + a];
            }
            state_to_slot(sl, k, &st[i], &out[i], trace != NULL);
        }
        if (nact == 0)
            break;
        ensure_points_d(c, nact);
        slot_points(sl, nact, c->xd, c->yd, c->zd);
        eval_field(c, c->mtape, c->mscr, nact, purpose, sl->cell);
        march_fast_steps(mp, sl, nact, c->vd, ok);
        int nslow = 0, ndone = 0;
        for (int k = 0; k < nact; k++) {  /* the other slots, in order, without a branch */
            slow[nslow] = k;
            nslow += !ok[k];
        }
        for (int j = 0; j < nslow; j++) {
            int k = slow[j], i = sl->ray[k];
            double dv = c->vd[k];
            slot_to_state(sl, k, &st[i], &out[i]);
            if (trace && st[i].steps < max_trace) {
                trace[st[i].steps].t = (float)st[i].t;
                trace[st[i].steps].d = (float)dv;
            }
            if (march_update(mp, &st[i], dv, &out[i])) {
                out[i].steps = st[i].steps;
                slow[ndone++] = k;       /* finished (slow[] is read ahead of this) */
            } else {
                state_to_slot(sl, k, &st[i], &out[i], trace != NULL);
            }
        }
        /* finished rays leave, the last first: the last slot, alive, takes
         * each one's place */
        for (int j = ndone - 1; j >= 0; j--)
            if (slow[j] != --nact)
                slots_move(sl, slow[j], nact);
    }
    stack_release(c->stk, mark);
}

/* ---- normals ----------------------------------------------------------------------- */

static const float tetra_k[4][3] = { { 1, -1, -1 }, { -1, -1, 1 }, { -1, 1, -1 }, { 1, 1, 1 } };

/* The smallest difference step that rounding allows at p. */
static double step_floor(const Ctx *c, const double p[3])
{
    double ext = maxd(maxd(fabs(p[0]), fabs(p[1])), maxd(fabs(p[2]), 1.0));
    return (c->dbl ? 0x1p-44 : 4e-5) * ext;
}

/* Gradients at n points p (3n) with steps h (n), into g (3n).  nl (n, or
 * NULL): how far the field is from linear across the step, |f(p + h e) +
 * f(p - h e) - 2 f(p)| / 2h at its largest, f(p) from f0 (NULL: 0, as on a
 * hit): near 0 on a smooth surface, near 1 where the step straddles a
 * plate or a crease. */
static void gradients_once(Ctx *c, int n, const double *p, const double *h, NormalMethod nm,
                           int purpose, float *g, float *nl, const float *f0)
{
    if (n == 0)
        return;
    if (nm == NORMALS_DUAL && !c->dbl) {
        ensure_points(c, 4 * n);
        for (int i = 0; i < n; i++) {
            c->x[i] = (float)p[3 * i];
            c->y[i] = (float)p[3 * i + 1];
            c->z[i] = (float)p[3 * i + 2];
        }
        float *gx = c->v + n, *gy = c->v + 2 * n, *gz = c->v + 3 * n;
        if (c->pdist) {
            prune_eval_grad(c->pdist, c->ds, c->x, c->y, c->z, n, gx, gy, gz);
        } else {
            tape_eval_grad(c->dist, c->ds, c->x, c->y, c->z, n, NULL, gx, gy, gz);
            prune_stats_whole(&c->ps, c->dist, n);
        }
        c->c.evals[purpose] += (uint64_t)n;
        for (int i = 0; i < n; i++) {
            g[3 * i] = gx[i];
            g[3 * i + 1] = gy[i];
            g[3 * i + 2] = gz[i];
            if (nl)
                nl[i] = 0;
        }
        return;
    }
    /* dual numbers have no double evaluator: central differences there */
    if (nm == NORMALS_FORWARD) {
        /* the cheapest: 3 evaluations, f(p) = 0 taken on a hit */
        ensure_points_d(c, 3 * n);
        for (int i = 0; i < n; i++)
            for (int a = 0; a < 3; a++) {
                c->xd[3 * i + a] = p[3 * i] + (a == 0 ? h[i] : 0.0);
                c->yd[3 * i + a] = p[3 * i + 1] + (a == 1 ? h[i] : 0.0);
                c->zd[3 * i + a] = p[3 * i + 2] + (a == 2 ? h[i] : 0.0);
            }
        eval_points(c, 3 * n, purpose);
        for (int i = 0; i < n; i++) {
            for (int a = 0; a < 3; a++)
                g[3 * i + a] = (float)(c->vd[3 * i + a] / h[i]);
            if (nl)
                nl[i] = 0;
        }
        return;
    }
    int per = nm == NORMALS_TETRA ? 4 : 6;
    ensure_points_d(c, per * n);
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < per; k++) {
            double off[3];
            if (per == 4) {
                for (int a = 0; a < 3; a++)
                    off[a] = tetra_k[k][a] * h[i];
            } else {
                for (int a = 0; a < 3; a++)
                    off[a] = a == k / 2 ? (k % 2 ? -h[i] : h[i]) : 0.0;
            }
            c->xd[per * i + k] = p[3 * i] + off[0];
            c->yd[per * i + k] = p[3 * i + 1] + off[1];
            c->zd[per * i + k] = p[3 * i + 2] + off[2];
        }
    }
    eval_points(c, per * n, purpose);
    for (int i = 0; i < n; i++) {
        const double *v = c->vd + per * i;
        double bend = 0;
        if (per == 4) {
            for (int a = 0; a < 3; a++)
                g[3 * i + a] = (float)((tetra_k[0][a] * v[0] + tetra_k[1][a] * v[1] +
                                        tetra_k[2][a] * v[2] + tetra_k[3][a] * v[3]) / (4 * h[i]));
            bend = fabs(v[0] + v[1] + v[2] + v[3] - 4.0 * (f0 ? f0[i] : 0)) / (4 * h[i]);
        } else {
            for (int a = 0; a < 3; a++) {
                g[3 * i + a] = (float)((v[2 * a] - v[2 * a + 1]) / (2 * h[i]));
                bend = maxd(bend, fabs(v[2 * a] + v[2 * a + 1] - 2.0 * (f0 ? f0[i] : 0)) / (2 * h[i]));
            }
        }
        if (nl)
            nl[i] = (float)bend;
    }
}

/* Where a kink or a jump stays under the step however small: per axis the
 * smaller of the two one-sided differences, the slope on the side the
 * point is on (what dual numbers give, without them). */
static void gradients_one_sided(Ctx *c, int n, const double *p, const double *h, int purpose,
                                float *g)
{
    if (n == 0)
        return;
    ensure_points_d(c, 7 * n);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 7; k++) {
            double off[3] = { 0, 0, 0 };
            if (k > 0)
                off[(k - 1) / 2] = (k - 1) % 2 ? -h[i] : h[i];
            c->xd[7 * i + k] = p[3 * i] + off[0];
            c->yd[7 * i + k] = p[3 * i + 1] + off[1];
            c->zd[7 * i + k] = p[3 * i + 2] + off[2];
        }
    eval_points(c, 7 * n, purpose);
    for (int i = 0; i < n; i++) {
        const double *v = c->vd + 7 * i;
        for (int a = 0; a < 3; a++) {
            double fwd = (v[1 + 2 * a] - v[0]) / h[i], bwd = (v[0] - v[2 + 2 * a]) / h[i];
            g[3 * i + a] = (float)(fabs(fwd) <= fabs(bwd) ? fwd : bwd);
        }
    }
}

/* Gradients, and on thin features a second look: where the field is far
 * from linear across the difference step (by more than 0.02: a surface
 * curved within a few steps, a crease, a field with a kink at its surface,
 * or a step that straddles a plate thinner than itself, so that both sides
 * see the far face) or the gradient comes out far below 1, the gradient is
 * taken again by dual numbers (the exact derivative of the branch the point
 * is on; one evaluation).  In double, which has no dual evaluator, the
 * step shrinks by 8 instead (down to the rounding floor), at most three
 * times, and where the field is still far from linear (a kink or a jump)
 * the one-sided differences decide (as the GLSL backend does). */
static void gradients(Ctx *c, int n, const double *p, const double *h, NormalMethod nm,
                      int purpose, float *g, const float *f0)
{
    size_t mark = stack_mark(c->stk);
    if (n == 0)
        return;
    float *nl = salloc(c, (size_t)n * sizeof *nl);
    float *rf0 = salloc(c, (size_t)n * sizeof *rf0);
    gradients_once(c, n, p, h, nm, purpose, g, nl, f0);
    int *idx = salloc(c, (size_t)n * sizeof *idx);
    double *rp = salloc(c, (size_t)n * 3 * sizeof *rp), *rh = salloc(c, (size_t)n * sizeof *rh);
    double *hcur = salloc(c, (size_t)n * sizeof *hcur);
    float *rg = salloc(c, (size_t)n * 3 * sizeof *rg), *rnl = salloc(c, (size_t)n * sizeof *rnl);
    memcpy(hcur, h, (size_t)n * sizeof *hcur);
    bool dual = (nm == NORMALS_DUAL && !c->dbl) || nm == NORMALS_FORWARD;   /* forward: no second look */
    for (int round = 0; round < (c->dbl ? 3 : 1) && !dual; round++) {
        int m = 0;
        for (int i = 0; i < n; i++) {
            const float *gi = g + 3 * i;
            float len = sqrtf(gi[0] * gi[0] + gi[1] * gi[1] + gi[2] * gi[2]);
            double hn = hcur[i] / 8;
            if ((len < 0.25f || nl[i] > 0.02f) && (!c->dbl || hn >= step_floor(c, p + 3 * i))) {
                idx[m] = i;
                memcpy(rp + 3 * m, p + 3 * i, 3 * sizeof(double));
                rh[m] = hcur[i] = hn;
                rf0[m] = f0 ? f0[i] : 0.0f;
                m++;
            }
        }
        if (m == 0)
            break;
        gradients_once(c, m, rp, rh, c->dbl ? nm : NORMALS_DUAL, purpose, rg, rnl, rf0);
        for (int k = 0; k < m; k++) {
            memcpy(g + 3 * idx[k], rg + 3 * k, 3 * sizeof(float));
            nl[idx[k]] = rnl[k];
        }
    }
    if (c->dbl && !dual) {
        int m = 0;
        for (int i = 0; i < n; i++)
            if (nl[i] > 0.02f) {
                idx[m] = i;
                memcpy(rp + 3 * m, p + 3 * i, 3 * sizeof(double));
                rh[m] = hcur[i];
                m++;
            }
        gradients_one_sided(c, m, rp, rh, purpose, rg);
        for (int k = 0; k < m; k++)
            memcpy(g + 3 * idx[k], rg + 3 * k, 3 * sizeof(float));
    }
    stack_release(c->stk, mark);
}

void field_gradient(const Tape *dist, TapeScratch *scratch, const float p[3],
                    NormalMethod nm, float h, float grad[3])
{
    MarchParams mp = { 0 };
    Ctx c;
    memset(&c, 0, sizeof c);
    c.dist = dist;
    c.ds = scratch;
    c.stk = stack_new();
    c.mp = mp;
    double hh = h > 0 ? h : 1e-4, pd[3] = { p[0], p[1], p[2] };
    gradients_once(&c, 1, pd, &hh, nm, EV_NORMAL, grad, NULL, NULL);
    ctx_buffers_free(&c);
}

static double normal_step(const Ctx *c, double t, const double p[3])
{
    return maxd(0.5 * c->footprint * t, step_floor(c, p));
}

MarchResult march_ray(const Tape *dist, TapeScratch *scratch, const MarchParams *mp,
                      const float o[3], const float dir[3], NormalMethod nm,
                      MarchStep *trace, int max_trace)
{
    Ctx c;
    memset(&c, 0, sizeof c);
    c.dist = dist;
    c.ds = scratch;
    c.stk = stack_new();
    c.mtape = dist;
    c.mscr = scratch;
    c.mp = c.mpm = *mp;
    c.footprint = mp->footprint > 0 ? mp->footprint : mp->eps;
    float d[3] = { dir[0], dir[1], dir[2] };
    const float fz[3] = { 0, 0, 1 };
    normalize_or(d, fz);
    double od[3] = { o[0], o[1], o[2] };
    MarchOut mo;
    march_packet(&c, mp, 1, od, d, NULL, EV_PRIMARY, &mo, trace, max_trace);
    MarchResult r;
    memset(&r, 0, sizeof r);
    r.outcome = mo.outcome;
    r.t = (float)mo.t;
    r.steps = mo.steps;
    double pd[3];
    for (int i = 0; i < 3; i++) {
        pd[i] = od[i] + mo.t * d[i];
        r.p[i] = (float)pd[i];
    }
    if (mo.outcome == MARCH_HIT) {
        double h = normal_step(&c, mo.t, pd);
        float g[3];
        float d0 = mo.outcome == MARCH_HIT && isfinite(mo.d) ? mo.d * mo.sign : 0.0f;
        gradients(&c, 1, pd, &h, nm, EV_NORMAL, g, &d0);
        float back[3] = { -d[0], -d[1], -d[2] };
        normalize_or(g, back);
        memcpy(r.n, g, sizeof g);
    }
    ctx_buffers_free(&c);
    return r;
}

/* ---- shading -------------------------------------------------------------------------- */

/* Shadow rays by slot, structure of arrays, as Slots are for march_packet. */
enum { SH_ON, SH_DONE, SH_BLOCKED };
typedef struct ShadowSlots {
    int *ray, *status;                   /* status: SH_ON, SH_DONE (lit as vis says) or SH_BLOCKED */
    double *o[3], *l[3], *t, *tmax, *steps;
    float *hit, *vis;
} ShadowSlots;

static void shadow_slots_alloc(Ctx *c, ShadowSlots *sl, int n)
{
    size_t nd = (size_t)n * sizeof(double), nf = (size_t)n * sizeof(float);
    sl->ray = salloc(c, (size_t)n * sizeof(int));
    sl->status = salloc(c, (size_t)n * sizeof(int));
    for (int a = 0; a < 3; a++) {
        sl->o[a] = salloc(c, nd);
        sl->l[a] = salloc(c, nd);
    }
    sl->t = salloc(c, nd), sl->tmax = salloc(c, nd), sl->steps = salloc(c, nd);
    sl->hit = salloc(c, nf), sl->vis = salloc(c, nf);
}

static void shadow_slots_move(ShadowSlots *sl, int j, int k)
{
    sl->ray[j] = sl->ray[k];
    for (int a = 0; a < 3; a++) {
        sl->o[a][j] = sl->o[a][k];
        sl->l[a][j] = sl->l[a][k];
    }
    sl->t[j] = sl->t[k], sl->tmax[j] = sl->tmax[k], sl->steps[j] = sl->steps[k];
    sl->hit[j] = sl->hit[k], sl->vis[j] = sl->vis[k];
}

SDFC_CLONES
static void shadow_points(const ShadowSlots *sl, int n, double *restrict x, double *restrict y,
                          double *restrict z)
{
    const double *restrict ox = sl->o[0], *restrict oy = sl->o[1], *restrict oz = sl->o[2];
    const double *restrict lx = sl->l[0], *restrict ly = sl->l[1], *restrict lz = sl->l[2];
    const double *restrict t = sl->t;
    for (int k = 0; k < n; k++) {
        x[k] = ox[k] + t[k] * lx[k];
        y[k] = oy[k] + t[k] * ly[k];
        z[k] = oz[k] + t[k] * lz[k];
    }
}

/* One step of every shadow ray: a NaN leaves the point lit, a distance
 * below the ray's hit level blocks it, else t moves on by d / L and the
 * ray goes on while within its end and the step limit. */
SDFC_CLONES
static void shadow_steps(int n, const double *restrict vd, double *restrict t,
                         const double *restrict tmax, double *restrict steps,
                         const float *restrict hit, int *restrict status, float L, double max_steps)
{
    for (int k = 0; k < n; k++) {
        float f = (float)vd[k], d = f / L;
        double s = steps[k] + 1, tn = t[k] + d;
        bool nan = d != d, blocked = !nan & (f < hit[k]), on = !nan & !blocked;
        steps[k] = s;
        t[k] = on ? tn : t[k];
        status[k] = blocked ? SH_BLOCKED : (on & (tn < tmax[k]) & (s < max_steps)) ? SH_ON : SH_DONE;
    }
}

/* Visibility of a light from n points (origins o, directions l towards the
 * light, tmax the distance to it): 0 or 1 for hard shadows, the penumbra
 * min(k d / t) for soft ones.  bias: the start offset per point; hit: the
 * field value below which the ray is blocked, half of what the field
 * rises over the offset (bias |grad f|, so that a field whose slope is
 * below 1 does not shadow its own surface). */
static void shadow_packet(Ctx *c, const Light *light, int n, const double *o, const float *l,
                          const float *tmax, const float *bias, const float *hit, float *vis)
{
    size_t mark = stack_mark(c->stk);
    double *t0s, *t1s;
    packet_spans(c, n, o, l, tmax, 0, &t0s, &t1s);
    ShadowSlots sl;
    shadow_slots_alloc(c, &sl, n);
    int nact = 0;
    const MarchParams *mp = &c->mp;
    for (int i = 0; i < n; i++) {
        double t0 = t0s[i], t1 = t1s[i];
        vis[i] = 1.0f;
        if (t0 == INFINITY)
            continue;
        double t = t0 > bias[i] ? t0 : bias[i];
        if (!(t < t1))
            continue;
        int k = nact++;
        sl.ray[k] = i;
        for (int a = 0; a < 3; a++) {
            sl.o[a][k] = o[3 * i + a];
            sl.l[a][k] = l[3 * i + a];
        }
        sl.t[k] = t, sl.tmax[k] = t1, sl.steps[k] = 0, sl.hit[k] = hit[i], sl.vis[k] = 1.0f;
    }
    bool soft = light->shadow == SHADOW_SOFT;
    float k = light->shadow_k > 0 ? light->shadow_k : 16.0f;
    while (nact > 0) {
        ensure_points_d(c, nact);
        shadow_points(&sl, nact, c->xd, c->yd, c->zd);
        eval_points(c, nact, EV_SHADOW);
        if (soft)                        /* the penumbra, from t before the step */
            for (int j = 0; j < nact; j++) {
                float f = (float)c->vd[j], d = f / mp->lipschitz;
                if (d == d && !(f < sl.hit[j]))
                    sl.vis[j] = fminf(sl.vis[j], clampf(k * d / (float)sl.t[j], 0.0f, 1.0f));
            }
        shadow_steps(nact, c->vd, sl.t, sl.tmax, sl.steps, sl.hit, sl.status, mp->lipschitz,
                     (double)mp->max_steps);
        for (int j = nact - 1; j >= 0; j--) {
            if (sl.status[j] == SH_ON)
                continue;
            vis[sl.ray[j]] = sl.status[j] == SH_BLOCKED ? 0.0f : sl.vis[j];
            if (j != --nact)
                shadow_slots_move(&sl, j, nact);
        }
    }
    stack_release(c->stk, mark);
}

typedef struct Hit {
    int ray;                             /* index in the batch */
    double t, p[3];                      /* double: far scenes keep their precision */
    float n[3], view[3];                 /* view: towards the eye (-dir) */
    float bias;                          /* offset for secondary rays */
    float glen;                          /* |grad f| at the hit */
    float d0;                            /* the field there, as the march last saw it */
    Material m;
} Hit;

static void shade_batch(Ctx *c, int n, const double *o, const float *d, int depth, float *rgb);

/* Ambient occlusion of the hits, N samples along the normal. */
static void ambient_occlusion(Ctx *c, Hit *hits, int nh, float *ao)
{
    int ns = c->rs->ao;
    float radius = settings_resolved(c->rs).ao_radius;
    ensure_points_d(c, nh);
    float wsum = 0;
    for (int i = 0; i < nh; i++)
        ao[i] = 0;
    for (int s = 1; s <= ns; s++) {
        float hs = radius * (float)s / (float)ns, w = 1.0f / (float)s;
        wsum += w;
        for (int i = 0; i < nh; i++)
            set_point(c, i, hits[i].p, hits[i].n, hs);
        eval_points(c, nh, EV_AO);
        for (int i = 0; i < nh; i++) {
            float dd = (float)(c->vd[i] / c->mp.lipschitz);
            float occ = dd == dd ? clampf((hs - dd) / hs, 0.0f, 1.0f) : 0.0f;
            ao[i] += w * occ;
        }
    }
    for (int i = 0; i < nh; i++)
        ao[i] = clampf(1.0f - ao[i] / wsum, 0.0f, 1.0f);
}

static void light_hits(Ctx *c, const Light *light, Hit *hits, int nh, float *rgb)
{
    size_t mark = stack_mark(c->stk);
    float *L = salloc(c, (size_t)nh * 3 * sizeof(float));
    float *atten = salloc(c, (size_t)nh * sizeof(float));
    float *tmax = salloc(c, (size_t)nh * sizeof(float));
    int *lit = salloc(c, (size_t)nh * sizeof(int));
    int nlit = 0;
    for (int i = 0; i < nh; i++) {
        float *l = L + 3 * i;
        if (light->kind == LIGHT_POINT) {
            for (int a = 0; a < 3; a++)
                l[a] = (float)((double)light->pos[a] - hits[i].p[a]);
            float dist2 = dot3(l, l), dist = sqrtf(dist2);
            const float up[3] = { 0, 1, 0 };
            normalize_or(l, up);
            atten[i] = dist2 > 0 ? light->intensity / dist2 : 0.0f;
            tmax[i] = dist;
        } else {
            for (int a = 0; a < 3; a++)
                l[a] = -light->dir[a];
            const float up[3] = { 0, 1, 0 };
            normalize_or(l, up);
            atten[i] = light->intensity;
            tmax[i] = c->mp.max_dist;
        }
        if (dot3(hits[i].n, l) > 0 && atten[i] > 0)
            lit[nlit++] = i;
    }
    float *vis = salloc(c, ((size_t)nlit + 1) * sizeof(float));
    if (light->shadow != SHADOW_NONE && nlit > 0) {
        double *so = salloc(c, (size_t)nlit * 3 * sizeof(double));
        float *sl = salloc(c, (size_t)nlit * 3 * sizeof(float));
        float *stm = salloc(c, (size_t)nlit * sizeof(float));
        float *sb = salloc(c, (size_t)nlit * sizeof(float));
        float *shit = salloc(c, (size_t)nlit * sizeof(float));
        for (int j = 0; j < nlit; j++) {
            int i = lit[j];
            for (int a = 0; a < 3; a++) {
                so[3 * j + a] = hits[i].p[a] + (double)hits[i].n[a] * hits[i].bias;
                sl[3 * j + a] = L[3 * i + a];
            }
            stm[j] = tmax[i];
            sb[j] = hits[i].bias;
            shit[j] = 0.5f * hits[i].bias * fminf(hits[i].glen, 1.0f);
        }
        shadow_packet(c, light, nlit, so, sl, stm, sb, shit, vis);
    } else {
        for (int j = 0; j < nlit; j++)
            vis[j] = 1.0f;
    }
    for (int j = 0; j < nlit; j++) {
        int i = lit[j];
        const Hit *h = &hits[i];
        const float *l = L + 3 * i;
        float ndl = dot3(h->n, l);
        float scale = atten[i] * vis[j];
        if (!(scale > 0))
            continue;
        float spec = 0;
        if (h->m.v[MAT_SPECULAR] > 0) {
            float hv[3] = { l[0] + h->view[0], l[1] + h->view[1], l[2] + h->view[2] };
            normalize_or(hv, h->n);
            float ndh = fmaxf(dot3(h->n, hv), 0.0f);
            float shin = fmaxf(h->m.v[MAT_SHININESS], 0.0f);
            spec = h->m.v[MAT_SPECULAR] * powf(ndh, shin);
        }
        float diff = h->m.v[MAT_DIFFUSE] * ndl;
        for (int a = 0; a < 3; a++)
            rgb[3 * h->ray + a] += (h->m.v[MAT_R + a] * diff + spec) * light->color[a] * scale;
    }
    stack_release(c->stk, mark);
}

static void materials(Ctx *c, Hit *hits, int nh)
{
    size_t mark = stack_mark(c->stk);
    const Scene *s = c->scene;
    if (!c->ms) {
        for (int i = 0; i < nh; i++)
            hits[i].m = material_default;
        return;
    }
    ensure_points(c, nh);
    float *ch = salloc(c, (size_t)nh * (1 + MAT_CHANNELS) * sizeof(float));
    float *outs[1 + MAT_CHANNELS];
    for (int k = 0; k <= MAT_CHANNELS; k++)
        outs[k] = k < s->mat->noutputs ? ch + (size_t)k * nh : NULL;
    for (int i = 0; i < nh; i++) {
        c->x[i] = (float)hits[i].p[0];
        c->y[i] = (float)hits[i].p[1];
        c->z[i] = (float)hits[i].p[2];
    }
    tape_eval(s->mat, c->ms, c->x, c->y, c->z, nh, outs);
    c->c.evals[EV_MATERIAL] += (uint64_t)nh;
    for (int i = 0; i < nh; i++)
        for (int k = 0; k < MAT_CHANNELS; k++) {
            float v = 1 + k < s->mat->noutputs ? ch[(size_t)(1 + k) * nh + i]
                                               : material_default.v[k];
            hits[i].m.v[k] = isfinite(v) ? v : material_default.v[k];
        }
    stack_release(c->stk, mark);
}

/* The unit normals of the hits (their gradients, by the scene's method),
 * recorded for the depth and normal AOVs of primary rays. */
static void hit_normals(Ctx *c, Hit *hits, int nh, bool primary, PrimaryRec *rec)
{
    const RenderSettings *rs = c->rs;
    double *p = salloc(c, (size_t)nh * 3 * sizeof(double));
    double *hstep = salloc(c, (size_t)nh * sizeof(double));
    float *g = salloc(c, (size_t)nh * 3 * sizeof(float));
    float *f0 = salloc(c, (size_t)nh * sizeof(float));
    for (int i = 0; i < nh; i++) {
        memcpy(p + 3 * i, hits[i].p, 3 * sizeof(double));
        hstep[i] = normal_step(c, hits[i].t, hits[i].p);
        f0[i] = hits[i].d0;
    }
    gradients(c, nh, p, hstep, rs->normals, primary ? EV_NORMAL : EV_REFLECT, g, f0);
    for (int i = 0; i < nh; i++) {
        Hit *h = &hits[i];
        memcpy(h->n, g + 3 * i, 3 * sizeof(float));
        h->glen = sqrtf(dot3(h->n, h->n));
        if (!(h->glen > 0) || !isfinite(h->glen))
            h->glen = 1;
        normalize_or(h->n, h->view);
        if (primary && c->mp.camera_inside && dot3(h->n, h->view) < 0) {
            /* seen from behind by a camera inside a solid: shade the
             * side that faces the ray.  (From outside, a grazing hit
             * can have n.view slightly below 0: it keeps its normal.) */
            for (int a = 0; a < 3; a++)
                h->n[a] = -h->n[a];
        }
        if (rec)
            memcpy(rec->normal + 3 * h->ray, h->n, 3 * sizeof(float));
    }
}

/* Mixes into rgb what each reflective hit sees in its mirror direction:
 * one more shade_batch, one bounce deeper. */
static void reflect_hits(Ctx *c, const Hit *hits, int nh, int depth, float *rgb)
{
    int nr = 0;
    for (int i = 0; i < nh; i++)
        nr += hits[i].m.v[MAT_REFLECT] > 0;
    if (nr > 0) {
        double *ro = salloc(c, (size_t)nr * 3 * sizeof(double));
        float *rd = salloc(c, (size_t)nr * 3 * sizeof(float));
        float *rc = salloc(c, (size_t)nr * 3 * sizeof(float));
        int k = 0;
        for (int i = 0; i < nh; i++) {
            const Hit *h = &hits[i];
            if (!(h->m.v[MAT_REFLECT] > 0))
                continue;
            float dn = -dot3(h->view, h->n);      /* dir . n */
            for (int a = 0; a < 3; a++) {
                ro[3 * k + a] = h->p[a] + (double)h->n[a] * h->bias;
                rd[3 * k + a] = -h->view[a] - 2.0f * dn * h->n[a];
            }
            normalize_or(rd + 3 * k, h->n);
            k++;
        }
        shade_batch(c, nr, ro, rd, depth + 1, rc);
        k = 0;
        for (int i = 0; i < nh; i++) {
            const Hit *h = &hits[i];
            float r = h->m.v[MAT_REFLECT];
            if (!(r > 0))
                continue;
            r = clampf(r, 0.0f, 1.0f);
            for (int a = 0; a < 3; a++)
                rgb[3 * h->ray + a] = rgb[3 * h->ray + a] * (1 - r) + rc[3 * k + a] * r;
            k++;
        }
    }
}

/* The hits among rays k0..k1 of a marched packet (mo), made, lit and
 * coloured into rgb; the rest get the background.  shade_batch calls it a
 * SHADE_CHUNK of rays at a time, so that the hits' arrays stay in cache
 * while the packet is marched whole (docs/performance.md, "The
 * renderer's own loops"). */
static void shade_hits(Ctx *c, int k0, int k1, const MarchOut *mo, const double *o,
                       const float *d, int depth, float *rgb)
{
    size_t mark = stack_mark(c->stk);
    const RenderSettings *rs = c->rs;
    const Scene *s = c->scene;
    bool primary = depth == 0;
    PrimaryRec *rec = primary ? c->rec : NULL;
    Hit *hits = salloc(c, (size_t)(k1 - k0) * sizeof *hits);
    int nh = 0;
    for (int i = k0; i < k1; i++) {
        if (primary) {
            c->c.rays++;
            c->c.steps += (uint64_t)mo[i].steps;
            int bin = mo[i].steps < c->mp.max_steps ? mo[i].steps : c->mp.max_steps;
            c->c.hist[bin]++;
            if (mo[i].outcome == MARCH_MISS_STEPS)
                c->c.stuck++;
            if (rec) {
                rec->depth[i] = INFINITY;
                rec->steps[i] = (float)mo[i].steps;
                rec->stuck[i] = mo[i].outcome == MARCH_MISS_STEPS;
                memset(rec->normal + 3 * i, 0, 3 * sizeof(float));
            }
        }
        if (mo[i].overshoot) {
            double q[3];
            for (int a = 0; a < 3; a++)
                q[a] = o[3 * i + a] + mo[i].t * d[3 * i + a];
            if (c->c.overshoot++ == 0 || point_before(q, c->c.overshoot_p))
                memcpy(c->c.overshoot_p, q, sizeof q);
        }
        /* A ray out of steps close to a surface (a grazing ray creeping
         * along a floor towards the horizon) is shaded as a hit there; it
         * still counts as stuck.  One whose distance grows is leaving the
         * surface (a ray just above the horizon): a miss. */
        bool near = mo[i].outcome == MARCH_MISS_STEPS && mo[i].d <= mo[i].d_prev &&
                    mo[i].d < 64.0f * (float)cone_thr(&c->mp, mo[i].t);
        if (mo[i].outcome != MARCH_HIT && !near) {
            const float *bg = rs->fog > 0 ? rs->fog_color : rs->background;
            for (int a = 0; a < 3; a++)
                rgb[3 * i + a] = bg[a];
            continue;
        }
        Hit *h = &hits[nh++];
        memset(h, 0, sizeof *h);
        h->ray = i;
        h->t = mo[i].t;
        /* the last distance the march saw; on a bisected hit that is an
         * end of the bracket, at the surface to a thousandth of a pixel */
        h->d0 = isfinite(mo[i].d) && mo[i].outcome == MARCH_HIT ? mo[i].d * mo[i].sign : 0.0f;
        for (int a = 0; a < 3; a++) {
            h->p[a] = o[3 * i + a] + mo[i].t * d[3 * i + a];
            h->view[a] = -d[3 * i + a];
        }
        float thr = (float)cone_thr(&c->mp, h->t);
        float ext = (float)maxd(maxd(fabs(h->p[0]), fabs(h->p[1])), maxd(fabs(h->p[2]), 1.0));
        h->bias = fmaxf(2.0f * thr, (c->dbl ? 1e-9f : 1e-4f) * ext);
        if (rec)
            rec->depth[i] = (float)h->t;
    }
    if (nh > 0) {
        hit_normals(c, hits, nh, primary, rec);
        materials(c, hits, nh);

        float *ao = NULL;
        if (rs->ao > 0) {
            ao = salloc(c, (size_t)nh * sizeof(float));
            ambient_occlusion(c, hits, nh, ao);
        }
        for (int i = 0; i < nh; i++) {
            const Hit *h = &hits[i];
            float occ = ao ? ao[i] : 1.0f;
            for (int a = 0; a < 3; a++)
                rgb[3 * h->ray + a] = rs->ambient[a] * h->m.v[MAT_R + a] * occ +
                                      h->m.v[MAT_EMIT_R + a];
        }
        for (int l = 0; l < s->nlights; l++)
            light_hits(c, &s->lights[l], hits, nh, rgb);

        if (s->has_reflect && depth < rs->bounces)
            reflect_hits(c, hits, nh, depth, rgb);
        if (rs->fog > 0) {
            for (int i = 0; i < nh; i++) {
                const Hit *h = &hits[i];
                float f = expf(-rs->fog * (float)h->t);
                for (int a = 0; a < 3; a++)
                    rgb[3 * h->ray + a] = rgb[3 * h->ray + a] * f + rs->fog_color[a] * (1 - f);
            }
        }
    }
    stack_release(c->stk, mark);
}

/* Colours of n rays (o: 3n doubles, d: 3n floats), depth 0 for primary
 * rays (whose geometry goes to c->rec when AOVs are wanted). */
static void shade_batch(Ctx *c, int n, const double *o, const float *d, int depth, float *rgb)
{
    size_t mark = stack_mark(c->stk);
    MarchOut *mo = salloc(c, (size_t)n * sizeof *mo);
    march_packet(c, &c->mpm, n, o, d, NULL, depth == 0 ? EV_PRIMARY : EV_REFLECT, mo, NULL, 0);
    for (int k0 = 0; k0 < n; k0 += SHADE_CHUNK)
        shade_hits(c, k0, n - k0 < SHADE_CHUNK ? n : k0 + SHADE_CHUNK, mo, o, d, depth, rgb);
    stack_release(c->stk, mark);
}

/* ---- tiles and threads ----------------------------------------------------------------- */

typedef struct Job {
    const Scene *scene;
    CameraView view;
    const RenderSettings *rs;
    MarchParams mp;
    bool dbl;
    float *rgb;                 /* rows y0..y1 of the picture, row y0 first (so aov) */
    RenderAov *aov;
    int y0, y1;                 /* the band rendered (render_rows); the whole: 0, H */
    int tile_row0;              /* the first row of tiles the band meets */
    int tiles_x, tiles_y, total;
    RenderProgress progress;
    void *user;
    pthread_mutex_t lock;       /* done and the progress callback */
    int done;
    struct Worker *ws;          /* the threads, whose spans of tiles (take_tile) */
    int nthreads;
} Job;

static void render_tile(Ctx *c, const Job *job, int tile)
{
    const RenderSettings *rs = job->rs;
    int W = rs->width, H = rs->height, aa = rs->aa > 0 ? rs->aa : 1;
    /* the tiles of the whole picture's grid, cut to the band: a band's
     * tiles away from its edges are the whole render's own */
    int x0 = (tile % job->tiles_x) * TILE, y0 = (job->tile_row0 + tile / job->tiles_x) * TILE;
    int x1 = x0 + TILE < W ? x0 + TILE : W, y1 = y0 + TILE < H ? y0 + TILE : H;
    if (y0 < job->y0)
        y0 = job->y0;
    if (y1 > job->y1)
        y1 = job->y1;
    int n = (x1 - x0) * (y1 - y0);
    float sx_px[TILE * TILE], sy_px[TILE * TILE], d[TILE * TILE * 3], col[TILE * TILE * 3];
    double o[TILE * TILE * 3];
    double sum[TILE * TILE * 3];         /* exact for equal samples: a missed pixel stays the background */
    memset(sum, 0, sizeof sum);
    for (int sy = 0; sy < aa; sy++)
        for (int sx = 0; sx < aa; sx++) {
            int k = 0;
            for (int j = y0; j < y1; j++)
                for (int i = x0; i < x1; i++, k++) {
                    sx_px[k] = (float)i + ((float)sx + 0.5f) / (float)aa;
                    sy_px[k] = (float)j + ((float)sy + 0.5f) / (float)aa;
                    for (int a = 0; a < 3; a++)
                        o[3 * k + a] = job->view.from[a];
                }
            camera_view_rays(&job->view, n, sx_px, sy_px, d);
            bool record = job->aov && sx == aa / 2 && sy == aa / 2;
            if (record && !c->rec)
                c->rec = mem_alloc(sizeof *c->rec);
            PrimaryRec *keep = c->rec;
            if (!record)
                c->rec = NULL;
            shade_batch(c, n, o, d, 0, col);
            c->rec = keep;
            if (record) {
                const RenderAov *av = job->aov;
                k = 0;
                for (int j = y0; j < y1; j++)
                    for (int i = x0; i < x1; i++, k++) {
                        size_t px = (size_t)(j - job->y0) * W + i;
                        if (av->depth)
                            av->depth[px] = c->rec->depth[k];
                        if (av->normal)
                            memcpy(av->normal + 3 * px, c->rec->normal + 3 * k, 3 * sizeof(float));
                        if (av->steps)
                            av->steps[px] = c->rec->steps[k];
                        if (av->stuck)
                            av->stuck[px] = c->rec->stuck[k];
                    }
            }
            for (int q = 0; q < 3 * n; q++)
                sum[q] += col[q];
        }
    double nsamples = (double)(aa * aa);
    int k = 0;
    for (int j = y0; j < y1; j++)
        for (int i = x0; i < x1; i++, k++)
            for (int a = 0; a < 3; a++) {
                float v = (float)(sum[3 * k + a] / nsamples);
                job->rgb[3 * ((size_t)(j - job->y0) * W + i) + a] = isfinite(v) ? v : 0.0f;
            }
}

/* A thread's state, a whole number of cache lines apart from the next
 * thread's (its counters are written for every batch).  span: the tiles
 * [lo, hi) not yet taken of the run the thread was given, lo in the low 32
 * bits and hi in the high, on a line of its own (the thread writes it for
 * every tile, the others read it only to steal). */
typedef struct Worker {
    _Alignas(64) Job *job;
    Ctx ctx;
    double cpu_ms;                       /* the thread's CPU time in worker_main */
    _Alignas(64) uint64_t span;
    char pad_span[64 - sizeof(uint64_t)];
} Worker;

static uint64_t span_of(uint32_t lo, uint32_t hi) { return (uint64_t)hi << 32 | lo; }

/* Takes a tile of w's span, the first (from_end false) or the last, or
 * returns -1 when none is left. */
static int span_take(Worker *w, bool from_end)
{
    uint64_t v = __atomic_load_n(&w->span, __ATOMIC_RELAXED);
    for (;;) {
        uint32_t lo = (uint32_t)v, hi = (uint32_t)(v >> 32);
        if (lo >= hi)
            return -1;
        uint64_t want = from_end ? span_of(lo, hi - 1) : span_of(lo + 1, hi);
        if (__atomic_compare_exchange_n(&w->span, &v, want, false, __ATOMIC_RELAXED,
                                        __ATOMIC_RELAXED))
            return (int)(from_end ? hi - 1 : lo);
    }
}

/* The next tile for w: the first of its own span, else the last of the
 * span with the most left (stolen), else -1.  Each thread is given one
 * run of consecutive tiles, so that the cells it prunes and compiles
 * (prune.h) serve its neighbouring tiles rather than the other thread's
 * too; a thief takes from the far end, next to what it stole before. */
static int take_tile(Worker *w)
{
    int tile = span_take(w, false);
    while (tile < 0) {
        const Job *job = w->job;
        Worker *victim = NULL;
        uint32_t most = 0;
        for (int k = 0; k < job->nthreads; k++) {
            uint64_t v = __atomic_load_n(&job->ws[k].span, __ATOMIC_RELAXED);
            uint32_t lo = (uint32_t)v, hi = (uint32_t)(v >> 32);
            if (hi > lo && hi - lo > most) {
                most = hi - lo;
                victim = &job->ws[k];
            }
        }
        if (!victim)
            return -1;
        tile = span_take(victim, true);
    }
    return tile;
}

static double thread_cpu_ms(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
        return 0;
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* Tiles are taken one at a time (take_tile): a tile's pixels do not
 * depend on the thread, so neither does the image.
 * Each thread makes its own Ctx, its buffers first touched where they are
 * used, and the threads make theirs side by side. */
static void worker_main(Worker *w)
{
    Job *job = w->job;
    double cpu0 = thread_cpu_ms();
    ctx_init(&w->ctx, job->scene, job->scene->dist, job->rs, &job->mp);
    w->ctx.dbl = job->dbl;
    w->ctx.c.hist = mem_alloc(((size_t)job->mp.max_steps + 1) * sizeof(uint64_t));
    for (;;) {
        int tile = take_tile(w);
        if (tile < 0)
            break;
        render_tile(&w->ctx, job, tile);
        if (job->progress) {
            pthread_mutex_lock(&job->lock);
            job->done++;
            job->progress(job->user, job->done, job->total);
            pthread_mutex_unlock(&job->lock);
        }
    }
    w->cpu_ms = thread_cpu_ms() - cpu0;
}

static void worker_run(void *arg, int k) { worker_main((Worker *)arg + k); }

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

int render_threads(int threads)
{
    return threads > 0 ? threads : pool_cores();
}

void render_image(const Scene *scene, const RenderSettings *rs, int threads,
                  float *rgb, RenderStats *stats, RenderProgress progress, void *user)
{
    render_image_aov(scene, rs, threads, rgb, stats, progress, user, NULL);
}

void render_image_aov(const Scene *scene, const RenderSettings *rs, int threads,
                      float *rgb, RenderStats *stats, RenderProgress progress, void *user,
                      RenderAov *aov)
{
    render_rows(scene, rs, threads, 0, rs->height, rgb, stats, progress, user, aov);
}

void render_rows(const Scene *scene, const RenderSettings *rs, int threads, int y0, int y1,
                 float *rgb, RenderStats *stats, RenderProgress progress, void *user,
                 RenderAov *aov)
{
    double start = now_ms();
    y0 = y0 < 0 ? 0 : y0;
    y1 = y1 > rs->height ? rs->height : y1;
    if (y1 < y0)
        y1 = y0;
    if (!scene->dist) {                  /* no geometry: the background */
        size_t npx = (size_t)rs->width * (size_t)(y1 - y0);
        for (size_t k = 0; k < npx; k++) {
            memcpy(rgb + 3 * k, rs->background, 3 * sizeof(float));
            if (aov && aov->depth) aov->depth[k] = INFINITY;
            if (aov && aov->normal) memset(aov->normal + 3 * k, 0, 3 * sizeof(float));
            if (aov && aov->steps) aov->steps[k] = 0;
            if (aov && aov->stuck) aov->stuck[k] = 0;
        }
        if (stats) {
            memset(stats, 0, sizeof *stats);
            stats->time_ms = now_ms() - start;
        }
        return;
    }
    Job job;
    memset(&job, 0, sizeof job);
    job.scene = scene;
    camera_view(&scene->camera, rs->width, rs->height, &job.view);
    job.rs = rs;
    job.mp = march_params(scene, rs);
    double d_camera = camera_field(scene);         /* one evaluation, counted in the stats */
    job.mp.camera_inside = d_camera < 0;
    job.dbl = rs->double_precision || needs_double(scene, job.mp.footprint, d_camera);
    float blo[3], bhi[3];
    (void)scene_bounds(scene, blo, bhi); /* its cache filled before the threads' ctx_init read it */
    job.rgb = rgb;
    job.aov = aov;
    job.y0 = y0;
    job.y1 = y1;
    job.tiles_x = (rs->width + TILE - 1) / TILE;
    job.tile_row0 = y0 / TILE;
    job.tiles_y = y1 > y0 ? (y1 - 1) / TILE + 1 - job.tile_row0 : 0;
    job.total = job.tiles_x * job.tiles_y;
    job.progress = progress;
    job.user = user;
    pthread_mutex_init(&job.lock, NULL);
    threads = render_threads(threads);
    if (threads > job.total)
        threads = job.total > 0 ? job.total : 1;
    if (threads > 256)
        threads = 256;
    /* mem_alloc is 16-aligned: the workers from the first 64-byte boundary */
    void *ws_mem = mem_alloc((size_t)threads * sizeof(Worker) + 64);
    Worker *ws = (Worker *)(((uintptr_t)ws_mem + 63) & ~(uintptr_t)63);
    job.ws = ws;
    job.nthreads = threads;
    for (int k = 0; k < threads; k++) {
        ws[k].job = &job;
        ws[k].span = span_of((uint32_t)((int64_t)job.total * k / threads),
                             (uint32_t)((int64_t)job.total * (k + 1) / threads));
    }
    pool_run(threads, worker_run, ws);
    pthread_mutex_destroy(&job.lock);

    RenderStats st;
    memset(&st, 0, sizeof st);
    st.evals_primary = 1;                /* the field at the camera */
    st.double_precision = job.dbl;
    uint64_t *hist = mem_alloc(((size_t)job.mp.max_steps + 1) * sizeof(uint64_t));
    uint64_t steps = 0;
    for (int k = 0; k < threads; k++) {
        const Counters *c = &ws[k].ctx.c;
        st.rays += c->rays;
        st.rays_stuck += c->stuck;
        steps += c->steps;
        st.evals_primary += c->evals[EV_PRIMARY];
        st.evals_normal += c->evals[EV_NORMAL];
        st.evals_shadow += c->evals[EV_SHADOW];
        st.evals_ao += c->evals[EV_AO];
        st.evals_reflect += c->evals[EV_REFLECT];
        st.evals_material += c->evals[EV_MATERIAL];
        st.cpu_ms += ws[k].cpu_ms;
        if (c->overshoot && (st.overshoot == 0 || point_before(c->overshoot_p, st.overshoot_p)))
            memcpy(st.overshoot_p, c->overshoot_p, sizeof st.overshoot_p);
        st.overshoot += c->overshoot;
        for (int b = 0; b <= job.mp.max_steps; b++)
            hist[b] += c->hist[b];
        PruneStats ps = ws[k].ctx.ps;
        prune_stats_add(ws[k].ctx.pdist, &ps);
        prune_stats_add(ws[k].ctx.pstep, &ps);
        st.pruned |= prune_active(ws[k].ctx.pdist) && !job.dbl && !scene->native_dist;
        st.prune_points += ps.points;
        st.prune_instrs += ps.instrs;
        st.prune_tapes += ps.tapes;
        st.prune_groups += ps.groups;
        st.mcode_cells += ps.compiled;
        st.mcode_cells_ms += ps.compile_ms;
        ctx_free(&ws[k].ctx);
    }
    mem_free(ws_mem);
    st.prune_full = scene->dist->ncode;
    st.evals_total = st.evals_primary + st.evals_normal + st.evals_shadow + st.evals_ao +
                     st.evals_reflect + st.evals_material;
    st.steps_mean = st.rays ? (double)steps / (double)st.rays : 0.0;
    /* the 99th percentile: the smallest count with at least 99% of rays at or below it */
    uint64_t need = (st.rays * 99 + 99) / 100, acc = 0;
    for (int b = 0; b <= job.mp.max_steps && st.rays; b++) {
        acc += hist[b];
        if (acc >= need) {
            st.steps_p99 = (uint64_t)b;
            break;
        }
    }
    mem_free(hist);
    st.time_ms = now_ms() - start;
    if (stats)
        *stats = st;
}

void render_stats_print(const RenderStats *st, FILE *out)
{
    fprintf(out, "rays: %llu\n", (unsigned long long)st->rays);
    fprintf(out, "steps.mean: %.3f\n", st->steps_mean);
    fprintf(out, "steps.p99: %llu\n", (unsigned long long)st->steps_p99);
    fprintf(out, "rays.stuck: %llu\n", (unsigned long long)st->rays_stuck);
    fprintf(out, "evals.primary: %llu\n", (unsigned long long)st->evals_primary);
    fprintf(out, "evals.normal: %llu\n", (unsigned long long)st->evals_normal);
    fprintf(out, "evals.shadow: %llu\n", (unsigned long long)st->evals_shadow);
    fprintf(out, "evals.ao: %llu\n", (unsigned long long)st->evals_ao);
    fprintf(out, "evals.reflect: %llu\n", (unsigned long long)st->evals_reflect);
    fprintf(out, "evals.total: %llu\n", (unsigned long long)st->evals_total);
    fprintf(out, "time.ms: %.2f\n", st->time_ms);
    fprintf(out, "evals.material: %llu\n", (unsigned long long)st->evals_material);
    fprintf(out, "time.cpu_ms: %.2f\n", st->cpu_ms);
    fprintf(out, "prune.on: %d\n", st->pruned ? 1 : 0);
    fprintf(out, "prune.tapes: %llu\n", (unsigned long long)st->prune_tapes);
    fprintf(out, "prune.length.full: %d\n", st->prune_full);
    fprintf(out, "prune.length.mean: %.2f\n",
            st->prune_points ? (double)st->prune_instrs / (double)st->prune_points : 0.0);
    fprintf(out, "prune.batch.mean: %.2f\n",
            st->prune_groups ? (double)st->prune_points / (double)st->prune_groups : 0.0);
    if (st->mcode_cells) {
        fprintf(out, "mcode.cells: %llu\n", (unsigned long long)st->mcode_cells);
        fprintf(out, "mcode.cells_ms: %.3f\n", st->mcode_cells_ms);
    }
}
