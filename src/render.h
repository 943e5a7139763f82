/* render.h: the CPU renderer: camera rays, the sphere-tracing marcher, the
 * shading pipeline built from what the scene declares, tiles over threads.
 *
 * Input: a Scene (its distance and material tapes, camera, lights) and
 * RenderSettings (the scene's, with command-line overrides).  Output: a
 * linear-light RGB float image, W*H*3, row 0 at the top, and exact counters.
 * The result is identical for every thread count: tiles are independent
 * and the counters are sums of integers.
 *
 * Only declared effects run: no shadow rays without a light's shadow, no AO
 * samples without ao, no reflection rays without a reflective material, one
 * sample per pixel without aa.
 */
#ifndef SDFC_RENDER_H
#define SDFC_RENDER_H

#include "scene.h"

#include <stdint.h>

typedef struct RenderStats {
    uint64_t rays;            /* primary rays (W*H*aa*aa) */
    double steps_mean;        /* march steps per primary ray */
    uint64_t steps_p99;       /* 99th percentile of steps per primary ray */
    uint64_t rays_stuck;      /* primary rays that ran out of steps */
    uint64_t evals_primary;   /* field evaluations by primary marching */
    uint64_t evals_normal;
    uint64_t evals_shadow;
    uint64_t evals_ao;
    uint64_t evals_reflect;   /* marching and normals of reflection rays */
    uint64_t evals_material;  /* material tape evaluations */
    uint64_t evals_total;
    double time_ms;
    double cpu_ms;            /* the render threads' CPU time, summed (time.cpu_ms) */
    bool double_precision;    /* marched in double (asked for, or a scene far from the origin) */
    uint64_t overshoot;       /* rays whose plain step crossed the surface by more than the
                                 cone: the field broke its Lipschitz bound there */
    double overshoot_p[3];    /* one such point, the least by x, y, z (for the warning) */
    bool pruned;              /* the interpreter ran pruned tapes (not --no-prune, --jit, double) */
    uint64_t prune_points;    /* float evaluations of the distance (or step) tape */
    uint64_t prune_instrs;    /* instructions they ran: / prune_points, the mean length */
    uint64_t prune_tapes;     /* pruned tapes built (cells, all threads) */
    uint64_t prune_groups;    /* tape runs they took */
    int prune_full;           /* the whole distance tape's length */
    uint64_t mcode_cells;     /* cells' tapes compiled to machine code (all threads) */
    double mcode_cells_ms;    /* the time that took, summed over threads */
} RenderStats;

/* Prints the counters as `name: value` lines, the names of docs/cli.md. */
void render_stats_print(const RenderStats *st, FILE *out);

typedef void (*RenderProgress)(void *user, int done, int total);
/* The image is rendered in tiles of RENDER_TILE x RENDER_TILE pixels (the
 * last row and column of tiles cut to the image); progress counts tiles. */
enum { RENDER_TILE = 32 };

/* The threads a render of threads uses at most: threads <= 0 is one per
 * core the process may run on (pool_cores, pool.h). */
int render_threads(int threads);

/* threads <= 0: render_threads' default.  rgb receives W*H*3 floats. */
void render_image(const Scene *scene, const RenderSettings *rs, int threads,
                  float *rgb, RenderStats *stats, RenderProgress progress, void *user);

/* Per-pixel geometry of a render (arbitrary output variables), W*H each,
 * row 0 at the top; any pointer may be NULL.  They describe one primary
 * sample per pixel: the centre ray without aa, else sub-sample
 * (aa/2, aa/2) (the centre for odd aa). */
typedef struct RenderAov {
    float *depth;        /* t along the unit ray direction; INFINITY for a miss */
    float *normal;       /* 3 per pixel: the unit shading normal; 0, 0, 0 for a miss */
    float *steps;        /* field evaluations of the primary march */
    unsigned char *stuck;/* 1 when the ray ran out of steps */
} RenderAov;

/* render_image that also fills aov (NULL: none). */
void render_image_aov(const Scene *scene, const RenderSettings *rs, int threads,
                      float *rgb, RenderStats *stats, RenderProgress progress, void *user,
                      RenderAov *aov);

/* render_image_aov for the band of rows [y0, y1) of the rs->width x
 * rs->height picture (sdfc --tile, docs/distributed.md): every pixel, AOVs
 * and all, is bit for bit what the whole render gives it (the same camera,
 * rays, samples and shading; the tiles are the whole picture's grid, cut
 * to the band).  rgb and aov hold W*(y1-y0) pixels, row y0 first; the
 * counters are the band's.  0, H is the whole picture. */
void render_rows(const Scene *scene, const RenderSettings *rs, int threads, int y0, int y1,
                 float *rgb, RenderStats *stats, RenderProgress progress, void *user,
                 RenderAov *aov);

/* The accuracy reference (docs/rendering.md): the centre ray of every pixel
 * marched in double precision by plain steps d / L with a tight threshold
 * and many steps, the sign change bisected, normals by double-precision
 * central differences.  Code of its own, not the float marcher with other
 * knobs.  Fills depth, normal, steps and stuck of aov (shading is not
 * computed).  rs gives the size and max_dist; its other knobs are ignored. */
void render_reference(const Scene *scene, const RenderSettings *rs, int threads, RenderAov *aov);
/* The same for rows [y0, y1) only, aov holding W*(y1-y0) pixels, row y0 first. */
void render_reference_rows(const Scene *scene, const RenderSettings *rs, int threads, int y0,
                           int y1, RenderAov *aov);

/* Pixel footprint at unit distance, 2 tan(fov/2) / H: depth errors are
 * counted in footprint * t. */
float render_footprint(const Camera *cam, int height);

/* The ray through pixel (i, j)'s sample (sx, sy) in [0,1)^2 (0.5, 0.5 is the
 * centre), by the camera model of docs/rendering.md. */
void camera_ray(const Camera *cam, int width, int height, float px, float py,
                float origin[3], float dir[3]);

/* The same rays with the basis worked out once per image: camera_view_ray
 * gives bit for bit what camera_ray gives. */
typedef struct CameraView {
    double fw[3], rt[3], up[3];
    double tf, w, h;
    float from[3];
} CameraView;
void camera_view(const Camera *cam, int width, int height, CameraView *v);
void camera_view_ray(const CameraView *v, float px, float py, float origin[3], float dir[3]);
/* The directions of n rays (pixel coordinates px[k], py[k]) into dir[3k..3k+2]:
 * camera_view_ray's, for a tile at once. */
void camera_view_rays(const CameraView *v, int n, const float *px, const float *py, float *dir);

/* ---- marching one ray (REPL march / :trace, tests) -------------------- */

typedef enum { MARCH_HIT, MARCH_MISS_FAR, MARCH_MISS_STEPS } MarchOutcome;

typedef struct MarchParams {
    float eps, eps_floor, relax, max_dist, lipschitz;
    float eps_refine;       /* silhouette test per unit t (refine px x footprint); 0: none */
    float footprint;        /* pixel size at unit distance */
    int max_steps;
    bool camera_inside;     /* the camera is inside the scene's solid: primary hits seen
                               from behind are shaded on the side facing the ray */
} MarchParams;

/* Whether the camera of s starts inside a solid (one evaluation). */
bool camera_inside(const Scene *s);

MarchParams march_params(const Scene *s, const RenderSettings *rs);

typedef struct MarchStep { float t, d; } MarchStep;

typedef struct MarchResult {
    MarchOutcome outcome;
    float t;
    int steps;
    float p[3], n[3];
} MarchResult;

/* Marches one ray; when trace is not NULL, records up to max_trace steps. */
MarchResult march_ray(const Tape *dist, TapeScratch *scratch, const MarchParams *mp,
                      const float o[3], const float dir[3], NormalMethod nm,
                      MarchStep *trace, int max_trace);

/* The field's gradient at p by the given difference scheme (not normalised). */
void field_gradient(const Tape *dist, TapeScratch *scratch, const float p[3],
                    NormalMethod nm, float h, float grad[3]);

#endif
