/* audit.c: sampling each node's gradient against its bound (audit.h). */
#include "audit.h"

#include <math.h>
#include <string.h>

bool audit_user_field(const Shape *sh)
{
    return sh->kind == SHAPE_FIELD && sh->lit && sh->lit->loc.file &&
           strncmp(sh->lit->loc.file, "<stdlib>", 8) != 0;
}

/* The box every node is sampled over: the scene's bounds, padded, and kept
 * within ±50 (a plane reaches the search box).  A node's own bounds would
 * be tighter, but their interval search costs seconds on some fields (a
 * sum of sines), and --check must stay fast. */
static void audit_box(const Scene *s, float lo[3], float hi[3])
{
    float blo[3], bhi[3];
    scene_bounds(s, blo, bhi);
    for (int i = 0; i < 3; i++) {
        float pad = 0.1f * (bhi[i] - blo[i]) + 0.1f;
        lo[i] = fmaxf(blo[i] - pad, -50.0f);
        hi[i] = fminf(bhi[i] + pad, 50.0f);
        if (!(lo[i] < hi[i])) {
            lo[i] = -1.0f;
            hi[i] = 1.0f;
        }
    }
}

/* The largest |grad| of the node's field at AUDIT_POINTS points of its
 * box: exact local gradients (dual numbers), so that a field with a jump
 * is judged by its slopes, not by the jump.  NaN: no tape. */
static float audit_node(Scene *s, const Shape *sh)
{
    Tape *t = scene_shape_tape(s, s->shapes[sh->id]);
    if (!t)
        return NAN;
    float lo[3], hi[3];
    audit_box(s, lo, hi);
    enum { N = AUDIT_POINTS };
    float *buf = mem_alloc(6 * N * sizeof *buf);
    float *x = buf, *y = buf + N, *z = buf + 2 * N, *gx = buf + 3 * N, *gy = buf + 4 * N,
          *gz = buf + 5 * N;
    unsigned seed = 2654435761u ^ (unsigned)sh->id;
    float *axes[3] = {x, y, z};
    for (int i = 0; i < N; i++)
        for (int c = 0; c < 3; c++) {
            seed = seed * 1664525u + 1013904223u;
            axes[c][i] = lo[c] + (hi[c] - lo[c]) * (float)(seed >> 8) / 16777216.0f;
        }
    TapeScratch *scratch = tape_scratch_new(t);
    tape_eval_grad(t, scratch, x, y, z, N, NULL, gx, gy, gz);
    tape_scratch_free(scratch);
    float worst = 0;
    for (int i = 0; i < N; i++) {
        float g = sqrtf(gx[i] * gx[i] + gy[i] * gy[i] + gz[i] * gz[i]);
        if (isfinite(g) && g > worst)
            worst = g;
    }
    mem_free(buf);
    return worst;
}

/* Marks the nodes reachable from sh (the scene's tree, not the shapes a
 * REPL session made on the side). */

/* x rounded up to two significant digits: the bound to suggest. */
static double round_up_2(double x)
{
    if (!(x > 0))
        return x;
    double scale = pow(10.0, floor(log10(x)) - 1);
    return ceil(x / scale - 1e-9) * scale;
}

Audit scene_audit(Scene *s, bool user_only)
{
    Audit a = {0};
    int n = s->nshapes;
    bool *covered = mem_alloc((size_t)(n + 1) * sizeof *covered);
    bool *in_tree = mem_alloc((size_t)(n + 1) * sizeof *in_tree);
    bool *over = mem_alloc((size_t)(n + 1) * sizeof *over);
    a.rows = mem_alloc((size_t)(n + 1) * sizeof *a.rows);
    bool any = false;
    if (s->root)
        scene_mark_tree(s->root, n, in_tree);
    for (int i = 0; i < n; i++) {
        const Shape *sh = s->shapes[i];
        if (in_tree[i] && sh->kind == SHAPE_ALIAS)
            for (int k = 0; k < sh->nkids; k++)
                if (sh->kids[k]->id >= 0 && sh->kids[k]->id < n)
                    covered[sh->kids[k]->id] = true;
        any |= in_tree[i] && (!user_only || audit_user_field(sh));
    }
    for (int i = 0; any && i < n; i++) {
        const Shape *sh = s->shapes[i];
        if (in_tree[i] && sh->kind == SHAPE_MATERIAL && sh->nkids == 1)
            over[i] = over[sh->kids[0]->id];   /* the kid's field, reported there */
        if (!in_tree[i] || covered[i] || sh->kind == SHAPE_MATERIAL)
            continue;
        if (user_only && !audit_user_field(sh))
            continue;
        float worst = audit_node(s, sh);
        if (isnan(worst))
            continue;
        AuditRow r = {sh, worst, AUDIT_WITHIN, 0};
        if (worst > sh->lipschitz * 1.05f) {
            /* Kids come before their parents in Scene.shapes: a parent
             * that only passes on a kid's excess is not a cause itself. */
            bool inherited = false;
            for (int k = 0; k < sh->nkids; k++)
                inherited |= sh->kids[k]->id >= 0 && sh->kids[k]->id < n && over[sh->kids[k]->id];
            over[i] = true;
            r.verdict = inherited ? AUDIT_INHERITED : AUDIT_EXCEEDED;
            if (!inherited) {
                r.suggest = round_up_2(worst * 1.1);
                a.exceeded++;
            }
        }
        a.rows[a.n++] = r;
    }
    mem_free(covered);
    mem_free(in_tree);
    mem_free(over);
    return a;
}

void audit_free(Audit *a)
{
    mem_free(a->rows);
    a->rows = NULL;
    a->n = a->exceeded = 0;
}
