/* image.c: image files through the OpenImageIO plugin, loaded on demand.
 *
 * Nothing here links OpenImageIO: the plugin sdfc-image.so (image_oiio.cpp)
 * is dlopen()ed the first time an image is written or read, so commands
 * that write no image never pay for it.  The plugin is looked for, in this
 * order: $SDFC_IMAGE_PLUGIN; beside the executable
 * (dirname(/proc/self/exe)/sdfc-image.so); the installed layout
 * (dirname(/proc/self/exe)/../lib/sdfc/sdfc-image.so).  Errors come back as
 * a message in the caller's buffer (the reason only: the caller names the
 * file); nothing is printed.
 */
#include "image.h"
#include "diag.h"

#include "mem.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static const char *extension(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    if (!dot || (slash && dot < slash) || dot == path || (slash && dot == slash + 1))
        return NULL;
    return dot + 1;
}

static bool ext_is(const char *ext, const char *name) { return ext && !strcasecmp(ext, name); }

bool image_format_supported(const char *path)
{
    const char *e = extension(path);
    return ext_is(e, "png") || ext_is(e, "exr") || ext_is(e, "jpg") || ext_is(e, "jpeg") ||
           ext_is(e, "tif") || ext_is(e, "tiff");
}


/* ---- the plugin ------------------------------------------------------------ */

static pthread_mutex_t plugin_lock = PTHREAD_MUTEX_INITIALIZER;
static void *plugin_handle;
static ImagePluginWrite plugin_write;
static ImagePluginRead plugin_read;
static char plugin_error[1024];

static bool try_open(const char *path)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(plugin_error, sizeof plugin_error, "%s", e ? e : path);
        return false;
    }
    ImagePluginWrite w;
    ImagePluginRead r;
    *(void **)&w = dlsym(h, IMAGE_PLUGIN_WRITE);
    *(void **)&r = dlsym(h, IMAGE_PLUGIN_READ);
    if (!w || !r) {
        snprintf(plugin_error, sizeof plugin_error, "%s: not an sdfc image plugin", path);
        dlclose(h);
        return false;
    }
    plugin_handle = h;
    plugin_write = w;
    plugin_read = r;
    return true;
}

static bool load_plugin(char *err, size_t errlen)
{
    pthread_mutex_lock(&plugin_lock);
    if (!plugin_handle) {
        const char *env = getenv("SDFC_IMAGE_PLUGIN");
        if (env && *env) {
            try_open(env);
        } else {
            char exe[4096];
            ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 64);
            char first[1024] = "";
            if (n > 0) {
                exe[n] = '\0';
                char *slash = strrchr(exe, '/');
                if (slash)
                    slash[1] = '\0';
                char *candidate = mem_alloc(sizeof exe + 64);
                snprintf(candidate, sizeof exe + 64, "%ssdfc-image.so", exe);
                if (!try_open(candidate)) {
                    snprintf(first, sizeof first, "%s", plugin_error);
                    snprintf(candidate, sizeof exe + 64, "%s../lib/sdfc/sdfc-image.so", exe);
                    if (!try_open(candidate))
                        snprintf(plugin_error, sizeof plugin_error, "%s", first);
                }
                mem_free(candidate);
            } else {
                snprintf(plugin_error, sizeof plugin_error, "cannot locate the executable");
            }
        }
    }
    bool ok = plugin_handle != NULL;
    if (!ok)
        errbuf_printf(err, errlen, "cannot load the image plugin sdfc-image.so: %s", plugin_error);
    pthread_mutex_unlock(&plugin_lock);
    return ok;
}

bool image_write(const char *path, const float *rgb, int width, int height,
                 char *err, size_t errlen)
{
    if (!image_format_supported(path)) {
        errbuf_printf(err, errlen, "unknown image format (use .png, .exr, .jpg or .tif)");
        return false;
    }
    if (width <= 0 || height <= 0) {
        errbuf_printf(err, errlen, "empty image");
        return false;
    }
    if (!load_plugin(err, errlen))
        return false;
    bool srgb = !ext_is(extension(path), "exr");
    return plugin_write(path, rgb, width, height, srgb ? 1 : 0, err, errlen) != 0;
}

bool image_read(const char *path, float **rgb, int *width, int *height,
                char *err, size_t errlen)
{
    *rgb = NULL;
    if (!load_plugin(err, errlen))
        return false;
    float *raw = NULL;
    int w = 0, h = 0;
    if (!plugin_read(path, &raw, &w, &h, err, errlen))
        return false;
    size_t n = (size_t)w * (size_t)h * 3;
    *rgb = mem_alloc(n * sizeof(float));
    memcpy(*rgb, raw, n * sizeof(float));
    free(raw);                           /* the plugin's malloc (it cannot use mem.h) */
    *width = w;
    *height = h;
    return true;
}
