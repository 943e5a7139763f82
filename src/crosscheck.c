/* crosscheck.c: emitted GLSL run on Mesa's llvmpipe, without a GPU, and
 * compared with the CPU backend.
 *
 * The GL side is a small harness: libEGL.so.1 and libGLESv2.so.2 are
 * dlopen()ed on first use and every entry point is looked up by name (the
 * binary never links them, so commands that do not cross-check never load
 * them).  A display on EGL_PLATFORM_SURFACELESS_MESA gets a GLES 3 context
 * with no surface at all (EGL_KHR_surfaceless_context); the pictures go to
 * an RGBA32F texture behind a framebuffer object (EXT_color_buffer_float)
 * and come back with glReadPixels as floats, so nothing is quantised.
 *
 * Two uses:
 *   gl_eval_points  a paste snippet's `float entry(vec3 p)` at many points:
 *                   the points go up as an RGBA32F texture, one texel per
 *                   point, and a fullscreen triangle's fragment shader
 *                   writes entry(texel) back to the pixel of the same index;
 *   gl_render_full  a whole fragment shader (GLSL_FULL) rendered w×h.
 *
 * crosscheck_scene builds the points (a grid over the bounds and points
 * within a pixel of the surface found by marching the camera's rays on the
 * CPU), evaluates them with the distance tape and with the snippet, and
 * reports the differences.  Nothing here prints: errors come back in err.
 */
#define EGL_EGL_PROTOTYPES 0
#define GL_GLES_PROTOTYPES 0
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include "crosscheck.h"

#include "diag.h"
#include "glsl.h"
#include "mem.h"
#include "render.h"

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define GL_INSTALL_HINT \
    "install libegl1 libegl-mesa0 libgles2 libgl1-mesa-dri (apt-get)"

/* Points per row of the point texture, and rows per pass. */
enum { POINT_TEX_W = 1024, POINT_TEX_ROWS = 128 };

/* ---- the entry points, looked up by name -------------------------------- */

#define EGL_FUNCS(X)                                                          \
    X(PFNEGLGETERRORPROC, eglGetError)                                        \
    X(PFNEGLQUERYSTRINGPROC, eglQueryString)                                  \
    X(PFNEGLINITIALIZEPROC, eglInitialize)                                    \
    X(PFNEGLBINDAPIPROC, eglBindAPI)                                          \
    X(PFNEGLCHOOSECONFIGPROC, eglChooseConfig)                                \
    X(PFNEGLCREATECONTEXTPROC, eglCreateContext)                              \
    X(PFNEGLDESTROYCONTEXTPROC, eglDestroyContext)                            \
    X(PFNEGLMAKECURRENTPROC, eglMakeCurrent)                                  \
    X(PFNEGLRELEASETHREADPROC, eglReleaseThread)

#define GL_FUNCS(X)                                                           \
    X(PFNGLGETERRORPROC, glGetError)                                          \
    X(PFNGLGETSTRINGPROC, glGetString)                                        \
    X(PFNGLGETSTRINGIPROC, glGetStringi)                                      \
    X(PFNGLGETINTEGERVPROC, glGetIntegerv)                                    \
    X(PFNGLCREATESHADERPROC, glCreateShader)                                  \
    X(PFNGLSHADERSOURCEPROC, glShaderSource)                                  \
    X(PFNGLCOMPILESHADERPROC, glCompileShader)                                \
    X(PFNGLGETSHADERIVPROC, glGetShaderiv)                                    \
    X(PFNGLGETSHADERINFOLOGPROC, glGetShaderInfoLog)                          \
    X(PFNGLDELETESHADERPROC, glDeleteShader)                                  \
    X(PFNGLCREATEPROGRAMPROC, glCreateProgram)                                \
    X(PFNGLATTACHSHADERPROC, glAttachShader)                                  \
    X(PFNGLLINKPROGRAMPROC, glLinkProgram)                                    \
    X(PFNGLGETPROGRAMIVPROC, glGetProgramiv)                                  \
    X(PFNGLGETPROGRAMINFOLOGPROC, glGetProgramInfoLog)                        \
    X(PFNGLDELETEPROGRAMPROC, glDeleteProgram)                                \
    X(PFNGLUSEPROGRAMPROC, glUseProgram)                                      \
    X(PFNGLGETUNIFORMLOCATIONPROC, glGetUniformLocation)                      \
    X(PFNGLUNIFORM1IPROC, glUniform1i)                                        \
    X(PFNGLUNIFORM1FPROC, glUniform1f)                                        \
    X(PFNGLUNIFORM2FPROC, glUniform2f)                                        \
    X(PFNGLGENTEXTURESPROC, glGenTextures)                                    \
    X(PFNGLDELETETEXTURESPROC, glDeleteTextures)                              \
    X(PFNGLBINDTEXTUREPROC, glBindTexture)                                    \
    X(PFNGLACTIVETEXTUREPROC, glActiveTexture)                                \
    X(PFNGLTEXPARAMETERIPROC, glTexParameteri)                                \
    X(PFNGLTEXIMAGE2DPROC, glTexImage2D)                                      \
    X(PFNGLTEXSUBIMAGE2DPROC, glTexSubImage2D)                                \
    X(PFNGLPIXELSTOREIPROC, glPixelStorei)                                    \
    X(PFNGLGENFRAMEBUFFERSPROC, glGenFramebuffers)                            \
    X(PFNGLDELETEFRAMEBUFFERSPROC, glDeleteFramebuffers)                      \
    X(PFNGLBINDFRAMEBUFFERPROC, glBindFramebuffer)                            \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, glFramebufferTexture2D)                  \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, glCheckFramebufferStatus)              \
    X(PFNGLGENVERTEXARRAYSPROC, glGenVertexArrays)                            \
    X(PFNGLDELETEVERTEXARRAYSPROC, glDeleteVertexArrays)                      \
    X(PFNGLBINDVERTEXARRAYPROC, glBindVertexArray)                            \
    X(PFNGLVIEWPORTPROC, glViewport)                                          \
    X(PFNGLDISABLEPROC, glDisable)                                            \
    X(PFNGLDRAWARRAYSPROC, glDrawArrays)                                      \
    X(PFNGLREADPIXELSPROC, glReadPixels)                                      \
    X(PFNGLFINISHPROC, glFinish)

struct GlHarness {
    void *libegl, *libgles;
    PFNEGLGETPROCADDRESSPROC eglGetProcAddress;
#define DECLARE(type, name) type name;
    EGL_FUNCS(DECLARE)
    GL_FUNCS(DECLARE)
#undef DECLARE
    EGLDisplay dpy;
    EGLContext ctx;
    GLuint vao;
    GLuint vertex_shader;               /* the fullscreen triangle, shared */
    /* gl_eval_points keeps its last program, so chunks reuse it */
    char *eval_key;                     /* entry name + snippet */
    GLuint eval_prog;
    GLuint point_tex, out_tex, fbo;     /* POINT_TEX_W × POINT_TEX_ROWS */
    float time;                         /* the uniform sdfc_time (gl_set_time) */
};

void gl_set_time(GlHarness *g, float seconds) { g->time = seconds; }

/* The page's part of the contract (docs/glsl.md): sdfc_time, when read. */
static void set_time_uniform(GlHarness *g, GLuint prog)
{
    GLint loc = g->glGetUniformLocation(prog, "sdfc_time");
    if (loc >= 0)
        g->glUniform1f(loc, g->time);
}


/* A function pointer from a data pointer, without the pedantic cast. */
static void *lookup(GlHarness *g, void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f && g->eglGetProcAddress) {
        __eglMustCastToProperFunctionPointerType p = g->eglGetProcAddress(name);
        memcpy(&f, &p, sizeof f);
    }
    return f;
}

static bool load_functions(GlHarness *g, char *err, size_t errlen)
{
    void *p = dlsym(g->libegl, "eglGetProcAddress");
    if (!p) {
        errbuf_printf(err, errlen, "libEGL.so.1 has no eglGetProcAddress: " GL_INSTALL_HINT);
        return false;
    }
    memcpy(&g->eglGetProcAddress, &p, sizeof p);
#define LOAD(lib, type, name)                                                 \
    do {                                                                      \
        void *f_ = lookup(g, g->lib, #name);                                  \
        if (!f_) {                                                            \
            errbuf_printf(err, errlen, "cannot find %s in the GL libraries: "       \
                    GL_INSTALL_HINT, #name);                                  \
            return false;                                                     \
        }                                                                     \
        memcpy(&g->name, &f_, sizeof f_);                                     \
    } while (0);
#define LOAD_EGL(type, name) LOAD(libegl, type, name)
#define LOAD_GL(type, name) LOAD(libgles, type, name)
    EGL_FUNCS(LOAD_EGL)
    GL_FUNCS(LOAD_GL)
#undef LOAD_GL
#undef LOAD_EGL
#undef LOAD
    return true;
}

static bool has_word(const char *list, const char *word)
{
    size_t n = strlen(word);
    for (const char *s = list; s && (s = strstr(s, word)); s += n)
        if ((s == list || s[-1] == ' ') && (s[n] == ' ' || s[n] == '\0'))
            return true;
    return false;
}

static bool gl_has_extension(GlHarness *g, const char *name)
{
    GLint n = 0;
    g->glGetIntegerv(GL_NUM_EXTENSIONS, &n);
    for (GLint i = 0; i < n; i++) {
        const char *e = (const char *)g->glGetStringi(GL_EXTENSIONS, (GLuint)i);
        if (e && strcmp(e, name) == 0)
            return true;
    }
    return false;
}

/* ---- shaders ------------------------------------------------------------- */

/* The triangle (-1,-1), (3,-1), (-1,3) covers the viewport; no attributes. */
static const char vertex_source[] =
    "#version 300 es\n"
    "void main() {\n"
    "    vec2 c = vec2(float((gl_VertexID & 1) * 4), float((gl_VertexID & 2) * 2));\n"
    "    gl_Position = vec4(c - 1.0, 0.0, 1.0);\n"
    "}\n";

/* Compiles one shader; on failure the info log goes to err (prefixed). */
static GLuint compile_shader(GlHarness *g, GLenum kind, const char *const *parts,
                             int nparts, char *err, size_t errlen)
{
    GLuint sh = g->glCreateShader(kind);
    g->glShaderSource(sh, nparts, parts, NULL);
    g->glCompileShader(sh);
    GLint ok = 0;
    g->glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (ok)
        return sh;
    char log[4096] = "";
    g->glGetShaderInfoLog(sh, (GLsizei)sizeof log, NULL, log);
    errbuf_printf(err, errlen, "%s shader does not compile:\n%s",
            kind == GL_VERTEX_SHADER ? "vertex" : "fragment", log);
    g->glDeleteShader(sh);
    return 0;
}

static GLuint link_program(GlHarness *g, const char *const *fs_parts, int nparts,
                           char *err, size_t errlen)
{
    GLuint fs = compile_shader(g, GL_FRAGMENT_SHADER, fs_parts, nparts, err, errlen);
    if (!fs)
        return 0;
    GLuint prog = g->glCreateProgram();
    g->glAttachShader(prog, g->vertex_shader);
    g->glAttachShader(prog, fs);
    g->glLinkProgram(prog);
    g->glDeleteShader(fs);
    GLint ok = 0;
    g->glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (ok)
        return prog;
    char log[4096] = "";
    g->glGetProgramInfoLog(prog, (GLsizei)sizeof log, NULL, log);
    errbuf_printf(err, errlen, "shader program does not link:\n%s", log);
    g->glDeleteProgram(prog);
    return 0;
}

/* ---- opening and closing ------------------------------------------------- */

static bool open_context(GlHarness *g, char *err, size_t errlen)
{
    const char *client = g->eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_word(client, "EGL_MESA_platform_surfaceless") ||
        !has_word(client, "EGL_EXT_platform_base")) {
        errbuf_printf(err, errlen, "libEGL has no EGL_MESA_platform_surfaceless (Mesa's EGL "
                "is needed): " GL_INSTALL_HINT);
        return false;
    }
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display;
    void *p = lookup(g, g->libegl, "eglGetPlatformDisplayEXT");
    memcpy(&get_display, &p, sizeof p);
    if (!get_display) {
        errbuf_printf(err, errlen, "cannot find eglGetPlatformDisplayEXT: " GL_INSTALL_HINT);
        return false;
    }
    g->dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    EGLint major = 0, minor = 0;
    if (g->dpy == EGL_NO_DISPLAY || !g->eglInitialize(g->dpy, &major, &minor)) {
        errbuf_printf(err, errlen, "cannot open a surfaceless EGL display (EGL error 0x%x): "
                GL_INSTALL_HINT, (unsigned)g->eglGetError());
        g->dpy = EGL_NO_DISPLAY;
        return false;
    }
    const char *ext = g->eglQueryString(g->dpy, EGL_EXTENSIONS);
    if (!has_word(ext, "EGL_KHR_surfaceless_context")) {
        errbuf_printf(err, errlen, "the EGL display has no EGL_KHR_surfaceless_context");
        return false;
    }
    if (!g->eglBindAPI(EGL_OPENGL_ES_API)) {
        errbuf_printf(err, errlen, "EGL cannot bind the OpenGL ES API: " GL_INSTALL_HINT);
        return false;
    }
    static const EGLint config_attribs[] = {
        EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE
    };
    EGLConfig config = EGL_NO_CONFIG_KHR;
    EGLint nconfig = 0;
    if (!g->eglChooseConfig(g->dpy, config_attribs, &config, 1, &nconfig) || nconfig < 1) {
        if (!has_word(ext, "EGL_KHR_no_config_context")) {
            errbuf_printf(err, errlen, "EGL has no configuration for OpenGL ES 3");
            return false;
        }
        config = EGL_NO_CONFIG_KHR;
    }
    static const EGLint context_attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE
    };
    g->ctx = g->eglCreateContext(g->dpy, config, EGL_NO_CONTEXT, context_attribs);
    if (g->ctx == EGL_NO_CONTEXT) {
        errbuf_printf(err, errlen, "cannot create an OpenGL ES 3 context (EGL error 0x%x)",
                (unsigned)g->eglGetError());
        return false;
    }
    if (!g->eglMakeCurrent(g->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, g->ctx)) {
        errbuf_printf(err, errlen, "cannot make the GL context current (EGL error 0x%x)",
                (unsigned)g->eglGetError());
        return false;
    }
    if (!gl_has_extension(g, "GL_EXT_color_buffer_float")) {
        errbuf_printf(err, errlen, "the GL driver (%s) has no EXT_color_buffer_float",
                (const char *)g->glGetString(GL_RENDERER));
        return false;
    }
    return true;
}

GlHarness *gl_open(char *err, size_t errlen)
{
    /* Mesa reads these when the libraries initialise: a surfaceless
     * platform, and llvmpipe even where a GPU driver exists (the
     * cross-check is about the software rasteriser).  The user's own
     * settings win. */
    setenv("EGL_PLATFORM", "surfaceless", 0);
    setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);

    GlHarness *g = mem_alloc(sizeof *g);
    g->dpy = EGL_NO_DISPLAY;
    g->ctx = EGL_NO_CONTEXT;
    /* SDFC_LIBEGL / SDFC_LIBGLES name other files (the tests use them to
     * see the message of a machine without the libraries). */
    const char *egl_name = getenv("SDFC_LIBEGL") ? getenv("SDFC_LIBEGL") : "libEGL.so.1";
    const char *gles_name = getenv("SDFC_LIBGLES") ? getenv("SDFC_LIBGLES") : "libGLESv2.so.2";
    g->libegl = dlopen(egl_name, RTLD_NOW | RTLD_LOCAL);
    if (!g->libegl) {
        errbuf_printf(err, errlen, "cannot load %s: " GL_INSTALL_HINT, egl_name);
        gl_close(g);
        return NULL;
    }
    g->libgles = dlopen(gles_name, RTLD_NOW | RTLD_LOCAL);
    if (!g->libgles) {
        errbuf_printf(err, errlen, "cannot load %s: " GL_INSTALL_HINT, gles_name);
        gl_close(g);
        return NULL;
    }
    if (!load_functions(g, err, errlen) || !open_context(g, err, errlen)) {
        gl_close(g);
        return NULL;
    }
    const char *vs[] = { vertex_source };
    g->vertex_shader = compile_shader(g, GL_VERTEX_SHADER, vs, 1, err, errlen);
    if (!g->vertex_shader) {
        gl_close(g);
        return NULL;
    }
    g->glGenVertexArrays(1, &g->vao);
    g->glBindVertexArray(g->vao);
    g->glDisable(GL_DITHER);
    g->glDisable(GL_BLEND);
    g->glDisable(GL_DEPTH_TEST);
    return g;
}

void gl_close(GlHarness *g)
{
    if (!g)
        return;
    if (g->ctx != EGL_NO_CONTEXT) {
        if (g->eval_prog)
            g->glDeleteProgram(g->eval_prog);
        if (g->fbo)
            g->glDeleteFramebuffers(1, &g->fbo);
        if (g->point_tex)
            g->glDeleteTextures(1, &g->point_tex);
        if (g->out_tex)
            g->glDeleteTextures(1, &g->out_tex);
        if (g->vao)
            g->glDeleteVertexArrays(1, &g->vao);
        if (g->vertex_shader)
            g->glDeleteShader(g->vertex_shader);
        g->eglMakeCurrent(g->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        g->eglDestroyContext(g->dpy, g->ctx);
    }
    if (g->dpy != EGL_NO_DISPLAY)
        g->eglReleaseThread();
    /* The display stays initialised and the libraries loaded: the next
     * gl_open gets the same display back from Mesa, and eglTerminate would
     * unload the driver and LLVM, which leave memory behind when they go
     * (LeakSanitizer reports it in the sanitizer build). */
    mem_free(g->eval_key);
    mem_free(g);
}

/* ---- float render targets ------------------------------------------------ */

static GLuint float_texture(GlHarness *g, int w, int h, const float *data)
{
    GLuint tex = 0;
    g->glGenTextures(1, &tex);
    g->glBindTexture(GL_TEXTURE_2D, tex);
    g->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g->glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    g->glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, data);
    return tex;
}

/* A framebuffer drawing into tex; false (with err) when incomplete. */
static bool attach_target(GlHarness *g, GLuint fbo, GLuint tex, char *err, size_t errlen)
{
    g->glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    g->glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex, 0);
    GLenum st = g->glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        errbuf_printf(err, errlen, "the RGBA32F framebuffer is incomplete (status 0x%x)",
                (unsigned)st);
        return false;
    }
    return true;
}

static bool check_gl_error(GlHarness *g, const char *what, char *err, size_t errlen)
{
    GLenum e = g->glGetError();
    if (e == GL_NO_ERROR)
        return true;
    errbuf_printf(err, errlen, "GL error 0x%x while %s", (unsigned)e, what);
    return false;
}

/* ---- evaluating a snippet at points -------------------------------------- */

static bool is_identifier(const char *s)
{
    if (!s || !*s || (*s >= '0' && *s <= '9'))
        return false;
    for (; *s; s++)
        if (!(*s == '_' || (*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') ||
              (*s >= '0' && *s <= '9')))
            return false;
    return true;
}

static bool eval_program(GlHarness *g, const char *snippet, const char *entry,
                         char *err, size_t errlen)
{
    size_t klen = strlen(entry) + 1 + strlen(snippet) + 1;
    char *key = mem_alloc(klen);
    snprintf(key, klen, "%s\n%s", entry, snippet);
    if (g->eval_prog && g->eval_key && strcmp(g->eval_key, key) == 0) {
        mem_free(key);
        return true;
    }
    if (g->eval_prog)
        g->glDeleteProgram(g->eval_prog);
    g->eval_prog = 0;
    mem_free(g->eval_key);
    g->eval_key = key;

    /* The snippet starts at line 1, so the log's line numbers are its own. */
    static const char head[] =
        "#version 300 es\n"
        "precision highp float;\n"
        "precision highp int;\n"
        "uniform highp sampler2D sdfc_cc_points;\n"
        "uniform highp float sdfc_time;   // what a page declares when the snippet needs it\n"
        "out vec4 sdfc_cc_out;\n"
        "#line 1\n";
    char tail[512];
    snprintf(tail, sizeof tail,
             "\n#line 100000\n"
             "void main() {\n"
             "    vec3 p = texelFetch(sdfc_cc_points, ivec2(gl_FragCoord.xy), 0).xyz;\n"
             "    sdfc_cc_out = vec4(%s(p), 0.0, 0.0, 1.0);\n"
             "}\n", entry);
    const char *parts[] = { head, snippet, tail };
    g->eval_prog = link_program(g, parts, 3, err, errlen);
    return g->eval_prog != 0;
}

bool gl_eval_points(GlHarness *g, const char *snippet, const char *entry,
                    const float *xyz, int n, float *out, char *err, size_t errlen)
{
    if (!entry)
        entry = "sdf";
    if (!is_identifier(entry)) {
        errbuf_printf(err, errlen, "'%s' is not a GLSL function name", entry);
        return false;
    }
    if (!eval_program(g, snippet, entry, err, errlen))
        return false;
    if (!g->fbo) {
        g->point_tex = float_texture(g, POINT_TEX_W, POINT_TEX_ROWS, NULL);
        g->out_tex = float_texture(g, POINT_TEX_W, POINT_TEX_ROWS, NULL);
        g->glGenFramebuffers(1, &g->fbo);
    }
    if (!attach_target(g, g->fbo, g->out_tex, err, errlen))
        return false;
    g->glUseProgram(g->eval_prog);
    g->glUniform1i(g->glGetUniformLocation(g->eval_prog, "sdfc_cc_points"), 0);
    set_time_uniform(g, g->eval_prog);
    g->glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    g->glPixelStorei(GL_PACK_ALIGNMENT, 4);

    const int chunk = POINT_TEX_W * POINT_TEX_ROWS;
    float *texels = mem_alloc((size_t)chunk * 4 * sizeof(float));
    bool ok = true;
    for (int base = 0; base < n && ok; base += chunk) {
        int m = n - base < chunk ? n - base : chunk;
        int rows = (m + POINT_TEX_W - 1) / POINT_TEX_W;
        for (int i = 0; i < rows * POINT_TEX_W; i++) {
            const float *p = i < m ? xyz + 3 * (size_t)(base + i) : xyz;
            texels[4 * i + 0] = p[0];
            texels[4 * i + 1] = p[1];
            texels[4 * i + 2] = p[2];
            texels[4 * i + 3] = 1.0f;
        }
        g->glActiveTexture(GL_TEXTURE0);
        g->glBindTexture(GL_TEXTURE_2D, g->point_tex);
        g->glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, POINT_TEX_W, rows, GL_RGBA, GL_FLOAT,
                           texels);
        g->glViewport(0, 0, POINT_TEX_W, rows);
        g->glDrawArrays(GL_TRIANGLES, 0, 3);
        g->glReadPixels(0, 0, POINT_TEX_W, rows, GL_RGBA, GL_FLOAT, texels);
        ok = check_gl_error(g, "evaluating the snippet", err, errlen);
        for (int i = 0; ok && i < m; i++)
            out[base + i] = texels[4 * i];
    }
    mem_free(texels);
    g->glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return ok;
}

/* ---- rendering a full shader --------------------------------------------- */

bool gl_render_full(GlHarness *g, const char *shader, int w, int h, float *rgb,
                    double *frame_ms, char *err, size_t errlen)
{
    if (w <= 0 || h <= 0) {
        errbuf_printf(err, errlen, "bad image size %dx%d", w, h);
        return false;
    }
    GLint max_size = 0;
    g->glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    if (w > max_size || h > max_size) {
        errbuf_printf(err, errlen, "image size %dx%d is above the GL limit %d", w, h,
                (int)max_size);
        return false;
    }
    const char *parts[] = { shader };
    GLuint prog = link_program(g, parts, 1, err, errlen);
    if (!prog)
        return false;
    GLuint tex = float_texture(g, w, h, NULL);
    GLuint fbo = 0;
    g->glGenFramebuffers(1, &fbo);
    bool ok = attach_target(g, fbo, tex, err, errlen);
    float *px = NULL;
    if (ok) {
        g->glUseProgram(prog);
        GLint loc = g->glGetUniformLocation(prog, "uResolution");
        if (loc >= 0)
            g->glUniform2f(loc, (float)w, (float)h);
        set_time_uniform(g, prog);
        g->glViewport(0, 0, w, h);
        px = mem_alloc((size_t)w * (size_t)h * 4 * sizeof(float));
        g->glPixelStorei(GL_PACK_ALIGNMENT, 4);
        if (frame_ms) {                  /* the first frame compiles the shader */
            g->glDrawArrays(GL_TRIANGLES, 0, 3);
            g->glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, px);
        }
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        g->glDrawArrays(GL_TRIANGLES, 0, 3);
        g->glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, px);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        if (frame_ms)
            *frame_ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6;
        ok = check_gl_error(g, "rendering the shader", err, errlen);
    }
    /* GL's row 0 is the bottom one; ours is the top. */
    for (int j = 0; ok && j < h; j++) {
        const float *src = px + (size_t)(h - 1 - j) * (size_t)w * 4;
        float *dst = rgb + (size_t)j * (size_t)w * 3;
        for (int i = 0; i < w; i++)
            for (int c = 0; c < 3; c++)
                dst[3 * i + c] = src[4 * i + c];
    }
    mem_free(px);
    g->glBindFramebuffer(GL_FRAMEBUFFER, 0);
    g->glDeleteFramebuffers(1, &fbo);
    g->glDeleteTextures(1, &tex);
    g->glDeleteProgram(prog);
    return ok;
}

/* ---- the numeric cross-check of a scene ---------------------------------- */

typedef struct PointSet { float *xyz; int n, cap; } PointSet;
static void scene_points(const Scene *s, int min_points, PointSet *ps);

/* A small deterministic generator (xorshift64*), so a run is reproducible. */
typedef struct Rng { uint64_t s; } Rng;

static double rng_unit(Rng *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return (double)((r->s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static void push_point(PointSet *ps, float x, float y, float z)
{
    if (ps->n == ps->cap) {
        ps->cap = ps->cap ? 2 * ps->cap : 4096;
        ps->xyz = mem_realloc(ps->xyz, (size_t)ps->cap * 3 * sizeof(float));
    }
    ps->xyz[3 * ps->n + 0] = x;
    ps->xyz[3 * ps->n + 1] = y;
    ps->xyz[3 * ps->n + 2] = z;
    ps->n++;
}

static float vlen(const float v[3]) { return sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* The box the grid covers: the scene's bounds padded by 10% (at least a
 * little, so flat shapes get thickness).  An unbounded scene (a plane) is
 * cut to the cube around the camera's target as wide as the camera is far. */
static void grid_box(const Scene *s, float lo[3], float hi[3])
{
    const Camera *cam = &s->camera;
    float dv[3] = { cam->from[0] - cam->at[0], cam->from[1] - cam->at[1],
                    cam->from[2] - cam->at[2] };
    float reach = vlen(dv);
    if (!(reach > 1e-3f))
        reach = 1.0f;
    float size = 0.0f;
    bool bounded = scene_bounds(s, lo, hi);
    for (int a = 0; a < 3; a++) {
        if (!bounded) {
            float clo = cam->at[a] - reach, chi = cam->at[a] + reach;
            lo[a] = lo[a] > clo ? lo[a] : clo;
            hi[a] = hi[a] < chi ? hi[a] : chi;
            if (!(lo[a] < hi[a])) {
                lo[a] = clo;
                hi[a] = chi;
            }
        }
        if (!(hi[a] >= lo[a]) || !isfinite(lo[a]) || !isfinite(hi[a])) {
            lo[a] = cam->at[a] - reach;
            hi[a] = cam->at[a] + reach;
        }
        size = fmaxf(size, hi[a] - lo[a]);
    }
    for (int a = 0; a < 3; a++) {
        float pad = fmaxf(0.1f * (hi[a] - lo[a]), fmaxf(0.05f * size, 1e-3f));
        lo[a] -= pad;
        hi[a] += pad;
    }
}

/* The pixel's ray by the camera model of docs/rendering.md (pixel centre i+½, j+½). */
/* Points within a pixel's footprint of the surface: the camera's rays over
 * the image, marched on the CPU; each hit jittered by ±one footprint per
 * axis, as many times as needed to reach `want`.  Returns the hits found. */
static int surface_points(const Scene *s, int want, Rng *rng, PointSet *ps)
{
    const RenderSettings *rs = &s->render;
    int w = rs->width > 0 ? rs->width : render_default.width;
    int h = rs->height > 0 ? rs->height : render_default.height;
    MarchParams mp = march_params(s, rs);
    TapeScratch *scratch = tape_scratch_new(s->dist);
    double pixel_angle = 2.0 * camera_tan_half_fov(&s->camera) / h;
    int side = (int)ceil(sqrt((double)want));
    float *hits = mem_alloc((size_t)side * (size_t)side * 4 * sizeof(float));
    int nhits = 0;
    for (int j = 0; j < side; j++)
        for (int i = 0; i < side; i++) {
            double px = ((double)i + rng_unit(rng)) * w / side;
            double py = ((double)j + rng_unit(rng)) * h / side;
            float origin[3], dir[3];
            camera_ray(&s->camera, w, h, (float)px, (float)py, origin, dir);
            MarchResult m = march_ray(s->dist, scratch, &mp, s->camera.from, dir,
                                      rs->normals, NULL, 0);
            if (m.outcome != MARCH_HIT)
                continue;
            float *q = hits + 4 * nhits++;
            memcpy(q, m.p, 3 * sizeof(float));
            q[3] = (float)(pixel_angle * fmax(m.t, 1e-3));
        }
    for (int k = 0; nhits > 0 && k < want; k++) {
        const float *q = hits + 4 * (k % nhits);
        float jit[3];
        for (int a = 0; a < 3; a++)
            jit[a] = q[a] + (float)((2.0 * rng_unit(rng) - 1.0) * q[3]);
        push_point(ps, jit[0], jit[1], jit[2]);
    }
    mem_free(hits);
    tape_scratch_free(scratch);
    return nhits;
}

int crosscheck_points(const Scene *s, int min_points, float **xyz)
{
    PointSet ps = { 0 };
    scene_points(s, min_points > 0 ? min_points : CROSSCHECK_MIN_POINTS, &ps);
    *xyz = ps.xyz;
    return ps.n;
}

static void scene_points(const Scene *s, int min_points, PointSet *ps)
{
    Rng rng = { 0x9e3779b97f4a7c15ull };
    float lo[3], hi[3];
    grid_box(s, lo, hi);
    int ngrid = (min_points + 1) / 2;
    int k = (int)ceil(cbrt((double)ngrid));
    if (k < 2)
        k = 2;
    /* Off the cells' centres, by a different fraction on each axis: a grid
     * of centres over a symmetric box lies on the planes x = 0, x = z and
     * x = -z, where repeat_polar's sectors and repeat's cells meet.  A field
     * may jump there (a copy off its sector's centre line), and which side
     * a point on the seam falls is decided by the last bit of an atan or a
     * floor, so the two backends could each be right and still differ. */
    static const float frac[3] = { 0.41f, 0.53f, 0.29f };
    for (int iz = 0; iz < k; iz++)
        for (int iy = 0; iy < k; iy++)
            for (int ix = 0; ix < k; ix++)
                push_point(ps, lo[0] + (hi[0] - lo[0]) * ((float)ix + frac[0]) / (float)k,
                           lo[1] + (hi[1] - lo[1]) * ((float)iy + frac[1]) / (float)k,
                           lo[2] + (hi[2] - lo[2]) * ((float)iz + frac[2]) / (float)k);
    int want = min_points - ps->n;
    if (want < min_points / 2)
        want = min_points / 2;
    surface_points(s, want, &rng, ps);
    /* A scene the camera does not see: uniform points in the box instead. */
    while (ps->n < min_points)
        push_point(ps, lo[0] + (hi[0] - lo[0]) * (float)rng_unit(&rng),
                   lo[1] + (hi[1] - lo[1]) * (float)rng_unit(&rng),
                   lo[2] + (hi[2] - lo[2]) * (float)rng_unit(&rng));
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* |a - b|, with equal infinities and two NaNs agreeing, one NaN not. */
static double difference(float gl, float cpu)
{
    if (isnan(gl) || isnan(cpu))
        return isnan(gl) && isnan(cpu) ? 0.0 : INFINITY;
    if (isinf(gl) || isinf(cpu))
        return gl == cpu ? 0.0 : INFINITY;
    return fabs((double)gl - (double)cpu);
}

static void first_diagnostic(const DiagCtx *d, const char *what, char *err, size_t errlen)
{
    const Diag *m = diag_count(d) > 0 ? diag_get(d, 0) : NULL;
    if (m && m->loc.file)
        errbuf_printf(err, errlen, "%s: %s:%d:%d: %s", what, m->loc.file, m->loc.line,
                m->loc.col, m->msg);
    else
        errbuf_printf(err, errlen, "%s: %s", what, m ? m->msg : "no GLSL was emitted");
}

static char *emit(const Scene *s, GlslTarget target, const RenderSettings *rs,
                  Arena *arena, char *err, size_t errlen)
{
    DiagCtx *diag = diag_new();
    GlslOptions opt = { .target = target, .entry = "sdf", .scene_name = NULL, .rs = rs };
    char *text = glsl_emit(s, &opt, diag, arena);
    if (!text)
        first_diagnostic(diag, "the GLSL backend cannot express the scene", err, errlen);
    diag_free(diag);
    return text;
}

void crosscheck_compare(const float *xyz, const float *gl, const float *cpu, int n,
                        double tolerance, CrossCheckReport *r)
{
    memset(r, 0, sizeof *r);
    r->npoints = n;
    r->tolerance = tolerance > 0.0 ? tolerance : CROSSCHECK_TOLERANCE;
    double *abs_diff = mem_alloc((size_t)(n > 0 ? n : 1) * sizeof(double));
    r->max_scaled = -1.0;
    for (int i = 0; i < n; i++) {
        double d = difference(gl[i], cpu[i]);
        double scale = isfinite(cpu[i]) && fabsf(cpu[i]) > 1.0f ? fabs((double)cpu[i]) : 1.0;
        double sc = d / scale;
        abs_diff[i] = d;
        r->max_abs = d > r->max_abs ? d : r->max_abs;
        if (sc > r->max_scaled) {
            r->max_scaled = sc;
            memcpy(r->worst, xyz + 3 * (size_t)i, sizeof r->worst);
            r->worst_gl = gl[i];
            r->worst_cpu = cpu[i];
        }
        if (!(sc <= r->tolerance))
            r->nfailed++;
    }
    if (n > 0) {
        qsort(abs_diff, (size_t)n, sizeof *abs_diff, compare_double);
        int k = (int)ceil(0.99 * n) - 1;
        r->p99_abs = abs_diff[k < 0 ? 0 : k];
    } else {
        r->max_scaled = 0.0;
    }
    r->pass = n > 0 && r->max_scaled <= r->tolerance;
    mem_free(abs_diff);
}

bool crosscheck_scene(const Scene *s, int min_points, double tolerance,
                      CrossCheckReport *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    if (min_points < 1)
        min_points = CROSSCHECK_MIN_POINTS;
    if (!s->root || !s->dist) {
        errbuf_printf(err, errlen, "the scene has no shape to check");
        return false;
    }
    Arena *arena = arena_new();
    char *snippet = emit(s, GLSL_PASTE, NULL, arena, err, errlen);
    if (!snippet) {
        arena_free(arena);
        return false;
    }
    GlHarness *g = gl_open(err, errlen);
    if (!g) {
        arena_free(arena);
        return false;
    }
    gl_set_time(g, s->prog->time);      /* the time the CPU's scene was built at */
    PointSet ps = { 0 };
    scene_points(s, min_points, &ps);
    float *gl = mem_alloc((size_t)ps.n * sizeof(float));
    float *cpu = mem_alloc((size_t)ps.n * sizeof(float));
    bool ok = gl_eval_points(g, snippet, "sdf", ps.xyz, ps.n, gl, err, errlen);
    if (ok) {
        float *x = mem_alloc((size_t)ps.n * 3 * sizeof(float));
        float *y = x + ps.n, *z = y + ps.n;
        for (int i = 0; i < ps.n; i++) {
            x[i] = ps.xyz[3 * i];
            y[i] = ps.xyz[3 * i + 1];
            z[i] = ps.xyz[3 * i + 2];
        }
        TapeScratch *scratch = tape_scratch_new(s->dist);
        float *outs[] = { cpu };
        tape_eval(s->dist, scratch, x, y, z, ps.n, outs);
        tape_scratch_free(scratch);
        mem_free(x);
        crosscheck_compare(ps.xyz, gl, cpu, ps.n, tolerance, r);
    }
    mem_free(gl);
    mem_free(cpu);
    mem_free(ps.xyz);
    gl_close(g);
    arena_free(arena);
    return ok;
}

bool crosscheck_render_gl(const Scene *s, const RenderSettings *rs, float *rgb,
                          double *frame_ms, char *err, size_t errlen)
{
    if (!rs)
        rs = &s->render;
    Arena *arena = arena_new();
    char *shader = emit(s, GLSL_FULL, rs, arena, err, errlen);
    bool ok = false;
    if (shader) {
        GlHarness *g = gl_open(err, errlen);
        if (g) {
            gl_set_time(g, s->prog->time);
            ok = gl_render_full(g, shader, rs->width, rs->height, rgb, frame_ms, err, errlen);
            gl_close(g);
        }
    }
    arena_free(arena);
    return ok;
}
