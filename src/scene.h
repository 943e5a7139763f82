/* scene.h: the resolved scene, shared by both backends.
 *
 * scene_build evaluates a checked Program at compile time: top-level lets,
 * calls of functions that make shapes, the camera/light/render blocks and
 * the `scene` expression.  Shapes are compile-time values: the result is a
 * tree (a DAG: one shape may be used twice) of Shape nodes, each made by one
 * `sdf(p) { ... }` literal with the values it captured, or by a builtin
 * wrapper (color, material, lipschitz).  Every node knows its exactness and
 * Lipschitz bound (docs/language.md, docs/rendering.md).
 *
 * For the CPU backend the root is lowered, by inlining every shape and
 * point function with the point symbolic and everything else folded, into
 * two tapes: the distance, and the distance with the material channels.
 * The GLSL backend lowers the same Shape tree itself, from the AST bodies
 * and the captured values, so the cross-check compares two lowerings.
 */
#ifndef SDFC_SCENE_H
#define SDFC_SCENE_H

#include "sema.h"
#include "settings.h"
#include "tape.h"

typedef enum FieldKind {
    FIELD_EXACT,        /* the Euclidean distance (L = 1) */
    FIELD_BOUND,        /* a lower bound of the distance, 1-Lipschitz */
    FIELD_LIPSCHITZ,    /* not 1-Lipschitz: carries a bound L > 1, marched by d/L */
    FIELD_UNKNOWN       /* a user field with no declaration: assumed L = 1, audited */
} FieldKind;

const char *field_kind_name(FieldKind k);  /* "exact", "bound", "lipschitz", "unknown" */

/* Material channels, in this order, in the material tape's outputs 1..10. */
enum {
    MAT_R, MAT_G, MAT_B, MAT_DIFFUSE, MAT_SPECULAR, MAT_SHININESS, MAT_REFLECT,
    MAT_EMIT_R, MAT_EMIT_G, MAT_EMIT_B, MAT_CHANNELS
};
typedef struct Material { float v[MAT_CHANNELS]; } Material;
extern const Material material_default;    /* grey 0.8, diffuse 1, no specular, shininess 32 */

typedef struct Value Value;
typedef struct Scene Scene;
typedef struct Shape Shape;

typedef enum ShapeKind {
    SHAPE_FIELD,        /* an sdf(p) { } literal with its captured values */
    SHAPE_MATERIAL,     /* color()/material() around kids[0] */
    SHAPE_ALIAS         /* lipschitz()/exact()/bound()/preserve(): kids[0] with another bound */
} ShapeKind;

typedef struct Capture {                 /* a name the literal's body uses from outside it */
    const Symbol *sym;
    Value *value;
} Capture;

struct Shape {
    int id;                              /* index in Scene.shapes */
    ShapeKind kind;
    const char *name;                    /* "sphere", "union", a user fn's name, or "sdf" */
    const FnDecl *fn;                    /* function whose body made it; NULL at top level */
    const Expr *lit;                     /* SHAPE_FIELD: the E_SDF literal */
    Capture *captures;                   /* SHAPE_FIELD: values of the free names of lit */
    int ncaptures;
    SrcLoc loc;                          /* the call in the user's own source that made it */
    Shape **kids;                        /* the shapes it captured (or wraps) */
    int nkids;
    int depth;                           /* 1 + the deepest kid's (limit.h depth) */
    FieldKind field;
    float lipschitz;                     /* L >= 1 for all but FIELD_EXACT/BOUND at 1 */
    Material mat;                        /* SHAPE_MATERIAL: the values */
    unsigned mat_set;                    /* SHAPE_MATERIAL: bit MAT_x set when given */
    bool box_known;                      /* bounds_lo/bounds_hi(s) found, once per node: */
    float box_lo[3], box_hi[3];          /* its {d <= 0} (all 0 when empty) */
};

typedef struct Record {
    Field *fields;                       /* AST names and locations */
    Value **values;
    int n;
} Record;

struct Value {
    Type type;
    TNode c[TYPE_MAX_WIDTH];             /* bool/int/float/vecN/matN: builder nodes, a matrix
                                            column by column (constants at top level) */
    Shape *shape;                        /* T_SHAPE */
    Record *record;                      /* T_RECORD */
    struct MatVal *mat;                  /* a float from a shape: the material it carries
                                            (the evaluator's, docs/internals.md) */
    int shadow;                          /* T_SHADOW: SHADOW_HARD / SHADOW_SOFT */
    float shadow_k;
    const char *str;                     /* T_STRING */
};

/* How an operation passes on the materials its float operands carry: the
 * rules of docs/internals.md ("Materials"), read by the evaluator and by
 * the GLSL writer, so the two lowerings apply the same ones. */
typedef enum MaterialRule {
    MATERIAL_DROPS,         /* the result carries none */
    MATERIAL_KEEPS,         /* unary: the operand's (-a, abs(a), float(a)) */
    MATERIAL_ONE_SIDE,      /* a ± c, a * c, a / c: the one side's that carries one */
    MATERIAL_PICKS,         /* min, max, c ? a : b: the side chosen */
    MATERIAL_BLENDS         /* mix(a, b, t): both, blended by t */
} MaterialRule;

/* The tape op of a binary operator on numbers or bools (OP_ADD ... OP_OR),
 * TOP_COUNT for one that has none (OP_UNION, ...): the evaluator lowers by
 * it and the GLSL writer folds constants by it (tape_fold). */
TapeOp scene_binary_op(int op);

MaterialRule material_rule_unary(int op);       /* OP_NEG, OP_NOT */
MaterialRule material_rule_binary(int op);      /* OP_ADD ... */
MaterialRule material_rule_builtin(Builtin b);

/* The constant components of a value known at compile time; false when
 * some component depends on the point. */
bool value_const(const Scene *s, const Value *v, float out[TYPE_MAX_WIDTH]);
const Value *shape_capture(const Shape *sh, const Symbol *sym);

/* Camera, Light and RenderSettings, with their defaults and ranges: settings.h */

struct Scene {
    Program *prog;
    Arena *arena;
    TapeBuilder *tb;                     /* holds every TNode of every Value */
    Shape *root;
    Shape **shapes;                      /* every node, root last */
    int nshapes;
    Camera camera;
    Light *lights;
    int nlights;
    RenderSettings render;
    bool has_material;                   /* some color()/material() node */
    bool has_reflect;                    /* some material with reflect > 0 */
    bool has_emission;
    float lipschitz;                     /* the root's L: the marcher steps by d / L */
    Tape *dist;                          /* output 0: distance */
    Tape *mat;                           /* outputs: distance, then MAT_CHANNELS */
    Tape *step;                          /* NULL, or the field the marcher steps by with
                                            L = 1: a root union whose parts with L > 1 are
                                            stepped by their own L over their own boxes
                                            (docs/rendering.md, "Local bounds") */
    /* the compiled forms of dist and step (--jit, jit.h), NULL: interpreted */
    TapeNativeFn native_dist, native_step;
    /* dist and step as in-process machine code (mcode.h), used where
     * native_* is NULL and the tape is not pruned; NULL: interpreted.  The
     * caller that compiles them frees them (main.c, cmd_render). */
    TapeNativeFn mcode_dist, mcode_step;
    int32_t dist_node;                   /* output 0 of dist, as a node of tb */
    float bounds_lo[3], bounds_hi[3];    /* of the root's {d <= 0}, searched in ±1e3, then up */
    bool bounded;                        /* to ±1e7 (valid after scene_compute_bounds); false */
    bool bounds_ready;                   /* when it reaches the search box or none is found */
    struct SceneState *state;            /* the evaluator's globals (REPL) */
    bool time_symbolic;                  /* built by scene_moving: 'time' a TOP_TIME leaf */
    Scene *moving;                       /* scene_moving's scene, once built */
};

/* Builds the scene.  scene_required: false for the REPL without a scene
 * statement (root then NULL).  Returns NULL on error (diagnostics in diag). */
Scene *scene_build(Program *prog, DiagCtx *diag, bool scene_required);

/* The scene for the GLSL writer (docs/glsl.md, "Time"): s itself when the
 * program does not read 'time', else the program built again with 'time' a
 * leaf that is never folded (tb_time), so that the values made from it (a
 * shape's captured numbers) stay expressions.  Its camera, lights and
 * render settings are s's (taken at s's time); what GLSL needs at compile
 * time must not depend on time (a Lipschitz bound, a material: errors
 * here), and a require that depends on it must hold at every time (by
 * intervals).  Built once and kept; NULL on error (diagnostics in diag). */
const Scene *scene_moving(const Scene *s, DiagCtx *diag);

/* Fills bounds_lo/hi and bounded (interval search, part by part for a root
 * union, so its cost grows with the scene's size, not its square; a few ms
 * for small scenes, so only commands that need it call it).  When
 * bounded, the box holds every inside point within ±1e7, so clipping rays to
 * it loses nothing; when nothing is found the scene is not bounded. */
void scene_compute_bounds(Scene *s);

/* The bounds, found on the first call and kept (a cache in the Scene, so a
 * const Scene may ask): whether the scene is bounded, and its box then.
 * Every reader goes through it, so no output depends on whether some
 * earlier command happened to compute them. */
bool scene_bounds(const Scene *s, float lo[3], float hi[3]);

/* Sets seen[id] for every node reachable from sh with id < n: the scene's
 * tree, not the shapes a REPL session made on the side (audit, warnings). */
void scene_mark_tree(const Shape *sh, int n, bool *seen);

/* The distance tape of any node (REPL, audit); tagged by shape id.  NULL
 * when the node's field cannot be compiled (over TAPE_MAX_REGS registers). */
Tape *scene_shape_tape(Scene *s, Shape *sh);

/* The default scene rendered by `sdfc -o out.png` with no scene file. */
extern const char scene_default_source[];



/* REPL support: evaluate a checked expression at compile time against the
 * scene's globals (a shape applied to a constant point folds to a number);
 * define one more checked top-level let.  false on error (diagnostics). */
/* The value of a top-level name (e an E_NAME of a SYM_GLOBAL), converted
 * to e's type as the evaluator would: read from the scene, which stays
 * as it is (the GLSL writer's view).  false when it has none. */
bool scene_global_value(const Scene *s, const Expr *e, Value *out);

bool scene_eval_expr(Scene *s, DiagCtx *diag, const Expr *e, Value *out);

/* The GLSL writer's evaluator (docs/glsl.md, "Shapes inside field
 * bodies").  scene_fork: a copy of s whose builder and list of shapes are
 * its own, in arena, so that what an evaluation on the copy makes (shapes,
 * constants) never reaches s; the shapes of s are shared, read-only.
 * scene_eval_local: the compile-time value of e, an expression of a body
 * of fn (NULL: a top-level literal), evaluated on a fork as the CPU
 * lowering does; the body's own names (locals, parameters, loop counters)
 * are asked of resolve, which gives their compile-time values or says no.
 * false when a name had none or the evaluation failed; it writes no
 * diagnostic. */
typedef bool (*SceneResolve)(void *ctx, const Symbol *sym, Value *out);
Scene *scene_fork(const Scene *s, Arena *arena);
bool scene_eval_local(Scene *fork, const Expr *e, const FnDecl *fn, SceneResolve resolve,
                      void *ctx, Value *out);
bool scene_define(Scene *s, DiagCtx *diag, Item *let_item);
#endif
