/* mem.h: the one family of allocation functions, and the arena.
 *
 * Every heap allocation in sdfc goes through mem_alloc/mem_realloc/mem_free
 * (which abort with a message on exhaustion: sdfc has no useful way to go on
 * without memory) or through an Arena.  An Arena owns everything allocated
 * from it and frees it all at once: the AST, the symbol tables, the resolved
 * scene and its tapes live in one arena per compilation, so an error path
 * only has to free the arena.
 */
#ifndef SDFC_MEM_H
#define SDFC_MEM_H

#include <stddef.h>

void *mem_alloc(size_t size);               /* zeroed */
/* The same, from a 64-byte boundary (a cache line, an AVX-512 vector), for
 * rows that vector loops read and write; freed by mem_free. */
void *mem_alloc_lines(size_t size);
/* The same for a buffer of megabytes written in a hurry (an image): from
 * 1 MiB on, whole huge pages of a mapping of its own, which the kernel is
 * asked to back as such (madvise), one page fault where 512 would be,
 * faulted in before it returns (past 16 at a time, and under
 * AddressSanitizer, which then checks it, from the heap).
 * Freed by mem_free_huge, and only by it. */
void *mem_alloc_huge(size_t size);
void mem_free_huge(void *p);
void *mem_realloc(void *p, size_t size);
void mem_free(void *p);
char *mem_strdup(const char *s);

/* Pages faulted in ahead of the work that needs them.  A page's first
 * touch is a fault that clears it, and on a virtual machine whose host
 * backs guest memory lazily it costs far more: about 8 us a 4 KiB page on
 * the machines this project is measured on, a quarter of a second for
 * 128 MiB (docs/performance.md, "Memory given ahead, threads made
 * ahead").  The renderer's threads fault in their buffers during the
 * frame; mem_warm, called on a thread the scene's load leaves idle
 * (pool_warm, pool.h), faults in up to bytes of heap, one write a page,
 * stopping early once *stop (read atomically) is set, and gives the pages
 * back to malloc, whose next allocations, the render threads' buffers,
 * then take them without a fault.  It returns the bytes it faulted in.
 * mem_keep_pages, called once before any thread starts, makes malloc keep
 * what it is given back: one heap for every thread (so that one thread's
 * pages serve another), blocks below MEM_WARM_MAX from that heap rather
 * than from mmap of their own, and no trimming of its top below eight
 * times that. */
enum { MEM_WARM_MAX = 32 << 20 };
void mem_keep_pages(void);
size_t mem_warm(size_t bytes, const int *stop);
/* The same for the calling thread's stack: faults in the MEM_STACK_WARM
 * bytes below the caller's frame, where a render thread's tiles put their
 * rows (render_tile's alone take 80 KiB; with 64 KiB warmed a worker
 * still faulted on its stack in its first tile, with 96 or 128 it did not:
 * docs/performance.md, "Memory given ahead, threads made ahead"). */
enum { MEM_STACK_WARM = 128 << 10 };
void mem_warm_stack(void);

/* A ceiling on the bytes held through this family and the arenas and
 * stacks below (0: none; --limit-memory, docs/reliability.md).  The
 * allocation that passes it calls on_limit(bytes), which must not return:
 * main prints the limit and exits.  mem_in_use: the bytes held now. */
void mem_set_limit(size_t bytes, void (*on_limit)(size_t bytes));
size_t mem_in_use(void);

typedef struct Arena Arena;

Arena *arena_new(void);
/* An arena of 2 MiB blocks backed by huge pages where the kernel allows
 * (madvise): for arenas that grow to many megabytes in a hurry, such as
 * the renderer's pruned tapes, whose page faults were a fifth of a frame. */
Arena *arena_new_huge(void);
void arena_free(Arena *a);                  /* frees every block; NULL is fine */
void *arena_alloc(Arena *a, size_t size);   /* zeroed, aligned for any type */
char *arena_strdup(Arena *a, const char *s);
char *arena_strndup(Arena *a, const char *s, size_t n);
char *arena_printf(Arena *a, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
size_t arena_bytes(const Arena *a);         /* total bytes handed out */

/* A scratch stack: fast temporary memory for code that allocates and frees
 * in nested order (the renderer's per-packet buffers).  stack_alloc bumps a
 * pointer; stack_release(s, mark) gives back everything allocated since
 * stack_mark(s) returned mark.  The memory stays with the stack for the next
 * allocation until stack_free, so a loop that allocates the same sizes again
 * and again touches the allocator (and fresh pages) only the first time.
 * Not thread-safe: one stack per thread. */
typedef struct Stack Stack;
Stack *stack_new(void);
void stack_free(Stack *s);                  /* NULL is fine */
void *stack_alloc(Stack *s, size_t size);   /* zeroed, 64-byte aligned */
size_t stack_mark(const Stack *s);
void stack_release(Stack *s, size_t mark);

/* A growable array in an arena: ARRAY_PUSH(arena, items, n, cap, value). */
void *arena_grow(Arena *a, void *items, int n, int *cap, size_t elem);
#define ARRAY_PUSH(arena, items, n, cap, value)                               \
    do {                                                                      \
        if ((n) == (cap))                                                     \
            (items) = arena_grow((arena), (items), (n), &(cap),              \
                                 sizeof(*(items)));                           \
        (items)[(n)++] = (value);                                             \
    } while (0)

/* A growable NUL-terminated string on the heap (the GLSL writer's text):
 * start from {0}; s is NULL until something is appended. */
typedef struct StrBuf {
    char *s;
    size_t n, cap;
} StrBuf;

void strbuf_puts(StrBuf *b, const char *s);
void strbuf_printf(StrBuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void strbuf_free(StrBuf *b);

#endif
