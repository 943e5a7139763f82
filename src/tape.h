/* tape.h: the CPU backend's flat register code for a field, and its
 * evaluators.
 *
 * A field enters as a DAG built with the TapeBuilder: hash-consed nodes
 * (the same op on the same operands is one node) with constants folded as
 * they are built, in float32 with exactly the evaluator's semantics, so a
 * constant expression folds to the bit pattern the tape would compute.
 * tape_compile keeps the nodes the requested outputs need, orders them and
 * assigns registers (reusing dead ones), giving a Tape: a flat array of
 * instructions over a small register file.  Registers are 32-bit numbers;
 * a tape that would need more than TAPE_MAX_REGS of them at once is refused
 * (tape_compile_checked says why), never truncated.
 *
 * A Tape is evaluated
 *   - over batches of points, structure of arrays (x[], y[], z[] in, one
 *     array per output out), in float or in double (the reference);
 *   - over intervals (a box of points in, a guaranteed enclosure of each
 *     output's values over the box out), for bounds and, later, pruning.
 * The inputs are always the three coordinates of the point; everything else
 * is a constant baked into the tape.  A tape is immutable once compiled and
 * may be evaluated by many threads at once, each with its own TapeScratch.
 *
 * Semantics of every op are GLSL's on float32 (mod is x - y*floor(x/y),
 * comparisons give 1.0 or 0.0, SELECT is c != 0 ? a : b).  Booleans and
 * integers are floats 0/1 and whole numbers.
 */
#ifndef SDFC_TAPE_H
#define SDFC_TAPE_H

#include "mem.h"

#include <stdbool.h>
#include <stdint.h>

/* The lane loops of the interpreter (tape_ops.inc, tape.c) and of the
 * renderer are compiled for x86-64-v4 (AVX-512), AVX2 and plain x86-64,
 * and the loader picks the best the CPU has.  SDFC_NO_CLONES (the
 * sanitizer and fuzzer builds, Makefile) compiles the plain one only: the
 * same C, checked the same way, and under UBSan the three copies had made
 * tape.c alone a minute of gcc's time and two of clang's
 * (docs/reliability.md, "One copy of the lane loops"). */
#if defined(__x86_64__) && !defined(SDFC_NO_CLONES)
#define SDFC_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define SDFC_CLONES
#endif

/* Every op, once: OP(NAME, name, arity).  TOP_NAME, tape_op_name's
 * "name", tape_op_arity and the dispatch of both interpreters
 * (tape_ops.inc) and of the dual-number evaluator (tape.c) are made from
 * this list.  An op's arithmetic is FN(name) in tape_ops.inc (float and
 * double); its derivative and its interval form are in tape.c (dual_op,
 * interval_op) and its C text in jit.c: adding an op is one line here and
 * those four functions, which the compiler asks for (-Wswitch). */
#define TAPE_OPS(OP)                                                          \
    /* leaves */                                                              \
    OP(CONST, const, 0) OP(TIME, time, 0) OP(X, x, 0) OP(Y, y, 0)             \
    OP(Z, z, 0)                                                               \
    /* unary */                                                               \
    OP(NEG, neg, 1) OP(ABS, abs, 1) OP(SQRT, sqrt, 1) OP(INVSQRT, invsqrt, 1) \
    OP(SQUARE, square, 1) OP(SIN, sin, 1) OP(COS, cos, 1) OP(TAN, tan, 1)     \
    OP(ASIN, asin, 1) OP(ACOS, acos, 1) OP(ATAN, atan, 1) OP(EXP, exp, 1)     \
    OP(LOG, log, 1) OP(EXP2, exp2, 1) OP(LOG2, log2, 1) OP(FLOOR, floor, 1)   \
    OP(CEIL, ceil, 1) OP(FRACT, fract, 1)                                     \
    OP(ROUND, round, 1) /* floor(x + 0.5) */                                  \
    OP(SIGN, sign, 1) OP(NOT, not, 1)                                         \
    /* binary */                                                              \
    OP(ADD, add, 2) OP(SUB, sub, 2) OP(MUL, mul, 2) OP(DIV, div, 2)           \
    OP(MIN, min, 2) OP(MAX, max, 2) OP(POW, pow, 2) OP(ATAN2, atan2, 2)       \
    OP(MOD, mod, 2)                                                           \
    OP(STEP, step, 2) /* step(edge=a, x=b): b < a ? 0 : 1 */                  \
    OP(LT, lt, 2) OP(LE, le, 2) OP(GT, gt, 2) OP(GE, ge, 2) OP(EQ, eq, 2)     \
    OP(NE, ne, 2) OP(AND, and, 2) OP(OR, or, 2)                               \
    /* ternary */                                                             \
    OP(SELECT, select, 3) /* a != 0 ? b : c */                                \
    OP(CLAMP, clamp, 3)   /* min(max(a, b), c) */                             \
    OP(MIX, mix, 3)       /* a + (b - a) * c */                               \
    OP(FMA_UNUSED, fma, 3)

typedef enum TapeOp {
#define TAPE_OP_ENUM(NAME, name, arity) TOP_##NAME,
    TAPE_OPS(TAPE_OP_ENUM)
#undef TAPE_OP_ENUM
    TOP_COUNT
} TapeOp;

const char *tape_op_name(TapeOp op);

/* op on constants, with the interpreter's own arithmetic (tape_ops.inc):
 * what the builder folds to, and what the GLSL writer folds by, so a
 * constant is the same number in both lowerings. */
float tape_fold(TapeOp op, float a, float b, float c);     /* "add", "sqrt", ... */
int tape_op_arity(TapeOp op);            /* 0..3 */

/* ---- building ---------------------------------------------------------- */

typedef struct TapeBuilder TapeBuilder;
typedef int32_t TNode;                   /* a node of the builder's DAG */

TapeBuilder *tb_new(Arena *arena);
/* A copy of src in arena: its nodes keep their numbers, and what is built
 * on the copy never reaches src. */
TapeBuilder *tb_clone(const TapeBuilder *src, Arena *arena);
TNode tb_const(TapeBuilder *b, float v);
TNode tb_input(TapeBuilder *b, int axis); /* 0 x, 1 y, 2 z */
/* The scene's time as a leaf that is never folded: the GLSL writer's
 * scene, where it is the uniform sdfc_time (docs/glsl.md).  The value
 * (one per builder) is what the evaluators read for it, like a constant;
 * the interval evaluator takes every time, [-inf, inf]. */
TNode tb_time(TapeBuilder *b, float value);
TNode tb_op(TapeBuilder *b, TapeOp op, TNode a, TNode b2, TNode c); /* unused operands: -1 */
TNode tb_op1(TapeBuilder *b, TapeOp op, TNode a);
TNode tb_op2(TapeBuilder *b, TapeOp op, TNode a, TNode b2);
TNode tb_op3(TapeBuilder *b, TapeOp op, TNode a, TNode b2, TNode c);
bool tb_is_const(const TapeBuilder *b, TNode n, float *value);
int tb_node_count(const TapeBuilder *b);
/* The op of node n, and its operands in args (-1 past the arity). */
TapeOp tb_node_op(const TapeBuilder *b, TNode n, TNode args[3]);
/* Tag the nodes created from now on with a shape id (for tracing; -1 none). */
void tb_set_tag(TapeBuilder *b, int tag);

/* ---- compiled tape ------------------------------------------------------ */

typedef uint32_t TapeReg;                /* a register number, < Tape.nregs */

typedef struct TapeInstr {
    uint8_t op;                          /* TapeOp */
    /* For the interpreter only (tape_eval, tape_eval_double); every other
     * evaluator reads the registers, which hold the same values.
     * imm_operand 1 or 2: operand a or b of a binary op is the constant imm
     * (its register is still written by its TOP_CONST).
     * run: what the interpreter does (TAPE_RUN_*), set by tape_annotate
     * from the code; 0 (code made otherwise and not annotated) runs op. */
    uint8_t imm_operand;
    uint16_t run;
    TapeReg out, a, b, c;                /* registers (operands past the arity: 0) */
    float imm;                           /* TOP_CONST value; the imm_operand's value */
} TapeInstr;

typedef struct Tape {
    TapeInstr *code;
    int ncode;
    int nregs;                           /* 1..TAPE_MAX_REGS */
    int noutputs;
    TapeReg *outputs;                    /* register of each output after the run */
    /* per instruction: the shape tag (tb_set_tag); NULL in tape_prune's
     * tapes, which the renderer makes by the thousand and which no one
     * asks which shape an instruction came from */
    int32_t *tags;
} Tape;

/* TapeInstr.run: the op (TAPE_RUN_OP + op); a TOP_CONST no interpreted
 * instruction reads (every use takes it as imm, and it is no output),
 * whose fill is skipped; or a pair, this instruction and the next, whose
 * only reader it is, in one lane loop without storing this one's value
 * (TAPE_RUN_PAIR - 1 + tape_fuse_kind). */
enum {
    TAPE_RUN_OP = 1,
    TAPE_RUN_SKIP = TAPE_RUN_OP + TOP_COUNT,
    TAPE_RUN_PAIR
};

/* Pairs the interpreter runs as one lane loop (TAPE_RUN_PAIR): a
 * producer whose value only the next instruction reads, and that
 * consumer.  PAIR(index, producer, its arity, consumer, its arity); the
 * most frequent adjacent pairs of the examples' tapes. */
#define TAPE_FUSED_PAIRS(PAIR)                                                \
    PAIR(0, SQUARE, 1, ADD, 2) PAIR(1, ADD, 2, SQRT, 1) PAIR(2, MUL, 2, ADD, 2) \
    PAIR(3, MIN, 2, MIN, 2) PAIR(4, SQRT, 1, SUB, 2) PAIR(5, ADD, 2, DIV, 2)   \
    PAIR(6, SUB, 2, SQUARE, 1) PAIR(7, ABS, 1, SUB, 2) PAIR(8, ADD, 2, ADD, 2) \
    PAIR(9, SUB, 2, MIN, 2) PAIR(10, MIN, 2, ADD, 2) PAIR(11, ADD, 2, MIN, 2)  \
    PAIR(12, ADD, 2, SUB, 2) PAIR(13, MIN, 2, SQUARE, 1) PAIR(14, MUL, 2, SUB, 2) \
    PAIR(15, SUB, 2, MUL, 2) PAIR(16, ADD, 2, ABS, 1) PAIR(17, SUB, 2, ABS, 1) \
    PAIR(18, SQRT, 1, ADD, 2) PAIR(19, DIV, 2, ADD, 2)
/* A pair's tape_fuse_kind: 1 + 12 index + mode, mode (2 pk + tpos - 1) 2
 * + ck, where pk is the producer's imm_operand, tpos which operand of the
 * consumer (1 a, 2 b) is the producer's value and ck whether the
 * consumer's other operand is its imm. */
#define TAPE_FUSE_CODE(index, pk, tpos, ck) (1 + 12 * (index) + (2 * (pk) + (tpos) - 1) * 2 + (ck))

/* The most registers a tape may use.  Every register is a row of TAPE_BATCH
 * floats in each thread's TapeScratch, so the limit is what bounds the
 * scratch: 2^17 registers are 128 MiB of floats per thread, twice that for
 * the double-precision reference, four times for the dual-number gradient
 * (tape_eval_grad).  A register holds one value that is still to be used, so
 * reaching the limit takes a field keeping 131,072 distinct point-dependent
 * values alive at once (ordinary scenes use tens; register reuse makes long
 * chains cost a handful). */
enum { TAPE_MAX_REGS = 1 << 17 };

/* Why tape_compile_checked refused a tape. */
typedef struct TapeCompileError {
    long regs_needed;                    /* registers the outputs would need at once */
    int regs_limit;                      /* TAPE_MAX_REGS */
    char msg[160];                       /* "the field needs N live registers; ..." */
} TapeCompileError;

/* Keeps what outputs[0..n-1] need; constant outputs become TOP_CONST (an
 * output that is not a node of b gives constant 0).  NULL when the code
 * would need more than TAPE_MAX_REGS registers; then *err (when not NULL)
 * tells how many. */
Tape *tape_compile_checked(const TapeBuilder *b, const TNode *outputs, int noutputs,
                           Arena *arena, TapeCompileError *err);
/* The same without the reason. */
Tape *tape_compile(const TapeBuilder *b, const TNode *outputs, int noutputs, Arena *arena);
/* Sets the interpreter's annotations of t's code (TapeInstr.imm_operand,
 * run); tape_compile and tape_prune do, and code made or changed otherwise
 * must be annotated again.  Never changes what the code computes. */
void tape_annotate(Tape *t);
/* The interpreter's fused loop for instruction p followed by c, whose
 * operand is p's value (1 + its index), or 0 when there is none. */
int tape_fuse_kind(const TapeInstr *p, const TapeInstr *c);

/* Human-readable listing, one instruction per line ("r3 = add r1 r2"). */
char *tape_disassemble(const Tape *t, Arena *arena);

/* ---- evaluation ---------------------------------------------------------- */

enum { TAPE_BATCH = 256 };               /* points per pass through the tape */

typedef struct TapeScratch TapeScratch;  /* per-thread registers */
TapeScratch *tape_scratch_new(const Tape *t);
void tape_scratch_free(TapeScratch *s);

/* out[k][i] = output k at point (x[i], y[i], z[i]), i < n (any n: batched
 * internally by TAPE_BATCH).  out may be NULL for outputs not wanted
 * (out[k] == NULL). */
void tape_eval(const Tape *t, TapeScratch *s, const float *x, const float *y,
               const float *z, int n, float *const *out);
/* One point, first output. */
float tape_eval1(const Tape *t, TapeScratch *s, float x, float y, float z);
/* The same code in double precision (the accuracy reference).  s may be
 * NULL (registers allocated for the call). */
void tape_eval_double(const Tape *t, TapeScratch *s, const double *x, const double *y,
                      const double *z, int n, double *const *out);

/* Output 0 and its gradient at n points by forward-mode automatic
 * differentiation (dual numbers): the value is exactly tape_eval's; the
 * gradient is the derivative of the float code (piecewise ops such as min,
 * abs, select take the derivative of the chosen branch; floor, step and
 * comparisons have derivative 0).  Any of value/gx/gy/gz may be NULL. */
void tape_eval_grad(const Tape *t, TapeScratch *s, const float *x, const float *y,
                    const float *z, int n, float *value, float *gx, float *gy, float *gz);

/* A compiled form of a tape's output 0 (jit.h): out[i] at (x[i], y[i],
 * z[i]), i < n, the bits tape_eval gives. */
typedef void (*TapeNativeFn)(const float *x, const float *y, const float *z, int n, float *out);

typedef struct Interval { float lo, hi; } Interval;
/* out[k] encloses output k over the box x × y × z (NaN-free: an op whose
 * result is unbounded gives [-inf, inf]). */
void tape_eval_interval(const Tape *t, Interval x, Interval y, Interval z, Interval *out);

/* A tape that gives, at every float point of the box x × y × z, exactly the
 * bits of every output of t: each min and max whose operands' enclosures do
 * not overlap is replaced by its winner (and a select whose condition is
 * known by its arm), a nest of mins (or maxes) drops each operand that
 * cannot be the least of them all, then what no output needs any more is dropped and the
 * registers are assigned again.  The enclosures carry whether a NaN is
 * possible, so a choice holds at NaN points too (docs/internals.md,
 * "Pruning").  t itself when nothing could be dropped; else a new tape in
 * arena.  s: work space (any scratch of the thread's). */
const Tape *tape_prune(const Tape *t, TapeScratch *s, Interval x, Interval y, Interval z,
                       Arena *arena);

/* Axis-aligned bounds of the set {output 0 <= 0} inside the search box
 * [lo, hi], found by interval subdivision to the given depth (conservative:
 * the set is inside the result).  Returns false when the set is empty. */
bool tape_bounds(const Tape *t, const float lo[3], const float hi[3], int depth,
                 float out_lo[3], float out_hi[3]);

#endif
