/* test_hard.c: the hard-case suite (tests/hard/README.md).
 *
 * Every .sdf file in tests/hard/ (found at run time, sorted by name) is loaded as
 * `sdfc` loads a scene, rendered at 640x480 with its own settings by
 * render_image_aov, and compared by accuracy_compare with render_reference
 * of the same size.  The gates are accuracy_gates_default: no NaN/Inf,
 * wrong < 0.2 %, stuck < 0.1 %, depth p99 < 0.1 px, normal p99 < 0.1 deg.
 * offset_X.sdf (X other than "origin") must also give, as 8-bit sRGB,
 * >= 99.5 % of its pixels within 1/255 of offset_origin.sdf's picture.
 * One line of figures per scene, passing or not.
 *
 *   build/tests/test_hard                       the whole suite (cmocka)
 *   build/tests/test_hard tests/hard/X.sdf      one scene: its figures, exit 1 if a gate fails
 *       [--size WxH] [--dump DIR]               size; write DIR/X.png and DIR/X_err.png
 *
 * Size: 640x480, the default image size, since the gates hold at the
 * defaults (a smaller image has a wider pixel: silhouettes and depth
 * steps then fill more of it); 320x240 under SDFC_SANITIZE=1 (ASan is
 * slower); or SDFC_HARD_SIZE=WxH.  The
 * scenes are found in $SDFC_ROOT/tests/hard, or ./tests/hard.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "accuracy.h"
#include "image.h"
#include "render.h"
#include "scene.h"
#include "test_plugin.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define OFFSET_PREFIX "offset_"
#define OFFSET_ORIGIN "offset_origin.sdf"
static const double OFFSET_MATCH_MIN = 0.995;   /* fraction of pixels within 1/255 */

static int size_w = 640, size_h = 480;
static char hard_dir[1024] = "tests/hard";

typedef struct Measured {
    AccuracyFigures fig;
    float *rgb;                          /* W*H*3, linear */
    float *err_map;                      /* W*H*3 (--dump only), else NULL */
    double render_ms, reference_ms;
} Measured;

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Per pixel: red wrong hit/miss, magenta stuck, yellow depth error >= 0.1 px,
 * cyan normal error >= 0.1 deg (any both-hit pixel, edges included),
 * grey other hits (lighter for the reference's hits), black misses. */
static float *error_map(const RenderAov *a, const RenderAov *r, int W, int H, float fp)
{
    size_t n = (size_t)W * (size_t)H;
    float *m = mem_alloc(3 * n * sizeof *m);
    for (size_t k = 0; k < n; k++) {
        float *c = m + 3 * k;
        bool h = a->depth[k] != INFINITY, hr = r->depth[k] != INFINITY;
        c[0] = c[1] = c[2] = hr ? 0.3f : 0.0f;
        if (a->stuck[k]) {
            c[0] = 1, c[1] = 0, c[2] = 1;
        } else if (h != hr) {
            c[0] = 1, c[1] = 0, c[2] = 0;
        } else if (h) {
            double e = fabs((double)a->depth[k] - r->depth[k]) / (fp * fmax(r->depth[k], 1e-6));
            double dot = 0, la = 0, lr = 0;
            for (int i = 0; i < 3; i++) {
                dot += (double)a->normal[3 * k + i] * r->normal[3 * k + i];
                la += (double)a->normal[3 * k + i] * a->normal[3 * k + i];
                lr += (double)r->normal[3 * k + i] * r->normal[3 * k + i];
            }
            double cosang = la > 0 && lr > 0 ? dot / sqrt(la * lr) : -1;
            if (!(e < 0.1))
                c[0] = 1, c[1] = 1, c[2] = 0;
            else if (!(cosang > cos(0.1 * M_PI / 180)))
                c[0] = 0, c[1] = 1, c[2] = 1;
        }
    }
    return m;
}

/* Loads (as src/main.c's load_scene, then scene_compute_bounds as a render
 * does), renders and measures the scene at path.  false with *why set when
 * it cannot be built (its diagnostics printed). */
static bool measure(const char *path, int W, int H, bool want_map, Measured *m, const char **why)
{
    memset(m, 0, sizeof *m);
    Arena *arena = arena_new();
    DiagCtx *diag = diag_new();
    bool io_error = false, ok = false;
    Program *prog = sema_load(arena, diag, path, NULL, &io_error);
    Scene *scene = NULL;
    if (!prog || diag_error_count(diag) > 0) {
        *why = io_error ? "cannot be read" : "has errors";
    } else if (!(scene = scene_build(prog, diag, true))) {
        *why = "cannot be built";
    } else if (!scene->dist) {
        *why = "has no geometry";
    } else {
        ok = true;
    }
    if (!ok) {
        diag_print(diag, stdout);
        diag_free(diag);
        arena_free(arena);
        return false;
    }
    scene_compute_bounds(scene);
    RenderSettings rs = scene->render;   /* the scene's own settings, at the suite's size */
    rs.width = W;
    rs.height = H;
    size_t n = (size_t)W * (size_t)H;
    RenderAov a = { mem_alloc(n * sizeof(float)), mem_alloc(3 * n * sizeof(float)),
                    mem_alloc(n * sizeof(float)), mem_alloc(n) };
    RenderAov r = { mem_alloc(n * sizeof(float)), mem_alloc(3 * n * sizeof(float)),
                    mem_alloc(n * sizeof(float)), mem_alloc(n) };
    m->rgb = mem_alloc(3 * n * sizeof(float));
    RenderStats st;
    double t0 = now_ms();
    render_image_aov(scene, &rs, 0, m->rgb, &st, NULL, NULL, &a);
    double t1 = now_ms();
    render_reference(scene, &rs, 0, &r);
    double t2 = now_ms();
    m->render_ms = t1 - t0;
    m->reference_ms = t2 - t1;
    accuracy_compare(&scene->camera, W, H, &a, m->rgb, &r, &m->fig);
    if (want_map)
        m->err_map = error_map(&a, &r, W, H, render_footprint(&scene->camera, H));
    RenderAov *both[2] = { &a, &r };
    for (int i = 0; i < 2; i++) {
        mem_free(both[i]->depth);
        mem_free(both[i]->normal);
        mem_free(both[i]->steps);
        mem_free(both[i]->stuck);
    }
    diag_free(diag);
    arena_free(arena);
    return true;
}

static void measured_free(Measured *m)
{
    mem_free(m->rgb);
    mem_free(m->err_map);
    m->rgb = m->err_map = NULL;
}

/* offset_X.sdf other than offset_origin.sdf */
static bool is_offset_scene(const char *name)
{
    return strncmp(name, OFFSET_PREFIX, strlen(OFFSET_PREFIX)) == 0 && strcmp(name, OFFSET_ORIGIN) != 0;
}

/* The origin's picture, rendered once (offset scenes may come first). */
static float *origin_rgb;
static char origin_path[1200];

static const float *origin_picture(const char *scene_path, const char **why)
{
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", scene_path);
    char *slash = strrchr(dir, '/');
    char path[1200];
    if (slash) {
        slash[1] = '\0';
        snprintf(path, sizeof path, "%s%s", dir, OFFSET_ORIGIN);
    } else {
        snprintf(path, sizeof path, "%s", OFFSET_ORIGIN);
    }
    if (origin_rgb && strcmp(path, origin_path) == 0)
        return origin_rgb;
    mem_free(origin_rgb);
    origin_rgb = NULL;
    if (access(path, R_OK) != 0) {
        *why = "has no " OFFSET_ORIGIN " beside it to compare with";
        return NULL;
    }
    Measured m;
    if (!measure(path, size_w, size_h, false, &m, why))
        return NULL;
    origin_rgb = m.rgb;
    snprintf(origin_path, sizeof origin_path, "%s", path);
    return origin_rgb;
}

/* Measures one scene, prints its line; returns the number of gates failed
 * and their description in msg. */
static int run_scene(const char *path, const char *dump_dir, char *msg, size_t msglen)
{
    const char *name = base_name(path), *why = NULL;
    Measured m;
    if (!measure(path, size_w, size_h, dump_dir != NULL, &m, &why)) {
        snprintf(msg, msglen, "the scene %s", why);
        printf("hard %-20s FAIL: %s\n", name, msg);
        fflush(stdout);
        return 1;
    }
    char line[1024];
    accuracy_format(&m.fig, line, sizeof line);
    int failed = accuracy_check(&m.fig, &accuracy_gates_default, msg, msglen);
    char extra[128] = "";
    if (is_offset_scene(name)) {
        const float *o = origin_picture(path, &why);
        if (!o) {
            size_t used = strlen(msg);
            snprintf(msg + used, msglen - used, "%s%s", used ? "; " : "", why);
            failed++;
        } else {
            double match = accuracy_rgb_match(m.rgb, o, size_w, size_h);
            snprintf(extra, sizeof extra, " match_origin %.2f%%", 100.0 * match);
            if (!(match >= OFFSET_MATCH_MIN)) {
                size_t used = strlen(msg);
                snprintf(msg + used, msglen - used,
                         "%smatch_origin %.2f%% of pixels within 1/255 (at least %.1f%%)",
                         used ? "; " : "", 100.0 * match, 100.0 * OFFSET_MATCH_MIN);
                failed++;
            }
        }
    }
    printf("hard %-20s %s%s time %.0f+%.0f ms%s%s\n", name, line, extra, m.render_ms,
           m.reference_ms, failed ? " FAIL: " : "", failed ? msg : "");
    fflush(stdout);
    if (dump_dir) {
        char out[1400], err[512], stem[256];
        snprintf(stem, sizeof stem, "%s", name);
        char *dot = strrchr(stem, '.');
        if (dot)
            *dot = '\0';
        snprintf(out, sizeof out, "%s/%s.png", dump_dir, stem);
        if (!image_write(out, m.rgb, size_w, size_h, err, sizeof err))
            printf("cannot write %s: %s\n", out, err);
        snprintf(out, sizeof out, "%s/%s_err.png", dump_dir, stem);
        if (!image_write(out, m.err_map, size_w, size_h, err, sizeof err))
            printf("cannot write %s: %s\n", out, err);
    }
    measured_free(&m);
    return failed;
}

static void test_scene(void **state)
{
    const char *path = *state;
    char msg[1024];
    if (run_scene(path, NULL, msg, sizeof msg) > 0)
        fail_msg("hard scene %s fails: %s", base_name(path), msg);
}

/* ---- set-up ------------------------------------------------------------------ */

static bool parse_size(const char *s, int *w, int *h)
{
    int a, b;
    char tail;
    if (!s || sscanf(s, "%dx%d%c", &a, &b, &tail) != 2 || a < 3 || b < 3 || a > 10000 || b > 10000)
        return false;
    *w = a;
    *h = b;
    return true;
}

static void configure(void)
{
    const char *root = getenv("SDFC_ROOT");
    if (root && *root)
        snprintf(hard_dir, sizeof hard_dir, "%s/tests/hard", root);
    const char *san = getenv("SDFC_SANITIZE");
    if (san && strcmp(san, "1") == 0)
        size_w = 320, size_h = 240;
    const char *sz = getenv("SDFC_HARD_SIZE");
    if (sz && *sz && !parse_size(sz, &size_w, &size_h))
        fprintf(stderr, "test_hard: ignoring SDFC_HARD_SIZE=%s (want WxH)\n", sz);
    /* --dump writes PNGs: the plugin is in the build folder, above tests/ */
    use_build_plugin();
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every *.sdf in dir, sorted, as "dir/name" strings (mem_alloc). */
static int list_scenes(const char *dir, char ***out)
{
    DIR *d = opendir(dir);
    *out = NULL;
    if (!d)
        return -1;
    int n = 0, cap = 0;
    char **v = NULL;
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t l = strlen(e->d_name);
        if (l < 5 || strcmp(e->d_name + l - 4, ".sdf") != 0 || e->d_name[0] == '.')
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 32;
            v = mem_realloc(v, (size_t)cap * sizeof *v);
        }
        size_t len = strlen(dir) + l + 2;
        v[n] = mem_alloc(len);
        snprintf(v[n], len, "%s/%s", dir, e->d_name);
        n++;
    }
    closedir(d);
    if (n > 1)
        qsort(v, (size_t)n, sizeof *v, cmp_str);
    *out = v;
    return n;
}

static int usage(void)
{
    fprintf(stderr, "usage: test_hard [SCENE.sdf [--size WxH] [--dump DIR]]\n");
    return 2;
}

int main(int argc, char **argv)
{
    configure();
    if (argc > 1) {                      /* one scene: its figures */
        const char *path = argv[1], *dump = NULL;
        if (path[0] == '-')
            return usage();
        for (int i = 2; i < argc; i++) {
            if (strcmp(argv[i], "--size") == 0 && i + 1 < argc) {
                if (!parse_size(argv[++i], &size_w, &size_h))
                    return usage();
            } else if (strcmp(argv[i], "--dump") == 0 && i + 1 < argc) {
                dump = argv[++i];
            } else {
                return usage();
            }
        }
        char msg[1024];
        int failed = run_scene(path, dump, msg, sizeof msg);
        mem_free(origin_rgb);
        return failed ? 1 : 0;
    }

    char **paths;
    int n = list_scenes(hard_dir, &paths);
    if (n <= 0) {
        printf("test_hard: no scenes in %s (run from the repository root or set SDFC_ROOT)\n",
               hard_dir);
        return 1;
    }
    printf("hard-case suite: %d scenes from %s at %dx%d\n", n, hard_dir, size_w, size_h);
    fflush(stdout);
    struct CMUnitTest *tests = mem_alloc((size_t)n * sizeof *tests);
    for (int i = 0; i < n; i++) {
        tests[i].name = base_name(paths[i]);
        tests[i].test_func = test_scene;
        tests[i].initial_state = paths[i];
    }
    int rc = _cmocka_run_group_tests("hard", tests, (size_t)n, NULL, NULL);
    mem_free(tests);
    for (int i = 0; i < n; i++)
        mem_free(paths[i]);
    mem_free(paths);
    mem_free(origin_rgb);
    return rc;
}
