/* glsl_shader.c: the whole-shader part of the GLSL backend (placeholder). */
#include "glsl_priv.h"

void glsl_write_shader(GlslBuf *out, const Scene *s, const RenderSettings *rs,
                       GlslTarget target, const GlslSceneFns *fns)
{
    (void)s; (void)rs; (void)target; (void)fns;
    gbuf_puts(out, "");
}
