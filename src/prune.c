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
 *
 * The tree is shared (PruneTree): each thread has a PruneCache of its own
 * over it (prune_cache_share), with its batch buffers and its marks of
 * which cells a batch uses, so that a cell is built and compiled once
 * whichever thread first needs it.  A cell, once published, changes only
 * in its atomics: its children (-1 until built, then set once under the
 * tree's lock, release-stored after the child is written), whether it has
 * split (axes: a thread that reads 0 late runs the cell's own tape, which
 * gives the same bits), its visits and its machine code (set once under
 * the lock).  Cells live in blocks that never move, so a cell index read
 * from a child or a hint stays valid.
 */
#include "prune.h"

#include "mcode.h"

#include <assert.h>
#include <math.h>
#include <pthread.h>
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
/* Once the cells' tapes hold this many instructions (about 24 bytes
 * each), new cells take their parent's tape and do not split; and a tree
 * holds at most CELL_BLOCK * CELL_BLOCKS cells (a full tree's points stay
 * in the cells they reach). */
enum { PRUNE_MAX_INSTRS = 4 << 20, CELL_BLOCK = 1024, CELL_BLOCKS = 1024 };
/* Cells' machine code (prune.h): compiling costs about 15 us a cell's tape
 * (1000 spheres at 800x600, 1 thread: 291 cells in 4-5 ms), which the
 * machine code's speed over the interpreter repays within a few hundred
 * points; with cells of 48 pixels most cells get thousands. */

typedef struct Cell {
    float lo[3], hi[3], mid[3];
    const Tape *tape;
    int kids[8];                         /* atomic: -1, not built yet */
    unsigned char axes;                  /* atomic; bit a: split along axis a; 0: a leaf */
    unsigned char split_axes;            /* axes once PRUNE_VISITS points came */
    unsigned char depth;
    unsigned char refused;               /* atomic: mcode_compile refused the tape */
    long visits;                         /* atomic */
    int parent;                          /* -1 for the root */
    /* machine code of its tape (prune_use_mcode; atomic), made by the
     * highest cell with the same tape (its owner: tape_prune may give a
     * child its parent's tape), and the points that ran on the tape
     * uncompiled (atomic) */
    TapeNativeFn code;
    long interpreted;
} Cell;

typedef struct LocalCell {
    _Alignas(64) float lo[3], hi[3];     /* a line each: a point reads one */
    const Tape *tape;
    unsigned mark;
    int slot;
    bool may_split;                      /* split_axes != 0 */
    TapeNativeFn code;                   /* its tape's machine code, once known */
} LocalCell;

typedef struct PruneTree {
    const Tape *full;
    bool on;                             /* false: a short tape or a root box not finite */
    float root_lo[3], root_hi[3];
    float eye[3], footprint;             /* cells narrower than PRUNE_PIXELS there stay whole */
    pthread_mutex_t lock;                /* building cells and compiling their tapes */
    Arena *arena;                        /* the cells' tapes */
    Cell *block[CELL_BLOCKS];            /* cell k: block[k / CELL_BLOCK][k % CELL_BLOCK] */
    int ncells;                          /* written under the lock */
    long instrs;                         /* held in the cells' own tapes; under the lock */
    TapeScratch *scratch;                /* tape_prune's work space; under the lock */
    bool mcode;                          /* compile cells' tapes (prune_use_mcode) */
    McodeHeap *heap;                     /* their code, freed with the cells; under the lock */
    long mcode_after;                    /* $SDFC_MCODE_AFTER (prune.h) */
} PruneTree;

struct PruneCache {
    PruneTree *tree;
    bool own;                            /* the tree is this cache's (prune_cache_new) */
    /* per cell this thread has reached: a copy of what a point's leaf is
     * found by (the tree's cells are shared, these on a line of their own
     * each), and the batch that last used it (mark) with its points' group
     * there (slot); tape NULL: not reached yet */
    LocalCell *local;
    int lcap;
    unsigned epoch;
    /* a batch: per point its group and place, the grouped points */
    int *pos;
    float *gx, *gy, *gz, *go[3];
    int bcap;
    const Tape **gtape;
    int *gcount, *gstart;
    int gcap;
    int *gcell;                          /* per group: the cell whose tape it runs, -1 full */
    PruneStats st;
};

/* *n += by, read and written atomically but not in one atomic step: two
 * threads may count a visit between them once, which delays a split or a
 * compile by a point, where a locked add on every point made the
 * 1000-sphere frame 2-3% slower on one thread. */
static long count_up(long *n, long by)
{
    long v = __atomic_load_n(n, __ATOMIC_RELAXED) + by;
    __atomic_store_n(n, v, __ATOMIC_RELAXED);
    return v;
}

static Cell *cell_at(const PruneTree *tr, int k)
{
    return &tr->block[k / CELL_BLOCK][k % CELL_BLOCK];
}

static void cell_split(const PruneTree *pc, Cell *c, int up_len)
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

/* A new cell over [lo, hi] pruned from tape t (under the tree's lock, or
 * before any cache runs); its index, or -1 when the tree is full.  The
 * building is counted in *st. */
static int cell_add(PruneTree *tr, const float lo[3], const float hi[3], const Tape *t,
                    int depth, int parent, PruneStats *st)
{
    int k = tr->ncells;
    if (k == CELL_BLOCK * CELL_BLOCKS)
        return -1;
    if (!tr->block[k / CELL_BLOCK])
        tr->block[k / CELL_BLOCK] = mem_alloc_lines(CELL_BLOCK * sizeof(Cell));
    Cell *c = cell_at(tr, k);
    memset(c, 0, sizeof *c);
    memcpy(c->lo, lo, sizeof c->lo);
    memcpy(c->hi, hi, sizeof c->hi);
    for (int j = 0; j < 8; j++)
        c->kids[j] = -1;
    c->depth = (unsigned char)depth;
    c->parent = parent;
    bool full = tr->instrs > PRUNE_MAX_INSTRS;
    if (full) {
        c->tape = t;
    } else {
        Interval b[3];
        for (int a = 0; a < 3; a++)
            b[a] = (Interval){ lo[a], hi[a] };
        c->tape = tape_prune(t, tr->scratch, b[0], b[1], b[2], tr->arena);
        if (c->tape != t)
            tr->instrs += c->tape->ncode;
    }
    int up = parent;                     /* three levels up */
    for (int j = 0; j < 2 && up >= 0; j++)
        up = cell_at(tr, up)->parent;
    cell_split(tr, c, up >= 0 ? cell_at(tr, up)->tape->ncode : 0);
    if (full)
        c->split_axes = 0;
    st->tapes++;
    __atomic_store_n(&tr->ncells, k + 1, __ATOMIC_RELEASE);
    return k;
}

static PruneTree *tree_new(const Tape *t, const float lo[3], const float hi[3],
                           const float eye[3], float footprint, PruneStats *st)
{
    PruneTree *tr = mem_alloc(sizeof *tr);
    pthread_mutex_init(&tr->lock, NULL);
    tr->scratch = tape_scratch_new(t);
    memcpy(tr->eye, eye, sizeof tr->eye);
    tr->footprint = footprint;
    tr->full = t;
    const char *all = getenv("SDFC_PRUNE_ALL");          /* tests: short tapes too */
    tr->on = t->noutputs >= 1 && (t->ncode > PRUNE_MIN_FULL || (all && *all == '1'));
    for (int a = 0; a < 3; a++) {
        tr->root_lo[a] = lo[a];
        tr->root_hi[a] = hi[a];
        if (!(isfinite(lo[a]) && isfinite(hi[a]) && lo[a] <= hi[a]))
            tr->on = false;
    }
    if (tr->on) {
        tr->arena = arena_new_huge();
        cell_add(tr, tr->root_lo, tr->root_hi, tr->full, 0, -1, st);
    }
    return tr;
}

static void tree_free(PruneTree *tr)
{
    mcode_heap_free(tr->heap);
    arena_free(tr->arena);
    for (int b = 0; b < CELL_BLOCKS && tr->block[b]; b++)
        mem_free(tr->block[b]);
    tape_scratch_free(tr->scratch);
    pthread_mutex_destroy(&tr->lock);
    mem_free(tr);
}

static PruneCache *cache_of(PruneTree *tr, bool own)
{
    PruneCache *pc = mem_alloc(sizeof *pc);
    pc->tree = tr;
    pc->own = own;
    return pc;
}

PruneCache *prune_cache_new(const Tape *t, const float lo[3], const float hi[3],
                            const float eye[3], float footprint)
{
    PruneStats st = {0};
    PruneCache *pc = cache_of(tree_new(t, lo, hi, eye, footprint, &st), true);
    pc->st = st;
    return pc;
}

PruneCache *prune_cache_share(const PruneCache *pc)
{
    return cache_of(pc->tree, false);
}

void prune_cache_free(PruneCache *pc)
{
    if (!pc)
        return;
    if (pc->own)
        tree_free(pc->tree);
    mem_free(pc->local);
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
    mem_free(pc);
}

static bool cell_holds(const Cell *c, const float p[3])
{
    for (int a = 0; a < 3; a++)
        if (!(p[a] >= c->lo[a] && p[a] <= c->hi[a]))
            return false;                /* NaN too */
    return true;
}

/* Cell k's child ci, built now unless another thread has (under the
 * tree's lock); -1 when the tree is full. */
static int build_kid(PruneCache *pc, int k, int ci)
{
    PruneTree *tr = pc->tree;
    pthread_mutex_lock(&tr->lock);
    Cell *c = cell_at(tr, k);
    int kid = __atomic_load_n(&c->kids[ci], __ATOMIC_ACQUIRE);
    if (kid < 0) {
        float lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            bool split = c->axes >> a & 1, up = ci >> a & 1;
            lo[a] = split && up ? c->mid[a] : c->lo[a];
            hi[a] = split && !up ? c->mid[a] : c->hi[a];
        }
        kid = cell_add(tr, lo, hi, c->tape, c->depth + 1, k, &pc->st);
        if (kid >= 0)
            __atomic_store_n(&c->kids[ci], kid, __ATOMIC_RELEASE);
    }
    pthread_mutex_unlock(&tr->lock);
    return kid;
}

/* The leaf that holds p, below cell k (which holds it), built on the way
 * down. */
static int find_leaf(PruneCache *pc, int k, const float p[3])
{
    const PruneTree *tr = pc->tree;
    for (;;) {
        Cell *c = cell_at(tr, k);
        unsigned char axes = __atomic_load_n(&c->axes, __ATOMIC_RELAXED);
        if (!axes) {
            if (!c->split_axes ||
                (c->tape->ncode <= PRUNE_EAGER && count_up(&c->visits, 1) < PRUNE_VISITS))
                break;
            axes = c->split_axes;
            __atomic_store_n(&c->axes, axes, __ATOMIC_RELAXED);
        }
        int ci = 0;
        for (int a = 0; a < 3; a++)
            if ((axes >> a & 1) && p[a] > c->mid[a])
                ci |= 1 << a;
        int kid = __atomic_load_n(&c->kids[ci], __ATOMIC_ACQUIRE);
        if (kid < 0 && (kid = build_kid(pc, k, ci)) < 0)
            break;                       /* the tree is full: this cell's tape */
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
/* This thread's copy of cell k (reached: a child, a parent, a hint of its
 * own), made when first asked for. */
static LocalCell *local_cell(PruneCache *pc, int k)
{
    if (k >= pc->lcap) {
        int cap = pc->lcap ? pc->lcap : 256;
        while (cap <= k)
            cap *= 2;
        LocalCell *grown = mem_alloc_lines((size_t)cap * sizeof *grown);
        if (pc->lcap)
            memcpy(grown, pc->local, (size_t)pc->lcap * sizeof *grown);
        mem_free(pc->local);
        pc->local = grown;
        pc->lcap = cap;
    }
    LocalCell *l = &pc->local[k];
    if (!l->tape) {
        const Cell *c = cell_at(pc->tree, k);
        memcpy(l->lo, c->lo, sizeof l->lo);
        memcpy(l->hi, c->hi, sizeof l->hi);
        l->may_split = c->split_axes != 0;
        l->mark = 0;
        l->tape = c->tape;
    }
    return l;
}

static int group_points(PruneCache *pc, const float *x, const float *y, const float *z, int n,
                        int *hint)
{
    const PruneTree *tr = pc->tree;
    batch_fit(pc, n);
    if (++pc->epoch == 0) {              /* wrapped: no cell may keep an old mark */
        for (int k = 0; k < pc->lcap; k++)
            pc->local[k].mark = 0;
        pc->epoch = 1;
    }
    local_cell(pc, 0);                   /* the root: every point's last resort */
    int ng = 0, full_slot = -1, prev = -1;
    for (int i = 0; i < n; i++) {
        float p[3] = { x[i], y[i], z[i] };
        /* a hint is good if this thread has reached that cell */
        int k = hint && hint[i] >= 0 && hint[i] < pc->lcap && pc->local[hint[i]].tape ? hint[i]
              : prev >= 0 ? prev : 0;
        const LocalCell *h = &pc->local[k];
        /* mostly: in the same leaf, which will not split (one branch) */
        bool same = (p[0] >= h->lo[0]) & (p[0] <= h->hi[0]) & (p[1] >= h->lo[1]) &
                    (p[1] <= h->hi[1]) & (p[2] >= h->lo[2]) & (p[2] <= h->hi[2]) & !h->may_split;
        if (!same) {
            while (k >= 0 && !cell_holds(cell_at(tr, k), p))
                k = cell_at(tr, k)->parent;
            k = k < 0 ? -1 : find_leaf(pc, k, p);
        }
        if (hint)
            hint[i] = k;
        int g;
        if (k < 0) {
            if (full_slot < 0) {
                full_slot = ng++;
                pc->gtape[full_slot] = tr->full;
                pc->gcell[full_slot] = -1;
                pc->gcount[full_slot] = 0;
            }
            g = full_slot;
        } else {
            prev = k;
            LocalCell *l = same ? &pc->local[k] : local_cell(pc, k);
            if (l->mark != pc->epoch) {  /* the batch's first point in it */
                l->mark = pc->epoch;
                l->slot = ng++;
                pc->gtape[l->slot] = l->tape;
                pc->gcell[l->slot] = k;
                pc->gcount[l->slot] = 0;
            }
            g = l->slot;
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
    PruneTree *tr = pc->tree;
    const char *after = getenv("SDFC_MCODE_AFTER");
    tr->mcode = on && mcode_available();
    tr->mcode_after = tr->mcode && after && *after ? atol(after) : 0;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* The machine code of cell k's tape about to run on m points, or NULL
 * (the full tape, k < 0, is interpreted: few points fall outside the
 * root), compiled once mcode_after points have run on it, under the
 * tree's lock.  A tape mcode_compile refuses is not asked again. */
static TapeNativeFn cell_code(PruneCache *pc, int k, int m)
{
    PruneTree *tr = pc->tree;
    if (k < 0)
        return NULL;
    LocalCell *l = &pc->local[k];        /* the group's leaf, reached */
    if (l->code)
        return l->code;
    while (cell_at(tr, k)->parent >= 0 && cell_at(tr, cell_at(tr, k)->parent)->tape == cell_at(tr, k)->tape)
        k = cell_at(tr, k)->parent;      /* the owner */
    Cell *c = cell_at(tr, k);
    TapeNativeFn code = __atomic_load_n(&c->code, __ATOMIC_ACQUIRE);
    if (code || __atomic_load_n(&c->refused, __ATOMIC_RELAXED))
        return l->code = code;
    if (count_up(&c->interpreted, m) < tr->mcode_after)
        return NULL;
    pthread_mutex_lock(&tr->lock);
    code = c->code;
    if (!code && !c->refused) {
        double t0 = now_ms();
        if (!tr->heap)
            tr->heap = mcode_heap_new();
        code = mcode_compile_into(tr->heap, c->tape);
        pc->st.compile_ms += now_ms() - t0;
        if (code) {
            pc->st.compiled++;
            __atomic_store_n(&c->code, code, __ATOMIC_RELEASE);
        } else {
            __atomic_store_n(&c->refused, 1, __ATOMIC_RELAXED);
        }
    }
    pthread_mutex_unlock(&tr->lock);
    l->code = code;
    return code;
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
    if (!pc->tree->on) {
        float *outs[1] = { out };
        tape_eval(pc->tree->full, s, x, y, z, n, outs);
        prune_stats_whole(&pc->st, pc->tree->full, n);
        return;
    }
    int ng = group_points(pc, x, y, z, n, hint);
    for (int g = 0; g < ng; g++) {
        int a = pc->gstart[g];
        TapeNativeFn fn = pc->tree->mcode ? cell_code(pc, pc->gcell[g], pc->gcount[g]) : NULL;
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
    if (!pc->tree->on) {
        tape_eval_grad(pc->tree->full, s, x, y, z, n, NULL, gx, gy, gz);
        prune_stats_whole(&pc->st, pc->tree->full, n);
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

bool prune_active(const PruneCache *pc) { return pc && pc->tree->on; }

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
