/* glsl_shader.c: the whole-shader part of the GLSL backend.
 *
 * After the scene functions (src/glsl.c) a FULL or SHADERTOY shader needs
 * the camera of docs/rendering.md and the renderer of src/render.c, step for
 * step: the ray clipped to the scene's bounding box, the over-relaxed sphere
 * tracer with its fallback (d / L, to the cone max(eps * footprint * t,
 * floor)), the silhouette refinement (probes along the secant, plain steps,
 * the sign change bisected), normals by the same differences and step, the same secondary
 * ray offsets, the same lighting sums, AO weights, shadow penumbra, fog and
 * reflection blend.  GLSL has no recursion, so reflections are the loop
 * col = sum over depths of (product of the reflectivities and fog factors
 * above) * (local colour), which is the CPU's recursion unrolled.
 *
 * Only what the scene declares is written: no sdfc_shadow without a light's
 * shadow, no sdfc_ao without ao, no fog without fog, no reflection loop
 * without a reflective material, no sample loop without aa > 1; time is
 * the uniform sdfc_time, declared by glsl.c only when the scene reads it.  The pixel footprint comes from the resolution
 * at run time, so a shader rendered at another size marches like a CPU
 * render at that size.
 *
 * FULL writes linear light into fragColor (a float framebuffer in the
 * cross-check harness); SHADERTOY encodes sRGB itself, as Shadertoy shows
 * fragColor as is.  Normals `dual` (exact derivatives of the tape) have no
 * GLSL counterpart: central differences are written instead.
 */
#include "glsl_priv.h"
#include "render.h"

#include <math.h>
#include <string.h>

typedef struct Lit { char s[48]; } Lit;

static Lit f1(float v)
{
    Lit l;
    glsl_format_float(l.s, v);
    return l;
}

static void vec3_lit(StrBuf *b, const float v[3])
{
    strbuf_printf(b, "vec3(%s, %s, %s)", f1(v[0]).s, f1(v[1]).s, f1(v[2]).s);
}

static bool any_shadow(const Scene *s)
{
    for (int i = 0; i < s->nlights; i++)
        if (s->lights[i].shadow != SHADOW_NONE)
            return true;
    return false;
}

/* The marching parameters as render.c's march_params derives them. */
typedef struct Params {
    float tan_half, eps, eps_floor, relax, max_dist, lipschitz;
    float refine;                        /* silhouette threshold in pixels; 0: off */
    int max_steps;
} Params;

static Params params(const Scene *s, const RenderSettings *given)
{
    RenderSettings rs = settings_resolved(given);
    Params p;
    p.tan_half = (float)camera_tan_half_fov(&s->camera);
    p.eps = rs.eps;
    p.eps_floor = rs.eps_floor;
    p.relax = rs.relax;
    p.max_dist = rs.max_dist;
    p.lipschitz = s->lipschitz >= 1 ? s->lipschitz : 1.0f;
    p.max_steps = rs.max_steps;
    MarchParams mp = march_params(s, &rs);
    p.refine = mp.eps_refine > 0 ? mp.eps_refine / mp.footprint : 0.0f;
    return p;
}

/* The camera basis of settings.h, printed as float constants. */
static void camera_basis_f(const Camera *cam, float fw[3], float rt[3], float up[3])
{
    double f[3], r[3], u[3];
    camera_basis(cam, f, r, u);
    for (int i = 0; i < 3; i++) {
        fw[i] = (float)f[i];
        rt[i] = (float)r[i];
        up[i] = (float)u[i];
    }
}

static void write_constants(StrBuf *b, const Scene *s, const RenderSettings *rs, const Params *p)
{
    float fw[3], rt[3], up[3];
    camera_basis_f(&s->camera, fw, rt, up);
    strbuf_puts(b, "\n// ---- camera, marcher and shading: src/render.c's model ----\n");
    strbuf_puts(b, "const vec3 sdfc_CAM_FROM = "); vec3_lit(b, s->camera.from); strbuf_puts(b, ";\n");
    strbuf_printf(b, "const bool sdfc_CAM_INSIDE = %s;   // the camera starts inside a solid\n",
                camera_inside(s) ? "true" : "false");
    strbuf_puts(b, "const vec3 sdfc_CAM_FORWARD = "); vec3_lit(b, fw); strbuf_puts(b, ";\n");
    strbuf_puts(b, "const vec3 sdfc_CAM_RIGHT = "); vec3_lit(b, rt); strbuf_puts(b, ";\n");
    strbuf_puts(b, "const vec3 sdfc_CAM_UP = "); vec3_lit(b, up); strbuf_puts(b, ";\n");
    strbuf_printf(b, "const float sdfc_TAN_HALF_FOV = %s;\n", f1(p->tan_half).s);
    strbuf_printf(b, "const float sdfc_LIPSCHITZ = %s;   // the marcher steps by d / L\n", f1(p->lipschitz).s);
    strbuf_printf(b, "const float sdfc_EPS = %s;         // hit: d < eps * footprint * t (in pixels) ...\n", f1(p->eps).s);
    strbuf_printf(b, "const float sdfc_EPS_FLOOR = %s;   // ... or d < this\n", f1(p->eps_floor).s);
    strbuf_printf(b, "const int sdfc_MAX_STEPS = %d;\n", p->max_steps);
    strbuf_printf(b, "const float sdfc_MAX_DIST = %s;\n", f1(p->max_dist).s);
    if (p->relax > 1)
        strbuf_printf(b, "const float sdfc_RELAX = %s;       // over-relaxation\n", f1(p->relax).s);
    if (p->refine > 0)
        strbuf_printf(b, "const float sdfc_REFINE = %s;   // silhouettes: refined to d < this * footprint * t\n",
                    f1(p->refine).s);
    const float *bg = rs->fog > 0 ? rs->fog_color : rs->background;
    strbuf_puts(b, "const vec3 sdfc_BACKGROUND = "); vec3_lit(b, bg); strbuf_puts(b, ";\n");
    strbuf_puts(b, "const vec3 sdfc_AMBIENT = "); vec3_lit(b, rs->ambient); strbuf_puts(b, ";\n");
    float blo[3], bhi[3];
    if (scene_bounds(s, blo, bhi)) {
        float lo[3], hi[3];
        for (int i = 0; i < 3; i++) {
            float ext = fmaxf(fabsf(blo[i]), fabsf(bhi[i]));
            lo[i] = blo[i] - ext * 1e-5f;
            hi[i] = bhi[i] + ext * 1e-5f;
        }
        strbuf_puts(b, "const vec3 sdfc_BOX_LO = "); vec3_lit(b, lo); strbuf_puts(b, ";   // the scene's bounds\n");
        strbuf_puts(b, "const vec3 sdfc_BOX_HI = "); vec3_lit(b, hi); strbuf_puts(b, ";\n");
    }
    strbuf_puts(b, "float sdfc_footprint;   // a pixel's size at unit distance, 2 tan(fov/2) / height\n");
}

static void write_clip(StrBuf *b)
{
    strbuf_puts(b, "// the part [t0, t1] of a ray inside the scene's box, padded by the hit threshold\n"
                 "bool sdfc_slab(float o, float d, float lo, float hi, inout float t0, inout float t1) {\n"
                 "    if (d == 0.0) return o >= lo && o <= hi;\n"
                 "    float a = (lo - o) / d;\n"
                 "    float c = (hi - o) / d;\n"
                 "    t0 = max(t0, min(a, c));\n"
                 "    t1 = min(t1, max(a, c));\n"
                 "    return true;\n"
                 "}\n"
                 "bool sdfc_clip(vec3 o, vec3 d, out float t0, inout float t1) {\n"
                 "    float pad = max(sdfc_EPS * sdfc_footprint * sdfc_MAX_DIST, sdfc_EPS_FLOOR) * 2.0 + 1.0e-4;\n"
                 "    vec3 lo = sdfc_BOX_LO - pad;\n"
                 "    vec3 hi = sdfc_BOX_HI + pad;\n"
                 "    t0 = 0.0;\n"
                 "    if (!sdfc_slab(o.x, d.x, lo.x, hi.x, t0, t1)) return false;\n"
                 "    if (!sdfc_slab(o.y, d.y, lo.y, hi.y, t0, t1)) return false;\n"
                 "    if (!sdfc_slab(o.z, d.z, lo.z, hi.z, t0, t1)) return false;\n"
                 "    return t0 <= t1;\n"
                 "}\n");
}

/* t along the ray, or -1.0 for a miss: the plain marcher (refinement off). */
static void write_march_plain(StrBuf *b, const Scene *s, const Params *p, const char *dist)
{
    bool relax = p->relax > 1;
    strbuf_puts(b, "// sphere tracing: t_{n+1} = t_n + |f(r(t_n))| / L until f is below the pixel cone\n"
                 "float sdfc_march(vec3 ro, vec3 rd) {\n"
                 "    float tmax = sdfc_MAX_DIST;\n");
    if (s->bounded)
        strbuf_puts(b, "    float t = 0.0;\n"
                     "    if (!sdfc_clip(ro, rd, t, tmax)) return -1.0;\n");
    else
        strbuf_puts(b, "    float t = 0.0;\n");
    if (relax)
        strbuf_puts(b, "    float omega = sdfc_RELAX;\n"
                     "    float t_prev = t;\n"
                     "    float r_prev = 0.0;\n"
                     "    float step = 0.0;\n");
    strbuf_puts(b, "    for (int i = 0; i < sdfc_MAX_STEPS; i++) {\n");
    strbuf_printf(b, "        float d = %s(ro + rd * t);\n", dist);
    strbuf_puts(b, "        if (isnan(d)) return -1.0;\n"
                 "        float r = abs(d) / sdfc_LIPSCHITZ;\n");
    if (relax) {
        strbuf_puts(b, "        if (omega > 1.0 && step > 0.0 && (r + r_prev < step || d < 0.0)) {\n"
                     "            // the balls do not overlap: back to the last safe point, plain steps\n"
                     "            omega = 1.0;\n"
                     "            step = r_prev;\n"
                     "            t = t_prev + r_prev;\n"
                     "        } else {\n"
                     "            if (d < max(max(sdfc_EPS * sdfc_footprint * t, sdfc_EPS_FLOOR), 1.0e-30)) return t;\n"
                     "            t_prev = t;\n"
                     "            r_prev = r;\n"
                     "            step = omega * r;\n"
                     "            t += step;\n"
                     "            if (t > tmax) {\n"
                     "                if (omega > 1.0 && t_prev + r < tmax) {\n"
                     "                    omega = 1.0;\n"
                     "                    step = r;\n"
                     "                    t = t_prev + r;\n"
                     "                } else {\n"
                     "                    return -1.0;\n"
                     "                }\n"
                     "            }\n"
                     "        }\n");
    } else {
        strbuf_puts(b, "        if (d < max(max(sdfc_EPS * sdfc_footprint * t, sdfc_EPS_FLOOR), 1.0e-30)) return t;\n"
                     "        t += r;\n"
                     "        if (t > tmax) return -1.0;\n");
    }
    strbuf_puts(b, "    }\n"
                 "    return -1.0;\n"
                 "}\n");
}

/* The marcher of src/render.c with its silhouette refinement, phase for
 * phase (docs/rendering.md, "Marching"); t along the ray, or -1.0 for a
 * miss.  The CPU's packet of rays is one ray here. */
static void write_march(StrBuf *b, const Scene *s, const Params *p, const char *dist)
{
    if (!(p->refine > 0)) {
        write_march_plain(b, s, p, dist);
        return;
    }
    strbuf_puts(b, "// looks ahead of t (distance d > 0) along the secant of the last two samples\n"
                 "void sdfc_probe(float d, inout float t, inout float t_prev, inout float d_prev, float tmax) {\n"
                 "    float r = d / sdfc_LIPSCHITZ;\n"
                 "    float ahead = 2.0 * r;\n"
                 "    if (d_prev > d && t > t_prev) ahead = max(ahead, d * (t - t_prev) / (d_prev - d) * 1.05);\n"
                 "    ahead = min(ahead, 256.0 * r);\n"
                 "    t_prev = t;\n"
                 "    d_prev = d;\n"
                 "    t += ahead;\n"
                 "    if (t > tmax && t_prev < tmax) t = tmax;\n"
                 "}\n");
    strbuf_puts(b, "// sphere tracing by |d| / L to the pixel cone, then the silhouette refined:\n"
                 "// phase 0 march, 1 refine (plain steps), 2 probe ahead, 3 bisect the sign change\n"
                 "float sdfc_march(vec3 ro, vec3 rd) {\n"
                 "    float tmax = sdfc_MAX_DIST;\n"
                 "    float t = 0.0;\n");
    if (s->bounded)
        strbuf_puts(b, "    if (!sdfc_clip(ro, rd, t, tmax)) return -1.0;\n");
    strbuf_printf(b, "    float omega = %s;\n", p->relax > 1 ? "sdfc_RELAX" : "1.0");
    strbuf_puts(b, "    float t_prev = t, d_prev = 1.0e30, r_prev = 0.0, step = 0.0, sgn = 1.0;\n"
                 "    float lo = 0.0, hi = 0.0, dlo = 0.0, dhi = 0.0;\n"
                 "    int phase = 0, mode = 0, extra = 0, refined = 0, side = 0, steps = 0;\n"
                 "    bool boosted = false, glide_failed = false;\n"
                 "    for (int i = 0; i < sdfc_MAX_STEPS + 320; i++) {\n");
    strbuf_printf(b, "        float d = %s(ro + rd * t);\n", dist);
    strbuf_puts(b, "        steps++;\n"
                 "        if (isnan(d)) return -1.0;\n"
                 "        if (steps == 1 && d < 0.0) sgn = -1.0;   // starts inside a solid: march out\n"
                 "        d *= sgn;\n"
                 "        float thr = max(max(sdfc_EPS * sdfc_footprint * t, sdfc_EPS_FLOOR), 1.0e-30);\n"
                 "        float thr_r = max(max(sdfc_REFINE * sdfc_footprint * t, sdfc_EPS_FLOOR), 1.0e-30);\n"
                 "        float done = max(thr_r * 1.0e-3, sdfc_EPS_FLOOR * 0.1);   // close enough to stop\n"
                 "        if (phase == 3) {\n"
                 "            extra++;\n"
                 "            if (abs(d) < done) return t;\n"
                 "            if (d < 0.0) { hi = t; dhi = d; if (side == -1) dlo *= 0.5; side = -1; }\n"
                 "            else { lo = t; dlo = d; if (side == 1) dhi *= 0.5; side = 1; }\n"
                 "            float w = hi - lo;\n"
                 "            if (w < 1.0e-3 * sdfc_footprint * t || w <= 0.0 || extra >= 24) return lo;\n"
                 "            float f = dlo / (dlo - dhi);\n"
                 "            t = lo + w * (isnan(f) ? 0.5 : clamp(f, 0.001, 0.999));\n"
                 "            continue;\n"
                 "        }\n"
                 "        if (phase == 2) {\n"
                 "            extra++;\n"
                 "            if (d < 0.0 && -d < done) return t;\n"
                 "            if (d < 0.0) {\n"
                 "                phase = 3; lo = t_prev; dlo = d_prev; hi = t; dhi = d; side = 0; extra = 0;\n"
                 "                float f = dlo / (dlo - dhi);\n"
                 "                t = lo + (hi - lo) * (isnan(f) ? 0.5 : clamp(f, 0.01, 0.99));\n"
                 "                continue;\n"
                 "            }\n"
                 "            // a probe counts only when the balls free of surface cover it\n"
                 "            bool covered = (d_prev + d) / sdfc_LIPSCHITZ >= (t - t_prev) * (1.0 - 1.0e-6);\n"
                 "            bool closer = d < d_prev && t <= tmax && (covered || mode == 2);\n"
                 "            if (closer && t >= tmax) return -1.0;\n"
                 "            if (!closer || (extra >= 6 && !(d < thr_r))) {\n"
                 "                if (mode == 1) return closer ? t : t_prev;\n"
                 "                if (mode == 2) return -1.0;\n"
                 "                if (closer) { t_prev = t; d_prev = d; }   // back to plain steps\n"
                 "                phase = 1; omega = 1.0;\n"
                 "                r_prev = d_prev / sdfc_LIPSCHITZ; step = r_prev;\n"
                 "                t = t_prev + r_prev;\n"
                 "                continue;\n"
                 "            }\n"
                 "            if (d < thr_r) mode = 1;\n"
                 "            if (d < done || extra >= 6) return t;\n"
                 "            sdfc_probe(d, t, t_prev, d_prev, tmax);\n"
                 "            continue;\n"
                 "        }\n"
                 "        float r = abs(d) / sdfc_LIPSCHITZ;\n"
                 "        if (step > r_prev * 1.000001 && (r + r_prev < step || d < 0.0)) {\n"
                 "            // the balls do not overlap: back to the last safe point, a plain step\n"
                 "            if (boosted) glide_failed = true; else omega = 1.0;\n"
                 "            step = r_prev;\n"
                 "            t = t_prev + r_prev;\n"
                 "            continue;\n"
                 "        }\n"
                 "        if (d < 0.0 && -d < done) return t;   // on the surface, to rounding\n"
                 "        if (d < 0.0) {   // a plain step landed inside: bisect\n"
                 "            phase = 3; lo = t_prev; dlo = d_prev; hi = t; dhi = d; side = 0; extra = 0;\n"
                 "            float f = dlo / (dlo - dhi);\n"
                 "            t = lo + (hi - lo) * (isnan(f) ? 0.5 : clamp(f, 0.01, 0.99));\n"
                 "            continue;\n"
                 "        }\n"
                 "        if (d < thr_r || (phase == 0 && d < thr)) {\n"
                 "            mode = d < thr_r ? 1 : 0;\n"
                 "            if (d < done) return t;\n"
                 "            phase = 2; extra = 0;\n"
                 "            sdfc_probe(d, t, t_prev, d_prev, tmax);\n"
                 "            continue;\n"
                 "        }\n"
                 "        if (phase == 1 && d > thr) { phase = 0; refined = 0; }   // passed the silhouette\n"
                 "        if (phase == 1) {\n"
                 "            refined++;\n"
                 "            if ((refined > 64 && d < d_prev) || (refined % 8 == 0 && d < d_prev)) {\n"
                 "                mode = refined > 64 ? 2 : 0;   // look ahead again (the last time past 64)\n"
                 "                phase = 2; extra = 0;\n"
                 "                sdfc_probe(d, t, t_prev, d_prev, tmax);\n"
                 "                continue;\n"
                 "            }\n"
                 "        }\n"
                 "        if (steps >= sdfc_MAX_STEPS + (phase == 1 ? 64 : 0)) {\n"
                 "            if (d < d_prev && d < 64.0 * thr) {   // out of steps: one last look ahead\n"
                 "                mode = 2; phase = 2; extra = 0;\n"
                 "                sdfc_probe(d, t, t_prev, d_prev, tmax);\n"
                 "                continue;\n"
                 "            }\n"
                 "            return -1.0;\n"
                 "        }\n"
                 "        // a ray whose distance grows is leaving the geometry: longer, checked steps\n"
                 "        float w = !glide_failed && d > d_prev ? max(omega, 1.8) : omega;\n"
                 "        // beside a silhouette, where d hardly changes: glide, by 1.9 under the check\n"
                 "        if (phase == 1 && !glide_failed && d >= 0.8 * d_prev) w = max(w, 1.9);\n"
                 "        boosted = w > omega;\n"
                 "        glide_failed = false;\n"
                 "        t_prev = t;\n"
                 "        d_prev = d;\n"
                 "        r_prev = r;\n"
                 "        step = w * r;\n"
                 "        t += step;\n"
                 "        if (t > tmax) {\n"
                 "            if (w > 1.0 && t_prev + r < tmax) { omega = 1.0; step = r; t = t_prev + r; }\n"
                 "            else return -1.0;\n"
                 "        }\n"
                 "    }\n"
                 "    return -1.0;\n"
                 "}\n");
}

static void write_normal(StrBuf *b, const RenderSettings *rs, const char *dist)
{
    strbuf_puts(b, "// the normal: the gradient of the field by differences of step h, facing the viewer\n"
                 "vec3 sdfc_normal(vec3 p, float h, vec3 view, bool inside, out float glen) {\n");
    if (rs->normals == NORMALS_TETRA) {
        strbuf_printf(b, "    vec3 k0 = vec3(1.0, -1.0, -1.0);\n"
                       "    vec3 k1 = vec3(-1.0, -1.0, 1.0);\n"
                       "    vec3 k2 = vec3(-1.0, 1.0, -1.0);\n"
                       "    vec3 k3 = vec3(1.0, 1.0, 1.0);\n"
                       "    vec3 g = (k0 * %s(p + k0 * h) + k1 * %s(p + k1 * h) + k2 * %s(p + k2 * h)\n"
                       "              + k3 * %s(p + k3 * h)) / (4.0 * h);\n",
                    dist, dist, dist, dist);
    } else if (rs->normals == NORMALS_FORWARD) {
        strbuf_printf(b, "    // forward differences, f(p) = 0 taken on a hit\n"
                       "    vec3 g = vec3(%s(p + vec3(h, 0.0, 0.0)), %s(p + vec3(0.0, h, 0.0)),\n"
                       "                  %s(p + vec3(0.0, 0.0, h))) / h;\n",
                    dist, dist, dist);
    } else {
        if (rs->normals == NORMALS_DUAL)
            strbuf_puts(b, "    // (the CPU's exact derivatives have no GLSL form: central differences)\n");

        /* render.c's gradients: where the field is far from linear across
         * the step, smaller steps; then the smaller one-sided difference
         * per axis (the CPU's double path; its float path takes dual
         * numbers, which GLSL has not) */
        strbuf_printf(b, "    vec3 fp, fm, g;\n"
                       "    float bend = 0.0;\n"
                       "    float hmin = 4.0e-5 * max(max(abs(p.x), abs(p.y)), max(abs(p.z), 1.0));\n"
                       "    for (int k = 0; k < 4; k++) {\n"
                       "        fp = vec3(%s(p + vec3(h, 0.0, 0.0)), %s(p + vec3(0.0, h, 0.0)), %s(p + vec3(0.0, 0.0, h)));\n"
                       "        fm = vec3(%s(p - vec3(h, 0.0, 0.0)), %s(p - vec3(0.0, h, 0.0)), %s(p - vec3(0.0, 0.0, h)));\n"
                       "        g = (fp - fm) / (2.0 * h);\n"
                       "        vec3 b3 = abs(fp + fm) / (2.0 * h);   // 0 where f is linear across the step\n"
                       "        bend = max(b3.x, max(b3.y, b3.z));\n"
                       "        if (!(length(g) < 0.25 || bend > 0.02) || k == 3 || h / 8.0 < hmin) break;\n"
                       "        h /= 8.0;\n"
                       "    }\n"
                       "    if (bend > 0.02) {   // a kink or a jump: the side the point is on\n"
                       "        float f0 = %s(p);\n"
                       "        vec3 gf = (fp - f0) / h;\n"
                       "        vec3 gb = (f0 - fm) / h;\n"
                       "        g = mix(gb, gf, step(abs(gf), abs(gb)));\n"
                       "    }\n",
                    dist, dist, dist, dist, dist, dist, dist);
    }
    strbuf_puts(b, "    float l = length(g);\n"
                 "    glen = l > 0.0 && !isinf(l) ? l : 1.0;\n"
                 "    vec3 n = l > 0.0 && !isinf(l) ? g / l : view;\n"
                 "    return inside && dot(n, view) < 0.0 ? -n : n;\n"
                 "}\n");
}

static void write_shadow(StrBuf *b, const Scene *s, const char *dist)
{
    strbuf_puts(b, "// how much of a light reaches o along l (0 or 1 hard, min(k d / t) soft)\n"
                 "float sdfc_shadow(vec3 o, vec3 l, float tmax, float bias, float hit, float k, bool soft) {\n"
                 "    float vis = 1.0;\n");
    if (s->bounded)
        strbuf_puts(b, "    float t0;\n"
                     "    if (!sdfc_clip(o, l, t0, tmax)) return 1.0;\n"
                     "    float t = max(t0, bias);\n");
    else
        strbuf_puts(b, "    float t = bias;\n");
    strbuf_puts(b, "    if (!(t < tmax)) return 1.0;\n"
                 "    for (int i = 0; i < sdfc_MAX_STEPS; i++) {\n");
    strbuf_printf(b, "        float f = %s(o + l * t);\n", dist);
    strbuf_puts(b, "        float d = f / sdfc_LIPSCHITZ;\n"
                 "        if (isnan(d)) return vis;\n"
                 "        if (f < hit) return 0.0;   // blocked: half of what f rises over the offset\n"
                 "        if (soft) vis = min(vis, clamp(k * d / t, 0.0, 1.0));\n"
                 "        t += d;\n"
                 "        if (!(t < tmax)) break;\n"
                 "    }\n"
                 "    return vis;\n"
                 "}\n");
}

static void write_ao(StrBuf *b, const RenderSettings *rs, const char *dist)
{
    float radius = settings_resolved(rs).ao_radius;
    strbuf_printf(b, "// ambient occlusion: how far the field at p + n h falls short of h, weights 1/s\n"
                   "float sdfc_ao(vec3 p, vec3 n) {\n"
                   "    float occ = 0.0;\n"
                   "    float wsum = 0.0;\n"
                   "    for (int s = 1; s <= %d; s++) {\n"
                   "        float h = %s * float(s) / %s;\n"
                   "        float w = 1.0 / float(s);\n"
                   "        wsum += w;\n"
                   "        float d = %s(p + n * h) / sdfc_LIPSCHITZ;\n"
                   "        if (!isnan(d)) occ += w * clamp((h - d) / h, 0.0, 1.0);\n"
                   "    }\n"
                   "    return clamp(1.0 - occ / wsum, 0.0, 1.0);\n"
                   "}\n",
                rs->ao, f1(radius).s, f1((float)rs->ao).s, dist);
}

static void write_default_surface(StrBuf *b)
{
    const Material *m = &material_default;
    strbuf_printf(b, "sdfc_Surface(0.0, vec3(%s, %s, %s), vec4(%s, %s, %s, %s), vec3(%s, %s, %s))",
                f1(m->v[MAT_R]).s, f1(m->v[MAT_G]).s, f1(m->v[MAT_B]).s, f1(m->v[MAT_DIFFUSE]).s,
                f1(m->v[MAT_SPECULAR]).s, f1(m->v[MAT_SHININESS]).s, f1(m->v[MAT_REFLECT]).s,
                f1(m->v[MAT_EMIT_R]).s, f1(m->v[MAT_EMIT_G]).s, f1(m->v[MAT_EMIT_B]).s);
}

/* The local colour of a hit (ambient, emission, lights), before
 * reflection and fog; also gives its material. */
static void write_shade(StrBuf *b, const Scene *s, const RenderSettings *rs, const GlslSceneFns *fns)
{
    strbuf_puts(b, "// the light leaving the hit p towards the viewer (view = -ray direction)\n"
                 "vec3 sdfc_shade(vec3 p, vec3 n, vec3 view, float bias, float glen, sdfc_Surface m) {\n");
    if (rs->ao > 0)
        strbuf_puts(b, "    vec3 col = sdfc_AMBIENT * m.color * sdfc_ao(p, n) + m.emission;\n");
    else
        strbuf_puts(b, "    vec3 col = sdfc_AMBIENT * m.color + m.emission;\n");
    if (s->nlights > 0)
        strbuf_puts(b, "    vec3 l;\n"
                     "    float atten;\n"
                     "    float tmax;\n"
                     "    float vis;\n");
    for (int i = 0; i < s->nlights; i++) {
        const Light *L = &s->lights[i];
        strbuf_printf(b, "    // light %d: %s\n", i + 1, L->kind == LIGHT_POINT ? "point" : "directional");
        if (L->kind == LIGHT_POINT) {
            strbuf_puts(b, "    l = "); vec3_lit(b, L->pos); strbuf_puts(b, " - p;\n");
            strbuf_printf(b, "    tmax = length(l);\n"
                           "    atten = tmax > 0.0 ? %s / dot(l, l) : 0.0;\n"
                           "    l = tmax > 0.0 ? l / tmax : vec3(0.0, 1.0, 0.0);\n",
                        f1(L->intensity).s);
        } else {
            float d[3] = {-L->dir[0], -L->dir[1], -L->dir[2]};
            float len = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            float l[3] = {0, 1, 0};
            if (len > 0 && isfinite(len))
                for (int a = 0; a < 3; a++)
                    l[a] = d[a] / len;
            strbuf_puts(b, "    l = "); vec3_lit(b, l); strbuf_puts(b, ";\n");
            strbuf_printf(b, "    tmax = sdfc_MAX_DIST;\n    atten = %s;\n", f1(L->intensity).s);
        }
        strbuf_puts(b, "    if (dot(n, l) > 0.0 && atten > 0.0) {\n");
        if (L->shadow != SHADOW_NONE)
            strbuf_printf(b, "        vis = sdfc_shadow(p + n * bias, l, tmax, bias, 0.5 * bias * min(glen, 1.0), %s, %s);\n",
                        f1(L->shadow_k > 0 ? L->shadow_k : 16.0f).s,
                        L->shadow == SHADOW_SOFT ? "true" : "false");
        else
            strbuf_puts(b, "        vis = 1.0;\n");
        strbuf_puts(b, "        float scale = atten * vis;\n"
                     "        if (scale > 0.0) {\n"
                     "            float spec = 0.0;\n"
                     "            if (m.brdf.y > 0.0) {\n"
                     "                vec3 hv = l + view;\n"
                     "                float hl = length(hv);\n"
                     "                hv = hl > 0.0 ? hv / hl : n;\n"
                     "                spec = m.brdf.y * pow(max(dot(n, hv), 0.0), max(m.brdf.z, 0.0));\n"
                     "            }\n"
                     "            float diff = m.brdf.x * dot(n, l);\n");
        strbuf_puts(b, "            col += (m.color * diff + spec) * "); vec3_lit(b, L->color);
        strbuf_puts(b, " * scale;\n"
                     "        }\n"
                     "    }\n");
    }
    strbuf_puts(b, "    return col;\n}\n");
    (void)fns;
}

static void write_pixel(StrBuf *b, const Scene *s, const RenderSettings *rs, const GlslSceneFns *fns)
{
    bool reflect = s->has_reflect && rs->bounces > 0;
    bool fog = rs->fog > 0;
    strbuf_puts(b, "// the colour seen through (px, py), in pixels from the top left corner (docs/rendering.md)\n"
                 "vec3 sdfc_pixel(vec2 res, float px, float py) {\n"
                 "    float x = (2.0 * px / res.x - 1.0) * (res.x / res.y) * sdfc_TAN_HALF_FOV;\n"
                 "    float y = (1.0 - 2.0 * py / res.y) * sdfc_TAN_HALF_FOV;\n"
                 "    vec3 ro = sdfc_CAM_FROM;\n"
                 "    vec3 rd = normalize(sdfc_CAM_FORWARD + x * sdfc_CAM_RIGHT + y * sdfc_CAM_UP);\n");
    if (reflect)
        strbuf_printf(b, "    vec3 col = vec3(0.0);\n"
                       "    float weight = 1.0;   // the product of the reflectivities (and fog) above\n"
                       "    for (int depth = 0; depth <= %d; depth++) {\n", rs->bounces);
    const char *in = reflect ? "        " : "    ";
    strbuf_printf(b, "%sfloat t = sdfc_march(ro, rd);\n", in);
    if (reflect)
        strbuf_printf(b, "%sif (t < 0.0) {\n%s    col += weight * sdfc_BACKGROUND;\n%s    break;\n%s}\n", in, in, in, in);
    else
        strbuf_printf(b, "%sif (t < 0.0) return sdfc_BACKGROUND;\n", in);
    strbuf_printf(b, "%svec3 p = ro + rd * t;\n"
                   "%svec3 view = -rd;\n"
                   "%sfloat ext = max(max(abs(p.x), abs(p.y)), max(abs(p.z), 1.0));\n"
                   "%sfloat bias = max(2.0 * max(sdfc_EPS * sdfc_footprint * t, sdfc_EPS_FLOOR), 1.0e-4 * ext);\n"
                   "%sfloat glen;\n"
                   "%svec3 n = sdfc_normal(p, max(0.5 * sdfc_footprint * t, 4.0e-5 * ext), view, %s, glen);\n",
                in, in, in, in, in, in, reflect ? "depth == 0 && sdfc_CAM_INSIDE" : "sdfc_CAM_INSIDE");
    if (fns->surface) {
        strbuf_printf(b, "%ssdfc_Surface m = %s(p);\n", in, fns->surface);
    } else {
        strbuf_printf(b, "%ssdfc_Surface m = ", in);
        write_default_surface(b);
        strbuf_puts(b, ";\n");
    }
    strbuf_printf(b, "%svec3 local = sdfc_shade(p, n, view, bias, glen, m);\n", in);
    if (fog)
        strbuf_printf(b, "%sfloat f = exp(-%s * t);\n", in, f1(rs->fog).s);
    if (!reflect) {
        if (fog)
            strbuf_puts(b, "    return local * f + sdfc_BACKGROUND * (1.0 - f);\n");
        else
            strbuf_puts(b, "    return local;\n");
        strbuf_puts(b, "}\n");
        return;
    }
    strbuf_printf(b, "        float r = depth < %d && m.brdf.w > 0.0 ? clamp(m.brdf.w, 0.0, 1.0) : 0.0;\n",
                rs->bounces);
    if (fog)
        strbuf_puts(b, "        col += weight * ((local * (1.0 - r)) * f + sdfc_BACKGROUND * (1.0 - f));\n"
                     "        weight *= r * f;\n");
    else
        strbuf_puts(b, "        col += weight * (local * (1.0 - r));\n"
                     "        weight *= r;\n");
    strbuf_puts(b, "        if (!(r > 0.0)) break;\n"
                 "        ro = p + n * bias;\n"
                 "        rd = reflect(rd, n);\n"
                 "        float rl = length(rd);\n"
                 "        rd = rl > 0.0 ? rd / rl : n;\n"
                 "    }\n"
                 "    return col;\n"
                 "}\n");
}

static void write_main(StrBuf *b, const RenderSettings *rs, GlslTarget target)
{
    int aa = rs->aa > 1 ? rs->aa : 1;
    bool toy = target == GLSL_SHADERTOY;
    const char *res = toy ? "iResolution.xy" : "uResolution";
    const char *fc = toy ? "fragCoord" : "gl_FragCoord.xy";
    if (toy)
        strbuf_puts(b, "// linear light to the sRGB that Shadertoy shows\n"
                     "vec3 sdfc_srgb(vec3 c) {\n"
                     "    c = clamp(c, 0.0, 1.0);\n"
                     "    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));\n"
                     "}\n"
                     "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n");
    else
        strbuf_puts(b, "void main() {\n");
    /* the pixel centre is (i + 1/2, H - j - 1/2) with j counted from the top */
    strbuf_printf(b, "    vec2 res = %s;\n"
                   "    sdfc_footprint = 2.0 * sdfc_TAN_HALF_FOV / res.y;\n"
                   "    float i = %s.x - 0.5;\n"
                   "    float j = res.y - %s.y - 0.5;\n", res, fc, fc);
    if (aa > 1) {
        strbuf_printf(b, "    vec3 col = vec3(0.0);\n"
                       "    for (int sy = 0; sy < %d; sy++) {\n"
                       "        for (int sx = 0; sx < %d; sx++) {\n"
                       "            col += sdfc_pixel(res, i + (float(sx) + 0.5) / %s, j + (float(sy) + 0.5) / %s);\n"
                       "        }\n"
                       "    }\n"
                       "    col /= %s;\n",
                    aa, aa, f1((float)aa).s, f1((float)aa).s, f1((float)(aa * aa)).s);
    } else {
        strbuf_puts(b, "    vec3 col = sdfc_pixel(res, i + 0.5, j + 0.5);\n");
    }
    strbuf_puts(b, "    if (any(isnan(col)) || any(isinf(col))) col = vec3(0.0);\n");
    strbuf_printf(b, "    fragColor = vec4(%s, 1.0);\n}\n", toy ? "sdfc_srgb(col)" : "col");
}

void glsl_write_shader(StrBuf *out, const Scene *s, const RenderSettings *rs,
                       GlslTarget target, const GlslSceneFns *fns)
{
    Scene moving;
    if (fns->moving) {          /* bounds found at one time do not hold at another */
        moving = *s;
        moving.bounds_ready = true;     /* none, and none to search for */
        moving.bounded = false;
        s = &moving;
    }
    Params p = params(s, rs);
    if (target == GLSL_FULL)
        strbuf_puts(out, "\nuniform vec2 uResolution;\nout vec4 fragColor;\n");
    if (!fns->surface)
        strbuf_puts(out, "struct sdfc_Surface { float d; vec3 color; vec4 brdf; vec3 emission; };\n");
    write_constants(out, s, rs, &p);
    if (s->bounded)
        write_clip(out);
    write_march(out, s, &p, fns->dist);
    write_normal(out, rs, fns->dist);
    if (any_shadow(s))
        write_shadow(out, s, fns->dist);
    if (rs->ao > 0)
        write_ao(out, rs, fns->dist);
    write_shade(out, s, rs, fns);
    write_pixel(out, s, rs, fns);
    write_main(out, rs, target);
}
