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
/* A symbol's location: where it starts, and the source bytes it spans
 * (for the messages that quote what was written). */
typedef struct Span { SrcLoc loc; const char *start, *end; } Span;
/* A part of a C-style for header: `int i = A`, `i < B` or `i++`.  var is
 * NULL when the part is not of the simple form; up: the step adds 1. */
typedef struct CForPart { const char *var; int op; Expr *value; Span span; bool up; } CForPart;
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
    SrcLoc prev_loc, prev_end;  /* where the token before it starts and ends */
    const char *prev_ident;     /* the identifier read before it, if it was one */
    Item **items;
    int nitems, capitems;
    ReplInput *repl_out;
    int syntax_errors;
    bool recovering;            /* from an error until 3 tokens are shifted */
};

/* A nonterminal starts where its first symbol does and spans up to the
 * end of its last one (an empty one: from the end of the symbol before).  Run at every
 * reduction, it also tells the lexer whether the parser is still
 * recovering from an error (bison's YYRECOVERING, 3 tokens after it):
 * meanwhile a closer with no opener is a consequence, not news. */
#define YYLLOC_DEFAULT(Cur, Rhs, N)                                          \
    do {                                                                     \
        if (N) {                                                             \
            (Cur) = YYRHSLOC(Rhs, 1);                                        \
            (Cur).end = YYRHSLOC(Rhs, N).end;                                \
        } else {                                                             \
            (Cur).loc = YYRHSLOC(Rhs, 0).loc;                                \
            (Cur).start = (Cur).end = YYRHSLOC(Rhs, 0).end;                  \
        }                                                                    \
        p->recovering = YYRECOVERING();                                      \
    } while (0)

static int yylex(YYSTYPE *lval, YYLTYPE *lloc, Parser *p);
static void yyerror(YYLTYPE *loc, Parser *p, const char *msg);

static Expr *binary(Parser *p, int op, SrcLoc loc, Expr *a, Expr *b);
static Expr *unary_op(Parser *p, int op, SrcLoc loc, Expr *a);
static Expr *call(Parser *p, Expr *callee, ExprList args, SrcLoc close);
static Expr *name_expr(Parser *p, SrcLoc loc, const char *id);
static Stmt *let_stmt(Parser *p, StmtKind kind, SrcLoc loc, Token name, Type decl, Expr *init);
static Item *glsl_let_item(Parser *p, Token name, Type decl, Expr *init);
static Item *glsl_fn(Parser *p, SrcLoc at, Type ret, Token name, ParamList params, Stmt *body);
static Stmt *assign_stmt(Parser *p, Expr *target, int op, SrcLoc loc, Expr *value);
static Stmt *block_stmt(Parser *p, SrcLoc open, StmtList list, SrcLoc close);
static Expr *glsl_decl(Parser *p, SrcLoc at, Token name, Type type, Expr *init, Span init_at,
                       bool can_var);
static Stmt *c_for(Parser *p, Token open, CForPart init, CForPart cond, CForPart step, Stmt *body);
static CForPart c_for_cond(Expr *a, Span as, int op, Expr *b, Span bs);
static CForPart c_for_step(Token var, int op, Expr *by);
static Stmt *call_then_block(Parser *p, Expr *e, Span at, Stmt *block);
static Expr *percent(Parser *p, Expr *a, Span as, Token op, Expr *b, Span bs);
static Stmt *percent_assign(Parser *p, Expr *target, Span ts, Token op, Expr *value, Span vs);
static Expr *step_op(Parser *p, Expr *e, Span es, Token op);
static Stmt *expr_stmt(Parser *p, Expr *e, Span at);
static Item *field_item(Parser *p, ItemKind kind, SrcLoc loc, FieldList f);
static void push_item(Parser *p, Item *it);
static bool depth_ok(Parser *p, const Item *it);
static bool repl_expr_too_deep(Parser *p, const Expr *e);

#define A (p->arena)
}

%define api.pure full
%define api.token.prefix {TK_}
%define api.location.type {Span}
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
    CForPart cpart;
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
/* not sdfc's, read to say what to write instead (C and GLSL habits) */
%token <tok> PERCENT "%" PERCENT_ASSIGN "%=" INCR "++" DECR "--"

%type <item> item
%type <stmt> block stmt if_stmt
%type <stmts> stmts
%type <expr> expr ternary or_expr and_expr union_expr inter_expr cmp_expr add_expr
%type <expr> mul_expr unary postfix primary record
%type <exprs> args opt_args
%type <fields> fields field_block
%type <field> field
%type <params> params opt_params glsl_params opt_glsl_params
%type <param> param glsl_param
%type <type> type opt_type opt_ret
%type <op> cmp_op assign_op
%type <tok> type_kw
%type <cpart> c_init c_cond c_step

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
    /* GLSL's `float k = 2.0;`, `const float k = 2.0;`, `float k;` */
    | type IDENT "=" expr ";"
        { $$ = glsl_let_item(p, $2, $1, glsl_decl(p, @1.loc, $2, $1, $4, @4, false)); }
    | IDENT type IDENT "=" expr ";"
        { $$ = glsl_let_item(p, $3, $2, glsl_decl(p, @1.loc, $3, $2, $5, @5, false)); }
    | type IDENT ";"
        { $$ = glsl_let_item(p, $2, $1, glsl_decl(p, @1.loc, $2, $1, NULL, @2, false)); }
    | IDENT type IDENT ";"
        { $$ = glsl_let_item(p, $3, $2, glsl_decl(p, @1.loc, $3, $2, NULL, @3, false)); }
    /* GLSL's `float f(vec3 p) { ... }` */
    | type IDENT "(" opt_glsl_params ")" block  { $$ = glsl_fn(p, @1.loc, $1, $2, $4, $6); }
    ;

opt_glsl_params
    : %empty                        { $$ = (ParamList){0}; }
    | glsl_params
    ;

glsl_params
    : glsl_param                    { $$ = (ParamList){0}; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $1); }
    | glsl_params "," glsl_param    { $$ = $1; ARRAY_PUSH(A, $$.items, $$.n, $$.cap, $3); }
    ;

/* type IDENT, after GLSL's in, out, inout or const */
glsl_param
    : type IDENT                    { $$ = (Param){.name = $2.text, .loc = $2.loc, .type = $1}; }
    | IN type IDENT                 { $$ = (Param){.name = $3.text, .loc = $3.loc, .type = $2}; }
    | IDENT type IDENT              { $$ = (Param){.name = $3.text, .loc = $3.loc, .type = $2}; }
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
    | postfix assign_op expr ";"        { $$ = assign_stmt(p, $1, $2, @2.loc, $3); }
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
    | expr ";"                          { $$ = expr_stmt(p, $1, @1); }
    /* C and GLSL habits, each reported once with the sdfc form */
    | type IDENT "=" expr ";"
        { $$ = let_stmt(p, S_LET, @1.loc, $2, $1, glsl_decl(p, @1.loc, $2, $1, $4, @4, true)); }
    | IDENT type IDENT "=" expr ";"
        { $$ = let_stmt(p, S_LET, @1.loc, $3, $2, glsl_decl(p, @1.loc, $3, $2, $5, @5, false)); }
    | type IDENT ";"
        { $$ = let_stmt(p, S_VAR, @1.loc, $2, $1, glsl_decl(p, @1.loc, $2, $1, NULL, @2, true)); }
    | IDENT type IDENT ";"
        { $$ = let_stmt(p, S_VAR, @1.loc, $3, $2, glsl_decl(p, @1.loc, $3, $2, NULL, @3, true)); }
    | FOR "(" c_init ";" c_cond ";" c_step ")" block
        { $$ = c_for(p, $2, $3, $5, $7, $9); }
    | FOR "(" error ")" block           { $$ = $5; }
    | postfix block                     { $$ = call_then_block(p, $1, @1, $2); }
    | postfix "%=" expr ";"             { $$ = percent_assign(p, $1, @1, $2, $3, @3); }
    ;

/* C's for (init; cond; step), in the forms that say where a loop goes:
 * init := type? IDENT '=' expr, cond := add cmp_op add, step := IDENT '++' |
 * '++' IDENT | IDENT '--' | '-' '-' IDENT | IDENT assign_op expr; each may be
 * left out.  Any other header is a syntax error, reported as one. */
c_init
    : %empty                        { $$ = (CForPart){0}; }
    | type IDENT "=" expr           { $$ = (CForPart){.var = $2.text, .value = $4, .span = @4}; }
    | IDENT "=" expr                { $$ = (CForPart){.var = $1.text, .value = $3, .span = @3}; }
    ;

c_cond
    : %empty                        { $$ = (CForPart){0}; }
    | add_expr cmp_op add_expr      { $$ = c_for_cond($1, @1, $2, $3, @3); }
    ;

c_step
    : %empty                        { $$ = (CForPart){0}; }
    | IDENT "++"                    { $$ = c_for_step($1, '+', NULL); }
    | "++" IDENT                    { $$ = c_for_step($2, '+', NULL); }
    | IDENT "--"                    { $$ = c_for_step($1, '-', NULL); }
    | "-" "-" IDENT                 { $$ = c_for_step($3, '-', NULL); }
    | IDENT assign_op expr          { $$ = c_for_step($1, $2, $3); }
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
    | add_expr cmp_op add_expr      { $$ = binary(p, $2, @2.loc, $1, $3); }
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
    | mul_expr "%" unary            { $$ = percent(p, $1, @1, $2, $3, @3); }
    ;

/* unary := ('-' | '!') unary | postfix */
unary
    : "-" unary                     { $$ = unary_op(p, OP_NEG, $1.loc, $2); }
    | "!" unary                     { $$ = unary_op(p, OP_NOT, $1.loc, $2); }
    | "++" unary                    { $$ = step_op(p, $2, @2, $1); }
    | postfix
    ;

/* postfix := primary ('(' args? ')' | '.' IDENT | '.' IDENT '(' args? ')' | '[' expr ']')*
 * x.f(a) is built as the call f(x, a) with method = true. */
postfix
    : primary
    | postfix "(" opt_args ")"      { $$ = call(p, $1, $3, $4.loc); }
    | postfix "." IDENT
        {
            $$ = ast_expr(A, E_MEMBER, @1.loc);
            $$->u.member.obj = $1;
            $$->u.member.name = $3.text;
            $$->u.member.name_loc = $3.loc;
        }
    | postfix "[" expr "]"
        {
            $$ = ast_expr(A, E_INDEX, @1.loc);
            $$->u.index.obj = $1;
            $$->u.index.index = $3;
        }
    | postfix "++"                  { $$ = step_op(p, $1, @1, $2); }
    | postfix "--"                  { $$ = step_op(p, $1, @1, $2); }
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
            $$ = ast_expr(A, E_RECORD, @1.loc);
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

static Item *glsl_let_item(Parser *p, Token name, Type decl, Expr *init)
{
    Item *it = ast_item(A, I_LET, name.loc);
    it->u.let.name = name.text;
    it->u.let.name_loc = name.loc;
    it->u.let.decl = decl;
    it->u.let.init = init;
    return it;
}

/* ---- habits from C and GLSL ----
 * Each is read as far as it says what the user meant, reported once with
 * the sdfc form (quoting what was written, when it is short), and built as
 * that form so that the parse goes on without a second message. */

enum { QUOTE_MAX = 60 };        /* bytes of source quoted in a message */

/* The source text of a span on one line of at most QUOTE_MAX bytes, else
 * NULL. */
static const char *span_text(Parser *p, Span s)
{
    if (!s.start || !s.end || s.end < s.start || s.end - s.start > QUOTE_MAX ||
        memchr(s.start, '\n', (size_t)(s.end - s.start)))
        return NULL;
    return arena_strndup(A, s.start, (size_t)(s.end - s.start));
}

/* The bytes from a to the end of b when they are on one line, else 0. */
static int span_len(Span a, Span b)
{
    if (!a.start || !b.end || b.end <= a.start || memchr(a.start, '\n', (size_t)(b.end - a.start)))
        return 0;
    return (int)(b.end - a.start);
}

static Expr *zero(Parser *p, SrcLoc loc)
{
    Expr *e = ast_expr(A, E_NUMBER, loc);
    e->u.num.is_int = true;
    e->u.num.text = "0";
    return e;
}

static bool is_int_literal(const Expr *e)
{
    if (e->kind == E_UNARY && e->u.unary.op == OP_NEG)
        e = e->u.unary.a;
    return e->kind == E_NUMBER && e->u.num.is_int;
}

/* `vec3 q = abs(p);`, `const float k = 2.0;`, `float d;`: a declaration
 * with the type first.  sdfc declares with let (var for what changes
 * later), the type inferred; the value is required.  Returns the value of
 * the let or var the caller builds. */
static Expr *glsl_decl(Parser *p, SrcLoc at, Token name, Type type, Expr *init, Span init_at,
                       bool can_var)
{
    p->syntax_errors++;
    if (init) {
        const char *text = span_text(p, init_at);
        /* `float x = 1;` would make an int of x */
        bool keep_type = type == T_FLOAT && is_int_literal(init);
        diag_error(p->diag, at, "GLSL-style declaration: write `let %s%s = %s;`%s%s%s", name.text,
                   keep_type ? ": float" : "", text ? text : "...",
                   can_var ? " (or `var " : "", can_var ? name.text : "",
                   can_var ? "` to change it later)" : "");
        return init;
    }
    const char *value = type == T_FLOAT ? "0.0" : type == T_INT ? "0" : type == T_BOOL ? "false"
                      : type == T_VEC2 ? "vec2(0.0)" : type == T_VEC3 ? "vec3(0.0)"
                      : type == T_VEC4 ? "vec4(0.0)" : NULL;
    if (can_var && value)
        diag_error(p->diag, at,
                   "GLSL-style declaration: a variable starts with a value: write `var %s = %s;`",
                   name.text, value);
    else
        diag_error(p->diag, at, "GLSL-style declaration: write `let %s = ...;` with its value",
                   name.text);
    return zero(p, name.loc);
}

/* `float f(vec3 p) { ... }`: a function in GLSL's form.  sdfc writes
 * `fn f(p: vec3) -> float { ... }`; the function is built. */
static Item *glsl_fn(Parser *p, SrcLoc at, Type ret, Token name, ParamList params, Stmt *body)
{
    p->syntax_errors++;
    char list[160] = "";
    size_t len = 0;
    for (int i = 0; i < params.n && len < sizeof list; i++)
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%s: %s", i ? ", " : "",
                                params.items[i].name, type_name(params.items[i].type));
    if (len >= sizeof list)
        snprintf(list, sizeof list, "...");
    diag_error(p->diag, at, "GLSL-style function: write `fn %s(%s) -> %s { ... }`", name.text, list,
               type_name(ret));
    Item *it = ast_item(A, I_FN, name.loc);
    FnDecl *fn = arena_alloc(A, sizeof *fn);
    fn->name = name.text;
    fn->loc = name.loc;
    fn->params = params.items;
    fn->nparams = params.n;
    fn->ret = ret;
    fn->body = body;
    fn->module = p->mod;
    it->u.fn = fn;
    return it;
}

/* The condition of a C for, `i < B` (or `B > i`): which variable, up to
 * where. */
static CForPart c_for_cond(Expr *a, Span as, int op, Expr *b, Span bs)
{
    if (b->kind == E_NAME && (op == OP_GT || op == OP_GE))
        return (CForPart){.var = b->u.name.id, .op = op == OP_GT ? OP_LT : OP_LE, .value = a, .span = as};
    if (a->kind == E_NAME && (op == OP_LT || op == OP_LE || op == OP_NE))
        return (CForPart){.var = a->u.name.id, .op = op, .value = b, .span = bs};
    return (CForPart){0};
}

/* The step of a C for: i++, ++i, i += 1 and i = i + 1 count up by one. */
static CForPart c_for_step(Token var, int op, Expr *by)
{
    bool one = by && by->kind == E_NUMBER && by->u.num.is_int && by->u.num.value == 1;
    bool up = op == '+' && (!by || one);
    if (op == '=' && by && by->kind == E_BINARY && by->u.binary.op == OP_ADD) {
        Expr *x = by->u.binary.a, *k = by->u.binary.b;
        up = x->kind == E_NAME && strcmp(x->u.name.id, var.text) == 0 && k->kind == E_NUMBER &&
             k->u.num.is_int && k->u.num.value == 1;
    }
    return (CForPart){.var = var.text, .up = up};
}

/* for (int i = A; i < B; i++) { ... }: C's loop.  sdfc's is
 * `for i in A..B { ... }`; the message quotes A and B when the header
 * counts one variable up by one, and the loop is built from what there is. */
static Stmt *c_for(Parser *p, Token open, CForPart init, CForPart cond, CForPart step, Stmt *body)
{
    p->syntax_errors++;
    const char *var = init.var ? init.var : cond.var ? cond.var : step.var ? step.var : "i";
    bool simple = init.var && cond.var && step.var && step.up && strcmp(init.var, cond.var) == 0 &&
                  strcmp(init.var, step.var) == 0;
    const char *lo = simple ? span_text(p, init.span) : NULL;
    const char *hi = simple ? span_text(p, cond.span) : NULL;
    if (hi && cond.op == OP_LE) {
        /* i <= B runs to B + 1 */
        const Expr *b = cond.value;
        hi = b->kind == E_NUMBER && b->u.num.is_int
                 ? arena_printf(A, "%.0f", b->u.num.value + 1)
                 : arena_printf(A, "%s + 1", hi);
    }
    if (lo && hi)
        diag_error(p->diag, open.loc, "sdfc loops are `for %s in %s..%s { ... }` (end exclusive)",
                   var, lo, hi);
    else
        diag_error(p->diag, open.loc,
                   "sdfc loops are `for %s in A..B { ... }` (end exclusive, counting up by 1)", var);
    Stmt *s = ast_stmt(A, S_FOR, open.loc);
    s->u.for_.var = var;
    s->u.for_.var_loc = open.loc;
    s->u.for_.lo = init.value ? init.value : zero(p, open.loc);
    s->u.for_.hi = cond.value ? cond.value : s->u.for_.lo;
    s->u.for_.body = body;
    return s;
}

/* The comparison that is false exactly when cmp is true. */
static const char *negated_cmp(int op)
{
    switch (op) {
    case OP_LT: return ">=";
    case OP_LE: return ">";
    case OP_GT: return "<=";
    case OP_GE: return "<";
    case OP_EQ: return "!=";
    case OP_NE: return "==";
    default: return NULL;
    }
}

/* `while (c) { ... }` is a call of `while` followed by a block: there are
 * no while loops (GLSL ES 1.00 needs bounded loops), so the message writes
 * one as a bounded for with a break.  Any other call followed by a block
 * is a ';' left out. */
static Stmt *call_then_block(Parser *p, Expr *e, Span at, Stmt *block)
{
    p->syntax_errors++;
    Expr *callee = e->kind == E_CALL ? e->u.call.callee : NULL;
    if (!callee || e->u.call.method || callee->kind != E_NAME ||
        strcmp(callee->u.name.id, "while") != 0 || e->u.call.nargs != 1) {
        int len = span_len(at, at);
        SrcLoc end = len ? (SrcLoc){at.loc.file, at.loc.line, at.loc.col + len} : at.loc;
        diag_error(p->diag, end, "expected ';' after expression, found '{'");
        return block;
    }
    /* the condition: what is between the parentheses */
    const char *open = memchr(at.start, '(', (size_t)(at.end - at.start));
    Span cs = {at.loc, open ? open + 1 : NULL, at.end - 1};
    while (cs.start && cs.start < cs.end && (*cs.start == ' ' || *cs.start == '\t'))
        cs.start++;
    while (cs.start && cs.end > cs.start && (cs.end[-1] == ' ' || cs.end[-1] == '\t'))
        cs.end--;
    const char *c = span_text(p, cs);
    const char *stop = NULL;
    Expr *cond = e->u.call.args[0];
    /* a comparison is negated by its operator: d > 0.5 stops at d <= 0.5 */
    const char *neg = cond->kind == E_BINARY ? negated_cmp(cond->u.binary.op) : NULL;
    int off = c && !memchr(at.start, '\n', (size_t)(cs.start - at.start)) &&
                      cond->loc.line == at.loc.line
                  ? cond->loc.col - (at.loc.col + (int)(cs.start - at.start))
                  : -1;
    if (neg && off > 0 && off < (int)strlen(c)) {
        int oplen = strlen(ast_op_text(cond->u.binary.op)) > 1 ? 2 : 1;
        int lhs = off;
        while (lhs > 0 && c[lhs - 1] == ' ')
            lhs--;
        const char *rhs = c + off + oplen;
        while (*rhs == ' ')
            rhs++;
        stop = arena_printf(A, "%.*s %s %s", lhs, c, neg, rhs);
    } else if (c && cond->kind == E_UNARY && cond->u.unary.op == OP_NOT) {
        const char *operand = c + 1;        /* while (!done): stop at done */
        while (*operand == ' ')
            operand++;
        stop = operand;
    } else if (c) {
        bool plain = cond->kind == E_NAME || cond->kind == E_CALL || cond->kind == E_MEMBER ||
                     cond->kind == E_BOOL || cond->kind == E_INDEX;
        stop = arena_printf(A, plain ? "!%s" : "!(%s)", c);
    }
    diag_error(p->diag, callee->loc,
               "no while loops: use `for i in 0..N { if %s { break; } ... }` (N: the most steps it "
               "may take)",
               stop ? stop : "!(c)");
    return block;
}

/* a % b: C's remainder.  sdfc has GLSL's mod(a, b) = a - b floor(a / b). */
static Expr *percent(Parser *p, Expr *a, Span as, Token op, Expr *b, Span bs)
{
    p->syntax_errors++;
    diag_error(p->diag, op.loc, "no '%%' operator: use mod(a, b)");
    const char *ta = span_text(p, as), *tb = span_text(p, bs);
    int len = span_len(as, bs);
    if (ta && tb && len)
        diag_fixit(p->diag, as.loc, len, arena_printf(A, "mod(%s, %s)", ta, tb), NULL);
    Expr *e = ast_expr(A, E_CALL, a->loc);
    Expr **args = arena_alloc(A, 2 * sizeof *args);
    args[0] = a;
    args[1] = b;
    e->u.call.callee = name_expr(p, op.loc, "mod");
    e->u.call.args = args;
    e->u.call.nargs = 2;
    e->u.call.close = op.loc;
    return e;
}

/* x %= b: written x = mod(x, b). */
static Stmt *percent_assign(Parser *p, Expr *target, Span ts, Token op, Expr *value, Span vs)
{
    p->syntax_errors++;
    const char *tt = span_text(p, ts), *tv = span_text(p, vs);
    if (tt && tv)
        diag_error(p->diag, op.loc, "no '%%=' operator: write `%s = mod(%s, %s);`", tt, tt, tv);
    else
        diag_error(p->diag, op.loc, "no '%%=' operator: write `x = mod(x, b);`");
    return assign_stmt(p, target, '=', op.loc, value);
}

/* i++, ++i, i--: sdfc steps a var by a statement, i += 1. */
static Expr *step_op(Parser *p, Expr *e, Span es, Token op)
{
    p->syntax_errors++;
    const char *t = span_text(p, es);
    bool up = op.kind == TK_INCR;
    diag_error(p->diag, op.loc, "no '%s' operator: write `%s %s= 1`", up ? "++" : "--",
               t ? t : "i", up ? "+" : "-");
    return e;
}

/* expr ';' -- and `--i;`, which parses as -(-i) and would do nothing. */
static Stmt *expr_stmt(Parser *p, Expr *e, Span at)
{
    Expr *inner = e->kind == E_UNARY && e->u.unary.op == OP_NEG ? e->u.unary.a : NULL;
    if (inner && inner->kind == E_UNARY && inner->u.unary.op == OP_NEG &&
        inner->loc.line == e->loc.line && inner->loc.col == e->loc.col + 1 &&
        (inner->u.unary.a->kind == E_NAME || inner->u.unary.a->kind == E_MEMBER)) {
        p->syntax_errors++;
        Span rest = {at.loc, at.start + 2, at.end};
        const char *t = span_text(p, rest);
        diag_error(p->diag, e->loc, "no '--' operator: write `%s -= 1`", t ? t : "i");
    }
    Stmt *s = ast_stmt(A, S_EXPR, at.loc);
    s->u.expr = e;
    return s;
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
        const char *at = (const char *)p->lx.cur;
        *lloc = (Span){{p->lx.path, 1, 1}, at, at};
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
    p->prev_loc = p->look.loc;
    p->look = t;
    p->last_kind = k;
    lval->tok = t;
    *lloc = (Span){t.loc, t.start, t.start + t.len};
    return k;
}

/* Only bison's own failures come here: its stack is full (YYMAXDEPTH). */
static void yyerror(YYLTYPE *loc, Parser *p, const char *msg)
{
    p->syntax_errors++;
    if (strcmp(msg, "memory exhausted") == 0)
        diag_error(p->diag, loc->loc, "nested too deeply for the parser (stopped here)");
    else
        diag_error(p->diag, loc->loc, "%s", msg);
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
        case YYSYMBOL_type: return "declaration";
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

/* Inside the parentheses of `for (`: a C loop header. */
static bool in_c_for(const yypcontext_t *ctx)
{
    for (int i = 0;; i++) {
        yysymbol_kind_t k = stack_symbol(ctx, i);
        if (k == YYSYMBOL_YYEMPTY || k == YYSYMBOL_LBRACE || k == YYSYMBOL_stmts)
            return false;
        if (k == YYSYMBOL_LPAREN && stack_symbol(ctx, i + 1) == YYSYMBOL_FOR)
            return true;
    }
}

static int yyreport_syntax_error(const yypcontext_t *ctx, Parser *p)
{
    enum { MAX = YYNTOKENS };
    yysymbol_kind_t exp[MAX];
    int n = yypcontext_expected_tokens(ctx, exp, MAX);
    if (n < 0)
        n = 0;
    yysymbol_kind_t look = yypcontext_token(ctx);
    SrcLoc loc = yypcontext_location(ctx)->loc;
    char found[128], a[64], b[64];
    found_text(p, look, found, sizeof found);
    p->syntax_errors++;
    p->recovering = true;

    if (in_c_for(ctx)) {
        diag_error(p->diag, loc, "sdfc loops are `for i in A..B { ... }` (end exclusive, counting up by 1)");
        return 0;
    }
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
    } else if ((expects(exp, n, YYSYMBOL_LET) && expects(exp, n, YYSYMBOL_FN)) ||
               (top == YYSYMBOL_IDENT && stack_symbol(ctx, 1) == YYSYMBOL_program)) {
        /* an identifier starts an item only as a GLSL qualifier (const float) */
        if (top == YYSYMBOL_IDENT) {
            loc = p->prev_loc;
            snprintf(found, sizeof found, "identifier '%.40s'", p->prev_ident ? p->prev_ident : "?");
        }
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
 * open bracket, a comment or a string, with no closer unmatched; input of
 * no tokens is only comments, or only '#' lines (errors, but nothing to
 * parse). */
typedef enum { INPUT_NORMAL, INPUT_UNFINISHED, INPUT_EMPTY, INPUT_HASH_LINES } InputShape;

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
    if (tokens == 0)
        return lx.errors == 0 ? INPUT_EMPTY : INPUT_HASH_LINES;
    return INPUT_NORMAL;
}

bool parse_repl_input(Arena *arena, DiagCtx *diag, const char *path, const char *text,
                      ReplInput *out, bool *incomplete)
{
    memset(out, 0, sizeof *out);
    *incomplete = false;
    InputShape shape = input_shape(arena, text);
    if (shape == INPUT_UNFINISHED)
        *incomplete = true;
    if (shape == INPUT_HASH_LINES) {
        /* the lexer's messages alone: an empty parse would add one */
        diag_add_source(diag, path, text);
        Lexer lx;
        lexer_init(&lx, arena, diag, path, text);
        Token t;
        while (lexer_next(&lx, &t) != 0)
            ;
        return false;
    }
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
