/* test_lexer.c: tokens, numbers, locations, doc comments and lexical errors
 * of lang/lexer.re. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "diag.h"
#include "gen/parser.h"
#include "lexer.h"
#include "mem.h"

#include <string.h>

typedef struct Fixture {
    Arena *arena;
    DiagCtx *diag;
    Lexer lx;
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

static void start(Fixture *f, const char *text)
{
    diag_clear(f->diag);
    lexer_init(&f->lx, f->arena, f->diag, "t.sdf", text);
}

/* Lexes all of text; checks the kinds against want (ending with 0). */
static void expect_kinds(Fixture *f, const char *text, const int *want)
{
    start(f, text);
    Token t;
    for (int i = 0;; i++) {
        int k = lexer_next(&f->lx, &t);
        if (k != want[i])
            fail_msg("%s: token %d is %d, want %d", text, i, k, want[i]);
        if (k == 0)
            break;
    }
    assert_int_equal(diag_error_count(f->diag), 0);
}

static void test_punctuation(void **state)
{
    static const int want[] = {
        TK_LPAREN, TK_RPAREN, TK_LBRACKET, TK_RBRACKET, TK_LBRACE, TK_RBRACE,
        TK_SEMI, TK_COLON, TK_COMMA, TK_DOT, TK_DOTDOT, TK_ARROW,
        TK_PLUS, TK_MINUS, TK_STAR, TK_SLASH, TK_LT, TK_GT, TK_LE, TK_GE,
        TK_EQ, TK_NE, TK_ANDAND, TK_OROR, TK_BANG, TK_QUESTION, TK_ASSIGN,
        TK_PLUS_ASSIGN, TK_MINUS_ASSIGN, TK_STAR_ASSIGN, TK_SLASH_ASSIGN,
        TK_BAR, TK_AMP, 0};
    expect_kinds(*state, "( ) [ ] { } ; : , . .. -> + - * / < > <= >= == != && || ! ? = "
                         "+= -= *= /= | &", want);
}

static void test_keywords_and_identifiers(void **state)
{
    static const int want[] = {
        TK_IMPORT, TK_LET, TK_VAR, TK_FN, TK_RETURN, TK_IF, TK_ELSE, TK_FOR,
        TK_IN, TK_BREAK, TK_CONTINUE, TK_SDF, TK_TRUE, TK_FALSE, TK_CAMERA,
        TK_LIGHT, TK_RENDER, TK_SCENE, TK_TY_FLOAT, TK_TY_INT, TK_TY_BOOL,
        TK_TY_VEC2, TK_TY_VEC3, TK_TY_VEC4, TK_TY_SHAPE,
        TK_IDENT, TK_IDENT, TK_IDENT, TK_IDENT, TK_IDENT, 0};
    expect_kinds(*state, "import let var fn return if else for in break continue sdf true "
                         "false camera light render scene float int bool vec2 vec3 vec4 "
                         "shape letter in2 _x vec5 Scene", want);
    Fixture *f = *state;
    start(f, "  smooth_union2 ");
    Token t;
    assert_int_equal(lexer_next(&f->lx, &t), TK_IDENT);
    assert_string_equal(t.text, "smooth_union2");
}

static void check_number(Fixture *f, const char *text, double value, bool is_int)
{
    start(f, text);
    Token t;
    assert_int_equal(lexer_next(&f->lx, &t), TK_NUMBER);
    assert_true(t.num == value);
    assert_int_equal(t.is_int, is_int);
    assert_string_equal(t.text, text);
    assert_int_equal(lexer_next(&f->lx, &t), 0);
    assert_int_equal(diag_error_count(f->diag), 0);
}

static void test_numbers(void **state)
{
    Fixture *f = *state;
    check_number(f, "1", 1, true);
    check_number(f, "42", 42, true);
    check_number(f, "1.5", 1.5, false);
    check_number(f, ".5", 0.5, false);
    check_number(f, "1.", 1, false);
    check_number(f, "1e-3", 1e-3, false);
    check_number(f, "2.5E+2", 250, false);
    check_number(f, "3e2", 300, false);
    static const int range[] = {TK_NUMBER, TK_DOTDOT, TK_NUMBER, 0};
    expect_kinds(f, "0..4", range);
    start(f, "0..4");
    Token t;
    lexer_next(&f->lx, &t);
    assert_true(t.is_int);
    assert_string_equal(t.text, "0");
    static const int frange[] = {TK_NUMBER, TK_DOTDOT, TK_NUMBER, 0};
    expect_kinds(f, "0.5..1.5", frange);
    static const int swz[] = {TK_IDENT, TK_DOT, TK_IDENT, 0};
    expect_kinds(f, "p.xz", swz);
}

static void check_lex_error(Fixture *f, const char *text, const char *msg, int line, int col)
{
    start(f, text);
    Token t;
    bool saw_error = false;
    while (lexer_next(&f->lx, &t) != 0)
        saw_error |= t.kind == TK_YYerror;
    assert_true(saw_error);
    assert_int_equal(diag_error_count(f->diag), 1);
    const Diag *d = diag_get(f->diag, 0);
    assert_string_equal(d->msg, msg);
    assert_int_equal(d->loc.line, line);
    assert_int_equal(d->loc.col, col);
}

static void test_errors(void **state)
{
    Fixture *f = *state;
    check_lex_error(f, "let a = 3 @ 4;", "unexpected character '@'", 1, 11);
    check_lex_error(f, "a\n  $", "unexpected character '$'", 2, 3);
    check_lex_error(f, "x /* open\n\n", "unterminated block comment", 1, 3);
    check_lex_error(f, "import \"noise;\nscene a;", "unterminated string", 1, 8);
    check_lex_error(f, "1e+", "invalid number '1e+'", 1, 1);
    check_lex_error(f, "x = 12abc;", "invalid number '12abc'", 1, 5);
    check_lex_error(f, "1.5.3", "invalid number '1.5.3'", 1, 1);
    check_lex_error(f, "99999999999", "integer literal '99999999999' is too large", 1, 1);
    check_lex_error(f, "a )", "unmatched ')'", 1, 3);
    check_lex_error(f, "{ ] }", "unmatched ']'", 1, 3);
    check_lex_error(f, "\"a\\qb\"", "unknown escape sequence '\\q' in string", 1, 3);
    assert_true(f->lx.nopen == 0);
}

static void test_strings_and_comments(void **state)
{
    Fixture *f = *state;
    start(f, "// c1\n/* block\n comment */ \"a\\\"b\\n\" // end");
    Token t;
    assert_int_equal(lexer_next(&f->lx, &t), TK_STRING);
    assert_string_equal(t.text, "a\"b\n");
    assert_int_equal(t.loc.line, 3);
    assert_int_equal(t.loc.col, 13);
    assert_int_equal(lexer_next(&f->lx, &t), 0);
    assert_int_equal(diag_error_count(f->diag), 0);
    /* an escaped quote does not end the string; a byte order mark is skipped */
    start(f, "\xEF\xBB\xBF\"a\\\"b\\\\\" x");
    assert_int_equal(lexer_next(&f->lx, &t), TK_STRING);
    assert_string_equal(t.text, "a\"b\\");
    assert_int_equal(t.loc.col, 4);
    assert_int_equal(lexer_next(&f->lx, &t), TK_IDENT);
    assert_int_equal(diag_error_count(f->diag), 0);
}

static void test_locations(void **state)
{
    Fixture *f = *state;
    start(f, "let r\n\t= 0.5;\n  scene");
    Token t;
    int want[][3] = {{TK_LET, 1, 1}, {TK_IDENT, 1, 5}, {TK_ASSIGN, 2, 2},
                     {TK_NUMBER, 2, 4}, {TK_SEMI, 2, 7}, {TK_SCENE, 3, 3}};
    for (int i = 0; i < 6; i++) {
        assert_int_equal(lexer_next(&f->lx, &t), want[i][0]);
        assert_int_equal(t.loc.line, want[i][1]);
        assert_int_equal(t.loc.col, want[i][2]);
        assert_string_equal(t.loc.file, "t.sdf");
    }
    assert_int_equal(lexer_next(&f->lx, &t), 0);
    assert_int_equal(t.loc.line, 3);    /* end of input: just after the last token */
    assert_int_equal(t.loc.col, 8);
}

static const char *doc_of_fn(Fixture *f, const char *text)
{
    start(f, text);
    Token t;
    int k;
    while ((k = lexer_next(&f->lx, &t)) != 0)
        if (k == TK_FN)
            return t.doc;
    fail_msg("no fn in %s", text);
    return NULL;
}

static void test_doc_comments(void **state)
{
    Fixture *f = *state;
    const char *doc = doc_of_fn(f, "let a = 1;\n// Sphere of radius r.\n//   r: radius\nfn s() {}");
    assert_non_null(doc);
    assert_string_equal(doc, "Sphere of radius r.\n  r: radius");
    assert_string_equal(doc_of_fn(f, "    //no space\n    fn s() {}"), "no space");
    assert_null(doc_of_fn(f, "// far away\n\nfn s() {}"));
    assert_null(doc_of_fn(f, "let a = 1; // trailing\nfn s() {}"));
    assert_null(doc_of_fn(f, "fn s() {}"));
    /* only the lines right above count */
    assert_string_equal(doc_of_fn(f, "// old\n\n// new\nfn s() {}"), "new");
}

static void test_brackets(void **state)
{
    Fixture *f = *state;
    start(f, "f([1, {");
    Token t;
    while (lexer_next(&f->lx, &t) != 0)
        ;
    assert_int_equal(f->lx.nopen, 3);
    assert_int_equal(f->lx.open[0].ch, '(');
    assert_int_equal(f->lx.open[0].loc.col, 2);
    assert_int_equal(f->lx.open[2].ch, '{');
    start(f, "f([1, 2])");
    while (lexer_next(&f->lx, &t) != 0)
        ;
    assert_int_equal(f->lx.nopen, 0);
    assert_false(f->lx.unterminated);
    start(f, "a /* b");
    while (lexer_next(&f->lx, &t) != 0)
        ;
    assert_true(f->lx.unterminated);
    /* a token that spans lines is located where it began */
    start(f, "x\n  /* a\n b");
    lexer_next(&f->lx, &t);
    assert_int_equal(lexer_next(&f->lx, &t), TK_YYerror);
    assert_int_equal(t.loc.line, 2);
    assert_int_equal(t.loc.col, 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_punctuation, setup, teardown),
        cmocka_unit_test_setup_teardown(test_keywords_and_identifiers, setup, teardown),
        cmocka_unit_test_setup_teardown(test_numbers, setup, teardown),
        cmocka_unit_test_setup_teardown(test_errors, setup, teardown),
        cmocka_unit_test_setup_teardown(test_strings_and_comments, setup, teardown),
        cmocka_unit_test_setup_teardown(test_locations, setup, teardown),
        cmocka_unit_test_setup_teardown(test_doc_comments, setup, teardown),
        cmocka_unit_test_setup_teardown(test_brackets, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
