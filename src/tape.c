/* tape.c: the TapeBuilder (hash-consed DAG with constant folding), the
 * compiler to flat register code, and the evaluators (float batches, double
 * batches, intervals) plus interval bounds.  See tape.h.
 *
 * Data enters as builder calls (tb_const, tb_input, tb_op*) from the scene
 * lowering; it leaves as an immutable Tape.  Every op's point semantics live
 * in tape_ops.inc, shared by the folder and both interpreters, so folding
 * is bit-identical to evaluation.  The interval versions are here: each
 * encloses the float results of the op over its argument boxes (ops through
 * libm, and sin, cos, atan and atan2, sdfc's own in src/tape_math.h, are
 * widened by two ulps: each is within an ulp of the true function but not
 * exactly monotonic).
 *
 * Simplifications at build time are only those exact in IEEE float for
 * every input, signed zeros and NaN included: x*1, 1*x, x/1, x-(+0),
 * x+(-0), -(-x), |(-x)|, ||x||, x*x -> square x, min(x,x), max(x,x),
 * select with a constant condition or equal arms, x+(-y) -> x-y,
 * x-(-y) -> x+y.  (x+0 is not one: -0 + 0 = +0.)
 */
#include "tape.h"
#include "tape_math.h"

#include <assert.h>
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tgmath.h>

/* ---- the op semantics, in float and double ---------------------------- */

#define T float
#define FN(name) opf_##name
#define TAPE_OWN_MATH 1
#include "tape_ops.inc"
#undef T
#undef FN
#undef TAPE_OWN_MATH
#define T double
#define FN(name) opd_##name
#define TAPE_OWN_MATH 0
#include "tape_ops.inc"
#undef T
#undef FN
#undef TAPE_OWN_MATH

static const char *const op_names[TOP_COUNT] = {
#define OP_NAME(NAME, name, arity) #name,
    TAPE_OPS(OP_NAME)
#undef OP_NAME
};

static const unsigned char op_arity[TOP_COUNT] = {
#define OP_ARITY(NAME, name, arity) arity,
    TAPE_OPS(OP_ARITY)
#undef OP_ARITY
};

const char *tape_op_name(TapeOp op)
{
    return (unsigned)op < TOP_COUNT ? op_names[op] : "?";
}

float tape_fold(TapeOp op, float a, float b, float c) { return opf_apply(op, a, b, c); }

int tape_op_arity(TapeOp op)
{
    return (unsigned)op < TOP_COUNT ? op_arity[op] : 0;
}

/* ---- builder ------------------------------------------------------------ */

typedef struct BNode {
    TapeOp op;
    TNode a, b, c;
    float imm;
    int32_t tag;
} BNode;

struct TapeBuilder {
    Arena *arena;
    BNode *nodes;
    int n, cap;
    TNode *table;                        /* open addressing, -1 empty */
    int table_size;                      /* power of two */
    int32_t tag;
    float time;                          /* the value of TOP_TIME (tb_time) */
};

static uint32_t float_bits(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static uint32_t node_hash(TapeOp op, TNode a, TNode b, TNode c, float imm)
{
    uint32_t h = 2166136261u;
    uint32_t parts[5] = { (uint32_t)op, (uint32_t)a, (uint32_t)b, (uint32_t)c,
                          float_bits(imm) };
    for (int i = 0; i < 5; i++) {
        h ^= parts[i];
        h *= 16777619u;
        h ^= h >> 15;
    }
    return h;
}

static void table_resize(TapeBuilder *b, int size)
{
    b->table = arena_alloc(b->arena, (size_t)size * sizeof *b->table);
    b->table_size = size;
    for (int i = 0; i < size; i++)
        b->table[i] = -1;
    for (int k = 0; k < b->n; k++) {
        const BNode *nd = &b->nodes[k];
        uint32_t h = node_hash(nd->op, nd->a, nd->b, nd->c, nd->imm);
        int mask = size - 1, j = (int)(h & (uint32_t)mask);
        while (b->table[j] >= 0)
            j = (j + 1) & mask;
        b->table[j] = k;
    }
}

TapeBuilder *tb_new(Arena *arena)
{
    TapeBuilder *b = arena_alloc(arena, sizeof *b);
    b->arena = arena;
    b->tag = -1;
    table_resize(b, 256);
    return b;
}

TapeBuilder *tb_clone(const TapeBuilder *src, Arena *arena)
{
    TapeBuilder *b = arena_alloc(arena, sizeof *b);
    *b = *src;
    b->arena = arena;
    b->cap = src->n > 0 ? src->n : 1;
    b->nodes = arena_alloc(arena, (size_t)b->cap * sizeof *b->nodes);
    if (src->n)
        memcpy(b->nodes, src->nodes, (size_t)src->n * sizeof *b->nodes);
    b->table = arena_alloc(arena, (size_t)src->table_size * sizeof *b->table);
    memcpy(b->table, src->table, (size_t)src->table_size * sizeof *b->table);
    return b;
}

void tb_set_tag(TapeBuilder *b, int tag) { b->tag = tag; }
int tb_node_count(const TapeBuilder *b) { return b->n; }

/* The one node for (op, a, b, c, imm): found in the table or appended. */
static TNode intern(TapeBuilder *b, TapeOp op, TNode a, TNode b2, TNode c, float imm)
{
    uint32_t h = node_hash(op, a, b2, c, imm);
    int mask = b->table_size - 1, j = (int)(h & (uint32_t)mask);
    for (; b->table[j] >= 0; j = (j + 1) & mask) {
        const BNode *nd = &b->nodes[b->table[j]];
        if (nd->op == op && nd->a == a && nd->b == b2 && nd->c == c &&
            float_bits(nd->imm) == float_bits(imm))
            return b->table[j];
    }
    /* operands are earlier nodes (tb_op checked them), unused ones -1 */
    int arity = tape_op_arity(op);
    assert((unsigned)op < TOP_COUNT);
    assert(arity < 1 ? a == -1 : a >= 0 && a < b->n);
    assert(arity < 2 ? b2 == -1 : b2 >= 0 && b2 < b->n);
    assert(arity < 3 ? c == -1 : c >= 0 && c < b->n);
    BNode nd = { op, a, b2, c, imm, b->tag };
    ARRAY_PUSH(b->arena, b->nodes, b->n, b->cap, nd);
    b->table[j] = b->n - 1;
    if (2 * b->n > b->table_size)
        table_resize(b, 2 * b->table_size);
    return b->n - 1;
}

TNode tb_const(TapeBuilder *b, float v) { return intern(b, TOP_CONST, -1, -1, -1, v); }

TNode tb_time(TapeBuilder *b, float value)
{
    b->time = value;
    return intern(b, TOP_TIME, -1, -1, -1, value);
}

TNode tb_input(TapeBuilder *b, int axis)
{
    return intern(b, (TapeOp)(TOP_X + (axis < 0 ? 0 : axis > 2 ? 2 : axis)), -1, -1, -1, 0.0f);
}

bool tb_is_const(const TapeBuilder *b, TNode n, float *value)
{
    if (n < 0 || n >= b->n || b->nodes[n].op != TOP_CONST)
        return false;
    if (value)
        *value = b->nodes[n].imm;
    return true;
}

static bool is_const_bits(const TapeBuilder *b, TNode n, uint32_t bits)
{
    float v;
    return tb_is_const(b, n, &v) && float_bits(v) == bits;
}

static TapeOp node_op(const TapeBuilder *b, TNode n) { return b->nodes[n].op; }

TapeOp tb_node_op(const TapeBuilder *b, TNode n, TNode args[3])
{
    assert(n >= 0 && n < b->n);
    const BNode *nd = &b->nodes[n];
    int ar = tape_op_arity(nd->op);
    args[0] = ar > 0 ? nd->a : -1;
    args[1] = ar > 1 ? nd->b : -1;
    args[2] = ar > 2 ? nd->c : -1;
    return nd->op;
}

/* Rewrites exact in IEEE float; returns the node or -1 to build normally. */
static TNode simplify(TapeBuilder *b, TapeOp *op, TNode *a, TNode *b2, TNode *c)
{
    const uint32_t one = 0x3f800000u, pzero = 0u, nzero = 0x80000000u;
    float cv;
    switch (*op) {
    case TOP_NEG:
        if (node_op(b, *a) == TOP_NEG)
            return b->nodes[*a].a;
        break;
    case TOP_ABS:
        if (node_op(b, *a) == TOP_ABS)
            return *a;
        if (node_op(b, *a) == TOP_NEG)
            *a = b->nodes[*a].a;
        break;
    case TOP_SQUARE:
        if (node_op(b, *a) == TOP_NEG)
            *a = b->nodes[*a].a;
        break;
    case TOP_MUL:
        if (is_const_bits(b, *b2, one))
            return *a;
        if (is_const_bits(b, *a, one))
            return *b2;
        if (*a == *b2) {
            *op = TOP_SQUARE;
            *b2 = -1;
        }
        break;
    case TOP_DIV:
        if (is_const_bits(b, *b2, one))
            return *a;
        break;
    case TOP_SUB:
        if (is_const_bits(b, *b2, pzero))
            return *a;
        if (node_op(b, *b2) == TOP_NEG) {
            *op = TOP_ADD;
            *b2 = b->nodes[*b2].a;
        }
        break;
    case TOP_ADD:
        if (is_const_bits(b, *b2, nzero))
            return *a;
        if (is_const_bits(b, *a, nzero))
            return *b2;
        if (node_op(b, *b2) == TOP_NEG) {
            *op = TOP_SUB;
            *b2 = b->nodes[*b2].a;
        }
        break;
    case TOP_MIN: case TOP_MAX:
        if (*a == *b2)
            return *a;
        break;
    case TOP_SELECT:
        if (tb_is_const(b, *a, &cv))
            return cv != 0 ? *b2 : *c;
        if (*b2 == *c)
            return *b2;
        break;
    default:
        break;
    }
    return -1;
}

TNode tb_op(TapeBuilder *b, TapeOp op, TNode a, TNode b2, TNode c)
{
    int arity = tape_op_arity(op);
    if (op <= TOP_Z || op >= TOP_COUNT)
        return op == TOP_CONST ? tb_const(b, 0.0f) : op == TOP_TIME ? tb_time(b, b->time)
                                                   : tb_input(b, op - TOP_X);
    if (arity < 2)
        b2 = -1;
    if (arity < 3)
        c = -1;
    TNode check[3] = { a, b2, c };
    for (int j = 0; j < arity; j++)
        if (check[j] < 0 || check[j] >= b->n)
            return tb_const(b, __builtin_nanf(""));   /* a caller's bug: visible as NaN */
    /* Simplification may rewrite the op into one whose operands are all
     * constant, so fold after it, and simplify again after a rewrite. */
    for (;;) {
        TapeOp before = op;
        TNode r = simplify(b, &op, &a, &b2, &c);
        if (r >= 0)
            return r;
        if (op == before)
            break;
    }
    float va = 0, vb = 0, vc = 0;
    arity = tape_op_arity(op);
    if (tb_is_const(b, a, &va) && (arity < 2 || tb_is_const(b, b2, &vb)) &&
        (arity < 3 || tb_is_const(b, c, &vc)))
        return tb_const(b, opf_apply(op, va, vb, vc));
    return intern(b, op, a, b2, c, 0.0f);
}

TNode tb_op1(TapeBuilder *b, TapeOp op, TNode a) { return tb_op(b, op, a, -1, -1); }
TNode tb_op2(TapeBuilder *b, TapeOp op, TNode a, TNode b2) { return tb_op(b, op, a, b2, -1); }
TNode tb_op3(TapeBuilder *b, TapeOp op, TNode a, TNode b2, TNode c) { return tb_op(b, op, a, b2, c); }

/* ---- compiling ------------------------------------------------------------ */

static int cmp_node(const void *a, const void *b)
{
    TNode x = *(const TNode *)a, y = *(const TNode *)b;
    return (x > y) - (x < y);
}

/* The position of node k in the sorted live list (k is in it). */
static int live_pos(const TNode *list, int nlive, TNode k)
{
    int lo = 0, hi = nlive - 1;
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (list[mid] < k)
            lo = mid + 1;
        else
            hi = mid;
    }
    assert(list[lo] == k);
    return lo;
}

/* Dead code elimination (a walk from the outputs collects the live nodes;
 * nodes are created after their operands, so sorted index order is a
 * topological order), then register allocation by linear scan: an
 * operand's register is freed at its last use, after the result's register
 * is taken, so a result never shares a register with its operands (the
 * lane loops use restrict pointers).  The work follows the live nodes, not
 * the builder (a scene's builder holds every part and the materials; a tape
 * of one part costs that part), apart from one bit per builder node.
 * Registers are counted before anything is emitted, so a tape over
 * TAPE_MAX_REGS costs the arena nothing. */
Tape *tape_compile_checked(const TapeBuilder *b, const TNode *outputs, int noutputs,
                           Arena *arena, TapeCompileError *err)
{
    assert(b && noutputs >= 0 && (outputs || noutputs == 0));
    int n = b->n;
    unsigned char *seen = mem_alloc((size_t)n / 8 + 1);
    int cap = 64, nlive = 0, nstack = 0;
    TNode *list = mem_alloc((size_t)cap * sizeof *list);
    TNode *stack = mem_alloc((size_t)cap * sizeof *stack);
#define SEEN(k) (seen[(k) >> 3] & (1u << ((k) & 7)))
#define MARK(k)                                                              \
    do {                                                                     \
        seen[(k) >> 3] |= (unsigned char)(1u << ((k) & 7));                  \
        if (nstack + nlive == cap) {                                         \
            cap *= 2;                                                        \
            list = mem_realloc(list, (size_t)cap * sizeof *list);            \
            stack = mem_realloc(stack, (size_t)cap * sizeof *stack);         \
        }                                                                    \
        stack[nstack++] = (k);                                               \
    } while (0)
    bool need_zero = false;              /* an invalid output gets constant 0 */
    for (int k = 0; k < noutputs; k++) {
        if (outputs[k] < 0 || outputs[k] >= n)
            need_zero = true;
        else if (!SEEN(outputs[k]))
            MARK(outputs[k]);
    }
    while (nstack > 0) {
        TNode k = stack[--nstack];
        list[nlive++] = k;
        const BNode *nd = &b->nodes[k];
        TNode ops[3] = { nd->a, nd->b, nd->c };
        assert((unsigned)nd->op < TOP_COUNT);
        for (int j = 0; j < tape_op_arity(nd->op); j++) {
            assert(ops[j] >= 0 && ops[j] < k);   /* built before the node itself */
            if (!SEEN(ops[j]))
                MARK(ops[j]);
        }
    }
#undef SEEN
#undef MARK
    mem_free(stack);
    mem_free(seen);
    qsort(list, (size_t)nlive, sizeof *list, cmp_node);
    int ncode = nlive;
    /* operand positions, last uses (as instruction indices; outputs live
     * to the end) and registers, all by position in the list */
    int *opos = mem_alloc(((size_t)nlive * 3 + 1) * sizeof *opos);
    int *last = mem_alloc(((size_t)nlive + 1) * sizeof *last);
    int *reg = mem_alloc(((size_t)nlive + 1) * sizeof *reg);
    for (int i = 0; i < nlive; i++) {
        const BNode *nd = &b->nodes[list[i]];
        TNode ops[3] = { nd->a, nd->b, nd->c };
        last[i] = -1;
        for (int j = 0; j < tape_op_arity(nd->op); j++) {
            opos[3 * i + j] = live_pos(list, nlive, ops[j]);
            last[opos[3 * i + j]] = i;
        }
    }
    for (int k = 0; k < noutputs; k++)
        if (outputs[k] >= 0 && outputs[k] < n)
            last[live_pos(list, nlive, outputs[k])] = ncode + 1;

    /* registers, by linear scan in instruction order */
    int *free_regs = mem_alloc(((size_t)ncode + 2) * sizeof *free_regs);
    int nfree = 0, nregs = 0;
    for (int i = 0; i < nlive; i++) {
        const BNode *nd = &b->nodes[list[i]];
        int ar = tape_op_arity(nd->op);
        const int *ops = opos + 3 * i;
        /* the result's register first: it never aliases an operand's */
        reg[i] = nfree > 0 ? free_regs[--nfree] : nregs++;
        for (int j = 0; j < ar; j++) {
            bool dup = false;            /* free a register once even if used twice */
            for (int q = 0; q < j; q++)
                dup |= ops[q] == ops[j];
            if (!dup && last[ops[j]] == i)
                free_regs[nfree++] = reg[ops[j]];
        }
    }
    assert(nfree <= nregs);
    if (need_zero)
        reg[nlive] = nregs++;
    mem_free(free_regs);
    if (nregs > TAPE_MAX_REGS) {
        if (err) {
            err->regs_needed = nregs;
            err->regs_limit = TAPE_MAX_REGS;
            snprintf(err->msg, sizeof err->msg,
                     "the field needs %d live registers at once; the limit is %d", nregs,
                     (int)TAPE_MAX_REGS);
        }
        mem_free(list);
        mem_free(opos);
        mem_free(last);
        mem_free(reg);
        return NULL;
    }

    Tape *t = arena_alloc(arena, sizeof *t);
    t->code = arena_alloc(arena, ((size_t)ncode + 1) * sizeof *t->code);
    t->tags = arena_alloc(arena, ((size_t)ncode + 1) * sizeof *t->tags);
    t->noutputs = noutputs;
    t->outputs = arena_alloc(arena, ((size_t)noutputs + 1) * sizeof *t->outputs);
    /* owner[r]: the position whose value register r holds, to check the
     * allocation: every operand is read from the register its node was
     * written to, not overwritten since */
    int *owner = mem_alloc(((size_t)nregs + 1) * sizeof *owner);
    for (int r = 0; r <= nregs; r++)
        owner[r] = -1;
    int idx = 0;
    for (int i = 0; i < nlive; i++) {
        const BNode *nd = &b->nodes[list[i]];
        int ar = tape_op_arity(nd->op);
        TapeInstr *in = &t->code[idx];
        in->op = (uint8_t)nd->op;
        in->imm = nd->op == TOP_CONST || nd->op == TOP_TIME ? nd->imm : 0.0f;
        in->imm_operand = 0;
        in->run = 0;
        TapeReg *slots[3] = { &in->a, &in->b, &in->c };
        for (int j = 0; j < ar; j++) {
            int q = opos[3 * i + j];
            assert(reg[q] >= 0 && reg[q] < nregs && owner[reg[q]] == q);
            assert(reg[q] != reg[i]);
            *slots[j] = (TapeReg)reg[q];
        }
        assert(reg[i] >= 0 && reg[i] < nregs);
        in->out = (TapeReg)reg[i];
        owner[reg[i]] = i;
        t->tags[idx] = nd->tag;
        idx++;
    }
    if (need_zero) {
        TapeInstr *in = &t->code[idx];
        memset(in, 0, sizeof *in);
        in->op = TOP_CONST;
        in->out = (TapeReg)reg[nlive];
        owner[reg[nlive]] = nlive;
        t->tags[idx] = -1;
        idx++;
    }
    t->ncode = idx;
    t->nregs = nregs > 0 ? nregs : 1;
    for (int k = 0; k < noutputs; k++) {
        int q = outputs[k] >= 0 && outputs[k] < n ? live_pos(list, nlive, outputs[k]) : nlive;
        assert(reg[q] >= 0 && reg[q] < t->nregs && owner[reg[q]] == q);
        t->outputs[k] = (TapeReg)reg[q];
    }
    mem_free(owner);
    tape_annotate(t);
    mem_free(list);
    mem_free(opos);
    mem_free(last);
    mem_free(reg);
    return t;
}

int tape_fuse_kind(const TapeInstr *p, const TapeInstr *c)
{
    int ca = tape_op_arity((TapeOp)c->op), tpos = 0;
    if (c->a == p->out && c->imm_operand != 1)
        tpos = 1;
    else if (ca >= 2 && c->b == p->out && c->imm_operand != 2)
        tpos = 2;
    if (!tpos || (ca >= 2 && c->a == c->b))
        return 0;
    int pk = tape_op_arity((TapeOp)p->op) == 2 ? p->imm_operand : 0;
    int ck = ca == 2 && c->imm_operand != 0;
#define PAIR(index, P, par, C, car)                                          \
    if (p->op == TOP_##P && c->op == TOP_##C && (car == 2 || tpos == 1))     \
        return TAPE_FUSE_CODE(index, pk, tpos, ck);
    TAPE_FUSED_PAIRS(PAIR)
#undef PAIR
    return 0;
}

/* The interpreter's annotations (TapeInstr.imm_operand, run),
 * from the code alone: a scan that knows, for each register, the
 * instruction whose value it holds. */
void tape_annotate(Tape *t)
{
    int *writer = mem_alloc(((size_t)t->nregs + 1) * sizeof *writer);
    int *reads = mem_alloc(((size_t)t->ncode + 1) * sizeof *reads);
    int *reader = mem_alloc(((size_t)t->ncode + 1) * sizeof *reader);
    for (int r = 0; r < t->nregs; r++)
        writer[r] = -1;
    for (int k = 0; k < t->ncode; k++) {
        TapeInstr *in = &t->code[k];
        int ar = tape_op_arity((TapeOp)in->op);
        TapeReg ops[3] = { in->a, in->b, in->c };
        int w[3] = { -1, -1, -1 };
        for (int j = 0; j < ar; j++)
            w[j] = ops[j] < (TapeReg)t->nregs ? writer[ops[j]] : -1;
        bool ka = ar == 2 && w[0] >= 0 && t->code[w[0]].op == TOP_CONST;
        bool kb = ar == 2 && w[1] >= 0 && t->code[w[1]].op == TOP_CONST;
        in->imm_operand = (uint8_t)(ka != kb ? (ka ? 1 : 2) : 0);
        in->run = (uint16_t)(TAPE_RUN_OP + in->op);
        if (in->imm_operand)
            in->imm = t->code[w[in->imm_operand - 1]].imm;
        for (int j = 0; j < ar; j++)
            if (in->imm_operand != j + 1 && w[j] >= 0) {
                reads[w[j]]++;
                reader[w[j]] = k;
            }
        if (in->out < (TapeReg)t->nregs)
            writer[in->out] = k;
    }
    for (int k = 0; k < t->noutputs; k++)
        if (t->outputs[k] < (TapeReg)t->nregs && writer[t->outputs[k]] >= 0)
            reads[writer[t->outputs[k]]] += 2;   /* never fused away */
    for (int k = 0; k < t->ncode; k++) {
        TapeInstr *in = &t->code[k];
        if (in->op == TOP_CONST) {
            if (reads[k] == 0)
                in->run = TAPE_RUN_SKIP;
            continue;
        }
        /* a pair: k's value is read once, by k + 1 */
        int kind = k + 1 < t->ncode && reads[k] == 1 && reader[k] == k + 1
                   ? tape_fuse_kind(in, &t->code[k + 1]) : 0;
        if (kind) {
            in->run = (uint16_t)(TAPE_RUN_PAIR + kind - 1);
            k++;                         /* the consumer keeps its own run */
        }
    }
    mem_free(writer);
    mem_free(reads);
    mem_free(reader);
}

Tape *tape_compile(const TapeBuilder *b, const TNode *outputs, int noutputs, Arena *arena)
{
    return tape_compile_checked(b, outputs, noutputs, arena, NULL);
}

char *tape_disassemble(const Tape *t, Arena *arena)
{
    size_t cap = 64 + (size_t)(t->ncode + t->noutputs) * 64, len = 0;
    char *buf = mem_alloc(cap);
    for (int k = 0; k < t->ncode; k++) {
        const TapeInstr *in = &t->code[k];
        int ar = tape_op_arity((TapeOp)in->op);
        len += (size_t)snprintf(buf + len, cap - len, "r%u = %s", (unsigned)in->out,
                                tape_op_name((TapeOp)in->op));
        if (in->op == TOP_CONST)
            len += (size_t)snprintf(buf + len, cap - len, " %.9g", (double)in->imm);
        TapeReg ops[3] = { in->a, in->b, in->c };
        for (int j = 0; j < ar; j++)
            len += (size_t)snprintf(buf + len, cap - len, " r%u", (unsigned)ops[j]);
        len += (size_t)snprintf(buf + len, cap - len, "\n");
    }
    for (int k = 0; k < t->noutputs; k++)
        len += (size_t)snprintf(buf + len, cap - len, "out%d = r%u\n", k, (unsigned)t->outputs[k]);
    char *s = arena_strdup(arena, buf);
    mem_free(buf);
    return s;
}

/* ---- point evaluation ------------------------------------------------------ */

struct TapeScratch {
    int nregs;
    float *regs;                         /* nregs rows of TAPE_BATCH */
    float *dual;                         /* tape_eval_grad: 4 rows per register, on first use */
    double *dregs;                       /* tape_eval_double: nregs rows, on first use */
    void *prune;                         /* tape_prune's work space, prune_bytes of it */
    size_t prune_bytes;
};

TapeScratch *tape_scratch_new(const Tape *t)
{
    TapeScratch *s = mem_alloc(sizeof *s);
    s->nregs = t->nregs;
    s->regs = mem_alloc_lines((size_t)t->nregs * TAPE_BATCH * sizeof *s->regs);
    return s;
}

/* A scratch made for a smaller tape grows to fit this one. */
static void scratch_fit(const Tape *t, TapeScratch *s)
{
    assert(t->nregs >= 1 && t->nregs <= TAPE_MAX_REGS && t->ncode >= 0);
    if (t->nregs <= s->nregs)
        return;
    mem_free(s->regs);
    mem_free(s->dual);
    mem_free(s->dregs);
    s->dual = NULL;
    s->dregs = NULL;
    s->nregs = t->nregs;
    s->regs = mem_alloc_lines((size_t)t->nregs * TAPE_BATCH * sizeof *s->regs);
}

void tape_scratch_free(TapeScratch *s)
{
    if (!s)
        return;
    mem_free(s->regs);
    mem_free(s->dual);
    mem_free(s->dregs);
    mem_free(s->prune);
    mem_free(s);
}

void tape_eval(const Tape *t, TapeScratch *s, const float *x, const float *y,
               const float *z, int n, float *const *out)
{
    scratch_fit(t, s);
    for (int base = 0; base < n; base += TAPE_BATCH) {
        int m = n - base < TAPE_BATCH ? n - base : TAPE_BATCH;
        opf_run(t, s->regs, x + base, y + base, z + base, m);
        for (int k = 0; k < t->noutputs; k++)
            if (out && out[k]) {
                assert(t->outputs[k] < (TapeReg)t->nregs);
                memcpy(out[k] + base, s->regs + (size_t)t->outputs[k] * TAPE_BATCH,
                       (size_t)m * sizeof(float));
            }
    }
}

float tape_eval1(const Tape *t, TapeScratch *s, float x, float y, float z)
{
    scratch_fit(t, s);
    opf_run(t, s->regs, &x, &y, &z, 1);
    return t->noutputs > 0 ? s->regs[(size_t)t->outputs[0] * TAPE_BATCH] : 0.0f;
}

void tape_eval_double(const Tape *t, TapeScratch *s, const double *x, const double *y,
                      const double *z, int n, double *const *out)
{
    assert(t->nregs >= 1 && t->nregs <= TAPE_MAX_REGS);
    double *regs;
    if (s) {
        scratch_fit(t, s);
        if (!s->dregs)
            s->dregs = mem_alloc_lines((size_t)s->nregs * TAPE_BATCH * sizeof *s->dregs);
        regs = s->dregs;
    } else {
        regs = mem_alloc((size_t)t->nregs * TAPE_BATCH * sizeof *regs);
    }
    for (int base = 0; base < n; base += TAPE_BATCH) {
        int m = n - base < TAPE_BATCH ? n - base : TAPE_BATCH;
        opd_run(t, regs, x + base, y + base, z + base, m);
        for (int k = 0; k < t->noutputs; k++)
            if (out && out[k])
                memcpy(out[k] + base, regs + (size_t)t->outputs[k] * TAPE_BATCH,
                       (size_t)m * sizeof(double));
    }
    if (!s)
        mem_free(regs);
}

/* ---- gradients by dual numbers ---------------------------------------------- */

/* d * g, with 0 when g is 0 (so an infinite partial derivative times a
 * constant operand is 0, not NaN). */
static inline float dprod(float d, float g) { return g == 0 ? 0.0f : d * g; }

/* One op's value (the evaluator's own) and its partial derivatives.
 * Always inlined: dual_lanes calls it with a constant op. */
__attribute__((always_inline)) static inline float dual_partials(TapeOp op, float a, float b,
                                                                 float c, float d[3])
{
    float v = opf_apply(op, a, b, c);
    d[0] = d[1] = d[2] = 0.0f;
    const float ln2 = 0.693147181f;
    switch (op) {
    case TOP_NEG: d[0] = -1; break;
    case TOP_ABS: d[0] = a < 0 ? -1.0f : 1.0f; break;
    case TOP_SQRT: d[0] = 0.5f / v; break;
    case TOP_INVSQRT: d[0] = -0.5f * v / a; break;
    case TOP_SQUARE: d[0] = 2 * a; break;
    case TOP_SIN: d[0] = opf_cos(a); break;
    case TOP_COS: d[0] = -opf_sin(a); break;
    case TOP_TAN: d[0] = 1 + v * v; break;
    case TOP_ASIN: d[0] = 1 / opf_sqrt(1 - a * a); break;
    case TOP_ACOS: d[0] = -1 / opf_sqrt(1 - a * a); break;
    case TOP_ATAN: d[0] = 1 / (1 + a * a); break;
    case TOP_EXP: d[0] = v; break;
    case TOP_LOG: d[0] = 1 / a; break;
    case TOP_EXP2: d[0] = v * ln2; break;
    case TOP_LOG2: d[0] = 1 / (a * ln2); break;
    case TOP_FRACT: d[0] = 1; break;
    case TOP_ADD: d[0] = 1; d[1] = 1; break;
    case TOP_SUB: d[0] = 1; d[1] = -1; break;
    case TOP_MUL: d[0] = b; d[1] = a; break;
    case TOP_DIV: d[0] = 1 / b; d[1] = -v / b; break;
    /* (selects, not a store at a chosen index: the lane loop vectorises) */
    case TOP_MIN: d[0] = b < a ? 0.0f : 1.0f; d[1] = b < a ? 1.0f : 0.0f; break;
    case TOP_MAX: d[0] = a < b ? 0.0f : 1.0f; d[1] = a < b ? 1.0f : 0.0f; break;
    case TOP_POW:
        d[0] = b == 0 ? 0.0f : b * opf_pow(a, b - 1);
        d[1] = a > 0 ? v * opf_log(a) : 0.0f;
        break;
    case TOP_ATAN2: { float r2 = a * a + b * b; d[0] = b / r2; d[1] = -a / r2; } break;
    case TOP_MOD: d[0] = 1; d[1] = -opf_floor(a / b); break;
    case TOP_SELECT: d[1] = a != 0 ? 1.0f : 0.0f; d[2] = a != 0 ? 0.0f : 1.0f; break;
    case TOP_CLAMP: {
        float m = opf_max(a, b);
        bool to_c = c < m, to_b = !to_c && a < b;
        d[0] = to_c || to_b ? 0.0f : 1.0f;
        d[1] = to_b ? 1.0f : 0.0f;
        d[2] = to_c ? 1.0f : 0.0f;
    } break;
    case TOP_MIX: d[0] = 1 - c; d[1] = c; d[2] = b - a; break;
    case TOP_FMA_UNUSED: d[0] = b; d[1] = a; d[2] = 1; break;
    default: break;                      /* piecewise constant: 0 */
    }
    return v;
}

/* One instruction over m lanes: value and gradient rows o[0..3] from the
 * operands' rows A, B, C (value, d/dx, d/dy, d/dz).  Inlined with a
 * constant op and arity, so each op gets a loop of its own. */
/* One op over m lanes: value and gradient rows out, operands' rows in.
 * The result rows are never an operand's (the register allocator's rule),
 * so the pointers are restrict and the loop vectorises; the sums are
 * those of the scalar form, in its order. */
__attribute__((always_inline)) static inline void dual_lanes(
    TapeOp op, int ar, float *restrict o0, float *restrict o1, float *restrict o2,
    float *restrict o3, const float *restrict a0, const float *restrict a1,
    const float *restrict a2, const float *restrict a3, const float *restrict b0,
    const float *restrict b1, const float *restrict b2, const float *restrict b3,
    const float *restrict c0, const float *restrict c1, const float *restrict c2,
    const float *restrict c3, int m)
{
    for (int i = 0; i < m; i++) {
        float d[3];
        float r = dual_partials(op, a0[i], ar > 1 ? b0[i] : 0.0f, ar > 2 ? c0[i] : 0.0f, d);
        float gx = 0, gy = 0, gz = 0;
        gx += dprod(d[0], a1[i]);
        gy += dprod(d[0], a2[i]);
        gz += dprod(d[0], a3[i]);
        if (ar > 1) {
            gx += dprod(d[1], b1[i]);
            gy += dprod(d[1], b2[i]);
            gz += dprod(d[1], b3[i]);
        }
        if (ar > 2) {
            gx += dprod(d[2], c1[i]);
            gy += dprod(d[2], c2[i]);
            gz += dprod(d[2], c3[i]);
        }
        o0[i] = r;
        o1[i] = gx;
        o2[i] = gy;
        o3[i] = gz;
    }
}

/* tape_eval_grad's work, cloned per instruction set (a static function:
 * clang resolves the clones of an external one only within its file). */
SDFC_CLONES
static void eval_grad(const Tape *t, TapeScratch *s, const float *x, const float *y,
                      const float *z, int n, float *value, float *gx, float *gy, float *gz)
{
    scratch_fit(t, s);
    if (!s->dual)
        s->dual = mem_alloc_lines((size_t)s->nregs * 4 * TAPE_BATCH * sizeof *s->dual);
#define DROW(r, k) (s->dual + ((size_t)(r) * 4 + (k)) * TAPE_BATCH)
    for (int base = 0; base < n; base += TAPE_BATCH) {
        int m = n - base < TAPE_BATCH ? n - base : TAPE_BATCH;
        /* the lanes to a whole vector (TAPE_BATCH is a multiple of 16): no
         * loop ends in a scalar tail; the lanes past m start at 0 */
        int mv = m, mw = (m + 15) & ~15;
        m = mw;
        for (int k = 0; k < t->ncode; k++) {
            const TapeInstr *in = &t->code[k];
            TapeOp op = (TapeOp)in->op;
            assert(op < TOP_COUNT && in->out < (TapeReg)t->nregs);
            float *o[4] = { DROW(in->out, 0), DROW(in->out, 1), DROW(in->out, 2), DROW(in->out, 3) };
            if (op <= TOP_Z) {
                const float *src = op == TOP_X ? x + base : op == TOP_Y ? y + base : z + base;
                for (int i = 0; i < m; i++) {
                    o[0][i] = op == TOP_CONST || op == TOP_TIME ? in->imm : i < mv ? src[i] : 0.0f;
                    for (int j = 0; j < 3; j++)
                        o[1 + j][i] = (int)op == TOP_X + j ? 1.0f : 0.0f;
                }
                continue;
            }
            int ar = tape_op_arity(op);
            TapeReg regs[3] = { in->a, in->b, in->c };
            for (int j = 0; j < ar; j++)
                assert(regs[j] < (TapeReg)t->nregs && regs[j] != in->out);
            const float *A[4], *B[4], *C[4];
            for (int q = 0; q < 4; q++) {
                A[q] = DROW(regs[0], q);
                B[q] = DROW(ar > 1 ? regs[1] : regs[0], q);
                C[q] = DROW(ar > 2 ? regs[2] : regs[0], q);
            }
            switch (op) {
#define DCASE0(OP)
#define DLANES(OP, ar)                                                      \
    dual_lanes(OP, ar, o[0], o[1], o[2], o[3], A[0], A[1], A[2], A[3], B[0], B[1], B[2], B[3], \
               C[0], C[1], C[2], C[3], m)
#define DCASE1(OP) case OP: DLANES(OP, 1); break;
#define DCASE2(OP) case OP: DLANES(OP, 2); break;
#define DCASE3(OP) case OP: DLANES(OP, 3); break;
#define DCASE(NAME, name, arity) DCASE##arity(TOP_##NAME)
            TAPE_OPS(DCASE)
#undef DCASE
#undef DCASE0
#undef DCASE1
#undef DCASE2
#undef DCASE3
#undef DLANES
            case TOP_CONST: case TOP_TIME: case TOP_X: case TOP_Y: case TOP_Z: case TOP_COUNT:
                break;
            }
        }
        int out = t->noutputs > 0 ? t->outputs[0] : 0;
        float *dst[4] = { value, gx, gy, gz };
        for (int c = 0; c < 4; c++)
            if (dst[c] && t->noutputs > 0)
                memcpy(dst[c] + base, DROW(out, c), (size_t)mv * sizeof(float));
    }
#undef DROW
}

void tape_eval_grad(const Tape *t, TapeScratch *s, const float *x, const float *y,
                    const float *z, int n, float *value, float *gx, float *gy, float *gz)
{
    eval_grad(t, s, x, y, z, n, value, gx, gy, gz);
}

/* ---- interval evaluation ------------------------------------------------- */

static const float INF = __builtin_inff();
static const Interval IV_ALL = { -__builtin_inff(), __builtin_inff() };
static const Interval IV_BOOL = { 0.0f, 1.0f };

static Interval iv(float lo, float hi) { Interval r = { lo, hi }; return r; }
static float fmin2(float a, float b) { return a < b ? a : b; }
static float fmax2(float a, float b) { return a > b ? a : b; }
static Interval hull(Interval a, Interval b) { return iv(fmin2(a.lo, b.lo), fmax2(a.hi, b.hi)); }
static bool iv_has(Interval a, float v) { return a.lo <= v && v <= a.hi; }

/* Two ulps outward: libm's float functions and sdfc's (src/tape_math.h,
 * tests/unit/test_tape_math.c) are within an ulp but not exactly
 * monotonic. */
static Interval widen(Interval a)
{
    for (int i = 0; i < 2; i++) {
        a.lo = nextafterf(a.lo, -INF);
        a.hi = nextafterf(a.hi, INF);
    }
    return a;
}

/* An increasing function from libm (or src/tape_math.h) on [lo, hi]. */
static Interval increasing(float (*f)(float), Interval a)
{
    return widen(iv(f(a.lo), f(a.hi)));
}

static float lf_atan(float a) { return opf_atan(a); }
static float lf_tan(float a) { return opf_tan(a); }
static float lf_asin(float a) { return opf_asin(a); }
static float lf_acos(float a) { return opf_acos(a); }
static float lf_exp(float a) { return opf_exp(a); }
static float lf_exp2(float a) { return opf_exp2(a); }
static float lf_log(float a) { return opf_log(a); }
static float lf_log2(float a) { return opf_log2(a); }

/* sin over [lo, hi] + phase (phase 0: sin, pi/2: cos), extrema located in
 * double with a margin so a critical point near an end is not missed. */
static Interval iv_sinus(Interval a, double phase, bool is_cos)
{
    if (!(a.hi - a.lo < 6.0f) || fabs(a.lo) > 1e5f || fabs(a.hi) > 1e5f)
        return iv(-1.0f, 1.0f);
    const double twopi = 6.283185307179586, halfpi = 1.5707963267948966, m = 1e-6;
    double lo = (double)a.lo + phase, hi = (double)a.hi + phase;
    float v0 = is_cos ? opf_cos(a.lo) : opf_sin(a.lo);
    float v1 = is_cos ? opf_cos(a.hi) : opf_sin(a.hi);
    Interval r = widen(iv(fmin2(v0, v1), fmax2(v0, v1)));
    /* maxima of sin at pi/2 + 2 pi k, minima at -pi/2 + 2 pi k */
    double kmax = ceil((lo - m - halfpi) / twopi);
    if (halfpi + twopi * kmax <= hi + m)
        r.hi = 1.0f;
    double kmin = ceil((lo - m + halfpi) / twopi);
    if (-halfpi + twopi * kmin <= hi + m)
        r.lo = -1.0f;
    r.lo = fmax2(r.lo, -1.0f);
    r.hi = fmin2(r.hi, 1.0f);
    return r;
}

static Interval iv_tan(Interval a)
{
    if (!(a.hi - a.lo < 3.0f) || fabs(a.lo) > 1e5f || fabs(a.hi) > 1e5f)
        return IV_ALL;
    const double pi = 3.141592653589793, halfpi = 1.5707963267948966, m = 1e-6;
    double k = ceil(((double)a.lo - m - halfpi) / pi);
    if (halfpi + pi * k <= (double)a.hi + m)
        return IV_ALL;                   /* a pole inside */
    return increasing(lf_tan, a);
}

static Interval iv_square(Interval a)
{
    float l = a.lo * a.lo, h = a.hi * a.hi;
    if (a.lo >= 0)
        return iv(l, h);
    if (a.hi <= 0)
        return iv(h, l);
    return iv(0.0f, fmax2(l, h));
}

static float mul0(float a, float b)     /* corner product: 0 * inf = 0 */
{
    return a == 0 || b == 0 ? 0.0f : a * b;
}

static Interval iv_mul(Interval a, Interval b)
{
    float p[4] = { mul0(a.lo, b.lo), mul0(a.lo, b.hi), mul0(a.hi, b.lo), mul0(a.hi, b.hi) };
    Interval r = iv(p[0], p[0]);
    for (int i = 1; i < 4; i++)
        r = hull(r, iv(p[i], p[i]));
    return r;
}

static Interval iv_div(Interval a, Interval b)
{
    if (b.lo <= 0 && b.hi >= 0)
        return IV_ALL;
    float p[4] = { a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi };
    Interval r = iv(p[0], p[0]);
    for (int i = 1; i < 4; i++) {
        if (p[i] != p[i])
            return IV_ALL;
        r = hull(r, iv(p[i], p[i]));
    }
    return r;
}

static Interval iv_min(Interval a, Interval b) { return iv(fmin2(a.lo, b.lo), fmin2(a.hi, b.hi)); }
static Interval iv_max(Interval a, Interval b) { return iv(fmax2(a.lo, b.lo), fmax2(a.hi, b.hi)); }
static Interval iv_add(Interval a, Interval b) { return iv(a.lo + b.lo, a.hi + b.hi); }
static Interval iv_sub(Interval a, Interval b) { return iv(a.lo - b.hi, a.hi - b.lo); }
static Interval iv_floor(Interval a) { return iv(opf_floor(a.lo), opf_floor(a.hi)); }

static Interval iv_pow(Interval a, Interval b)
{
    float cand[5];
    int nc = 0;
    if (b.lo == b.hi && opf_floor(b.lo) == b.lo && fabs(b.lo) < 1e7f) {
        /* integer exponent: any sign of base */
        float e = b.lo;
        if (e < 0 && a.lo <= 0 && a.hi >= 0)
            return IV_ALL;
        cand[nc++] = opf_pow(a.lo, e);
        cand[nc++] = opf_pow(a.hi, e);
        if (a.lo < 0 && a.hi > 0)
            cand[nc++] = opf_pow(0.0f, e);
    } else {
        if (a.lo < 0)
            return IV_ALL;               /* negative base: NaN or sign flips */
        cand[nc++] = opf_pow(a.lo, b.lo);
        cand[nc++] = opf_pow(a.lo, b.hi);
        cand[nc++] = opf_pow(a.hi, b.lo);
        cand[nc++] = opf_pow(a.hi, b.hi);
        if (a.lo <= 1 && a.hi >= 1)
            cand[nc++] = 1.0f;
    }
    Interval r = iv(INF, -INF);
    for (int i = 0; i < nc; i++) {
        if (cand[i] != cand[i])
            return IV_ALL;
        r = hull(r, iv(cand[i], cand[i]));
    }
    r = widen(r);
    if (a.lo >= 0 || (b.lo == b.hi && fmod((double)b.lo, 2.0) == 0))
        r.lo = fmax2(r.lo, 0.0f);
    return r;
}

/* atan2(y = a, x = b): the angle range of a box is spanned by its corners
 * unless the box holds the origin or crosses the cut along -x. */
static Interval iv_atan2(Interval a, Interval b)
{
    const float pi = 3.14159274f;        /* float(pi) rounds up: encloses atan2f */
    if (b.lo <= 0 && iv_has(a, 0.0f))
        return widen(iv(-pi, pi));
    float c[4] = { opf_atan2(a.lo, b.lo), opf_atan2(a.lo, b.hi),
                   opf_atan2(a.hi, b.lo), opf_atan2(a.hi, b.hi) };
    Interval r = iv(c[0], c[0]);
    for (int i = 1; i < 4; i++) {
        if (c[i] != c[i])
            return widen(iv(-pi, pi));
        r = hull(r, iv(c[i], c[i]));
    }
    return widen(r);
}

static Interval iv_mod(Interval a, Interval b)
{
    if (b.lo == b.hi && b.lo != 0 && a.lo == a.lo && a.hi == a.hi) {
        float q0 = opf_floor(a.lo / b.lo), q1 = opf_floor(a.hi / b.lo);
        if (q0 == q1 && fabs(q0) < 1e7f) {  /* one period: monotone in a */
            float r0 = opf_mod(a.lo, b.lo), r1 = opf_mod(a.hi, b.lo);
            return iv(r0, r1);           /* increasing in a for either sign of b */
        }
    }
    if (b.lo <= 0 && b.hi >= 0)
        return IV_ALL;
    /* The composition of the enclosures encloses the float computation
     * itself; |a - b floor(a/b)| < |b| (up to the rounding of the quotient
     * and the product, the slack) tightens it. */
    Interval comp = iv_sub(a, iv_mul(b, iv_floor(iv_div(a, b))));
    float big = fmax2(fabs(b.lo), fabs(b.hi));
    float slack = 4.0f * fmax2(fabs(a.lo), fabs(a.hi)) * 6e-8f + big * 1e-6f;
    Interval lim = b.lo > 0 ? iv(-slack, big + slack) : iv(-big - slack, slack);
    if (comp.lo != comp.lo || comp.hi != comp.hi)
        return lim;
    Interval r = iv(fmax2(lim.lo, comp.lo), fmin2(lim.hi, comp.hi));
    return r.lo <= r.hi ? r : lim;
}

/* mix(a, b, t) = a + (b - a) t.  For t in [t0, t1] within [0, 1] the exact
 * value a (1 - t) + b t grows with a and with b, and is linear in t, so its
 * range over the boxes is spanned by (a.lo, b.lo) and (a.hi, b.hi) at t0
 * and t1 (worked out in double).  The float value is within 7.02 M u of the
 * exact one (M the largest |a|, |b|, u = 2^-24: the rounding of b - a, of
 * the product and of the sum), so the range is widened by M 2^-21 and two
 * ulps.  This keeps a smooth union or subtraction far from its shapes as
 * tight as a min or a max; the composition alone is as wide as the box. */
static Interval iv_mix(Interval a, Interval b, Interval t)
{
    Interval r = iv_add(a, iv_mul(iv_sub(b, a), t));
    if (!(t.lo >= 0 && t.hi <= 1))
        return r;
    float m = fmax2(fmax2(fabs(a.lo), fabs(a.hi)), fmax2(fabs(b.lo), fabs(b.hi)));
    if (!(m < 1e37f))
        return r;                        /* b - a may overflow (or NaN/inf ends) */
    double t0 = t.lo, t1 = t.hi, pad = (double)m * 0x1p-21;
    double l0 = a.lo * (1 - t0) + (double)b.lo * t0, l1 = a.lo * (1 - t1) + (double)b.lo * t1;
    double h0 = a.hi * (1 - t0) + (double)b.hi * t0, h1 = a.hi * (1 - t1) + (double)b.hi * t1;
    Interval e = widen(iv((float)(fmin(l0, l1) - pad), (float)(fmax(h0, h1) + pad)));
    Interval c = iv(fmax2(r.lo, e.lo), fmin2(r.hi, e.hi));
    return c.lo <= c.hi ? c : e;
}

/* Truth of an interval: 1 surely non-zero, 0 surely zero, -1 unknown. */
static int truth(Interval a)
{
    if (a.lo == 0 && a.hi == 0)
        return 0;
    if (!iv_has(a, 0.0f))
        return 1;
    return -1;
}

static Interval iv_truth(int t) { return t < 0 ? IV_BOOL : iv((float)t, (float)t); }

static Interval iv_less(Interval a, Interval b, bool or_equal)
{
    if (or_equal ? a.hi <= b.lo : a.hi < b.lo)
        return iv(1.0f, 1.0f);
    if (or_equal ? a.lo > b.hi : a.lo >= b.hi)
        return iv(0.0f, 0.0f);
    return IV_BOOL;
}

static Interval iv_eq(Interval a, Interval b)
{
    if (a.lo == a.hi && b.lo == b.hi && a.lo == b.lo)
        return iv(1.0f, 1.0f);
    if (a.hi < b.lo || b.hi < a.lo)
        return iv(0.0f, 0.0f);
    return IV_BOOL;
}

static Interval iv_not(Interval a)
{
    int t = truth(a);
    return iv_truth(t < 0 ? -1 : !t);
}

static Interval iv_apply(TapeOp op, Interval a, Interval b, Interval c)
{
    switch (op) {
    case TOP_CONST: case TOP_TIME: case TOP_X: case TOP_Y: case TOP_Z: case TOP_COUNT:
        return IV_ALL;
    case TOP_NEG: return iv(-a.hi, -a.lo);
    case TOP_ABS:
        if (a.lo >= 0) return a;
        if (a.hi <= 0) return iv(-a.hi, -a.lo);
        return iv(0.0f, fmax2(-a.lo, a.hi));
    case TOP_SQRT:
        if (a.hi < 0) return IV_ALL;     /* NaN everywhere */
        return iv(opf_sqrt(fmax2(a.lo, 0.0f)), opf_sqrt(a.hi));
    case TOP_INVSQRT:
        if (a.lo <= 0) return IV_ALL;
        return iv(opf_invsqrt(a.hi), opf_invsqrt(a.lo));
    case TOP_SQUARE: return iv_square(a);
    case TOP_SIN: return iv_sinus(a, 0.0, false);
    case TOP_COS: return iv_sinus(a, 1.5707963267948966, true);
    case TOP_TAN: return iv_tan(a);
    case TOP_ASIN:
        if (a.hi < -1 || a.lo > 1) return IV_ALL;
        return increasing(lf_asin, iv(fmax2(a.lo, -1.0f), fmin2(a.hi, 1.0f)));
    case TOP_ACOS: {
        if (a.hi < -1 || a.lo > 1) return IV_ALL;
        Interval r = widen(iv(lf_acos(fmin2(a.hi, 1.0f)), lf_acos(fmax2(a.lo, -1.0f))));
        return iv(fmax2(r.lo, 0.0f), r.hi);
    }
    case TOP_ATAN: return increasing(lf_atan, a);
    case TOP_EXP: { Interval r = increasing(lf_exp, a); return iv(fmax2(r.lo, 0.0f), r.hi); }
    case TOP_EXP2: { Interval r = increasing(lf_exp2, a); return iv(fmax2(r.lo, 0.0f), r.hi); }
    case TOP_LOG:
        if (a.hi < 0) return IV_ALL;
        return widen(iv(a.lo <= 0 ? -INF : lf_log(a.lo), lf_log(a.hi)));
    case TOP_LOG2:
        if (a.hi < 0) return IV_ALL;
        return widen(iv(a.lo <= 0 ? -INF : lf_log2(a.lo), lf_log2(a.hi)));
    case TOP_FLOOR: return iv_floor(a);
    case TOP_CEIL: return iv(opf_ceil(a.lo), opf_ceil(a.hi));
    case TOP_ROUND: return iv(opf_round(a.lo), opf_round(a.hi));
    case TOP_FRACT:
        if (opf_floor(a.lo) == opf_floor(a.hi) && fabs(a.lo) < 1e7f)
            return iv(opf_fract(a.lo), opf_fract(a.hi));
        return iv(0.0f, 1.0f);
    case TOP_SIGN: return iv(opf_sign(a.lo), opf_sign(a.hi));
    case TOP_NOT: return iv_not(a);
    case TOP_ADD: return iv_add(a, b);
    case TOP_SUB: return iv_sub(a, b);
    case TOP_MUL: return iv_mul(a, b);
    case TOP_DIV: return iv_div(a, b);
    case TOP_MIN: return iv_min(a, b);
    case TOP_MAX: return iv_max(a, b);
    case TOP_POW: return iv_pow(a, b);
    case TOP_ATAN2: return iv_atan2(a, b);
    case TOP_MOD: return iv_mod(a, b);
    case TOP_STEP: { Interval l = iv_less(b, a, false); return iv(1.0f - l.hi, 1.0f - l.lo); }
    case TOP_LT: return iv_less(a, b, false);
    case TOP_LE: return iv_less(a, b, true);
    case TOP_GT: return iv_less(b, a, false);
    case TOP_GE: return iv_less(b, a, true);
    case TOP_EQ: return iv_eq(a, b);
    case TOP_NE: { Interval e = iv_eq(a, b); return iv(1.0f - e.hi, 1.0f - e.lo); }
    case TOP_AND: {
        int ta = truth(a), tbv = truth(b);
        if (ta == 0 || tbv == 0) return iv(0.0f, 0.0f);
        return iv_truth(ta == 1 && tbv == 1 ? 1 : -1);
    }
    case TOP_OR: {
        int ta = truth(a), tbv = truth(b);
        if (ta == 1 || tbv == 1) return iv(1.0f, 1.0f);
        return iv_truth(ta == 0 && tbv == 0 ? 0 : -1);
    }
    case TOP_SELECT: {
        int tc = truth(a);
        return tc == 1 ? b : tc == 0 ? c : hull(b, c);
    }
    case TOP_CLAMP: return iv_min(iv_max(a, b), c);
    case TOP_MIX: return iv_mix(a, b, c);
    case TOP_FMA_UNUSED: return iv_add(iv_mul(a, b), c);
    }
    return IV_ALL;
}

/* An enclosure made NaN-free: a NaN end is unbounded, and an empty
 * (reversed) one is everything. */
static Interval iv_clean(Interval r)
{
    float lo = r.lo == r.lo ? r.lo : -INF, hi = r.hi == r.hi ? r.hi : INF;
    bool empty = lo > hi;                /* (selects: tape_prune's loop runs it every op) */
    return iv(empty ? -INF : lo, empty ? INF : hi);
}

void tape_eval_interval(const Tape *t, Interval x, Interval y, Interval z, Interval *out)
{
    Interval regs_small[64];
    assert(t->nregs >= 1 && t->nregs <= TAPE_MAX_REGS);
    Interval *regs = t->nregs <= 64 ? regs_small : mem_alloc((size_t)t->nregs * sizeof *regs);
    for (int k = 0; k < t->ncode; k++) {
        const TapeInstr *in = &t->code[k];
        assert(in->op < TOP_COUNT && in->out < (TapeReg)t->nregs);
        Interval r;
        switch ((TapeOp)in->op) {
        case TOP_CONST: r = iv(in->imm, in->imm); break;
        case TOP_TIME: r = IV_ALL; break;           /* every time: bounds that hold for all */
        case TOP_X: r = x; break;
        case TOP_Y: r = y; break;
        case TOP_Z: r = z; break;
        default: {
            int ar = tape_op_arity((TapeOp)in->op);
            assert(in->a < (TapeReg)t->nregs && (ar < 2 || in->b < (TapeReg)t->nregs) &&
                   (ar < 3 || in->c < (TapeReg)t->nregs));
            Interval a = regs[in->a];
            Interval b = ar >= 2 ? regs[in->b] : IV_ALL;
            Interval c = ar >= 3 ? regs[in->c] : IV_ALL;
            r = iv_apply((TapeOp)in->op, a, b, c);
        }
        }
        regs[in->out] = iv_clean(r);
    }
    for (int k = 0; k < t->noutputs; k++) {
        assert(t->outputs[k] < (TapeReg)t->nregs);
        out[k] = regs[t->outputs[k]];
    }
    if (regs != regs_small)
        mem_free(regs);
}

/* ---- bounds by subdivision ----------------------------------------------- */

/* The hull of the cells an exhaustive octree walk would keep (a cell is
 * dropped when output 0 is surely > 0 on it, kept whole when it is surely
 * <= 0 or at the depth limit) is found one extreme at a time, by branch and
 * bound: the lowest x, say, visits the lower half of every cell first and
 * skips any cell that cannot beat the best found so far.  An unbounded set
 * (a plane) then costs a few paths down the tree, not every cell along it. */
typedef struct BoundsWalk {
    const Tape *t;
    Interval *out;                       /* noutputs scratch */
    int axis;
    bool upper;                          /* looking for the highest coordinate */
    bool found;
    float best;
} BoundsWalk;

static void bounds_extreme(BoundsWalk *w, const float lo[3], const float hi[3], int depth)
{
    if (w->found && (w->upper ? hi[w->axis] <= w->best : lo[w->axis] >= w->best))
        return;                          /* cannot improve the extreme */
    tape_eval_interval(w->t, iv(lo[0], hi[0]), iv(lo[1], hi[1]), iv(lo[2], hi[2]), w->out);
    Interval d = w->out[0];
    if (d.lo > 0)
        return;                          /* no point of the cell is inside */
    if (depth <= 0 || d.hi <= 0) {
        w->best = w->upper ? hi[w->axis] : lo[w->axis];
        w->found = true;
        return;
    }
    float mid[3];
    for (int i = 0; i < 3; i++)
        mid[i] = lo[i] + (hi[i] - lo[i]) * 0.5f;
    for (int k = 0; k < 8; k++) {
        float clo[3], chi[3];
        for (int i = 0; i < 3; i++) {
            bool up = (k >> i) & 1;
            if (i == w->axis && w->upper)
                up = !up;                /* the promising half first */
            clo[i] = up ? mid[i] : lo[i];
            chi[i] = up ? hi[i] : mid[i];
        }
        bounds_extreme(w, clo, chi, depth - 1);
    }
}

bool tape_bounds(const Tape *t, const float lo[3], const float hi[3], int depth,
                 float out_lo[3], float out_hi[3])
{
    if (t->noutputs < 1)
        return false;
    BoundsWalk w = { .t = t };
    w.out = mem_alloc((size_t)t->noutputs * sizeof *w.out);
    bool found = true;
    for (int side = 0; side < 2 && found; side++)
        for (int axis = 0; axis < 3 && found; axis++) {
            w.axis = axis;
            w.upper = side == 1;
            w.found = false;
            bounds_extreme(&w, lo, hi, depth);
            found = w.found;
            (side ? out_hi : out_lo)[axis] = w.best;
        }
    mem_free(w.out);
    if (!found)
        for (int i = 0; i < 3; i++)
            out_lo[i] = out_hi[i] = 0.0f;
    return found;
}

/* ---- pruning over a box ---------------------------------------------------- */

/* The pruning pass needs more than tape_eval_interval: a min whose loser is
 * dropped must give the winner at every point of the box, NaN included, so
 * each register carries its enclosure of the non-NaN values and whether a
 * NaN is possible.  An op gives NaN from a NaN operand (most ops) or from
 * operands it cannot combine (the nan_* tests: inf - inf, 0 * inf, a square
 * root of a negative, ...); comparisons, min, max, select, sign, step and
 * pow can turn a NaN into a number, so their enclosure grows by that number. */
static bool has_inf(Interval a) { return a.lo == -INF || a.hi == INF; }
static bool nan_add(Interval a, Interval b)
{
    return (a.hi == INF && b.lo == -INF) || (a.lo == -INF && b.hi == INF);
}
static bool nan_sub(Interval a, Interval b)
{
    return (a.hi == INF && b.hi == INF) || (a.lo == -INF && b.lo == -INF);
}
static bool nan_mul(Interval a, Interval b)
{
    return (iv_has(a, 0.0f) && has_inf(b)) || (iv_has(b, 0.0f) && has_inf(a));
}
static bool nan_div(Interval a, Interval b)
{
    return (iv_has(a, 0.0f) && iv_has(b, 0.0f)) || (has_inf(a) && has_inf(b));
}

/* Whether op can give NaN from non-NaN operands in a, b, c. */
static bool nan_made(TapeOp op, Interval a, Interval b, Interval c)
{
    switch (op) {
    case TOP_SQRT: case TOP_INVSQRT: case TOP_LOG: case TOP_LOG2: return a.lo < 0;
    case TOP_SIN: case TOP_COS: case TOP_TAN: case TOP_FRACT: return has_inf(a);
    case TOP_ASIN: case TOP_ACOS: return a.lo < -1 || a.hi > 1;
    case TOP_ADD: return nan_add(a, b);
    case TOP_SUB: return nan_sub(a, b);
    case TOP_MUL: return nan_mul(a, b);
    case TOP_DIV: return nan_div(a, b);
    case TOP_POW: return a.lo < 0 && !(b.lo == b.hi && opf_floor(b.lo) == b.lo);
    case TOP_MOD: {                      /* a - b floor(a / b), op by op */
        Interval f = iv_floor(iv_div(a, b));
        return nan_div(a, b) || nan_mul(b, f) || nan_sub(a, iv_mul(b, f));
    }
    case TOP_MIX: {                      /* a + (b - a) c */
        Interval d = iv_sub(b, a);
        return nan_sub(b, a) || nan_mul(d, c) || nan_add(a, iv_mul(d, c));
    }
    case TOP_FMA_UNUSED: return nan_mul(a, b) || nan_add(iv_mul(a, b), c);
    default: return false;
    }
}

enum { TAKE_NONE, TAKE_A, TAKE_B, TAKE_C };

/* min (is_min) or max of a, b with NaN flags: the enclosure, *nan, and which
 * operand is the result everywhere in the box (TAKE_*).  min(a, b) is
 * b < a ? b : a, so it is a wherever either is NaN: a winning by its
 * enclosure wins at every point, b only when neither can be NaN. */
static inline __attribute__((always_inline)) Interval
nan_minmax(bool is_min, Interval a, Interval b, bool na, bool nb, bool *nan, int *take)
{
    bool a_wins = is_min ? a.hi < b.lo : b.hi < a.lo;
    bool b_wins = is_min ? b.hi < a.lo : a.hi < b.lo;
    *nan = na;
    if (a_wins) {
        *take = TAKE_A;
        return a;
    }
    if (b_wins && !na && !nb) {
        *take = TAKE_B;
        return b;
    }
    Interval r = iv_clean(is_min ? iv_min(a, b) : iv_max(a, b));
    return nb ? hull(r, a) : r;
}

/* One op over enclosures with NaN flags (n[0..2] for a, b, c): its
 * enclosure, *nan, and *take as nan_minmax's (select too). */
static Interval nan_apply(TapeOp op, Interval a, Interval b, Interval c, const bool n[3],
                          bool *nan, int *take)
{
    int ar = tape_op_arity(op);
    bool any = n[0] || (ar > 1 && n[1]) || (ar > 2 && n[2]);
    *take = TAKE_NONE;
    switch (op) {
    case TOP_MIN: case TOP_MAX:
        return nan_minmax(op == TOP_MIN, a, b, n[0], n[1], nan, take);
    case TOP_CLAMP: {                    /* min(max(a, b), c) */
        bool nm;
        int tk;
        Interval m = nan_minmax(false, a, b, n[0], n[1], &nm, &tk);
        return nan_minmax(true, m, c, nm, n[2], nan, &tk);
    }
    case TOP_SELECT: {                   /* a != 0 ? b : c; NaN != 0 */
        int t = truth(a);
        if (t == 0 && n[0])
            t = -1;
        if (t == 1) {
            *take = TAKE_B;
            *nan = n[1];
            return b;
        }
        if (t == 0) {
            *take = TAKE_C;
            *nan = n[2];
            return c;
        }
        *nan = n[1] || n[2];
        return hull(b, c);
    }
    default: break;
    }
    Interval r = iv_clean(iv_apply(op, a, b, c));
    *nan = any || nan_made(op, a, b, c);
    if (!any)
        return r;
    switch (op) {                        /* what a NaN operand turns into */
    case TOP_LT: case TOP_LE: case TOP_GT: case TOP_GE: case TOP_EQ: case TOP_SIGN:
    case TOP_NOT:
        *nan = false;
        return hull(r, iv(0.0f, 0.0f));
    case TOP_NE: case TOP_STEP:
        *nan = false;
        return hull(r, iv(1.0f, 1.0f));
    case TOP_AND: case TOP_OR:
        *nan = false;
        return IV_BOOL;
    case TOP_POW:                        /* pow(NaN, 0) = pow(1, NaN) = 1 */
        return hull(r, iv(1.0f, 1.0f));
    default:
        return r;
    }
}

/* The clusters of tape_prune: a min whose value only another min reads is
 * inside that min's cluster, and a cluster's leaves are the values its mins
 * read from outside it (max likewise).  A cluster is the min of its leaves,
 * so where no leaf can be NaN, a leaf whose enclosure lies above the least
 * upper end of all of them is never the least at any point of the box: its
 * edge is cut, and a min left with one operand becomes an alias of it.
 * Every value the cluster's root gives is the same, and so is the leaf it
 * takes it from (docs/internals.md, "Pruning"), where the pairwise choice
 * of the forward pass sees only a min's two operands.  opnd: resolved, of
 * the instructions that are their own alias; the aliases it makes are to be
 * resolved again in order.  uses, user: per instruction, how many of the
 * instructions that are their own alias read it, and one that does; mm:
 * those instructions that are mins or maxes, nmm of them, in order; work:
 * 3 (ncode + 1) ints. */
enum { CUT_A = 1, CUT_B = 2, CUT_DEAD = 4, CUT_MEMBER = 8 };

static void prune_clusters(const Tape *t, const int *val, const int *opnd, int *alias,
                           const Interval *iv_of, const bool *nan_of, unsigned char *cut,
                           int *uses, const int *user, int *work, const int *mm, int nmm)
{
    int nc = t->ncode + 1;
    int *stack = work, *edges = work + nc;
    for (int j = 0; j < t->noutputs; j++)
        uses[alias[val[t->outputs[j]]]] += 2;
    for (int q = 0; q < nmm; q++) {
        int r = mm[q];
        TapeOp op = (TapeOp)t->code[r].op;
        if (uses[r] == 1 && t->code[user[r]].op == op)
            continue;                    /* not a cluster's root */
        bool is_min = op == TOP_MIN, nan = false;
        int top = 0, nedges = 0;
        float bound = is_min ? INF : -INF;   /* the least upper end (max: greatest lower) */
        stack[top++] = r;
        while (top > 0) {
            int p = stack[--top];
            cut[p] |= CUT_MEMBER;
            for (int j = 0; j < 2; j++) {
                int c = opnd[3 * p + j];
                if (t->code[c].op == op && alias[c] == c && uses[c] == 1) {
                    stack[top++] = c;
                    continue;
                }
                edges[nedges++] = 2 * p + j;
                nan |= nan_of[c];
                bound = is_min ? fmin2(bound, iv_of[c].hi) : fmax2(bound, iv_of[c].lo);
            }
        }
        if (nan || nedges <= 2)
            continue;                    /* (two leaves: the forward pass chose) */
        for (int e = 0; e < nedges; e++) {
            int p = edges[e] >> 1, j = edges[e] & 1;
            Interval c = iv_of[opnd[3 * p + j]];
            if (is_min ? c.lo > bound : c.hi < bound)
                cut[p] |= (unsigned char)(j ? CUT_B : CUT_A);
        }
    }
    /* operands before their readers: a member with one side cut is the
     * other side, with both (all its leaves cut) dead to its reader */
    for (int q = 0; q < nmm; q++) {
        int p = mm[q];
        if (!(cut[p] & CUT_MEMBER))
            continue;
        int a = opnd[3 * p], b = opnd[3 * p + 1];
        bool da = (cut[p] & CUT_A) || (cut[a] & CUT_DEAD);
        bool db = (cut[p] & CUT_B) || (cut[b] & CUT_DEAD);
        if (da && db)
            cut[p] |= CUT_DEAD;          /* (never the root: its least leaf stays) */
        else if (da)
            alias[p] = alias[b];
        else if (db)
            alias[p] = alias[a];
    }
}

const Tape *tape_prune(const Tape *t, TapeScratch *s, Interval x, Interval y, Interval z,
                       Arena *arena)
{
    int n = t->ncode;
    assert(t->nregs >= 1 && t->nregs <= TAPE_MAX_REGS && n >= 0);
    /* work space, from the scratch (kept for the next call) */
    size_t nr = (size_t)t->nregs, nc = (size_t)n + 1;
    size_t bytes = nr * sizeof(int) + nc * 7 * sizeof(int) +
                   ((size_t)t->noutputs + 1) * sizeof(int) + nc * (sizeof(Interval) + 2) +
                   nc * 5 * sizeof(int) + 64;
    if (s->prune_bytes < bytes) {
        mem_free(s->prune);
        s->prune_bytes = bytes + bytes / 2;
        s->prune = mem_alloc(s->prune_bytes);
    }
    Interval *iv_of = s->prune;          /* per instruction: its enclosure */
    int *val = (int *)(iv_of + nc);      /* instruction whose value a register holds */
    int *opnd = val + nr;
    int *alias = opnd + 3 * nc;          /* the instruction whose value k's is */
    int *last = alias + nc;              /* last live use; -1: dead */
    int *reg = last + nc;                /* instruction -> new register */
    int *free_regs = reg + nc;
    int *outs = free_regs + nc;
    int *cwork = outs + t->noutputs + 1; /* prune_clusters: 3 nc; uses, user */
    bool *nan_of = (bool *)(cwork + 5 * nc);     /* whether it can be NaN */
    unsigned char *cut = (unsigned char *)(nan_of + nc);
    for (int r = 0; r < t->nregs; r++)
        val[r] = -1;
    int *uses = cwork + 3 * nc, *user = cwork + 4 * nc, *mm = reg, nmm = 0;
    /* forward: enclosures, choices, the value each operand reads (resolved:
     * the aliases of earlier instructions are final), and who reads it */
    for (int k = 0; k < n; k++) {
        const TapeInstr *in = &t->code[k];
        TapeOp op = (TapeOp)in->op;
        int ar = tape_op_arity(op);
        TapeReg regs[3] = { in->a, in->b, in->c };
        Interval v[3] = { IV_ALL, IV_ALL, IV_ALL };
        bool nv[3] = { false, false, false };
        for (int j = 0; j < ar; j++) {
            assert(regs[j] < (TapeReg)t->nregs && val[regs[j]] >= 0);
            opnd[3 * k + j] = alias[val[regs[j]]];
            v[j] = iv_of[val[regs[j]]];
            nv[j] = nan_of[val[regs[j]]];
        }
        Interval r;
        bool nan = false;
        int take = TAKE_NONE;
        switch (op) {
        case TOP_CONST:
            nan = in->imm != in->imm;
            r = nan ? IV_ALL : iv(in->imm, in->imm);
            break;
        case TOP_X: r = x; break;
        case TOP_Y: r = y; break;
        case TOP_Z: r = z; break;
        /* the ops of distance fields, inline (the general case below) */
        case TOP_ADD:
            r = iv_add(v[0], v[1]);
            nan = nv[0] || nv[1] || nan_add(v[0], v[1]);
            break;
        case TOP_SUB:
            r = iv_sub(v[0], v[1]);
            nan = nv[0] || nv[1] || nan_sub(v[0], v[1]);
            break;
        case TOP_SQUARE: r = iv_square(v[0]); nan = nv[0]; break;
        case TOP_NEG: r = iv(-v[0].hi, -v[0].lo); nan = nv[0]; break;
        case TOP_SQRT:
            r = v[0].hi < 0 ? IV_ALL : iv(opf_sqrt(fmax2(v[0].lo, 0.0f)), opf_sqrt(v[0].hi));
            nan = nv[0] || v[0].lo < 0;
            break;
        case TOP_MIN: case TOP_MAX:
            r = nan_minmax(op == TOP_MIN, v[0], v[1], nv[0], nv[1], &nan, &take);
            break;
        default: r = nan_apply(op, v[0], v[1], v[2], nv, &nan, &take); break;
        }
        r = iv_clean(r);
        alias[k] = take == TAKE_NONE ? k : opnd[3 * k + take - 1];
        uses[k] = 0;
        cut[k] = 0;
        if (take == TAKE_NONE) {
            for (int j = 0; j < ar; j++) {
                uses[opnd[3 * k + j]]++;
                user[opnd[3 * k + j]] = k;
            }
            if (op == TOP_MIN || op == TOP_MAX)
                mm[nmm++] = k;
        }
        last[k] = -1;
        iv_of[k] = r;
        nan_of[k] = nan;
        val[in->out] = k;
    }
    if (nmm > 1)
        prune_clusters(t, val, opnd, alias, iv_of, nan_of, cut, uses, user, cwork, mm, nmm);
    for (int k = 0; k < n; k++)          /* (alias[k] <= k: in order, each final) */
        alias[k] = alias[alias[k]];
    /* backward: what the outputs need */
    for (int j = 0; j < t->noutputs; j++) {
        assert(t->outputs[j] < (TapeReg)t->nregs && val[t->outputs[j]] >= 0);
        outs[j] = alias[val[t->outputs[j]]];
        last[outs[j]] = n + 1;
    }
    int nlive = 0;
    for (int k = n - 1; k >= 0; k--) {
        if (last[k] < 0 || alias[k] != k)
            continue;
        nlive++;
        int ar = tape_op_arity((TapeOp)t->code[k].op);
        for (int j = 0; j < ar; j++) {
            int q = alias[opnd[3 * k + j]];
            opnd[3 * k + j] = q;
            if (last[q] < k)
                last[q] = k;
        }
    }
    const Tape *res = t;
    if (nlive < n) {
        /* the live instructions in order, registers by linear scan as in
         * tape_compile_checked (a result never shares an operand's) */
        Tape *p = arena_alloc(arena, sizeof *p);
        p->code = arena_alloc(arena, ((size_t)nlive + 1) * sizeof *p->code);
        p->tags = NULL;                  /* (tape.h) */
        p->noutputs = t->noutputs;
        p->outputs = arena_alloc(arena, ((size_t)t->noutputs + 1) * sizeof *p->outputs);
        int nfree = 0, nregs = 0, idx = 0;
        for (int k = 0; k < n; k++) {
            if (last[k] < 0 || alias[k] != k)
                continue;
            const TapeInstr *in = &t->code[k];
            int ar = tape_op_arity((TapeOp)in->op);
            reg[k] = nfree > 0 ? free_regs[--nfree] : nregs++;
            TapeInstr *o = &p->code[idx];
            *o = *in;
            TapeReg *slots[3] = { &o->a, &o->b, &o->c };
            for (int j = 0; j < ar; j++) {
                int q = opnd[3 * k + j];
                *slots[j] = (TapeReg)reg[q];
                bool dup = false;
                for (int i = 0; i < j; i++)
                    dup |= opnd[3 * k + i] == q;
                if (!dup && last[q] == k)
                    free_regs[nfree++] = reg[q];
            }
            o->out = (TapeReg)reg[k];
            idx++;
        }
        assert(idx == nlive);
        p->ncode = nlive;
        p->nregs = nregs > 0 ? nregs : 1;
        for (int j = 0; j < t->noutputs; j++)
            p->outputs[j] = (TapeReg)reg[outs[j]];
        /* the copies carry t's fused pairs and skipped constants, which
         * the dropped instructions may have broken */
        tape_annotate(p);
        res = p;
    }
    return res;
}
