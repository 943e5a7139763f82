/* pool.h: worker threads made once and reused by every parallel run.
 *
 * A frame's threads had been created when its render began and joined at
 * its end: the second thread started its first tile 0.3 ms after the
 * first, and the join took another 0.2 ms, some 4% of a 13 ms frame on two
 * threads (docs/performance.md, "Memory given ahead, threads made
 * ahead").  pool_warm makes the workers ahead of the work (main.c calls
 * it as a render's scene loads); the first of them faults in the frame's
 * pages while the load runs (mem_warm, mem.h), and they wait for pool_run
 * to hand them the work awake, spinning for a while before they sleep
 * (pool.c); after a run they sleep at once.
 *
 * pool_run(n, fn, arg) calls fn(arg, k) once for each k in 0..n-1, k = 0
 * on the calling thread and the others on workers, and returns when every
 * call has.  The workers are made on first need if pool_warm did not make
 * them; one run is under way at a time, and a run begun during another (from
 * another thread, or from inside fn) gets threads of its own, made and
 * joined as before.  When no thread can be made, the calls that have no
 * thread run one after another on the caller: fn must not wait for its
 * siblings.  The workers block SIGINT, SIGTERM and SIGQUIT, as deep.h's
 * thread does; they live until pool_stop, or the end of the process. */
#ifndef SDFC_POOL_H
#define SDFC_POOL_H

#include <stddef.h>

typedef void (*PoolFn)(void *arg, int k);

/* Makes the workers for runs of up to n calls (n - 1 threads) now.  When
 * none was made before, warm > 0 and the process may run on more than one
 * core, the first of them faults in warm bytes of heap first (one thread
 * is made for that when n is 1); pool_warm_end stops that and returns
 * once the pages are back with malloc, to be taken by the allocations
 * after it.  A run stops it too. */
void pool_warm(int n, size_t warm);
void pool_warm_end(void);
void pool_run(int n, PoolFn fn, void *arg);
/* Ends the workers and waits for them (at exit, or in tests). */
void pool_stop(void);
/* The cores this process may run on: its affinity mask (taskset, a
 * container's cpuset), else the cores online; at least 1. */
int pool_cores(void);

#endif
