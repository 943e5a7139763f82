/* deep.h: run a function on a thread with a deep stack.
 *
 * The front end, the evaluator and the GLSL backend recurse as deep as a
 * scene nests (a union of thousands of shapes is a chain that deep, and
 * the evaluator allows 20,000 nested calls: docs/reliability.md), far past
 * the 8 MB a main thread gets.  deep_run() calls fn(arg) on a new thread
 * with DEEP_STACK bytes of stack, of which only the pages it touches are
 * committed, and waits for it.  Every command evaluates through it, the
 * REPL one input at a time, so that one limit holds everywhere.
 *
 * The thread blocks SIGINT, SIGTERM and SIGQUIT, so those reach the
 * calling thread (the REPL's line reader keeps the terminal's Ctrl-C).
 * When no such thread can be made, fn runs on the caller's stack. */
#ifndef SDFC_DEEP_H
#define SDFC_DEEP_H

#include <pthread.h>
#include <stdbool.h>

/* The stack: DEEP_STACK, or DEEP_PER_LEVEL bytes for each level the depth
 * limit allows (limit.h) when that is more.  A level of the evaluator
 * takes about 5 KB (measured on a chain of 100,000 calls); the margin is
 * for sanitizer builds, whose frames are larger. */
enum { DEEP_STACK = 512 << 20, DEEP_PER_LEVEL = 24 << 10 };

void deep_run(void (*fn)(void *arg), void *arg);

/* pthread_create (attr may be NULL) of a thread that blocks SIGINT,
 * SIGTERM and SIGQUIT, as deep_run's does (pool.h's workers too). */
bool deep_spawn(pthread_t *t, const pthread_attr_t *attr, void *(*fn)(void *), void *arg);

#endif
