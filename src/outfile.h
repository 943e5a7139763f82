/* outfile.h: every file sdfc writes, written so that it respects the file
 * system (docs/reliability.md, "What the output writer promises").
 *
 * The target is the path the user gave with symlinks followed to the end
 * (a link to a file that does not exist yet: that file).  Then:
 *
 * - A regular file, or none yet: the data goes to a temporary
 *   `.stem.XXXXXX.ext` in the target's folder (the extension kept, for
 *   writers that go by it), which outfile_commit renames over the target
 *   only when everything written succeeded, else removes.  So a failure
 *   never leaves a partial file and never harms an existing one, and a
 *   symlink stays a symlink.  An existing file keeps its permissions (and,
 *   when allowed, its owner); a new one gets what an ordinary new file
 *   gets.
 * - Anything else (a character device such as /dev/null, a FIFO, a
 *   socket, /dev/stdout and other /proc/self/fd links): written directly,
 *   never replaced.  Such a target cannot be made whole-or-nothing.
 *
 * Refused, before anything is written: a target that is a folder, a folder
 * that does not exist or cannot be written, an existing file that has no
 * write permission (even for root, as rm(1) asks first), an empty name.
 * outfile_check says the same without creating anything, so that a long
 * render can be refused before it starts.
 *
 * While a temporary exists, SIGINT, SIGTERM, SIGHUP and SIGPIPE remove it
 * (a handler that only calls unlink, sigaction and raise) and then take
 * their usual course with the handlers the program had, so the exit status
 * is the signal's.  A signal that was ignored stays ignored.  One OutFile
 * at a time may be open.
 *
 * Errors come back as the reason only; the caller names the file.
 */
#ifndef SDFC_OUTFILE_H
#define SDFC_OUTFILE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

typedef struct OutFile {
    FILE *f;                    /* write here (NULL after outfile_open_path) */
    const char *write_path;     /* outfile_open_path: the file to create and write by name */
    char *target;               /* the target, symlinks followed */
    char *tmp;                  /* the temporary (beside the target, or the staging copy) */
    bool direct;                /* the target is written in place (not a regular file) */
} OutFile;

/* Whether path could be written, as outfile_open would judge it. */
bool outfile_check(const char *path, char *err, size_t errlen);

/* Opens the output: of->f is where to write. */
bool outfile_open(OutFile *of, const char *path, char *err, size_t errlen);

/* For a writer that wants a file name, not a FILE (the image plugin): of->f
 * is NULL and of->write_path names an empty file of the same extension to
 * write over.  For a direct target that is a temporary in $TMPDIR (else
 * /tmp) whose bytes outfile_commit copies into the target. */
bool outfile_open_path(OutFile *of, const char *path, char *err, size_t errlen);

/* ok: whether the caller's own writing succeeded.  Flushes and closes
 * (fsync for a temporary), then renames or copies, or removes the
 * temporary.  Returns whether the target now holds the data. */
bool outfile_commit(OutFile *of, bool ok, char *err, size_t errlen);

/* Removes the temporary being written, if any: for a run that ends at once
 * (--limit-time, --limit-memory).  Async-signal-safe (unlink only). */
void outfile_abandon(void);

#endif
