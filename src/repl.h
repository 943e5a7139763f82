/* repl.h: `sdfc --repl [scene.sdf]` (docs/repl.md).
 *
 * Reads lines from in; on a terminal with line editing, history (in
 * ~/.sdfc_history) and tab completion by libedit, else plain: no prompt,
 * one result per input line, so it can be scripted.  Uses the same
 * front end, scene evaluator and tape as the renderer: d(p) here is
 * `sdfc --at` bit for bit.
 */
#ifndef SDFC_REPL_H
#define SDFC_REPL_H

#include <stdbool.h>
#include <stdio.h>

/* Returns the exit status: 0 after :quit or end of input; 1 when the
 * session is not interactive (a script) and printed an `error:` line, or
 * when not even the prelude loads (docs/repl.md, "Exit status").  prelude: the
 * checked stdlib prelude (sema.h) that every load of the session starts
 * from; NULL: the session makes one of its own (a caller that runs many
 * sessions, such as tests/fuzz/fuzz_repl.c, passes one). */
struct Prelude;
int repl_run(const char *scene_path, const struct Prelude *prelude, FILE *in, FILE *out,
             bool interactive);
/* The same with 'time' at the given seconds (--repl --time T; :time T
 * changes it in the session). */
int repl_run_at(const char *scene_path, const struct Prelude *prelude, FILE *in, FILE *out,
                bool interactive, float time);

#endif
