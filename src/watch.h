/* watch.h: render again whenever the scene or one of its imports changes
 * (sdfc SCENE.sdf -o OUT --watch; docs/cli.md, "--watch").
 *
 * watch_run calls render() once, then waits on inotify(7) for a change to
 * any file the last render noted (watch_note: the scene, each import by its
 * real path, an import that was not found where it was looked for) and
 * calls it again, until SIGINT, SIGTERM or SIGHUP arrives while it waits.
 *
 * It watches the folders that hold the files, not the files, so an editor
 * that saves by writing a new file and renaming it over the old one (vim,
 * VS Code) is seen like one that writes in place; a folder removed or
 * moved away is watched again once it is back.  A burst of events (a save
 * is often several) makes one render: the render starts once no event has
 * come for WATCH_QUIET_MS.  The files are those of the latest render, so
 * an import added by an edit is watched from then on; after a failed
 * render the earlier files stay watched too.
 *
 * render() prints its own diagnostics; watch_run prints to stderr one line
 * per render, its time and what became of OUT.  A failed render leaves
 * OUT as it was (the writer is whole or not at all, outfile.h).
 *
 * Returns 0 after a signal that came while it waited; a signal during a
 * render ends the process as it would without --watch (the temporary
 * removed, the signal's own status).  The first render's exit status 3
 * (the scene cannot be read, the image not written) is returned at once;
 * later failures wait for the next change.  3 also when inotify cannot be
 * set up.
 */
#ifndef SDFC_WATCH_H
#define SDFC_WATCH_H

enum { WATCH_QUIET_MS = 100 };

typedef struct WatchFiles WatchFiles;

/* Adds a file to watch for the next change (copied). */
void watch_note(WatchFiles *files, const char *path);

/* One load and render of the scene: the exit status a run without
 * --watch would have; it notes the files its load read or looked for. */
typedef int (*WatchRender)(void *user, WatchFiles *files);

/* scene: the scene file as given (always watched); out: the image, for
 * the messages. */
int watch_run(const char *scene, const char *out, WatchRender render, void *user);

#endif
