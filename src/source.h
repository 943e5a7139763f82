/* source.h: reading a scene's text: files, stdin, `:load`, imports.
 *
 * Every text sdfc compiles is read here, the same way: up to its first NUL
 * byte (the lexer would stop there anyway, and /dev/zero never ends) and
 * at most the input budget (limit.h, --limit-input), so that no input can
 * eat memory before the front end sees it (docs/reliability.md).  What to
 * read, and whether an import may be read at all (--sandbox), is sema's
 * business (sema.c, resolve_import).
 */
#ifndef SDFC_SOURCE_H
#define SDFC_SOURCE_H

#include "diag.h"
#include "mem.h"

#include <stdio.h>

/* The text of a stream or a file, in the arena, NUL-terminated, ending at
 * the first NUL byte read (*nul_at: where it stood, -1: none).  NULL with
 * errno set on failure: EFBIG past the input budget. */
char *source_read_stream(Arena *a, FILE *f, long *nul_at);
char *source_read_file(Arena *a, const char *path, long *nul_at);

/* Why a read failed, for "cannot read 'X': ...". */
const char *source_read_error(Arena *a, int err);

/* Reports the NUL byte a read stopped at (nul_at >= 0) where it stood in
 * text, as an error of display: the rest of the file is not read. */
void source_check_nul(DiagCtx *diag, const char *display, const char *text, long nul_at);

#endif
