/* tape_ops.inc: the semantics of every tape op, written once over a type.
 *
 * tape.c includes this file twice, with T = float (the evaluator and the
 * constant folder) and T = double (the accuracy reference), and FN(name)
 * giving each copy its own names.  <tgmath.h> is in effect, so sqrt(a)
 * is sqrtf for a float and sqrt for a double.  Because the folder and the
 * interpreter call these same functions (and the build has
 * -ffp-contract=off, no -ffast-math), a folded constant has exactly the bit
 * pattern the tape would compute at run time.
 *
 * The float copy (TAPE_OWN_MATH 1) computes sin, cos, atan and atan2 with
 * sdfc's own functions (src/tape_math.h), which vectorise in the lane
 * loops and which the native field (src/jit.c) emits too; the double copy
 * keeps libm's.  sin and cos lanes are computed by the _fast forms for all
 * lanes, then the few lanes out of their range are patched with libm's, so
 * that the loop stays branch-free and gives FN(sin)'s value in every lane.
 *
 * Semantics are GLSL's: min(a, b) = b < a ? b : a, max(a, b) = a < b ? b : a,
 * mod(a, b) = a - b * floor(a / b), comparisons give 1 or 0, select(c, a, b)
 * = c != 0 ? a : b.
 */

static inline T FN(neg)(T a) { return -a; }
static inline T FN(abs)(T a) { return fabs(a); }
static inline T FN(sqrt)(T a) { return sqrt(a); }
static inline T FN(invsqrt)(T a) { return (T)1 / sqrt(a); }
static inline T FN(square)(T a) { return a * a; }
#if TAPE_OWN_MATH
static inline T FN(sin)(T a) { return sdfc_sinf(a); }
static inline T FN(cos)(T a) { return sdfc_cosf(a); }
#else
static inline T FN(sin)(T a) { return sin(a); }
static inline T FN(cos)(T a) { return cos(a); }
#endif
static inline T FN(tan)(T a) { return tan(a); }
static inline T FN(asin)(T a) { return asin(a); }
static inline T FN(acos)(T a) { return acos(a); }
#if TAPE_OWN_MATH
static inline T FN(atan)(T a) { return sdfc_atanf(a); }
#else
static inline T FN(atan)(T a) { return atan(a); }
#endif
static inline T FN(exp)(T a) { return exp(a); }
static inline T FN(log)(T a) { return log(a); }
static inline T FN(exp2)(T a) { return exp2(a); }
static inline T FN(log2)(T a) { return log2(a); }
static inline T FN(floor)(T a) { return floor(a); }
static inline T FN(ceil)(T a) { return ceil(a); }
static inline T FN(fract)(T a) { return a - floor(a); }
static inline T FN(round)(T a) { return floor(a + (T)0.5); }
static inline T FN(sign)(T a) { return a > 0 ? (T)1 : a < 0 ? (T)-1 : (T)0; }
static inline T FN(not)(T a) { return a == 0 ? (T)1 : (T)0; }

static inline T FN(add)(T a, T b) { return a + b; }
static inline T FN(sub)(T a, T b) { return a - b; }
static inline T FN(mul)(T a, T b) { return a * b; }
static inline T FN(div)(T a, T b) { return a / b; }
static inline T FN(min)(T a, T b) { return b < a ? b : a; }
static inline T FN(max)(T a, T b) { return a < b ? b : a; }
static inline T FN(pow)(T a, T b) { return pow(a, b); }
#if TAPE_OWN_MATH
static inline T FN(atan2)(T a, T b) { return sdfc_atan2f(a, b); }
#else
static inline T FN(atan2)(T a, T b) { return atan2(a, b); }
#endif
static inline T FN(mod)(T a, T b) { return a - b * floor(a / b); }
static inline T FN(step)(T a, T b) { return b < a ? (T)0 : (T)1; }
static inline T FN(lt)(T a, T b) { return a < b ? (T)1 : (T)0; }
static inline T FN(le)(T a, T b) { return a <= b ? (T)1 : (T)0; }
static inline T FN(gt)(T a, T b) { return a > b ? (T)1 : (T)0; }
static inline T FN(ge)(T a, T b) { return a >= b ? (T)1 : (T)0; }
static inline T FN(eq)(T a, T b) { return a == b ? (T)1 : (T)0; }
static inline T FN(ne)(T a, T b) { return a != b ? (T)1 : (T)0; }
static inline T FN(and)(T a, T b) { return ((a != 0) & (b != 0)) ? (T)1 : (T)0; }
static inline T FN(or)(T a, T b) { return ((a != 0) | (b != 0)) ? (T)1 : (T)0; }

static inline T FN(select)(T a, T b, T c) { return a != 0 ? b : c; }
static inline T FN(clamp)(T a, T b, T c) { return FN(min)(FN(max)(a, b), c); }
static inline T FN(mix)(T a, T b, T c) { return a + (b - a) * c; }
static inline T FN(fma)(T a, T b, T c) { return a * b + c; }

/* One op on scalars: the constant folder (and single-point helpers).  Always
 * inlined: called with a constant op (the dual-number lanes), the switch
 * folds away. */
__attribute__((unused, always_inline)) static inline T FN(apply)(TapeOp op, T a, T b, T c)
{
    switch (op) {
#define APPLY0(NAME, name)
#define APPLY1(NAME, name) case TOP_##NAME: return FN(name)(a);
#define APPLY2(NAME, name) case TOP_##NAME: return FN(name)(a, b);
#define APPLY3(NAME, name) case TOP_##NAME: return FN(name)(a, b, c);
#define APPLY(NAME, name, arity) APPLY##arity(NAME, name)
    TAPE_OPS(APPLY)
#undef APPLY
#undef APPLY0
#undef APPLY1
#undef APPLY2
#undef APPLY3
    case TOP_CONST: case TOP_TIME: case TOP_X: case TOP_Y: case TOP_Z: case TOP_COUNT:
        break;
    }
    return (T)0;
}

/* Lane loops, one per op, over restrict pointers: the register allocator
 * never gives a result the register of one of its operands, so the rows do
 * not alias and GCC vectorises these at -O2 (the trip count is padded to a
 * multiple of 8 lanes; the padding lanes hold stale but initialised
 * values and are never read out). */
#define LANES1(f)                                                            \
    static inline void FN(lanes_##f)(T *restrict o, const T *restrict a, int m) \
    { for (int i = 0; i < m; i++) o[i] = FN(f)(a[i]); }
#define LANES2(f)                                                            \
    static inline void FN(lanes_##f)(T *restrict o, const T *restrict a,     \
                                     const T *restrict b, int m)             \
    { for (int i = 0; i < m; i++) o[i] = FN(f)(a[i], b[i]); }
/* A binary op with one operand a constant (TapeInstr.imm_operand): the
 * same arithmetic on the same values, one row fewer to read. */
#define LANES2K(f)                                                           \
    static inline void FN(lanes_##f##_ka)(T *restrict o, T k, const T *restrict b, int m) \
    { for (int i = 0; i < m; i++) o[i] = FN(f)(k, b[i]); }                  \
    static inline void FN(lanes_##f##_kb)(T *restrict o, const T *restrict a, T k, int m) \
    { for (int i = 0; i < m; i++) o[i] = FN(f)(a[i], k); }
#define LANES3(f)                                                            \
    static inline void FN(lanes_##f)(T *restrict o, const T *restrict a,     \
                                     const T *restrict b, const T *restrict c, int m) \
    { for (int i = 0; i < m; i++) o[i] = FN(f)(a[i], b[i], c[i]); }
/* sin and cos in the float copy: _fast in every lane, then libm's in the
 * lanes sdfc_trig_far marks (none, nearly always), which is FN(sin). */
#if TAPE_OWN_MATH
#define LANES1_TRIG(f)                                                       \
    __attribute__((always_inline)) static inline void FN(lanes_##f)(T *restrict o, const T *restrict a, int m) \
    {                                                                        \
        int far = 0;                                                         \
        for (int i = 0; i < m; i++) {                                        \
            o[i] = sdfc_##f##_fast(a[i]);                                    \
            far |= sdfc_trig_far(a[i]);                                      \
        }                                                                    \
        if (__builtin_expect(far, 0))                                        \
            for (int i = 0; i < m; i++)                                      \
                if (sdfc_trig_far(a[i]))                                     \
                    o[i] = FN(f)(a[i]);                                      \
    }
#else
#define LANES1_TRIG(f) LANES1(f)
#endif
LANES1(neg) LANES1(abs) LANES1(sqrt) LANES1(invsqrt) LANES1(square)
LANES1_TRIG(sin) LANES1_TRIG(cos) LANES1(tan) LANES1(asin) LANES1(acos) LANES1(atan)
LANES1(exp) LANES1(log) LANES1(exp2) LANES1(log2) LANES1(floor) LANES1(ceil)
LANES1(fract) LANES1(round) LANES1(sign) LANES1(not)
LANES2(add) LANES2(sub) LANES2(mul) LANES2(div) LANES2(min) LANES2(max)
LANES2(pow) LANES2(atan2) LANES2(mod) LANES2(step) LANES2(lt) LANES2(le)
LANES2(gt) LANES2(ge) LANES2(eq) LANES2(ne) LANES2(and) LANES2(or)
LANES2K(add) LANES2K(sub) LANES2K(mul) LANES2K(div) LANES2K(min) LANES2K(max)
LANES2K(pow) LANES2K(atan2) LANES2K(mod) LANES2K(step) LANES2K(lt) LANES2K(le)
LANES2K(gt) LANES2K(ge) LANES2K(eq) LANES2K(ne) LANES2K(and) LANES2K(or)
LANES3(select) LANES3(clamp) LANES3(mix) LANES3(fma)
#undef LANES1
#undef LANES1_TRIG
#undef LANES2
#undef LANES2K
#undef LANES3
static inline void FN(lanes_fill)(T *restrict o, T v, int m)
{
    for (int j = 0; j < m; j += 16)      /* m is a multiple of 16 */
        for (int l = 0; l < 16; l++) o[j + l] = v;
}
static inline void FN(lanes_copy)(T *restrict o, const T *restrict a, int m)
{
    for (int i = 0; i < m; i++) o[i] = a[i];
}

/* One pair (TAPE_FUSED_PAIRS) over m lanes (a multiple of 16), 16 lanes
 * at a time: the producer's value t stays in vector registers.  o (the
 * consumer's register) may be one of the producer's operand rows, which is
 * why a block is read whole (into t and u) before it is written, and
 * nothing here is restrict.  The ops, operands and order are those of the
 * two instructions, so the bits are. */
__attribute__((always_inline)) static inline void FN(pair)(TapeOp P, int par, TapeOp C, int car,
                                                           int pk, int tpos, int ck, T *o,
                                                           const T *pa, const T *pb, T pkv,
                                                           const T *cc, T ckv, int m)
{
    for (int j = 0; j < m; j += 16) {
        T t[16], u[16];
        for (int l = 0; l < 16; l++) {
            T x = pk == 1 ? pkv : pa[j + l];
            T y = par < 2 ? (T)0 : pk == 2 ? pkv : pb[j + l];
            t[l] = FN(apply)(P, x, y, (T)0);
            u[l] = car < 2 ? (T)0 : ck ? ckv : cc[j + l];
        }
        for (int l = 0; l < 16; l++)
            o[j + l] = car < 2 ? FN(apply)(C, t[l], (T)0, (T)0)
                     : tpos == 1 ? FN(apply)(C, t[l], u[l], (T)0) : FN(apply)(C, u[l], t[l], (T)0);
    }
}

/* A pair, in[0] and its consumer in[1]: its 200-odd loops are kept out of
 * the dispatch loop's function. */
SDFC_CLONES
static void FN(run_pair)(T *regs, const TapeInstr *in, int mm)
{
#define R(k) (regs + (size_t)(k) * TAPE_BATCH)
    switch (in->run) {
#define PAIR_CASE(index, P, par, C, car, pk, tpos, ck)                       \
            case TAPE_RUN_PAIR - 1 + TAPE_FUSE_CODE(index, pk, tpos, ck):    \
                FN(pair)(TOP_##P, par, TOP_##C, car, pk, tpos, ck, R(in[1].out), R(in->a), R(in->b), \
                         (T)in->imm, R(tpos == 1 ? in[1].b : in[1].a), (T)in[1].imm, mm); \
                break;
#define PAIR_C1(index, P, par, C, pk) PAIR_CASE(index, P, par, C, 1, pk, 1, 0)
#define PAIR_C2(index, P, par, C, pk)                                        \
    PAIR_CASE(index, P, par, C, 2, pk, 1, 0) PAIR_CASE(index, P, par, C, 2, pk, 1, 1) \
    PAIR_CASE(index, P, par, C, 2, pk, 2, 0) PAIR_CASE(index, P, par, C, 2, pk, 2, 1)
#define PAIR_P1(index, P, C, car) PAIR_C##car(index, P, 1, C, 0)
#define PAIR_P2(index, P, C, car)                                            \
    PAIR_C##car(index, P, 2, C, 0) PAIR_C##car(index, P, 2, C, 1) PAIR_C##car(index, P, 2, C, 2)
#define PAIR(index, P, par, C, car) PAIR_P##par(index, P, C, car)
            TAPE_FUSED_PAIRS(PAIR)
#undef PAIR
#undef PAIR_P1
#undef PAIR_P2
#undef PAIR_C1
#undef PAIR_C2
#undef PAIR_CASE
    default: break;
    }
#undef R
}

/* The dispatch loop: one switch per instruction, a tight loop over the
 * lanes of the batch inside each case.  regs holds nregs rows of
 * TAPE_BATCH values; x, y, z hold m values (m <= TAPE_BATCH). */
SDFC_CLONES
static void FN(run)(const Tape *t, T *regs, const T *x, const T *y, const T *z, int m)
{
#define R(k) (regs + (size_t)(k) * TAPE_BATCH)
#define CASE1(OP, f) case TAPE_RUN_OP + OP: FN(lanes_##f)(o, R(in->a), mm); break;
#define CASE2(OP, f)                                                         \
    case TAPE_RUN_OP + OP:                                                   \
        if (in->imm_operand == 2)                                            \
            FN(lanes_##f##_kb)(o, R(in->a), (T)in->imm, mm);                 \
        else if (in->imm_operand == 1)                                       \
            FN(lanes_##f##_ka)(o, (T)in->imm, R(in->b), mm);                 \
        else                                                                 \
            FN(lanes_##f)(o, R(in->a), R(in->b), mm);                        \
        break;
#define CASE3(OP, f) case TAPE_RUN_OP + OP: FN(lanes_##f)(o, R(in->a), R(in->b), R(in->c), mm); break;
    int mm = (m + 15) & ~15;
    for (int k = 0; k < t->ncode; k++) {
        const TapeInstr *in = &t->code[k];
        T *o = R(in->out);
        int run = in->run;
        if (__builtin_expect(run == 0, 0))
            run = TAPE_RUN_OP + in->op;  /* not annotated */
        switch (run) {
        case TAPE_RUN_OP + TOP_CONST: case TAPE_RUN_OP + TOP_TIME:
            FN(lanes_fill)(o, (T)in->imm, mm);
            break;
        case TAPE_RUN_SKIP: break;
        case TAPE_RUN_OP + TOP_X: FN(lanes_copy)(o, x, m); break;
        case TAPE_RUN_OP + TOP_Y: FN(lanes_copy)(o, y, m); break;
        case TAPE_RUN_OP + TOP_Z: FN(lanes_copy)(o, z, m); break;
#define CASE0(OP, f)
#define CASE(NAME, name, arity) CASE##arity(TOP_##NAME, name)
        TAPE_OPS(CASE)
#undef CASE
#undef CASE0
        default:
            if (run >= TAPE_RUN_PAIR) {
                FN(run_pair)(regs, in, mm);
                k++;                     /* the consumer is done */
            }
            break;
        }
    }
#undef CASE1
#undef CASE2
#undef CASE3
#undef R
}
