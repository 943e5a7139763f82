/* glsl_priv.h: what the two halves of the GLSL backend share.
 *
 * src/glsl.c lowers the shape tree to GLSL functions (the paste snippet);
 * src/glsl_shader.c writes the rest of a whole shader around it (camera,
 * marcher, normals, shading, the declared effects, main/mainImage).  Text
 * is collected in a StrBuf (mem.h) and copied into the
 * caller's arena at the end.
 */
#ifndef SDFC_GLSL_PRIV_H
#define SDFC_GLSL_PRIV_H

#include "glsl.h"

#include <stddef.h>

/* A GLSL float literal that reads back as exactly v (always with a decimal
 * point; negative values start with '-'), written into buf (>= 48 bytes). */
void glsl_format_float(char *buf, float v);

/* The names of the scene functions a whole shader calls. */
typedef struct GlslSceneFns {
    const char *dist;           /* float NAME(vec3 p) */
    const char *surface;        /* sdfc_Surface NAME(vec3 p), or NULL without materials */
    bool moving;                /* they read sdfc_time: the bounds (found at one time)
                                   do not hold, so rays are not clipped */
} GlslSceneFns;

/* Appends the part of a FULL or SHADERTOY shader after the scene functions. */
void glsl_write_shader(StrBuf *out, const Scene *s, const RenderSettings *rs,
                       GlslTarget target, const GlslSceneFns *fns);

#endif
