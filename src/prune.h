/* prune.h: the distance tape pruned per cell of space, for the renderer.
 *
 * A PruneCache is one thread's tree of cells over a root box (the scene's
 * clip box, or the camera's reach): each cell holds tape_prune of its
 * parent's tape over the cell, built the first time a point falls in it,
 * so that a point far from most of a scene's shapes is evaluated by the
 * few near it (prune.c says where cells stop splitting).
 * prune_eval groups a batch of points by leaf and runs each group on its
 * leaf's tape; a point outside the root (or NaN) runs on the full tape.
 * Every tape gives the full tape's bits at the points of its cell
 * (tape.h), so results are those of tape_eval whatever the cache holds:
 * caches of different threads, built in different orders, give the same
 * image.  Not thread-safe: one cache per thread.  A tape of PRUNE_MIN_FULL
 * instructions or fewer is not pruned (all on the full tape) unless the
 * environment has SDFC_PRUNE_ALL=1 (for the tests: tests/t_prune.sh).
 *
 * Cells' tapes may be compiled to machine code (mcode.h): with
 * prune_use_mcode, a cell's tape is compiled when it first runs, or, with
 * SDFC_MCODE_AFTER=N in the environment, once it has run on N points
 * interpreted (for measuring: docs/performance.md, "Pruning").  The
 * cache owns that code and frees it with its cells.
 */
#ifndef SDFC_PRUNE_H
#define SDFC_PRUNE_H

#include "tape.h"

#include <stdbool.h>
#include <stdint.h>

typedef struct PruneCache PruneCache;

/* A cache for the tape t (output 0 used) over the box [lo, hi], for a
 * camera at eye whose pixels are footprint wide at unit distance (cells
 * are not split much below a few pixels). */
PruneCache *prune_cache_new(const Tape *t, const float lo[3], const float hi[3],
                            const float eye[3], float footprint);
void prune_cache_free(PruneCache *pc);       /* NULL is fine */
/* Whether cells' tapes may be compiled to machine code (default: not;
 * the renderer asks for it where the whole tape would be, above). */
void prune_use_mcode(PruneCache *pc, bool on);

/* out[i] = output 0 of the tape at (x[i], y[i], z[i]), i < n: tape_eval's
 * bits.  hint (n, or NULL): per point, where to start looking for its cell
 * (a cell this call gave back for the point's ray's last point, or -1); on
 * return, the point's cell.  A hint changes no value, only how quickly
 * the cell is found. */
void prune_eval(PruneCache *pc, TapeScratch *s, const float *x, const float *y,
                const float *z, int n, float *out, int *hint);
/* tape_eval_grad's gradient at the points (value not wanted). */
void prune_eval_grad(PruneCache *pc, TapeScratch *s, const float *x, const float *y,
                     const float *z, int n, float *gx, float *gy, float *gz);

typedef struct PruneStats {
    uint64_t points;                         /* points evaluated */
    uint64_t instrs;                         /* instructions run, summed over points */
    uint64_t tapes;                          /* cells built (one tape_prune each) */
    uint64_t groups;                         /* tape runs (groups of a batch) */
    uint64_t compiled;                       /* cells' tapes compiled to machine code */
    double compile_ms;                       /* the time that took */
} PruneStats;
/* Whether the cache prunes (false: a short tape or a root box not finite,
 * every point on the full tape). */
bool prune_active(const PruneCache *pc);
/* Counts in *st n points run on the whole tape t (unpruned). */
void prune_stats_whole(PruneStats *st, const Tape *t, int n);
/* Adds the cache's counters to *st. */
void prune_stats_add(const PruneCache *pc, PruneStats *st);

#endif
