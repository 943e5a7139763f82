/* lexer.re: the tokens of a .sdf module (re2c 3.0; see src/lexer.h).
 *
 * The text is NUL-terminated; the end of input is found by the `$` rule
 * (re2c:eof with a limit at the terminating NUL).  Comments and strings are
 * scanned by hand so that their openers can be reported when they do not
 * end.  Numbers: 1, 1.5, .5, 1., 1e-3, 2.5E+2; `0..4` is 0, '..', 4.
 * The lexer never stops at an error: it reports it, returns TK_YYerror and
 * goes on with the next byte.  Two habits from C and GLSL are reported and
 * then read as what they meant, so that the parser carries on without a
 * message of its own: a float suffix (`1.0f` is the number 1.0) and a line
 * that starts with '#' (a comment or a preprocessor line, skipped).
 */
#include "lexer.h"

#include "parser.h"     /* TK_ codes: build/gen/parser.h, next to this file */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void lexer_init(Lexer *lx, Arena *arena, DiagCtx *diag, const char *path, const char *text)
{
    memset(lx, 0, sizeof *lx);
    lx->arena = arena;
    lx->diag = diag;
    lx->path = path;
    lx->cur = lx->line_start = (const unsigned char *)text;
    lx->lim = lx->cur + strlen(text);
    if (strncmp(text, "\xEF\xBB\xBF", 3) == 0)     /* a UTF-8 byte order mark */
        lx->cur += 3;
    lx->line = 1;
    lx->end = (SrcLoc){path, 1, 1};
}

static SrcLoc loc_at(const Lexer *lx, const unsigned char *p)
{
    return (SrcLoc){lx->path, lx->line, (int)(p - lx->line_start) + 1};
}

/* Reports a lexical error at p; returns TK_YYerror for the caller to pass on. */
__attribute__((format(printf, 3, 4)))
static int lex_error(Lexer *lx, const unsigned char *p, const char *fmt, ...)
{
    lx->errors++;
    if (lx->diag) {
        char msg[256];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, sizeof msg, fmt, ap);
        va_end(ap);
        diag_error(lx->diag, loc_at(lx, p), "%s", msg);
    }
    return TK_YYerror;
}

static void newline(Lexer *lx, const unsigned char *after)
{
    lx->line++;
    lx->line_start = after;
}

static char closer_of(char open)
{
    return open == '(' ? ')' : open == '[' ? ']' : '}';
}

static void push_opener(Lexer *lx, char ch, SrcLoc loc)
{
    ARRAY_PUSH(lx->arena, lx->open, lx->nopen, lx->capopen, ((Opener){ch, loc}));
}

/* A closer pops its opener and any unclosed ones inside it.  A ')' or ']'
 * that closes nothing open, right after an unclosed '(' or '[', closes that
 * one (the parser reports the mismatch); any other closer with no opener is
 * the lexer's error. */
static int pop_opener(Lexer *lx, char ch, int kind)
{
    for (int i = lx->nopen - 1; i >= 0; i--)
        if (closer_of(lx->open[i].ch) == ch) {
            lx->nopen = i;
            return kind;
        }
    if (ch != '}' && lx->nopen > 0 && lx->open[lx->nopen - 1].ch != '{') {
        lx->nopen--;
        return kind;
    }
    lx->unmatched = true;
    if (lx->quiet_unmatched)
        return TK_YYerror;
    return lex_error(lx, lx->tok, "unmatched '%c'", ch);
}

/* `// text` lines on their own, one right after the other, form a doc. */
static void note_line_comment(Lexer *lx)
{
    bool own_line = true;
    for (const unsigned char *p = lx->line_start; p < lx->tok; p++)
        if (*p != ' ' && *p != '\t')
            own_line = false;
    if (!own_line) {
        lx->doc_open = false;
        return;
    }
    if (!lx->doc_open || lx->doc_last_line != lx->line - 1) {
        lx->doc_open = true;
        lx->doc_first_line = lx->line;
        lx->doc_first = lx->line_start;
    }
    lx->doc_last_line = lx->line;
}

static const char *build_doc(Lexer *lx)
{
    char *out = arena_alloc(lx->arena, (size_t)(lx->tok - lx->doc_first) + 1);
    size_t n = 0;
    const unsigned char *p = lx->doc_first;
    for (int line = lx->doc_first_line; line <= lx->doc_last_line; line++) {
        while (*p == ' ' || *p == '\t')
            p++;
        p += 2;                                 /* "//" */
        if (*p == ' ')
            p++;
        const unsigned char *e = p;
        while (*e && *e != '\n')
            e++;
        const unsigned char *next = *e ? e + 1 : e;
        while (e > p && (e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t'))
            e--;
        if (line > lx->doc_first_line)
            out[n++] = '\n';
        memcpy(out + n, p, (size_t)(e - p));
        n += (size_t)(e - p);
        p = next;
    }
    out[n] = 0;
    return out;
}

/* After the opening of a block comment: skips to its end. */
static int block_comment(Lexer *lx)
{
    const unsigned char *open = lx->tok;
    SrcLoc at = loc_at(lx, open);
    for (const unsigned char *p = lx->cur; p < lx->lim; p++) {
        if (*p == '\n')
            newline(lx, p + 1);
        else if (p[0] == '*' && p[1] == '/') {
            lx->cur = p + 2;
            return -1;                          /* no token: go on */
        }
    }
    lx->cur = lx->lim;
    lx->unterminated = true;
    lx->errors++;
    if (lx->diag)
        diag_error(lx->diag, at, "unterminated block comment");
    return TK_YYerror;
}

/* After the opening quote: the string up to the closing one, unescaped. */
static int string_literal(Lexer *lx, Token *t)
{
    const unsigned char *p = lx->cur, *bad = NULL;
    const unsigned char *end = p;                   /* the closing quote, or where it is missing */
    while (end < lx->lim && *end != '"' && *end != '\n')
        end += *end == '\\' && end + 1 < lx->lim && end[1] != '\n' ? 2 : 1;
    char *out = arena_alloc(lx->arena, (size_t)(end - p) + 1);   /* escapes only shrink it */
    size_t n = 0;
    for (;;) {
        if (p >= lx->lim || *p == '\n') {
            if (p >= lx->lim)
                lx->unterminated = true;
            lx->cur = p;
            return lex_error(lx, lx->tok, "unterminated string");
        }
        if (*p == '"')
            break;
        if (*p == '\\' && p + 1 < lx->lim && p[1] != '\n') {
            char c = (char)p[1];
            if (c == 'n')
                out[n++] = '\n';
            else if (c == 't')
                out[n++] = '\t';
            else if (c == '\\' || c == '"')
                out[n++] = c;
            else if (!bad)
                bad = p;
            p += 2;
            continue;
        }
        out[n++] = (char)*p++;
    }
    out[n] = 0;
    lx->cur = p + 1;
    if (bad)
        return lex_error(lx, bad, "unknown escape sequence '\\%c' in string", bad[1]);
    t->text = out;
    return TK_STRING;
}

static int number(Lexer *lx, Token *t)
{
    /* "1." right before ".." is the integer 1 of a range. */
    if (lx->cur[-1] == '.' && lx->cur[0] == '.' && lx->cur - lx->tok > 1)
        lx->cur--;
    size_t len = (size_t)(lx->cur - lx->tok);
    char *text = arena_strndup(lx->arena, (const char *)lx->tok, len);
    t->text = text;
    t->is_int = strcspn(text, ".eE") == len;
    t->num = strtod(text, NULL);
    if (t->is_int && t->num > 2147483647.0)
        return lex_error(lx, lx->tok, "integer literal '%s' is too large", text);
    if (!t->is_int && t->num > 3.4028234663852886e38)
        return lex_error(lx, lx->tok, "number '%s' is out of the float range", text);
    return TK_NUMBER;
}

/* 1.0f, 2f: C's float suffix, reported at the 'f'; the token is the
 * number without it. */
static int suffixed_number(Lexer *lx, Token *t)
{
    lx->cur--;
    int kind = number(lx, t);
    if (kind == TK_NUMBER)
        lex_error(lx, lx->cur, "no '%c' suffix: floats are plain (%s%s)", *lx->cur, t->text,
                  t->is_int ? ".0" : "");
    t->is_int = false;
    lx->cur++;
    return kind;
}

static int bad_number(Lexer *lx)
{
    char *text = arena_strndup(lx->arena, (const char *)lx->tok, (size_t)(lx->cur - lx->tok));
    return lex_error(lx, lx->tok, "invalid number '%s'", text);
}

static int bad_character(Lexer *lx)
{
    const unsigned char *p = lx->tok;
    char text[16];
    if (*p >= 0x80) {                            /* the whole UTF-8 sequence */
        const unsigned char *e = p + 1;
        while (e < lx->lim && e - p < 4 && (*e & 0xC0) == 0x80)
            e++;
        lx->cur = e;
        memcpy(text, p, (size_t)(e - p));
        text[e - p] = 0;
    } else if (*p < 0x20 || *p == 0x7f) {
        snprintf(text, sizeof text, "\\x%02x", *p);
    } else {
        text[0] = (char)*p;
        text[1] = 0;
    }
    return lex_error(lx, p, "unexpected character '%s'", text);
}

/* The length of the word after p and its blanks ("define" in
 * "#  define X 1"); *word is set to its start. */
static int directive(const unsigned char *p, const unsigned char **word)
{
    while (*p == ' ' || *p == '\t')
        p++;
    *word = p;
    int n = 0;
    while ((p[n] >= 'a' && p[n] <= 'z') || (p[n] >= 'A' && p[n] <= 'Z') || p[n] == '_')
        n++;
    return n;
}

/* The text of a line from p, blanks trimmed at both ends, at most max bytes
 * (0 when longer: it is not worth quoting). */
static int trimmed(const unsigned char **p, const unsigned char *end, int max)
{
    while (*p < end && (**p == ' ' || **p == '\t'))
        (*p)++;
    while (end > *p && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r'))
        end--;
    return end - *p <= max ? (int)(end - *p) : 0;
}

/* A '#' that starts a line (or follows ';', '{' or '}'): a comment in the
 * style of a shell, or a preprocessor line.  Reported once; the rest of
 * the line is skipped.  Elsewhere '#' is a bad character. */
static int hash_line(Lexer *lx)
{
    bool own_line = true;
    for (const unsigned char *p = lx->line_start; p < lx->tok; p++)
        if (*p != ' ' && *p != '\t')
            own_line = false;
    if (!own_line && lx->last_kind != TK_SEMI && lx->last_kind != TK_LBRACE &&
        lx->last_kind != TK_RBRACE) {
        lx->cur = lx->tok + 1;
        return bad_character(lx);
    }
    static const char *const directives[] = {
        "define", "undef", "if", "ifdef", "ifndef", "elif", "else", "endif", "include",
        "version", "extension", "pragma", "line", "error",
    };
    const unsigned char *word, *end = lx->cur;
    int n = directive(lx->tok + 1, &word);
    const char *known = NULL;
    for (size_t i = 0; i < sizeof directives / sizeof *directives; i++)
        if ((int)strlen(directives[i]) == n && strncmp(directives[i], (const char *)word, (size_t)n) == 0)
            known = directives[i];
    if (!known) {
        lex_error(lx, lx->tok, "'#' does not start a comment: comments are // or /* */");
        return -1;
    }
    const unsigned char *rest = word + n;
    char why[200] = "";
    if (strcmp(known, "define") == 0) {
        const unsigned char *name;
        int nn = directive(rest, &name);
        const unsigned char *value = name + nn;
        int nv = *value == '(' ? 0 : trimmed(&value, end, 60);
        if (nn > 0 && nv > 0)
            snprintf(why, sizeof why, " (a constant is `let %.*s = %.*s;`)", nn, (const char *)name,
                     nv, (const char *)value);
        else if (nn > 0 && *value == '(')
            snprintf(why, sizeof why, " (a function is `fn %.*s(...) { ... }`)", nn, (const char *)name);
    } else if (strcmp(known, "include") == 0) {
        const unsigned char *path = rest;
        int np = trimmed(&path, end, 60);
        if (np > 2 && (path[0] == '"' || path[0] == '<'))
            snprintf(why, sizeof why, " (another file is read by `import \"%.*s\";`)", np - 2,
                     (const char *)path + 1);
    } else if (strcmp(known, "version") == 0 || strcmp(known, "extension") == 0) {
        snprintf(why, sizeof why, " (--emit-glsl writes the GLSL header itself)");
    }
    lex_error(lx, lx->tok, "'#%s' is not supported: sdfc has no preprocessor%s", known, why);
    return -1;
}

static int scan(Lexer *lx, Token *t)
{
    for (;;) {
        lx->tok = lx->cur;
        lx->tok_line = lx->line;
        lx->tok_line_start = lx->line_start;
        /*!re2c
            re2c:eof = 0;
            re2c:yyfill:enable = 0;
            re2c:define:YYCTYPE = "unsigned char";
            re2c:define:YYCURSOR = "lx->cur";
            re2c:define:YYMARKER = "lx->mar";
            re2c:define:YYLIMIT = "lx->lim";

            dec   = [0-9]+;
            frac  = dec "." [0-9]* | "." dec;
            exp   = [eE] [+-]? dec;
            num   = (dec | frac) exp?;
            ident = [a-zA-Z_][a-zA-Z0-9_]*;

            $                   { return 0; }
            [ \t\r\v\f]+        { continue; }
            "\n"                { newline(lx, lx->cur); continue; }
            "//" [^\n]*         { note_line_comment(lx); continue; }
            "#" [^\n]*          { int k = hash_line(lx);
                                  if (k < 0) continue;
                                  return k; }
            "/*"                { lx->doc_open = false;
                                  int k = block_comment(lx);
                                  if (k < 0) continue;
                                  return k; }
            ["]                 { return string_literal(lx, t); }

            num                 { return number(lx, t); }
            (dec | frac) [eE] [+-]?             { return bad_number(lx); }
            num [fF]                            { return suffixed_number(lx, t); }
            num [a-zA-Z_][a-zA-Z0-9_]*          { return bad_number(lx); }
            dec "." dec "." dec                 { return bad_number(lx); }

            "import"   { return TK_IMPORT; }
            "let"      { return TK_LET; }
            "var"      { return TK_VAR; }
            "fn"       { return TK_FN; }
            "return"   { return TK_RETURN; }
            "if"       { return TK_IF; }
            "else"     { return TK_ELSE; }
            "for"      { return TK_FOR; }
            "in"       { return TK_IN; }
            "break"    { return TK_BREAK; }
            "continue" { return TK_CONTINUE; }
            "sdf"      { return TK_SDF; }
            "true"     { return TK_TRUE; }
            "false"    { return TK_FALSE; }
            "camera"   { return TK_CAMERA; }
            "light"    { return TK_LIGHT; }
            "render"   { return TK_RENDER; }
            "scene"    { return TK_SCENE; }
            "float"    { return TK_TY_FLOAT; }
            "int"      { return TK_TY_INT; }
            "bool"     { return TK_TY_BOOL; }
            "vec2"     { return TK_TY_VEC2; }
            "vec3"     { return TK_TY_VEC3; }
            "vec4"     { return TK_TY_VEC4; }
            "mat2"     { return TK_TY_MAT2; }
            "mat3"     { return TK_TY_MAT3; }
            "shape"    { return TK_TY_SHAPE; }
            ident      { t->text = arena_strndup(lx->arena, (const char *)lx->tok,
                                                 (size_t)(lx->cur - lx->tok));
                         return TK_IDENT; }

            "("   { push_opener(lx, '(', loc_at(lx, lx->tok)); return TK_LPAREN; }
            "["   { push_opener(lx, '[', loc_at(lx, lx->tok)); return TK_LBRACKET; }
            "{"   { push_opener(lx, '{', loc_at(lx, lx->tok)); return TK_LBRACE; }
            ")"   { return pop_opener(lx, ')', TK_RPAREN); }
            "]"   { return pop_opener(lx, ']', TK_RBRACKET); }
            "}"   { return pop_opener(lx, '}', TK_RBRACE); }
            ";"   { return TK_SEMI; }
            ":"   { return TK_COLON; }
            ","   { return TK_COMMA; }
            "."   { return TK_DOT; }
            ".."  { return TK_DOTDOT; }
            "->"  { return TK_ARROW; }
            "+"   { return TK_PLUS; }
            "-"   { return TK_MINUS; }
            "*"   { return TK_STAR; }
            "/"   { return TK_SLASH; }
            "%"   { return TK_PERCENT; }
            "%="  { return TK_PERCENT_ASSIGN; }
            "++"  { return TK_INCR; }
            "--" [ \t]* [;)]    { lx->cur = lx->tok + 2;    /* C's i--, before ';' or ')' */
                                  return TK_DECR; }
            "<"   { return TK_LT; }
            ">"   { return TK_GT; }
            "<="  { return TK_LE; }
            ">="  { return TK_GE; }
            "=="  { return TK_EQ; }
            "!="  { return TK_NE; }
            "&&"  { return TK_ANDAND; }
            "||"  { return TK_OROR; }
            "!"   { return TK_BANG; }
            "?"   { return TK_QUESTION; }
            "="   { return TK_ASSIGN; }
            "+="  { return TK_PLUS_ASSIGN; }
            "-="  { return TK_MINUS_ASSIGN; }
            "*="  { return TK_STAR_ASSIGN; }
            "/="  { return TK_SLASH_ASSIGN; }
            "|"   { return TK_BAR; }
            "&"   { return TK_AMP; }

            *     { return bad_character(lx); }
        */
    }
}

int lexer_next(Lexer *lx, Token *t)
{
    memset(t, 0, sizeof *t);
    lx->has_before = lx->nopen > 0;
    if (lx->has_before)
        lx->before = lx->open[lx->nopen - 1];
    int kind = scan(lx, t);
    if (kind == 0) {
        t->loc = lx->end;
        t->start = (const char *)lx->cur;
        t->kind = 0;
        return 0;
    }
    t->kind = kind;
    lx->last_kind = kind;
    /* where the token began, even if it went on over several lines */
    t->loc = (SrcLoc){lx->path, lx->tok_line, (int)(lx->tok - lx->tok_line_start) + 1};
    t->start = (const char *)lx->tok;
    t->len = (int)(lx->cur - lx->tok);
    if (kind == TK_FN && lx->doc_open && lx->doc_last_line == lx->line - 1)
        t->doc = build_doc(lx);
    lx->doc_open = false;
    /* A string or comment may span lines: the end is where the cursor is. */
    lx->end = loc_at(lx, lx->cur);
    return kind;
}
