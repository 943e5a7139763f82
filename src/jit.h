/* jit.h: a tape as C, and compiled to native code (--emit-c, --jit).
 *
 * jit_emit_c writes a field's tape as one C function over a batch of
 * points, op for op the semantics of tape_ops.inc (the same expressions in
 * the same order, so with -ffp-contract=off the bits are the
 * interpreter's).  It is the project's native reference: the renderer with
 * a compiled field and the same marcher is the bar the interpreter is
 * measured against (docs/performance.md).
 *
 * jit_load compiles that source with the system C compiler into a shared
 * object, caches it by a hash of the source and the compiler command
 * ($XDG_CACHE_HOME/sdfc, else ~/.cache/sdfc), and dlopen()s it.  Without a
 * compiler (or with one that fails) it returns NULL and says why: the
 * caller falls back to the interpreter.
 */
#ifndef SDFC_JIT_H
#define SDFC_JIT_H

#include "tape.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* The C source of output 0 of t as `void NAME(const float *x, const float
 * *y, const float *z, int n, float *out)`, with the includes it needs;
 * header: a comment line put at the top (NULL: none). */
void jit_emit_c(const Tape *t, const char *name, const char *header, FILE *out);

/* The text of src/tape_math.h, which the emitted C carries when it calls
 * sdfc's math functions (build/gen/tape_math_text.c, made by
 * lang/embed_text.sh). */
extern const char jit_math_text[];

typedef struct JitStats {
    double compile_ms;          /* 0 when the object came from the cache */
    bool cached;
    char path[512];             /* the shared object */
} JitStats;

/* The compiled field of t, or NULL with the reason in err.  The object
 * stays loaded until exit. */
TapeNativeFn jit_load(const Tape *t, JitStats *stats, char *err, size_t errlen);

#endif
