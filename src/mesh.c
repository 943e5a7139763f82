/* mesh.c: dual contouring of a scene's distance tape (mesh.h,
 * docs/meshes.md).
 *
 * In: a Scene (its distance tape, its material tape for colours, its
 * bounds and Lipschitz bound) and a resolution.  Out: a Mesh, with
 * MeshStats and warnings.  It does not write files (mesh_write.c) and
 * prints nothing.
 *
 * The steps, each a function below:
 *   1. grid_make: the grid over the padded bounds;
 *   2. octree_walk: cells whose interval may hold 0;
 *   3. cells_close: their corners evaluated in batches; every cell around
 *      a crossed edge added, so the set is closed whatever the intervals;
 *   4. thin_search: cells without a crossing that hold the other sign;
 *   5. cell_loops: per crossed cell, its edge crossings joined into loops;
 *   6. loops_cut: loops meeting a neighbour's loop twice are cut into arcs;
 *   7. edges_solve: each crossing found on its edge (regula falsi) with its
 *      normal (tape_eval_grad);
 *   8. vertices_place: each arc's vertex from its quadratic error function,
 *      then one guarded Newton step onto the surface;
 *   9. polygons_make and polygons_triangulate: one polygon per crossed edge
 *      (and one inside each loop cut into three or more arcs), split into
 *      triangles with the fattest triangulation whose diagonals are new
 *      edges.
 *
 * Local numbering in a cell: corner c has bit a set when it is at the high
 * end of axis a.  Edge e = 4a + b + 2c lies along axis a, b and c being the
 * corner bits of axes (a+1)%3 and (a+2)%3.  Face f = 2a + s is the face
 * across axis a on side s.
 */
#include "mesh.h"

#include "mem.h"

#include <assert.h>
#include <math.h>
#include <string.h>
#include <time.h>

/* ---- a hash map from 64-bit keys to non-negative ints --------------------- */

typedef struct KeyMap {
    uint64_t *keys;              /* key + 1; 0 is an empty slot */
    int32_t *vals;
    size_t cap, n;
} KeyMap;

static uint64_t key_hash(uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ULL;
    k ^= k >> 33;
    return k;
}

static void km_init(KeyMap *m, size_t hint)
{
    m->cap = 1024;
    while (m->cap < hint * 2)
        m->cap *= 2;
    m->n = 0;
    m->keys = mem_alloc(m->cap * sizeof *m->keys);
    m->vals = mem_alloc(m->cap * sizeof *m->vals);
}

static void km_free(KeyMap *m)
{
    mem_free(m->keys);
    mem_free(m->vals);
    memset(m, 0, sizeof *m);
}

static size_t km_slot(const KeyMap *m, uint64_t key)
{
    size_t i = key_hash(key) & (m->cap - 1);
    while (m->keys[i] && m->keys[i] != key + 1)
        i = (i + 1) & (m->cap - 1);
    return i;
}

static int32_t km_get(const KeyMap *m, uint64_t key)
{
    size_t i = km_slot(m, key);
    return m->keys[i] ? m->vals[i] : -1;
}

static void km_grow(KeyMap *m)
{
    KeyMap old = *m;
    m->cap *= 2;
    m->n = 0;
    m->keys = mem_alloc(m->cap * sizeof *m->keys);
    m->vals = mem_alloc(m->cap * sizeof *m->vals);
    for (size_t i = 0; i < old.cap; i++)
        if (old.keys[i]) {
            size_t j = km_slot(m, old.keys[i] - 1);
            m->keys[j] = old.keys[i];
            m->vals[j] = old.vals[i];
            m->n++;
        }
    km_free(&old);
}

/* Inserts key with val unless it is there; returns the value it has. */
static int32_t km_put(KeyMap *m, uint64_t key, int32_t val)
{
    if ((m->n + 1) * 2 > m->cap)
        km_grow(m);
    size_t i = km_slot(m, key);
    if (m->keys[i])
        return m->vals[i];
    m->keys[i] = key + 1;
    m->vals[i] = val;
    m->n++;
    return val;
}

#define VEC_PUSH(items, n, cap, value)                                            \
    do {                                                                          \
        if ((n) == (cap)) {                                                       \
            (cap) = (cap) ? (cap) * 2 : 256;                                      \
            (items) = mem_realloc((items), (size_t)(cap) * sizeof *(items));      \
        }                                                                         \
        (items)[(n)++] = (value);                                                 \
    } while (0)

/* ---- the cube's tables ------------------------------------------------------ */

static int edge_axis(int e) { return e >> 2; }

/* The corner of edge e at the low (hi = 0) or high end of its axis. */
static int edge_corner(int e, int hi)
{
    int a = e >> 2, b = (a + 1) % 3, c = (a + 2) % 3;
    return hi << a | (e & 1) << b | (e >> 1 & 1) << c;
}

/* The edge along axis a through corner c (c's bit a ignored). */
static int edge_of(int a, int c)
{
    int b = (a + 1) % 3, cc = (a + 2) % 3;
    return 4 * a + (c >> b & 1) + 2 * (c >> cc & 1);
}

/* Face f's corners q0..q3 and edges E0..E3 (Ek joins qk and qk+1), in the
 * order of the face's own axes u < v, which both cells sharing the face
 * agree on, so an ambiguous face is decided the same from either side. */
static void face_tables(int f, int q[4], int E[4])
{
    int a = f >> 1, s = f & 1;
    int u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2;
    int base = s << a;
    q[0] = base;
    q[1] = base | 1 << u;
    q[2] = base | 1 << u | 1 << v;
    q[3] = base | 1 << v;
    E[0] = edge_of(u, q[0]);
    E[1] = edge_of(v, q[1]);
    E[2] = edge_of(u, q[3]);
    E[3] = edge_of(v, q[0]);
}

/* ---- grid and cells ---------------------------------------------------------- */

typedef struct Grid {
    double org[3], h;
    int n[3];                    /* cells per axis */
} Grid;

static uint64_t ijk_key(int i, int j, int k)
{
    return (uint64_t)i | (uint64_t)j << 20 | (uint64_t)k << 40;
}

static void key_ijk(uint64_t key, int ijk[3])
{
    ijk[0] = (int)(key & 0xfffff);
    ijk[1] = (int)(key >> 20 & 0xfffff);
    ijk[2] = (int)(key >> 40 & 0xfffff);
}

enum { MAX_LOOPS = 6 };

typedef struct Cell {
    int ijk[3];
    float d[8];                  /* the corners' distances */
    uint8_t inside;              /* bit c: d[c] < 0 */
    uint8_t nloops;
    uint16_t crossed;            /* bit e: edge e changes sign */
    uint16_t cuts;               /* bit q: a new arc starts at position q of order */
    uint8_t order[12];           /* the loops' edges, one loop after another */
    uint8_t start[MAX_LOOPS + 1];/* loop l: order[start[l] .. start[l + 1]) */
    uint8_t pos[12];             /* edge e is order[pos[e]] */
    uint8_t loop[12];            /* edge e is on loop loop[e] */
    uint8_t sface[12];           /* step q (order[q] to the next): its face */
    int32_t svert[12];           /* step q: its vertex */
} Cell;

/* A vertex: the steps first .. first + count - 1 (cyclic in its loop) of
 * one loop of a cell, and its position. */
typedef struct Vert {
    int32_t cell;
    uint8_t loop, first, count;
    double p[3];
    int32_t centre_next;         /* loops of 3+ arcs: the next arc vertex around the
                                    inner polygon, else -1 */
} Vert;

typedef struct Edge {            /* a crossed grid edge */
    int ijk[3];                  /* its low corner */
    int axis;
    float d0, d1;                /* distances at its ends */
    double p[3];                 /* the crossing */
    double n[3];                 /* the unit normal there */
} Edge;

typedef struct Mesher {
    const Scene *scene;
    const Tape *t;
    TapeScratch *ts;
    Grid g;
    double lip;                  /* the field's Lipschitz bound, >= 1 */
    MeshStats *st;
    KeyMap corner_map;           /* corner key -> index in cval */
    float *cval;
    int ncorner, capcorner;
    uint64_t *pending;           /* corners to evaluate */
    int npending, cappending;
    KeyMap cell_map;             /* cell key -> index in cells */
    Cell *cells;
    int ncells, capcells;
    KeyMap edge_map;             /* (axis, low corner) -> index in edges */
    Edge *edges;
    int nedges, capedges;
    Vert *verts;
    int nverts, capverts;
    int32_t *poly;               /* polygons: their vertices, one after another */
    int npoly, cappoly;
    int32_t *poly_start;         /* polygon k: poly[poly_start[k] .. poly_start[k + 1]) */
    int npolys, cappolys;
} Mesher;

static void corner_pos(const Grid *g, const int ijk[3], double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = g->org[a] + ijk[a] * g->h;
}

/* The distances at n points, batched through the tape. */
static void eval_points(Mesher *m, const float *x, const float *y, const float *z, int n, float *d)
{
    float *out[1] = { d };
    tape_eval(m->t, m->ts, x, y, z, n, out);
    m->st->evals_point += n;
}

/* The index of a corner's value; a new corner is queued for evaluation. */
static int corner_ref(Mesher *m, int i, int j, int k)
{
    int32_t idx = km_put(&m->corner_map, ijk_key(i, j, k), m->ncorner);
    if (idx == m->ncorner) {
        VEC_PUSH(m->cval, m->ncorner, m->capcorner, NAN);
        VEC_PUSH(m->pending, m->npending, m->cappending, ijk_key(i, j, k));
    }
    return idx;
}

static void corners_flush(Mesher *m)
{
    enum { CHUNK = 4096 };
    float x[CHUNK], y[CHUNK], z[CHUNK], d[CHUNK];
    for (int base = 0; base < m->npending; base += CHUNK) {
        int n = m->npending - base < CHUNK ? m->npending - base : CHUNK;
        for (int i = 0; i < n; i++) {
            int ijk[3];
            double p[3];
            key_ijk(m->pending[base + i], ijk);
            corner_pos(&m->g, ijk, p);
            x[i] = (float)p[0], y[i] = (float)p[1], z[i] = (float)p[2];
        }
        eval_points(m, x, y, z, n, d);
        for (int i = 0; i < n; i++)
            m->cval[km_get(&m->corner_map, m->pending[base + i])] = d[i];
    }
    m->npending = 0;
}

/* Adds a cell (when new) and queues its corners. */
static void cell_add(Mesher *m, int i, int j, int k)
{
    if (i < 0 || j < 0 || k < 0 || i >= m->g.n[0] || j >= m->g.n[1] || k >= m->g.n[2])
        return;
    int32_t idx = km_put(&m->cell_map, ijk_key(i, j, k), m->ncells);
    if (idx != m->ncells)
        return;
    Cell c;
    memset(&c, 0, sizeof c);
    c.ijk[0] = i, c.ijk[1] = j, c.ijk[2] = k;
    VEC_PUSH(m->cells, m->ncells, m->capcells, c);
    for (int q = 0; q < 8; q++)
        corner_ref(m, i + (q & 1), j + (q >> 1 & 1), k + (q >> 2 & 1));
}

static int cell_find(const Mesher *m, int i, int j, int k)
{
    if (i < 0 || j < 0 || k < 0 || i >= m->g.n[0] || j >= m->g.n[1] || k >= m->g.n[2])
        return -1;
    return km_get(&m->cell_map, ijk_key(i, j, k));
}

/* 1. The grid: cells of side h = (longest side of the bounds) / res, over
 * the bounds padded by a cell and a little more, so that no corner of the
 * grid lies on a face at a round coordinate (a box face on a grid plane
 * would put corners exactly on the surface). */
static void grid_make(Grid *g, const float lo[3], const float hi[3], int res)
{
    double ext = 0;
    for (int a = 0; a < 3; a++)
        ext = fmax(ext, (double)hi[a] - lo[a]);
    if (!(ext > 0))
        ext = 1e-3;
    g->h = ext / res;
    const double shift = 0.381966;        /* (3 - sqrt 5) / 2 of a cell */
    for (int a = 0; a < 3; a++) {
        g->org[a] = lo[a] - (1 + shift) * g->h;
        g->n[a] = (int)ceil(((double)hi[a] - lo[a]) / g->h + 2 + shift);
    }
}

/* ---- 2. the octree walk ------------------------------------------------------- */

static float f_down(double v) { float f = (float)v; return (double)f > v ? nextafterf(f, -INFINITY) : f; }
static float f_up(double v) { float f = (float)v; return (double)f < v ? nextafterf(f, INFINITY) : f; }

static void octree_walk(Mesher *m, const int o[3], int size, Interval *out)
{
    int hi[3];
    for (int a = 0; a < 3; a++) {
        if (o[a] >= m->g.n[a])
            return;
        hi[a] = o[a] + size < m->g.n[a] ? o[a] + size : m->g.n[a];
    }
    Interval box[3];
    for (int a = 0; a < 3; a++)
        box[a] = (Interval){ f_down(m->g.org[a] + o[a] * m->g.h), f_up(m->g.org[a] + hi[a] * m->g.h) };
    tape_eval_interval(m->t, box[0], box[1], box[2], out);
    m->st->boxes_interval++;
    if (out[0].lo > 0 || out[0].hi < 0)
        return;                           /* wholly outside or wholly inside */
    if (size == 1) {
        cell_add(m, o[0], o[1], o[2]);
        return;
    }
    int half = size / 2;
    for (int q = 0; q < 8; q++) {
        int c[3] = { o[0] + (q & 1) * half, o[1] + (q >> 1 & 1) * half, o[2] + (q >> 2 & 1) * half };
        octree_walk(m, c, half, out);
    }
}

/* ---- 3. corners, signs, closure ------------------------------------------------ */

/* Fills the corner values of the cells from `from` on; for each crossed
 * edge, the four cells around it are added when missing (an interval that
 * was not quite an enclosure must not leave a hole).  Repeats until no
 * cell is added. */
static void cells_close(Mesher *m)
{
    int from = 0;
    while (from < m->ncells) {
        corners_flush(m);
        int to = m->ncells;
        for (int ci = from; ci < to; ci++) {
            Cell *c = &m->cells[ci];
            c->inside = 0;
            c->crossed = 0;
            for (int q = 0; q < 8; q++) {
                c->d[q] = m->cval[km_get(&m->corner_map, ijk_key(c->ijk[0] + (q & 1),
                                                                  c->ijk[1] + (q >> 1 & 1),
                                                                  c->ijk[2] + (q >> 2 & 1)))];
                if (c->d[q] < 0)
                    c->inside |= (uint8_t)(1 << q);
            }
            for (int e = 0; e < 12; e++) {
                int c0 = edge_corner(e, 0), c1 = edge_corner(e, 1);
                if ((c->inside >> c0 & 1) != (c->inside >> c1 & 1))
                    c->crossed |= (uint16_t)(1 << e);
            }
            if (!c->crossed)
                continue;
            int ijk[3] = { c->ijk[0], c->ijk[1], c->ijk[2] };
            for (int e = 0; e < 12; e++) {
                if (!(c->crossed >> e & 1))
                    continue;
                int a = edge_axis(e), b = (a + 1) % 3, cc = (a + 2) % 3;
                int lo[3] = { ijk[0], ijk[1], ijk[2] };
                lo[b] += e & 1;
                lo[cc] += e >> 1 & 1;
                for (int s = 0; s < 4; s++) {
                    int n[3] = { lo[0], lo[1], lo[2] };
                    n[b] -= s & 1;
                    n[cc] -= s >> 1 & 1;
                    cell_add(m, n[0], n[1], n[2]);
                }
                c = &m->cells[ci];        /* cell_add may move the array */
            }
        }
        from = to;
    }
    corners_flush(m);
}

/* ---- 4. surface thinner than the grid -------------------------------------------- */

/* A cell with no crossing whose corners all have one sign may still hold
 * points of the other: a plate or a rod thinner than the grid.  Around a
 * point c with value d, a field of Lipschitz bound L keeps its sign within
 * |d| / L; so a box of half-diagonal r whose centre has |d| > L r holds no
 * zero.  Boxes that may hold one are split into eight, down to an eighth
 * of a cell, and a centre of the other sign is a part the mesh misses,
 * unless a corner of the 3 x 3 x 3 cells around has that sign too: then
 * it is the tip of a neighbour's edge or corner, which that neighbour's
 * vertex keeps (the QEF puts it on the feature). */
typedef struct ThinBox {
    int cell;
    float c[3], r;               /* centre, half side */
} ThinBox;

static bool sign_nearby(Mesher *m, const Cell *c, bool inside)
{
    for (int k = -1; k <= 2; k++)
        for (int j = -1; j <= 2; j++)
            for (int i = -1; i <= 2; i++) {
                int ijk[3] = { c->ijk[0] + i, c->ijk[1] + j, c->ijk[2] + k };
                int32_t idx = km_get(&m->corner_map, ijk_key(ijk[0] < 0 ? 0 : ijk[0], ijk[1] < 0 ? 0 : ijk[1],
                                                             ijk[2] < 0 ? 0 : ijk[2]));
                float d;
                if (idx >= 0 && ijk[0] >= 0 && ijk[1] >= 0 && ijk[2] >= 0) {
                    d = m->cval[idx];
                } else {
                    double p[3];
                    corner_pos(&m->g, ijk, p);
                    d = tape_eval1(m->t, m->ts, (float)p[0], (float)p[1], (float)p[2]);
                    m->st->evals_point++;
                }
                if ((d < 0) == inside)
                    return true;
            }
    return false;
}

static void thin_search(Mesher *m)
{
    ThinBox *boxes = NULL, *next = NULL;
    int nb = 0, capb = 0, nn = 0, capn = 0;
    double h = m->g.h, r0 = 0.5 * h * sqrt(3.0);
    for (int ci = 0; ci < m->ncells; ci++) {
        const Cell *c = &m->cells[ci];
        if (c->crossed)
            continue;
        float dmin = INFINITY;
        for (int q = 0; q < 8; q++)
            dmin = fminf(dmin, fabsf(c->d[q]));
        if (!(dmin <= m->lip * r0))       /* NaN corners: nothing to say */
            continue;
        double p[3];
        corner_pos(&m->g, c->ijk, p);
        ThinBox b = { ci, { (float)(p[0] + 0.5 * h), (float)(p[1] + 0.5 * h), (float)(p[2] + 0.5 * h) },
                      (float)(0.5 * h) };
        VEC_PUSH(boxes, nb, capb, b);
    }
    uint8_t *found = mem_alloc((size_t)(m->ncells > 0 ? m->ncells : 1));
    float *x = NULL, *y = NULL, *z = NULL, *d = NULL;
    int capxyz = 0;
    for (int level = 0; level < 4 && nb > 0; level++) {
        if (nb > capxyz) {
            capxyz = nb;
            x = mem_realloc(x, (size_t)capxyz * sizeof *x);
            y = mem_realloc(y, (size_t)capxyz * sizeof *y);
            z = mem_realloc(z, (size_t)capxyz * sizeof *z);
            d = mem_realloc(d, (size_t)capxyz * sizeof *d);
        }
        for (int i = 0; i < nb; i++)
            x[i] = boxes[i].c[0], y[i] = boxes[i].c[1], z[i] = boxes[i].c[2];
        eval_points(m, x, y, z, nb, d);
        nn = 0;
        for (int i = 0; i < nb; i++) {
            const ThinBox *b = &boxes[i];
            const Cell *c = &m->cells[b->cell];
            if (found[b->cell])
                continue;
            bool cell_inside = c->inside != 0;
            if (d[i] == d[i] && (d[i] < 0) != cell_inside) {
                found[b->cell] = 1;
                if (sign_nearby(m, c, !cell_inside))
                    continue;
                if (m->st->thin_cells++ == 0)
                    memcpy(m->st->thin_at, b->c, sizeof b->c);
                continue;
            }
            if (!(fabsf(d[i]) <= m->lip * b->r * sqrtf(3.0f)) || level == 3)
                continue;
            float r = b->r * 0.5f;
            for (int q = 0; q < 8; q++) {
                ThinBox k = { b->cell, { b->c[0] + ((q & 1) ? r : -r), b->c[1] + ((q >> 1 & 1) ? r : -r),
                                         b->c[2] + ((q >> 2 & 1) ? r : -r) }, r };
                VEC_PUSH(next, nn, capn, k);
            }
        }
        ThinBox *tmp = boxes;
        boxes = next;
        next = tmp;
        int tc = capb;
        capb = capn;
        capn = tc;
        nb = nn;
    }
    mem_free(boxes);
    mem_free(next);
    mem_free(found);
    mem_free(x);
    mem_free(y);
    mem_free(z);
    mem_free(d);
}

/* ---- 5. loops in a cell ---------------------------------------------------------- */

/* The segments of face f: pairs of its crossed edges, joined as the
 * surface crosses the face.  Two crossings: one segment.  Four (an
 * ambiguous face, diagonal corners alike): the bilinear interpolant of the
 * four corners has its saddle at value (f0 f2 - f1 f3) / (f0 + f2 - f1 - f3);
 * when the saddle has the sign of q0 and q2, those two are joined across
 * the face and the segments cut off q1 and q3, else q0 and q2.  Returns
 * the number of segments. */
static int face_segments(const Cell *c, int f, int seg[2][2])
{
    int q[4], E[4];
    face_tables(f, q, E);
    int crossed[4], n = 0;
    for (int k = 0; k < 4; k++)
        if (c->crossed >> E[k] & 1)
            crossed[n++] = E[k];
    if (n == 0)
        return 0;
    if (n == 2) {
        seg[0][0] = crossed[0], seg[0][1] = crossed[1];
        return 1;
    }
    double f0 = c->d[q[0]], f1 = c->d[q[1]], f2 = c->d[q[2]], f3 = c->d[q[3]];
    bool q0_in = c->inside >> q[0] & 1;
    double det = f0 * f2 - f1 * f3;
    /* the saddle's sign is det's over the denominator's, whose sign is q0's */
    bool joined02 = q0_in ? det > 0 : det >= 0;
    if (joined02) {
        seg[0][0] = E[0], seg[0][1] = E[1];
        seg[1][0] = E[2], seg[1][1] = E[3];
    } else {
        seg[0][0] = E[3], seg[0][1] = E[0];
        seg[1][0] = E[1], seg[1][1] = E[2];
    }
    return 2;
}

/* Joins the cell's crossings into loops: every crossed edge lies on two
 * faces, and so on two segments; following them gives disjoint loops. */
static void cell_loops(Cell *c)
{
    int link[12][2], lface[12][2], nlink[12] = { 0 };
    for (int f = 0; f < 6; f++) {
        int seg[2][2];
        int ns = face_segments(c, f, seg);
        for (int s = 0; s < ns; s++)
            for (int k = 0; k < 2; k++) {
                int e = seg[s][k];
                assert(nlink[e] < 2);
                link[e][nlink[e]] = seg[s][1 - k];
                lface[e][nlink[e]++] = f;
            }
    }
    int n = 0;
    c->nloops = 0;
    uint16_t seen = 0;
    for (int e0 = 0; e0 < 12; e0++) {
        if (!(c->crossed >> e0 & 1) || (seen >> e0 & 1))
            continue;
        assert(c->nloops < MAX_LOOPS);
        c->start[c->nloops] = (uint8_t)n;
        int e = e0, came = -1;
        do {
            assert(nlink[e] == 2);
            int k = lface[e][0] == came ? 1 : 0;
            seen |= (uint16_t)(1 << e);
            c->pos[e] = (uint8_t)n;
            c->loop[e] = c->nloops;
            c->order[n] = (uint8_t)e;
            c->sface[n] = (uint8_t)lface[e][k];
            n++;
            came = lface[e][k];
            e = link[e][k];
        } while (e != e0);
        c->nloops++;
    }
    c->start[c->nloops] = (uint8_t)n;
}

/* Position q + k within q's loop, cyclically. */
static int loop_step(const Cell *c, int l, int q, int k)
{
    int s = c->start[l], len = c->start[l + 1] - s;
    return s + ((q - s + k) % len + len) % len;
}

/* The step of the cell's loops that crosses face f at edge e: e's own
 * step or the one before it. */
static int step_at(const Cell *c, int e, int f)
{
    int q = c->pos[e];
    if (c->sface[q] == f)
        return q;
    int p = loop_step(c, c->loop[e], q, -1);
    assert(c->sface[p] == f);
    return p;
}

/* ---- 6. cutting loops that would share two edges ---------------------------------- */

/* Across an ambiguous face the two segments may both lie on one loop of
 * each cell; then the two vertices would be joined by two edges, each in
 * two polygons: four triangles on one edge.  The lower cell's loop is cut
 * after each of the two steps, so that they belong to different arcs
 * (different vertices) and each edge is in two polygons again.  Cutting
 * one side is enough; the vertex gained is counted in vertices_split. */
static void loops_cut(Mesher *m)
{
    for (int ci = 0; ci < m->ncells; ci++) {
        Cell *c = &m->cells[ci];
        if (!c->crossed)
            continue;
        for (int a = 0; a < 3; a++) {
            int f = 2 * a + 1, seg[2][2];
            if (face_segments(c, f, seg) != 2)
                continue;
            int s0 = step_at(c, seg[0][0], f), s1 = step_at(c, seg[1][0], f);
            if (c->loop[seg[0][0]] != c->loop[seg[1][0]])
                continue;
            int nijk[3] = { c->ijk[0], c->ijk[1], c->ijk[2] };
            nijk[a]++;
            int ni = cell_find(m, nijk[0], nijk[1], nijk[2]);
            assert(ni >= 0);
            const Cell *nb = &m->cells[ni];
            /* the same edges seen from the neighbour: its corner bit a is 0 */
            int e0 = seg[0][0], e1 = seg[1][0];
            int ne0 = edge_of(edge_axis(e0), edge_corner(e0, 0) & ~(1 << a));
            int ne1 = edge_of(edge_axis(e1), edge_corner(e1, 0) & ~(1 << a));
            if (nb->loop[ne0] != nb->loop[ne1])
                continue;
            int l = c->loop[seg[0][0]];
            c->cuts |= (uint16_t)(1 << loop_step(c, l, s0, 1));
            c->cuts |= (uint16_t)(1 << loop_step(c, l, s1, 1));
        }
    }
}

/* Gives every arc (every loop without cuts, or the run of steps from one
 * cut to the next) a vertex. */
static void vertices_assign(Mesher *m)
{
    for (int ci = 0; ci < m->ncells; ci++) {
        Cell *c = &m->cells[ci];
        for (int l = 0; l < c->nloops; l++) {
            int s = c->start[l], len = c->start[l + 1] - s;
            int first = -1;
            for (int q = s; q < s + len; q++)
                if (c->cuts >> q & 1) {
                    first = q;
                    break;
                }
            if (first < 0) {
                Vert v = { ci, (uint8_t)l, (uint8_t)s, (uint8_t)len, { 0, 0, 0 }, -1 };
                for (int q = s; q < s + len; q++)
                    c->svert[q] = m->nverts;
                VEC_PUSH(m->verts, m->nverts, m->capverts, v);
                continue;
            }
            int arcs = 0;
            for (int k = 0; k < len;) {
                int q0 = loop_step(c, l, first, k), count = 0;
                do {
                    c->svert[loop_step(c, l, first, k)] = m->nverts;
                    count++, k++;
                } while (k < len && !(c->cuts >> loop_step(c, l, first, k) & 1));
                Vert v = { ci, (uint8_t)l, (uint8_t)q0, (uint8_t)count, { 0, 0, 0 }, -1 };
                VEC_PUSH(m->verts, m->nverts, m->capverts, v);
                arcs++;
            }
            m->st->vertices_split += arcs - 1;
        }
    }
}

/* ---- 7. the crossings ------------------------------------------------------------- */

static uint64_t edge_key(int axis, const int lo[3])
{
    return ijk_key(lo[0], lo[1], lo[2]) | (uint64_t)axis << 60;
}

/* The grid edge of local edge e of cell c: its axis and low corner. */
static void edge_global(const Cell *c, int e, int lo[3])
{
    int a = edge_axis(e), b = (a + 1) % 3, cc = (a + 2) % 3;
    lo[0] = c->ijk[0], lo[1] = c->ijk[1], lo[2] = c->ijk[2];
    lo[b] += e & 1;
    lo[cc] += e >> 1 & 1;
}

static int edge_index(const Mesher *m, const Cell *c, int e)
{
    int lo[3];
    edge_global(c, e, lo);
    return km_get(&m->edge_map, edge_key(edge_axis(e), lo));
}

/* Each crossing by regula falsi with the Illinois correction, all edges at
 * once (a batch per round), from the corners' values; then the unit
 * normal there by the tape's dual-number gradient, or by central
 * differences where that is zero or not finite, or, failing those too, the
 * edge's own direction from inside to outside. */
static void edges_solve(Mesher *m)
{
    for (int ci = 0; ci < m->ncells; ci++) {
        const Cell *c = &m->cells[ci];
        for (int e = 0; e < 12; e++) {
            if (!(c->crossed >> e & 1))
                continue;
            int lo[3];
            edge_global(c, e, lo);
            int32_t idx = km_put(&m->edge_map, edge_key(edge_axis(e), lo), m->nedges);
            if (idx != m->nedges)
                continue;
            Edge E;
            memset(&E, 0, sizeof E);
            memcpy(E.ijk, lo, sizeof lo);
            E.axis = edge_axis(e);
            E.d0 = c->d[edge_corner(e, 0)];
            E.d1 = c->d[edge_corner(e, 1)];
            VEC_PUSH(m->edges, m->nedges, m->capedges, E);
        }
    }
    int n = m->nedges;
    double *ta = mem_alloc((size_t)n * sizeof *ta), *tb = mem_alloc((size_t)n * sizeof *tb);
    double *fa = mem_alloc((size_t)n * sizeof *fa), *fb = mem_alloc((size_t)n * sizeof *fb);
    double *tbest = mem_alloc((size_t)n * sizeof *tbest), *fbest = mem_alloc((size_t)n * sizeof *fbest);
    int8_t *side = mem_alloc((size_t)n);
    float *x = mem_alloc((size_t)n * sizeof *x + 1), *y = mem_alloc((size_t)n * sizeof *y + 1);
    float *z = mem_alloc((size_t)n * sizeof *z + 1), *d = mem_alloc((size_t)n * sizeof *d + 1);
    for (int i = 0; i < n; i++) {
        ta[i] = 0, fa[i] = m->edges[i].d0;
        tb[i] = 1, fb[i] = m->edges[i].d1;
        bool a_small = fabs(fa[i]) <= fabs(fb[i]);
        tbest[i] = a_small ? 0 : 1;
        fbest[i] = a_small ? fa[i] : fb[i];
    }
    double *tt = mem_alloc((size_t)n * sizeof *tt + 1);
    for (int round = 0; round < 8; round++) {
        for (int i = 0; i < n; i++) {
            double r = fa[i] / (fa[i] - fb[i]);
            tt[i] = ta[i] + (tb[i] - ta[i]) * (r == r ? r : 0.5);
            const Edge *E = &m->edges[i];
            double p[3];
            corner_pos(&m->g, E->ijk, p);
            p[E->axis] += tt[i] * m->g.h;
            x[i] = (float)p[0], y[i] = (float)p[1], z[i] = (float)p[2];
        }
        eval_points(m, x, y, z, n, d);
        for (int i = 0; i < n; i++) {
            double f = d[i];
            if (f != f)
                continue;
            if (fabs(f) < fabs(fbest[i])) {
                fbest[i] = f;
                tbest[i] = tt[i];
            }
            if ((f < 0) == (fa[i] < 0)) {          /* the root is in [tt, tb] */
                ta[i] = tt[i], fa[i] = f;
                if (side[i] == -1)
                    fb[i] *= 0.5;                 /* Illinois: the stale end pulls less */
                side[i] = -1;
            } else {
                tb[i] = tt[i], fb[i] = f;
                if (side[i] == 1)
                    fa[i] *= 0.5;
                side[i] = 1;
            }
        }
    }
    mem_free(tt);
    float *gx = mem_alloc((size_t)n * sizeof *gx + 1), *gy = mem_alloc((size_t)n * sizeof *gy + 1);
    float *gz = mem_alloc((size_t)n * sizeof *gz + 1);
    for (int i = 0; i < n; i++) {
        Edge *E = &m->edges[i];
        corner_pos(&m->g, E->ijk, E->p);
        E->p[E->axis] += tbest[i] * m->g.h;
        x[i] = (float)E->p[0], y[i] = (float)E->p[1], z[i] = (float)E->p[2];
    }
    tape_eval_grad(m->t, m->ts, x, y, z, n, NULL, gx, gy, gz);
    m->st->evals_grad += n;
    for (int i = 0; i < n; i++) {
        Edge *E = &m->edges[i];
        double g[3] = { gx[i], gy[i], gz[i] };
        double len = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        if (!(len > 1e-20) || !isfinite(len)) {
            float step = (float)(m->g.h * 1e-3);
            for (int a = 0; a < 3; a++) {
                float p1[3] = { x[i], y[i], z[i] }, p0[3] = { x[i], y[i], z[i] };
                p1[a] += step, p0[a] -= step;
                g[a] = (double)tape_eval1(m->t, m->ts, p1[0], p1[1], p1[2]) -
                       tape_eval1(m->t, m->ts, p0[0], p0[1], p0[2]);
            }
            m->st->evals_point += 6;
            len = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        }
        if (!(len > 1e-20) || !isfinite(len)) {
            memset(g, 0, sizeof g);
            g[E->axis] = E->d0 < 0 ? 1 : -1;
            len = 1;
        }
        for (int a = 0; a < 3; a++)
            E->n[a] = g[a] / len;
    }
    mem_free(ta), mem_free(tb), mem_free(fa), mem_free(fb), mem_free(tbest), mem_free(fbest);
    mem_free(side), mem_free(x), mem_free(y), mem_free(z), mem_free(d);
    mem_free(gx), mem_free(gy), mem_free(gz);
}

/* ---- 8. vertices ---------------------------------------------------------------------- */

/* The eigenvalues w and eigenvectors (columns of v) of the symmetric 3x3
 * matrix a, by cyclic Jacobi rotations: each rotation zeroes one
 * off-diagonal entry, and the sum of their squares falls every sweep. */
static void sym3_eigen(double a[3][3], double w[3], double v[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            v[i][j] = i == j;
    for (int sweep = 0; sweep < 32; sweep++) {
        double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if (off < 1e-30)
            break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (fabs(a[p][q]) < 1e-300)
                    continue;
                /* the angle that zeroes a[p][q]: cot 2θ = (a_qq - a_pp) / (2 a_pq) */
                double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
                double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                double cs = 1 / sqrt(t * t + 1), sn = t * cs;
                for (int k = 0; k < 3; k++) {         /* a = Jᵀ a J */
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = cs * akp - sn * akq;
                    a[k][q] = sn * akp + cs * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = cs * apk - sn * aqk;
                    a[q][k] = sn * apk + cs * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = cs * vkp - sn * vkq;
                    v[k][q] = sn * vkp + cs * vkq;
                }
            }
    }
    for (int i = 0; i < 3; i++)
        w[i] = a[i][i];
}

/* The point x minimising sum (n_i . (x - p_i))^2: with m the mean of the
 * p_i and x = m + y, the normal equations are A y = r, A = sum n_i n_iᵀ,
 * r = sum n_i (n_i . (p_i - m)).  A's eigenvalues below `keep` times the
 * largest are taken as zero (the pseudo-inverse), which leaves y = 0 along
 * directions the planes do not pin down: on a flat or smooth patch only
 * the normal direction is solved, on an edge two, at a corner three.
 * Returns the rank used. */
static int qef_solve(const double (*p)[3], const double (*n)[3], int k, double keep, double x[3])
{
    double mean[3] = { 0, 0, 0 };
    for (int i = 0; i < k; i++)
        for (int a = 0; a < 3; a++)
            mean[a] += p[i][a] / k;
    double A[3][3] = { { 0 } }, r[3] = { 0, 0, 0 };
    for (int i = 0; i < k; i++) {
        double off = 0;
        for (int a = 0; a < 3; a++)
            off += n[i][a] * (p[i][a] - mean[a]);
        for (int a = 0; a < 3; a++) {
            r[a] += n[i][a] * off;
            for (int b = 0; b < 3; b++)
                A[a][b] += n[i][a] * n[i][b];
        }
    }
    double w[3], V[3][3];
    sym3_eigen(A, w, V);
    double wmax = fmax(w[0], fmax(w[1], w[2]));
    memcpy(x, mean, sizeof mean);
    int rank = 0;
    for (int j = 0; j < 3; j++) {
        if (!(w[j] > keep * wmax) || !(w[j] > 0))
            continue;
        double dot = V[0][j] * r[0] + V[1][j] * r[1] + V[2][j] * r[2];
        for (int a = 0; a < 3; a++)
            x[a] += V[a][j] * dot / w[j];
        rank++;
    }
    return rank;
}

/* sum (n_i . (x - p_i))^2 */
static double qef_error(const double (*p)[3], const double (*n)[3], int k, const double x[3])
{
    double e = 0;
    for (int i = 0; i < k; i++) {
        double d = n[i][0] * (x[0] - p[i][0]) + n[i][1] * (x[1] - p[i][1]) + n[i][2] * (x[2] - p[i][2]);
        e += d * d;
    }
    return e;
}

/* The vertex of each arc: its crossings' QEF, solved with the small
 * eigenvalues (under 1/100 of the largest, singular values under 1/10)
 * dropped, and again with only the largest kept (the tangent plane
 * through the mean), each clamped into the cell a thousandth of a cell
 * inside its faces (so that vertices of two cells never coincide); the one
 * of lower error wins.  The first keeps edges and corners; the second is
 * better where the planes meet outside the cell. */
static void vertices_place(Mesher *m)
{
    double h = m->g.h, margin = 1e-3 * h;
    for (int vi = 0; vi < m->nverts; vi++) {
        Vert *v = &m->verts[vi];
        const Cell *c = &m->cells[v->cell];
        double p[13][3], n[13][3];
        int k = 0;
        int edges = v->count + 1 > c->start[v->loop + 1] - c->start[v->loop]
                        ? v->count : v->count + 1;   /* a whole loop: each edge once */
        for (int j = 0; j < edges; j++) {
            int e = c->order[loop_step(c, v->loop, v->first, j)];
            const Edge *E = &m->edges[edge_index(m, c, e)];
            memcpy(p[k], E->p, sizeof E->p);
            memcpy(n[k], E->n, sizeof E->n);
            k++;
        }
        double lo[3], hi[3];
        corner_pos(&m->g, c->ijk, lo);
        for (int a = 0; a < 3; a++) {
            hi[a] = lo[a] + h - margin;
            lo[a] += margin;
        }
        double x[2][3], err[2];
        qef_solve((const double (*)[3])p, (const double (*)[3])n, k, 1e-2, x[0]);
        qef_solve((const double (*)[3])p, (const double (*)[3])n, k, 1.0 - 1e-9, x[1]);
        for (int j = 0; j < 2; j++) {
            for (int a = 0; a < 3; a++)
                x[j][a] = x[j][a] < lo[a] ? lo[a] : x[j][a] > hi[a] ? hi[a] : x[j][a];
            err[j] = qef_error((const double (*)[3])p, (const double (*)[3])n, k, x[j]);
        }
        memcpy(v->p, x[err[1] < err[0]], sizeof v->p);
    }
}

/* Newton steps towards the surface along the gradient, x - d g / |g|²,
 * each kept when it lowers |d| and stays within the vertex's cell grown by
 * a quarter of a cell: they take a vertex of a smooth patch from the
 * tangent planes onto the surface, and a vertex that its cell clamped
 * back towards it, and leave one on an edge or at a corner (d = 0 there
 * already).  Three rounds, all vertices at once. */
static void vertices_project_step(Mesher *m)
{
    int n = m->nverts;
    if (n == 0)
        return;
    float *x = mem_alloc((size_t)n * sizeof *x), *y = mem_alloc((size_t)n * sizeof *y);
    float *z = mem_alloc((size_t)n * sizeof *z), *d = mem_alloc((size_t)n * sizeof *d);
    float *gx = mem_alloc((size_t)n * sizeof *gx), *gy = mem_alloc((size_t)n * sizeof *gy);
    float *gz = mem_alloc((size_t)n * sizeof *gz), *d2 = mem_alloc((size_t)n * sizeof *d2);
    double (*q)[3] = mem_alloc((size_t)n * sizeof *q);
    double h = m->g.h, grow = 0.25 * h;
    for (int i = 0; i < n; i++)
        x[i] = (float)m->verts[i].p[0], y[i] = (float)m->verts[i].p[1], z[i] = (float)m->verts[i].p[2];
    tape_eval_grad(m->t, m->ts, x, y, z, n, d, gx, gy, gz);
    m->st->evals_grad += n;
    for (int i = 0; i < n; i++) {
        Vert *v = &m->verts[i];
        double g2 = (double)gx[i] * gx[i] + (double)gy[i] * gy[i] + (double)gz[i] * gz[i];
        double s = g2 > 1e-20 && isfinite(g2) && isfinite(d[i]) ? d[i] / g2 : 0;
        double lo[3];
        corner_pos(&m->g, m->cells[v->cell].ijk, lo);
        double g[3] = { gx[i], gy[i], gz[i] };
        for (int a = 0; a < 3; a++) {
            q[i][a] = v->p[a] - s * g[a];
            if (!(q[i][a] >= lo[a] - grow && q[i][a] <= lo[a] + h + grow))
                s = 0;
        }
        if (s == 0)
            memcpy(q[i], v->p, sizeof v->p);
    }
    for (int i = 0; i < n; i++)
        x[i] = (float)q[i][0], y[i] = (float)q[i][1], z[i] = (float)q[i][2];
    eval_points(m, x, y, z, n, d2);
    for (int i = 0; i < n; i++)
        if (fabsf(d2[i]) < fabsf(d[i]))
            memcpy(m->verts[i].p, q[i], sizeof q[i]);
    mem_free(x), mem_free(y), mem_free(z), mem_free(d), mem_free(d2);
    mem_free(gx), mem_free(gy), mem_free(gz), mem_free(q);
}

static void vertices_project(Mesher *m)
{
    for (int round = 0; round < 3; round++)
        vertices_project_step(m);
}

/* ---- 9. polygons and triangles --------------------------------------------------------- */

static void poly_begin(Mesher *m)
{
    VEC_PUSH(m->poly_start, m->npolys, m->cappolys, m->npoly);
}

/* The polygon of each crossed edge: the vertices of its four cells in turn
 * around it, counter-clockwise seen from the outside end of the edge (from
 * +axis when the low end is inside).  A cell whose loop is cut at this edge
 * gives two vertices: the one on its side towards the previous cell, then
 * the one towards the next. */
static void polygons_make(Mesher *m)
{
    static const int ring[4][2] = { { -1, -1 }, { 0, -1 }, { 0, 0 }, { -1, 0 } };
    for (int ei = 0; ei < m->nedges; ei++) {
        const Edge *E = &m->edges[ei];
        int a = E->axis, b = (a + 1) % 3, cc = (a + 2) % 3;
        bool forward = E->d0 < 0;
        int slot_cell[4], off[4][2];
        for (int s = 0; s < 4; s++) {
            int k = forward ? s : 3 - s;
            off[s][0] = ring[k][0], off[s][1] = ring[k][1];
            int ijk[3] = { E->ijk[0], E->ijk[1], E->ijk[2] };
            ijk[b] += off[s][0];
            ijk[cc] += off[s][1];
            slot_cell[s] = cell_find(m, ijk[0], ijk[1], ijk[2]);
            assert(slot_cell[s] >= 0);
        }
        poly_begin(m);
        for (int s = 0; s < 4; s++) {
            const Cell *c = &m->cells[slot_cell[s]];
            int corner = (off[s][0] == -1) << b | (off[s][1] == -1) << cc;
            int e = edge_of(a, corner);
            int face[2];
            for (int k = 0; k < 2; k++) {
                int o = (s + (k ? 1 : 3)) % 4;           /* previous, then next slot */
                int ax = off[o][0] != off[s][0] ? b : cc;
                int mine = ax == b ? off[s][0] : off[s][1], theirs = ax == b ? off[o][0] : off[o][1];
                face[k] = 2 * ax + (mine < theirs);
            }
            int v0 = c->svert[step_at(c, e, face[0])], v1 = c->svert[step_at(c, e, face[1])];
            VEC_PUSH(m->poly, m->npoly, m->cappoly, v0);
            if (v1 != v0) {
                VEC_PUSH(m->poly, m->npoly, m->cappoly, v1);
                /* the inner polygon of a loop of 3+ arcs runs the other way */
                Vert *vv = &m->verts[v1];
                const Cell *vc = &m->cells[vv->cell];
                int len = vc->start[vv->loop + 1] - vc->start[vv->loop];
                if (vv->count < len && __builtin_popcount(vc->cuts >> vc->start[vv->loop] &
                                                          ((1u << len) - 1)) >= 3)
                    vv->centre_next = v0;
            }
        }
    }
    for (int vi = 0; vi < m->nverts; vi++) {
        if (m->verts[vi].centre_next < 0)
            continue;
        poly_begin(m);
        int v = vi;
        while (m->verts[v].centre_next >= 0) {
            int nx = m->verts[v].centre_next;
            VEC_PUSH(m->poly, m->npoly, m->cappoly, v);
            m->verts[v].centre_next = -1;
            v = nx;
        }
    }
    VEC_PUSH(m->poly_start, m->npolys, m->cappolys, m->npoly);
    m->npolys--;                          /* the last entry closes the list */
}

static uint64_t pair_key(int32_t u, int32_t v)
{
    return u < v ? (uint64_t)u << 32 | (uint32_t)v : (uint64_t)v << 32 | (uint32_t)u;
}

/* A triangle's shape: 4√3 area / (sum of squared sides), 1 when
 * equilateral, 0 when flat. */
static double tri_quality(const double *a, const double *b, const double *c)
{
    double u[3], v[3], w[3], cr[3];
    for (int k = 0; k < 3; k++)
        u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = c[k] - b[k];
    cr[0] = u[1] * v[2] - u[2] * v[1];
    cr[1] = u[2] * v[0] - u[0] * v[2];
    cr[2] = u[0] * v[1] - u[1] * v[0];
    double area2 = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    double s = 0;
    for (int k = 0; k < 3; k++)
        s += u[k] * u[k] + v[k] * v[k] + w[k] * w[k];
    return s > 0 ? 2 * sqrt(3.0) * area2 / s : 0;
}

enum { POLY_MAX = 24 };

typedef struct TriOut {
    int32_t *tris;
    int n, cap;
} TriOut;

static void tri_push(TriOut *o, int32_t a, int32_t b, int32_t c)
{
    if (o->n + 3 > o->cap) {
        o->cap = o->cap ? o->cap * 2 : 3 * 1024;
        o->tris = mem_realloc(o->tris, (size_t)o->cap * sizeof *o->tris);
    }
    o->tris[o->n++] = a, o->tris[o->n++] = b, o->tris[o->n++] = c;
}

/* The triangulation of polygon v[0..n-1] whose worst triangle is the
 * fattest, using no diagonal that is already an edge (of any polygon, or a
 * diagonal chosen before): best[i][j] is the best worst triangle of the
 * chain v[i..j], by dynamic programming over the apex k of its base (i, j).
 * Returns the worst triangle's quality (-1 when every triangulation reuses
 * an edge) and the apexes in apex. */
static double poly_plan(const Mesher *m, const KeyMap *edges, const int32_t *v, int n,
                        int apex[POLY_MAX][POLY_MAX])
{
    static double best[POLY_MAX][POLY_MAX];
    for (int len = 1; len < n; len++)
        for (int i = 0; i + len < n; i++) {
            int j = i + len;
            bool side = len == 1 || (i == 0 && j == n - 1);
            if (!side && km_get(edges, pair_key(v[i], v[j])) >= 0) {
                best[i][j] = -1;
                continue;
            }
            if (len == 1) {
                best[i][j] = INFINITY;
                continue;
            }
            best[i][j] = -1;
            for (int k = i + 1; k < j; k++) {
                double q = tri_quality(m->verts[v[i]].p, m->verts[v[k]].p, m->verts[v[j]].p);
                double w = fmin(q, fmin(best[i][k], best[k][j]));
                if (best[i][k] < 0 || best[k][j] < 0)
                    w = -1;
                if (w > best[i][j]) {
                    best[i][j] = w;
                    apex[i][j] = k;
                }
            }
        }
    return best[0][n - 1];
}

static void poly_emit(KeyMap *edges, const int32_t *v, int i, int j, int apex[POLY_MAX][POLY_MAX],
                      TriOut *o)
{
    if (j - i < 2)
        return;
    int k = apex[i][j];
    tri_push(o, v[i], v[k], v[j]);
    if (k - i >= 2)
        km_put(edges, pair_key(v[i], v[k]), 1);
    if (j - k >= 2)
        km_put(edges, pair_key(v[k], v[j]), 1);
    poly_emit(edges, v, i, k, apex, o);
    poly_emit(edges, v, k, j, apex, o);
}

/* Every polygon split into triangles.  When no triangulation is fat
 * enough (a quality under 1e-4) or every one reuses an edge, a vertex at
 * the polygon's centroid makes a fan instead, if that is better. */
static void polygons_triangulate(Mesher *m, TriOut *o)
{
    KeyMap edges;
    km_init(&edges, (size_t)m->npoly * 2);
    for (int k = 0; k < m->npolys; k++) {
        const int32_t *v = m->poly + m->poly_start[k];
        int n = m->poly_start[k + 1] - m->poly_start[k];
        for (int i = 0; i < n; i++)
            km_put(&edges, pair_key(v[i], v[(i + 1) % n]), 1);
    }
    static int apex[POLY_MAX][POLY_MAX];
    for (int k = 0; k < m->npolys; k++) {
        int32_t v[POLY_MAX];
        int n = m->poly_start[k + 1] - m->poly_start[k];
        assert(n >= 3 && n <= POLY_MAX);
        memcpy(v, m->poly + m->poly_start[k], (size_t)n * sizeof *v);
        double q = poly_plan(m, &edges, v, n, apex);
        if (q >= 1e-4) {
            poly_emit(&edges, v, 0, n - 1, apex, o);
            continue;
        }
        double c[3] = { 0, 0, 0 };
        for (int i = 0; i < n; i++)
            for (int a = 0; a < 3; a++)
                c[a] += m->verts[v[i]].p[a] / n;
        double qfan = INFINITY;
        for (int i = 0; i < n; i++)
            qfan = fmin(qfan, tri_quality(m->verts[v[i]].p, m->verts[v[(i + 1) % n]].p, c));
        if (q >= 0 && q >= qfan) {
            poly_emit(&edges, v, 0, n - 1, apex, o);
            continue;
        }
        Vert cv = m->verts[v[0]];
        memcpy(cv.p, c, sizeof c);
        cv.centre_next = -1;
        int32_t ci = m->nverts;
        VEC_PUSH(m->verts, m->nverts, m->capverts, cv);
        m->st->vertices_fan++;
        for (int i = 0; i < n; i++)
            tri_push(o, v[i], v[(i + 1) % n], ci);
    }
    km_free(&edges);
}

/* ---- the whole ------------------------------------------------------------------------ */

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static unsigned char srgb_byte(float linear)
{
    double c = linear != linear ? 0 : linear < 0 ? 0 : linear > 1 ? 1 : linear;
    double s = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055;
    return (unsigned char)lround(s * 255);
}

/* The written positions (floats), their distances and, with materials,
 * their colours. */
static void mesh_finish(Mesher *m, Mesh *out)
{
    int n = m->nverts;
    out->nverts = n;
    out->pos = mem_alloc((size_t)(n > 0 ? n : 1) * 3 * sizeof *out->pos);
    float *x = mem_alloc((size_t)(n + 1) * sizeof *x), *y = mem_alloc((size_t)(n + 1) * sizeof *y);
    float *z = mem_alloc((size_t)(n + 1) * sizeof *z), *d = mem_alloc((size_t)(n + 1) * sizeof *d);
    for (int i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++)
            out->pos[3 * i + a] = (float)m->verts[i].p[a];
        x[i] = out->pos[3 * i], y[i] = out->pos[3 * i + 1], z[i] = out->pos[3 * i + 2];
    }
    eval_points(m, x, y, z, n, d);
    double worst = 0;
    for (int i = 0; i < n; i++)
        worst = fmax(worst, fabs((double)d[i]));
    m->st->vertex_error_max = worst;
    const Tape *mt = m->scene->mat;
    if (m->scene->has_material && mt && mt->noutputs >= 1 + MAT_CHANNELS) {
        out->rgb = mem_alloc((size_t)(n > 0 ? n : 1) * 3);
        float *ch[1 + MAT_CHANNELS] = { NULL };
        float *rgb[3];
        for (int k = 0; k < 3; k++)
            rgb[k] = ch[1 + MAT_R + k] = mem_alloc((size_t)(n + 1) * sizeof(float));
        TapeScratch *s = tape_scratch_new(mt);
        tape_eval(mt, s, x, y, z, n, ch);
        tape_scratch_free(s);
        for (int i = 0; i < n; i++)
            for (int k = 0; k < 3; k++)
                out->rgb[3 * i + k] = srgb_byte(rgb[k][i]);
        for (int k = 0; k < 3; k++)
            mem_free(rgb[k]);
    }
    mem_free(x), mem_free(y), mem_free(z), mem_free(d);
}

static void mesher_free(Mesher *m)
{
    tape_scratch_free(m->ts);
    km_free(&m->corner_map);
    km_free(&m->cell_map);
    km_free(&m->edge_map);
    mem_free(m->cval);
    mem_free(m->pending);
    mem_free(m->cells);
    mem_free(m->edges);
    mem_free(m->verts);
    mem_free(m->poly);
    mem_free(m->poly_start);
}

bool mesh_build(const Scene *s, int res, Mesh *out, MeshStats *st, DiagCtx *diag, char *err,
                size_t errlen)
{
    double t0 = now_ms();
    memset(out, 0, sizeof *out);
    memset(st, 0, sizeof *st);
    float lo[3], hi[3];
    if (!scene_bounds(s, lo, hi)) {
        errbuf_printf(err, errlen, "the scene is unbounded (or empty), so it has no finite "
                                   "surface to mesh; intersect it with a box, e.g. "
                                   "`scene my_scene & box([10, 10, 10]);`");
        return false;
    }
    Mesher m;
    memset(&m, 0, sizeof m);
    m.scene = s;
    m.t = s->dist;
    m.ts = tape_scratch_new(s->dist);
    m.st = st;
    m.lip = s->lipschitz > 1 ? s->lipschitz : 1;
    grid_make(&m.g, lo, hi, res);
    for (int a = 0; a < 3; a++)
        st->grid[a] = m.g.n[a];
    st->cell = m.g.h;
    st->cells_total = (long long)m.g.n[0] * m.g.n[1] * m.g.n[2];
    st->diagonal = sqrt(((double)hi[0] - lo[0]) * (hi[0] - lo[0]) + ((double)hi[1] - lo[1]) * (hi[1] - lo[1]) +
                        ((double)hi[2] - lo[2]) * (hi[2] - lo[2]));
    km_init(&m.corner_map, 4096);
    km_init(&m.cell_map, 4096);
    km_init(&m.edge_map, 4096);

    int size = 1, nmax = m.g.n[0] > m.g.n[1] ? m.g.n[0] : m.g.n[1];
    nmax = nmax > m.g.n[2] ? nmax : m.g.n[2];
    while (size < nmax)
        size *= 2;
    Interval *ivout = mem_alloc((size_t)s->dist->noutputs * sizeof *ivout + sizeof *ivout);
    int origin[3] = { 0, 0, 0 };
    octree_walk(&m, origin, size, ivout);
    mem_free(ivout);
    cells_close(&m);
    st->cells_evaluated = m.ncells;
    thin_search(&m);

    /* from here on only the crossed cells matter: keep those */
    int kept = 0;
    for (int ci = 0; ci < m.ncells; ci++)
        if (m.cells[ci].crossed)
            m.cells[kept++] = m.cells[ci];
    m.ncells = kept;
    km_free(&m.cell_map);
    km_init(&m.cell_map, (size_t)kept);
    for (int ci = 0; ci < m.ncells; ci++)
        km_put(&m.cell_map, ijk_key(m.cells[ci].ijk[0], m.cells[ci].ijk[1], m.cells[ci].ijk[2]), ci);
    st->cells_surface = kept;

    for (int ci = 0; ci < m.ncells; ci++)
        cell_loops(&m.cells[ci]);
    loops_cut(&m);
    vertices_assign(&m);
    edges_solve(&m);
    vertices_place(&m);
    vertices_project(&m);
    polygons_make(&m);
    TriOut tris = { NULL, 0, 0 };
    polygons_triangulate(&m, &tris);
    out->ntris = tris.n / 3;
    out->tris = tris.tris;
    mesh_finish(&m, out);
    st->vertices = out->nverts;
    st->triangles = out->ntris;
    mesher_free(&m);

    if (st->thin_cells > 0)
        diag_warning(diag, (SrcLoc){ 0 },
                     "%lld grid cell%s hold%s surface thinner than the mesh grid (cells of %.3g), "
                     "which the mesh leaves out; the first near [%.4g, %.4g, %.4g]; a higher "
                     "--mesh-res resolves it",
                     st->thin_cells, st->thin_cells == 1 ? "" : "s", st->thin_cells == 1 ? "s" : "",
                     st->cell, st->thin_at[0], st->thin_at[1], st->thin_at[2]);
    st->time_ms = now_ms() - t0;
    return true;
}

void mesh_free(Mesh *m)
{
    mem_free(m->pos);
    mem_free(m->rgb);
    mem_free(m->tris);
    memset(m, 0, sizeof *m);
}

void mesh_stats_print(const MeshStats *st, FILE *out)
{
    fprintf(out, "grid: %dx%dx%d\n", st->grid[0], st->grid[1], st->grid[2]);
    fprintf(out, "cell: %.6g\n", st->cell);
    fprintf(out, "diagonal: %.6g\n", st->diagonal);
    fprintf(out, "cells.total: %lld\n", st->cells_total);
    fprintf(out, "cells.interval: %lld\n", st->boxes_interval);
    fprintf(out, "cells.evaluated: %lld\n", st->cells_evaluated);
    fprintf(out, "cells.surface: %lld\n", st->cells_surface);
    fprintf(out, "cells.thin: %lld\n", st->thin_cells);
    fprintf(out, "evals.point: %lld\n", st->evals_point);
    fprintf(out, "evals.grad: %lld\n", st->evals_grad);
    fprintf(out, "vertices: %d\n", st->vertices);
    fprintf(out, "vertices.split: %d\n", st->vertices_split);
    fprintf(out, "vertices.fan: %d\n", st->vertices_fan);
    fprintf(out, "triangles: %d\n", st->triangles);
    fprintf(out, "vertex_error.max: %.3g\n", st->vertex_error_max);
    fprintf(out, "vertex_error.rel: %.3g\n", st->diagonal > 0 ? st->vertex_error_max / st->diagonal : 0);
    fprintf(out, "time.ms: %.1f\n", st->time_ms);
}

const char mesh_usage[] =
    "meshes (docs/meshes.md): -o OUT.stl | OUT.obj | OUT.ply writes a closed triangle mesh\n"
    "of the scene's surface over its bounds (dual contouring; PLY with vertex colours)\n"
    "      --mesh-res N         cells along the longest side of the bounds (default 128,\n"
    "                           4..2048)\n";
