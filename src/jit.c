/* jit.c: tapes as C, compiled and loaded (see jit.h).
 *
 * The emitted function is one loop over the points with one local per
 * instruction (single assignment, so the compiler keeps the values in
 * registers and vectorises the loop: 8 lanes under -march=native on AVX2).
 * Every op is written as tape_ops.inc defines it, with the float functions
 * of <math.h> that <tgmath.h> picks there, and sin, cos, atan and atan2 as
 * sdfc's own (src/tape_math.h, whose text the build embeds and which is
 * written into the C); constants are hexadecimal float literals, exact.
 * With sin or cos, the loop runs over blocks of 256 points in two passes,
 * as the interpreter's lane loops do: the vectorised one with their fast
 * forms, which marks the points where one does not hold (|argument| >=
 * 2^20, inf, NaN), then those points again, one by one, with the full
 * forms (libm's sinf there), so every point gets the interpreter's bits.  The compiler runs with -ffp-contract=off (no fused
 * multiply-add the interpreter would not do), -fno-math-errno and
 * -fno-trapping-math (so that floor vectorises), as the project's own
 * build, so the compiled field gives the interpreter's bits
 * (tests/unit/test_jit.c checks every op).
 *
 * The cache: NAME = jit-<hash>.so, the hash (64-bit FNV-1a) over the
 * source, the compiler command and the machine, in $XDG_CACHE_HOME/sdfc
 * (else $HOME/.cache/sdfc, else /tmp/sdfc-cache-<uid>).  A new object is
 * compiled to a temporary name in that folder and renamed into place, so
 * two processes compiling the same tape at once never load half a file.
 */
#include "jit.h"

#include "diag.h"
#include "mem.h"

#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

/* ---- the C source ------------------------------------------------------------- */

static void lit(FILE *out, float v)
{
    if (v != v)
        fputs("(0.0f / 0.0f)", out);
    else if (v == __builtin_inff())
        fputs("(1.0f / 0.0f)", out);
    else if (v == -__builtin_inff())
        fputs("(-1.0f / 0.0f)", out);
    else
        fprintf(out, "%af", (double)v);
}

/* The ops whose C is sdfc's own function (src/tape_math.h), and those of
 * them whose fast form needs a second pass for some arguments. */
static bool own_math(TapeOp op)
{
    return op == TOP_SIN || op == TOP_COS || op == TOP_ATAN || op == TOP_ATAN2;
}

static bool uses(const Tape *t, bool (*pred)(TapeOp))
{
    for (int k = 0; k < t->ncode; k++)
        if (pred((TapeOp)t->code[k].op))
            return true;
    return false;
}

static bool trig(TapeOp op) { return op == TOP_SIN || op == TOP_COS; }

/* One local per instruction, `const float vK = ...;`, the inputs named
 * px, py, pz.  fast: sin and cos as their _fast forms, each also marking
 * `far` when its argument is one they do not hold for (the caller
 * recomputes those points with the full forms, the interpreter's
 * tape_ops.inc lane loops' second pass).  writer[r]: the instruction whose
 * value register r holds. */
static void emit_body(const Tape *t, int *writer, bool fast, const char *px, const char *py,
                      const char *pz, const char *indent, FILE *out)
{
    for (int k = 0; k < t->ncode; k++) {
        const TapeInstr *in = &t->code[k];
        int a = writer[in->a], b = writer[in->b], c = writer[in->c];
        fprintf(out, "%sconst float v%d = ", indent, k);
        switch ((TapeOp)in->op) {
        case TOP_CONST: case TOP_TIME: lit(out, in->imm); break;
        case TOP_X: fputs(px, out); break;
        case TOP_Y: fputs(py, out); break;
        case TOP_Z: fputs(pz, out); break;
        case TOP_NEG: fprintf(out, "-v%d", a); break;
        case TOP_ABS: fprintf(out, "fabsf(v%d)", a); break;
        case TOP_SQRT: fprintf(out, "sqrtf(v%d)", a); break;
        case TOP_INVSQRT: fprintf(out, "1.0f / sqrtf(v%d)", a); break;
        case TOP_SQUARE: fprintf(out, "v%d * v%d", a, a); break;
        case TOP_SIN: fprintf(out, fast ? "sdfc_sin_fast(v%d)" : "sdfc_sinf(v%d)", a); break;
        case TOP_COS: fprintf(out, fast ? "sdfc_cos_fast(v%d)" : "sdfc_cosf(v%d)", a); break;
        case TOP_TAN: fprintf(out, "tanf(v%d)", a); break;
        case TOP_ASIN: fprintf(out, "asinf(v%d)", a); break;
        case TOP_ACOS: fprintf(out, "acosf(v%d)", a); break;
        case TOP_ATAN: fprintf(out, "sdfc_atanf(v%d)", a); break;
        case TOP_EXP: fprintf(out, "expf(v%d)", a); break;
        case TOP_LOG: fprintf(out, "logf(v%d)", a); break;
        case TOP_EXP2: fprintf(out, "exp2f(v%d)", a); break;
        case TOP_LOG2: fprintf(out, "log2f(v%d)", a); break;
        case TOP_FLOOR: fprintf(out, "floorf(v%d)", a); break;
        case TOP_CEIL: fprintf(out, "ceilf(v%d)", a); break;
        case TOP_FRACT: fprintf(out, "v%d - floorf(v%d)", a, a); break;
        case TOP_ROUND: fprintf(out, "floorf(v%d + 0.5f)", a); break;
        case TOP_SIGN: fprintf(out, "v%d > 0 ? 1.0f : v%d < 0 ? -1.0f : 0.0f", a, a); break;
        case TOP_NOT: fprintf(out, "v%d == 0 ? 1.0f : 0.0f", a); break;
        case TOP_ADD: fprintf(out, "v%d + v%d", a, b); break;
        case TOP_SUB: fprintf(out, "v%d - v%d", a, b); break;
        case TOP_MUL: fprintf(out, "v%d * v%d", a, b); break;
        case TOP_DIV: fprintf(out, "v%d / v%d", a, b); break;
        case TOP_MIN: fprintf(out, "v%d < v%d ? v%d : v%d", b, a, b, a); break;
        case TOP_MAX: fprintf(out, "v%d < v%d ? v%d : v%d", a, b, b, a); break;
        case TOP_POW: fprintf(out, "powf(v%d, v%d)", a, b); break;
        case TOP_ATAN2: fprintf(out, "sdfc_atan2f(v%d, v%d)", a, b); break;
        case TOP_MOD: fprintf(out, "v%d - v%d * floorf(v%d / v%d)", a, b, a, b); break;
        case TOP_STEP: fprintf(out, "v%d < v%d ? 0.0f : 1.0f", b, a); break;
        case TOP_LT: fprintf(out, "v%d < v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_LE: fprintf(out, "v%d <= v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_GT: fprintf(out, "v%d > v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_GE: fprintf(out, "v%d >= v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_EQ: fprintf(out, "v%d == v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_NE: fprintf(out, "v%d != v%d ? 1.0f : 0.0f", a, b); break;
        case TOP_AND: fprintf(out, "(v%d != 0) & (v%d != 0) ? 1.0f : 0.0f", a, b); break;
        case TOP_OR: fprintf(out, "(v%d != 0) | (v%d != 0) ? 1.0f : 0.0f", a, b); break;
        case TOP_SELECT: fprintf(out, "v%d != 0 ? v%d : v%d", a, b, c); break;
        case TOP_CLAMP:
            /* min(max(a, b), c), each as tape_ops.inc writes it */
            fprintf(out, "v%d < (v%d < v%d ? v%d : v%d) ? v%d : (v%d < v%d ? v%d : v%d)",
                    c, a, b, b, a, c, a, b, b, a);
            break;
        case TOP_MIX: fprintf(out, "v%d + (v%d - v%d) * v%d", a, b, a, c); break;
        case TOP_FMA_UNUSED: fprintf(out, "v%d * v%d + v%d", a, b, c); break;
        case TOP_COUNT: fputs("0.0f", out); break;
        }
        fputs(";\n", out);
        if (fast && trig((TapeOp)in->op))
            fprintf(out, "%sfar |= sdfc_trig_far(v%d);\n", indent, a);
        writer[in->out] = k;
    }
}

/* The expression of output 0 after emit_body. */
static void emit_result(const Tape *t, const int *writer, FILE *out)
{
    if (t->noutputs > 0 && t->ncode > 0)
        fprintf(out, "v%d", writer[t->outputs[0]]);
    else
        fputs("0.0f", out);
}

void jit_emit_c(const Tape *t, const char *name, const char *header, FILE *out)
{
    if (header)
        fprintf(out, "/* %s */\n", header);
    fputs("/* The field's tape as C, op for op the interpreter's semantics (src/jit.c).\n"
          " * Compile with -ffp-contract=off to keep the interpreter's bits. */\n"
          "#include <math.h>\n\n", out);
    if (uses(t, own_math))
        fprintf(out, "/* sdfc's math functions, src/tape_math.h */\n%s\n", jit_math_text);
    int *writer = mem_alloc((size_t)t->nregs * sizeof *writer);
    bool two_pass = uses(t, trig);
    if (two_pass) {
        /* the full forms, for the points the vectorised loop marks */
        fprintf(out, "static float %s_far(float px, float py, float pz)\n{\n", name);
        emit_body(t, writer, false, "px", "py", "pz", "    ", out);
        fputs("    return ", out);
        emit_result(t, writer, out);
        fputs(";\n}\n\n", out);
    }
    fprintf(out, "void %s(const float *restrict x, const float *restrict y, "
                 "const float *restrict z, int n, float *restrict out)\n{\n", name);
    if (two_pass) {
        fputs("    for (int i0 = 0; i0 < n; i0 += 256) {\n"
              "        const int m = n - i0 < 256 ? n - i0 : 256;\n"
              "        unsigned char redo[256];\n"
              "        for (int j = 0; j < m; j++) {\n"
              "            const int i = i0 + j;\n"
              "            int far = 0;\n", out);
        emit_body(t, writer, true, "x[i]", "y[i]", "z[i]", "            ", out);
        fputs("            out[i] = ", out);
        emit_result(t, writer, out);
        fputs(";\n            redo[j] = (unsigned char)far;\n        }\n"
              "        for (int j = 0; j < m; j++)\n"
              "            if (redo[j])\n", out);
        fprintf(out, "                out[i0 + j] = %s_far(x[i0 + j], y[i0 + j], z[i0 + j]);\n"
                     "    }\n}\n", name);
    } else {
        fputs("    for (int i = 0; i < n; i++) {\n", out);
        emit_body(t, writer, false, "x[i]", "y[i]", "z[i]", "        ", out);
        fputs("        out[i] = ", out);
        emit_result(t, writer, out);
        fputs(";\n    }\n}\n", out);
    }
    mem_free(writer);
}

/* ---- compiling and loading ------------------------------------------------------ */

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 0x100000001b3ull;
    return h;
}

/* The cache folder (made when missing), or false. */
static bool cache_dir(char *dir, size_t len)
{
    const char *xdg = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    if (xdg && *xdg)
        snprintf(dir, len, "%s/sdfc", xdg);
    else if (home && *home)
        snprintf(dir, len, "%s/.cache/sdfc", home);
    else
        snprintf(dir, len, "/tmp/sdfc-cache-%u", (unsigned)getuid());
    /* each missing level in turn (~/.cache may not exist yet) */
    for (char *p = dir + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            (void)mkdir(dir, 0700);
            *p = '/';
        }
    return mkdir(dir, 0700) == 0 || errno == EEXIST;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* Runs argv (no shell) with stderr to errpath; its exit status, or -1 when
 * it could not start (errno set). */
static int run(char *const argv[], const char *errpath)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, errpath, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    pid_t pid;
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        errno = rc;
        return -1;
    }
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

/* The first line of a file, for an error message. */
static void first_line(const char *path, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    if (fgets(buf, (int)len, f))
        buf[strcspn(buf, "\n")] = '\0';
    fclose(f);
}

static const char *const cc_flags[] = { "-O3", "-march=native", "-ffp-contract=off",
                                        "-fno-math-errno", "-fno-trapping-math", "-fPIC", "-shared", "-w" };
enum { NFLAGS = sizeof cc_flags / sizeof cc_flags[0] };

/* Compiles the source into the shared object `out` in dir: the source
 * and the object are written under temporary names (stem: `dir/jit-HASH.XXXXXX`)
 * and the object renamed to `out` when complete.  Every temporary is
 * removed, whatever happens. */
static bool compile_object(const char *cc, const char *src, size_t srclen, const char *dir,
                           uint64_t h, const char *out, JitStats *stats, char *err, size_t errlen)
{
    char stem[520], cfile[530], tmpso[540], errpath[540];
    snprintf(stem, sizeof stem, "%s/jit-%016llx.XXXXXX", dir, (unsigned long long)h);
    int fd = mkstemp(stem);
    if (fd < 0) {
        errbuf_printf(err, errlen, "cannot write in %s: %s", dir, strerror(errno));
        return false;
    }
    bool wrote = write(fd, src, srclen) == (ssize_t)srclen;
    close(fd);
    /* the compiler picks the language by extension: give it one */
    snprintf(cfile, sizeof cfile, "%s.c", stem);
    snprintf(tmpso, sizeof tmpso, "%s.so", stem);
    snprintf(errpath, sizeof errpath, "%s.err", stem);
    bool ok = false;
    if (!wrote || rename(stem, cfile) != 0) {
        errbuf_printf(err, errlen, "cannot write in %s: %s", dir, strerror(errno));
    } else {
        char *argv[NFLAGS + 8];
        int na = 0;
        argv[na++] = (char *)cc;
        for (int i = 0; i < NFLAGS; i++)
            argv[na++] = (char *)cc_flags[i];
        argv[na++] = "-o";
        argv[na++] = tmpso;
        argv[na++] = cfile;
        argv[na++] = "-lm";
        argv[na] = NULL;
        double t0 = now_ms();
        int rc = run(argv, errpath);
        int why = errno;                 /* run's, before first_line's calls */
        stats->compile_ms = now_ms() - t0;
        if (rc < 0) {
            errbuf_printf(err, errlen, "no C compiler ('%s': %s)", cc, strerror(why));
        } else if (rc != 0) {
            char line[200];
            first_line(errpath, line, sizeof line);
            errbuf_printf(err, errlen, "'%s' failed (exit %d)%s%s", cc, rc, line[0] ? ": " : "",
                          line);
        } else if (rename(tmpso, out) != 0) {
            errbuf_printf(err, errlen, "cannot write in %s: %s", dir, strerror(errno));
        } else {
            ok = true;
        }
    }
    unlink(stem);
    unlink(cfile);
    unlink(tmpso);
    unlink(errpath);
    return ok;
}

TapeNativeFn jit_load(const Tape *t, JitStats *stats, char *err, size_t errlen)
{
    JitStats local;
    if (!stats)
        stats = &local;
    memset(stats, 0, sizeof *stats);
    const char *cc = getenv("SDFC_CC");
    if (!cc || !*cc)
        cc = "cc";

    char *src = NULL;
    size_t srclen = 0;
    FILE *mem = open_memstream(&src, &srclen);
    if (!mem) {
        errbuf_printf(err, errlen, "out of memory");
        return NULL;
    }
    jit_emit_c(t, "sdfc_field", NULL, mem);
    fclose(mem);

    struct utsname un;
    memset(&un, 0, sizeof un);
    (void)uname(&un);
    uint64_t h = fnv(0xcbf29ce484222325ull, src, srclen);
    h = fnv(h, cc, strlen(cc) + 1);
    for (int i = 0; i < NFLAGS; i++)
        h = fnv(h, cc_flags[i], strlen(cc_flags[i]) + 1);
    h = fnv(h, un.machine, strlen(un.machine) + 1);
    h = fnv(h, un.nodename, strlen(un.nodename) + 1);   /* -march=native: this machine's */

    char dir[400];
    void *dl = NULL;
    if (!cache_dir(dir, sizeof dir)) {
        errbuf_printf(err, errlen, "cannot make the cache folder %s: %s", dir, strerror(errno));
    } else {
        snprintf(stats->path, sizeof stats->path, "%s/jit-%016llx.so", dir, (unsigned long long)h);
        if (access(stats->path, R_OK) == 0) {
            dl = dlopen(stats->path, RTLD_NOW | RTLD_LOCAL);
            stats->cached = dl != NULL;
        }
        if (!dl && compile_object(cc, src, srclen, dir, h, stats->path, stats, err, errlen)) {
            dl = dlopen(stats->path, RTLD_NOW | RTLD_LOCAL);
            if (!dl) {
                const char *e = dlerror();
                errbuf_printf(err, errlen, "cannot load %s: %s", stats->path, e ? e : "?");
            }
        }
    }
    free(src);
    if (!dl)
        return NULL;
    TapeNativeFn fn;
    *(void **)&fn = dlsym(dl, "sdfc_field");
    if (!fn)
        errbuf_printf(err, errlen, "%s has no sdfc_field", stats->path);
    return fn;
}
