/* limit.h: the budgets every run works within (docs/reliability.md).
 *
 * A scene from a stranger must end in a located diagnostic, not a hang, a
 * crash or the OOM killer.  Each budget below is far above what a real
 * scene needs (docs/reliability.md gives the figures of the examples) and
 * has a command-line option that raises or lowers it: `--limit-NAME N`,
 * parsed from this one table by main.c and listed by `--help`.
 *
 * The budgets are one process-wide setting: main sets them once, before
 * any work, with limits_set; the front end (input size, imports), the
 * evaluator (work, depth, nodes, iterations), the deep-stack thread
 * (deep.h) and the allocator (mem.h) read them with limits().  Library
 * users that never call limits_set get the defaults.
 *
 * What is not here, and why:
 *   - the parser's 1,000 levels of nesting (lang/parser.y): bison's own
 *     stack bounds it too; a deeper scene is generated, and a loop builds
 *     it without nesting;
 *   - TAPE_MAX_REGS (tape.h): every render thread holds that many rows of
 *     scratch, so it is a property of the renderer, not of a run. */
#ifndef SDFC_LIMIT_H
#define SDFC_LIMIT_H

#include <stdbool.h>

/* Counts are held as doubles so that one table (limit_options) can set
 * and print them all. */
typedef struct Limits {
    double work;            /* evaluation steps: expressions, calls, shape applications */
    double depth;           /* nested calls and shape applications, and a shape's depth */
    double nodes;           /* tape-builder nodes of one scene */
    double iterations;      /* unrolled loop iterations, all loops of one evaluation */
    double input_mb;        /* bytes of one scene or module file, in MB */
    double time_s;          /* wall time of the whole run; 0: none */
    double memory_mb;       /* memory sdfc allocates (mem.h), in MB; 0: none */
    bool sandbox;           /* imports only from the stdlib and the scene's folder */
} Limits;

/* One row per `--limit-NAME` option, in the order --help lists them. */
typedef struct LimitOption {
    const char *name;       /* "work": the option is --limit-work */
    const char *unit;       /* shown in --help: "N", "MB", "S" */
    double min, max;        /* accepted values */
    unsigned offset;        /* of its field in Limits */
    const char *help;       /* one line, without the default */
} LimitOption;

extern const Limits limits_default;
extern const LimitOption limit_options[];
extern const int limit_noptions;

const Limits *limits(void);
void limits_set(const Limits *l);

/* The field of l that option o sets. */
double *limits_field(Limits *l, const LimitOption *o);
double limits_get(const Limits *l, const LimitOption *o);

#endif
