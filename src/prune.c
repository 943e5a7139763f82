/* prune.c: per-cell pruned tapes for the renderer (prune.h).
 *
 * The cells form a tree over the root box: a cell splits in two along each
 * axis at least half as long as its longest, so that cells tend to cubes
 * whatever the root's shape.  A cell's tape is tape_prune of its parent's
 * over the cell's own box.  A point climbs from its hint (its ray's last
 * cell, prune.h) or else the last point's leaf to the nearest cell whose
 * box holds it (the root at worst), then descends by
 * comparing its coordinates with the cells' midpoints (p <= mid: the lower
 * child, whose box ends at mid), so the leaf it reaches holds it.  The
 * boxes are float boxes and the points float points: the enclosures of
 * tape_prune are for exactly these.
 */
#include "prune.h"

#include "mcode.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* A cell is a leaf when its tape is PRUNE_SHORT instructions or fewer, when
 * it is PRUNE_DEPTH deep, or when its tape, short (PRUNE_EAGER or fewer), is
 * no shorter than 7/8 of the tape three levels up: levels that prune little
 * cost more cells than they save.  (Big cells prune little even where small
 * ones prune much, so one level without progress is not enough to stop,
 * and a long tape always splits.)  Nor is a cell split when
 * it is narrower than PRUNE_PIXELS pixels at its distance from the eye:
 * that bounds the cells a frame builds by its pixels, not by its scene.
 * And a cell that may split does so only once PRUNE_VISITS points have
 * fallen in it, so that building its children (an interval pass over its
 * tape each) is paid for by evaluations that their shorter tapes save. */
/* (PRUNE_PIXELS: 48 was among the quickest of 20 to 64 for 300 to 2000
 * spheres at 800x600, with the cells' tapes in machine code;
 * docs/performance.md, "Pruning".) */
enum { PRUNE_DEPTH = 12, PRUNE_SHORT = 12, PRUNE_PIXELS = 48, PRUNE_VISITS = 512 };
/* A cell whose tape is longer splits at once: one point on it costs about
 * what building a child does. */
enum { PRUNE_EAGER = 128 };
/* A tape this short is not pruned at all: grouping the points costs more
 * than the shorter tapes save (instructions per 800x600 frame, cachegrind:
 * 10 spheres, 67 long, 1.21x pruned; 30 spheres, 159 long, 1.20x; 100
 * spheres, 465 long, 0.96x; 1000 spheres, 4197 long, 0.10x), and in time
 * the examples just above 512 lost (noise.sdf, 588 long, 2.3x slower
 * pruned; primitives.sdf, 721 long, 2.2x): docs/performance.md. */
enum { PRUNE_MIN_FULL = 1024 };
/* The cache starts again when its tapes outgrow this many instructions
 * (about 24 bytes each). */
enum { PRUNE_MAX_INSTRS = 4 << 20 };
/* Cells' machine code (prune.h): compiling costs about 15 us a cell's tape
 * (1000 spheres at 800x600, 1 thread: 291 cells in 4-5 ms), which the
 * machine code's speed over the interpreter repays within a few hundred
 * points; with cells of 48 pixels most cells get thousands. */

typedef struct Cell {
    float lo[3], hi[3], mid[3];
    const Tape *tape;
    int kids[8];                         /* -1: not built yet */
    unsigned char axes;                  /* bit a: split along axis a; 0: a leaf */
    unsigned char split_axes;            /* axes once PRUNE_VISITS points came */
    int visits;
    unsigned char depth;
    int parent;                          /* -1 for the root */
    /* the batch that last used it (mark), and its points' group there */
    unsigned mark;
    int slot;
    /* machine code of its tape (prune_use_mcode), made by the highest
     * cell with the same tape (its owner: tape_prune may give a child its
     * parent's tape), and the points that ran on the tape uncompiled */
    TapeNativeFn code;
    long interpreted;
} Cell;

struct PruneCache {
    const Tape *full;
    bool on;                             /* false: a short tape or a root box not finite */
    float root_lo[3], root_hi[3];
    float eye[3], footprint;             /* cells narrower than PRUNE_PIXELS there stay whole */
    Arena *arena;                        /* the cells' tapes */
    Cell *cells;
    int ncells, cap;
    long instrs;                         /* held in the cells' own tapes */
    unsigned epoch;
    /* a batch: per point its group and place, the grouped points */
    int *pos;
    float *gx, *gy, *gz, *go[3];
    int bcap;
    const Tape **gtape;
    int *gcount, *gstart;
    int gcap;
    TapeScratch *scratch;                /* tape_prune's work space */
    bool mcode;                          /* compile cells' tapes (prune_use_mcode) */
    McodeHeap *heap;                     /* their code, freed with the cells */
    long mcode_after;                    /* $SDFC_MCODE_AFTER (prune.h) */
    int *gcell;                          /* per group: the cell whose tape it runs, -1 full */
    PruneStats st;
};

static void cell_split(const PruneCache *pc, Cell *c, int up_len)
{
    float ext[3], big = 0;
    double d2 = 0;                       /* squared distance from the eye to the cell */
    for (int a = 0; a < 3; a++) {
        ext[a] = c->hi[a] - c->lo[a];
        big = ext[a] > big ? ext[a] : big;
        c->mid[a] = c->lo[a] + ext[a] * 0.5f;
        double e = pc->eye[a] < c->lo[a] ? c->lo[a] - pc->eye[a]
                 : pc->eye[a] > c->hi[a] ? pc->eye[a] - c->hi[a] : 0;
        d2 += e * e;
    }
    c->axes = c->split_axes = 0;
    double narrow = (double)PRUNE_PIXELS * pc->footprint;
    if (c->depth >= PRUNE_DEPTH || c->tape->ncode <= PRUNE_SHORT || !(big > 0) ||
        (double)big * big < narrow * narrow * d2 ||
        (up_len > 0 && c->tape->ncode <= PRUNE_EAGER && c->tape->ncode * 8 > up_len * 7))
        return;
    for (int a = 0; a < 3; a++)
        if (ext[a] >= 0.5f * big)
            c->split_axes |= (unsigned char)(1u << a);
}

static int cell_add(PruneCache *pc, const float lo[3], const float hi[3], const Tape *t,
                    int depth, int parent)
{
    if (pc->ncells == pc->cap) {
        pc->cap = pc->cap ? pc->cap * 2 : 256;
        pc->cells = mem_realloc(pc->cells, (size_t)pc->cap * sizeof *pc->cells);
    }
    Cell *c = &pc->cells[pc->ncells];
    memset(c, 0, sizeof *c);
    memcpy(c->lo, lo, sizeof c->lo);
    memcpy(c->hi, hi, sizeof c->hi);
    for (int k = 0; k < 8; k++)
        c->kids[k] = -1;
    c->depth = (unsigned char)depth;
    c->parent = parent;
    Interval b[3];
    for (int a = 0; a < 3; a++)
        b[a] = (Interval){ lo[a], hi[a] };
    c->tape = tape_prune(t, pc->scratch, b[0], b[1], b[2], pc->arena);
    if (c->tape != t)
        pc->instrs += c->tape->ncode;
    c->mark = 0;
    int up = parent;                     /* three levels up */
    for (int k = 0; k < 2 && up >= 0; k++)
        up = pc->cells[up].parent;
    cell_split(pc, c, up >= 0 ? pc->cells[up].tape->ncode : 0);
    pc->st.tapes++;
    return pc->ncells++;
}

static void free_codes(PruneCache *pc)
{
    mcode_heap_free(pc->heap);
    pc->heap = NULL;
}

/* (Re)starts the tree: the root cell alone. */
static void cache_reset(PruneCache *pc)
{
    free_codes(pc);
    arena_free(pc->arena);
    pc->arena = arena_new_huge();
    pc->ncells = 0;
    pc->instrs = 0;
    cell_add(pc, pc->root_lo, pc->root_hi, pc->full, 0, -1);
}

PruneCache *prune_cache_new(const Tape *t, const float lo[3], const float hi[3],
                            const float eye[3], float footprint)
{
    PruneCache *pc = mem_alloc(sizeof *pc);
    pc->scratch = tape_scratch_new(t);
    memcpy(pc->eye, eye, sizeof pc->eye);
    pc->footprint = footprint;
    pc->full = t;
    const char *all = getenv("SDFC_PRUNE_ALL");          /* tests: short tapes too */
    pc->on = t->noutputs >= 1 && (t->ncode > PRUNE_MIN_FULL || (all && *all == '1'));
    for (int a = 0; a < 3; a++) {
        pc->root_lo[a] = lo[a];
        pc->root_hi[a] = hi[a];
        if (!(isfinite(lo[a]) && isfinite(hi[a]) && lo[a] <= hi[a]))
            pc->on = false;
    }
    if (pc->on)
        cache_reset(pc);
    return pc;
}

void prune_cache_free(PruneCache *pc)
{
    if (!pc)
        return;
    free_codes(pc);
    arena_free(pc->arena);
    mem_free(pc->cells);
    mem_free(pc->gcell);
    mem_free(pc->pos);
    mem_free(pc->gx);
    mem_free(pc->gy);
    mem_free(pc->gz);
    for (int k = 0; k < 3; k++)
        mem_free(pc->go[k]);
    mem_free(pc->gtape);
    mem_free(pc->gcount);
    mem_free(pc->gstart);
    tape_scratch_free(pc->scratch);
    mem_free(pc);
}

static bool cell_holds(const Cell *c, const float p[3])
{
    for (int a = 0; a < 3; a++)
        if (!(p[a] >= c->lo[a] && p[a] <= c->hi[a]))
            return false;                /* NaN too */
    return true;
}

/* The leaf that holds p, below cell k (which holds it), built on the way
 * down. */
static int find_leaf(PruneCache *pc, int k, const float p[3])
{
    for (;;) {
        Cell *c = &pc->cells[k];
        if (!c->axes) {
            if (!c->split_axes ||
                (c->tape->ncode <= PRUNE_EAGER && ++c->visits < PRUNE_VISITS))
                break;
            c->axes = c->split_axes;
        }
        int ci = 0;
        for (int a = 0; a < 3; a++)
            if ((c->axes >> a & 1) && p[a] > c->mid[a])
                ci |= 1 << a;
        int kid = c->kids[ci];
        if (kid < 0) {
            float lo[3], hi[3];
            for (int a = 0; a < 3; a++) {
                bool split = c->axes >> a & 1, up = ci >> a & 1;
                lo[a] = split && up ? c->mid[a] : c->lo[a];
                hi[a] = split && !up ? c->mid[a] : c->hi[a];
            }
            kid = cell_add(pc, lo, hi, c->tape, c->depth + 1, k);
            pc->cells[k].kids[ci] = kid;     /* cells may have moved */
        }
        k = kid;
    }
    return k;
}

static void batch_fit(PruneCache *pc, int n)
{
    if (n > pc->bcap) {
        int cap = pc->bcap ? pc->bcap : 256;
        while (cap < n)
            cap *= 2;
        pc->pos = mem_realloc(pc->pos, (size_t)cap * sizeof *pc->pos);
        pc->gx = mem_realloc(pc->gx, (size_t)cap * sizeof(float));
        pc->gy = mem_realloc(pc->gy, (size_t)cap * sizeof(float));
        pc->gz = mem_realloc(pc->gz, (size_t)cap * sizeof(float));
        for (int k = 0; k < 3; k++)
            pc->go[k] = mem_realloc(pc->go[k], (size_t)cap * sizeof(float));
        pc->bcap = cap;
    }
    if (n + 1 > pc->gcap) {
        pc->gcap = pc->bcap + 1;
        pc->gtape = mem_realloc(pc->gtape, (size_t)pc->gcap * sizeof *pc->gtape);
        pc->gcount = mem_realloc(pc->gcount, (size_t)pc->gcap * sizeof *pc->gcount);
        pc->gstart = mem_realloc(pc->gstart, (size_t)pc->gcap * sizeof *pc->gstart);
        pc->gcell = mem_realloc(pc->gcell, (size_t)pc->gcap * sizeof *pc->gcell);
    }
}

/* Groups the n points: pc->gx.. hold them group by group, pos[i] is point
 * i's place there; returns the number of groups (gtape, gcount, gstart).
 * Each point runs on the tape of the leaf it finds (docs/performance.md,
 * "Pruning": running a cell's few points on an ancestor's tape with their
 * neighbours' did not pay for the pass that chose it). */
static int group_points(PruneCache *pc, const float *x, const float *y, const float *z, int n,
                        int *hint)
{
    if (pc->instrs > PRUNE_MAX_INSTRS)
        cache_reset(pc);
    batch_fit(pc, n);
    if (++pc->epoch == 0) {              /* wrapped: no cell may keep an old mark */
        for (int k = 0; k < pc->ncells; k++)
            pc->cells[k].mark = 0;
        pc->epoch = 1;
    }
    int ng = 0, full_slot = -1, prev = -1;
    for (int i = 0; i < n; i++) {
        float p[3] = { x[i], y[i], z[i] };
        int k = hint && hint[i] >= 0 && hint[i] < pc->ncells ? hint[i] : prev >= 0 ? prev : 0;
        const Cell *h = &pc->cells[k];
        /* mostly: in the same leaf, which will not split (one branch) */
        bool same = (p[0] >= h->lo[0]) & (p[0] <= h->hi[0]) & (p[1] >= h->lo[1]) &
                    (p[1] <= h->hi[1]) & (p[2] >= h->lo[2]) & (p[2] <= h->hi[2]) &
                    !(h->axes | h->split_axes);
        if (!same) {
            while (k >= 0 && !cell_holds(&pc->cells[k], p))
                k = pc->cells[k].parent;
            k = k < 0 ? -1 : find_leaf(pc, k, p);
        }
        if (hint)
            hint[i] = k;
        int g;
        if (k < 0) {
            if (full_slot < 0) {
                full_slot = ng++;
                pc->gtape[full_slot] = pc->full;
                pc->gcell[full_slot] = -1;
                pc->gcount[full_slot] = 0;
            }
            g = full_slot;
        } else {
            prev = k;
            Cell *c = &pc->cells[k];
            if (c->mark != pc->epoch) {  /* the batch's first point in it */
                c->mark = pc->epoch;
                c->slot = ng++;
                pc->gtape[c->slot] = c->tape;
                pc->gcell[c->slot] = k;
                pc->gcount[c->slot] = 0;
            }
            g = c->slot;
        }
        pc->gcount[g]++;
        pc->pos[i] = g;
    }
    int at = 0;
    for (int g = 0; g < ng; g++) {
        pc->gstart[g] = at;
        at += pc->gcount[g];
        pc->gcount[g] = 0;
    }
    for (int i = 0; i < n; i++) {
        int g = pc->pos[i], j = pc->gstart[g] + pc->gcount[g]++;
        pc->pos[i] = j;
        pc->gx[j] = x[i];
        pc->gy[j] = y[i];
        pc->gz[j] = z[i];
    }
    for (int g = 0; g < ng; g++)
        pc->st.instrs += (uint64_t)pc->gtape[g]->ncode * (uint64_t)pc->gcount[g];
    pc->st.points += (uint64_t)n;
    pc->st.groups += (uint64_t)ng;
    return ng;
}

void prune_use_mcode(PruneCache *pc, bool on)
{
    const char *after = getenv("SDFC_MCODE_AFTER");
    pc->mcode = on && mcode_available();
    pc->mcode_after = pc->mcode && after && *after ? atol(after) : 0;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* The machine code of cell k's tape about to run on m points, or NULL
 * (the full tape, k < 0, is interpreted: few points fall outside the
 * root), compiled once mcode_after points have run on it.  A tape
 * mcode_compile refuses is not asked again (interpreted is then -1). */
static TapeNativeFn cell_code(PruneCache *pc, int k, int m)
{
    if (k < 0)
        return NULL;
    while (pc->cells[k].parent >= 0 && pc->cells[pc->cells[k].parent].tape == pc->cells[k].tape)
        k = pc->cells[k].parent;         /* the owner */
    Cell *c = &pc->cells[k];
    if (c->code)
        return c->code;
    if (c->interpreted < 0)
        return NULL;
    c->interpreted += m;
    if (c->interpreted < pc->mcode_after)
        return NULL;
    double t0 = now_ms();
    if (!pc->heap)
        pc->heap = mcode_heap_new();
    c->code = mcode_compile_into(pc->heap, c->tape);
    pc->st.compile_ms += now_ms() - t0;
    if (!c->code) {
        c->interpreted = -1;
        return NULL;
    }
    pc->st.compiled++;
    return c->code;
}

void prune_stats_whole(PruneStats *st, const Tape *t, int n)
{
    st->instrs += (uint64_t)t->ncode * (uint64_t)n;
    st->points += (uint64_t)n;
    st->groups++;
}

void prune_eval(PruneCache *pc, TapeScratch *s, const float *x, const float *y,
                const float *z, int n, float *out, int *hint)
{
    if (n <= 0)
        return;
    if (!pc->on) {
        float *outs[1] = { out };
        tape_eval(pc->full, s, x, y, z, n, outs);
        prune_stats_whole(&pc->st, pc->full, n);
        return;
    }
    int ng = group_points(pc, x, y, z, n, hint);
    for (int g = 0; g < ng; g++) {
        int a = pc->gstart[g];
        TapeNativeFn fn = pc->mcode ? cell_code(pc, pc->gcell[g], pc->gcount[g]) : NULL;
        if (fn) {
            fn(pc->gx + a, pc->gy + a, pc->gz + a, pc->gcount[g], pc->go[0] + a);
        } else {
            float *outs[1] = { pc->go[0] + a };
            tape_eval(pc->gtape[g], s, pc->gx + a, pc->gy + a, pc->gz + a, pc->gcount[g], outs);
        }
    }
    for (int i = 0; i < n; i++)
        out[i] = pc->go[0][pc->pos[i]];
}

void prune_eval_grad(PruneCache *pc, TapeScratch *s, const float *x, const float *y,
                     const float *z, int n, float *gx, float *gy, float *gz)
{
    if (n <= 0)
        return;
    if (!pc->on) {
        tape_eval_grad(pc->full, s, x, y, z, n, NULL, gx, gy, gz);
        prune_stats_whole(&pc->st, pc->full, n);
        return;
    }
    int ng = group_points(pc, x, y, z, n, NULL);
    for (int g = 0; g < ng; g++) {
        int a = pc->gstart[g];
        tape_eval_grad(pc->gtape[g], s, pc->gx + a, pc->gy + a, pc->gz + a, pc->gcount[g], NULL,
                       pc->go[0] + a, pc->go[1] + a, pc->go[2] + a);
    }
    for (int i = 0; i < n; i++) {
        gx[i] = pc->go[0][pc->pos[i]];
        gy[i] = pc->go[1][pc->pos[i]];
        gz[i] = pc->go[2][pc->pos[i]];
    }
}

bool prune_active(const PruneCache *pc) { return pc && pc->on; }

void prune_stats_add(const PruneCache *pc, PruneStats *st)
{
    if (!pc)
        return;
    st->points += pc->st.points;
    st->instrs += pc->st.instrs;
    st->tapes += pc->st.tapes;
    st->groups += pc->st.groups;
    st->compiled += pc->st.compiled;
    st->compile_ms += pc->st.compile_ms;
}
