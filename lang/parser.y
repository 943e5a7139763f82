/* parser.y: the grammar of docs/internals.md (bison 3.8), building the AST
 * of src/ast.h in the caller's Arena.
 *
 * Tokens come from lang/lexer.re through yylex below.  One grammar serves
 * both entries: a first, invisible token picks a whole module
 * (parse_module) or one REPL input (parse_repl_input).  Syntax errors are
 * reported by yyreport_syntax_error in the form "expected X, found Y"
 * (naming the opener when a closer is missing); the error rules recover at
 * ';', '}', an item keyword or the body of a fn, so one run reports
 * several errors.  Lexical errors are reported by the lexer, which then
 * returns YYerror: the parser recovers without a message of its own.
 */
%code top {
/* bison's own stacks (when they outgrow their first size) come from mem.h too */
#include "mem.h"
#define YYMALLOC mem_alloc
#define YYFREE mem_free
}

%code requires {
#include "ast.h"
#include "lexer.h"

typedef struct Parser Parser;
typedef struct ExprList { Expr **items; int n, cap; } ExprList;
typedef struct StmtList { Stmt **items; int n, cap; } StmtList;
typedef struct FieldList { Field *items; int n, cap; } FieldList;
typedef struct ParamList { Param *items; int n, cap; } ParamList;
}

%code {
#include <string.h>

struct Parser {
    Lexer lx;
    Arena *arena;
    DiagCtx *diag;
    Module *mod;
    int start;                  /* the first token to hand out, then 0 */
    bool repl;
    bool semi_sent;             /* REPL: the ';' implied at the end was sent */
    int last_kind;
    Token look;                 /* the token most recently read */
    SrcLoc prev_end;            /* just after the token before it */
    const char *prev_ident;     /* the identifier read before it, if it was one */
    Item **items;
    int nitems, capitems;
    ReplInput *repl_out;
    int syntax_errors;
    bool recovering;            /* from an error until 3 tokens are shifted */
};

/* A nonterminal starts where its first symbol does.  Run at every
 * reduction, it also tells the lexer whether the parser is still
 * recovering from an error (bison's YYRECOVERING, 3 tokens after it):
 * meanwhile a closer with no opener is a consequence, not news. */
#define YYLLOC_DEFAULT(Cur, Rhs, N)                                          \
    do {                                                                     \
        if (N)                                                               \
            (Cur) = YYRHSLOC(Rhs, 1);                                        \
        else                                                                 \
            (Cur) = YYRHSLOC(Rhs, 0);                                        \
        p->recovering = YYRECOVERING();                                      \
    } while (0)

static int yylex(YYSTYPE *lval, YYLTYPE *lloc, Parser *p);
static void yyerror(YYLTYPE *loc, Parser *p, const char *msg);

static Expr *binary(Parser *p, int op, SrcLoc loc, Expr *a, Expr *b);
static Expr *unary_op(Parser *p, int op, SrcLoc loc, Expr *a);
static Expr *call(Parser *p, Expr *callee, ExprList args, SrcLoc close);
static Expr *name_expr(Parser *p, SrcLoc loc, const char *id);
static Stmt *let_stmt(Parser *p, StmtKind kind, SrcLoc loc, Token name, Type decl, Expr *init);
static Stmt *assign_stmt(Parser *p, Expr *target, int op, SrcLoc loc, Expr *value);
static Stmt *block_stmt(Parser *p, SrcLoc open, StmtList list, SrcLoc close);
static Item *field_item(Parser *p, ItemKind kind, SrcLoc loc, FieldList f);
static void push_item(Parser *p, Item *it);
static bool depth_ok(Parser *p, const Item *it);
static bool repl_expr_too_deep(Parser *p, const Expr *e);

#define A (p->arena)
}

%define api.pure full
%define api.token.prefix {TK_}
%define api.location.type {SrcLoc}
%define parse.error custom
%define parse.lac full
%locations
%param {Parser *p}
%expect 0

%union {
    Token tok;
    Expr *expr;
    Stmt *stmt;
    Item *item;
    Type type;
    int op;
    ExprList exprs;
    StmtList stmts;
    FieldList fields;
    ParamList params;
    Field field;
    Param param;
}

%token START_MODULE START_REPL
%token <tok> IDENT "identifier" NUMBER "number" STRING "string"
%token <tok> IMPORT "import" LET "let" VAR "var" FN "fn" RETURN "return"
%token <tok> IF "if" ELSE "else" FOR "for" IN "in" BREAK "break"
%token <tok> CONTINUE "continue" SDF "sdf" TRUE "true" FALSE "false"
%token <tok> CAMERA "camera" LIGHT "light" RENDER "render" SCENE "scene"
%token <tok> TY_FLOAT "float" TY_INT "int" TY_BOOL "bool" TY_VEC2 "vec2"
%token <tok> TY_VEC3 "vec3" TY_VEC4 "vec4" TY_SHAPE "shape" TY_MAT2 "mat2" TY_MAT3 "mat3"
%token <tok> LPAREN "(" RPAREN ")" LBRACKET "[" RBRACKET "]" LBRACE "{" RBRACE "}"
%token <tok> SEMI ";" COLON ":" COMMA "," DOT "." DOTDOT ".." ARROW "->"
%token <tok> PLUS "+" MINUS "-" STAR "*" SLASH "/"
%token <tok> LT "<" GT ">" LE "<=" GE ">=" EQ "==" NE "!="
%token <tok> ANDAND "&&" OROR "||" BANG "!" QUESTION "?"
%token <tok> ASSIGN "=" PLUS_ASSIGN "+=" MINUS_ASSIGN "-=" STAR_ASSIGN "*=" SLASH_ASSIGN "/="
%token <tok> BAR "|" AMP "&"

%type <item> item
%type <stmt> block stmt if_stmt
%type <stmts> stmts
%type <expr> expr ternary or_expr and_expr union_expr inter_expr cmp_expr add_expr
%type <expr> mul_expr unary postfix primary record
%type <exprs> args opt_args
%type <fields> fields field_block
%type <field> field
%type <params> params opt_params
%type <param> param
%type <type> type opt_type opt_ret
%type <op> cmp_op assign_op
%type <tok> type_kw

%%

start
    : START_MODULE program
    | START_REPL repl_input
    ;

/* program := item* ; an error skips to ';' or to the next item keyword */
program
    : %empty
    | program item                  { push_item(p, $2); }
    | program error ";"
    | program error block
    | program error
    ;

/* REPL: one item or one expression; the final ';' may be left out */
repl_input
    : item opt_semi                 { if ($1 && depth_ok(p, $1)) p->repl_out->item = $1; }
    | expr opt_semi                 { if (!repl_expr_too_deep(p, $1)) p->repl_out->expr = $1; }
    ;

opt_semi
    : %empty
    | ";"
    ;

/* item := 'import' STRING ';' | 'let' IDENT (':' type)? '=' expr ';'
 *       | 'fn' IDENT '(' params? ')' ('->' type)? block
 *       | ('camera' | 'light' | 'render') '{' field* '}' | 'scene' expr ';' */
item
    : IMPORT STRING ";"
        {
            $$ = ast_item(A, I_IMPORT, $1.loc);
            $$->u.import.path = $2.text;
            $$->u.import.path_loc = $2.loc;
        }
    | LET IDENT opt_type "=" expr ";"
        {
            $$ = ast_item(A, I_LET, $1.loc);
            $$->u.let.name = $2.text;
            $$->u.let.name_loc = $2.loc;
            $$->u.let.decl = $3;
            $$->u.let.init = $5;
        }
    | FN IDENT "(" opt_params ")" opt_ret block
        {
            $$ = ast_item(A, I_FN, $1.loc);
            FnDecl *fn = arena_alloc(A, sizeof *fn);
            fn->name = $2.text;
            fn->loc = $2.loc;
            fn->params = $4.items;
            fn->nparams = $4.n;
            fn->ret = $6;
            fn->body = $7;
            fn->doc = $1.doc;
            fn->module = p->mod;
            $$->u.fn = fn;
        }
    | FN error block                { $$ = NULL; }
    | CAMERA field_block            { $$ = field_item(p, I_CAMERA, $1.loc, $2); }
    | LIGHT field_block             { $$ = field_item(p, I_LIGHT, $1.loc, $2); }
    | RENDER field_block            { $$ = field_item(p, I_RENDER, $1.loc, $2); }
    | SCENE expr ";"
        {
            $$ = ast_item(A, I_SCENE, $1.loc);
            $$->u.scene = $2;
        }
    ;

opt_type
    : %empty                        { $$ = T_VOID; }
    | ":" type                      { $$ = $2; }
    ;

opt_ret
    : %empty                        { $$ = T_VOID; }
    | "->" type                     { $$ = $2; }
    ;

/* type := 'float' | 'int' | 'bool' | 'vec2' | 'vec3' | 'vec4' | 'mat2' | 'mat3' | 'shape' */
type
    : "float"                       { $$ = T_FLOAT; }
    | "int"                         { $$ = T_INT; }
    | "bool"                        { $$ = T_BOOL; }
    | "vec2"                        { $$ = T_VEC2; }
    | "vec3"                        { $$ = T_VEC3; }
    | "vec4"                        { $$ = T_VEC4; }
    | "mat2"                        { $$ = T_MAT2; }
    | "mat3"                        { $$ = T_MAT3; }
    | "shape"                       { $$ = T_SHAPE; }
    ;

opt_params
    : %empty                        { $$ = (ParamList){0}; }
    | params
    ;

params
    : param                         { $$ = (ParamList){0}; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $1); }
    | params "," param              { $$ = $1; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $3); }
    ;

/* param := IDENT ':' type */
param
    : IDENT ":" type                { $$ = (Param){.name = $1.text, .loc = $1.loc, .type = $3}; }
    ;

/* '{' field* '}' of camera/light/render and of records */
field_block
    : "{" fields "}"                { $$ = $2; }
    | "{" fields error "}"          { $$ = $2; }
    ;

fields
    : %empty                        { $$ = (FieldList){0}; }
    | fields field                  { $$ = $1; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $2); }
    | fields error ";"              { $$ = $1; }
    ;

/* field := IDENT ':' expr ';' */
field
    : IDENT ":" expr ";"            { $$ = (Field){.name = $1.text, .loc = $1.loc, .value = $3}; }
    ;

/* block := '{' stmt* '}' */
block
    : "{" stmts "}"                 { $$ = block_stmt(p, $1.loc, $2, $3.loc); }
    | "{" stmts error "}"           { $$ = block_stmt(p, $1.loc, $2, $4.loc); }
    ;

stmts
    : %empty                        { $$ = (StmtList){0}; }
    | stmts stmt                    { $$ = $1; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $2); }
    | stmts error ";"               { $$ = $1; }
    | stmts error block             { $$ = $1; }
    ;

/* stmt := ('let' | 'var') IDENT (':' type)? '=' expr ';' | lvalue op expr ';'
 *       | if-stmt | 'for' IDENT 'in' expr '..' expr block
 *       | 'break' ';' | 'continue' ';' | 'return' expr ';' | expr ';' */
stmt
    : LET IDENT opt_type "=" expr ";"   { $$ = let_stmt(p, S_LET, $1.loc, $2, $3, $5); }
    | VAR IDENT opt_type "=" expr ";"   { $$ = let_stmt(p, S_VAR, $1.loc, $2, $3, $5); }
    | postfix assign_op expr ";"        { $$ = assign_stmt(p, $1, $2, @2, $3); }
    | if_stmt
    | FOR IDENT IN expr ".." expr block
        {
            $$ = ast_stmt(A, S_FOR, $1.loc);
            $$->u.for_.var = $2.text;
            $$->u.for_.var_loc = $2.loc;
            $$->u.for_.lo = $4;
            $$->u.for_.hi = $6;
            $$->u.for_.body = $7;
        }
    | BREAK ";"                         { $$ = ast_stmt(A, S_BREAK, $1.loc); }
    | CONTINUE ";"                      { $$ = ast_stmt(A, S_CONTINUE, $1.loc); }
    | RETURN expr ";"                   { $$ = ast_stmt(A, S_RETURN, $1.loc); $$->u.ret = $2; }
    | expr ";"                          { $$ = ast_stmt(A, S_EXPR, @1); $$->u.expr = $1; }
    ;

assign_op
    : "="                           { $$ = '='; }
    | "+="                          { $$ = '+'; }
    | "-="                          { $$ = '-'; }
    | "*="                          { $$ = '*'; }
    | "/="                          { $$ = '/'; }
    ;

/* if-stmt := 'if' expr block ('else' (block | if-stmt))? */
if_stmt
    : IF expr block
        {
            $$ = ast_stmt(A, S_IF, $1.loc);
            $$->u.if_.cond = $2;
            $$->u.if_.then = $3;
        }
    | IF expr block ELSE block
        {
            $$ = ast_stmt(A, S_IF, $1.loc);
            $$->u.if_.cond = $2;
            $$->u.if_.then = $3;
            $$->u.if_.els = $5;
        }
    | IF expr block ELSE if_stmt
        {
            $$ = ast_stmt(A, S_IF, $1.loc);
            $$->u.if_.cond = $2;
            $$->u.if_.then = $3;
            $$->u.if_.els = $5;
        }
    ;

expr
    : ternary
    ;

/* ternary := or ('?' expr ':' ternary)? */
ternary
    : or_expr
    | or_expr "?" expr ":" ternary
        {
            $$ = ast_expr(A, E_TERNARY, $2.loc);
            $$->u.ternary.cond = $1;
            $$->u.ternary.a = $3;
            $$->u.ternary.b = $5;
        }
    ;

/* or := and ('||' and)* */
or_expr
    : and_expr
    | or_expr "||" and_expr         { $$ = binary(p, OP_OR, $2.loc, $1, $3); }
    ;

/* and := union ('&&' union)* */
and_expr
    : union_expr
    | and_expr "&&" union_expr      { $$ = binary(p, OP_AND, $2.loc, $1, $3); }
    ;

/* union := inter ('|' inter)* */
union_expr
    : inter_expr
    | union_expr "|" inter_expr     { $$ = binary(p, OP_UNION, $2.loc, $1, $3); }
    ;

/* inter := cmp ('&' cmp)* */
inter_expr
    : cmp_expr
    | inter_expr "&" cmp_expr       { $$ = binary(p, OP_INTERSECT, $2.loc, $1, $3); }
    ;

/* cmp := add (('==' | '!=' | '<' | '<=' | '>' | '>=') add)? */
cmp_expr
    : add_expr
    | add_expr cmp_op add_expr      { $$ = binary(p, $2, @2, $1, $3); }
    ;

cmp_op
    : "=="                          { $$ = OP_EQ; }
    | "!="                          { $$ = OP_NE; }
    | "<"                           { $$ = OP_LT; }
    | "<="                          { $$ = OP_LE; }
    | ">"                           { $$ = OP_GT; }
    | ">="                          { $$ = OP_GE; }
    ;

/* add := mul (('+' | '-') mul)* */
add_expr
    : mul_expr
    | add_expr "+" mul_expr         { $$ = binary(p, OP_ADD, $2.loc, $1, $3); }
    | add_expr "-" mul_expr         { $$ = binary(p, OP_SUB, $2.loc, $1, $3); }
    ;

/* mul := unary (('*' | '/') unary)* */
mul_expr
    : unary
    | mul_expr "*" unary            { $$ = binary(p, OP_MUL, $2.loc, $1, $3); }
    | mul_expr "/" unary            { $$ = binary(p, OP_DIV, $2.loc, $1, $3); }
    ;

/* unary := ('-' | '!') unary | postfix */
unary
    : "-" unary                     { $$ = unary_op(p, OP_NEG, $1.loc, $2); }
    | "!" unary                     { $$ = unary_op(p, OP_NOT, $1.loc, $2); }
    | postfix
    ;

/* postfix := primary ('(' args? ')' | '.' IDENT | '.' IDENT '(' args? ')' | '[' expr ']')*
 * x.f(a) is built as the call f(x, a) with method = true. */
postfix
    : primary
    | postfix "(" opt_args ")"      { $$ = call(p, $1, $3, $4.loc); }
    | postfix "." IDENT
        {
            $$ = ast_expr(A, E_MEMBER, @1);
            $$->u.member.obj = $1;
            $$->u.member.name = $3.text;
            $$->u.member.name_loc = $3.loc;
        }
    | postfix "[" expr "]"
        {
            $$ = ast_expr(A, E_INDEX, @1);
            $$->u.index.obj = $1;
            $$->u.index.index = $3;
        }
    ;

opt_args
    : %empty                        { $$ = (ExprList){0}; }
    | args
    ;

args
    : expr                          { $$ = (ExprList){0}; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $1); }
    | args "," expr                 { $$ = $1; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $3); }
    ;

/* primary := NUMBER | 'true' | 'false' | STRING | IDENT | '(' expr ')'
 *          | '[' expr (',' expr)* ']' | 'sdf' '(' IDENT ')' block | '{' field* '}' */
primary
    : NUMBER
        {
            $$ = ast_expr(A, E_NUMBER, $1.loc);
            $$->u.num.value = $1.num;
            $$->u.num.is_int = $1.is_int;
            $$->u.num.text = $1.text;
        }
    | "true"                        { $$ = ast_expr(A, E_BOOL, $1.loc); $$->u.boolean = true; }
    | "false"                       { $$ = ast_expr(A, E_BOOL, $1.loc); $$->u.boolean = false; }
    | STRING                        { $$ = ast_expr(A, E_STRING, $1.loc); $$->u.str = $1.text; }
    | IDENT                         { $$ = name_expr(p, $1.loc, $1.text); }
    | type_kw                       { $$ = name_expr(p, $1.loc, arena_strndup(A, $1.start, (size_t)$1.len)); }
    | "(" expr ")"                  { $$ = $2; }
    | "[" args "]"
        {
            $$ = ast_expr(A, E_VECTOR, $1.loc);
            $$->u.vec.items = $2.items;
            $$->u.vec.n = $2.n;
            if ($2.n < 2 || $2.n > 4)
                diag_error(p->diag, $1.loc, "a vector literal has 2 to 4 items, not %d", $2.n);
        }
    | SDF "(" IDENT ")" block
        {
            $$ = ast_expr(A, E_SDF, $1.loc);
            $$->u.sdf.param = $3.text;
            $$->u.sdf.param_loc = $3.loc;
            $$->u.sdf.body = $5;
        }
    | record
    ;

/* a type name used as a conversion: float(i), vec3(1, 2, 3) */
type_kw
    : "float" | "int" | "bool" | "vec2" | "vec3" | "vec4" | "mat2" | "mat3" | "shape"
    ;

record
    : field_block
        {
            $$ = ast_expr(A, E_RECORD, @1);
            $$->u.record.fields = $1.items;
            $$->u.record.n = $1.n;
        }
    ;

%%

/* ---- tree building ---- */

static Expr *binary(Parser *p, int op, SrcLoc loc, Expr *a, Expr *b)
{
    Expr *e = ast_expr(A, E_BINARY, loc);
    e->u.binary.op = op;
    e->u.binary.a = a;
    e->u.binary.b = b;
    return e;
}

static Expr *unary_op(Parser *p, int op, SrcLoc loc, Expr *a)
{
    Expr *e = ast_expr(A, E_UNARY, loc);
    e->u.unary.op = op;
    e->u.unary.a = a;
    return e;
}

static Expr *name_expr(Parser *p, SrcLoc loc, const char *id)
{
    Expr *e = ast_expr(A, E_NAME, loc);
    e->u.name.id = id;
    return e;
}

/* callee(args); obj.f(args) becomes f(obj, args) with method = true. */
static Expr *call(Parser *p, Expr *callee, ExprList args, SrcLoc close)
{
    Expr *e = ast_expr(A, E_CALL, callee->loc);
    e->u.call.close = close;
    if (callee->kind == E_MEMBER) {
        Expr *obj = callee->u.member.obj;
        Expr **items = arena_alloc(A, (size_t)(args.n + 1) * sizeof *items);
        items[0] = obj;
        for (int i = 0; i < args.n; i++)
            items[i + 1] = args.items[i];
        e->u.call.callee = name_expr(p, callee->u.member.name_loc, callee->u.member.name);
        e->u.call.args = items;
        e->u.call.nargs = args.n + 1;
        e->u.call.method = true;
    } else {
        e->u.call.callee = callee;
        e->u.call.args = args.items;
        e->u.call.nargs = args.n;
    }
    return e;
}

static Stmt *let_stmt(Parser *p, StmtKind kind, SrcLoc loc, Token name, Type decl, Expr *init)
{
    Stmt *s = ast_stmt(A, kind, loc);
    s->u.let.name = name.text;
    s->u.let.name_loc = name.loc;
    s->u.let.decl = decl;
    s->u.let.init = init;
    return s;
}

/* lvalue := IDENT | IDENT '.' IDENT */
static Stmt *assign_stmt(Parser *p, Expr *target, int op, SrcLoc loc, Expr *value)
{
    bool ok = target->kind == E_NAME ||
              (target->kind == E_MEMBER && target->u.member.obj->kind == E_NAME);
    if (!ok)
        diag_error(p->diag, target->loc,
                   "cannot assign to this expression (expected a name or a swizzle of one)");
    Stmt *s = ast_stmt(A, S_ASSIGN, loc);
    s->u.assign.target = target;
    s->u.assign.op = op;
    s->u.assign.value = value;
    return s;
}

static Stmt *block_stmt(Parser *p, SrcLoc open, StmtList list, SrcLoc close)
{
    Stmt *s = ast_stmt(A, S_BLOCK, open);
    s->u.block.items = list.items;
    s->u.block.n = list.n;
    s->u.block.close = close;
    return s;
}

static Item *field_item(Parser *p, ItemKind kind, SrcLoc loc, FieldList f)
{
    Item *it = ast_item(A, kind, loc);
    it->u.block.fields = f.items;
    it->u.block.n = f.n;
    return it;
}

/* ---- a bound on the depth of the tree ----
 * The later passes (sema, scene evaluation, GLSL) recurse over the tree.
 * Bison's stack bounds the nesting of brackets and right operands, but a
 * left-associative chain (1 + 1 + 1 ...) grows the tree without growing
 * that stack, and 12000 terms overflowed the C stack later on.  Every item
 * is checked after it is parsed: past MAX_TREE_DEPTH levels of
 * expressions and statements it is reported and dropped. */
enum { MAX_TREE_DEPTH = 1000 };

static const Expr *too_deep_expr(const Expr *e, int depth);

static const Expr *too_deep_stmt(const Stmt *s, int depth)
{
    if (!s)
        return NULL;
    if (depth > MAX_TREE_DEPTH)
        return NULL;            /* reported by the expression check below */
    const Expr *r = NULL;
    switch (s->kind) {
    case S_BLOCK:
        for (int i = 0; i < s->u.block.n && !r; i++)
            r = too_deep_stmt(s->u.block.items[i], depth + 1);
        break;
    case S_LET:
    case S_VAR:
        r = too_deep_expr(s->u.let.init, depth + 1);
        break;
    case S_ASSIGN:
        r = too_deep_expr(s->u.assign.target, depth + 1);
        if (!r)
            r = too_deep_expr(s->u.assign.value, depth + 1);
        break;
    case S_IF:
        r = too_deep_expr(s->u.if_.cond, depth + 1);
        if (!r)
            r = too_deep_stmt(s->u.if_.then, depth + 1);
        if (!r)
            r = too_deep_stmt(s->u.if_.els, depth + 1);
        break;
    case S_FOR:
        r = too_deep_expr(s->u.for_.lo, depth + 1);
        if (!r)
            r = too_deep_expr(s->u.for_.hi, depth + 1);
        if (!r)
            r = too_deep_stmt(s->u.for_.body, depth + 1);
        break;
    case S_RETURN:
        r = too_deep_expr(s->u.ret, depth + 1);
        break;
    case S_EXPR:
        r = too_deep_expr(s->u.expr, depth + 1);
        break;
    case S_BREAK:
    case S_CONTINUE:
        break;
    }
    return r;
}

/* The first expression found deeper than MAX_TREE_DEPTH below e, or NULL. */
static const Expr *too_deep_expr(const Expr *e, int depth)
{
    if (!e)
        return NULL;
    if (depth > MAX_TREE_DEPTH)
        return e;
    const Expr *r = NULL;
    switch (e->kind) {
    case E_VECTOR:
        for (int i = 0; i < e->u.vec.n && !r; i++)
            r = too_deep_expr(e->u.vec.items[i], depth + 1);
        break;
    case E_UNARY:
        r = too_deep_expr(e->u.unary.a, depth + 1);
        break;
    case E_BINARY:
        r = too_deep_expr(e->u.binary.a, depth + 1);
        if (!r)
            r = too_deep_expr(e->u.binary.b, depth + 1);
        break;
    case E_TERNARY:
        r = too_deep_expr(e->u.ternary.cond, depth + 1);
        if (!r)
            r = too_deep_expr(e->u.ternary.a, depth + 1);
        if (!r)
            r = too_deep_expr(e->u.ternary.b, depth + 1);
        break;
    case E_CALL:
        r = too_deep_expr(e->u.call.callee, depth + 1);
        for (int i = 0; i < e->u.call.nargs && !r; i++)
            r = too_deep_expr(e->u.call.args[i], depth + 1);
        break;
    case E_MEMBER:
        r = too_deep_expr(e->u.member.obj, depth + 1);
        break;
    case E_INDEX:
        r = too_deep_expr(e->u.index.obj, depth + 1);
        if (!r)
            r = too_deep_expr(e->u.index.index, depth + 1);
        break;
    case E_SDF:
        r = too_deep_stmt(e->u.sdf.body, depth + 1);
        if (!r && depth + 1 > MAX_TREE_DEPTH)
            r = e;
        break;
    case E_RECORD:
        for (int i = 0; i < e->u.record.n && !r; i++)
            r = too_deep_expr(e->u.record.fields[i].value, depth + 1);
        break;
    case E_NUMBER:
    case E_BOOL:
    case E_STRING:
    case E_NAME:
        break;
    }
    return r;
}

/* false (reported) when the item's tree is deeper than MAX_TREE_DEPTH. */
static bool depth_ok(Parser *p, const Item *it)
{
    const Expr *deep = NULL;
    switch (it->kind) {
    case I_LET:
        deep = too_deep_expr(it->u.let.init, 1);
        break;
    case I_FN:
        deep = too_deep_stmt(it->u.fn->body, 1);
        break;
    case I_CAMERA:
    case I_LIGHT:
    case I_RENDER:
        for (int i = 0; i < it->u.block.n && !deep; i++)
            deep = too_deep_expr(it->u.block.fields[i].value, 1);
        break;
    case I_SCENE:
        deep = too_deep_expr(it->u.scene, 1);
        break;
    case I_IMPORT:
        break;
    }
    if (!deep)
        return true;
    p->syntax_errors++;
    diag_error(p->diag, deep->loc, "nested more than %d levels deep (split it with let or functions)",
               MAX_TREE_DEPTH);
    return false;
}

static bool repl_expr_too_deep(Parser *p, const Expr *e)
{
    const Expr *deep = too_deep_expr(e, 1);
    if (!deep)
        return false;
    p->syntax_errors++;
    diag_error(p->diag, deep->loc, "nested more than %d levels deep (split it with let or functions)",
               MAX_TREE_DEPTH);
    return true;
}

static void push_item(Parser *p, Item *it)
{
    if (it && depth_ok(p, it))
        ARRAY_PUSH(A, p->items, p->nitems, p->capitems, it);
}

/* ---- tokens in, errors out ---- */

static int yylex(YYSTYPE *lval, YYLTYPE *lloc, Parser *p)
{
    if (p->start) {
        int k = p->start;
        p->start = 0;
        *lloc = (SrcLoc){p->lx.path, 1, 1};
        memset(&lval->tok, 0, sizeof lval->tok);
        return k;
    }
    Token t;
    p->lx.quiet_unmatched = p->recovering;
    p->prev_end = p->lx.end;
    int k = lexer_next(&p->lx, &t);
    if (k == TK_YYerror)
        p->recovering = true;
    if (k == 0 && p->repl && !p->semi_sent && p->last_kind != TK_SEMI) {
        /* REPL: `let x = 1` and `1 + 2` need no final ';' */
        p->semi_sent = true;
        k = t.kind = TK_SEMI;
    }
    p->prev_ident = p->last_kind == TK_IDENT ? p->look.text : NULL;
    p->look = t;
    p->last_kind = k;
    lval->tok = t;
    *lloc = t.loc;
    return k;
}

/* Only bison's own failures come here: its stack is full (YYMAXDEPTH). */
static void yyerror(YYLTYPE *loc, Parser *p, const char *msg)
{
    p->syntax_errors++;
    if (strcmp(msg, "memory exhausted") == 0)
        diag_error(p->diag, *loc, "nested too deeply for the parser (stopped here)");
    else
        diag_error(p->diag, *loc, "%s", msg);
}

static bool expects(const yysymbol_kind_t *exp, int n, yysymbol_kind_t k)
{
    for (int i = 0; i < n; i++)
        if (exp[i] == k)
            return true;
    return false;
}

/* How a token is named in a message: ';' 'scene' identifier number ... */
static const char *symbol_text(yysymbol_kind_t k, char *buf, size_t size)
{
    if (k == YYSYMBOL_YYEOF)
        return "end of file";
    if (k == YYSYMBOL_IDENT || k == YYSYMBOL_NUMBER || k == YYSYMBOL_STRING || k >= YYNTOKENS)
        return yysymbol_name(k);
    snprintf(buf, size, "'%s'", yysymbol_name(k));
    return buf;
}

static void found_text(const Parser *p, yysymbol_kind_t k, char *buf, size_t size)
{
    const Token *t = &p->look;
    char tmp[64];
    if (k == YYSYMBOL_YYEOF)
        snprintf(buf, size, "%s", p->repl ? "end of input" : "end of file");
    else if (k == YYSYMBOL_SEMI && p->repl && t->len == 0)
        snprintf(buf, size, "end of input");
    else if (k == YYSYMBOL_IDENT)
        snprintf(buf, size, "identifier '%.40s'", t->text);
    else if (k == YYSYMBOL_NUMBER)
        snprintf(buf, size, "number '%.40s'", t->text);
    else if (k == YYSYMBOL_STRING)
        snprintf(buf, size, "string \"%.40s\"", t->text);
    else
        snprintf(buf, size, "%s", symbol_text(k, tmp, sizeof tmp));
}

static bool is_keyword(yysymbol_kind_t k)
{
    const char *name = yysymbol_name(k);
    return k >= YYSYMBOL_IMPORT && k < YYNTOKENS && name[0] >= 'a' && name[0] <= 'z';
}

static bool is_closer(yysymbol_kind_t k)
{
    return k == YYSYMBOL_RPAREN || k == YYSYMBOL_RBRACKET || k == YYSYMBOL_RBRACE;
}

/* The symbols on the parser's stack, innermost first, skipping finished
 * bracketed groups: enough to tell which construct an error is in. */
static yysymbol_kind_t stack_symbol(const yypcontext_t *ctx, int depth)
{
    const yy_state_t *s = ctx->yyssp;
    for (int i = 0; i < depth; i++, s--)
        if (*s == 0)
            return YYSYMBOL_YYEMPTY;
    return *s == 0 ? YYSYMBOL_YYEMPTY : YY_ACCESSING_SYMBOL(*s);
}

/* What a ';' would end: "let binding", "return value", ... */
static const char *semicolon_context(const yypcontext_t *ctx)
{
    int nest = 0;
    for (int i = 0;; i++) {
        yysymbol_kind_t k = stack_symbol(ctx, i);
        if (k == YYSYMBOL_YYEMPTY)
            return "expression";
        if (is_closer(k)) {
            nest++;
            continue;
        }
        if (k == YYSYMBOL_LPAREN || k == YYSYMBOL_LBRACKET || k == YYSYMBOL_LBRACE) {
            if (nest > 0) {
                nest--;
                continue;
            }
            return "expression";
        }
        if (nest > 0)
            continue;
        switch (k) {
        case YYSYMBOL_LET: return "let binding";
        case YYSYMBOL_VAR: return "var binding";
        case YYSYMBOL_RETURN: return "return value";
        case YYSYMBOL_IMPORT: return "import";
        case YYSYMBOL_SCENE: return "scene expression";
        case YYSYMBOL_BREAK: return "'break'";
        case YYSYMBOL_CONTINUE: return "'continue'";
        case YYSYMBOL_assign_op: return "assignment";
        case YYSYMBOL_COLON:
            if (stack_symbol(ctx, i + 1) == YYSYMBOL_IDENT)
                return "field value";
            break;
        case YYSYMBOL_stmts:
        case YYSYMBOL_program:
        case YYSYMBOL_fields:
            return "expression";
        default:
            break;
        }
    }
}

/* What a '{' would open: "after the if condition", ... */
static const char *brace_context(const yypcontext_t *ctx)
{
    int nest = 0;
    for (int i = 0;; i++) {
        yysymbol_kind_t k = stack_symbol(ctx, i);
        if (k == YYSYMBOL_YYEMPTY)
            return "";
        if (is_closer(k))
            nest++;
        else if (k == YYSYMBOL_LPAREN || k == YYSYMBOL_LBRACKET || k == YYSYMBOL_LBRACE) {
            if (nest == 0)
                return "";
            nest--;
        } else if (nest == 0) {
            switch (k) {
            case YYSYMBOL_IF: return " after the if condition";
            case YYSYMBOL_FOR: return " after the for range";
            case YYSYMBOL_ELSE: return " after 'else'";
            case YYSYMBOL_SDF: return " to start the sdf body";
            case YYSYMBOL_FN: return " to start the function body";
            case YYSYMBOL_CAMERA: return " after 'camera'";
            case YYSYMBOL_LIGHT: return " after 'light'";
            case YYSYMBOL_RENDER: return " after 'render'";
            case YYSYMBOL_stmts:
            case YYSYMBOL_program:
                return "";
            default:
                break;
            }
        }
    }
}

static bool is_comparison(yysymbol_kind_t k)
{
    return k == YYSYMBOL_LT || k == YYSYMBOL_GT || k == YYSYMBOL_LE || k == YYSYMBOL_GE ||
           k == YYSYMBOL_EQ || k == YYSYMBOL_NE;
}

static int yyreport_syntax_error(const yypcontext_t *ctx, Parser *p)
{
    enum { MAX = YYNTOKENS };
    yysymbol_kind_t exp[MAX];
    int n = yypcontext_expected_tokens(ctx, exp, MAX);
    if (n < 0)
        n = 0;
    yysymbol_kind_t look = yypcontext_token(ctx);
    SrcLoc loc = *yypcontext_location(ctx);
    char found[128], a[64], b[64];
    found_text(p, look, found, sizeof found);
    p->syntax_errors++;
    p->recovering = true;

    const Lexer *lx = &p->lx;
    if (lx->has_before) {
        Opener op = lx->before;
        yysymbol_kind_t closer = op.ch == '(' ? YYSYMBOL_RPAREN
                               : op.ch == '[' ? YYSYMBOL_RBRACKET : YYSYMBOL_RBRACE;
        if (expects(exp, n, closer)) {
            bool misplaced = look != YYSYMBOL_YYEOF && !is_closer(look) && !is_keyword(look);
            if (op.ch == '{' && misplaced && expects(exp, n, YYSYMBOL_IDENT) &&
                !expects(exp, n, YYSYMBOL_NUMBER)) {
                diag_error(p->diag, loc, "expected field name or '}', found %s", found);
                return 0;
            }
            char close = op.ch == '(' ? ')' : op.ch == '[' ? ']' : '}';
            if (look == YYSYMBOL_ELSE && op.ch == '{') {
                diag_error(p->diag, loc, "'else' without an 'if' before it");
                return 0;
            }
            bool operand = look == YYSYMBOL_IDENT || look == YYSYMBOL_NUMBER ||
                           look == YYSYMBOL_STRING || look == YYSYMBOL_TRUE ||
                           look == YYSYMBOL_FALSE || look == YYSYMBOL_SDF;
            diag_error(p->diag, loc, "expected %s'%c' to close '%c' at %d:%d, found %s",
                       operand && expects(exp, n, YYSYMBOL_COMMA) ? "',' or " : "",
                       close, op.ch, op.loc.line, op.loc.col, found);
            return 0;
        }
    }
    yysymbol_kind_t top = stack_symbol(ctx, 0);
    if (is_comparison(look) && stack_symbol(ctx, 1) == YYSYMBOL_cmp_op) {
        diag_error(p->diag, loc, "comparisons do not chain (use '&&' between two of them), found %s",
                   found);
    } else if (n == 1 && exp[0] == YYSYMBOL_COLON && top == YYSYMBOL_IDENT) {
        yysymbol_kind_t below = stack_symbol(ctx, 1);
        const char *what = below == YYSYMBOL_LPAREN || below == YYSYMBOL_COMMA ? "parameter name"
                                                                               : "field name";
        diag_error(p->diag, loc, "expected ':' after %s '%s', found %s", what,
                   p->prev_ident ? p->prev_ident : "?", found);
    } else if (expects(exp, n, YYSYMBOL_SEMI)) {
        /* where the ';' goes: right after the token before, as GCC says */
        diag_error(p->diag, p->prev_end, "expected ';' after %s, found %s", semicolon_context(ctx),
                   found);
    } else if (expects(exp, n, YYSYMBOL_LET) && expects(exp, n, YYSYMBOL_FN)) {
        diag_error(p->diag, loc,
                   "expected an item (import, let, fn, camera, light, render or scene)%s, found %s",
                   p->repl ? " or an expression" : "", found);
    } else if (expects(exp, n, YYSYMBOL_NUMBER)) {
        diag_error(p->diag, loc, "expected expression, found %s", found);
    } else if (expects(exp, n, YYSYMBOL_IDENT) && n == 1) {
        const char *what = top == YYSYMBOL_LET || top == YYSYMBOL_VAR ? "name"
                         : top == YYSYMBOL_FN ? "function name"
                         : top == YYSYMBOL_FOR ? "loop variable name"
                         : top == YYSYMBOL_DOT ? "swizzle or method name"
                         : top == YYSYMBOL_COMMA || top == YYSYMBOL_LPAREN ? "parameter name"
                         : "name";
        diag_error(p->diag, loc, "expected %s after %s, found %s", what,
                   symbol_text(top, a, sizeof a), found);
    } else if (expects(exp, n, YYSYMBOL_TY_FLOAT) && !expects(exp, n, YYSYMBOL_NUMBER)) {
        diag_error(p->diag, loc, "expected type after %s, found %s",
                   symbol_text(top, a, sizeof a), found);
    } else if (expects(exp, n, YYSYMBOL_ARROW) && expects(exp, n, YYSYMBOL_LBRACE)) {
        diag_error(p->diag, loc, "expected '->' or '{' after the parameter list, found %s", found);
    } else if (expects(exp, n, YYSYMBOL_LBRACE) && (n > 2 || !expects(exp, n, YYSYMBOL_ARROW))) {
        /* after an if condition, a for range: the operators are possible too */
        diag_error(p->diag, loc, "expected '{'%s, found %s", brace_context(ctx), found);
    } else if (n == 1 && top == YYSYMBOL_IDENT && p->prev_ident) {
        diag_error(p->diag, loc, "expected %s after '%s', found %s",
                   symbol_text(exp[0], a, sizeof a), p->prev_ident, found);
    } else if (n == 1) {
        diag_error(p->diag, loc, "expected %s, found %s", symbol_text(exp[0], a, sizeof a), found);
    } else if (n == 2) {
        diag_error(p->diag, loc, "expected %s or %s, found %s", symbol_text(exp[0], a, sizeof a),
                   symbol_text(exp[1], b, sizeof b), found);
    } else {
        diag_error(p->diag, loc, "unexpected %s", found);
    }
    return 0;
}

/* ---- entries ---- */

static void parser_init(Parser *p, Arena *arena, DiagCtx *diag, const char *path,
                        const char *text, int start)
{
    memset(p, 0, sizeof *p);
    p->arena = arena;
    p->diag = diag;
    p->start = start;
    lexer_init(&p->lx, arena, diag, path, text);
}

Module *parse_module(Arena *arena, DiagCtx *diag, const char *path, const char *text)
{
    Parser p;
    parser_init(&p, arena, diag, path, text, TK_START_MODULE);
    diag_add_source(diag, path, text);
    Module *mod = arena_alloc(arena, sizeof *mod);
    mod->path = path;
    mod->text = text;
    p.mod = mod;
    yyparse(&p);
    mod->items = p.items;
    mod->nitems = p.nitems;
    return mod;
}

/* The REPL's pre-scan, without reporting: unfinished input ends inside an
 * open bracket, a comment or a string, with no closer unmatched. */
typedef enum { INPUT_NORMAL, INPUT_UNFINISHED, INPUT_EMPTY } InputShape;

static InputShape input_shape(Arena *arena, const char *text)
{
    Lexer lx;
    lexer_init(&lx, arena, NULL, "", text);
    Token t;
    int tokens = 0;
    while (lexer_next(&lx, &t) != 0)
        tokens++;
    if ((lx.nopen > 0 || lx.unterminated) && !lx.unmatched)
        return INPUT_UNFINISHED;
    return tokens == 0 && lx.errors == 0 ? INPUT_EMPTY : INPUT_NORMAL;
}

bool parse_repl_input(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                      ReplInput *out, bool *incomplete)
{
    memset(out, 0, sizeof *out);
    *incomplete = false;
    InputShape shape = input_shape(arena, text);
    if (shape == INPUT_UNFINISHED)
        *incomplete = true;
    if (shape != INPUT_NORMAL)
        return false;               /* nothing to say: more lines, or only comments */
    diag_add_source(diag, path, text);
    int before = diag_error_count(diag);
    Parser p;
    parser_init(&p, arena, diag, path, text, TK_START_REPL);
    p.repl = true;
    Module *mod = arena_alloc(arena, sizeof *mod);
    mod->path = path;
    mod->text = text;
    p.mod = mod;
    p.repl_out = out;
    int rc = yyparse(&p);
    if (rc != 0 || diag_error_count(diag) > before) {
        if (diag_error_count(diag) == before)
            diag_error(diag, (SrcLoc){path, 1, 1}, "cannot parse this input");
        memset(out, 0, sizeof *out);
        return false;
    }
    if (out->item && out->item->kind == I_FN)
        out->item->u.fn->module = mod;
    return out->item || out->expr;
}
