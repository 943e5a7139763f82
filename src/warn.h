/* warn.h: the warnings of a scene, GCC-style (docs/cli.md "Warnings").
 *
 * A warning is something that checks and builds but is likely not what
 * was meant.  Each kind has a name, the -W option's (one line of
 * WARNINGS), and is found by one of two passes, which add located
 * warnings to a DiagCtx; main and the REPL print them, and the policy of
 * diag.h (the -W options) decides which are reported, and which are
 * errors.  Only the user's own modules are looked at, never the stdlib.
 *
 *   warn_program   over the checked AST (sema's types and conversions, no
 *                  evaluation, microseconds): int-division, broadcast.
 *                  Every command that loads a scene runs it, --at and the
 *                  REPL's loads included.
 *   warn_scene     over the built scene: empty-shape (interval search of
 *                  the root and of every part of a union, with the scene's
 *                  bounds) and, with audit set, gradient (audit.h's
 *                  sampling, what --check has always done).  Only the
 *                  commands that compute the bounds anyway run it: render,
 *                  --check, --emit-glsl, --cross-check, --gl-render,
 *                  --accuracy; never --at, --emit-c or the REPL.
 *
 * A render's own gradient warning (a step that crossed the surface, main.c)
 * is a -Wgradient warning too.
 */
#ifndef SDFC_WARN_H
#define SDFC_WARN_H

#include "diag.h"
#include "scene.h"

/* W(NAME, name, what it catches: the --help line) */
#define WARNINGS(W)                                                                     \
    W(INT_DIVISION, "int-division", "an integer division whose result is used as a float") \
    W(BROADCAST, "broadcast", "an overload reached only by broadcasting numbers to vectors") \
    W(EMPTY_SHAPE, "empty-shape", "a shape with no point inside or on it anywhere")    \
    W(GRADIENT, "gradient", "a field whose gradient exceeds its declared bound")

typedef enum WarnFlag {
#define WARN_ENUM(NAME, name, help) W_##NAME,
    WARNINGS(WARN_ENUM)
#undef WARN_ENUM
    W_COUNT
} WarnFlag;

extern const char *const warn_names[W_COUNT];   /* "int-division", ... */
extern const char *const warn_help[W_COUNT];

/* One warning option, given without its "-W" ("no-broadcast", "error",
 * "error=gradient", "all", a name), applied to p in command-line order:
 * -Werror=NAME also turns NAME on.  false with a reason (an unknown name,
 * and the nearest known one) in why. */
bool warn_option(DiagPolicy *p, const char *opt, char *why, size_t whylen);

/* A warning of kind f at loc (diag_warning_flag with the table's name). */
void warn_at(DiagCtx *d, WarnFlag f, SrcLoc loc, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* The AST pass; prog must have checked without errors. */
void warn_program(const Program *prog, DiagCtx *d);

/* The scene pass (computes the scene's bounds when not yet done). */
void warn_scene(Scene *s, DiagCtx *d, bool audit);

#endif
