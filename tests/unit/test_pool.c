/* test_pool.c: the worker pool (src/pool.h) calls fn once for each k of
 * a run, on as many threads as it can, and returns only when every call
 * has; a run from inside a run, or from two threads at once, still does;
 * the first worker faults in the pages pool_warm asks for, and
 * pool_warm_end or a run stops it.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <sched.h>
#include <stdbool.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "pool.h"
#include "render.h"

enum { MAXN = 16 };

typedef struct Count {
    int calls[MAXN];                     /* atomic */
    int running;                         /* atomic: calls under way */
    int most;                            /* the most under way at once */
    int expect;                          /* calls that should be under way at once */
    pthread_t who[MAXN];
} Count;

static void counted(void *arg, int k)
{
    Count *c = arg;
    int now = __atomic_add_fetch(&c->running, 1, __ATOMIC_SEQ_CST);
    int most = __atomic_load_n(&c->most, __ATOMIC_SEQ_CST);
    while (now > most && !__atomic_compare_exchange_n(&c->most, &most, now, false,
                                                      __ATOMIC_SEQ_CST, __ATOMIC_SEQ_CST))
        ;
    /* until the others have started too (2 s at most: a pool that ran the
     * calls one after another fails on most, below) */
    for (int i = 0; i < 2000 && __atomic_load_n(&c->most, __ATOMIC_SEQ_CST) < c->expect; i++)
        nanosleep(&(struct timespec){0, 1000 * 1000}, NULL);
    c->who[k] = pthread_self();
    __atomic_add_fetch(&c->calls[k], 1, __ATOMIC_SEQ_CST);
    __atomic_sub_fetch(&c->running, 1, __ATOMIC_SEQ_CST);
}

static void check_once_each(const Count *c, int n)
{
    for (int k = 0; k < MAXN; k++)
        assert_int_equal(c->calls[k], k < n ? 1 : 0);
    assert_int_equal(c->running, 0);
}

/* A run of n calls that must all be under way at once: each once. */
static void run_at_once(int n)
{
    Count c;
    memset(&c, 0, sizeof c);
    c.expect = n;
    pool_run(n, counted, &c);
    check_once_each(&c, n);
    assert_int_equal(c.most, n);
}

/* Each k once, k = 0 on the caller, the calls at once on threads of
 * their own; the same with the workers made ahead, and run after run. */
static void test_run_calls_each_once(void **state)
{
    (void)state;
    for (int n = 1; n <= 4; n++) {
        Count c;
        memset(&c, 0, sizeof c);
        c.expect = n;
        pool_run(n, counted, &c);
        check_once_each(&c, n);
        assert_true(pthread_equal(c.who[0], pthread_self()));
        assert_int_equal(c.most, n);
        for (int k = 1; k < n; k++)
            assert_false(pthread_equal(c.who[k], pthread_self()));
    }
    pool_warm(8, 0);
    for (int r = 0; r < 200; r++) {
        Count c;
        memset(&c, 0, sizeof c);
        int n = 1 + r % 8;
        pool_run(n, counted, &c);
        check_once_each(&c, n);
    }
    pool_stop();
    Count c;
    memset(&c, 0, sizeof c);
    pool_run(3, counted, &c);            /* after pool_stop: made again */
    check_once_each(&c, 3);
    pool_stop();
}

/* A run inside a run gets threads of its own. */
static void nested(void *arg, int k)
{
    Count *inner = arg;
    if (k == 1)
        pool_run(3, counted, inner);
}

static void test_run_inside_run(void **state)
{
    (void)state;
    Count inner;
    memset(&inner, 0, sizeof inner);
    inner.expect = 3;
    pool_run(2, nested, &inner);
    check_once_each(&inner, 3);
    assert_int_equal(inner.most, 3);
    pool_stop();
}

/* Two threads running at once: each run's calls happen, once each. */
typedef struct Runner {
    Count c;
    int n;
} Runner;

static void *runner(void *p)
{
    Runner *r = p;
    for (int i = 0; i < 20; i++) {
        memset(&r->c, 0, sizeof r->c);
        pool_run(r->n, counted, &r->c);
        for (int k = 0; k < MAXN; k++)
            if (r->c.calls[k] != (k < r->n ? 1 : 0))
                return (void *)1;
    }
    return NULL;
}

static void test_runs_from_two_threads(void **state)
{
    (void)state;
    Runner a = { .n = 3 }, b = { .n = 4 };
    pthread_t ta, tb;
    assert_int_equal(pthread_create(&ta, NULL, runner, &a), 0);
    assert_int_equal(pthread_create(&tb, NULL, runner, &b), 0);
    void *ra, *rb;
    pthread_join(ta, &ra);
    pthread_join(tb, &rb);
    assert_null(ra);
    assert_null(rb);
    pool_stop();
}

static long faults(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_minflt;
}

/* The pages pool_warm asks for are faulted in by a worker; pool_warm_end
 * returns once it is done (stopped or not), and a run right after
 * pool_warm, without pool_warm_end, stops it and runs. */
static void test_warm(void **state)
{
    (void)state;
    if (sysconf(_SC_NPROCESSORS_ONLN) < 2) {
        print_message("skip: one core, pool_warm faults in nothing there\n");
        skip();
    }
    enum { WARM = 8 << 20 };
    long page = sysconf(_SC_PAGESIZE), before = faults();
    pool_warm(1, WARM);                  /* a thread made for the pages alone */
    for (int k = 0; k < 500 && faults() - before < WARM / page * 3 / 4; k++)
        nanosleep(&(struct timespec){0, 10 * 1000 * 1000}, NULL);
    pool_warm_end();
    pool_warm_end();                     /* again: nothing to wait for */
    assert_true(faults() - before >= WARM / page / 2);
    pool_stop();
    for (int r = 0; r < 20; r++) {
        pool_warm(2, WARM);
        run_at_once(2);
        pool_stop();
    }
}

static double process_cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* After pool_warm the workers wait for the run awake (they spin); after
 * the run they sleep: 150 ms of nothing to do cost the process next to
 * no CPU (a spinning worker would take about 100 ms of it). */
static void test_asleep_after_run(void **state)
{
    (void)state;
    pool_warm(2, 0);
    run_at_once(2);
    double cpu0 = process_cpu_ms();
    nanosleep(&(struct timespec){0, 150 * 1000 * 1000}, NULL);
    double idle = process_cpu_ms() - cpu0;
    print_message("CPU while idle after a run: %.1f ms\n", idle);
    assert_true(idle < 40);
    pool_stop();
}

/* The default thread count follows the affinity mask, as taskset and a
 * container's cpuset set it: pool_cores counts the mask's cores, and
 * render_threads(0) makes one thread per core; under one core, one. */
static void test_cores_follow_affinity(void **state)
{
    (void)state;
    cpu_set_t all, one;
    assert_int_equal(sched_getaffinity(0, sizeof all, &all), 0);
    assert_int_equal(pool_cores(), CPU_COUNT(&all));
    assert_int_equal(render_threads(0), CPU_COUNT(&all));
    assert_int_equal(render_threads(3), 3);
    int first = 0;
    while (!CPU_ISSET(first, &all))
        first++;
    CPU_ZERO(&one);
    CPU_SET(first, &one);
    assert_int_equal(sched_setaffinity(0, sizeof one, &one), 0);
    int cores = pool_cores(), threads = render_threads(0);
    assert_int_equal(sched_setaffinity(0, sizeof all, &all), 0);
    assert_int_equal(cores, 1);
    assert_int_equal(threads, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_run_calls_each_once),
        cmocka_unit_test(test_run_inside_run),
        cmocka_unit_test(test_runs_from_two_threads),
        cmocka_unit_test(test_warm),
        cmocka_unit_test(test_asleep_after_run),
        cmocka_unit_test(test_cores_follow_affinity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
