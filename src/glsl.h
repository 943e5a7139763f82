/* glsl.h: the GLSL backend.
 *
 * Lowers a resolved Scene (its Shape tree, the AST bodies of the literals
 * and functions, the captured constant values) to GLSL text, independently
 * of the CPU tape, so the cross-check compares two lowerings.
 *
 * Targets (docs/glsl.md):
 *   GLSL_PASTE      the paste-box snippet: `float sdf(vec3 p)` (renamed by
 *                   entry) and `vec3 sdfColor(vec3 p)` when the scene has
 *                   colours; everything else prefixed sdfc_; no #version,
 *                   precision, main, uniform or #extension; valid GLSL ES
 *                   1.00 and 3.00 at once.
 *   GLSL_FULL       a whole GLSL ES 3.00 fragment shader: the snippet plus
 *                   the scene's camera, lights, materials, background and
 *                   the declared effects only; uniforms uResolution (vec2)
 *                   and uTime (float, declared when used).
 *   GLSL_SHADERTOY  the same as a mainImage(out vec4, in vec2) shader.
 * Only the helpers and effect functions the scene uses are emitted.
 */
#ifndef SDFC_GLSL_H
#define SDFC_GLSL_H

#include "scene.h"

typedef enum { GLSL_PASTE, GLSL_FULL, GLSL_SHADERTOY } GlslTarget;

typedef struct GlslOptions {
    GlslTarget target;
    const char *entry;          /* name of the distance function; NULL: "sdf" */
    const char *scene_name;     /* for the header comment; NULL: "<stdin>" */
    const RenderSettings *rs;   /* FULL/SHADERTOY: settings after command-line overrides; NULL: the scene's */
} GlslOptions;

/* The text, allocated in arena; NULL when the scene uses something the
 * target cannot express (a diagnostic at the source line says what). */
/* Whether name can be the distance function's name (--glsl-entry): a GLSL
 * identifier that is no keyword or built-in, not main, gl_*, sdfc_* or
 * containing "__". */
bool glsl_valid_entry(const char *name);

char *glsl_emit(const Scene *s, const GlslOptions *opt, DiagCtx *diag, Arena *arena);

/* The GLSL of one checked expression of the REPL (:glsl): for a shape, the
 * functions it needs and a `float sdfc_expr(vec3 p)`; for a value, the
 * expression itself.  A shape expression is evaluated in s (it may make
 * new shapes, as the session's own evaluation does); glsl_emit leaves its
 * scene as it is. */
char *glsl_emit_expr(Scene *s, const Expr *e, DiagCtx *diag, Arena *arena);

#endif
