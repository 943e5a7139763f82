/* sema.c: names, scopes, imports and types (see sema.h).
 *
 * sema_load reads the main file, parses it and, depth first, every module it
 * imports (the stdlib prelude first of all; finding and loading modules is
 * loader.c's, reading their text source.c's), so Program.modules is in load
 * order with the prelude first and the main file last.  Then every
 * top-level name of every module is entered into the one global scope (user
 * modules in one level, stdlib modules in another, builtins in a third), and
 * every item is checked in load order.
 *
 * Checking fills the AST's sema fields: Expr.type/from, E_NAME symbols, the
 * function or builtin of every call, the Symbol of every let/var/for/param.
 * Functions are checked on demand, the first time a call needs their return
 * type; a call of a function whose check is still in progress is recursion.
 * Top-level lets are likewise checked on demand (a function may use a let
 * defined below it); that a let uses only lets defined above it, directly or
 * through the functions it calls, is checked at the end.
 *
 * Besides its type, every checked expression yields a dependency mask: does
 * its value depend on the point of the enclosing sdf(p) { }, on a var, or on
 * parameter i of the function being checked?  Shapes, loop bounds, indices
 * and require() conditions must not depend on the point; a function
 * remembers which of its parameters flow into such places, so that the
 * check happens again at every call with the arguments' masks.
 *
 * What it does not do: values (a negative radius, a zero image size) are the
 * evaluator's business (scene.c).
 */
#include "sema.h"
#include "sema_priv.h"

#include "limit.h"
#include "settings.h"
#include "source.h"

#include "stdlib_files.h"

#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ---- small helpers ----------------------------------------------------- */

static bool is_num(Type t) { return t == T_INT || t == T_FLOAT; }
static bool is_vec(Type t) { return t == T_VEC2 || t == T_VEC3 || t == T_VEC4; }
static bool is_scalar(Type t) { return t == T_BOOL || is_num(t); }
static bool is_mat(Type t) { return t == T_MAT2 || t == T_MAT3; }
static Type mat_column(Type t) { return t == T_MAT2 ? T_VEC2 : T_VEC3; }

static const char *plural(int n) { return n == 1 ? "" : "s"; }

static bool convertible(Type from, Type to)
{
    if (from == to || from == T_ERROR || to == T_ERROR)
        return true;
    if (from == T_INT && to == T_FLOAT)
        return true;
    return is_num(from) && is_vec(to);
}

/* Records an implicit conversion of e to type to; false when there is none. */
static bool coerce(Expr *e, Type to)
{
    if (!convertible(e->type, to))
        return false;
    if (e->type != T_ERROR && to != T_ERROR)
        e->type = to;
    return true;
}

/* The common type of two values that must agree (?: arms, returns). */
static Type unify(Type a, Type b)
{
    if (a == T_ERROR || b == T_ERROR)
        return T_ERROR;
    if (a == b)
        return a;
    if (is_num(a) && is_num(b))
        return T_FLOAT;
    if (is_vec(a) && is_num(b))
        return a;
    if (is_num(a) && is_vec(b))
        return b;
    return T_VOID;
}

static unsigned hash_name(const char *s)
{
    unsigned h = 2166136261u;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

static Binding *binding(Checker *C, const char *name, bool create)
{
    if (C->cap == 0 && !create)
        return NULL;
    if (create && (C->count + 1) * 2 > C->cap) {
        int ncap = C->cap ? C->cap * 2 : 256;
        Binding **nt = arena_alloc(C->arena, sizeof(Binding *) * (size_t)ncap);
        for (int i = 0; i < C->cap; i++) {
            Binding *b = C->table[i];
            if (!b)
                continue;
            unsigned j = hash_name(b->name) & (unsigned)(ncap - 1);
            while (nt[j])
                j = (j + 1) & (unsigned)(ncap - 1);
            nt[j] = b;
        }
        C->table = nt;
        C->cap = ncap;
    }
    unsigned j = hash_name(name) & (unsigned)(C->cap - 1);
    while (C->table[j]) {
        if (strcmp(C->table[j]->name, name) == 0)
            return C->table[j];
        j = (j + 1) & (unsigned)(C->cap - 1);
    }
    if (!create)
        return NULL;
    Binding *b = arena_alloc(C->arena, sizeof *b);
    b->name = arena_strdup(C->arena, name);
    C->table[j] = b;
    C->count++;
    return b;
}

static Sym *new_sym(Checker *C, SymKind kind, const char *name, SrcLoc loc, Type type)
{
    Sym *s = arena_alloc(C->arena, sizeof *s);
    s->s.kind = kind;
    s->s.name = name;
    s->s.loc = loc;
    s->s.type = type;
    return s;
}

/* Public overload chain: user overloads, then stdlib ones.  The symbols of
 * a shared prelude end the chain and already link as they should, so they
 * are left alone. */
static void relink(Binding *b)
{
    Sym *last = NULL;
    for (int lv = 0; lv < LV_COUNT; lv++)
        for (Sym *f = b->fns[lv]; f; f = f->lnext) {
            if (last && !last->shared)
                last->s.next = &f->s;
            last = f;
        }
    if (last && !last->shared)
        last->s.next = NULL;
}

static void uses_global(Checker *C, Uses *u, Sym *g)
{
    if (!u)
        return;
    for (int i = 0; i < u->nglobals; i++)
        if (u->globals[i] == g)
            return;
    ARRAY_PUSH(C->arena, u->globals, u->nglobals, u->capglobals, g);
}

static void uses_call(Checker *C, Uses *u, FnInfo *f)
{
    if (!u)
        return;
    for (int i = 0; i < u->ncalls; i++)
        if (u->calls[i] == f)
            return;
    ARRAY_PUSH(C->arena, u->calls, u->ncalls, u->capcalls, f);
}

static Frame *root_frame(Frame *F)
{
    while (F->up)
        F = F->up;
    return F;
}

static int frame_level(const Frame *F)
{
    return F->module && F->module->is_stdlib ? LV_STD : LV_USER;
}

/* ---- builtins ---------------------------------------------------------- */

typedef struct BuiltinDef {
    const char *name;
    Builtin b;
    int min, max;               /* arity; max -1: a value, not a function */
} BuiltinDef;

static const BuiltinDef builtin_defs[] = {
#define BUILTIN_DEF(NAME, name, min, max) {#name, B_##NAME, min, max},
    BUILTINS(BUILTIN_DEF)
#undef BUILTIN_DEF
};
#define NBUILTINS ((int)(sizeof builtin_defs / sizeof builtin_defs[0]))

const char *builtin_name(Builtin b)
{
    for (int i = 0; i < NBUILTINS; i++)
        if (builtin_defs[i].b == b)
            return builtin_defs[i].name;
    return "?";
}

static const BuiltinDef *builtin_def(Builtin b)
{
    for (int i = 0; i < NBUILTINS; i++)
        if (builtin_defs[i].b == b)
            return &builtin_defs[i];
    return NULL;
}

/* ---- field tables: blocks and material records ------------------------- */
/* The fields of camera, light and render blocks and of material records,
 * with their types: settings.h. */

/* ---- diagnostics helpers ----------------------------------------------- */

static void unknown_name(Checker *C, Frame *F, const char *name, SrcLoc loc);
static void ensure_fn(Checker *C, FnInfo *fi);
static void ensure_let(Checker *C, Sym *g);

/* ---- locals ------------------------------------------------------------ */

static void push_local(Checker *C, Sym *s)
{
    Local l = {s->s.name, s, C->block_depth};
    ARRAY_PUSH(C->arena, C->locals, C->nlocals, C->caplocals, l);
}

/* A local visible from F: searched through the sdf frames up to the
 * function (or top-level) frame.  *idx receives its position. */
static Sym *find_local(Checker *C, Frame *F, const char *name, int *idx)
{
    int lo = root_frame(F)->base;
    for (int i = C->nlocals - 1; i >= lo; i--)
        if (strcmp(C->locals[i].name, name) == 0) {
            if (idx)
                *idx = i;
            return C->locals[i].sym;
        }
    return NULL;
}

/* Declares a local in the current block; a second one of the same name in
 * the same block is an error. */
static Sym *declare_local(Checker *C, Frame *F, SymKind kind, const char *name, SrcLoc loc,
                          Type type, Dep dep)
{
    for (int i = C->nlocals - 1; i >= F->base && C->locals[i].block == C->block_depth; i--)
        if (strcmp(C->locals[i].name, name) == 0) {
            diag_error(C->diag, loc, "'%s' is already defined in this block", name);
            diag_note(C->diag, C->locals[i].sym->s.loc, "the first '%s' is here", name);
            break;
        }
    Sym *s = new_sym(C, kind, name, loc, type);
    s->dep = dep;
    s->s.index = F->slots++;
    push_local(C, s);
    return s;
}

/* Notes that the local at idx is used from F: every sdf frame between
 * captures it. */
static void capture_local(Frame *F, int idx, Sym *s)
{
    for (Frame *f = F; f; f = f->up)
        if (f->is_sdf && idx < f->base)
            f->captures |= s->dep;
}

/* Is the local at idx defined outside the innermost sdf frame? */
static bool captured_by_sdf(Frame *F, int idx)
{
    for (Frame *f = F; f; f = f->up)
        if (f->is_sdf)
            return idx < f->base;
    return false;
}

/* ---- dependency checks ------------------------------------------------- */

static const char *point_name(Frame *F)
{
    for (Frame *f = F; f; f = f->up)
        if (f->is_sdf)
            return f->point;
    return "p";
}

/* A shape is made from values of mask dep. */
static bool shape_made(Checker *C, Frame *F, Dep dep, SrcLoc loc)
{
    if (dep & DEP_POINT) {
        diag_error(C->diag, loc, "a shape cannot depend on the point '%s'", point_name(F));
        return false;
    }
    if (F->fn) {
        F->fn->shape_params |= dep & DEP_PARAMS;
        /* GLSL makes each shape at compile time (docs/glsl.md, "Shapes
         * inside field bodies"): the writer specialises these parameters */
        F->fn->static_params |= dep & DEP_PARAMS;
    }
    return true;
}

/* A value GLSL writes as a constant (a colour, a material, a Lipschitz
 * bound): not from 'time'.  Through a parameter, scene_moving says so. */
static bool constant_in_glsl(Checker *C, Dep dep, SrcLoc loc, const char *what)
{
    if (!(dep & DEP_TIME))
        return true;
    diag_error(C->diag, loc, "%s cannot depend on 'time' (GLSL writes it as a constant)", what);
    return false;
}

/* A shape chosen by values of mask dep (a ?: or an if): the shapes are
 * made at compile time in both lowerings, and GLSL knows 'time' only when
 * the shader runs (docs/language.md, "Time"); its numbers may depend on
 * time, which shape it is may not. */
static bool shape_chosen(Checker *C, Frame *F, Dep dep, SrcLoc loc)
{
    if (dep & DEP_TIME) {
        diag_error(C->diag, loc, "which shape this is cannot depend on 'time' (shapes are made "
                   "at compile time; GLSL knows the time only when the shader runs)");
        diag_note(C->diag, loc, "a shape's numbers may: sphere(0.5 + 0.1 * sin(time)), "
                  ".translate([sin(time), 0, 0])");
        return false;
    }
    if (F->fn)
        F->fn->choice_params |= dep & DEP_PARAMS;
    return shape_made(C, F, dep, loc);
}

/* Notes where each parameter in dep first reaches a use of this kind. */
static void note_param_use(Checker *C, FnInfo *fn, ParamUse **at, Dep dep, ParamUse use)
{
    int n = fn->decl->nparams;
    for (int i = 0; i < n; i++) {
        if (!(dep & DEP_PARAM(i)))
            continue;
        if (!*at)
            *at = arena_alloc(C->arena, sizeof(ParamUse) * (size_t)n);
        if ((*at)[i].loc.line == 0)
            (*at)[i] = use;
    }
}

/* A value that must be known at compile time (loop bound, index, require):
 * what says how it is used ("as a loop bound"), via the function it is
 * passed to when that is where. */
static bool must_be_const(Checker *C, Frame *F, Dep dep, bool allow_var, SrcLoc loc,
                          const char *msg, const char *what, const char *via)
{
    if ((dep & DEP_POINT) || (!allow_var && (dep & DEP_VAR))) {
        diag_error(C->diag, loc, "%s", msg);
        return false;
    }
    /* a require condition may read time: scene_moving checks it over
     * every time (docs/language.md, "Time") */
    if ((dep & DEP_TIME) && !allow_var) {
        diag_error(C->diag, loc, "a value used %s must be known at compile time; this one "
                   "depends on 'time', which GLSL knows only when the shader runs", what);
        return false;
    }
    if (F->fn) {
        ParamUse use = {loc, what, via};
        if (allow_var) {
            note_param_use(C, F->fn, &F->fn->const_at, dep & ~F->fn->const_params, use);
            F->fn->const_params |= dep & DEP_PARAMS;
        } else {
            note_param_use(C, F->fn, &F->fn->loop_at, dep & ~F->fn->loop_params, use);
            F->fn->loop_params |= dep & DEP_PARAMS;
        }
    }
    return true;
}

/* ---- expressions ------------------------------------------------------- */

static Dep check_expr(Checker *C, Frame *F, Expr *e);
static void check_stmt(Checker *C, Frame *F, Stmt *s);

static Expr *set_type(Expr *e, Type t)
{
    e->type = e->from = t;
    return e;
}

/* dep, noting in the function being checked that its body reads 'time'. */
static Dep reads_time(Frame *F, Dep dep)
{
    if ((dep & DEP_TIME) && F->fn)
        F->fn->reads_time = true;
    return dep;
}

static Dep check_name(Checker *C, Frame *F, Expr *e)
{
    const char *name = e->u.name.id;
    int idx;
    Sym *l = find_local(C, F, name, &idx);
    if (l) {
        e->u.name.sym = &l->s;
        capture_local(F, idx, l);
        set_type(e, l->s.type);
        return l->dep;
    }
    Binding *b = binding(C, name, false);
    int lv0 = frame_level(F);
    for (int lv = lv0; b && lv < LV_COUNT; lv++) {
        Sym *g = b->value[lv];
        if (g) {
            e->u.name.sym = &g->s;
            uses_global(C, root_frame(F)->uses, g);
            if (g->order >= F->let_order) {
                diag_error(C->diag, e->loc, "'%s' is used before its definition", name);
                diag_note(C->diag, g->s.loc, "'%s' is defined here", name);
                set_type(e, T_ERROR);
                return 0;
            }
            if (g->state == 0)
                ensure_let(C, g);
            /* state 1: a let that uses itself through a function; the
             * order check at the end reports it */
            set_type(e, g->state == 2 ? g->s.type : (g->s.type != T_VOID ? g->s.type : T_ERROR));
            return reads_time(F, g->dep & DEP_TIME);
        }
        if (b->fns[lv]) {
            diag_error(C->diag, e->loc, "'%s' is a function: call it with (...)", name);
            set_type(e, T_ERROR);
            return 0;
        }
    }
    if (b && b->builtin) {
        Sym *s = b->builtin;
        if (builtin_def(s->s.builtin)->max < 0) {
            e->u.name.sym = &s->s;
            set_type(e, s->s.type);
            if (s->s.builtin == B_TIME)
                C->prog->reads_time = true;
            return reads_time(F, s->s.builtin == B_TIME ? DEP_TIME : 0);
        }
        diag_error(C->diag, e->loc, "'%s' is a function: call it with (...)", name);
        set_type(e, T_ERROR);
        return 0;
    }
    unknown_name(C, F, name, e->loc);
    set_type(e, T_ERROR);
    return 0;
}

static const char *arith_verb(int op, Type a, Type b, char *buf, size_t size)
{
    const char *an = type_name(a), *bn = type_name(b);
    switch (op) {
    case OP_ADD: snprintf(buf, size, "cannot add %s and %s", an, bn); break;
    case OP_SUB: snprintf(buf, size, "cannot subtract %s from %s", bn, an); break;
    case OP_MUL: snprintf(buf, size, "cannot multiply %s by %s", an, bn); break;
    default: snprintf(buf, size, "cannot divide %s by %s", an, bn); break;
    }
    return buf;
}

/* The type of a op b for + - * / when a matrix takes part, as GLSL has
 * them: componentwise with a number or a matrix of the same size, except
 * that * of two matrices, and of a matrix and a vector (either side), is
 * the linear-algebra product (docs/language.md, "Matrices").  T_VOID:
 * none. */
static Type mat_arith_type(int op, Type a, Type b)
{
    if (is_mat(a) && is_num(b))
        return a;
    if (is_num(a) && is_mat(b))
        return b;
    if (is_mat(a) && a == b)
        return a;
    if (op == OP_MUL && is_mat(a) && b == mat_column(a))
        return b;
    if (op == OP_MUL && is_mat(b) && a == mat_column(b))
        return a;
    return T_VOID;
}

/* The type of a op b for + - * /, or T_VOID when there is none. */
static Type arith_type(Type a, Type b)
{
    if (a == T_INT && b == T_INT)
        return T_INT;
    if (is_num(a) && is_num(b))
        return T_FLOAT;
    if (is_vec(a) && is_num(b))
        return a;
    if (is_num(a) && is_vec(b))
        return b;
    if (is_vec(a) && a == b)
        return a;
    return T_VOID;
}

static Sym *shape_operator(Checker *C, Frame *F, const char *name, SrcLoc loc);

/* Arithmetic on shapes: they combine by | & - (docs/language.md, §6). */
static void shape_operand_hint(Checker *C, const Expr *e, Type ta, Type tb)
{
    int op = e->u.binary.op;
    if (ta == T_SHAPE && tb == T_SHAPE) {
        if (op == OP_ADD)
            diag_fixit(C->diag, e->loc, 1, "|", "the union of two shapes; `&` intersects, `-` subtracts");
        else if (op == OP_MUL)
            diag_fixit(C->diag, e->loc, 1, "&", "the intersection of two shapes; `|` is the union");
        else
            diag_note(C->diag, e->loc,
                      "shapes combine by `|` (union), `&` (intersection) and `-` (subtraction)");
    } else if (ta == T_SHAPE || tb == T_SHAPE) {
        diag_note(C->diag, e->loc,
                  "a shape is not a number: `round(s, r)` grows it by r, `scale(s, f)` scales it, "
                  "and `s(p)` is its distance at p");
    }
}

static Dep check_binary(Checker *C, Frame *F, Expr *e)
{
    int op = e->u.binary.op;
    Expr *a = e->u.binary.a, *b = e->u.binary.b;
    Dep dep = check_expr(C, F, a) | check_expr(C, F, b);
    Type ta = a->type, tb = b->type;
    set_type(e, T_ERROR);
    if (ta == T_ERROR || tb == T_ERROR)
        return dep;
    char buf[160];
    switch (op) {
    case OP_UNION:
    case OP_INTERSECT:
        if (ta != T_SHAPE || tb != T_SHAPE) {
            diag_error(C->diag, e->loc, "'%s' needs two shapes, found %s and %s", ast_op_text(op),
                       type_name(ta), type_name(tb));
            return dep;
        }
        /* fall through */
    case OP_SUB:
        if (ta == T_SHAPE && tb == T_SHAPE) {
            const char *fname = op == OP_UNION ? "union" : op == OP_INTERSECT ? "intersect" : "subtract";
            Sym *fn = shape_operator(C, F, fname, e->loc);
            if (fn) {
                e->u.binary.fn = &fn->s;
                set_type(e, T_SHAPE);
            }
            return dep;
        }
        /* fall through */
    case OP_ADD:
    case OP_MUL:
    case OP_DIV: {
        if (is_mat(ta) || is_mat(tb)) {
            Type t = mat_arith_type(op, ta, tb);
            if (t == T_VOID) {
                diag_error(C->diag, e->loc, "%s", arith_verb(op, ta, tb, buf, sizeof buf));
                return dep;
            }
            coerce(a, is_num(ta) ? T_FLOAT : ta);
            coerce(b, is_num(tb) ? T_FLOAT : tb);
            set_type(e, t);
            return dep;
        }
        Type t = arith_type(ta, tb);
        if (t == T_VOID) {
            diag_error(C->diag, e->loc, "%s", arith_verb(op, ta, tb, buf, sizeof buf));
            shape_operand_hint(C, e, ta, tb);
            return dep;
        }
        coerce(a, t == T_INT ? T_INT : is_vec(t) && is_num(ta) ? t : is_vec(t) ? ta : T_FLOAT);
        coerce(b, t == T_INT ? T_INT : is_vec(t) && is_num(tb) ? t : is_vec(t) ? tb : T_FLOAT);
        set_type(e, t);
        return dep;
    }
    case OP_LT:
    case OP_GT:
    case OP_LE:
    case OP_GE:
    case OP_EQ:
    case OP_NE:
        if (is_num(ta) && is_num(tb)) {
            Type t = ta == T_INT && tb == T_INT ? T_INT : T_FLOAT;
            coerce(a, t);
            coerce(b, t);
        } else if (!((op == OP_EQ || op == OP_NE) && ta == T_BOOL && tb == T_BOOL)) {
            diag_error(C->diag, e->loc, "cannot compare %s and %s", type_name(ta), type_name(tb));
            return dep;
        }
        set_type(e, T_BOOL);
        return dep;
    case OP_AND:
    case OP_OR:
        if (ta != T_BOOL || tb != T_BOOL) {
            diag_error(C->diag, e->loc, "'%s' needs bool operands, found %s and %s", ast_op_text(op),
                       type_name(ta), type_name(tb));
            return dep;
        }
        set_type(e, T_BOOL);
        return dep;
    }
    diag_error(C->diag, e->loc, "unknown operator");
    return dep;
}

static Dep check_unary(Checker *C, Frame *F, Expr *e)
{
    Expr *a = e->u.unary.a;
    Dep dep = check_expr(C, F, a);
    set_type(e, T_ERROR);
    if (a->type == T_ERROR)
        return dep;
    if (e->u.unary.op == OP_NOT) {
        if (a->type != T_BOOL)
            diag_error(C->diag, e->loc, "'!' needs a bool, found %s", type_name(a->type));
        else
            set_type(e, T_BOOL);
    } else if (is_num(a->type) || is_vec(a->type) || is_mat(a->type)) {
        set_type(e, a->type);
    } else {
        diag_error(C->diag, e->loc, "cannot negate %s", type_name(a->type));
    }
    return dep;
}

static Dep check_ternary(Checker *C, Frame *F, Expr *e)
{
    Expr *c = e->u.ternary.cond, *a = e->u.ternary.a, *b = e->u.ternary.b;
    Dep dc = check_expr(C, F, c);
    if (!coerce(c, T_BOOL) || c->type != T_BOOL)
        if (c->type != T_ERROR)
            diag_error(C->diag, c->loc, "condition of '?:' must be bool, found %s",
                       type_name(c->type));
    Dep dep = dc | check_expr(C, F, a) | check_expr(C, F, b);
    Type t = unify(a->type, b->type);
    set_type(e, T_ERROR);
    if (t == T_VOID) {
        diag_error(C->diag, e->loc, "the two arms of '?:' differ: %s and %s", type_name(a->type),
                   type_name(b->type));
        return dep;
    }
    coerce(a, t);
    coerce(b, t);
    set_type(e, t);
    if (t == T_SHAPE)
        shape_chosen(C, F, dc | F->control, c->loc);
    return dep;
}

static int swizzle_component(char ch, int *set)
{
    const char *xyzw = "xyzw", *rgba = "rgba";
    const char *p = strchr(xyzw, ch);
    if (ch && p) {
        *set = 0;
        return (int)(p - xyzw);
    }
    p = strchr(rgba, ch);
    if (ch && p) {
        *set = 1;
        return (int)(p - rgba);
    }
    return -1;
}

/* The type of obj.name as a swizzle of type t, or T_ERROR (reported). */
static Type swizzle_type(Checker *C, Type t, const char *name, SrcLoc loc, bool assign)
{
    if (t == T_ERROR)
        return T_ERROR;
    if (!is_vec(t)) {
        Binding *b = binding(C, name, false);
        bool is_fn = b && (b->fns[LV_USER] || b->fns[LV_STD] ||
                           (b->builtin && builtin_def(b->builtin->s.builtin)->max >= 0));
        if (is_fn)
            diag_error(C->diag, loc, "cannot take '.%s' of %s; did you mean '.%s()'?", name,
                       type_name(t), name);
        else
            diag_error(C->diag, loc, "cannot swizzle %s: '.%s' needs a vector", type_name(t), name);
        return T_ERROR;
    }
    size_t n = strlen(name);
    int set0 = -1;
    bool seen[4] = {false};
    if (n < 1 || n > 4) {
        diag_error(C->diag, loc, "invalid swizzle '.%s' of %s", name, type_name(t));
        return T_ERROR;
    }
    for (size_t i = 0; i < n; i++) {
        int set;
        int k = swizzle_component(name[i], &set);
        if (k < 0 || (set0 >= 0 && set != set0)) {
            diag_error(C->diag, loc, "invalid swizzle '.%s' of %s (use xyzw or rgba)", name,
                       type_name(t));
            return T_ERROR;
        }
        set0 = set;
        if (k >= type_width(t)) {
            diag_error(C->diag, loc, "swizzle '.%s' is out of range for %s", name, type_name(t));
            return T_ERROR;
        }
        if (assign && seen[k]) {
            diag_error(C->diag, loc, "cannot assign to '.%s': a component is repeated", name);
            return T_ERROR;
        }
        seen[k] = true;
    }
    return type_vec((int)n);
}

static Dep check_member(Checker *C, Frame *F, Expr *e)
{
    Dep dep = check_expr(C, F, e->u.member.obj);
    SrcLoc loc = e->u.member.name_loc.line > 0 ? e->u.member.name_loc : e->loc;
    set_type(e, swizzle_type(C, e->u.member.obj->type, e->u.member.name, loc, false));
    return dep;
}

static Dep check_index(Checker *C, Frame *F, Expr *e)
{
    Expr *obj = e->u.index.obj, *ix = e->u.index.index;
    Dep dep = check_expr(C, F, obj);
    Dep di = check_expr(C, F, ix);
    set_type(e, T_ERROR);
    if (ix->type != T_ERROR && ix->type != T_INT) {
        diag_error(C->diag, ix->loc, "index must be int, found %s", type_name(ix->type));
        return dep | di;
    }
    if (must_be_const(C, F, di, false, ix->loc, "index must be a constant int", "as an index", NULL) &&
        F->fn)
        F->fn->static_params |= di & DEP_PARAMS;
    if (obj->type == T_ERROR)
        return dep | di;
    if (!is_vec(obj->type) && !is_mat(obj->type)) {
        diag_error(C->diag, e->loc, "cannot index %s: '[ ]' needs a vector or a matrix",
                   type_name(obj->type));
        return dep | di;
    }
    /* a matrix's index picks a column */
    int n = is_mat(obj->type) ? type_mat_dim(obj->type) : type_width(obj->type);
    if (ix->kind == E_NUMBER && (ix->u.num.value < 0 || ix->u.num.value >= n)) {
        diag_error(C->diag, ix->loc, "index %g is out of range for %s", ix->u.num.value,
                   type_name(obj->type));
        return dep | di;
    }
    set_type(e, is_mat(obj->type) ? mat_column(obj->type) : T_FLOAT);
    return dep | di;
}

static Dep check_vector(Checker *C, Frame *F, Expr *e)
{
    Dep dep = 0;
    bool ok = true;
    for (int i = 0; i < e->u.vec.n; i++) {
        Expr *it = e->u.vec.items[i];
        dep |= check_expr(C, F, it);
        if (it->type == T_ERROR) {
            ok = false;
        } else if (!is_num(it->type)) {
            diag_error(C->diag, it->loc, "a vector item must be a number, found %s",
                       type_name(it->type));
            ok = false;
        } else {
            coerce(it, T_FLOAT);
        }
    }
    if (e->u.vec.n < 2 || e->u.vec.n > 4) {
        diag_error(C->diag, e->loc, "a vector has 2 to 4 items, found %d", e->u.vec.n);
        ok = false;
    }
    set_type(e, ok ? type_vec(e->u.vec.n) : T_ERROR);
    return dep;
}

static bool ends_in_return(const Stmt *s)
{
    if (!s)
        return false;
    switch (s->kind) {
    case S_RETURN: return true;
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n; i++)
            if (ends_in_return(s->u.block.items[i]))
                return true;
        return false;
    case S_IF: return s->u.if_.els && ends_in_return(s->u.if_.then) && ends_in_return(s->u.if_.els);
    default: return false;
    }
}

/* Checks the statements of a function or sdf body in the current block
 * (the parameters' one). */
static void check_body(Checker *C, Frame *F, Stmt *body)
{
    if (!body)
        return;
    if (body->kind != S_BLOCK) {
        check_stmt(C, F, body);
        return;
    }
    for (int i = 0; i < body->u.block.n; i++)
        check_stmt(C, F, body->u.block.items[i]);
}

/* After a body: the return type (declared, or agreed by every return). */
static Type finish_returns(Checker *C, Frame *F, Stmt *body, const char *what, SrcLoc where)
{
    Type t = F->ret;
    if (t == T_VOID) {
        for (int i = 0; i < F->nrets; i++) {
            Type r = F->rets[i]->type;
            if (t == T_VOID) {
                t = r;
                continue;
            }
            /* returns agree up to int -> float, no broadcast */
            Type u = unify(t, r);
            if (u != T_ERROR && is_vec(u) && (is_num(t) || is_num(r)))
                u = T_VOID;
            if (u == T_VOID) {
                diag_error(C->diag, F->rets[i]->loc, "%s returns %s here but %s above", what,
                           type_name(r), type_name(t));
                t = T_ERROR;
                break;
            }
            t = u;
        }
        for (int i = 0; i < F->nrets; i++)
            coerce(F->rets[i], t);
    }
    if (!ends_in_return(body)) {
        SrcLoc loc = body && body->kind == S_BLOCK && body->u.block.close.line > 0
                         ? body->u.block.close : where;
        diag_error(C->diag, loc, "missing return at the end of %s", what);
        if (F->ret == T_VOID)
            t = T_ERROR;
    }
    return t == T_VOID ? T_ERROR : t;
}

static Dep check_sdf(Checker *C, Frame *F, Expr *e)
{
    Frame f = {0};
    f.up = F;
    f.fn = F->fn;
    f.module = F->module;
    f.is_sdf = true;
    f.point = e->u.sdf.param;
    f.base = C->nlocals;
    f.ret = T_FLOAT;
    f.let_order = F->let_order;     /* a top-level literal sees the lets above */
    f.uses = F->uses;
    int saved_depth = C->block_depth++;
    SrcLoc ploc = e->u.sdf.param_loc.line > 0 ? e->u.sdf.param_loc : e->loc;
    declare_local(C, &f, SYM_POINT, e->u.sdf.param, ploc, T_VEC3, DEP_POINT);
    /* the parameters this body's loop bounds depend on, kept for the
     * literal (its own) and for the function (with the rest of its body) */
    Dep outer = F->fn ? F->fn->static_params : 0;
    if (F->fn)
        F->fn->static_params = 0;
    check_body(C, &f, e->u.sdf.body);
    if (F->fn) {
        e->u.sdf.static_params = F->fn->static_params;
        F->fn->static_params |= outer;
    }
    finish_returns(C, &f, e->u.sdf.body, "the sdf body", e->loc);
    C->nlocals = f.base;
    C->block_depth = saved_depth;
    set_type(e, T_SHAPE);
    shape_made(C, F, f.captures, e->loc);
    return f.captures & ~DEP_POINT;
}

/* ---- calls ------------------------------------------------------------- */

typedef struct Arities {
    unsigned mask;              /* bit n: takes n arguments */
    bool fold;                  /* takes 2 or more */
} Arities;

/* "1 or 2", "2 or more"; fold_from: the count a fold starts at. */
static void arities_text(Arities a, int fold_from, char *buf, size_t size)
{
    int list[33], n = 0;
    for (int i = 0; i < 32; i++)
        if ((a.mask & (1u << i)) && !(a.fold && i >= fold_from))
            list[n++] = i;
    size_t len = 0;
    buf[0] = 0;
    for (int i = 0; i < n; i++) {
        const char *sep = i == 0 ? "" : i == n - 1 && !a.fold ? " or " : ", ";
        len += (size_t)snprintf(buf + len, size - len, "%s%d", sep, list[i]);
        if (len >= size)
            return;
    }
    if (a.fold)
        snprintf(buf + len, size - len, "%s%d or more", n ? " or " : "", fold_from);
}

static bool is_fold_fn(Checker *C, Sym *f)
{
    FnDecl *d = f->s.fn;
    if (d->nparams != 2 || d->params[0].type != T_SHAPE || d->params[1].type != T_SHAPE)
        return false;
    if (d->ret == T_SHAPE)
        return true;
    if (d->ret != T_VOID)
        return false;
    if (f->info->state == 0)
        ensure_fn(C, f->info);
    return f->s.type == T_SHAPE;
}

/* The overload of name for nargs arguments; *fold set for the fold-left
 * use; *builtin set when a builtin is chosen. */
static Sym *pick_overload(Checker *C, Binding *b, int lv0, int nargs, bool *fold, Arities *ar)
{
    *fold = false;
    memset(ar, 0, sizeof *ar);
    for (int lv = lv0; lv < LV_COUNT; lv++)
        for (Sym *f = b->fns[lv]; f; f = f->lnext) {
            if (f->s.fn->nparams < 32)
                ar->mask |= 1u << f->s.fn->nparams;
        }
    if (b->builtin) {
        const BuiltinDef *d = builtin_def(b->builtin->s.builtin);
        for (int i = d->min; i <= d->max && i < 32; i++)
            ar->mask |= 1u << i;
    }
    for (int lv = lv0; lv < LV_COUNT; lv++) {
        for (Sym *f = b->fns[lv]; f; f = f->lnext)
            if (f->s.fn->nparams == nargs)
                return f;
    }
    if (b->builtin) {
        const BuiltinDef *d = builtin_def(b->builtin->s.builtin);
        if (nargs >= d->min && nargs <= d->max)
            return b->builtin;
    }
    for (int lv = lv0; lv < LV_COUNT; lv++)
        for (Sym *f = b->fns[lv]; f; f = f->lnext)
            if (is_fold_fn(C, f)) {
                ar->fold = true;
                if (nargs >= 2) {
                    *fold = true;
                    return f;
                }
            }
    return NULL;
}

/* The global function for a shape operator (union, ...). */
static Sym *shape_operator(Checker *C, Frame *F, const char *name, SrcLoc loc)
{
    Binding *b = binding(C, name, false);
    bool fold;
    Arities ar;
    Sym *f = b ? pick_overload(C, b, frame_level(F), 2, &fold, &ar) : NULL;
    if (!f || f->s.kind != SYM_FN) {
        diag_error(C->diag, loc, "this operator on shapes needs the function '%s(a, b)', which is not defined",
                   name);
        return NULL;
    }
    if (f->info->state == 1) {
        diag_error(C->diag, loc, "recursive call of '%s' (GLSL has no recursion)", name);
        return NULL;
    }
    ensure_fn(C, f->info);
    uses_call(C, root_frame(F)->uses, f->info);
    return f;
}

/* How argument i of a call is named: the user counts the arguments of a
 * method call after the '.' (x.f(a) is f(x, a)). */
static const char *arg_name(Checker *C, const Expr *call, int i)
{
    const char *fname = call->u.call.callee->u.name.id;
    if (!call->u.call.method)
        return arena_printf(C->arena, "argument %d of '%s'", i + 1, fname);
    if (i == 0)
        return arena_printf(C->arena, "the value before '.%s'", fname);
    return arena_printf(C->arena, "argument %d of '%s'", i, fname);
}

/* A shape where a number is wanted: min and max of two shapes are their
 * union and intersection; otherwise a shape gives a number when applied. */
static void shape_arg_hint(Checker *C, const Expr *call, const char *fname)
{
    const Expr *callee = call->u.call.callee;
    Expr *const *args = call->u.call.args;
    bool two = call->u.call.nargs == 2 && args[0]->type == T_SHAPE && args[1]->type == T_SHAPE;
    bool min = strcmp(fname, "min") == 0, max = strcmp(fname, "max") == 0;
    if (two && (min || max) && !call->u.call.method)
        diag_fixit(C->diag, callee->loc, (int)strlen(fname), min ? "union" : "intersect",
                   min ? "the union of two shapes; or `a | b`" : "the intersection of two shapes; or `a & b`");
    else
        diag_note(C->diag, callee->loc, "a shape gives a number when applied to a point: `s(p)`");
}

static void arg_error(Checker *C, Expr *arg, int i, const char *fname, const char *want)
{
    const Expr *call = C->call;
    if (call && i < call->u.call.nargs && call->u.call.args[i] == arg) {
        diag_error(C->diag, arg->loc, "%s must be %s, found %s", arg_name(C, call, i), want,
                   type_name(arg->type));
        if (arg->type == T_SHAPE && strstr(want, "float"))
            shape_arg_hint(C, call, fname);
        return;
    }
    diag_error(C->diag, arg->loc, "argument %d of '%s' must be %s, found %s", i + 1, fname, want,
               type_name(arg->type));
}

/* Checks args[i] against type want (with conversions). */
static bool check_arg(Checker *C, Expr *arg, int i, const char *fname, Type want)
{
    if (arg->type == T_ERROR)
        return false;
    if (!coerce(arg, want)) {
        arg_error(C, arg, i, fname, type_name(want));
        return false;
    }
    return true;
}

static Dep check_record(Checker *C, Frame *F, Expr *e, SettingBlock block);

/* genType arguments: kinds 'g' (the common float/vecN type) or 'f' (that
 * type or a float).  Returns the common type or T_ERROR. */
static Type check_gen(Checker *C, Expr **args, int n, const char *kinds, const char *fname)
{
    int width = 1;
    for (int i = 0; i < n; i++) {
        Type t = args[i]->type;
        if (t == T_ERROR)
            return T_ERROR;
        if (!is_num(t) && !is_vec(t)) {
            arg_error(C, args[i], i, fname, "a float or a vector");
            return T_ERROR;
        }
        if (type_width(t) > width)
            width = type_width(t);
    }
    Type g = type_vec(width);
    for (int i = 0; i < n; i++) {
        Type t = args[i]->type;
        if (is_vec(t) && t != g) {
            char want[32];
            snprintf(want, sizeof want, "%s%s", kinds[i] == 'f' ? "float or " : "", type_name(g));
            arg_error(C, args[i], i, fname, want);
            return T_ERROR;
        }
        coerce(args[i], kinds[i] == 'f' && is_num(t) ? T_FLOAT : g);
    }
    return g;
}

static Type check_builtin(Checker *C, Frame *F, Expr *e, Builtin bi, Dep *deps)
{
    Expr **args = e->u.call.args;
    int n = e->u.call.nargs;
    const char *fname = builtin_name(bi);
    Dep all = 0;
    for (int i = 0; i < n; i++)
        all |= deps[i];
    for (int i = 0; i < n; i++)
        if (args[i]->type == T_ERROR && !(bi == B_MATERIAL && i == 1))
            return T_ERROR;
    switch (bi) {
    case B_SIN: case B_COS: case B_TAN: case B_ASIN: case B_ACOS: case B_EXP: case B_LOG:
    case B_EXP2: case B_LOG2: case B_SQRT: case B_INVERSESQRT: case B_ABS: case B_SIGN:
    case B_FLOOR: case B_CEIL: case B_FRACT: case B_ROUND: case B_RADIANS: case B_DEGREES:
    case B_NORMALIZE:
        return check_gen(C, args, n, "g", fname);
    case B_ATAN:
        return check_gen(C, args, n, "gg", fname);
    case B_POW:
    case B_REFLECT:
        return check_gen(C, args, n, "gg", fname);
    case B_MOD:
    case B_MIN:
    case B_MAX:
        return check_gen(C, args, n, "gf", fname);
    case B_CLAMP:
        return check_gen(C, args, n, "gff", fname);
    case B_MIX:
        return check_gen(C, args, n, "ggf", fname);
    case B_STEP:
        return check_gen(C, args, n, "fg", fname);
    case B_SMOOTHSTEP:
        return check_gen(C, args, n, "ffg", fname);
    case B_LENGTH:
        return check_gen(C, args, n, "g", fname) == T_ERROR ? T_ERROR : T_FLOAT;
    case B_DISTANCE:
    case B_DOT:
        return check_gen(C, args, n, "gg", fname) == T_ERROR ? T_ERROR : T_FLOAT;
    case B_CROSS:
        return check_arg(C, args[0], 0, fname, T_VEC3) && check_arg(C, args[1], 1, fname, T_VEC3)
                   ? T_VEC3 : T_ERROR;
    case B_FLOAT:
    case B_INT:
    case B_BOOL:
        if (!is_scalar(args[0]->type)) {
            diag_error(C->diag, args[0]->loc, "'%s' needs a scalar, found %s", fname,
                       type_name(args[0]->type));
            return T_ERROR;
        }
        return bi == B_FLOAT ? T_FLOAT : bi == B_INT ? T_INT : T_BOOL;
    case B_VEC2:
    case B_VEC3:
    case B_VEC4: {
        int want = bi == B_VEC2 ? 2 : bi == B_VEC3 ? 3 : 4, total = 0;
        for (int i = 0; i < n; i++) {
            Type t = args[i]->type;
            if (!is_num(t) && !is_vec(t)) {
                arg_error(C, args[i], i, fname, "a number or a vector");
                return T_ERROR;
            }
            total += type_width(t);
            if (is_num(t))
                coerce(args[i], T_FLOAT);
        }
        if (total != want && !(n == 1 && is_num(args[0]->type))) {
            diag_error(C->diag, e->loc, "'%s' needs %d components, found %d", fname, want, total);
            return T_ERROR;
        }
        return type_vec(want);
    }
    case B_MAT2:
    case B_MAT3: {
        /* mat(s): s on the diagonal; mat(c0, c1, ...): columns; or every
         * component, column by column */
        int dim = bi == B_MAT2 ? 2 : 3, total = 0;
        Type col = bi == B_MAT2 ? T_VEC2 : T_VEC3;
        for (int i = 0; i < n; i++) {
            Type t = args[i]->type;
            if (!is_num(t) && t != col) {
                arg_error(C, args[i], i, fname, bi == B_MAT2 ? "a number or a vec2 column"
                                                            : "a number or a vec3 column");
                return T_ERROR;
            }
            total += type_width(t);
            if (is_num(t))
                coerce(args[i], T_FLOAT);
        }
        if (total != dim * dim && !(n == 1 && is_num(args[0]->type))) {
            diag_error(C->diag, e->loc, "'%s' needs %d components (or %d columns, or one number "
                       "for the diagonal), found %d", fname, dim * dim, dim, total);
            return T_ERROR;
        }
        return bi == B_MAT2 ? T_MAT2 : T_MAT3;
    }
    case B_TRANSPOSE:
        if (!is_mat(args[0]->type)) {
            arg_error(C, args[0], 0, fname, "a mat2 or a mat3");
            return T_ERROR;
        }
        return args[0]->type;
    case B_COLOR:
        if (!check_arg(C, args[0], 0, fname, T_SHAPE) || !check_arg(C, args[1], 1, fname, T_VEC3))
            return T_ERROR;
        if (constant_in_glsl(C, deps[1], args[1]->loc, "a colour"))
            shape_made(C, F, all, e->loc);
        return T_SHAPE;
    case B_MATERIAL:
        if (!check_arg(C, args[0], 0, fname, T_SHAPE))
            return T_ERROR;
        if (args[1]->type != T_RECORD) {
            if (args[1]->type != T_ERROR)
                arg_error(C, args[1], 1, fname, "a record { color: ...; }");
            return T_ERROR;
        }
        if (constant_in_glsl(C, deps[1], args[1]->loc, "a material"))
            shape_made(C, F, all, e->loc);
        return T_SHAPE;
    case B_LIPSCHITZ:
        if (!check_arg(C, args[0], 0, fname, T_SHAPE) || !check_arg(C, args[1], 1, fname, T_FLOAT))
            return T_ERROR;
        if (constant_in_glsl(C, deps[1], args[1]->loc, "a Lipschitz bound"))
            shape_made(C, F, all, e->loc);
        return T_SHAPE;
    case B_EXACT:
    case B_BOUND:
    case B_PRESERVE:
        if (!check_arg(C, args[0], 0, fname, T_SHAPE))
            return T_ERROR;
        shape_made(C, F, all, e->loc);
        return T_SHAPE;
    case B_LIP:
        return check_arg(C, args[0], 0, fname, T_SHAPE) ? T_FLOAT : T_ERROR;
    case B_BOUNDS_LO:
    case B_BOUNDS_HI:
        return check_arg(C, args[0], 0, fname, T_SHAPE) ? T_VEC3 : T_ERROR;
    case B_SOFT:
        return check_arg(C, args[0], 0, fname, T_FLOAT) ? T_SHADOW : T_ERROR;
    case B_REQUIRE:
        if (!check_arg(C, args[0], 0, fname, T_BOOL) || !check_arg(C, args[1], 1, fname, T_STRING))
            return T_ERROR;
        must_be_const(C, F, deps[0], true, args[0]->loc,
                      "the condition of 'require' cannot depend on the point",
                      "in a 'require' condition", NULL);
        return T_VOID;
    case B_HARD:
    case B_TIME:
    case B_NONE:
    case B_COUNT:
        break;
    }
    return T_ERROR;
}

/* s(q): a shape value applied to a point. */
static Dep check_apply(Checker *C, Frame *F, Expr *e, Dep dep)
{
    int n = e->u.call.nargs;
    for (int i = 0; i < n; i++)
        dep |= check_expr(C, F, e->u.call.args[i]);
    set_type(e, T_ERROR);
    if (n != 1) {
        diag_error(C->diag, e->loc, "a shape takes 1 argument (a vec3 point), found %d", n);
        return dep;
    }
    Expr *q = e->u.call.args[0];
    if (q->type == T_ERROR)
        return dep;
    if (!coerce(q, T_VEC3)) {
        diag_error(C->diag, q->loc, "a shape is applied to a vec3, found %s", type_name(q->type));
        return dep;
    }
    set_type(e, T_FLOAT);
    return dep;
}

static Dep check_call_args(Checker *C, Frame *F, Expr *e, Dep *deps, bool record_ok)
{
    Dep all = 0;
    for (int i = 0; i < e->u.call.nargs; i++) {
        Expr *a = e->u.call.args[i];
        if (record_ok && i == 1 && a->kind == E_RECORD)
            deps[i] = check_record(C, F, a, BLOCK_MATERIAL);
        else
            deps[i] = check_expr(C, F, a);
        all |= deps[i];
    }
    return all;
}

/* A call whose callee names a local or a let (`s(p)` with s a shape):
 * true when that decides it (*dep then holds the call's dependence);
 * false when the name also names a function, which the call then means
 * (`length(p)` with a local `length` of type float). */
static bool check_value_call(Checker *C, Frame *F, Expr *e, Dep *deps, Dep *dep)
{
    Expr *callee = e->u.call.callee;
    const char *name = callee->u.name.id;
    Sym *l = find_local(C, F, name, NULL);
    Binding *b0 = binding(C, name, false);
    int lv0 = frame_level(F);
    bool value = l != NULL;
    for (int lv = lv0; !value && b0 && lv < LV_COUNT; lv++) {
        if (b0->value[lv])
            value = true;
        if (b0->fns[lv])
            break;
    }
    if (!value)
        return false;
    Dep dc = check_expr(C, F, callee);
    if (callee->type == T_ERROR) {
        check_call_args(C, F, e, deps, false);
        set_type(e, T_ERROR);
        *dep = dc;
        return true;
    }
    if (callee->type == T_SHAPE) {
        *dep = check_apply(C, F, e, dc);
        return true;
    }
    /* a local or let that is not a shape hides no function of the same
     * name: length(p) still calls length */
    bool has_fn = b0 && (b0->fns[LV_STD] || (lv0 == LV_USER && b0->fns[LV_USER]) ||
                         (b0->builtin && builtin_def(b0->builtin->s.builtin)->max >= 0));
    if (!has_fn) {
        check_call_args(C, F, e, deps, false);
        diag_error(C->diag, callee->loc, "'%s' is %s %s, not a function or a shape", name,
                   callee->type == T_INT ? "an" : "a", type_name(callee->type));
        set_type(e, T_ERROR);
        *dep = dc;
        return true;
    }
    callee->u.name.sym = NULL;
    set_type(callee, T_VOID);
    return false;
}

/* "argument 2 of 'f' depends on the point 'p', but 'f' uses parameter 'n'
 * as a loop bound, which must be a constant". */
static const char *param_const_msg(Checker *C, Frame *F, const Expr *call, int i, const char *param,
                                   Dep dep, const char *what, const char *rule)
{
    const char *fname = call->u.call.callee->u.name.id;
    char why[80];
    if (dep & DEP_POINT)
        snprintf(why, sizeof why, "depends on the point '%s'", point_name(F));
    else
        snprintf(why, sizeof why, "depends on a var");
    return arena_printf(C->arena, "%s %s, but '%s' uses parameter '%s' %s, which %s",
                        arg_name(C, call, i), why, fname, param, what, rule);
}

/* The note at the use that made a parameter need a constant. */
static void param_use_note(Checker *C, const char *param, const ParamUse *use)
{
    if (!use || use->loc.line == 0)
        return;
    if (use->via)
        diag_note(C->diag, use->loc, "'%s' is passed to '%s' here, which uses it %s", param, use->via,
                  use->what);
    else
        diag_note(C->diag, use->loc, "'%s' is used %s here", param, use->what);
}

/* A call of the user or stdlib function f (fold: a two-shape function
 * folded over more arguments): no recursion, the argument types, and
 * what the callee needs constant, checked with this call's arguments (one
 * error per call).  Sets e's type. */
static void check_fn_call(Checker *C, Frame *F, Expr *e, Sym *f, bool fold, const Dep *deps)
{
    Expr *callee = e->u.call.callee;
    const char *name = callee->u.name.id;
    int n = e->u.call.nargs;
    FnInfo *fi = f->info;
    if (fi->state == 1) {
        diag_error(C->diag, callee->loc, "recursive call of '%s' (GLSL has no recursion)", name);
        set_type(e, f->s.fn->ret != T_VOID ? f->s.fn->ret : T_ERROR);
        return;
    }
    ensure_fn(C, fi);
    uses_call(C, root_frame(F)->uses, fi);
    FnDecl *d = f->s.fn;
    bool ok = true;
    for (int i = 0; i < n; i++) {
        Type want = fold ? T_SHAPE : d->params[i].type;
        if (!check_arg(C, e->u.call.args[i], i, name, want))
            ok = false;
    }
    if (!ok)
        return;
    bool makes_shape = f->s.type == T_SHAPE;
    for (int i = 0; i < n; i++) {
        int pi = fold ? (i == 0 ? 0 : 1) : i;
        Expr *a = e->u.call.args[i];
        if ((fi->choice_params & DEP_PARAM(pi)) && (deps[i] & DEP_TIME)) {
            diag_error(C->diag, a->loc, "'%s' chooses a shape by its parameter '%s', and this "
                       "argument depends on 'time' (GLSL knows it only when the shader runs)",
                       name, d->params[pi].name);
            break;
        }
        if ((makes_shape || (fi->shape_params & DEP_PARAM(pi))) && !shape_made(C, F, deps[i], a->loc))
            break;
        if (fi->loop_params & DEP_PARAM(pi)) {
            const ParamUse *use = fi->loop_at ? &fi->loop_at[pi] : NULL;
            const char *what = use && use->what ? use->what : "as a loop bound or an index";
            if (!must_be_const(C, F, deps[i], false, a->loc,
                               param_const_msg(C, F, e, i, d->params[pi].name, deps[i], what,
                                               "must be a constant"),
                               what, name)) {
                param_use_note(C, d->params[pi].name, use);
                break;
            }
            if ((fi->static_params & DEP_PARAM(pi)) && F->fn && !makes_shape)
                F->fn->static_params |= deps[i] & DEP_PARAMS;
        }
        if (fi->const_params & DEP_PARAM(pi)) {
            const ParamUse *use = fi->const_at ? &fi->const_at[pi] : NULL;
            const char *what = use && use->what ? use->what : "in a 'require' condition";
            if (!must_be_const(C, F, deps[i], true, a->loc,
                               param_const_msg(C, F, e, i, d->params[pi].name, deps[i], what,
                                               "cannot depend on the point"),
                               what, name)) {
                param_use_note(C, d->params[pi].name, use);
                break;
            }
        }
    }
    set_type(e, f->s.type == T_VOID ? T_ERROR : f->s.type);
}

/* "f(a: float, b: vec3)" */
static const char *signature(Checker *C, const FnDecl *d)
{
    char buf[256];
    size_t len = (size_t)snprintf(buf, sizeof buf, "%s(", d->name);
    for (int i = 0; i < d->nparams && len < sizeof buf; i++)
        len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s: %s", i ? ", " : "",
                                d->params[i].name, type_name(d->params[i].type));
    if (len < sizeof buf)
        snprintf(buf + len, sizeof buf - len, ")");
    return arena_strdup(C->arena, buf);
}

static const char *with_article(Checker *C, Type t)
{
    return arena_printf(C->arena, "%s %s", t == T_INT ? "an" : "a", type_name(t));
}

/* The explicit arguments of call e as written, split at the commas of its
 * list (skip: those before the '.' of a method call): start and length of
 * each, trimmed.  False unless the list is on one line, with n pieces. */
static bool arg_texts(Checker *C, const Expr *e, const char **start, int *len, int n)
{
    const Expr *callee = e->u.call.callee;
    const char *at = diag_source_at(C->diag, callee->loc);
    const char *close = diag_source_at(C->diag, e->u.call.close);
    if (!at || !close || callee->loc.line != e->u.call.close.line || close <= at)
        return false;
    const char *q = at + strlen(callee->u.name.id);
    while (q < close && (*q == ' ' || *q == '\t'))
        q++;
    if (q >= close || *q != '(')
        return false;
    int got = 0, depth = 0;
    const char *piece = q + 1;
    for (const char *c = q + 1; c <= close; c++) {
        if (c < close && (*c == '(' || *c == '[' || *c == '{'))
            depth++;
        else if (c < close && (*c == ')' || *c == ']' || *c == '}'))
            depth--;
        else if (c == close || (*c == ',' && depth == 0)) {
            const char *a = piece, *b = c;
            while (a < b && (*a == ' ' || *a == '\t'))
                a++;
            while (b > a && (b[-1] == ' ' || b[-1] == '\t'))
                b--;
            if (got == n || a == b)
                return false;
            start[got] = a;
            len[got++] = (int)(b - a);
            piece = c + 1;
        }
    }
    return got == n;
}

/* N numbers written where f wants one vecN: the vector literal of them. */
static void vector_fixit(Checker *C, const Expr *e, const FnDecl *d, int skip)
{
    int m = e->u.call.nargs - skip, k = d->nparams - skip;
    int N = m - k + 1;
    if (m <= k || N > 4 || m > 16)
        return;
    for (int j = 0; j < k; j++) {
        if (d->params[skip + j].type != type_vec(N))
            continue;
        bool numbers = true;
        for (int t = 0; t < N; t++)
            numbers = numbers && is_num(e->u.call.args[skip + j + t]->type);
        const char *start[16];
        int len[16];
        if (!numbers || !arg_texts(C, e, start, len, m))
            return;
        char text[256];
        size_t n = 0;
        for (int t = 0; t < N && n < sizeof text; t++)
            n += (size_t)snprintf(text + n, sizeof text - n, "%s%.*s", t ? ", " : "[",
                                  len[j + t], start[j + t]);
        if (n + 2 > sizeof text)
            return;
        snprintf(text + n, sizeof text - n, "]");
        const char *line = diag_source_at(C->diag, e->u.call.callee->loc);
        SrcLoc loc = e->u.call.callee->loc;
        loc.col += (int)(start[j] - line);
        diag_fixit(C->diag, loc, (int)(start[j + N - 1] + len[j + N - 1] - start[j]), text,
                   arena_printf(C->arena, "one %s", type_name(type_vec(N))));
        return;
    }
}

/* The builtins on shapes and checks, as if declared in the language (their
 * types are fixed), for the messages about calls; NULL for the others. */
static const FnDecl *builtin_decl(Checker *C, Builtin bi)
{
    static const struct { Builtin bi; int n; Param params[2]; } decls[] = {
        {B_COLOR, 2, {{"s", {0}, T_SHAPE, NULL}, {"rgb", {0}, T_VEC3, NULL}}},
        {B_MATERIAL, 2, {{"s", {0}, T_SHAPE, NULL}, {"r", {0}, T_RECORD, NULL}}},
        {B_LIPSCHITZ, 2, {{"s", {0}, T_SHAPE, NULL}, {"L", {0}, T_FLOAT, NULL}}},
        {B_EXACT, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_BOUND, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_PRESERVE, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_LIP, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_BOUNDS_LO, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_BOUNDS_HI, 1, {{"s", {0}, T_SHAPE, NULL}}},
        {B_SOFT, 1, {{"k", {0}, T_FLOAT, NULL}}},
        {B_REQUIRE, 2, {{"cond", {0}, T_BOOL, NULL}, {"message", {0}, T_STRING, NULL}}},
    };
    for (size_t i = 0; i < sizeof decls / sizeof *decls; i++)
        if (decls[i].bi == bi) {
            FnDecl *d = arena_alloc(C->arena, sizeof *d);
            d->name = builtin_name(bi);
            d->params = (Param *)decls[i].params;
            d->nparams = decls[i].n;
            return d;
        }
    return NULL;
}

/* A call with no overload of its count: "'translate' takes 1 argument (a
 * vec3), found 3", counted as the user wrote them (the value before the '.'
 * of a method call is not one); the signatures in a note, and the vector
 * literal when numbers stand where a vector goes. */
static void arity_error(Checker *C, Frame *F, const Expr *e, Binding *b, Arities ar)
{
    const char *name = e->u.call.callee->u.name.id;
    int skip = e->u.call.method ? 1 : 0;
    Arities shown = {ar.mask >> skip, ar.fold};
    if (shown.mask == 0 && !shown.fold)
        skip = 0, shown = ar;           /* nothing takes a value before the '.' */
    char list[96];
    arities_text(shown, 2 - skip, list, sizeof list);
    const FnDecl *decls[8], *only = NULL;
    int overloads = 0;
    for (int lv = frame_level(F); lv < LV_COUNT; lv++)
        for (Sym *f = b->fns[lv]; f && overloads < 8; f = f->lnext)
            decls[overloads++] = f->s.fn;
    const FnDecl *bd = b->builtin ? builtin_decl(C, b->builtin->s.builtin) : NULL;
    bool other_builtin = b->builtin && !bd;     /* a builtin of no fixed types */
    if (bd && overloads < 8)
        decls[overloads++] = bd;
    if (overloads == 1 && !other_builtin)
        only = decls[0];
    char sigs[400] = "";
    size_t len = 0;
    for (int i = 0; i < overloads && len < sizeof sigs; i++)
        len += (size_t)snprintf(sigs + len, sizeof sigs - len, "%s%s",
                                i == 0 ? "" : i == overloads - 1 && !other_builtin ? " and " : ", ",
                                signature(C, decls[i]));
    char types[128] = "";
    if (only && !ar.fold && only->nparams > skip) {
        size_t t = (size_t)snprintf(types, sizeof types, " (");
        for (int i = skip; i < only->nparams && t < sizeof types; i++)
            t += (size_t)snprintf(types + t, sizeof types - t, "%s%s",
                                  i == skip ? "" : i == only->nparams - 1 ? " and " : ", ",
                                  with_article(C, only->params[i].type));
        if (t < sizeof types)
            snprintf(types + t, sizeof types - t, ")");
    }
    bool one = !shown.fold && shown.mask == 2;
    diag_error(C->diag, e->u.call.callee->loc, "'%s' takes %s argument%s%s, found %d", name, list,
               one ? "" : "s", types, e->u.call.nargs - skip);
    if (overloads == 0)
        return;
    if (other_builtin)
        diag_note(C->diag, e->u.call.callee->loc, "'%s' is declared %s, and as a builtin", name, sigs);
    else
        diag_note(C->diag, e->u.call.callee->loc, "'%s' is declared %s", name, sigs);
    if (only && !ar.fold)
        vector_fixit(C, e, only, skip);
}

static Dep check_call(Checker *C, Frame *F, Expr *e)
{
    Expr *callee = e->u.call.callee;
    int n = e->u.call.nargs;
    Dep *deps = arena_alloc(C->arena, sizeof(Dep) * (size_t)(n + 1));
    e->u.call.fn = NULL;
    if (callee->kind != E_NAME) {
        Dep dc = check_expr(C, F, callee);
        if (callee->type == T_SHAPE)
            return check_apply(C, F, e, dc);
        Dep all = check_call_args(C, F, e, deps, false);
        if (callee->type != T_ERROR)
            diag_error(C->diag, e->loc, "cannot call %s: only functions and shapes take arguments",
                       type_name(callee->type));
        set_type(e, T_ERROR);
        return dc | all;
    }
    const char *name = callee->u.name.id;
    set_type(callee, T_VOID);
    Dep decided;
    if (!e->u.call.method && check_value_call(C, F, e, deps, &decided))
        return decided;
    Binding *b = binding(C, name, false);
    Dep all = check_call_args(C, F, e, deps, true);
    set_type(e, T_ERROR);
    if (!b || (!b->fns[LV_USER] && !b->fns[LV_STD] && !b->builtin) ||
        (frame_level(F) == LV_STD && !b->fns[LV_STD] && !b->builtin)) {
        unknown_name(C, F, name, callee->loc);
        return all;
    }
    bool fold;
    Arities ar;
    Sym *f = pick_overload(C, b, frame_level(F), n, &fold, &ar);
    if (!f && ar.mask == 0 && !ar.fold) {
        diag_error(C->diag, callee->loc, "'%s' is not a function", name);
        return all;
    }
    if (!f) {
        arity_error(C, F, e, b, ar);
        return all;
    }
    callee->u.name.sym = &f->s;
    e->u.call.fn = &f->s;
    for (int i = 0; i < n; i++)
        if (e->u.call.args[i]->kind == E_RECORD &&
            !(f->s.kind == SYM_BUILTIN && f->s.builtin == B_MATERIAL && i == 1)) {
            diag_error(C->diag, e->u.call.args[i]->loc,
                       "a record can only be the second argument of 'material'");
            return all;
        }
    Expr *outer = C->call;
    C->call = e;
    if (f->s.kind == SYM_BUILTIN)
        set_type(e, check_builtin(C, F, e, f->s.builtin, deps));
    else
        check_fn_call(C, F, e, f, fold, deps);
    C->call = outer;
    if (f->s.kind == SYM_FN && f->info && f->info->reads_time)
        all |= reads_time(F, DEP_TIME);
    return all;
}

/* Fields `name: value;` checked against a table: unknown names (with the
 * nearest known one), a name given twice, the value's type.  A block
 * (camera, light, render) names itself in the "twice" message, skips the
 * type of a repeated field and wants a value; a record keeps checking. */
static bool value_ok(Checker *C, Expr *e, const char *what);

static Dep check_field_list(Checker *C, Frame *F, Field *fields, int n, SettingBlock block,
                            bool is_block)
{
    Dep dep = 0;
    const char *what = setting_block_name(block);
    for (int i = 0; i < n; i++) {
        Field *fl = &fields[i];
        dep |= check_expr(C, F, fl->value);
        const SettingDef *d = setting_find(block, fl->name);
        if (!d) {
            const SettingDef *near = setting_suggest(block, fl->name);
            if (near)
                diag_error(C->diag, fl->loc, "unknown field '%s' in %s; did you mean '%s'?",
                           fl->name, what, near->name);
            else
                diag_error(C->diag, fl->loc, "unknown field '%s' in %s", fl->name, what);
            char names[256];
            setting_names(block, names, sizeof names);
            diag_note(C->diag, fl->loc, "the fields of %s: %s", what, names);
            continue;
        }
        bool twice = false;
        for (int j = 0; j < i && !twice; j++)
            if (strcmp(fields[j].name, fl->name) == 0) {
                if (is_block)
                    diag_error(C->diag, fl->loc, "field '%s' is given twice in %s", fl->name, what);
                else
                    diag_error(C->diag, fl->loc, "field '%s' is given twice", fl->name);
                diag_note(C->diag, fields[j].loc, "the first '%s' is here", fl->name);
                twice = true;
            }
        if (is_block && (twice || !value_ok(C, fl->value, "the value")))
            continue;
        if (!coerce(fl->value, d->type))
            diag_error(C->diag, fl->value->loc, "field '%s' of %s must be %s, found %s", fl->name,
                       what, type_name(d->type), type_name(fl->value->type));
    }
    return dep;
}

/* { name: value; ... } checked against a table of fields. */
static Dep check_record(Checker *C, Frame *F, Expr *e, SettingBlock block)
{
    Dep dep = check_field_list(C, F, e->u.record.fields, e->u.record.n, block, false);
    set_type(e, T_RECORD);
    return dep;
}

static Dep check_expr(Checker *C, Frame *F, Expr *e)
{
    switch (e->kind) {
    case E_NUMBER:
        set_type(e, e->u.num.is_int ? T_INT : T_FLOAT);
        return 0;
    case E_BOOL:
        set_type(e, T_BOOL);
        return 0;
    case E_STRING:
        set_type(e, T_STRING);
        return 0;
    case E_NAME: return check_name(C, F, e);
    case E_VECTOR: return check_vector(C, F, e);
    case E_UNARY: return check_unary(C, F, e);
    case E_BINARY: return check_binary(C, F, e);
    case E_TERNARY: return check_ternary(C, F, e);
    case E_CALL: return check_call(C, F, e);
    case E_MEMBER: return check_member(C, F, e);
    case E_INDEX: return check_index(C, F, e);
    case E_SDF: return check_sdf(C, F, e);
    case E_RECORD: {
        diag_error(C->diag, e->loc, "a record can only be the second argument of 'material'");
        Dep d = check_record(C, F, e, BLOCK_MATERIAL);
        set_type(e, T_ERROR);
        return d;
    }
    }
    set_type(e, T_ERROR);
    return 0;
}

/* A value that must be an ordinary value (not a record, not void). */
static bool value_ok(Checker *C, Expr *e, const char *what)
{
    if (e->type == T_VOID) {
        diag_error(C->diag, e->loc, "%s has no value", what);
        e->type = T_ERROR;
        return false;
    }
    if (e->type == T_STRING) {
        diag_error(C->diag, e->loc, "a string can only be a path or a message");
        e->type = T_ERROR;
        return false;
    }
    return true;
}

/* ---- statements -------------------------------------------------------- */

static void check_let_stmt(Checker *C, Frame *F, Stmt *s)
{
    bool is_var = s->kind == S_VAR;
    Expr *init = s->u.let.init;
    Dep dep = check_expr(C, F, init);
    value_ok(C, init, "the initializer");
    Type t = init->type;
    if (s->u.let.decl != T_VOID) {
        if (!coerce(init, s->u.let.decl))
            diag_error(C->diag, init->loc, "'%s' is declared %s, found %s", s->u.let.name,
                       type_name(s->u.let.decl), type_name(init->type));
        t = s->u.let.decl;
    }
    SrcLoc loc = s->u.let.name_loc.line > 0 ? s->u.let.name_loc : s->loc;
    Sym *sym = declare_local(C, F, is_var ? SYM_VAR : SYM_LOCAL, s->u.let.name, loc, t,
                             dep | (is_var ? DEP_VAR : 0));
    s->u.let.sym = &sym->s;
}

static const char *assign_what(SymKind k)
{
    switch (k) {
    case SYM_GLOBAL:
    case SYM_LOCAL: return "it is a let binding";
    case SYM_PARAM: return "it is a parameter";
    case SYM_LOOP: return "it is a loop counter";
    case SYM_POINT: return "it is the point of an sdf literal";
    default: return "it is not a variable";
    }
}

static void check_assign(Checker *C, Frame *F, Stmt *s)
{
    Expr *target = s->u.assign.target, *value = s->u.assign.value;
    Expr *base = target->kind == E_MEMBER ? target->u.member.obj : target;
    Dep dv = check_expr(C, F, value);
    value_ok(C, value, "the value");
    if (base->kind != E_NAME) {
        diag_error(C->diag, target->loc, "cannot assign to this expression");
        return;
    }
    const char *name = base->u.name.id;
    int idx;
    Sym *v = find_local(C, F, name, &idx);
    if (!v) {
        check_expr(C, F, base);
        if (base->type != T_ERROR && base->u.name.sym)
            diag_error(C->diag, base->loc, "cannot assign to '%s': %s", name,
                       assign_what(base->u.name.sym->kind));
        return;
    }
    base->u.name.sym = &v->s;
    set_type(base, v->s.type);
    if (v->s.kind != SYM_VAR) {
        diag_error(C->diag, base->loc, "cannot assign to '%s': %s", name, assign_what(v->s.kind));
        return;
    }
    if (captured_by_sdf(F, idx)) {
        diag_error(C->diag, base->loc,
                   "cannot assign to '%s' inside an sdf literal: the shape captured its value", name);
        return;
    }
    Type tt = v->s.type;
    if (target->kind == E_MEMBER) {
        SrcLoc loc = target->u.member.name_loc.line > 0 ? target->u.member.name_loc : target->loc;
        tt = swizzle_type(C, v->s.type, target->u.member.name, loc, true);
        set_type(target, tt);
    }
    if (tt == T_ERROR || value->type == T_ERROR)
        return;
    int op = s->u.assign.op;
    if (op != '=' && (is_mat(tt) || is_mat(value->type))) {
        int bop = op == '+' ? OP_ADD : op == '-' ? OP_SUB : op == '*' ? OP_MUL : OP_DIV;
        Type r = mat_arith_type(bop, tt, value->type);
        if (r != tt) {
            char buf[160];
            diag_error(C->diag, s->loc, "%s", arith_verb(op, tt, value->type, buf, sizeof buf));
            return;
        }
        coerce(value, is_num(value->type) ? T_FLOAT : value->type);
    } else if (op != '=') {
        Type r = arith_type(tt, value->type);
        if (tt == T_SHAPE || value->type == T_SHAPE || r == T_VOID) {
            char buf[160];
            diag_error(C->diag, s->loc, "%s", arith_verb(op, tt, value->type, buf, sizeof buf));
            return;
        }
        if (!convertible(r, tt)) {
            diag_error(C->diag, value->loc, "cannot assign %s to '%s' (%s)", type_name(r), name,
                       type_name(tt));
            return;
        }
        coerce(value, is_vec(r) && is_num(value->type) ? r : is_vec(r) ? value->type
                      : r == T_INT ? T_INT : T_FLOAT);
    } else if (!coerce(value, tt)) {
        diag_error(C->diag, value->loc, "cannot assign %s to '%s' (%s)", type_name(value->type),
                   name, type_name(tt));
        return;
    }
    v->dep |= dv | F->control;
    if (tt == T_SHAPE && shape_chosen(C, F, F->control, s->loc))
        shape_made(C, F, dv, s->loc);
}

static void check_block(Checker *C, Frame *F, Stmt *s)
{
    int mark = C->nlocals;
    C->block_depth++;
    if (s->kind == S_BLOCK) {
        for (int i = 0; i < s->u.block.n; i++)
            check_stmt(C, F, s->u.block.items[i]);
    } else {
        check_stmt(C, F, s);
    }
    C->block_depth--;
    C->nlocals = mark;
}

static void check_for(Checker *C, Frame *F, Stmt *s)
{
    Expr *lo = s->u.for_.lo, *hi = s->u.for_.hi;
    Dep dep = 0;
    Expr *bounds[2] = {lo, hi};
    for (int i = 0; i < 2; i++) {
        Expr *b = bounds[i];
        Dep d = check_expr(C, F, b);
        if (b->type != T_ERROR && b->type != T_INT) {
            diag_error(C->diag, b->loc, "loop bound must be int, found %s", type_name(b->type));
            continue;
        }
        if (b->type == T_INT &&
            must_be_const(C, F, d, false, b->loc, "loop bound must be a constant", "as a loop bound",
                          NULL) &&
            F->fn)
            F->fn->static_params |= d & DEP_PARAMS;
        dep |= d;
    }
    int mark = C->nlocals;
    C->block_depth++;
    SrcLoc vloc = s->u.for_.var_loc.line > 0 ? s->u.for_.var_loc : s->loc;
    Sym *i = declare_local(C, F, SYM_LOOP, s->u.for_.var, vloc, T_INT,
                           dep & ~(DEP_POINT | DEP_VAR));
    s->u.for_.sym = &i->s;
    F->loops++;
    check_block(C, F, s->u.for_.body);
    F->loops--;
    C->block_depth--;
    C->nlocals = mark;
}

static void check_stmt(Checker *C, Frame *F, Stmt *s)
{
    switch (s->kind) {
    case S_BLOCK:
        check_block(C, F, s);
        break;
    case S_LET:
    case S_VAR:
        check_let_stmt(C, F, s);
        break;
    case S_ASSIGN:
        check_assign(C, F, s);
        break;
    case S_IF: {
        Expr *c = s->u.if_.cond;
        Dep d = check_expr(C, F, c);
        if (c->type != T_ERROR && c->type != T_BOOL)
            diag_error(C->diag, c->loc, "condition of 'if' must be bool, found %s",
                       type_name(c->type));
        Dep saved = F->control;
        F->control |= d;
        check_block(C, F, s->u.if_.then);
        if (s->u.if_.els)
            check_block(C, F, s->u.if_.els);
        F->control = saved;
        break;
    }
    case S_FOR:
        check_for(C, F, s);
        break;
    case S_BREAK:
    case S_CONTINUE:
        if (F->loops == 0)
            diag_error(C->diag, s->loc, "'%s' outside a loop",
                       s->kind == S_BREAK ? "break" : "continue");
        break;
    case S_RETURN: {
        Expr *r = s->u.ret;
        if (!r) {
            diag_error(C->diag, s->loc, "'return' needs a value");
            break;
        }
        check_expr(C, F, r);
        value_ok(C, r, "the returned expression");
        if (F->ret != T_VOID && !coerce(r, F->ret)) {
            if (F->is_sdf)
                diag_error(C->diag, r->loc, "an sdf body must return float, found %s",
                           type_name(r->type));
            else
                diag_error(C->diag, r->loc, "'%s' returns %s, found %s", F->fn->decl->name,
                           type_name(F->ret), type_name(r->type));
        }
        ARRAY_PUSH(C->arena, F->rets, F->nrets, F->caprets, r);
        if (r->type == T_SHAPE)
            shape_chosen(C, F, F->control, r->loc);
        break;
    }
    case S_EXPR:
        check_expr(C, F, s->u.expr);
        break;
    }
}

/* ---- functions and top-level lets -------------------------------------- */

static void check_fn(Checker *C, FnInfo *fi)
{
    FnDecl *d = fi->decl;
    fi->state = 1;
    Frame f = {0};
    f.fn = fi;
    f.module = d->module;
    f.base = C->nlocals;
    f.ret = d->ret;
    f.let_order = INT_MAX;
    f.uses = &fi->uses;
    int saved_depth = C->block_depth;
    C->block_depth = 0;
    for (int i = 0; i < d->nparams; i++) {
        Param *p = &d->params[i];
        Sym *s = declare_local(C, &f, SYM_PARAM, p->name, p->loc, p->type, DEP_PARAM(i));
        p->sym = &s->s;
    }
    check_body(C, &f, d->body);
    char what[160];
    snprintf(what, sizeof what, "'%s'", d->name);
    Type t = finish_returns(C, &f, d->body, what, d->loc);
    fi->sym->s.reads_time = fi->reads_time;
    fi->sym->s.type = t;
    C->nlocals = f.base;
    C->block_depth = saved_depth;
    fi->state = 2;
}

static void ensure_fn(Checker *C, FnInfo *fi)
{
    if (fi->state == 0)
        check_fn(C, fi);
}

bool sema_literal_param_static(const Expr *sdf, int param)
{
    return sdf && sdf->kind == E_SDF && param >= 0 && (sdf->u.sdf.static_params & DEP_PARAM(param));
}

bool sema_param_static(const FnDecl *fn, int param)
{
    const Sym *f = fn && fn->sym ? (const Sym *)fn->sym : NULL;
    return f && f->info && param >= 0 && (f->info->static_params & DEP_PARAM(param));
}

/* A top-level let's initializer, checked in a frame of its own. */
static void check_global_let(Checker *C, Sym *g)
{
    Item *it = g->s.item;
    g->state = 1;
    Frame f = {0};
    f.module = g->module;
    f.base = C->nlocals;
    f.ret = T_VOID;
    f.let_order = g->order;
    f.uses = g->uses;
    int saved_depth = C->block_depth;
    C->block_depth = 0;
    Expr *init = it->u.let.init;
    g->dep = check_expr(C, &f, init) & DEP_TIME;
    g->s.reads_time = g->dep != 0;
    value_ok(C, init, "the initializer");
    Type t = init->type;
    if (it->u.let.decl != T_VOID) {
        if (!coerce(init, it->u.let.decl))
            diag_error(C->diag, init->loc, "'%s' is declared %s, found %s", it->u.let.name,
                       type_name(it->u.let.decl), type_name(init->type));
        t = it->u.let.decl;
    } else if (t == T_SHADOW) {
        /* fine: a shadow value for a light */
    }
    g->s.type = t;
    C->nlocals = f.base;
    C->block_depth = saved_depth;
    g->state = 2;
}

static void ensure_let(Checker *C, Sym *g)
{
    if (g->state == 0)
        check_global_let(C, g);
}

/* ---- unknown names ----------------------------------------------------- */

static void unknown_name(Checker *C, Frame *F, const char *name, SrcLoc loc)
{
    Frame *root = root_frame(F);
    for (int i = 0; i < root->nunknown; i++)
        if (strcmp(root->unknown[i], name) == 0)
            return;
    ARRAY_PUSH(C->arena, root->unknown, root->nunknown, root->capunknown, name);
    int cap = C->count + C->nlocals + 1;
    const char **cands = arena_alloc(C->arena, sizeof(char *) * (size_t)cap);
    int n = 0;
    int lo = root_frame(F)->base;
    for (int i = lo; i < C->nlocals; i++)
        cands[n++] = C->locals[i].name;
    int lv0 = frame_level(F);
    for (int i = 0; i < C->cap; i++) {
        Binding *b = C->table[i];
        if (!b)
            continue;
        bool vis = b->builtin != NULL;
        for (int lv = lv0; lv < LV_COUNT; lv++)
            vis = vis || b->value[lv] || b->fns[lv];
        if (vis)
            cands[n++] = b->name;
    }
    const char *near = diag_nearest(name, cands, n);
    if (near)
        diag_error(C->diag, loc, "unknown name '%s'; did you mean '%s'?", name, near);
    else
        diag_error(C->diag, loc, "unknown name '%s'", name);
}

/* ---- registration of top-level names ----------------------------------- */

static SrcLoc item_name_loc(const Item *it)
{
    if (it->kind == I_LET)
        return it->u.let.name_loc.line > 0 ? it->u.let.name_loc : it->loc;
    return it->u.fn->loc.line > 0 ? it->u.fn->loc : it->loc;
}

static void duplicate(Checker *C, const char *name, SrcLoc loc, SrcLoc first, const char *extra)
{
    diag_error(C->diag, loc, "'%s'%s is already defined", name, extra);
    diag_note(C->diag, first, "the first definition of '%s' is here", name);
}

/* Enters a let or fn item of module m; replace (REPL) drops an earlier
 * user definition of the same kind instead of reporting it. */
/* Before an overload is appended to a chain that holds symbols of a shared
 * prelude (a stdlib module overloading a prelude name), the binding gets
 * copies of them to link on, so that the prelude itself never changes.  A
 * copy keeps the original's FnInfo (its checked body). */
static void unshare_chain(Checker *C, Sym **link)
{
    for (; *link; link = &(*link)->lnext)
        if ((*link)->shared) {
            Sym *copy = arena_alloc(C->arena, sizeof *copy);
            *copy = **link;
            copy->shared = false;
            *link = copy;
        }
}

static Sym *register_item(Checker *C, Module *m, Item *it, bool replace)
{
    int lv = m->is_stdlib ? LV_STD : LV_USER;
    Program *P = C->prog;
    if (it->kind == I_LET) {
        const char *name = it->u.let.name;
        Binding *b = binding(C, name, true);
        SrcLoc loc = item_name_loc(it);
        if (!replace && b->value[lv]) {
            duplicate(C, name, loc, b->value[lv]->s.loc, "");
            return NULL;
        }
        if (!replace && b->fns[lv]) {
            duplicate(C, name, loc, b->fns[lv]->s.loc, "");
            return NULL;
        }
        Sym *g = new_sym(C, SYM_GLOBAL, name, loc, it->u.let.decl);
        g->level = lv;
        g->order = C->order++;
        g->s.index = g->order;
        g->s.item = it;
        g->module = m;
        g->uses = arena_alloc(C->arena, sizeof(Uses));
        it->u.let.sym = &g->s;
        if (replace)
            b->fns[lv] = NULL;
        b->value[lv] = g;
        relink(b);
        ARRAY_PUSH(C->arena, P->globals, P->nglobals, C->capglobals, &g->s);
        return g;
    }
    FnDecl *d = it->u.fn;
    d->module = m;
    Binding *b = binding(C, d->name, true);
    SrcLoc loc = item_name_loc(it);
    if (b->value[lv]) {
        if (!replace) {
            duplicate(C, d->name, loc, b->value[lv]->s.loc, "");
            return NULL;
        }
        b->value[lv] = NULL;
    }
    unshare_chain(C, &b->fns[lv]);
    Sym **link = &b->fns[lv];
    for (; *link; link = &(*link)->lnext)
        if ((*link)->s.fn->nparams == d->nparams) {
            if (!replace) {
                char extra[64];
                snprintf(extra, sizeof extra, " with %d parameter%s", d->nparams,
                         plural(d->nparams));
                duplicate(C, d->name, loc, (*link)->s.loc, extra);
                return NULL;
            }
            *link = (*link)->lnext;
            break;
        }
    Sym *f = new_sym(C, SYM_FN, d->name, loc, d->ret);
    f->level = lv;
    f->order = C->order++;
    f->s.fn = d;
    f->module = m;
    f->info = arena_alloc(C->arena, sizeof(FnInfo));
    f->info->sym = f;
    f->info->decl = d;
    d->sym = &f->s;
    /* append, so that overloads keep their source order */
    Sym **tail = &b->fns[lv];
    while (*tail)
        tail = &(*tail)->lnext;
    *tail = f;
    relink(b);
    ARRAY_PUSH(C->arena, P->globals, P->nglobals, C->capglobals, &f->s);
    return f;
}

/* ---- camera, light, render and scene items ----------------------------- */

static void top_frame(Frame *f, Module *m)
{
    memset(f, 0, sizeof *f);
    f->module = m;
    f->let_order = INT_MAX;
    f->ret = T_VOID;
}

static void check_fields(Checker *C, Frame *F, Item *it, SettingBlock block)
{
    check_field_list(C, F, it->u.block.fields, it->u.block.n, block, true);
}

static const Field *find_field(const Item *it, const char *name)
{
    for (int i = 0; i < it->u.block.n; i++)
        if (strcmp(it->u.block.fields[i].name, name) == 0)
            return &it->u.block.fields[i];
    return NULL;
}

/* A camera, light or render block; let_order: it sees the lets above it
 * (the evaluator runs them in order). */
static void check_block_item(Checker *C, Module *m, Item *it, int let_order)
{
    Frame f;
    top_frame(&f, m);
    f.let_order = let_order;
    const char *what = it->kind == I_CAMERA ? "camera" : it->kind == I_LIGHT ? "light" : "render";
    Item **first = it->kind == I_CAMERA ? &C->camera_item : it->kind == I_RENDER ? &C->render_item : NULL;
    if (!C->repl_mode && m != C->prog->main) {
        diag_warning(C->diag, it->loc,
                     "this %s block is ignored: only the main file's blocks are used", what);
        first = NULL;
    }
    if (first) {
        if (*first && !C->repl_mode) {
            diag_error(C->diag, it->loc, "a second %s block: only one is allowed", what);
            diag_note(C->diag, (*first)->loc, "the first %s block is here", what);
        } else {
            *first = it;
        }
    }
    check_fields(C, &f, it, it->kind == I_CAMERA ? BLOCK_CAMERA
                            : it->kind == I_LIGHT ? BLOCK_LIGHT : BLOCK_RENDER);
    if (it->kind == I_LIGHT) {
        const Field *dir = find_field(it, "dir"), *pos = find_field(it, "pos");
        if (dir && pos)
            diag_error(C->diag, pos->loc,
                       "a light has 'dir' (directional) or 'pos' (point light), not both");
    }
}

static void check_scene_item(Checker *C, Module *m, Item *it)
{
    Frame f;
    top_frame(&f, m);
    Expr *e = it->u.scene;
    check_expr(C, &f, e);
    if (e->type != T_ERROR && e->type != T_SHAPE)
        diag_error(C->diag, e->loc, "the scene must be a shape, found %s", type_name(e->type));
    if (C->repl_mode) {
        C->scene_item = it;
        return;
    }
    if (m != C->prog->main) {
        diag_error(C->diag, it->loc, "a scene belongs in the main file, not in an imported module");
        return;
    }
    if (C->scene_item) {
        diag_error(C->diag, it->loc, "a second scene: a file has exactly one");
        diag_note(C->diag, C->scene_item->loc, "the first scene is here");
        return;
    }
    C->scene_item = it;
}

/* ---- the order of top-level lets --------------------------------------- */

/* Searches the functions called (transitively) from u for a use of a let
 * defined at or after order.  The functions of a shared prelude are not
 * searched: they see only the prelude's lets (a stdlib frame looks names up
 * from LV_STD on), which come before every other let, and the prelude's own
 * order was checked when it was built; nor is their visit mark ours to
 * write. */
static Sym *late_global(Checker *C, Uses *u, int order, FnInfo **via)
{
    for (int i = 0; i < u->ncalls; i++) {
        FnInfo *f = u->calls[i];
        if (f->sym->shared || f->visit == C->visit)
            continue;
        f->visit = C->visit;
        for (int j = 0; j < f->uses.nglobals; j++) {
            Sym *g = f->uses.globals[j];
            if (g->s.kind == SYM_GLOBAL && g->order >= order) {
                *via = f;
                return g;
            }
        }
        Sym *g = late_global(C, &f->uses, order, via);
        if (g) {
            if (!*via)
                *via = f;
            return g;
        }
    }
    return NULL;
}

static void check_let_order(Checker *C, int from)
{
    Program *P = C->prog;
    for (int i = from; i < P->nglobals; i++) {
        Sym *g = (Sym *)P->globals[i];
        if (g->s.kind != SYM_GLOBAL || !g->uses || g->state != 2)
            continue;
        C->visit++;
        FnInfo *via = NULL;
        Sym *late = late_global(C, g->uses, g->order, &via);
        if (!late)
            continue;
        if (late == g)
            diag_error(C->diag, g->s.loc, "'%s' uses itself through a call of '%s'", g->s.name,
                       via->decl->name);
        else {
            diag_error(C->diag, g->s.loc,
                       "'%s' calls '%s', which uses '%s' before its definition", g->s.name,
                       via->decl->name, late->s.name);
            diag_note(C->diag, late->s.loc, "'%s' is defined here", late->s.name);
        }
    }
}

/* Enters the names of modules[from..] and checks their items. */
static void check_modules(Checker *C, int from)
{
    Program *P = C->prog;
    if (C->parse_failed)
        return;
    int first_global = P->nglobals;
    for (int i = from; i < P->nmodules; i++) {
        Module *m = P->modules[i];
        for (int j = 0; j < m->nitems; j++) {
            Item *it = m->items[j];
            if (it->kind == I_LET || it->kind == I_FN)
                register_item(C, m, it, false);
        }
    }
    /* lets of earlier batches (REPL imports) are all visible */
    int next_order = first_global < P->nglobals ? ((Sym *)P->globals[first_global])->order : C->order;
    for (int i = from; i < P->nmodules; i++) {
        Module *m = P->modules[i];
        for (int j = 0; j < m->nitems; j++) {
            Item *it = m->items[j];
            switch (it->kind) {
            case I_LET:
                if (it->u.let.sym) {
                    Sym *g = (Sym *)it->u.let.sym;
                    ensure_let(C, g);
                    next_order = g->order + 1;
                }
                break;
            case I_FN:
                if (it->u.fn->sym)
                    ensure_fn(C, ((Sym *)it->u.fn->sym)->info);
                break;
            case I_CAMERA:
            case I_LIGHT:
            case I_RENDER:
                check_block_item(C, m, it, next_order);
                break;
            case I_SCENE:
                check_scene_item(C, m, it);
                break;
            case I_IMPORT:
                break;
            }
        }
    }
    check_let_order(C, first_global);
}

/* ---- the prelude, checked once ----------------------------------------- */

static Checker *new_checker(Arena *arena, DiagCtx *diag)
{
    Program *P = arena_alloc(arena, sizeof *P);
    Checker *C = arena_alloc(arena, sizeof *C);
    P->arena = arena;
    P->scope = C;
    C->arena = arena;
    C->diag = diag;
    C->prog = P;
    for (int i = 0; i < NBUILTINS; i++) {
        const BuiltinDef *d = &builtin_defs[i];
        SrcLoc none = {NULL, 0, 0};
        Sym *s = new_sym(C, SYM_BUILTIN, d->name, none, d->b == B_HARD ? T_SHADOW : d->b == B_TIME ? T_FLOAT : T_VOID);
        s->s.builtin = d->b;
        s->level = LV_COUNT;
        C->builtins[d->b] = s;
        binding(C, d->name, true)->builtin = s;
    }
    return C;
}

/* A Prelude is a checker as it stands after the check of the prelude alone:
 * the builtins and the prelude's names in the global scope, every function
 * of the prelude checked.  Every load starts from a copy of one
 * (checker_from): the binding table and the lists are copied, the symbols
 * and the AST are shared.  A load writes nothing into what it shares: its
 * own names go into its copy of the bindings; the prelude's functions are
 * done (FnInfo.state 2) and never checked again; its symbols carry
 * Sym.shared, so that relink, unshare_chain and late_global leave them
 * alone. */
struct Prelude {
    Arena *arena;               /* owns the checker, the AST and the symbols */
    Checker *checker;
};

/* The prelude's checker, in arena; its diagnostics go to diag. */
static Checker *build_prelude(Arena *arena, DiagCtx *diag)
{
    Checker *C = new_checker(arena, diag);
    sema_load_prelude(C);
    check_modules(C, 0);
    for (int i = 0; i < C->prog->nglobals; i++)
        ((Sym *)C->prog->globals[i])->shared = true;
    return C;
}

static void *copy_array(Arena *a, const void *items, int n, size_t elem)
{
    if (n == 0)
        return NULL;
    void *d = arena_alloc(a, (size_t)n * elem);
    memcpy(d, items, (size_t)n * elem);
    return d;
}

/* A new checker and Program in arena that start where pre stands. */
static Checker *checker_from(Arena *arena, DiagCtx *diag, const Checker *pre)
{
    const Program *PP = pre->prog;
    Program *P = arena_alloc(arena, sizeof *P);
    Checker *C = arena_alloc(arena, sizeof *C);
    *C = *pre;
    C->arena = arena;
    C->diag = diag;
    C->prog = P;
    C->table = arena_alloc(arena, sizeof(Binding *) * (size_t)pre->cap);
    for (int i = 0; i < pre->cap; i++)
        if (pre->table[i]) {
            Binding *b = arena_alloc(arena, sizeof *b);
            *b = *pre->table[i];
            C->table[i] = b;
        }
    C->locals = NULL;
    C->nlocals = C->caplocals = 0;
    C->stack = NULL;
    C->nstack = C->capstack = 0;
    C->loaded = copy_array(arena, pre->loaded, pre->nloaded, sizeof *pre->loaded);
    C->caploaded = pre->nloaded;
    P->arena = arena;
    P->scope = C;
    P->modules = copy_array(arena, PP->modules, PP->nmodules, sizeof *PP->modules);
    P->nmodules = C->capmodules = PP->nmodules;
    P->globals = copy_array(arena, PP->globals, PP->nglobals, sizeof *PP->globals);
    P->nglobals = C->capglobals = PP->nglobals;
    return C;
}

/* The checker a load starts from: a copy of pre's, or (pre NULL) of a
 * prelude built in the program's own arena, its diagnostics part of the
 * load's. */
static Checker *start_checker(const Prelude *pre, Arena *arena, DiagCtx *diag)
{
    if (!pre)
        return checker_from(arena, diag, build_prelude(arena, diag));
    Checker *C = checker_from(arena, diag, pre->checker);
    for (int i = 0; i < C->prog->nmodules; i++)
        diag_add_source(diag, C->prog->modules[i]->path, C->prog->modules[i]->text);
    return C;
}

Prelude *sema_prelude_new(DiagCtx *diag)
{
    Arena *arena = arena_new();
    int before = diag_error_count(diag);
    Checker *C = build_prelude(arena, diag);
    if (diag_error_count(diag) > before) {
        arena_free(arena);
        return NULL;
    }
    Prelude *pre = arena_alloc(arena, sizeof *pre);
    pre->arena = arena;
    pre->checker = C;
    return pre;
}

void sema_prelude_free(Prelude *pre)
{
    if (pre)
        arena_free(pre->arena);
}

/* ---- the public interface ---------------------------------------------- */

Program *sema_load_with(const Prelude *pre, Arena *arena, DiagCtx *diag, const char *path,
                        const char *text, bool scene_required, bool *io_error)
{
    if (io_error)
        *io_error = false;
    if (!path)
        return start_checker(pre, arena, diag)->prog;
    bool is_stdin = strcmp(path, "-") == 0;
    const char *display = is_stdin ? "<stdin>" : arena_strdup(arena, path);
    bool from_file = !text && !is_stdin;
    if (!text) {
        errno = 0;
        long nul_at;
        text = is_stdin ? source_read_stream(arena, stdin, &nul_at) : source_read_file(arena, path, &nul_at);
        if (!text) {
            SrcLoc none = {NULL, 0, 0};
            diag_error(diag, none, "cannot read '%s': %s", is_stdin ? "<stdin>" : path,
                       source_read_error(arena, errno));
            if (io_error)
                *io_error = true;
            return NULL;
        }
        source_check_nul(diag, display, text, nul_at);
    }
    Checker *C = start_checker(pre, arena, diag);
    Program *P = C->prog;
    if (limits()->sandbox) {
        const char *dir = is_stdin ? "." : sema_folder_of(arena, display);
        char *real = realpath(dir, NULL);
        C->sandbox = real ? arena_strdup(arena, real) : arena_strdup(arena, "/nonexistent/");
        free(real);
    }
    int first = P->nmodules;
    const char *key = display;
    if (!is_stdin) {
        char *real = realpath(path, NULL);
        if (real) {
            key = arena_strdup(arena, real);
            free(real);
        }
    }
    if (from_file)
        sema_note_file(C, key);
    /* the main module goes last: it is loaded after the prelude, and its
     * imports are appended before it */
    P->main = sema_load_text(C, display, key, text, false);
    check_modules(C, first);
    if (scene_required && !C->parse_failed && !C->scene_item) {
        SrcLoc top = {display, 1, 1};
        diag_error(diag, top, "no scene: add 'scene <shape>;' at end of file");
    }
    return P;
}

Program *sema_load(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                   bool *io_error)
{
    return sema_load_with(NULL, arena, diag, path, text, true, io_error);
}

Program *sema_load_library(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                           bool *io_error)
{
    return sema_load_with(NULL, arena, diag, path, text, false, io_error);
}

Program *sema_prelude(Arena *arena, DiagCtx *diag)
{
    return sema_load_with(NULL, arena, diag, NULL, NULL, false, NULL);
}

Symbol *sema_lookup(const Program *prog, const char *name)
{
    Checker *C = prog->scope;
    Binding *b = binding(C, name, false);
    if (!b)
        return NULL;
    for (int lv = 0; lv < LV_COUNT; lv++) {
        if (b->value[lv])
            return &b->value[lv]->s;
        if (b->fns[lv])
            return &b->fns[lv]->s;
    }
    return b->builtin ? &b->builtin->s : NULL;
}

static Module *repl_module(Checker *C)
{
    if (!C->repl) {
        C->repl = arena_alloc(C->arena, sizeof(Module));
        C->repl->path = "<repl>";
        C->repl->text = "";
    }
    return C->repl;
}

static void append_item(Checker *C, Module *m, Item *it)
{
    Item **items = arena_alloc(C->arena, sizeof(Item *) * (size_t)(m->nitems + 1));
    if (m->nitems)
        memcpy(items, m->items, sizeof(Item *) * (size_t)m->nitems);
    items[m->nitems++] = it;
    m->items = items;
}

/* REPL: let x = ...; the initializer sees the earlier binding of x. */
static void repl_let(Checker *C, Module *m, Item *it)
{
    Frame f;
    top_frame(&f, m);
    Uses *u = arena_alloc(C->arena, sizeof *u);
    f.uses = u;
    f.base = C->nlocals;
    int before = diag_error_count(C->diag);
    Expr *init = it->u.let.init;
    check_expr(C, &f, init);
    value_ok(C, init, "the initializer");
    Type t = init->type;
    if (it->u.let.decl != T_VOID) {
        if (!coerce(init, it->u.let.decl))
            diag_error(C->diag, init->loc, "'%s' is declared %s, found %s", it->u.let.name,
                       type_name(it->u.let.decl), type_name(init->type));
        t = it->u.let.decl;
    }
    if (diag_error_count(C->diag) > before)
        return;
    Sym *g = register_item(C, m, it, true);
    g->s.type = t;
    g->uses = u;
    g->state = 2;
}

bool sema_add_item(Program *prog, DiagCtx *diag, Item *item)
{
    Checker *C = prog->scope;
    C->diag = diag;
    C->repl_mode = true;
    int before = diag_error_count(diag);
    Module *m = repl_module(C);
    append_item(C, m, item);
    switch (item->kind) {
    case I_LET:
        repl_let(C, m, item);
        break;
    case I_FN: {
        Binding *b = binding(C, item->u.fn->name, true);
        Binding saved = *b;
        Sym *f = register_item(C, m, item, true);
        if (f)
            ensure_fn(C, f->info);
        if (diag_error_count(diag) > before) {
            *b = saved;
            relink(b);
            if (f && prog->nglobals > 0 && prog->globals[prog->nglobals - 1] == &f->s)
                prog->nglobals--;
        }
        break;
    }
    case I_IMPORT: {
        int from = prog->nmodules;
        C->parse_failed = false;
        item->u.import.module = sema_resolve_import(C, m, item);
        check_modules(C, from);
        break;
    }
    case I_CAMERA:
    case I_LIGHT:
    case I_RENDER:
        check_block_item(C, m, item, INT_MAX);
        break;
    case I_SCENE:
        check_scene_item(C, m, item);
        break;
    }
    return diag_error_count(diag) == before;
}

bool sema_check_expr(Program *prog, DiagCtx *diag, Expr *expr)
{
    Checker *C = prog->scope;
    C->diag = diag;
    C->repl_mode = true;
    int before = diag_error_count(diag);
    Frame f;
    top_frame(&f, repl_module(C));
    f.base = C->nlocals;
    check_expr(C, &f, expr);
    if (expr->type == T_STRING)
        value_ok(C, expr, "the expression");
    return diag_error_count(diag) == before;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

int sema_names(const Program *prog, const char ***names)
{
    Checker *C = prog->scope;
    const char **out = arena_alloc(C->arena, sizeof(char *) * (size_t)(C->count + 1));
    int n = 0;
    for (int i = 0; i < C->cap; i++) {
        Binding *b = C->table[i];
        if (!b)
            continue;
        bool any = b->builtin != NULL;
        for (int lv = 0; lv < LV_COUNT; lv++)
            any = any || b->value[lv] || b->fns[lv];
        if (any)
            out[n++] = b->name;
    }
    qsort(out, (size_t)n, sizeof *out, cmp_names);
    *names = out;
    return n;
}
