/* repl_probe.c: which node gives the distance, a march step by step, and
 * the Lipschitz audit of the REPL (see repl_probe.h).
 *
 * Each Shape node has its own distance tape (scene_shape_tape), made here
 * on first use and kept with a scratch for it.  The tapes evaluate a node
 * in its own coordinates: for a node under a transform (translate(union(a,
 * b))), the kids are compared at the untransformed point, so the leaf found
 * is a good guess there, not a proof (docs/repl.md).
 */
#include "repl_probe.h"

#include "audit.h"

#include "mem.h"
#include "render.h"
#include "tape.h"

#include <math.h>
#include <string.h>

struct Probe {
    Scene *scene;
    int n;                      /* scene->nshapes */
    Tape **tapes;               /* by Shape.id; NULL until made (or when none) */
    TapeScratch **scratch;
    bool *made;
    TapeScratch *dist_scratch;  /* for scene->dist (the march) */
};

Probe *probe_new(Scene *scene)
{
    Probe *p = mem_alloc(sizeof *p);
    p->scene = scene;
    p->n = scene->nshapes;
    p->tapes = mem_alloc((size_t)(p->n + 1) * sizeof *p->tapes);
    p->scratch = mem_alloc((size_t)(p->n + 1) * sizeof *p->scratch);
    p->made = mem_alloc((size_t)(p->n + 1) * sizeof *p->made);
    return p;
}

void probe_free(Probe *p)
{
    if (!p)
        return;
    for (int i = 0; i < p->n; i++)
        tape_scratch_free(p->scratch[i]);
    tape_scratch_free(p->dist_scratch);
    mem_free(p->tapes);
    mem_free(p->scratch);
    mem_free(p->made);
    mem_free(p);
}

/* The node's own tape, NULL when it has none. */
static Tape *node_tape(Probe *p, const Shape *sh)
{
    int id = sh->id;
    if (id < 0 || id >= p->n)
        return NULL;
    if (!p->made[id]) {
        p->made[id] = true;
        p->tapes[id] = scene_shape_tape(p->scene, p->scene->shapes[id]);
        if (p->tapes[id])
            p->scratch[id] = tape_scratch_new(p->tapes[id]);
    }
    return p->tapes[id];
}

static float node_value(Probe *p, const Shape *sh, const float x[3])
{
    Tape *t = node_tape(p, sh);
    return t ? tape_eval1(t, p->scratch[sh->id], x[0], x[1], x[2]) : NAN;
}

const Shape *probe_leaf_at(Probe *p, const float x[3])
{
    const Shape *sh = p->scene->root;
    if (!sh)
        return NULL;
    float v = node_value(p, sh, x);
    for (int depth = 0; sh->nkids > 0 && depth < p->n; depth++) {
        const Shape *best = sh->kids[0];
        float best_v = node_value(p, best, x);
        for (int k = 1; k < sh->nkids; k++) {
            float kv = node_value(p, sh->kids[k], x);
            if (!isfinite(best_v) || (isfinite(kv) && fabsf(kv - v) < fabsf(best_v - v))) {
                best = sh->kids[k];
                best_v = kv;
            }
        }
        sh = best;
        v = best_v;
    }
    return sh;
}

const char *probe_node_label(const Shape *sh)
{
    static char buf[256];
    const char *name = sh->name ? sh->name : "sdf";
    if (sh->loc.file && sh->loc.line > 0 && strncmp(sh->loc.file, "<stdlib>", 8) != 0)
        snprintf(buf, sizeof buf, "%s (line %d)", name, sh->loc.line);
    else
        snprintf(buf, sizeof buf, "%s", name);
    return buf;
}

static void print_vec3(FILE *out, const float v[3])
{
    fprintf(out, "[%.9g, %.9g, %.9g]", (double)v[0], (double)v[1], (double)v[2]);
}

/* Why the march stopped, in words, with the numbers that decided it. */
static void print_stop(FILE *out, const MarchParams *mp, const MarchResult *r,
                       const MarchStep *last)
{
    switch (r->outcome) {
    case MARCH_HIT: {
        /* with refinement the hit is where d fell below the silhouette
         * threshold or its sign change was bisected (docs/rendering.md) */
        float e = mp->eps_refine > 0 ? mp->eps_refine : mp->eps;
        float thr = e * r->t > mp->eps_floor ? e * r->t : mp->eps_floor;
        fprintf(out, "stopped: hit, d = %.9g, at the surface to within max(%s*t, eps_floor) = %.9g\n",
                last ? (double)last->d : (double)NAN, mp->eps_refine > 0 ? "refine" : "eps",
                (double)thr);
        break;
    }
    case MARCH_MISS_FAR:
        if (last && isnan(last->d)) {
            fputs("stopped: miss, the distance is NaN here\n", out);
            break;
        }
        fprintf(out, "stopped: miss, t = %.9g passed max_dist = %.9g\n", (double)r->t,
                (double)mp->max_dist);
        break;
    case MARCH_MISS_STEPS:
        fprintf(out, "stopped: miss, ran out of steps (max_steps = %d) at t = %.9g\n",
                mp->max_steps, (double)r->t);
        break;
    }
}

void probe_trace(Probe *p, const float o[3], const float dir[3], FILE *out)
{
    const Scene *s = p->scene;
    MarchParams mp = march_params(s, &s->render);
    int max_trace = mp.max_steps + 2;
    MarchStep *trace = mem_alloc((size_t)max_trace * sizeof *trace);
    for (int i = 0; i < max_trace; i++)
        trace[i] = (MarchStep){NAN, NAN};
    if (!p->dist_scratch)
        p->dist_scratch = tape_scratch_new(s->dist);
    MarchResult r = march_ray(s->dist, p->dist_scratch, &mp, o, dir, s->render.normals,
                              trace, max_trace);
    fprintf(out, "%4s  %15s  %15s  %s\n", "step", "t", "d", "nearest node");
    const MarchStep *last = NULL;
    for (int i = 0; i < max_trace && !isnan(trace[i].t); i++) {
        const MarchStep *st = &trace[i];
        float x[3];
        for (int c = 0; c < 3; c++)
            x[c] = o[c] + st->t * dir[c];
        const Shape *leaf = probe_leaf_at(p, x);
        fprintf(out, "%4d  %15.9g  %15.9g  %s", i, (double)st->t, (double)st->d,
                leaf ? probe_node_label(leaf) : "?");
        /* Past the surface by more than the hit threshold: a step was
         * longer than the distance (a bound too small, or relaxation). */
        float thr = fmaxf(mp.eps * st->t, mp.eps_floor);
        if (last && last->d > 0 && st->d < -thr)
            fputs("  <- overshoot: d changed sign", out);
        fputc('\n', out);
        last = st;
    }
    print_stop(out, &mp, &r, last);
    if (r.outcome == MARCH_HIT) {
        fprintf(out, "hit t=%.9g steps=%d p=", (double)r.t, r.steps);
        print_vec3(out, r.p);
        fputs(" n=", out);
        print_vec3(out, r.n);
    } else {
        fprintf(out, "miss steps=%d t=%.9g", r.steps, (double)r.t);
    }
    fputc('\n', out);
    mem_free(trace);
}

/* ---- the audit ----------------------------------------------------------- */

int probe_audit(Probe *p, FILE *out)
{
    Audit a = scene_audit(p->scene, false);
    fprintf(out, "%-28s  %-9s  %12s  %12s\n", "node", "kind", "declared L", "max |grad|");
    for (int i = 0; i < a.n; i++) {
        const AuditRow *r = &a.rows[i];
        fprintf(out, "%-28s  %-9s  %12.9g  %12.9g", probe_node_label(r->shape),
                field_kind_name(r->shape->field), (double)r->shape->lipschitz, (double)r->worst);
        if (r->verdict == AUDIT_INHERITED)
            fputs("  exceeded, as a part of it does", out);
        else if (r->verdict == AUDIT_EXCEEDED)
            fprintf(out, "  exceeded: declare .lipschitz(%g)", r->suggest);
        fputc('\n', out);
    }
    fprintf(out, "%d node%s, %d points each: ", a.n, a.n == 1 ? "" : "s", AUDIT_POINTS);
    if (a.exceeded)
        fprintf(out, "%d field%s above the declared bound\n", a.exceeded, a.exceeded == 1 ? "" : "s");
    else
        fputs("every gradient within its declared bound\n", out);
    int exceeded = a.exceeded;
    audit_free(&a);
    return exceeded;
}
