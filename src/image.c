/* image.c: image files: PNG through libpng (image_png.c), the rest through
 * the OpenImageIO plugin, loaded on demand.
 *
 * PNG files (renders, heatmaps) are written here: encoded to 8-bit sRGB a
 * row at a time.  Reading a PNG needs no plugin either.  Every output,
 * PNG or the plugin's, is opened here through outfile.h (whole or not at
 * all; devices and FIFOs directly; symlinks followed; permissions kept);
 * the plugin is handed the name of the file to write.
 *
 * Nothing here links OpenImageIO: the plugin sdfc-image.so (image_oiio.cpp)
 * is dlopen()ed the first time an image is written or read, so commands
 * that write no image never pay for it.  The plugin is looked for, in this
 * order: $SDFC_IMAGE_PLUGIN; beside the executable
 * (dirname(/proc/self/exe)/sdfc-image.so); the installed layout
 * (dirname(/proc/self/exe)/../lib/sdfc/sdfc-image.so).  Errors come back as
 * a message in the caller's buffer (the reason only: the caller names the
 * file); nothing is printed.
 *
 * AOVs: image_write_exr_aov hands named float channels to the plugin;
 * image_write_heatmap draws the false-colour picture and its scale (the
 * colour map and a 3x5 pixel font are below) into 8-bit RGB here and
 * writes it through the same plugin entry.
 */
#include "image.h"
#include "diag.h"

#include "image_png.h"
#include "mem.h"
#include "outfile.h"

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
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

unsigned char image_srgb8(float v)
{
    float e;
    if (!(v > 0.0f))                     /* negative and NaN */
        e = 0.0f;
    else if (v >= 1.0f)
        e = 1.0f;
    else if (v <= 0.0031308f)
        e = 12.92f * v;
    else
        e = 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
    return (unsigned char)lroundf(e * 255.0f);
}

float image_srgb_decode(float e)
{
    if (!(e > 0.0f))
        return 0.0f;
    return e <= 0.04045f ? e / 12.92f : powf((e + 0.055f) / 1.055f, 2.4f);
}

bool image_format_supported(const char *path)
{
    const char *e = extension(path);
    return ext_is(e, "png") || ext_is(e, "exr") || ext_is(e, "jpg") || ext_is(e, "jpeg") ||
           ext_is(e, "tif") || ext_is(e, "tiff");
}


/* ---- PNG, a row at a time ------------------------------------------------------ */

/* Where the rows come from: linear floats (encoded here) or 8-bit values. */
typedef struct PngSource {
    const float *linear;        /* width*height*3, or NULL */
    const unsigned char *rgb8;  /* width*height*3 when linear is NULL */
    int width;
} PngSource;

static void png_row(void *user, int j, unsigned char *out)
{
    const PngSource *src = user;
    size_t n = (size_t)src->width * 3, at = (size_t)j * n;
    if (src->linear)
        for (size_t i = 0; i < n; i++)
            out[i] = image_srgb8(src->linear[at + i]);
    else
        memcpy(out, src->rgb8 + at, n);
}

static bool write_png(const char *path, const PngSource *src, int width, int height,
                      char *err, size_t errlen)
{
    OutFile of;
    if (!outfile_open(&of, path, err, errlen))
        return false;
    bool ok = png_write_rgb8_rows(of.f, width, height, png_row, (void *)src, err, errlen);
    return outfile_commit(&of, ok, err, errlen);
}


/* ---- the plugin ------------------------------------------------------------ */

static pthread_mutex_t plugin_lock = PTHREAD_MUTEX_INITIALIZER;
static void *plugin_handle;
static ImagePluginRead plugin_read;
static ImagePluginWriteStrips plugin_write_strips;
static ImagePluginReadChannels plugin_read_channels;
static ImagePluginCanWrite plugin_can_write;
static char plugin_error[1024];

static bool try_open(const char *path)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(plugin_error, sizeof plugin_error, "%s", e ? e : path);
        return false;
    }
    *(void **)&plugin_read = dlsym(h, IMAGE_PLUGIN_READ);
    *(void **)&plugin_write_strips = dlsym(h, IMAGE_PLUGIN_WRITE_STRIPS);
    *(void **)&plugin_read_channels = dlsym(h, IMAGE_PLUGIN_READ_CHANNELS);
    *(void **)&plugin_can_write = dlsym(h, IMAGE_PLUGIN_CAN_WRITE);
    if (!plugin_read || !plugin_write_strips || !plugin_read_channels || !plugin_can_write) {
        snprintf(plugin_error, sizeof plugin_error,
                 "%s: not an sdfc image plugin of this version (rebuild it)", path);
        plugin_read = NULL;
        plugin_write_strips = NULL;
        plugin_read_channels = NULL;
        plugin_can_write = NULL;
        dlclose(h);
        return false;
    }
    plugin_handle = h;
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

bool image_check_output(const char *path, char *err, size_t errlen)
{
    if (!image_format_supported(path)) {
        errbuf_printf(err, errlen, "unknown image format (use .png, .exr, .jpg or .tif)");
        return false;
    }
    if (!outfile_check(path, err, errlen))
        return false;
    if (ext_is(extension(path), "png"))
        return true;
    return load_plugin(err, errlen) && plugin_can_write(path, err, errlen);
}

/* The plugin writes the channels to the file outfile.h opens for it. */
static bool write_by_plugin(const char *path, int width, int height,
                            const ImagePluginChannel *ch, int nch, char *err, size_t errlen)
{
    if (!load_plugin(err, errlen))
        return false;
    OutFile of;
    if (!outfile_open_path(&of, path, err, errlen))
        return false;
    bool ok = plugin_write_strips(of.write_path, width, height, ch, nch, err, errlen) != 0;
    return outfile_commit(&of, ok, err, errlen);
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
    if (ext_is(extension(path), "png")) {
        PngSource src = { rgb, NULL, width };
        return write_png(path, &src, width, height, err, errlen);
    }
    bool exr = ext_is(extension(path), "exr");
    int bits = exr ? 16 : 8;
    ImagePluginChannel ch[3] = {
        { "R", rgb + 0, 3, bits, !exr, NULL }, { "G", rgb + 1, 3, bits, !exr, NULL },
        { "B", rgb + 2, 3, bits, !exr, NULL },
    };
    return write_by_plugin(path, width, height, ch, 3, err, errlen);
}

bool image_read(const char *path, float **rgb, int *width, int *height,
                char *err, size_t errlen)
{
    *rgb = NULL;
    if (png_is_png(path))
        return png_read_rgb(path, rgb, width, height, err, errlen);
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


/* ---- values as stored ------------------------------------------------------------ */

bool image_write_rgb8(const char *path, const unsigned char *rgb8, int width, int height,
                      char *err, size_t errlen)
{
    const char *e = extension(path);
    if (width <= 0 || height <= 0) {
        errbuf_printf(err, errlen, "empty image");
        return false;
    }
    if (ext_is(e, "png")) {
        PngSource src = { NULL, rgb8, width };
        return write_png(path, &src, width, height, err, errlen);
    }
    if (!(ext_is(e, "jpg") || ext_is(e, "jpeg") || ext_is(e, "tif") || ext_is(e, "tiff"))) {
        errbuf_printf(err, errlen, "8-bit values need an 8-bit format (.png, .jpg or .tif)");
        return false;
    }
    ImagePluginChannel pc[3] = {
        { "R", NULL, 3, 8, 0, rgb8 + 0 }, { "G", NULL, 3, 8, 0, rgb8 + 1 },
        { "B", NULL, 3, 8, 0, rgb8 + 2 },
    };
    return write_by_plugin(path, width, height, pc, 3, err, errlen);
}

bool image_read_rgb8(const char *path, unsigned char **rgb8, int *width, int *height,
                     char *err, size_t errlen)
{
    *rgb8 = NULL;
    if (!png_is_png(path)) {
        FILE *f = fopen(path, "rb");
        if (!f) {
            errbuf_printf(err, errlen, "%s", strerror(errno));
            return false;
        }
        fclose(f);
        errbuf_printf(err, errlen, "not a PNG file");
        return false;
    }
    return png_read_rgb8(path, rgb8, width, height, err, errlen);
}

bool image_write_channels(const char *path, const ImageChannels *c, char *err, size_t errlen)
{
    if (!image_format_supported(path)) {
        errbuf_printf(err, errlen, "unknown image format (use .png, .exr, .jpg or .tif)");
        return false;
    }
    if (c->width <= 0 || c->height <= 0 || c->nchannels <= 0) {
        errbuf_printf(err, errlen, "empty image");
        return false;
    }
    ImagePluginChannel *pc = mem_alloc((size_t)c->nchannels * sizeof *pc);
    bool ok = true;
    for (int k = 0; k < c->nchannels && ok; k++) {
        const char *f = c->formats[k];
        int bits = !strcmp(f, "half") ? 16 : !strcmp(f, "float") ? 32 : !strcmp(f, "uint8") ? 8 : 0;
        if (!bits) {
            errbuf_printf(err, errlen, "channel '%s' is %s, which sdfc does not write", c->names[k], f);
            ok = false;
        }
        pc[k] = (ImagePluginChannel){ c->names[k], c->data + k, c->nchannels, bits, 0, NULL };
    }
    if (ok)
        ok = write_by_plugin(path, c->width, c->height, pc, c->nchannels, err, errlen);
    mem_free(pc);
    return ok;
}


/* ---- EXR with AOV channels --------------------------------------------------- */

bool image_write_exr_aov(const char *path, const float *rgb, int width, int height,
                         const ImageAovChannel *ch, int nch, char *err, size_t errlen)
{
    if (!ext_is(extension(path), "exr")) {
        errbuf_printf(err, errlen, "extra channels need an EXR file (.exr)");
        return false;
    }
    if (width <= 0 || height <= 0) {
        errbuf_printf(err, errlen, "empty image");
        return false;
    }
    if (nch < 0 || (nch > 0 && !ch)) {
        errbuf_printf(err, errlen, "bad channel list");
        return false;
    }
    int base = rgb ? 3 : 0;
    if (base + nch == 0) {
        errbuf_printf(err, errlen, "no channels to write");
        return false;
    }
    static const char *const rgb_names[3] = { "R", "G", "B" };
    for (int c = 0; c < nch; c++) {
        const char *name = ch[c].name;
        if (!name || !*name) {
            errbuf_printf(err, errlen, "channel %d has no name", c + 1);
            return false;
        }
        if (!ch[c].data || ch[c].stride < 0) {
            errbuf_printf(err, errlen, "channel '%s' has no data or a negative stride", name);
            return false;
        }
        for (int k = 0; k < base; k++)
            if (!strcmp(name, rgb_names[k])) {
                errbuf_printf(err, errlen, "channel '%s' clashes with the colour", name);
                return false;
            }
        for (int k = 0; k < c; k++)
            if (!strcmp(name, ch[k].name)) {
                errbuf_printf(err, errlen, "channel '%s' given twice", name);
                return false;
            }
    }
    ImagePluginChannel *pc = mem_alloc((size_t)(base + nch) * sizeof *pc);
    for (int k = 0; k < base; k++)
        pc[k] = (ImagePluginChannel){ rgb_names[k], rgb + k, 3, 16, 0, NULL };
    for (int c = 0; c < nch; c++)
        pc[base + c] = (ImagePluginChannel){ ch[c].name, ch[c].data,
                                             ch[c].stride > 0 ? ch[c].stride : 1, 32, 0, NULL };
    bool ok = write_by_plugin(path, width, height, pc, base + nch, err, errlen);
    mem_free(pc);
    return ok;
}


/* ---- the heatmap --------------------------------------------------------------- */

/* The colour map: control points in 8-bit sRGB at t = 0, 1/4, 1/2, 3/4, 1,
 * joined by straight lines; lightness climbs from the deep blue to the
 * yellow, and the red end stays apart from both. */
static const unsigned char heat_points[5][3] = {
    {  36,  28, 120 },   /* deep blue */
    {  30, 110, 215 },   /* blue */
    {  45, 200, 195 },   /* cyan */
    { 240, 215,  55 },   /* yellow */
    { 215,  45,  35 },   /* red */
};
static const unsigned char heat_missing[3] = { 0, 0, 0 };

void image_heatmap_colour(double t, unsigned char rgb[3])
{
    if (!isfinite(t)) {
        memcpy(rgb, heat_missing, 3);
        return;
    }
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double x = t * 4.0;
    int seg = (int)x;
    if (seg > 3)
        seg = 3;
    double f = x - seg;
    for (int c = 0; c < 3; c++) {
        double a = heat_points[seg][c], b = heat_points[seg + 1][c];
        rgb[c] = (unsigned char)lround(a + (b - a) * f);
    }
}

/* A 3x5 pixel font: five rows per glyph, top first, bit 2 the left column.
 * Letters are capitals whatever the case asked; anything else is '?'. */
typedef struct Glyph {
    char c;
    unsigned char rows[5];
} Glyph;

static const Glyph font[] = {
    { '0', { 7, 5, 5, 5, 7 } }, { '1', { 2, 6, 2, 2, 7 } }, { '2', { 7, 1, 7, 4, 7 } },
    { '3', { 7, 1, 3, 1, 7 } }, { '4', { 5, 5, 7, 1, 1 } }, { '5', { 7, 4, 7, 1, 7 } },
    { '6', { 7, 4, 7, 5, 7 } }, { '7', { 7, 1, 1, 2, 2 } }, { '8', { 7, 5, 7, 5, 7 } },
    { '9', { 7, 5, 7, 1, 7 } },
    { 'A', { 2, 5, 7, 5, 5 } }, { 'B', { 6, 5, 6, 5, 6 } }, { 'C', { 3, 4, 4, 4, 3 } },
    { 'D', { 6, 5, 5, 5, 6 } }, { 'E', { 7, 4, 6, 4, 7 } }, { 'F', { 7, 4, 6, 4, 4 } },
    { 'G', { 3, 4, 5, 5, 3 } }, { 'H', { 5, 5, 7, 5, 5 } }, { 'I', { 7, 2, 2, 2, 7 } },
    { 'J', { 1, 1, 1, 5, 2 } }, { 'K', { 5, 5, 6, 5, 5 } }, { 'L', { 4, 4, 4, 4, 7 } },
    { 'M', { 5, 7, 7, 5, 5 } }, { 'N', { 6, 5, 5, 5, 5 } }, { 'O', { 2, 5, 5, 5, 2 } },
    { 'P', { 6, 5, 6, 4, 4 } }, { 'Q', { 2, 5, 5, 6, 3 } }, { 'R', { 6, 5, 6, 5, 5 } },
    { 'S', { 3, 4, 2, 1, 6 } }, { 'T', { 7, 2, 2, 2, 2 } }, { 'U', { 5, 5, 5, 5, 7 } },
    { 'V', { 5, 5, 5, 5, 2 } }, { 'W', { 5, 5, 7, 7, 5 } }, { 'X', { 5, 5, 2, 5, 5 } },
    { 'Y', { 5, 5, 2, 2, 2 } }, { 'Z', { 7, 1, 2, 4, 7 } },
    { '.', { 0, 0, 0, 0, 2 } }, { '-', { 0, 0, 7, 0, 0 } }, { '+', { 0, 2, 7, 2, 0 } },
    { '_', { 0, 0, 0, 0, 7 } }, { '/', { 1, 1, 2, 4, 4 } }, { ':', { 0, 2, 0, 2, 0 } },
    { '(', { 1, 2, 2, 2, 1 } }, { ')', { 4, 2, 2, 2, 4 } }, { '[', { 6, 4, 4, 4, 6 } },
    { ']', { 3, 1, 1, 1, 3 } }, { '=', { 0, 7, 0, 7, 0 } }, { ',', { 0, 0, 0, 2, 4 } },
    { ' ', { 0, 0, 0, 0, 0 } }, { '?', { 7, 1, 2, 0, 2 } },
};

static const unsigned char *glyph_rows(char c)
{
    if (c >= 'a' && c <= 'z')
        c = (char)(c - 'a' + 'A');
    for (size_t i = 0; i < sizeof font / sizeof font[0]; i++)
        if (font[i].c == c)
            return font[i].rows;
    return glyph_rows('?');
}

typedef struct Canvas {
    unsigned char *px;   /* w*h*3 */
    int w, h;
} Canvas;

static void fill(Canvas *cv, int x0, int y0, int x1, int y1, const unsigned char rgb[3])
{
    x0 = x0 < 0 ? 0 : x0;
    y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > cv->w ? cv->w : x1;
    y1 = y1 > cv->h ? cv->h : y1;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            memcpy(cv->px + 3 * ((size_t)y * (size_t)cv->w + (size_t)x), rgb, 3);
}

/* Width in pixels of text at scale k: 3k per glyph, k between glyphs. */
static int text_width(const char *s, int k)
{
    int n = (int)strlen(s);
    return n ? (4 * n - 1) * k : 0;
}

static void draw_text(Canvas *cv, int x, int y, const char *s, int k, const unsigned char rgb[3])
{
    for (; *s; s++, x += 4 * k) {
        const unsigned char *rows = glyph_rows(*s);
        for (int r = 0; r < 5; r++)
            for (int c = 0; c < 3; c++)
                if (rows[r] & (4 >> c))
                    fill(cv, x + c * k, y + r * k, x + (c + 1) * k, y + (r + 1) * k, rgb);
    }
}

enum { LABEL_MAX = 32 };

/* The strip's text lines: each has a left, a centre and a right part. */
typedef struct StripLine {
    const char *left, *centre, *right;
} StripLine;

/* Lays out min, max and the name in width avail at scale k: picks the
 * precision of the numbers and the lines; returns the number of lines. */
static int strip_layout(double lo, double hi, bool any, const char *name, int avail, int k,
                        char lo_s[LABEL_MAX], char hi_s[LABEL_MAX], StripLine lines[3])
{
    int gap = 2 * 4 * k;                 /* two glyphs' room between parts */
    bool side_by_side = false;
    if (!any) {
        snprintf(lo_s, LABEL_MAX, "n/a");
        snprintf(hi_s, LABEL_MAX, "n/a");
        side_by_side = text_width(lo_s, k) + gap + text_width(hi_s, k) <= avail;
    } else {
        for (int prec = 6; prec >= 1; prec--) {
            snprintf(lo_s, LABEL_MAX, "%.*g", prec, lo);
            snprintf(hi_s, LABEL_MAX, "%.*g", prec, hi);
            if (text_width(lo_s, k) + gap + text_width(hi_s, k) <= avail) {
                side_by_side = true;
                break;
            }
        }
    }
    const char *nm = name && *name ? name : NULL;
    int n = 0;
    if (side_by_side) {
        lines[n++] = (StripLine){ lo_s, NULL, hi_s };
        if (nm && text_width(lo_s, k) + text_width(nm, k) + text_width(hi_s, k) + 2 * gap <= avail)
            lines[0].centre = nm;
        else if (nm)
            lines[n++] = (StripLine){ NULL, nm, NULL };
    } else {
        lines[n++] = (StripLine){ lo_s, NULL, NULL };
        lines[n++] = (StripLine){ NULL, NULL, hi_s };
        if (nm)
            lines[n++] = (StripLine){ NULL, nm, NULL };
        if (n == 3 && text_width(nm, k) + gap + text_width(lo_s, k) <= avail) {
            lines[0].right = nm;         /* the name beside min, when there is room */
            n = 2;
        }
    }
    return n;
}

bool image_write_heatmap(const char *path, const float *values, int stride,
                         int width, int height, const char *name,
                         char *err, size_t errlen)
{
    const char *e = extension(path);
    if (!(ext_is(e, "png") || ext_is(e, "jpg") || ext_is(e, "jpeg") || ext_is(e, "tif") ||
          ext_is(e, "tiff"))) {
        errbuf_printf(err, errlen, "a heatmap needs an 8-bit format (.png, .jpg or .tif)");
        return false;
    }
    if (width <= 0 || height <= 0 || !values || stride < 0) {
        errbuf_printf(err, errlen, "empty image");
        return false;
    }
    size_t st = stride > 0 ? (size_t)stride : 1;
    size_t npix = (size_t)width * (size_t)height;

    double lo = INFINITY, hi = -INFINITY;
    for (size_t p = 0; p < npix; p++) {
        float v = values[p * st];
        if (isfinite(v)) {
            lo = v < lo ? v : lo;
            hi = v > hi ? v : hi;
        }
    }
    bool any = lo <= hi;

    int k = width / 256 < height / 128 ? width / 256 : height / 128;
    k = k < 1 ? 1 : k > 4 ? 4 : k;
    int margin = 2 * k;
    int avail = width - 2 * margin;
    char lo_s[LABEL_MAX], hi_s[LABEL_MAX];
    StripLine lines[3];
    int nlines = strip_layout(lo, hi, any, name, avail, k, lo_s, hi_s, lines);
    int strip = (10 + 7 * nlines) * k;
    if (height > INT_MAX - strip) {
        errbuf_printf(err, errlen, "image too large");
        return false;
    }

    Canvas cv = { mem_alloc((size_t)width * (size_t)(height + strip) * 3), width, height + strip };
    /* the picture */
    for (size_t p = 0; p < npix; p++) {
        float v = values[p * st];
        double t = !isfinite(v) ? NAN : hi > lo ? (v - lo) / (hi - lo) : 0.5;
        image_heatmap_colour(t, cv.px + 3 * p);
    }
    /* the strip: background, bar, labels */
    static const unsigned char background[3] = { 48, 48, 48 }, ink[3] = { 235, 235, 235 };
    fill(&cv, 0, height, width, height + strip, background);
    int x0 = margin, x1 = width - margin;
    if (x1 - x0 < 2) {
        x0 = 0;
        x1 = width;
    }
    int bar_top = height + 2 * k, bar_bottom = bar_top + 6 * k;
    for (int x = x0; x < x1; x++) {
        unsigned char c[3];
        image_heatmap_colour(x1 - x0 > 1 ? (double)(x - x0) / (x1 - x0 - 1) : 0.0, c);
        fill(&cv, x, bar_top, x + 1, bar_bottom, c);
    }
    for (int l = 0; l < nlines; l++) {
        int y = bar_bottom + 2 * k + l * 7 * k;
        if (lines[l].left)
            draw_text(&cv, margin, y, lines[l].left, k, ink);
        if (lines[l].right)
            draw_text(&cv, width - margin - text_width(lines[l].right, k), y,
                      lines[l].right, k, ink);
        if (lines[l].centre) {
            int tw = text_width(lines[l].centre, k);
            int x = tw <= avail ? (width - tw) / 2 : margin;
            draw_text(&cv, x, y, lines[l].centre, k, ink);
        }
    }

    bool ok;
    if (ext_is(extension(path), "png")) {
        PngSource src = { NULL, cv.px, cv.w };
        ok = write_png(path, &src, cv.w, cv.h, err, errlen);
    } else {                             /* the 8-bit canvas as it is, no float copy */
        ImagePluginChannel pc[3] = {
            { "R", NULL, 3, 8, 0, cv.px + 0 }, { "G", NULL, 3, 8, 0, cv.px + 1 },
            { "B", NULL, 3, 8, 0, cv.px + 2 },
        };
        ok = write_by_plugin(path, cv.w, cv.h, pc, 3, err, errlen);
    }
    mem_free(cv.px);
    return ok;
}


/* ---- reading every channel (tests) --------------------------------------------- */

/* nch strings back to back in a malloc()ed block, as mem_alloc'ed pointers. */
static char **split_names(const char *block, int n)
{
    size_t total = 0;
    for (int c = 0; c < n; c++)
        total += strlen(block + total) + 1;
    char **v = mem_alloc((size_t)n * sizeof(char *) + total);
    char *text = (char *)(v + n);
    memcpy(text, block, total);
    for (int c = 0; c < n; c++) {
        v[c] = text;
        text += strlen(text) + 1;
    }
    return v;
}

bool image_read_channels(const char *path, ImageChannels *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (!load_plugin(err, errlen))
        return false;
    char *names = NULL, *formats = NULL;
    float *data = NULL;
    int w = 0, h = 0, n = 0;
    if (!plugin_read_channels(path, &w, &h, &n, &names, &formats, &data, err, errlen))
        return false;
    size_t count = (size_t)w * (size_t)h * (size_t)n;
    out->width = w;
    out->height = h;
    out->nchannels = n;
    out->names = split_names(names, n);
    out->formats = split_names(formats, n);
    out->data = mem_alloc(count * sizeof(float));
    memcpy(out->data, data, count * sizeof(float));
    free(names);                         /* the plugin's malloc */
    free(formats);
    free(data);
    return true;
}

void image_channels_free(ImageChannels *c)
{
    mem_free(c->names);
    mem_free(c->formats);
    mem_free(c->data);
    memset(c, 0, sizeof *c);
}
