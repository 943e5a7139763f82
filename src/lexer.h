/* lexer.h: the glue between lang/lexer.re (re2c) and lang/parser.y (bison).
 *
 * The lexer turns NUL-terminated source text into tokens whose codes are
 * the parser's TK_ constants (build/gen/parser.h).  It reports its own
 * errors (bad character, bad number, unterminated string or comment,
 * unmatched closer) to the DiagCtx and then returns TK_YYerror, so that the
 * parser recovers without a second message for the same spot.  A C float
 * suffix (1.0f) and a '#' line are reported and then read as what they
 * meant (the number; nothing), so the parser says nothing more.  With a NULL
 * DiagCtx it reports nothing (the REPL's pre-scan for unfinished input).
 *
 * It also keeps the stack of open brackets, so that a parser error can name
 * the opener of a missing closer, and collects the `//` lines just above a
 * `fn` as its doc comment.
 */
#ifndef SDFC_LEXER_H
#define SDFC_LEXER_H

#include "ast.h"

#include <stdbool.h>

typedef struct Token {
    int kind;               /* TK_ code; 0 at end of input */
    SrcLoc loc;             /* first byte */
    const char *start;      /* the lexeme in the source */
    int len;
    double num;             /* TK_NUMBER */
    bool is_int;            /* TK_NUMBER written without '.' or exponent */
    const char *text;       /* TK_NUMBER, TK_IDENT: the lexeme; TK_STRING: unescaped */
    const char *doc;        /* TK_FN: the doc comment above it, or NULL */
} Token;

typedef struct Opener {
    char ch;                /* '(' '[' '{' */
    SrcLoc loc;
} Opener;

typedef struct Lexer {
    Arena *arena;
    DiagCtx *diag;          /* NULL: report nothing */
    const char *path;
    const unsigned char *cur, *mar, *lim, *tok, *line_start;
    int line;
    const unsigned char *tok_line_start;    /* line and line start where tok began */
    int tok_line;
    Opener *open;           /* brackets still open, innermost last */
    int nopen, capopen;
    Opener before;          /* innermost opener before the last token ... */
    bool has_before;        /* ... if there was one */
    bool unterminated;      /* input ended inside a string or block comment */
    bool unmatched;         /* saw a closer with no opener */
    bool quiet_unmatched;   /* set by the parser while it recovers from an error:
                             * a closer with no opener is a consequence, not news */
    int errors;             /* errors reported by the lexer */
    int last_kind;          /* the kind of the last token; 0 before the first */
    SrcLoc end;             /* just after the last lexeme (where EOF is reported) */
    /* doc comment: a run of own-line // comments */
    bool doc_open;
    int doc_first_line, doc_last_line;
    const unsigned char *doc_first;
} Lexer;

void lexer_init(Lexer *lx, Arena *arena, DiagCtx *diag, const char *path, const char *text);

/* Reads the next token into *tok and returns its kind (0 at end). */
int lexer_next(Lexer *lx, Token *tok);

#endif
