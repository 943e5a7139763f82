/* crosscheck.h: running emitted GLSL without a GPU, on Mesa's llvmpipe, and
 * comparing it with the CPU backend.
 *
 * libEGL and libGLESv2 are dlopen()ed when first needed (never linked), on
 * an EGL_PLATFORM_SURFACELESS_MESA display with a GLES 3 context and a
 * float framebuffer; without them the calls fail with a message saying
 * which Debian packages to install.
 */
#ifndef SDFC_CROSSCHECK_H
#define SDFC_CROSSCHECK_H

#include "scene.h"

#include <stdbool.h>
#include <stddef.h>

typedef struct GlHarness GlHarness;

GlHarness *gl_open(char *err, size_t errlen);
void gl_close(GlHarness *g);
/* The value of the uniform sdfc_time in what the harness runs from now on
 * (0 until set): the scene's time, docs/glsl.md. */
void gl_set_time(GlHarness *g, float seconds);

/* Evaluates `float entry(vec3 p)` of a paste snippet at n points (xyz
 * interleaved) into out; false with the compile log in err. */
bool gl_eval_points(GlHarness *g, const char *snippet, const char *entry,
                    const float *xyz, int n, float *out, char *err, size_t errlen);

/* Renders a full GLSL ES 3.00 fragment shader (as glsl_emit GLSL_FULL
 * gives) at w×h; rgb receives w*h*3 linear floats, row 0 on top.
 * frame_ms (NULL: not wanted): the time of one frame, draw and read-back,
 * measured on a second draw after a first that lets the driver compile the
 * shader (llvmpipe compiles on first use). */
bool gl_render_full(GlHarness *g, const char *shader, int w, int h, float *rgb,
                    double *frame_ms, char *err, size_t errlen);

typedef struct CrossCheckReport {
    int npoints;
    double max_abs;             /* max |d_gl - d_cpu| */
    double p99_abs;
    double max_scaled;          /* max |d_gl - d_cpu| / max(1, |d_cpu|) */
    double tolerance;           /* on the scaled difference */
    float worst[3];             /* where max_scaled was found */
    float worst_gl, worst_cpu;  /* the two distances there */
    int nfailed;                /* points past the tolerance */
    bool pass;
} CrossCheckReport;

/* The numeric cross-check of `sdfc --cross-check`: points on a grid over
 * the scene's bounds plus points within a pixel of the surface (at least
 * min_points), GLSL vs tape.  false with err when GL itself failed. */
bool crosscheck_scene(const Scene *s, int min_points, double tolerance,
                      CrossCheckReport *r, char *err, size_t errlen);

/* The defaults of `sdfc --cross-check`: |d_gl - d_cpu| <= 1e-4 * max(1, |d_cpu|)
 * at 4,096 points or more. */
#define CROSSCHECK_TOLERANCE 1e-4
#define CROSSCHECK_MIN_POINTS 4096

/* The points crosscheck_scene uses (at least min_points; <= 0: the
 * default), xyz interleaved in *xyz (mem_alloc; the caller frees): a
 * k×k×k grid over the scene's bounds padded by 10% (an unbounded scene: cut
 * to a cube around the camera's target as wide as the camera is far), and
 * camera-ray hits jittered by ±one pixel footprint per axis.  The same
 * scene gives the same points.  The bounds are used when the caller has
 * run scene_compute_bounds (crosscheck_scene too). */
int crosscheck_points(const Scene *s, int min_points, float **xyz);

/* Fills r from the two evaluations of n points (xyz interleaved): max and
 * 99th percentile of |gl - cpu|, the max scaled difference and where it is;
 * pass when it is within tolerance (<= 0: CROSSCHECK_TOLERANCE).  Two NaNs
 * agree, one NaN differs infinitely. */
void crosscheck_compare(const float *xyz, const float *gl, const float *cpu, int n,
                        double tolerance, CrossCheckReport *r);

/* The full shader (glsl_emit GLSL_FULL with rs; NULL: the scene's settings)
 * rendered on llvmpipe at rs->width × rs->height: rgb receives W*H*3
 * floats, row 0 on top, as the shader writes them.  false with err when
 * the GLSL backend or GL failed (`sdfc --gl-render`).  frame_ms: as
 * gl_render_full's (NULL: not wanted). */
bool crosscheck_render_gl(const Scene *s, const RenderSettings *rs, float *rgb,
                          double *frame_ms, char *err, size_t errlen);

#endif
