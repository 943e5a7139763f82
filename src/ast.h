/* ast.h: the syntax tree of a .sdf module.
 *
 * The parser (lang/parser.y, lang/lexer.re) builds it in an Arena; sema
 * fills the fields marked "sema" (types, resolved symbols, implicit
 * conversions); nothing else changes it afterwards.  The tree keeps the
 * source shape: `x.f(a)` is stored as a call of f with args (x, a) and the
 * flag `method`, `a | b` as E_BINARY with op '|'.
 */
#ifndef SDFC_AST_H
#define SDFC_AST_H

#include "diag.h"
#include "mem.h"

#include <stdbool.h>
#include <stdint.h>

typedef enum Type {
    T_ERROR,    /* already reported: do not report again */
    T_VOID,     /* no value (a function without -> type has an inferred one) */
    T_BOOL,
    T_INT,
    T_FLOAT,
    T_VEC2,
    T_VEC3,
    T_VEC4,
    T_MAT2,     /* column-major, as GLSL: 4 components, column by column */
    T_MAT3,     /* 9 components */
    T_SHAPE,
    T_RECORD,   /* { name: value; ... } argument of material() */
    T_STRING,
    T_SHADOW,   /* value of `hard` / `soft(k)` in a light block */
    T_COUNT
} Type;

const char *type_name(Type t);           /* "float", "vec3", ... */
int type_width(Type t);                  /* 1 for bool/int/float, 2..4 for vecN, 4 and 9
                                            for mat2/mat3 (their components), 0 else */
enum { TYPE_MAX_WIDTH = 9 };             /* the widest value: mat3 */
int type_mat_dim(Type t);                /* 2 for mat2, 3 for mat3, 0 else */
Type type_vec(int width);                /* 1 -> T_FLOAT, 2 -> T_VEC2, ... */

typedef struct Expr Expr;
typedef struct Stmt Stmt;
typedef struct FnDecl FnDecl;
typedef struct Module Module;
typedef struct Symbol Symbol;            /* sema.h */

typedef enum ExprKind {
    E_NUMBER,   /* 1, 2.5, 1e-3 */
    E_BOOL,     /* true, false */
    E_STRING,   /* "..." (only where a path is expected) */
    E_NAME,     /* identifier */
    E_VECTOR,   /* [a, b] [a, b, c] [a, b, c, d] */
    E_UNARY,    /* op: '-' '!' */
    E_BINARY,   /* op: '+' '-' '*' '/' '<' '>' 'l'(<=) 'g'(>=) 'e'(==) 'n'(!=)
                 *     '&'(&&: 'A') -> see BinOp below */
    E_TERNARY,  /* c ? a : b */
    E_CALL,     /* callee(args); callee is E_NAME or any shape-valued expr */
    E_MEMBER,   /* obj.name: swizzle (p.xz) */
    E_INDEX,    /* obj[index], index a constant int */
    E_SDF,      /* sdf(p) { body }: a shape from a field */
    E_RECORD    /* { name: value; ... } */
} ExprKind;

typedef enum BinOp {
    OP_ADD = '+', OP_SUB = '-', OP_MUL = '*', OP_DIV = '/',
    OP_LT = '<', OP_GT = '>', OP_LE = 'l', OP_GE = 'g', OP_EQ = 'e', OP_NE = 'n',
    OP_AND = 'A', OP_OR = 'O',          /* && || on bools */
    OP_UNION = '|', OP_INTERSECT = '&', /* on shapes; '-' on shapes is subtract */
    OP_NEG = 'N', OP_NOT = '!'          /* unary */
} BinOp;

typedef struct Field {                  /* name: value; in blocks and records */
    const char *name;
    SrcLoc loc;
    Expr *value;
} Field;

struct Expr {
    ExprKind kind;
    SrcLoc loc;         /* first character of the expression; for binary, the operator */
    Type type;          /* sema: the type after implicit conversion */
    Type from;          /* sema: the type before conversion (int->float, float->vecN) */
    union {
        struct { double value; bool is_int; const char *text; } num;
        bool boolean;
        const char *str;
        struct { const char *id; Symbol *sym; } name;          /* sym: sema */
        struct { Expr **items; int n; } vec;
        struct { int op; Expr *a; } unary;
        struct {
            int op;
            Expr *a, *b;
            Symbol *fn;             /* sema: union/intersect/subtract for '|' '&' '-' on shapes, else NULL */
        } binary;
        struct { Expr *cond, *a, *b; } ternary;
        struct {
            Expr *callee;
            Expr **args;
            int nargs;
            bool method;            /* written x.f(args) */
            SrcLoc close;           /* ')' */
            Symbol *fn;             /* sema: the function or builtin called; NULL when callee is a shape value */
        } call;
        struct { Expr *obj; const char *name; SrcLoc name_loc; } member;
        struct { Expr *obj, *index; } index;
        struct {
            const char *param; SrcLoc param_loc; Stmt *body;
            uint64_t static_params;     /* sema: the enclosing function's parameters its
                                           loop bounds, indices and shapes depend on
                                           (sema_literal_param_static) */
        } sdf;
        struct { Field *fields; int n; } record;
    } u;
};

typedef enum StmtKind {
    S_BLOCK, S_LET, S_VAR, S_ASSIGN, S_IF, S_FOR, S_BREAK, S_CONTINUE,
    S_RETURN, S_EXPR
} StmtKind;

struct Stmt {
    StmtKind kind;
    SrcLoc loc;
    union {
        struct { Stmt **items; int n; SrcLoc close; } block;
        struct {                        /* S_LET, S_VAR */
            const char *name;
            SrcLoc name_loc;
            Type decl;                  /* T_VOID when not written */
            Expr *init;
            Symbol *sym;                /* sema */
        } let;
        struct {
            Expr *target;               /* E_NAME, or E_MEMBER swizzle of one */
            int op;                     /* '=' '+' '-' '*' '/' (for +=, ...) */
            Expr *value;
        } assign;
        struct { Expr *cond; Stmt *then, *els; } if_;  /* els: NULL, S_BLOCK or S_IF */
        struct {
            const char *var;
            SrcLoc var_loc;
            Expr *lo, *hi;              /* lo <= i < hi */
            Stmt *body;
            Symbol *sym;                /* sema */
        } for_;
        Expr *ret;                      /* S_RETURN */
        Expr *expr;                     /* S_EXPR */
    } u;
};

typedef struct Param {
    const char *name;
    SrcLoc loc;
    Type type;
    Symbol *sym;                        /* sema */
} Param;

struct FnDecl {
    const char *name;
    SrcLoc loc;                         /* the name */
    Param *params;
    int nparams;
    Type ret;                           /* T_VOID when not written: sema infers */
    Stmt *body;                         /* S_BLOCK */
    const char *doc;                    /* the // comment lines just above, joined, or NULL */
    Module *module;
    Symbol *sym;                        /* sema: its symbol, once registered */
};

typedef enum ItemKind { I_IMPORT, I_LET, I_FN, I_CAMERA, I_LIGHT, I_RENDER, I_SCENE } ItemKind;

typedef struct Item {
    ItemKind kind;
    SrcLoc loc;                         /* the keyword */
    union {
        struct { const char *path; SrcLoc path_loc; Module *module; } import;  /* module: sema */
        struct { const char *name; SrcLoc name_loc; Type decl; Expr *init; Symbol *sym; } let;
        FnDecl *fn;
        struct { Field *fields; int n; } block;   /* camera, light, render */
        Expr *scene;
    } u;
} Item;

struct Module {
    const char *path;                   /* as shown in diagnostics: "scene.sdf", "<stdlib>/core.sdf" */
    const char *text;
    bool is_stdlib;
    Item **items;
    int nitems;
};

/* Parses one module.  Errors go to diag; the result is always a module
 * (possibly with fewer items) so that sema can still report its own errors
 * when the parse succeeded.  text must be NUL-terminated and outlive arena. */
Module *parse_module(Arena *arena, DiagCtx *diag, const char *path, const char *text);

/* The REPL's entry: one line (or several joined) of input, which is either
 * an item (let, fn, import, camera/light/render, scene), a statement-like
 * `let`, or an expression.  *incomplete is set when the input ended inside
 * an open bracket, brace or comment: the caller should read another line
 * and try again (no diagnostics are kept in that case). */
typedef struct ReplInput {
    Item *item;                         /* exactly one of item / expr is set */
    Expr *expr;
} ReplInput;
bool parse_repl_input(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                      ReplInput *out, bool *incomplete);

/* Constructors used by the parser (ast.c). */
Expr *ast_expr(Arena *a, ExprKind kind, SrcLoc loc);
Stmt *ast_stmt(Arena *a, StmtKind kind, SrcLoc loc);
Item *ast_item(Arena *a, ItemKind kind, SrcLoc loc);

/* A readable, parenthesised dump of an expression (tests, REPL :type). */
char *ast_expr_to_string(Arena *a, const Expr *e);
/* The source text of an operator (OP_ADD: "+", OP_UNION: "|"), "?" if none. */
const char *ast_op_text(int op);

#endif
