/* watch.c: render again on every change (watch.h).
 *
 * The files of the last render are kept as folder and name; each folder
 * holding one is watched by inotify for the events that change a name in
 * it (written, created, renamed to or from, deleted, its attributes
 * touched) and for its own removal.  A signal that comes while sdfc waits
 * is turned into a byte on a pipe that the wait polls beside inotify (the
 * signal may reach any thread: deep.h blocks SIGINT and SIGTERM on the
 * thread that runs this); one that comes during a render takes its usual
 * course, the handler standing aside.
 */
#include "watch.h"

#include "mem.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/inotify.h>
#include <time.h>
#include <unistd.h>

enum { EXIT_IO = 3 };
/* How long a burst may hold a render back, and how often a folder that is
 * gone is looked for again. */
enum { WATCH_BURST_MS = 2000, WATCH_RETRY_MS = 250 };

typedef struct Watched {
    char *dir;                  /* the folder, resolved when it exists */
    char *name;                 /* the file's name in it */
} Watched;

struct WatchFiles {
    Watched *f;
    int n, cap;
};

typedef struct Folder {
    char *path;
    int wd;                     /* -1: not watched (it is gone) */
} Folder;

typedef struct Watcher {
    int fd;                     /* inotify */
    WatchFiles files;
    Folder *dirs;
    int ndirs, capdirs;
} Watcher;

/* ---- the files ------------------------------------------------------------------- */

void watch_note(WatchFiles *w, const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? (slash == path ? mem_strdup("/") : mem_strdup(path)) : mem_strdup(".");
    if (slash && slash != path)
        dir[slash - path] = '\0';
    const char *name = slash ? slash + 1 : path;
    char real[PATH_MAX];
    if (realpath(dir, real)) {
        mem_free(dir);
        dir = mem_strdup(real);
    }
    for (int i = 0; i < w->n; i++)
        if (!strcmp(w->f[i].dir, dir) && !strcmp(w->f[i].name, name)) {
            mem_free(dir);
            return;
        }
    if (w->n == w->cap) {
        w->cap = w->cap ? 2 * w->cap : 8;
        w->f = mem_realloc(w->f, (size_t)w->cap * sizeof *w->f);
    }
    w->f[w->n++] = (Watched){ dir, mem_strdup(name) };
}

static void files_free(WatchFiles *w)
{
    for (int i = 0; i < w->n; i++) {
        mem_free(w->f[i].dir);
        mem_free(w->f[i].name);
    }
    mem_free(w->f);
    memset(w, 0, sizeof *w);
}

/* ---- the folders ----------------------------------------------------------------- */

static const uint32_t folder_events = IN_CLOSE_WRITE | IN_MODIFY | IN_ATTRIB | IN_CREATE |
                                      IN_DELETE | IN_MOVED_FROM | IN_MOVED_TO | IN_DELETE_SELF |
                                      IN_MOVE_SELF | IN_ONLYDIR;

static bool wd_shared(const Watcher *w, int k)
{
    for (int i = 0; i < w->ndirs; i++)
        if (i != k && w->dirs[i].wd == w->dirs[k].wd)
            return true;
    return false;
}

/* Watches exactly the folders of the files: new ones added, unused ones
 * dropped, missing ones tried again.  *returned: a folder that was gone
 * is watched again (what it holds may have changed).  Returns whether
 * every folder is watched. */
static bool sync_folders(Watcher *w, bool *returned)
{
    for (int k = 0; k < w->ndirs;) {
        bool used = false;
        for (int i = 0; i < w->files.n && !used; i++)
            used = !strcmp(w->files.f[i].dir, w->dirs[k].path);
        if (used) {
            k++;
            continue;
        }
        if (w->dirs[k].wd >= 0 && !wd_shared(w, k))
            inotify_rm_watch(w->fd, w->dirs[k].wd);
        mem_free(w->dirs[k].path);
        w->dirs[k] = w->dirs[--w->ndirs];
    }
    for (int i = 0; i < w->files.n; i++) {
        bool known = false;
        for (int k = 0; k < w->ndirs && !known; k++)
            known = !strcmp(w->files.f[i].dir, w->dirs[k].path);
        if (known)
            continue;
        if (w->ndirs == w->capdirs) {
            w->capdirs = w->capdirs ? 2 * w->capdirs : 8;
            w->dirs = mem_realloc(w->dirs, (size_t)w->capdirs * sizeof *w->dirs);
        }
        w->dirs[w->ndirs++] = (Folder){ mem_strdup(w->files.f[i].dir), -2 };
    }
    bool all = true;
    for (int k = 0; k < w->ndirs; k++) {
        if (w->dirs[k].wd >= 0)
            continue;
        bool was_gone = w->dirs[k].wd == -1;
        w->dirs[k].wd = inotify_add_watch(w->fd, w->dirs[k].path, folder_events);
        if (w->dirs[k].wd < 0) {
            w->dirs[k].wd = -1;
            all = false;
        } else if (was_gone && returned) {
            *returned = true;
        }
    }
    return all;
}

/* Reads the events there are; true when one concerns a watched file (or
 * a watched folder went away, or events were lost). */
static bool read_events(Watcher *w)
{
    bool relevant = false;
    char buf[8192] __attribute__((aligned(__alignof__(struct inotify_event))));
    for (;;) {
        ssize_t n = read(w->fd, buf, sizeof buf);
        if (n <= 0)
            return relevant;
        for (char *p = buf; p < buf + n;) {
            const struct inotify_event *ev = (const struct inotify_event *)p;
            p += sizeof *ev + ev->len;
            if (ev->mask & IN_Q_OVERFLOW) {
                relevant = true;
                continue;
            }
            for (int k = 0; k < w->ndirs; k++) {
                Folder *d = &w->dirs[k];
                if (d->wd != ev->wd)
                    continue;
                if (ev->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) {
                    if ((ev->mask & IN_MOVE_SELF) && !wd_shared(w, k))
                        inotify_rm_watch(w->fd, d->wd);   /* it watches another path now */
                    d->wd = -1;
                    relevant = true;
                    continue;
                }
                if (!ev->len)
                    continue;
                for (int i = 0; i < w->files.n; i++)
                    if (!strcmp(w->files.f[i].dir, d->path) && !strcmp(w->files.f[i].name, ev->name))
                        relevant = true;
            }
        }
    }
}

/* ---- signals ----------------------------------------------------------------------- */

static const int stop_signals[] = { SIGINT, SIGTERM, SIGHUP };
enum { NSTOP = sizeof stop_signals / sizeof stop_signals[0] };

static volatile sig_atomic_t waiting, stop_signal;
static int wake_pipe[2] = { -1, -1 };
static struct sigaction saved[NSTOP];
static bool installed[NSTOP];

/* Async-signal-safe only: write, sigaction, raise.  While waiting: wake
 * the wait.  Else: the signal's usual course (the default action, as the
 * program had it before watch_run; outfile.h has removed its temporary
 * first when one was being written). */
static void on_stop(int sig)
{
    if (waiting) {
        stop_signal = sig;
        ssize_t r = write(wake_pipe[1], "", 1);
        (void)r;
        return;
    }
    for (int i = 0; i < NSTOP; i++)
        if (stop_signals[i] == sig)
            sigaction(sig, &saved[i], NULL);
    raise(sig);
}

static void install_stop(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < NSTOP; i++) {
        installed[i] = false;
        if (sigaction(stop_signals[i], NULL, &saved[i]) != 0)
            continue;
        if (!(saved[i].sa_flags & SA_SIGINFO) && saved[i].sa_handler == SIG_IGN)
            continue;                    /* ignored (nohup): stays so */
        installed[i] = sigaction(stop_signals[i], &sa, NULL) == 0;
    }
}

static void remove_stop(void)
{
    for (int i = 0; i < NSTOP; i++)
        if (installed[i])
            sigaction(stop_signals[i], &saved[i], NULL);
}

/* ---- the loop ------------------------------------------------------------------------ */

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static void clock_text(char buf[16])
{
    time_t t = time(NULL);
    struct tm tm;
    if (!localtime_r(&t, &tm) || !strftime(buf, 16, "%H:%M:%S", &tm))
        snprintf(buf, 16, "--:--:--");
}

/* Waits for a change to a watched file and for the burst it starts to
 * end; false when a stop signal came instead. */
static bool wait_for_change(Watcher *w)
{
    struct pollfd pf[2] = { { w->fd, POLLIN, 0 }, { wake_pipe[0], POLLIN, 0 } };
    bool changed = false;
    while (!changed) {
        if (stop_signal)
            return false;
        bool all = sync_folders(w, &changed);
        if (changed)
            break;
        int r = poll(pf, 2, all ? -1 : WATCH_RETRY_MS);
        if (stop_signal)
            return false;
        if (r > 0 && (pf[0].revents & POLLIN))
            changed = read_events(w);
    }
    /* the burst: until WATCH_QUIET_MS without an event, at most WATCH_BURST_MS */
    double start = now_ms();
    while (now_ms() - start < WATCH_BURST_MS) {
        int r = poll(pf, 2, WATCH_QUIET_MS);
        if (stop_signal)
            return false;
        if (r <= 0)
            break;
        if (pf[0].revents & POLLIN)
            read_events(w);
    }
    return true;
}

/* The files of this render replace the last one's; after a failure the
 * last one's stay too (a scene that failed to load names fewer). */
static void take_files(Watcher *w, WatchFiles *next, bool failed)
{
    if (failed)
        for (int i = 0; i < w->files.n; i++) {
            char path[2 * PATH_MAX + 2];
            snprintf(path, sizeof path, "%s/%s", w->files.f[i].dir, w->files.f[i].name);
            watch_note(next, path);
        }
    files_free(&w->files);
    w->files = *next;
    memset(next, 0, sizeof *next);
}

int watch_run(const char *scene, const char *out, WatchRender render, void *user)
{
    Watcher w;
    memset(&w, 0, sizeof w);
    w.fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (w.fd < 0 || pipe2(wake_pipe, O_NONBLOCK | O_CLOEXEC) != 0) {
        fprintf(stderr, "sdfc: --watch: cannot watch files: %s\n", strerror(errno));
        if (w.fd >= 0)
            close(w.fd);
        return EXIT_IO;
    }
    stop_signal = 0;
    waiting = 0;
    install_stop();
    int rc = 0, shown = -1;
    for (int round = 0;; round++) {
        WatchFiles next = {0};
        watch_note(&next, scene);
        double t0 = now_ms();
        int st = render(user, &next);
        double ms = now_ms() - t0;
        char clock[16];
        clock_text(clock);
        if (st == 0)
            fprintf(stderr, "sdfc: [%s] wrote %s in %.2f s\n", clock, out, ms / 1e3);
        else
            fprintf(stderr, "sdfc: [%s] %s kept as it was: the render failed (status %d)\n", clock,
                    out, st);
        take_files(&w, &next, st != 0);
        if (round == 0 && st == EXIT_IO) {
            rc = st;
            break;
        }
        if (w.files.n != shown) {
            shown = w.files.n;
            fprintf(stderr, "sdfc: watching %d file%s for changes (Ctrl-C ends)\n", shown,
                    shown == 1 ? "" : "s");
        }
        fflush(stderr);
        waiting = 1;
        bool go = wait_for_change(&w);
        waiting = 0;
        if (!go || stop_signal)
            break;
    }
    waiting = 0;
    remove_stop();
    files_free(&w.files);
    for (int k = 0; k < w.ndirs; k++)
        mem_free(w.dirs[k].path);
    mem_free(w.dirs);
    close(w.fd);
    close(wake_pipe[0]);
    close(wake_pipe[1]);
    wake_pipe[0] = wake_pipe[1] = -1;
    return rc;
}
