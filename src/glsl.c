/* glsl.c: lowering the resolved shape tree to readable GLSL (docs/glsl.md).
 *
 * Input: a Scene from scene_build, whose nodes keep the AST of the
 * `sdf(p) { }` literal that made them, the function that made it and the
 * values it captured.  Output: GLSL functions, one per function *instance*:
 *
 *   - a literal whose captured names are all non-shape parameters of the
 *     function that made it (a primitive such as sphere(r)) becomes one
 *     generic function `float sdfc_sphere(vec3 p, float r)`, shared by
 *     every node it made and called with the captured values as literals;
 *   - any other literal (an operator capturing shapes, a literal capturing
 *     locals or globals) becomes a function specialised to its node, the
 *     captured numbers written as literals and a call `s(q)` of a captured
 *     shape written as the call of that shape's own function;
 *   - a user point function becomes `sdfc_NAME(...)`; shape parameters and
 *     parameters that bound a loop are specialised away (GLSL ES 1.00 wants
 *     constant loop bounds), giving sdfc_NAME_2, ... when needed.
 *
 * With materials (sdfColor, full shaders) every instance whose result can
 * carry a material has a second variant returning an `sdfc_Surface` (the
 * distance and the ten material channels), by the rules of
 * docs/internals.md: a shape's value carries its material, min/max pick a
 * side, mix blends, negation and arithmetic with a plain operand keep it,
 * everything else drops it (the value goes on as a plain float).
 *
 * Shapes built or applied inside a body are compile-time values: the
 * writer follows what each point of a body knows (captured values,
 * specialised parameters, known lets and vars, the counters of unrolled
 * loops) and has the evaluator make each such shape on a fork of the
 * scene (scene_eval_local); a loop whose counter or assignments a shape
 * needs is unrolled (docs/glsl.md, "Shapes inside field bodies").
 *
 * Functions are written in dependency order (a callee before its caller);
 * the struct and the small sdfc_surf_* helpers first, only those used.
 * What cannot be written (a value needed at compile time that depends on
 * the point, which --check refuses first) is reported at its source line
 * and the result is NULL.  src/glsl_shader.c writes the rest of whole
 * shaders.
 */
#include "glsl_priv.h"
#include "limit.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef SDFC_VERSION
#define SDFC_VERSION "unknown"
#endif

void glsl_format_float(char *buf, float v)
{
    if (isnan(v)) {
        strcpy(buf, "0.0");
        return;
    }
    if (isinf(v)) {                     /* GLSL has no literal for it */
        strcpy(buf, v > 0 ? "3.4028235e38" : "-3.4028235e38");
        return;
    }
    if (v == 0.0f) {
        strcpy(buf, signbit(v) ? "-0.0" : "0.0");
        return;
    }
    char tmp[32];
    for (int prec = 6; prec <= 9; prec++) {     /* the shortest that reads back */
        snprintf(tmp, sizeof tmp, "%.*g", prec, (double)v);
        if (strtof(tmp, NULL) == v)
            break;
    }
    /* a decimal point before any exponent: 1e-05 -> 1.0e-05, 3 -> 3.0 */
    char *e = strchr(tmp, 'e');
    if (!strchr(tmp, '.')) {
        if (e) {
            size_t head = (size_t)(e - tmp);
            snprintf(buf, 48, "%.*s.0%s", (int)head, tmp, e);
        } else {
            snprintf(buf, 48, "%s.0", tmp);
        }
    } else {
        snprintf(buf, 48, "%s", tmp);
    }
}

/* ---- generator state ------------------------------------------------------ */

typedef struct Val {                    /* a compile-time value */
    Type type;
    float v[TYPE_MAX_WIDTH];            /* a matrix column by column */
} Val;

typedef struct Binding {                /* a name replaced by its compile-time value */
    const Symbol *sym;
    const Shape *shape;                 /* a shape, or NULL for a value */
    Val val;
    /* a local whose value is known only when the shader runs (from here
     * on): cause is the loop whose unrolling would make it known, NULL
     * when nothing would (it depends on the point) */
    bool unknown;
    const Stmt *cause;
    /* a captured number that depends on 'time' (scene_moving): its GLSL
     * text over sdfc_time, and the value itself for the evaluator */
    const char *text;
    const Value *value;
} Binding;

typedef enum { INST_LIT, INST_FN, INST_MATNODE } InstKind;

typedef struct Instance {
    InstKind kind;
    const Expr *lit;                    /* INST_LIT */
    const FnDecl *fn;                   /* INST_FN; INST_LIT: the function that made it */
    const Shape *shape;                 /* INST_LIT: the first node; INST_MATNODE: the node */
    const Symbol *fnsym;                /* INST_FN: for the return type */
    Binding *binds;
    int nbinds;
    const Symbol **params;              /* INST_LIT generic: the captured parameters */
    int nparams;
    bool mat;                           /* the material variant */
    unsigned matparams;                 /* INST_FN mat: bit i, parameter i is an sdfc_Surface */
    bool carries;                       /* mat: returns sdfc_Surface */
    const char *name;
    int state;                          /* 0 not written, 1 being written, 2 written */
    uint64_t hash;                      /* of the key find_instance looks up */
    struct Instance *next;              /* in its hash bucket */
} Instance;

enum {                                  /* the small helpers of material variants */
    H_SURFACE, H_PLAIN, H_MIN, H_MAX, H_MIX, H_NEG, H_ABS, H_ADD, H_SUB, H_RSUB, H_MUL,
    H_DIV, H_RDIV, H_COUNT
};
static const char *const helper_names[H_COUNT] = {
    "sdfc_Surface", "sdfc_plain", "sdfc_surf_min", "sdfc_surf_max", "sdfc_surf_mix",
    "sdfc_surf_neg", "sdfc_surf_abs", "sdfc_surf_add", "sdfc_surf_sub", "sdfc_surf_rsub",
    "sdfc_surf_mul", "sdfc_surf_div", "sdfc_surf_rdiv",
};

typedef struct GlobalConst {            /* a top-level let the code reads: a const */
    const Symbol *sym;
    const char *name;
} GlobalConst;

/* A table from strings to counters (open addressing). */
typedef struct StrCount {
    const char **keys;
    int *vals;
    int n, cap;                         /* cap: a power of two, or 0 */
} StrCount;

typedef struct Gen {
    const Scene *scene;
    Scene *work;                        /* a fork of scene: the shapes made inside
                                           bodies (scene_eval_local) */
    DiagCtx *diag;
    Arena *tmp;                         /* every intermediate string and table */
    StrBuf fns;                        /* the functions, callee before caller */
    StrBuf consts;                     /* const declarations of the globals read */
    GlobalConst *globals;
    int nglobals, capglobals;
    StrCount names;                     /* every name taken (the counts unused) */
    StrCount bases;                     /* unique_name: per base, the last suffix tried */
    StrCount fn_insts;                  /* per function and variant, its instances */
    Instance **insts;
    int ninsts, capinsts;
    Instance **ibuckets;                /* find_instance: insts by key hash */
    int nbuckets, nindexed;             /* insts[0..nindexed) are in the buckets */
    signed char *carry_memo;            /* per shape id: -1 unknown, 0, 1, 2 computing */
    int nmemo;
    bool helper[H_COUNT];
    bool normalize[5];                  /* sdfc_safe_normalize needed, by width */
    bool transpose[2];                  /* sdfc_transpose2, sdfc_transpose3 needed */
    bool uses_time;                     /* the text reads the uniform sdfc_time */
    const Stmt **unrolled;              /* loops written once per value of the counter */
    int nunrolled, capunrolled;
    long unroll_left;                   /* copies of loop bodies still allowed: the
                                           CPU's budget (--limit-iterations), which
                                           unrolls every loop the GLSL unrolls */
    bool failed;
} Gen;

typedef struct Fx {                     /* one function being written */
    Gen *g;
    const FnDecl *fn;                   /* whose body (NULL: a top-level literal) */
    const Binding *binds;
    int nbinds;
    bool *declared;                     /* per binding: written as a const local */
    Binding *consts;                    /* immutable locals with a known value */
    int nconsts, capconsts;
    int *cindex;                        /* symbol -> 1 + its newest entry in consts */
    int ncindex;                        /* a power of two, > 2 nconsts; 0: none yet */
    const Symbol **matvars;             /* locals of type sdfc_Surface */
    int nmatvars, capmatvars;
    bool mat;
    bool carries;
    StrBuf body;
    int indent;
    /* compile-time values (docs/glsl.md, "Shapes inside field bodies") */
    const Stmt *why;                    /* fold failed: the loop to unroll, or NULL */
    bool why_hard;                      /* ... and no unrolling would help */
    const Stmt *retry;                  /* write the body again with this loop unrolled */
    int runtime;                        /* depth of ifs and loops decided when run */
    const Stmt *rt_cause;               /* the innermost such loop (NULL: an if) */
    bool rt_hard;
    const char *brk;                    /* innermost loop unrolled: its break flag */
    bool in_unrolled;                   /* the innermost loop is unrolled: */
    const Stmt *unroll_loop;            /* that loop, */
    int unroll_rt;                      /* the runtime depth of its copies, */
    int stop;                           /* 1 a continue, 2 a break decided now: the
                                           rest of the copy is not written */
    int rt_broken;                      /* levels added by a break decided when run */
    bool returned;                      /* a return decided when run is above: what is
                                           assigned from here on is known only then */
} Fx;

typedef struct Out {                    /* an emitted expression */
    const char *s;
    int prec;
    bool mat;                           /* of type sdfc_Surface */
} Out;

/* GLSL precedences, higher binds tighter */
enum { P_TERN = 3, P_OR = 4, P_AND = 6, P_EQ = 10, P_REL = 11, P_ADD = 13, P_MUL = 14,
       P_UNARY = 15, P_POST = 16 };

static void fail(Gen *g, SrcLoc loc, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void fail(Gen *g, SrcLoc loc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    diag_verror(g->diag, loc, "cannot emit GLSL: ", fmt, ap);
    va_end(ap);
    g->failed = true;
}

static Out out_mk(int prec, bool mat, const char *s)
{
    Out o = {s, prec, mat};
    return o;
}

static const char *paren(Gen *g, Out o, int need)
{
    if (o.prec >= need)
        return o.s;
    return arena_printf(g->tmp, "(%s)", o.s);
}

static const char *glsl_type(Type t)
{
    switch (t) {
    case T_BOOL: return "bool";
    case T_INT: return "int";
    case T_FLOAT: return "float";
    case T_VEC2: return "vec2";
    case T_VEC3: return "vec3";
    case T_VEC4: return "vec4";
    case T_MAT2: return "mat2";
    case T_MAT3: return "mat3";
    default: return "float";
    }
}

/* ---- names ---------------------------------------------------------------- */

static const char *const reserved_words[] = {
    /* keywords and reserved words of GLSL ES 1.00 and 3.00 */
    "attribute", "const", "uniform", "varying", "layout", "centroid", "flat", "smooth",
    "break", "continue", "do", "for", "while", "switch", "case", "default", "if", "else",
    "in", "out", "inout", "float", "int", "void", "bool", "true", "false", "invariant",
    "discard", "return", "mat2", "mat3", "mat4", "mat2x2", "mat2x3", "mat2x4", "mat3x2",
    "mat3x3", "mat3x4", "mat4x2", "mat4x3", "mat4x4", "vec2", "vec3", "vec4", "ivec2",
    "ivec3", "ivec4", "bvec2", "bvec3", "bvec4", "uint", "uvec2", "uvec3", "uvec4",
    "lowp", "mediump", "highp", "precision", "sampler2D", "sampler3D", "samplerCube",
    "sampler2DShadow", "samplerCubeShadow", "sampler2DArray", "sampler2DArrayShadow",
    "isampler2D", "isampler3D", "isamplerCube", "isampler2DArray", "usampler2D",
    "usampler3D", "usamplerCube", "usampler2DArray", "struct", "asm", "class", "union",
    "enum", "typedef", "template", "this", "packed", "goto", "inline", "noinline",
    "volatile", "public", "static", "extern", "external", "interface", "long", "short",
    "double", "half", "fixed", "unsigned", "superp", "input", "output", "hvec2", "hvec3",
    "hvec4", "dvec2", "dvec3", "dvec4", "fvec2", "fvec3", "fvec4", "sampler1D",
    "sampler1DShadow", "sampler2DRect", "sampler3DRect", "sampler2DRectShadow",
    "sampler1DArray", "sampler1DArrayShadow", "isampler1D", "usampler1D", "samplerBuffer",
    "isamplerBuffer", "usamplerBuffer", "sizeof", "cast", "namespace", "using", "resource",
    "patch", "sample", "subroutine", "common", "partition", "active", "filter", "image1D",
    "image2D", "image3D", "imageCube", "iimage2D", "uimage2D", "coherent", "restrict",
    "readonly", "writeonly", "buffer", "shared", "atomic_uint", "noperspective", "precise",
    "row_major", "main", "sdf", "sdfColor",
    /* macros a page may have defined: the preprocessor, Three.js's prefix and <common> */
    "GL_ES", "GL_FRAGMENT_PRECISION_HIGH", "HIGH_PRECISION", "SHADER_NAME", "SHADER_TYPE",
    "PI", "PI2", "PI_HALF", "RECIPROCAL_PI", "RECIPROCAL_PI2", "EPSILON", "LOG2", "saturate",
    "whiteComplement", "pc_fragColor", "texture2DLodEXT", "textureCubeLodEXT", "PAGE_HAS_COLOR",
    /* built-in functions (a local of that name would hide them) */
    "radians", "degrees", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh",
    "tanh", "asinh", "acosh", "atanh", "pow", "exp", "log", "exp2", "log2", "sqrt",
    "inversesqrt", "abs", "sign", "floor", "trunc", "round", "roundEven", "ceil", "fract",
    "mod", "modf", "min", "max", "clamp", "mix", "step", "smoothstep", "isnan", "isinf",
    "floatBitsToInt", "floatBitsToUint", "intBitsToFloat", "uintBitsToFloat",
    "packSnorm2x16", "unpackSnorm2x16", "packUnorm2x16", "unpackUnorm2x16",
    "packHalf2x16", "unpackHalf2x16", "length", "distance", "dot", "cross", "normalize",
    "faceforward", "reflect", "refract", "matrixCompMult", "outerProduct", "transpose",
    "determinant", "inverse", "lessThan", "lessThanEqual", "greaterThan",
    "greaterThanEqual", "equal", "notEqual", "any", "all", "not", "texture", "texture2D",
    "textureCube", "texture2DProj", "texture2DLod", "textureSize", "textureLod",
    "textureProj", "texelFetch", "textureGrad", "textureOffset", "dFdx", "dFdy", "fwidth",
};

static bool is_reserved(const char *name)
{
    for (size_t i = 0; i < sizeof reserved_words / sizeof reserved_words[0]; i++)
        if (strcmp(reserved_words[i], name) == 0)
            return true;
    return false;
}

/* A user's local name as GLSL accepts it: kept unless it is a GLSL word,
 * reserved (gl_, __) or could meet one of ours (sdfc_). */
static const char *local_name(Gen *g, const char *name)
{
    if (!is_reserved(name) && strncmp(name, "gl_", 3) != 0 && !strstr(name, "__") &&
        strncmp(name, "sdfc_", 5) != 0)
        return name;
    char *s = arena_printf(g->tmp, "sdfc_v_%s", name);
    for (char *q = s; (q = strstr(q, "__")) != NULL;)
        q[1] = 'x';
    return s;
}

/* FNV-1a over bytes, continuing from h. */
static uint64_t hash_bytes(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 0x100000001b3ull;
    return h;
}

static uint64_t hash_str(const char *s) { return hash_bytes(0xcbf29ce484222325ull, s, strlen(s)); }

/* The slot of name in an open-addressing table of strings (cap a power of
 * two): where it is, or the empty slot where it would go. */
static int str_slot(const char *const *tab, int cap, const char *name)
{
    int i = (int)(hash_str(name) & (uint64_t)(cap - 1));
    while (tab[i] && strcmp(tab[i], name) != 0)
        i = (i + 1) & (cap - 1);
    return i;
}

/* The counter of key in t (0 when new); key must outlive the table. */
static int *str_count(Gen *g, StrCount *t, const char *key)
{
    if (2 * (t->n + 1) > t->cap) {
        int cap = t->cap ? 2 * t->cap : 64;
        const char **keys = arena_alloc(g->tmp, (size_t)cap * sizeof *keys);
        int *vals = arena_alloc(g->tmp, (size_t)cap * sizeof *vals);
        for (int i = 0; i < t->cap; i++)
            if (t->keys[i]) {
                int at = str_slot(keys, cap, t->keys[i]);
                keys[at] = t->keys[i];
                vals[at] = t->vals[i];
            }
        t->keys = keys;
        t->vals = vals;
        t->cap = cap;
    }
    int at = str_slot(t->keys, t->cap, key);
    if (!t->keys[at]) {
        t->keys[at] = key;
        t->n++;
    }
    return &t->vals[at];
}

static bool name_taken(const Gen *g, const char *name)
{
    return g->names.cap > 0 && g->names.keys[str_slot(g->names.keys, g->names.cap, name)] != NULL;
}

static void name_reserve(Gen *g, const char *name) { *str_count(g, &g->names, name) = 1; }

/* sdfc_BASE, or sdfc_BASE_2, ... when taken.  The suffixes of a base are
 * tried in order, each once over the whole emission, so n shapes of one
 * name cost n lookups, not n^2. */
static const char *unique_name(Gen *g, const char *base)
{
    char *clean = arena_strdup(g->tmp, base);
    for (char *q = clean; *q; q++)
        if (!((*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') ||
              (*q >= '0' && *q <= '9') || *q == '_'))
            *q = '_';
    for (char *q; (q = strstr(clean, "__")) != NULL;)
        memmove(q, q + 1, strlen(q));
    const char *name = arena_printf(g->tmp, "sdfc_%s", clean);
    int *k = str_count(g, &g->bases, clean);
    if (*k == 0 && !name_taken(g, name)) {
        *k = 1;
    } else {
        if (*k < 2)
            *k = 2;
        for (;; (*k)++) {
            name = arena_printf(g->tmp, "sdfc_%s_%d", clean, *k);
            if (!name_taken(g, name))
                break;
        }
    }
    name_reserve(g, name);
    return name;
}

/* ---- literals -------------------------------------------------------------- */

static const char *float_lit(Gen *g, float v)
{
    char buf[48];
    glsl_format_float(buf, v);
    return arena_strdup(g->tmp, buf);
}

static Out val_lit(Gen *g, const Val *v)
{
    switch (v->type) {
    case T_BOOL:
        return out_mk(P_POST, false, v->v[0] != 0.0f ? "true" : "false");
    case T_INT:
        return out_mk(v->v[0] < 0 ? P_UNARY : P_POST, false,
                      arena_printf(g->tmp, "%d", (int)v->v[0]));
    case T_MAT2:
    case T_MAT3: {                      /* every component, column by column */
        const char *s = arena_printf(g->tmp, "%s(%s", glsl_type(v->type), float_lit(g, v->v[0]));
        for (int i = 1; i < type_width(v->type); i++)
            s = arena_printf(g->tmp, "%s, %s", s, float_lit(g, v->v[i]));
        return out_mk(P_POST, false, arena_printf(g->tmp, "%s)", s));
    }
    case T_VEC2:
    case T_VEC3:
    case T_VEC4: {
        int w = type_width(v->type);
        bool same = true;
        for (int i = 1; i < w; i++)
            same = same && v->v[i] == v->v[0] && signbit(v->v[i]) == signbit(v->v[0]);
        const char *s = arena_printf(g->tmp, "%s(%s", glsl_type(v->type), float_lit(g, v->v[0]));
        for (int i = 1; i < w && !same; i++)
            s = arena_printf(g->tmp, "%s, %s", s, float_lit(g, v->v[i]));
        return out_mk(P_POST, false, arena_printf(g->tmp, "%s)", s));
    }
    default: {
        const char *s = float_lit(g, v->v[0]);
        return out_mk(s[0] == '-' ? P_UNARY : P_POST, false, s);
    }
    }
}

/* ---- values over time ---------------------------------------------------------
 * In the scene of scene_moving a number made from 'time' is a DAG of tape
 * nodes over the leaf TOP_TIME: it is written as a GLSL expression over
 * sdfc_time, op by op with the tape's GLSL semantics (src/tape.h). */

static const char *node_text(Gen *g, TNode n, int depth)
{
    const TapeBuilder *tb = g->work->tb;
    float c;
    if (tb_is_const(tb, n, &c))
        return float_lit(g, c);
    TNode a[3];
    TapeOp op = tb_node_op(tb, n, a);
    if (depth > 200) {                  /* far deeper than any expression written */
        g->failed = true;
        return "0.0";
    }
    const char *x = tape_op_arity(op) > 0 ? node_text(g, a[0], depth + 1) : NULL;
    const char *y = tape_op_arity(op) > 1 ? node_text(g, a[1], depth + 1) : NULL;
    const char *z = tape_op_arity(op) > 2 ? node_text(g, a[2], depth + 1) : NULL;
    static const char *const fn1[TOP_COUNT] = {
        [TOP_ABS] = "abs", [TOP_SQRT] = "sqrt", [TOP_INVSQRT] = "inversesqrt",
        [TOP_SIN] = "sin", [TOP_COS] = "cos", [TOP_TAN] = "tan", [TOP_ASIN] = "asin",
        [TOP_ACOS] = "acos", [TOP_ATAN] = "atan", [TOP_EXP] = "exp", [TOP_LOG] = "log",
        [TOP_EXP2] = "exp2", [TOP_LOG2] = "log2", [TOP_FLOOR] = "floor", [TOP_CEIL] = "ceil",
        [TOP_FRACT] = "fract", [TOP_SIGN] = "sign",
        [TOP_MIN] = "min", [TOP_MAX] = "max", [TOP_POW] = "pow", [TOP_ATAN2] = "atan",
        [TOP_MOD] = "mod", [TOP_STEP] = "step", [TOP_CLAMP] = "clamp", [TOP_MIX] = "mix",
    };
    static const char *const rel[TOP_COUNT] = {
        [TOP_LT] = "<", [TOP_LE] = "<=", [TOP_GT] = ">", [TOP_GE] = ">=", [TOP_EQ] = "==",
        [TOP_NE] = "!=",
    };
    switch (op) {
    case TOP_TIME:
        g->uses_time = true;
        return "sdfc_time";
    case TOP_NEG: return arena_printf(g->tmp, "(-%s)", x);
    case TOP_SQUARE: return arena_printf(g->tmp, "(%s * %s)", x, x);
    case TOP_ROUND: return arena_printf(g->tmp, "floor(%s + 0.5)", x);
    case TOP_NOT: return arena_printf(g->tmp, "(%s == 0.0 ? 1.0 : 0.0)", x);
    case TOP_ADD: return arena_printf(g->tmp, "(%s + %s)", x, y);
    case TOP_SUB: return arena_printf(g->tmp, "(%s - %s)", x, y);
    case TOP_MUL: return arena_printf(g->tmp, "(%s * %s)", x, y);
    case TOP_DIV: return arena_printf(g->tmp, "(%s / %s)", x, y);
    case TOP_AND: return arena_printf(g->tmp, "(%s != 0.0 && %s != 0.0 ? 1.0 : 0.0)", x, y);
    case TOP_OR: return arena_printf(g->tmp, "(%s != 0.0 || %s != 0.0 ? 1.0 : 0.0)", x, y);
    case TOP_SELECT: return arena_printf(g->tmp, "(%s != 0.0 ? %s : %s)", x, y, z);
    case TOP_FMA_UNUSED: return arena_printf(g->tmp, "(%s * %s + %s)", x, y, z);
    default:
        if (rel[op])
            return arena_printf(g->tmp, "(%s %s %s ? 1.0 : 0.0)", x, rel[op], y);
        if (fn1[op] && z)
            return arena_printf(g->tmp, "%s(%s, %s, %s)", fn1[op], x, y, z);
        if (fn1[op] && y)
            return arena_printf(g->tmp, "%s(%s, %s)", fn1[op], x, y);
        if (fn1[op] && x)
            return arena_printf(g->tmp, "%s(%s)", fn1[op], x);
        g->failed = true;               /* the point: sema keeps it out of captures */
        return "0.0";
    }
}

/* The GLSL text of a value that depends on time (and on no point), of its
 * type: a float, vecN(...), int(...), a bool, matN(...). */
static const char *value_text(Gen *g, const Value *v)
{
    int w = type_width(v->type);
    if (w == 0)
        return NULL;
    const char *parts = NULL;
    for (int i = 0; i < w; i++) {
        const char *t = node_text(g, v->c[i], 0);
        parts = parts ? arena_printf(g->tmp, "%s, %s", parts, t) : t;
    }
    switch (v->type) {
    case T_FLOAT: return parts;
    case T_INT: return arena_printf(g->tmp, "int(%s)", parts);
    case T_BOOL: return arena_printf(g->tmp, "(%s != 0.0)", parts);
    default: return arena_printf(g->tmp, "%s(%s)", glsl_type(v->type), parts);
    }
}

/* Whether a captured value depends on time (and not on a point): it has no
 * constant value but a text over sdfc_time. */
static bool value_moves(const Gen *g, const Value *v)
{
    if (!g->work->time_symbolic || type_width(v->type) == 0)
        return false;
    float tmp[TYPE_MAX_WIDTH];
    return !value_const(g->work, v, tmp);
}

static bool value_to_val(const Gen *g, const Value *value, Val *out)
{
    memset(out, 0, sizeof *out);
    out->type = value->type;
    if (type_width(value->type) == 0)
        return false;
    return value_const(g->work, value, out->v);
}

/* ---- helpers of the material variants -------------------------------------- */

static void need_helper(Gen *g, int h)
{
    g->helper[H_SURFACE] = true;
    g->helper[h] = true;
}

static void write_helpers(const Gen *g, StrBuf *b)
{
    /* normalize(0) is 0 on the CPU (never NaN): the same here */
    static const char *const vt[5] = {NULL, "float", "vec2", "vec3", "vec4"};
    for (int w = 1; w <= 4; w++)
        if (g->normalize[w])
            strbuf_printf(b, "%s sdfc_safe_normalize(%s v) { return v / max(length(v), 1.0e-30); }\n",
                        vt[w], vt[w]);
    /* GLSL ES 1.00 has no transpose() */
    if (g->transpose[0])
        strbuf_puts(b, "mat2 sdfc_transpose2(mat2 m) { return mat2(m[0][0], m[1][0], m[0][1], m[1][1]); }\n");
    if (g->transpose[1])
        strbuf_puts(b, "mat3 sdfc_transpose3(mat3 m) {\n"
                       "    return mat3(m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1],\n"
                       "                m[0][2], m[1][2], m[2][2]);\n}\n");
    if (!g->helper[H_SURFACE])
        return;
    const Material *m = &material_default;
    char c[MAT_CHANNELS][48];
    for (int i = 0; i < MAT_CHANNELS; i++)
        glsl_format_float(c[i], m->v[i]);
    strbuf_puts(b, "// a distance with the material of the surface it comes from:\n"
                 "// brdf = (diffuse, specular, shininess, reflect)\n"
                 "struct sdfc_Surface { float d; vec3 color; vec4 brdf; vec3 emission; };\n");
    if (g->helper[H_PLAIN])
        strbuf_printf(b, "sdfc_Surface sdfc_plain(float d) {\n"
                       "    return sdfc_Surface(d, vec3(%s, %s, %s), vec4(%s, %s, %s, %s), vec3(%s, %s, %s));\n}\n",
                    c[MAT_R], c[MAT_G], c[MAT_B], c[MAT_DIFFUSE], c[MAT_SPECULAR],
                    c[MAT_SHININESS], c[MAT_REFLECT], c[MAT_EMIT_R], c[MAT_EMIT_G], c[MAT_EMIT_B]);
    if (g->helper[H_MIN])
        strbuf_puts(b, "sdfc_Surface sdfc_surf_min(sdfc_Surface a, sdfc_Surface b) {\n"
                     "    if (a.d < b.d) return a;\n    return b;\n}\n");
    if (g->helper[H_MAX])
        strbuf_puts(b, "sdfc_Surface sdfc_surf_max(sdfc_Surface a, sdfc_Surface b) {\n"
                     "    if (a.d > b.d) return a;\n    return b;\n}\n");
    if (g->helper[H_MIX])
        strbuf_puts(b, "sdfc_Surface sdfc_surf_mix(sdfc_Surface a, sdfc_Surface b, float t) {\n"
                     "    return sdfc_Surface(mix(a.d, b.d, t), mix(a.color, b.color, t),\n"
                     "                        mix(a.brdf, b.brdf, t), mix(a.emission, b.emission, t));\n}\n");
    static const struct { int h; const char *text; } ops[] = {
        {H_NEG, "sdfc_Surface sdfc_surf_neg(sdfc_Surface a) { a.d = -a.d; return a; }\n"},
        {H_ABS, "sdfc_Surface sdfc_surf_abs(sdfc_Surface a) { a.d = abs(a.d); return a; }\n"},
        {H_ADD, "sdfc_Surface sdfc_surf_add(sdfc_Surface a, float c) { a.d = a.d + c; return a; }\n"},
        {H_SUB, "sdfc_Surface sdfc_surf_sub(sdfc_Surface a, float c) { a.d = a.d - c; return a; }\n"},
        {H_RSUB, "sdfc_Surface sdfc_surf_rsub(float c, sdfc_Surface a) { a.d = c - a.d; return a; }\n"},
        {H_MUL, "sdfc_Surface sdfc_surf_mul(sdfc_Surface a, float c) { a.d = a.d * c; return a; }\n"},
        {H_DIV, "sdfc_Surface sdfc_surf_div(sdfc_Surface a, float c) { a.d = a.d / c; return a; }\n"},
        {H_RDIV, "sdfc_Surface sdfc_surf_rdiv(float c, sdfc_Surface a) { a.d = c / a.d; return a; }\n"},
    };
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++)
        if (g->helper[ops[i].h])
            strbuf_puts(b, ops[i].text);
}

/* ---- forward declarations of the mutually recursive parts ------------------ */

static Out emit_expr(Fx *fx, const Expr *e, bool want_mat);
static void emit_stmt(Fx *fx, const Stmt *s);
static bool expr_carries(Fx *fx, const Expr *e);
static bool shape_carries(Gen *g, const Shape *sh);
static const Shape *peek_shape(Fx *fx, const Expr *e);
static Instance *lit_instance(Gen *g, const Shape *sh, bool mat, const char ***args, int *nargs);
static void write_instance(Gen *g, Instance *in);

static void fx_init(Fx *fx, Gen *g, const Binding *binds, int nbinds, bool mat)
{
    memset(fx, 0, sizeof *fx);
    fx->g = g;
    fx->binds = binds;
    fx->nbinds = nbinds;
    fx->mat = mat;
    fx->indent = 1;
}

static unsigned sym_slot(const Symbol *sym)
{
    uintptr_t h = (uintptr_t)sym;
    h ^= h >> 17;
    h *= (uintptr_t)0x9E3779B97F4A7C15ull;
    return (unsigned)(h >> 7);
}

/* A name the instance replaces by its compile-time value. */
static const Binding *fx_bound(const Fx *fx, const Symbol *sym)
{
    for (int i = 0; i < fx->nbinds; i++)
        if (fx->binds[i].sym == sym)
            return &fx->binds[i];
    return NULL;
}

/* ... or, for folding, a local whose value is known. */
static const Binding *fx_binding(const Fx *fx, const Symbol *sym)
{
    for (int i = 0; i < fx->nbinds; i++)
        if (fx->binds[i].sym == sym)
            return &fx->binds[i];
    if (fx->ncindex == 0)
        return NULL;
    unsigned mask = (unsigned)fx->ncindex - 1;
    for (unsigned h = sym_slot(sym) & mask;; h = (h + 1) & mask) {
        int at = fx->cindex[h] - 1;
        if (at < 0)
            return NULL;
        if (fx->consts[at].sym == sym)
            return &fx->consts[at];
    }
}

/* Indexes consts[at] as the newest entry of its symbol. */
static void cindex_put(Fx *fx, int at)
{
    unsigned mask = (unsigned)fx->ncindex - 1;
    unsigned h = sym_slot(fx->consts[at].sym) & mask;
    while (fx->cindex[h] != 0 && fx->consts[fx->cindex[h] - 1].sym != fx->consts[at].sym)
        h = (h + 1) & mask;
    fx->cindex[h] = at + 1;
}

/* The index over consts[0..nconsts), built anew. */
static void cindex_rebuild(Fx *fx, int cap)
{
    fx->ncindex = cap;
    fx->cindex = arena_alloc(fx->g->tmp, sizeof(int) * (size_t)cap);
    memset(fx->cindex, 0, sizeof(int) * (size_t)cap);
    for (int i = 0; i < fx->nconsts; i++)
        cindex_put(fx, i);
}

static void fx_push(Fx *fx, const Binding *b)
{
    ARRAY_PUSH(fx->g->tmp, fx->consts, fx->nconsts, fx->capconsts, *b);
    if (2 * fx->nconsts >= fx->ncindex)
        cindex_rebuild(fx, fx->ncindex ? 4 * fx->ncindex : 64);
    else
        cindex_put(fx, fx->nconsts - 1);
}

/* Forgets what was learnt since consts held n entries. */
static void fx_truncate(Fx *fx, int n)
{
    if (n == fx->nconsts)
        return;
    fx->nconsts = n;
    cindex_rebuild(fx, fx->ncindex ? fx->ncindex : 64);
}

/* From here on, sym has the compile-time value v (or is the shape sh). */
static void fx_know(Fx *fx, const Symbol *sym, const Val *v, const Shape *sh)
{
    Binding b;
    memset(&b, 0, sizeof b);
    b.sym = sym;
    b.shape = sh;
    if (v)
        b.val = *v;
    fx_push(fx, &b);
}

/* From here on, sym is known only when the shader runs; unrolling cause
 * (a loop) would make it known, unless hard. */
static void fx_forget(Fx *fx, const Symbol *sym, const Stmt *cause, bool hard)
{
    Binding b;
    memset(&b, 0, sizeof b);
    b.sym = sym;
    b.unknown = true;
    b.cause = hard ? NULL : cause;
    fx_push(fx, &b);
}

/* fx->why and fx->why_hard for a name with no compile-time value. */
static void note_unknown(Fx *fx, const Binding *bd)
{
    if (bd && bd->unknown && bd->cause) {
        if (!fx->why)
            fx->why = bd->cause;
    } else {
        fx->why_hard = true;
    }
}

static bool is_matvar(const Fx *fx, const Symbol *sym)
{
    for (int i = 0; i < fx->nmatvars; i++)
        if (fx->matvars[i] == sym)
            return true;
    return false;
}

/* The type an expression has before its implicit conversion. */
static Type natural_type(const Expr *e)
{
    return e->from != T_ERROR ? e->from : e->type;
}

/* ---- compile-time values ----------------------------------------------------- */

/* The value of a global let (or any expression sema resolved to globals). */
static bool global_value(Gen *g, const Expr *e, Value *out)
{
    memset(out, 0, sizeof *out);
    if (e->kind == E_NAME && e->u.name.sym && e->u.name.sym->reads_time)
        return false;                   /* known only when the shader runs */
    return scene_global_value(g->scene, e, out);
}

static bool fold_rec(Fx *fx, const Expr *e, Val *out);

static bool fold_natural(Fx *fx, const Expr *e, Val *out)
{
    memset(out, 0, sizeof *out);
    out->type = natural_type(e);
    Val a, b;
    if (type_mat_dim(out->type))        /* matrices: the evaluator's rules (fold) */
        return false;
    switch (e->kind) {
    case E_NUMBER:
        out->v[0] = (float)e->u.num.value;
        return true;
    case E_BOOL:
        out->v[0] = e->u.boolean ? 1.0f : 0.0f;
        return true;
    case E_NAME: {
        const Binding *bd = fx_binding(fx, e->u.name.sym);
        if (bd && !bd->unknown) {
            if (bd->shape)
                return false;
            *out = bd->val;
            return true;
        }
        if (e->u.name.sym && e->u.name.sym->kind == SYM_GLOBAL) {
            Value v;
            return global_value(fx->g, e, &v) && value_to_val(fx->g, &v, out);
        }
        note_unknown(fx, bd);
        return false;
    }
    case E_UNARY:
        if (!fold_rec(fx, e->u.unary.a, &a))
            return false;
        for (int i = 0; i < 4; i++)
            out->v[i] = tape_fold(e->u.unary.op == OP_NOT ? TOP_NOT : TOP_NEG, a.v[i], 0, 0);
        return true;
    case E_BINARY: {
        int bop = e->u.binary.op;
        if (type_mat_dim(natural_type(e->u.binary.a)) || type_mat_dim(natural_type(e->u.binary.b)))
            return false;               /* m * v is no componentwise product */
        if (!fold_rec(fx, e->u.binary.a, &a))
            return false;
        if ((bop == OP_AND && a.v[0] == 0.0f) || (bop == OP_OR && a.v[0] != 0.0f)) {
            *out = a;                   /* the evaluator's short circuit */
            return true;
        }
        if (!fold_rec(fx, e->u.binary.b, &b))
            return false;
        int wa = type_width(a.type), wb = type_width(b.type);
        bool isint = a.type == T_INT && b.type == T_INT;
        for (int i = 0; i < 4; i++) {
            float x = a.v[wa == 1 ? 0 : i], y = b.v[wb == 1 ? 0 : i];
            TapeOp top = scene_binary_op(e->u.binary.op);   /* the tape's arithmetic */
            if (top == TOP_COUNT)
                return false;
            if (top == TOP_DIV && isint && y == 0.0f)
                return false;
            float r = tape_fold(top, x, y, 0);
            out->v[i] = top == TOP_DIV && isint ? truncf(r) : r;
        }
        return true;
    }
    case E_TERNARY:
        if (!fold_rec(fx, e->u.ternary.cond, &a))
            return false;
        return fold_rec(fx, a.v[0] != 0.0f ? e->u.ternary.a : e->u.ternary.b, out);
    case E_VECTOR: {
        int k = 0;
        for (int i = 0; i < e->u.vec.n; i++) {
            if (!fold_rec(fx, e->u.vec.items[i], &a))
                return false;
            for (int j = 0; j < type_width(a.type) && k < 4; j++)
                out->v[k++] = a.v[j];
        }
        return true;
    }
    case E_MEMBER: {
        if (!fold_rec(fx, e->u.member.obj, &a))
            return false;
        const char *n = e->u.member.name;
        for (int i = 0; n[i] && i < 4; i++) {
            const char *pos = strchr("xyzw", n[i]);
            const char *col = strchr("rgba", n[i]);
            int k = pos ? (int)(pos - "xyzw") : col ? (int)(col - "rgba") : 0;
            out->v[i] = a.v[type_width(a.type) == 1 ? 0 : k];
        }
        return true;
    }
    case E_CALL: {
        const Symbol *fn = e->u.call.fn;
        if (!fn || fn->kind != SYM_BUILTIN || e->u.call.nargs < 1 || e->u.call.nargs > 2)
            return false;
        if (!fold_rec(fx, e->u.call.args[0], &a))
            return false;
        if (e->u.call.nargs == 2 && !fold_rec(fx, e->u.call.args[1], &b))
            return false;
        for (int i = 0; i < 4; i++) {
            float x = a.v[type_width(a.type) == 1 ? 0 : i];
            float y = e->u.call.nargs == 2 ? b.v[type_width(b.type) == 1 ? 0 : i] : 0.0f;
            bool two = e->u.call.nargs == 2;
            switch (fn->builtin) {
            case B_INT: out->v[i] = truncf(x); break;
            case B_FLOAT: out->v[i] = x; break;
            case B_ABS: out->v[i] = tape_fold(TOP_ABS, x, 0, 0); break;
            case B_FLOOR: out->v[i] = tape_fold(TOP_FLOOR, x, 0, 0); break;
            case B_CEIL: out->v[i] = tape_fold(TOP_CEIL, x, 0, 0); break;
            case B_ROUND: out->v[i] = tape_fold(TOP_ROUND, x, 0, 0); break;
            case B_MIN: if (!two) return false; out->v[i] = tape_fold(TOP_MIN, x, y, 0); break;
            case B_MAX: if (!two) return false; out->v[i] = tape_fold(TOP_MAX, x, y, 0); break;
            default: return false;
            }
        }
        return true;
    }
    default:
        return false;
    }
}

/* The compile-time value of e after its conversion, by the quick rules. */
static bool fold_rec(Fx *fx, const Expr *e, Val *out)
{
    if (!fold_natural(fx, e, out))
        return false;
    if (type_width(out->type) == 1 && type_width(e->type) > 1)
        for (int i = 1; i < TYPE_MAX_WIDTH; i++)
            out->v[i] = out->v[0];
    if (e->type == T_INT)
        for (int i = 0; i < 4; i++)
            out->v[i] = truncf(out->v[i]);
    out->type = e->type;
    return true;
}

/* scene_eval_local asks the body's names here: their compile-time values. */
static bool resolve_name(void *ctx, const Symbol *sym, Value *out)
{
    Fx *fx = ctx;
    const Binding *bd = fx_binding(fx, sym);
    if (bd && bd->value) {              /* over time: the evaluator takes the nodes */
        *out = *bd->value;
        return true;
    }
    if (!bd || bd->unknown) {
        note_unknown(fx, bd);
        return false;
    }
    memset(out, 0, sizeof *out);
    if (bd->shape) {
        out->type = T_SHAPE;
        out->shape = (Shape *)bd->shape;
        return true;
    }
    int w = type_width(bd->val.type);
    if (w == 0)
        return false;
    out->type = bd->val.type;
    for (int i = 0; i < TYPE_MAX_WIDTH; i++)
        out->c[i] = i < w ? tb_const(fx->g->work->tb, bd->val.v[i]) : -1;
    return true;
}

/* The compile-time value of e, by the evaluator (the CPU lowering's own
 * rules, on the fork): a shape, or a number that depends on no point. */
static bool eval_local(Fx *fx, const Expr *e, Value *out)
{
    return scene_eval_local(fx->g->work, e, fx->fn, resolve_name, fx, out);
}

/* The compile-time value of e after its conversion, when it has one: by
 * the quick rules, else by the evaluator (a user function's call, a
 * builtin the quick rules lack, a shape applied at a constant point).
 * On failure fx->why names the loop whose unrolling would give one. */
static bool fold(Fx *fx, const Expr *e, Val *out)
{
    fx->why = NULL;
    fx->why_hard = false;
    if (fold_rec(fx, e, out))
        return true;
    if (fx->why_hard || fx->why || e->type == T_SHAPE || type_width(e->type) == 0)
        return false;
    Value v;
    if (!eval_local(fx, e, &v) || !value_to_val(fx->g, &v, out))
        return false;
    out->type = e->type;
    return true;
}

/* A value the body needs at compile time (a loop bound, an index, a
 * shape, a specialised argument) has none: ask for the loop whose
 * unrolling gives one, else report it.  false: nothing was reported. */
static bool need_static(Fx *fx, SrcLoc loc, const char *what)
{
    if (!fx->why_hard && fx->why) {
        if (!fx->retry)
            fx->retry = fx->why;
        return false;
    }
    if (!fx->retry)
        fail(fx->g, loc, "%s depends on a value known only when the shader runs", what);
    return true;
}

/* ---- instances -------------------------------------------------------------- */

static bool binds_equal(const Binding *a, int na, const Binding *b, int nb)
{
    if (na != nb)
        return false;
    for (int i = 0; i < na; i++) {
        if (a[i].sym != b[i].sym || a[i].shape != b[i].shape)
            return false;
        if ((a[i].text || b[i].text) &&
            (!a[i].text || !b[i].text || strcmp(a[i].text, b[i].text) != 0))
            return false;
        if (!a[i].shape && (a[i].val.type != b[i].val.type ||
                            memcmp(a[i].val.v, b[i].val.v, sizeof a[i].val.v) != 0))
            return false;
    }
    return true;
}

static uint64_t instance_hash(InstKind kind, const void *key, bool mat, const Binding *binds,
                              int nbinds, bool generic, unsigned matparams)
{
    uint64_t h = 0xcbf29ce484222325ull;
    int head[4] = { (int)kind, mat, generic, (int)matparams };
    h = hash_bytes(h, head, sizeof head);
    h = hash_bytes(h, &key, sizeof key);
    for (int i = 0; i < nbinds; i++) {   /* what binds_equal compares */
        h = hash_bytes(h, &binds[i].sym, sizeof binds[i].sym);
        h = hash_bytes(h, &binds[i].shape, sizeof binds[i].shape);
        if (binds[i].text)
            h = hash_bytes(h, binds[i].text, strlen(binds[i].text));
        if (!binds[i].shape) {
            h = hash_bytes(h, &binds[i].val.type, sizeof binds[i].val.type);
            h = hash_bytes(h, binds[i].val.v, sizeof binds[i].val.v);
        }
    }
    return h;
}

static const void *instance_key(const Instance *in)
{
    return in->kind == INST_LIT ? (const void *)in->lit
         : in->kind == INST_FN ? (const void *)in->fn : (const void *)in->shape;
}

/* Puts the instances made since the last lookup into the buckets (their
 * keys are set by then: every maker fills them before it recurses). */
static void index_instances(Gen *g)
{
    if (2 * g->ninsts > g->nbuckets) {
        int cap = g->nbuckets ? 2 * g->nbuckets : 64;
        while (2 * g->ninsts > cap)
            cap *= 2;
        g->ibuckets = arena_alloc(g->tmp, (size_t)cap * sizeof *g->ibuckets);
        g->nbuckets = cap;
        g->nindexed = 0;
    }
    for (; g->nindexed < g->ninsts; g->nindexed++) {
        Instance *in = g->insts[g->nindexed];
        in->hash = instance_hash(in->kind, instance_key(in), in->mat, in->binds, in->nbinds,
                                 in->params != NULL, in->matparams);
        Instance **b = &g->ibuckets[in->hash & (uint64_t)(g->nbuckets - 1)];
        in->next = *b;
        *b = in;
    }
}

static Instance *find_instance(Gen *g, InstKind kind, const void *key, bool mat,
                               const Binding *binds, int nbinds, bool generic, unsigned matparams)
{
    index_instances(g);
    if (g->nbuckets == 0)
        return NULL;
    uint64_t h = instance_hash(kind, key, mat, binds, nbinds, generic, matparams);
    /* the bucket holds the newest first: take the oldest match, as a scan
     * of insts in order would */
    Instance *found = NULL;
    for (Instance *in = g->ibuckets[h & (uint64_t)(g->nbuckets - 1)]; in; in = in->next)
        if (in->hash == h && in->kind == kind && instance_key(in) == key && in->mat == mat &&
            in->matparams == matparams && (in->params != NULL) == generic &&
            binds_equal(in->binds, in->nbinds, binds, nbinds))
            found = in;
    return found;
}

static Instance *new_instance(Gen *g, InstKind kind)
{
    Instance *in = arena_alloc(g->tmp, sizeof *in);
    in->kind = kind;
    ARRAY_PUSH(g->tmp, g->insts, g->ninsts, g->capinsts, in);
    return in;
}

/* Sets fx->matvars (locals that hold an sdfc_Surface) to a fixed point and
 * returns whether some return of body carries a material. */
static bool stmt_returns_mat(Fx *fx, const Stmt *s, bool *changed)
{
    if (!s)
        return false;
    bool any = false;
    switch (s->kind) {
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n; i++)
            any |= stmt_returns_mat(fx, s->u.block.items[i], changed);
        return any;
    case S_LET:
    case S_VAR:
        if (s->u.let.sym && s->u.let.sym->type == T_SHAPE) {     /* what it applies */
            const Binding *bd = fx_binding(fx, s->u.let.sym);
            const Shape *sh = bd && bd->shape ? NULL : peek_shape(fx, s->u.let.init);
            if (sh)
                fx_know(fx, s->u.let.sym, NULL, sh);
            return false;
        }
        if (s->u.let.sym && type_width(s->u.let.sym->type) > 0 && !fx_binding(fx, s->u.let.sym)) {
            Val v;                      /* what a shape built below may be made from */
            if (fold(fx, s->u.let.init, &v))
                fx_know(fx, s->u.let.sym, &v, NULL);
        }
        if (s->u.let.sym && !is_matvar(fx, s->u.let.sym) && expr_carries(fx, s->u.let.init)) {
            ARRAY_PUSH(fx->g->tmp, fx->matvars, fx->nmatvars, fx->capmatvars, s->u.let.sym);
            *changed = true;
        }
        return false;
    case S_ASSIGN: {
        const Expr *t = s->u.assign.target;
        if (s->u.assign.op == '=' && t->kind == E_NAME && t->u.name.sym &&
            t->u.name.sym->type == T_FLOAT && !is_matvar(fx, t->u.name.sym) &&
            expr_carries(fx, s->u.assign.value)) {
            ARRAY_PUSH(fx->g->tmp, fx->matvars, fx->nmatvars, fx->capmatvars, t->u.name.sym);
            *changed = true;
        }
        return false;
    }
    case S_IF:
        any |= stmt_returns_mat(fx, s->u.if_.then, changed);
        any |= stmt_returns_mat(fx, s->u.if_.els, changed);
        return any;
    case S_FOR: {
        /* the shapes of the body as made in the first pass (a material
         * seldom depends on the counter's value) */
        Val lo, hi;
        if (s->u.for_.sym && fold(fx, s->u.for_.lo, &lo) && fold(fx, s->u.for_.hi, &hi) &&
            lo.v[0] < hi.v[0] && !fx_binding(fx, s->u.for_.sym))
            fx_know(fx, s->u.for_.sym, &lo, NULL);
        return stmt_returns_mat(fx, s->u.for_.body, changed);
    }
    case S_RETURN:
        return expr_carries(fx, s->u.ret);
    default:
        return false;
    }
}

static bool analyse_mat(Fx *fx, const Stmt *body)
{
    bool changed = true, carries = false;
    int nconsts = fx->nconsts;
    for (int round = 0; changed && round < 32; round++) {
        changed = false;
        carries = stmt_returns_mat(fx, body, &changed);
    }
    fx_truncate(fx, nconsts);           /* the values it assumed: not the writer's */
    return carries;
}

static bool is_unrolled(const Gen *g, const Stmt *s);

static Binding *capture_binds(Gen *g, const Shape *sh, int *n)
{
    Binding *b = arena_alloc(g->tmp, sizeof *b * (size_t)(sh->ncaptures + 1));
    int k = 0;
    for (int i = 0; i < sh->ncaptures; i++) {
        const Capture *c = &sh->captures[i];
        b[k].sym = c->sym;
        if (c->value->type == T_SHAPE) {
            b[k].shape = c->value->shape;
        } else if (value_moves(g, c->value)) {
            b[k].val.type = c->value->type;
            b[k].unknown = true;        /* no loop would make it known */
            b[k].cause = NULL;
            b[k].text = value_text(g, c->value);
            b[k].value = c->value;
        } else if (!value_to_val(g, c->value, &b[k].val)) {
            fail(g, sh->loc, "the value of '%s' captured by this shape is not known at compile time",
                 c->sym->name);
            continue;
        }
        k++;
    }
    *n = k;
    return b;
}

/* Whether a node's literal can be the generic function of its primitive:
 * it captures only non-shape parameters of the function that made it, and
 * none of them bounds a loop. */
static bool lit_is_generic(Gen *g, const Shape *sh)
{
    const FnDecl *fn = sh->fn;
    if (!fn)
        return false;
    for (int i = 0; i < sh->ncaptures; i++) {
        const Capture *c = &sh->captures[i];
        if (c->value->type == T_SHAPE || type_width(c->value->type) == 0)
            return false;
        int param = -1;
        for (int j = 0; j < fn->nparams; j++)
            if (fn->params[j].sym == c->sym)
                param = j;
        if (param < 0 || sema_literal_param_static(sh->lit, param))
            return false;
        float tmp[TYPE_MAX_WIDTH];
        if (!value_const(g->work, c->value, tmp) && !value_moves(g, c->value))
            return false;
    }
    return true;
}

/* The instance that computes node sh (a SHAPE_FIELD); *args receives the
 * extra arguments of a generic call (the captured values, as literals). */
static Instance *lit_instance(Gen *g, const Shape *sh, bool mat, const char ***args, int *nargs)
{
    bool generic = lit_is_generic(g, sh);
    Binding *binds = NULL;
    int nbinds = 0;
    if (!generic)
        binds = capture_binds(g, sh, &nbinds);
    if (args) {
        *nargs = 0;
        *args = NULL;
    }
    Instance *in = find_instance(g, INST_LIT, sh->lit, mat, binds, nbinds, generic, 0);
    if (!in) {
        in = new_instance(g, INST_LIT);
        in->lit = sh->lit;
        in->fn = sh->fn;
        in->shape = sh;
        in->binds = binds;
        in->nbinds = nbinds;
        in->mat = mat;
        if (generic) {
            in->params = arena_alloc(g->tmp, sizeof *in->params * (size_t)(sh->fn->nparams + 1));
            for (int j = 0; j < sh->fn->nparams; j++)
                for (int i = 0; i < sh->ncaptures; i++)
                    if (sh->captures[i].sym == sh->fn->params[j].sym)
                        in->params[in->nparams++] = sh->captures[i].sym;
        }
        if (mat) {
            Fx fx;
            fx_init(&fx, g, binds, nbinds, true);
            in->carries = analyse_mat(&fx, sh->lit->u.sdf.body);
        }
        const char *base = generic ? sh->fn->name
                                   : arena_printf(g->tmp, "%s_%d", sh->name ? sh->name : "sdf", sh->id);
        in->name = unique_name(g, mat ? arena_printf(g->tmp, "%s_m", base) : base);
    }
    if (args && generic) {
        const char **a = arena_alloc(g->tmp, sizeof *a * (size_t)(in->nparams + 1));
        for (int j = 0; j < in->nparams; j++) {
            const Value *v = shape_capture(sh, in->params[j]);
            Val val;
            if (v && value_moves(g, v)) {
                a[j] = value_text(g, v);
                continue;
            }
            if (!v || !value_to_val(g, v, &val)) {
                fail(g, sh->loc, "no compile-time value for '%s'", in->params[j]->name);
                a[j] = "0.0";
                continue;
            }
            a[j] = val_lit(g, &val).s;
        }
        *args = a;
        *nargs = in->nparams;
    }
    return in;
}

static bool shape_carries(Gen *g, const Shape *sh)
{
    while (sh->kind == SHAPE_ALIAS)
        sh = sh->kids[0];
    if (sh->kind == SHAPE_MATERIAL)
        return true;
    signed char spare = -1;             /* a node made after the generator started (REPL) */
    signed char *memo = sh->id >= 0 && sh->id < g->nmemo ? &g->carry_memo[sh->id] : &spare;
    if (*memo == 0 || *memo == 1)
        return *memo;
    if (*memo == 2)
        return false;
    *memo = 2;
    Instance *in = lit_instance(g, sh, true, NULL, NULL);
    *memo = in->carries ? 1 : 0;
    return in->carries;
}

static Instance *matnode_instance(Gen *g, const Shape *sh)
{
    Instance *in = find_instance(g, INST_MATNODE, sh, true, NULL, 0, false, 0);
    if (!in) {
        in = new_instance(g, INST_MATNODE);
        in->shape = sh;
        in->mat = true;
        in->carries = true;
        in->name = unique_name(g, arena_printf(g->tmp, "%s_%d", sh->name ? sh->name : "color", sh->id));
    }
    return in;
}

/* ---- shapes named inside bodies ---------------------------------------------- */

/* The shape a shape expression of a body stands for, without reporting
 * anything: a name bound to one, else the evaluator's value of e (a shape
 * built or combined inside the body is a compile-time value, made on the
 * fork).  NULL when it depends on something not known yet (fx->why). */
static const Shape *peek_shape(Fx *fx, const Expr *e)
{
    fx->why = NULL;
    fx->why_hard = false;
    if (e->kind == E_NAME) {
        const Binding *bd = fx_binding(fx, e->u.name.sym);
        if (bd && bd->shape)
            return bd->shape;
        if (bd && bd->unknown) {
            note_unknown(fx, bd);
            return NULL;
        }
        if (e->u.name.sym && e->u.name.sym->kind == SYM_GLOBAL) {
            Value v;
            if (global_value(fx->g, e, &v) && v.type == T_SHAPE && v.shape)
                return v.shape;
        }
    }
    Value v;
    if (eval_local(fx, e, &v) && v.type == T_SHAPE && v.shape)
        return v.shape;
    return NULL;
}

/* ... the same, asking for an unrolling or reporting when there is none. */
static const Shape *resolve_shape(Fx *fx, const Expr *e)
{
    const Shape *sh = peek_shape(fx, e);
    if (!sh)
        need_static(fx, e->loc, "this shape");
    return sh;
}

static const char *call_text(Gen *g, const char *name, const char *first, const char **rest, int nrest)
{
    const char *s = arena_printf(g->tmp, "%s(%s", name, first);
    for (int i = 0; i < nrest; i++)
        s = arena_printf(g->tmp, "%s, %s", s, rest[i]);
    return arena_printf(g->tmp, "%s)", s);
}

/* The call of shape sh at the point text arg. */
static Out emit_shape_call(Fx *fx, const Shape *sh, const char *arg, bool mat)
{
    Gen *g = fx->g;
    while (sh->kind == SHAPE_ALIAS || (!mat && sh->kind == SHAPE_MATERIAL))
        sh = sh->kids[0];
    if (mat && sh->kind == SHAPE_MATERIAL) {
        Instance *in = matnode_instance(g, sh);
        write_instance(g, in);
        return out_mk(P_POST, true, call_text(g, in->name, arg, NULL, 0));
    }
    const char **args;
    int nargs;
    Instance *in = lit_instance(g, sh, mat, &args, &nargs);
    write_instance(g, in);
    return out_mk(P_POST, mat && in->carries, call_text(g, in->name, arg, args, nargs));
}

/* ---- materials along expressions --------------------------------------------- */

static Instance *fn_instance(Fx *fx, const Expr *call, bool mat, const char ***args, int *nargs);

/* Whether e, in a material variant, gives an sdfc_Surface. */
static bool expr_carries(Fx *fx, const Expr *e)
{
    if (!fx->mat || !e || e->type != T_FLOAT || natural_type(e) != T_FLOAT)
        return false;
    switch (e->kind) {
    case E_NAME:
        return is_matvar(fx, e->u.name.sym);
    case E_UNARY:
        return material_rule_unary(e->u.unary.op) == MATERIAL_KEEPS &&
               expr_carries(fx, e->u.unary.a);
    case E_BINARY:
        return material_rule_binary(e->u.binary.op) == MATERIAL_ONE_SIDE &&
               expr_carries(fx, e->u.binary.a) != expr_carries(fx, e->u.binary.b);
    case E_TERNARY:
        return expr_carries(fx, e->u.ternary.a) || expr_carries(fx, e->u.ternary.b);
    case E_CALL: {
        const Symbol *fn = e->u.call.fn;
        if (!fn) {
            const Stmt *why = fx->why;
            bool hard = fx->why_hard;
            const Shape *sh = peek_shape(fx, e->u.call.callee);
            fx->why = why;
            fx->why_hard = hard;
            return sh && shape_carries(fx->g, sh);
        }
        if (fn->kind == SYM_BUILTIN) {
            MaterialRule rule = material_rule_builtin(fn->builtin);
            if (rule == MATERIAL_KEEPS)
                return e->u.call.nargs == 1 && expr_carries(fx, e->u.call.args[0]);
            return (rule == MATERIAL_PICKS || rule == MATERIAL_BLENDS) && e->u.call.nargs >= 2 &&
                   (expr_carries(fx, e->u.call.args[0]) || expr_carries(fx, e->u.call.args[1]));
        }
        if (fn->kind == SYM_FN && fn->type != T_SHAPE) {
            bool failed = fx->g->failed;
            Instance *in = fn_instance(fx, e, true, NULL, NULL);
            fx->g->failed = failed;     /* reported again when it is written */
            return in && in->carries;
        }
        return false;
    }
    default:
        return false;
    }
}

static const char *lift(Fx *fx, Out o)
{
    if (o.mat)
        return o.s;
    need_helper(fx->g, H_PLAIN);
    return arena_printf(fx->g->tmp, "sdfc_plain(%s)", o.s);
}

/* ---- expressions ---------------------------------------------------------------- */

static Out convert(Fx *fx, Out o, Type from, Type to)
{
    if (from == to || to == T_ERROR || from == T_ERROR || o.mat)
        return o;
    return out_mk(P_POST, false, arena_printf(fx->g->tmp, "%s(%s)", glsl_type(to), o.s));
}

static Out emit_number(Fx *fx, const Expr *e)
{
    Val v;
    memset(&v, 0, sizeof v);
    v.type = e->type;
    for (int i = 0; i < 4; i++)
        v.v[i] = (float)e->u.num.value;
    if (e->type == T_INT && !e->u.num.is_int)
        v.v[0] = truncf(v.v[0]);
    return val_lit(fx->g, &v);
}

static Out emit_name(Fx *fx, const Expr *e, bool mat)
{
    Gen *g = fx->g;
    const Symbol *sym = e->u.name.sym;
    const Binding *bd = fx_bound(fx, sym);
    if (bd) {
        if (bd->shape) {
            fail(g, e->loc, "a shape can only be applied to a point here");
            return out_mk(P_POST, false, "0.0");
        }
        if (fx->declared && fx->declared[bd - fx->binds])
            return out_mk(P_POST, false, local_name(g, sym->name));
        if (bd->text)
            return out_mk(P_POST, false, arena_printf(g->tmp, "(%s)", bd->text));
        return val_lit(g, &bd->val);
    }
    if (!sym) {
        fail(g, e->loc, "unresolved name '%s'", e->u.name.id);
        return out_mk(P_POST, false, "0.0");
    }
    if (sym->kind == SYM_BUILTIN && sym->builtin == B_TIME) {
        g->uses_time = true;            /* the page's uniform (docs/glsl.md) */
        return out_mk(P_POST, false, "sdfc_time");
    }
    if (sym->kind == SYM_GLOBAL && sym->reads_time && sym->item) {
        /* no const can hold it, and ES 1.00 initialises globals with
         * constants only: its initializer is written where it is read */
        Out o = emit_expr(fx, sym->item->u.let.init, false);
        return out_mk(P_POST, false, arena_printf(g->tmp, "(%s)", o.s));
    }
    if (sym->kind == SYM_GLOBAL) {
        Value v;
        Val val;
        for (int i = 0; i < g->nglobals; i++)
            if (g->globals[i].sym == sym)
                return out_mk(P_POST, false, g->globals[i].name);
        if (!global_value(g, e, &v) || !value_to_val(g, &v, &val)) {
            fail(g, e->loc, "the global '%s' has no compile-time value GLSL can use", sym->name);
            return out_mk(P_POST, false, "0.0");
        }
        GlobalConst gc = {sym, unique_name(g, sym->name)};
        ARRAY_PUSH(g->tmp, g->globals, g->nglobals, g->capglobals, gc);
        strbuf_printf(&g->consts, "const %s %s = %s;\n", glsl_type(val.type), gc.name, val_lit(g, &val).s);
        return out_mk(P_POST, false, gc.name);
    }
    if (sym->kind == SYM_FN || sym->kind == SYM_BUILTIN) {
        fail(g, e->loc, "a function is not a value in GLSL");
        return out_mk(P_POST, false, "0.0");
    }
    const char *name = local_name(g, sym->name);
    if (is_matvar(fx, sym))
        return mat ? out_mk(P_POST, true, name)
                   : out_mk(P_POST, false, arena_printf(g->tmp, "%s.d", name));
    return out_mk(P_POST, false, name);
}

static const char *binop_text(int op, int *prec)
{
    switch (op) {
    case OP_ADD: *prec = P_ADD; return "+";
    case OP_SUB: *prec = P_ADD; return "-";
    case OP_MUL: *prec = P_MUL; return "*";
    case OP_DIV: *prec = P_MUL; return "/";
    case OP_LT: *prec = P_REL; return "<";
    case OP_GT: *prec = P_REL; return ">";
    case OP_LE: *prec = P_REL; return "<=";
    case OP_GE: *prec = P_REL; return ">=";
    case OP_EQ: *prec = P_EQ; return "==";
    case OP_NE: *prec = P_EQ; return "!=";
    case OP_AND: *prec = P_AND; return "&&";
    case OP_OR: *prec = P_OR; return "||";
    default: *prec = 0; return NULL;
    }
}

static Out emit_binary(Fx *fx, const Expr *e, bool mat)
{
    Gen *g = fx->g;
    int op = e->u.binary.op, prec;
    const char *text = binop_text(op, &prec);
    if (!text || e->type == T_SHAPE) {
        fail(g, e->loc, "a shape is not a GLSL value: apply it to a point");
        return out_mk(P_POST, false, "0.0");
    }
    if (mat) {
        bool ma = expr_carries(fx, e->u.binary.a);
        Out a = emit_expr(fx, e->u.binary.a, ma);
        Out b = emit_expr(fx, e->u.binary.b, !ma);
        int h;
        const char *s;
        switch (op) {
        case OP_ADD: h = H_ADD; s = ma ? arena_printf(g->tmp, "sdfc_surf_add(%s, %s)", a.s, b.s)
                                       : arena_printf(g->tmp, "sdfc_surf_add(%s, %s)", b.s, a.s); break;
        case OP_MUL: h = H_MUL; s = ma ? arena_printf(g->tmp, "sdfc_surf_mul(%s, %s)", a.s, b.s)
                                       : arena_printf(g->tmp, "sdfc_surf_mul(%s, %s)", b.s, a.s); break;
        case OP_SUB: h = ma ? H_SUB : H_RSUB;
            s = arena_printf(g->tmp, "%s(%s, %s)", helper_names[h], a.s, b.s); break;
        default: h = ma ? H_DIV : H_RDIV;
            s = arena_printf(g->tmp, "%s(%s, %s)", helper_names[h], a.s, b.s); break;
        }
        need_helper(g, h);
        return out_mk(P_POST, true, s);
    }
    Out a = emit_expr(fx, e->u.binary.a, false);
    Out b = emit_expr(fx, e->u.binary.b, false);
    /* left-associative: the right operand needs a tighter binding; the
     * comparisons do not chain in GLSL */
    int left_need = (prec == P_REL || prec == P_EQ) ? prec + 1 : prec;
    return out_mk(prec, false, arena_printf(g->tmp, "%s %s %s", paren(g, a, left_need), text,
                                               paren(g, b, prec + 1)));
}

static const char *builtin_glsl(Builtin b)
{
    switch (b) {
    case B_SIN: return "sin";
    case B_COS: return "cos";
    case B_TAN: return "tan";
    case B_ASIN: return "asin";
    case B_ACOS: return "acos";
    case B_ATAN: return "atan";
    case B_POW: return "pow";
    case B_EXP: return "exp";
    case B_LOG: return "log";
    case B_EXP2: return "exp2";
    case B_LOG2: return "log2";
    case B_SQRT: return "sqrt";
    case B_INVERSESQRT: return "inversesqrt";
    case B_ABS: return "abs";
    case B_SIGN: return "sign";
    case B_FLOOR: return "floor";
    case B_CEIL: return "ceil";
    case B_FRACT: return "fract";
    case B_ROUND: return "floor";    /* floor(x + 0.5): ES 1.00 has no round */
    case B_MOD: return "mod";
    case B_MIN: return "min";
    case B_MAX: return "max";
    case B_CLAMP: return "clamp";
    case B_MIX: return "mix";
    case B_STEP: return "step";
    case B_SMOOTHSTEP: return "smoothstep";
    case B_LENGTH: return "length";
    case B_DISTANCE: return "distance";
    case B_DOT: return "dot";
    case B_CROSS: return "cross";
    case B_NORMALIZE: return "normalize";
    case B_REFLECT: return "reflect";
    case B_RADIANS: return "radians";
    case B_DEGREES: return "degrees";
    case B_FLOAT: return "float";
    case B_INT: return "int";
    case B_BOOL: return "bool";
    case B_VEC2: return "vec2";
    case B_VEC3: return "vec3";
    case B_VEC4: return "vec4";
    case B_MAT2: return "mat2";
    case B_MAT3: return "mat3";
    case B_TRANSPOSE: return "transpose";    /* sdfc_transposeN: ES 1.00 has none */
    default: return NULL;
    }
}

static Out emit_builtin(Fx *fx, const Expr *e, bool mat)
{
    Gen *g = fx->g;
    Builtin b = e->u.call.fn->builtin;
    int n = e->u.call.nargs;
    Expr *const *args = e->u.call.args;
    if (b == B_LIP) {
        const Shape *sh = n == 1 ? resolve_shape(fx, args[0]) : NULL;
        Val v = {T_FLOAT, {sh ? sh->lipschitz : 1.0f, 0, 0, 0}};
        return val_lit(g, &v);
    }
    const char *name = builtin_glsl(b);
    if (!name) {                        /* bounds_lo(s), ...: a compile-time value */
        Val v;
        if (e->type != T_SHAPE && fold(fx, e, &v))
            return val_lit(g, &v);
        need_static(fx, e->loc, arena_printf(g->tmp, "'%s' here", builtin_name(b)));
        return out_mk(P_POST, false, "0.0");
    }
    if (mat && (b == B_ABS || b == B_FLOAT)) {     /* keep the material */
        Out a = emit_expr(fx, args[0], true);
        if (b == B_FLOAT)
            return a;
        need_helper(g, H_ABS);
        return out_mk(P_POST, true, arena_printf(g->tmp, "sdfc_surf_abs(%s)", a.s));
    }
    if (mat) {                          /* min, max or mix with a material side */
        Out a = emit_expr(fx, args[0], true), c = emit_expr(fx, args[1], true);
        int h = b == B_MIN ? H_MIN : b == B_MAX ? H_MAX : H_MIX;
        need_helper(g, h);
        if (b == B_MIX) {
            Out t = emit_expr(fx, args[2], false);
            return out_mk(P_POST, true, arena_printf(g->tmp, "sdfc_surf_mix(%s, %s, %s)",
                                                        lift(fx, a), lift(fx, c), t.s));
        }
        return out_mk(P_POST, true, arena_printf(g->tmp, "%s(%s, %s)", helper_names[h],
                                                    lift(fx, a), lift(fx, c)));
    }
    /* ES 1.00 has abs/sign/min/max/clamp on floats only */
    bool int_math = natural_type(e) == T_INT &&
                    (b == B_ABS || b == B_SIGN || b == B_MIN || b == B_MAX || b == B_CLAMP);
    const char *s = NULL;
    for (int i = 0; i < n; i++) {
        Out a = emit_expr(fx, args[i], false);
        const char *t = int_math && args[i]->type == T_INT ? arena_printf(g->tmp, "float(%s)", a.s) : a.s;
        if (b == B_ROUND)
            t = arena_printf(g->tmp, "%s + 0.5", t);
        s = s ? arena_printf(g->tmp, "%s, %s", s, t) : t;
    }
    if (b == B_NORMALIZE && n == 1) {
        int w = type_width(args[0]->type);
        if (w >= 1 && w <= 4)
            g->normalize[w] = true;
        name = "sdfc_safe_normalize";
    }
    if (b == B_TRANSPOSE && n == 1) {
        int dim = type_mat_dim(args[0]->type);
        g->transpose[dim == 3] = true;
        name = dim == 3 ? "sdfc_transpose3" : "sdfc_transpose2";
    }
    s = arena_printf(g->tmp, "%s(%s)", b == B_ROUND ? "floor" : name, s ? s : "");
    if (int_math)
        s = arena_printf(g->tmp, "int(%s)", s);
    return out_mk(P_POST, false, s);
}

/* The parameters of a material variant that hold an sdfc_Surface. */
static void add_matparams(Fx *fx, const Instance *in)
{
    for (int i = 0; in->kind == INST_FN && i < in->fn->nparams && i < 32; i++)
        if (in->matparams & (1u << i))
            ARRAY_PUSH(fx->g->tmp, fx->matvars, fx->nmatvars, fx->capmatvars, in->fn->params[i].sym);
}

/* The instance of the user function a call names: shape parameters and
 * parameters that bound loops take the call's compile-time values. */
static Instance *fn_instance(Fx *fx, const Expr *call, bool mat, const char ***args, int *nargs)
{
    Gen *g = fx->g;
    const Symbol *sym = call->u.call.fn;
    const FnDecl *fn = sym->fn;
    int n = call->u.call.nargs < fn->nparams ? call->u.call.nargs : fn->nparams;
    /* need[i]: parameter i bounds a loop, so it takes the call's constant
     * (GLSL ES 1.00 needs constant loop bounds; sema knows which) */
    bool *need = arena_alloc(g->tmp, sizeof(bool) * (size_t)(n + 1));
    for (int i = 0; i < n; i++)
        need[i] = sema_param_static(fn, i);
    Binding *binds = arena_alloc(g->tmp, sizeof *binds * (size_t)(n + 1));
    int nbinds = 0;
    const char **a = arena_alloc(g->tmp, sizeof *a * (size_t)(n + 1));
    int na = 0;
    unsigned matparams = 0;             /* the evaluator inlines calls: materials flow in */
    for (int i = 0; i < n && i < 32; i++)
        if (mat && fn->params[i].type == T_FLOAT && !need[i] && expr_carries(fx, call->u.call.args[i]))
            matparams |= 1u << i;
    for (int i = 0; i < n; i++) {
        const Expr *arg = call->u.call.args[i];
        const Param *prm = &fn->params[i];
        if (prm->type == T_SHAPE) {
            const Shape *sh = resolve_shape(fx, arg);
            if (!sh)
                return NULL;
            binds[nbinds].sym = prm->sym;
            binds[nbinds++].shape = sh;
        } else if (need[i]) {
            Val v;
            Value mv;
            if (!fold(fx, arg, &v) && g->work->time_symbolic && eval_local(fx, arg, &mv) &&
                value_moves(g, &mv)) {
                /* a number over time that makes a shape there: the
                 * instance takes it as an expression, as a capture */
                Value *keep = arena_alloc(g->tmp, sizeof *keep);
                *keep = mv;
                memset(&binds[nbinds], 0, sizeof binds[nbinds]);
                binds[nbinds].sym = prm->sym;
                binds[nbinds].val.type = arg->type;
                binds[nbinds].unknown = true;
                binds[nbinds].text = value_text(g, keep);
                binds[nbinds++].value = keep;
                continue;
            }
            if (!fold(fx, arg, &v)) {
                need_static(fx, arg->loc, arena_printf(g->tmp, "'%s' of '%s' is made at compile "
                                                      "time (a loop bound, an index or a shape), "
                                                      "but this argument", prm->name, fn->name));
                return NULL;
            }
            binds[nbinds].sym = prm->sym;
            binds[nbinds].shape = NULL;
            binds[nbinds++].val = v;
        } else if (args) {
            a[na++] = emit_expr(fx, arg, i < 32 && (matparams & (1u << i))).s;
        }
    }
    if (args) {
        *args = a;
        *nargs = na;
    }
    Instance *in = find_instance(g, INST_FN, fn, mat, binds, nbinds, false, matparams);
    if (in)
        return in;
    in = new_instance(g, INST_FN);
    in->fn = fn;
    in->fnsym = sym;
    in->binds = binds;
    in->nbinds = nbinds;
    in->mat = mat;
    in->matparams = matparams;
    if (mat) {
        Fx sub;
        fx_init(&sub, g, binds, nbinds, true);
        add_matparams(&sub, in);
        in->carries = analyse_mat(&sub, fn->body);
    }
    /* the how-manieth instance of this function and variant */
    int count = ++*str_count(g, &g->fn_insts, arena_printf(g->tmp, "%p %d", (const void *)fn, mat));
    const char *base = count > 1 ? arena_printf(g->tmp, "%s_%d", fn->name, count) : fn->name;
    in->name = unique_name(g, mat ? arena_printf(g->tmp, "%s_m", base) : base);
    return in;
}

static Out emit_call(Fx *fx, const Expr *e, bool mat)
{
    Gen *g = fx->g;
    const Symbol *fn = e->u.call.fn;
    if (!fn) {
        const Shape *sh = resolve_shape(fx, e->u.call.callee);
        if (!sh || e->u.call.nargs != 1)
            return out_mk(P_POST, false, "0.0");
        Out p = emit_expr(fx, e->u.call.args[0], false);
        return emit_shape_call(fx, sh, p.s, mat);
    }
    if (fn->kind == SYM_BUILTIN)
        return emit_builtin(fx, e, mat);
    if (fn->kind != SYM_FN || !fn->fn || fn->type == T_SHAPE) {
        fail(g, e->loc, "a shape is not a GLSL value: apply it to a point");
        return out_mk(P_POST, false, "0.0");
    }
    const char **args;
    int nargs;
    Instance *in = fn_instance(fx, e, mat, &args, &nargs);
    if (!in)
        return out_mk(P_POST, false, "0.0");
    write_instance(g, in);
    const char *s = arena_printf(g->tmp, "%s(", in->name);
    for (int i = 0; i < nargs; i++)
        s = arena_printf(g->tmp, "%s%s%s", s, i ? ", " : "", args[i]);
    return out_mk(P_POST, mat && in->carries, arena_printf(g->tmp, "%s)", s));
}

static Out emit_member(Fx *fx, const Expr *e)
{
    Gen *g = fx->g;
    Out o = emit_expr(fx, e->u.member.obj, false);
    const char *name = e->u.member.name;
    if (type_width(e->u.member.obj->type) == 1) {      /* GLSL ES cannot swizzle a scalar */
        if (strlen(name) == 1)
            return o;
        return out_mk(P_POST, false, arena_printf(g->tmp, "vec%d(%s)", (int)strlen(name), o.s));
    }
    return out_mk(P_POST, false, arena_printf(g->tmp, "%s.%s", paren(g, o, P_POST), name));
}

static Out emit_raw(Fx *fx, const Expr *e, bool mat)
{
    Gen *g = fx->g;
    switch (e->kind) {
    case E_NUMBER:
        return emit_number(fx, e);
    case E_BOOL:
        return out_mk(P_POST, false, e->u.boolean ? "true" : "false");
    case E_NAME:
        return emit_name(fx, e, mat);
    case E_VECTOR: {
        const char *s = NULL;
        for (int i = 0; i < e->u.vec.n; i++) {
            Out it = emit_expr(fx, e->u.vec.items[i], false);
            s = s ? arena_printf(g->tmp, "%s, %s", s, it.s) : it.s;
        }
        return out_mk(P_POST, false, arena_printf(g->tmp, "%s(%s)", glsl_type(natural_type(e)), s ? s : ""));
    }
    case E_UNARY: {
        Out a = emit_expr(fx, e->u.unary.a, mat);
        if (e->u.unary.op == OP_NOT)
            return out_mk(P_UNARY, false, arena_printf(g->tmp, "!%s", paren(g, a, P_UNARY)));
        if (mat) {
            need_helper(g, H_NEG);
            return out_mk(P_POST, true, arena_printf(g->tmp, "sdfc_surf_neg(%s)", a.s));
        }
        const char *s = paren(g, a, P_UNARY);
        if (s[0] == '-')
            s = arena_printf(g->tmp, "(%s)", s);
        return out_mk(P_UNARY, false, arena_printf(g->tmp, "-%s", s));
    }
    case E_BINARY:
        return emit_binary(fx, e, mat);
    case E_TERNARY: {
        Out c = emit_expr(fx, e->u.ternary.cond, false);
        Out a = emit_expr(fx, e->u.ternary.a, mat);
        Out b = emit_expr(fx, e->u.ternary.b, mat);
        const char *sa = mat ? lift(fx, a) : paren(g, a, P_TERN + 1);
        const char *sb = mat ? lift(fx, b) : paren(g, b, P_TERN);
        return out_mk(P_TERN, mat, arena_printf(g->tmp, "%s ? %s : %s", paren(g, c, P_OR), sa, sb));
    }
    case E_CALL:
        return emit_call(fx, e, mat);
    case E_MEMBER:
        return emit_member(fx, e);
    case E_INDEX: {
        Out o = emit_expr(fx, e->u.index.obj, false);
        Val v;
        if (!fold(fx, e->u.index.index, &v)) {
            need_static(fx, e->u.index.index->loc, "this index");
            return o;
        }
        if (type_width(e->u.index.obj->type) == 1)
            return o;
        return out_mk(P_POST, false, arena_printf(g->tmp, "%s[%d]", paren(g, o, P_POST), (int)v.v[0]));
    }
    default:
        fail(g, e->loc, "this expression cannot be lowered to GLSL inside a field body");
        return out_mk(P_POST, false, "0.0");
    }
}

static Out emit_expr(Fx *fx, const Expr *e, bool want_mat)
{
    bool mat = want_mat && expr_carries(fx, e);
    Out o = emit_raw(fx, e, mat);
    if (e->kind == E_NUMBER)
        return o;
    return convert(fx, o, natural_type(e), e->type);
}

/* ---- statements ------------------------------------------------------------------ */

static void put_indent(Fx *fx)
{
    for (int i = 0; i < fx->indent; i++)
        strbuf_puts(&fx->body, "    ");
}

static void emit_block(Fx *fx, const Stmt *s)
{
    strbuf_puts(&fx->body, "{\n");
    fx->indent++;
    if (s->kind == S_BLOCK) {
        for (int i = 0; i < s->u.block.n && !fx->stop; i++)
            emit_stmt(fx, s->u.block.items[i]);
    } else {
        emit_stmt(fx, s);
    }
    fx->indent--;
    put_indent(fx);
    strbuf_puts(&fx->body, "}");
}

/* The variables s assigns (the targets of its assignments, nested ones
 * included): they are known only when the shader runs after a branch or a
 * loop decided then. */
static void forget_assigned(Fx *fx, const Stmt *s, const Stmt *cause, bool hard)
{
    if (!s)
        return;
    switch (s->kind) {
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n; i++)
            forget_assigned(fx, s->u.block.items[i], cause, hard);
        break;
    case S_ASSIGN: {
        const Expr *t = s->u.assign.target;
        const Expr *base = t->kind == E_MEMBER ? t->u.member.obj : t;
        if (base->kind == E_NAME && base->u.name.sym)
            fx_forget(fx, base->u.name.sym, cause, hard);
        break;
    }
    case S_IF:
        forget_assigned(fx, s->u.if_.then, cause, hard);
        forget_assigned(fx, s->u.if_.els, cause, hard);
        break;
    case S_FOR:
        forget_assigned(fx, s->u.for_.body, cause, hard);
        break;
    default:
        break;
    }
}

/* Whether s breaks or continues the loop it is in (not an inner one). */
static bool has_break(const Stmt *s, bool *cont)
{
    if (!s)
        return false;
    switch (s->kind) {
    case S_BLOCK: {
        bool any = false;
        for (int i = 0; i < s->u.block.n; i++)
            any |= has_break(s->u.block.items[i], cont);
        return any;
    }
    case S_IF: {
        bool a = has_break(s->u.if_.then, cont);
        return has_break(s->u.if_.els, cont) || a;
    }
    case S_BREAK: return true;
    case S_CONTINUE: *cont = true; return false;
    default: return false;
    }
}

/* Runs emit on a statement under control decided when the shader runs:
 * the variables it assigns are unknown from its start on. */
static void enter_runtime(Fx *fx, const Stmt *body, const Stmt *cause, bool hard,
                          const Stmt **saved_cause, bool *saved_hard)
{
    forget_assigned(fx, body, cause, hard);
    *saved_cause = fx->rt_cause;
    *saved_hard = fx->rt_hard;
    fx->runtime++;
    fx->rt_cause = cause;
    fx->rt_hard = hard;
}

static void leave_runtime(Fx *fx, const Stmt *saved_cause, bool saved_hard)
{
    fx->runtime--;
    fx->rt_cause = saved_cause;
    fx->rt_hard = saved_hard;
}

/* An if whose conditions are known now stands for the branch they take:
 * that branch (NULL: none), or the first if of the chain decided when the
 * shader runs, *why then the loop whose unrolling would decide it (hard:
 * none would). */
static const Stmt *if_taken(Fx *fx, const Stmt *s, const Stmt **why, bool *hard)
{
    Val c;
    while (s && s->kind == S_IF && fold(fx, s->u.if_.cond, &c))
        s = c.v[0] != 0.0f ? s->u.if_.then : s->u.if_.els;
    *why = fx->why;                     /* of the fold that failed, if one did */
    *hard = fx->why_hard || !fx->why;
    return s;
}

/* An if decided when the shader runs (if_taken gave it, and why). */
static void emit_if(Fx *fx, const Stmt *s, const Stmt *why, bool hard)
{
    const Stmt *sc;
    bool sh;
    enter_runtime(fx, s->u.if_.then, why, hard, &sc, &sh);
    forget_assigned(fx, s->u.if_.els, why, hard);
    Out o = emit_expr(fx, s->u.if_.cond, false);
    strbuf_printf(&fx->body, "if (%s) ", o.s);
    emit_block(fx, s->u.if_.then);
    const Stmt *ewhy = NULL;
    bool ehard = false;
    const Stmt *els = s->u.if_.els ? if_taken(fx, s->u.if_.els, &ewhy, &ehard) : NULL;
    if (els) {
        strbuf_puts(&fx->body, " else ");
        if (els->kind == S_IF)
            emit_if(fx, els, ewhy, ehard);
        else
            emit_block(fx, els);
    }
    leave_runtime(fx, sc, sh);
}

static bool is_unrolled(const Gen *g, const Stmt *s)
{
    for (int i = 0; i < g->nunrolled; i++)
        if (g->unrolled[i] == s)
            return true;
    return false;
}


/* A loop whose counter a shape (or an inner loop's bound, or an index)
 * needs at compile time: one copy of the body per value, the counter a
 * const in each (docs/glsl.md, "Shapes inside field bodies").  A break or
 * continue decided at compile time ends the copies or the copy; one
 * decided when the shader runs runs in a one-pass loop around each copy, a
 * break setting a flag that the later copies test, and from there on what
 * the loop assigns is known only when the shader runs (as on the CPU, where
 * it is assigned under a mask). */
static void emit_unrolled(Fx *fx, const Stmt *s, int lo, int hi)
{
    Gen *g = fx->g;
    bool cont = false;
    bool brk = has_break(s->u.for_.body, &cont);
    const char *flag = brk ? unique_name(g, "brk") : NULL;
    const char *once = brk || cont ? unique_name(g, "once") : NULL;
    const char *i = local_name(g, s->u.for_.var);
    const char *saved_brk = fx->brk;
    bool saved_in = fx->in_unrolled;
    const Stmt *saved_loop = fx->unroll_loop;
    int saved_rt = fx->unroll_rt, saved_broken = fx->rt_broken;
    strbuf_printf(&fx->body, "{ // for %s in %d..%d, unrolled: what it makes is made at "
                             "compile time\n", i, lo, hi);
    fx->indent++;
    if (flag) {
        put_indent(fx);
        strbuf_printf(&fx->body, "bool %s = false;\n", flag);
    }
    fx->rt_broken = 0;
    fx->unroll_loop = s;
    fx->unroll_rt = fx->runtime;
    bool broken = false;
    for (int k = lo; k < hi && !broken && !g->failed && !fx->retry; k++) {
        if (--g->unroll_left < 0) {     /* never before the CPU's own unrolling */
            fail(g, s->loc, "loops unroll to more than %.0f iterations (the limit; "
                            "--limit-iterations N raises it)", limits()->iterations);
            break;
        }
        Val v;
        memset(&v, 0, sizeof v);
        v.type = T_INT;
        for (int j = 0; j < 4; j++)
            v.v[j] = (float)k;
        fx_know(fx, s->u.for_.sym, &v, NULL);
        put_indent(fx);
        if (flag && k > lo)
            strbuf_printf(&fx->body, "if (!%s) ", flag);
        if (once)
            strbuf_printf(&fx->body, "for (int %s = 0; %s < 1; %s++) ", once, once, once);
        strbuf_printf(&fx->body, "{\n");
        fx->indent++;
        put_indent(fx);
        strbuf_printf(&fx->body, "const int %s = %d;\n", i, k);
        fx->brk = flag;
        fx->in_unrolled = true;
        fx->unroll_rt = fx->runtime;
        fx->stop = 0;
        const Stmt *body = s->u.for_.body;
        if (body->kind == S_BLOCK)
            for (int j = 0; j < body->u.block.n && !fx->stop; j++)
                emit_stmt(fx, body->u.block.items[j]);
        else
            emit_stmt(fx, body);
        broken = fx->stop == 2;
        fx->stop = 0;
        fx->indent--;
        put_indent(fx);
        strbuf_puts(&fx->body, "}\n");
    }
    fx->runtime -= fx->rt_broken;
    fx->rt_broken = saved_broken;
    fx->brk = saved_brk;
    fx->in_unrolled = saved_in;
    fx->unroll_loop = saved_loop;
    fx->unroll_rt = saved_rt;
    fx->indent--;
    put_indent(fx);
    strbuf_puts(&fx->body, "}");
}

/* A break or continue of an unrolled copy (see emit_unrolled): true when
 * it is decided at compile time (nothing to write). */
static bool unrolled_jump(Fx *fx, bool is_break)
{
    if (fx->runtime == fx->unroll_rt) {
        fx->stop = is_break ? 2 : 1;
        return true;
    }
    if (!fx->rt_broken) {               /* what the copies assign from here on may not be */
        fx->runtime++;
        fx->rt_broken = 1;
    }
    return false;
}

static void emit_for(Fx *fx, const Stmt *s)
{
    Gen *g = fx->g;
    Val lo, hi;
    if (!fold(fx, s->u.for_.lo, &lo) || !fold(fx, s->u.for_.hi, &hi)) {
        need_static(fx, s->loc, "the bounds of this loop (GLSL ES 1.00 needs constant bounds)");
        return;
    }
    if (is_unrolled(g, s)) {
        emit_unrolled(fx, s, (int)lo.v[0], (int)hi.v[0]);
        return;
    }
    const Stmt *sc;
    bool sh;
    enter_runtime(fx, s->u.for_.body, s, false, &sc, &sh);
    fx_forget(fx, s->u.for_.sym, s, false);
    const char *saved_brk = fx->brk;
    bool saved_in = fx->in_unrolled;
    int saved_stop = fx->stop;
    fx->brk = NULL;
    fx->in_unrolled = false;
    const char *i = local_name(g, s->u.for_.var);
    const char *los = arena_printf(g->tmp, "%d", (int)lo.v[0]);
    const char *his = arena_printf(g->tmp, "%d", (int)hi.v[0]);
    const Expr *he = s->u.for_.hi;          /* a bound named by a const local stays named */
    if (he->kind == E_NAME && natural_type(he) == T_INT) {
        const Binding *bd = fx_bound(fx, he->u.name.sym);
        if (bd && fx->declared && fx->declared[bd - fx->binds])
            his = local_name(g, he->u.name.sym->name);
    }
    strbuf_printf(&fx->body, "for (int %s = %s; %s < %s; %s++) ", i, los, i, his, i);
    emit_block(fx, s->u.for_.body);
    fx->brk = saved_brk;
    fx->in_unrolled = saved_in;
    fx->stop = saved_stop;
    leave_runtime(fx, sc, sh);
}

/* The value of var sym after `sym op= v` (or `sym.xy op= v`), when both
 * are known. */
static bool assigned_value(Fx *fx, const Stmt *s, Val *out)
{
    const Expr *t = s->u.assign.target;
    const Expr *base = t->kind == E_MEMBER ? t->u.member.obj : t;
    int op = s->u.assign.op;
    Val v;
    if (!fold(fx, s->u.assign.value, &v))
        return false;
    Val old;
    memset(&old, 0, sizeof old);
    old.type = base->u.name.sym->type;
    if (type_mat_dim(old.type) || type_mat_dim(v.type)) {   /* m *= r: a product */
        if (op != '=')
            return false;
        *out = v;
        out->type = old.type;
        return true;
    }
    if (op != '=' || t->kind == E_MEMBER) {
        const Binding *bd = fx_binding(fx, base->u.name.sym);
        if (!bd || bd->unknown || bd->shape)
            return false;
        old = bd->val;
    }
    int idx[4] = {0, 1, 2, 3}, n = type_width(old.type);
    if (t->kind == E_MEMBER) {
        const char *name = t->u.member.name;
        n = (int)strlen(name);
        for (int k = 0; k < n && k < 4; k++) {
            const char *pos = strchr("xyzw", name[k]), *col = strchr("rgba", name[k]);
            idx[k] = pos ? (int)(pos - "xyzw") : col ? (int)(col - "rgba") : 0;
        }
    }
    *out = old;
    TapeOp top = op == '+' ? TOP_ADD : op == '-' ? TOP_SUB : op == '*' ? TOP_MUL : TOP_DIV;
    bool isint = old.type == T_INT;
    int wv = type_width(v.type);
    for (int k = 0; k < n && k < 4; k++) {
        float y = v.v[wv == 1 ? 0 : k], x = old.v[idx[k]];
        float r = y;
        if (op != '=') {
            if (top == TOP_DIV && isint && y == 0.0f)
                return false;
            r = tape_fold(top, x, y, 0);
            if (isint)
                r = truncf(r);
        }
        out->v[idx[k]] = r;
    }
    return true;
}

static void emit_stmt(Fx *fx, const Stmt *s)
{
    Gen *g = fx->g;
    if (s->kind == S_EXPR)             /* expressions have no effects */
        return;
    if ((s->kind == S_LET || s->kind == S_VAR) && s->u.let.sym &&
        s->u.let.sym->type == T_SHAPE) {   /* a compile-time value: no GLSL */
        const Shape *sh = resolve_shape(fx, s->u.let.init);
        if (sh)
            fx_know(fx, s->u.let.sym, NULL, sh);
        else
            fx_forget(fx, s->u.let.sym, fx->why, fx->why_hard);
        return;
    }
    if (s->kind == S_ASSIGN && s->u.assign.target->kind == E_NAME &&
        s->u.assign.target->u.name.sym && s->u.assign.target->u.name.sym->type == T_SHAPE) {
        const Symbol *sym = s->u.assign.target->u.name.sym;
        bool rt = fx->runtime || fx->returned;
        const Shape *sh = rt ? NULL : resolve_shape(fx, s->u.assign.value);
        if (sh)
            fx_know(fx, sym, NULL, sh);
        else
            fx_forget(fx, sym, rt ? fx->rt_cause : fx->why,
                      rt ? fx->rt_hard || fx->returned : fx->why_hard);
        return;
    }
    const Stmt *why = NULL;             /* an if decided when the shader runs: what would */
    bool hard = false;                  /* decide it (if_taken) */
    if (s->kind == S_IF && !(s = if_taken(fx, s, &why, &hard)))   /* decided now: nothing taken */
        return;
    if ((s->kind == S_BREAK || s->kind == S_CONTINUE) && fx->in_unrolled &&
        unrolled_jump(fx, s->kind == S_BREAK))
        return;
    put_indent(fx);
    switch (s->kind) {
    case S_BLOCK:
        emit_block(fx, s);
        break;
    case S_LET:
    case S_VAR: {
        const Symbol *sym = s->u.let.sym;
        Type t = sym ? sym->type : s->u.let.init->type;
        if (type_width(t) == 0) {
            fail(g, s->loc, "a %s local inside a field body cannot be lowered to GLSL; "
                            "bind it outside the sdf literal", type_name(t));
            break;
        }
        const char *name = local_name(g, s->u.let.name);
        if (sym && is_matvar(fx, sym)) {
            Out v = emit_expr(fx, s->u.let.init, true);
            strbuf_printf(&fx->body, "sdfc_Surface %s = %s;", name, lift(fx, v));
            need_helper(g, H_SURFACE);
        } else {
            Out v = emit_expr(fx, s->u.let.init, false);
            strbuf_printf(&fx->body, "%s %s = %s;", glsl_type(t), name, v.s);
        }
        if (sym) {                      /* what it holds, when known now */
            Val known;
            if (fold(fx, s->u.let.init, &known))
                fx_know(fx, sym, &known, NULL);
            else
                fx_forget(fx, sym, fx->why, fx->why_hard);
        }
        break;
    }
    case S_ASSIGN: {
        const Expr *t = s->u.assign.target;
        int op = s->u.assign.op;
        const char *ops = op == '=' ? "=" : op == '+' ? "+=" : op == '-' ? "-=" : op == '*' ? "*=" : "/=";
        const Expr *base = t->kind == E_MEMBER ? t->u.member.obj : t;
        if (t->kind == E_NAME && is_matvar(fx, t->u.name.sym)) {
            const char *name = local_name(g, t->u.name.sym->name);
            if (op == '=') {
                Out v = emit_expr(fx, s->u.assign.value, true);
                strbuf_printf(&fx->body, "%s = %s;", name, lift(fx, v));
            } else {
                Out v = emit_expr(fx, s->u.assign.value, false);
                strbuf_printf(&fx->body, "%s.d %s %s;", name, ops, v.s);
            }
        } else {
            Out target = emit_raw(fx, t, false);
            Out v = emit_expr(fx, s->u.assign.value, false);
            strbuf_printf(&fx->body, "%s %s %s;", target.s, ops, v.s);
        }
        if (base->kind == E_NAME && base->u.name.sym) {
            Val known;
            if (fx->runtime || fx->returned)
                fx_forget(fx, base->u.name.sym, fx->rt_cause, fx->rt_hard || fx->returned);
            else if (assigned_value(fx, s, &known))
                fx_know(fx, base->u.name.sym, &known, NULL);
            else
                fx_forget(fx, base->u.name.sym, fx->why, fx->why_hard);
        }
        break;
    }
    case S_IF:
        emit_if(fx, s, why, hard);
        break;
    case S_FOR:
        emit_for(fx, s);
        break;
    case S_BREAK:
        if (fx->brk)
            strbuf_printf(&fx->body, "{ %s = true; break; }", fx->brk);
        else
            strbuf_puts(&fx->body, "break;");
        break;
    case S_CONTINUE:
        strbuf_puts(&fx->body, "continue;");
        break;
    case S_RETURN: {
        if (fx->runtime)
            fx->returned = true;
        Out v = emit_expr(fx, s->u.ret, fx->carries);
        strbuf_printf(&fx->body, "return %s;", fx->carries ? lift(fx, v) : v.s);
        break;
    }
    default:
        break;
    }
    strbuf_puts(&fx->body, "\n");
}

/* ---- writing instances ------------------------------------------------------------- */

/* Whether body declares a local, var or loop counter called name. */
static bool body_declares(const Stmt *s, const char *name)
{
    if (!s)
        return false;
    switch (s->kind) {
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n; i++)
            if (body_declares(s->u.block.items[i], name))
                return true;
        return false;
    case S_LET:
    case S_VAR: return strcmp(s->u.let.name, name) == 0;
    case S_IF: return body_declares(s->u.if_.then, name) || body_declares(s->u.if_.els, name);
    case S_FOR: return strcmp(s->u.for_.var, name) == 0 || body_declares(s->u.for_.body, name);
    default: return false;
    }
}

/* The captured numbers as `const` locals at the top of the body, where no
 * local of the body takes the same name (else they stay literals). */
static void declare_bindings(Gen *g, Fx *fx, const Stmt *body, const char *point)
{
    fx->declared = arena_alloc(g->tmp, sizeof(bool) * (size_t)(fx->nbinds + 1));
    for (int i = 0; i < fx->nbinds; i++) {
        const Binding *bd = &fx->binds[i];
        if (bd->shape || !bd->sym || body_declares(body, bd->sym->name) ||
            (point && strcmp(point, bd->sym->name) == 0))
            continue;
        fx->declared[i] = true;
        if (bd->text)                   /* sdfc_time is a uniform: no const */
            strbuf_printf(&fx->body, "    %s %s = %s;\n", glsl_type(bd->val.type),
                        local_name(g, bd->sym->name), bd->text);
        else
            strbuf_printf(&fx->body, "    const %s %s = %s;\n", glsl_type(bd->val.type),
                        local_name(g, bd->sym->name), val_lit(g, &bd->val).s);
    }
}

static void write_comment_loc(StrBuf *b, const char *what, SrcLoc loc)
{
    strbuf_printf(b, "// %s", what);
    if (loc.file) {
        strbuf_puts(b, ", ");
        for (const char *q = loc.file; *q; q++) {   /* plain ASCII in comments */
            char c[2] = {(*q >= 32 && *q < 127) ? *q : '?', 0};
            strbuf_puts(b, c);
        }
        strbuf_printf(b, ":%d:%d", loc.line, loc.col);
    }
    strbuf_puts(b, "\n");
}

static void write_body(Fx *fx, const Stmt *body)
{
    if (body->kind == S_BLOCK)
        for (int i = 0; i < body->u.block.n; i++)
            emit_stmt(fx, body->u.block.items[i]);
    else
        emit_stmt(fx, body);
}

static void write_matnode(Gen *g, Instance *in)
{
    const Shape *sh = in->shape;
    Fx fx;
    fx_init(&fx, g, NULL, 0, true);
    const Shape *kid = sh->kids[0];
    Out inner = emit_shape_call(&fx, kid, "p", shape_carries(g, kid));
    StrBuf *b = &fx.body;
    strbuf_printf(b, "    sdfc_Surface s = %s;\n", lift(&fx, inner));
    char c[MAT_CHANNELS][48];
    for (int i = 0; i < MAT_CHANNELS; i++)
        glsl_format_float(c[i], sh->mat.v[i]);
    unsigned set = sh->mat_set;
    unsigned rgb = (1u << MAT_R) | (1u << MAT_G) | (1u << MAT_B);
    unsigned emi = (1u << MAT_EMIT_R) | (1u << MAT_EMIT_G) | (1u << MAT_EMIT_B);
    if ((set & rgb) == rgb)
        strbuf_printf(b, "    s.color = vec3(%s, %s, %s);\n", c[MAT_R], c[MAT_G], c[MAT_B]);
    else
        for (int i = MAT_R; i <= MAT_B; i++)
            if (set & (1u << i))
                strbuf_printf(b, "    s.color.%c = %s;\n", "rgb"[i - MAT_R], c[i]);
    for (int i = MAT_DIFFUSE; i <= MAT_REFLECT; i++)
        if (set & (1u << i))
            strbuf_printf(b, "    s.brdf.%c = %s;\n", "xyzw"[i - MAT_DIFFUSE], c[i]);
    if ((set & emi) == emi)
        strbuf_printf(b, "    s.emission = vec3(%s, %s, %s);\n", c[MAT_EMIT_R], c[MAT_EMIT_G], c[MAT_EMIT_B]);
    else
        for (int i = MAT_EMIT_R; i <= MAT_EMIT_B; i++)
            if (set & (1u << i))
                strbuf_printf(b, "    s.emission.%c = %s;\n", "rgb"[i - MAT_EMIT_R], c[i]);
    strbuf_puts(b, "    return s;\n");
    need_helper(g, H_SURFACE);
    write_comment_loc(&g->fns, sh->name ? sh->name : "material", sh->loc);
    strbuf_printf(&g->fns, "sdfc_Surface %s(vec3 p) {\n%s}\n", in->name, b->s ? b->s : "");
    strbuf_free(b);
}

/* Writes in (and, first, everything it calls) unless it is written. */
static void write_instance(Gen *g, Instance *in)
{
    if (in->state == 2)
        return;
    if (in->state == 1) {
        fail(g, in->shape ? in->shape->loc : in->fn->loc, "recursion cannot be lowered to GLSL");
        return;
    }
    in->state = 1;
    if (in->kind == INST_MATNODE) {
        write_matnode(g, in);
        in->state = 2;
        return;
    }
    Fx fx;
    fx_init(&fx, g, in->binds, in->nbinds, in->mat);
    fx.fn = in->fn;
    const Stmt *body;
    const char *sig;
    const char *ret;
    if (in->mat) {
        add_matparams(&fx, in);
        in->carries = analyse_mat(&fx, in->kind == INST_LIT ? in->lit->u.sdf.body : in->fn->body);
        fx.carries = in->carries;
    }
    if (in->kind == INST_LIT) {
        body = in->lit->u.sdf.body;
        ret = fx.carries ? "sdfc_Surface" : "float";
        sig = arena_printf(g->tmp, "vec3 %s", local_name(g, in->lit->u.sdf.param));
        for (int i = 0; i < in->nparams; i++)
            sig = arena_printf(g->tmp, "%s, %s %s", sig, glsl_type(in->params[i]->type),
                               local_name(g, in->params[i]->name));
    } else {
        body = in->fn->body;
        Type rt = in->fn->ret != T_VOID ? in->fn->ret : in->fnsym->type;
        ret = fx.carries ? "sdfc_Surface" : glsl_type(rt);
        sig = "";
        for (int i = 0; i < in->fn->nparams; i++) {
            bool bound = false;
            for (int j = 0; j < in->nbinds; j++)
                bound = bound || in->binds[j].sym == in->fn->params[i].sym;
            bool surf = i < 32 && (in->matparams & (1u << i));
            if (!bound)
                sig = arena_printf(g->tmp, "%s%s%s %s", sig, *sig ? ", " : "",
                                   surf ? "sdfc_Surface" : glsl_type(in->fn->params[i].type),
                                   local_name(g, in->fn->params[i].name));
        }
    }
    /* A value the body needs at compile time may come from a loop's
     * counter or from what the loop assigns: that loop is then unrolled
     * and the body written again (a few times at most: once per loop). */
    int nconsts = fx.nconsts;
    long unroll_left = g->unroll_left;
    for (int attempt = 0;; attempt++) {
        declare_bindings(g, &fx, body, in->kind == INST_LIT ? in->lit->u.sdf.param : NULL);
        write_body(&fx, body);
        if (!fx.retry || g->failed)
            break;
        if (is_unrolled(g, fx.retry) || attempt > 64) {
            fail(g, fx.retry->loc, "unrolling this loop does not make what the body needs known "
                                   "at compile time");
            break;
        }
        ARRAY_PUSH(g->tmp, g->unrolled, g->nunrolled, g->capunrolled, fx.retry);
        strbuf_free(&fx.body);
        g->unroll_left = unroll_left;
        fx_truncate(&fx, nconsts);
        fx.retry = NULL;
        fx.returned = false;
        fx.runtime = 0;
        fx.rt_cause = NULL;
        fx.brk = NULL;
        fx.in_unrolled = false;
    }
    if (fx.carries)
        need_helper(g, H_SURFACE);
    if (in->kind == INST_LIT) {
        const Shape *sh = in->shape;
        if (in->params)
            write_comment_loc(&g->fns, arena_printf(g->tmp, "%s%s", sh->fn->name,
                                                    in->mat ? " (with materials)" : ""), sh->fn->loc);
        else
            write_comment_loc(&g->fns, arena_printf(g->tmp, "%s%s", sh->name ? sh->name : "sdf",
                                                    in->mat ? " (with materials)" : ""), sh->loc);
    } else {
        write_comment_loc(&g->fns, arena_printf(g->tmp, "fn %s", in->fn->name), in->fn->loc);
    }
    strbuf_printf(&g->fns, "%s %s(%s) {\n%s}\n", ret, in->name, sig, fx.body.s ? fx.body.s : "");
    strbuf_free(&fx.body);
    in->state = 2;
}

/* ---- entry points --------------------------------------------------------------------- */

static void gen_init(Gen *g, const Scene *s, DiagCtx *diag)
{
    memset(g, 0, sizeof *g);
    g->scene = s;
    g->diag = diag;
    g->tmp = arena_new();
    g->work = scene_fork(s, g->tmp);
    g->unroll_left = (long)limits()->iterations;
    g->carry_memo = arena_alloc(g->tmp, (size_t)(s->nshapes + 1));
    memset(g->carry_memo, -1, (size_t)(s->nshapes + 1));
    g->nmemo = s->nshapes;
    for (int i = 0; i < H_COUNT; i++)
        name_reserve(g, helper_names[i]);
    static const char *const ours[] = {"sdfc_expr", "sdfc_scene", "sdfc_surface", "sdfc_march",
        "sdfc_normal", "sdfc_shadow", "sdfc_ao", "sdfc_fog", "sdfc_shade", "sdfc_camera",
        "sdfc_render", "sdfc_color", "sdfc_srgb", "sdfc_trace", "sdfc_light", "sdfc_reflect",
        "sdfc_pixel", "sdfc_sky", "sdfc_hit", "sdfc_slab", "sdfc_clip", "sdfc_footprint",
        "sdfc_CAM_FROM", "sdfc_CAM_FORWARD", "sdfc_CAM_RIGHT", "sdfc_CAM_UP", "sdfc_TAN_HALF_FOV",
        "sdfc_LIPSCHITZ", "sdfc_EPS", "sdfc_EPS_FLOOR", "sdfc_MAX_STEPS", "sdfc_MAX_DIST",
        "sdfc_RELAX", "sdfc_BACKGROUND", "sdfc_AMBIENT", "sdfc_BOX_LO", "sdfc_BOX_HI",
        "sdfc_safe_normalize", "sdfc_CAM_INSIDE", "sdfc_transpose2", "sdfc_transpose3"};
    for (size_t i = 0; i < sizeof ours / sizeof ours[0]; i++)
        name_reserve(g, ours[i]);
}

static void gen_free(Gen *g)
{
    strbuf_free(&g->consts);
    strbuf_free(&g->fns);
    arena_free(g->tmp);
}

static void write_header(StrBuf *b, const char *scene_name)
{
    strbuf_puts(b, "// generated by sdfc " SDFC_VERSION " from ");
    if (!scene_name || strcmp(scene_name, "-") == 0)
        scene_name = "<stdin>";
    for (const char *q = scene_name; *q; q++) {
        char c[2] = {(*q >= 32 && *q < 127) ? *q : '?', 0};
        strbuf_puts(b, c);
    }
    strbuf_puts(b, "\n");
}

static bool valid_entry(const char *e)
{
    if (e && strcmp(e, "sdf") == 0)
        return true;
    if (!e || !*e || (e[0] >= '0' && e[0] <= '9') || is_reserved(e) || strncmp(e, "gl_", 3) == 0 ||
        strstr(e, "__") || strncmp(e, "sdfc_", 5) == 0)
        return false;
    for (const char *q = e; *q; q++)
        if (!((*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') || (*q >= '0' && *q <= '9') || *q == '_'))
            return false;
    return true;
}

bool glsl_valid_entry(const char *name) { return valid_entry(name); }

char *glsl_emit(const Scene *s, const GlslOptions *opt, DiagCtx *diag, Arena *arena)
{
    GlslTarget target = opt ? opt->target : GLSL_PASTE;
    const char *entry = opt && opt->entry ? opt->entry : "sdf";
    SrcLoc none = {0};
    if (!s || !s->root) {
        diag_error(diag, none, "GLSL: the scene has no `scene` statement");
        return NULL;
    }
    if (!valid_entry(entry) || (strcmp(entry, "sdf") != 0 && strcmp(entry, "sdfColor") == 0)) {
        diag_error(diag, none, "GLSL: '%s' cannot name the distance function "
                               "(a GLSL identifier, not reserved, not starting with sdfc_)", entry);
        return NULL;
    }
    s = scene_moving(s, diag);          /* time stays sdfc_time (docs/glsl.md) */
    if (!s)
        return NULL;
    Gen g;
    gen_init(&g, s, diag);
    const char *colour = s->has_material ? "sdfColor" : NULL;
    if (colour && strcmp(entry, colour) == 0) {
        diag_error(diag, none, "GLSL: the entry cannot be called sdfColor");
        gen_free(&g);
        return NULL;
    }
    Fx fx;
    fx_init(&fx, &g, NULL, 0, false);
    Out d = emit_shape_call(&fx, s->root, "p", false);
    const char *surf = NULL;
    if (s->has_material) {
        fx.mat = true;
        bool carries = shape_carries(&g, s->root);
        Out m = emit_shape_call(&fx, s->root, "p", carries);
        surf = lift(&fx, m);
    }
    StrBuf out = {0};
    /* first of all, so a page sees at once what it must declare and set
     * (docs/glsl.md, "Time") */
    if (g.uses_time && target == GLSL_PASTE)
        strbuf_puts(&out, "// needs: uniform float sdfc_time;\n");
    write_header(&out, opt ? opt->scene_name : NULL);
    if (strcmp(entry, "sdf") != 0)      /* so a page knows what to call (docs/demo.md) */
        strbuf_printf(&out, "// entry: %s\n", entry);
    /* Hints a paste-box page may use (docs/demo reads them): the bound L
     * the marcher must step by, and a box that holds the whole surface
     * (padded a little), where rays may start. */
    if (s->lipschitz > 1)
        strbuf_printf(&out, "// lipschitz: %.9g\n", s->lipschitz);
    /* the scene's view, so that a page shows a paste as sdfc renders it */
    const Camera *cam = &s->camera;
    strbuf_printf(&out, "// camera: from [%.6g, %.6g, %.6g] at [%.6g, %.6g, %.6g] fov %.6g\n",
                  cam->from[0], cam->from[1], cam->from[2], cam->at[0], cam->at[1], cam->at[2],
                  cam->fov);
    const float *bg = s->render.background;
    strbuf_printf(&out, "// background: [%.6g, %.6g, %.6g]\n", bg[0], bg[1], bg[2]);
    float blo[3], bhi[3];
    /* the bounds were found at one time: a scene that moves has none */
    if (!g.uses_time && scene_bounds(s, blo, bhi)) {
        float d2 = 0;
        for (int i = 0; i < 3; i++)
            d2 += (bhi[i] - blo[i]) * (bhi[i] - blo[i]);
        float pad = 0.02f * sqrtf(d2) + 0.05f;
        strbuf_printf(&out, "// bounds: [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]\n",
                      blo[0] - pad, blo[1] - pad, blo[2] - pad, bhi[0] + pad, bhi[1] + pad,
                      bhi[2] + pad);
    }
    StrBuf text = {0};
    write_helpers(&g, &text);
    strbuf_puts(&text, g.consts.s ? g.consts.s : "");
    strbuf_puts(&text, g.fns.s ? g.fns.s : "");
    strbuf_printf(&text, "// the scene distance\nfloat %s(vec3 p) {\n    return %s;\n}\n", entry, d.s);
    if (surf)
        strbuf_printf(&text, "// the colour of the surface nearest to p\nvec3 sdfColor(vec3 p) {\n"
                           "    return %s.color;\n}\n", surf);
    char *result = NULL;
    if (!g.failed) {
        if (target == GLSL_PASTE) {
            strbuf_puts(&out, text.s);
        } else {
            /* the #version line must come first: the comment follows it */
            StrBuf full = {0};
            if (target == GLSL_FULL)
                strbuf_puts(&full, "#version 300 es\n");
            strbuf_puts(&full, out.s);
            if (target == GLSL_FULL)
                strbuf_puts(&full, "precision highp float;\nprecision highp int;\n");
            if (g.uses_time)
                strbuf_puts(&full, target == GLSL_FULL ? "uniform float sdfc_time;   // seconds\n"
                                                       : "#define sdfc_time iTime\n");
            strbuf_puts(&full, text.s);
            if (surf)
                strbuf_printf(&full, "sdfc_Surface sdfc_surface(vec3 p) {\n    return %s;\n}\n", surf);
            GlslSceneFns fns = {entry, surf ? "sdfc_surface" : NULL, g.uses_time};
            const RenderSettings *rs = opt && opt->rs ? opt->rs : &s->render;
            if (rs->normals == NORMALS_DUAL)
                diag_warning(diag, (SrcLoc){0},
                             "--normals dual has no GLSL form: the shader takes central "
                             "differences (docs/glsl.md)");
            glsl_write_shader(&full, s, rs, target, &fns);
            strbuf_free(&out);
            out = full;
        }
        result = arena_strdup(arena, out.s);
    }
    strbuf_free(&text);
    strbuf_free(&out);
    gen_free(&g);
    return result;
}

char *glsl_emit_expr(Scene *s, const Expr *e, DiagCtx *diag, Arena *arena)
{
    Gen g;
    gen_init(&g, s, diag);
    StrBuf text = {0};
    Fx fx;
    fx_init(&fx, &g, NULL, 0, false);
    if (e->type == T_SHAPE) {
        Value v;
        memset(&v, 0, sizeof v);
        if (scene_eval_expr(s, diag, e, &v) && v.shape) {
            Out d = emit_shape_call(&fx, v.shape, "p", false);
            write_helpers(&g, &text);
            strbuf_puts(&text, g.consts.s ? g.consts.s : "");
            strbuf_puts(&text, g.fns.s ? g.fns.s : "");
            strbuf_printf(&text, "float sdfc_expr(vec3 p) {\n    return %s;\n}\n", d.s);
        } else {
            g.failed = true;
        }
    } else {
        Out o = emit_expr(&fx, e, false);
        write_helpers(&g, &text);
        strbuf_puts(&text, g.consts.s ? g.consts.s : "");
        strbuf_puts(&text, g.fns.s ? g.fns.s : "");
        strbuf_printf(&text, "%s\n", o.s);
    }
    char *result = g.failed ? NULL : arena_strdup(arena, text.s ? text.s : "");
    strbuf_free(&text);
    gen_free(&g);
    return result;
}
