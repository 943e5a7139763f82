/* outfile.c: writing outputs without harming the file system (outfile.h).
 *
 * A target is judged once (judge_target: follow the symlinks, look at what
 * is there and at its folder), then written in one of two ways: through a
 * temporary beside it, renamed into place, or directly.  The temporary's
 * name is handed to a signal handler while it exists (arm, disarm). */
#include "outfile.h"

#include "diag.h"
#include "mem.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- removing the temporary on a signal ------------------------------------- */

static const int cleanup_signals[] = { SIGINT, SIGTERM, SIGHUP, SIGPIPE };
enum { NSIGNALS = sizeof cleanup_signals / sizeof cleanup_signals[0] };

static char armed_path[PATH_MAX];
static volatile sig_atomic_t armed;
static struct sigaction saved[NSIGNALS];
static bool installed[NSIGNALS];

/* Async-signal-safe only: unlink, sigaction, raise.  The signal is blocked
 * while this runs, so raise delivers it again, under the program's own
 * handling, as soon as the handler returns. */
static void on_signal(int sig)
{
    if (armed)
        unlink(armed_path);
    for (int i = 0; i < NSIGNALS; i++)
        if (cleanup_signals[i] == sig)
            sigaction(sig, &saved[i], NULL);
    raise(sig);
}

void outfile_abandon(void)
{
    if (armed)
        unlink(armed_path);
    armed = 0;
}

static void arm(const char *tmp)
{
    size_t n = strlen(tmp);
    if (n >= sizeof armed_path)
        return;                          /* cannot be: mkstemps made it under PATH_MAX */
    memcpy(armed_path, tmp, n + 1);
    armed = 1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < NSIGNALS; i++)
        sigaddset(&sa.sa_mask, cleanup_signals[i]);
    for (int i = 0; i < NSIGNALS; i++) {
        installed[i] = false;
        if (sigaction(cleanup_signals[i], NULL, &saved[i]) != 0)
            continue;
        if (!(saved[i].sa_flags & SA_SIGINFO) && saved[i].sa_handler == SIG_IGN)
            continue;                    /* ignored (nohup, a background job): stays so */
        installed[i] = sigaction(cleanup_signals[i], &sa, NULL) == 0;
    }
}

static void disarm(void)
{
    for (int i = 0; i < NSIGNALS; i++)
        if (installed[i]) {
            sigaction(cleanup_signals[i], &saved[i], NULL);
            installed[i] = false;
        }
    armed = 0;
}


/* ---- judging the target ------------------------------------------------------ */

typedef struct Target {
    char *path;                 /* symlinks followed; mem_alloc'ed */
    bool direct;                /* written in place */
    bool exists;
    struct stat st;             /* when it exists */
} Target;

enum { MAX_LINKS = 40 };        /* as the kernel's own limit on a path's links */

/* The folder part of path with its slash ("" for none), mem_alloc'ed. */
static char *folder_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) + 1 : 0;
    char *d = mem_alloc(n + 1);
    memcpy(d, path, n);
    return d;
}

/* Whether the folder holding path lies in /proc, where links name open
 * files (/dev/stdout, /dev/fd/N, /proc/self/fd/N), not paths. */
static bool in_proc(const char *path)
{
    char *dir = folder_of(path);
    char real[PATH_MAX];
    bool yes = realpath(*dir ? dir : ".", real) &&
               (!strcmp(real, "/proc") || !strncmp(real, "/proc/", 6));
    mem_free(dir);
    return yes;
}

/* The path with the symlinks at its end followed, until what is named is
 * not a link, does not exist, or lies in /proc (then *direct). */
static char *follow_links(const char *path, bool *direct, char *err, size_t errlen)
{
    char *cur = mem_strdup(path);
    for (int hops = 0;; hops++) {
        struct stat ls;
        if (lstat(cur, &ls) != 0 || !S_ISLNK(ls.st_mode))
            return cur;
        if (in_proc(cur)) {
            *direct = true;
            return cur;
        }
        char link[PATH_MAX];
        ssize_t n = hops < MAX_LINKS ? readlink(cur, link, sizeof link - 1) : -1;
        if (n < 0) {
            errbuf_printf(err, errlen, "%s", hops < MAX_LINKS ? strerror(errno)
                                                              : strerror(ELOOP));
            mem_free(cur);
            return NULL;
        }
        link[n] = '\0';
        char *dir = link[0] == '/' ? mem_strdup("") : folder_of(cur);
        size_t len = strlen(dir) + (size_t)n + 1;
        char *next = mem_alloc(len);
        snprintf(next, len, "%s%s", dir, link);
        mem_free(dir);
        mem_free(cur);
        cur = next;
    }
}

/* Decides how path is written, or why it cannot be (err). */
static bool judge_target(const char *path, Target *t, char *err, size_t errlen)
{
    memset(t, 0, sizeof *t);
    if (!*path) {
        errbuf_printf(err, errlen, "no file name");
        return false;
    }
    t->path = follow_links(path, &t->direct, err, errlen);
    if (!t->path)
        return false;
    if (stat(t->path, &t->st) == 0) {
        t->exists = true;
        if (S_ISDIR(t->st.st_mode)) {
            errbuf_printf(err, errlen, "it is a directory");
            goto refused;
        }
        if (t->direct || !S_ISREG(t->st.st_mode)) {
            t->direct = true;
            if (access(t->path, W_OK) != 0) {
                errbuf_printf(err, errlen, "%s", strerror(errno));
                goto refused;
            }
            return true;
        }
        if (!(t->st.st_mode & 0222)) {
            errbuf_printf(err, errlen, "the file is write-protected (mode %04o); "
                          "sdfc does not replace it", (unsigned)(t->st.st_mode & 07777));
            goto refused;
        }
        if (access(t->path, W_OK) != 0) {
            errbuf_printf(err, errlen, "%s", strerror(errno));
            goto refused;
        }
    } else if (errno != ENOENT || t->direct) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        goto refused;
    }
    const char *base = strrchr(t->path, '/');
    if (base && !base[1]) {
        errbuf_printf(err, errlen, "no file name after the last '/'");
        goto refused;
    }
    /* the folder the temporary and the file will be made in */
    char *dir = folder_of(t->path);
    const char *d = *dir ? dir : ".";
    struct stat ds;
    int e = stat(d, &ds) != 0 ? errno : !S_ISDIR(ds.st_mode) ? ENOTDIR
          : access(d, W_OK | X_OK) != 0 ? errno : 0;
    if (e)
        errbuf_printf(err, errlen, "cannot create a file in '%s': %s", d, strerror(e));
    mem_free(dir);
    if (!e)
        return true;
refused:
    mem_free(t->path);
    t->path = NULL;
    return false;
}

bool outfile_check(const char *path, char *err, size_t errlen)
{
    Target t;
    if (!judge_target(path, &t, err, errlen))
        return false;
    mem_free(t.path);
    return true;
}


/* ---- opening ----------------------------------------------------------------- */

/* The extension of a path's file name, with its dot ("" for none). */
static const char *extension_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    return dot && dot != base ? dot : "";
}

/* Creates `DIR PREFIX STEM.XXXXXX EXT` (XXXXXX random letters and digits,
 * the file new, mode 0600) where STEM is base's file name without its
 * extension and EXT the extension of the name the user gave (writers go
 * by it: a link out.exr to data.bin is still written as EXR); *tmp
 * receives the name.  The name is armed for the signal handler before the
 * file is created, so that no moment leaves a temporary the handler would
 * not remove.  -1 with errno on failure. */
static int make_temp(const char *dir, const char *prefix, const char *base, const char *ext,
                     char **tmp)
{
    static const char letters[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
    size_t stemlen = strlen(base) - strlen(extension_of(base));
    size_t n = strlen(dir) + strlen(prefix) + stemlen + 8 + strlen(ext) + 1;
    char *name = mem_alloc(n);
    snprintf(name, n, "%s%s%.*s.XXXXXX%s", dir, prefix, (int)stemlen, base, ext);
    char *x = name + strlen(name) - strlen(ext) - 6;
    int e = EEXIST;
    for (int attempt = 0; attempt < 100 && e == EEXIST; attempt++) {
        unsigned char r[6];
        if (getentropy(r, sizeof r) != 0) {
            e = errno;
            break;
        }
        for (int i = 0; i < 6; i++)
            x[i] = letters[r[i] % (sizeof letters - 1)];
        struct stat st;
        if (lstat(name, &st) == 0)
            continue;                    /* taken: never armed, never removed */
        arm(name);
        int fd = open(name, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd >= 0) {
            *tmp = name;
            return fd;
        }
        e = errno;
        disarm();
    }
    mem_free(name);
    *tmp = NULL;
    errno = e;
    return -1;
}

static bool open_output(OutFile *of, const char *path, bool by_name, char *err, size_t errlen)
{
    memset(of, 0, sizeof *of);
    Target t;
    if (!judge_target(path, &t, err, errlen))
        return false;
    of->target = t.path;
    of->direct = t.direct;
    const char *slash = strrchr(t.path, '/');
    const char *base = slash ? slash + 1 : t.path;
    int fd;
    if (t.direct && by_name) {
        /* the writer wants a file it can seek in: a staging copy */
        const char *tmpdir = getenv("TMPDIR");
        size_t n = strlen(tmpdir && *tmpdir ? tmpdir : "/tmp") + 2;
        char *dir = mem_alloc(n);
        snprintf(dir, n, "%s/", tmpdir && *tmpdir ? tmpdir : "/tmp");
        fd = make_temp(dir, ".sdfc-", base, extension_of(path), &of->tmp);
        if (fd < 0)
            errbuf_printf(err, errlen, "cannot create a staging file in '%s': %s", dir,
                          strerror(errno));
        mem_free(dir);
    } else if (t.direct) {
        fd = open(t.path, O_WRONLY | O_NOCTTY | (S_ISREG(t.st.st_mode) ? O_TRUNC : 0));
        if (fd < 0)
            errbuf_printf(err, errlen, "%s", strerror(errno));
    } else {
        char *dir = folder_of(t.path);
        fd = make_temp(dir, ".", base, extension_of(path), &of->tmp);
        if (fd < 0) {
            errbuf_printf(err, errlen, "cannot create a file in '%s': %s", *dir ? dir : ".",
                          strerror(errno));
        } else if (t.exists) {           /* the replaced file's owner and mode */
            if (t.st.st_uid != geteuid() || t.st.st_gid != getegid())
                (void)fchown(fd, t.st.st_uid, t.st.st_gid);
            (void)fchmod(fd, t.st.st_mode & 07777);
        } else {                         /* mkstemps makes 0600: give the usual mode */
            mode_t mask = umask(0);
            umask(mask);
            (void)fchmod(fd, 0666 & ~mask);
        }
        mem_free(dir);
    }
    if (fd < 0) {
        mem_free(of->target);
        of->target = NULL;
        return false;
    }
    if (by_name) {
        close(fd);
        of->write_path = of->tmp;
        return true;
    }
    of->f = fdopen(fd, "wb");
    if (!of->f) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        close(fd);
        outfile_commit(of, false, NULL, 0);
        return false;
    }
    return true;
}

bool outfile_open(OutFile *of, const char *path, char *err, size_t errlen)
{
    return open_output(of, path, false, err, errlen);
}

bool outfile_open_path(OutFile *of, const char *path, char *err, size_t errlen)
{
    return open_output(of, path, true, err, errlen);
}


/* ---- committing -------------------------------------------------------------- */

/* Copies the file at from into the direct target to (a FIFO, a device). */
static bool copy_into(const char *from, const OutFile *of, char *err, size_t errlen)
{
    int in = open(from, O_RDONLY);
    if (in < 0) {
        errbuf_printf(err, errlen, "cannot read the staging file: %s", strerror(errno));
        return false;
    }
    struct stat st;
    bool reg = stat(of->target, &st) == 0 && S_ISREG(st.st_mode);
    int out = open(of->target, O_WRONLY | O_NOCTTY | (reg ? O_TRUNC : 0));
    bool ok = out >= 0;
    if (!ok)
        errbuf_printf(err, errlen, "%s", strerror(errno));
    static char buf[1 << 16];
    while (ok) {
        ssize_t n = read(in, buf, sizeof buf);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            errbuf_printf(err, errlen, "cannot read the staging file: %s", strerror(errno));
            ok = false;
        }
        if (n <= 0)
            break;
        for (ssize_t done = 0; ok && done < n;) {
            ssize_t w = write(out, buf + done, (size_t)(n - done));
            if (w < 0 && errno == EINTR)
                continue;
            if (w < 0) {
                errbuf_printf(err, errlen, "%s", strerror(errno));
                ok = false;
            } else {
                done += w;
            }
        }
    }
    if (out >= 0 && close(out) != 0 && ok) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        ok = false;
    }
    close(in);
    return ok;
}

/* Makes a temporary's data durable before it replaces anything. */
static bool sync_file(const char *path, char *err, size_t errlen)
{
    int fd = open(path, O_RDONLY);
    bool ok = fd >= 0 && fsync(fd) == 0;
    if (!ok)
        errbuf_printf(err, errlen, "%s", strerror(errno));
    if (fd >= 0)
        close(fd);
    return ok;
}

bool outfile_commit(OutFile *of, bool ok, char *err, size_t errlen)
{
    if (!of->target)
        return false;
    if (of->f) {
        if (fflush(of->f) != 0 && ok) {
            errbuf_printf(err, errlen, "%s", strerror(errno));
            ok = false;
        }
        if (ferror(of->f) && ok) {
            errbuf_printf(err, errlen, "write error");
            ok = false;
        }
        if (ok && of->tmp && fsync(fileno(of->f)) != 0) {
            errbuf_printf(err, errlen, "%s", strerror(errno));
            ok = false;
        }
        if (fclose(of->f) != 0 && ok) {
            errbuf_printf(err, errlen, "%s", strerror(errno));
            ok = false;
        }
        of->f = NULL;
    } else if (ok && of->tmp && !of->direct) {
        ok = sync_file(of->tmp, err, errlen);
    }
    if (of->tmp) {
        if (ok && of->direct)
            ok = copy_into(of->tmp, of, err, errlen);
        else if (ok && rename(of->tmp, of->target) != 0) {
            errbuf_printf(err, errlen, "cannot rename the temporary file: %s", strerror(errno));
            ok = false;
        }
        if (!ok || of->direct)
            unlink(of->tmp);
        disarm();
    }
    mem_free(of->tmp);
    mem_free(of->target);
    memset(of, 0, sizeof *of);
    return ok;
}
