/* repl_probe.h: the REPL's looks inside a scene's field (:trace, :audit).
 *
 * A Probe holds, for each Shape node of a Scene, the node's own distance
 * tape (scene_shape_tape) and a scratch to evaluate it, made on first use.
 * With them it finds which leaf of the tree gives the distance at a point,
 * prints a march step by step with that leaf, and samples |grad| of every
 * node against its declared Lipschitz bound.  It evaluates only tapes the
 * scene module made (no second interpreter); printing goes to the REPL's
 * output stream, in the formats of docs/repl.md.
 */
#ifndef SDFC_REPL_PROBE_H
#define SDFC_REPL_PROBE_H

#include "scene.h"

#include <stdio.h>

typedef struct Probe Probe;

Probe *probe_new(Scene *scene);
void probe_free(Probe *p);

/* The leaf whose value gives the root's distance at point: from the root,
 * down to the kid whose own value at the point is closest to its parent's.
 * NULL when the scene has no root. */
const Shape *probe_leaf_at(Probe *p, const float point[3]);

/* `name (line N)` of a node, in a static buffer overwritten by the next call. */
const char *probe_node_label(const Shape *sh);

/* :trace: the march of the ray o + t dir (dir unit length) one step per
 * line: t, d and the leaf giving d; marks a sign change of d (overshoot)
 * and ends with the outcome and why the march stopped. */
void probe_trace(Probe *p, const float o[3], const float dir[3], FILE *out);

/* :audit: for each node, the largest |grad| found over its bounds against
 * its declared bound L, and a .lipschitz(X) suggestion where L is exceeded.
 * Returns the number of nodes whose bound is exceeded. */
int probe_audit(Probe *p, FILE *out);

#endif
