/* outfile.h: a file written whole or not at all.
 *
 * outfile_open creates a temporary `.stem.XXXXXX.ext` beside the target (in
 * its folder, so the rename cannot cross file systems; the extension kept,
 * for writers that go by it), with the permissions an ordinary new file
 * gets.  outfile_commit closes it and, when everything written so far
 * succeeded, renames it over the target; otherwise it removes it.  So a
 * failure never leaves a partial file and never harms an existing one.
 * Every output sdfc writes itself goes through here (images: image.c;
 * text: main.c).  Errors come back as the reason only; the caller names
 * the file.
 */
#ifndef SDFC_OUTFILE_H
#define SDFC_OUTFILE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

typedef struct OutFile {
    FILE *f;                    /* write here */
    char *tmp;                  /* the temporary's path */
    const char *path;           /* the target */
} OutFile;

bool outfile_open(OutFile *of, const char *path, char *err, size_t errlen);
/* ok: whether the caller's own writing succeeded. */
bool outfile_commit(OutFile *of, bool ok, char *err, size_t errlen);

#endif
