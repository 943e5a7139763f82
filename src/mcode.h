/* mcode.h: a tape compiled in-process to x86-64 AVX-512 or AVX2 machine
 * code.
 *
 * mcode_compile turns output 0 of a Tape into a function with the
 * TapeNativeFn signature (tape.h), written straight into executable memory
 * by this module's own instruction encoder: no C compiler, no files,
 * microseconds per tape.  The function gives, at every point, exactly the
 * bits tape_eval gives (the same operations in the same order as
 * tape_ops.inc, one instruction or a short fixed sequence per op;
 * docs/internals.md, "Machine code", argues each op).  On a CPU with
 * AVX512F and AVX512DQ whose OS saves the zmm and opmask registers, it
 * runs 16 points at a time in zmm registers; else, with AVX2, 8 at a time
 * in ymm registers (also where the environment has SDFC_MCODE_ISA=avx2:
 * for the tests and for measuring).  A last group of fewer points is
 * loaded and stored under a mask, so nothing past n is read or written.
 *
 * It returns NULL, and the caller keeps the interpreter, when the build is
 * not for x86-64, when the CPU has no AVX2, when the tape has no output or
 * uses an op it does not know, or when executable memory cannot be had.
 * sin, cos, atan and atan2 are computed inline in packed double, as
 * src/tape_math.h computes them (a group with a far sin or cos argument,
 * |x| >= 2^20, inf or NaN, through the helper below), in either form.
 * The other ops that call libm (tan, exp,
 * pow, ...) are run by a C helper over 8 lanes (twice per group of 16)
 * with the very float functions the interpreter calls.
 *
 * An Mcode is immutable once made and may be called by many threads at
 * once; it owns its code pages, freed by mcode_free.
 */
#ifndef SDFC_MCODE_H
#define SDFC_MCODE_H

#include "tape.h"

#include <stdbool.h>
#include <stddef.h>

typedef struct Mcode Mcode;

/* Whether this build and this CPU can run machine code at all. */
bool mcode_available(void);
/* The form mcode_compile makes now, "avx512" or "avx2" (for --stats), or
 * NULL when none (see above; SDFC_MCODE_ISA is read at every compile). */
const char *mcode_isa(void);
/* Output 0 of t as machine code, or NULL (see above). */
Mcode *mcode_compile(const Tape *t);
/* Whether the machine code of t is expected to beat the interpreter.
 * Not when t calls a libm helper (tan, asin, acos, exp, log, exp2, log2,
 * pow): the call, and the registers saved around it, come every 8 points,
 * where the interpreter's lane loop runs over 256 in a row
 * (examples/wave.sdf at 400x300, when sin was such a call: 192 ms of
 * render CPU in machine code against 106 interpreted, --stats
 * time.cpu_ms).  sin, cos, atan and atan2 are computed inline.  In the
 * AVX-512 form, 8 doubles an instruction as the interpreter's clone for
 * AVX-512, every such tape pays: at 800x600 on one thread (--stats
 * time.ms, best of 5, interpreted against compiled), examples/sections.sdf
 * (atan2) 524 against 415, repeat.sdf 306 against 253, twist.sdf 267
 * against 201, wave.sdf (lone sins) 324 against 302, user_field.sdf 231
 * against 176 (docs/performance.md, "Machine code").  In the AVX2 form,
 * 4 doubles an instruction, only a sin and a cos of one value, which
 * share their reduction, break even with that clone (twist.sdf 268,
 * user_field.sdf 236); lone sins and atan2 lose (wave.sdf 394,
 * sections.sdf 652, repeat.sdf 331).  So t pays when it calls no libm
 * helper and, in the AVX2 form, each of its sin and cos has its partner
 * and it has no atan or atan2.  The renderer interprets the others
 * (unless the environment has SDFC_MCODE_ALL=1, for the tests). */
bool mcode_pays(const Tape *t);
/* The function: out[i] = output 0 at (x[i], y[i], z[i]), i < n. */
TapeNativeFn mcode_fn(const Mcode *m);
/* Bytes of code and constants (for --stats). */
size_t mcode_size(const Mcode *m);
void mcode_free(Mcode *m);       /* NULL is fine */

/* Executable pages for the code of many tapes, freed all at once: one
 * thread's (a PruneCache's cells), cheaper per tape than an Mcode each
 * (no mapping per tape; the pages a tape's code takes are made writable
 * while it is written, then executable again). */
typedef struct McodeHeap McodeHeap;
McodeHeap *mcode_heap_new(void);
void mcode_heap_free(McodeHeap *h);       /* NULL is fine; the code of every tape goes */
size_t mcode_heap_bytes(const McodeHeap *h);
/* Output 0 of t as machine code in h, or NULL (as mcode_compile). */
TapeNativeFn mcode_compile_into(McodeHeap *h, const Tape *t);

#endif
