/* source.c: reading scene text within the input budget (source.h). */
#include "source.h"

#include "limit.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

/* Reads a stream into the arena, up to its first NUL byte (the lexer
 * would stop there anyway, and /dev/zero never ends) and at most the
 * input limit (limit.h): *nul_at is where a NUL stood (-1: none).  NULL
 * with errno set on failure, EFBIG past the limit. */
char *source_read_stream(Arena *a, FILE *f, long *nul_at)
{
    size_t max = (size_t)(limits()->input_mb * 1024 * 1024);
    size_t len = 0, cap = 4096;
    char *buf = mem_alloc(cap);
    *nul_at = -1;
    for (;;) {
        if (len + 1 >= cap) {
            cap *= 2;
            buf = mem_realloc(buf, cap);
        }
        size_t got = fread(buf + len, 1, cap - len - 1, f);
        char *nul = memchr(buf + len, 0, got);
        len += got;
        if (nul) {
            len = (size_t)(nul - buf);
            *nul_at = (long)len;
            break;
        }
        if (len > max) {
            mem_free(buf);
            errno = EFBIG;
            return NULL;
        }
        if (got == 0)
            break;
    }
    if (*nul_at < 0 && ferror(f)) {
        int err = errno ? errno : EIO;
        mem_free(buf);
        errno = err;
        return NULL;
    }
    char *text = arena_strndup(a, buf, len);
    mem_free(buf);
    return text;
}

/* Why a read failed, for "cannot read 'X': ..." */
const char *source_read_error(Arena *a, int err)
{
    if (err == EFBIG)
        return arena_printf(a, "larger than %g MB (the limit; --limit-input MB raises it)",
                            limits()->input_mb);
    return strerror(err ? err : EIO);
}

/* A NUL byte inside a file would silently end it: report it where it
 * stands (text ends there). */
void source_check_nul(DiagCtx *diag, const char *display, const char *text, long nul_at)
{
    if (nul_at < 0)
        return;
    SrcLoc at = {display, 1, 1};
    for (long i = 0; i < nul_at; i++) {
        if (text[i] == '\n') {
            at.line++;
            at.col = 1;
        } else {
            at.col++;
        }
    }
    diag_error(diag, at, "unexpected character '\\x00' (a NUL byte: is this a text file?)");
}

char *source_read_file(Arena *a, const char *path, long *nul_at)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    errno = 0;
    char *text = source_read_stream(a, f, nul_at);
    int err = errno;
    fclose(f);
    errno = err;
    return text;
}
