/* mem.c: allocation family and arenas (see mem.h).
 *
 * An arena is a chain of large blocks; allocations are bumped from the
 * newest block and never freed one by one.  Requests larger than a block
 * get a block of their own.
 */
#include "mem.h"

#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/mman.h>
#include <unistd.h>

static void out_of_memory(size_t size)
{
    fprintf(stderr, "sdfc: out of memory (allocating %zu bytes)\n", size);
    abort();
}

/* ---- accounting: the bytes held, for mem_set_limit ----------------------- */

/* Signed: a block malloc()ed elsewhere and freed here (readline's lines)
 * was never counted, and may take it below zero by that much. */
static long in_use;                         /* atomic: render threads allocate too */
static size_t ceiling;                      /* 0: none */
static void (*over_ceiling)(size_t bytes);

void mem_set_limit(size_t bytes, void (*on_limit)(size_t bytes))
{
    ceiling = bytes;
    over_ceiling = on_limit;
}

size_t mem_in_use(void)
{
    long n = __atomic_load_n(&in_use, __ATOMIC_RELAXED);
    return n > 0 ? (size_t)n : 0;
}

/* n more bytes held (fewer when negative), checked against the ceiling */
static void count_bytes(long n)
{
    long now = __atomic_add_fetch(&in_use, n, __ATOMIC_RELAXED);
    if (n > 0 && ceiling && now > (long)ceiling && over_ceiling)
        over_ceiling(ceiling);
}

static void *counted(void *p)
{
    if (p)
        count_bytes((long)malloc_usable_size(p));
    return p;
}

static void uncount(void *p)
{
    if (p)
        count_bytes(-(long)malloc_usable_size(p));
}

/* Writes a byte in each page of [p, p + n) until *stop (NULL: never) is
 * set: the first touch is the fault, which clears the page.  Returns the
 * bytes so touched. */
static size_t touch_pages(volatile char *p, size_t n, const int *stop)
{
    long page = sysconf(_SC_PAGESIZE);
    size_t step = page > 0 ? (size_t)page : 4096, i = 0;
    for (; i < n && !(stop && __atomic_load_n(stop, __ATOMIC_RELAXED)); i += step)
        p[i] = 0;
    return i < n ? i : n;
}

void *mem_alloc(size_t size)
{
    void *p = calloc(1, size ? size : 1);
    if (!p)
        out_of_memory(size);
    return counted(p);
}

void *mem_alloc_lines(size_t size)
{
    size_t bytes = (size + 63) & ~(size_t)63;
    void *p = aligned_alloc(64, bytes ? bytes : 64);
    if (!p)
        out_of_memory(size);
    memset(p, 0, bytes);
    return counted(p);
}

/* mem_alloc_huge's mappings: a few at a time (an image and its AOVs).
 * A mapping of their own, not the heap: 2 MiB-aligned blocks carved
 * from the heap left a gap before each, fresh memory the frame's buffers
 * were then given in preference to the pages faulted in ahead for them
 * (best fit takes the smaller free block; docs/performance.md, "Memory
 * given ahead, threads made ahead"). */
enum { HUGE_PAGE = 2 << 20, HUGE_SLOTS = 16 };
/* Under AddressSanitizer they stay on its heap, where it checks them. */
#if defined(__SANITIZE_ADDRESS__)
#define HUGE_MAPPED 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HUGE_MAPPED 0
#endif
#endif
#ifndef HUGE_MAPPED
#define HUGE_MAPPED 1
#endif
static struct {
    void *p;
    size_t bytes;
} huge_maps[HUGE_SLOTS];
static pthread_mutex_t huge_lock = PTHREAD_MUTEX_INITIALIZER;

static void *huge_map(size_t bytes)
{
    pthread_mutex_lock(&huge_lock);
    int slot = -1;
    for (int k = 0; k < HUGE_SLOTS && slot < 0; k++)
        if (!huge_maps[k].p)
            slot = k;
    void *p = NULL;
    if (slot >= 0) {
        /* HUGE_PAGE more than asked, then the ends cut off at boundaries */
        char *m = mmap(NULL, bytes + HUGE_PAGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                       -1, 0);
        if (m != MAP_FAILED) {
            char *at = (char *)(((uintptr_t)m + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1));
            if (at > m)
                munmap(m, (size_t)(at - m));
            if (at + bytes < m + bytes + HUGE_PAGE)
                munmap(at + bytes, (size_t)(m + bytes + HUGE_PAGE - (at + bytes)));
            huge_maps[slot].p = p = at;
            huge_maps[slot].bytes = bytes;
        }
    }
    pthread_mutex_unlock(&huge_lock);
    return p;
}

void *mem_alloc_huge(size_t size)
{
    if (size < HUGE_PAGE / 2)
        return mem_alloc(size);
    size_t bytes = (size + HUGE_PAGE - 1) & ~(size_t)(HUGE_PAGE - 1);
    char *p = HUGE_MAPPED ? huge_map(bytes) : NULL;
    bool mapped = p != NULL;
    if (!mapped) {                       /* every slot taken, or ASan: from the heap */
        p = aligned_alloc(HUGE_PAGE, bytes);
        if (!p)
            out_of_memory(size);
    }
    (void)madvise(p, bytes, MADV_HUGEPAGE);
    if (!mapped) {
        memset(p, 0, bytes);
        return counted(p);
    }
    touch_pages(p, bytes, NULL);         /* zero already: faulted in now, not by the frame */
    count_bytes((long)bytes);
    return p;
}

void mem_free_huge(void *p)
{
    if (!p)
        return;
    pthread_mutex_lock(&huge_lock);
    size_t bytes = 0;
    for (int k = 0; k < HUGE_SLOTS && !bytes; k++)
        if (huge_maps[k].p == p) {
            bytes = huge_maps[k].bytes;
            huge_maps[k].p = NULL;
        }
    pthread_mutex_unlock(&huge_lock);
    if (!bytes) {
        mem_free(p);                     /* the heap's: small, or no slot was free */
        return;
    }
    munmap(p, bytes);
    count_bytes(-(long)bytes);
}

void *mem_realloc(void *p, size_t size)
{
    uncount(p);
    void *q = realloc(p, size ? size : 1);
    if (!q)
        out_of_memory(size);
    return counted(q);
}

void mem_free(void *p)
{
    uncount(p);
    free(p);
}

/* ---- pages faulted in ahead (mem_warm) ------------------------------------ */

void mem_keep_pages(void)
{
    mallopt(M_ARENA_MAX, 1);
    mallopt(M_MMAP_THRESHOLD, MEM_WARM_MAX);
    mallopt(M_TRIM_THRESHOLD, 8 * MEM_WARM_MAX);
}

/* The block is malloc's, freed at the end for malloc to hand out again
 * (mem_keep_pages keeps it in the heap); the fault is what costs, the
 * kernel clears the page. */
size_t mem_warm(size_t bytes, const int *stop)
{
    bytes = bytes < MEM_WARM_MAX ? bytes : MEM_WARM_MAX - 4096;
    volatile char *p = malloc(bytes);
    if (!p)
        return 0;
    size_t done = touch_pages(p, bytes, stop);
    free((void *)p);
    return done;
}

__attribute__((noinline)) void mem_warm_stack(void)
{
    volatile char below[MEM_STACK_WARM];
    touch_pages(below, sizeof below, NULL);
}

char *mem_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = mem_alloc(n);
    memcpy(d, s, n);
    return d;
}

enum { ARENA_BLOCK = 64 * 1024, ARENA_ALIGN = 16 };
#define ARENA_HUGE ((size_t)2 << 20)              /* a huge page of x86-64 */

typedef struct Block {
    struct Block *next;
    size_t used, size;
    _Alignas(ARENA_ALIGN) unsigned char data[];
} Block;

struct Arena {
    Block *head;
    size_t bytes;
    bool huge;                           /* blocks of ARENA_HUGE, huge pages */
};

Arena *arena_new(void) { return mem_alloc(sizeof(Arena)); }

Arena *arena_new_huge(void)
{
    Arena *a = mem_alloc(sizeof(Arena));
    a->huge = true;
    return a;
}

/* A block of cap bytes of data: for a huge arena a whole number of huge
 * pages, aligned to them, which the kernel is asked to back by huge pages
 * (one fault where 512 would be). */
static Block *block_new(const Arena *a, size_t cap)
{
    if (!a->huge)
        return counted(malloc(sizeof(Block) + cap));
    size_t bytes = (sizeof(Block) + cap + ARENA_HUGE - 1) & ~(size_t)(ARENA_HUGE - 1);
    Block *b = counted(aligned_alloc(ARENA_HUGE, bytes));
    if (b)
        (void)madvise(b, bytes, MADV_HUGEPAGE);
    return b;
}

void arena_free(Arena *a)
{
    if (!a)
        return;
    for (Block *b = a->head, *next; b; b = next) {
        next = b->next;
        mem_free(b);
    }
    mem_free(a);
}

void *arena_alloc(Arena *a, size_t size)
{
    size = (size + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1);
    Block *b = a->head;
    if (!b || b->size - b->used < size) {
        size_t block = a->huge ? ARENA_HUGE - sizeof(Block) : ARENA_BLOCK;
        size_t cap = size > block ? size : block;
        Block *nb = block_new(a, cap);
        if (!nb)
            out_of_memory(cap);
        nb->used = 0;
        nb->size = cap;
        if (b && size > block) {
            /* keep bumping from the current block afterwards */
            nb->next = b->next;
            b->next = nb;
        } else {
            nb->next = b;
            a->head = nb;
        }
        b = nb;
    }
    void *p = b->data + b->used;
    b->used += size;
    a->bytes += size;
    memset(p, 0, size);
    return p;
}

char *arena_strndup(Arena *a, const char *s, size_t n)
{
    char *d = arena_alloc(a, n + 1);
    memcpy(d, s, n);
    d[n] = 0;
    return d;
}

char *arena_strdup(Arena *a, const char *s) { return arena_strndup(a, s, strlen(s)); }

char *arena_printf(Arena *a, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    char *d = arena_alloc(a, (size_t)n + 1);
    va_start(ap, fmt);
    vsnprintf(d, (size_t)n + 1, fmt, ap);
    va_end(ap);
    return d;
}

size_t arena_bytes(const Arena *a) { return a->bytes; }

void *arena_grow(Arena *a, void *items, int n, int *cap, size_t elem)
{
    int ncap = *cap ? *cap * 2 : 8;
    void *d = arena_alloc(a, (size_t)ncap * elem);
    if (n)
        memcpy(d, items, (size_t)n * elem);
    *cap = ncap;
    return d;
}

/* ---- scratch stack ---------------------------------------------------------
 *
 * Chunks of doubling size, each at a fixed offset of one virtual address
 * space (chunk k covers [base_k, base_k + size_k)); the top is an offset in
 * it, so a mark is a number and releasing is an assignment.  An allocation
 * that does not fit in the rest of its chunk starts at the next chunk. */

enum { STACK_CHUNKS = 40, STACK_FIRST = 64 * 1024, STACK_ALIGN = 64 };

struct Stack {
    unsigned char *chunk[STACK_CHUNKS];
    size_t base[STACK_CHUNKS], size[STACK_CHUNKS];
    int nchunks;
    size_t top;
};

Stack *stack_new(void) { return mem_alloc(sizeof(Stack)); }

void stack_free(Stack *s)
{
    if (!s)
        return;
    for (int k = 0; k < s->nchunks; k++)
        mem_free(s->chunk[k]);
    mem_free(s);
}

size_t stack_mark(const Stack *s) { return s->top; }

void stack_release(Stack *s, size_t mark)
{
    if (mark < s->top)
        s->top = mark;
}

void *stack_alloc(Stack *s, size_t size)
{
    size = (size + STACK_ALIGN - 1) & ~(size_t)(STACK_ALIGN - 1);
    if (!size)
        size = STACK_ALIGN;
    for (int k = 0;; k++) {
        if (k == s->nchunks) {
            if (k == STACK_CHUNKS)
                out_of_memory(size);
            size_t last = k ? s->size[k - 1] : STACK_FIRST / 2;
            size_t cap = last * 2 > size ? last * 2 : size;
            /* aligned_alloc wants a multiple of the alignment: cap is one */
            s->chunk[k] = counted(aligned_alloc(STACK_ALIGN, cap));
            if (!s->chunk[k])
                out_of_memory(cap);
            s->base[k] = k ? s->base[k - 1] + s->size[k - 1] : 0;
            s->size[k] = cap;
            s->nchunks++;
        }
        size_t end = s->base[k] + s->size[k];
        if (s->top >= end)
            continue;
        size_t at = s->top > s->base[k] ? s->top : s->base[k];
        if (end - at < size) {
            s->top = end;                    /* the rest of this chunk is lost until release */
            continue;
        }
        s->top = at + size;
        void *p = s->chunk[k] + (at - s->base[k]);
        memset(p, 0, size);
        return p;
    }
}

/* ---- growable strings ------------------------------------------------------ */

void strbuf_puts(StrBuf *b, const char *s)
{
    size_t len = strlen(s);
    if (b->n + len + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap < b->n + len + 1)
            cap *= 2;
        b->s = mem_realloc(b->s, cap);
        b->cap = cap;
    }
    memcpy(b->s + b->n, s, len + 1);
    b->n += len;
}

void strbuf_printf(StrBuf *b, const char *fmt, ...)
{
    char small[512];
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (len < (int)sizeof small) {
        strbuf_puts(b, small);
        return;
    }
    char *big = mem_alloc((size_t)len + 1);
    va_start(ap, fmt);
    vsnprintf(big, (size_t)len + 1, fmt, ap);
    va_end(ap);
    strbuf_puts(b, big);
    mem_free(big);
}

void strbuf_free(StrBuf *b)
{
    mem_free(b->s);
    b->s = NULL;
    b->n = b->cap = 0;
}
