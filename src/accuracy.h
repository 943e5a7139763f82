/* accuracy.h: how far a render's geometry is from the accuracy reference.
 *
 * A render (render_image_aov) and the reference (render_reference) of the
 * same scene, camera and image size are compared pixel by pixel, by their
 * AOVs (depth, normal, stuck) and the render's linear RGB.  The figures
 * (tests/hard/README.md, docs/rendering.md "Marching"):
 *
 *   wrong_pct       % of pixels whose hit/miss differs from the reference's.
 *                   A pixel is a hit when its depth is not +INFINITY (so a NaN
 *                   depth is a hit, and counted in nonfinite).
 *   stuck_pct       % of pixels whose ray ran out of steps (test.stuck).
 *   depth_p99_px    over the pixels both call hits (finite depths), the 99th
 *                   percentile of |t - t_ref| / (footprint * t_ref), the depth
 *                   error in pixel footprints at the reference's depth;
 *                   footprint = render_footprint(cam, height), t_ref clamped
 *                   below at 1e-6 so that a ray starting on a surface counts.
 *   normal_p99_deg  over the pixels both call hits and that are away from
 *                   edges (below), the 99th percentile of the angle between
 *                   the render's and the reference's normals, in degrees
 *                   (atan2(|a x b|, a . b) in double, exact for small angles;
 *                   a zero or non-finite normal of a hit counts as 180).
 *   nonfinite       NaN/Inf values among the W*H*3 RGB values, the depths
 *                   of the render's hits and the normals of its hits.
 *
 * Percentiles are nearest-rank: the smallest value with at least 99% of
 * the population at or below it (as RenderStats.steps_p99); 0 for an empty
 * population.
 *
 * "Away from edges" (the normal figure's population, counted in `smooth`):
 * the reference sees a smooth surface around the pixel.  The pixel is not
 * on the image border; its reference 3x3 neighbourhood is all hits; every
 * neighbour's reference normal is within ACCURACY_EDGE_MAX_DEG of the
 * centre's (curvature up to that much per pixel is fine: thin rounded
 * things keep their middle); the normals vary smoothly: for each of the
 * four lines through the centre, the mean of the two opposite neighbours'
 * normals is within ACCURACY_EDGE_BEND_DEG of the centre's (a crease in
 * the neighbourhood breaks this); and the depths are continuous: the
 * chord from the centre's reference hit point P_c (its centre ray at
 * t_ref) to each neighbour's P is perpendicular to the mean of their two
 * normals, |m . (P - P_c)| <= sin(ACCURACY_EDGE_BEND_DEG) |P - P_c| |m|
 * with m = n_c + n (exact on a sphere or a plane, so it holds on a plane
 * seen at a grazing angle, where neighbouring depths differ a lot; it
 * fails at a silhouette in front of other geometry, or a step).  So silhouettes,
 * creases, steps, sub-pixel features and pixels next to a miss are left
 * out: there the normal of one centre ray is not a stable quantity.
 * depth_smooth_p99_px is the depth figure over the same population
 * (information, not a gate).
 *
 * Library code: no printing, no exit.
 */
#ifndef SDFC_ACCURACY_H
#define SDFC_ACCURACY_H

#include "render.h"

#include <stddef.h>

#define ACCURACY_EDGE_MAX_DEG 30.0
#define ACCURACY_EDGE_BEND_DEG 2.0

typedef struct AccuracyFigures {
    int width, height;
    long pixels;                 /* width * height */
    long hits, ref_hits;         /* hits of the render, of the reference */
    long both;                   /* both hit: the depth figure's population */
    long smooth;                 /* both hit, away from edges: the normal figure's */
    long wrong;                  /* hit/miss differs */
    long stuck, ref_stuck;       /* rays out of steps (ref_stuck: information) */
    long nonfinite;              /* the sum of the three below */
    long nonfinite_rgb, nonfinite_depth, nonfinite_normal;
    double wrong_pct, stuck_pct;
    double depth_p99_px, depth_max_px;
    double depth_smooth_p99_px;
    double normal_p99_deg, normal_max_deg;
    double steps_mean, ref_steps_mean;   /* field evaluations per primary ray (0 without aov.steps) */
} AccuracyFigures;

/* Compares test (depth and normal required; stuck, steps may be NULL) and
 * its linear RGB (W*H*3, NULL: not counted) with the reference ref (depth
 * and normal required) for the image width x height of camera cam. */
void accuracy_compare(const Camera *cam, int width, int height, const RenderAov *test,
                      const float *rgb, const RenderAov *ref, AccuracyFigures *out);

/* Upper limits: a figure passes when it is strictly below its limit
 * (nonfinite: at most nonfinite_max). */
typedef struct AccuracyGates {
    double wrong_pct, stuck_pct, depth_p99_px, normal_p99_deg;
    long nonfinite_max;
} AccuracyGates;

/* The hard-case gates (tests/hard/README.md): wrong < 0.2 %, stuck < 0.1 %, depth p99 < 0.1 px, normal p99 < 0.1 deg, no NaN/Inf. */
extern const AccuracyGates accuracy_gates_default;

/* The number of gates f fails; msg (may be NULL) gets them, "; "-separated,
 * as "name value (limit L)", or "" when all pass. */
int accuracy_check(const AccuracyFigures *f, const AccuracyGates *g, char *msg, size_t msglen);

/* One line of the figures (no newline), "wrong 0.000% stuck ...";
 * returns what snprintf returns. */
int accuracy_format(const AccuracyFigures *f, char *buf, size_t len);

/* The 8-bit sRGB code PNG output writes for a linear value: the IEC
 * 61966-2-1 curve of [0, 1] (below 0 and NaN: 0, above 1: 1), times 255,
 * rounded (the image plugin's encoding). */
unsigned char accuracy_srgb8(float linear);

/* The fraction (0..1) of pixels of two linear W*H*3 images whose three
 * channels' 8-bit sRGB codes differ by at most 1 (1/255). */
double accuracy_rgb_match(const float *a, const float *b, int width, int height);

#endif
