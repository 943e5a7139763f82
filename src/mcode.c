/* mcode.c: tapes compiled to x86-64 machine code, AVX-512 or AVX2 (see
 * mcode.h).
 *
 * One pass over the tape, in one of two forms chosen when it is compiled
 * (isa_chosen): AVX-512, 16 points at a time in zmm registers, where the
 * CPU and OS have it; else AVX2, 8 at a time in ymm.  The pass is the same
 * for both; the encoder writes each vector instruction in the form's
 * encoding, and only the ops that compare (their results in opmask
 * registers under AVX-512, in vector masks under AVX2) and the loop's
 * masked first and last steps have code of each form's own.
 *
 * A tape register is reused once its value is dead, so the pass follows
 * values (value k is what instruction k computes), not registers: each
 * value has the instruction of its next use (a backward scan first).  A
 * value may be in one of the registers that hold values (14 ymm, or 30
 * zmm) and may have a home in memory: a spill slot of the stack frame,
 * for constants the pool placed after the code (read RIP-relative: 8
 * copies of each under AVX2, one float broadcast under AVX-512), for x, y
 * and z the frame's input rows.  A value needing a register when none is
 * free evicts the one used furthest ahead (Belady); a result leaving its
 * register is stored once to a slot, a value with a home just leaves.  An
 * operand in memory is the instruction's memory operand where the
 * encoding takes one (the second source), else it is loaded into a free
 * register, where it stays, or into one of the two scratch registers S0
 * and S1, which also hold the steps of the ops that take several.  A
 * result never shares a register with an operand, so a sequence may
 * write its result register before it reads its last operand.
 *
 * The function's loop: per group of points (fewer at the end, under a
 * mask: from the pool under AVX2, an opmask register under AVX-512), x, y,
 * z are loaded masked into the input rows, the body runs once, and output
 * 0 is stored under the mask.  Nothing lives in a register from one group
 * to the next.  sin, cos, atan and atan2 are computed inline, in packed
 * double: tape_math.h's operations in its order, the group in two halves
 * (4 lanes of doubles each in ymm, 8 in zmm; registers taken for the
 * sequence by reg_temp), a sin and a cos of one value sharing the
 * reduction; a group with a far sin or cos lane (|x| >= 2^20, inf, NaN)
 * goes again through the C helper, which gives libm's value there.  The
 * sequences are the same in both forms but for their masks: a vector's
 * sign bits and vblendvpd under AVX2, opmask registers and vblendmpd
 * under AVX-512.  An op calling libm (tan, exp, pow, ...) saves the
 * registers it must (the SysV ABI saves no vector or opmask register),
 * calls a C helper over 8 lanes (the same float function tape_ops.inc
 * calls; twice under AVX-512, once per half), and loads them back; the
 * loop's state is in callee-saved rbx, r12-r15.
 *
 * The encoder writes VEX and EVEX instructions from the Intel manual's
 * tables: prefix (VEX in 2 bytes when it can, else 3; EVEX in 4), opcode,
 * ModRM, SIB for rsp- and r12-based operands, disp32, then an immediate.
 * Code is written to a growable buffer, copied into mmap'd pages and made
 * executable (read + execute, never write + execute) before it is
 * returned; an McodeHeap places many tapes' code in shared chunks instead.
 */
#include "mcode.h"

#include "mem.h"
#include "tape_math.h"

#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#if defined(__x86_64__) && defined(__GNUC__)
#define MCODE_X86 1
#include <cpuid.h>
#include <immintrin.h>
#include <sys/mman.h>
#endif

struct Mcode {
    void *mem;                           /* the mapping: code, then the pool */
    size_t size;
    TapeNativeFn fn;
};

TapeNativeFn mcode_fn(const Mcode *m) { return m ? m->fn : NULL; }
size_t mcode_size(const Mcode *m) { return m ? m->size : 0; }

#ifndef MCODE_X86

bool mcode_available(void) { return false; }
const char *mcode_isa(void) { return NULL; }
bool mcode_pays(const Tape *t) { (void)t; return false; }
Mcode *mcode_compile(const Tape *t) { (void)t; return NULL; }
void mcode_free(Mcode *m) { (void)m; }
McodeHeap *mcode_heap_new(void) { return mem_alloc(1); }
void mcode_heap_free(McodeHeap *h) { mem_free(h); }
size_t mcode_heap_bytes(const McodeHeap *h) { (void)h; return 0; }
TapeNativeFn mcode_compile_into(McodeHeap *h, const Tape *t) { (void)h; (void)t; return NULL; }

#else

/* The CPU's best form: AVX-512 when it has AVX2, AVX512F and AVX512DQ
 * (vandps, vorps, vxorps on zmm) and the OS saves the ymm, opmask and zmm
 * state (XCR0 bits 1, 2, 5, 6, 7, read by xgetbv once CPUID says OSXSAVE);
 * else AVX2 when it has that (__builtin_cpu_supports checks the ymm
 * state); else none.  Found once (a relaxed atomic: every thread finds
 * the same). */
typedef enum { ISA_UNKNOWN, ISA_NONE, ISA_AVX2, ISA_AVX512 } Isa;

static Isa cpu_isa_find(void)
{
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx2"))
        return ISA_NONE;
    unsigned a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE))
        return ISA_AVX2;
    unsigned lo, hi;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    if ((lo & 0xE6) != 0xE6)
        return ISA_AVX2;
    if (!__get_cpuid_count(7, 0, &a, &b, &c, &d) || !(b & bit_AVX512F) || !(b & bit_AVX512DQ))
        return ISA_AVX2;
    return ISA_AVX512;
}

static Isa cpu_isa(void)
{
    static int found = ISA_UNKNOWN;
    int isa = __atomic_load_n(&found, __ATOMIC_RELAXED);
    if (isa == ISA_UNKNOWN) {
        isa = (int)cpu_isa_find();
        __atomic_store_n(&found, isa, __ATOMIC_RELAXED);
    }
    return (Isa)isa;
}

/* The form mcode_compile makes now: the CPU's, or AVX2 where the CPU has
 * AVX-512 and the environment has SDFC_MCODE_ISA=avx2 (mcode.h). */
static Isa isa_chosen(void)
{
    Isa isa = cpu_isa();
    const char *env = getenv("SDFC_MCODE_ISA");
    if (isa == ISA_AVX512 && env && strcmp(env, "avx2") == 0)
        return ISA_AVX2;
    return isa;
}

bool mcode_available(void) { return cpu_isa() != ISA_NONE; }

const char *mcode_isa(void)
{
    switch (isa_chosen()) {
    case ISA_AVX512: return "avx512";
    case ISA_AVX2: return "avx2";
    default: return NULL;
    }
}

void mcode_free(Mcode *m)
{
    if (!m)
        return;
    munmap(m->mem, m->size);
    mem_free(m);
}

/* ---- the libm ops' helpers: 8 lanes, in place in a ------------------------------ */

/* a[i] = f(a[i]) or f(a[i], b[i]) over 8 lanes.  Pointers, not __m256
 * arguments: compilers disagree on how those are passed to a function of
 * a file built without -mavx (clang: on the stack).  The results are
 * gathered from scalars (_mm256_setr_ps) into one 32-byte store, which the
 * machine code's 32-byte load of them can take from the store buffer (no
 * CPU forwards one load from eight 4-byte stores). */
typedef void (*LaneHelper)(float *a, const float *b);
#define HELPER1(name, f)                                                     \
    __attribute__((target("avx2"))) static void name(float *a, const float *b) \
    {                                                                        \
        (void)b;                                                             \
        _mm256_storeu_ps(a, _mm256_setr_ps(f(a[0]), f(a[1]), f(a[2]), f(a[3]), \
                                           f(a[4]), f(a[5]), f(a[6]), f(a[7]))); \
    }
#define HELPER2(name, f)                                                     \
    __attribute__((target("avx2"))) static void name(float *a, const float *b) \
    {                                                                        \
        _mm256_storeu_ps(a, _mm256_setr_ps(f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), \
                                           f(a[3], b[3]), f(a[4], b[4]), f(a[5], b[5]), \
                                           f(a[6], b[6]), f(a[7], b[7])));  \
    }
/* sin, cos, atan and atan2 are sdfc's own (src/tape_math.h), as the
 * interpreter's (src/tape_ops.inc), in loops over the 8 lanes that the
 * compiler vectorises: sin and cos by their fast form, the lanes it does
 * not cover (far, inf, NaN: sdfc_trig_far) then patched by libm, which
 * is sdfc_sinf lane by lane; the others are libm's.  The machine code
 * computes the four itself (emit_sinus, emit_angle) and calls lanes_sin
 * and lanes_cos only for a group with a far lane; atan and atan2 have no
 * far lanes and no helper. */
#define HELPER_TRIG(name, f)                                                 \
    __attribute__((target("avx2"))) static void lanes_##name(float *a, const float *b) \
    {                                                                        \
        (void)b;                                                             \
        float r[8];                                                          \
        int far = 0;                                                         \
        for (int i = 0; i < 8; i++) {                                        \
            r[i] = sdfc_##name##_fast(a[i]);                                 \
            far |= sdfc_trig_far(a[i]);                                      \
        }                                                                    \
        if (far)                                                             \
            for (int i = 0; i < 8; i++)                                      \
                if (sdfc_trig_far(a[i]))                                     \
                    r[i] = f(a[i]);                                          \
        _mm256_storeu_ps(a, _mm256_loadu_ps(r));                             \
    }
HELPER_TRIG(sin, sinf) HELPER_TRIG(cos, cosf)
#undef HELPER_TRIG
HELPER1(lanes_tan, tanf)
HELPER1(lanes_asin, asinf) HELPER1(lanes_acos, acosf)
HELPER1(lanes_exp, expf) HELPER1(lanes_log, logf) HELPER1(lanes_exp2, exp2f)
HELPER1(lanes_log2, log2f)
HELPER2(lanes_pow, powf)
#undef HELPER1
#undef HELPER2

static LaneHelper helper_of(TapeOp op)
{
    switch (op) {
    case TOP_SIN: return lanes_sin;
    case TOP_COS: return lanes_cos;
    case TOP_TAN: return lanes_tan;
    case TOP_ASIN: return lanes_asin;
    case TOP_ACOS: return lanes_acos;
    case TOP_EXP: return lanes_exp;
    case TOP_LOG: return lanes_log;
    case TOP_EXP2: return lanes_exp2;
    case TOP_LOG2: return lanes_log2;
    case TOP_POW: return lanes_pow;
    default: return NULL;
    }
}

/* ---- the encoder ------------------------------------------------------------------ */

enum { RAX = 0, RCX = 1, RDX = 2, RBX = 3, RSP = 4, RBP = 5, RSI = 6, RDI = 7,
       R8 = 8, R12 = 12, R13 = 13, R14 = 14, R15 = 15 };
/* The two forms.  AVX2: ymm0..13 hold values, ymm14 and ymm15 are
 * scratch, 8 lanes.  AVX-512: zmm0..29 hold values, zmm30 and zmm31 are
 * scratch, 16 lanes; k1 holds the last group's mask, k2 and k3 compares'
 * results. */
enum { ALLOC_AVX2 = 14, ALLOC_AVX512 = 30, ALLOC_MAX = 30, K_TAIL = 1, K_A = 2, K_B = 3 };
/* The inline math's masks in the AVX-512 form, a pair of opmask
 * registers each (half 0's, then half 1's; K_TAIL is in the frame too
 * and loaded again for the store): sin and cos's odd quadrant; atan's
 * swap, same then red, num != 0 then x's sign. */
enum { K_ODD = 2, K_SWAP = 2, K_SAME = 4, K_RED = 4, K_NZ = 6, K_NEG = 6 };

/* The pool, in entries: fixed constants, then (AVX2) the mask table, then
 * the tape's.  An entry is a vector of copies of one float in the AVX2
 * form (32 bytes; the mask table's 8 lanes of -1 then 8 of 0 take two),
 * the one float in the AVX-512 form, which reads it broadcast (4 bytes). */
enum { P_SIGN, P_ABS, P_ONE, P_MONE, P_ZERO, P_HALF, P_MASK, P_CONSTS = P_MASK + 2 };
/* An entry from P_DOUBLES on is into the doubles the inline math ops use
 * (4 copies of the double in the AVX2 form, 32 bytes like a float entry;
 * the one double in the AVX-512 form, which reads it broadcast: 8
 * bytes), placed after the tape's constants on the next 8-byte boundary
 * (generate's fixups move them). */
enum { P_DOUBLES = 1 << 24 };

/* The frame, in vector rows (32 or 64 bytes) from the aligned rsp: the
 * last group's mask, x, y, z, two argument rows of a helper call, the save
 * area of the registers that hold values, then the spill slots. */
enum { F_MASK = 0, F_IN = 1, F_ARG0 = 4, F_ARG1 = 5, F_SAVE = 6 };

/* An operand: a register, [base + disp], or [rip + the pool's byte disp]. */
typedef enum { K_REG, K_BASE, K_POOL } OpndKind;
typedef struct Opnd { OpndKind kind; int reg; int32_t disp; } Opnd;

typedef struct Fixup { size_t at, end; int32_t pool; } Fixup;

typedef struct Asm {
    uint8_t *p;
    size_t n, cap;
    Fixup *fix;
    int nfix, capfix;
    bool evex;                           /* the form: AVX-512 (EVEX), else AVX2 (VEX) */
    int vb;                              /* bytes of a vector: 32, 64 */
    int nalloc;                          /* registers that hold values; scratch are the next two */
} Asm;

static void put(Asm *as, int byte)
{
    if (as->n == as->cap) {
        as->cap = as->cap ? 2 * as->cap : 4096;
        as->p = mem_realloc(as->p, as->cap);
    }
    as->p[as->n++] = (uint8_t)byte;
}

static void put32(Asm *as, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        put(as, (int)(v >> 8 * i & 0xff));
}

static void patch32(Asm *as, size_t at, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        as->p[at + (size_t)i] = (uint8_t)(v >> 8 * i);
}

static Opnd reg_op(int r) { return (Opnd){ K_REG, r, 0 }; }
static Opnd rsp_op(int32_t disp) { return (Opnd){ K_BASE, RSP, disp }; }
/* pool entry e; its byte offset */
static int32_t pool_bytes(const Asm *as, int e)
{
    int floats = as->evex ? 4 : as->vb;
    if (e < P_DOUBLES)
        return e * floats;
    return P_DOUBLES * floats + (e - P_DOUBLES) * (as->evex ? 8 : 32);
}
static Opnd pool_op(const Asm *as, int e) { return (Opnd){ K_POOL, 0, pool_bytes(as, e) }; }
/* frame row r */
static Opnd row_op(const Asm *as, int r) { return rsp_op(r * as->vb); }
static int f_spill(const Asm *as) { return F_SAVE + as->nalloc; }

/* ModRM (+ SIB, disp32) for reg field `reg` and operand rm; nimm: bytes
 * of immediate that follow (a RIP-relative disp counts from their end). */
static void modrm(Asm *as, int reg, Opnd rm, int nimm)
{
    reg &= 7;
    switch (rm.kind) {
    case K_REG:
        put(as, 0xC0 | reg << 3 | (rm.reg & 7));
        break;
    case K_BASE:
        put(as, 0x80 | reg << 3 | (rm.reg & 7));
        if ((rm.reg & 7) == RSP)
            put(as, 0x24);               /* SIB: no index, base rsp / r12 */
        put32(as, (uint32_t)rm.disp);
        break;
    case K_POOL:
        put(as, reg << 3 | 5);
        if (as->nfix == as->capfix) {
            as->capfix = as->capfix ? 2 * as->capfix : 256;
            as->fix = mem_realloc(as->fix, (size_t)as->capfix * sizeof *as->fix);
        }
        as->fix[as->nfix++] = (Fixup){ as->n, as->n + 4 + (size_t)nimm, rm.disp };
        put32(as, 0);
        break;
    }
}

/* A VEX instruction: map 1 0F, 2 0F38, 3 0F3A; pp 0 none, 1 66; L 1 (256
 * bits; the opmask instructions' L1) or 0 (kmovw).  vvvv 0 when unused
 * (encoded 1111). */
static void vex_l(Asm *as, int map, int pp, int w, int l, int opc, int reg, int vvvv, Opnd rm,
                  int nimm)
{
    int r = reg >> 3 & 1, b = rm.kind != K_POOL ? rm.reg >> 3 & 1 : 0;
    int tail = w << 7 | (~vvvv & 15) << 3 | l << 2 | pp;
    if (map == 1 && !w && !b) {
        put(as, 0xC5);
        put(as, (!r) << 7 | (tail & 0x7f));
    } else {
        put(as, 0xC4);
        put(as, (!r) << 7 | 1 << 6 /* no index */ | (!b) << 5 | map);
        put(as, tail);
    }
    put(as, opc);
    modrm(as, reg, rm, nimm);
}

static void vex(Asm *as, int map, int pp, int w, int opc, int reg, int vvvv, Opnd rm, int nimm)
{
    vex_l(as, map, pp, w, 1, opc, reg, vvvv, rm, nimm);
}

/* An EVEX instruction (Intel SDM vol. 2, 2.7): 62, then P0 = R X B R' 0 0
 * m m (R, X, B, R' inverted), P1 = W vvvv(inverted) 1 p p, P2 = z L'L b
 * V'(inverted) aaa; W0 (32-bit elements), L'L = 10 (512 bits).  reg and
 * vvvv may be 0..31 (bit 3 in R / vvvv, bit 4 in R' / V'); a register rm
 * has bit 3 in B and bit 4 in X (no index register: X is 1 for memory).
 * aaa: the opmask (0 none); z: zero the lanes it leaves out (else they
 * keep the destination's).  A pool operand is read as its one element
 * broadcast to every lane (b) when bcast; the displacement is always
 * disp32 (never scaled: the compressed disp8*N is only for disp8).
 * evex_w sets W: W1 for 64-bit elements (packed double, quadwords; a
 * broadcast then reads one double). */
static void evex_w(Asm *as, int map, int pp, int w, int opc, int reg, int vvvv, Opnd rm,
                   int nimm, int aaa, bool z, bool bcast)
{
    int x = rm.kind == K_REG ? rm.reg >> 4 & 1 : 0;
    int b = rm.kind != K_POOL ? rm.reg >> 3 & 1 : 0;
    put(as, 0x62);
    put(as, (!(reg >> 3 & 1)) << 7 | (!x) << 6 | (!b) << 5 | (!(reg >> 4 & 1)) << 4 | map);
    put(as, w << 7 | (~vvvv & 15) << 3 | 1 << 2 | pp);
    put(as, z << 7 | 2 << 5 | (bcast && rm.kind == K_POOL) << 4 | (!(vvvv >> 4 & 1)) << 3 | aaa);
    put(as, opc);
    modrm(as, reg, rm, nimm);
}

static void evex(Asm *as, int map, int pp, int opc, int reg, int vvvv, Opnd rm, int nimm,
                 int aaa, bool z, bool bcast)
{
    evex_w(as, map, pp, 0, opc, reg, vvvv, rm, nimm, aaa, z, bcast);
}

/* A vector instruction of the form being made: VEX (256 bits) or EVEX (512
 * bits, a pool operand broadcast). */
static void vec(Asm *as, int map, int pp, int opc, int reg, int vvvv, Opnd rm, int nimm)
{
    if (as->evex)
        evex(as, map, pp, opc, reg, vvvv, rm, nimm, 0, false, true);
    else
        vex(as, map, pp, 0, opc, reg, vvvv, rm, nimm);
}

/* packed single, map 0F, no prefix: dst = src1 OP src2 */
enum { V_SQRT = 0x51, V_AND = 0x54, V_ANDN = 0x55, V_OR = 0x56, V_XOR = 0x57, V_ADD = 0x58,
       V_MUL = 0x59, V_SUB = 0x5C, V_MIN = 0x5D, V_DIV = 0x5E, V_MAX = 0x5F };
/* vcmpps predicates (quiet) */
enum { C_EQ_OQ = 0x00, C_NEQ_UQ = 0x04, C_LT_OQ = 0x11, C_LE_OQ = 0x12, C_NLT_UQ = 0x15,
       C_GE_OQ = 0x1D, C_GT_OQ = 0x1E };
enum { R_FLOOR = 0x09, R_CEIL = 0x0A };  /* vroundps: mode, precision exception suppressed */

static void v_op(Asm *as, int opc, int dst, int src1, Opnd src2) { vec(as, 1, 0, opc, dst, src1, src2, 0); }
/* vmovups; from the pool in the AVX-512 form vbroadcastss (EVEX 66 0F38 18) */
static void v_load(Asm *as, int dst, Opnd src)
{
    if (as->evex && src.kind == K_POOL)
        evex(as, 2, 1, 0x18, dst, 0, src, 0, 0, false, false);
    else
        vec(as, 1, 0, 0x10, dst, 0, src, 0);
}
static void v_store(Asm *as, Opnd dst, int src) { vec(as, 1, 0, 0x11, src, 0, dst, 0); }
static void v_sqrt(Asm *as, int dst, Opnd src) { vec(as, 1, 0, V_SQRT, dst, 0, src, 0); }
/* vcmpps: a mask register in the AVX2 form, opmask register dst in the
 * AVX-512 one */
static void v_cmp(Asm *as, int dst, int src1, Opnd src2, int pred)
{
    vec(as, 1, 0, 0xC2, dst, src1, src2, 1);
    put(as, pred);
}
/* vroundps (AVX2), vrndscaleps with 0 fraction bits (AVX-512): the same
 * opcode and immediate */
static void v_round(Asm *as, int dst, Opnd src, int mode)
{
    vec(as, 3, 1, 0x08, dst, 0, src, 1);
    put(as, mode);
}
/* dst = mask's sign bit ? src2 : src1 */
static void v_blendv(Asm *as, int dst, int src1, Opnd src2, int mask)
{
    vex(as, 3, 1, 0, 0x4A, dst, src1, src2, 1);
    put(as, mask << 4);
}
static void v_maskload(Asm *as, int dst, int mask, Opnd src) { vex(as, 2, 1, 0, 0x2C, dst, mask, src, 0); }
static void v_maskstore(Asm *as, Opnd dst, int mask, int src) { vex(as, 2, 1, 0, 0x2E, src, mask, dst, 0); }
/* AVX-512: vmovups dst{k}{z}, [m]; vmovups [m]{k}, src */
static void z_maskload(Asm *as, int dst, int k, Opnd src) { evex(as, 1, 0, 0x10, dst, 0, src, 0, k, true, false); }
static void z_maskstore(Asm *as, Opnd dst, int k, int src) { evex(as, 1, 0, 0x11, src, 0, dst, 0, k, false, false); }
/* vbroadcastss dst{k}, [pool e], zeroing the other lanes or keeping them */
static void z_fill(Asm *as, int dst, int k, bool zero, int e)
{
    evex(as, 2, 1, 0x18, dst, 0, pool_op(as, e), 0, k, zero, false);
}
/* vblendmps dst{k}, src1, src2: src2 in the lanes of k, src1 elsewhere */
static void z_blend(Asm *as, int dst, int k, int src1, Opnd src2)
{
    evex(as, 2, 1, 0x65, dst, src1, src2, 0, k, false, true);
}
/* kandw, korw (VEX.L1 0F 41, 45); kmovw k, r32 (VEX.L0 0F 92), k, m16 (90) */
static void k_op(Asm *as, int opc, int dst, int a, int b) { vex(as, 1, 0, 0, opc, dst, a, reg_op(b), 0); }
static void k_load(Asm *as, int k, Opnd src) { vex_l(as, 1, 0, 0, 0, src.kind == K_REG ? 0x92 : 0x90, k, 0, src, 0); }
static void vzeroupper(Asm *as) { put(as, 0xC5); put(as, 0xF8); put(as, 0x77); }

/* Packed double (4 lanes of 64 bits; 8 in the AVX-512 form, W1, a pool
 * operand one double broadcast), for the math ops computed inline: the
 * same opcodes as packed single (V_ADD ... V_XOR, vcmp's C_ predicates)
 * with the 66 prefix. */
static void v_opd(Asm *as, int opc, int dst, int src1, Opnd src2)
{
    if (as->evex)
        evex_w(as, 1, 1, 1, opc, dst, src1, src2, 0, 0, false, true);
    else
        vex(as, 1, 1, 0, opc, dst, src1, src2, 0);
}
static void v_cmpd(Asm *as, int dst, int src1, Opnd src2, int pred)
{
    vex(as, 1, 1, 0, 0xC2, dst, src1, src2, 1);
    put(as, pred);
}
/* dst = bit 63 of mask's lane ? src2 : src1 (vblendvpd) */
static void v_blendvd(Asm *as, int dst, int src1, Opnd src2, int mask)
{
    vex(as, 3, 1, 0, 0x4B, dst, src1, src2, 1);
    put(as, mask << 4);
}
/* vcvtps2pd ymm, xmm/m128: 4 floats to 4 doubles, exact */
static void v_cvtps2pd(Asm *as, int dst, Opnd src) { vex(as, 1, 0, 0, 0x5A, dst, 0, src, 0); }
/* vcvtpd2ps xmm, ymm: 4 doubles rounded to floats (MXCSR: to nearest),
 * the upper half of dst zeroed */
static void v_cvtpd2ps(Asm *as, int dst, int src) { vex(as, 1, 1, 0, 0x5A, dst, 0, reg_op(src), 0); }
/* xmm dst = the upper 128 bits of ymm src (vextractf128, imm 1) */
static void v_extract_hi(Asm *as, int dst, int src)
{
    vex(as, 3, 1, 0, 0x19, src, 0, reg_op(dst), 1);
    put(as, 1);
}
/* dst = src1 with its upper 128 bits from src2 (vinsertf128, imm 1) */
static void v_insert_hi(Asm *as, int dst, int src1, Opnd src2)
{
    vex(as, 3, 1, 0, 0x18, dst, src1, src2, 1);
    put(as, 1);
}
/* gpr dst = the 8 sign bits of ymm src (vmovmskps) */
static void v_movmsk(Asm *as, int dst, int src) { vex(as, 1, 0, 0, 0x50, dst, 0, reg_op(src), 0); }
/* 4 (8) lanes of 64-bit integers: dst = src1 + src2 (vpaddq), dst = src
 * << imm (vpsllq) */
static void v_paddq(Asm *as, int dst, int src1, Opnd src2)
{
    if (as->evex)
        evex_w(as, 1, 1, 1, 0xD4, dst, src1, src2, 0, 0, false, true);
    else
        vex(as, 1, 1, 0, 0xD4, dst, src1, src2, 0);
}
static void v_psllq(Asm *as, int dst, int src, int imm)
{
    if (as->evex)
        evex_w(as, 1, 1, 1, 0x73, 6, dst, reg_op(src), 1, 0, false, false);
    else
        vex(as, 1, 1, 0, 0x73, 6, dst, reg_op(src), 1);
    put(as, imm);
}

/* The AVX-512 form's packed double (8 lanes, EVEX.512.W1; a pool operand
 * is one double broadcast) where it differs from the AVX2 form's:
 * vcmppd into opmask k; vblendmpd dst{k}, src1, src2 (src2 in the lanes
 * of k, src1 elsewhere); vbroadcastsd dst{k}, [pool] (the other lanes
 * zeroed or kept); vptestmq k = (src1 & src2) != 0 per lane. */
static void z_cmpd(Asm *as, int k, int src1, Opnd src2, int pred)
{
    evex_w(as, 1, 1, 1, 0xC2, k, src1, src2, 1, 0, false, true);
    put(as, pred);
}
static void z_blendd(Asm *as, int dst, int k, int src1, Opnd src2)
{
    evex_w(as, 2, 1, 1, 0x65, dst, src1, src2, 0, k, false, true);
}
static void z_filld(Asm *as, int dst, int k, bool zero, Opnd src)
{
    evex_w(as, 2, 1, 1, 0x19, dst, 0, src, 0, k, zero, false);
}
static void z_testq(Asm *as, int k, int src1, Opnd src2)
{
    evex_w(as, 2, 1, 1, 0x27, k, src1, src2, 0, 0, false, true);
}
/* vcvtps2pd zmm, ymm/m256/m32bcst: 8 floats to 8 doubles, exact */
static void z_cvtps2pd(Asm *as, int dst, Opnd src) { evex_w(as, 1, 0, 0, 0x5A, dst, 0, src, 0, 0, false, true); }
/* vcvtpd2ps ymm, zmm: 8 doubles rounded to floats (MXCSR: to nearest; no
 * embedded rounding, b is 0), the upper half of dst zeroed */
static void z_cvtpd2ps(Asm *as, int dst, int src) { evex_w(as, 1, 1, 1, 0x5A, dst, 0, reg_op(src), 0, 0, false, false); }
/* ymm dst = the upper 256 bits of zmm src (vextractf64x4, imm 1) */
static void z_extract_hi(Asm *as, int dst, int src)
{
    evex_w(as, 3, 1, 1, 0x1B, src, 0, reg_op(dst), 1, 0, false, false);
    put(as, 1);
}
/* dst = src1 with its upper 256 bits from ymm src2 (vinsertf64x4, imm 1) */
static void z_insert_hi(Asm *as, int dst, int src1, int src2)
{
    evex_w(as, 3, 1, 1, 0x1A, dst, src1, reg_op(src2), 1, 0, false, false);
    put(as, 1);
}
/* kortestw a, b: ZF when a | b is 0 (VEX.L0 0F 98) */
static void k_test(Asm *as, int a, int b) { vex_l(as, 1, 0, 0, 0, 0x98, a, 0, reg_op(b), 0); }
/* jz rel32 forward: returns where the rel32 is, for jump_here */
enum { J_Z = 0x84 };
static size_t jump_fwd(Asm *as, int cc)
{
    put(as, 0x0F);
    put(as, cc);
    size_t at = as->n;
    put32(as, 0);
    return at;
}
static void jump_here(Asm *as, size_t at) { patch32(as, at, (uint32_t)(as->n - (at + 4))); }

/* 64-bit general-purpose instructions: REX.W, opcode, ModRM reg, rm */
static void rex_op(Asm *as, int opc, int reg, Opnd rm)
{
    put(as, 0x48 | (reg >> 3 & 1) << 2 | (rm.kind == K_POOL ? 0 : rm.reg >> 3 & 1));
    if (opc > 0xff)
        put(as, opc >> 8);
    put(as, opc & 0xff);
    modrm(as, reg, rm, 0);
}
static void mov_rr(Asm *as, int dst, int src) { rex_op(as, 0x89, src, reg_op(dst)); }
static void add_rr(Asm *as, int dst, int src) { rex_op(as, 0x01, src, reg_op(dst)); }
static void sub_rr(Asm *as, int dst, int src) { rex_op(as, 0x29, src, reg_op(dst)); }
static void cmp_rr(Asm *as, int a, int b) { rex_op(as, 0x39, b, reg_op(a)); }    /* a - b */
static void test_rr(Asm *as, int a, int b) { rex_op(as, 0x85, b, reg_op(a)); }
static void cmovl_rr(Asm *as, int dst, int src) { rex_op(as, 0x0F4C, dst, reg_op(src)); }
static void movsxd_rr(Asm *as, int dst, int src) { rex_op(as, 0x63, dst, reg_op(src)); }
static void lea(Asm *as, int dst, Opnd m) { rex_op(as, 0x8D, dst, m); }
/* add (digit 0), and (4), sub (5) with a sign-extended byte */
static void alu_ri8(Asm *as, int digit, int r, int imm)
{
    rex_op(as, 0x83, digit, reg_op(r));
    put(as, imm & 0xff);
}
static void shl_ri(Asm *as, int r, int imm)
{
    rex_op(as, 0xC1, 4, reg_op(r));
    put(as, imm);
}
static void mov_ri32(Asm *as, int r, uint32_t imm)
{
    if (r >= 8)
        put(as, 0x41);
    put(as, 0xB8 + (r & 7));
    put32(as, imm);
}
static void mov_ri64(Asm *as, int r, uint64_t imm)
{
    put(as, 0x48 | (r >> 3 & 1));
    put(as, 0xB8 + (r & 7));
    put32(as, (uint32_t)imm);
    put32(as, (uint32_t)(imm >> 32));
}
static void push_r(Asm *as, int r)
{
    if (r >= 8)
        put(as, 0x41);
    put(as, 0x50 + (r & 7));
}
static void pop_r(Asm *as, int r)
{
    if (r >= 8)
        put(as, 0x41);
    put(as, 0x58 + (r & 7));
}

/* ---- values and their places ------------------------------------------------------ */

enum { NEVER = 0x7fffffff };

/* A value's home in memory, besides the register it may be in: none (a
 * result not spilled yet), its spill slot, its constant in the pool, or
 * its input row.  A value with a home leaves its register without a
 * store. */
typedef enum { M_NONE, M_SPILL, M_POOL, M_INPUT } MemKind;
typedef struct Val {
    int reg;                             /* its register, -1 none */
    MemKind mem;
    int where;                           /* slot, pool entry or axis */
    int next;                            /* the instruction of its next use; NEVER */
    bool live;                           /* computed and not yet dead */
    bool early;                          /* computed with an earlier instruction (a cos with its sin) */
} Val;
typedef struct Gen {
    Asm as;
    const Tape *t;
    Val *v;
    int holder[ALLOC_MAX];               /* the value in each register, -1 none */
    int *free_slots, nfree, nslots;
    uint32_t *pool;                      /* the tape's constants' bits */
    int npool, cappool;
    const int *ops, *nextuse;            /* per instruction: operand values, their next uses */
    int32_t *hash;                       /* constant bits -> pool index + 1 */
    uint32_t hmask;
    uint64_t *dpool;                     /* the inline math's double constants' bits */
    int ndpool, capdpool;
    int *partner;                        /* per instruction: sinus_partner's, or NULL */
    bool failed;
} Gen;

static int32_t pool_const(Gen *g, float f)
{
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    uint32_t h = (bits * 2654435761u) & g->hmask;
    while (g->hash[h]) {
        if (g->pool[g->hash[h] - 1] == bits)
            return P_CONSTS + g->hash[h] - 1;
        h = (h + 1) & g->hmask;
    }
    if (g->npool == g->cappool) {
        g->cappool = g->cappool ? 2 * g->cappool : 64;
        g->pool = mem_realloc(g->pool, (size_t)g->cappool * sizeof *g->pool);
    }
    g->pool[g->npool++] = bits;
    g->hash[h] = g->npool;
    return P_CONSTS + g->npool - 1;
}

/* The pool entry of the double with these bits (a few dozen at most: a
 * linear search). */
static int32_t pool_bits64(Gen *g, uint64_t bits)
{
    for (int e = 0; e < g->ndpool; e++)
        if (g->dpool[e] == bits)
            return P_DOUBLES + e;
    if (g->ndpool == g->capdpool) {
        g->capdpool = g->capdpool ? 2 * g->capdpool : 64;
        g->dpool = mem_realloc(g->dpool, (size_t)g->capdpool * sizeof *g->dpool);
    }
    g->dpool[g->ndpool++] = bits;
    return P_DOUBLES + g->ndpool - 1;
}

static Opnd pool_double(Gen *g, double d)
{
    uint64_t bits;
    memcpy(&bits, &d, sizeof bits);
    return pool_op(&g->as, pool_bits64(g, bits));
}

static Opnd loc(const Gen *g, int v)
{
    const Val *x = &g->v[v];
    if (x->reg >= 0)
        return reg_op(x->reg);
    switch (x->mem) {
    case M_SPILL: return row_op(&g->as, f_spill(&g->as) + x->where);
    case M_POOL: return pool_op(&g->as, x->where);
    case M_INPUT: return row_op(&g->as, F_IN + x->where);
    case M_NONE: break;
    }
    return pool_op(&g->as, P_ZERO);              /* (not reached: a live value has a place) */
}

static void bind(Gen *g, int v, int r)
{
    g->holder[r] = v;
    g->v[v].reg = r;
}

/* Value v in a register: its own; else loaded into a free register, where
 * it stays for its next uses; else (none free) into scratch s. */
static int in_reg(Gen *g, int v, int s)
{
    if (g->v[v].reg >= 0)
        return g->v[v].reg;
    int r = 0;
    while (r < g->as.nalloc && g->holder[r] >= 0)
        r++;
    if (r == g->as.nalloc)
        r = s;
    v_load(&g->as, r, loc(g, v));
    if (r != s)
        bind(g, v, r);
    return r;
}

static int slot_new(Gen *g)
{
    return g->nfree ? g->free_slots[--g->nfree] : g->nslots++;
}

/* Value v leaves its register: stored to a new slot first when it has no
 * home in memory. */
static void unbind(Gen *g, int v)
{
    Val *x = &g->v[v];
    if (x->mem == M_NONE) {
        x->mem = M_SPILL;
        x->where = slot_new(g);
        v_store(&g->as, row_op(&g->as, f_spill(&g->as) + x->where), x->reg);
    }
    g->holder[x->reg] = -1;
    x->reg = -1;
}

/* A free register for value k, evicting the held value used furthest
 * ahead (never one of instruction k's operands: their next use is k), of
 * equals one with a home in memory. */
static int reg_new(Gen *g, int k)
{
    int best = -1;
    for (int r = 0; r < g->as.nalloc; r++) {
        if (g->holder[r] < 0) {
            best = r;
            break;
        }
        const Val *c = &g->v[g->holder[r]];
        if (best < 0)
            best = r;
        const Val *b = &g->v[g->holder[best]];
        if (c->next > b->next || (c->next == b->next && c->mem != M_NONE))
            best = r;
    }
    if (g->holder[best] >= 0)
        unbind(g, g->holder[best]);
    bind(g, k, best);
    g->v[k].mem = M_NONE;
    return best;
}

/* Value v is dead: its register and slot are free again. */
static void val_drop(Gen *g, int v)
{
    Val *x = &g->v[v];
    if (x->reg >= 0)
        g->holder[x->reg] = -1;
    if (x->mem == M_SPILL)
        g->free_slots[g->nfree++] = x->where;
    x->reg = -1;
    x->mem = M_NONE;
    x->live = false;
}

/* ---- the ops ------------------------------------------------------------------- */

/* A mask (all ones / zeros per lane) in register d as 1.0 / 0.0. */
static void mask_to_one(Gen *g, int d) { v_op(&g->as, V_AND, d, d, pool_op(&g->as, P_ONE)); }

/* Whether register r's value is read after instruction k (operands whose
 * last use k is are not). */
static bool live_after(const Gen *g, int k, int r)
{
    int v = g->holder[r];
    if (v < 0)
        return false;
    for (int j = 0; j < 3; j++)
        if (g->ops[3 * k + j] == v && g->nextuse[3 * k + j] == NEVER)
            return false;
    return true;
}

/* One libm op: the registers live after it (and not in memory already)
 * saved, the operands to the frame's argument rows, the helper called on
 * them (on each half of the rows in the AVX-512 form: the helpers take 8
 * lanes), the saved registers back, the result (in the first row) to a
 * new register.  The ABI saves no vector or opmask register. */
static void emit_call(Gen *g, int k, TapeOp op, int a, int b)
{
    Asm *as = &g->as;
    const int S0 = as->nalloc, S1 = as->nalloc + 1;
    bool saved[ALLOC_MAX];
    for (int r = 0; r < as->nalloc; r++) {
        saved[r] = live_after(g, k, r) && g->v[g->holder[r]].mem == M_NONE;
        if (saved[r])
            v_store(as, row_op(as, F_SAVE + r), r);
    }
    v_store(as, row_op(as, F_ARG0), in_reg(g, a, S0));
    if (b >= 0)
        v_store(as, row_op(as, F_ARG1), in_reg(g, b, S1));
    vzeroupper(as);                      /* (libm's SSE code: no transition penalty) */
    LaneHelper h = helper_of(op);
    uint64_t addr;
    memcpy(&addr, &h, sizeof addr);
    for (int half = 0; half < as->vb / 32; half++) {
        lea(as, RDI, rsp_op(F_ARG0 * as->vb + 32 * half));
        lea(as, RSI, rsp_op(F_ARG1 * as->vb + 32 * half));
        mov_ri64(as, RAX, addr);
        put(as, 0xFF);                   /* call rax */
        put(as, 0xD0);
    }
    for (int r = 0; r < as->nalloc; r++) {
        if (saved[r]) {
            v_load(as, r, row_op(as, F_SAVE + r));
        } else if (g->holder[r] >= 0) {  /* a copy of its home, or dead: let go */
            g->v[g->holder[r]].reg = -1;
            g->holder[r] = -1;
        }
    }
    int d = reg_new(g, k);
    v_load(as, d, row_op(as, F_ARG0));
}

/* The AVX-512 form of the ops that compare: vcmpps into an opmask
 * register (the predicates of the AVX2 form), 1.0 and 0.0 by a broadcast
 * of 1.0 under it that zeroes the other lanes, select by vblendmps.
 * Returns false for the other ops (the same code in both forms). */
static bool emit_mask_op(Gen *g, TapeOp op, int d, int a, int b, int c)
{
    Asm *as = &g->as;
    const int S0 = as->nalloc, S1 = as->nalloc + 1;
    int pred = -1, x = a, y = b;
    switch (op) {
    case TOP_LT: pred = C_LT_OQ; break;
    case TOP_LE: pred = C_LE_OQ; break;
    case TOP_GT: pred = C_GT_OQ; break;
    case TOP_GE: pred = C_GE_OQ; break;
    case TOP_EQ: pred = C_EQ_OQ; break;
    case TOP_NE: pred = C_NEQ_UQ; break;
    case TOP_STEP:                       /* b < a ? 0 : 1, true for NaN */
        pred = C_NLT_UQ;
        x = b;
        y = a;
        break;
    case TOP_NOT:                        /* a == 0 ? 1 : 0 */
        v_cmp(as, K_A, in_reg(g, a, S0), pool_op(as, P_ZERO), C_EQ_OQ);
        z_fill(as, d, K_A, true, P_ONE);
        return true;
    case TOP_SIGN:                       /* a > 0 ? 1 : a < 0 ? -1 : 0 */
        x = in_reg(g, a, S0);
        v_cmp(as, K_A, x, pool_op(as, P_ZERO), C_GT_OQ);
        v_cmp(as, K_B, x, pool_op(as, P_ZERO), C_LT_OQ);
        z_fill(as, d, K_A, true, P_ONE);
        z_fill(as, d, K_B, false, P_MONE);
        return true;
    case TOP_AND: case TOP_OR:           /* (a != 0) & (b != 0), | */
        v_cmp(as, K_A, in_reg(g, a, S0), pool_op(as, P_ZERO), C_NEQ_UQ);
        v_cmp(as, K_B, in_reg(g, b, S1), pool_op(as, P_ZERO), C_NEQ_UQ);
        k_op(as, op == TOP_AND ? 0x41 : 0x45, K_A, K_A, K_B);
        z_fill(as, d, K_A, true, P_ONE);
        return true;
    case TOP_SELECT:                     /* a != 0 ? b : c */
        v_cmp(as, K_A, in_reg(g, a, S0), pool_op(as, P_ZERO), C_NEQ_UQ);
        z_blend(as, d, K_A, in_reg(g, c, S1), loc(g, b));
        return true;
    default:
        return false;
    }
    v_cmp(as, K_A, in_reg(g, x, S0), loc(g, y), pred);
    z_fill(as, d, K_A, true, P_ONE);
    return true;
}

/* ---- sin, cos, atan and atan2 inline ------------------------------------------------ */

/* tape_math.h's sdfc_sin_fast / sdfc_cos_fast, sdfc_atanf and sdfc_atan2f,
 * computed here in packed double, the lanes of a group in two halves (of
 * 4 in the AVX2 form, of 8 in the AVX-512 one): the same double
 * operations in the same order (no fused multiply-add: tape_math.h is
 * built with -ffp-contract=off), each select a vblendvpd on a vcmppd
 * mask (or the and of a mask with a constant, which is mask ? c : +0),
 * in the AVX-512 form a vblendmpd under a vcmppd opmask (mask ? c : +0 a
 * zeroing vbroadcastsd), fabs an and, copysign an and and an or, then
 * vcvtpd2ps rounds to float as the C cast does.  The
 * coefficients are tape_math.h's (tests/tape_math_constants.py prints
 * them), in the order its Horner steps use them. */
static const double sinus_odd[7] = {     /* cos r = 1 + s Q(s): p for odd q */
    -0x1.8ff9a50ab914fp-37, 0x1.1eea7ed58e4c6p-29, -0x1.27e4f8e43de29p-22, 0x1.a01a019de0bd9p-16,
    -0x1.6c16c16c15d75p-10, 0x1.5555555555551p-5, -0x1.0000000000000p-1,
};
static const double sinus_even[7] = {    /* sin r = r (1 + s P(s)): p for even q */
    -0x1.ab17a79237a19p-41, 0x1.61217ec01749dp-33, -0x1.ae64541266378p-26, 0x1.71de3a54605eep-19,
    -0x1.a01a01a019936p-13, 0x1.1111111111110p-7, -0x1.5555555555555p-3,
};
/* atan u = u (1 + s A(s)): A's first coefficient, then the magnitudes of
 * the others; the Horner steps subtract and add them in turn */
static const double angle_poly[10] = {
    0x1.74b14fbbd7088p-6, 0x1.6f4179ee88957p-5, 0x1.d5ea20bed209bp-5, 0x1.105e220382a7bp-4,
    0x1.3b068c111827fp-4, 0x1.745c7f5ac5044p-4, 0x1.c71c6dd082a4ep-4, 0x1.2492491dd22d0p-3,
    0x1.9999999990a62p-3, 0x1.5555555555546p-2,
};

#define D_ABS 0x7fffffffffffffffull      /* a double's bits but the sign */
#define D_SIGN 0x8000000000000000ull     /* its sign bit */

/* A register for a step of instruction k's sequence: a free one, else
 * the held value used furthest ahead leaves it (as in reg_new), never
 * k's result or an operand (their next use is k).  It is marked TEMP
 * (nothing else is allocated while a sequence runs) until temps_drop. */
enum { TEMP = -2 };
static int reg_temp(Gen *g, int k)
{
    int best = -1;
    for (int r = 0; r < g->as.nalloc; r++) {
        int v = g->holder[r];
        if (v == -1) {
            g->holder[r] = TEMP;
            return r;
        }
        if (v == TEMP || v == k || g->v[v].next <= k)
            continue;
        const Val *c = &g->v[v];
        const Val *b = best >= 0 ? &g->v[g->holder[best]] : NULL;
        if (!b || c->next > b->next || (c->next == b->next && c->mem != M_NONE))
            best = r;
    }
    unbind(g, g->holder[best]);
    g->holder[best] = TEMP;
    return best;
}

static void temps_drop(Gen *g)
{
    for (int r = 0; r < g->as.nalloc; r++)
        if (g->holder[r] == TEMP)
            g->holder[r] = -1;
}

/* The registers of a sequence of instruction k whose result goes to d:
 * five for each half of the group (half 0, lanes 0-3, and half 1, lanes
 * 4-7; 0-7 and 8-15 in the AVX-512 form), whose steps alternate, two
 * independent chains side by side.  d
 * (written last), the scratch pair, seven more (with k's operands, at
 * most 10 of the AVX2 form's 14 are held: reg_temp always finds one). */
typedef struct Halves { int r[2][5]; } Halves;

static Halves halves_regs(Gen *g, int k, int d)
{
    Halves H;
    H.r[0][0] = d;
    H.r[1][0] = g->as.nalloc;            /* the scratch pair */
    H.r[0][1] = g->as.nalloc + 1;
    for (int i = 3; i < 10; i++)
        H.r[i % 2][i / 2] = reg_temp(g, k);
    return H;
}

/* One step in both halves: register i of each = register j op register
 * l (or op the constant k, the same for both; or op its own frame slot). */
static void hh_op(Gen *g, const Halves *H, int opc, int i, int j, int l)
{
    for (int h = 0; h < 2; h++)
        v_opd(&g->as, opc, H->r[h][i], H->r[h][j], reg_op(H->r[h][l]));
}
static void hh_opk(Gen *g, const Halves *H, int opc, int i, int j, Opnd k)
{
    for (int h = 0; h < 2; h++)
        v_opd(&g->as, opc, H->r[h][i], H->r[h][j], k);
}
static void hh_cmp(Gen *g, const Halves *H, int i, int j, int l, int pred)
{
    for (int h = 0; h < 2; h++)
        v_cmpd(&g->as, H->r[h][i], H->r[h][j], reg_op(H->r[h][l]), pred);
}
static void hh_cmpk(Gen *g, const Halves *H, int i, int j, Opnd k, int pred)
{
    for (int h = 0; h < 2; h++)
        v_cmpd(&g->as, H->r[h][i], H->r[h][j], k, pred);
}
/* register i = register m's sign ? register l (or k) : register j */
static void hh_blend(Gen *g, const Halves *H, int i, int j, int l, int m)
{
    for (int h = 0; h < 2; h++)
        v_blendvd(&g->as, H->r[h][i], H->r[h][j], reg_op(H->r[h][l]), H->r[h][m]);
}
static void hh_blendk(Gen *g, const Halves *H, int i, int j, Opnd k, int m)
{
    for (int h = 0; h < 2; h++)
        v_blendvd(&g->as, H->r[h][i], H->r[h][j], k, H->r[h][m]);
}
static void hh_load(Gen *g, const Halves *H, int i, Opnd k)
{
    for (int h = 0; h < 2; h++)
        if (g->as.evex)
            z_filld(&g->as, H->r[h][i], 0, false, k);       /* vbroadcastsd */
        else
            v_load(&g->as, H->r[h][i], k);
}
/* The frame's save area is free during a sequence (it is for calls):
 * slot s of half h is its row 2 s + h. */
static Opnd hh_slot(const Gen *g, int s, int h) { return row_op(&g->as, F_SAVE + 2 * s + h); }
static void hh_store(Gen *g, const Halves *H, int s, int i)
{
    for (int h = 0; h < 2; h++)
        v_store(&g->as, hh_slot(g, s, h), H->r[h][i]);
}
static void hh_opm(Gen *g, const Halves *H, int opc, int i, int j, int s)
{
    for (int h = 0; h < 2; h++)
        v_opd(&g->as, opc, H->r[h][i], H->r[h][j], hh_slot(g, s, h));
}
static void hh_loadm(Gen *g, const Halves *H, int i, int s)
{
    for (int h = 0; h < 2; h++)
        v_load(&g->as, H->r[h][i], hh_slot(g, s, h));
}
/* register i of half h = the doubles of lanes 4h .. 4h+3 of float value
 * v (8h .. 8h+7 in the AVX-512 form: from memory the row's half, from a
 * register its upper half extracted first, a constant broadcast) */
static void hh_cvt(Gen *g, const Halves *H, int i, int v)
{
    for (int h = 0; h < 2 && g->as.evex; h++) {
        int r = H->r[h][i];
        Opnd o = loc(g, v);
        if (h && o.kind == K_REG) {
            z_extract_hi(&g->as, r, o.reg);
            o = reg_op(r);
        } else if (h && o.kind == K_BASE) {
            o.disp += 32;
        }
        z_cvtps2pd(&g->as, r, o);
    }
    for (int h = 0; h < 2 && !g->as.evex; h++) {
        int r = H->r[h][i];
        Opnd o = loc(g, v);
        if (h) {
            if (o.kind != K_REG) {
                v_load(&g->as, r, o);
                o = reg_op(r);
            }
            v_extract_hi(&g->as, r, o.reg);
            o = reg_op(r);
        }
        v_cvtps2pd(&g->as, r, o);
    }
}
/* The group's 8 (16) floats in d from each half's register 0 (d is half
 * 0's register 0, or none of the registers still needed). */
static void hh_round(Gen *g, const Halves *H, int d)
{
    if (g->as.evex) {
        z_cvtpd2ps(&g->as, H->r[1][0], H->r[1][0]);
        z_cvtpd2ps(&g->as, d, H->r[0][0]);
        z_insert_hi(&g->as, d, d, H->r[1][0]);
        return;
    }
    v_cvtpd2ps(&g->as, H->r[1][0], H->r[1][0]);
    v_cvtpd2ps(&g->as, d, H->r[0][0]);
    v_insert_hi(&g->as, d, d, reg_op(H->r[1][0]));
}

/* register i = odd ? k : register i, odd the sign of register 1 (AVX2) or
 * opmask K_ODD + h (AVX-512) */
static void hh_odd(Gen *g, const Halves *H, int i, Opnd k)
{
    for (int h = 0; h < 2; h++)
        if (g->as.evex)
            z_blendd(&g->as, H->r[h][i], K_ODD + h, H->r[h][i], k);
        else
            v_blendvd(&g->as, H->r[h][i], H->r[h][i], k, H->r[h][1]);
}

/* sdfc_sinus_fast's reduction of a in both halves: r to the frame's
 * slot 0, the double v + big whose bits hold n (below) to slot 2, s = r r
 * in register 3 (registers 0-2 are free after it). */
static void emit_sinus_reduce(Gen *g, const Halves *H, int a)
{
    Opnd big = pool_double(g, 0x1.8p52);
    hh_cvt(g, H, 0, a);                                              /* x */
    hh_opk(g, H, V_MUL, 1, 0, pool_double(g, 0x1.45f306dc9c883p-1));
    hh_opk(g, H, V_ADD, 1, 1, big);
    hh_store(g, H, 2, 1);
    hh_opk(g, H, V_SUB, 1, 1, big);                                  /* n */
    const double c[3] = { 0x1.921fb544p+0, 0x1.0b4611a6p-34, 0x1.3198a2e037073p-69 };
    for (int i = 0; i < 3; i++) {                                    /* r = ((x - n c1) - n c2) - n c3 */
        hh_opk(g, H, V_MUL, 2, 1, pool_double(g, c[i]));
        hh_op(g, H, V_SUB, 0, 0, 2);
    }
    hh_store(g, H, 0, 0);
    hh_op(g, H, V_MUL, 3, 0, 0);                                     /* s = r r */
}

/* sdfc_sinus_fast(a, shift) in both halves from the reduction, as
 * doubles in register 0 (registers 0-2; s stays in 3).  The quadrant: tape_math.h's
 * q = k - 4 round(k / 4) is k mod 4 (-2 = 2, -1 = 3), odd q picks cos r
 * and q of 2, -2 or -1 the minus sign, so odd is bit 0 of k and minus its
 * bit 1.  Those are the low bits of v + big: for |x| < 2^20 it lies in
 * [2^52, 2^53), where a double's bits are those of 1.5 2^52 (low bits
 * 0) plus the integer n it holds; k = n + shift is that plus shift.  The
 * selects are then tape_math.h's, lane for lane, and every arithmetic
 * step is its own.  odd: the sign of register 1 (bit 0 shifted there)
 * under AVX2, opmasks K_ODD (vptestmq of bit 0) under AVX-512. */
static void emit_sinus_finish(Gen *g, const Halves *H, bool cos)
{
    Opnd one = pool_double(g, 1.0);
    hh_loadm(g, H, 0, 2);
    if (cos)
        for (int h = 0; h < 2; h++)
            v_paddq(&g->as, H->r[h][0], H->r[h][0], pool_op(&g->as, pool_bits64(g, 1)));
    for (int h = 0; h < 2; h++) {
        if (g->as.evex)                                              /* odd: bit 0 */
            z_testq(&g->as, K_ODD + h, H->r[h][0], pool_op(&g->as, pool_bits64(g, 1)));
        else
            v_psllq(&g->as, H->r[h][1], H->r[h][0], 63);            /* (to the sign) */
        v_psllq(&g->as, H->r[h][0], H->r[h][0], 62);                /* minus: bit 1 */
    }
    hh_opk(g, H, V_AND, 0, 0, pool_op(&g->as, pool_bits64(g, D_SIGN)));
    hh_store(g, H, 3, 0);
    hh_load(g, H, 2, pool_double(g, sinus_even[0]));                 /* p = odd ? .. : .. */
    hh_odd(g, H, 2, pool_double(g, sinus_odd[0]));
    for (int i = 1; i < 7; i++) {                                    /* p = p s + (odd ? .. : ..) */
        hh_load(g, H, 0, pool_double(g, sinus_even[i]));
        hh_odd(g, H, 0, pool_double(g, sinus_odd[i]));
        hh_op(g, H, V_MUL, 2, 2, 3);
        hh_op(g, H, V_ADD, 2, 2, 0);
    }
    hh_op(g, H, V_MUL, 2, 3, 2);                                     /* 1 + s p */
    hh_opk(g, H, V_ADD, 2, 2, one);
    hh_loadm(g, H, 0, 0);
    hh_odd(g, H, 0, one);                                            /* (odd ? 1 : r) (1 + s p) */
    hh_op(g, H, V_MUL, 0, 0, 2);
    hh_opm(g, H, V_XOR, 0, 0, 3);                                    /* minus ? -v : v */
}

/* The instruction after k computing the other of sin and cos of k's
 * operand, whose value is used, or -1: the two share the reduction.
 * Found for the whole tape at the first sin or cos. */
static int sinus_partner(Gen *g, int k)
{
    int n = g->t->ncode;
    if (!g->partner) {
        g->partner = mem_alloc((size_t)n * sizeof *g->partner);
        int *first = mem_alloc((size_t)n * sizeof *first);  /* value -> its first unpaired sin or cos + 1 */
        for (int j = 0; j < n; j++) {
            g->partner[j] = -1;
            int op = g->t->code[j].op, a = g->ops[3 * j];
            if ((op != TOP_SIN && op != TOP_COS) || g->v[j].next == NEVER)
                continue;
            int f = first[a] - 1;
            if (f >= 0 && g->t->code[f].op != op && g->partner[f] < 0) {
                g->partner[f] = j;
                first[a] = 0;
            } else if (f < 0) {
                first[a] = j + 1;
            }
        }
        mem_free(first);
    }
    return g->partner[k];
}

/* Registers of a sequence: four for each half (half 0, lanes 0-3, and
 * half 1, lanes 4-7; 0-7 and 8-15 in the AVX-512 form), whose steps alternate, so that the two chains of
 * dependent operations run side by side.  d (the result, written last;
 * -1: none of them), the scratch pair, the rest taken by reg_temp. */
static Halves sinus_regs(Gen *g, int k, int d)
{
    Halves H;
    int next = 0;
    if (d >= 0)
        H.r[next % 2][next / 2] = d, next++;
    H.r[next % 2][next / 2] = g->as.nalloc, next++;       /* the scratch pair */
    H.r[next % 2][next / 2] = g->as.nalloc + 1, next++;
    while (next < 8)
        H.r[next % 2][next / 2] = reg_temp(g, k), next++;
    return H;
}

/* The far lanes of sin or cos of a, of the pair op (result d) and, when
 * d2 >= 0, its partner (result d2): when a lane of a is far
 * (sdfc_trig_far: !(|a| < 2^20), so inf and NaN too: vmovmskps of the
 * compare under AVX2, kortestw of its opmask under AVX-512), the group
 * again through the C helpers (over 8 lanes: twice per row under
 * AVX-512), which are sdfc_sinf / sdfc_cosf lane by lane (libm's in the
 * far lanes), as the interpreter's lanes (tape_ops.inc).
 * The rare path keeps every other register's value (it saves and reloads
 * them all), so the allocation after it is the same. */
static void emit_sinus_far(Gen *g, TapeOp op, int a, int d, int d2)
{
    Asm *as = &g->as;
    const int S0 = as->nalloc, S1 = as->nalloc + 1;
    Opnd A = loc(g, a);
    if (A.kind != K_REG) {
        v_load(as, S0, A);
        A = reg_op(S0);
    }
    v_op(as, V_AND, S1, A.reg, pool_op(as, P_ABS));
    if (as->evex) {
        v_cmp(as, K_A, S1, pool_op(as, pool_const(g, SDFC_TRIG_LIMIT)), C_NLT_UQ);
        k_test(as, K_A, K_A);
    } else {
        v_cmp(as, S1, S1, pool_op(as, pool_const(g, SDFC_TRIG_LIMIT)), C_NLT_UQ);
        v_movmsk(as, RAX, S1);
        test_rr(as, RAX, RAX);
    }
    size_t near = jump_fwd(as, J_Z);
    for (int r = 0; r < as->nalloc; r++)
        if (g->holder[r] >= 0 && r != d && r != d2)
            v_store(as, row_op(as, F_SAVE + r), r);
    v_store(as, row_op(as, F_ARG0), A.reg);
    v_store(as, row_op(as, F_ARG1), A.reg);
    vzeroupper(as);
    for (int i = 0; i < (d2 >= 0 ? 2 : 1); i++)     /* op in place in row 0, its partner in row 1 */
        for (int half = 0; half < as->vb / 32; half++) {
            lea(as, RDI, rsp_op((i ? F_ARG1 : F_ARG0) * as->vb + 32 * half));
            lea(as, RSI, rsp_op((i ? F_ARG0 : F_ARG1) * as->vb + 32 * half));
            LaneHelper h = helper_of(i == 0 ? op : op == TOP_SIN ? TOP_COS : TOP_SIN);
            uint64_t addr;
            memcpy(&addr, &h, sizeof addr);
            mov_ri64(as, RAX, addr);
            put(as, 0xFF);               /* call rax */
            put(as, 0xD0);
        }
    for (int r = 0; r < as->nalloc; r++)
        if (g->holder[r] >= 0 && r != d && r != d2)
            v_load(as, r, row_op(as, F_SAVE + r));
    v_load(as, d, row_op(as, F_ARG0));
    if (d2 >= 0)
        v_load(as, d2, row_op(as, F_ARG1));
    jump_here(as, near);
}

/* sin or cos of a; with its partner (sinus_partner) both, the partner's
 * value held from here on as if computed (Val.early). */
static void emit_sinus(Gen *g, int k, TapeOp op, int a)
{
    if (g->v[k].early)
        return;                          /* done with its partner */
    int k2 = sinus_partner(g, k);
    int d = reg_new(g, k), d2 = -1;
    Halves H = sinus_regs(g, k, k2 >= 0 ? -1 : d);
    if (k2 >= 0) {                       /* after the temps: reg_temp would take it */
        d2 = reg_temp(g, k);
        bind(g, k2, d2);
        g->v[k2].mem = M_NONE;
        g->v[k2].early = true;
    }
    emit_sinus_reduce(g, &H, a);
    emit_sinus_finish(g, &H, op == TOP_COS);
    hh_round(g, &H, d);
    if (k2 >= 0) {
        emit_sinus_finish(g, &H, op != TOP_COS);
        hh_round(g, &H, d2);
    }
    temps_drop(g);
    emit_sinus_far(g, op, a, d, d2);
}

/* |x| (1 when x = -1: atan's) in register 0 and |y| in register 1 of
 * both halves, for both forms. */
static void emit_angle_abs(Gen *g, const Halves *H, int y, int x)
{
    Opnd one = pool_double(g, 1.0), mag = pool_op(&g->as, pool_bits64(g, D_ABS));
    if (x >= 0) {
        hh_cvt(g, H, 0, x);
        hh_opk(g, H, V_AND, 0, 0, mag);                              /* ax */
    } else {
        hh_load(g, H, 0, one);
    }
    hh_cvt(g, H, 1, y);
    hh_opk(g, H, V_AND, 1, 1, mag);                                  /* ay */
}

/* atan's polynomial, shared by both forms: u = num / den (registers 2
 * and 4) in register 1, s = u u in 3, u (1 + s p(s)) in 2. */
static void emit_angle_poly(Gen *g, const Halves *H)
{
    hh_op(g, H, V_DIV, 1, 2, 4);                                     /* u */
    hh_op(g, H, V_MUL, 3, 1, 1);                                     /* s = u u */
    hh_opk(g, H, V_MUL, 2, 3, pool_double(g, angle_poly[0]));        /* p = p s -+ .. */
    for (int i = 1; i < 10; i++) {
        if (i > 1)
            hh_op(g, H, V_MUL, 2, 2, 3);
        hh_opk(g, H, i % 2 ? V_SUB : V_ADD, 2, 2, pool_double(g, angle_poly[i]));
    }
    hh_op(g, H, V_MUL, 2, 3, 2);                                     /* u (1 + s p) */
    hh_opk(g, H, V_ADD, 2, 2, pool_double(g, 1.0));
    hh_op(g, H, V_MUL, 2, 1, 2);
}

/* sdfc_angle(|x|, |y|) in both halves, then atan2f's reflection for x's
 * sign and y's sign (sdfc_atan2f; x < 0 means x's sign bit, as
 * copysign(1, x) < 0), into register 0; x = -1: sdfc_atanf, the angle of
 * (1, |y|) with y's sign. */
static void emit_angle_halves(Gen *g, const Halves *H, int y, int x)
{
    Opnd one = pool_double(g, 1.0), mag = pool_op(&g->as, pool_bits64(g, D_ABS));
    emit_angle_abs(g, H, y, x);
    hh_cmp(g, H, 2, 1, 0, C_GT_OQ);                                  /* swap = ay > ax */
    hh_blend(g, H, 3, 0, 1, 2);                                      /* den = swap ? ay : ax */
    hh_blend(g, H, 1, 1, 0, 2);                                      /* num = swap ? ax : ay */
    hh_store(g, H, 0, 2);
    hh_cmp(g, H, 0, 1, 3, C_EQ_OQ);                                  /* same = num == den */
    hh_cmpk(g, H, 2, 1, pool_op(&g->as, P_ZERO), C_NEQ_UQ);
    hh_opk(g, H, V_AND, 2, 2, one);                                  /* num != 0 ? 1 : 0 */
    hh_blend(g, H, 1, 1, 2, 0);                                      /* num = same ? .. : num */
    hh_blendk(g, H, 3, 3, one, 0);                                   /* den = same ? 1 : den */
    hh_opk(g, H, V_MUL, 0, 3, pool_double(g, 0x1.a827999fcef32p-2));
    hh_cmp(g, H, 0, 1, 0, C_GT_OQ);                                  /* red = num > tan(pi/8) den */
    hh_op(g, H, V_SUB, 2, 1, 3);
    hh_op(g, H, V_ADD, 4, 1, 3);
    hh_blend(g, H, 2, 1, 2, 0);                                      /* red ? num - den : num */
    hh_blend(g, H, 4, 3, 4, 0);                                      /* red ? num + den : den */
    emit_angle_poly(g, H);
    hh_opk(g, H, V_AND, 0, 0, pool_double(g, 0x1.921fb54442d18p-1)); /* red ? pi/4 : 0 */
    hh_op(g, H, V_ADD, 0, 0, 2);                                     /* a */
    hh_load(g, H, 2, pool_double(g, 0x1.921fb54442d18p+0));
    hh_op(g, H, V_SUB, 2, 2, 0);
    hh_loadm(g, H, 3, 0);
    hh_blend(g, H, 0, 0, 2, 3);                                      /* swap ? pi/2 - a : a */
    if (x >= 0) {
        hh_load(g, H, 2, pool_double(g, 0x1.921fb54442d18p+1));
        hh_op(g, H, V_SUB, 2, 2, 0);
        hh_cvt(g, H, 1, x);
        hh_blend(g, H, 0, 0, 2, 1);                                  /* x < 0 ? pi - a : a */
    }
    hh_cvt(g, H, 1, y);                                              /* copysign(a, y) */
    hh_opk(g, H, V_AND, 1, 1, pool_op(&g->as, pool_bits64(g, D_SIGN)));
    hh_opk(g, H, V_AND, 0, 0, mag);
    hh_op(g, H, V_OR, 0, 0, 1);
}

/* The AVX-512 form's emit_angle_halves: the same double operations in
 * the same order; the masks in opmask registers (one per half: swap in
 * k2, k3, same then red in k4, k5, num != 0 then x's sign in k6, k7),
 * each select a vblendmpd under one, a mask's c : +0 a zeroing
 * vbroadcastsd, x's sign bit by vptestmq. */
static void emit_angle_zmm(Gen *g, const Halves *H, int y, int x)
{
    Asm *as = &g->as;
    Opnd one = pool_double(g, 1.0), mag = pool_op(as, pool_bits64(g, D_ABS));
    emit_angle_abs(g, H, y, x);
    Opnd sign = pool_op(as, pool_bits64(g, D_SIGN));
    for (int h = 0; h < 2; h++) {
        const int *r = H->r[h];
        z_cmpd(as, K_SWAP + h, r[1], reg_op(r[0]), C_GT_OQ);          /* swap = ay > ax */
        z_blendd(as, r[3], K_SWAP + h, r[0], reg_op(r[1]));          /* den = swap ? ay : ax */
        z_blendd(as, r[1], K_SWAP + h, r[1], reg_op(r[0]));          /* num = swap ? ax : ay */
        z_cmpd(as, K_SAME + h, r[1], reg_op(r[3]), C_EQ_OQ);         /* same = num == den */
        z_cmpd(as, K_NZ + h, r[1], pool_double(g, 0.0), C_NEQ_UQ);
        z_filld(as, r[2], K_NZ + h, true, one);                      /* num != 0 ? 1 : 0 */
        z_blendd(as, r[1], K_SAME + h, r[1], reg_op(r[2]));          /* num = same ? .. : num */
        z_blendd(as, r[3], K_SAME + h, r[3], one);                   /* den = same ? 1 : den */
    }
    hh_opk(g, H, V_MUL, 0, 3, pool_double(g, 0x1.a827999fcef32p-2));
    for (int h = 0; h < 2; h++)                                      /* red = num > tan(pi/8) den */
        z_cmpd(as, K_RED + h, H->r[h][1], reg_op(H->r[h][0]), C_GT_OQ);
    hh_op(g, H, V_SUB, 2, 1, 3);
    hh_op(g, H, V_ADD, 4, 1, 3);
    for (int h = 0; h < 2; h++) {
        const int *r = H->r[h];
        z_blendd(as, r[2], K_RED + h, r[1], reg_op(r[2]));           /* red ? num - den : num */
        z_blendd(as, r[4], K_RED + h, r[3], reg_op(r[4]));           /* red ? num + den : den */
    }
    emit_angle_poly(g, H);
    for (int h = 0; h < 2; h++)                                      /* red ? pi/4 : 0 */
        z_filld(as, H->r[h][0], K_RED + h, true, pool_double(g, 0x1.921fb54442d18p-1));
    hh_op(g, H, V_ADD, 0, 0, 2);                                     /* a */
    hh_load(g, H, 2, pool_double(g, 0x1.921fb54442d18p+0));
    hh_op(g, H, V_SUB, 2, 2, 0);
    for (int h = 0; h < 2; h++)                                      /* swap ? pi/2 - a : a */
        z_blendd(as, H->r[h][0], K_SWAP + h, H->r[h][0], reg_op(H->r[h][2]));
    if (x >= 0) {
        hh_load(g, H, 2, pool_double(g, 0x1.921fb54442d18p+1));
        hh_op(g, H, V_SUB, 2, 2, 0);
        hh_cvt(g, H, 1, x);
        for (int h = 0; h < 2; h++) {                                /* x < 0 ? pi - a : a */
            z_testq(as, K_NEG + h, H->r[h][1], sign);
            z_blendd(as, H->r[h][0], K_NEG + h, H->r[h][0], reg_op(H->r[h][2]));
        }
    }
    hh_cvt(g, H, 1, y);                                              /* copysign(a, y) */
    hh_opk(g, H, V_AND, 1, 1, sign);
    hh_opk(g, H, V_AND, 0, 0, mag);
    hh_op(g, H, V_OR, 0, 0, 1);
}

/* atan(a) or atan2(a, b) (a is y, b is x) */
static void emit_angle(Gen *g, int k, TapeOp op, int a, int b)
{
    int d = reg_new(g, k);
    Halves H = halves_regs(g, k, d);
    if (g->as.evex)
        emit_angle_zmm(g, &H, a, op == TOP_ATAN2 ? b : -1);
    else
        emit_angle_halves(g, &H, a, op == TOP_ATAN2 ? b : -1);
    hh_round(g, &H, d);
    temps_drop(g);
}

/* The math ops computed inline (sin, cos, atan, atan2): whether op is one. */
static bool math_inline(TapeOp op)
{
    return op == TOP_SIN || op == TOP_COS || op == TOP_ATAN || op == TOP_ATAN2;
}

/* Instruction k, op, operands a, b, c (values; -1 past the arity): the
 * sequences of tape_ops.inc's expressions (docs/internals.md, "Machine
 * code"). */
static void emit_op(Gen *g, int k, TapeOp op, int a, int b, int c)
{
    Asm *as = &g->as;
    const int S0 = as->nalloc, S1 = as->nalloc + 1;
    if (math_inline(op)) {
        if (op == TOP_SIN || op == TOP_COS)
            emit_sinus(g, k, op, a);
        else
            emit_angle(g, k, op, a, b);
        return;
    }
    if (helper_of(op)) {
        emit_call(g, k, op, a, b);
        return;
    }
    int d = reg_new(g, k), A, B;
    if (as->evex && emit_mask_op(g, op, d, a, b, c))
        return;
    switch (op) {
    case TOP_NEG: v_op(as, V_XOR, d, in_reg(g, a, S0), pool_op(as, P_SIGN)); break;
    case TOP_ABS: v_op(as, V_AND, d, in_reg(g, a, S0), pool_op(as, P_ABS)); break;
    case TOP_SQRT: v_sqrt(as, d, loc(g, a)); break;
    case TOP_INVSQRT:                    /* 1 / sqrt(a) */
        v_sqrt(as, d, loc(g, a));
        v_load(as, S0, pool_op(as, P_ONE));
        v_op(as, V_DIV, d, S0, reg_op(d));
        break;
    case TOP_SQUARE: A = in_reg(g, a, S0); v_op(as, V_MUL, d, A, reg_op(A)); break;
    case TOP_FLOOR: v_round(as, d, loc(g, a), R_FLOOR); break;
    case TOP_CEIL: v_round(as, d, loc(g, a), R_CEIL); break;
    case TOP_FRACT:                      /* a - floor(a) */
        v_round(as, d, loc(g, a), R_FLOOR);
        v_op(as, V_SUB, d, in_reg(g, a, S0), reg_op(d));
        break;
    case TOP_ROUND:                      /* floor(a + 0.5) */
        v_op(as, V_ADD, d, in_reg(g, a, S0), pool_op(as, P_HALF));
        v_round(as, d, reg_op(d), R_FLOOR);
        break;
    case TOP_SIGN:                       /* a > 0 ? 1 : a < 0 ? -1 : 0 */
        A = in_reg(g, a, S0);
        v_cmp(as, d, A, pool_op(as, P_ZERO), C_GT_OQ);
        mask_to_one(g, d);
        v_cmp(as, S1, A, pool_op(as, P_ZERO), C_LT_OQ);
        v_op(as, V_AND, S1, S1, pool_op(as, P_MONE));
        v_op(as, V_OR, d, d, reg_op(S1));
        break;
    case TOP_NOT:                        /* a == 0 ? 1 : 0 */
        v_cmp(as, d, in_reg(g, a, S0), pool_op(as, P_ZERO), C_EQ_OQ);
        mask_to_one(g, d);
        break;
    case TOP_ADD: v_op(as, V_ADD, d, in_reg(g, a, S0), loc(g, b)); break;
    case TOP_SUB: v_op(as, V_SUB, d, in_reg(g, a, S0), loc(g, b)); break;
    case TOP_MUL: v_op(as, V_MUL, d, in_reg(g, a, S0), loc(g, b)); break;
    case TOP_DIV: v_op(as, V_DIV, d, in_reg(g, a, S0), loc(g, b)); break;
    /* vminps/vmaxps give src2 when either is NaN or both are zero: with
     * src1 = b, src2 = a they are b < a ? b : a and a < b ? b : a */
    case TOP_MIN: v_op(as, V_MIN, d, in_reg(g, b, S0), loc(g, a)); break;
    case TOP_MAX: v_op(as, V_MAX, d, in_reg(g, b, S0), loc(g, a)); break;
    case TOP_MOD:                        /* a - b * floor(a / b) */
        A = in_reg(g, a, S0);
        B = in_reg(g, b, S1);
        v_op(as, V_DIV, d, A, reg_op(B));
        v_round(as, d, reg_op(d), R_FLOOR);
        v_op(as, V_MUL, d, B, reg_op(d));
        v_op(as, V_SUB, d, A, reg_op(d));
        break;
    case TOP_STEP:                       /* b < a ? 0 : 1, true for NaN */
        v_cmp(as, d, in_reg(g, b, S0), loc(g, a), C_NLT_UQ);
        mask_to_one(g, d);
        break;
    case TOP_LT: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_LT_OQ); mask_to_one(g, d); break;
    case TOP_LE: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_LE_OQ); mask_to_one(g, d); break;
    case TOP_GT: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_GT_OQ); mask_to_one(g, d); break;
    case TOP_GE: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_GE_OQ); mask_to_one(g, d); break;
    case TOP_EQ: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_EQ_OQ); mask_to_one(g, d); break;
    case TOP_NE: v_cmp(as, d, in_reg(g, a, S0), loc(g, b), C_NEQ_UQ); mask_to_one(g, d); break;
    case TOP_AND: case TOP_OR:           /* (a != 0) & (b != 0), | */
        v_cmp(as, d, in_reg(g, a, S0), pool_op(as, P_ZERO), C_NEQ_UQ);
        B = in_reg(g, b, S1);
        v_cmp(as, S1, B, pool_op(as, P_ZERO), C_NEQ_UQ);
        v_op(as, op == TOP_AND ? V_AND : V_OR, d, d, reg_op(S1));
        mask_to_one(g, d);
        break;
    case TOP_SELECT:                     /* a != 0 ? b : c */
        v_cmp(as, d, in_reg(g, a, S0), pool_op(as, P_ZERO), C_NEQ_UQ);
        v_blendv(as, d, in_reg(g, c, S1), loc(g, b), d);
        break;
    case TOP_CLAMP:                      /* min(max(a, b), c) */
        v_op(as, V_MAX, d, in_reg(g, b, S0), loc(g, a));
        v_op(as, V_MIN, d, in_reg(g, c, S1), reg_op(d));
        break;
    case TOP_MIX:                        /* a + (b - a) * c */
        v_op(as, V_SUB, d, in_reg(g, b, S0), loc(g, a));
        v_op(as, V_MUL, d, d, loc(g, c));
        v_op(as, V_ADD, d, in_reg(g, a, S1), reg_op(d));
        break;
    case TOP_FMA_UNUSED:                 /* a * b + c, two roundings */
        v_op(as, V_MUL, d, in_reg(g, a, S0), loc(g, b));
        v_op(as, V_ADD, d, d, loc(g, c));
        break;
    default:
        g->failed = true;                /* an op this file does not know */
        break;
    }
}

/* ---- the function ---------------------------------------------------------------- */

static const int saved_gprs[] = { RBX, R12, R13, R14, R15 };
enum { NSAVED = 5 };

static void emit_prologue(Asm *as, size_t *frame_at)
{
    push_r(as, RBP);
    mov_rr(as, RBP, RSP);
    for (int i = 0; i < NSAVED; i++)
        push_r(as, saved_gprs[i]);
    rex_op(as, 0x81, 5, reg_op(RSP));    /* sub rsp, frame */
    *frame_at = as->n;
    put32(as, 0);
    alu_ri8(as, 4, RSP, -as->vb);        /* and rsp, -32 or -64 */
    mov_rr(as, RBX, RDI);
    mov_rr(as, R12, RSI);
    mov_rr(as, R13, RDX);
    movsxd_rr(as, R14, RCX);
    mov_rr(as, R15, R8);
}

static void emit_epilogue(Asm *as)
{
    lea(as, RSP, (Opnd){ K_BASE, RBP, -8 * NSAVED });
    for (int i = NSAVED - 1; i >= 0; i--)
        pop_r(as, saved_gprs[i]);
    pop_r(as, RBP);
    vzeroupper(as);
    put(as, 0xC3);
}

/* The top of the loop over groups of 8 (AVX2) or 16 (AVX-512) points:
 * returns where the exit jump's rel32 is.  rem = min(n left, lanes).
 * AVX2: the mask is the pool's table from lane 8 - rem, kept in the
 * frame's mask row.  AVX-512: it is (1 << rem) - 1 in k1, and in the
 * frame (a helper call may change k1).  x, y, z are loaded under it (no
 * lane past n is read: masked lanes do not fault) into the input rows. */
static size_t emit_group_start(Asm *as, const bool uses[3])
{
    const int S0 = as->nalloc, S1 = as->nalloc + 1, lanes = as->vb / 4;
    test_rr(as, R14, R14);
    put(as, 0x0F);                       /* jle done */
    put(as, 0x8E);
    size_t exit_at = as->n;
    put32(as, 0);
    mov_ri32(as, RAX, (uint32_t)lanes);
    cmp_rr(as, R14, RAX);
    cmovl_rr(as, RAX, R14);
    if (as->evex) {
        mov_rr(as, RCX, RAX);
        mov_ri32(as, RAX, 1);
        rex_op(as, 0xD3, 4, reg_op(RAX));        /* shl rax, cl */
        alu_ri8(as, 5, RAX, 1);
        rex_op(as, 0x89, RAX, row_op(as, F_MASK));   /* mov [mask row], rax */
        k_load(as, K_TAIL, reg_op(RAX));
    } else {
        mov_ri32(as, RCX, 8);
        sub_rr(as, RCX, RAX);
        shl_ri(as, RCX, 2);
        lea(as, RAX, pool_op(as, P_MASK));
        add_rr(as, RAX, RCX);
        v_load(as, S1, (Opnd){ K_BASE, RAX, 0 });
        v_store(as, row_op(as, F_MASK), S1);
    }
    const int base[3] = { RBX, R12, R13 };
    for (int a = 0; a < 3; a++)
        if (uses[a]) {
            if (as->evex)
                z_maskload(as, S0, K_TAIL, (Opnd){ K_BASE, base[a], 0 });
            else
                v_maskload(as, S0, S1, (Opnd){ K_BASE, base[a], 0 });
            v_store(as, row_op(as, F_IN + a), S0);
        }
    return exit_at;
}

/* The output of the group (register res) stored under the mask. */
static void emit_group_store(Asm *as, int res)
{
    if (as->evex) {
        k_load(as, K_TAIL, row_op(as, F_MASK));
        z_maskstore(as, (Opnd){ K_BASE, R15, 0 }, K_TAIL, res);
    } else {
        v_load(as, as->nalloc + 1, row_op(as, F_MASK));
        v_maskstore(as, (Opnd){ K_BASE, R15, 0 }, as->nalloc + 1, res);
    }
}

static void emit_group_end(Asm *as, size_t top)
{
    const int ptrs[4] = { RBX, R12, R13, R15 };
    for (int i = 0; i < 4; i++)
        alu_ri8(as, 0, ptrs[i], as->vb);
    alu_ri8(as, 5, R14, as->vb / 4);
    put(as, 0xE9);                       /* jmp top */
    put32(as, (uint32_t)(int32_t)((long)top - (long)(as->n + 4)));
}

/* Where in the pool the doubles start: after the tape's constants, on an
 * 8-byte boundary (the AVX2 form's entries of 32 bytes are on one). */
static size_t doubles_at(const Gen *g)
{
    return ((size_t)pool_bytes(&g->as, P_CONSTS + g->npool) + 7) & ~(size_t)7;
}

/* The fixed part of the pool, then the tape's constants: an entry's
 * copies of its float (8 in the AVX2 form, 1 in the AVX-512 one); then
 * the doubles (4 copies, 1). */
static void write_pool(const Gen *g, uint8_t *p)
{
    const uint32_t fixed[6] = { 0x80000000u, 0x7fffffffu, 0x3f800000u, 0xbf800000u, 0, 0x3f000000u };
    int copies = pool_bytes(&g->as, 1) / 4;
    uint32_t *w = (uint32_t *)(void *)p;
    for (int e = 0; e < 6; e++)
        for (int l = 0; l < copies; l++)
            w[copies * e + l] = fixed[e];
    for (int l = 0; l < 2 * copies; l++)
        w[copies * P_MASK + l] = l < copies ? 0xffffffffu : 0;
    for (int e = 0; e < g->npool; e++)
        for (int l = 0; l < copies; l++)
            w[copies * (P_CONSTS + e) + l] = g->pool[e];
    size_t floats_end = (size_t)pool_bytes(&g->as, P_CONSTS + g->npool);
    memset(p + floats_end, 0, doubles_at(g) - floats_end);
    uint64_t *dw = (uint64_t *)(void *)(p + doubles_at(g));
    int dcopies = g->as.evex ? 1 : 4;
    for (int e = 0; e < g->ndpool; e++)
        for (int l = 0; l < dcopies; l++)
            dw[dcopies * e + l] = g->dpool[e];
}

static void gen_free(Gen *g)
{
    mem_free(g->as.p);
    mem_free(g->as.fix);
    mem_free(g->v);
    mem_free(g->free_slots);
    mem_free(g->pool);
    mem_free(g->hash);
    mem_free(g->dpool);
    mem_free(g->partner);
}

/* The code of output 0 of t in g->as (fixups applied) with its pool to
 * follow at *pool_at, *image bytes in all; false when it cannot be made.
 * Every tape is made in isa_chosen's form, the inline math too. */
static bool generate(const Tape *t, Gen *gout, size_t *pool_at_out, size_t *image)
{
    if (!t || t->noutputs < 1)
        return false;
    Isa isa = isa_chosen();
    if (isa == ISA_NONE)
        return false;
    int n = t->ncode;
    Gen g;
    memset(&g, 0, sizeof g);
    g.t = t;
    g.as.evex = isa == ISA_AVX512;
    g.as.vb = g.as.evex ? 64 : 32;
    g.as.nalloc = g.as.evex ? ALLOC_AVX512 : ALLOC_AVX2;
    /* values of the operands, and each use's next use (a backward scan) */
    int *ops = mem_alloc((size_t)(3 * n + 1) * sizeof *ops);
    int *nextuse = mem_alloc((size_t)(3 * n + 1) * sizeof *nextuse);
    int *writer = mem_alloc((size_t)t->nregs * sizeof *writer);
    for (int r = 0; r < t->nregs; r++)
        writer[r] = -1;
    for (int k = 0; k < n && !g.failed; k++) {
        const TapeInstr *in = &t->code[k];
        if (in->op >= TOP_COUNT) {
            g.failed = true;
            break;
        }
        int ar = tape_op_arity((TapeOp)in->op);
        const TapeReg rr[3] = { in->a, in->b, in->c };
        for (int j = 0; j < 3; j++) {
            ops[3 * k + j] = j < ar ? writer[rr[j]] : -1;
            if (j < ar && ops[3 * k + j] < 0)
                g.failed = true;         /* read before written */
        }
        writer[in->out] = k;
    }
    int result = n > 0 && t->outputs[0] < (TapeReg)t->nregs ? writer[t->outputs[0]] : -1;
    mem_free(writer);
    g.v = mem_alloc((size_t)(n + 1) * sizeof *g.v);
    for (int k = 0; k < n; k++) {
        g.v[k].next = NEVER;
        g.v[k].reg = -1;
    }
    if (result >= 0)
        g.v[result].next = n;
    for (int k = n - 1; k >= 0 && !g.failed; k--) {
        for (int j = 0; j < 3; j++)
            if (ops[3 * k + j] >= 0)
                nextuse[3 * k + j] = g.v[ops[3 * k + j]].next;
        for (int j = 0; j < 3; j++)
            if (ops[3 * k + j] >= 0)
                g.v[ops[3 * k + j]].next = k;
    }
    g.ops = ops;
    g.nextuse = nextuse;
    g.free_slots = mem_alloc((size_t)(n + 1) * sizeof *g.free_slots);
    uint32_t hsize = 64;
    while (hsize < 2u * (uint32_t)n)
        hsize *= 2;
    g.hash = mem_alloc(hsize * sizeof *g.hash);
    g.hmask = hsize - 1;
    for (int r = 0; r < g.as.nalloc; r++)
        g.holder[r] = -1;

    bool uses[3] = { false, false, false };
    for (int k = 0; k < n; k++) {
        int op = t->code[k].op;
        if (op >= TOP_X && op <= TOP_Z && g.v[k].next != NEVER)
            uses[op - TOP_X] = true;
    }
    Asm *as = &g.as;
    size_t frame_at;
    emit_prologue(as, &frame_at);
    size_t top = as->n;
    size_t exit_at = g.failed ? 0 : emit_group_start(as, uses);
    for (int k = 0; k < n && !g.failed; k++) {
        const TapeInstr *in = &t->code[k];
        TapeOp op = (TapeOp)in->op;
        switch (g.v[k].next == NEVER ? TOP_COUNT : op) {   /* TOP_COUNT: nothing reads it */
        case TOP_COUNT:
            break;
        case TOP_CONST: case TOP_TIME:
            g.v[k].mem = M_POOL;
            g.v[k].where = pool_const(&g, in->imm);
            break;
        case TOP_X: case TOP_Y: case TOP_Z:
            g.v[k].mem = M_INPUT;
            g.v[k].where = op - TOP_X;
            break;
        default:
            emit_op(&g, k, op, ops[3 * k], ops[3 * k + 1], ops[3 * k + 2]);
            break;
        }
        g.v[k].live = g.v[k].next != NEVER;
        for (int j = 0; j < 3; j++) {
            int v = ops[3 * k + j];
            if (v >= 0 && g.v[v].live) {
                g.v[v].next = nextuse[3 * k + j];
                if (g.v[v].next == NEVER)
                    val_drop(&g, v);
            }
        }
    }
    mem_free(ops);
    mem_free(nextuse);
    if (g.failed) {
        gen_free(&g);
        return false;
    }
    /* output 0 under the mask */
    const int S0 = as->nalloc;
    int res = result >= 0 ? in_reg(&g, result, S0) : S0;
    if (result < 0)
        v_load(as, S0, pool_op(as, P_ZERO));
    emit_group_store(as, res);
    emit_group_end(as, top);
    patch32(as, exit_at, (uint32_t)(as->n - (exit_at + 4)));
    emit_epilogue(as);
    uint32_t frame = (uint32_t)(as->vb * (f_spill(as) + g.nslots + 1));
    patch32(as, frame_at, frame);

    size_t pool_at = (as->n + (size_t)as->vb - 1) & ~(size_t)(as->vb - 1);
    for (int i = 0; i < as->nfix; i++) {
        const Fixup *f = &as->fix[i];
        long off = f->pool;              /* the doubles after the tape's floats */
        if (off >= pool_bytes(as, P_DOUBLES))
            off += (long)doubles_at(&g) - pool_bytes(as, P_DOUBLES);
        patch32(as, f->at, (uint32_t)(int32_t)((long)pool_at + off - (long)f->end));
    }
    *pool_at_out = pool_at;
    *image = pool_at + doubles_at(&g)
           + (size_t)(pool_bytes(as, P_DOUBLES + g.ndpool) - pool_bytes(as, P_DOUBLES));
    *gout = g;
    return true;
}

/* The code, int3 padding to the pool, the pool. */
static void write_image(const Gen *g, uint8_t *dst, size_t pool_at)
{
    memcpy(dst, g->as.p, g->as.n);
    memset(dst + g->as.n, 0xCC, pool_at - g->as.n);
    write_pool(g, dst + pool_at);
}

static size_t page_size(void)
{
    static size_t page;
    if (!page)
        page = (size_t)sysconf(_SC_PAGESIZE);
    return page;
}

/* See mcode.h: no libm call; in the AVX2 form also no atan or atan2, and
 * each sin with the cos of its value and each cos with the sin.  Per
 * register, whether its value has had its sin (1) and its cos (2),
 * checked when the register is written again and at the end.  The flags
 * are on the stack for the usual tapes, not on the heap: an allocation
 * here moved the interpreter's scratch rows (tape_scratch_new, after it)
 * to another alignment, and examples/sections.sdf, interpreted, took 10%
 * longer. */
bool mcode_pays(const Tape *t)
{
    if (isa_chosen() == ISA_AVX512) {
        for (int k = 0; k < t->ncode; k++) {
            TapeOp op = (TapeOp)t->code[k].op;
            if (!math_inline(op) && helper_of(op))
                return false;
        }
        return true;
    }
    enum { ON_STACK = 4096 };
    uint8_t stack[ON_STACK] = { 0 };
    uint8_t *sinus = t->nregs <= ON_STACK ? stack : mem_alloc((size_t)t->nregs);
    bool pays = true;
    for (int k = 0; k < t->ncode && pays; k++) {
        const TapeInstr *in = &t->code[k];
        TapeOp op = (TapeOp)in->op;
        if (op == TOP_SIN || op == TOP_COS) {
            if (in->a < (TapeReg)t->nregs)
                sinus[in->a] |= op == TOP_SIN ? 1 : 2;
            else
                pays = false;
        } else if (op == TOP_ATAN || op == TOP_ATAN2 || helper_of(op)) {
            pays = false;
        }
        if (in->out < (TapeReg)t->nregs) {
            if (sinus[in->out] && sinus[in->out] != 3)
                pays = false;
            sinus[in->out] = 0;
        }
    }
    for (int r = 0; r < t->nregs && pays; r++)
        if (sinus[r] && sinus[r] != 3)
            pays = false;
    if (sinus != stack)
        mem_free(sinus);
    return pays;
}

Mcode *mcode_compile(const Tape *t)
{
    Gen g;
    size_t pool_at, image;
    if (!generate(t, &g, &pool_at, &image))
        return NULL;
    size_t size = (image + page_size() - 1) & ~(page_size() - 1);
    void *mem = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mem == MAP_FAILED) {
        gen_free(&g);
        return NULL;
    }
    write_image(&g, mem, pool_at);
    gen_free(&g);
    if (mprotect(mem, size, PROT_READ | PROT_EXEC) != 0) {
        munmap(mem, size);
        return NULL;
    }
    Mcode *m = mem_alloc(sizeof *m);
    m->mem = mem;
    m->size = size;
    *(void **)&m->fn = mem;
    return m;
}

/* ---- a heap of code --------------------------------------------------------------- */

enum { HEAP_CHUNK = 1 << 20 };

/* A chunk's pages are mapped twice where the system allows (a memory file,
 * memfd_create): written through a read-write view and run through a
 * read-execute one, so that no page is ever writable and executable at
 * once, and a compile needs no mprotect.  That matters with threads: each
 * mprotect of a thread's code flushes the TLB of every core the process
 * runs on, and with cells compiled on two threads at once (prune.c), the
 * frame of 1000 spheres took 92 ms against 68 without (docs/performance.md,
 * "Machine code").  Without a memory file, the pages are made writable and
 * executable in turn, as mcode_compile does. */
typedef struct HeapChunk {
    struct HeapChunk *next;
    uint8_t *mem;                        /* read-execute */
    uint8_t *rw;                         /* its read-write view, or NULL */
    size_t size, used;
} HeapChunk;

struct McodeHeap {
    HeapChunk *chunks;                   /* the newest first */
    size_t bytes;
};

McodeHeap *mcode_heap_new(void) { return mem_alloc(sizeof(McodeHeap)); }

void mcode_heap_free(McodeHeap *h)
{
    if (!h)
        return;
    for (HeapChunk *c = h->chunks, *next; c; c = next) {
        next = c->next;
        munmap(c->mem, c->size);
        if (c->rw)
            munmap(c->rw, c->size);
        mem_free(c);
    }
    mem_free(h);
}

size_t mcode_heap_bytes(const McodeHeap *h) { return h ? h->bytes : 0; }

/* A chunk of size bytes, both views faulted in at once (a chunk is filled
 * within the frame, and one call costs less than a fault a page); NULL
 * when no mapping can be made. */
static HeapChunk *chunk_new(size_t size)
{
    HeapChunk *c = mem_alloc(sizeof *c);
    c->size = size;
    c->used = 0;
    c->rw = NULL;
    int fd = memfd_create("sdfc-mcode", MFD_CLOEXEC);
    if (fd >= 0) {
        void *rw = MAP_FAILED, *rx = MAP_FAILED;
        if (ftruncate(fd, (off_t)size) == 0) {
            rw = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
            rx = mmap(NULL, size, PROT_READ | PROT_EXEC, MAP_SHARED | MAP_POPULATE, fd, 0);
        }
        close(fd);
        if (rw != MAP_FAILED && rx != MAP_FAILED) {
            c->rw = rw;
            c->mem = rx;
            return c;
        }
        if (rw != MAP_FAILED)
            munmap(rw, size);
        if (rx != MAP_FAILED)
            munmap(rx, size);
    }
    void *mem = mmap(NULL, size, PROT_READ | PROT_EXEC, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mem == MAP_FAILED) {
        mem_free(c);
        return NULL;
    }
    c->mem = mem;
    return c;
}

TapeNativeFn mcode_compile_into(McodeHeap *h, const Tape *t)
{
    Gen g;
    size_t pool_at, image;
    if (!generate(t, &g, &pool_at, &image))
        return NULL;
    HeapChunk *c = h->chunks;
    if (!c || c->used + image > c->size) {
        size_t size = image > HEAP_CHUNK ? (image + page_size() - 1) & ~(page_size() - 1)
                                         : HEAP_CHUNK;
        c = chunk_new(size);
        if (!c) {
            gen_free(&g);
            return NULL;
        }
        c->next = h->chunks;
        h->chunks = c;
    }
    uint8_t *at = c->mem + c->used;
    bool ok = true;
    if (c->rw) {
        write_image(&g, c->rw + c->used, pool_at);
    } else {
        /* the pages it takes writable while it is written (no other code
         * of the heap runs meanwhile: a heap is one thread's), then
         * executable */
        uintptr_t lo = (uintptr_t)at & ~(uintptr_t)(page_size() - 1);
        uintptr_t hi = ((uintptr_t)at + image + page_size() - 1) & ~(uintptr_t)(page_size() - 1);
        ok = mprotect((void *)lo, hi - lo, PROT_READ | PROT_WRITE) == 0;
        if (ok) {
            write_image(&g, at, pool_at);
            ok = mprotect((void *)lo, hi - lo, PROT_READ | PROT_EXEC) == 0;
        }
    }
    gen_free(&g);
    if (!ok)
        return NULL;
    c->used = (c->used + image + 63) & ~(size_t)63;
    h->bytes += image;
    TapeNativeFn fn;
    *(void **)&fn = at;
    return fn;
}

#endif
