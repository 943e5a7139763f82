/* sema.h: names, scopes, imports and types.
 *
 * sema_load parses a scene file and everything it imports (the stdlib
 * prelude is imported implicitly), resolves every name to a Symbol, checks
 * and infers types, records implicit conversions in Expr.from/type, and
 * returns the Program: all modules and the global scope.  Errors go to the
 * DiagCtx; the Program is usable (for more diagnostics) but must not be
 * evaluated when diag_error_count() > 0.
 *
 * One global namespace: every top-level name of every module loaded is
 * visible everywhere (imports only decide which modules are loaded).  A name
 * defined by the user shadows a stdlib name; two user definitions of one
 * name are an error.  Functions overload by number of parameters.  A
 * function with exactly two parameters, both `shape`, returning shape
 * (union, intersect, ...) accepts two or more arguments, folded left.
 */
#ifndef SDFC_SEMA_H
#define SDFC_SEMA_H

#include "ast.h"

typedef enum SymKind {
    SYM_GLOBAL,     /* top-level let */
    SYM_FN,         /* user or stdlib function (overloads chained by next) */
    SYM_BUILTIN,    /* implemented in C: math, constructors, color, ... */
    SYM_PARAM,      /* function parameter */
    SYM_LOCAL,      /* let inside a function */
    SYM_VAR,        /* var inside a function */
    SYM_LOOP,       /* for counter (int) */
    SYM_POINT       /* the p of sdf(p) { } (vec3) */
} SymKind;

/* Every builtin, once: B(NAME, name, min, max), the fewest and most
 * arguments (max -1: a value, not a function).  The enum B_NAME and sema's
 * table of names and arities come from this list; the evaluator gives each
 * its meaning (scene.c, eval_builtin) and the GLSL writer its text
 * (glsl.c), and the compiler asks both for every one (-Wswitch). */
#define BUILTINS(B)                                                              \
    /* math, componentwise where GLSL is */                                      \
    B(SIN, sin, 1, 1) B(COS, cos, 1, 1) B(TAN, tan, 1, 1) B(ASIN, asin, 1, 1)    \
    B(ACOS, acos, 1, 1) B(ATAN, atan, 1, 2) B(POW, pow, 2, 2) B(EXP, exp, 1, 1)  \
    B(LOG, log, 1, 1) B(EXP2, exp2, 1, 1) B(LOG2, log2, 1, 1)                    \
    B(SQRT, sqrt, 1, 1) B(INVERSESQRT, inversesqrt, 1, 1) B(ABS, abs, 1, 1)      \
    B(SIGN, sign, 1, 1) B(FLOOR, floor, 1, 1) B(CEIL, ceil, 1, 1)                \
    B(FRACT, fract, 1, 1) B(ROUND, round, 1, 1) B(MOD, mod, 2, 2)                \
    B(MIN, min, 2, 2) B(MAX, max, 2, 2) B(CLAMP, clamp, 3, 3) B(MIX, mix, 3, 3)  \
    B(STEP, step, 2, 2) B(SMOOTHSTEP, smoothstep, 3, 3) B(LENGTH, length, 1, 1)  \
    B(DISTANCE, distance, 2, 2) B(DOT, dot, 2, 2) B(CROSS, cross, 2, 2)          \
    B(NORMALIZE, normalize, 1, 1) B(REFLECT, reflect, 2, 2)                      \
    B(RADIANS, radians, 1, 1) B(DEGREES, degrees, 1, 1)                          \
    /* constructors */                                                           \
    B(FLOAT, float, 1, 1) B(INT, int, 1, 1) B(BOOL, bool, 1, 1)                  \
    B(VEC2, vec2, 1, 2) B(VEC3, vec3, 1, 3) B(VEC4, vec4, 1, 4)                  \
    B(MAT2, mat2, 1, 4) B(MAT3, mat3, 1, 9)   /* column by column, as GLSL */    \
    B(TRANSPOSE, transpose, 1, 1)                                                \
    /* shapes */                                                                 \
    B(COLOR, color, 2, 2)         /* color(s, rgb) */                            \
    B(MATERIAL, material, 2, 2)   /* material(s, { ... }) */                     \
    B(LIPSCHITZ, lipschitz, 2, 2) /* lipschitz(s, L): the field is L-Lipschitz */ \
    B(EXACT, exact, 1, 1)         /* exact(s): the field is an exact distance */ \
    B(BOUND, bound, 1, 1)         /* bound(s): a lower bound of distance, L = max \
                                     of the captured shapes' L (1 if none) */    \
    B(PRESERVE, preserve, 1, 1)   /* preserve(s): exactness and L of the one     \
                                     captured shape */                           \
    B(LIP, lip, 1, 1)             /* lip(s) -> float: the declared bound L of s */ \
    B(BOUNDS_LO, bounds_lo, 1, 1) /* bounds_lo(s) -> vec3: lower corner of its box */ \
    B(BOUNDS_HI, bounds_hi, 1, 1)                                                \
    /* light blocks */                                                           \
    B(HARD, hard, 0, -1)          /* shadow: hard */                             \
    /* the scene's clock */                                                      \
    B(TIME, time, 0, -1)          /* time -> float: seconds (--time, --frames) */ \
    B(SOFT, soft, 1, 1)           /* shadow: soft(k) */                          \
    /* checks */                                                                 \
    B(REQUIRE, require, 2, 2)     /* require(cond: bool, message: string): a     \
                                     compile-time error at the user's call site  \
                                     when cond is false (stdlib argument checks) */

typedef enum Builtin {
    B_NONE,
#define BUILTIN_ENUM(NAME, name, min, max) B_##NAME,
    BUILTINS(BUILTIN_ENUM)
#undef BUILTIN_ENUM
    B_COUNT
} Builtin;

const char *builtin_name(Builtin b);

/* Whether parameter param of fn (a checked function) flows into the
 * bounds of a loop, an index or a shape, directly, through its locals or
 * through the calls it makes: the GLSL writer specialises such parameters
 * to the call's constants (GLSL ES 1.00 needs constant loop bounds and
 * indices, and every shape is made at compile time). */
bool sema_param_static(const FnDecl *fn, int param);
/* The same for the body of one sdf literal in a function (sdf an E_SDF),
 * param a parameter of the function that made it. */
bool sema_literal_param_static(const Expr *sdf, int param);

struct Symbol {
    SymKind kind;
    const char *name;
    SrcLoc loc;             /* where defined (none for builtins) */
    Type type;              /* value type; for SYM_FN the return type */
    FnDecl *fn;             /* SYM_FN */
    Symbol *next;           /* SYM_FN: next overload */
    Builtin builtin;        /* SYM_BUILTIN */
    Item *item;             /* SYM_GLOBAL: its let item */
    int index;              /* locals: slot number inside the function (eval uses it) */
    bool reads_time;        /* SYM_GLOBAL, SYM_FN: its value depends on 'time' */
};

typedef struct Program {
    Arena *arena;
    Module *main;           /* the scene file (NULL for a REPL without one) */
    Module **modules;       /* load order: prelude first, main last */
    int nmodules;
    Symbol **globals;       /* every top-level symbol, in definition order */
    int nglobals;
    struct Scope *scope;    /* the global scope (opaque) */
    const char **files;     /* every file of the user's that the load read or looked for,
                               stdlib modules aside: the main file, then each import by
                               its real path (symlinks resolved) or, when it was not
                               found, by the path it was looked for at; each once.  What
                               --watch watches (watch.h) */
    int nfiles;
    float time;             /* the value of 'time' in seconds (--time; 0 unless set):
                               scene_build evaluates the scene at this time */
    bool reads_time;        /* some user code reads 'time' (scene_moving) */
} Program;

/* Loads path (or "-" for stdin: text given) with its imports.  text may be
 * NULL to read the file.  Returns NULL only when the file cannot be read
 * (the diagnostic says why, and *io_error is set). */
Program *sema_load(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                   bool *io_error);

/* As sema_load, but a main file without `scene` is no error (the REPL
 * loading a file of functions; scene_build(..., false) then has no root). */
Program *sema_load_library(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                           bool *io_error);

/* An empty program with only the stdlib prelude (REPL without a scene). */
Program *sema_prelude(Arena *arena, DiagCtx *diag);

/* The stdlib prelude (stdlib/core.sdf), parsed and checked once for many
 * loads.  Every load starts from a checked prelude: sema_load and its
 * siblings above build one in the program's arena each time (0.5 ms,
 * nearly all that a small scene's load costs); sema_load_with given one
 * copies its global scope instead, sharing its AST and symbols, which no
 * load changes.  For whoever loads again and again: the REPL (its :load
 * and :reload), the fuzz targets (tests/fuzz/).
 *
 * sema_prelude_new returns NULL when the prelude has errors (they are in
 * diag; only a broken stdlib from sema_use_stdlib has any).  It is made from
 * the stdlib in use at the time.  It must outlive every Program loaded with
 * it; one may serve any number of them, one after the other or at once, but
 * not from two threads at once. */
typedef struct Prelude Prelude;
Prelude *sema_prelude_new(DiagCtx *diag);
void sema_prelude_free(Prelude *pre);         /* NULL is fine */

/* sema_load (scene_required true) or sema_load_library (false), starting
 * from pre (NULL: a prelude of its own); path NULL: sema_prelude, the
 * prelude alone. */
Program *sema_load_with(const Prelude *pre, Arena *arena, DiagCtx *diag, const char *path,
                        const char *text, bool scene_required, bool *io_error);

/* Looks a global name up (user definitions first). */
Symbol *sema_lookup(const Program *prog, const char *name);

/* REPL: checks one more item in the program's global scope (a `let` adds or
 * replaces a binding, a `fn` adds a function), or an expression.  Returns
 * false on error (diagnostics in diag). */
bool sema_add_item(Program *prog, DiagCtx *diag, Item *item);
bool sema_check_expr(Program *prog, DiagCtx *diag, Expr *expr);

/* Every global name (functions, lets, builtins), for tab completion. */
int sema_names(const Program *prog, const char ***names);

/* Tests: use files[0..n) instead of the embedded stdlib (stdlib_files.h) for the
 * loads that follow; NULL restores the embedded one. */
struct StdlibFile;
void sema_use_stdlib(const struct StdlibFile *files, int n);

#endif
