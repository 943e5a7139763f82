/* test_parser.c: every grammar form of docs/internals.md, precedence,
 * method desugaring, locations, doc comments, syntax error messages and
 * recovery, and the REPL's detection of unfinished input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "ast.h"
#include "diag.h"
#include "mem.h"

#include <string.h>

typedef struct Fixture {
    Arena *arena;
    DiagCtx *diag;
} Fixture;

static int setup(void **state)
{
    Fixture *f = mem_alloc(sizeof *f);
    f->arena = arena_new();
    f->diag = diag_new();
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    Fixture *f = *state;
    diag_free(f->diag);
    arena_free(f->arena);
    mem_free(f);
    return 0;
}

static Module *parse_ok(Fixture *f, const char *text)
{
    diag_clear(f->diag);
    Module *m = parse_module(f->arena, f->diag, "t.sdf", arena_strdup(f->arena, text));
    if (diag_error_count(f->diag) > 0)
        fail_msg("%s: unexpected error: %s", text, diag_get(f->diag, 0)->msg);
    return m;
}

/* The expression of `let x = text;`. */
static Expr *expr_of(Fixture *f, const char *text)
{
    char *src = arena_printf(f->arena, "let x = %s;", text);
    Module *m = parse_ok(f, src);
    assert_int_equal(m->nitems, 1);
    assert_int_equal(m->items[0]->kind, I_LET);
    return m->items[0]->u.let.init;
}

static void check_dump(Fixture *f, const char *text, const char *want)
{
    assert_string_equal(ast_expr_to_string(f->arena, expr_of(f, text)), want);
}

static void test_items(void **state)
{
    Fixture *f = *state;
    Module *m = parse_ok(f,
        "import \"noise\";\n"
        "let r: float = 0.5;\n"
        "fn wave(p: vec3, k: float) -> float { return 1.0; }\n"
        "fn noret() { }\n"
        "camera { from: [0, 2, 6]; at: [0, 0.5, 0]; fov: 45; }\n"
        "light { dir: [-1, -2, -1]; shadow: soft(16); }\n"
        "render { }\n"
        "scene a | b;\n");
    assert_string_equal(m->path, "t.sdf");
    assert_int_equal(m->nitems, 8);
    ItemKind kinds[] = {I_IMPORT, I_LET, I_FN, I_FN, I_CAMERA, I_LIGHT, I_RENDER, I_SCENE};
    for (int i = 0; i < 8; i++)
        assert_int_equal(m->items[i]->kind, kinds[i]);
    assert_string_equal(m->items[0]->u.import.path, "noise");
    assert_int_equal(m->items[0]->u.import.path_loc.col, 8);
    assert_string_equal(m->items[1]->u.let.name, "r");
    assert_int_equal(m->items[1]->u.let.decl, T_FLOAT);
    FnDecl *fn = m->items[2]->u.fn;
    assert_string_equal(fn->name, "wave");
    assert_int_equal(fn->nparams, 2);
    assert_string_equal(fn->params[0].name, "p");
    assert_int_equal(fn->params[0].type, T_VEC3);
    assert_string_equal(fn->params[1].name, "k");
    assert_int_equal(fn->params[1].type, T_FLOAT);
    assert_int_equal(fn->params[1].loc.col, 18);
    assert_int_equal(fn->ret, T_FLOAT);
    assert_int_equal(fn->body->kind, S_BLOCK);
    assert_int_equal(fn->body->u.block.n, 1);
    assert_ptr_equal(fn->module, m);
    assert_null(fn->doc);
    assert_int_equal(m->items[3]->u.fn->ret, T_VOID);
    assert_int_equal(m->items[3]->u.fn->nparams, 0);
    assert_int_equal(m->items[4]->u.block.n, 3);
    assert_string_equal(m->items[4]->u.block.fields[2].name, "fov");
    assert_int_equal(m->items[4]->u.block.fields[2].loc.col, 44);
    assert_int_equal(m->items[5]->u.block.fields[1].value->kind, E_CALL);
    assert_int_equal(m->items[6]->u.block.n, 0);
    assert_int_equal(m->items[7]->u.scene->kind, E_BINARY);
}

static void test_statements(void **state)
{
    Fixture *f = *state;
    Module *m = parse_ok(f,
        "fn f(p: vec3) -> float {\n"
        "    let a = 1;\n"
        "    var acc: float = 0.0;\n"
        "    acc = acc + 1.0;\n"
        "    acc += 1; acc -= 1; acc *= 2; acc /= 2;\n"
        "    p.x = 1.0;\n"
        "    for i in 0..4 { if acc > 1.0 { break; } continue; }\n"
        "    if a < 0 { return 0.0; } else if a > 0 { acc = 2.0; } else { acc = 3.0; }\n"
        "    sin(acc);\n"
        "    return acc;\n"
        "}\n");
    Stmt *b = m->items[0]->u.fn->body;
    assert_int_equal(b->u.block.n, 12);
    Stmt **s = b->u.block.items;
    assert_int_equal(s[0]->kind, S_LET);
    assert_string_equal(s[0]->u.let.name, "a");
    assert_int_equal(s[0]->u.let.decl, T_VOID);
    assert_int_equal(s[1]->kind, S_VAR);
    assert_int_equal(s[1]->u.let.decl, T_FLOAT);
    assert_int_equal(s[2]->kind, S_ASSIGN);
    assert_int_equal(s[2]->u.assign.op, '=');
    int ops[] = {'+', '-', '*', '/'};
    for (int i = 0; i < 4; i++) {
        assert_int_equal(s[3 + i]->kind, S_ASSIGN);
        assert_int_equal(s[3 + i]->u.assign.op, ops[i]);
    }
    assert_int_equal(s[7]->u.assign.target->kind, E_MEMBER);
    Stmt *loop = s[8];
    assert_int_equal(loop->kind, S_FOR);
    assert_string_equal(loop->u.for_.var, "i");
    assert_string_equal(ast_expr_to_string(f->arena, loop->u.for_.lo), "0");
    assert_string_equal(ast_expr_to_string(f->arena, loop->u.for_.hi), "4");
    Stmt **body = loop->u.for_.body->u.block.items;
    assert_int_equal(body[0]->kind, S_IF);
    assert_null(body[0]->u.if_.els);
    assert_int_equal(body[0]->u.if_.then->u.block.items[0]->kind, S_BREAK);
    assert_int_equal(body[1]->kind, S_CONTINUE);
    Stmt *ifs = s[9];
    assert_int_equal(ifs->kind, S_IF);
    assert_int_equal(ifs->u.if_.els->kind, S_IF);
    assert_int_equal(ifs->u.if_.els->u.if_.els->kind, S_BLOCK);
    assert_int_equal(s[10]->kind, S_EXPR);
    assert_int_equal(s[11]->kind, S_RETURN);
    assert_int_equal(b->u.block.close.line, 11);
}

static void test_expressions(void **state)
{
    Fixture *f = *state;
    check_dump(f, "1", "1");
    check_dump(f, "true", "true");
    check_dump(f, "false", "false");
    check_dump(f, "\"path\"", "\"path\"");
    check_dump(f, "[1, 2]", "[1, 2]");
    check_dump(f, "[1, 2, 3, 4]", "[1, 2, 3, 4]");
    check_dump(f, "(a)", "a");
    check_dump(f, "f()", "f()");
    check_dump(f, "f(1, g(2))", "f(1, g(2))");
    check_dump(f, "p.xz", "p.xz");
    check_dump(f, "v[2]", "v[2]");
    check_dump(f, "vec3(1, 2, 3)", "vec3(1, 2, 3)");
    check_dump(f, "float(i + 1)", "float((i + 1))");
    check_dump(f, "sdf(p) { return length(p) - 1.0; }",
               "sdf(p) { return (length(p) - 1.0); }");
    check_dump(f, "{ color: [1, 0, 0]; specular: 0.5; }",
               "{ color: [1, 0, 0]; specular: 0.5; }");
    check_dump(f, "{ }", "{ }");
    check_dump(f, "sphere(1)([2, 0, 0])", "sphere(1)([2, 0, 0])");
    Expr *e = expr_of(f, "2.5E+2");
    assert_int_equal(e->kind, E_NUMBER);
    assert_true(e->u.num.value == 250.0);
    assert_false(e->u.num.is_int);
    assert_true(expr_of(f, "7")->u.num.is_int);
    e = expr_of(f, "sdf(q) { return 1; }");
    assert_int_equal(e->kind, E_SDF);
    assert_string_equal(e->u.sdf.param, "q");
    assert_int_equal(e->u.sdf.param_loc.col, 13);
    e = expr_of(f, "{ a: 1; b: 2; }");
    assert_int_equal(e->kind, E_RECORD);
    assert_int_equal(e->u.record.n, 2);
}

static void test_precedence(void **state)
{
    Fixture *f = *state;
    check_dump(f, "a | b & c - d * e", "(a | (b & (c - (d * e))))");
    check_dump(f, "a * b - c & d | e", "((((a * b) - c) & d) | e)");
    check_dump(f, "a - b - c", "((a - b) - c)");
    check_dump(f, "a / b * c", "((a / b) * c)");
    check_dump(f, "a || b && c == d", "(a || (b && (c == d)))");
    check_dump(f, "a && b | c", "(a && (b | c))");
    check_dump(f, "a + 1 < b * 2", "((a + 1) < (b * 2))");
    check_dump(f, "a <= b", "(a <= b)");
    check_dump(f, "a >= b", "(a >= b)");
    check_dump(f, "a != b", "(a != b)");
    check_dump(f, "a > b", "(a > b)");
    check_dump(f, "-a * b", "((-a) * b)");
    check_dump(f, "-a.b", "(-a.b)");
    check_dump(f, "!!a", "(!(!a))");
    check_dump(f, "- - a", "(-(-a))");
    check_dump(f, "c ? a : b ? x : y", "(c ? a : (b ? x : y))");
    check_dump(f, "c || d ? a + 1 : b", "((c || d) ? (a + 1) : b)");
    check_dump(f, "a.b.c(1)[0]", "c(a.b, 1)[0]");
}

static void test_methods(void **state)
{
    Fixture *f = *state;
    Expr *e = expr_of(f, "sphere(1.0).translate([0, 1, 0]).color(c)");
    assert_string_equal(ast_expr_to_string(f->arena, e),
                        "color(translate(sphere(1.0), [0, 1, 0]), c)");
    assert_int_equal(e->kind, E_CALL);
    assert_true(e->u.call.method);
    assert_int_equal(e->u.call.nargs, 2);
    assert_int_equal(e->u.call.callee->kind, E_NAME);
    assert_string_equal(e->u.call.callee->u.name.id, "color");
    assert_int_equal(e->u.call.callee->loc.col, 42);   /* the method's name */
    assert_int_equal(e->loc.col, 9);                    /* the callee's start */
    assert_int_equal(e->u.call.close.col, 49);
    Expr *inner = e->u.call.args[0];
    assert_true(inner->u.call.method);
    assert_false(inner->u.call.args[0]->u.call.method);
    e = expr_of(f, "p.length()");
    assert_int_equal(e->u.call.nargs, 1);
    assert_string_equal(ast_expr_to_string(f->arena, e), "length(p)");
    e = expr_of(f, "sdf(p) { return p.y; }.lipschitz(1.5)");
    assert_true(e->u.call.method);
    assert_int_equal(e->u.call.args[0]->kind, E_SDF);
}

static void test_locations(void **state)
{
    Fixture *f = *state;
    Module *m = parse_ok(f, "let a =\n  b + c * d;\n\n  scene f(x) | y;\nfn g() {}\n");
    Expr *e = m->items[0]->u.let.init;
    assert_string_equal(e->loc.file, "t.sdf");
    assert_int_equal(e->loc.line, 2);                   /* '+' */
    assert_int_equal(e->loc.col, 5);
    assert_int_equal(e->u.binary.b->loc.col, 9);        /* '*' */
    assert_int_equal(e->u.binary.a->loc.col, 3);
    assert_int_equal(m->items[0]->loc.line, 1);
    assert_int_equal(m->items[0]->loc.col, 1);
    assert_int_equal(m->items[0]->u.let.name_loc.col, 5);
    Item *scene = m->items[1];
    assert_int_equal(scene->loc.line, 4);               /* the keyword */
    assert_int_equal(scene->loc.col, 3);
    assert_int_equal(scene->u.scene->loc.col, 14);      /* '|' */
    Expr *call = scene->u.scene->u.binary.a;
    assert_int_equal(call->kind, E_CALL);
    assert_int_equal(call->loc.col, 9);
    assert_int_equal(call->u.call.close.col, 12);
    assert_int_equal(m->items[2]->loc.col, 1);          /* 'fn' */
    assert_int_equal(m->items[2]->u.fn->loc.col, 4);    /* the name */
    m = parse_ok(f, "fn g() {\n    let v = [1, 2];\n    v.x += 1;\n}");
    Stmt **s = m->items[0]->u.fn->body->u.block.items;
    assert_int_equal(s[0]->loc.col, 5);
    assert_int_equal(s[0]->u.let.name_loc.col, 9);
    assert_int_equal(s[0]->u.let.init->loc.col, 13);
    assert_int_equal(s[1]->u.assign.target->loc.col, 5);
    assert_int_equal(s[1]->u.assign.target->u.member.name_loc.col, 7);
}

static void test_doc_comments(void **state)
{
    Fixture *f = *state;
    Module *m = parse_ok(f,
        "// A sphere of radius r,\n"
        "// centred at the origin.\n"
        "fn sphere(r: float) -> shape { return sdf(p) { return length(p) - r; }; }\n"
        "\n"
        "fn undocumented() {}\n");
    assert_string_equal(m->items[0]->u.fn->doc, "A sphere of radius r,\ncentred at the origin.");
    assert_null(m->items[1]->u.fn->doc);
}

/* Parses text and checks the messages, "line:col: msg" each, in order. */
static void check_errors(Fixture *f, const char *text, const char *const *want, int n)
{
    diag_clear(f->diag);
    Module *m = parse_module(f->arena, f->diag, "t.sdf", arena_strdup(f->arena, text));
    assert_non_null(m);
    for (int i = 0; i < diag_count(f->diag) || i < n; i++) {
        if (i >= n)
            fail_msg("%s: extra error: %s", text, diag_get(f->diag, i)->msg);
        if (i >= diag_count(f->diag))
            fail_msg("%s: missing error: %s", text, want[i]);
        const Diag *d = diag_get(f->diag, i);
        char *got = arena_printf(f->arena, "%d:%d: %s", d->loc.line, d->loc.col, d->msg);
        assert_string_equal(got, want[i]);
        assert_string_equal(d->loc.file, "t.sdf");
    }
}

#define CHECK_ERRORS(f, text, ...)                                              \
    do {                                                                        \
        static const char *const want_[] = {__VA_ARGS__};                       \
        check_errors(f, text, want_, (int)(sizeof want_ / sizeof *want_));      \
    } while (0)

static void test_error_messages(void **state)
{
    Fixture *f = *state;
    CHECK_ERRORS(f, "let a = 1\nscene a;", "1:10: expected ';' after let binding, found 'scene'");
    CHECK_ERRORS(f, "let a = f(1,\n  2;", "2:4: expected ')' to close '(' at 1:10, found ';'");
    CHECK_ERRORS(f, "let a = [1, 2;", "1:14: expected ']' to close '[' at 1:9, found ';'");
    CHECK_ERRORS(f, "fn f() {\n  return 1;\n", "2:12: expected '}' to close '{' at 1:8, found end of file");
    CHECK_ERRORS(f, "let a = ;", "1:9: expected expression, found ';'");
    CHECK_ERRORS(f, "foo(1);",
                 "1:1: expected an item (import, let, fn, camera, light, render or scene), "
                 "found identifier 'foo'");
    CHECK_ERRORS(f, "camera { from [0, 1, 2]; }", "1:15: expected ':' after field name 'from', found '['");
    CHECK_ERRORS(f, "fn f() -> { }", "1:11: expected type after '->', found '{'");
    CHECK_ERRORS(f, "fn f() float { }", "1:8: expected '->' or '{' after the parameter list, found 'float'");
    CHECK_ERRORS(f, "fn f(x float) { }", "1:8: expected ':' after parameter name 'x', found 'float'");
    CHECK_ERRORS(f, "fn () { }", "1:4: expected function name after 'fn', found '('");
    CHECK_ERRORS(f, "let = 1;", "1:5: expected name after 'let', found '='");
    CHECK_ERRORS(f, "let a = b.;", "1:11: expected swizzle or method name after '.', found ';'");
    CHECK_ERRORS(f, "fn f() { if x return 1; }", "1:15: expected '{' after the if condition, found 'return'");
    CHECK_ERRORS(f, "fn f() { for i 0..4 { } }", "1:16: expected 'in' after 'i', found number '0'");
    CHECK_ERRORS(f, "let a = 1 < 2 < 3;",
                 "1:15: comparisons do not chain (use '&&' between two of them), found '<'");
    CHECK_ERRORS(f, "let a = [1, 2, 3, 4, 5];", "1:9: a vector literal has 2 to 4 items, not 5");
    CHECK_ERRORS(f, "fn f() { 1 + 2 = 3; }", "1:15: expected ';' after expression, found '='");
    CHECK_ERRORS(f, "fn f() { f(x) = 3; }",
                 "1:10: cannot assign to this expression (expected a name or a swizzle of one)");
    CHECK_ERRORS(f, "camera { 1: 2; }", "1:10: expected field name or '}', found number '1'");
    CHECK_ERRORS(f, "scene a", "1:8: expected ';' after scene expression, found end of file");
    CHECK_ERRORS(f, "import noise;", "1:8: expected string, found identifier 'noise'");
    CHECK_ERRORS(f, "let a = f(1 2);", "1:13: expected ',' or ')' to close '(' at 1:10, found number '2'");
    CHECK_ERRORS(f, "fn f() {\n  else { }\n}", "2:3: 'else' without an 'if' before it");
}

static void test_lexer_errors_once(void **state)
{
    Fixture *f = *state;
    /* a lexical error is reported once: no parser error for the same spot */
    CHECK_ERRORS(f, "let a = 3 @ 4;\nscene a;", "1:11: unexpected character '@'");
    CHECK_ERRORS(f, "let a = 1e+;", "1:9: invalid number '1e+'");
    CHECK_ERRORS(f, "let a = 1;\n/* open\nscene a;", "2:1: unterminated block comment");
    CHECK_ERRORS(f, "import \"noise;\nscene a;", "1:8: unterminated string");
    CHECK_ERRORS(f, "let a = 1);\nscene a;", "1:10: unmatched ')'");
    CHECK_ERRORS(f, "fn f() { }\n}\nscene a;", "2:1: unmatched '}'");
}

static void test_recovery(void **state)
{
    Fixture *f = *state;
    const char *text =
        "let a = 1\n"                                   /* missing ';' */
        "let b = (2;\n"                                 /* missing ')' */
        "fn g(x float) -> float { let y = 1; return x; }\n"
        "camera { fov 3; at: [0, 0, 0]; }\n"
        "fn h() -> float {\n"
        "    let y = 1\n"
        "    if y > 1 { return y }\n"
        "    return 2;\n"
        "}\n"
        "let c = 3 $ 4;\n"
        "scene a |;\n"
        "let ok = 1;\n";
    CHECK_ERRORS(f, text,
                 "1:10: expected ';' after let binding, found 'let'",
                 "2:11: expected ')' to close '(' at 2:9, found ';'",
                 "3:8: expected ':' after parameter name 'x', found 'float'",
                 "4:14: expected ':' after field name 'fov', found number '3'",
                 "6:14: expected ';' after let binding, found 'if'",
                 "7:24: expected ';' after return value, found '}'",
                 "10:11: unexpected character '$'",
                 "11:10: expected expression, found ';'");
    Module *m = parse_module(f->arena, f->diag, "t.sdf", text);
    /* the items that parsed, or recovered with their body, are kept */
    int lets = 0, fns = 0, cams = 0;
    for (int i = 0; i < m->nitems; i++) {
        lets += m->items[i]->kind == I_LET;
        fns += m->items[i]->kind == I_FN;
        cams += m->items[i]->kind == I_CAMERA;
    }
    assert_int_equal(fns, 1);
    assert_int_equal(cams, 1);
    assert_int_equal(lets, 1);
    assert_string_equal(m->items[m->nitems - 1]->u.let.name, "ok");
}

static void test_repl(void **state)
{
    Fixture *f = *state;
    static const char *const unfinished[] = {
        "fn f(p: vec3) -> float {", "f(1, 2", "[1, 2,", "let a = /* comment", "import \"noi",
        "camera { from: [0,", "sdf(p) { return p.y; ",
    };
    for (size_t i = 0; i < sizeof unfinished / sizeof *unfinished; i++) {
        diag_clear(f->diag);
        ReplInput in;
        bool incomplete = false;
        bool ok = parse_repl_input(f->arena, f->diag, "<repl>", unfinished[i], &in, &incomplete);
        if (ok || !incomplete)
            fail_msg("'%s' should be incomplete", unfinished[i]);
        assert_int_equal(diag_count(f->diag), 0);
    }
    static const char *const finished_bad[] = {"1 +", "f(1, 2))", "[1, 2)", "let = 3", "1 2"};
    for (size_t i = 0; i < sizeof finished_bad / sizeof *finished_bad; i++) {
        diag_clear(f->diag);
        ReplInput in;
        bool incomplete = true;
        bool ok = parse_repl_input(f->arena, f->diag, "<repl>", finished_bad[i], &in, &incomplete);
        if (ok || incomplete)
            fail_msg("'%s' should be an error", finished_bad[i]);
        assert_true(diag_error_count(f->diag) >= 1);
        assert_null(in.item);
        assert_null(in.expr);
    }
    /* '#' lines alone: the lexer's message for each, no parser error after */
    diag_clear(f->diag);
    ReplInput in;
    bool incomplete;
    assert_false(parse_repl_input(f->arena, f->diag, "<repl>", "# note\n#define R 2", &in, &incomplete));
    assert_false(incomplete);
    assert_int_equal(diag_error_count(f->diag), 2);
    diag_clear(f->diag);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "1 + 2 * 3", &in, &incomplete));
    assert_false(incomplete);
    assert_null(in.item);
    assert_string_equal(ast_expr_to_string(f->arena, in.expr), "(1 + (2 * 3))");
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "d(1, 2, 3);", &in, &incomplete));
    assert_non_null(in.expr);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "let x = 2", &in, &incomplete));
    assert_non_null(in.item);
    assert_int_equal(in.item->kind, I_LET);
    assert_null(in.expr);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "let x = 2;", &in, &incomplete));
    assert_int_equal(in.item->kind, I_LET);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>",
                                 "fn f(p: vec3) -> float {\n  return p.x;\n}", &in, &incomplete));
    assert_int_equal(in.item->kind, I_FN);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "sphere(1)([2, 0, 0])", &in, &incomplete));
    assert_int_equal(in.expr->kind, E_CALL);
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", "scene sphere(1)", &in, &incomplete));
    assert_int_equal(in.item->kind, I_SCENE);
    assert_int_equal(diag_count(f->diag), 0);
    /* nothing but blanks and comments: no value, no error, no more lines */
    assert_false(parse_repl_input(f->arena, f->diag, "<repl>", "  // note", &in, &incomplete));
    assert_false(incomplete);
    assert_false(parse_repl_input(f->arena, f->diag, "<repl>", "", &in, &incomplete));
    assert_int_equal(diag_count(f->diag), 0);
    assert_false(parse_repl_input(f->arena, f->diag, "<repl>", "else", &in, &incomplete));
    assert_string_equal(diag_get(f->diag, 0)->msg,
                        "expected an item (import, let, fn, camera, light, render or scene) "
                        "or an expression, found 'else'");
    diag_clear(f->diag);
    assert_false(parse_repl_input(f->arena, f->diag, "<repl>", "1 +", &in, &incomplete));
    assert_string_equal(diag_get(f->diag, 0)->msg, "expected expression, found end of input");
}

static void test_types(void **state)
{
    (void)state;
    assert_string_equal(type_name(T_FLOAT), "float");
    assert_string_equal(type_name(T_VEC3), "vec3");
    assert_string_equal(type_name(T_SHAPE), "shape");
    assert_string_equal(type_name(T_BOOL), "bool");
    assert_int_equal(type_width(T_FLOAT), 1);
    assert_int_equal(type_width(T_INT), 1);
    assert_int_equal(type_width(T_VEC2), 2);
    assert_int_equal(type_width(T_VEC4), 4);
    assert_int_equal(type_width(T_SHAPE), 0);
    assert_int_equal(type_vec(1), T_FLOAT);
    assert_int_equal(type_vec(3), T_VEC3);
    assert_int_equal(type_vec(5), T_ERROR);
    for (int w = 1; w <= 4; w++)
        assert_int_equal(type_width(type_vec(w)), w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_items, setup, teardown),
        cmocka_unit_test_setup_teardown(test_statements, setup, teardown),
        cmocka_unit_test_setup_teardown(test_expressions, setup, teardown),
        cmocka_unit_test_setup_teardown(test_precedence, setup, teardown),
        cmocka_unit_test_setup_teardown(test_methods, setup, teardown),
        cmocka_unit_test_setup_teardown(test_locations, setup, teardown),
        cmocka_unit_test_setup_teardown(test_doc_comments, setup, teardown),
        cmocka_unit_test_setup_teardown(test_error_messages, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lexer_errors_once, setup, teardown),
        cmocka_unit_test_setup_teardown(test_recovery, setup, teardown),
        cmocka_unit_test_setup_teardown(test_repl, setup, teardown),
        cmocka_unit_test(test_types),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
