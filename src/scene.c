/* scene.c: compile-time evaluation of a checked Program into a Scene.
 *
 * One evaluator does everything: it runs top-level lets, function calls
 * that build shapes and the camera/light/render blocks with every value a
 * constant, and it inlines shape applications `s(q)` with the point
 * symbolic, so the same code both folds constants and emits the tape.
 * Values are TapeBuilder nodes; the builder folds constants, so "is this
 * known at compile time" is tb_is_const.
 *
 * Control flow over point-dependent values is if-converted: statements run
 * under a `live` mask, assignments become select(live, new, old), and
 * return/break/continue set masks that switch the rest off.  When a mask
 * folds to a constant the dead side is not evaluated at all, so
 * `if k <= 0.0 { return ...; }` on a constant k costs nothing.  Loops have
 * constant bounds and are unrolled, within a budget.
 *
 * Materials ride along with floats (docs/internals.md, Materials).
 *
 * Does not: parse, type-check (sema did), or know about rendering.
 */
#include "scene.h"

#include "limit.h"

#include <assert.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

const Material material_default = {{0.8f, 0.8f, 0.8f, 1.0f, 0.0f, 32.0f, 0.0f, 0.0f, 0.0f, 0.0f}};

const char scene_default_source[] =
    "// The built-in default scene: a sphere resting on a ground plane.\n"
    "camera { from: [0, 1.5, 5]; at: [0, 0.5, 0]; fov: 45; }\n"
    "light { dir: [-1, -2, -1]; color: [1, 1, 1]; }\n"
    "render { background: [0.7, 0.8, 1.0]; }\n"
    "let ball = sphere(1).translate([0, 1, 0]).color([0.9, 0.35, 0.2]);\n"
    "let ground = plane([0, 1, 0], 0).color([0.55, 0.55, 0.5]);\n"
    "scene ball | ground;\n";

/* The evaluator's budgets (limit.h): a located error, never a hang. */
#define LIMIT(f) (limits()->f)
#define LIMIT_HINT(opt) " (the limit; --limit-" opt " N raises it)"

const char *field_kind_name(FieldKind k)
{
    switch (k) {
    case FIELD_EXACT: return "exact";
    case FIELD_BOUND: return "bound";
    case FIELD_LIPSCHITZ: return "lipschitz";
    case FIELD_UNKNOWN: return "unknown";
    }
    return "?";
}

/* ---- environments -------------------------------------------------------- */

typedef struct MatVal { TNode ch[MAT_CHANNELS]; } MatVal;

typedef struct Binding {
    const Symbol *sym;
    Value v;
} Binding;

/* One activation: a function call or a shape application.  Its bindings
 * are an array, with a hash index (symbol -> position + 1) once there are
 * more than FRAME_SCAN of them, so that a program of a million top-level
 * lets binds in linear time.  Frames are copied by value (the REPL runs
 * each input on a copy of the globals and keeps it only on success), so a
 * slot naming a position at or past the copy's n is stale: lookups skip
 * it and inserts may take it. */
typedef struct Frame {
    Binding *items;
    int n, cap;
    int *slots;                 /* 0 empty, else position + 1; NULL below FRAME_SCAN */
    int nslots;                 /* a power of two, > 2n */
    const Shape *shape;         /* shape application: captures and the point */
    TNode point[3];
    const FnDecl *fn;           /* function being run (NULL at top level) */
} Frame;

enum { FRAME_SCAN = 16 };

typedef struct Eval {
    Scene *s;
    DiagCtx *diag;
    Arena *arena;
    TapeBuilder *tb;
    Frame globals;
    Frame *frame;
    int depth;
    long iterations;
    long work;                  /* expressions evaluated, shapes applied, calls made */
    SrcLoc user_loc;            /* innermost call written in a user module */
    Stack *frames;              /* bindings of call and application frames (LIFO) */
    bool failed;                /* an error was reported: unwind */
    /* scene_eval_local: the names of the body the expression stands in,
     * asked of the caller and bound in base on first use */
    SceneResolve resolve;
    void *resolve_ctx;
    Frame *base;
    bool time_unknown;          /* ... where 'time' has no value: the GLSL writer's, for
                                   which it is the uniform sdfc_time */
    /* statement state */
    TNode live;
    TNode returned, broken, continued;
    Value result;
    bool has_result;
    TNode one, zero;
} Eval;

static unsigned sym_hash(const Symbol *sym)
{
    uintptr_t h = (uintptr_t)sym;
    h ^= h >> 17;
    h *= (uintptr_t)0x9E3779B97F4A7C15ull;
    return (unsigned)(h >> 7);
}

/* The position of sym among f's bindings, or -1. */
static int frame_find(const Frame *f, const Symbol *sym)
{
    if (!f->slots) {
        for (int i = f->n - 1; i >= 0; i--)
            if (f->items[i].sym == sym)
                return i;
        return -1;
    }
    unsigned mask = (unsigned)f->nslots - 1;
    for (unsigned h = sym_hash(sym) & mask;; h = (h + 1) & mask) {
        int at = f->slots[h] - 1;
        if (at < 0)
            return -1;
        if (at < f->n && f->items[at].sym == sym)
            return at;
    }
}

/* Records position at for its symbol in f's index (new tables start empty). */
static void frame_index(Frame *f, int at)
{
    unsigned mask = (unsigned)f->nslots - 1;
    unsigned h = sym_hash(f->items[at].sym) & mask;
    while (f->slots[h] != 0 && f->slots[h] - 1 < f->n)
        h = (h + 1) & mask;
    f->slots[h] = at + 1;
}

static void bind(Eval *ev, Frame *f, const Symbol *sym, Value v);

static Value *lookup(Eval *ev, const Symbol *sym)
{
    Frame *f = ev->frame;
    int at = frame_find(f, sym);
    if (at >= 0)
        return &f->items[at].v;
    if (f->shape)
        for (int i = 0; i < f->shape->ncaptures; i++)
            if (f->shape->captures[i].sym == sym)
                return f->shape->captures[i].value;
    at = frame_find(&ev->globals, sym);
    if (at >= 0)
        return &ev->globals.items[at].v;
    Value v;
    if (!ev->resolve || !ev->resolve(ev->resolve_ctx, sym, &v))
        return NULL;
    bind(ev, ev->base, sym, v);
    return &ev->base->items[frame_find(ev->base, sym)].v;
}

static void bind(Eval *ev, Frame *f, const Symbol *sym, Value v)
{
    int at = frame_find(f, sym);
    if (at >= 0) {
        f->items[at].v = v;
        return;
    }
    Binding b = {sym, v};
    bool global = f == &ev->globals;   /* the globals outlive the evaluation */
    if (global) {
        ARRAY_PUSH(ev->arena, f->items, f->n, f->cap, b);
    } else {
        /* a call's frame dies with the call: its storage is released then
         * (run_frame), so that deep or repeated calls do not pile it up */
        if (f->n == f->cap) {
            int cap = f->cap ? 2 * f->cap : 4;
            Binding *items = stack_alloc(ev->frames, (size_t)cap * sizeof *items);
            if (f->n)
                memcpy(items, f->items, (size_t)f->n * sizeof *items);
            f->items = items;
            f->cap = cap;
        }
        f->items[f->n++] = b;
    }
    if (f->n <= FRAME_SCAN)
        return;
    if (f->slots && 2 * f->n < f->nslots) {
        f->n--;                         /* index it as one not yet bound */
        frame_index(f, f->n);
        f->n++;
        return;
    }
    /* a new table, four times the bindings: the old one may be a copy's */
    int nslots = 64;
    while (nslots < 4 * f->n)
        nslots *= 2;
    size_t bytes = (size_t)nslots * sizeof *f->slots;
    f->slots = global ? arena_alloc(ev->arena, bytes) : stack_alloc(ev->frames, bytes);
    f->nslots = nslots;
    int n = f->n;
    for (f->n = 0; f->n < n; f->n++)
        frame_index(f, f->n);
}

/* ---- errors ---------------------------------------------------------------- */

static bool in_user_code(SrcLoc loc)
{
    return loc.file && strncmp(loc.file, "<stdlib>", 8) != 0;
}

__attribute__((format(printf, 3, 4)))
static void eval_error(Eval *ev, SrcLoc loc, const char *fmt, ...)
{
    if (ev->failed)
        return;
    SrcLoc at = in_user_code(loc) || !ev->user_loc.file ? loc : ev->user_loc;
    va_list ap;
    va_start(ap, fmt);
    diag_verror(ev->diag, at, NULL, fmt, ap);
    va_end(ap);
    ev->failed = true;
}

/* ---- the material rules (scene.h) ------------------------------------------ */

TapeOp scene_binary_op(int op)
{
    switch (op) {
    case OP_ADD: return TOP_ADD;
    case OP_SUB: return TOP_SUB;
    case OP_MUL: return TOP_MUL;
    case OP_DIV: return TOP_DIV;
    case OP_LT: return TOP_LT;
    case OP_GT: return TOP_GT;
    case OP_LE: return TOP_LE;
    case OP_GE: return TOP_GE;
    case OP_EQ: return TOP_EQ;
    case OP_NE: return TOP_NE;
    case OP_AND: return TOP_AND;
    case OP_OR: return TOP_OR;
    default: return TOP_COUNT;
    }
}

MaterialRule material_rule_unary(int op)
{
    return op == OP_NEG || op == OP_SUB ? MATERIAL_KEEPS : MATERIAL_DROPS;   /* -a, as parsed */
}

MaterialRule material_rule_binary(int op)
{
    switch (op) {
    case OP_ADD: case OP_SUB: case OP_MUL: case OP_DIV: return MATERIAL_ONE_SIDE;
    default: return MATERIAL_DROPS;
    }
}

MaterialRule material_rule_builtin(Builtin b)
{
    switch (b) {
    case B_ABS: case B_FLOAT: return MATERIAL_KEEPS;
    case B_MIN: case B_MAX: return MATERIAL_PICKS;
    case B_MIX: return MATERIAL_BLENDS;
    default: return MATERIAL_DROPS;
    }
}

/* ---- values ---------------------------------------------------------------- */

static Value vnum(Type t, const TNode *c)
{
    Value v = {0};
    v.type = t;
    int w = type_width(t);
    for (int i = 0; i < TYPE_MAX_WIDTH; i++)
        v.c[i] = i < w ? c[i] : -1;
    return v;
}

static Value vscalar(Type t, TNode c)
{
    TNode all[TYPE_MAX_WIDTH];
    for (int i = 0; i < TYPE_MAX_WIDTH; i++)
        all[i] = c;
    return vnum(t, all);
}

static TNode k(Eval *ev, float f) { return tb_const(ev->tb, f); }
static TNode op1(Eval *ev, TapeOp op, TNode a) { return tb_op1(ev->tb, op, a); }
static TNode op2(Eval *ev, TapeOp op, TNode a, TNode b) { return tb_op2(ev->tb, op, a, b); }
static TNode op3(Eval *ev, TapeOp op, TNode a, TNode b, TNode c) { return tb_op3(ev->tb, op, a, b, c); }

static bool is_const(Eval *ev, TNode n, float *f)
{
    float tmp;
    return tb_is_const(ev->tb, n, f ? f : &tmp);
}

bool value_const(const Scene *s, const Value *v, float out[TYPE_MAX_WIDTH])
{
    int w = type_width(v->type);
    if (w == 0)
        return false;
    for (int i = 0; i < w; i++)
        if (!tb_is_const(s->tb, v->c[i], &out[i]))
            return false;
    return true;
}

const Value *shape_capture(const Shape *sh, const Symbol *sym)
{
    for (int i = 0; i < sh->ncaptures; i++)
        if (sh->captures[i].sym == sym)
            return sh->captures[i].value;
    return NULL;
}

static MatVal *mat_const(Eval *ev, const Material *m)
{
    MatVal *mv = arena_alloc(ev->arena, sizeof *mv);
    for (int i = 0; i < MAT_CHANNELS; i++)
        mv->ch[i] = k(ev, m->v[i]);
    return mv;
}

static MatVal *mat_or_default(Eval *ev, const Value *v)
{
    return v->mat ? v->mat : mat_const(ev, &material_default);
}


static MatVal *mat_select(Eval *ev, TNode cond, const Value *a, const Value *b)
{
    if (!a->mat && !b->mat)
        return NULL;
    float c;
    if (is_const(ev, cond, &c))
        return c != 0 ? a->mat : b->mat;
    MatVal *ma = mat_or_default(ev, a), *mb = mat_or_default(ev, b);
    MatVal *r = arena_alloc(ev->arena, sizeof *r);
    for (int i = 0; i < MAT_CHANNELS; i++)
        r->ch[i] = ma->ch[i] == mb->ch[i] ? ma->ch[i] : op3(ev, TOP_SELECT, cond, ma->ch[i], mb->ch[i]);
    return r;
}

static MatVal *mat_mix(Eval *ev, const Value *a, const Value *b, TNode t)
{
    if (!a->mat && !b->mat)
        return NULL;
    MatVal *ma = mat_or_default(ev, a), *mb = mat_or_default(ev, b);
    MatVal *r = arena_alloc(ev->arena, sizeof *r);
    for (int i = 0; i < MAT_CHANNELS; i++)
        r->ch[i] = ma->ch[i] == mb->ch[i] ? ma->ch[i] : op3(ev, TOP_MIX, ma->ch[i], mb->ch[i], t);
    return r;
}

/* Converts v (of type from) to type to: int->float is free (ints are
 * floats), a scalar broadcasts to a vector. */
static Value convert(Value v, Type to)
{
    if (v.type == to || to == T_ERROR || v.type == T_ERROR)
        return v;
    int wf = type_width(v.type), wt = type_width(to);
    if (wf == 1 && wt >= 1) {
        Value r = v;
        r.type = to;
        for (int i = 1; i < TYPE_MAX_WIDTH; i++)
            r.c[i] = i < wt ? v.c[0] : -1;
        if (wt > 1)
            r.mat = NULL;
        return r;
    }
    v.type = to;
    return v;
}

/* select(cond, a, b) over whole values (numbers and materials). */
static Value select_value(Eval *ev, TNode cond, Value a, Value b)
{
    float c;
    if (is_const(ev, cond, &c))
        return c != 0 ? a : b;
    if (a.type == T_SHAPE || a.type == T_RECORD || a.type == T_SHADOW) {
        /* sema forbids shapes chosen by the point or by time; a choice by
         * time through a path it does not follow is refused, not guessed */
        if (ev->s->time_symbolic && a.shape != b.shape)
            eval_error(ev, ev->user_loc, "which shape this is cannot depend on 'time' (GLSL "
                       "knows the time only when the shader runs)");
        return a;
    }
    Value r = a;
    int w = type_width(a.type);
    for (int i = 0; i < w; i++)
        r.c[i] = a.c[i] == b.c[i] ? a.c[i] : op3(ev, TOP_SELECT, cond, a.c[i], b.c[i]);
    r.mat = w == 1 ? mat_select(ev, cond, &a, &b) : NULL;
    return r;
}

/* ---- shapes ---------------------------------------------------------------- */

static Shape *new_shape(Eval *ev, ShapeKind kind, SrcLoc loc)
{
    Shape *sh = arena_alloc(ev->arena, sizeof *sh);
    sh->kind = kind;
    sh->id = ev->s->nshapes;
    sh->loc = in_user_code(loc) || !ev->user_loc.file ? loc : ev->user_loc;
    int cap = ev->s->nshapes;   /* grow by powers of two */
    if ((cap & (cap - 1)) == 0) {
        Shape **n = arena_alloc(ev->arena, sizeof(Shape *) * (size_t)(cap ? cap * 2 : 8));
        if (cap)
            memcpy(n, ev->s->shapes, sizeof(Shape *) * (size_t)cap);
        ev->s->shapes = n;
    }
    ev->s->shapes[ev->s->nshapes++] = sh;
    return sh;
}

/* What every finished shape node satisfies (docs/internals.md, Shapes and
 * bounds): its kids are there, L >= 1 and finite, exact and bound fields
 * are 1-Lipschitz and a lipschitz field is not. */
static void check_shape(const Shape *sh)
{
    assert(sh && sh->nkids >= 0 && (sh->nkids == 0 || sh->kids));
    for (int i = 0; i < sh->nkids; i++)
        assert(sh->kids[i] && sh->kids[i]->id < sh->id);
    assert(sh->kind != SHAPE_FIELD || (sh->lit && sh->lit->kind == E_SDF));
    assert(sh->kind == SHAPE_FIELD || sh->nkids == 1);
    assert(sh->lipschitz >= 1 && isfinite(sh->lipschitz));
    assert(sh->field != FIELD_LIPSCHITZ || sh->lipschitz > 1);
    assert((sh->field != FIELD_EXACT && sh->field != FIELD_BOUND) || sh->lipschitz == 1);
    (void)sh;
}

/* A shape's depth is one more than its deepest kid's: how deep applying
 * it will recurse.  Checked where the shape is made, so that a loop
 * building a union of a million shapes stops at the shape past the limit,
 * not after building them all. */
static void set_depth(Eval *ev, Shape *sh)
{
    int d = 0;
    for (int i = 0; i < sh->nkids; i++)
        if (sh->kids[i]->depth > d)
            d = sh->kids[i]->depth;
    sh->depth = d + 1;
    if (sh->depth > LIMIT(depth))
        eval_error(ev, sh->loc, "shapes nested deeper than %.0f" LIMIT_HINT("depth"), LIMIT(depth));
}

static float kids_lipschitz(const Shape *sh)
{
    float L = 1;
    for (int i = 0; i < sh->nkids; i++)
        if (sh->kids[i]->lipschitz > L)
            L = sh->kids[i]->lipschitz;
    return L;
}

static Value apply_shape(Eval *ev, const Shape *sh, const TNode q[3], SrcLoc at);
static void exec_stmt(Eval *ev, const Stmt *st);
static Value eval_expr(Eval *ev, const Expr *e);

/* Free names of an sdf literal's body: every name it uses that is not
 * declared inside it (its own point, lets, vars, loop counters). */
typedef struct NameSet { const Symbol **items; int n, cap; } NameSet;

static bool nameset_has(const NameSet *s, const Symbol *sym)
{
    for (int i = 0; i < s->n; i++)
        if (s->items[i] == sym)
            return true;
    return false;
}

static void nameset_add(Arena *a, NameSet *s, const Symbol *sym)
{
    if (sym && !nameset_has(s, sym))
        ARRAY_PUSH(a, s->items, s->n, s->cap, sym);
}

static void free_names_stmt(Arena *a, const Stmt *st, NameSet *decl, NameSet *used);

static void free_names_expr(Arena *a, const Expr *e, NameSet *decl, NameSet *used)
{
    if (!e)
        return;
    switch (e->kind) {
    case E_NAME:
        if (e->u.name.sym && e->u.name.sym->kind != SYM_FN && e->u.name.sym->kind != SYM_BUILTIN &&
            e->u.name.sym->kind != SYM_POINT)
            nameset_add(a, used, e->u.name.sym);
        break;
    case E_VECTOR:
        for (int i = 0; i < e->u.vec.n; i++)
            free_names_expr(a, e->u.vec.items[i], decl, used);
        break;
    case E_UNARY: free_names_expr(a, e->u.unary.a, decl, used); break;
    case E_BINARY:
        free_names_expr(a, e->u.binary.a, decl, used);
        free_names_expr(a, e->u.binary.b, decl, used);
        break;
    case E_TERNARY:
        free_names_expr(a, e->u.ternary.cond, decl, used);
        free_names_expr(a, e->u.ternary.a, decl, used);
        free_names_expr(a, e->u.ternary.b, decl, used);
        break;
    case E_CALL:
        if (e->u.call.callee->kind != E_NAME || !e->u.call.fn)
            free_names_expr(a, e->u.call.callee, decl, used);
        for (int i = 0; i < e->u.call.nargs; i++)
            free_names_expr(a, e->u.call.args[i], decl, used);
        break;
    case E_MEMBER: free_names_expr(a, e->u.member.obj, decl, used); break;
    case E_INDEX:
        free_names_expr(a, e->u.index.obj, decl, used);
        free_names_expr(a, e->u.index.index, decl, used);
        break;
    case E_SDF: free_names_stmt(a, e->u.sdf.body, decl, used); break;
    case E_RECORD:
        for (int i = 0; i < e->u.record.n; i++)
            free_names_expr(a, e->u.record.fields[i].value, decl, used);
        break;
    default: break;
    }
}

static void free_names_stmt(Arena *a, const Stmt *st, NameSet *decl, NameSet *used)
{
    if (!st)
        return;
    switch (st->kind) {
    case S_BLOCK:
        for (int i = 0; i < st->u.block.n; i++)
            free_names_stmt(a, st->u.block.items[i], decl, used);
        break;
    case S_LET:
    case S_VAR:
        free_names_expr(a, st->u.let.init, decl, used);
        nameset_add(a, decl, st->u.let.sym);
        break;
    case S_ASSIGN:
        free_names_expr(a, st->u.assign.target, decl, used);
        free_names_expr(a, st->u.assign.value, decl, used);
        break;
    case S_IF:
        free_names_expr(a, st->u.if_.cond, decl, used);
        free_names_stmt(a, st->u.if_.then, decl, used);
        free_names_stmt(a, st->u.if_.els, decl, used);
        break;
    case S_FOR:
        nameset_add(a, decl, st->u.for_.sym);
        free_names_expr(a, st->u.for_.lo, decl, used);
        free_names_expr(a, st->u.for_.hi, decl, used);
        free_names_stmt(a, st->u.for_.body, decl, used);
        break;
    case S_RETURN: free_names_expr(a, st->u.ret, decl, used); break;
    case S_EXPR: free_names_expr(a, st->u.expr, decl, used); break;
    default: break;
    }
}

static Value make_literal(Eval *ev, const Expr *e)
{
    NameSet decl = {0}, used = {0};
    free_names_stmt(ev->arena, e->u.sdf.body, &decl, &used);
    Shape *sh = new_shape(ev, SHAPE_FIELD, e->loc);
    sh->lit = e;
    sh->fn = ev->frame->fn;
    sh->name = sh->fn ? sh->fn->name : "sdf";
    sh->captures = arena_alloc(ev->arena, sizeof(Capture) * (size_t)(used.n + 1));
    sh->kids = arena_alloc(ev->arena, sizeof(Shape *) * (size_t)(used.n + 1));
    for (int i = 0; i < used.n; i++) {
        if (nameset_has(&decl, used.items[i]))
            continue;
        Value *v = lookup(ev, used.items[i]);
        if (!v)
            continue;   /* a function name used as a value: sema reported it */
        Value *copy = arena_alloc(ev->arena, sizeof *copy);
        *copy = *v;
        sh->captures[sh->ncaptures++] = (Capture){used.items[i], copy};
        if (v->type == T_SHAPE && v->shape) {
            bool seen = false;
            for (int j = 0; j < sh->nkids; j++)
                seen |= sh->kids[j] == v->shape;
            if (!seen)
                sh->kids[sh->nkids++] = v->shape;
        }
    }
    sh->field = FIELD_UNKNOWN;
    sh->lipschitz = kids_lipschitz(sh);
    check_shape(sh);
    set_depth(ev, sh);
    Value v = {0};
    v.type = T_SHAPE;
    v.shape = sh;
    return v;
}

/* Runs a function's or a literal's body in frame f and gives what it
 * returned (T_VOID if nothing).  The body's masks start fresh: a return
 * inside it ends the body, not the caller; the caller's state comes back. */
static Value run_body(Eval *ev, Frame *f, const Stmt *body)
{
    Frame *saved_frame = ev->frame;
    TNode saved_live = ev->live, saved_ret = ev->returned, saved_brk = ev->broken,
          saved_cont = ev->continued;
    Value saved_result = ev->result;
    bool saved_has = ev->has_result;
    ev->frame = f;
    ev->live = ev->one;
    ev->returned = ev->broken = ev->continued = ev->zero;
    ev->has_result = false;
    exec_stmt(ev, body);
    Value r = ev->has_result ? ev->result : (Value){.type = T_VOID};
    ev->frame = saved_frame;
    ev->live = saved_live;
    ev->returned = saved_ret;
    ev->broken = saved_brk;
    ev->continued = saved_cont;
    ev->result = saved_result;
    ev->has_result = saved_has;
    return r;
}

/* The value of a shape applied at q: runs the literal's body with the
 * point bound to q, in a fresh frame. */
static Value apply_shape(Eval *ev, const Shape *sh, const TNode q[3], SrcLoc at)
{
    if (ev->failed)
        return vscalar(T_FLOAT, ev->zero);
    assert(sh && (sh->kind == SHAPE_FIELD || (sh->nkids == 1 && sh->kids[0])));
    if (sh->kind == SHAPE_ALIAS)
        return apply_shape(ev, sh->kids[0], q, at);
    if (sh->kind == SHAPE_MATERIAL) {
        Value v = apply_shape(ev, sh->kids[0], q, at);
        MatVal *base = mat_or_default(ev, &v);
        MatVal *m = arena_alloc(ev->arena, sizeof *m);
        for (int i = 0; i < MAT_CHANNELS; i++)
            m->ch[i] = sh->mat_set & (1u << i) ? k(ev, sh->mat.v[i]) : base->ch[i];
        v.mat = m;
        return v;
    }
    if (++ev->depth > LIMIT(depth)) {
        eval_error(ev, in_user_code(at) ? at : sh->loc,
                   "shapes nested deeper than %.0f" LIMIT_HINT("depth"), LIMIT(depth));
        ev->depth--;
        return vscalar(T_FLOAT, ev->zero);
    }
    assert(sh->lit && sh->lit->kind == E_SDF);
    Frame f = {0};
    f.shape = sh;
    f.fn = sh->fn;
    memcpy(f.point, q, sizeof f.point);
    size_t mark = stack_mark(ev->frames);
    SrcLoc saved_user = ev->user_loc;
    if (in_user_code(sh->loc))
        ev->user_loc = sh->loc;     /* errors in a stdlib body: at the user's shape */
    Value r = run_body(ev, &f, sh->lit->u.sdf.body);
    ev->user_loc = saved_user;
    stack_release(ev->frames, mark);
    if (r.type == T_VOID)
        r = vscalar(T_FLOAT, ev->zero);
    ev->depth--;
    return r;
}

/* ---- functions ------------------------------------------------------------- */

static Value call_fn(Eval *ev, const FnDecl *fn, Value *args, SrcLoc at)
{
    if (ev->failed)
        return vscalar(T_FLOAT, ev->zero);   /* unwinding: a budget ran out */
    ev->work++;
    if (++ev->depth > LIMIT(depth)) {
        eval_error(ev, at, "calls nested deeper than %.0f" LIMIT_HINT("depth"), LIMIT(depth));
        ev->depth--;
        return vscalar(T_FLOAT, ev->zero);
    }
    Frame f = {0};
    f.fn = fn;
    size_t mark = stack_mark(ev->frames);
    for (int i = 0; i < fn->nparams; i++)
        bind(ev, &f, fn->params[i].sym, convert(args[i], fn->params[i].type));
    Value r = run_body(ev, &f, fn->body);
    stack_release(ev->frames, mark);
    ev->depth--;
    return r;
}

/* ---- builtins -------------------------------------------------------------- */

static Value map1(Eval *ev, TapeOp op, Value a)
{
    Value r = a;
    int w = type_width(a.type);
    for (int i = 0; i < w; i++)
        r.c[i] = op1(ev, op, a.c[i]);
    r.mat = NULL;
    return r;
}

/* Componentwise binary op; a scalar operand broadcasts. */
static Value map2(Eval *ev, TapeOp op, Value a, Value b)
{
    int wa = type_width(a.type), wb = type_width(b.type);
    Value r = wa >= wb ? a : b;
    int w = wa > wb ? wa : wb;
    for (int i = 0; i < w; i++)
        r.c[i] = op2(ev, op, a.c[wa == 1 ? 0 : i], b.c[wb == 1 ? 0 : i]);
    r.mat = NULL;
    return r;
}

static Value map3(Eval *ev, TapeOp op, Value a, Value b, Value c)
{
    int wa = type_width(a.type), wb = type_width(b.type), wc = type_width(c.type);
    int w = wa;
    if (wb > w) w = wb;
    if (wc > w) w = wc;
    Value r = vscalar(type_vec(w), ev->zero);
    for (int i = 0; i < w; i++)
        r.c[i] = op3(ev, op, a.c[wa == 1 ? 0 : i], b.c[wb == 1 ? 0 : i], c.c[wc == 1 ? 0 : i]);
    return r;
}

static TNode dot_nodes(Eval *ev, Value a, Value b)
{
    int w = type_width(a.type);
    TNode acc = op2(ev, TOP_MUL, a.c[0], b.c[0]);
    for (int i = 1; i < w; i++)
        acc = op2(ev, TOP_ADD, acc, op2(ev, TOP_MUL, a.c[i], b.c[i]));
    return acc;
}

static TNode length_node(Eval *ev, Value a)
{
    if (type_width(a.type) == 1)
        return op1(ev, TOP_ABS, a.c[0]);
    return op1(ev, TOP_SQRT, dot_nodes(ev, a, a));
}

/* A node that depends on 'time' and not on the point, in the GLSL
 * writer's scene (time_symbolic): its value at the scene's time (what the
 * CPU's scene has for it) and, in *all, an enclosure over every time.
 * false when it depends on the point. */
static bool time_node(Eval *ev, TNode n, float *value, Interval *all)
{
    if (!ev->s->time_symbolic)
        return false;
    Arena *tmp = arena_new();
    Tape *t = tape_compile(ev->tb, &n, 1, tmp);
    bool free_of_point = t != NULL;
    for (int i = 0; t && i < t->ncode; i++)
        if (t->code[i].op == TOP_X || t->code[i].op == TOP_Y || t->code[i].op == TOP_Z)
            free_of_point = false;
    if (free_of_point) {
        TapeScratch *sc = tape_scratch_new(t);
        *value = tape_eval1(t, sc, 0, 0, 0);
        tape_scratch_free(sc);
        Interval box = {0, 0};
        tape_eval_interval(t, box, box, box, all);
    }
    arena_free(tmp);
    return free_of_point;
}

/* A number needed at compile time.  In the GLSL writer's scene one that
 * depends on 'time' is taken at the scene's time when at_time (what the
 * whole shader folds: a light's softness), else refused. */
static bool const_float_at(Eval *ev, Value v, const Expr *e, const char *what, bool at_time,
                           float *out)
{
    if (is_const(ev, v.c[0], out))
        return true;
    Interval all;
    if (time_node(ev, v.c[0], out, &all)) {
        if (at_time)
            return true;
        eval_error(ev, e->loc, "%s cannot depend on 'time' (GLSL needs it at compile time)", what);
        return false;
    }
    eval_error(ev, e->loc, "%s must be a constant", what);
    return false;
}

static bool const_float(Eval *ev, Value v, const Expr *e, const char *what, float *out)
{
    return const_float_at(ev, v, e, what, true, out);
}

static Value shape_value(Shape *sh)
{
    Value v = {0};
    v.type = T_SHAPE;
    v.shape = sh;
    return v;
}

/* exact(s), bound(s), preserve(s), lipschitz(s, L): on a fresh literal
 * the node itself is annotated, otherwise an alias node carries the bound. */
static Value annotate(Eval *ev, const Expr *call, Builtin b, Value s, float L)
{
    Shape *sh = s.shape;
    if (!sh)
        return s;
    const Expr *arg = call->u.call.args[0];
    if (arg->kind != E_SDF) {
        Shape *alias = new_shape(ev, SHAPE_ALIAS, call->loc);
        alias->name = sh->name;
        alias->fn = sh->fn;
        alias->kids = arena_alloc(ev->arena, sizeof(Shape *));
        alias->kids[0] = sh;
        alias->nkids = 1;
        alias->field = sh->field;
        alias->lipschitz = sh->lipschitz;
        sh = alias;
    }
    switch (b) {
    case B_EXACT:
        sh->field = FIELD_EXACT;
        sh->lipschitz = 1;
        break;
    case B_BOUND:
        sh->lipschitz = kids_lipschitz(sh->kind == SHAPE_ALIAS ? sh->kids[0] : sh);
        sh->field = sh->lipschitz <= 1 ? FIELD_BOUND : FIELD_LIPSCHITZ;
        break;
    case B_PRESERVE: {
        const Shape *src = sh->kind == SHAPE_ALIAS ? sh->kids[0] : sh;
        FieldKind worst = FIELD_EXACT;
        for (int i = 0; i < src->nkids; i++)
            if (src->kids[i]->field > worst)
                worst = src->kids[i]->field;
        sh->field = src->nkids ? worst : FIELD_BOUND;
        sh->lipschitz = kids_lipschitz(src);
        if (sh->field == FIELD_EXACT && sh->lipschitz > 1)
            sh->field = FIELD_LIPSCHITZ;
        break;
    }
    case B_LIPSCHITZ:
        sh->lipschitz = L < 1 ? 1 : L;
        sh->field = L <= 1 ? FIELD_BOUND : FIELD_LIPSCHITZ;
        break;
    default:
        break;
    }
    check_shape(sh);
    set_depth(ev, sh);
    return shape_value(sh);
}

static const Tape *shape_tape(Eval *ev, Shape *sh, SrcLoc at);

/* Bounds of {d <= 0} in a box: the hull of the leaves of an octree of the
 * box, `depth` halvings along every axis (each cut at 0.5f * (lo + hi) of
 * its parent cell), whose interval of d reaches 0 or below.  Every point
 * of the set lies in such a leaf, so the hull is conservative.
 *
 * The search works on boxes of whole leaves (index ranges [a, b) per
 * axis), evaluated at the leaves' own cuts (grid_cut), so that a box's
 * interval encloses those of its leaves; a box above 0 then rules out
 * every leaf in it, and a box <= 0 throughout counts every one:
 *   1. the box shrinks face by face: a binary search for the widest slab
 *      at each face whose interval is above 0 (for a sphere or a box one
 *      interval settles it, however wide the slab), three rounds at most;
 *   2. a box of at most LEAVES_LISTED leaves left: each leaf is evaluated;
 *   3. otherwise, for each face, its outermost layers one at a time, while
 *      a search of the layer (halving its longest side) shows that it has
 *      no such leaf, FACE_LAYERS layers at most and LAYER_BUDGET cells a
 *      layer; where that does not settle the face, a branch-and-bound over
 *      an octree of what is left, children nearest the face first, pruning
 *      every cell that cannot push the face further or is above 0, and
 *      FACE_BUDGET cells (out of them, the cell it stands on counts).
 * The hull is the one a search of the whole octree finds when it ends
 * within its budget (the leaves are the same floats, and a cell not ruled
 * out holds every leaf that counts in it), at a fraction of its cost: some 50 intervals for a sphere in ±1e3 at depth
 * 12, where six descents from the top took 720; and a twist, whose
 * intervals over the octree's large cubes span every angle, is bounded by
 * slabs thin in the twist's axis, where the cubes ran out of budget. */
enum { LEAVES_LISTED = 64, FACE_LAYERS = 4, LAYER_BUDGET = 256, FACE_BUDGET = 20000 };

typedef struct LeafGrid {
    const Tape *t;
    Interval *out;                       /* noutputs scratch */
    float lo[3], hi[3];                  /* the box */
    int n;                               /* leaves per axis: 1 << depth */
    float *cut[3];                       /* the cuts base..top of each axis, once known */
    int base[3];
} LeafGrid;

/* Cut i (0..n) of an axis: the float the octree's halvings give it. */
static float grid_cut(const LeafGrid *g, int axis, int i)
{
    if (g->cut[axis])
        return g->cut[axis][i - g->base[axis]];
    int a = 0, b = g->n;
    float l = g->lo[axis], h = g->hi[axis];
    for (;;) {
        if (i == a)
            return l;
        if (i == b)
            return h;
        int mid = (a + b) / 2;
        float m = 0.5f * (l + h);
        if (i == mid)
            return m;
        if (i < mid)
            b = mid, h = m;
        else
            a = mid, l = m;
    }
}

/* The cuts lo..hi of the node [ia, ib] (floats l, h) that lie in [a, b],
 * into tab[cut - a]: the halvings, visiting the nodes that reach [a, b]. */
static void grid_fill(float *tab, int a, int b, int ia, int ib, float l, float h)
{
    if (ib < a || ia > b)
        return;
    if (ia >= a)
        tab[ia - a] = l;
    if (ib <= b)
        tab[ib - a] = h;
    if (ib - ia < 2)
        return;
    int m = (ia + ib) / 2;
    float fm = 0.5f * (l + h);
    grid_fill(tab, a, b, ia, m, l, fm);
    grid_fill(tab, a, b, m, ib, fm, h);
}

/* The interval of d on the leaves [a, b). */
static Interval grid_eval(const LeafGrid *g, const int a[3], const int b[3])
{
    Interval c[3];
    for (int i = 0; i < 3; i++)
        c[i] = (Interval){grid_cut(g, i, a[i]), grid_cut(g, i, b[i])};
    tape_eval_interval(g->t, c[0], c[1], c[2], g->out);
    return g->out[0];
}

/* How many leaves of [a, b) the face (upper or lower) along axis moves in:
 * the thickest slab at the face whose interval is above 0 (thinner ones
 * are then too, since a slab's interval encloses those of its parts), less
 * than b - a.  A bisection; after a slab proven empty its interval's lower
 * bound, taken as a distance (a 1-Lipschitz field's set is at least that
 * far), guesses the next probe, which moves a sphere's face to its leaf in
 * three or four probes where bisection takes twelve.  A guess is probed as
 * any other, so a field that is not 1-Lipschitz only costs probes; one
 * that fails is followed by a bisection. */
static int face_settle(const LeafGrid *g, const int a[3], const int b[3], int axis, bool upper)
{
    int known = 0, above = b[axis] - a[axis];   /* slab `known` is empty, `above` is not */
    float dist = 0;                      /* the interval's lower bound on slab `known` */
    bool guess = false;
    float span = g->hi[axis] - g->lo[axis];
    while (above - known > 1) {
        int k = known + (above - known) / 2;
        if (guess) {                     /* the leaf the distance reaches, rounded outward */
            float face = grid_cut(g, axis, upper ? b[axis] - known : a[axis] + known);
            float t = upper ? face - dist : face + dist;
            float at = (t - g->lo[axis]) / span * (float)g->n;
            double i = upper ? ceil(at) : floor(at);
            double kk = upper ? b[axis] - i : i - a[axis];
            k = kk > known && kk < above ? (int)kk : kk >= above ? above - 1 : known + 1;
        }
        int sa[3] = {a[0], a[1], a[2]}, sb[3] = {b[0], b[1], b[2]};
        if (upper)
            sa[axis] = b[axis] - k;
        else
            sb[axis] = a[axis] + k;
        Interval d = grid_eval(g, sa, sb);
        if (d.lo > 0) {
            known = k;
            dist = d.lo;
            guess = true;
        } else {
            above = k;
            guess = false;
        }
    }
    return known;
}

/* Step 1: [a, b) shrunk to the leaves outside every slab proven empty;
 * false when the whole box is. */
static bool grid_shrink(const LeafGrid *g, int a[3], int b[3])
{
    if (grid_eval(g, a, b).lo > 0)
        return false;
    for (int round = 0; round < 3; round++) {
        bool changed = false;
        for (int axis = 0; axis < 3; axis++) {
            int k = face_settle(g, a, b, axis, true);
            b[axis] -= k;
            int j = face_settle(g, a, b, axis, false);
            a[axis] += j;
            changed |= k > 0 || j > 0;
        }
        if (!changed)
            break;
    }
    return true;
}

typedef enum LeafFind { LEAF_NONE, LEAF_FOUND, LEAF_UNKNOWN } LeafFind;

/* Does some leaf of [a, b) count?  Halving the longest side, within
 * *budget cells. */
static LeafFind leaf_in(const LeafGrid *g, const int a[3], const int b[3], long *budget)
{
    if (--*budget < 0)
        return LEAF_UNKNOWN;
    Interval d = grid_eval(g, a, b);
    if (d.lo > 0)
        return LEAF_NONE;
    int axis = 0;
    for (int i = 1; i < 3; i++)
        if (b[i] - a[i] > b[axis] - a[axis])
            axis = i;
    if (b[axis] - a[axis] == 1 || d.hi <= 0)
        return LEAF_FOUND;
    int mid = a[axis] + (b[axis] - a[axis]) / 2;
    int ca[3] = {a[0], a[1], a[2]}, cb[3] = {b[0], b[1], b[2]};
    cb[axis] = mid;
    LeafFind first = leaf_in(g, ca, cb, budget);
    if (first == LEAF_FOUND)
        return first;
    ca[axis] = mid;
    cb[axis] = b[axis];
    LeafFind second = leaf_in(g, ca, cb, budget);
    return second == LEAF_NONE ? first : second;
}

typedef struct FaceSearch {
    const LeafGrid *g;
    int axis;
    bool upper;
    bool found;
    int best;                            /* the face's cut so far */
    long budget;
} FaceSearch;

/* The branch-and-bound of step 3 on the cell [a, b). */
static void face_cell(FaceSearch *f, const int a[3], const int b[3])
{
    int ax = f->axis;
    if (f->found && (f->upper ? b[ax] <= f->best : a[ax] >= f->best))
        return;                          /* cannot push the face further */
    if (--f->budget < 0) {               /* out of time: take the cell as it is */
        int c = f->upper ? b[ax] : a[ax];
        f->best = !f->found ? c : f->upper ? (c > f->best ? c : f->best) : (c < f->best ? c : f->best);
        f->found = true;
        return;
    }
    Interval d = grid_eval(f->g, a, b);
    if (d.lo > 0)
        return;
    bool leaf = b[0] - a[0] == 1 && b[1] - a[1] == 1 && b[2] - a[2] == 1;
    if (leaf || d.hi <= 0) {
        f->best = f->upper ? b[ax] : a[ax];
        f->found = true;
        return;
    }
    /* the halves of each axis (one, for an axis a leaf thick), the face
     * axis's nearest the face first */
    int ha[3][2], hb[3][2], nh[3];
    for (int i = 0; i < 3; i++) {
        int m = a[i] + (b[i] - a[i]) / 2;
        nh[i] = b[i] - a[i] > 1 ? 2 : 1;
        bool flip = i == ax && f->upper && nh[i] == 2;
        ha[i][flip] = a[i], hb[i][flip] = m;
        ha[i][!flip] = m, hb[i][!flip] = b[i];
        if (nh[i] == 1)
            ha[i][0] = a[i], hb[i][0] = b[i];
    }
    int o1 = ax == 0 ? 1 : 0, o2 = ax == 2 ? 1 : 2;
    for (int p = 0; p < nh[ax]; p++)
        for (int q = 0; q < nh[o1]; q++)
            for (int r = 0; r < nh[o2]; r++) {
                int ca[3], cb[3];
                ca[ax] = ha[ax][p], cb[ax] = hb[ax][p];
                ca[o1] = ha[o1][q], cb[o1] = hb[o1][q];
                ca[o2] = ha[o2][r], cb[o2] = hb[o2][r];
                face_cell(f, ca, cb);
            }
}

/* Step 3 for one face of [a, b): its cut, false when no leaf counts. */
static bool face_search(const LeafGrid *g, const int a[3], const int b[3], int axis, bool upper,
                        int *best)
{
    int ra[3] = {a[0], a[1], a[2]}, rb[3] = {b[0], b[1], b[2]};
    for (int k = 0; k < FACE_LAYERS && ra[axis] < rb[axis]; k++) {
        int la[3] = {ra[0], ra[1], ra[2]}, lb[3] = {rb[0], rb[1], rb[2]};
        if (upper)
            la[axis] = rb[axis] - 1;
        else
            lb[axis] = ra[axis] + 1;
        long budget = LAYER_BUDGET;
        LeafFind r = leaf_in(g, la, lb, &budget);
        if (r == LEAF_FOUND) {
            *best = upper ? lb[axis] : la[axis];
            return true;
        }
        if (r == LEAF_UNKNOWN)
            break;
        if (upper)                       /* none in the layer: the face is further in */
            rb[axis]--;
        else
            ra[axis]++;
    }
    if (ra[axis] >= rb[axis])
        return false;
    FaceSearch f = {g, axis, upper, false, 0, FACE_BUDGET};
    face_cell(&f, ra, rb);
    *best = f.best;
    return f.found;
}

static bool field_bounds_in(const Tape *t, const float lo[3], const float hi[3], int depth,
                            float out_lo[3], float out_hi[3])
{
    assert(t && depth >= 0 && depth < 30);
    Interval out[1 + MAT_CHANNELS];
    LeafGrid g = {.t = t, .n = 1 << depth};
    g.out = t->noutputs <= 1 + MAT_CHANNELS ? out : mem_alloc(sizeof(Interval) * (size_t)t->noutputs);
    memcpy(g.lo, lo, sizeof g.lo);
    memcpy(g.hi, hi, sizeof g.hi);
    int a[3] = {0, 0, 0}, b[3] = {g.n, g.n, g.n};
    bool any = grid_shrink(&g, a, b);
    for (int i = 0; i < 3 && any; i++) {    /* the cuts of the box left, once */
        float *tab = mem_alloc(sizeof(float) * (size_t)(b[i] - a[i] + 1));
        grid_fill(tab, a[i], b[i], 0, g.n, lo[i], hi[i]);
        g.cut[i] = tab;
        g.base[i] = a[i];
    }
    long leaves = (long)(b[0] - a[0]) * (b[1] - a[1]) * (b[2] - a[2]);
    int best_lo[3], best_hi[3];
    if (any && leaves <= LEAVES_LISTED) {
        any = false;                     /* step 2 */
        int c[3], e[3];
        for (c[0] = a[0]; c[0] < b[0]; c[0]++)
            for (c[1] = a[1]; c[1] < b[1]; c[1]++)
                for (c[2] = a[2]; c[2] < b[2]; c[2]++) {
                    for (int i = 0; i < 3; i++)
                        e[i] = c[i] + 1;
                    if (grid_eval(&g, c, e).lo > 0)
                        continue;
                    for (int i = 0; i < 3; i++) {
                        best_lo[i] = any && best_lo[i] < c[i] ? best_lo[i] : c[i];
                        best_hi[i] = any && best_hi[i] > e[i] ? best_hi[i] : e[i];
                    }
                    any = true;
                }
    } else
        for (int axis = 0; axis < 3 && any; axis++)   /* step 3 */
            for (int upper = 0; upper < 2 && any; upper++)
                any = face_search(&g, a, b, axis, upper, upper ? &best_hi[axis] : &best_lo[axis]);
    for (int i = 0; i < 3 && any; i++) {
        out_lo[i] = grid_cut(&g, i, best_lo[i]);
        out_hi[i] = grid_cut(&g, i, best_hi[i]);
    }
    for (int i = 0; i < 3; i++)
        mem_free(g.cut[i]);
    if (g.out != out)
        mem_free(g.out);
    for (int i = 0; i < 3 && any; i++)
        assert(lo[i] <= out_lo[i] && out_lo[i] <= out_hi[i] && out_hi[i] <= hi[i]);
    return any;
}

/* Is {d <= 0} empty on the cell?  Exhaustive subdivision, halving the
 * longest side: true only when every piece is proven > 0; false when a
 * piece may hold an inside point at full depth, or when the budget runs
 * out (then nothing is known). */
typedef struct EmptySearch {
    const Tape *t;
    Interval *out;
    long budget;
} EmptySearch;

static bool cell_empty(EmptySearch *w, const float lo[3], const float hi[3], int depth)
{
    if (--w->budget < 0)
        return false;
    Interval x = {lo[0], hi[0]}, y = {lo[1], hi[1]}, z = {lo[2], hi[2]};
    tape_eval_interval(w->t, x, y, z, w->out);
    if (w->out[0].lo > 0)
        return true;
    if (depth <= 0 || w->out[0].hi <= 0)
        return false;                    /* inside points, or maybe */
    int axis = 0;
    for (int i = 1; i < 3; i++)
        if (hi[i] - lo[i] > hi[axis] - lo[axis])
            axis = i;
    float mid = 0.5f * (lo[axis] + hi[axis]);
    if (!(lo[axis] < mid && mid < hi[axis]))
        return false;                    /* below float resolution */
    float chi[3] = {hi[0], hi[1], hi[2]}, clo[3] = {lo[0], lo[1], lo[2]};
    chi[axis] = mid;
    clo[axis] = mid;
    return cell_empty(w, lo, chi, depth - 1) && cell_empty(w, clo, hi, depth - 1);
}

/* The search boxes, centred on the origin: ±1e3 first, where scenes live,
 * then ten times wider while the one before holds nothing (or a set that
 * crosses its faces), to ±1e7; a set found with more beyond it (or not
 * shown to be alone) goes straight to ±1e7.  Floats near 1e7 are 1 apart, so a
 * shape of unit size farther out is no longer resolved by the float tape
 * (nor found by a float march); the search stops there. */
static const float bounds_radii[] = {1e3f, 1e4f, 1e5f, 1e6f, 1e7f};
enum { NRADII = sizeof bounds_radii / sizeof bounds_radii[0] };
#define BOUNDS_FAR 1e7f

typedef enum BoxFit {
    BOX_EMPTY,          /* nothing in ±BOUNDS_FAR */
    BOX_INSIDE,         /* out_lo/hi enclose all of {d <= 0} in ±BOUNDS_FAR */
    BOX_REACHES         /* out_lo/hi reach the search box: not bounded (a plane) */
} BoxFit;

/* True when {d <= 0} has no point in ±BOUNDS_FAR outside the box found in
 * ±R: the box is padded (within ±R, where the search was conservative, so
 * the padding holds no inside point) and the rest of ±BOUNDS_FAR, six
 * slabs, is shown empty.  A scene built of bounded shapes shows it in a few
 * evaluations (a slab's interval is already above 0), the stdlib's
 * primitives in at most about 1,500; an unproven case costs the search of
 * ±BOUNDS_FAR, never a clipped shape. */
static bool nothing_beyond(const Tape *t, float R, const float blo[3], const float bhi[3])
{
    EmptySearch w = {.t = t, .budget = 10000};
    Interval out[1 + MAT_CHANNELS];
    w.out = t->noutputs <= 1 + MAT_CHANNELS ? out : mem_alloc(sizeof(Interval) * (size_t)t->noutputs);
    float ext = 1, ilo[3], ihi[3];
    for (int i = 0; i < 3; i++)
        ext = fmaxf(ext, bhi[i] - blo[i]);
    float pad = ext;
    for (int i = 0; i < 3; i++) {
        ilo[i] = fmaxf(blo[i] - fminf(ext, blo[i] + R), -R);
        ihi[i] = fminf(bhi[i] + fminf(ext, R - bhi[i]), R);
        pad = fminf(pad, fminf(blo[i] - ilo[i], ihi[i] - bhi[i]));
    }
    /* deep enough for cells of a quarter of the padding along each axis */
    int depth = 0;
    for (float c = 2 * BOUNDS_FAR; c > pad * 0.25f && depth < 150; c *= 0.5f)
        depth += 3;
    /* point p outside the padded box: the first axis a where it is outside
     * puts it in slab (a, side), whose earlier axes span the box only */
    bool empty = pad > 0;
    for (int axis = 0; axis < 3 && empty; axis++)
        for (int side = 0; side < 2 && empty; side++) {
            float lo[3], hi[3];
            for (int i = 0; i < 3; i++) {
                lo[i] = i < axis ? ilo[i] : -BOUNDS_FAR;
                hi[i] = i < axis ? ihi[i] : BOUNDS_FAR;
            }
            if (side == 0)
                hi[axis] = ilo[axis];
            else
                lo[axis] = ihi[axis];
            if (lo[axis] < hi[axis])
                empty = cell_empty(&w, lo, hi, depth);
        }
    if (w.out != out)
        mem_free(w.out);
    return empty;
}

/* The bounds of {d <= 0} (conservative: the whole set within ±BOUNDS_FAR
 * is inside out_lo/hi unless BOX_REACHES).  In ±1e3 it is the search it
 * always was, two passes (depth 10, then the found box padded by a cell at
 * depth 8); a set found in a wider box gets more refining passes, while
 * they shrink the box, since its first cells are large (2e4 at ±1e7).
 * Without refine, a set found in ±1e3 keeps the first pass's box, searched
 * two levels deeper (cells of 0.5: still conservative, a third of the
 * evaluations). */
static BoxFit field_bounds_ex(const Tape *t, bool refine, float out_lo[3], float out_hi[3])
{
    for (int ri = 0; ri < NRADII; ri++) {
        float R = bounds_radii[ri];
        bool last = ri == NRADII - 1;
        float lo[3] = {-R, -R, -R}, hi[3] = {R, R, R};
        bool found = field_bounds_in(t, lo, hi, ri == 0 && !refine ? 12 : 10, out_lo, out_hi);
        float cell[3];
        for (int i = 0; i < 3; i++)
            cell[i] = (hi[i] - lo[i]) / 1024.0f;
        int passes = ri == 0 ? (refine ? 1 : 0) : 8;
        for (int pass = 0; pass < passes && found; pass++) {
            float before[3];
            for (int i = 0; i < 3; i++)
                before[i] = out_hi[i] - out_lo[i];
            /* the box found, padded by a cell of the search before */
            float box_lo[3], box_hi[3];
            for (int i = 0; i < 3; i++) {
                box_lo[i] = fmaxf(out_lo[i] - cell[i], -R);
                box_hi[i] = fminf(out_hi[i] + cell[i], R);
            }
            float prev_lo[3], prev_hi[3];
            memcpy(prev_lo, out_lo, sizeof prev_lo);
            memcpy(prev_hi, out_hi, sizeof prev_hi);
            found = field_bounds_in(t, box_lo, box_hi, 8, out_lo, out_hi);
            /* both boxes hold the set: keep what each proves (a pass that
             * ran out of budget takes whole cells, and can come out looser) */
            for (int i = 0; i < 3 && found; i++) {
                out_lo[i] = fmaxf(out_lo[i], prev_lo[i]);
                out_hi[i] = fminf(out_hi[i], prev_hi[i]);
            }
            bool shrinking = false;
            for (int i = 0; i < 3; i++) {
                cell[i] = (box_hi[i] - box_lo[i]) / 256.0f;
                shrinking |= out_hi[i] - out_lo[i] < 0.5f * before[i];
            }
            if (!shrinking)
                break;                   /* no side halves any more */
        }
        if (!found) {
            if (last)
                return BOX_EMPTY;
            continue;
        }
        bool reaches = false;
        for (int i = 0; i < 3; i++)
            reaches |= out_lo[i] <= -R || out_hi[i] >= R;
        if (reaches) {
            if (ri == 0 || last)
                return BOX_REACHES;      /* a plane, a long row: unbounded, as ever */
            continue;                    /* a far set across this box's face */
        }
        if (last || nothing_beyond(t, R, out_lo, out_hi))
            return BOX_INSIDE;
        ri = NRADII - 2;                 /* more beyond, or not shown: straight to ±1e7 */
    }
    return BOX_EMPTY;                    /* not reached: the last radius returns */
}

static BoxFit field_bounds(const Tape *t, float out_lo[3], float out_hi[3])
{
    return field_bounds_ex(t, true, out_lo, out_hi);
}

static Value shape_bounds(Eval *ev, SrcLoc at, Shape *sh, bool hi)
{
    assert(sh);
    if (!sh->box_known) {           /* bounds_lo(s) and bounds_hi(s) come in pairs */
        const Tape *t = shape_tape(ev, sh, at);
        if (ev->failed)
            return vscalar(T_VEC3, ev->zero);
        if (!t || field_bounds(t, sh->box_lo, sh->box_hi) == BOX_EMPTY)
            for (int i = 0; i < 3; i++)
                sh->box_lo[i] = sh->box_hi[i] = 0;
        sh->box_known = true;
    }
    TNode c[3];
    for (int i = 0; i < 3; i++)
        c[i] = k(ev, hi ? sh->box_hi[i] : sh->box_lo[i]);
    return vnum(T_VEC3, c);
}

static Value eval_material_record(Eval *ev, const Expr *call, Value s, Value rec)
{
    Shape *sh = new_shape(ev, SHAPE_MATERIAL, call->loc);
    sh->name = "material";
    sh->kids = arena_alloc(ev->arena, sizeof(Shape *));
    sh->kids[0] = s.shape;
    sh->nkids = 1;
    sh->field = s.shape ? s.shape->field : FIELD_UNKNOWN;
    sh->lipschitz = s.shape ? s.shape->lipschitz : 1;
    sh->mat = material_default;
    for (int i = 0; rec.record && i < rec.record->n; i++) {
        const Field *f = &rec.record->fields[i];
        const SettingDef *d = setting_find(BLOCK_MATERIAL, f->name);
        if (!d)
            continue;           /* sema reported it */
        float c[TYPE_MAX_WIDTH];
        if (!value_const(ev->s, rec.record->values[i], c)) {
            if (ev->s->time_symbolic)
                eval_error(ev, f->loc, "material field '%s' cannot depend on 'time' (GLSL "
                           "writes materials as constants)", f->name);
            else
                eval_error(ev, f->loc, "material field '%s' must be a constant", f->name);
            return shape_value(sh);
        }
        int w = type_width(rec.record->values[i]->type), width = type_width(d->type);
        int ch = (d->offset - (int)offsetof(Material, v)) / (int)sizeof(float);
        for (int m = 0; m < width; m++) {
            float x = c[w == 1 ? 0 : m];
            if (!setting_accepts(d, x)) {
                char what[96];
                setting_range_text(d, what, sizeof what);
                eval_error(ev, f->loc, "material %s must be %s, found %g", f->name, what, x);
                return shape_value(sh);
            }
            sh->mat.v[ch + m] = x;
            sh->mat_set |= 1u << (ch + m);
        }
    }
    ev->s->has_material = true;
    if ((sh->mat_set & (1u << MAT_REFLECT)) && sh->mat.v[MAT_REFLECT] > 0)
        ev->s->has_reflect = true;
    for (int c = MAT_EMIT_R; c <= MAT_EMIT_B; c++)
        if ((sh->mat_set & (1u << c)) && sh->mat.v[c] > 0)
            ev->s->has_emission = true;
    check_shape(sh);
    set_depth(ev, sh);
    return shape_value(sh);
}

static Value eval_builtin(Eval *ev, const Expr *e, Builtin b, Value *a, int n)
{
    Value r = n > 0 ? a[0] : vscalar(T_FLOAT, ev->zero);
    switch (b) {
    case B_SIN: return map1(ev, TOP_SIN, a[0]);
    case B_COS: return map1(ev, TOP_COS, a[0]);
    case B_TAN: return map1(ev, TOP_TAN, a[0]);
    case B_ASIN: return map1(ev, TOP_ASIN, a[0]);
    case B_ACOS: return map1(ev, TOP_ACOS, a[0]);
    case B_ATAN: return n == 2 ? map2(ev, TOP_ATAN2, a[0], a[1]) : map1(ev, TOP_ATAN, a[0]);
    case B_POW: return map2(ev, TOP_POW, a[0], a[1]);
    case B_EXP: return map1(ev, TOP_EXP, a[0]);
    case B_LOG: return map1(ev, TOP_LOG, a[0]);
    case B_EXP2: return map1(ev, TOP_EXP2, a[0]);
    case B_LOG2: return map1(ev, TOP_LOG2, a[0]);
    case B_SQRT: return map1(ev, TOP_SQRT, a[0]);
    case B_INVERSESQRT: return map1(ev, TOP_INVSQRT, a[0]);
    case B_ABS:
        r = map1(ev, TOP_ABS, a[0]);
        r.mat = material_rule_builtin(b) == MATERIAL_KEEPS ? a[0].mat : NULL;
        return r;
    case B_SIGN: return map1(ev, TOP_SIGN, a[0]);
    case B_FLOOR: return map1(ev, TOP_FLOOR, a[0]);
    case B_CEIL: return map1(ev, TOP_CEIL, a[0]);
    case B_FRACT: return map1(ev, TOP_FRACT, a[0]);
    case B_ROUND: return map1(ev, TOP_ROUND, a[0]);
    case B_MOD: return map2(ev, TOP_MOD, a[0], a[1]);
    case B_MIN:
    case B_MAX: {
        r = map2(ev, b == B_MIN ? TOP_MIN : TOP_MAX, a[0], a[1]);
        if (type_width(r.type) == 1 && (a[0].mat || a[1].mat)) {
            TNode cond = op2(ev, b == B_MIN ? TOP_LT : TOP_GT, a[0].c[0], a[1].c[0]);
            r.mat = mat_select(ev, cond, &a[0], &a[1]);
        }
        return r;
    }
    case B_CLAMP: return map3(ev, TOP_CLAMP, a[0], a[1], a[2]);
    case B_MIX:
        r = map3(ev, TOP_MIX, a[0], a[1], a[2]);
        if (type_width(r.type) == 1)
            r.mat = mat_mix(ev, &a[0], &a[1], a[2].c[0]);
        return r;
    case B_STEP: return map2(ev, TOP_STEP, a[0], a[1]);
    case B_SMOOTHSTEP: {
        Value t = map2(ev, TOP_DIV, map2(ev, TOP_SUB, a[2], a[0]), map2(ev, TOP_SUB, a[1], a[0]));
        Value zero = vscalar(T_FLOAT, ev->zero), one = vscalar(T_FLOAT, ev->one);
        t = map3(ev, TOP_CLAMP, t, zero, one);
        Value three_minus = map2(ev, TOP_SUB, vscalar(T_FLOAT, k(ev, 3)),
                                 map2(ev, TOP_MUL, vscalar(T_FLOAT, k(ev, 2)), t));
        return map2(ev, TOP_MUL, map2(ev, TOP_MUL, t, t), three_minus);
    }
    case B_LENGTH: return vscalar(T_FLOAT, length_node(ev, a[0]));
    case B_DISTANCE: return vscalar(T_FLOAT, length_node(ev, map2(ev, TOP_SUB, a[0], a[1])));
    case B_DOT: return vscalar(T_FLOAT, dot_nodes(ev, a[0], a[1]));
    case B_CROSS: {
        TNode c[3];
        for (int i = 0; i < 3; i++) {
            int j = (i + 1) % 3, l = (i + 2) % 3;
            c[i] = op2(ev, TOP_SUB, op2(ev, TOP_MUL, a[0].c[j], a[1].c[l]),
                       op2(ev, TOP_MUL, a[0].c[l], a[1].c[j]));
        }
        return vnum(T_VEC3, c);
    }
    case B_NORMALIZE: {
        /* normalize(0) is 0 here, never NaN */
        TNode len = length_node(ev, a[0]);
        TNode safe = op2(ev, TOP_MAX, len, k(ev, 1e-30f));
        return map2(ev, TOP_DIV, a[0], vscalar(T_FLOAT, safe));
    }
    case B_REFLECT: {
        TNode d2 = op2(ev, TOP_MUL, k(ev, 2), dot_nodes(ev, a[1], a[0]));
        return map2(ev, TOP_SUB, a[0], map2(ev, TOP_MUL, vscalar(T_FLOAT, d2), a[1]));
    }
    case B_RADIANS: return map2(ev, TOP_MUL, a[0], vscalar(T_FLOAT, k(ev, (float)(M_PI / 180.0))));
    case B_DEGREES: return map2(ev, TOP_MUL, a[0], vscalar(T_FLOAT, k(ev, (float)(180.0 / M_PI))));
    case B_FLOAT:
        r.type = T_FLOAT;
        r.c[0] = a[0].c[0];
        r.mat = material_rule_builtin(b) == MATERIAL_KEEPS ? a[0].mat : NULL;
        return r;
    case B_INT: {
        TNode x = a[0].c[0];
        TNode t = op2(ev, TOP_MUL, op1(ev, TOP_SIGN, x), op1(ev, TOP_FLOOR, op1(ev, TOP_ABS, x)));
        return vscalar(T_INT, t);
    }
    case B_BOOL: return vscalar(T_BOOL, op2(ev, TOP_NE, a[0].c[0], ev->zero));
    case B_VEC2:
    case B_VEC3:
    case B_VEC4: {
        int w = b == B_VEC2 ? 2 : b == B_VEC3 ? 3 : 4;
        TNode c[4];
        int m = 0;
        if (n == 1 && type_width(a[0].type) == 1) {
            for (int i = 0; i < w; i++)
                c[i] = a[0].c[0];
        } else {
            for (int i = 0; i < n && m < w; i++)
                for (int j = 0; j < type_width(a[i].type) && m < w; j++)
                    c[m++] = a[i].c[j];
            for (; m < w; m++)
                c[m] = ev->zero;
        }
        return vnum(type_vec(w), c);
    }
    case B_MAT2:
    case B_MAT3: {
        /* one number: on the diagonal; else the components or columns in order */
        int dim = b == B_MAT2 ? 2 : 3;
        TNode c[TYPE_MAX_WIDTH];
        int m = 0;
        if (n == 1 && type_width(a[0].type) == 1) {
            for (int j = 0; j < dim; j++)
                for (int i = 0; i < dim; i++)
                    c[j * dim + i] = i == j ? a[0].c[0] : ev->zero;
        } else {
            for (int i = 0; i < n && m < dim * dim; i++)
                for (int j = 0; j < type_width(a[i].type) && m < dim * dim; j++)
                    c[m++] = a[i].c[j];
            for (; m < dim * dim; m++)
                c[m] = ev->zero;
        }
        return vnum(b == B_MAT2 ? T_MAT2 : T_MAT3, c);
    }
    case B_TRANSPOSE: {
        int dim = type_mat_dim(a[0].type);
        TNode c[TYPE_MAX_WIDTH];
        for (int j = 0; j < dim; j++)
            for (int i = 0; i < dim; i++)
                c[j * dim + i] = a[0].c[i * dim + j];
        return vnum(a[0].type, c);
    }
    case B_COLOR: {
        Value rec = {0};
        rec.type = T_RECORD;
        Record *rc = arena_alloc(ev->arena, sizeof *rc);
        rc->n = 1;
        rc->fields = arena_alloc(ev->arena, sizeof(Field));
        rc->fields[0] = (Field){"color", e->u.call.args[1]->loc, e->u.call.args[1]};
        rc->values = arena_alloc(ev->arena, sizeof(Value *));
        rc->values[0] = &a[1];
        rec.record = rc;
        Value v = eval_material_record(ev, e, a[0], rec);
        if (v.shape)
            v.shape->name = "color";
        return v;
    }
    case B_MATERIAL: return eval_material_record(ev, e, a[0], a[1]);
    case B_LIPSCHITZ: {
        float L;
        if (!const_float_at(ev, a[1], e->u.call.args[1], "a Lipschitz bound", false, &L))
            return a[0];
        if (!(L > 0) || isinf(L)) {
            eval_error(ev, e->u.call.args[1]->loc, "Lipschitz bound must be positive and finite, found %g", L);
            return a[0];
        }
        return annotate(ev, e, b, a[0], L);
    }
    case B_EXACT:
    case B_BOUND:
    case B_PRESERVE: return annotate(ev, e, b, a[0], 1);
    case B_LIP: return vscalar(T_FLOAT, k(ev, a[0].shape ? a[0].shape->lipschitz : 1));
    case B_BOUNDS_LO: return shape_bounds(ev, e->loc, a[0].shape, false);
    case B_BOUNDS_HI: return shape_bounds(ev, e->loc, a[0].shape, true);
    case B_HARD: {
        Value v = {0};
        v.type = T_SHADOW;
        v.shadow = SHADOW_HARD;
        return v;
    }
    case B_TIME:
        if (ev->time_unknown)
            eval_error(ev, e->loc, "'time' is known only when the shader runs");
        if (ev->s->time_symbolic)       /* the GLSL writer's scene: sdfc_time */
            return vscalar(T_FLOAT, tb_time(ev->tb, ev->s->prog->time));
        return vscalar(T_FLOAT, k(ev, ev->s->prog->time));
    case B_SOFT: {
        Value v = {0};
        v.type = T_SHADOW;
        v.shadow = SHADOW_SOFT;
        if (!const_float(ev, a[0], e->u.call.args[0], "soft shadow sharpness", &v.shadow_k))
            return v;
        if (!(v.shadow_k > 0))
            eval_error(ev, e->u.call.args[0]->loc, "soft shadow sharpness must be positive, found %g", v.shadow_k);
        return v;
    }
    case B_REQUIRE: {
        float c;
        Interval all;
        if (!is_const(ev, a[0].c[0], &c) && time_node(ev, a[0].c[0], &c, &all)) {
            /* GLSL cannot check it when it runs: it must hold at every time */
            if (!(all.lo > 0) && !ev->failed) {
                const char *msg = n > 1 && a[1].str ? a[1].str : "requirement failed";
                diag_error(ev->diag, ev->user_loc.file ? ev->user_loc : e->loc,
                           "%s, at some time (the arguments depend on 'time', and in GLSL "
                           "they must hold at every time)", msg);
                ev->failed = true;
            }
            c = 1;
        } else if (!is_const(ev, a[0].c[0], &c)) {
            if (!in_user_code(e->loc) && ev->frame->fn)  /* a stdlib argument check */
                eval_error(ev, e->loc, "the arguments of '%s' must be known at compile time, but "
                           "here they depend on the point (a variable assigned after a break, "
                           "continue or return that the point decides)", ev->frame->fn->name);
            else
                eval_error(ev, e->loc, "require() needs a compile-time condition");
        } else if (c == 0 && !ev->failed) {
            /* at the user's call that led here, not at the check itself */
            const char *msg = n > 1 && a[1].str ? a[1].str : "requirement failed";
            diag_error(ev->diag, ev->user_loc.file ? ev->user_loc : e->loc, "%s", msg);
            ev->failed = true;
        }
        Value v = {0};
        v.type = T_VOID;
        return v;
    }
    default:
        eval_error(ev, e->loc, "'%s' cannot be evaluated here", builtin_name(b));
        return r;
    }
}

/* ---- expressions ----------------------------------------------------------- */

static bool has_material_value(const Value *v) { return type_width(v->type) == 1 && v->mat; }

/* The products of docs/language.md, "Matrices": column-major as GLSL, so
 * (m v)_i = sum_j m[j]_i v_j, (v m)_j = v . m[j] and (a b)[j]_i = sum_k
 * a[k]_i b[j]_k.  false when a * b is componentwise (a number takes part). */
static bool mat_product(Eval *ev, Value a, Value b, Value *out)
{
    int da = type_mat_dim(a.type), db = type_mat_dim(b.type);
    if (!da && !db)
        return false;
    if (type_width(a.type) == 1 || type_width(b.type) == 1)
        return false;
    int n = da ? da : db;
    TNode c[TYPE_MAX_WIDTH];
    if (da && db) {                     /* matrix times matrix */
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                TNode acc = op2(ev, TOP_MUL, a.c[i], b.c[j * n]);
                for (int k = 1; k < n; k++)
                    acc = op2(ev, TOP_ADD, acc, op2(ev, TOP_MUL, a.c[k * n + i], b.c[j * n + k]));
                c[j * n + i] = acc;
            }
        *out = vnum(a.type, c);
    } else if (da) {                    /* matrix times column vector */
        for (int i = 0; i < n; i++) {
            TNode acc = op2(ev, TOP_MUL, a.c[i], b.c[0]);
            for (int j = 1; j < n; j++)
                acc = op2(ev, TOP_ADD, acc, op2(ev, TOP_MUL, a.c[j * n + i], b.c[j]));
            c[i] = acc;
        }
        *out = vnum(b.type, c);
    } else {                            /* row vector times matrix */
        for (int j = 0; j < n; j++) {
            TNode acc = op2(ev, TOP_MUL, a.c[0], b.c[j * n]);
            for (int i = 1; i < n; i++)
                acc = op2(ev, TOP_ADD, acc, op2(ev, TOP_MUL, a.c[i], b.c[j * n + i]));
            c[j] = acc;
        }
        *out = vnum(a.type, c);
    }
    return true;
}

static Value eval_arith(Eval *ev, int op, Value a, Value b)
{
    Value prod;
    if (op == OP_MUL && mat_product(ev, a, b, &prod))
        return prod;
    Value r = map2(ev, scene_binary_op(op), a, b);
    if (op == OP_DIV && a.type == T_INT && b.type == T_INT) {
        /* int / int truncates toward zero, as in GLSL */
        TNode q = r.c[0];
        r.c[0] = op2(ev, TOP_MUL, op1(ev, TOP_SIGN, q), op1(ev, TOP_FLOOR, op1(ev, TOP_ABS, q)));
        return r;
    }
    if (type_width(r.type) == 1 && material_rule_binary(op) == MATERIAL_ONE_SIDE) {
        bool ma = has_material_value(&a), mb = has_material_value(&b);
        if (ma != mb)
            r.mat = ma ? a.mat : b.mat;
    }
    return r;
}

static Value eval_compare(Eval *ev, int op, Value a, Value b)
{
    TapeOp top = scene_binary_op(op);
    if (!(top >= TOP_LT && top <= TOP_NE))
        top = TOP_NE;                   /* sema lets only comparisons come here */
    int w = type_width(a.type) > type_width(b.type) ? type_width(a.type) : type_width(b.type);
    Value r = map2(ev, top, a, b);
    TNode acc = r.c[0];
    for (int i = 1; i < w; i++)
        acc = op2(ev, top == TOP_NE ? TOP_OR : TOP_AND, acc, r.c[i]);
    return vscalar(T_BOOL, acc);
}

static Value call_shape_op(Eval *ev, const Expr *e, const char *name, Value a, Value b)
{
    Symbol *sym = sema_lookup(ev->s->prog, name);
    while (sym && sym->kind == SYM_FN && sym->fn->nparams != 2)
        sym = sym->next;
    if (!sym || sym->kind != SYM_FN) {
        eval_error(ev, e->loc, "'%s' is not defined", name);
        return a;
    }
    Value args[2] = {a, b};
    SrcLoc saved_user = ev->user_loc;
    if (in_user_code(e->loc))
        ev->user_loc = e->loc;      /* the shape made by `a | b` is at the operator */
    Value r = call_fn(ev, sym->fn, args, e->loc);
    ev->user_loc = saved_user;
    return r;
}

static Value eval_binary(Eval *ev, const Expr *e)
{
    int op = e->u.binary.op;
    if (op == OP_AND || op == OP_OR) {
        Value a = eval_expr(ev, e->u.binary.a);
        float c;
        if (is_const(ev, a.c[0], &c) && ((op == OP_AND && c == 0) || (op == OP_OR && c != 0)))
            return a;   /* short circuit on a constant */
        Value b = eval_expr(ev, e->u.binary.b);
        return vscalar(T_BOOL, op2(ev, scene_binary_op(op), a.c[0], b.c[0]));
    }
    Value a = eval_expr(ev, e->u.binary.a);
    Value b = eval_expr(ev, e->u.binary.b);
    if (ev->failed)
        return a;
    if (a.type == T_SHAPE || b.type == T_SHAPE) {
        const char *name = op == OP_UNION ? "union" : op == OP_INTERSECT ? "intersect" : "subtract";
        return call_shape_op(ev, e, name, a, b);
    }
    switch (op) {
    case OP_ADD:
    case OP_SUB:
    case OP_MUL:
    case OP_DIV: return eval_arith(ev, op, a, b);
    default: return eval_compare(ev, op, a, b);
    }
}

static int swizzle_index(char ch)
{
    switch (ch) {
    case 'x': case 'r': return 0;
    case 'y': case 'g': return 1;
    case 'z': case 'b': return 2;
    case 'w': case 'a': return 3;
    }
    return -1;
}

static Value eval_call(Eval *ev, const Expr *e)
{
    int n = e->u.call.nargs;
    size_t mark = stack_mark(ev->frames);   /* the arguments die with the call */
    Value *args = stack_alloc(ev->frames, sizeof(Value) * (size_t)(n + 1));
    SrcLoc saved_user = ev->user_loc;
    if (in_user_code(e->loc))
        ev->user_loc = e->loc;
    for (int i = 0; i < n && !ev->failed; i++)
        args[i] = eval_expr(ev, e->u.call.args[i]);
    Value r = {0};
    r.type = T_FLOAT;
    r.c[0] = ev->zero;
    const Symbol *fn = e->u.call.fn;
    if (ev->failed) {
        /* nothing */
    } else if (!fn) {
        Value s = eval_expr(ev, e->u.call.callee);
        if (s.type == T_SHAPE && s.shape && n == 1)
            r = apply_shape(ev, s.shape, args[0].c, e->loc);
        else
            eval_error(ev, e->loc, "only a shape can be applied to a point");
    } else if (fn->kind == SYM_BUILTIN) {
        if (fn->builtin == B_REQUIRE)
            ev->user_loc = saved_user;
        r = eval_builtin(ev, e, fn->builtin, args, n);
    } else if (fn->kind == SYM_FN) {
        const FnDecl *decl = fn->fn;
        if (n > decl->nparams && decl->nparams == 2) {
            /* union(a, b, c, ...) folds left */
            r = call_fn(ev, decl, args, e->loc);
            for (int i = 2; i < n && !ev->failed; i++) {
                Value pair[2] = {r, args[i]};
                r = call_fn(ev, decl, pair, e->loc);
            }
        } else {
            r = call_fn(ev, decl, args, e->loc);
        }
    } else {
        Value *v = lookup(ev, fn);
        if (v && v->type == T_SHAPE && v->shape && n == 1)
            r = apply_shape(ev, v->shape, args[0].c, e->loc);
        else
            eval_error(ev, e->loc, "only a shape can be applied to a point");
    }
    stack_release(ev->frames, mark);
    ev->user_loc = saved_user;
    return r;
}

static Value eval_expr_raw(Eval *ev, const Expr *e)
{
    Value r = {0};
    r.type = T_FLOAT;
    r.c[0] = ev->zero;
    if (ev->failed)
        return r;
    switch (e->kind) {
    case E_NUMBER:
        return vscalar(e->u.num.is_int ? T_INT : T_FLOAT, k(ev, (float)e->u.num.value));
    case E_BOOL:
        return vscalar(T_BOOL, e->u.boolean ? ev->one : ev->zero);
    case E_STRING:
        r.type = T_STRING;
        r.str = e->u.str;
        return r;
    case E_NAME: {
        const Symbol *sym = e->u.name.sym;
        if (!sym)
            break;
        if (sym->kind == SYM_POINT) {
            if (ev->frame->shape)       /* the point of the literal being applied */
                return vnum(T_VEC3, ev->frame->point);
            eval_error(ev, e->loc, "'%s' is only defined inside its sdf literal", sym->name);
            return r;
        }
        if (sym->kind == SYM_BUILTIN)
            return eval_builtin(ev, e, sym->builtin, NULL, 0);
        if (sym->kind == SYM_GLOBAL && sym->reads_time && ev->time_unknown) {
            eval_error(ev, e->loc, "'%s' depends on 'time'", sym->name);
            return r;
        }
        Value *v = lookup(ev, sym);
        if (!v) {
            eval_error(ev, e->loc, "'%s' has no value here", sym->name);
            return r;
        }
        return *v;
    }
    case E_VECTOR: {
        TNode c[4] = {-1, -1, -1, -1};
        for (int i = 0; i < e->u.vec.n && i < 4; i++)
            c[i] = eval_expr(ev, e->u.vec.items[i]).c[0];
        return vnum(type_vec(e->u.vec.n), c);
    }
    case E_UNARY: {
        Value a = eval_expr(ev, e->u.unary.a);
        if (e->u.unary.op == OP_NOT || e->u.unary.op == '!')
            return vscalar(T_BOOL, op1(ev, TOP_NOT, a.c[0]));
        Value n = map1(ev, TOP_NEG, a);
        n.mat = type_width(a.type) == 1 && material_rule_unary(OP_NEG) == MATERIAL_KEEPS ? a.mat : NULL;
        return n;
    }
    case E_BINARY:
        return eval_binary(ev, e);
    case E_TERNARY: {
        Value c = eval_expr(ev, e->u.ternary.cond);
        float cv;
        if (is_const(ev, c.c[0], &cv))
            return eval_expr(ev, cv != 0 ? e->u.ternary.a : e->u.ternary.b);
        Value a = eval_expr(ev, e->u.ternary.a);
        Value b = eval_expr(ev, e->u.ternary.b);
        return select_value(ev, c.c[0], a, b);
    }
    case E_CALL:
        return eval_call(ev, e);
    case E_MEMBER: {
        Value o = eval_expr(ev, e->u.member.obj);
        const char *sw = e->u.member.name;
        int n = (int)strlen(sw);
        TNode c[4] = {-1, -1, -1, -1};
        for (int i = 0; i < n && i < 4; i++) {
            int idx = swizzle_index(sw[i]);
            c[i] = idx >= 0 ? o.c[idx] : ev->zero;
        }
        return vnum(type_vec(n), c);
    }
    case E_INDEX: {
        Value o = eval_expr(ev, e->u.index.obj);
        Value i = eval_expr(ev, e->u.index.index);
        float f;
        int dim = type_mat_dim(o.type);     /* a matrix's index picks a column */
        int n = dim ? dim : type_width(o.type);
        if (!is_const(ev, i.c[0], &f) || f < 0 || f >= n) {
            eval_error(ev, e->u.index.index->loc, "index must be a constant from 0 to %d", n - 1);
            return r;
        }
        if (dim)
            return vnum(type_vec(dim), &o.c[(int)f * dim]);
        return vscalar(T_FLOAT, o.c[(int)f]);
    }
    case E_SDF:
        return make_literal(ev, e);
    case E_RECORD: {
        Record *rc = arena_alloc(ev->arena, sizeof *rc);
        rc->n = e->u.record.n;
        rc->fields = e->u.record.fields;
        rc->values = arena_alloc(ev->arena, sizeof(Value *) * (size_t)(rc->n + 1));
        for (int i = 0; i < rc->n; i++) {
            rc->values[i] = arena_alloc(ev->arena, sizeof(Value));
            *rc->values[i] = eval_expr(ev, e->u.record.fields[i].value);
        }
        r.type = T_RECORD;
        r.record = rc;
        return r;
    }
    }
    return r;
}

static Value eval_expr(Eval *ev, const Expr *e)
{
    if (!ev->failed && ++ev->work > LIMIT(work)) {
        eval_error(ev, e->loc,
                   "the scene takes more than %.0f steps to evaluate" LIMIT_HINT("work"),
                   LIMIT(work));
        ev->failed = true;
    } else if (tb_node_count(ev->tb) > LIMIT(nodes)) {
        eval_error(ev, e->loc,
                   "scene too large: more than %.0f operations after inlining" LIMIT_HINT("nodes"),
                   LIMIT(nodes));
        ev->failed = true;
    }
    Value v = eval_expr_raw(ev, e);
    if (e->type != T_ERROR && e->type != T_VOID && v.type != e->type)
        v = convert(v, e->type);
    return v;
}

/* ---- statements ------------------------------------------------------------ */

/* The mask under which the current statement runs. */
static TNode cur_live(Eval *ev)
{
    TNode m = ev->live;
    m = op2(ev, TOP_AND, m, op1(ev, TOP_NOT, ev->returned));
    m = op2(ev, TOP_AND, m, op1(ev, TOP_NOT, ev->broken));
    m = op2(ev, TOP_AND, m, op1(ev, TOP_NOT, ev->continued));
    return m;
}

static bool is_dead(Eval *ev, TNode m)
{
    float c;
    return ev->failed || (is_const(ev, m, &c) && c == 0);
}

static void assign(Eval *ev, const Stmt *st, TNode live)
{
    const Expr *t = st->u.assign.target;
    const Expr *base = t->kind == E_MEMBER ? t->u.member.obj : t;
    Value *slot = base->kind == E_NAME ? lookup(ev, base->u.name.sym) : NULL;
    if (!slot) {
        eval_error(ev, t->loc, "cannot assign to this expression");
        return;
    }
    Value rhs = eval_expr(ev, st->u.assign.value);
    if (ev->failed)
        return;
    Value cur = t->kind == E_MEMBER ? eval_expr(ev, t) : *slot;
    Value nv = rhs;
    if (st->u.assign.op != '=')
        nv = eval_arith(ev, st->u.assign.op, cur, rhs);
    nv = convert(nv, cur.type);
    Value updated = *slot;
    if (t->kind == E_MEMBER) {
        const char *sw = t->u.member.name;
        for (int i = 0; sw[i] && i < 4; i++) {
            int idx = swizzle_index(sw[i]);
            if (idx >= 0)
                updated.c[idx] = nv.c[type_width(nv.type) == 1 ? 0 : i];
        }
    } else {
        updated = nv;
    }
    *slot = select_value(ev, live, updated, *slot);
}

static void exec_for(Eval *ev, const Stmt *st, TNode live)
{
    Value lo = eval_expr(ev, st->u.for_.lo), hi = eval_expr(ev, st->u.for_.hi);
    float a, b;
    if (ev->failed)
        return;
    if (!is_const(ev, lo.c[0], &a) || !is_const(ev, hi.c[0], &b)) {
        eval_error(ev, st->loc, "loop bounds must be constants");
        return;
    }
    if (a != floorf(a) || b != floorf(b)) {
        eval_error(ev, st->loc, "loop bounds must be integers, found %g..%g", a, b);
        return;
    }
    /* The counter is an integer; its values are tape constants, floats,
     * which hold every integer up to 2^24 and not all of them past it. */
    const float exact = 16777216.0f;
    if (a < b && (a < -exact || (double)b - 1 > exact)) {
        eval_error(ev, st->loc,
                   "loop counters must stay within -16777216..16777216 (2^24, where every "
                   "integer is exact in a float), found %.0f..%.0f",
                   a, b);
        return;
    }
    long long first = (long long)a, end = a < b ? (long long)b : first;
    TNode saved_live = ev->live, saved_brk = ev->broken, saved_cont = ev->continued;
    ev->live = live;
    ev->broken = ev->zero;
    for (long long i = first; i < end && !ev->failed; i++) {
        if (++ev->iterations > LIMIT(iterations)) {
            eval_error(ev, st->loc, "loops unroll to more than %.0f iterations" LIMIT_HINT("iterations"),
                       LIMIT(iterations));
            break;
        }
        ev->continued = ev->zero;
        if (is_dead(ev, cur_live(ev)))
            break;
        Frame *f = ev->frame;
        bind(ev, f, st->u.for_.sym, vscalar(T_INT, k(ev, (float)i)));
        exec_stmt(ev, st->u.for_.body);
    }
    ev->live = saved_live;
    ev->broken = saved_brk;
    ev->continued = saved_cont;
}

static void exec_stmt(Eval *ev, const Stmt *st)
{
    if (!st)
        return;
    TNode live = cur_live(ev);
    if (is_dead(ev, live))
        return;
    switch (st->kind) {
    case S_BLOCK:
        for (int i = 0; i < st->u.block.n; i++)
            exec_stmt(ev, st->u.block.items[i]);
        break;
    case S_LET:
    case S_VAR: {
        Value v = eval_expr(ev, st->u.let.init);
        if (st->u.let.decl != T_VOID && st->u.let.decl != T_ERROR)
            v = convert(v, st->u.let.decl);
        bind(ev, ev->frame, st->u.let.sym, v);
        break;
    }
    case S_ASSIGN:
        assign(ev, st, live);
        break;
    case S_IF: {
        Value c = eval_expr(ev, st->u.if_.cond);
        float cv;
        if (ev->failed)
            break;
        if (is_const(ev, c.c[0], &cv)) {
            exec_stmt(ev, cv != 0 ? st->u.if_.then : st->u.if_.els);
            break;
        }
        TNode saved = ev->live;
        ev->live = op2(ev, TOP_AND, saved, c.c[0]);
        exec_stmt(ev, st->u.if_.then);
        ev->live = op2(ev, TOP_AND, saved, op1(ev, TOP_NOT, c.c[0]));
        exec_stmt(ev, st->u.if_.els);
        ev->live = saved;
        break;
    }
    case S_FOR:
        exec_for(ev, st, live);
        break;
    case S_BREAK:
        ev->broken = op2(ev, TOP_OR, ev->broken, live);
        break;
    case S_CONTINUE:
        ev->continued = op2(ev, TOP_OR, ev->continued, live);
        break;
    case S_RETURN: {
        Value v = eval_expr(ev, st->u.ret);
        if (ev->failed)
            break;
        ev->result = ev->has_result ? select_value(ev, live, v, ev->result) : v;
        ev->has_result = true;
        ev->returned = op2(ev, TOP_OR, ev->returned, live);
        break;
    }
    case S_EXPR:
        eval_expr(ev, st->u.expr);
        break;
    }
}

/* ---- tapes ------------------------------------------------------------------ */

/* A compiled field, or an error at `at` when it needs too many registers. */
static Tape *compile_field(Eval *ev, SrcLoc at, const TNode *outs, int nouts)
{
    for (int i = 0; i < nouts; i++)
        assert(outs[i] >= 0 && outs[i] < tb_node_count(ev->tb));
    TapeCompileError err;
    Tape *t = tape_compile_checked(ev->tb, outs, nouts, ev->arena, &err);
    if (!t)
        eval_error(ev, at, "%s", err.msg);
    return t;
}

/* The distance tape of one shape node; at is where it is asked for. */
static const Tape *shape_tape(Eval *ev, Shape *sh, SrcLoc at)
{
    assert(sh && sh->id >= 0 && sh->id < ev->s->nshapes && ev->s->shapes[sh->id] == sh);
    TNode q[3] = {tb_input(ev->tb, 0), tb_input(ev->tb, 1), tb_input(ev->tb, 2)};
    tb_set_tag(ev->tb, sh->id);
    Value d = apply_shape(ev, sh, q, sh->loc);
    tb_set_tag(ev->tb, -1);
    if (ev->failed)
        return NULL;
    assert(type_width(d.type) == 1);
    return compile_field(ev, at, &d.c[0], 1);
}

static void eval_init(Eval *ev, Scene *s, DiagCtx *diag)
{
    memset(ev, 0, sizeof *ev);
    ev->s = s;
    ev->diag = diag;
    ev->arena = s->arena;
    ev->tb = s->tb;
    ev->frame = &ev->globals;
    ev->one = tb_const(s->tb, 1);
    ev->zero = tb_const(s->tb, 0);
    ev->live = ev->one;
    ev->returned = ev->broken = ev->continued = ev->zero;
    ev->frames = stack_new();
}

static void eval_finish(Eval *ev)
{
    stack_free(ev->frames);
    ev->frames = NULL;
}

/* The globals live in the scene so that the REPL can evaluate more. */
typedef struct SceneState { Frame globals; } SceneState;

/* ---- blocks ----------------------------------------------------------------- */

static bool field_vec(Eval *ev, const Field *f, int width, float *out)
{
    Value v = eval_expr(ev, f->value);
    if (ev->failed)
        return false;
    float c[TYPE_MAX_WIDTH];
    if (!value_const(ev->s, &v, c)) {
        /* the GLSL writer's scene takes the view at the scene's time */
        Interval all;
        for (int i = 0; i < type_width(v.type); i++)
            if (!tb_is_const(ev->tb, v.c[i], &c[i]) && !time_node(ev, v.c[i], &c[i], &all)) {
                eval_error(ev, f->loc, "'%s' must be a constant", f->name);
                return false;
            }
    }
    int w = type_width(v.type);
    for (int i = 0; i < width; i++)
        out[i] = c[w == 1 ? 0 : i];
    for (int i = 0; i < width; i++)
        if (!isfinite(out[i])) {
            eval_error(ev, f->value->loc, "'%s' must be finite", f->name);
            return false;
        }
    return true;
}

/* A field's value checked against its row of settings.h: constant,
 * finite, each component in range.  out gets 1, 2 or 3 components. */
static bool field_value(Eval *ev, const Field *f, SettingBlock block, const SettingDef *d,
                        float out[3])
{
    int width = d->type == T_VEC3 ? 3 : d->type == T_VEC2 ? 2 : 1;
    if (!field_vec(ev, f, width, out))
        return false;
    for (int i = 0; i < width; i++) {
        if (setting_accepts(d, out[i]))
            continue;
        char what[96];
        setting_range_text(d, what, sizeof what);
        const char *prefix = block == BLOCK_MATERIAL ? "material " : "";
        if (width == 2)
            eval_error(ev, f->value->loc, "%s%s must be two %s, found [%g, %g]", prefix, f->name,
                       what, out[0], out[1]);
        else
            eval_error(ev, f->value->loc, "%s%s must be %s, found %g", prefix, f->name, what, out[i]);
        return false;
    }
    return true;
}

/* Sets a field that is a plain number or vector of its block's struct
 * (base); NULL when it is not (sema reported an unknown name) or on an
 * error.  Fields without an offset are checked and left to the caller. */
static const SettingDef *set_field(Eval *ev, const Field *f, SettingBlock block, void *base,
                                   float v[3])
{
    const SettingDef *d = setting_find(block, f->name);
    if (!d || d->type == T_SHADOW || !field_value(ev, f, block, d, v))
        return NULL;
    if (d->type == T_INT)
        *setting_int(d, base) = (int)v[0];
    else if (d->offset >= 0)
        memcpy(setting_float(d, base), v, sizeof(float) * (d->type == T_VEC3 ? 3 : 1));
    return d;
}

static void eval_camera(Eval *ev, const Item *it)
{
    Camera *c = &ev->s->camera;
    for (int i = 0; i < it->u.block.n && !ev->failed; i++) {
        float v[3];
        set_field(ev, &it->u.block.fields[i], BLOCK_CAMERA, c, v);
    }
    float d[3] = {c->at[0] - c->from[0], c->at[1] - c->from[1], c->at[2] - c->from[2]};
    if (!ev->failed && d[0] == 0 && d[1] == 0 && d[2] == 0)
        eval_error(ev, it->loc, "camera 'from' and 'at' are the same point");
}

static void eval_light(Eval *ev, const Item *it)
{
    Light l = light_default;
    l.loc = it->loc;
    bool has_dir = false, has_pos = false;
    for (int i = 0; i < it->u.block.n && !ev->failed; i++) {
        const Field *f = &it->u.block.fields[i];
        float v[3];
        if (!strcmp(f->name, "shadow")) {
            Value sv = eval_expr(ev, f->value);
            if (sv.type == T_SHADOW) {
                l.shadow = sv.shadow;
                l.shadow_k = sv.shadow_k;
            }
        } else if (set_field(ev, f, BLOCK_LIGHT, &l, v)) {
            has_dir |= !strcmp(f->name, "dir");
            has_pos |= !strcmp(f->name, "pos");
        }
    }
    if (ev->failed)
        return;
    if (has_dir && has_pos) {
        eval_error(ev, it->loc, "a light has either 'dir' (directional) or 'pos' (point), not both");
        return;
    }
    if (has_pos)
        l.kind = LIGHT_POINT;
    float len = sqrtf(l.dir[0] * l.dir[0] + l.dir[1] * l.dir[1] + l.dir[2] * l.dir[2]);
    if (l.kind == LIGHT_DIRECTIONAL && !(len > 0)) {
        eval_error(ev, it->loc, "light direction must not be zero");
        return;
    }
    for (int i = 0; i < 3; i++)
        l.dir[i] /= len;
    Scene *s = ev->s;
    Light *nl = arena_alloc(ev->arena, sizeof(Light) * (size_t)(s->nlights + 1));
    if (s->nlights)
        memcpy(nl, s->lights, sizeof(Light) * (size_t)s->nlights);
    nl[s->nlights++] = l;
    s->lights = nl;
}

static void eval_render(Eval *ev, const Item *it)
{
    RenderSettings *r = &ev->s->render;
    bool fog_color = false;
    for (int i = 0; i < it->u.block.n && !ev->failed; i++) {
        const Field *f = &it->u.block.fields[i];
        float v[3];
        const SettingDef *d = set_field(ev, f, BLOCK_RENDER, r, v);
        if (!d)
            continue;
        if (!strcmp(d->name, "size"))
            r->width = (int)v[0], r->height = (int)v[1];
        else if (!strcmp(d->name, "refine"))
            r->refine = v[0] > 0 ? v[0] : -1.0f;     /* 0: off */
        else if (!strcmp(d->name, "fog_color"))
            fog_color = true;
    }
    if (!fog_color)
        memcpy(r->fog_color, r->background, sizeof r->fog_color);
}

static void settings_defaults(Scene *s)
{
    s->camera = camera_default;
    s->render = render_default;
}

/* ---- the scene ---------------------------------------------------------------- */

static void eval_global_let(Eval *ev, Item *it)
{
    Value v = eval_expr(ev, it->u.let.init);
    if (it->u.let.decl != T_VOID && it->u.let.decl != T_ERROR)
        v = convert(v, it->u.let.decl);
    if (it->u.let.sym)
        bind(ev, &ev->globals, it->u.let.sym, v);
}

/* The root's two tapes; a field too big to compile is an error at the
 * scene statement (at). */
/* ---- the step field (docs/rendering.md, "Local bounds") -------------------- */

static bool stdlib_node(const Shape *sh, const char *name)
{
    return sh->kind == SHAPE_FIELD && sh->name && strcmp(sh->name, name) == 0 && sh->lit &&
           sh->lit->loc.file && strncmp(sh->lit->loc.file, "<stdlib>", 8) == 0 && sh->nkids == 2;
}

/* length(max(|q - c| - h, 0)): the distance from q to the box c +- h
 * (0 inside), a lower bound of the distance to anything inside it. */
static TNode box_distance_node(Eval *ev, const TNode q[3], const float lo[3], const float hi[3])
{
    TapeBuilder *b = ev->tb;
    TNode sum = -1;
    for (int i = 0; i < 3; i++) {
        TNode c = k(ev, 0.5f * (lo[i] + hi[i])), h = k(ev, 0.5f * (hi[i] - lo[i]));
        TNode e = tb_op2(b, TOP_MAX, tb_op2(b, TOP_SUB, tb_op1(b, TOP_ABS, tb_op2(b, TOP_SUB, q[i], c)), h),
                         ev->zero);
        TNode sq = tb_op2(b, TOP_MUL, e, e);
        sum = sum < 0 ? sq : tb_op2(b, TOP_ADD, sum, sq);
    }
    return tb_op1(b, TOP_SQRT, sum);
}

/* A lower bound of the distance to sh's surface, 1-Lipschitz where sh's
 * own bound holds, with the same sign and zero set as sh's field: unions
 * (min) and material wrappers are followed into their kids; a kid whose
 * field is not 1-Lipschitz is stepped by f / L over its own bounding box
 * (padded) and, outside it, by the distance to the box.  *local is set
 * when some kid's L was made local. */
static TNode step_node(Eval *ev, Shape *sh, const TNode q[3], bool *local)
{
    if (ev->failed)
        return ev->zero;
    if (sh->kind == SHAPE_MATERIAL && sh->nkids == 1)
        return step_node(ev, sh->kids[0], q, local);
    if (stdlib_node(sh, "union") && sh->lipschitz > 1) {
        TNode a = step_node(ev, sh->kids[0], q, local), c = step_node(ev, sh->kids[1], q, local);
        return tb_op2(ev->tb, TOP_MIN, a, c);
    }
    Value d = apply_shape(ev, sh, q, sh->loc);
    if (ev->failed)
        return ev->zero;
    assert(type_width(d.type) == 1);
    if (!(sh->lipschitz > 1))
        return d.c[0];
    *local = true;
    /* the bound holds over the node's box; a margin of 5% of the box (and
     * 5% on L for the margin's points) before the box distance takes over.
     * Without a box the intervals can prove (a twist's), f / L throughout,
     * as for the whole scene. */
    const Tape *t = shape_tape(ev, sh, sh->loc);
    if (ev->failed)
        return ev->zero;
    float lo[3], hi[3], ext = 0;
    bool boxed = t && field_bounds(t, lo, hi) == BOX_INSIDE;
    for (int i = 0; i < 3 && boxed; i++)
        ext = fmaxf(ext, hi[i] - lo[i]);
    boxed = boxed && ext > 0 && isfinite(ext);
    float L = boxed ? sh->lipschitz * 1.05f : sh->lipschitz;
    TNode g = tb_op2(ev->tb, TOP_MUL, d.c[0], k(ev, 1.0f / L));
    if (!boxed)
        return g;
    TNode bd = box_distance_node(ev, q, lo, hi);
    TNode near = tb_op2(ev->tb, TOP_LT, bd, k(ev, 0.05f * ext));
    return tb_op3(ev->tb, TOP_SELECT, near, g, bd);
}

/* Scene.step, when some part of a union has L > 1: the root's union
 * stepped part by part, so that a plane beside a twist is not marched at
 * the twist's d / L. */
static void lower_step(Eval *ev, SrcLoc at, const TNode q[3])
{
    Scene *s = ev->s;
    if (!(s->root->lipschitz > 1) || !stdlib_node(s->root, "union"))
        return;
    bool local = false;
    TNode g = step_node(ev, s->root, q, &local);
    if (ev->failed || !local)
        return;
    s->step = compile_field(ev, at, &g, 1);
}

static bool lower_root(Eval *ev, SrcLoc at)
{
    Scene *s = ev->s;
    assert(s->root);
    TNode q[3] = {tb_input(s->tb, 0), tb_input(s->tb, 1), tb_input(s->tb, 2)};
    Value d = apply_shape(ev, s->root, q, s->root->loc);
    if (ev->failed)
        return false;
    assert(type_width(d.type) == 1);
    MatVal *m = mat_or_default(ev, &d);
    TNode outs[1 + MAT_CHANNELS];
    outs[0] = d.c[0];
    memcpy(outs + 1, m->ch, sizeof m->ch);
    s->dist = compile_field(ev, at, outs, 1);
    s->dist_node = outs[0];
    s->mat = s->dist ? compile_field(ev, at, outs, 1 + MAT_CHANNELS) : NULL;
    if (!s->dist || !s->mat) {
        s->dist = s->mat = NULL;
        return false;
    }
    assert(s->dist->noutputs == 1 && s->mat->noutputs == 1 + MAT_CHANNELS);
    s->lipschitz = s->root->lipschitz;
    assert(s->lipschitz >= 1);
    lower_step(ev, at, q);
    if (ev->failed)
        return false;
    for (int i = 0; i < 3; i++)
        s->bounds_lo[i] = -1e3f, s->bounds_hi[i] = 1e3f;
    return true;
}

/* The bounds of a field whose top is a tree of min (a union, however it
 * was written), part by part: {min(a, b) <= 0} is {a <= 0} u {b <= 0}, so
 * the hull of the parts' boxes is the field's box, and a part that reaches
 * its search box (a plane) makes the whole reach it too.  A search per part
 * costs the part's own tape, where a search of the whole field costs every
 * part at every cell.
 *
 * Every part gets the first, coarse pass (field_bounds_ex without refine);
 * then each face of the hull is refined from the parts whose coarse boxes
 * reach furthest, until the best refined face beats every coarse box left,
 * or PARTS_REFINED parts were refined for that face (many parts level with
 * each other, as a row of spheres on a floor: the rest keep their coarse
 * face, a conservative box a cell looser). */
enum { PARTS_REFINED = 12 };

typedef struct PartBox {
    float lo[3], hi[3];                  /* coarse, then refined */
    BoxFit fit;
    bool refined;
} PartBox;

typedef struct FaceOrder {
    const PartBox *pb;
    int axis, upper;
} FaceOrder;

static float face_of(const PartBox *b, int axis, int upper)
{
    return upper ? b->hi[axis] : -b->lo[axis];   /* larger: further out */
}

/* The operands below the min nodes at the top of root (each once: a DAG
 * may reach a node by several paths), into *parts (mem_alloc); their
 * number. */
static int min_parts(const TapeBuilder *b, TNode root, TNode **parts)
{
    unsigned char *seen = mem_alloc((size_t)tb_node_count(b) / 8 + 1);
    int n = 0, cap = 16, nstack = 0, scap = 16;
    TNode *out = mem_alloc((size_t)cap * sizeof *out);
    TNode *stack = mem_alloc((size_t)scap * sizeof *stack);
    stack[nstack++] = root;
    seen[root >> 3] |= (unsigned char)(1u << (root & 7));
    while (nstack > 0) {
        TNode k = stack[--nstack], args[3];
        if (tb_node_op(b, k, args) != TOP_MIN) {
            if (n == cap)
                out = mem_realloc(out, (size_t)(cap *= 2) * sizeof *out);
            out[n++] = k;
            continue;
        }
        for (int j = 0; j < 2; j++) {
            TNode a = args[j];
            if (seen[a >> 3] & (1u << (a & 7)))
                continue;
            seen[a >> 3] |= (unsigned char)(1u << (a & 7));
            if (nstack == scap)
                stack = mem_realloc(stack, (size_t)(scap *= 2) * sizeof *stack);
            stack[nstack++] = a;
        }
    }
    mem_free(stack);
    mem_free(seen);
    *parts = out;
    return n;
}

static BoxFit parts_bounds(const Scene *s, const TNode *parts, int n, float out_lo[3],
                           float out_hi[3])
{
    Arena *tmp = arena_new();
    PartBox *pb = mem_alloc((size_t)n * sizeof *pb);
    Tape **tapes = mem_alloc((size_t)n * sizeof *tapes);
    BoxFit fit = BOX_EMPTY;
    for (int k = 0; k < n; k++) {
        tapes[k] = tape_compile(s->tb, &parts[k], 1, tmp);
        /* (a part is smaller than the whole, which compiled: never NULL) */
        pb[k].fit = tapes[k] ? field_bounds_ex(tapes[k], false, pb[k].lo, pb[k].hi) : BOX_REACHES;
        if (!tapes[k])
            for (int i = 0; i < 3; i++)
                pb[k].lo[i] = -BOUNDS_FAR, pb[k].hi[i] = BOUNDS_FAR;
        if (pb[k].fit == BOX_EMPTY)
            continue;
        if (fit == BOX_EMPTY || pb[k].fit == BOX_REACHES)
            fit = pb[k].fit;             /* the first part found, or one that reaches */
    }
    int *order = mem_alloc((size_t)n * sizeof *order);
    for (int axis = 0; axis < 3 && fit != BOX_EMPTY; axis++)
        for (int upper = 0; upper < 2; upper++) {
            /* the parts by face, furthest out first (the PARTS_REFINED
             * furthest are enough: the rest count as they are) */
            int m = 0;
            for (int k = 0; k < n; k++)
                if (pb[k].fit != BOX_EMPTY)
                    order[m++] = k;
            int want = m < PARTS_REFINED ? m : PARTS_REFINED;
            for (int a = 0; a < want; a++) {
                int best = a;
                for (int b = a + 1; b < m; b++)
                    if (face_of(&pb[order[b]], axis, upper) > face_of(&pb[order[best]], axis, upper))
                        best = b;
                int t = order[a];
                order[a] = order[best];
                order[best] = t;
            }
            float face = -INFINITY;      /* the best refined face so far */
            int a = 0;
            for (; a < want; a++) {
                PartBox *b = &pb[order[a]];
                if (face_of(b, axis, upper) <= face)
                    break;               /* no coarse box left beats it */
                if (!b->refined && b->fit == BOX_INSIDE) {
                    float lo[3], hi[3];
                    if (field_bounds_ex(tapes[order[a]], true, lo, hi) == BOX_INSIDE)
                        for (int i = 0; i < 3; i++) {   /* both hold the part */
                            b->lo[i] = fmaxf(b->lo[i], lo[i]);
                            b->hi[i] = fminf(b->hi[i], hi[i]);
                        }
                }
                b->refined = true;
                face = fmaxf(face, face_of(b, axis, upper));
            }
            if (a == want)               /* out of refinements: the rest as they are */
                for (int b = want; b < m; b++)
                    face = fmaxf(face, face_of(&pb[order[b]], axis, upper));
            if (upper)
                out_hi[axis] = face;
            else
                out_lo[axis] = -face;
        }
    if (fit == BOX_REACHES)              /* as the search of the whole field reports it: */
        for (int i = 0; i < 3; i++) {    /* the part of the hull in the first search box */
            out_lo[i] = fmaxf(out_lo[i], -bounds_radii[0]);
            out_hi[i] = fminf(out_hi[i], bounds_radii[0]);
        }
    mem_free(order);
    mem_free(tapes);
    mem_free(pb);
    arena_free(tmp);
    return fit;
}

bool scene_bounds(const Scene *s, float lo[3], float hi[3])
{
    scene_compute_bounds((Scene *)s);   /* the cache, the one place a const Scene changes */
    for (int i = 0; i < 3; i++) {
        lo[i] = s->bounds_lo[i];
        hi[i] = s->bounds_hi[i];
    }
    return s->bounds_ready && s->bounded;
}

void scene_compute_bounds(Scene *s)
{
    if (s->bounds_ready || !s->dist)
        return;
    s->bounds_ready = true;
    TNode *parts;
    int nparts = min_parts(s->tb, s->dist_node, &parts);
    BoxFit fit = nparts >= 2 ? parts_bounds(s, parts, nparts, s->bounds_lo, s->bounds_hi)
                             : field_bounds(s->dist, s->bounds_lo, s->bounds_hi);
    mem_free(parts);
    switch (fit) {
    case BOX_INSIDE:
        s->bounded = true;
        break;
    case BOX_REACHES:
        s->bounded = false;
        break;
    case BOX_EMPTY:
        /* nothing found: not a reason to clip anything away */
        for (int i = 0; i < 3; i++)
            s->bounds_lo[i] = -BOUNDS_FAR, s->bounds_hi[i] = BOUNDS_FAR;
        s->bounded = false;
        break;
    }
    for (int i = 0; i < 3; i++)
        assert(s->bounds_lo[i] <= s->bounds_hi[i]);
}

static Scene *build(Program *prog, DiagCtx *diag, bool scene_required, bool symbolic);

Scene *scene_build(Program *prog, DiagCtx *diag, bool scene_required)
{
    return build(prog, diag, scene_required, false);
}

const Scene *scene_moving(const Scene *s, DiagCtx *diag)
{
    if (!s->prog->reads_time || s->time_symbolic)
        return s;
    Scene *w = (Scene *)s;              /* a cache, as scene_bounds' */
    if (!w->moving)
        w->moving = build(s->prog, diag, s->root != NULL, true);
    return w->moving;
}

static Scene *build(Program *prog, DiagCtx *diag, bool scene_required, bool symbolic)
{
    Scene *s = arena_alloc(prog->arena, sizeof *s);
    s->prog = prog;
    s->time_symbolic = symbolic;
    s->arena = prog->arena;
    s->tb = tb_new(prog->arena);
    settings_defaults(s);
    Eval ev;
    eval_init(&ev, s, diag);
    const Item *scene_item = NULL;
    bool have_light = false;
    for (int mi = 0; mi < prog->nmodules && !ev.failed; mi++) {
        Module *m = prog->modules[mi];
        for (int i = 0; i < m->nitems && !ev.failed; i++) {
            Item *it = m->items[i];
            switch (it->kind) {
            case I_LET: eval_global_let(&ev, it); break;
            case I_CAMERA: if (m == prog->main) eval_camera(&ev, it); break;
            case I_LIGHT: if (m == prog->main) { eval_light(&ev, it); have_light = true; } break;
            case I_RENDER: if (m == prog->main) eval_render(&ev, it); break;
            case I_SCENE: if (m == prog->main) scene_item = it; break;
            default: break;
            }
        }
    }
    if (!ev.failed && !have_light) {
        Item fake = {0};
        fake.kind = I_LIGHT;
        eval_light(&ev, &fake);
    }
    if (!ev.failed && scene_item) {
        Value root = eval_expr(&ev, scene_item->u.scene);
        if (!ev.failed && (root.type != T_SHAPE || !root.shape))
            eval_error(&ev, scene_item->u.scene->loc, "the scene must be a shape");
        else if (!ev.failed)
            s->root = root.shape;
    } else if (!ev.failed && scene_required) {
        SrcLoc at = {prog->main ? prog->main->path : NULL, 1, 1};
        eval_error(&ev, at, "no scene: add 'scene <shape>;'");
    }
    if (!ev.failed && s->root)
        lower_root(&ev, scene_item->loc);
    eval_finish(&ev);
    if (ev.failed || diag_error_count(diag) > 0)
        return NULL;
    SceneState *st = arena_alloc(s->arena, sizeof *st);
    st->globals = ev.globals;
    s->state = st;
    return s;
}

void scene_mark_tree(const Shape *sh, int n, bool *seen)
{
    if (sh->id < 0 || sh->id >= n || seen[sh->id])
        return;
    seen[sh->id] = true;
    for (int k = 0; k < sh->nkids; k++)
        scene_mark_tree(sh->kids[k], n, seen);
}

Tape *scene_shape_tape(Scene *s, Shape *sh)
{
    DiagCtx *diag = diag_new();
    Eval ev;
    eval_init(&ev, s, diag);
    ev.globals = s->state->globals;
    const Tape *t = shape_tape(&ev, sh, sh->loc);   /* NULL when too big: no tape to probe */
    eval_finish(&ev);
    diag_free(diag);
    return (Tape *)t;
}

bool scene_global_value(const Scene *s, const Expr *e, Value *out)
{
    if (!s->state || e->kind != E_NAME || !e->u.name.sym)
        return false;
    const Frame *g = &s->state->globals;
    int at = frame_find(g, e->u.name.sym);
    if (at < 0)
        return false;
    *out = g->items[at].v;
    if (e->type != T_ERROR && e->type != T_VOID && out->type != e->type)
        *out = convert(*out, e->type);
    return true;
}

bool scene_eval_expr(Scene *s, DiagCtx *diag, const Expr *e, Value *out)
{
    Eval ev;
    eval_init(&ev, s, diag);
    ev.globals = s->state->globals;
    *out = eval_expr(&ev, e);
    eval_finish(&ev);
    s->state->globals = ev.globals;
    return !ev.failed;
}

Scene *scene_fork(const Scene *s, Arena *arena)
{
    Scene *f = arena_alloc(arena, sizeof *f);
    *f = *s;
    f->arena = arena;
    f->tb = tb_clone(s->tb, arena);
    int cap = 8;                        /* new_shape grows at powers of two */
    while (cap < s->nshapes)
        cap *= 2;
    f->shapes = arena_alloc(arena, sizeof(Shape *) * (size_t)cap);
    if (s->nshapes)
        memcpy(f->shapes, s->shapes, sizeof(Shape *) * (size_t)s->nshapes);
    return f;
}

bool scene_eval_local(Scene *fork, const Expr *e, const FnDecl *fn, SceneResolve resolve,
                      void *ctx, Value *out)
{
    DiagCtx *quiet = diag_new();
    Eval ev;
    eval_init(&ev, fork, quiet);
    if (fork->state)
        ev.globals = fork->state->globals;
    Frame base = {0};
    base.fn = fn;
    ev.frame = ev.base = &base;
    ev.resolve = resolve;
    ev.resolve_ctx = ctx;
    /* time is a leaf of the moving scene's (scene_moving), else unknown */
    ev.time_unknown = !fork->time_symbolic;
    *out = eval_expr(&ev, e);
    bool ok = !ev.failed && diag_error_count(quiet) == 0;
    eval_finish(&ev);
    diag_free(quiet);
    return ok;
}

bool scene_define(Scene *s, DiagCtx *diag, Item *let_item)
{
    Eval ev;
    eval_init(&ev, s, diag);
    ev.globals = s->state->globals;
    eval_global_let(&ev, let_item);
    eval_finish(&ev);
    if (!ev.failed)
        s->state->globals = ev.globals;
    return !ev.failed;
}
