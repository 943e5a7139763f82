/* outfile.c: writing through a temporary renamed into place (outfile.h). */
#include "outfile.h"

#include "diag.h"
#include "mem.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

bool outfile_open(OutFile *of, const char *path, char *err, size_t errlen)
{
    memset(of, 0, sizeof *of);
    const char *slash = strrchr(path, '/');
    size_t dirlen = slash ? (size_t)(slash - path) + 1 : 0;
    const char *base = path + dirlen;
    const char *dot = strrchr(base, '.');
    size_t extlen = dot && dot != base ? strlen(dot) : 0;   /* with the dot */
    size_t stemlen = strlen(base) - extlen;
    size_t n = dirlen + 1 + stemlen + 7 + extlen + 1;
    of->tmp = mem_alloc(n);
    snprintf(of->tmp, n, "%.*s.%.*s.XXXXXX%s", (int)dirlen, path, (int)stemlen, base,
             extlen ? dot : "");
    int fd = mkstemps(of->tmp, (int)extlen);
    if (fd < 0) {
        errbuf_printf(err, errlen, "cannot create a file in '%.*s': %s",
                      dirlen ? (int)dirlen : 1, dirlen ? path : ".", strerror(errno));
        mem_free(of->tmp);
        of->tmp = NULL;
        return false;
    }
    mode_t mask = umask(0);              /* mkstemps makes 0600: give the usual mode */
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
    of->f = fdopen(fd, "wb");
    if (!of->f) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        close(fd);
        unlink(of->tmp);
        mem_free(of->tmp);
        of->tmp = NULL;
        return false;
    }
    of->path = path;
    return true;
}

bool outfile_commit(OutFile *of, bool ok, char *err, size_t errlen)
{
    if (!of->f)
        return false;
    if (fflush(of->f) != 0 && ok) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        ok = false;
    }
    if (fclose(of->f) != 0 && ok) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        ok = false;
    }
    of->f = NULL;
    if (ok && rename(of->tmp, of->path) != 0) {
        errbuf_printf(err, errlen, "cannot rename the temporary file: %s", strerror(errno));
        ok = false;
    }
    if (!ok)
        unlink(of->tmp);
    mem_free(of->tmp);
    of->tmp = NULL;
    return ok;
}
