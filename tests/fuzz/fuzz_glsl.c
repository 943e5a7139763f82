/* fuzz_glsl.c: the GLSL writer (tests/fuzz/fuzz.h).
 *
 * Per input: load and build the scene as fuzz_scene.c does, then write it
 * as each target of src/glsl.h: the paste-box snippet, the full fragment
 * shader, the Shadertoy one.  The text itself is not judged here (the
 * GLSL tests compile it: tests/t_glsl_validate.sh); a refusal must be a
 * diagnostic, never a crash. */
#include "fuzz.h"
#include "glsl.h"
#include "scene.h"

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fuzz_init();
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Arena *arena = arena_new();
    DiagCtx *diag = diag_new();
    bool io_error = false;
    const char *text = fuzz_text(arena, data, size);
    Program *prog = sema_load_with(fuzz_prelude, arena, diag, "fuzz.sdf", text, true, &io_error);
    Scene *s = prog && diag_error_count(diag) == 0 ? scene_build(prog, diag, true) : NULL;
    static const GlslTarget targets[] = {GLSL_PASTE, GLSL_FULL, GLSL_SHADERTOY};
    for (int i = 0; s && i < 3; i++) {
        GlslOptions opt = {.target = targets[i], .scene_name = "fuzz.sdf"};
        char *glsl = glsl_emit(s, &opt, diag, arena);
        if (glsl)
            fputs(glsl, fuzz_null);
    }
    diag_print(diag, fuzz_null);
    diag_free(diag);
    arena_free(arena);
    return 0;
}
