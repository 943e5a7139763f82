/* test_mem.c: the allocation family's large, huge-page and 64-byte
 * aligned paths (src/mem.h): they hand out zeroed, writable memory of the
 * size asked, aligned as promised, counted in mem_in_use until freed; and
 * pages faulted in ahead by mem_warm serve the allocations after it
 * without faults of their own.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <pthread.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "mem.h"

/* Every byte of a fresh buffer is zero, and the whole of it can be
 * written; held bytes grow by at least its size and come back on free. */
static void check_buffer(unsigned char *p, size_t n, size_t before, void (*release)(void *))
{
    assert_non_null(p);
    for (size_t i = 0; i < n; i += 4093)
        assert_int_equal(p[i], 0);
    assert_int_equal(p[n - 1], 0);
    assert_true(mem_in_use() >= before + n);
    memset(p, 0xab, n);
    release(p);
    assert_int_equal(mem_in_use(), before);
}

static void test_alloc_huge_sizes(void **state)
{
    (void)state;
    /* below the huge threshold (plain calloc), at it, between and above
     * whole huge pages: an 800x600 RGB float image is 5,760,000 bytes */
    const size_t sizes[] = {1, 4096, (1u << 20) - 1, 1u << 20, (2u << 20) + 3, 5760000};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        size_t before = mem_in_use();
        unsigned char *p = mem_alloc_huge(sizes[k]);
        if (sizes[k] >= (1u << 20))
            assert_int_equal((uintptr_t)p % (2u << 20), 0);   /* whole huge pages */
        check_buffer(p, sizes[k], before, mem_free_huge);
    }
}

/* More huge buffers at once than there are mappings kept track of: the
 * rest come from the heap, and every one is zeroed, aligned and freed. */
static void test_alloc_huge_many(void **state)
{
    (void)state;
    enum { N = 20, SIZE = 1u << 20 };
    size_t before = mem_in_use();
    unsigned char *p[N];
    for (int k = 0; k < N; k++) {
        p[k] = mem_alloc_huge(SIZE);
        assert_int_equal((uintptr_t)p[k] % (2u << 20), 0);
        assert_int_equal(p[k][SIZE - 1], 0);
        memset(p[k], k, SIZE);
    }
    assert_true(mem_in_use() >= before + (size_t)N * SIZE);
    for (int k = 0; k < N; k++) {
        assert_int_equal(p[k][SIZE / 2], k);
        mem_free_huge(p[k]);
    }
    assert_int_equal(mem_in_use(), before);
}

/* Rows for vector loops start on a 64-byte boundary, whatever the size. */
static void test_alloc_lines(void **state)
{
    (void)state;
    const size_t sizes[] = {1, 63, 64, 65, 1024, 256 * 4 * 37, 1u << 20};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        size_t before = mem_in_use();
        unsigned char *p = mem_alloc_lines(sizes[k]);
        assert_int_equal((uintptr_t)p % 64, 0);
        check_buffer(p, sizes[k], before, mem_free);
    }
}

/* A huge arena's allocations are zeroed and its blocks all go back. */
static void test_huge_arena(void **state)
{
    (void)state;
    size_t before = mem_in_use();
    Arena *a = arena_new_huge();
    size_t total = 0;
    for (int i = 0; i < 200; i++) {
        size_t n = 1000 + 37 * (size_t)i * (size_t)i;
        unsigned char *p = arena_alloc(a, n);
        assert_int_equal(p[0], 0);
        assert_int_equal(p[n - 1], 0);
        memset(p, 0xcd, n);
        total += n;
    }
    assert_true(arena_bytes(a) >= total);
    arena_free(a);
    assert_int_equal(mem_in_use(), before);
}

static long faults(int who)
{
    struct rusage ru;
    getrusage(who, &ru);
    return ru.ru_minflt;
}

/* mem_warm on another thread faults in pages (the process's faults grow
 * while this thread's do not); after it a buffer of a quarter of them,
 * written through, takes few faults of its own, where fresh memory would
 * take one a page.  And it stops at once when told to. */
typedef struct Warm {
    size_t bytes, done;
    int stop;
} Warm;

static void *warm_thread(void *p)
{
    Warm *w = p;
    w->done = mem_warm(w->bytes, &w->stop);
    return NULL;
}

static void test_warm_pages(void **state)
{
    (void)state;
#if defined(__SANITIZE_ADDRESS__)
    print_message("skip: AddressSanitizer's allocator keeps freed memory aside, so no page is reused\n");
    skip();
#endif
    enum { WARM = 4 << 20, USE = 1 << 20 };
    long page = sysconf(_SC_PAGESIZE);
    long before = faults(RUSAGE_SELF), mine = faults(RUSAGE_THREAD);
    Warm w = { WARM, 0, 0 };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, warm_thread, &w), 0);
    pthread_join(t, NULL);
    assert_int_equal(w.done, WARM);
    assert_true(faults(RUSAGE_SELF) - before >= WARM / page / 2);
    assert_true(faults(RUSAGE_THREAD) - mine < WARM / page / 8);
    mine = faults(RUSAGE_THREAD);
    unsigned char *p = mem_alloc(USE);
    memset(p, 0x5a, USE);
    long taken = faults(RUSAGE_THREAD) - mine;
    mem_free(p);
    assert_true(taken < USE / page / 8);
    Warm told = { WARM, 1, 1 };          /* stopped before it began */
    warm_thread(&told);
    assert_int_equal(told.done, 0);
}

int main(void)
{
    mem_keep_pages();                   /* as sdfc's main does, before any thread */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_warm_pages),   /* first: on a heap no test has warmed */
        cmocka_unit_test(test_alloc_huge_sizes),
        cmocka_unit_test(test_alloc_huge_many),
        cmocka_unit_test(test_huge_arena),
        cmocka_unit_test(test_alloc_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
