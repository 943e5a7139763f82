/* test_sema.c: what src/sema.c resolves in programs it accepts: names,
 * overloads, imports, types, conversions, slots, and the REPL entry points.
 *
 * The diagnostics of programs it rejects are goldens, each with its exact
 * text and place: tests/errors/sema_*.sdf beside their .err files
 * (tests/golden.sh).  The error checks left here look at what a golden
 * does not: the fields of a Diag (level, file, line), an I/O error that has
 * no place, the REPL keeping a binding when its replacement fails.
 *
 * Most tests run against a small prelude of their own (sema_use_stdlib), so
 * that they do not change with stdlib/core.sdf; a few load the real one. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "repl.h"
#include "sema.h"
#include "stdlib_files.h"
#include "test_fixtures.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char mini_core[] =
    "fn sphere(r: float) -> shape {\n"
    "    require(r >= 0.0, \"sphere radius must not be negative\");\n"
    "    return sdf(p) { return length(p) - r; }.exact();\n"
    "}\n"
    "fn box(b: vec3) -> shape {\n"
    "    return sdf(p) { let q = abs(p) - b; return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0); }.exact();\n"
    "}\n"
    "fn union(a: shape, b: shape) -> shape { return sdf(p) { return min(a(p), b(p)); }.bound(); }\n"
    "fn intersect(a: shape, b: shape) -> shape { return sdf(p) { return max(a(p), b(p)); }.bound(); }\n"
    "fn subtract(a: shape, b: shape) -> shape { return sdf(p) { return max(a(p), -b(p)); }.bound(); }\n"
    "fn translate(s: shape, v: vec3) -> shape { return sdf(p) { return s(p - v); }.preserve(); }\n"
    "fn repeat(s: shape, c: float) -> shape { return sdf(p) { return s(mod(p + 0.5 * c, c) - 0.5 * c); }.bound(); }\n"
    "fn repeat(s: shape, c: float, n: int) -> shape { return sdf(p) { return s(p - c * clamp(round(p / c), -float(n), float(n))); }.bound(); }\n"
    "fn round(s: shape, r: float) -> shape { return sdf(p) { return s(p) - r; }.bound(); }\n"
    "fn ball2(k: float) -> shape { return sphere(2.0 * k); }\n"
    "let pi = 3.14159265;\n";

static const char mini_noise[] =
    "fn hash3(p: vec3) -> float { return fract(sin(dot(p, [12.9898, 78.233, 37.719])) * 43758.5453); }\n";

static const StdlibFile mini_files[] = {{"core", mini_core}, {"noise", mini_noise}};

typedef struct Fixture {
    Arena *arena;
    DiagCtx *diag;
    Program *prog;
} Fixture;

static int setup(void **state)
{
    Fixture *f = mem_alloc(sizeof *f);
    f->arena = arena_new();
    f->diag = diag_new();
    sema_use_stdlib(mini_files, 2);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    Fixture *f = *state;
    sema_use_stdlib(NULL, 0);
    diag_free(f->diag);
    arena_free(f->arena);
    mem_free(f);
    return 0;
}

/* Loads text as t.sdf; returns the number of errors. */
static int load(Fixture *f, const char *text)
{
    bool io = false;
    f->prog = sema_load(f->arena, f->diag, "t.sdf", text, &io);
    assert_non_null(f->prog);
    assert_false(io);
    return diag_error_count(f->diag);
}

static void expect_clean(Fixture *f, const char *text)
{
    diag_clear(f->diag);
    if (load(f, text) != 0) {
        diag_print(f->diag, stdout);
        fail_msg("unexpected errors for:\n%s", text);
    }
}

static Item *item(Fixture *f, int i)
{
    Module *m = f->prog->main;
    assert_true(i < m->nitems);
    return m->items[i];
}

static Expr *let_init(Fixture *f, int i)
{
    Item *it = item(f, i);
    assert_int_equal(it->kind, I_LET);
    return it->u.let.init;
}

/* ---- names and types --------------------------------------------------- */

static void test_let_types_and_conversions(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let r = 1;\n"
                    "let x: float = 2;\n"
                    "let v = [1, 2.5, 3] * r;\n"
                    "let w = [1, 2, 3] + 1;\n"
                    "let b = r < 2 && true;\n"
                    "let h = hard;\n"
                    "scene sphere(r);\n");
    assert_int_equal(item(f, 0)->u.let.sym->type, T_INT);
    assert_int_equal(item(f, 0)->u.let.sym->kind, SYM_GLOBAL);
    Expr *x = let_init(f, 1);
    assert_int_equal(x->from, T_INT);
    assert_int_equal(x->type, T_FLOAT);
    assert_int_equal(item(f, 1)->u.let.sym->type, T_FLOAT);
    Expr *v = let_init(f, 2);
    assert_int_equal(v->type, T_VEC3);
    Expr *vec = v->u.binary.a;
    assert_int_equal(vec->u.vec.items[0]->from, T_INT);
    assert_int_equal(vec->u.vec.items[0]->type, T_FLOAT);
    Expr *rr = v->u.binary.b;
    assert_int_equal(rr->kind, E_NAME);
    assert_ptr_equal(rr->u.name.sym, item(f, 0)->u.let.sym);
    assert_int_equal(rr->from, T_INT);
    assert_int_equal(rr->type, T_VEC3);
    Expr *w = let_init(f, 3);
    assert_int_equal(w->u.binary.b->from, T_INT);
    assert_int_equal(w->u.binary.b->type, T_VEC3);
    assert_int_equal(let_init(f, 4)->type, T_BOOL);
    Expr *h = let_init(f, 5);
    assert_int_equal(h->type, T_SHADOW);
    assert_int_equal(h->u.name.sym->kind, SYM_BUILTIN);
    assert_int_equal(h->u.name.sym->builtin, B_HARD);
}

static void test_calls_resolve(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let a = sin(1.0) + atan(1.0, 2) + length([1, 2]);\n"
                    "let s = sphere(1).translate([0, 1, 0]);\n"
                    "let d = s([1, 2, 3]);\n"
                    "let e = sphere(1)([2, 0, 0]);\n"
                    "scene s;\n");
    Expr *a = let_init(f, 0);
    Expr *sin_call = a->u.binary.a->u.binary.a;
    assert_int_equal(sin_call->kind, E_CALL);
    assert_int_equal(sin_call->u.call.fn->kind, SYM_BUILTIN);
    assert_int_equal(sin_call->u.call.fn->builtin, B_SIN);
    assert_int_equal(sin_call->type, T_FLOAT);
    Expr *atan2 = a->u.binary.a->u.binary.b;
    assert_int_equal(atan2->u.call.fn->builtin, B_ATAN);
    assert_int_equal(atan2->u.call.args[1]->from, T_INT);
    assert_int_equal(atan2->u.call.args[1]->type, T_FLOAT);
    Expr *tr = let_init(f, 1);
    assert_true(tr->u.call.method);
    assert_int_equal(tr->u.call.fn->kind, SYM_FN);
    assert_string_equal(tr->u.call.fn->fn->name, "translate");
    assert_int_equal(tr->type, T_SHAPE);
    assert_string_equal(tr->u.call.args[0]->u.call.fn->fn->name, "sphere");
    assert_true(tr->u.call.args[0]->u.call.fn->fn->module->is_stdlib);
    Expr *d = let_init(f, 2);
    assert_null(d->u.call.fn);
    assert_int_equal(d->type, T_FLOAT);
    assert_ptr_equal(d->u.call.callee->u.name.sym, item(f, 1)->u.let.sym);
    Expr *e = let_init(f, 3);
    assert_null(e->u.call.fn);
    assert_int_equal(e->type, T_FLOAT);
}

static void test_value_does_not_hide_function(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "fn g(q: vec3) -> float { let length = 2.0; return length(q) * length; }\n"
                    "let box = 1.5;\n"
                    "scene box([box, 1, 1]);\n");
    Expr *scene = item(f, 2)->u.scene;
    assert_int_equal(scene->u.call.fn->kind, SYM_FN);
    assert_int_equal(scene->u.call.args[0]->u.vec.items[0]->u.name.sym->kind, SYM_GLOBAL);
}

static void test_arity(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "scene repeat(sphere(1), 2.0, 3);\n");
    Expr *r = item(f, 0)->u.scene;
    assert_int_equal(r->u.call.fn->fn->nparams, 3);
}

static void test_overload_with_builtin(void **state)
{
    Fixture *f = *state;
    /* round(x) is the builtin, round(s, r) the prelude's */
    expect_clean(f, "let a = round(1.5);\nscene round(sphere(1), 0.1);\n");
    assert_int_equal(let_init(f, 0)->u.call.fn->kind, SYM_BUILTIN);
    assert_int_equal(item(f, 1)->u.scene->u.call.fn->kind, SYM_FN);
}

static void test_fold_left(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "scene union(sphere(1), box([1, 1, 1]), sphere(2), sphere(3));\n");
    Expr *u = item(f, 0)->u.scene;
    assert_int_equal(u->type, T_SHAPE);
    assert_int_equal(u->u.call.fn->fn->nparams, 2);
}

static void test_shape_operators(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let a = sphere(1) | box([1, 1, 1]);\n"
                    "let b = sphere(1) & box([1, 1, 1]);\n"
                    "let c = sphere(1) - box([1, 1, 1]);\n"
                    "let d = 2 - 1;\n"
                    "scene a;\n");
    const char *names[] = {"union", "intersect", "subtract"};
    for (int i = 0; i < 3; i++) {
        Expr *e = let_init(f, i);
        assert_int_equal(e->type, T_SHAPE);
        assert_non_null(e->u.binary.fn);
        assert_string_equal(e->u.binary.fn->fn->name, names[i]);
    }
    assert_null(let_init(f, 3)->u.binary.fn);
    assert_int_equal(let_init(f, 3)->type, T_INT);
}

static void test_operand_types(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let a = vec4([1, 2], 3, 4) + vec3(1) .xyzz;\n"
                    "let b = mod([1, 2, 3], 2.0) + min([1, 2, 3], 1) + mix([1, 2, 3], [3, 2, 1], 0.5);\n"
                    "let c = clamp(2, 0, 1) + step(0.5, 1.0) + smoothstep(0.0, 1.0, 0.5);\n"
                    "let d = dot([1, 2, 3], [1, 1, 1]) + distance([1, 2], [3, 4]);\n"
                    "scene sphere(1);\n");
    assert_int_equal(let_init(f, 0)->type, T_VEC4);
    Expr *b = let_init(f, 1);
    assert_int_equal(b->type, T_VEC3);
    Expr *m = b->u.binary.a->u.binary.a;
    assert_int_equal(m->u.call.args[1]->type, T_FLOAT);   /* mod(vec3, float) stays float */
    assert_int_equal(let_init(f, 2)->type, T_FLOAT);
    assert_int_equal(let_init(f, 3)->type, T_FLOAT);
}

static void test_int_arithmetic(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let a = 7 / 2;\nlet b = 7 / 2.0;\nscene sphere(1);\n");
    assert_int_equal(let_init(f, 0)->type, T_INT);
    Expr *b = let_init(f, 1);
    assert_int_equal(b->type, T_FLOAT);
    assert_int_equal(b->u.binary.a->from, T_INT);
    assert_int_equal(b->u.binary.a->type, T_FLOAT);
}

static void test_swizzle_and_index(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let v = [1, 2, 3];\nlet a = v.xz;\nlet b = v.bgr;\nlet c = v[1];\n"
                    "let d = v.x;\nscene sphere(1);\n");
    assert_int_equal(let_init(f, 1)->type, T_VEC2);
    assert_int_equal(let_init(f, 2)->type, T_VEC3);
    assert_int_equal(let_init(f, 3)->type, T_FLOAT);
    assert_int_equal(let_init(f, 4)->type, T_FLOAT);
}

static void test_ternary(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let a = true ? 1 : 2.5;\nlet b = false ? [1, 2, 3] : 0;\nscene sphere(1);\n");
    Expr *a = let_init(f, 0);
    assert_int_equal(a->type, T_FLOAT);
    assert_int_equal(a->u.ternary.a->from, T_INT);
    assert_int_equal(a->u.ternary.a->type, T_FLOAT);
    assert_int_equal(let_init(f, 1)->type, T_VEC3);
}

/* ---- functions --------------------------------------------------------- */

static void test_function_locals(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "fn wave(p: vec3, k: float) -> float {\n"
                    "    var acc = 0.0;\n"
                    "    for i in 0..4 {\n"
                    "        acc = acc + sin(p.x * k * float(i + 1)) / float(i + 1);\n"
                    "        if acc > 1.0 { break; }\n"
                    "    }\n"
                    "    let q = p;\n"
                    "    acc += q.y;\n"
                    "    return acc;\n"
                    "}\n"
                    "scene sdf(p) { return p.y - 0.1 * wave(p, 3.0); }.lipschitz(1.5);\n");
    FnDecl *d = item(f, 0)->u.fn;
    assert_non_null(d->params[0].sym);
    assert_int_equal(d->params[0].sym->kind, SYM_PARAM);
    assert_int_equal(d->params[0].sym->index, 0);
    assert_int_equal(d->params[1].sym->index, 1);
    Stmt **st = d->body->u.block.items;
    assert_int_equal(st[0]->u.let.sym->kind, SYM_VAR);
    assert_int_equal(st[0]->u.let.sym->type, T_FLOAT);
    assert_int_equal(st[0]->u.let.sym->index, 2);
    Symbol *i = st[1]->u.for_.sym;
    assert_int_equal(i->kind, SYM_LOOP);
    assert_int_equal(i->type, T_INT);
    Stmt *assign = st[1]->u.for_.body->u.block.items[0];
    assert_ptr_equal(assign->u.assign.target->u.name.sym, st[0]->u.let.sym);
    assert_int_equal(st[2]->u.let.sym->kind, SYM_LOCAL);
    Expr *scene = item(f, 1)->u.scene;
    Expr *lit = scene->u.call.args[0];
    assert_int_equal(lit->kind, E_SDF);
    Expr *ret = lit->u.sdf.body->u.block.items[0]->u.ret;
    Expr *py = ret->u.binary.a;
    assert_int_equal(py->u.member.obj->u.name.sym->kind, SYM_POINT);
    assert_int_equal(py->u.member.obj->u.name.sym->type, T_VEC3);
}

static void test_return_inference(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "fn half(x: float) { if x > 0.0 { return 1; } return x / 2.0; }\n"
                    "fn two() { return 2; }\n"
                    "let a = half(3) + two();\n"
                    "scene sphere(1);\n");
    FnDecl *h = item(f, 0)->u.fn;
    Stmt *ret1 = h->body->u.block.items[0]->u.if_.then->u.block.items[0];
    assert_int_equal(ret1->u.ret->from, T_INT);
    assert_int_equal(ret1->u.ret->type, T_FLOAT);
    assert_int_equal(let_init(f, 2)->type, T_FLOAT);
    assert_int_equal(let_init(f, 2)->u.binary.b->type, T_FLOAT);
    assert_int_equal(let_init(f, 2)->u.binary.b->from, T_INT);
}

static void test_assignments(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "fn g(x: float) -> vec3 {\n"
                    "    var v = [1, 2, 3]; v.xy = [x, x]; v *= 2.0; v = 1;\n"
                    "    let a = 1.0; if a > 0.0 { let a = 2.0; v.z = a; }\n"
                    "    return v;\n}\nscene sphere(1);\n");
}

static void test_loop_bounds(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let n = 3;\n"
                    "fn g(k: int) -> float { var s = 0.0; for i in 0..k + n { s += float(i); } return s; }\n"
                    "let a = g(2);\n"
                    "scene sdf(p) { return length(p) - g(4); };\n");
}

static void test_point_dependence(void **state)
{
    Fixture *f = *state;
    /* fine: shapes from constants and parameters, applied to the point */
    expect_clean(f, "fn g(x: float, q: vec3) -> float { return sphere(x)(q); }\n"
                    "fn mk(r: float) -> shape { return sdf(p) { return length(p) - r; }; }\n"
                    "scene sdf(p) { let s = sphere(2); return min(s(p), g(1.0, p)) + mk(0.5)(p); };\n");
    assert_int_equal(diag_error_count(f->diag), 0);
}

static void test_let_order(void **state)
{
    Fixture *f = *state;
    /* functions may come after their use, and use lets above the caller */
    expect_clean(f, "let k = 2.0;\nlet a = g();\nfn g() -> float { return k + h(); }\n"
                    "fn h() -> float { return 1.0; }\nscene sphere(a);\n");
}

static void test_duplicates_and_shadowing(void **state)
{
    Fixture *f = *state;
    diag_clear(f->diag);
    load(f, "let a = 1;\nlet a = 2;\nscene sphere(1);\n");
    assert_int_equal(diag_error_count(f->diag), 1);
    assert_string_equal(diag_get(f->diag, 0)->msg, "'a' is already defined");
    assert_int_equal(diag_get(f->diag, 0)->loc.line, 2);
    assert_int_equal(diag_get(f->diag, 1)->level, DIAG_NOTE);
    assert_int_equal(diag_get(f->diag, 1)->loc.line, 1);
    /* a user function shadows the stdlib's of the same arity; the stdlib's
     * own calls still see the stdlib one */
    expect_clean(f, "fn sphere(r: float) -> shape { return box([r, r, r]); }\n"
                    "fn sphere(r: float, k: float) -> shape { return box([r, k, r]); }\n"
                    "let pi = 3;\n"
                    "scene sphere(1) | sphere(1, 2) | round(sphere(1), 0.1);\n");
    Expr *scene = item(f, 3)->u.scene;
    Expr *left = scene->u.binary.a->u.binary.a;
    assert_false(left->u.call.fn->fn->module->is_stdlib);
    assert_int_equal(item(f, 2)->u.let.sym->type, T_INT);
    FnDecl *ball2 = sema_lookup(f->prog, "ball2")->fn;
    Expr *inner = ball2->body->u.block.items[0]->u.ret;
    assert_true(inner->u.call.fn->fn->module->is_stdlib);
    Symbol *sym = sema_lookup(f->prog, "sphere");
    assert_int_equal(sym->kind, SYM_FN);
    assert_false(sym->fn->module->is_stdlib);
    int n = 0;
    for (Symbol *s = sym; s; s = s->next)
        n++;
    assert_int_equal(n, 3);     /* two user overloads, then the stdlib one */
}

static void test_builtin_shapes(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "let s = sphere(1).color([1, 0, 0]).lipschitz(2.0).exact().bound().preserve();\n"
                    "let m = material(sphere(1), { color: [1, 1, 1]; specular: 0.5; shininess: 32; "
                    "reflect: 0.3; emission: [0, 0, 0]; diffuse: 1; });\n"
                    "let l = lip(s) + bounds_lo(s).x + bounds_hi(m).y;\n"
                    "scene s | m;\n");
    Expr *mat = let_init(f, 1);
    assert_int_equal(mat->u.call.fn->builtin, B_MATERIAL);
    assert_int_equal(mat->u.call.args[1]->type, T_RECORD);
    Field *fl = &mat->u.call.args[1]->u.record.fields[2];
    assert_int_equal(fl->value->from, T_INT);
    assert_int_equal(fl->value->type, T_FLOAT);
}

/* ---- items ------------------------------------------------------------- */

static void test_blocks(void **state)
{
    Fixture *f = *state;
    expect_clean(f, "camera { from: [0, 2, 6]; at: [0, 0.5, 0]; up: [0, 1, 0]; fov: 45; }\n"
                    "light { dir: [-1, -2, -1]; color: [1, 1, 1]; shadow: soft(16); intensity: 2; }\n"
                    "light { pos: [0, 5, 0]; shadow: hard; }\n"
                    "render { size: [640, 480]; ao: 5; fog: 0.02; background: [0.7, 0.8, 1.0]; "
                    "ambient: 0.1; ao_radius: 1; fog_color: [1, 1, 1]; bounces: 2; aa: 2; eps: 0.001; "
                    "max_steps: 100; relax: 1.2; max_dist: 100; width: 10; height: 10; }\n"
                    "scene sphere(1);\n");
    Item *cam = item(f, 0);
    assert_int_equal(cam->u.block.fields[3].value->from, T_INT);
    assert_int_equal(cam->u.block.fields[3].value->type, T_FLOAT);
}

static void test_scene_count(void **state)
{
    Fixture *f = *state;
    diag_clear(f->diag);
    load(f, "let a = 1;\n");
    assert_int_equal(diag_error_count(f->diag), 1);
    const Diag *d = diag_get(f->diag, 0);
    assert_string_equal(d->msg, "no scene: add 'scene <shape>;' at end of file");
    assert_string_equal(d->loc.file, "t.sdf");
    assert_int_equal(d->loc.line, 1);
    assert_int_equal(d->loc.col, 1);
    diag_clear(f->diag);
    bool io = false;
    assert_non_null(sema_load_library(f->arena, f->diag, "lib.sdf", "let a = 1;\n", &io));
    assert_int_equal(diag_error_count(f->diag), 0);
}

/* ---- imports ----------------------------------------------------------- */

static char tmpdir[96];

static void write_file(const char *name, const char *text)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    write_text(path, text);
}

static int load_path(Fixture *f, const char *name)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    bool io = false;
    diag_clear(f->diag);
    f->prog = sema_load(f->arena, f->diag, arena_strdup(f->arena, path), NULL, &io);
    assert_non_null(f->prog);
    return diag_error_count(f->diag);
}

static void test_imports(void **state)
{
    Fixture *f = *state;
    assert_true(tmpdir_make(tmpdir, sizeof tmpdir, "sema"));
    char sub[128];
    snprintf(sub, sizeof sub, "%s/lib", tmpdir);
    assert_int_equal(mkdir(sub, 0700), 0);
    write_file("lib/shapes.sdf", "import \"more\";\nfn blob() -> shape { return sphere(k); }\n");
    write_file("lib/more.sdf", "import \"noise\";\nlet k = 2.0;\n");
    write_file("main.sdf", "import \"lib/shapes.sdf\";\nimport \"lib/shapes\";\nimport \"noise\";\n"
                           "scene blob().translate([hash3([1, 2, 3]), 0, 0]);\n");
    if (load_path(f, "main.sdf") != 0) {
        diag_print(f->diag, stdout);
        fail();
    }
    /* prelude, noise, more, shapes, main: each once, in load order */
    assert_int_equal(f->prog->nmodules, 5);
    assert_string_equal(f->prog->modules[0]->path, "<stdlib>/core.sdf");
    assert_true(f->prog->modules[0]->is_stdlib);
    assert_string_equal(f->prog->modules[1]->path, "<stdlib>/noise.sdf");
    assert_non_null(strstr(f->prog->modules[2]->path, "lib/more.sdf"));
    assert_ptr_equal(f->prog->modules[4], f->prog->main);
    assert_ptr_equal(item(f, 0)->u.import.module, item(f, 1)->u.import.module);
    /* the user's files, each once by its real path, stdlib modules aside (--watch) */
    char want_file[256];
    assert_int_equal(f->prog->nfiles, 3);
    snprintf(want_file, sizeof want_file, "%s/main.sdf", tmpdir);
    assert_string_equal(f->prog->files[0], want_file);
    snprintf(want_file, sizeof want_file, "%s/lib/shapes.sdf", tmpdir);
    assert_string_equal(f->prog->files[1], want_file);
    snprintf(want_file, sizeof want_file, "%s/lib/more.sdf", tmpdir);
    assert_string_equal(f->prog->files[2], want_file);

    write_file("cyc_a.sdf", "import \"cyc_b\";\nlet a = 1;\n");
    write_file("cyc_b.sdf", "import \"cyc_a.sdf\";\nlet b = 1;\n");
    write_file("cyc_main.sdf", "import \"cyc_a\";\nscene sphere(1);\n");
    load_path(f, "cyc_main.sdf");
    assert_int_equal(diag_error_count(f->diag), 1);
    const Diag *d = diag_get(f->diag, 0);
    char want[512];
    snprintf(want, sizeof want, "import cycle: %s/cyc_a.sdf -> %s/cyc_b.sdf -> %s/cyc_a.sdf", tmpdir,
             tmpdir, tmpdir);
    assert_string_equal(d->msg, want);
    assert_int_equal(d->loc.line, 1);
    assert_non_null(strstr(d->loc.file, "cyc_b.sdf"));

    write_file("missing.sdf", "import \"foo\";\nscene sphere(1);\n");
    load_path(f, "missing.sdf");
    snprintf(want, sizeof want, "cannot find module 'foo' (looked in the stdlib and %s/foo.sdf)", tmpdir);
    assert_string_equal(diag_get(f->diag, 0)->msg, want);
    /* a module not found is listed where it was looked for: creating it is an edit */
    assert_int_equal(f->prog->nfiles, 2);
    snprintf(want, sizeof want, "%s/foo.sdf", tmpdir);
    assert_string_equal(f->prog->files[1], want);
    assert_int_equal(tmpdir_remove(tmpdir), 0);
}

static void test_io_error(void **state)
{
    Fixture *f = *state;
    bool io = false;
    Program *p = sema_load(f->arena, f->diag, "/nonexistent/x.sdf", NULL, &io);
    assert_null(p);
    assert_true(io);
    const Diag *d = diag_get(f->diag, 0);
    assert_null(d->loc.file);
    assert_string_equal(d->msg, "cannot read '/nonexistent/x.sdf': No such file or directory");
}

static void test_sources_registered(void **state)
{
    Fixture *f = *state;
    load(f, "scene spere(1);\n");
    char *buf = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&buf, &len);
    diag_print(f->diag, mem);
    fclose(mem);
    assert_string_equal(buf, "t.sdf:1:7: error: unknown name 'spere'; did you mean 'sphere'?\n"
                             "    scene spere(1);\n"
                             "          ^\n");
    free(buf);
}

/* ---- a prelude shared by many loads ---------------------------------- */

/* A stdlib module that overloads a prelude name (appends to its chain). */
static const char extra_std[] =
    "fn sphere(r: float, s: float) -> shape { return sphere(r + s); }\n";
static const StdlibFile shared_files[] = {
    {"core", mini_core}, {"noise", mini_noise}, {"extra", extra_std}};

/* Whether some error of f's diagnostics contains want. */
static bool has_error(Fixture *f, const char *want)
{
    for (int i = 0; i < diag_count(f->diag); i++) {
        const Diag *d = diag_get(f->diag, i);
        if (d->level == DIAG_ERROR && strstr(d->msg, want))
            return true;
    }
    return false;
}

/* What one load does with a shared prelude (sema_load_with) is not seen by
 * the next: neither its own names nor the overloads that a stdlib module it
 * imports adds to a prelude name; and a load from the shared prelude says
 * what a load with a prelude of its own says. */
static void test_shared_prelude(void **state)
{
    Fixture *f = *state;
    sema_use_stdlib(shared_files, 3);
    Prelude *pre = sema_prelude_new(f->diag);
    assert_non_null(pre);
    assert_int_equal(diag_count(f->diag), 0);
    bool io = false;
    const char *first = "import \"extra\";\n"
                        "fn box(r: float) -> shape { return sphere(r, 1.0); }\n"
                        "let k = 2;\n"
                        "scene box(k) | sphere(1.0, 2.0);\n";
    Program *a = sema_load_with(pre, f->arena, f->diag, "a.sdf", first, true, &io);
    assert_non_null(a);
    if (diag_error_count(f->diag)) {
        diag_print(f->diag, stdout);
        fail_msg("the first load has errors");
    }
    Symbol *sa = sema_lookup(a, "sphere");
    assert_non_null(sa->next);                      /* core's, then extra's */
    assert_null(sa->next->next);

    const char *second = "scene sphere(1.0, 2.0) | box(k);\n";
    Program *b = sema_load_with(pre, f->arena, f->diag, "b.sdf", second, true, &io);
    assert_non_null(b);
    assert_true(has_error(f, "takes 1 argument (a float), found 2"));
    assert_true(has_error(f, "unknown name 'k'"));
    Symbol *sb = sema_lookup(b, "sphere");
    Program *alone = sema_load_with(pre, f->arena, f->diag, NULL, NULL, false, NULL);
    assert_ptr_equal(sb, sema_lookup(alone, "sphere"));  /* the prelude's own symbol, */
    assert_ptr_not_equal(sa, sb);                        /* which a linked on a copy of */
    assert_null(sb->next);
    assert_true(sema_lookup(b, "box")->fn->module->is_stdlib);
    assert_null(sema_lookup(b, "k"));

    /* the same diagnostics as a load with a prelude of its own */
    int shared_errors = diag_error_count(f->diag);
    diag_clear(f->diag);
    Program *c = sema_load(f->arena, f->diag, "b.sdf", second, &io);
    assert_non_null(c);
    assert_int_equal(diag_error_count(f->diag), shared_errors);
    sema_prelude_free(pre);
}

/* What one REPL session prints for lines, starting from pre; its exit
 * status must be status (1 when a line had an error: a script). */
static char *repl_answers(const Prelude *pre, const char *lines, int status)
{
    FILE *in = fmemopen((void *)lines, strlen(lines), "r");
    char *buf = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&buf, &len);
    assert_non_null(in);
    assert_non_null(out);
    assert_int_equal(repl_run(NULL, pre, in, out, false), status);
    fclose(in);
    fclose(out);
    return buf;
}

/* Two REPL sessions from one prelude: what the first defines, a sphere of
 * its own included, the second does not see. */
static void test_repl_sessions_share_prelude(void **state)
{
    (void)state;
    sema_use_stdlib(NULL, 0);
    DiagCtx *diag = diag_new();
    Prelude *pre = sema_prelude_new(diag);
    assert_non_null(pre);
    char *first = repl_answers(pre, "fn sphere(r: float) -> shape { return box([r, r, r]); }\n"
                                    "let k = 2;\n"
                                    "sphere(1)([2, 2, 0])\n", 0);
    assert_non_null(strstr(first, "1.41421354"));   /* the box's corner distance */
    char *second = repl_answers(pre, "sphere(1)([2, 2, 0])\nk\n", 1);
    assert_non_null(strstr(second, "1.82842708"));  /* the stdlib sphere's */
    assert_non_null(strstr(second, "unknown name 'k'"));
    free(first);
    free(second);
    sema_prelude_free(pre);
    diag_free(diag);
}

/* ---- the REPL ---------------------------------------------------------- */

static ReplInput repl_parse(Fixture *f, const char *text)
{
    ReplInput in = {0};
    bool incomplete = false;
    assert_true(parse_repl_input(f->arena, f->diag, "<repl>", arena_strdup(f->arena, text), &in,
                                 &incomplete));
    return in;
}

static void test_repl(void **state)
{
    Fixture *f = *state;
    Program *p = sema_prelude(f->arena, f->diag);
    assert_int_equal(diag_error_count(f->diag), 0);
    assert_null(p->main);
    ReplInput in = repl_parse(f, "let r = 2;");
    assert_non_null(in.item);
    assert_true(sema_add_item(p, f->diag, in.item));
    Symbol *r1 = sema_lookup(p, "r");
    assert_int_equal(r1->type, T_INT);
    /* the new r sees the old one */
    in = repl_parse(f, "let r = r * 1.5;");
    assert_true(sema_add_item(p, f->diag, in.item));
    Symbol *r2 = sema_lookup(p, "r");
    assert_ptr_not_equal(r1, r2);
    assert_int_equal(r2->type, T_FLOAT);
    in = repl_parse(f, "fn ring(k: float) -> shape { return sphere(r * k); }");
    assert_true(sema_add_item(p, f->diag, in.item));
    in = repl_parse(f, "ring(2)([1, 2, 3])");
    assert_non_null(in.expr);
    assert_true(sema_check_expr(p, f->diag, in.expr));
    assert_int_equal(in.expr->type, T_FLOAT);
    in = repl_parse(f, "sphere(1)([2, 0, 0])");
    assert_true(sema_check_expr(p, f->diag, in.expr));
    in = repl_parse(f, "spere(1)");
    assert_false(sema_check_expr(p, f->diag, in.expr));
    /* a failing fn leaves the old binding */
    diag_clear(f->diag);
    in = repl_parse(f, "fn ring(k: float) -> shape { return 1.0; }");
    assert_false(sema_add_item(p, f->diag, in.item));
    in = repl_parse(f, "ring(2)");
    diag_clear(f->diag);
    assert_true(sema_check_expr(p, f->diag, in.expr));
    assert_int_equal(in.expr->type, T_SHAPE);
    in = repl_parse(f, "scene ring(1);");
    assert_true(sema_add_item(p, f->diag, in.item));
    in = repl_parse(f, "scene ring(2);");
    assert_true(sema_add_item(p, f->diag, in.item));
    const char **names;
    int n = sema_names(p, &names);
    bool sphere = false, sin_ = false, ring = false;
    for (int i = 0; i < n; i++) {
        sphere |= !strcmp(names[i], "sphere");
        sin_ |= !strcmp(names[i], "sin");
        ring |= !strcmp(names[i], "ring");
        if (i > 0)
            assert_true(strcmp(names[i - 1], names[i]) < 0);
    }
    assert_true(sphere && sin_ && ring);
}

/* ---- the real stdlib --------------------------------------------------- */

static void test_real_stdlib(void **state)
{
    Fixture *f = *state;
    sema_use_stdlib(NULL, 0);
    expect_clean(f, "import \"noise\";\n"
                    "let ball = sphere(1.0).translate([0, 1, 0]);\n"
                    "let body = ball | box([1, 0.25, 1]);\n"
                    "let blob = smooth_union(ball, body, 0.2);\n"
                    "camera { from: [0, 2, 6]; at: [0, 0.5, 0]; fov: 45; }\n"
                    "light { dir: [-1, -2, -1]; color: [1, 1, 1]; shadow: soft(16); }\n"
                    "scene blob | torus(1, 0.25).color([0.2, 0.4, 0.9]);\n");
    Symbol *u = sema_lookup(f->prog, "union");
    assert_non_null(u);
    assert_int_equal(u->kind, SYM_FN);
    assert_true(u->fn->module->is_stdlib);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_let_types_and_conversions, setup, teardown),
        cmocka_unit_test_setup_teardown(test_calls_resolve, setup, teardown),
        cmocka_unit_test_setup_teardown(test_value_does_not_hide_function, setup, teardown),
        cmocka_unit_test_setup_teardown(test_arity, setup, teardown),
        cmocka_unit_test_setup_teardown(test_overload_with_builtin, setup, teardown),
        cmocka_unit_test_setup_teardown(test_fold_left, setup, teardown),
        cmocka_unit_test_setup_teardown(test_shape_operators, setup, teardown),
        cmocka_unit_test_setup_teardown(test_operand_types, setup, teardown),
        cmocka_unit_test_setup_teardown(test_int_arithmetic, setup, teardown),
        cmocka_unit_test_setup_teardown(test_swizzle_and_index, setup, teardown),
        cmocka_unit_test_setup_teardown(test_ternary, setup, teardown),
        cmocka_unit_test_setup_teardown(test_function_locals, setup, teardown),
        cmocka_unit_test_setup_teardown(test_return_inference, setup, teardown),
        cmocka_unit_test_setup_teardown(test_assignments, setup, teardown),
        cmocka_unit_test_setup_teardown(test_loop_bounds, setup, teardown),
        cmocka_unit_test_setup_teardown(test_point_dependence, setup, teardown),
        cmocka_unit_test_setup_teardown(test_let_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_duplicates_and_shadowing, setup, teardown),
        cmocka_unit_test_setup_teardown(test_builtin_shapes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_blocks, setup, teardown),
        cmocka_unit_test_setup_teardown(test_scene_count, setup, teardown),
        cmocka_unit_test_setup_teardown(test_imports, setup, teardown),
        cmocka_unit_test_setup_teardown(test_io_error, setup, teardown),
        cmocka_unit_test_setup_teardown(test_sources_registered, setup, teardown),
        cmocka_unit_test_setup_teardown(test_shared_prelude, setup, teardown),
        cmocka_unit_test_setup_teardown(test_repl, setup, teardown),
        cmocka_unit_test_setup_teardown(test_repl_sessions_share_prelude, setup, teardown),
        cmocka_unit_test_setup_teardown(test_real_stdlib, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
