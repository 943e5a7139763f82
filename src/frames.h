/* frames.h: the times and file names of --frames A..B (docs/cli.md,
 * "Animation").
 *
 * Frame k of a run at N frames per second is rendered at frame_time(k, N),
 * the float nearest k / N; `--time K/N` computes the same float, so a
 * frame is byte for byte the picture of a run of its own at that time.
 * The output is named by a printf-style pattern with exactly one %d or
 * %0Nd (and %% for a percent sign); nothing else is expanded.
 */
#ifndef SDFC_FRAMES_H
#define SDFC_FRAMES_H

#include <stdbool.h>
#include <stddef.h>

/* The float nearest k / fps (one correctly rounded float division, exact
 * operands for k, fps <= 2^24). */
float frame_time(int k, int fps);

/* Whether pattern names frames: one %d or %0Nd (N from 1 to 9), any %%;
 * false with the reason in why ("-o ... needs ..."). */
bool frame_pattern_ok(const char *pattern, char *why, size_t whylen);

/* The name of frame k, in out (false when it does not fit). */
bool frame_name(const char *pattern, int k, char *out, size_t outlen);

#endif
