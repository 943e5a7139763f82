/* pool.c: worker threads made once, reused by every run (pool.h).
 *
 * One mutex guards the pool.  A run bumps the generation and wakes the
 * workers; worker i (call i + 1) runs its call when the run has that many,
 * and the last to return wakes the caller.  A worker compares the
 * generation with the last it saw, which is set when it is made, so that
 * one made while a run is under way waits for the next.
 *
 * After pool_warm (a run is on its way: the scene is loading), a worker
 * the run will take first spins for POOL_SPIN_MS (as many workers as
 * there are cores but one, which the load needs), watching the
 * generation (written atomically, under the lock too), and only then
 * sleeps on the condition variable; after a run it sleeps at once, so that
 * a process that renders one frame burns no core once it is done.  On the
 * virtual machines this is measured on, a thread asleep on an idle core
 * took 1 to 5 ms to wake (its core halted, and the host has to run it
 * again): a sixth of a 14 ms frame on two threads.  The spin is pause
 * instructions only: with a sched_yield in it, the wake-ups were late as
 * often as without the spin.
 *
 * The first worker that pool_warm makes faults in its pages (mem_warm)
 * before it waits, so that no second thread competes with it for the
 * core the load leaves idle; pool_warm_end, or a run, stops it.  Every
 * worker first faults in the top of its own stack (mem_warm_stack), where
 * a render's tiles keep their rows: some 20 faults that had been in each
 * worker's first tile.
 */
#include "pool.h"

#include "deep.h"
#include "mem.h"

#include <pthread.h>
#include <sched.h>
#include <stdbool.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>

/* POOL_SPIN_MS: long enough for the load of most scenes (1000 spheres
 * take 40 ms to compile and bound) and the writing of a frame between
 * two of --frames. */
enum { POOL_MAX = 256, POOL_SPIN_MS = 100 };

static struct {
    pthread_mutex_t lock;
    pthread_cond_t wake;                 /* a run was handed out, or the end */
    pthread_cond_t done;                 /* the last of a run's workers returned, or
                                          * the pages were faulted in */
    pthread_t thread[POOL_MAX];
    unsigned seen[POOL_MAX];             /* the generation a worker was made in */
    int nthreads;
    unsigned gen;                        /* runs handed out */
    int n;                               /* this run's calls on workers and caller */
    PoolFn fn;
    void *arg;
    int pending;                         /* this run's calls on workers not yet returned */
    bool busy;                           /* a run is under way */
    bool stop;
    int expect;                          /* calls the next run is expected to have */
    unsigned spins;                      /* pool_warm calls: each asks the workers to spin */
    size_t warm;                         /* bytes the first new worker faults in */
    bool warming;                        /* it is doing so */
    int warm_stop;                       /* atomic: stop it */
} pool = { .lock = PTHREAD_MUTEX_INITIALIZER, .wake = PTHREAD_COND_INITIALIZER,
           .done = PTHREAD_COND_INITIALIZER };

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static void cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

/* Spins (without the lock) until a run after seen is handed out, the
 * pool stops, or POOL_SPIN_MS pass. */
static void spin_for_run(unsigned seen)
{
    double t0 = now_ms();
    for (;;) {
        for (int k = 0; k < 64; k++)
            cpu_relax();
        if (__atomic_load_n(&pool.gen, __ATOMIC_ACQUIRE) != seen ||
            __atomic_load_n(&pool.stop, __ATOMIC_ACQUIRE) || now_ms() - t0 > POOL_SPIN_MS)
            return;
    }
}

/* Worker i's pages, when it has them to fault in (under the lock, which
 * it leaves meanwhile). */
static void warm_pages(int i)
{
    if (i != 0 || !pool.warming)
        return;
    size_t bytes = pool.warm;
    pthread_mutex_unlock(&pool.lock);
    mem_warm(bytes, &pool.warm_stop);
    pthread_mutex_lock(&pool.lock);
    pool.warming = false;
    pthread_cond_broadcast(&pool.done);
}

static void *worker(void *p)
{
    int i = (int)(intptr_t)p;
    mem_warm_stack();
    pthread_mutex_lock(&pool.lock);
    unsigned seen = pool.seen[i], spun = 0;  /* the pool_warm it last spun for */
    warm_pages(i);
    for (;;) {
        bool spin = i + 1 < pool.expect && spun != pool.spins;
        if (!pool.stop && pool.gen == seen && spin) {
            spun = pool.spins;
            pthread_mutex_unlock(&pool.lock);
            spin_for_run(seen);
            pthread_mutex_lock(&pool.lock);
            continue;
        }
        while (!pool.stop && pool.gen == seen && !(i + 1 < pool.expect && spun != pool.spins))
            pthread_cond_wait(&pool.wake, &pool.lock);
        if (pool.stop)
            break;
        if (pool.gen == seen)
            continue;                    /* woken by pool_warm: spin */
        seen = pool.gen;
        spun = pool.spins;               /* the run pool_warm announced came */
        if (i + 1 < pool.n) {
            PoolFn fn = pool.fn;
            void *arg = pool.arg;
            pthread_mutex_unlock(&pool.lock);
            fn(arg, i + 1);
            pthread_mutex_lock(&pool.lock);
            if (--pool.pending == 0)
                pthread_cond_broadcast(&pool.done);
        }
    }
    pthread_mutex_unlock(&pool.lock);
    return NULL;
}

/* Up to want workers (under the lock); fewer when threads cannot be made. */
static void grow(int want)
{
    want = want < POOL_MAX ? want : POOL_MAX;
    while (pool.nthreads < want) {
        int i = pool.nthreads;
        pool.seen[i] = pool.gen;
        if (!deep_spawn(&pool.thread[i], NULL, worker, (void *)(intptr_t)i))
            break;
        pool.nthreads++;
    }
}

int pool_cores(void)
{
    cpu_set_t set;
    long cpus = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set)
                                                            : sysconf(_SC_NPROCESSORS_ONLN);
    return cpus > 0 ? (int)cpus : 1;
}

void pool_warm(int n, size_t warm)
{
    pthread_mutex_lock(&pool.lock);
    /* no more spinners than the cores this process may run on, but one:
     * the load runs on that one; nor pages faulted in ahead on it */
    int cpus = pool_cores();
    pool.expect = n > cpus ? cpus : n;
    pool.spins++;
    pthread_cond_broadcast(&pool.wake);  /* the workers made before: spin */
    bool fresh = pool.nthreads == 0;
    if (fresh && warm > 0 && cpus > 1) {
        pool.warm = warm;
        pool.warming = true;             /* before the worker starts: pool_warm_end waits */
        __atomic_store_n(&pool.warm_stop, 0, __ATOMIC_RELAXED);
    }
    grow(n - 1 > 0 ? n - 1 : pool.warming ? 1 : 0);
    if (pool.nthreads == 0)
        pool.warming = false;            /* no thread could be made */
    pthread_mutex_unlock(&pool.lock);
}

/* Stops the first worker's faulting in (under the lock) and waits until
 * its block is back with malloc. */
static void warm_end_locked(void)
{
    __atomic_store_n(&pool.warm_stop, 1, __ATOMIC_RELAXED);
    while (pool.warming)
        pthread_cond_wait(&pool.done, &pool.lock);
}

void pool_warm_end(void)
{
    pthread_mutex_lock(&pool.lock);
    warm_end_locked();
    pthread_mutex_unlock(&pool.lock);
}

/* A run while another is under way: threads of its own. */
typedef struct Fresh {
    PoolFn fn;
    void *arg;
    int k;
} Fresh;

static void *fresh_main(void *p)
{
    Fresh *f = p;
    f->fn(f->arg, f->k);
    return NULL;
}

static void run_fresh(int n, PoolFn fn, void *arg)
{
    Fresh f[POOL_MAX];
    pthread_t t[POOL_MAX];
    bool made[POOL_MAX] = { false };
    for (int k = 1; k < n; k++) {
        f[k] = (Fresh){ fn, arg, k };
        made[k] = deep_spawn(&t[k], NULL, fresh_main, &f[k]);
    }
    fn(arg, 0);
    for (int k = 1; k < n; k++)
        if (!made[k])
            fn(arg, k);
    for (int k = 1; k < n; k++)
        if (made[k])
            pthread_join(t[k], NULL);
}

void pool_run(int n, PoolFn fn, void *arg)
{
    n = n < POOL_MAX ? n : POOL_MAX;
    if (n <= 1) {
        if (n == 1)
            fn(arg, 0);
        return;
    }
    pthread_mutex_lock(&pool.lock);
    if (pool.busy) {
        pthread_mutex_unlock(&pool.lock);
        run_fresh(n, fn, arg);
        return;
    }
    pool.busy = true;
    warm_end_locked();
    pool.expect = n;
    grow(n - 1);
    int m = pool.nthreads < n - 1 ? pool.nthreads : n - 1;
    pool.fn = fn;
    pool.arg = arg;
    pool.n = m + 1;
    pool.pending = m;
    __atomic_store_n(&pool.gen, pool.gen + 1, __ATOMIC_RELEASE);
    pthread_cond_broadcast(&pool.wake);
    pthread_mutex_unlock(&pool.lock);
    fn(arg, 0);
    for (int k = m + 1; k < n; k++)      /* no thread could be made for these */
        fn(arg, k);
    pthread_mutex_lock(&pool.lock);
    while (pool.pending > 0)
        pthread_cond_wait(&pool.done, &pool.lock);
    pool.busy = false;
    pthread_mutex_unlock(&pool.lock);
}

void pool_stop(void)
{
    pthread_mutex_lock(&pool.lock);
    warm_end_locked();
    __atomic_store_n(&pool.stop, true, __ATOMIC_RELEASE);
    pthread_cond_broadcast(&pool.wake);
    int n = pool.nthreads;
    pthread_mutex_unlock(&pool.lock);
    for (int i = 0; i < n; i++)
        pthread_join(pool.thread[i], NULL);
    pthread_mutex_lock(&pool.lock);
    pool.nthreads = 0;
    __atomic_store_n(&pool.stop, false, __ATOMIC_RELEASE);
    pthread_mutex_unlock(&pool.lock);
}
