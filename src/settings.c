/* settings.c: the block fields, their defaults and ranges, and the camera
 * basis (settings.h). */
#include "settings.h"

#include "scene.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const Camera camera_default = {
    .from = {0, 1, 5},
    .at = {0, 0, 0},
    .up = {0, 1, 0},
    .fov = 45,
};

const RenderSettings render_default = {
    .width = 640,
    .height = 480,
    .aa = 1,
    .ao = 0,
    .ao_radius = 0.5f,
    .fog = 0,
    .fog_color = {0.7f, 0.8f, 1.0f},    /* the background's, unless given */
    .background = {0.7f, 0.8f, 1.0f},
    .ambient = {0.08f, 0.09f, 0.11f},
    .bounces = 1,
    .eps = 0.5f,
    .eps_floor = 1e-5f,
    .refine = 0.01f,
    .max_steps = 256,
    .relax = 1,
    .max_dist = 100,
    .normals = NORMALS_CENTRAL,
    .double_precision = false,
};

const Light light_default = {
    .kind = LIGHT_DIRECTIONAL,
    .dir = {-1, -2, -1},
    .color = {1, 1, 1},
    .intensity = 1,
    .shadow = SHADOW_NONE,
};

#define INF INFINITY
#define AT(type, member) (int)offsetof(type, member)
#define MAT(ch) (int)(offsetof(Material, v) + (ch) * sizeof(float))

static const SettingDef camera_defs[] = {
    {"from", T_VEC3, -INF, INF, false, false, NULL, AT(Camera, from), NULL, "position pos eye origin"},
    {"at", T_VEC3, -INF, INF, false, false, NULL, AT(Camera, at), NULL, "target lookat look_at center centre"},
    {"up", T_VEC3, -INF, INF, false, false, NULL, AT(Camera, up), NULL, "upvector vup"},
    {"fov", T_FLOAT, 0, 180, true, true, "between 0 and 180 degrees", AT(Camera, fov), NULL,
     "fovy angle zoom field_of_view"},
    {NULL, T_VOID, 0, 0, false, false, NULL, -1, NULL, NULL},
};

static const SettingDef light_defs[] = {
    {"dir", T_VEC3, -INF, INF, false, false, NULL, AT(Light, dir), NULL, "direction towards"},
    {"pos", T_VEC3, -INF, INF, false, false, NULL, AT(Light, pos), NULL, "position from origin"},
    {"color", T_VEC3, -INF, INF, false, false, NULL, AT(Light, color), NULL, "colour rgb"},
    {"intensity", T_FLOAT, 0, INF, false, false, NULL, AT(Light, intensity), NULL,
     "power strength brightness"},
    {"shadow", T_SHADOW, 0, 0, false, false, NULL, -1, NULL, "shadows"},
    {NULL, T_VOID, 0, 0, false, false, NULL, -1, NULL, NULL},
};

static const SettingDef render_defs[] = {
    {"size", T_VEC2, 1, 16384, false, false, "whole numbers from 1 to 16384", -1, "--size", "resolution res dimensions"},
    {"width", T_INT, 1, 16384, false, false, NULL, AT(RenderSettings, width), "--width", "w"},
    {"height", T_INT, 1, 16384, false, false, NULL, AT(RenderSettings, height), "--height", "h"},
    {"background", T_VEC3, -INF, INF, false, false, NULL, AT(RenderSettings, background), NULL,
     "bg sky clear clear_color"},
    {"ambient", T_VEC3, -INF, INF, false, false, NULL, AT(RenderSettings, ambient), NULL, "ambient_color"},
    {"ao", T_INT, 0, 64, false, false, NULL, AT(RenderSettings, ao), NULL, "occlusion ambient_occlusion"},
    {"ao_radius", T_FLOAT, 0, INF, true, false, NULL, AT(RenderSettings, ao_radius), NULL, "ao_distance"},
    {"fog", T_FLOAT, 0, INF, false, false, NULL, AT(RenderSettings, fog), NULL, "fog_density haze"},
    {"fog_color", T_VEC3, -INF, INF, false, false, NULL, AT(RenderSettings, fog_color), NULL, "fog_colour"},
    {"bounces", T_INT, 0, 16, false, false, NULL, AT(RenderSettings, bounces), NULL,
     "reflections reflection_depth depth"},
    {"aa", T_INT, 1, 16, false, false, NULL, AT(RenderSettings, aa), NULL,
     "samples antialias antialiasing msaa spp supersample"},
    {"eps", T_FLOAT, 1e-6, 1e3, false, false, NULL, AT(RenderSettings, eps), "--eps",
     "epsilon precision tolerance"},
    {"max_steps", T_INT, 1, 1000000, false, false, NULL, AT(RenderSettings, max_steps), "--max-steps",
     "steps iterations max_iterations"},
    {"relax", T_FLOAT, 1, 2, false, true, NULL, AT(RenderSettings, relax), "--relax",
     "overrelax over_relaxation omega"},
    {"max_dist", T_FLOAT, 1e-3, 1e6, false, false, NULL, AT(RenderSettings, max_dist), "--max-dist",
     "far far_clip tmax max_distance"},
    {"refine", T_FLOAT, 0, 1e3, false, false, "from 0 to 1000 (0: off)", AT(RenderSettings, refine), "--refine",
     "silhouette refinement"},
    {NULL, T_VOID, 0, 0, false, false, NULL, -1, NULL, NULL},
};

static const SettingDef material_defs[] = {
    {"color", T_VEC3, 0, INF, false, false, NULL, MAT(MAT_R), NULL, "colour albedo rgb diffuse_color"},
    {"diffuse", T_FLOAT, 0, INF, false, false, NULL, MAT(MAT_DIFFUSE), NULL, "kd"},
    {"specular", T_FLOAT, 0, INF, false, false, NULL, MAT(MAT_SPECULAR), NULL, "ks highlight"},
    {"shininess", T_FLOAT, 0, INF, false, false, NULL, MAT(MAT_SHININESS), NULL,
     "gloss glossiness exponent"},
    {"reflect", T_FLOAT, 0, 1, false, false, NULL, MAT(MAT_REFLECT), NULL,
     "reflection reflective reflectivity mirror"},
    {"emission", T_VEC3, 0, INF, false, false, NULL, MAT(MAT_EMIT_R), NULL, "emit emissive glow"},
    {NULL, T_VOID, 0, 0, false, false, NULL, -1, NULL, NULL},
};

const SettingDef *settings_of(SettingBlock b)
{
    switch (b) {
    case BLOCK_CAMERA: return camera_defs;
    case BLOCK_LIGHT: return light_defs;
    case BLOCK_RENDER: return render_defs;
    case BLOCK_MATERIAL: return material_defs;
    }
    return render_defs;
}

const char *setting_block_name(SettingBlock b)
{
    switch (b) {
    case BLOCK_CAMERA: return "camera";
    case BLOCK_LIGHT: return "light";
    case BLOCK_RENDER: return "render";
    case BLOCK_MATERIAL: return "material";
    }
    return "?";
}

const SettingDef *setting_find(SettingBlock b, const char *name)
{
    for (const SettingDef *d = settings_of(b); d->name; d++)
        if (!strcmp(d->name, name))
            return d;
    return NULL;
}

const SettingDef *setting_for_option(const char *opt)
{
    for (const SettingDef *d = render_defs; d->name; d++)
        if (d->cli && !strcmp(d->cli, opt))
            return d;
    return NULL;
}

bool setting_accepts(const SettingDef *d, double value)
{
    /* settings are floats, so the ends are too: 1e-6 written in a scene
     * is the float nearest it, as on the command line */
    float v = (float)value, lo = (float)d->lo, hi = (float)d->hi;
    if (!(d->lo_open ? v > lo : v >= lo) || !(d->hi_open ? v < hi : v <= hi))
        return false;
    return (d->type != T_INT && d->type != T_VEC2) || v == floor(v);
}

bool setting_parse(const SettingDef *d, const char *text, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(text, &end);
    if (errno || *end || end == text || !isfinite(x) || !setting_accepts(d, x))
        return false;
    *out = x;
    return true;
}

void setting_range_text(const SettingDef *d, char *buf, size_t n)
{
    if (d->range_text)
        snprintf(buf, n, "%s", d->range_text);
    else if (d->type == T_INT)
        snprintf(buf, n, "a whole number from %.0f to %.0f", d->lo, d->hi);
    else if (isinf(d->hi) && d->lo == 0)
        snprintf(buf, n, "%s", d->lo_open ? "positive" : "at least 0");
    else if (isinf(d->hi))
        snprintf(buf, n, "%s %.10g", d->lo_open ? "above" : "at least", d->lo);
    else if (d->lo_open == d->hi_open)
        snprintf(buf, n, "between %.10g and %.10g", d->lo, d->hi);
    else
        snprintf(buf, n, "from %.10g to below %.10g", d->lo, d->hi);
}

/* Whether word is one of the space-separated words of list. */
static bool has_word(const char *list, const char *word)
{
    size_t n = strlen(word);
    for (const char *p = list; p && *p;) {
        size_t len = strcspn(p, " ");
        if (len == n && !strncmp(p, word, n))
            return true;
        p += len + (p[len] == ' ');
    }
    return false;
}

const SettingDef *setting_suggest(SettingBlock b, const char *name)
{
    const char *names[32];
    int n = 0;
    for (const SettingDef *d = settings_of(b); d->name && n < 32; d++)
        names[n++] = d->name;
    const char *near = diag_nearest(name, names, n);
    if (near)
        return setting_find(b, near);
    char lower[64];
    size_t len = strlen(name);
    if (len >= sizeof lower)
        return NULL;
    for (size_t i = 0; i <= len; i++)
        lower[i] = (char)(name[i] >= 'A' && name[i] <= 'Z' ? name[i] - 'A' + 'a' : name[i]);
    for (const SettingDef *d = settings_of(b); d->name; d++)
        if (has_word(d->also, lower))
            return d;
    return NULL;
}

void setting_names(SettingBlock b, char *buf, size_t n)
{
    size_t used = 0;
    buf[0] = 0;
    for (const SettingDef *d = settings_of(b); d->name && used + 1 < n; d++) {
        int w = snprintf(buf + used, n - used, "%s%s", used ? ", " : "", d->name);
        if (w < 0)
            break;
        used += (size_t)w;
    }
}

float *setting_float(const SettingDef *d, void *base)
{
    return d->offset < 0 ? NULL : (float *)((char *)base + d->offset);
}

int *setting_int(const SettingDef *d, void *base)
{
    return d->offset < 0 ? NULL : (int *)((char *)base + d->offset);
}

RenderSettings settings_resolved(const RenderSettings *rs)
{
    const RenderSettings *d = &render_default;
    RenderSettings r = *rs;
    if (!(r.eps > 0)) r.eps = d->eps;
    if (!(r.eps_floor > 0)) r.eps_floor = d->eps_floor;
    if (r.refine == 0) r.refine = d->refine;
    if (!(r.relax >= 1 && r.relax < 2)) r.relax = d->relax;
    if (!(r.max_dist > 0)) r.max_dist = d->max_dist;
    if (!(r.max_steps > 0)) r.max_steps = d->max_steps;
    if (!(r.ao_radius > 0)) r.ao_radius = d->ao_radius;
    return r;
}

/* ---- the camera ------------------------------------------------------------ */

static void cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

bool camera_normalize(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(l > 0) || !isfinite(l))
        return false;
    for (int i = 0; i < 3; i++)
        v[i] /= l;
    return true;
}

/* Degenerate set-ups get sane substitutes: from == at looks down -z; an up
 * of zero length is +y; an up parallel to the view picks another up. */
void camera_basis(const Camera *cam, double fw[3], double rt[3], double up[3])
{
    for (int i = 0; i < 3; i++)
        fw[i] = (double)cam->at[i] - (double)cam->from[i];
    if (!camera_normalize(fw))
        fw[0] = 0, fw[1] = 0, fw[2] = -1;
    double wup[3] = {cam->up[0], cam->up[1], cam->up[2]};
    if (!camera_normalize(wup))
        wup[0] = 0, wup[1] = 1, wup[2] = 0;
    cross3(fw, wup, rt);
    if (!camera_normalize(rt)) {
        double alt[3] = {0, 0, fabs(fw[2]) < 0.9 ? -1 : 0};
        if (alt[2] == 0)
            alt[0] = 1;
        cross3(fw, alt, rt);
        camera_normalize(rt);
    }
    cross3(rt, fw, up);
}

double camera_tan_half_fov(const Camera *cam)
{
    const SettingDef *d = setting_find(BLOCK_CAMERA, "fov");
    double fov = setting_accepts(d, cam->fov) ? cam->fov : camera_default.fov;
    return tan(fov * 3.14159265358979323846 / 360.0);
}
