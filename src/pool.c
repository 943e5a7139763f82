/* pool.c: worker threads made once, reused by every run (pool.h).
 *
 * One mutex guards the pool.  A run bumps the generation and wakes the
 * workers; worker i (call i + 1) runs its call when the run has that many,
 * and the last to return wakes the caller.  A worker compares the
 * generation with the last it saw, which is set when it is made, so that
 * one made while a run is under way waits for the next.
 */
#include "pool.h"

#include "deep.h"

#include <pthread.h>
#include <stdbool.h>
#include <stdint.h>
#include <unistd.h>

enum { POOL_MAX = 256 };

static struct {
    pthread_mutex_t lock;
    pthread_cond_t wake;                 /* a run was handed out, or the end */
    pthread_cond_t done;                 /* the last of a run's workers returned */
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
} pool = { .lock = PTHREAD_MUTEX_INITIALIZER, .wake = PTHREAD_COND_INITIALIZER,
           .done = PTHREAD_COND_INITIALIZER };

static void *worker(void *p)
{
    int i = (int)(intptr_t)p;
    pthread_mutex_lock(&pool.lock);
    unsigned seen = pool.seen[i];
    for (;;) {
        while (!pool.stop && pool.gen == seen)
            pthread_cond_wait(&pool.wake, &pool.lock);
        if (pool.stop)
            break;
        seen = pool.gen;
        if (i + 1 < pool.n) {
            PoolFn fn = pool.fn;
            void *arg = pool.arg;
            pthread_mutex_unlock(&pool.lock);
            fn(arg, i + 1);
            pthread_mutex_lock(&pool.lock);
            if (--pool.pending == 0)
                pthread_cond_signal(&pool.done);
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

void pool_warm(int n)
{
    pthread_mutex_lock(&pool.lock);
    grow(n - 1);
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
    grow(n - 1);
    int m = pool.nthreads < n - 1 ? pool.nthreads : n - 1;
    pool.fn = fn;
    pool.arg = arg;
    pool.n = m + 1;
    pool.pending = m;
    pool.gen++;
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
    pool.stop = true;
    pthread_cond_broadcast(&pool.wake);
    int n = pool.nthreads;
    pthread_mutex_unlock(&pool.lock);
    for (int i = 0; i < n; i++)
        pthread_join(pool.thread[i], NULL);
    pthread_mutex_lock(&pool.lock);
    pool.nthreads = 0;
    pool.stop = false;
    pthread_mutex_unlock(&pool.lock);
}
