/* settings.h: the camera, the lights and the render settings, in one place.
 *
 * Every field of a `camera`, `light` or `render` block, and of a
 * `material({...})` record, is declared once here (settings.c), with its
 * name, type, range, default and the command-line option that overrides
 * it.  Sema checks block fields against these tables, the evaluator checks
 * their ranges with them, the command line and `--accuracy`'s knobs take
 * their ranges from them, and the renderers take their defaults from
 * camera_default and render_default.
 *
 * The camera's basis and its rays are here too, computed once in double
 * (camera_basis): the CPU renderer, the GLSL writer (which prints the basis
 * as constants) and the cross-check all use them.  docs/rendering.md
 * describes the camera model; docs/language.md lists the fields.
 *
 * To add a field: a row in its table in settings.c, a member in its struct
 * below (with its default in settings.c), and, when it is not a plain
 * number or vector, a case in the evaluator (scene.c, eval_block).
 */
#ifndef SDFC_SETTINGS_H
#define SDFC_SETTINGS_H

#include "ast.h"

#include <stddef.h>

typedef struct Camera { float from[3], at[3], up[3], fov; } Camera;

typedef enum { SHADOW_NONE, SHADOW_HARD, SHADOW_SOFT } ShadowKind;
typedef enum { LIGHT_DIRECTIONAL, LIGHT_POINT } LightKind;

typedef struct Light {
    LightKind kind;
    float dir[3];                        /* directional: the direction light travels (normalised) */
    float pos[3];                        /* point */
    float color[3];
    float intensity;
    ShadowKind shadow;
    float shadow_k;                      /* soft(k): penumbra sharpness */
    SrcLoc loc;
} Light;

/* central: 6 evaluations; tetra: 4; dual: 1 dual-number evaluation;
 * forward: 3, (f(p + h e) - f(p)) / h with f(p) = 0 taken at a hit. */
typedef enum { NORMALS_CENTRAL, NORMALS_TETRA, NORMALS_DUAL, NORMALS_FORWARD } NormalMethod;

/* Everything a render needs besides geometry; command-line values override
 * the scene's after scene_build.  Defaults in docs/language.md. */
typedef struct RenderSettings {
    int width, height;
    int aa;                              /* samples per pixel side; 1 = off */
    int ao;                              /* AO samples; 0 = off */
    float ao_radius;
    float fog;                           /* density; 0 = off */
    float fog_color[3];                  /* default: the background */
    float background[3];
    float ambient[3];                    /* sky/ambient term */
    int bounces;                         /* reflection depth (used only with reflective materials) */
    float eps;                           /* hit when d < eps * t (pixel-footprint cone) ... */
    float eps_floor;                     /* ... or d < eps_floor */
    float refine;                        /* silhouette threshold in pixels, < eps: a ray that
                                            comes within eps is refined to it (0: default
                                            0.01; < 0: off, hit at eps) */
    int max_steps;
    float relax;                         /* over-relaxation factor, 1 = plain sphere tracing */
    float max_dist;                      /* far clip along the ray */
    NormalMethod normals;
    bool double_precision;               /* march in double (accuracy reference) */
    bool no_prune;                       /* --no-prune: every evaluation on the whole tape
                                            (a speed knob: pruning changes no pixel) */
} RenderSettings;

extern const Camera camera_default;
extern const RenderSettings render_default;
extern const Light light_default;

typedef enum { BLOCK_CAMERA, BLOCK_LIGHT, BLOCK_RENDER, BLOCK_MATERIAL } SettingBlock;

/* One field.  Each component must lie in [lo, hi], an end excluded when
 * its flag says so; T_INT fields take whole numbers. */
typedef struct SettingDef {
    const char *name;
    Type type;                  /* T_FLOAT, T_INT, T_VEC2, T_VEC3 or T_SHADOW */
    double lo, hi;
    bool lo_open, hi_open;
    const char *range_text;     /* for messages; NULL: made from the range */
    int offset;                 /* of its first component in the block's struct, -1: none */
    const char *cli;            /* the command-line option that overrides it, or NULL */
    const char *also;           /* words users write for it ("target lookat"), for suggestions */
} SettingDef;

/* The fields of a block, ending with a NULL name. */
const SettingDef *settings_of(SettingBlock b);
const char *setting_block_name(SettingBlock b);    /* "camera", "light", "render", "material" */
const SettingDef *setting_find(SettingBlock b, const char *name);
/* The render field that command-line option opt ("--eps") overrides, or NULL. */
const SettingDef *setting_for_option(const char *opt);

/* Whether v is in the field's range (whole, for T_INT). */
bool setting_accepts(const SettingDef *d, double v);

/* text read as a number in the field's range (the whole of text, finite,
 * no overflow): the command line's and the --accuracy knobs' parser. */
bool setting_parse(const SettingDef *d, const char *text, double *out);

/* What a value must be: "a whole number from 1 to 16384", "positive",
 * "between 0 and 180 degrees". */
void setting_range_text(const SettingDef *d, char *buf, size_t n);

/* The field a user most likely meant by name: the nearest by spelling,
 * else one whose `also` words hold it (`target` -> `at`); NULL: none. */
const SettingDef *setting_suggest(SettingBlock b, const char *name);

/* "from, at, up, fov": the block's field names, for notes. */
void setting_names(SettingBlock b, char *buf, size_t n);

/* The component of struct base (a Camera, Light, RenderSettings or
 * Material) that d sets; NULL when d has no offset. */
float *setting_float(const SettingDef *d, void *base);
int *setting_int(const SettingDef *d, void *base);

/* rs with each march knob that is unset (0, as in a RenderSettings made by
 * hand) or out of its range replaced by render_default's: eps, eps_floor,
 * refine (0: the default; < 0 stays: off), relax, max_dist, max_steps,
 * ao_radius.  What both renderers march with. */
RenderSettings settings_resolved(const RenderSettings *rs);

/* ---- the camera ---------------------------------------------------------- */

/* The unit forward, right and up vectors of the view, in double (a
 * degenerate `up` or `at` falls back as docs/rendering.md says). */
void camera_basis(const Camera *cam, double fw[3], double rt[3], double up[3]);

/* v scaled to unit length; false (v unchanged) when it is zero or not
 * finite.  The basis's and the rays' normalisation. */
bool camera_normalize(double v[3]);

/* tan(fov / 2), the fov taken from the default when out of its range. */
double camera_tan_half_fov(const Camera *cam);

#endif
