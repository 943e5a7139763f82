/* test_fixtures.h: what several unit tests need around the code they test.
 * Include it after <cmocka.h> (it fails tests through cmocka).
 *
 *   Built, build, build_ok, done   a scene built from source text with the
 *                                  real stdlib, its arena and diagnostics
 *   first_error                    the first error message of a build
 *   dist_at                        one point through a tape
 *   tmpdir_make, tmpdir_remove     a temporary folder of the test's own
 *   write_text, read_text          a file with the given text; a file's text
 *   assert_near                    |a - b| < tol in double, values printed
 */
#ifndef SDFC_TEST_FIXTURES_H
#define SDFC_TEST_FIXTURES_H

#include "diag.h"
#include "scene.h"
#include "sema.h"
#include "tape.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct Built {
    Arena *arena;
    DiagCtx *diag;
    Scene *scene;       /* NULL when the source has errors */
} Built;

/* Loads src as test.sdf and builds its scene.  On errors the scene is NULL,
 * the diagnostics stay in diag and are printed (to stdout, where cmocka
 * writes). */
__attribute__((unused)) static Built build(const char *src)
{
    Built b = {arena_new(), diag_new(), NULL};
    bool io = false;
    Program *p = sema_load(b.arena, b.diag, "test.sdf", src, &io);
    if (p && diag_error_count(b.diag) == 0)
        b.scene = scene_build(p, b.diag, true);
    if (!b.scene)
        diag_print(b.diag, stdout);
    return b;
}

/* build for a scene that must build: fails the test otherwise; the bounds
 * are computed, as a backend needs them. */
__attribute__((unused)) static Built build_ok(const char *src)
{
    Built b = build(src);
    if (!b.scene)
        fail_msg("the test scene does not build:\n%s", src);
    scene_compute_bounds(b.scene);
    return b;
}

__attribute__((unused)) static void done(Built *b)
{
    diag_free(b->diag);
    arena_free(b->arena);
}

/* The first error message of the build, or "". */
__attribute__((unused)) static const char *first_error(const Built *b)
{
    for (int i = 0; i < diag_count(b->diag); i++)
        if (diag_get(b->diag, i)->level == DIAG_ERROR)
            return diag_get(b->diag, i)->msg;
    return "";
}

/* The value of tape t at one point. */
__attribute__((unused)) static float dist_at(const Tape *t, float x, float y, float z)
{
    TapeScratch *scr = tape_scratch_new(t);
    float d = tape_eval1(t, scr, x, y, z);
    tape_scratch_free(scr);
    return d;
}

/* Makes the folder /tmp/sdfc-test-TAG.XXXXXX and writes its path to dir
 * (n bytes); false when it cannot be made. */
__attribute__((unused)) static bool tmpdir_make(char *dir, size_t n, const char *tag)
{
    snprintf(dir, n, "/tmp/sdfc-test-%s.XXXXXX", tag);
    return mkdtemp(dir) != NULL;
}

/* Removes the folder and all it holds; 0 on success. */
__attribute__((unused)) static int tmpdir_remove(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Writes text to the file at path, failing the test when it cannot. */
__attribute__((unused)) static void write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    if (!fp)
        fail_msg("cannot write %s", path);
    fputs(text, fp);
    if (fclose(fp) != 0)
        fail_msg("cannot write %s", path);
}

/* The whole text of the file at path (malloc'ed, NUL-terminated), or NULL
 * when it cannot be opened. */
__attribute__((unused)) static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)len + 1);
    size_t got = fread(s, 1, (size_t)len, f);
    s[got] = '\0';
    fclose(f);
    return s;
}

/* |a - b| < tol, computed in double (NaN fails); on failure the values. */
#define assert_near(a, b, tol)                                                          \
    do {                                                                                \
        double near_a_ = (a), near_b_ = (b), near_tol_ = (tol);                         \
        if (!(fabs(near_a_ - near_b_) < near_tol_))                                     \
            fail_msg("%s = %.9g, %s = %.9g: differ by %.3g, not below %.3g", #a,        \
                     near_a_, #b, near_b_, fabs(near_a_ - near_b_), near_tol_);         \
    } while (0)

#endif
