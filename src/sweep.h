/* sweep.h: what accuracy costs in time, for one scene (`sdfc --accuracy`,
 * docs/accuracy.md).
 *
 * A sweep renders the scene once at the reference setting (the geometry
 * of render_reference; the colours of a render in double with a tight
 * cone, a tight silhouette threshold and many steps), then once as it
 * stands (the row of knob "default"), then once per value of each knob,
 * every other knob at the scene's own setting (each render twice, the
 * faster frame time kept).  Each row gives the frame
 * time, the field evaluations per pixel and the errors against the
 * reference (accuracy.h): stuck and wrong pixels in %, the depth error's
 * p99 in pixel footprints, the normal error's p99 in degrees (away from
 * edges), and the p99 of the 8-bit colour error over all pixels.
 *
 * Knobs (a value list each; the default sweep is sweep_default_knobs):
 *   eps        the cone, in pixels                  2,1,0.5,0.25,0.1
 *   refine     the silhouette threshold, in pixels  off,0.1,0.05,0.01,0.002
 *   max_steps  the step limit                       32,64,128,256,512,1024
 *   relax      over-relaxation                      1,1.2,1.4,1.6,1.8
 *   normals    central,tetra,dual,forward
 *   precision  float,double
 *   shadow_k   softness of soft shadows (only when a light has one)
 *   ao         AO samples (only when the scene has ao)
 *   aa         samples per pixel side (only when the scene has aa)
 *
 * Library code: no printing; progress through a callback.
 */
#ifndef SDFC_SWEEP_H
#define SDFC_SWEEP_H

#include "render.h"

#include <stddef.h>

enum { SWEEP_MAX_VALUES = 16, SWEEP_NAME = 24 };

typedef struct SweepKnob {
    char name[SWEEP_NAME];
    int nvalues;
    char values[SWEEP_MAX_VALUES][SWEEP_NAME];
} SweepKnob;

typedef struct SweepRow {
    char knob[SWEEP_NAME], value[SWEEP_NAME];
    double time_ms, evals_per_px, stuck_pct, wrong_pct, depth_p99_px, normal_p99_deg, color_p99;
} SweepRow;

/* The CSV header, exactly: knob,value,time_ms,evals_per_px,... */
extern const char sweep_csv_header[];

/* Parses "name=v1,v2,..." into k, checking the name and every value;
 * false with the reason in msg. */
bool sweep_parse_knob(const char *spec, SweepKnob *k, char *msg, size_t msglen);

/* The default sweep for s: the knobs that apply to it, with their values;
 * returns how many (at most max). */
int sweep_default_knobs(const Scene *s, SweepKnob *out, int max);

/* Sets knob = value in rs (and the scene's lights for shadow_k, which the
 * caller restores); false with the reason in msg when the value is bad. */
bool sweep_apply(Scene *s, RenderSettings *rs, const char *knob, const char *value, char *msg,
                 size_t msglen);

typedef void (*SweepProgress)(void *user, int done, int total, const char *knob, const char *value);

/* Runs the sweep of s at the settings base (the scene's, with the command
 * line's): the reference, the default row, then each knob's values.
 * Returns the number of rows in *rows (mem_free them), or -1 with msg. */
int sweep_run(Scene *s, const RenderSettings *base, int threads, const SweepKnob *knobs,
              int nknobs, SweepRow **rows, SweepProgress progress, void *user, char *msg,
              size_t msglen);

/* The row as a CSV line (no newline), in the header's order. */
int sweep_format_csv(const SweepRow *r, char *buf, size_t len);

/* The indices of the rows on the Pareto front of (time_ms, color_p99)
 * among rows[0..n): no other row is both faster and at most as wrong.
 * on_front[i] set for each; returns their number. */
int sweep_pareto(const SweepRow *rows, int n, bool *on_front);

#endif
