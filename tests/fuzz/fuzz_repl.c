/* fuzz_repl.c: the REPL's line reader and session (tests/fuzz/fuzz.h).
 *
 * Per input: a session (repl_run, not interactive) on a small scene file,
 * written once at start-up, so that d(), grad(), march(), :trace and
 * :audit have a scene, reads the input as its lines from a memory stream
 * and writes its answers to /dev/null: definitions, expressions, multi-line
 * input, the commands.  Two commands are left out, by skipping inputs
 * that contain what they begin with: ":l", since `:load PATH` reads
 * whatever path the user names (/dev/zero reads forever), the user's own
 * choice, not hostile input; and ":a", since :audit samples 4096 points of
 * every node, 0.1 s a node under the sanitizers, by design: an input that
 * names it would cost a hundred others (fuzz_scene evaluates the same
 * tapes). */
#include "fuzz.h"
#include "repl.h"

#include <unistd.h>

static const char scene_text[] =
    "fn post(h: float) -> shape { return box([0.25, h, 0.25]); }\n"
    "let ball = sphere(1).color([0.9, 0.3, 0.2]);\n"
    "scene ball | post(2).translate([1.5, 0, 0]);\n";
static char scene_path[] = "/tmp/sdfc-fuzz-repl-XXXXXX.sdf";

static void remove_scene(void)
{
    unlink(scene_path);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    fuzz_init();
    int fd = mkstemps(scene_path, 4);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f || fputs(scene_text, f) == EOF || fclose(f) != 0) {
        perror("fuzz_repl: the scene file");
        exit(1);
    }
    atexit(remove_scene);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0 || memmem(data, size, ":l", 2) || memmem(data, size, ":a", 2))
        return 0;
    FILE *in = fmemopen((void *)data, size, "r");
    if (!in)
        return 0;
    repl_run(scene_path, fuzz_prelude, in, fuzz_null, false);
    fclose(in);
    return 0;
}
