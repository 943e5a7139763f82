/* deep.c: a deep-stack thread per call (deep.h). */
#include "deep.h"

#include "limit.h"

#include <pthread.h>
#include <signal.h>
#include <stdbool.h>

typedef struct DeepCall {
    void (*fn)(void *arg);
    void *arg;
} DeepCall;

static void *deep_thread(void *p)
{
    DeepCall *c = p;
    c->fn(c->arg);
    return NULL;
}

bool deep_spawn(pthread_t *t, const pthread_attr_t *attr, void *(*fn)(void *), void *arg)
{
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGQUIT);
    /* the new thread inherits the mask; the caller's own is restored */
    pthread_sigmask(SIG_BLOCK, &block, &old);
    bool ok = pthread_create(t, attr, fn, arg) == 0;
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return ok;
}

void deep_run(void (*fn)(void *arg), void *arg)
{
    DeepCall c = {fn, arg};
    double want = limits()->depth * (double)DEEP_PER_LEVEL;
    size_t bytes = want > DEEP_STACK ? (size_t)want : DEEP_STACK;
    pthread_attr_t attr;
    pthread_t t;
    bool threaded = pthread_attr_init(&attr) == 0 &&
                    pthread_attr_setstacksize(&attr, bytes) == 0 &&
                    deep_spawn(&t, &attr, deep_thread, &c);
    if (threaded)
        pthread_join(t, NULL);
    else
        fn(arg);
    pthread_attr_destroy(&attr);
}
