/* warn.c: the warnings of a scene (warn.h, docs/cli.md "Warnings").
 *
 * The AST pass walks every item of the user's modules once, function
 * bodies included (a function is checked once, whatever calls it), with
 * the types sema recorded: Expr.from is an expression's own type and
 * Expr.type the one its context converted it to, so a conversion is seen
 * where it happens.  A let's value is followed through its name (the
 * lets of function bodies are remembered as the walk meets them; a `var`
 * is not followed, since it may be assigned again).
 *
 * The scene pass looks at shape nodes (scene.h): the root, and each part of
 * a union, whose emptiness would otherwise go unseen since the union still
 * draws its other parts.  Emptiness is proved, never guessed: an interval
 * subdivision of ±1e7 (the bounds search's far limit) must show the
 * distance above 0 in every cell, within a budget of evaluations; a point
 * found inside or on the shape, or a budget spent, says nothing.  So
 * sphere(0), a point whose distance reaches 0, is not empty (a ray can still
 * hit it by the marcher's threshold, tests/hard/zero_sphere.sdf), nor is a
 * triangle, a surface with no inside.
 */
#include "warn.h"

#include "audit.h"
#include "mem.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WARN_NAME(NAME, name, help) name,
const char *const warn_names[W_COUNT] = {WARNINGS(WARN_NAME)};
#undef WARN_NAME
#define WARN_HELP(NAME, name, help) help,
const char *const warn_help[W_COUNT] = {WARNINGS(WARN_HELP)};
#undef WARN_HELP

/* ---- options ------------------------------------------------------------- */

static int warn_find(const char *name)
{
    for (int i = 0; i < W_COUNT; i++)
        if (!strcmp(warn_names[i], name))
            return i;
    return -1;
}

static bool unknown_warning(const char *name, char *why, size_t whylen)
{
    const char *near = diag_nearest(name, warn_names, W_COUNT);
    errbuf_printf(why, whylen, "unknown warning '%s'%s%s%s (the warnings are listed by --help)", name,
                  near ? "; did you mean '" : "", near ? near : "", near ? "'?" : "");
    return false;
}

bool warn_option(DiagPolicy *p, const char *opt, char *why, size_t whylen)
{
    if (!strcmp(opt, "error")) {
        p->all_errors = true;
        return true;
    }
    if (!strcmp(opt, "all")) {
        p->off = 0;
        return true;
    }
    bool error = !strncmp(opt, "error=", 6), off = !strncmp(opt, "no-", 3);
    const char *name = error ? opt + 6 : off ? opt + 3 : opt;
    int f = warn_find(name);
    if (f < 0)
        return unknown_warning(name, why, whylen);
    unsigned bit = 1u << f;
    if (off) {
        p->off |= bit;
    } else {
        p->off &= ~bit;
        if (error)
            p->error |= bit;
    }
    return true;
}

void warn_at(DiagCtx *d, WarnFlag f, SrcLoc loc, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    diag_warning_flag(d, loc, (int)f, warn_names[f], "%s", msg);
}

/* ---- the AST pass -------------------------------------------------------- */

static bool is_num(Type t) { return t == T_INT || t == T_FLOAT; }
static bool is_vec(Type t) { return t == T_VEC2 || t == T_VEC3 || t == T_VEC4; }

static bool in_stdlib(SrcLoc loc) { return loc.file && !strncmp(loc.file, "<stdlib>", 8); }

typedef struct LetInit {
    const Symbol *sym;
    const Expr *init;
} LetInit;

/* A warning found, with its note, to be given in source order. */
typedef struct Pending {
    WarnFlag flag;
    SrcLoc loc, note_loc;
    char *msg, *note;               /* in Walk.tmp; note NULL: none */
} Pending;

typedef struct Walk {
    const Program *prog;
    DiagCtx *d;
    Pending *pending;
    int npending, cappending;
    Arena *tmp;                 /* message texts */
    LetInit *lets;              /* the lets of function bodies met so far */
    int nlets, caplets;
    const Expr **said;          /* divisions warned about already */
    int nsaid, capsaid;
} Walk;

/* The value a let name stands for: a global's or a local let's (not a
 * var's, a parameter's or a loop counter's). */
static const Expr *let_init(const Walk *w, const Symbol *sym)
{
    if (!sym)
        return NULL;
    if (sym->kind == SYM_GLOBAL && sym->item && sym->item->kind == I_LET)
        return in_stdlib(sym->item->loc) ? NULL : sym->item->u.let.init;
    if (sym->kind == SYM_LOCAL)
        for (int i = 0; i < w->nlets; i++)
            if (w->lets[i].sym == sym)
                return w->lets[i].init;
    return NULL;
}

/* The integer division that gives e its int value: e itself, or one its
 * value comes from through int + - *, unary minus, ?: or a let's name. */
static const Expr *int_division(const Walk *w, const Expr *e, int depth)
{
    if (!e || depth > 64 || e->from != T_INT)
        return NULL;
    const Expr *r = NULL;
    switch (e->kind) {
    case E_BINARY:
        if (e->u.binary.op == OP_DIV)
            return e;
        if (e->u.binary.op == OP_ADD || e->u.binary.op == OP_SUB || e->u.binary.op == OP_MUL) {
            r = int_division(w, e->u.binary.a, depth + 1);
            if (!r)
                r = int_division(w, e->u.binary.b, depth + 1);
        }
        return r;
    case E_UNARY:
        return e->u.unary.op == '-' || e->u.unary.op == OP_NEG
                   ? int_division(w, e->u.unary.a, depth + 1) : NULL;
    case E_TERNARY:
        r = int_division(w, e->u.ternary.a, depth + 1);
        return r ? r : int_division(w, e->u.ternary.b, depth + 1);
    case E_NAME:
        return int_division(w, let_init(w, e->u.name.sym), depth + 1);
    default:
        return NULL;
    }
}

/* The value of an int expression made of literals and lets of them. */
static bool int_const(const Walk *w, const Expr *e, long long *v, int depth)
{
    if (!e || depth > 64 || e->from != T_INT)
        return false;
    long long a, b;
    switch (e->kind) {
    case E_NUMBER:
        *v = (long long)e->u.num.value;
        return e->u.num.is_int && fabs(e->u.num.value) < 1e15;
    case E_UNARY:
        if (!(e->u.unary.op == '-' || e->u.unary.op == OP_NEG) ||
            !int_const(w, e->u.unary.a, &a, depth + 1))
            return false;
        *v = -a;
        return true;
    case E_NAME:
        return int_const(w, let_init(w, e->u.name.sym), v, depth + 1);
    case E_BINARY:
        if (!int_const(w, e->u.binary.a, &a, depth + 1) || !int_const(w, e->u.binary.b, &b, depth + 1))
            return false;
        if (llabs(a) > 1000000000LL || llabs(b) > 1000000000LL)
            return false;
        switch (e->u.binary.op) {
        case OP_ADD: *v = a + b; return true;
        case OP_SUB: *v = a - b; return true;
        case OP_MUL: *v = a * b; return true;
        case OP_DIV:
            if (b == 0)
                return false;
            *v = a / b;                 /* toward zero, as the evaluator does */
            return true;
        default: return false;
        }
    default:
        return false;
    }
}

/* The source of e as ast.h prints it, without the outer parentheses. */
static const char *expr_text(const Walk *w, const Expr *e)
{
    char *s = ast_expr_to_string(w->tmp, e);
    size_t n = strlen(s);
    if (n >= 2 && s[0] == '(' && s[n - 1] == ')') {
        int depth = 0;
        bool outer = true;
        for (size_t i = 0; i < n - 1 && outer; i++) {
            depth += s[i] == '(' ? 1 : s[i] == ')' ? -1 : 0;
            outer = depth > 0;
        }
        if (outer) {
            s[n - 1] = 0;
            return s + 1;
        }
    }
    return s;
}

/* An int operand written as a float: 2 -> 2.0, anything else -> float(x). */
static void float_text(const Walk *w, const Expr *e, char *buf, size_t size)
{
    if (e->kind == E_NUMBER && e->u.num.is_int && e->u.num.text)
        snprintf(buf, size, "%s.0", e->u.num.text);
    else
        snprintf(buf, size, "float(%s)", expr_text(w, e));
}

static char *tmp_printf(Arena *a, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static char *tmp_printf(Arena *a, const char *fmt, ...)
{
    char buf[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return arena_strdup(a, buf);
}

static void pend(Walk *w, WarnFlag f, SrcLoc loc, char *msg, SrcLoc note_loc, char *note)
{
    if (w->npending == w->cappending) {
        w->cappending = w->cappending ? 2 * w->cappending : 16;
        w->pending = mem_realloc(w->pending, (size_t)w->cappending * sizeof *w->pending);
    }
    w->pending[w->npending++] = (Pending){f, loc, note_loc, msg, note};
}

/* Before, in the same file; warnings of different files keep their order. */
static bool loc_before(SrcLoc a, SrcLoc b)
{
    if (!a.file || !b.file || strcmp(a.file, b.file))
        return false;
    return a.line < b.line || (a.line == b.line && a.col < b.col);
}

/* The warnings found, in source order (stable: an insertion sort). */
static void give_pending(Walk *w)
{
    for (int i = 1; i < w->npending; i++) {
        Pending x = w->pending[i];
        int j = i;
        for (; j > 0 && loc_before(x.loc, w->pending[j - 1].loc); j--)
            w->pending[j] = w->pending[j - 1];
        w->pending[j] = x;
    }
    for (int i = 0; i < w->npending; i++) {
        const Pending *p = &w->pending[i];
        warn_at(w->d, p->flag, p->loc, "%s", p->msg);
        if (p->note)
            diag_note(w->d, p->note_loc, "%s", p->note);
    }
}

static bool said_before(Walk *w, const Expr *div)
{
    for (int i = 0; i < w->nsaid; i++)
        if (w->said[i] == div)
            return true;
    if (w->nsaid == w->capsaid) {
        w->capsaid = w->capsaid ? 2 * w->capsaid : 16;
        w->said = mem_realloc(w->said, (size_t)w->capsaid * sizeof *w->said);
    }
    w->said[w->nsaid++] = div;
    return false;
}

/* -Wint-division: e is converted from int to float (or a vector); if its
 * value comes from an int division, say so at the division, once. */
static void check_int_division(Walk *w, const Expr *e)
{
    if (e->from != T_INT || !(e->type == T_FLOAT || is_vec(e->type)))
        return;
    const Expr *div = int_division(w, e, 0);
    if (!div || in_stdlib(div->loc) || said_before(w, div))
        return;
    const Expr *a = div->u.binary.a, *b = div->u.binary.b;
    char fa[160], fb[160];
    float_text(w, a, fa, sizeof fa);
    float_text(w, b, fb, sizeof fb);
    long long va, vb, q;
    char *msg;
    if (int_const(w, a, &va, 0) && int_const(w, b, &vb, 0) && int_const(w, div, &q, 0))
        msg = tmp_printf(w->tmp, "integer division: %s is %lld, and it is used as a float; "
                                 "write %s / %s for %.9g",
                         expr_text(w, div), q, fa, fb, (double)va / (double)vb);
    else
        msg = tmp_printf(w->tmp, "integer division: %s rounds toward zero, and it is used as a "
                                 "float; write %s / %s for a float division",
                         expr_text(w, div), fa, fb);
    pend(w, W_INT_DIVISION, div->loc, msg, e->loc, e != div ? "used as a float here" : NULL);
}

/* "name(a: vec3, b: vec3, r: float)" */
static void signature_text(const FnDecl *fn, char *buf, size_t size)
{
    size_t len = (size_t)snprintf(buf, size, "%s(", fn->name);
    for (int i = 0; i < fn->nparams && len < size; i++)
        len += (size_t)snprintf(buf + len, size - len, "%s%s: %s", i ? ", " : "", fn->params[i].name,
                                type_name(fn->params[i].type));
    if (len < size)
        snprintf(buf + len, size - len, ")");
}

/* Whether overload o takes the call's arguments as they are, as far as it
 * has parameters, and takes at least one of the broadcast ones as a number. */
static bool takes_as_written(const FnDecl *o, const Expr *const *args, int n, const bool *bcast)
{
    bool number = false;
    for (int i = 0; i < n && i < o->nparams; i++) {
        Type at = args[i]->from, pt = o->params[i].type;
        if ((is_num(at) && !is_num(pt)) || (!is_num(at) && at != pt))
            return false;
        number |= bcast[i];
    }
    return number;
}

/* -Wbroadcast: a call of a function with overloads whose pick (by the
 * number of arguments, sema.h) takes some numbers as vectors while another
 * overload would take them as numbers: cylinder(1, 2, 3). */
static void check_broadcast(Walk *w, const Expr *e)
{
    const Symbol *f = e->u.call.fn;
    int n = e->u.call.nargs;
    if (!f || f->kind != SYM_FN || !f->fn || f->fn->nparams != n || n > 64)
        return;
    const Expr *const *args = (const Expr *const *)e->u.call.args;
    bool bcast[64];
    int nb = 0, first = -1;
    for (int i = 0; i < n; i++) {
        bcast[i] = is_num(args[i]->from) && is_vec(args[i]->type);
        if (bcast[i] && nb++ == 0)
            first = i;
    }
    if (nb == 0)
        return;
    const Symbol *meant = NULL;
    for (const Symbol *o = sema_lookup(w->prog, f->name); o && !meant; o = o->next)
        if (o->kind == SYM_FN && o != f && o->fn && takes_as_written(o->fn, args, n, bcast))
            meant = o;
    if (!meant)
        return;
    char picked[256], other[256], which[128];
    signature_text(f->fn, picked, sizeof picked);
    signature_text(meant->fn, other, sizeof other);
    size_t len = 0;
    int k = 0;
    for (int i = 0; i < n && len < sizeof which; i++)
        if (bcast[i]) {
            const char *sep = k == 0 ? "" : k == nb - 1 ? " and " : ", ";
            len += (size_t)snprintf(which + len, sizeof which - len, "%s%d", sep, i + 1);
            k++;
        }
    Type vt = args[first]->type;
    char *msg = tmp_printf(w->tmp, "'%s' with %d argument%s is %s, reached only by broadcasting "
                                   "argument%s %s to %s; did you mean %s?",
                           f->name, n, n == 1 ? "" : "s", picked, nb == 1 ? "" : "s", which,
                           type_name(vt), other);
    const Expr *a = args[first];
    char vec[200];
    long long iv;
    if (a->kind == E_NUMBER || int_const(w, a, &iv, 0)) {
        double v = a->kind == E_NUMBER ? a->u.num.value : (double)iv;
        int width = type_width(vt);
        len = (size_t)snprintf(vec, sizeof vec, "[");
        for (int i = 0; i < width; i++)
            len += (size_t)snprintf(vec + len, sizeof vec - len, "%s%.9g", i ? ", " : "", v);
        snprintf(vec + len, sizeof vec - len, "]");
    } else {
        snprintf(vec, sizeof vec, "%s(%s)", type_name(vt), expr_text(w, a));
    }
    pend(w, W_BROADCAST, e->u.call.callee->loc, msg, a->loc,
         tmp_printf(w->tmp, "argument %d becomes %s; write that if this overload is meant",
                    first + 1, vec));
}

static void walk_expr(Walk *w, const Expr *e);
static void walk_stmt(Walk *w, const Stmt *s);

static void walk_fields(Walk *w, const Field *f, int n)
{
    for (int i = 0; i < n; i++)
        walk_expr(w, f[i].value);
}

static void walk_expr(Walk *w, const Expr *e)
{
    if (!e)
        return;
    check_int_division(w, e);
    switch (e->kind) {
    case E_NUMBER: case E_BOOL: case E_STRING: case E_NAME:
        break;
    case E_VECTOR:
        for (int i = 0; i < e->u.vec.n; i++)
            walk_expr(w, e->u.vec.items[i]);
        break;
    case E_UNARY:
        walk_expr(w, e->u.unary.a);
        break;
    case E_BINARY:
        walk_expr(w, e->u.binary.a);
        walk_expr(w, e->u.binary.b);
        break;
    case E_TERNARY:
        walk_expr(w, e->u.ternary.cond);
        walk_expr(w, e->u.ternary.a);
        walk_expr(w, e->u.ternary.b);
        break;
    case E_CALL:
        check_broadcast(w, e);
        if (e->u.call.callee->kind != E_NAME)
            walk_expr(w, e->u.call.callee);
        for (int i = 0; i < e->u.call.nargs; i++)
            walk_expr(w, e->u.call.args[i]);
        break;
    case E_MEMBER:
        walk_expr(w, e->u.member.obj);
        break;
    case E_INDEX:
        walk_expr(w, e->u.index.obj);
        walk_expr(w, e->u.index.index);
        break;
    case E_SDF:
        walk_stmt(w, e->u.sdf.body);
        break;
    case E_RECORD:
        walk_fields(w, e->u.record.fields, e->u.record.n);
        break;
    }
}

static void walk_stmt(Walk *w, const Stmt *s)
{
    if (!s)
        return;
    switch (s->kind) {
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n; i++)
            walk_stmt(w, s->u.block.items[i]);
        break;
    case S_LET:
    case S_VAR:
        walk_expr(w, s->u.let.init);
        if (s->kind == S_LET && s->u.let.sym) {
            if (w->nlets == w->caplets) {
                w->caplets = w->caplets ? 2 * w->caplets : 32;
                w->lets = mem_realloc(w->lets, (size_t)w->caplets * sizeof *w->lets);
            }
            w->lets[w->nlets++] = (LetInit){s->u.let.sym, s->u.let.init};
        }
        break;
    case S_ASSIGN:
        walk_expr(w, s->u.assign.target);
        walk_expr(w, s->u.assign.value);
        break;
    case S_IF:
        walk_expr(w, s->u.if_.cond);
        walk_stmt(w, s->u.if_.then);
        walk_stmt(w, s->u.if_.els);
        break;
    case S_FOR:
        walk_expr(w, s->u.for_.lo);
        walk_expr(w, s->u.for_.hi);
        walk_stmt(w, s->u.for_.body);
        break;
    case S_RETURN:
        walk_expr(w, s->u.ret);
        break;
    case S_EXPR:
        walk_expr(w, s->u.expr);
        break;
    case S_BREAK:
    case S_CONTINUE:
        break;
    }
}

void warn_program(const Program *prog, DiagCtx *d)
{
    Walk w = {.prog = prog, .d = d, .tmp = arena_new()};
    for (int mi = 0; mi < prog->nmodules; mi++) {
        const Module *m = prog->modules[mi];
        if (m->is_stdlib)
            continue;
        for (int i = 0; i < m->nitems; i++) {
            const Item *it = m->items[i];
            switch (it->kind) {
            case I_LET: walk_expr(&w, it->u.let.init); break;
            case I_FN: walk_stmt(&w, it->u.fn->body); break;
            case I_CAMERA: case I_LIGHT: case I_RENDER:
                walk_fields(&w, it->u.block.fields, it->u.block.n);
                break;
            case I_SCENE: walk_expr(&w, it->u.scene); break;
            case I_IMPORT: break;
            }
        }
    }
    give_pending(&w);
    mem_free(w.pending);
    mem_free(w.lets);
    mem_free(w.said);
    arena_free(w.tmp);
}

/* ---- the scene pass ------------------------------------------------------ */

/* Interval evaluations one node may spend, and the whole pass; cells kept
 * per level of the search. */
enum { EMPTY_NODE_BUDGET = 4000, EMPTY_PASS_BUDGET = 40000, EMPTY_DEPTH = 140, EMPTY_WIDTH = 256 };
#define EMPTY_FAR 1e7f

typedef struct Cell {
    float lo[3], hi[3];
} Cell;

/* Is the distance above 0 everywhere in ±EMPTY_FAR?  Level by level, each
 * cell halved along its longest side: a cell whose interval is above 0 is
 * dropped; a cell whose centre is at or below 0 (or NaN), or whose
 * interval is, ends the search: not empty.  Breadth first, so that a point
 * inside is found at the coarsest level that has one, not after a descent
 * along some surface.  False also when the budget, the depth or the width
 * runs out: emptiness is only ever proved. */
static bool field_empty(const Tape *t, long *budget)
{
    Interval small[16];
    Interval *out = t->noutputs <= 16 ? small : mem_alloc((size_t)t->noutputs * sizeof *out);
    TapeScratch *scratch = tape_scratch_new(t);
    Cell *cur = mem_alloc(2 * EMPTY_WIDTH * sizeof *cur), *next = mem_alloc(2 * EMPTY_WIDTH * sizeof *next);
    int ncur = 1, verdict = -1;         /* -1 searching, 0 not shown empty, 1 empty */
    for (int i = 0; i < 3; i++)
        cur[0].lo[i] = -EMPTY_FAR, cur[0].hi[i] = EMPTY_FAR;
    for (int depth = 0; verdict < 0; depth++) {
        int nnext = 0;
        for (int k = 0; k < ncur && verdict < 0; k++) {
            const Cell *c = &cur[k];
            if (--*budget < 0) {
                verdict = 0;
                break;
            }
            Interval x = {c->lo[0], c->hi[0]}, y = {c->lo[1], c->hi[1]}, z = {c->lo[2], c->hi[2]};
            tape_eval_interval(t, x, y, z, out);
            if (out[0].lo > 0)
                continue;
            float m[3];
            for (int i = 0; i < 3; i++)
                m[i] = 0.5f * (c->lo[i] + c->hi[i]);
            if (out[0].hi <= 0 || !(tape_eval1(t, scratch, m[0], m[1], m[2]) > 0) ||
                depth >= EMPTY_DEPTH || nnext + 2 > 2 * EMPTY_WIDTH) {
                verdict = 0;
                break;
            }
            int axis = 0;
            for (int i = 1; i < 3; i++)
                if (c->hi[i] - c->lo[i] > c->hi[axis] - c->lo[axis])
                    axis = i;
            if (!(c->lo[axis] < m[axis] && m[axis] < c->hi[axis])) {
                verdict = 0;            /* below float resolution */
                break;
            }
            next[nnext] = *c;
            next[nnext++].hi[axis] = m[axis];
            next[nnext] = *c;
            next[nnext++].lo[axis] = m[axis];
        }
        if (verdict < 0 && nnext == 0)
            verdict = 1;
        if (verdict < 0 && nnext > EMPTY_WIDTH)
            verdict = 0;
        Cell *tmp = cur;
        cur = next;
        next = tmp;
        ncur = nnext;
    }
    mem_free(cur);
    mem_free(next);
    tape_scratch_free(scratch);
    if (out != small)
        mem_free(out);
    return verdict == 1;
}

/* A point inside or on the field, looked for by descent: from a start,
 * step against the gradient by the distance (a little more, to cross the
 * surface): for an exact distance one step reaches the surface.  Cheap
 * (a few point evaluations), it spares most shapes the interval search. */
static bool descend_inside(const Tape *t, const float start[3])
{
    TapeScratch *scratch = tape_scratch_new(t);
    float p[3] = {start[0], start[1], start[2]};
    bool inside = false;
    for (int step = 0; step < 24 && !inside; step++) {
        float d, g[3];
        tape_eval_grad(t, scratch, &p[0], &p[1], &p[2], 1, &d, &g[0], &g[1], &g[2]);
        if (!(d > 0)) {
            inside = d == d;            /* NaN tells nothing */
            break;
        }
        float gg = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        if (!(gg > 1e-12f) || !isfinite(gg))
            break;
        float k = (d * 1.001f + 1e-4f) / gg;
        for (int i = 0; i < 3; i++)
            p[i] -= k * g[i];
    }
    tape_scratch_free(scratch);
    return inside;
}

static bool shape_empty(Scene *s, Shape *sh, long *pass_budget)
{
    Tape *t = scene_shape_tape(s, sh);
    if (!t)
        return false;
    const float origin[3] = {0, 0, 0};
    if (descend_inside(t, origin) || *pass_budget <= 0)
        return false;
    long budget = EMPTY_NODE_BUDGET < *pass_budget ? EMPTY_NODE_BUDGET : *pass_budget;
    long before = budget;
    bool empty = field_empty(t, &budget);
    *pass_budget -= before - (budget > 0 ? budget : 0);
    return empty;
}

static bool is_union_node(const Shape *sh)
{
    return sh->kind == SHAPE_FIELD && sh->fn && sh->fn->module && sh->fn->module->is_stdlib &&
           (!strcmp(sh->fn->name, "union") || !strcmp(sh->fn->name, "smooth_union"));
}

static bool same_loc(SrcLoc a, SrcLoc b)
{
    return a.file && b.file && !strcmp(a.file, b.file) && a.line == b.line && a.col == b.col;
}

/* -Wempty-shape: the root and the parts of unions, kids before parents
 * (Scene.shapes order), so that only the innermost empty one is named. */
static void warn_empty(Scene *s, DiagCtx *d)
{
    int n = s->nshapes;
    if (!s->root || n == 0)
        return;
    bool *in_tree = mem_alloc((size_t)n * sizeof *in_tree);
    bool *candidate = mem_alloc((size_t)n * sizeof *candidate);
    bool *holds_empty = mem_alloc((size_t)n * sizeof *holds_empty);   /* it or a kid was named */
    SrcLoc *said = mem_alloc((size_t)n * sizeof *said);
    int nsaid = 0;
    scene_mark_tree(s->root, n, in_tree);
    candidate[s->root->id] = true;
    for (int i = 0; i < n; i++)
        if (in_tree[i] && is_union_node(s->shapes[i]))
            for (int k = 0; k < s->shapes[i]->nkids; k++)
                candidate[s->shapes[i]->kids[k]->id] = true;
    long budget = EMPTY_PASS_BUDGET;
    for (int i = 0; i < n; i++) {
        Shape *sh = s->shapes[i];
        if (!in_tree[i])
            continue;
        for (int k = 0; k < sh->nkids; k++)
            holds_empty[i] |= holds_empty[sh->kids[k]->id];
        if (!candidate[i] || holds_empty[i] || !sh->loc.file || in_stdlib(sh->loc))
            continue;
        if (is_union_node(sh))
            continue;                   /* empty only when its parts are, named already */
        if (!shape_empty(s, sh, &budget))
            continue;
        holds_empty[i] = true;
        bool again = false;
        for (int k = 0; k < nsaid; k++)
            again |= same_loc(said[k], sh->loc);
        if (again)
            continue;
        said[nsaid++] = sh->loc;
        /* a colour or a bound around it has its field: name where that was made */
        const Shape *made = sh;
        while (made->kind != SHAPE_FIELD && made->nkids == 1 && made->kids[0]->loc.file &&
               !in_stdlib(made->kids[0]->loc))
            made = made->kids[0];
        if (sh == s->root)
            warn_at(d, W_EMPTY_SHAPE, made->loc,
                    "the scene is empty: its distance is above 0 everywhere, so nothing is drawn");
        else
            warn_at(d, W_EMPTY_SHAPE, made->loc,
                    "this shape is empty: its distance is above 0 everywhere, so it adds nothing "
                    "to the union");
        if (!same_loc(made->loc, sh->loc))
            diag_note(d, sh->loc, "%s", sh == s->root ? "the scene is this shape"
                                                      : "a part of the union here");
    }
    mem_free(in_tree);
    mem_free(candidate);
    mem_free(holds_empty);
    mem_free(said);
}

/* -Wgradient: the audit of --check (audit.h), a warning at each user field
 * whose gradient exceeds its declared bound; the stdlib's bounds are
 * derived, not guessed. */
static void warn_gradient(Scene *s, DiagCtx *d)
{
    Audit a = scene_audit(s, true);
    for (int i = 0; i < a.n; i++) {
        const AuditRow *r = &a.rows[i];
        if (r->verdict == AUDIT_EXCEEDED)
            warn_at(d, W_GRADIENT, r->shape->lit->loc,
                    "field's gradient reaches %.3g, above its bound %.3g; declare .lipschitz(%g)",
                    r->worst, r->shape->lipschitz, r->suggest);
    }
    audit_free(&a);
}

void warn_scene(Scene *s, DiagCtx *d, bool audit)
{
    if (!s->root)
        return;
    if (diag_flag_on(W_EMPTY_SHAPE))
        warn_empty(s, d);
    if (audit && diag_flag_on(W_GRADIENT))
        warn_gradient(s, d);
}
