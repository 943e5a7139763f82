/* main.c: the sdfc command line (docs/cli.md).
 *
 * Parses the arguments, loads and builds the scene, and runs one command:
 * render to an image (default), --emit-glsl, --at, --check, --repl,
 * --cross-check.  Only this file prints diagnostics and chooses the exit
 * status: 0 success, 1 the scene has errors, 2 bad command line, 3 input or
 * output failure.  The image writer (OpenImageIO) is loaded only by the
 * render command; EGL/GLES only by --cross-check.
 */
#include "audit.h"
#include "crosscheck.h"
#include "deep.h"
#include "frames.h"
#include "glsl.h"
#include "image.h"
#include "jit.h"
#include "mcode.h"
#include "limit.h"
#include "mesh.h"
#include "outfile.h"
#include "pool.h"
#include "render.h"
#include "repl.h"
#include "repl_probe.h"
#include "scene.h"
#include "sema.h"
#include "sweep.h"
#include "tiles.h"
#include "warn.h"
#include "watch.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#ifndef SDFC_VERSION
#define SDFC_VERSION "0.0.0"
#endif

enum { EXIT_SCENE = 1, EXIT_USAGE = 2, EXIT_IO = 3 };

typedef enum {
    CMD_RENDER, CMD_GLSL, CMD_EMIT_C, CMD_AT, CMD_CHECK, CMD_REPL, CMD_CROSSCHECK, CMD_GL_RENDER,
    CMD_ACCURACY, CMD_MERGE
} Command;

typedef struct Options {
    Command cmd;
    const char *scene;          /* NULL: the built-in default scene (render only) */
    const char *out;
    GlslTarget glsl_target;
    const char *glsl_entry;
    float (*at)[3];
    int nat;
    int width, height;          /* 0: the scene's */
    int threads;
    bool stats, quiet;
    float eps, relax, max_dist;
    float refine;               /* 0: the scene's; < 0: off */
    int max_steps;
    int normals;                /* -1: the scene's */
    bool double_precision;
    SweepKnob *knobs;           /* --accuracy: --knob NAME=V1,... (none: the default sweep) */
    int nknobs;
    const char *format;         /* --accuracy: table, csv or json */
    const char *plot_dir;       /* --accuracy: --plot DIR */
    bool jit;                   /* --jit: the field compiled to native code */
    bool interpret;             /* --interpret: no machine code (mcode.h), the interpreter */
    bool no_prune;              /* --no-prune: no tapes pruned per cell */
    unsigned aov;               /* --aov: bits AOV_DEPTH... */
    int naov;
    Limits limits;              /* --limit-NAME, --sandbox */
    DiagPolicy warnings;        /* -Wname, -Wno-name, -Werror[=name], -w (warn.h) */
    int mesh_res;               /* --mesh-res: 0 none given (docs/meshes.md) */
    bool watch;                 /* --watch: render again on every change (watch.h) */
    int tile_index, tile_count; /* --tile I/N (tiles.h); count 0: the whole picture */
    const char **bands;         /* --merge OUT BAND...: the bands, top to bottom */
    int nbands;
    float time;                 /* --time T: the value of 'time' (docs/language.md) */
    bool time_set;
    int frame_lo, frame_hi;     /* --frames A..B: frames A to B-1; hi 0: no frames */
    int fps;                    /* --fps N: frame k is at time k / N (default 24) */
} Options;

/* --aov's channels (docs/cli.md "AOVs"), in the order they are written */
enum { AOV_DEPTH = 1, AOV_NORMAL = 2, AOV_STEPS = 4, AOV_STUCK = 8, AOV_ERROR = 16 };
static const struct { const char *name; unsigned bit; } aov_names[] = {
    {"depth", AOV_DEPTH}, {"normal", AOV_NORMAL}, {"steps", AOV_STEPS}, {"stuck", AOV_STUCK},
    {"error", AOV_ERROR},
};

static const char usage_text[] =
    "usage: sdfc SCENE.sdf -o OUT.png        render on the CPU (png, exr, jpg, tif)\n"
    "       sdfc -o OUT.png                  render the built-in default scene\n"
    "       sdfc SCENE.sdf -o OUT.stl        a triangle mesh of the surface (stl, obj, ply)\n"
    "       sdfc --emit-glsl[=paste|full|shadertoy] SCENE.sdf [-o FILE] [--glsl-entry NAME]\n"
    "       sdfc --emit-c SCENE.sdf [-o FILE]   the distance field's tape as a C function\n"
    "       sdfc --at X,Y,Z [--at X,Y,Z ...] SCENE.sdf   print the distance at points\n"
    "       sdfc --check SCENE.sdf           parse, type-check, audit Lipschitz bounds\n"
    "       sdfc --repl [SCENE.sdf]          explore distances interactively\n"
    "       sdfc --cross-check SCENE.sdf     compare the GLSL backend with the CPU one\n"
    "       sdfc --gl-render SCENE.sdf -o OUT.png   render the full GLSL shader on llvmpipe\n"
    "       sdfc --accuracy SCENE.sdf [--knob NAME=V1,V2,...]... [--format table|csv|json]\n"
    "                        [--plot DIR]   what accuracy costs in time: each knob's values\n"
    "                        against a reference (docs/accuracy.md); knobs: eps, refine,\n"
    "                        max_steps, relax, normals, precision, shadow_k, ao, aa\n"
    "       sdfc --merge OUT BAND...         join the bands of --tile into one image\n"
    "       sdfc --help | --version\n"
    "\n"
    "A SCENE.sdf of '-' reads the scene from stdin.\n"
    "\n"
    "render options (command-line values override the scene's):\n"
    "  -o, --output FILE        image to write; the format follows the extension\n"
    "  -W, --width N            image width in pixels\n"
    "  -H, --height N           image height in pixels\n"
    "      --size WxH           both at once\n"
    "      --threads N          worker threads (default: one per core sdfc may run on);\n"
    "                           the output is the same for any N\n"
    "      --stats              print ray and evaluation counters to stderr\n"
    "      --quiet              no progress bar\n"
    "      --jit                compile the field with the system C compiler (cached in\n"
    "                           ~/.cache/sdfc; the same image; without a compiler: a\n"
    "                           warning, and the interpreter)\n"
    "      --interpret          evaluate the field with the tape interpreter, not the\n"
    "                           machine code compiled in-process for AVX2 CPUs (the\n"
    "                           default there; the same image, slower)\n"
    "      --no-prune           evaluate the whole tape everywhere, not the tape pruned\n"
    "                           to each cell of space (the same image; slower on big scenes)\n"
    "      --aov LIST           also write depth, normal, steps, stuck, error (against the\n"
    "                           reference): named channels of an .exr, or one AOV as a\n"
    "                           heatmap (normal: a normal map) in an 8-bit image\n"
    "      --watch              render again whenever the scene or an import changes;\n"
    "                           a failed render keeps the last image; Ctrl-C ends\n"
    "      --tile I/N           only band I of N (0 <= I < N): the rows I*H/N to\n"
    "                           (I+1)*H/N, full width, as an image of its own; the\n"
    "                           bands joined by --merge are the whole picture, pixel\n"
    "                           for pixel (docs/distributed.md)\n"
    "      --time T             the value of 'time' in seconds (default 0), for every\n"
    "                           command; T may be a fraction K/N (the float nearest it)\n"
    "      --frames A..B        frames A to B-1, frame k at time k/N (as --time k/N):\n"
    "                           -o names them with one %d or %0Nd (out_%04d.png)\n"
    "      --fps N              frames per second for --frames (default 24)\n"
    "accuracy knobs:\n";

/* The knob options, each with the render field it overrides, whose range
 * and default (settings.h) the parser and these lines use. */
static const struct { const char *opt, *field, *before, *after; } knob_lines[] = {
    {"--eps E", "eps", "near a surface when d < E x pixel footprint at t", ""},
    {"--refine PX|off", "refine", "silhouettes: a ray that comes within eps is refined until it\n"
     "                           meets the surface to within PX pixels", ";\n"
     "                           off (or 0): within eps is a hit"},
    {"--max-steps N", "max_steps", "march step limit per ray", ", 64 more while refining"},
    {"--relax R", "relax", "over-relaxation factor in [1, 2)", ""},
    {"--max-dist D", "max_dist", "far limit along a ray", ""},
};

static const char usage_knobs_tail[] =
    "      --normals M          central | tetra | dual | forward (default central)\n"
    "      --double             march and evaluate in double precision (automatic for a\n"
    "                           scene so far from the origin that float runs out)\n"
    "untrusted scenes (docs/reliability.md):\n"
    "      --sandbox            imports only from the stdlib and the scene's own folder\n";

static const char usage_warnings_head[] =
    "warnings (docs/cli.md \"Warnings\"; all are on by default):\n";

static const char usage_warnings_tail[] =
    "      -Wno-NAME            turn warning NAME off\n"
    "      -Werror              every warning is an error (exit status 1)\n"
    "      -Werror=NAME         warning NAME is an error\n"
    "      -w                   no warnings at all\n";

static const char usage_tail[] =
    "\n"
    "exit status: 0 success, 1 scene errors or a limit reached, 2 bad command line,\n"
    "3 input/output failure\n";

/* The usage text, with the knobs' defaults and the --limit-NAME lines
 * made from their tables. */
static void print_usage(FILE *out)
{
    fputs(usage_text, out);
    for (size_t i = 0; i < sizeof knob_lines / sizeof knob_lines[0]; i++) {
        const SettingDef *d = setting_find(BLOCK_RENDER, knob_lines[i].field);
        RenderSettings def = render_default;
        double v = d->type == T_INT ? *setting_int(d, &def) : *setting_float(d, &def);
        fprintf(out, "      %-20s %s (default %g%s)\n", knob_lines[i].opt, knob_lines[i].before, v,
                knob_lines[i].after);
    }
    fputs(usage_knobs_tail, out);
    fputs(mesh_usage, out);
    for (int i = 0; i < limit_noptions; i++) {
        const LimitOption *lo = &limit_options[i];
        char opt[64];
        snprintf(opt, sizeof opt, "--limit-%s %s", lo->name, lo->unit);
        fprintf(out, "      %-20s %s (default %.10g)\n", opt, lo->help,
                limits_get(&limits_default, lo));
    }
    fputs(usage_warnings_head, out);
    for (int i = 0; i < W_COUNT; i++) {
        char opt[64];
        snprintf(opt, sizeof opt, "-W%s", warn_names[i]);
        fprintf(out, "      %-20s %s\n", opt, warn_help[i]);
    }
    fputs(usage_warnings_tail, out);
    fputs(usage_tail, out);
}

static void usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "sdfc: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nTry 'sdfc --help'.\n");
    exit(EXIT_USAGE);
}

/* The exit status once standard output and error are flushed and closed:
 * a write that failed there (a full disk, /dev/full) is an output failure,
 * with a message when stderr still works. */
static int finish_std_streams(int rc)
{
    errno = 0;
    bool bad = fflush(stdout) != 0 || ferror(stdout);
    int e = errno;
    if (fclose(stdout) != 0 && !bad) {
        bad = true;
        e = errno;
    }
    if (bad && rc != EXIT_IO)            /* EXIT_IO: the command said why already */
        fprintf(stderr, "sdfc: cannot write to standard output: %s\n",
                e ? strerror(e) : "write error");
    if (bad || fflush(stderr) != 0 || ferror(stderr))
        return rc ? rc : EXIT_IO;
    return rc;
}

/* --help, --version: text on stdout and exit 0, or 3 when it cannot be
 * written. */
static void print_and_exit(const char *text)
{
    if (fputs(text, stdout) < 0 || fflush(stdout) != 0) {
        fprintf(stderr, "sdfc: cannot write to standard output: %s\n", strerror(errno));
        exit(EXIT_IO);
    }
    exit(finish_std_streams(0));
}

static int parse_int(const char *opt, const char *s, int lo, int hi)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || end == s || v < lo || v > hi) {
        fprintf(stderr, "sdfc: %s needs a whole number from %d to %d, found '%s'\nTry 'sdfc --help'.\n",
                opt, lo, hi, s);
        exit(EXIT_USAGE);
    }
    return (int)v;
}

/* The value of a command-line option that overrides a render field, in
 * that field's range (settings.h). */
static double parse_setting(const char *opt, const char *v)
{
    const SettingDef *d = setting_for_option(opt);
    double x;
    if (!setting_parse(d, v, &x)) {
        char what[96];
        setting_range_text(d, what, sizeof what);
        fprintf(stderr, "sdfc: %s must be %s, found '%s'\nTry 'sdfc --help'.\n", opt, what, v);
        exit(EXIT_USAGE);
    }
    return x;
}

static void parse_point(const char *s, float p[3])
{
    char *end;
    const char *cur = s;
    for (int i = 0; i < 3; i++) {
        errno = 0;
        p[i] = strtof(cur, &end);
        if (errno || end == cur || !isfinite(p[i]) || (i < 2 && *end != ',') || (i == 2 && *end))
            usage_error("--at needs a point X,Y,Z, found '%s'", s);
        cur = end + 1;
    }
}

/* The value of an option: "--opt=value" or the next argument. */
static const char *option_value(int argc, char **argv, int *i, const char *name)
{
    const char *arg = argv[*i];
    size_t n = strlen(name);
    if (strncmp(arg, name, n) == 0 && arg[n] == '=')
        return arg + n + 1;
    if (*i + 1 >= argc)
        usage_error("%s needs a value", name);
    return argv[++*i];
}

static bool is_option(const char *arg, const char *name)
{
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == 0 || arg[n] == '=');
}

static void set_command(Options *o, Command c, bool *set)
{
    if (*set && o->cmd != c)
        usage_error("%s", "only one of --emit-glsl, --emit-c, --at, --check, --repl, --cross-check, "
                          "--gl-render, --accuracy, --merge may be given");
    o->cmd = c;
    *set = true;
}

/* --limit-NAME N, from the table in limit.h. */
static void parse_limit(Limits *l, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    size_t len = strcspn(a + 8, "=");
    for (int k = 0; k < limit_noptions; k++) {
        const LimitOption *lo = &limit_options[k];
        if (strlen(lo->name) != len || strncmp(a + 8, lo->name, len))
            continue;
        char opt[64];
        snprintf(opt, sizeof opt, "--limit-%s", lo->name);
        const char *v = option_value(argc, argv, i, opt);
        char *end;
        errno = 0;
        double x = strtod(v, &end);
        if (errno || *end || end == v || !isfinite(x) || x < lo->min || x > lo->max) {
            fprintf(stderr, "sdfc: %s needs a number from %g to %g, found '%s'\nTry 'sdfc --help'.\n",
                    opt, lo->min, lo->max, v);
            exit(EXIT_USAGE);
        }
        *limits_field(l, lo) = x;
        return;
    }
    usage_error("unknown option '%s' (the limits are listed by --help)", a);
}

/* ---- the option table --------------------------------------------------------
 * One row per option: its names, whether it takes a value, and what it does
 * with it.  parse_args matches each argument against the rows. */

typedef struct Parse {
    Options *o;
    bool cmd_set;
    int at_cap;
} Parse;

typedef enum {
    NO_VALUE, VALUE,
    OPTIONAL_VALUE,             /* only as --opt=V */
    GLUED_VALUE                 /* the rest of the argument: -Wname */
} OptArg;

typedef struct OptDef {
    const char *name, *alias;   /* "--output", "-o" (alias NULL: none) */
    OptArg arg;
    void (*apply)(Parse *p, const char *value);
} OptDef;

static void opt_help(Parse *p, const char *v)
{
    (void)p, (void)v;
    /* made whole first: a text longer than stdout's buffer would meet a
     * full disk inside fputs, where errno is lost by the time
     * finish_std_streams looks (it said "write error", not why) */
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    if (f) {
        print_usage(f);
        if (fclose(f) == 0)
            print_and_exit(text);
    }
    print_usage(stdout);
    exit(finish_std_streams(0));
}

static void opt_version(Parse *p, const char *v)
{
    (void)p, (void)v;
    print_and_exit("sdfc " SDFC_VERSION "\n");
}

static void opt_output(Parse *p, const char *v)
{
    if (p->o->cmd == CMD_MERGE)
        usage_error("%s", "--merge OUT names its output; -o does not go with it");
    p->o->out = v;
}

static void opt_emit_glsl(Parse *p, const char *v)
{
    set_command(p->o, CMD_GLSL, &p->cmd_set);
    const char *t = v ? v : "paste";
    if (!strcmp(t, "paste")) p->o->glsl_target = GLSL_PASTE;
    else if (!strcmp(t, "full")) p->o->glsl_target = GLSL_FULL;
    else if (!strcmp(t, "shadertoy")) p->o->glsl_target = GLSL_SHADERTOY;
    else usage_error("--emit-glsl target must be paste, full or shadertoy, found '%s'", t);
}

static void opt_emit_c(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_EMIT_C, &p->cmd_set); }
static void opt_check(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_CHECK, &p->cmd_set); }
static void opt_repl(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_REPL, &p->cmd_set); }
static void opt_cross_check(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_CROSSCHECK, &p->cmd_set); }
static void opt_gl_render(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_GL_RENDER, &p->cmd_set); }
static void opt_accuracy(Parse *p, const char *v) { (void)v; set_command(p->o, CMD_ACCURACY, &p->cmd_set); }
static void opt_jit(Parse *p, const char *v) { (void)v; p->o->jit = true; }
static void opt_interpret(Parse *p, const char *v) { (void)v; p->o->interpret = true; }
static void opt_no_prune(Parse *p, const char *v) { (void)v; p->o->no_prune = true; }
static void opt_stats(Parse *p, const char *v) { (void)v; p->o->stats = true; }
static void opt_quiet(Parse *p, const char *v) { (void)v; p->o->quiet = true; }
static void opt_double(Parse *p, const char *v) { (void)v; p->o->double_precision = true; }
static void opt_sandbox(Parse *p, const char *v) { (void)v; p->o->limits.sandbox = true; }
static void opt_plot(Parse *p, const char *v) { p->o->plot_dir = v; }
static void opt_watch(Parse *p, const char *v) { (void)v; p->o->watch = true; }

/* --time T or K/N: K/N is computed as --frames computes frame K's time, so
 * that the two give the same float (docs/cli.md, "Animation"). */
static bool parse_time(const char *v, float *out)
{
    char *end;
    errno = 0;
    const char *slash = strchr(v, '/');
    if (slash) {
        long k = strtol(v, &end, 10);
        if (errno || end != slash || end == v || k < 0 || k > 16777216)
            return false;
        long n = strtol(slash + 1, &end, 10);
        if (errno || *end || end == slash + 1 || n < 1 || n > 16777216)
            return false;
        *out = frame_time((int)k, (int)n);
        return true;
    }
    *out = strtof(v, &end);
    return !errno && !*end && end != v && isfinite(*out);
}

static void opt_time(Parse *p, const char *v)
{
    if (!parse_time(v, &p->o->time))
        usage_error("--time needs seconds (a number such as 1.5, or a fraction K/N such as "
                    "1/24), found '%s'", v);
    p->o->time_set = true;
}

static void opt_frames(Parse *p, const char *v)
{
    const char *dots = strstr(v, "..");
    char *end;
    errno = 0;
    long a = dots ? strtol(v, &end, 10) : -1;
    bool ok = dots && !errno && end == dots && end != v && a >= 0;
    long b = ok ? strtol(dots + 2, &end, 10) : -1;
    ok = ok && !errno && !*end && end != dots + 2 && b <= 16777216;
    if (!ok)
        usage_error("--frames needs A..B, whole numbers 0 <= A < B (frames A to B-1, as "
                    "'for'), found '%s'", v);
    if (b <= a)
        usage_error("--frames A..B renders frames A to B-1: B must be greater than A, "
                    "found '%s'", v);
    p->o->frame_lo = (int)a;
    p->o->frame_hi = (int)b;
}

static void opt_fps(Parse *p, const char *v) { p->o->fps = parse_int("--fps", v, 1, 1000); }

static void opt_tile(Parse *p, const char *v)
{
    char why[256];
    if (!tile_parse(v, &p->o->tile_index, &p->o->tile_count, why, sizeof why))
        usage_error("%s", why);
}

/* --merge OUT: the scene-file arguments, before it and after, are the bands */
static void opt_merge(Parse *p, const char *v)
{
    if (p->o->out)
        usage_error("%s", "--merge OUT names its output; -o does not go with it");
    set_command(p->o, CMD_MERGE, &p->cmd_set);
    p->o->out = v;
    if (p->o->scene) {
        p->o->bands = mem_realloc(p->o->bands, sizeof *p->o->bands * (size_t)(p->o->nbands + 1));
        p->o->bands[p->o->nbands++] = p->o->scene;
        p->o->scene = NULL;
    }
}

static void opt_glsl_entry(Parse *p, const char *v)
{
    if (!glsl_valid_entry(v))
        usage_error("--glsl-entry needs a GLSL identifier that is no keyword, built-in, "
                    "main, gl_* or sdfc_* name, found '%s'", v);
    p->o->glsl_entry = v;
}

static void opt_at(Parse *p, const char *v)
{
    Options *o = p->o;
    set_command(o, CMD_AT, &p->cmd_set);
    if (o->nat == p->at_cap) {
        p->at_cap = p->at_cap ? p->at_cap * 2 : 8;
        o->at = mem_realloc(o->at, sizeof(float[3]) * (size_t)p->at_cap);
    }
    parse_point(v, o->at[o->nat++]);
}

static void opt_knob(Parse *p, const char *v)
{
    Options *o = p->o;
    o->knobs = mem_realloc(o->knobs, sizeof *o->knobs * (size_t)(o->nknobs + 1));
    char why[256];
    if (!sweep_parse_knob(v, &o->knobs[o->nknobs], why, sizeof why))
        usage_error("%s", why);
    o->nknobs++;
}

static void opt_format(Parse *p, const char *v)
{
    if (strcmp(v, "table") && strcmp(v, "csv") && strcmp(v, "json"))
        usage_error("--format must be table, csv or json, found '%s'", v);
    p->o->format = v;
}

static void opt_aov(Parse *p, const char *v)
{
    Options *o = p->o;
    for (const char *c = v; *c;) {
        size_t len = strcspn(c, ",");
        unsigned bit = 0;
        for (size_t k = 0; k < sizeof aov_names / sizeof aov_names[0]; k++)
            if (strlen(aov_names[k].name) == len && !strncmp(c, aov_names[k].name, len))
                bit = aov_names[k].bit;
        if (!bit)
            usage_error("--aov takes depth, normal, steps, stuck and error, comma-separated, "
                        "found '%s'", v);
        if (!(o->aov & bit))
            o->naov++;
        o->aov |= bit;
        c += len + (c[len] == ',');
    }
    if (!o->aov)
        usage_error("--aov needs a list, found '%s'", v);
}

static void opt_warning(Parse *p, const char *v)
{
    char why[200];
    if (!warn_option(&p->o->warnings, v, why, sizeof why))
        usage_error("%s", why);
}

static void opt_no_warnings(Parse *p, const char *v) { (void)v; p->o->warnings.silent = true; }

static void opt_width(Parse *p, const char *v) { p->o->width = (int)parse_setting("--width", v); }
static void opt_height(Parse *p, const char *v) { p->o->height = (int)parse_setting("--height", v); }

static void opt_size(Parse *p, const char *v)
{
    /* strtol, not sscanf's %d, which wraps 4294967312 to 16 */
    char *x, *end = NULL;
    errno = 0;
    long w = strtol(v, &x, 10), h = *x == 'x' ? strtol(x + 1, &end, 10) : 0;
    const SettingDef *sz = setting_for_option("--size");   /* the render field's range */
    if (errno || x == v || *x != 'x' || end == x + 1 || *end || !setting_accepts(sz, (double)w) ||
        !setting_accepts(sz, (double)h)) {
        char what[96], msg[160];
        setting_range_text(sz, what, sizeof what);
        snprintf(msg, sizeof msg, "--size needs WxH with W and H %s, found '%%s'", what);
        usage_error(msg, v);
    }
    p->o->width = (int)w;
    p->o->height = (int)h;
}

static void opt_mesh_res(Parse *p, const char *v)
{
    p->o->mesh_res = parse_int("--mesh-res", v, MESH_RES_MIN, MESH_RES_MAX);
}

static void opt_threads(Parse *p, const char *v) { p->o->threads = parse_int("--threads", v, 1, 1024); }
static void opt_eps(Parse *p, const char *v) { p->o->eps = (float)parse_setting("--eps", v); }

static void opt_refine(Parse *p, const char *v)
{
    float r = !strcmp(v, "off") ? -1.0f : (float)parse_setting("--refine", v);
    p->o->refine = r == 0 ? -1.0f : r;      /* 0: off, as in a render block */
}

static void opt_max_steps(Parse *p, const char *v) { p->o->max_steps = (int)parse_setting("--max-steps", v); }
static void opt_relax(Parse *p, const char *v) { p->o->relax = (float)parse_setting("--relax", v); }
static void opt_max_dist(Parse *p, const char *v) { p->o->max_dist = (float)parse_setting("--max-dist", v); }

static void opt_normals(Parse *p, const char *v)
{
    if (!strcmp(v, "central")) p->o->normals = NORMALS_CENTRAL;
    else if (!strcmp(v, "tetra")) p->o->normals = NORMALS_TETRA;
    else if (!strcmp(v, "dual")) p->o->normals = NORMALS_DUAL;
    else if (!strcmp(v, "forward")) p->o->normals = NORMALS_FORWARD;
    else usage_error("--normals must be central, tetra, dual or forward, found '%s'", v);
}

static const OptDef options[] = {
    {"--help", "-h", NO_VALUE, opt_help},
    {"--version", NULL, NO_VALUE, opt_version},
    {"--output", "-o", VALUE, opt_output},
    {"--emit-glsl", NULL, OPTIONAL_VALUE, opt_emit_glsl},
    {"--emit-c", NULL, NO_VALUE, opt_emit_c},
    {"--jit", NULL, NO_VALUE, opt_jit},
    {"--interpret", NULL, NO_VALUE, opt_interpret},
    {"--no-prune", NULL, NO_VALUE, opt_no_prune},
    {"--glsl-entry", NULL, VALUE, opt_glsl_entry},
    {"--at", NULL, VALUE, opt_at},
    {"--check", NULL, NO_VALUE, opt_check},
    {"--repl", NULL, NO_VALUE, opt_repl},
    {"--cross-check", NULL, NO_VALUE, opt_cross_check},
    {"--gl-render", NULL, NO_VALUE, opt_gl_render},
    {"--accuracy", NULL, NO_VALUE, opt_accuracy},
    {"--knob", NULL, VALUE, opt_knob},
    {"--format", NULL, VALUE, opt_format},
    {"--aov", NULL, VALUE, opt_aov},
    {"--plot", NULL, VALUE, opt_plot},
    {"--width", "-W", VALUE, opt_width},
    {"--height", "-H", VALUE, opt_height},
    {"--size", NULL, VALUE, opt_size},
    {"--threads", NULL, VALUE, opt_threads},
    {"--stats", NULL, NO_VALUE, opt_stats},
    {"--quiet", "-q", NO_VALUE, opt_quiet},
    {"--eps", NULL, VALUE, opt_eps},
    {"--refine", NULL, VALUE, opt_refine},
    {"--max-steps", NULL, VALUE, opt_max_steps},
    {"--relax", NULL, VALUE, opt_relax},
    {"--max-dist", NULL, VALUE, opt_max_dist},
    {"--normals", NULL, VALUE, opt_normals},
    {"--double", NULL, NO_VALUE, opt_double},
    {"--sandbox", NULL, NO_VALUE, opt_sandbox},
    {"-W", NULL, GLUED_VALUE, opt_warning},     /* -Wname; "-W" alone is --width */
    {"-w", NULL, NO_VALUE, opt_no_warnings},
    {"--mesh-res", NULL, VALUE, opt_mesh_res},
    {"--watch", NULL, NO_VALUE, opt_watch},
    {"--time", NULL, VALUE, opt_time},
    {"--frames", NULL, VALUE, opt_frames},
    {"--fps", NULL, VALUE, opt_fps},
    {"--tile", NULL, VALUE, opt_tile},
    {"--merge", NULL, VALUE, opt_merge},
};

/* The row argument a names, and its value (NULL: none); NULL: no row. */
static const OptDef *find_option(int argc, char **argv, int *i, const char **value)
{
    const char *a = argv[*i];
    *value = NULL;
    for (size_t k = 0; k < sizeof options / sizeof options[0]; k++) {
        const OptDef *d = &options[k];
        bool alias = d->alias && !strcmp(a, d->alias);
        if (d->arg == GLUED_VALUE) {
            size_t n = strlen(d->name);
            if (strncmp(a, d->name, n) || !a[n])
                continue;
            *value = a + n;
            return d;
        }
        if (!alias && !(d->arg == NO_VALUE ? !strcmp(a, d->name) : is_option(a, d->name)))
            continue;
        if (d->arg == VALUE)
            *value = option_value(argc, argv, i, alias ? d->alias : d->name);
        else if (d->arg == OPTIONAL_VALUE && a[strlen(d->name)] == '=')
            *value = a + strlen(d->name) + 1;
        return d;
    }
    return NULL;
}

/* --watch and --tile: what they go with. */
static void check_jobs(const Options *o)
{
    if (o->watch && o->cmd != CMD_RENDER)
        usage_error("%s", "--watch is only for rendering");
    if (o->tile_count && o->cmd != CMD_RENDER)
        usage_error("%s", "--tile is only for rendering");
    if (o->watch && o->out && mesh_format_of(o->out))
        usage_error("%s", "--watch renders images; a mesh is not watched yet (docs/meshes.md)");
    if (o->tile_count && o->out && mesh_format_of(o->out))
        usage_error("%s", "--tile is for images: a mesh is written whole (docs/meshes.md)");
    if (o->watch && (!o->scene || !strcmp(o->scene, "-")))
        usage_error("%s", "--watch needs a scene file to watch (not stdin, not the default scene)");
    if (o->watch && o->limits.time_s > 0)
        usage_error("%s", "--watch runs until it is stopped; --limit-time bounds a whole run");
    if (o->frame_hi && o->cmd != CMD_RENDER)
        usage_error("%s", "--frames is only for rendering (images or meshes); other commands "
                          "take --time T");
    if (o->fps && !o->frame_hi)
        usage_error("%s", "--fps is only for --frames A..B");
    if (o->frame_hi && o->time_set)
        usage_error("%s", "--frames gives each frame its time (k / fps): --time does not go "
                          "with it");
    if (o->frame_hi && o->watch)
        usage_error("%s", "--watch renders one picture again and again; --frames does not go "
                          "with it");
    if (o->frame_hi && o->out) {
        char why[160];
        if (!frame_pattern_ok(o->out, why, sizeof why))
            usage_error("%s", why);
    }
    if (o->tile_count && o->aov && o->out) {
        const char *dot = strrchr(o->out, '.');
        if (!dot || strcasecmp(dot, ".exr"))
            usage_error("%s", "--tile with --aov needs an .exr: an 8-bit AOV is a heatmap "
                              "scaled to the range of the whole picture");
    }
}

static Options parse_args(int argc, char **argv)
{
    Options o = {0};
    o.limits = limits_default;
    o.cmd = CMD_RENDER;
    o.normals = -1;
    o.glsl_target = GLSL_PASTE;
    Parse p = {&o, false, 0};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *value;
        const OptDef *d;
        if (!strncmp(a, "--limit-", 8)) {
            parse_limit(&o.limits, argc, argv, &i);
        } else if ((d = find_option(argc, argv, &i, &value))) {
            d->apply(&p, value);
        } else if (a[0] == '-' && a[1] != 0) {
            usage_error("unknown option '%s'", a);
        } else if (o.cmd == CMD_MERGE) {
            o.bands = mem_realloc(o.bands, sizeof *o.bands * (size_t)(o.nbands + 1));
            o.bands[o.nbands++] = a;
        } else {
            if (o.scene)
                usage_error("only one scene file may be given (also found '%s')", a);
            o.scene = a;
        }
    }
    if (o.cmd == CMD_RENDER || o.cmd == CMD_GL_RENDER) {
        if (!o.out)
            usage_error("%s", "no output file: give -o OUT.png (or --emit-glsl, --at, --check, --repl)");
        if (!image_format_supported(o.out) && !(o.cmd == CMD_RENDER && mesh_format_of(o.out)))
            usage_error("cannot tell the image format of '%s': use .png, .exr, .jpg or .tif "
                        "(or .stl, .obj, .ply for a mesh)", o.out);
    } else if (o.cmd == CMD_MERGE) {
        if (o.nbands == 0)
            usage_error("%s", "--merge OUT needs the bands to join: sdfc --merge OUT BAND0 BAND1 ...");
    } else if (o.cmd != CMD_REPL && !o.scene) {
        usage_error("%s", "this command needs a scene file (or '-' for stdin)");
    }
    if (o.out && o.cmd != CMD_RENDER && o.cmd != CMD_GLSL && o.cmd != CMD_GL_RENDER &&
        o.cmd != CMD_EMIT_C && o.cmd != CMD_MERGE)
        usage_error("%s", "-o is only for rendering, --emit-glsl and --emit-c");
    if (o.jit && o.cmd != CMD_RENDER)
        usage_error("%s", "--jit is only for rendering");
    if (o.interpret && o.cmd != CMD_RENDER)
        usage_error("%s", "--interpret is only for rendering");
    if (o.glsl_entry && o.cmd != CMD_GLSL)
        usage_error("%s", "--glsl-entry is only for --emit-glsl");
    if (o.mesh_res && !(o.cmd == CMD_RENDER && o.out && mesh_format_of(o.out)))
        usage_error("%s", "--mesh-res is only for meshes (-o OUT.stl, .obj or .ply)");
    if (o.cmd == CMD_RENDER && o.out && mesh_format_of(o.out) && (o.aov || o.jit))
        usage_error("%s", "--aov and --jit are only for images, not meshes");
    if (o.aov && o.cmd != CMD_RENDER)
        usage_error("%s", "--aov is only for rendering");
    if (o.aov && o.out) {
        const char *dot = strrchr(o.out, '.');
        bool exr = dot && !strcasecmp(dot, ".exr");
        if (!exr && o.naov > 1)
            usage_error("%s", "an 8-bit image holds one AOV (as a heatmap); write several to an .exr");
    }
    if ((o.nknobs || o.format || o.plot_dir) && o.cmd != CMD_ACCURACY)
        usage_error("%s", "--knob, --format and --plot are only for --accuracy");
    check_jobs(&o);
    return o;
}

/* ---- loading ---------------------------------------------------------------- */

/* What a render faults in ahead (pool_warm), per thread: a render
 * thread's buffers take 0.3-0.7 MiB at 800x600 (the sphere: 80 to 190
 * faults a thread), the cells' tapes of pruning more.  Pages faulted in
 * and not used stay in the peak memory, so this is kept small; what the
 * load leaves time for is often less. */
enum { RENDER_WARM = 2 << 20 };

typedef struct Loaded {
    Arena *arena;
    DiagCtx *diag;
    Program *prog;
    Scene *scene;
} Loaded;

static void loaded_free(Loaded *l)
{
    pool_warm_end();
    diag_free(l->diag);
    arena_free(l->arena);
}

/* Loads and builds the scene; on failure prints and returns the exit code. */
static int load_scene(const Options *o, Loaded *l, bool scene_required)
{
    /* make a render's threads now, the first of them to fault in pages
     * for the frame's buffers on the core the load leaves idle (pool.h) */
    if (o->cmd == CMD_RENDER && !(o->out && mesh_format_of(o->out))) {
        int threads = render_threads(o->threads);
        pool_warm(threads, (size_t)threads * RENDER_WARM);
    }
    l->arena = arena_new();
    l->diag = diag_new();
    const char *path = o->scene;
    const char *text = NULL;
    if (!path) {
        path = "<default>";
        text = scene_default_source;
    }   /* "-": sema reads stdin and shows it as <stdin> */
    bool io_error = false;
    l->prog = sema_load(l->arena, l->diag, path, text, &io_error);
    if (!l->prog || diag_error_count(l->diag) > 0) {
        diag_print(l->diag, stderr);
        return io_error ? EXIT_IO : EXIT_SCENE;
    }
    warn_program(l->prog, l->diag);         /* -Werror: an error, not built */
    if (diag_error_count(l->diag) > 0) {
        diag_print(l->diag, stderr);
        return EXIT_SCENE;
    }
    l->prog->time = o->time;            /* --time: the scene at that time */
    l->scene = scene_build(l->prog, l->diag, scene_required);
    if (!l->scene) {
        diag_print(l->diag, stderr);
        if (diag_error_count(l->diag) == 0)
            fprintf(stderr, "sdfc: error: the scene could not be built\n");
        return EXIT_SCENE;
    }
    /* what GLSL needs of a scene that reads time (scene.h scene_moving),
     * for every command: one language for both backends (docs/glsl.md) */
    diag_print(l->diag, stderr);    /* warnings */
    diag_clear(l->diag);
    bool ok = scene_moving(l->scene, l->diag) != NULL;
    if (!ok)
        diag_print(l->diag, stderr);
    diag_clear(l->diag);            /* the build's warnings again, when it built */
    return ok ? 0 : EXIT_SCENE;
}

static RenderSettings settings_with_overrides(const Scene *s, const Options *o)
{
    RenderSettings rs = s->render;
    if (o->width) rs.width = o->width;
    if (o->height) rs.height = o->height;
    if (o->eps > 0) rs.eps = o->eps;
    if (o->max_steps > 0) rs.max_steps = o->max_steps;
    if (o->refine != 0) rs.refine = o->refine;
    if (o->relax > 0) rs.relax = o->relax;
    if (o->max_dist > 0) rs.max_dist = o->max_dist;
    if (o->normals >= 0) rs.normals = (NormalMethod)o->normals;
    if (o->double_precision) rs.double_precision = true;
    if (o->no_prune) rs.no_prune = true;
    return rs;
}

/* ---- commands ----------------------------------------------------------------- */

/* The scene's own warnings (warn.h: empty shapes; with audit, --check's
 * gradients), printed; EXIT_SCENE when -Werror made one an error, so that
 * the command writes nothing. */
static int scene_warnings(Loaded *l, bool audit)
{
    diag_clear(l->diag);                /* the build's warnings are printed already */
    warn_scene(l->scene, l->diag, audit);
    diag_print(l->diag, stderr);
    int rc = diag_error_count(l->diag) > 0 ? EXIT_SCENE : 0;
    diag_clear(l->diag);
    return rc;
}

typedef struct Progress {
    int last;
    bool shown;
} Progress;

static void show_progress(void *user, int done, int total)
{
    Progress *p = user;
    int pct = total ? (int)(100.0 * done / total) : 100;
    if (pct == p->last)
        return;
    p->last = pct;
    p->shown = true;
    int bar = pct * 30 / 100;
    fprintf(stderr, "\r[%.*s%*s] %3d%%", bar, "==============================", 30 - bar, "", pct);
    fflush(stderr);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* A render whose plain step crossed the surface by more than the hit cone
 * saw its field break the declared Lipschitz bound: one warning, at the
 * source of the node that gives the distance where it first happened (the
 * leaf :trace names), pointing to --check (docs/rendering.md). */
static bool warn_overshoot(Loaded *l, const RenderStats *st)
{
    if (st->overshoot == 0)
        return false;
    Probe *pr = probe_new(l->scene);
    float p[3] = { (float)st->overshoot_p[0], (float)st->overshoot_p[1], (float)st->overshoot_p[2] };
    const Shape *leaf = probe_leaf_at(pr, p);
    SrcLoc at = leaf ? (leaf->lit && leaf->lit->loc.file &&
                        strncmp(leaf->lit->loc.file, "<stdlib>", 8) != 0 ? leaf->lit->loc : leaf->loc)
                     : (SrcLoc){0};
    diag_clear(l->diag);
    warn_at(l->diag, W_GRADIENT, at,
                 "the field broke its Lipschitz bound during the render: on %llu ray%s a step "
                 "of d / %.3g crossed the surface by more than the hit threshold, one at "
                 "[%.6g, %.6g, %.6g]; parts of the picture may be missing "
                 "(sdfc --check suggests a .lipschitz() for it)",
                 (unsigned long long)st->overshoot, st->overshoot == 1 ? "" : "s",
                 l->scene->lipschitz >= 1 ? l->scene->lipschitz : 1.0, p[0], p[1], p[2]);
    diag_print(l->diag, stderr);
    probe_free(pr);
    return diag_error_count(l->diag) > 0;
}

/* The AOV buffers of a render, and the error channel: |t - t_ref| in
 * pixel footprints where both hit, 0 where both miss, INFINITY where the
 * hit/miss differs from render_reference's. */
typedef struct Aovs {
    RenderAov aov;
    float *stuck, *error;                /* as floats, for the image writers */
} Aovs;

static void aovs_free(Aovs *a)
{
    mem_free_huge(a->aov.depth);
    mem_free_huge(a->aov.normal);
    mem_free_huge(a->aov.steps);
    mem_free(a->aov.stuck);
    mem_free(a->stuck);
    mem_free(a->error);
}

static void aov_error(const Scene *s, const RenderSettings *rs, int threads, int y0, int y1,
                      Aovs *a)
{
    size_t n = (size_t)rs->width * (size_t)(y1 - y0);
    RenderAov ref = {mem_alloc(n * sizeof(float)), NULL, NULL, NULL};
    render_reference_rows(s, rs, threads, y0, y1, &ref);
    float fp = render_footprint(&s->camera, rs->height);
    a->error = mem_alloc(n * sizeof(float));
    for (size_t k = 0; k < n; k++) {
        bool h = a->aov.depth[k] != INFINITY, hr = ref.depth[k] != INFINITY;
        a->error[k] = h != hr ? INFINITY : !h ? 0.0f
                    : fabsf(a->aov.depth[k] - ref.depth[k]) / (fp * fmaxf(ref.depth[k], 1e-6f));
    }
    mem_free(ref.depth);
}

/* Writes the picture with its AOVs: named channels of an EXR, or the one
 * AOV of an 8-bit image as a heatmap (normal: a normal map, n / 2 + 1/2). */
static bool write_aovs(const Options *o, const RenderSettings *rs, const float *rgb, const Aovs *a,
                       char *err, size_t errlen)
{
    const char *dot = strrchr(o->out, '.');
    int w = rs->width, h = rs->height;
    if (dot && !strcasecmp(dot, ".exr")) {
        ImageAovChannel ch[8];
        int k = 0;
        if (o->aov & AOV_DEPTH) ch[k++] = (ImageAovChannel){"depth", a->aov.depth, 1};
        if (o->aov & AOV_NORMAL) {
            ch[k++] = (ImageAovChannel){"normal.X", a->aov.normal, 3};
            ch[k++] = (ImageAovChannel){"normal.Y", a->aov.normal + 1, 3};
            ch[k++] = (ImageAovChannel){"normal.Z", a->aov.normal + 2, 3};
        }
        if (o->aov & AOV_STEPS) ch[k++] = (ImageAovChannel){"steps", a->aov.steps, 1};
        if (o->aov & AOV_STUCK) ch[k++] = (ImageAovChannel){"stuck", a->stuck, 1};
        if (o->aov & AOV_ERROR) ch[k++] = (ImageAovChannel){"error", a->error, 1};
        return image_write_exr_aov(o->out, rgb, w, h, ch, k, err, errlen);
    }
    if (o->aov & AOV_NORMAL) {
        size_t n = (size_t)w * (size_t)h * 3;
        float *map = mem_alloc(n * sizeof(float));
        for (size_t i = 0; i < n; i++) {
            /* linear values whose sRGB codes are n / 2 + 1/2: the usual
             * picture of a normal map in a viewer */
            double c = a->aov.normal[i] * 0.5 + 0.5;
            map[i] = (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
        }
        bool ok = image_write(o->out, map, w, h, err, errlen);
        mem_free(map);
        return ok;
    }
    const float *v = o->aov & AOV_DEPTH ? a->aov.depth : o->aov & AOV_STEPS ? a->aov.steps
                   : o->aov & AOV_STUCK ? a->stuck : a->error;
    const char *name = o->aov & AOV_DEPTH ? "depth" : o->aov & AOV_STEPS ? "steps"
                     : o->aov & AOV_STUCK ? "stuck" : "error (px)";
    return image_write_heatmap(o->out, v, 1, w, h, name, err, errlen);
}

/* --jit: the distance (and step) tapes compiled; on failure a warning,
 * and the interpreter renders.  The compile time goes to --stats. */
static void load_native(const Options *o, Loaded *l, double *compile_ms)
{
    Scene *s = l->scene;
    const Tape *tapes[2] = { s->dist, s->step };
    TapeNativeFn *fns[2] = { &s->native_dist, &s->native_step };
    for (int k = 0; k < 2; k++) {
        if (!tapes[k])
            continue;
        JitStats js;
        char err[400];
        *fns[k] = jit_load(tapes[k], &js, err, sizeof err);
        *compile_ms += js.compile_ms;
        if (!*fns[k]) {
            fprintf(stderr, "sdfc: warning: --jit: %s; rendering with the interpreter\n", err);
            s->native_dist = s->native_step = NULL;
            return;
        }
        if (o->stats && js.cached)
            fprintf(stderr, "jit.cached: %s\n", js.path);
    }
}

/* The machine code of the distance and step tapes (mcode.h), unless --jit
 * or --interpret; what cannot be compiled stays interpreted. */
typedef struct McodeSet {
    Mcode *code[2];
    double compile_ms;
    size_t bytes;
    int tapes;
    const char *isa;                     /* the form they are in (mcode_isa) */
} McodeSet;

static void load_mcode(const Options *o, Scene *s, McodeSet *m)
{
    memset(m, 0, sizeof *m);
    if (o->jit || o->interpret || !mcode_available())
        return;
    const Tape *tapes[2] = { s->dist, s->step };
    TapeNativeFn *fns[2] = { &s->mcode_dist, &s->mcode_step };
    /* SDFC_MCODE_ALL=1: every tape, whether it pays or not (mcode.h; for
     * tests/t_mcode.sh, as SDFC_PRUNE_ALL is for pruning) */
    const char *env = getenv("SDFC_MCODE_ALL");
    bool all = env && strcmp(env, "1") == 0;
    double t0 = now_ms();
    m->isa = mcode_isa();
    for (int k = 0; k < 2; k++) {
        bool pays = all || (tapes[k] && mcode_pays(tapes[k]));
        m->code[k] = tapes[k] && pays ? mcode_compile(tapes[k]) : NULL;
        *fns[k] = mcode_fn(m->code[k]);
        m->bytes += mcode_size(m->code[k]);
        m->tapes += m->code[k] != NULL;
    }
    m->compile_ms = now_ms() - t0;
}

static void free_mcode(Scene *s, McodeSet *m)
{
    s->mcode_dist = s->mcode_step = NULL;
    mcode_free(m->code[0]);
    mcode_free(m->code[1]);
}

static int render_to_file(const Options *o, Loaded *l, const McodeSet *mc);

static int cmd_render(const Options *o, Loaded *l)
{
    McodeSet mc;
    load_mcode(o, l->scene, &mc);
    int rc = render_to_file(o, l, &mc);
    free_mcode(l->scene, &mc);
    return rc;
}

static int render_to_file(const Options *o, Loaded *l, const McodeSet *mc)
{
    scene_compute_bounds(l->scene);     /* lets the renderer skip rays that miss the box */
    if (scene_warnings(l, false))
        return EXIT_SCENE;
    double jit_ms = 0;
    if (o->jit)
        load_native(o, l, &jit_ms);
    RenderSettings rs = settings_with_overrides(l->scene, o);
    /* --tile I/N: its band of rows, an image of its own (tiles.h) */
    int y0 = 0, y1 = rs.height;
    if (o->tile_count) {
        tile_band(o->tile_index, o->tile_count, rs.height, &y0, &y1);
        if (y0 == y1) {
            fprintf(stderr, "sdfc: --tile %d/%d: the picture has %d rows, too few for %d bands\n",
                    o->tile_index, o->tile_count, rs.height, o->tile_count);
            return EXIT_USAGE;
        }
    }
    RenderSettings band = rs;           /* the size of the image written */
    band.height = y1 - y0;
    size_t npx = (size_t)rs.width * (size_t)band.height, n = npx * 3;
    float *rgb = mem_alloc_huge(n * sizeof(float));
    RenderStats st = {0};
    Progress prog = {-1, false};
    bool bar = !o->quiet && isatty(2);
    Aovs a;
    memset(&a, 0, sizeof a);
    if (o->aov) {
        a.aov.depth = mem_alloc_huge(npx * sizeof(float));
        a.aov.normal = mem_alloc_huge(3 * npx * sizeof(float));
        a.aov.steps = mem_alloc_huge(npx * sizeof(float));
        a.aov.stuck = mem_alloc(npx);
    }
    pool_warm_end();                    /* its pages go to the frame's buffers */
    double t0 = now_ms();
    render_rows(l->scene, &rs, o->threads, y0, y1, rgb, &st, bar ? show_progress : NULL, &prog,
                o->aov ? &a.aov : NULL);
    st.time_ms = now_ms() - t0;
    if (prog.shown)
        fprintf(stderr, "\r%*s\r", 40, "");
    if (warn_overshoot(l, &st)) {       /* -Werror=gradient: nothing written */
        aovs_free(&a);
        mem_free_huge(rgb);
        return EXIT_SCENE;
    }
    char err[512];
    bool ok;
    if (o->aov) {
        a.stuck = mem_alloc(npx * sizeof(float));
        for (size_t k = 0; k < npx; k++)
            a.stuck[k] = a.aov.stuck[k];
        if (o->aov & AOV_ERROR)
            aov_error(l->scene, &rs, o->threads, y0, y1, &a);
        ok = write_aovs(o, &band, rgb, &a, err, sizeof err);
        aovs_free(&a);
    } else {
        ok = image_write(o->out, rgb, band.width, band.height, err, sizeof err);
    }
    mem_free_huge(rgb);
    if (!ok) {
        fprintf(stderr, "sdfc: cannot write '%s': %s\n", o->out, err);
        return EXIT_IO;
    }
    if (o->stats) {
        render_stats_print(&st, stderr);
        if (o->jit)
            fprintf(stderr, "jit.compile_ms: %.1f\n", jit_ms);
        if (mc->tapes) {
            fprintf(stderr, "mcode.tapes: %d\n", mc->tapes);
            fprintf(stderr, "mcode.isa: %s\n", mc->isa);
            fprintf(stderr, "mcode.bytes: %zu\n", mc->bytes);
            fprintf(stderr, "mcode.compile_ms: %.3f\n", mc->compile_ms);
        }
    }
    return 0;
}

/* -o OUT.stl, .obj, .ply: the surface as a triangle mesh (docs/meshes.md). */
static int cmd_mesh(const Options *o, Loaded *l)
{
    Mesh mesh;
    MeshStats st;
    char err[512];
    diag_clear(l->diag);                /* the build's warnings are printed already */
    if (!mesh_build(l->scene, o->mesh_res ? o->mesh_res : MESH_RES_DEFAULT, &mesh, &st, l->diag,
                    err, sizeof err)) {
        fprintf(stderr, "sdfc: error: %s\n", err);
        return EXIT_SCENE;
    }
    diag_print(l->diag, stderr);
    char header[160];
    snprintf(header, sizeof header, "sdfc %s mesh of %s", SDFC_VERSION,
             o->scene ? o->scene : "<default>");
    bool ok = mesh_write(&mesh, mesh_format_of(o->out), o->out, header, err, sizeof err);
    mesh_free(&mesh);
    if (!ok) {
        fprintf(stderr, "sdfc: cannot write '%s': %s\n", o->out, err);
        return EXIT_IO;
    }
    if (o->stats)
        mesh_stats_print(&st, stderr);
    return 0;
}

static int write_text(const char *path, const char *text)
{
    if (!path) {
        if (fputs(text, stdout) < 0 || fflush(stdout) != 0) {
            fprintf(stderr, "sdfc: cannot write to standard output: %s\n", strerror(errno));
            return EXIT_IO;
        }
        return 0;
    }
    /* whole or not at all */
    OutFile of;
    char err[512];
    bool ok = outfile_open(&of, path, err, sizeof err);
    if (ok) {
        bool wrote = fputs(text, of.f) >= 0;
        if (!wrote)
            errbuf_printf(err, sizeof err, "%s", strerror(errno));
        ok = outfile_commit(&of, wrote, err, sizeof err);
    }
    if (!ok)
        fprintf(stderr, "sdfc: cannot write '%s': %s\n", path, err);
    return ok ? 0 : EXIT_IO;
}

static int cmd_glsl(const Options *o, Loaded *l)
{
    RenderSettings rs = settings_with_overrides(l->scene, o);
    GlslOptions go = {o->glsl_target, o->glsl_entry, o->scene ? o->scene : "<default>", &rs};
    if (scene_warnings(l, false))
        return EXIT_SCENE;
    char *text = glsl_emit(l->scene, &go, l->diag, l->arena);
    diag_print(l->diag, stderr);
    if (!text || diag_error_count(l->diag) > 0)
        return EXIT_SCENE;
    return write_text(o->out, text);
}

/* --emit-c: the distance tape as C (jit.h), the native reference. */
static int cmd_emit_c(const Options *o, Loaded *l)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    if (!f) {
        fprintf(stderr, "sdfc: out of memory\n");
        return EXIT_IO;
    }
    char header[600];
    snprintf(header, sizeof header, "generated by sdfc %s from %s", SDFC_VERSION,
             o->scene ? o->scene : "<default>");
    jit_emit_c(l->scene->dist, "sdfc_field", header, f);
    fclose(f);
    int rc = write_text(o->out, text);
    free(text);
    return rc;
}

static int cmd_at(const Options *o, Loaded *l)
{
    TapeScratch *s = tape_scratch_new(l->scene->dist);
    for (int i = 0; i < o->nat; i++) {
        float d = tape_eval1(l->scene->dist, s, o->at[i][0], o->at[i][1], o->at[i][2]);
        if (isnan(d))
            printf("nan\n");       /* not glibc's "-nan": the same as the REPL */
        else
            printf("%.9g\n", d);
    }
    tape_scratch_free(s);
    if (fflush(stdout) != 0) {
        fprintf(stderr, "sdfc: cannot write to standard output: %s\n", strerror(errno));
        return EXIT_IO;
    }
    return 0;
}

/* --check: the scene's warnings, the gradient audit among them; exit
 * status 0 unless -Werror made one an error. */
static int cmd_check(Loaded *l)
{
    return scene_warnings(l, true);
}

static int cmd_crosscheck(const Options *o, Loaded *l)
{
    CrossCheckReport r = {0};
    char err[2048];
    scene_compute_bounds(l->scene);
    if (scene_warnings(l, false))
        return EXIT_SCENE;
    if (!crosscheck_scene(l->scene, 4096, 1e-4, &r, err, sizeof err)) {
        fprintf(stderr, "sdfc: cross-check failed to run: %s\n", err);
        return EXIT_IO;
    }
    printf("points: %d\nmax_abs: %.3g\np99_abs: %.3g\nmax_rel: %.3g\ntolerance: %g\n%s\n", r.npoints,
           r.max_abs, r.p99_abs, r.max_scaled, r.tolerance, r.pass ? "PASS" : "FAIL");
    if (!r.pass) {
        /* where, and how to look again: the point, both answers, the shape
         * giving the distance there, and the command for the CPU side */
        printf("worst point: %.9g,%.9g,%.9g\n", r.worst[0], r.worst[1], r.worst[2]);
        printf("there: glsl %.9g, cpu %.9g\n", r.worst_gl, r.worst_cpu);
        printf("points past the tolerance: %d of %d\n", r.nfailed, r.npoints);
        Probe *pr = probe_new(l->scene);
        const Shape *leaf = probe_leaf_at(pr, r.worst);
        if (leaf)
            printf("shape there: %s\n", probe_node_label(leaf));
        probe_free(pr);
        printf("look again: sdfc --at %.9g,%.9g,%.9g %s\n", r.worst[0], r.worst[1], r.worst[2],
               o->scene ? o->scene : "");
    }
    return r.pass ? 0 : EXIT_SCENE;
}

/* --gl-render (for the image cross-check): the full shader rendered on
 * llvmpipe, written like a CPU render. */
static int cmd_gl_render(const Options *o, Loaded *l)
{
    scene_compute_bounds(l->scene);
    if (scene_warnings(l, false))
        return EXIT_SCENE;
    RenderSettings rs = settings_with_overrides(l->scene, o);
    float *rgb = mem_alloc((size_t)rs.width * (size_t)rs.height * 3 * sizeof(float));
    char err[4096];
    int rc = 0;
    double frame_ms = 0;
    if (!crosscheck_render_gl(l->scene, &rs, rgb, o->stats ? &frame_ms : NULL, err, sizeof err)) {
        fprintf(stderr, "sdfc: --gl-render: %s\n", err);
        rc = EXIT_IO;
    } else if (!image_write(o->out, rgb, rs.width, rs.height, err, sizeof err)) {
        fprintf(stderr, "sdfc: cannot write '%s': %s\n", o->out, err);
        rc = EXIT_IO;
    } else if (o->stats) {
        fprintf(stderr, "time.ms: %.2f\n", frame_ms);   /* one frame, as the CPU's */
    }
    mem_free(rgb);
    return rc;
}

/* ---- --accuracy (docs/accuracy.md) --------------------------------------------- */

static void show_sweep(void *user, int done, int total, const char *knob, const char *value)
{
    (void)user;
    fprintf(stderr, "\r%-60s", "");
    if (done < total)
        fprintf(stderr, "\raccuracy: %d/%d %s%s%s", done + 1, total, knob, *value ? "=" : "", value);
    else
        fprintf(stderr, "\r");
    fflush(stderr);
}

static void print_rows(FILE *out, const char *format, const SweepRow *rows, int n)
{
    if (!strcmp(format, "csv")) {
        fprintf(out, "%s\n", sweep_csv_header);
        char line[512];
        for (int i = 0; i < n; i++) {
            sweep_format_csv(&rows[i], line, sizeof line);
            fprintf(out, "%s\n", line);
        }
    } else if (!strcmp(format, "json")) {
        fputs("[\n", out);
        for (int i = 0; i < n; i++) {
            const SweepRow *r = &rows[i];
            fprintf(out, "  {\"knob\": \"%s\", \"value\": \"%s\", \"time_ms\": %.1f, "
                         "\"evals_per_px\": %.2f, \"stuck_pct\": %.3f, \"wrong_pct\": %.3f, "
                         "\"depth_p99_px\": %.4g, \"normal_p99_deg\": %.4g, \"color_p99\": %g}%s\n",
                    r->knob, r->value, r->time_ms, r->evals_per_px, r->stuck_pct, r->wrong_pct,
                    r->depth_p99_px, r->normal_p99_deg, r->color_p99, i + 1 < n ? "," : "");
        }
        fputs("]\n", out);
    } else {
        fprintf(out, "%-10s %-8s %9s %9s %8s %8s %10s %10s %6s\n", "knob", "value", "time_ms",
                "evals/px", "stuck%", "wrong%", "depth_p99", "normal_p99", "color");
        for (int i = 0; i < n; i++) {
            const SweepRow *r = &rows[i];
            fprintf(out, "%-10s %-8s %9.1f %9.2f %8.3f %8.3f %10.4g %10.4g %6g\n", r->knob, r->value,
                    r->time_ms, r->evals_per_px, r->stuck_pct, r->wrong_pct, r->depth_p99_px,
                    r->normal_p99_deg, r->color_p99);
        }
    }
}

/* --plot DIR: per knob, DIR/KNOB.png by gnuplot: the 8-bit colour error's
 * p99 against the frame time, each point labelled with its value, the
 * Pareto front (no setting faster and at most as wrong) drawn through. */
static int plot_rows(const char *dir, const char *scene_name, const SweepRow *rows, int n)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "sdfc: --plot: cannot make '%s': %s\n", dir, strerror(errno));
        return EXIT_IO;
    }
    for (int i = 1; i < n; i++) {
        if (i > 1 && !strcmp(rows[i].knob, rows[i - 1].knob))
            continue;
        int first = i, last = i;
        while (last + 1 < n && !strcmp(rows[last + 1].knob, rows[i].knob))
            last++;
        /* the knob's rows and the default row */
        int m = last - first + 2;
        SweepRow *sel = mem_alloc((size_t)m * sizeof *sel);
        bool *front = mem_alloc((size_t)m * sizeof *front);
        memcpy(sel, rows + first, (size_t)(m - 1) * sizeof *sel);
        sel[m - 1] = rows[0];
        sweep_pareto(sel, m, front);
        char data[1024], png[1024], tmp[1100];
        snprintf(data, sizeof data, "%s/%s.dat", dir, rows[i].knob);
        snprintf(png, sizeof png, "%s/%s.png", dir, rows[i].knob);
        snprintf(tmp, sizeof tmp, "%s/.%s.png.tmp", dir, rows[i].knob);
        FILE *f = fopen(data, "w");
        if (!f) {
            fprintf(stderr, "sdfc: --plot: cannot write '%s': %s\n", data, strerror(errno));
            mem_free(sel);
            mem_free(front);
            return EXIT_IO;
        }
        fputs("# time_ms color_p99 label on_front\n", f);
        for (int k = 0; k < m; k++)
            fprintf(f, "%.3f %g \"%s\" %d\n", sel[k].time_ms, sel[k].color_p99,
                    k == m - 1 ? "default" : sel[k].value, front[k]);
        fclose(f);
        char cmd[64];
        snprintf(cmd, sizeof cmd, "gnuplot 2>&1");
        FILE *g = popen(cmd, "w");
        if (!g) {
            fprintf(stderr, "sdfc: --plot: cannot run gnuplot\n");
            mem_free(sel);
            mem_free(front);
            return EXIT_IO;
        }
        fprintf(g, "set terminal pngcairo size 720,480 noenhanced font 'sans,10'\n"
                   "set output '%s'\n"
                   "set title '%s: knob %s (8-bit colour error p99 against frame time)'\n"
                   "set xlabel 'frame time (ms)'\nset ylabel 'colour error p99 (8-bit levels)'\n"
                   "set grid\nset key top right\nset offsets graph 0.05, graph 0.1, 0, 0\n"
                   "stats '%s' using 2 nooutput\n"
                   "set yrange [0:(STATS_max > 0 ? STATS_max * 1.25 : 1)]\nset xrange [0:*]\n"
                   "plot '%s' using 1:2 with points pt 7 ps 1.2 lc rgb '#3070b0' title 'settings', \\\n"
                   "     '' using 1:2:3 with labels offset 0,1 notitle, \\\n"
                   "     '< grep \" 1$\" %s | sort -g' using 1:2 with linespoints lw 2 pt 6 ps 2 "
                   "lc rgb '#d04020' title 'Pareto front'\n",
                tmp, scene_name, rows[i].knob, data, data, data);
        int st = pclose(g);
        mem_free(sel);
        mem_free(front);
        if (st != 0 || rename(tmp, png) != 0) {
            remove(tmp);
            fprintf(stderr, "sdfc: --plot: gnuplot failed for knob %s (is gnuplot installed? make deps)\n",
                    rows[i].knob);
            return EXIT_IO;
        }
    }
    return 0;
}

static int cmd_accuracy(const Options *o, Loaded *l)
{
    scene_compute_bounds(l->scene);
    if (scene_warnings(l, false))
        return EXIT_SCENE;
    RenderSettings rs = settings_with_overrides(l->scene, o);
    SweepKnob defaults[16];
    const SweepKnob *knobs = o->knobs;
    int nknobs = o->nknobs;
    if (nknobs == 0) {
        nknobs = sweep_default_knobs(l->scene, defaults, 16);
        knobs = defaults;
    }
    SweepRow *rows = NULL;
    char why[512];
    bool bar = !o->quiet && isatty(2);
    int n = sweep_run(l->scene, &rs, o->threads, knobs, nknobs, &rows, bar ? show_sweep : NULL,
                      NULL, why, sizeof why);
    if (n < 0) {
        fprintf(stderr, "sdfc: --accuracy: %s\n", why);
        return EXIT_SCENE;
    }
    int rc = 0;
    if (o->plot_dir)
        rc = plot_rows(o->plot_dir, o->scene ? o->scene : "<default>", rows, n);
    if (rc == 0)
        print_rows(stdout, o->format ? o->format : "table", rows, n);
    mem_free(rows);
    return rc;
}

/* --watch: one load and render of the scene, noting its files (watch.h). */
static int render_watched(void *user, WatchFiles *files)
{
    const Options *o = user;
    Loaded l = {0};
    int rc = load_scene(o, &l, true);
    for (int i = 0; l.prog && i < l.prog->nfiles; i++)
        watch_note(files, l.prog->files[i]);
    if (rc == 0)
        rc = cmd_render(o, &l);
    loaded_free(&l);
    return rc;
}

/* --frames A..B: each frame loaded, built at its time and written as a
 * run of its own would (frames.h); a bar across the frames on a
 * terminal, nothing otherwise; --stats per frame after a "frame: K" line. */
static int cmd_frames(const Options *o)
{
    int fps = o->fps ? o->fps : 24, total = o->frame_hi - o->frame_lo;
    bool bar = !o->quiet && isatty(2);
    Progress prog = {-1, false};
    for (int k = o->frame_lo; k < o->frame_hi; k++) {
        char name[4096];
        if (!frame_name(o->out, k, name, sizeof name)) {
            fprintf(stderr, "sdfc: -o '%s': the name of frame %d is too long\n", o->out, k);
            return EXIT_USAGE;
        }
        Options fo = *o;
        fo.out = name;
        fo.time = frame_time(k, fps);
        fo.quiet = true;                /* one bar for all frames */
        Loaded l = {0};
        int rc = load_scene(&fo, &l, true);
        if (rc == 0 && o->stats)
            fprintf(stderr, "frame: %d\n", k);
        if (rc == 0)
            rc = mesh_format_of(name) ? cmd_mesh(&fo, &l) : cmd_render(&fo, &l);
        loaded_free(&l);
        if (rc != 0) {
            if (prog.shown)
                fprintf(stderr, "\n");
            fprintf(stderr, "sdfc: frame %d (time %.9g) failed; frames %d to %d are written\n",
                    k, (double)fo.time, o->frame_lo, k - 1);
            return rc;
        }
        if (bar)
            show_progress(&prog, k - o->frame_lo + 1, total);
    }
    if (prog.shown)
        fprintf(stderr, "\r%*s\r", 40, "");
    return 0;
}

/* --merge OUT BAND...: the bands of --tile joined (tiles.h). */
static int cmd_merge(const Options *o)
{
    char err[1024];
    if (!tiles_merge(o->out, o->bands, o->nbands, err, sizeof err)) {
        fprintf(stderr, "sdfc: --merge: %s\n", err);
        return EXIT_IO;
    }
    return 0;
}

static int run_command(Options *o)
{
    if (o->cmd == CMD_REPL)
        return repl_run_at(o->scene, NULL, stdin, stdout, isatty(0) && isatty(1), o->time);
    /* the output is judged before any work: a render of minutes must not
     * find at its end that its folder is missing (outfile.h) */
    if (o->out) {
        char err[1024], first[4096];
        const char *out = o->out;       /* --frames: the first frame's name stands for all */
        if (o->frame_hi && frame_name(o->out, o->frame_lo, first, sizeof first))
            out = first;
        bool image = (o->cmd == CMD_RENDER && !mesh_format_of(o->out)) || o->cmd == CMD_GL_RENDER ||
                     o->cmd == CMD_MERGE;
        if (!(image ? image_check_output(out, err, sizeof err)
                    : outfile_check(out, err, sizeof err))) {
            fprintf(stderr, "sdfc: cannot write '%s': %s\n", out, err);
            return EXIT_IO;
        }
    }
    if (o->cmd == CMD_MERGE)
        return cmd_merge(o);
    if (o->watch)
        return watch_run(o->scene, o->out, render_watched, o);
    if (o->frame_hi)
        return cmd_frames(o);
    Loaded l = {0};
    int rc = load_scene(o, &l, true);
    if (rc == 0) {
        switch (o->cmd) {
        case CMD_RENDER: rc = mesh_format_of(o->out) ? cmd_mesh(o, &l) : cmd_render(o, &l); break;
        case CMD_GLSL: rc = cmd_glsl(o, &l); break;
        case CMD_EMIT_C: rc = cmd_emit_c(o, &l); break;
        case CMD_AT: rc = cmd_at(o, &l); break;
        case CMD_CHECK: rc = cmd_check(&l); break;
        case CMD_CROSSCHECK: rc = cmd_crosscheck(o, &l); break;
        case CMD_GL_RENDER: rc = cmd_gl_render(o, &l); break;
        case CMD_ACCURACY: rc = cmd_accuracy(o, &l); break;
        case CMD_REPL: case CMD_MERGE: break;
        }
    }
    loaded_free(&l);
    return rc;
}

typedef struct Job {
    Options *o;
    int rc;
} Job;

static void command_job(void *arg)
{
    Job *j = arg;
    j->rc = run_command(j->o);
}

/* ---- --limit-time and --limit-memory ------------------------------------------
 * A whole run (compile and render) within them, or exit 1 with a message
 * and nothing written.  The messages are made before the run, so that the
 * signal handler and the allocator only write(2) them. */

static char time_message[128], memory_message[128];
static size_t time_message_len, memory_message_len;

static void limit_exit(const char *msg, size_t len)
{
    outfile_abandon();                  /* nothing written */
    ssize_t w = write(STDERR_FILENO, msg, len);
    (void)w;
    _exit(EXIT_SCENE);
}

static void on_time_limit(int sig)
{
    (void)sig;
    limit_exit(time_message, time_message_len);
}

static void on_memory_limit(size_t bytes)
{
    (void)bytes;
    limit_exit(memory_message, memory_message_len);
}

static void start_run_limits(const Limits *l)
{
    if (l->time_s > 0) {
        snprintf(time_message, sizeof time_message,
                 "sdfc: error: the run took longer than %g s (--limit-time)\n", l->time_s);
        time_message_len = strlen(time_message);
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_time_limit;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGALRM, &sa, NULL);
        struct itimerval it = {{0, 0}, {0, 0}};
        it.it_value.tv_sec = (time_t)l->time_s;
        it.it_value.tv_usec = (suseconds_t)((l->time_s - (double)(time_t)l->time_s) * 1e6);
        if (it.it_value.tv_sec == 0 && it.it_value.tv_usec == 0)
            it.it_value.tv_usec = 1;
        setitimer(ITIMER_REAL, &it, NULL);
    }
    if (l->memory_mb > 0) {
        snprintf(memory_message, sizeof memory_message,
                 "sdfc: error: the run needs more than %g MB of memory (--limit-memory)\n",
                 l->memory_mb);
        memory_message_len = strlen(memory_message);
        mem_set_limit((size_t)(l->memory_mb * 1024 * 1024), on_memory_limit);
    }
}

int main(int argc, char **argv)
{
    Options o = parse_args(argc, argv);
    /* before any thread (mem.h); not for the REPL, whose session would
     * keep every page it ever freed */
    if (o.cmd != CMD_REPL)
        mem_keep_pages();
    limits_set(&o.limits);
    diag_set_policy(&o.warnings);
    start_run_limits(&o.limits);
    Job job = {&o, 0};
    if (o.cmd == CMD_REPL)
        command_job(&job);  /* the REPL reads lines here and evaluates each on a deep stack */
    else
        deep_run(command_job, &job);
    pool_stop();
    mem_free(o.at);
    mem_free(o.knobs);
    mem_free(o.bands);
    return finish_std_streams(job.rc);
}
