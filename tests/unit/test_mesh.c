/* test_mesh.c: mesh_build in-process (docs/meshes.md): the mesh of each
 * scene below is checked here, in C, for what mesh.h promises: every
 * undirected edge in two triangles, each direction once (oriented), no
 * two vertices at one position, no zero-area triangle, V - E + F of the
 * shape's genus, and every vertex on the surface.  Also: a gap thinner
 * than the grid is reported where it is, an unbounded scene is refused,
 * and the extensions.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "mesh.h"
#include "test_fixtures.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct EdgeUse {
    int32_t a, b;                         /* directed */
} EdgeUse;

static int cmp_edge(const void *x, const void *y)
{
    const EdgeUse *p = x, *q = y;
    int32_t pa = p->a < p->b ? p->a : p->b, pb = p->a < p->b ? p->b : p->a;
    int32_t qa = q->a < q->b ? q->a : q->b, qb = q->a < q->b ? q->b : q->a;
    if (pa != qa)
        return pa < qa ? -1 : 1;
    if (pb != qb)
        return pb < qb ? -1 : 1;
    return 0;
}

static int cmp_pos(const void *x, const void *y) { return memcmp(x, y, 3 * sizeof(float)); }

/* Checks m and returns V - E + F. */
static int check_mesh(const Mesh *m, const Tape *t, double tolerance)
{
    int ne = 3 * m->ntris;
    EdgeUse *e = malloc((size_t)ne * sizeof *e);
    for (int k = 0; k < m->ntris; k++) {
        const int32_t *v = m->tris + 3 * k;
        assert_true(v[0] != v[1] && v[1] != v[2] && v[2] != v[0]);
        for (int j = 0; j < 3; j++) {
            assert_in_range(v[j], 0, m->nverts - 1);
            e[3 * k + j] = (EdgeUse){ v[j], v[(j + 1) % 3] };
        }
        const float *p0 = m->pos + 3 * v[0], *p1 = m->pos + 3 * v[1], *p2 = m->pos + 3 * v[2];
        double u[3], w[3];
        for (int a = 0; a < 3; a++)
            u[a] = (double)p1[a] - p0[a], w[a] = (double)p2[a] - p0[a];
        double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2], cz = u[0] * w[1] - u[1] * w[0];
        assert_true(cx * cx + cy * cy + cz * cz > 0);
    }
    qsort(e, (size_t)ne, sizeof *e, cmp_edge);
    int edges = 0;
    for (int i = 0; i < ne;) {
        int j = i;
        while (j < ne && cmp_edge(&e[i], &e[j]) == 0)
            j++;
        if (j - i != 2 || e[i].a != e[i + 1].b)   /* two uses, opposite directions */
            fail_msg("edge %d-%d: %d uses%s", e[i].a, e[i].b, j - i, j - i == 2 ? ", the same way" : "");
        edges++;
        i = j;
    }
    free(e);
    float (*pos)[3] = malloc((size_t)m->nverts * sizeof *pos);
    memcpy(pos, m->pos, (size_t)m->nverts * sizeof *pos);
    qsort(pos, (size_t)m->nverts, sizeof *pos, cmp_pos);
    for (int i = 1; i < m->nverts; i++)
        assert_true(memcmp(pos[i - 1], pos[i], sizeof pos[i]) != 0);
    free(pos);
    for (int i = 0; i < m->nverts; i++) {
        float d = dist_at(t, m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]);
        if (!(fabsf(d) <= tolerance))
            fail_msg("vertex %d at %g from the surface (tolerance %g)", i, d, tolerance);
    }
    return m->nverts - edges + m->ntris;
}

static void mesh_of(const char *src, int res, int euler, int want_split)
{
    Built b = build_ok(src);
    Mesh m;
    MeshStats st;
    char err[256];
    assert_true(mesh_build(b.scene, res, &m, &st, b.diag, err, sizeof err));
    assert_int_equal(st.triangles, m.ntris);
    assert_int_equal(st.vertices, m.nverts);
    assert_true(m.ntris > 0);
    int chi = check_mesh(&m, b.scene->dist, st.diagonal / 1000);
    if (chi != euler)
        fail_msg("%s at %d: V - E + F = %d, want %d", src, res, chi, euler);
    assert_true(st.vertex_error_max <= st.diagonal / 1000);
    if (want_split)
        assert_true(st.vertices_split > 0);
    assert_true(st.cells_evaluated < st.cells_total);
    mesh_free(&m);
    done(&b);
}

static void test_shapes(void **state)
{
    (void)state;
    mesh_of("scene sphere(1);", 24, 2, 0);
    mesh_of("scene box([0.8, 0.5, 0.3]).rotate_y(30).rotate_x(10);", 24, 2, 0);
    mesh_of("scene torus(1.0, 0.35).rotate_z(15);", 32, 0, 0);
    /* two balls, touching: one piece, a sphere's topology */
    mesh_of("scene sphere(0.5).translate([-0.5, 0, 0]) | sphere(0.5).translate([0.5, 0, 0]);", 20, 2, 0);
}

/* Ambiguous faces whose loops would share two edges: the cut keeps the
 * mesh manifold (docs/meshes.md, "How the mesh stays manifold"). */
static void test_cut_loops(void **state)
{
    (void)state;
    Built b = build_ok("import \"noise\";\nscene rough(sphere(0.75), 0.4, 5.0, 3);");
    int splits = 0;
    for (int res = 11; res <= 15; res++) {
        Mesh m;
        MeshStats st;
        char err[256];
        assert_true(mesh_build(b.scene, res, &m, &st, b.diag, err, sizeof err));
        /* topology only: this field is far from a distance (its gradient
         * nearly vanishes in places), where |d| at a vertex can pass the
         * diagonal / 1000 at such low resolutions (docs/meshes.md, limits) */
        check_mesh(&m, b.scene->dist, INFINITY);
        splits += st.vertices_split;
        mesh_free(&m);
    }
    assert_true(splits > 0);
    done(&b);
}

/* A gap of 0.02 between two boxes, under a cell of about 0.13: no corner
 * falls in it, so the grid joins the boxes; the search finds the gap (the
 * outside sign) and reports where. */
static void test_thin_gap(void **state)
{
    (void)state;
    Built b = build_ok("scene box([0.5, 0.5, 0.5]).translate([-0.51, 0, 0]) | "
                       "box([0.5, 0.5, 0.5]).translate([0.51, 0, 0]);");
    Mesh m;
    MeshStats st;
    char err[256];
    diag_clear(b.diag);
    assert_true(mesh_build(b.scene, 16, &m, &st, b.diag, err, sizeof err));
    assert_true(st.thin_cells > 0);
    assert_true(fabsf(st.thin_at[0]) < st.cell);
    assert_int_equal(diag_count(b.diag), 1);
    assert_non_null(strstr(diag_get(b.diag, 0)->msg, "thinner than the mesh grid"));
    mesh_free(&m);
    done(&b);
}

static void test_unbounded(void **state)
{
    (void)state;
    Built b = build_ok("scene plane([0, 1, 0], 0);");
    Mesh m;
    MeshStats st;
    char err[256] = "";
    assert_false(mesh_build(b.scene, 16, &m, &st, b.diag, err, sizeof err));
    assert_non_null(strstr(err, "intersect it with a box"));
    done(&b);
}

static void test_formats(void **state)
{
    (void)state;
    assert_int_equal(mesh_format_of("a.stl"), MESH_STL);
    assert_int_equal(mesh_format_of("dir.x/A.STL"), MESH_STL);
    assert_int_equal(mesh_format_of("a.obj"), MESH_OBJ);
    assert_int_equal(mesh_format_of("a.Ply"), MESH_PLY);
    assert_int_equal(mesh_format_of("a.png"), MESH_NONE);
    assert_int_equal(mesh_format_of("stl"), MESH_NONE);
    assert_int_equal(mesh_format_of("a.stl/b"), MESH_NONE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shapes),
        cmocka_unit_test(test_cut_loops),
        cmocka_unit_test(test_thin_gap),
        cmocka_unit_test(test_unbounded),
        cmocka_unit_test(test_formats),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
