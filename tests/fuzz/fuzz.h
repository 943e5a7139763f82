/* fuzz.h: what the libFuzzer targets in tests/fuzz/ share (docs/reliability.md,
 * "Fuzzing").
 *
 * Each target (fuzz_scene.c, fuzz_glsl.c, fuzz_repl.c) checks the stdlib
 * prelude once, in LLVMFuzzerInitialize, and starts every input's load from
 * it (sema_load_with): a load then costs what the input costs, not the 665
 * lines of stdlib/core.sdf.  An input is the text of a scene file, or of
 * REPL lines for fuzz_repl; it is loaded as "fuzz.sdf" from the folder the
 * fuzzer runs in, so an import may reach the .sdf files found there.
 *
 * Diagnostics are printed (source line and caret included) to /dev/null:
 * the printer is part of what is under test.  A target returns 0 for every
 * input; what it looks for is a crash, a sanitizer report, a timeout or
 * running out of memory.
 */
#ifndef SDFC_FUZZ_H
#define SDFC_FUZZ_H

#include "diag.h"
#include "mem.h"
#include "sema.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

const char *__asan_default_options(void);

/* ASan keeps freed memory in quarantine (256 MB by default) to catch a use
 * after free; each input allocates and frees its arena, so the default
 * makes every input touch fresh pages, half of its time.  16 MB still
 * holds many inputs' worth.  ASAN_OPTIONS overrides it. */
const char *__asan_default_options(void)
{
    return "quarantine_size_mb=16";
}

static Prelude *fuzz_prelude;
static FILE *fuzz_null;           /* where diagnostics and REPL output go */

/* The prelude, once per process; exits when it does not check (a broken
 * stdlib would make every input look the same). */
static inline void fuzz_init(void)
{
    DiagCtx *diag = diag_new();
    fuzz_prelude = sema_prelude_new(diag);
    if (!fuzz_prelude) {
        diag_print(diag, stderr);
        fprintf(stderr, "fuzz: the stdlib prelude does not check\n");
        exit(1);
    }
    diag_free(diag);
    fuzz_null = fopen("/dev/null", "w");
    if (!fuzz_null) {
        perror("fuzz: /dev/null");
        exit(1);
    }
}

/* The input as a NUL-terminated string in arena (the lexer stops at a NUL
 * byte, as it does for a file's text; sdfc reports that NUL before). */
static inline char *fuzz_text(Arena *arena, const uint8_t *data, size_t size)
{
    return arena_strndup(arena, (const char *)data, size);
}

#endif
