/* limit.c: the budgets' defaults and their option table (limit.h). */
#include "limit.h"

#include <stddef.h>

/* The figures behind the defaults are in docs/reliability.md: the largest
 * example needs about 3,000 steps of work and 1,000 spheres about 36,000;
 * 10 million steps take about 2 s. */
const Limits limits_default = {
    .work = 10 * 1000 * 1000,
    .depth = 20000,
    .nodes = 4 * 1000 * 1000,
    .iterations = 1000 * 1000,
    .input_mb = 64,
    .time_s = 0,
    .memory_mb = 0,
    .sandbox = false,
};

#define FIELD(f) (unsigned)offsetof(Limits, f)
const LimitOption limit_options[] = {
    {"work", "N", 1, 1e12, FIELD(work), "evaluation steps while building the scene"},
    {"depth", "N", 1, 1e6, FIELD(depth), "nested calls and shapes"},
    {"nodes", "N", 1, 1e9, FIELD(nodes), "operations of the scene after inlining"},
    {"iterations", "N", 1, 1e12, FIELD(iterations), "unrolled loop iterations"},
    {"input", "MB", 1, 1e6, FIELD(input_mb), "size of the scene and of each import"},
    {"time", "S", 0, 1e7, FIELD(time_s), "wall time of the whole run, 0 for none"},
    {"memory", "MB", 0, 1e9, FIELD(memory_mb), "memory sdfc allocates, 0 for none"},
};
#undef FIELD
const int limit_noptions = (int)(sizeof limit_options / sizeof limit_options[0]);

static Limits current;
static bool current_set;

const Limits *limits(void) { return current_set ? &current : &limits_default; }

void limits_set(const Limits *l)
{
    current = *l;
    current_set = true;
}

double *limits_field(Limits *l, const LimitOption *o)
{
    return (double *)((char *)l + o->offset);
}

double limits_get(const Limits *l, const LimitOption *o)
{
    return *(const double *)((const char *)l + o->offset);
}
