/* tiles.c: bands of a picture and their merge (tiles.h).
 *
 * The bands come in as files and leave as one file: PNG bands are read
 * by libpng as their 8-bit values (image_read_rgb8), the plugin's formats
 * as every channel in its own type (image_read_channels); the values are
 * copied into one picture, never decoded and encoded again, and written
 * by the image writers, through outfile.h.  Rendering a band is
 * render.c's (render_rows).
 */
#include "tiles.h"

#include "diag.h"
#include "image.h"
#include "mem.h"

#include <stdint.h>
#include <string.h>
#include <strings.h>

static bool parse_count(const char *s, const char *end, long *v)
{
    if (s == end || end - s > 9)
        return false;
    long x = 0;
    for (const char *c = s; c < end; c++) {
        if (*c < '0' || *c > '9')
            return false;
        x = x * 10 + (*c - '0');
    }
    *v = x;
    return true;
}

bool tile_parse(const char *spec, int *index, int *count, char *err, size_t errlen)
{
    const char *slash = strchr(spec, '/');
    long i = 0, n = 0;
    if (!slash || !parse_count(spec, slash, &i) || !parse_count(slash + 1, slash + strlen(slash), &n)) {
        errbuf_printf(err, errlen, "--tile needs I/N, band I of N counted from 0 (0/4 to 3/4), "
                                   "found '%s'", spec);
        return false;
    }
    if (n < 1 || n > TILE_MAX_BANDS) {
        errbuf_printf(err, errlen, "--tile I/N needs N from 1 to %d, found '%s'", TILE_MAX_BANDS,
                      spec);
        return false;
    }
    if (i >= n) {
        errbuf_printf(err, errlen, "--tile I/N counts bands from 0: I from 0 to %ld for N = %ld, "
                                   "found '%s'", n - 1, n, spec);
        return false;
    }
    *index = (int)i;
    *count = (int)n;
    return true;
}

void tile_band(int index, int count, int height, int *y0, int *y1)
{
    *y0 = (int)((int64_t)index * height / count);
    *y1 = (int)((int64_t)(index + 1) * height / count);
}

/* The format family of a file name: "png", "exr", "tif", "jpg" or NULL. */
static const char *format_of(const char *path)
{
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    if (!dot || (slash && dot < slash))
        return NULL;
    dot++;
    if (!strcasecmp(dot, "png")) return "png";
    if (!strcasecmp(dot, "exr")) return "exr";
    if (!strcasecmp(dot, "tif") || !strcasecmp(dot, "tiff")) return "tif";
    if (!strcasecmp(dot, "jpg") || !strcasecmp(dot, "jpeg")) return "jpg";
    return NULL;
}

/* The heights of the bands, in order, must be those of bands 0..n-1 of n
 * of their sum. */
static bool heights_agree(const char *const *bands, const int *h, int n, int64_t total, char *err,
                          size_t errlen)
{
    if (total > 16384) {
        errbuf_printf(err, errlen, "the bands add up to %lld rows, more than the 16384 of the "
                                   "largest picture", (long long)total);
        return false;
    }
    for (int i = 0; i < n; i++) {
        int y0, y1;
        tile_band(i, n, (int)total, &y0, &y1);
        if (h[i] != y1 - y0) {
            errbuf_printf(err, errlen, "'%s' has %d rows where band %d of %d of a %lld-row picture "
                                       "(--tile %d/%d) has %d: is a band missing, repeated or out "
                                       "of order?", bands[i], h[i], i, n, (long long)total, i, n,
                          y1 - y0);
            return false;
        }
    }
    return true;
}

static bool merge_png(const char *out, const char *const *bands, int n, char *err, size_t errlen)
{
    unsigned char *all = NULL;
    int *heights = mem_alloc((size_t)n * sizeof *heights);
    int width = 0;
    int64_t rows = 0;
    bool ok = true;
    char why[512];
    for (int i = 0; i < n && ok; i++) {
        unsigned char *px;
        int w, h;
        if (!image_read_rgb8(bands[i], &px, &w, &h, why, sizeof why)) {
            errbuf_printf(err, errlen, "cannot read '%s': %s", bands[i], why);
            ok = false;
            break;
        }
        if (i > 0 && w != width) {
            errbuf_printf(err, errlen, "'%s' is %d pixels wide, '%s' %d: bands of one picture "
                                       "have its width", bands[i], w, bands[0], width);
            ok = false;
        } else if (rows + h > 16384) {
            errbuf_printf(err, errlen, "the bands add up to more than the 16384 rows of the "
                                       "largest picture");
            ok = false;
        } else {
            width = w;
            heights[i] = h;
            size_t row = (size_t)w * 3;
            all = mem_realloc(all, row * (size_t)(rows + h));
            memcpy(all + row * (size_t)rows, px, row * (size_t)h);
            rows += h;
        }
        mem_free(px);
    }
    ok = ok && heights_agree(bands, heights, n, rows, err, errlen);
    if (ok && !image_write_rgb8(out, all, width, (int)rows, why, sizeof why)) {
        errbuf_printf(err, errlen, "cannot write '%s': %s", out, why);
        ok = false;
    }
    mem_free(all);
    mem_free(heights);
    return ok;
}

static bool same_channels(const ImageChannels *a, const ImageChannels *b)
{
    if (a->nchannels != b->nchannels)
        return false;
    for (int k = 0; k < a->nchannels; k++)
        if (strcmp(a->names[k], b->names[k]) || strcmp(a->formats[k], b->formats[k]))
            return false;
    return true;
}

/* "R G B (half)"-like list of a band's channels, for a message. */
static void channel_list(const ImageChannels *c, char *buf, size_t n)
{
    size_t at = 0;
    buf[0] = '\0';
    for (int k = 0; k < c->nchannels && at + 1 < n; k++) {
        int w = snprintf(buf + at, n - at, "%s%s:%s", k ? " " : "", c->names[k], c->formats[k]);
        if (w < 0)
            break;
        at += (size_t)w;
    }
}

static bool merge_channels(const char *out, const char *const *bands, int n, char *err,
                           size_t errlen)
{
    ImageChannels first = {0}, band = {0};
    float *all = NULL;
    int *heights = mem_alloc((size_t)n * sizeof *heights);
    int64_t rows = 0;
    bool ok = true;
    char why[512];
    for (int i = 0; i < n && ok; i++) {
        ImageChannels *c = i == 0 ? &first : &band;
        if (!image_read_channels(bands[i], c, why, sizeof why)) {
            errbuf_printf(err, errlen, "cannot read '%s': %s", bands[i], why);
            ok = false;
            break;
        }
        if (i > 0 && c->width != first.width) {
            errbuf_printf(err, errlen, "'%s' is %d pixels wide, '%s' %d: bands of one picture "
                                       "have its width", bands[i], c->width, bands[0], first.width);
            ok = false;
        } else if (i > 0 && !same_channels(c, &first)) {
            char a[256], b[256];
            channel_list(c, a, sizeof a);
            channel_list(&first, b, sizeof b);
            errbuf_printf(err, errlen, "'%s' has the channels %s, '%s' %s: bands of one picture "
                                       "have its channels", bands[i], a, bands[0], b);
            ok = false;
        } else if (rows + c->height > 16384) {
            errbuf_printf(err, errlen, "the bands add up to more than the 16384 rows of the "
                                       "largest picture");
            ok = false;
        } else {
            heights[i] = c->height;
            size_t row = (size_t)c->width * (size_t)c->nchannels;
            all = mem_realloc(all, row * (size_t)(rows + c->height) * sizeof(float));
            memcpy(all + row * (size_t)rows, c->data, row * (size_t)c->height * sizeof(float));
            rows += c->height;
        }
        if (i > 0)
            image_channels_free(&band);
    }
    ok = ok && heights_agree(bands, heights, n, rows, err, errlen);
    if (ok) {
        ImageChannels whole = first;
        whole.height = (int)rows;
        whole.data = all;
        if (!image_write_channels(out, &whole, why, sizeof why)) {
            errbuf_printf(err, errlen, "cannot write '%s': %s", out, why);
            ok = false;
        }
    }
    image_channels_free(&first);
    mem_free(all);
    mem_free(heights);
    return ok;
}

bool tiles_merge(const char *out, const char *const *bands, int n, char *err, size_t errlen)
{
    const char *f = format_of(out);
    if (!f) {
        errbuf_printf(err, errlen, "cannot tell the image format of '%s': use .png, .exr or .tif",
                      out);
        return false;
    }
    if (!strcmp(f, "jpg")) {
        errbuf_printf(err, errlen, "cannot merge into '%s': JPEG is lossy, the bands would be "
                                   "encoded a second time; render them as .png, .exr or .tif",
                      out);
        return false;
    }
    if (n < 1) {
        errbuf_printf(err, errlen, "--merge needs the bands to join");
        return false;
    }
    for (int i = 0; i < n; i++) {
        const char *g = format_of(bands[i]);
        if (!g || strcmp(g, f)) {
            errbuf_printf(err, errlen, "'%s' is not a .%s file like '%s': the bands and the "
                                       "picture have one format", bands[i], f, out);
            return false;
        }
    }
    return !strcmp(f, "png") ? merge_png(out, bands, n, err, errlen)
                             : merge_channels(out, bands, n, err, errlen);
}
