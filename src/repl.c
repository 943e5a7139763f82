/* repl.c: `sdfc --repl [scene.sdf]`, the place to explore a field.
 *
 * A session holds one loaded program and its built scene (one arena and
 * one diagnostics context, replaced together by :load and :reload), plus
 * the text of every definition typed in it, so that a reload can apply
 * them again.  Input is read a line at a time; while the front end says
 * the input is unfinished (an open bracket or brace) more lines are
 * joined to it.  An input is then a `:command`, a definition (let, fn,
 * import), one of the REPL's own calls d(), grad(), normal(), march()
 * (recognised by name on the parsed tree, before sema; their arguments
 * are ordinary expressions), or an expression, which is checked by sema
 * and evaluated at compile time by the scene module: the same front end
 * and evaluator as the renderer, and d() evaluates the scene's distance
 * tape exactly as `sdfc --at` does.
 *
 * Everything it prints goes to out, one result per input, in the fixed
 * formats of docs/repl.md; an error is `error: column C: ...`
 * and the session goes on.  On a terminal, libedit gives line editing,
 * history in ~/.sdfc_history and completion of names; otherwise there is
 * no prompt and no banner, so a script can drive it.
 */
#include "repl.h"

#include "ast.h"
#include "deep.h"
#include "diag.h"
#include "glsl.h"
#include "mem.h"
#include "render.h"
#include "repl_probe.h"
#include "scene.h"
#include "sema.h"
#include "tape.h"
#include "warn.h"

#include <editline/readline.h>

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#ifndef SDFC_VERSION
#define SDFC_VERSION "?"
#endif

#define REPL_FILE "<repl>"
#define PROMPT "sdf> "
#define PROMPT_MORE "...> "

typedef enum { INPUT_DONE, INPUT_MORE, INPUT_QUIT } InputStatus;

typedef struct Session {
    char *path;             /* the scene file (mem), NULL: prelude only */
    const Prelude *prelude; /* every load starts from it (sema.h); NULL: its own */
    Arena *arena;           /* program, scene, every input's text and tree */
    DiagCtx *diag;
    Program *prog;
    Scene *scene;
    TapeScratch *scratch;   /* for scene->dist */
    Probe *probe;           /* made on the first :trace or :audit */
    char **defs;            /* definitions typed in the session (mem), in order */
    int ndefs, capdefs;
    FILE *out;
    bool interactive;
    bool one_line;          /* the current input is a single line (caret) */
    bool replaying;         /* applying defs again: keep errors for the caller */
    int errors;             /* `error:` lines printed: a script's exit status */
    float time;             /* the value of 'time' (--time, :time T) */
} Session;

/* ---- printing ------------------------------------------------------------ */

/* %.9g; a NaN prints as "nan" whatever its sign bit (glibc writes "-nan"
 * for 0/0, and the sign of a NaN means nothing). */
static void print_float(FILE *out, float v)
{
    if (v != v)
        fputs("nan", out);
    else
        fprintf(out, "%.9g", (double)v);
}

static void print_vec(FILE *out, const float *v, int n)
{
    fputc('[', out);
    for (int i = 0; i < n; i++) {
        if (i)
            fputs(", ", out);
        print_float(out, v[i]);
    }
    fputc(']', out);
}

static const char *level_name(DiagLevel l)
{
    return l == DIAG_ERROR ? "error" : l == DIAG_WARNING ? "warning" : "note";
}

/* One diagnostic: `error: column C: msg` for the input just typed (with a
 * caret under it on a terminal, and '~' under the rest of a fix-it's
 * bytes), `error: file:line:col: msg` for a file. */
static void print_diag(Session *s, const Diag *m)
{
    SrcLoc l = m->loc;
    FILE *out = s->out;
    s->errors += m->level == DIAG_ERROR;
    bool in_input = l.file && strcmp(l.file, REPL_FILE) == 0 && l.line > 0;
    if (in_input && l.line == 1 && s->interactive && s->one_line && !s->replaying) {
        fprintf(out, "%*s^", (int)strlen(PROMPT) + l.col - 1, "");
        for (int i = 1; i < m->len; i++)
            fputc('~', out);
        fputc('\n', out);
    }
    if (in_input && l.line == 1)
        fprintf(out, "%s: column %d: %s\n", level_name(m->level), l.col, m->msg);
    else if (in_input)
        fprintf(out, "%s: line %d, column %d: %s\n", level_name(m->level), l.line, l.col,
                m->msg);
    else if (l.file && l.line > 0)
        fprintf(out, "%s: %s:%d:%d: %s\n", level_name(m->level), l.file, l.line, l.col,
                m->msg);
    else
        fprintf(out, "%s: %s\n", level_name(m->level), m->msg);
}

static void print_all(Session *s, DiagCtx *d)
{
    for (int i = 0; i < diag_count(d); i++)
        print_diag(s, diag_get(d, i));
    diag_clear(d);
}

/* After a front-end or evaluator call: true when it reported an error.
 * Messages are printed and forgotten, except while replaying definitions,
 * when the caller reads the first error itself. */
static bool failed(Session *s, bool ok)
{
    bool bad = !ok || diag_error_count(s->diag) > 0;
    if (bad && !ok && diag_error_count(s->diag) == 0)
        diag_error(s->diag, (SrcLoc){0}, "failed without a diagnostic");
    if (!s->replaying || !bad)
        print_all(s, s->diag);
    return bad;
}

/* An error of the REPL itself, at loc (no location: loc.file NULL). */
static void repl_error(Session *s, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void repl_error(Session *s, SrcLoc loc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    diag_verror(s->diag, loc, NULL, fmt, ap);
    va_end(ap);
    failed(s, false);
}

static void print_shape(FILE *out, const Shape *sh)
{
    fprintf(out, "<shape %s: %s, L=", sh->name ? sh->name : "sdf", field_kind_name(sh->field));
    print_float(out, sh->lipschitz);
    fputc('>', out);
}

static void print_value(Session *s, const Value *v)
{
    FILE *out = s->out;
    float c[TYPE_MAX_WIDTH];
    switch (v->type) {
    case T_MAT2:
    case T_MAT3:                        /* mat2([a, b], [c, d]): its columns */
        if (!value_const(s->scene, v, c)) {
            fputs("<depends on the point>", out);
            break;
        }
        fputs(type_name(v->type), out);
        fputc('(', out);
        for (int j = 0, n = type_mat_dim(v->type); j < n; j++) {
            if (j)
                fputs(", ", out);
            print_vec(out, c + j * n, n);
        }
        fputc(')', out);
        break;
    case T_BOOL:
    case T_INT:
    case T_FLOAT:
    case T_VEC2:
    case T_VEC3:
    case T_VEC4:
        if (!value_const(s->scene, v, c)) {
            fputs("<depends on the point>", out);
        } else if (v->type == T_BOOL) {
            fputs(c[0] != 0 ? "true" : "false", out);
        } else if (type_width(v->type) == 1) {
            print_float(out, c[0]);
        } else {
            print_vec(out, c, type_width(v->type));
        }
        break;
    case T_SHAPE:
        print_shape(out, v->shape);
        break;
    case T_STRING:
        fprintf(out, "\"%s\"", v->str ? v->str : "");
        break;
    case T_SHADOW:
        if (v->shadow == SHADOW_SOFT) {
            fputs("soft(", out);
            print_float(out, v->shadow_k);
            fputc(')', out);
        } else {
            fputs(v->shadow == SHADOW_HARD ? "hard" : "none", out);
        }
        break;
    case T_RECORD:
        fputs("{ ", out);
        for (int i = 0; v->record && i < v->record->n; i++) {
            fprintf(out, "%s: ", v->record->fields[i].name);
            print_value(s, v->record->values[i]);
            fputs("; ", out);
        }
        fputc('}', out);
        break;
    default:
        fprintf(out, "<%s>", type_name(v->type));
        break;
    }
}

/* ---- parsing and evaluating ------------------------------------------------ */

static bool blank(const char *t)
{
    return t[strspn(t, " \t\r\n")] == '\0';
}

/* The end of text without its trailing white space and complete comments
 * (an unterminated comment counts as text); the start when nothing else. */
static const char *code_end(const char *t)
{
    const char *end = t;
    while (*t) {
        if (t[0] == '/' && t[1] == '/') {
            t += strcspn(t, "\n");
        } else if (t[0] == '/' && t[1] == '*' && strstr(t + 2, "*/")) {
            t = strstr(t + 2, "*/") + 2;
        } else if (strchr(" \t\r\n", *t)) {
            t++;
        } else {
            end = ++t;
        }
    }
    return end;
}

/* Only white space and comments: nothing to evaluate. */
static bool no_code(const char *t) { return code_end(t) == t; }

/* Parses text as one input: 1 parsed, 0 error (reported), -1 unfinished. */
static int parse_input(Session *s, const char *text, ReplInput *ri)
{
    char *copy = arena_strdup(s->arena, text);
    diag_add_source(s->diag, REPL_FILE, copy);
    bool incomplete = false;
    *ri = (ReplInput){0};
    bool ok = parse_repl_input(s->arena, s->diag, REPL_FILE, copy, ri, &incomplete);
    if (incomplete) {
        diag_clear(s->diag);
        return -1;
    }
    if (!ok && diag_error_count(s->diag) == 0) {
        print_all(s, s->diag);      /* nothing but comments */
        return 0;
    }
    return failed(s, ok) ? 0 : 1;
}

static bool eval_expr(Session *s, Expr *e, Value *v)
{
    *v = (Value){0};
    if (failed(s, sema_check_expr(s->prog, s->diag, e)))
        return false;
    return !failed(s, scene_eval_expr(s->scene, s->diag, e, v));
}

/* A constant value of the given type (int converts to float). */
static bool eval_const(Session *s, Expr *e, int width, const char *what, float out[TYPE_MAX_WIDTH])
{
    Value v;
    if (!eval_expr(s, e, &v))
        return false;
    bool ok_type = width == 1 ? (v.type == T_FLOAT || v.type == T_INT)
                              : v.type == type_vec(width);
    if (!ok_type) {
        const char *want = width == 1 ? "number" : type_name(type_vec(width));
        repl_error(s, e->loc, "%s must be a %s, not %s", what, want, type_name(v.type));
        return false;
    }
    if (!value_const(s->scene, &v, out)) {
        repl_error(s, e->loc, "%s must be a constant", what);
        return false;
    }
    return true;
}

/* The point of d(x, y, z) or d(p). */
static bool eval_point(Session *s, const Expr *call, float p[3])
{
    int n = call->u.call.nargs;
    Expr **args = call->u.call.args;
    const char *name = call->u.call.callee->u.name.id;
    float c[TYPE_MAX_WIDTH];
    if (n == 1) {
        if (!eval_const(s, args[0], 3, "the point", c))
            return false;
        memcpy(p, c, 3 * sizeof(float));
        return true;
    }
    if (n == 3) {
        for (int i = 0; i < 3; i++) {
            if (!eval_const(s, args[i], 1, "a coordinate", c))
                return false;
            p[i] = c[0];
        }
        return true;
    }
    repl_error(s, call->loc, "%s() takes a point: %s(x, y, z) or %s([x, y, z])", name, name,
               name);
    return false;
}

static bool have_scene(Session *s)
{
    if (s->scene && s->scene->root && s->scene->dist)
        return true;
    repl_error(s, (SrcLoc){0}, "no scene loaded");
    return false;
}

static float length3(const float v[3])
{
    return sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* Makes dir unit length; false (reported at loc) when it cannot. */
static bool unit_dir(Session *s, SrcLoc loc, float dir[3])
{
    float len = length3(dir);
    if (!(len > 0) || !isfinite(len)) {
        repl_error(s, loc, "the direction must be a nonzero vector");
        return false;
    }
    for (int i = 0; i < 3; i++)
        dir[i] /= len;
    return true;
}

static void run_distance(Session *s, const Expr *call)
{
    float p[3];
    if (!eval_point(s, call, p) || !have_scene(s))
        return;
    print_float(s->out, tape_eval1(s->scene->dist, s->scratch, p[0], p[1], p[2]));
    fputc('\n', s->out);
}

/* grad(p): the derivative of the scene's distance tape at p, exact for
 * the float code (dual numbers, tape_eval_grad), and its length; normal(p):
 * the same vector made unit. */
static void run_gradient(Session *s, const Expr *call, bool unit)
{
    float p[3], g[3];
    if (!eval_point(s, call, p) || !have_scene(s))
        return;
    tape_eval_grad(s->scene->dist, s->scratch, &p[0], &p[1], &p[2], 1, NULL, &g[0], &g[1], &g[2]);
    float len = length3(g);
    if (!unit) {
        print_vec(s->out, g, 3);
        fputs(" |g|=", s->out);
        print_float(s->out, len);
        fputc('\n', s->out);
        return;
    }
    if (!(len > 0) || !isfinite(len)) {
        repl_error(s, call->loc, "no normal here: the gradient is zero or not finite");
        return;
    }
    for (int i = 0; i < 3; i++)
        g[i] /= len;
    print_vec(s->out, g, 3);
    fputc('\n', s->out);
}

/* The two vec3 arguments of march(o, dir) and :trace o, dir. */
static bool eval_ray(Session *s, const Expr *call, float o[3], float dir[3])
{
    float c[TYPE_MAX_WIDTH];
    if (call->u.call.nargs != 2) {
        repl_error(s, call->loc, "a ray is two vec3: the origin and the direction");
        return false;
    }
    Expr **args = call->u.call.args;
    if (!eval_const(s, args[0], 3, "the origin", c))
        return false;
    memcpy(o, c, 3 * sizeof(float));
    if (!eval_const(s, args[1], 3, "the direction", c))
        return false;
    memcpy(dir, c, 3 * sizeof(float));
    return unit_dir(s, args[1]->loc, dir);
}

static void run_march(Session *s, const Expr *call)
{
    float o[3], dir[3];
    if (!eval_ray(s, call, o, dir) || !have_scene(s))
        return;
    MarchParams mp = march_params(s->scene, &s->scene->render);
    MarchResult r = march_ray(s->scene->dist, s->scratch, &mp, o, dir, s->scene->render.normals,
                              NULL, 0);
    FILE *out = s->out;
    if (r.outcome == MARCH_HIT) {
        fputs("hit t=", out);
        print_float(out, r.t);
        fprintf(out, " steps=%d p=", r.steps);
        print_vec(out, r.p, 3);
        fputs(" n=", out);
        print_vec(out, r.n, 3);
    } else {
        fprintf(out, "miss steps=%d t=", r.steps);
        print_float(out, r.t);
    }
    fputc('\n', out);
}

/* d, grad, normal, march: the REPL's own calls; false when e is none. */
static bool run_repl_call(Session *s, const Expr *e)
{
    if (e->kind != E_CALL || e->u.call.callee->kind != E_NAME)
        return false;
    const char *id = e->u.call.callee->u.name.id;
    if (strcmp(id, "d") == 0)
        run_distance(s, e);
    else if (strcmp(id, "grad") == 0)
        run_gradient(s, e, false);
    else if (strcmp(id, "normal") == 0)
        run_gradient(s, e, true);
    else if (strcmp(id, "march") == 0)
        run_march(s, e);
    else
        return false;
    return true;
}

static void print_fn(Session *s, const Symbol *sym)
{
    const FnDecl *fn = sym->fn;
    fprintf(s->out, "fn %s(", sym->name);
    for (int i = 0; fn && i < fn->nparams; i++)
        fprintf(s->out, "%s%s: %s", i ? ", " : "", fn->params[i].name,
                type_name(fn->params[i].type));
    fprintf(s->out, ") -> %s\n", type_name(sym->type));
}

/* let NAME = ...; then `NAME = value`. */
static bool define_let(Session *s, Item *item)
{
    if (failed(s, sema_add_item(s->prog, s->diag, item)))
        return false;
    if (failed(s, scene_define(s->scene, s->diag, item)))
        return false;
    if (s->replaying)
        return true;
    Expr *ref = ast_expr(s->arena, E_NAME, item->u.let.name_loc);
    ref->u.name.id = item->u.let.name;
    Value v;
    if (!eval_expr(s, ref, &v))
        return true;          /* defined; only the echo failed (reported) */
    fprintf(s->out, "%s = ", item->u.let.name);
    print_value(s, &v);
    fputc('\n', s->out);
    return true;
}

static bool define_item(Session *s, Item *item)
{
    switch (item->kind) {
    case I_LET:
        return define_let(s, item);
    case I_FN:
        if (failed(s, sema_add_item(s->prog, s->diag, item)))
            return false;
        if (!s->replaying) {
            for (Symbol *sym = sema_lookup(s->prog, item->u.fn->name); sym; sym = sym->next)
                if (sym->fn == item->u.fn)
                    print_fn(s, sym);
        }
        return true;
    case I_IMPORT: {
        int from = s->prog->nmodules;
        if (failed(s, sema_add_item(s->prog, s->diag, item)))
            return false;
        /* the modules this import loaded (itself and what it imports, in
         * order) get their lets evaluated, as a scene file's would */
        for (int mi = from; mi < s->prog->nmodules; mi++) {
            const Module *m = s->prog->modules[mi];
            for (int i = 0; i < m->nitems; i++)
                if (m->items[i]->kind == I_LET &&
                    failed(s, scene_define(s->scene, s->diag, m->items[i])))
                    return false;
        }
        if (!s->replaying)
            fprintf(s->out, "imported \"%s\"\n", item->u.import.path);
        return true;
    }
    default: {
        const char *what = item->kind == I_CAMERA ? "camera"
                           : item->kind == I_LIGHT ? "light"
                           : item->kind == I_RENDER ? "render"
                                                    : "scene";
        diag_error(s->diag, item->loc,
                   "'%s' belongs in a scene file: write it there and :load the file", what);
        failed(s, false);
        return false;
    }
    }
}

static void remember_def(Session *s, const char *text)
{
    if (s->ndefs == s->capdefs) {
        s->capdefs = s->capdefs ? 2 * s->capdefs : 8;
        s->defs = mem_realloc(s->defs, (size_t)s->capdefs * sizeof *s->defs);
    }
    s->defs[s->ndefs++] = mem_strdup(text);
}

static InputStatus run_code(Session *s, const char *text)
{
    ReplInput ri;
    int r = parse_input(s, text, &ri);
    if (r < 0)
        return INPUT_MORE;
    if (r == 0)
        return INPUT_DONE;
    if (ri.item) {
        if (define_item(s, ri.item))
            remember_def(s, text);
        return INPUT_DONE;
    }
    if (!ri.expr || run_repl_call(s, ri.expr))
        return INPUT_DONE;
    Value v;
    if (eval_expr(s, ri.expr, &v) && v.type != T_VOID) {
        print_value(s, &v);
        fputc('\n', s->out);
    }
    return INPUT_DONE;
}

/* ---- loading a scene ----------------------------------------------------- */

static void session_drop_scene(Session *s)
{
    probe_free(s->probe);
    tape_scratch_free(s->scratch);
    diag_free(s->diag);
    arena_free(s->arena);
    s->probe = NULL;
    s->scratch = NULL;
    s->diag = NULL;
    s->arena = NULL;
    s->prog = NULL;
    s->scene = NULL;
}

/* The definitions of the session, applied again after a (re)load; those
 * that no longer check are dropped, each with its first error. */
static void replay_defs(Session *s, int *kept, int *dropped)
{
    int n = 0;
    *kept = *dropped = 0;
    s->replaying = true;
    for (int i = 0; i < s->ndefs; i++) {
        ReplInput ri;
        int r = parse_input(s, s->defs[i], &ri);
        if (r == 1 && ri.item && define_item(s, ri.item)) {
            s->defs[n++] = s->defs[i];
            ++*kept;
            continue;
        }
        fputs("dropped: ", s->out);
        for (const char *c = s->defs[i]; *c; c++)
            fputc(*c == '\n' ? ' ' : *c, s->out);
        if (diag_count(s->diag) > 0) {
            fputs(" (", s->out);
            const Diag *m = diag_get(s->diag, 0);
            if (m->loc.file && strcmp(m->loc.file, REPL_FILE) == 0 && m->loc.line == 1)
                fprintf(s->out, "column %d: ", m->loc.col);
            fprintf(s->out, "%s)", m->msg);
        }
        fputc('\n', s->out);
        diag_clear(s->diag);
        mem_free(s->defs[i]);
        ++*dropped;
    }
    s->ndefs = n;
    s->replaying = false;
}

/* Loads path (NULL: the prelude only) in place of the current program;
 * on error the old one stays.  verb: "loaded", "reloaded" or NULL (quiet). */
static bool session_load(Session *s, const char *path, const char *verb)
{
    Arena *arena = arena_new();
    DiagCtx *diag = diag_new();
    bool io_error = false;
    Program *prog = sema_load_with(s->prelude, arena, diag, path, NULL, false, &io_error);
    Scene *scene = NULL;
    if (prog && diag_error_count(diag) == 0)
        warn_program(prog, diag);       /* the AST's warnings (warn.h) */
    if (prog && diag_error_count(diag) == 0) {
        prog->time = s->time;           /* the scene at the session's time */
        scene = scene_build(prog, diag, false);
    }
    bool ok = scene && diag_error_count(diag) == 0;
    bool said = diag_error_count(diag) > 0;
    print_all(s, diag);
    if (!ok) {
        if (!said) {
            fprintf(s->out, "error: cannot load %s\n", path ? path : "the prelude");
            s->errors++;
        }
        if (verb && s->prog)
            fprintf(s->out, "not %s: the session goes on with the scene it had\n", verb);
        diag_free(diag);
        arena_free(arena);
        return false;
    }
    char *new_path = path ? mem_strdup(path) : NULL;
    session_drop_scene(s);
    mem_free(s->path);
    s->path = new_path;
    s->arena = arena;
    s->diag = diag;
    s->prog = prog;
    s->scene = scene;
    s->scratch = scene->dist ? tape_scratch_new(scene->dist) : NULL;
    int kept = 0, dropped = 0;
    replay_defs(s, &kept, &dropped);
    if (verb) {
        fprintf(s->out, "%s %s", verb, s->path ? s->path : "the prelude");
        if (kept + dropped > 0)
            fprintf(s->out, " (%d session definition%s kept, %d dropped)", kept,
                    kept == 1 ? "" : "s", dropped);
        fputc('\n', s->out);
    }
    return true;
}

/* ---- commands -------------------------------------------------------------- */

typedef InputStatus (*CommandFn)(Session *s, char *text, size_t cmd, size_t arg);

/* The argument of :type / :glsl / :trace, parsed with the command word
 * blanked out so that columns stay those of the line typed. */
static int parse_argument(Session *s, char *text, size_t cmd, size_t arg, ReplInput *ri)
{
    for (size_t i = cmd; i < arg; i++)
        text[i] = ' ';
    return parse_input(s, text, ri);
}

static Expr *argument_expr(Session *s, char *text, size_t cmd, size_t arg, InputStatus *st)
{
    ReplInput ri;
    *st = INPUT_DONE;
    if (blank(text + arg)) {
        repl_error(s, (SrcLoc){0}, "usage: :%.*s EXPR", (int)(arg - cmd - 1), text + cmd + 1);
        return NULL;
    }
    int r = parse_argument(s, text, cmd, arg, &ri);
    if (r < 0)
        *st = INPUT_MORE;
    if (r != 1)
        return NULL;
    if (!ri.expr) {
        repl_error(s, ri.item ? ri.item->loc : (SrcLoc){0}, "expected an expression");
        return NULL;
    }
    return ri.expr;
}

static InputStatus cmd_type(Session *s, char *text, size_t cmd, size_t arg)
{
    InputStatus st;
    Expr *e = argument_expr(s, text, cmd, arg, &st);
    if (!e)
        return st;
    if (e->kind == E_NAME) {
        Symbol *sym = sema_lookup(s->prog, e->u.name.id);
        if (sym && sym->kind == SYM_FN) {
            for (; sym; sym = sym->next)
                print_fn(s, sym);
            return INPUT_DONE;
        }
        if (sym && sym->kind == SYM_BUILTIN) {
            fprintf(s->out, "builtin %s\n", sym->name);
            return INPUT_DONE;
        }
    }
    Value v;
    if (!eval_expr(s, e, &v))
        return INPUT_DONE;
    fputs(type_name(e->type), s->out);
    if (v.type == T_SHAPE && v.shape) {
        fprintf(s->out, " (%s, L=", field_kind_name(v.shape->field));
        print_float(s->out, v.shape->lipschitz);
        fputc(')', s->out);
    }
    fputc('\n', s->out);
    return INPUT_DONE;
}

static InputStatus cmd_glsl(Session *s, char *text, size_t cmd, size_t arg)
{
    InputStatus st;
    Expr *e = argument_expr(s, text, cmd, arg, &st);
    if (!e || failed(s, sema_check_expr(s->prog, s->diag, e)))
        return st;
    char *code = glsl_emit_expr(s->scene, e, s->diag, s->arena);
    if (failed(s, code != NULL))
        return INPUT_DONE;
    size_t n = strlen(code);
    while (n > 0 && code[n - 1] == '\n')
        n--;
    fprintf(s->out, "%.*s\n", (int)n, code);
    return INPUT_DONE;
}

/* Depth of brackets left open at the end of text (comments and strings
 * skipped): :trace must know it before it wraps its arguments. */
static int open_brackets(const char *t)
{
    int depth = 0;
    while (*t) {
        if (t[0] == '/' && t[1] == '/') {
            t += strcspn(t, "\n");
        } else if (t[0] == '/' && t[1] == '*') {
            const char *end = strstr(t + 2, "*/");
            if (!end)
                return depth + 1;
            t = end + 2;
        } else if (*t == '"') {
            const char *end = strchr(t + 1, '"');
            if (!end)
                return depth + 1;
            t = end + 1;
        } else {
            if (strchr("([{", *t))
                depth++;
            else if (strchr(")]}", *t))
                depth--;
            t++;
        }
    }
    return depth;
}

static InputStatus cmd_trace(Session *s, char *text, size_t cmd, size_t arg)
{
    const char *end = code_end(text + arg);
    if (open_brackets(text + arg) > 0 || (end > text + arg && end[-1] == ','))
        return INPUT_MORE;
    /* ":trace o, dir" is parsed as "t(    o, dir\n)": a call whose
     * arguments keep their columns. */
    size_t n = strlen(text);
    char *call = arena_alloc(s->arena, n + 3);
    memcpy(call, text, n);
    memcpy(call + n, "\n)", 3);
    for (size_t i = cmd; i < arg; i++)
        call[i] = ' ';
    call[cmd] = 't';
    call[arg - 1] = '(';
    ReplInput ri;
    int r = parse_input(s, call, &ri);
    if (r != 1)
        return INPUT_DONE;
    if (!ri.expr || ri.expr->kind != E_CALL) {
        repl_error(s, (SrcLoc){0}, "usage: :trace origin, direction");
        return INPUT_DONE;
    }
    float o[3], dir[3];
    if (!eval_ray(s, ri.expr, o, dir) || !have_scene(s))
        return INPUT_DONE;
    if (!s->probe)
        s->probe = probe_new(s->scene);
    probe_trace(s->probe, o, dir, s->out);
    return INPUT_DONE;
}

static InputStatus cmd_audit(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)cmd;
    if (!blank(text + arg)) {
        repl_error(s, (SrcLoc){0}, ":audit takes no argument");
        return INPUT_DONE;
    }
    if (!have_scene(s))
        return INPUT_DONE;
    if (!s->probe)
        s->probe = probe_new(s->scene);
    probe_audit(s->probe, s->out);
    return INPUT_DONE;
}

/* The file name after :load, trimmed, quotes optional. */
static char *file_argument(char *t)
{
    t += strspn(t, " \t");
    size_t n = strcspn(t, "\r\n");
    while (n > 0 && (t[n - 1] == ' ' || t[n - 1] == '\t'))
        n--;
    if (n >= 2 && t[0] == '"' && t[n - 1] == '"') {
        t++;
        n -= 2;
    }
    t[n] = '\0';
    return t;
}

static InputStatus cmd_load(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)cmd;
    char *path = file_argument(text + arg);
    if (!*path) {
        repl_error(s, (SrcLoc){0}, "usage: :load FILE");
        return INPUT_DONE;
    }
    session_load(s, path, "loaded");
    return INPUT_DONE;
}

static InputStatus cmd_reload(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)text;
    (void)cmd;
    (void)arg;
    if (!s->path) {
        repl_error(s, (SrcLoc){0}, "no scene file to reload (use :load FILE)");
        return INPUT_DONE;
    }
    char *path = mem_strdup(s->path);
    session_load(s, path, "reloaded");
    mem_free(path);
    return INPUT_DONE;
}

/* :time: the session's time; :time T builds the scene again at T (the
 * session's definitions kept), as --time T would. */
static InputStatus cmd_time(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)cmd;
    const char *v = text + arg;
    while (*v == ' ' || *v == '\t')
        v++;
    if (!*v || *v == '\n') {
        fprintf(s->out, "time = ");
        print_float(s->out, s->time);
        fprintf(s->out, "\n");
        return INPUT_DONE;
    }
    char *end;
    errno = 0;
    float t = strtof(v, &end);
    while (*end == ' ' || *end == '\t' || *end == '\n')
        end++;
    if (errno || end == v || *end || !isfinite(t)) {
        repl_error(s, (SrcLoc){0}, ":time takes seconds, a number such as 1.5");
        return INPUT_DONE;
    }
    float old = s->time;
    s->time = t;
    char *path = s->path ? mem_strdup(s->path) : NULL;
    if (!session_load(s, path, NULL))
        s->time = old;                  /* the old scene stays, at its time */
    mem_free(path);
    return INPUT_DONE;
}

static const char help_text[] =
    "  EXPR              evaluate: 1 + 2, sphere(1)([2, 0, 0]), [1, 2, 3].xz\n"
    "  let x = EXPR;     a binding for the session (fn and import too)\n"
    "  d(x, y, z)        scene distance at a point, also d([x, y, z])\n"
    "  grad(p)           gradient of the scene field at p and its length\n"
    "  normal(p)         unit normal at p\n"
    "  march(o, dir)     march the ray o + t*dir: hit t= steps= p= n=, or miss\n"
    "  :type EXPR        type of an expression (of a shape: kind and bound L)\n"
    "  :glsl EXPR        GLSL of an expression or a shape\n"
    "  :trace o, dir     the march step by step: t, d, the node giving d\n"
    "  :audit            largest |grad| of every node against its bound\n"
    "  :load FILE        load a scene (the session's definitions are kept)\n"
    "  :reload           load the scene file again\n"
    "  :time [T]         the value of 'time'; with T, the scene again at time T\n"
    "  :help             this text\n"
    "  :quit             leave (end of input too)\n";

static InputStatus cmd_help(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)text;
    (void)cmd;
    (void)arg;
    fputs(help_text, s->out);
    return INPUT_DONE;
}

static InputStatus cmd_quit(Session *s, char *text, size_t cmd, size_t arg)
{
    (void)s;
    (void)text;
    (void)cmd;
    (void)arg;
    return INPUT_QUIT;
}

static const struct Command {
    const char *name;
    CommandFn run;
} commands[] = {
    {"type", cmd_type},   {"glsl", cmd_glsl},     {"trace", cmd_trace},
    {"audit", cmd_audit}, {"load", cmd_load},     {"reload", cmd_reload},
    {"help", cmd_help},   {"quit", cmd_quit},     {"time", cmd_time},
};
enum { NCOMMANDS = sizeof commands / sizeof commands[0] };

/* `:word rest`: the command named word, or the only one it begins. */
static InputStatus run_command(Session *s, const char *text, size_t cmd)
{
    size_t len = strcspn(text + cmd + 1, " \t\r\n");
    size_t arg = cmd + 1 + len;
    const char *word = text + cmd + 1;
    int found = -1, matches = 0;
    for (int i = 0; i < NCOMMANDS; i++) {
        if (strncmp(commands[i].name, word, len) != 0 || len == 0)
            continue;
        if (strlen(commands[i].name) == len) {
            found = i;
            matches = 1;
            break;
        }
        found = i;
        matches++;
    }
    if (matches != 1) {
        repl_error(s, (SrcLoc){0}, "%s command ':%.*s' (:help lists them)",
                   matches ? "ambiguous" : "unknown", (int)len, word);
        return INPUT_DONE;
    }
    /* The handlers may change their copy (blank the command word). */
    char *copy = arena_strdup(s->arena, text);
    return commands[found].run(s, copy, cmd, arg);
}

static InputStatus run_input_here(Session *s, const char *text)
{
    size_t lead = strspn(text, " \t");
    if (text[lead] == ':')
        return run_command(s, text, lead);
    return run_code(s, text);
}

/* Each input (and the first load) is evaluated on a deep stack (deep.h),
 * as every other command is, so a scene that loads from the command line
 * loads here too; the terminal stays with this thread. */
typedef struct DeepInput {
    Session *s;
    const char *text;       /* NULL: load path */
    const char *path;
    InputStatus status;
    bool loaded;
} DeepInput;

static void deep_input(void *arg)
{
    DeepInput *in = arg;
    if (in->text)
        in->status = run_input_here(in->s, in->text);
    else
        in->loaded = session_load(in->s, in->path, NULL);
}

static InputStatus run_input(Session *s, const char *text)
{
    DeepInput in = {.s = s, .text = text};
    deep_run(deep_input, &in);
    return in.status;
}

static bool first_load(Session *s, const char *path)
{
    DeepInput in = {.s = s, .path = path};
    deep_run(deep_input, &in);
    return in.loaded;
}

/* ---- terminal: line editing, history, completion ------------------------- */

static volatile sig_atomic_t interrupted;   /* Ctrl-C while reading a line */

static void on_interrupt(int sig)
{
    (void)sig;
    interrupted = 1;
}

/* On a terminal, Ctrl-C abandons the input being typed (the read is
 * interrupted: readline returns NULL with the flag set) instead of
 * ending the program. */
static void catch_interrupt(bool on)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on ? on_interrupt : SIG_DFL;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
}

static Session *completing;     /* the session tab completion looks names up in */
static char **matches;          /* candidates for the word being completed (mem) */
static int nmatches;

static void add_match(const char *name, const char *prefix, size_t len, int *cap)
{
    if (strncmp(name, prefix, len) != 0)
        return;
    for (int i = 0; i < nmatches; i++)
        if (strcmp(matches[i], name) == 0)
            return;
    if (nmatches == *cap) {
        *cap = *cap ? 2 * *cap : 64;
        matches = mem_realloc(matches, (size_t)*cap * sizeof *matches);
    }
    matches[nmatches++] = mem_strdup(name);
}

static void collect_matches(const char *text)
{
    static const char *const repl_words[] = {"d", "grad", "normal", "march", "let", "fn",
                                             "import"};
    size_t len = strlen(text);
    int cap = 0;
    nmatches = 0;
    if (text[0] == ':') {
        char word[16];
        for (int i = 0; i < NCOMMANDS; i++) {
            snprintf(word, sizeof word, ":%s", commands[i].name);
            add_match(word, text, len, &cap);
        }
        return;
    }
    for (size_t i = 0; i < sizeof repl_words / sizeof repl_words[0]; i++)
        add_match(repl_words[i], text, len, &cap);
    const char **names = NULL;
    int n = completing && completing->prog ? sema_names(completing->prog, &names) : 0;
    for (int i = 0; i < n; i++)
        add_match(names[i], text, len, &cap);
}

/* readline's generator: the state-th candidate, malloc'd (mem_strdup is
 * calloc-based, so readline may free() it). */
static char *complete_name(const char *text, int state)
{
    static int next;
    if (state == 0) {
        for (int i = 0; i < nmatches; i++)
            mem_free(matches[i]);
        collect_matches(text);
        next = 0;
    }
    if (next < nmatches) {
        char *m = matches[next];
        matches[next++] = NULL;
        return m;
    }
    return NULL;
}

static char **complete(const char *text, int start, int end)
{
    (void)start;
    (void)end;
    rl_attempted_completion_over = 1;
    return rl_completion_matches(text, complete_name);
}

static void free_matches(void)
{
    for (int i = 0; i < nmatches; i++)
        mem_free(matches[i]);
    mem_free(matches);
    matches = NULL;
    nmatches = 0;
}

static char *history_path(void)
{
    const char *home = getenv("HOME");
    if (!home || !*home)
        return NULL;
    size_t n = strlen(home) + sizeof "/.sdfc_history";
    char *p = mem_alloc(n);
    snprintf(p, n, "%s/.sdfc_history", home);
    return p;
}

static void terminal_begin(Session *s, FILE *in, const char *history)
{
    completing = s;
    rl_readline_name = "sdfc";
    rl_instream = in;
    rl_outstream = s->out;
    rl_attempted_completion_function = complete;
    rl_completion_append_character = '\0';    /* `sphere` then `(`, not `sphere (` */
    rl_basic_word_break_characters = " \t\n\"\\'`@$><=;|&{([,+-*/%!?.)]}";
    using_history();
    stifle_history(1000);
    catch_interrupt(true);
    if (history)
        read_history(history);
}

static void terminal_end(const char *history)
{
    if (history)
        write_history(history);
    catch_interrupt(false);
    free_matches();
    completing = NULL;
}

/* ---- reading ------------------------------------------------------------- */

/* The next line without its newline (mem), NULL at end of input. */
static char *read_line(Session *s, FILE *in, const char *prompt, bool *cancelled)
{
    *cancelled = false;
    if (s->interactive) {
        interrupted = 0;
        char *got = readline(prompt);
        if (!got && interrupted) {
            *cancelled = true;
            fputc('\n', s->out);
            return NULL;
        }
        if (!got)
            return NULL;
        if (!blank(got))
            add_history(got);
        char *line = mem_strdup(got);   /* what mem.h counts and frees */
        free(got);
        return line;
    }
    /* a line is read whole, NUL bytes included, so that one cannot cut it
     * short and glue the rest to the next line: such a line is refused */
    for (;;) {
        size_t cap = 0;
        char *buf = NULL;
        ssize_t n = getline(&buf, &cap, in);
        if (n < 0) {
            free(buf);
            return NULL;
        }
        if (n > 0 && buf[n - 1] == '\n')
            buf[--n] = '\0';
        if (n > 0 && buf[n - 1] == '\r')
            buf[--n] = '\0';
        const char *nul = memchr(buf, 0, (size_t)n);
        if (!nul) {
            char *line = mem_strdup(buf);   /* what mem.h counts and frees */
            free(buf);
            return line;
        }
        s->errors++;
        fprintf(s->out, "error: column %ld: a NUL byte in the input line (is this a text file?); "
                        "the line is skipped\n",
                (long)(nul - buf) + 1);
        free(buf);
    }
}

static void append(char **buf, size_t *len, const char *line)
{
    size_t n = strlen(line);
    *buf = mem_realloc(*buf, *len + n + 2);
    if (*len > 0)
        (*buf)[(*len)++] = '\n';
    memcpy(*buf + *len, line, n + 1);
    *len += n;
}

int repl_run(const char *scene_path, const Prelude *prelude, FILE *in, FILE *out,
             bool interactive)
{
    return repl_run_at(scene_path, prelude, in, out, interactive, 0.0f);
}

int repl_run_at(const char *scene_path, const Prelude *prelude, FILE *in, FILE *out,
                bool interactive, float time)
{
    Session s = {.out = out, .interactive = interactive, .prelude = prelude, .time = time};
    Prelude *own = NULL;
    if (!prelude) {
        /* :load and :reload check the prelude once; a broken stdlib
         * (diagnostics here dropped) is found again by each load */
        DiagCtx *diag = diag_new();
        s.prelude = own = sema_prelude_new(diag);
        diag_free(diag);
    }
    if (!first_load(&s, scene_path)) {
        /* The file's errors are printed; explore the prelude meanwhile and
         * let :reload try the file again. */
        if (!first_load(&s, NULL)) {
            sema_prelude_free(own);
            return 1;
        }
        s.path = scene_path ? mem_strdup(scene_path) : NULL;
        if (scene_path)
            fprintf(out, "not loaded: %s; the prelude only until :reload\n", scene_path);
    }
    char *history = interactive ? history_path() : NULL;
    if (interactive) {
        terminal_begin(&s, in, history);
        fprintf(out, "sdfc %s REPL%s%s: :help for the commands, :quit or Ctrl-D to leave\n",
                SDFC_VERSION, s.scene && s.scene->root ? " on " : "",
                s.scene && s.scene->root ? s.path : "");
    }
    char *input = NULL;
    size_t len = 0;
    int lines = 0;
    bool quit = false;
    for (;;) {
        fflush(out);
        bool cancelled;
        char *line = read_line(&s, in, len ? PROMPT_MORE : PROMPT, &cancelled);
        if (cancelled) {
            len = 0;
            lines = 0;
            continue;
        }
        if (!line) {
            if (len > 0) {
                fputs("error: unfinished input at the end: an open bracket, brace or comment\n",
                      out);
                s.errors++;
            }
            break;
        }
        append(&input, &len, line);
        mem_free(line);
        lines++;
        if (no_code(input)) {
            len = 0;
            lines = 0;
            continue;
        }
        s.one_line = lines == 1;
        InputStatus st = run_input(&s, input);
        if (st == INPUT_MORE)
            continue;
        len = 0;
        lines = 0;
        if (st == INPUT_QUIT) {
            quit = true;
            break;
        }
    }
    if (interactive && !quit)
        fputc('\n', out);       /* after Ctrl-D, leave the shell on a new line */
    fflush(out);
    if (interactive)
        terminal_end(history);
    mem_free(history);
    mem_free(input);
    session_drop_scene(&s);
    for (int i = 0; i < s.ndefs; i++)
        mem_free(s.defs[i]);
    mem_free(s.defs);
    mem_free(s.path);
    sema_prelude_free(own);
    return !interactive && s.errors > 0 ? 1 : 0;   /* a script that had an error fails */
}
