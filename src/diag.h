/* diag.h: diagnostics, collected in a context and printed by the caller.
 *
 * Library code never prints or exits: it records errors, warnings and notes
 * here with a source location, and main (or the REPL) decides how to show
 * them and which exit status follows.  Printing gives the GCC form
 *
 *     file:line:col: error: message
 *         <the source line>
 *         ^
 *
 * Sources are registered once (diag_add_source) so that the printer can show
 * the line; the text must outlive the context (it lives in the arena).
 *
 * What becomes of a warning is decided when it is recorded, by one policy
 * for the whole process (the -W options, docs/cli.md "Warnings"): a warning
 * turned off is not recorded (nor are the notes that follow it), one made
 * an error is recorded as an error and counts as one.  A named warning
 * (diag_warning_flag) ends in its option, "[-Wname]", or "[-Werror=name]"
 * once an error; an unnamed one (diag_warning) obeys only -Werror and -w.
 *
 * A fix-it is a note that carries the text to write instead of the bytes it
 * underlines:
 *
 *     file:line:col: note: replace with `mod(p.x, 2.0)`
 *         <the source line>
 *         ^~~~~~~~~
 */
#ifndef SDFC_DIAG_H
#define SDFC_DIAG_H

#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>

typedef struct SrcLoc {
    const char *file;   /* as the user named it; NULL: no location */
    int line, col;      /* 1-based; col counts bytes */
} SrcLoc;

typedef enum { DIAG_ERROR, DIAG_WARNING, DIAG_NOTE } DiagLevel;

typedef struct Diag {
    DiagLevel level;
    SrcLoc loc;
    char *msg;
    int len;            /* bytes from loc underlined with '~'; 0: the caret alone */
    char *fixit;        /* a fix-it note: the text to write instead of those bytes */
} Diag;

typedef struct DiagCtx DiagCtx;

DiagCtx *diag_new(void);
void diag_free(DiagCtx *d);
void diag_add_source(DiagCtx *d, const char *file, const char *text);

void diag_error(DiagCtx *d, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void diag_warning(DiagCtx *d, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void diag_note(DiagCtx *d, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* A warning of one kind: flag its bit number (0..31), name its option's
 * name ("int-division"), both from warn.h's table. */
void diag_warning_flag(DiagCtx *d, SrcLoc loc, int flag, const char *name, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/* The warning policy: off, bits of flags not reported (-Wno-NAME); error,
 * bits of flags that are errors (-Werror=NAME); all_errors: every warning
 * is an error (-Werror); silent: none is reported (-w, which wins).  It
 * holds for every context, from the call on (main sets it once, before
 * any thread starts); the default reports every warning as a warning. */
typedef struct DiagPolicy {
    unsigned off, error;
    bool all_errors, silent;
} DiagPolicy;
void diag_set_policy(const DiagPolicy *p);     /* NULL: the default */
/* Whether a warning of flag would be reported (a costly search for one
 * can be skipped when not). */
bool diag_flag_on(int flag);

/* A fix-it note at loc: the len bytes there (on one line) are better
 * written as text; why (or NULL) says what that is, in parentheses. */
void diag_fixit(DiagCtx *d, SrcLoc loc, int len, const char *text, const char *why);
/* diag_error for the modules' own error helpers, which add a policy (where
 * to report, what to mark failed): prefix (or NULL) goes before the text. */
void diag_verror(DiagCtx *d, SrcLoc loc, const char *prefix, const char *fmt, va_list ap)
    __attribute__((format(printf, 4, 0)));

int diag_error_count(const DiagCtx *d);
int diag_count(const DiagCtx *d);
const Diag *diag_get(const DiagCtx *d, int i);
void diag_clear(DiagCtx *d);                 /* forget the messages, keep sources */

/* Once the number of errors reaches the limit, further errors are counted
 * but not stored (default 50). */
void diag_set_limit(DiagCtx *d, int max_errors);

/* The registered source text at loc (a pointer into it), or NULL when the
 * file is not registered or loc is past its end. */
const char *diag_source_at(const DiagCtx *d, SrcLoc loc);

/* Prints every message in order, each with its source line and caret. */
void diag_print(const DiagCtx *d, FILE *out);
/* One message; with_source false prints only the first line. */
void diag_print_one(const DiagCtx *d, const Diag *m, FILE *out, bool with_source);

/* Formats a message into a caller's error buffer (the `char *err, size_t
 * errlen` convention of the image and GL modules); NULL/0 is fine. */
void errbuf_printf(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* The nearest of candidates to name by edit distance, or NULL when none is
 * close enough to be a likely typo. */
const char *diag_nearest(const char *name, const char *const *candidates, int n);

#endif
