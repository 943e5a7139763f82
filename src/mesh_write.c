/* mesh_write.c: a Mesh to a file (mesh.h): binary STL, OBJ, binary PLY.
 *
 * Every format goes through outfile.h, so a failed write leaves nothing
 * half-written and never harms an existing file.  Numbers in the binary
 * formats are little-endian IEEE floats and integers, written byte by
 * byte, whatever the host.  STL carries a facet normal per triangle (from
 * its vertices, counter-clockwise seen from outside); OBJ and PLY share
 * vertices, PLY adds red, green, blue bytes per vertex when the mesh has
 * colours.
 */
#include "mesh.h"

#include "outfile.h"

#include <errno.h>
#include <math.h>
#include <string.h>
#include <strings.h>

MeshFormat mesh_format_of(const char *path)
{
    const char *dot = path ? strrchr(path, '.') : NULL;
    if (!dot || strchr(dot, '/'))
        return MESH_NONE;
    if (!strcasecmp(dot, ".stl"))
        return MESH_STL;
    if (!strcasecmp(dot, ".obj"))
        return MESH_OBJ;
    if (!strcasecmp(dot, ".ply"))
        return MESH_PLY;
    return MESH_NONE;
}

static void put_u32(unsigned char *b, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[i] = (unsigned char)(v >> (8 * i));
}

static void put_f32(unsigned char *b, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    put_u32(b, v);
}

static bool write_stl(const Mesh *m, FILE *f, const char *header)
{
    unsigned char head[84];
    memset(head, ' ', 80);
    size_t hl = strlen(header);
    memcpy(head, header, hl < 80 ? hl : 80);
    if (hl >= 5 && !strncasecmp(header, "solid", 5))
        head[0] = 'S';                   /* an ASCII reader must not take it for one of its own */
    put_u32(head + 80, (uint32_t)m->ntris);
    if (fwrite(head, 1, sizeof head, f) != sizeof head)
        return false;
    unsigned char rec[50];
    for (int t = 0; t < m->ntris; t++) {
        const float *p[3];
        for (int k = 0; k < 3; k++)
            p[k] = m->pos + 3 * m->tris[3 * t + k];
        double u[3], v[3], n[3];
        for (int a = 0; a < 3; a++)
            u[a] = (double)p[1][a] - p[0][a], v[a] = (double)p[2][a] - p[0][a];
        n[0] = u[1] * v[2] - u[2] * v[1];
        n[1] = u[2] * v[0] - u[0] * v[2];
        n[2] = u[0] * v[1] - u[1] * v[0];
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int a = 0; a < 3; a++)
            put_f32(rec + 4 * a, len > 0 ? (float)(n[a] / len) : 0.0f);
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++)
                put_f32(rec + 12 + 12 * k + 4 * a, p[k][a]);
        rec[48] = rec[49] = 0;
        if (fwrite(rec, 1, sizeof rec, f) != sizeof rec)
            return false;
    }
    return true;
}

static bool write_obj(const Mesh *m, FILE *f, const char *header)
{
    if (fprintf(f, "# %s\n# %d vertices, %d triangles\n", header, m->nverts, m->ntris) < 0)
        return false;
    for (int i = 0; i < m->nverts; i++)
        if (fprintf(f, "v %.9g %.9g %.9g\n", m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]) < 0)
            return false;
    for (int t = 0; t < m->ntris; t++)
        if (fprintf(f, "f %d %d %d\n", m->tris[3 * t] + 1, m->tris[3 * t + 1] + 1,
                    m->tris[3 * t + 2] + 1) < 0)
            return false;
    return true;
}

static bool write_ply(const Mesh *m, FILE *f, const char *header)
{
    if (fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment %s\n"
                   "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n",
                header, m->nverts) < 0)
        return false;
    if (m->rgb && fputs("property uchar red\nproperty uchar green\nproperty uchar blue\n", f) < 0)
        return false;
    if (fprintf(f, "element face %d\nproperty list uchar int vertex_indices\nend_header\n",
                m->ntris) < 0)
        return false;
    unsigned char rec[15];
    for (int i = 0; i < m->nverts; i++) {
        for (int a = 0; a < 3; a++)
            put_f32(rec + 4 * a, m->pos[3 * i + a]);
        size_t len = 12;
        if (m->rgb) {
            memcpy(rec + 12, m->rgb + 3 * i, 3);
            len = 15;
        }
        if (fwrite(rec, 1, len, f) != len)
            return false;
    }
    unsigned char tri[13];
    tri[0] = 3;
    for (int t = 0; t < m->ntris; t++) {
        for (int k = 0; k < 3; k++)
            put_u32(tri + 1 + 4 * k, (uint32_t)m->tris[3 * t + k]);
        if (fwrite(tri, 1, sizeof tri, f) != sizeof tri)
            return false;
    }
    return true;
}

bool mesh_write(const Mesh *m, MeshFormat fmt, const char *path, const char *header, char *err,
                size_t errlen)
{
    /* a header is one line of text */
    char line[200];
    size_t k = 0;
    for (const char *c = header ? header : ""; *c && k + 1 < sizeof line; c++)
        line[k++] = *c == '\n' || *c == '\r' ? ' ' : *c;
    line[k] = 0;
    OutFile of;
    if (!outfile_open(&of, path, err, errlen))
        return false;
    errno = 0;
    bool ok = fmt == MESH_STL ? write_stl(m, of.f, line)
            : fmt == MESH_OBJ ? write_obj(m, of.f, line)
            : fmt == MESH_PLY ? write_ply(m, of.f, line) : false;
    if (!ok)
        errbuf_printf(err, errlen, "%s", errno ? strerror(errno) : "write error");
    return outfile_commit(&of, ok, err, errlen);
}
