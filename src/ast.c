/* ast.c: constructors, type names and a readable dump of the syntax tree
 * (see ast.h).  The parser itself is lang/parser.y. */
#include "ast.h"

#include <string.h>

static const char *const type_names[T_COUNT] = {
    [T_ERROR] = "<error>", [T_VOID] = "void",   [T_BOOL] = "bool",
    [T_INT] = "int",       [T_FLOAT] = "float", [T_VEC2] = "vec2",
    [T_VEC3] = "vec3",     [T_VEC4] = "vec4",   [T_SHAPE] = "shape",
    [T_MAT2] = "mat2",     [T_MAT3] = "mat3",
    [T_RECORD] = "record", [T_STRING] = "string", [T_SHADOW] = "shadow",
};

const char *type_name(Type t)
{
    return t >= 0 && t < T_COUNT ? type_names[t] : "<bad type>";
}

int type_width(Type t)
{
    switch (t) {
    case T_BOOL: case T_INT: case T_FLOAT: return 1;
    case T_VEC2: return 2;
    case T_VEC3: return 3;
    case T_VEC4: return 4;
    case T_MAT2: return 4;
    case T_MAT3: return 9;
    default: return 0;
    }
}

int type_mat_dim(Type t) { return t == T_MAT2 ? 2 : t == T_MAT3 ? 3 : 0; }

Type type_vec(int width)
{
    switch (width) {
    case 1: return T_FLOAT;
    case 2: return T_VEC2;
    case 3: return T_VEC3;
    case 4: return T_VEC4;
    default: return T_ERROR;
    }
}

Expr *ast_expr(Arena *a, ExprKind kind, SrcLoc loc)
{
    Expr *e = arena_alloc(a, sizeof *e);
    e->kind = kind;
    e->loc = loc;
    e->type = e->from = T_VOID;
    return e;
}

Stmt *ast_stmt(Arena *a, StmtKind kind, SrcLoc loc)
{
    Stmt *s = arena_alloc(a, sizeof *s);
    s->kind = kind;
    s->loc = loc;
    return s;
}

Item *ast_item(Arena *a, ItemKind kind, SrcLoc loc)
{
    Item *it = arena_alloc(a, sizeof *it);
    it->kind = kind;
    it->loc = loc;
    return it;
}

/* ---- dump ---- */

typedef struct Buf {
    Arena *arena;
    char *s;
    size_t n, cap;
} Buf;

static void put(Buf *b, const char *s)
{
    size_t len = strlen(s);
    if (b->n + len + 1 > b->cap) {
        size_t cap = b->cap ? b->cap * 2 : 64;
        while (cap < b->n + len + 1)
            cap *= 2;
        char *ns = arena_alloc(b->arena, cap);
        if (b->n)
            memcpy(ns, b->s, b->n);
        b->s = ns;
        b->cap = cap;
    }
    memcpy(b->s + b->n, s, len + 1);
    b->n += len;
}

const char *ast_op_text(int op)
{
    switch (op) {
    case OP_LE: return "<=";
    case OP_GE: return ">=";
    case OP_EQ: return "==";
    case OP_NE: return "!=";
    case OP_AND: return "&&";
    case OP_OR: return "||";
    case OP_ADD: return "+";
    case OP_SUB: return "-";
    case OP_MUL: return "*";
    case OP_DIV: return "/";
    case OP_LT: return "<";
    case OP_GT: return ">";
    case OP_UNION: return "|";
    case OP_INTERSECT: return "&";
    case OP_NEG: return "-";
    case OP_NOT: return "!";
    default: return "?";
    }
}

static void dump_expr(Buf *b, const Expr *e);

static void dump_list(Buf *b, Expr *const *items, int n)
{
    for (int i = 0; i < n; i++) {
        if (i)
            put(b, ", ");
        dump_expr(b, items[i]);
    }
}

static void dump_stmt(Buf *b, const Stmt *s);

static void dump_block(Buf *b, const Stmt *s)
{
    put(b, "{");
    for (int i = 0; i < s->u.block.n; i++) {
        put(b, " ");
        dump_stmt(b, s->u.block.items[i]);
    }
    put(b, " }");
}

static void dump_stmt(Buf *b, const Stmt *s)
{
    if (!s) {
        put(b, "<null>");
        return;
    }
    switch (s->kind) {
    case S_BLOCK:
        dump_block(b, s);
        break;
    case S_LET:
    case S_VAR:
        put(b, s->kind == S_LET ? "let " : "var ");
        put(b, s->u.let.name);
        if (s->u.let.decl != T_VOID) {
            put(b, ": ");
            put(b, type_name(s->u.let.decl));
        }
        put(b, " = ");
        dump_expr(b, s->u.let.init);
        put(b, ";");
        break;
    case S_ASSIGN: {
        dump_expr(b, s->u.assign.target);
        char op[4] = {' ', (char)s->u.assign.op, '=', 0};
        put(b, s->u.assign.op == '=' ? " =" : op);
        put(b, " ");
        dump_expr(b, s->u.assign.value);
        put(b, ";");
        break;
    }
    case S_IF:
        put(b, "if ");
        dump_expr(b, s->u.if_.cond);
        put(b, " ");
        dump_block(b, s->u.if_.then);
        if (s->u.if_.els) {
            put(b, " else ");
            dump_stmt(b, s->u.if_.els);
        }
        break;
    case S_FOR:
        put(b, "for ");
        put(b, s->u.for_.var);
        put(b, " in ");
        dump_expr(b, s->u.for_.lo);
        put(b, "..");
        dump_expr(b, s->u.for_.hi);
        put(b, " ");
        dump_block(b, s->u.for_.body);
        break;
    case S_BREAK:
        put(b, "break;");
        break;
    case S_CONTINUE:
        put(b, "continue;");
        break;
    case S_RETURN:
        put(b, "return ");
        dump_expr(b, s->u.ret);
        put(b, ";");
        break;
    case S_EXPR:
        dump_expr(b, s->u.expr);
        put(b, ";");
        break;
    }
}

static void dump_expr(Buf *b, const Expr *e)
{
    if (!e) {
        put(b, "<null>");
        return;
    }
    switch (e->kind) {
    case E_NUMBER:
        put(b, e->u.num.text ? e->u.num.text : "?");
        break;
    case E_BOOL:
        put(b, e->u.boolean ? "true" : "false");
        break;
    case E_STRING:
        put(b, "\"");
        put(b, e->u.str);
        put(b, "\"");
        break;
    case E_NAME:
        put(b, e->u.name.id);
        break;
    case E_VECTOR:
        put(b, "[");
        dump_list(b, e->u.vec.items, e->u.vec.n);
        put(b, "]");
        break;
    case E_UNARY:
        put(b, "(");
        put(b, ast_op_text(e->u.unary.op));
        dump_expr(b, e->u.unary.a);
        put(b, ")");
        break;
    case E_BINARY:
        put(b, "(");
        dump_expr(b, e->u.binary.a);
        put(b, " ");
        put(b, ast_op_text(e->u.binary.op));
        put(b, " ");
        dump_expr(b, e->u.binary.b);
        put(b, ")");
        break;
    case E_TERNARY:
        put(b, "(");
        dump_expr(b, e->u.ternary.cond);
        put(b, " ? ");
        dump_expr(b, e->u.ternary.a);
        put(b, " : ");
        dump_expr(b, e->u.ternary.b);
        put(b, ")");
        break;
    case E_CALL:
        dump_expr(b, e->u.call.callee);
        put(b, "(");
        dump_list(b, e->u.call.args, e->u.call.nargs);
        put(b, ")");
        break;
    case E_MEMBER:
        dump_expr(b, e->u.member.obj);
        put(b, ".");
        put(b, e->u.member.name);
        break;
    case E_INDEX:
        dump_expr(b, e->u.index.obj);
        put(b, "[");
        dump_expr(b, e->u.index.index);
        put(b, "]");
        break;
    case E_SDF:
        put(b, "sdf(");
        put(b, e->u.sdf.param);
        put(b, ") ");
        dump_block(b, e->u.sdf.body);
        break;
    case E_RECORD:
        put(b, "{");
        for (int i = 0; i < e->u.record.n; i++) {
            put(b, " ");
            put(b, e->u.record.fields[i].name);
            put(b, ": ");
            dump_expr(b, e->u.record.fields[i].value);
            put(b, ";");
        }
        put(b, " }");
        break;
    }
}

char *ast_expr_to_string(Arena *a, const Expr *e)
{
    Buf b = {a, NULL, 0, 0};
    put(&b, "");
    dump_expr(&b, e);
    return b.s;
}
