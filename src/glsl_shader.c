/* glsl_shader.c: the whole-shader part of the GLSL backend.
 *
 * After the scene functions (src/glsl.c) a FULL or SHADERTOY shader needs
 * the camera of BRIEF §3, the marcher, normals and the shading pipeline of
 * the CPU renderer (src/render.h), with the scene's values written in as
 * constants.  Only what the scene declares is written: no sdfc_shadow
 * without a light's shadow, no sdfc_ao without ao, no fog without fog, no
 * reflection loop without a reflective material, no sample loop without
 * aa > 1, no uTime (nothing here animates).
 *
 * FULL writes linear light into fragColor (a float framebuffer in the
 * cross-check harness; the caller encodes); SHADERTOY encodes sRGB itself,
 * as Shadertoy shows fragColor as is.
 */
#include "glsl_priv.h"

#include <math.h>
#include <string.h>

typedef struct Lit { char s[48]; } Lit;

static Lit f1(float v)
{
    Lit l;
    glsl_format_float(l.s, v);
    return l;
}

static void vec3_lit(GlslBuf *b, const float v[3])
{
    gbuf_printf(b, "vec3(%s, %s, %s)", f1(v[0]).s, f1(v[1]).s, f1(v[2]).s);
}

static bool any_shadow(const Scene *s)
{
    for (int i = 0; i < s->nlights; i++)
        if (s->lights[i].shadow != SHADOW_NONE)
            return true;
    return false;
}

static void write_constants(GlslBuf *b, const Scene *s, const RenderSettings *rs)
{
    const Camera *c = &s->camera;
    gbuf_puts(b, "\n// ---- camera, marcher and shading (the CPU renderer's model) ----\n");
    gbuf_puts(b, "const vec3 sdfc_CAM_FROM = "); vec3_lit(b, c->from); gbuf_puts(b, ";\n");
    gbuf_puts(b, "const vec3 sdfc_CAM_AT = "); vec3_lit(b, c->at); gbuf_puts(b, ";\n");
    float up[3] = {c->up[0], c->up[1], c->up[2]};
    if (up[0] == 0 && up[1] == 0 && up[2] == 0)
        up[1] = 1;
    gbuf_puts(b, "const vec3 sdfc_CAM_UP = "); vec3_lit(b, up); gbuf_puts(b, ";\n");
    gbuf_printf(b, "const float sdfc_TAN_HALF_FOV = %s;\n",
                f1((float)tan(c->fov * M_PI / 360.0)).s);
    gbuf_printf(b, "const float sdfc_LIPSCHITZ = %s;\n", f1(s->lipschitz >= 1 ? s->lipschitz : 1).s);
    gbuf_printf(b, "const float sdfc_EPS = %s;        // hit: d < eps * t * pixel footprint\n", f1(rs->eps).s);
    gbuf_printf(b, "const float sdfc_EPS_FLOOR = %s;  // ... or d < this\n", f1(rs->eps_floor).s);
    gbuf_printf(b, "const int sdfc_MAX_STEPS = %d;\n", rs->max_steps > 0 ? rs->max_steps : 1);
    gbuf_printf(b, "const float sdfc_MAX_DIST = %s;\n", f1(rs->max_dist).s);
    if (rs->relax > 1)
        gbuf_printf(b, "const float sdfc_RELAX = %s;\n", f1(rs->relax).s);
    gbuf_puts(b, "const vec3 sdfc_BACKGROUND = "); vec3_lit(b, rs->background); gbuf_puts(b, ";\n");
    gbuf_puts(b, "const vec3 sdfc_AMBIENT = "); vec3_lit(b, rs->ambient); gbuf_puts(b, ";\n");
}

/* t along the ray, or -1.0 for a miss; the field is stepped by d / L. */
static void write_march(GlslBuf *b, const RenderSettings *rs, const char *dist)
{
    gbuf_puts(b, "// sphere tracing: t_{n+1} = t_n + f(r(t_n)) / L until f is below the pixel cone\n"
                 "float sdfc_march(vec3 ro, vec3 rd, float pixel) {\n"
                 "    float t = 0.0;\n");
    if (rs->relax > 1)
        gbuf_puts(b, "    float omega = sdfc_RELAX;\n"
                     "    float prev = 0.0;\n"
                     "    float step = 0.0;\n");
    gbuf_puts(b, "    for (int i = 0; i < sdfc_MAX_STEPS; i++) {\n");
    gbuf_printf(b, "        float d = %s(ro + rd * t) / sdfc_LIPSCHITZ;\n", dist);
    gbuf_puts(b, "        if (d < max(sdfc_EPS * t * pixel, sdfc_EPS_FLOOR)) return t;\n");
    if (rs->relax > 1)
        gbuf_puts(b, "        // over-relaxation; when the spheres stop overlapping, step back to plain tracing\n"
                     "        if (omega > 1.0 && d + prev < step) {\n"
                     "            t -= step - step / omega;\n"
                     "            step = step / omega;\n"
                     "            omega = 1.0;\n"
                     "        } else {\n"
                     "            step = d * omega;\n"
                     "            t += step;\n"
                     "        }\n"
                     "        prev = d;\n");
    else
        gbuf_puts(b, "        t += d;\n");
    gbuf_puts(b, "        if (t > sdfc_MAX_DIST) return -1.0;\n"
                 "    }\n"
                 "    return -1.0;\n"
                 "}\n");
}

static void write_normal(GlslBuf *b, const RenderSettings *rs, const char *dist)
{
    gbuf_puts(b, "// the normal: the gradient of the field, by differences of step h\n"
                 "vec3 sdfc_normal(vec3 p, float h) {\n");
    if (rs->normals == NORMALS_TETRA) {
        gbuf_printf(b, "    vec2 k = vec2(1.0, -1.0);\n"
                       "    vec3 g = k.xyy * %s(p + k.xyy * h) + k.yyx * %s(p + k.yyx * h)\n"
                       "           + k.yxy * %s(p + k.yxy * h) + k.xxx * %s(p + k.xxx * h);\n",
                    dist, dist, dist, dist);
    } else {
        gbuf_printf(b, "    vec3 g = vec3(%s(p + vec3(h, 0.0, 0.0)) - %s(p - vec3(h, 0.0, 0.0)),\n"
                       "                  %s(p + vec3(0.0, h, 0.0)) - %s(p - vec3(0.0, h, 0.0)),\n"
                       "                  %s(p + vec3(0.0, 0.0, h)) - %s(p - vec3(0.0, 0.0, h)));\n",
                    dist, dist, dist, dist, dist, dist);
    }
    gbuf_puts(b, "    float l = length(g);\n"
                 "    return l > 0.0 ? g / l : vec3(0.0, 1.0, 0.0);\n"
                 "}\n");
}

static void write_shadow(GlslBuf *b, const char *dist)
{
    gbuf_puts(b, "// light reaching p along l: 0 or 1 (hard), a penumbra k * d / t (soft)\n"
                 "float sdfc_shadow(vec3 p, vec3 l, float tmax, float k, bool soft) {\n"
                 "    float res = 1.0;\n"
                 "    float t = 0.0;\n"
                 "    for (int i = 0; i < sdfc_MAX_STEPS; i++) {\n");
    gbuf_printf(b, "        float d = %s(p + l * t) / sdfc_LIPSCHITZ;\n", dist);
    gbuf_puts(b, "        if (d < sdfc_EPS_FLOOR) return 0.0;\n"
                 "        if (soft && t > 0.0) res = min(res, k * d / t);\n"
                 "        t += d;\n"
                 "        if (t > tmax) break;\n"
                 "    }\n"
                 "    return clamp(res, 0.0, 1.0);\n"
                 "}\n");
}

static void write_ao(GlslBuf *b, const RenderSettings *rs, const char *dist)
{
    gbuf_printf(b, "// ambient occlusion: how much the field at n * h falls short of h\n"
                   "float sdfc_ao(vec3 p, vec3 n) {\n"
                   "    float occ = 0.0;\n"
                   "    float w = 1.0;\n"
                   "    for (int i = 1; i <= %d; i++) {\n"
                   "        float h = %s * float(i) / %s;\n"
                   "        occ += w * max(h - %s(p + n * h), 0.0);\n"
                   "        w *= 0.5;\n"
                   "    }\n"
                   "    return clamp(1.0 - occ / %s, 0.0, 1.0);\n"
                   "}\n",
                rs->ao, f1(rs->ao_radius).s, f1((float)rs->ao).s, dist, f1(rs->ao_radius).s);
}

static void write_shade(GlslBuf *b, const Scene *s, const RenderSettings *rs, const GlslSceneFns *fns)
{
    gbuf_puts(b, "// the colour of the surface point p seen along rd, linear light\n"
                 "vec3 sdfc_shade(vec3 p, vec3 rd, float t, float pixel, out float reflectivity) {\n"
                 "    vec3 n = sdfc_normal(p, max(sdfc_EPS_FLOOR, sdfc_EPS * t * pixel));\n");
    if (fns->surface) {
        gbuf_printf(b, "    sdfc_Surface m = %s(p);\n", fns->surface);
    } else {
        const Material *m = &material_default;
        gbuf_printf(b, "    sdfc_Surface m = sdfc_Surface(0.0, vec3(%s, %s, %s), vec4(%s, %s, %s, %s), vec3(%s, %s, %s));\n",
                    f1(m->v[MAT_R]).s, f1(m->v[MAT_G]).s, f1(m->v[MAT_B]).s, f1(m->v[MAT_DIFFUSE]).s,
                    f1(m->v[MAT_SPECULAR]).s, f1(m->v[MAT_SHININESS]).s, f1(m->v[MAT_REFLECT]).s,
                    f1(m->v[MAT_EMIT_R]).s, f1(m->v[MAT_EMIT_G]).s, f1(m->v[MAT_EMIT_B]).s);
    }
    gbuf_puts(b, "    reflectivity = m.brdf.w;\n"
                 "    vec3 lift = p + n * max(2.0 * sdfc_EPS_FLOOR, 2.0 * sdfc_EPS * t * pixel);\n");
    if (rs->ao > 0)
        gbuf_puts(b, "    float occlusion = sdfc_ao(p, n);\n");
    else
        gbuf_puts(b, "    float occlusion = 1.0;\n");
    gbuf_puts(b, "    vec3 col = m.color * m.brdf.x * sdfc_AMBIENT * occlusion;\n"
                 "    vec3 l;\n"
                 "    vec3 radiance;\n"
                 "    float tmax;\n"
                 "    float lit;\n");
    for (int i = 0; i < s->nlights; i++) {
        const Light *L = &s->lights[i];
        float c[3] = {L->color[0] * L->intensity, L->color[1] * L->intensity, L->color[2] * L->intensity};
        gbuf_printf(b, "    // light %d\n", i + 1);
        if (L->kind == LIGHT_POINT) {
            gbuf_puts(b, "    l = "); vec3_lit(b, L->pos); gbuf_puts(b, " - p;\n");
            gbuf_puts(b, "    tmax = length(l);\n"
                         "    l = l / max(tmax, 1e-20);\n"
                         "    radiance = ");
            vec3_lit(b, c);
            gbuf_puts(b, " / max(tmax * tmax, 1e-20);\n");
        } else {
            float d[3] = {-L->dir[0], -L->dir[1], -L->dir[2]};
            gbuf_puts(b, "    l = normalize("); vec3_lit(b, d); gbuf_puts(b, ");\n");
            gbuf_puts(b, "    tmax = sdfc_MAX_DIST;\n    radiance = "); vec3_lit(b, c); gbuf_puts(b, ";\n");
        }
        gbuf_puts(b, "    lit = max(dot(n, l), 0.0);\n");
        if (L->shadow != SHADOW_NONE)
            gbuf_printf(b, "    if (lit > 0.0) lit *= sdfc_shadow(lift, l, tmax, %s, %s);\n",
                        f1(L->shadow_k).s, L->shadow == SHADOW_SOFT ? "true" : "false");
        gbuf_puts(b, "    col += radiance * lit * m.color * m.brdf.x;\n"
                     "    if (m.brdf.y > 0.0 && lit > 0.0)\n"
                     "        col += radiance * lit * m.brdf.y * pow(max(dot(n, normalize(l - rd)), 0.0), m.brdf.z);\n");
    }
    gbuf_puts(b, "    col += m.emission;\n");
    if (rs->fog > 0) {
        gbuf_printf(b, "    col = mix("); vec3_lit(b, rs->fog_color);
        gbuf_printf(b, ", col, exp(-%s * t));\n", f1(rs->fog).s);
    }
    gbuf_puts(b, "    return col;\n}\n");
}

static void write_pixel(GlslBuf *b, const Scene *s, const RenderSettings *rs)
{
    bool reflect = s->has_reflect && rs->bounces > 0;
    gbuf_puts(b, "// the ray of BRIEF §3 through (px, py), pixels from the top left corner\n"
                 "vec3 sdfc_pixel(vec2 res, float px, float py) {\n"
                 "    vec3 fw = normalize(sdfc_CAM_AT - sdfc_CAM_FROM);\n"
                 "    vec3 right = normalize(cross(fw, sdfc_CAM_UP));\n"
                 "    vec3 up = cross(right, fw);\n"
                 "    float x = (2.0 * px / res.x - 1.0) * (res.x / res.y) * sdfc_TAN_HALF_FOV;\n"
                 "    float y = (1.0 - 2.0 * py / res.y) * sdfc_TAN_HALF_FOV;\n"
                 "    vec3 ro = sdfc_CAM_FROM;\n"
                 "    vec3 rd = normalize(fw + x * right + y * up);\n"
                 "    float pixel = 2.0 * sdfc_TAN_HALF_FOV / res.y;   // footprint of a pixel at t = 1\n"
                 "    float t = sdfc_march(ro, rd, pixel);\n"
                 "    if (t < 0.0) return sdfc_BACKGROUND;\n"
                 "    float reflectivity;\n"
                 "    vec3 col = sdfc_shade(ro + rd * t, rd, t, pixel, reflectivity);\n");
    if (reflect) {
        gbuf_printf(b, "    float weight = 1.0;\n"
                       "    for (int bounce = 0; bounce < %d; bounce++) {\n"
                       "        if (reflectivity <= 0.0) break;\n"
                       "        weight *= reflectivity;\n"
                       "        vec3 p = ro + rd * t;\n"
                       "        vec3 n = sdfc_normal(p, max(sdfc_EPS_FLOOR, sdfc_EPS * t * pixel));\n"
                       "        ro = p + n * max(2.0 * sdfc_EPS_FLOOR, 2.0 * sdfc_EPS * t * pixel);\n"
                       "        rd = reflect(rd, n);\n"
                       "        float tr = sdfc_march(ro, rd, pixel);\n"
                       "        vec3 rc = sdfc_BACKGROUND;\n"
                       "        if (tr >= 0.0) {\n"
                       "            t = tr;\n"
                       "            rc = sdfc_shade(ro + rd * t, rd, t, pixel, reflectivity);\n"
                       "        } else {\n"
                       "            reflectivity = 0.0;\n"
                       "        }\n"
                       "        col = mix(col, rc, weight);\n"
                       "    }\n",
                    rs->bounces);
    }
    gbuf_puts(b, "    return col;\n}\n");
}

static void write_main(GlslBuf *b, const RenderSettings *rs, GlslTarget target)
{
    int aa = rs->aa > 1 ? rs->aa : 1;
    bool toy = target == GLSL_SHADERTOY;
    const char *res = toy ? "iResolution.xy" : "uResolution";
    const char *fc = toy ? "fragCoord" : "gl_FragCoord.xy";
    if (toy)
        gbuf_puts(b, "vec3 sdfc_srgb(vec3 c) {\n"
                     "    c = clamp(c, 0.0, 1.0);\n"
                     "    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));\n"
                     "}\n"
                     "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n");
    else
        gbuf_puts(b, "void main() {\n");
    /* gl_FragCoord is the pixel centre, y up: column i = x - 1/2, row j from the top = H - y - 1/2 */
    gbuf_printf(b, "    vec2 res = %s;\n"
                   "    float i = %s.x - 0.5;\n"
                   "    float j = res.y - %s.y - 0.5;\n", res, fc, fc);
    if (aa > 1) {
        gbuf_printf(b, "    vec3 col = vec3(0.0);\n"
                       "    for (int sy = 0; sy < %d; sy++) {\n"
                       "        for (int sx = 0; sx < %d; sx++) {\n"
                       "            col += sdfc_pixel(res, i + (float(sx) + 0.5) / %s, j + (float(sy) + 0.5) / %s);\n"
                       "        }\n"
                       "    }\n"
                       "    col /= %s;\n",
                    aa, aa, f1((float)aa).s, f1((float)aa).s, f1((float)(aa * aa)).s);
    } else {
        gbuf_puts(b, "    vec3 col = sdfc_pixel(res, i + 0.5, j + 0.5);\n");
    }
    gbuf_printf(b, "    fragColor = vec4(%s, 1.0);\n}\n", toy ? "sdfc_srgb(col)" : "col");
}

void glsl_write_shader(GlslBuf *out, const Scene *s, const RenderSettings *rs,
                       GlslTarget target, const GlslSceneFns *fns)
{
    if (target == GLSL_FULL)
        gbuf_puts(out, "\nuniform vec2 uResolution;\nout vec4 fragColor;\n");
    if (!fns->surface)
        gbuf_puts(out, "struct sdfc_Surface { float d; vec3 color; vec4 brdf; vec3 emission; };\n");
    write_constants(out, s, rs);
    write_march(out, rs, fns->dist);
    write_normal(out, rs, fns->dist);
    if (any_shadow(s))
        write_shadow(out, fns->dist);
    if (rs->ao > 0)
        write_ao(out, rs, fns->dist);
    write_shade(out, s, rs, fns);
    write_pixel(out, s, rs);
    write_main(out, rs, target);
}
