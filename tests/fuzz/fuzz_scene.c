/* fuzz_scene.c: the whole front end and the scene evaluator (tests/fuzz/fuzz.h).
 *
 * Per input: parse and check it against the shared prelude, build the scene
 * (evaluate it, lower it to its tapes), then evaluate the distance and
 * material tapes at a few points, the gradient at one and the interval
 * extension over a box, as `sdfc --at`, the renderer and the bounds search
 * do. */
#include "fuzz.h"
#include "scene.h"
#include "tape.h"

enum { NPOINTS = 5 };
static const float px[NPOINTS] = {0, 1, -2.5f, 0.25f, 100};
static const float py[NPOINTS] = {0, 0, 1, -0.75f, -3};
static const float pz[NPOINTS] = {0, 0, 3, 1e-3f, 7};

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fuzz_init();
    return 0;
}

static void probe_tapes(Scene *s)
{
    if (!s->dist)
        return;
    TapeScratch *scr = tape_scratch_new(s->mat ? s->mat : s->dist);
    float d[NPOINTS], m[1 + MAT_CHANNELS][NPOINTS];
    float *out[1 + MAT_CHANNELS];
    for (int k = 0; k < 1 + MAT_CHANNELS; k++)
        out[k] = m[k];
    tape_eval(s->dist, scr, px, py, pz, NPOINTS, (float *const[]){d});
    if (s->mat)
        tape_eval(s->mat, scr, px, py, pz, NPOINTS, out);
    float g[3];
    tape_eval_grad(s->dist, scr, px + 2, py + 2, pz + 2, 1, NULL, &g[0], &g[1], &g[2]);
    tape_scratch_free(scr);
    Interval iv[1];
    tape_eval_interval(s->dist, (Interval){-1, 1}, (Interval){-2, 0.5f}, (Interval){0, 3}, iv);
    if (s->step) {
        TapeScratch *ss = tape_scratch_new(s->step);
        (void)tape_eval1(s->step, ss, 0.5f, 0.5f, 0.5f);
        tape_scratch_free(ss);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Arena *arena = arena_new();
    DiagCtx *diag = diag_new();
    bool io_error = false;
    const char *text = fuzz_text(arena, data, size);
    Program *prog = sema_load_with(fuzz_prelude, arena, diag, "fuzz.sdf", text, true, &io_error);
    if (prog && diag_error_count(diag) == 0) {
        Scene *s = scene_build(prog, diag, true);
        if (s)
            probe_tapes(s);
    }
    diag_print(diag, fuzz_null);
    diag_free(diag);
    arena_free(arena);
    return 0;
}
