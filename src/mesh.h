/* mesh.h: a triangle mesh of a scene's surface, by dual contouring
 * (docs/meshes.md).
 *
 * The scene's distance tape is contoured over a grid on its bounds
 * (scene_bounds, padded by a cell and a bit), with --mesh-res cells along
 * the longest side.  Cells that interval arithmetic proves to be wholly
 * inside or outside are skipped by an octree walk, so the work follows the
 * surface, not the volume.  In each cell that the surface crosses, the
 * crossings of the cell's edges are joined, face by face, into loops (one
 * loop per sheet of the surface in the cell, ambiguous faces decided by the
 * bilinear saddle of their four corners, the same on both sides); each loop
 * gets a vertex, placed where the tangent planes at its crossings meet (a
 * quadratic error function solved by a truncated eigen-decomposition
 * towards the crossings' mean, the vertex kept in its cell), so sharp edges
 * and corners stay sharp.  Every crossed grid edge gives a polygon through
 * the vertices of its four cells.  A loop that meets a neighbour's loop
 * twice across an ambiguous face is cut into arcs, a vertex each, so that
 * no two polygons share more than one edge: the mesh is closed, manifold
 * and oriented with normals outward, whatever the scene.
 *
 * Surface thinner than the grid can slip between corners; cells that show
 * no crossing but hold points of the other sign (found by subdividing them
 * with the field's Lipschitz bound) are counted and reported as a warning.
 *
 * The writers (mesh_write.c) go through outfile.h: binary STL, OBJ, and
 * binary PLY with per-vertex colours when the scene has materials.
 * Nothing here prints except mesh_stats_print; warnings go to the DiagCtx.
 */
#ifndef SDFC_MESH_H
#define SDFC_MESH_H

#include "diag.h"
#include "scene.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

enum { MESH_RES_DEFAULT = 128, MESH_RES_MIN = 4, MESH_RES_MAX = 2048 };

typedef enum MeshFormat { MESH_NONE, MESH_STL, MESH_OBJ, MESH_PLY } MeshFormat;

/* The format of an output path by its extension (.stl, .obj, .ply, any
 * case); MESH_NONE for anything else. */
MeshFormat mesh_format_of(const char *path);

typedef struct Mesh {
    int nverts, ntris;
    float *pos;                  /* x, y, z per vertex */
    unsigned char *rgb;          /* r, g, b per vertex (sRGB-encoded), or NULL */
    int32_t *tris;               /* three vertices per triangle, counter-clockwise
                                    seen from outside */
} Mesh;

typedef struct MeshStats {
    int grid[3];                 /* cells along x, y, z */
    double cell;                 /* cell size */
    long long cells_total;       /* grid[0] * grid[1] * grid[2] */
    long long boxes_interval;    /* octree boxes evaluated by interval arithmetic */
    long long cells_evaluated;   /* grid cells whose corners were evaluated */
    long long cells_surface;     /* cells crossed by the surface */
    long long evals_point;       /* point evaluations of the distance tape */
    long long evals_grad;        /* gradient evaluations (dual numbers) */
    int vertices_split;          /* vertices added by cutting loops (manifold) */
    int vertices_fan;            /* centroids added where no triangulation was fat */
    long long thin_cells;        /* cells holding surface the grid missed */
    float thin_at[3];            /* the first of them: its centre */
    int triangles, vertices;
    double vertex_error_max;     /* max |d| at the written vertices */
    double diagonal;             /* of the scene's bounds */
    double time_ms;
} MeshStats;

/* Builds the mesh of s at res cells along the longest side of its bounds.
 * false with a reason in err (an unbounded scene, memory); warnings (thin
 * parts) go to diag without a location. */
bool mesh_build(const Scene *s, int res, Mesh *out, MeshStats *st, DiagCtx *diag, char *err,
                size_t errlen);
void mesh_free(Mesh *m);

/* Writes m to path in format f, whole or not at all (outfile.h); header is
 * a line of text for the file's comment or header field. */
bool mesh_write(const Mesh *m, MeshFormat f, const char *path, const char *header, char *err,
                size_t errlen);

/* The --stats lines, `name: value` (docs/cli.md, "Meshes"). */
void mesh_stats_print(const MeshStats *st, FILE *out);

/* The lines --help shows for meshes. */
extern const char mesh_usage[];

#endif
