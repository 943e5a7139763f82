/* sweep.c: the accuracy sweep of `sdfc --accuracy` (see sweep.h).
 *
 * Every render of a sweep is a full render_image_aov at the scene's size
 * with its effects; the reference is render_reference for the geometry
 * and one render at the tightest settings for the colours.  Errors come
 * from accuracy_compare (accuracy.h), plus the 8-bit colour error here.
 */
#include "sweep.h"

#include "accuracy.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char sweep_csv_header[] =
    "knob,value,time_ms,evals_per_px,stuck_pct,wrong_pct,depth_p99_px,normal_p99_deg,color_p99";

typedef struct KnobDef {
    const char *name;
    const char *defaults;                /* the default sweep's values */
    const char *field;                   /* the render field whose range it takes (settings.h) */
    const char *what;                    /* for errors: what a value must be, beyond that range */
} KnobDef;

static const KnobDef knob_defs[] = {
    { "eps", "2,1,0.5,0.25,0.1", "eps", "a number of pixels" },
    { "refine", "off,0.1,0.05,0.01,0.002", "refine", "off or a number of pixels above 0" },
    { "max_steps", "32,64,128,256,512,1024", "max_steps", NULL },
    { "relax", "1,1.2,1.4,1.6,1.8", "relax", NULL },
    { "normals", "central,tetra,dual,forward", NULL, "central, tetra, dual or forward" },
    { "precision", "float,double", NULL, "float or double" },
    { "shadow_k", "4,8,16,32,64", NULL, "a number above 0 (the scene needs a soft shadow)" },
    { "ao", "1,2,4,8,16", NULL, "a whole number from 1 to 64 (the scene needs ao)" },
    { "aa", "1,2,3,4", "aa", NULL },
};
enum { NKNOBS = sizeof knob_defs / sizeof knob_defs[0] };

static const KnobDef *knob_def(const char *name)
{
    for (int i = 0; i < NKNOBS; i++)
        if (strcmp(knob_defs[i].name, name) == 0)
            return &knob_defs[i];
    return NULL;
}

static bool parse_number(const char *v, double lo, double hi, bool whole, double *out)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v || *end != '\0' || !(x >= lo && x <= hi))
        return false;
    if (whole && x != floor(x))
        return false;
    *out = x;
    return true;
}

/* A value in the range of the render field of that name (settings.h). */
static bool parse_setting(const char *v, const char *field, double *out)
{
    return setting_parse(setting_find(BLOCK_RENDER, field), v, out);
}

static bool has_soft_shadow(const Scene *s)
{
    for (int i = 0; i < s->nlights; i++)
        if (s->lights[i].shadow == SHADOW_SOFT)
            return true;
    return false;
}

bool sweep_apply(Scene *s, RenderSettings *rs, const char *knob, const char *value, char *msg,
                 size_t msglen)
{
    const KnobDef *kd = knob_def(knob);
    double x = 0;
    bool ok = false;
    if (!kd) {
        snprintf(msg, msglen, "unknown knob '%s'", knob);
        return false;
    }
    if (!strcmp(knob, "eps")) {
        ok = parse_setting(value, "eps", &x);
        if (ok) rs->eps = (float)x;
    } else if (!strcmp(knob, "refine")) {
        if (!strcmp(value, "off")) {
            rs->refine = -1;
            ok = true;
        } else {
            ok = parse_setting(value, "refine", &x) && x > 0;
            if (ok) rs->refine = (float)x;
        }
    } else if (!strcmp(knob, "max_steps")) {
        ok = parse_setting(value, "max_steps", &x);
        if (ok) rs->max_steps = (int)x;
    } else if (!strcmp(knob, "relax")) {
        ok = parse_setting(value, "relax", &x);
        if (ok) rs->relax = (float)x;
    } else if (!strcmp(knob, "normals")) {
        static const char *const names[] = { "central", "tetra", "dual", "forward" };
        static const NormalMethod methods[] = { NORMALS_CENTRAL, NORMALS_TETRA, NORMALS_DUAL,
                                                NORMALS_FORWARD };
        for (int i = 0; i < 4 && !ok; i++)
            if (!strcmp(value, names[i])) {
                rs->normals = methods[i];
                ok = true;
            }
    } else if (!strcmp(knob, "precision")) {
        ok = !strcmp(value, "float") || !strcmp(value, "double");
        if (ok) rs->double_precision = !strcmp(value, "double");
    } else if (!strcmp(knob, "shadow_k")) {
        ok = has_soft_shadow(s) && parse_number(value, 1e-3, 1e6, false, &x);
        for (int i = 0; ok && i < s->nlights; i++)
            if (s->lights[i].shadow == SHADOW_SOFT)
                s->lights[i].shadow_k = (float)x;
    } else if (!strcmp(knob, "ao")) {
        ok = rs->ao > 0 && parse_number(value, 1, 64, true, &x);
        if (ok) rs->ao = (int)x;
    } else if (!strcmp(knob, "aa")) {
        ok = parse_setting(value, "aa", &x);
        if (ok) rs->aa = (int)x;
    }
    if (!ok && kd->field) {
        char range[96];
        setting_range_text(setting_find(BLOCK_RENDER, kd->field), range, sizeof range);
        snprintf(msg, msglen, "knob %s: '%s' is not %s%s%s", knob, value, kd->what ? kd->what : "",
                 kd->what ? ", " : "", range);
    } else if (!ok) {
        snprintf(msg, msglen, "knob %s: '%s' is not %s", knob, value, kd->what);
    }
    return ok;
}

static int split_values(const char *list, SweepKnob *k, char *msg, size_t msglen)
{
    k->nvalues = 0;
    const char *p = list;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        if (n == 0 || n >= SWEEP_NAME) {
            snprintf(msg, msglen, "knob %s: %s value in '%s'", k->name, n ? "too long a" : "an empty",
                     list);
            return -1;
        }
        if (k->nvalues == SWEEP_MAX_VALUES) {
            snprintf(msg, msglen, "knob %s: at most %d values", k->name, SWEEP_MAX_VALUES);
            return -1;
        }
        memcpy(k->values[k->nvalues], p, n);
        k->values[k->nvalues++][n] = '\0';
        if (!comma)
            return k->nvalues;
        p = comma + 1;
    }
}

bool sweep_parse_knob(const char *spec, SweepKnob *k, char *msg, size_t msglen)
{
    memset(k, 0, sizeof *k);
    const char *eq = strchr(spec, '=');
    size_t n = eq ? (size_t)(eq - spec) : 0;
    if (!eq || n == 0 || n >= SWEEP_NAME) {
        snprintf(msg, msglen, "--knob needs NAME=V1,V2,..., found '%s'", spec);
        return false;
    }
    memcpy(k->name, spec, n);
    k->name[n] = '\0';
    if (!knob_def(k->name)) {
        char names[256] = "";
        for (int i = 0; i < NKNOBS; i++) {
            strcat(names, i ? ", " : "");
            strcat(names, knob_defs[i].name);
        }
        snprintf(msg, msglen, "unknown knob '%s' (knobs: %s)", k->name, names);
        return false;
    }
    if (split_values(eq + 1, k, msg, msglen) < 0)
        return false;
    /* check the values now, on scratch settings (the scene-dependent
     * knobs are checked again when applied) */
    for (int i = 0; i < k->nvalues; i++) {
        RenderSettings rs;
        memset(&rs, 0, sizeof rs);
        rs.ao = 1;
        Light soft = { 0 };
        soft.shadow = SHADOW_SOFT;
        Scene fake;
        memset(&fake, 0, sizeof fake);
        fake.lights = &soft;
        fake.nlights = 1;
        if (!sweep_apply(&fake, &rs, k->name, k->values[i], msg, msglen))
            return false;
    }
    return true;
}

int sweep_default_knobs(const Scene *s, SweepKnob *out, int max)
{
    int n = 0;
    for (int i = 0; i < NKNOBS && n < max; i++) {
        const char *name = knob_defs[i].name;
        if ((!strcmp(name, "shadow_k") && !has_soft_shadow(s)) ||
            (!strcmp(name, "ao") && !(s->render.ao > 0)) || (!strcmp(name, "aa") && !(s->render.aa > 1)))
            continue;
        memset(&out[n], 0, sizeof out[n]);
        snprintf(out[n].name, sizeof out[n].name, "%s", name);
        char msg[128];
        if (split_values(knob_defs[i].defaults, &out[n], msg, sizeof msg) > 0)
            n++;
    }
    return n;
}

/* ---- measuring ------------------------------------------------------------- */

typedef struct Buffers {
    float *rgb;
    RenderAov aov;
} Buffers;

static void buffers_alloc(Buffers *b, size_t n)
{
    b->rgb = mem_alloc(3 * n * sizeof(float));
    b->aov.depth = mem_alloc(n * sizeof(float));
    b->aov.normal = mem_alloc(3 * n * sizeof(float));
    b->aov.steps = mem_alloc(n * sizeof(float));
    b->aov.stuck = mem_alloc(n);
}

static void buffers_free(Buffers *b)
{
    mem_free(b->rgb);
    mem_free(b->aov.depth);
    mem_free(b->aov.normal);
    mem_free(b->aov.steps);
    mem_free(b->aov.stuck);
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* p99 (nearest rank) over all pixels of the largest 8-bit sRGB channel
 * difference between a and b. */
static double color_p99(const float *a, const float *b, size_t n)
{
    int *e = mem_alloc((n + 1) * sizeof *e);
    for (size_t i = 0; i < n; i++) {
        int worst = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)accuracy_srgb8(a[3 * i + c]) - (int)accuracy_srgb8(b[3 * i + c]));
            worst = d > worst ? d : worst;
        }
        e[i] = worst;
    }
    qsort(e, n, sizeof *e, cmp_int);
    size_t rank = n ? (n * 99 + 99) / 100 : 0;
    double v = n ? e[(rank ? rank : 1) - 1] : 0;
    mem_free(e);
    return v;
}

static void measure(Scene *s, const RenderSettings *rs, int threads, const RenderAov *ref,
                    const float *ref_rgb, Buffers *buf, const char *knob, const char *value,
                    SweepRow *row)
{
    /* twice, the faster time: the first run of a setting pays for the
     * caches and the allocator (the errors are the same, renders are
     * deterministic) */
    RenderStats st, again;
    render_image_aov(s, rs, threads, buf->rgb, &st, NULL, NULL, &buf->aov);
    render_image_aov(s, rs, threads, buf->rgb, &again, NULL, NULL, &buf->aov);
    if (again.time_ms < st.time_ms)
        st.time_ms = again.time_ms;
    AccuracyFigures f;
    accuracy_compare(&s->camera, rs->width, rs->height, &buf->aov, buf->rgb, ref, &f);
    size_t n = (size_t)rs->width * (size_t)rs->height;
    memset(row, 0, sizeof *row);
    snprintf(row->knob, sizeof row->knob, "%s", knob);
    snprintf(row->value, sizeof row->value, "%s", value);
    row->time_ms = st.time_ms;
    row->evals_per_px = n ? (double)st.evals_total / (double)n : 0;
    row->stuck_pct = f.stuck_pct;
    row->wrong_pct = f.wrong_pct;
    row->depth_p99_px = f.depth_p99_px;
    row->normal_p99_deg = f.normal_p99_deg;
    row->color_p99 = color_p99(buf->rgb, ref_rgb, n);
}

int sweep_run(Scene *s, const RenderSettings *base, int threads, const SweepKnob *knobs,
              int nknobs, SweepRow **rows, SweepProgress progress, void *user, char *msg,
              size_t msglen)
{
    *rows = NULL;
    int total = 2;                       /* the reference and the default row */
    for (int k = 0; k < nknobs; k++)
        total += knobs[k].nvalues;
    size_t n = (size_t)base->width * (size_t)base->height;
    SweepRow *out = mem_alloc((size_t)total * sizeof *out);
    Light *saved = mem_alloc(((size_t)s->nlights + 1) * sizeof *saved);
    memcpy(saved, s->lights, (size_t)s->nlights * sizeof *saved);

    /* the reference: geometry by render_reference, colours by a render at
     * the tightest settings (docs/accuracy.md) */
    Buffers ref;
    buffers_alloc(&ref, n);
    if (progress)
        progress(user, 0, total, "reference", "");
    render_reference(s, base, threads, &ref.aov);
    RenderSettings tight = *base;
    tight.double_precision = true;
    tight.eps = 0.05f;
    tight.refine = 0.001f;
    tight.max_steps = 20000;
    tight.normals = NORMALS_CENTRAL;
    RenderStats st;
    render_image(s, &tight, threads, ref.rgb, &st, NULL, NULL);

    Buffers buf;
    buffers_alloc(&buf, n);
    int nrows = 0, done = 1;
    if (progress)
        progress(user, done, total, "default", "");
    measure(s, base, threads, &ref.aov, ref.rgb, &buf, "default", "", &out[nrows++]);
    done++;
    int failed = 0;
    for (int k = 0; k < nknobs && !failed; k++)
        for (int v = 0; v < knobs[k].nvalues && !failed; v++) {
            RenderSettings rs = *base;
            memcpy(s->lights, saved, (size_t)s->nlights * sizeof *saved);
            if (progress)
                progress(user, done, total, knobs[k].name, knobs[k].values[v]);
            if (!sweep_apply(s, &rs, knobs[k].name, knobs[k].values[v], msg, msglen)) {
                failed = 1;
                break;
            }
            measure(s, &rs, threads, &ref.aov, ref.rgb, &buf, knobs[k].name, knobs[k].values[v],
                    &out[nrows++]);
            done++;
        }
    memcpy(s->lights, saved, (size_t)s->nlights * sizeof *saved);
    if (progress && !failed)
        progress(user, total, total, "", "");
    mem_free(saved);
    buffers_free(&ref);
    buffers_free(&buf);
    if (failed) {
        mem_free(out);
        return -1;
    }
    *rows = out;
    return nrows;
}

int sweep_format_csv(const SweepRow *r, char *buf, size_t len)
{
    return snprintf(buf, len, "%s,%s,%.1f,%.2f,%.3f,%.3f,%.4g,%.4g,%g", r->knob, r->value,
                    r->time_ms, r->evals_per_px, r->stuck_pct, r->wrong_pct, r->depth_p99_px,
                    r->normal_p99_deg, r->color_p99);
}

int sweep_pareto(const SweepRow *rows, int n, bool *on_front)
{
    int count = 0;
    for (int i = 0; i < n; i++) {
        bool dominated = false;
        for (int j = 0; j < n && !dominated; j++)
            dominated = j != i && rows[j].time_ms <= rows[i].time_ms &&
                        rows[j].color_p99 <= rows[i].color_p99 &&
                        (rows[j].time_ms < rows[i].time_ms || rows[j].color_p99 < rows[i].color_p99);
        on_front[i] = !dominated;
        count += !dominated;
    }
    return count;
}
