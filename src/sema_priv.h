/* sema_priv.h: what sema.c and loader.c share: the checker's state, its
 * symbols and frames, and the loader's entry points.  Not for other
 * modules: their whole story is sema.h.
 */
#ifndef SDFC_SEMA_PRIV_H
#define SDFC_SEMA_PRIV_H

#include "sema.h"

#include <stdint.h>

/* ---- dependency masks -------------------------------------------------- */

typedef uint64_t Dep;
#define DEP_POINT ((Dep)1)
#define DEP_VAR ((Dep)2)
#define DEP_TIME ((Dep)4)               /* the builtin 'time' (docs/language.md) */
#define DEP_PARAM(i) ((i) < 61 ? (Dep)8 << (i) : 0)
#define DEP_PARAMS (~(Dep)7)

/* ---- symbols and scopes ------------------------------------------------ */

enum { LV_USER, LV_STD, LV_COUNT };

typedef struct Sym Sym;
typedef struct FnInfo FnInfo;

/* What a function body or a top-level let uses, for the order check. */
typedef struct Uses {
    Sym **globals;
    int nglobals, capglobals;
    FnInfo **calls;
    int ncalls, capcalls;
} Uses;

/* Where a parameter has to be known at compile time, for the message at a
 * call that passes one that is not. */
typedef struct ParamUse {
    SrcLoc loc;                 /* line 0: no such use */
    const char *what;           /* "as a loop bound", "as an index", "in a 'require' condition" */
    const char *via;            /* the function it is passed to there, or NULL */
} ParamUse;

struct FnInfo {
    Sym *sym;
    FnDecl *decl;
    int state;                  /* 0 unchecked, 1 being checked, 2 done */
    Dep shape_params;           /* params that flow into a shape */
    Dep const_params;           /* params that flow into a require() condition */
    Dep loop_params;            /* params that flow into a loop bound or an index */
    ParamUse *loop_at, *const_at;   /* per param, its first use of the two kinds above */
    Dep static_params;          /* those GLSL needs at compile time: they flow into a
                                   loop bound, an index or a shape (the GLSL writer
                                   specialises them: sema_param_static) */
    Uses uses;
    int visit;
    bool reads_time;            /* the body reads 'time': so does every call's value */
    Dep choice_params;          /* params that choose a shape (?:, if): never 'time' */
};

/* Every Symbol sema makes is the first member of a Sym. */
struct Sym {
    Symbol s;
    Dep dep;                    /* locals: what the value depends on */
    int level;                  /* LV_USER or LV_STD for globals */
    int order;                  /* globals: definition order */
    int state;                  /* global let: 0 unchecked, 1 being checked, 2 done */
    FnInfo *info;               /* SYM_FN */
    Uses *uses;                 /* global let */
    Module *module;
    Sym *lnext;                 /* next overload in the same level */
    bool shared;                /* part of a Prelude that loads share: never written
                                   after the prelude is built (see struct Prelude) */
};

typedef struct Binding {
    const char *name;
    Sym *value[LV_COUNT];       /* a top-level let */
    Sym *fns[LV_COUNT];         /* functions, chained by lnext */
    Sym *builtin;
} Binding;

typedef struct Local {
    const char *name;
    Sym *sym;
    int block;                  /* block depth, for redefinition in one block */
} Local;

typedef struct Loading {
    const char *key, *display;
} Loading;

typedef struct Loaded {
    const char *key;
    Module *module;
} Loaded;

struct Scope {
    Arena *arena;
    DiagCtx *diag;
    Program *prog;
    Binding **table;            /* open addressing, power of two */
    int cap, count;
    Sym *builtins[B_COUNT];
    Local *locals;
    int nlocals, caplocals;
    int block_depth;
    int order;
    int visit;
    Loading *stack;
    int nstack, capstack;
    Loaded *loaded;
    int nloaded, caploaded;
    Module *repl;
    Expr *call;                 /* the call whose arguments are being checked */
    bool repl_mode;
    bool parse_failed;
    const char *sandbox;        /* --sandbox: the scene's folder, resolved; NULL: imports trusted */
    Item *scene_item, *camera_item, *render_item;
    int capglobals, capmodules, capfiles;
};

typedef struct Scope Checker;

/* One function body or sdf body being checked. */
typedef struct Frame {
    struct Frame *up;           /* the frame an sdf literal stands in */
    FnInfo *fn;                 /* the function being checked (also in its sdf bodies) */
    Module *module;
    bool is_sdf;
    const char *point;          /* sdf: the name of its point */
    int base;                   /* first local of this frame */
    int slots;
    Type ret;                   /* declared return type; T_VOID: infer */
    Expr **rets;
    int nrets, caprets;
    Dep captures;               /* sdf: what the captured names depend on */
    int loops;
    Dep control;                /* what the enclosing if conditions depend on */
    int let_order;              /* top-level let being checked; INT_MAX elsewhere */
    Uses *uses;
    const char **unknown;       /* root frame: unknown names reported (once each) */
    int nunknown, capunknown;
} Frame;

/* ---- loading modules (loader.c) ----------------------------------------- */

/* The folder of a module path as shown ("." when it has none). */
const char *sema_folder_of(Arena *a, const char *path);

/* Parses one module, then (depth first) what it imports; appends it to
 * Program.modules after them. */
Module *sema_load_text(Checker *C, const char *display, const char *key, const char *text,
                       bool is_std);

/* The module an import item names: a stdlib module, or a file relative to
 * the importing one (regular files only; under --sandbox, within the
 * scene's folder).  NULL, reported, when it cannot be loaded. */
Module *sema_resolve_import(Checker *C, Module *m, Item *it);

/* Adds path to Program.files unless it is there already. */
void sema_note_file(Checker *C, const char *path);

/* Loads the prelude module (STDLIB_PRELUDE) into C. */
void sema_load_prelude(Checker *C);

#endif
