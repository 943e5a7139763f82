/* image.h: writing images, with OpenImageIO loaded on demand.
 *
 * PNG, the format of nearly every render, is written and read here through
 * libpng (image_png.c).  The other formats go through OpenImageIO, which is
 * C++ and costs ~0.5 s and ~130 MB of shared libraries to load, so it lives
 * in a plugin (image_oiio.cpp built as sdfc-image.so) that is dlopen()ed
 * only when such an image is written or read.  The format follows the
 * extension (png, exr, jpg/jpeg, tif/tiff); PNG/JPEG/TIFF get sRGB-encoded
 * 8-bit values, EXR linear half floats (clamped to the largest half,
 * +-65504).  Every image is written through outfile.h (a temporary renamed
 * over the target only when complete; devices and FIFOs directly; symlinks
 * followed; permissions kept), a strip of rows at a time from the caller's
 * floats, never through a whole copy of the picture.
 *
 * For AOVs (render.h RenderAov): image_write_exr_aov adds named 32-bit
 * float channels to an EXR; image_write_heatmap draws one channel in false
 * colour, with its scale, as an 8-bit picture.
 */
#ifndef SDFC_IMAGE_H
#define SDFC_IMAGE_H

#include <stdbool.h>
#include <stddef.h>

/* Linear to 8-bit sRGB (IEC 61966-2-1, rounded to nearest; NaN and
 * negatives 0, 1 and above 255), and an encoded value in [0, 1] back to
 * linear: the one definition every writer and reader uses. */
unsigned char image_srgb8(float linear);
float image_srgb_decode(float encoded);

/* true when the extension of path is one we can write. */
bool image_format_supported(const char *path);

/* Whether an image could be written to path, judged before any work is
 * done: a format we write, a target outfile_check accepts and, for the
 * formats OpenImageIO writes, a plugin that loads and has a writer for it
 * (this loads the plugin, about 0.5 s, which the write would pay anyway). */
bool image_check_output(const char *path, char *err, size_t errlen);

/* Writes W*H*3 linear floats (row 0 on top).  On failure returns false with
 * a message in err. */
bool image_write(const char *path, const float *rgb, int width, int height,
                 char *err, size_t errlen);

/* Reads an image as linear floats (tests, cross-check); *rgb from mem_alloc. */
bool image_read(const char *path, float **rgb, int *width, int *height,
                char *err, size_t errlen);

/* ---- the values as stored (sdfc --merge, tiles.h) ---------------------------
 *
 * image_write_rgb8 writes W*H*3 8-bit values that are sRGB-encoded
 * already (row 0 on top) to an 8-bit format (.png, .jpg, .tif) as they
 * are; image_read_rgb8 reads an 8-bit RGB PNG's values back (any other
 * file is an error).  image_write_channels writes what image_read_channels
 * (below) read, each channel in the type it had in the file (half, float
 * or uint8: a value k / 255 written as k), so a file read and written
 * again holds the same values. */
bool image_write_rgb8(const char *path, const unsigned char *rgb8, int width, int height,
                      char *err, size_t errlen);
bool image_read_rgb8(const char *path, unsigned char **rgb8, int *width, int *height,
                     char *err, size_t errlen);
struct ImageChannels;
bool image_write_channels(const char *path, const struct ImageChannels *c, char *err,
                          size_t errlen);

/* ---- AOVs: extra channels, heatmaps ---------------------------------------
 *
 * Both are written like image_write (outfile.h, in strips); errors come
 * back in err (the reason only). */

/* One channel of floats: pixel (i, j) (row j = 0 on top) is
 * data[(j * width + i) * stride], so the 3 components of a W*H*3 normal
 * array are three channels at normal + 0, 1, 2 with stride 3.  A stride of
 * 0 counts as 1. */
typedef struct ImageAovChannel {
    const char *name;      /* the EXR channel name: "depth", "normal.X", ... */
    const float *data;
    int stride;            /* in floats */
} ImageAovChannel;

/* An EXR with R, G, B from rgb (W*H*3 linear floats, stored as half, as
 * image_write does: clamped to +-65504, a non-finite value as 0; rgb NULL: no R, G, B) and
 * then the nch channels of ch, each as 32-bit float, bit for bit
 * (infinities and NaN included), zip-compressed (lossless).  The names must
 * be non-empty, distinct and, with rgb, not R, G or B.  OpenEXR itself keeps
 * a file's channels sorted by name, so readers see them in their own order
 * (OpenImageIO: R, G, B, then the others by layer and name), not
 * necessarily in the order given.  A path without the .exr extension is an
 * error. */
bool image_write_exr_aov(const char *path, const float *rgb, int width, int height,
                         const ImageAovChannel *ch, int nch, char *err, size_t errlen);

/* A false-colour picture of one channel (pixel (i, j) at
 * values[(j * width + i) * stride], stride 0 counting as 1) in an 8-bit file
 * (.png, .jpg or .tif; anything else, .exr included, is an error).
 *
 * The output is width x (height + S): the top width x height rows are the
 * picture, each finite value v drawn in image_heatmap_colour((v - min) /
 * (max - min)) where min and max are the smallest and largest finite values
 * (t = 0.5 everywhere when they are equal); non-finite values (INFINITY:
 * the depth of a miss; NaN) are drawn in image_heatmap_colour(NAN) (black)
 * and left out of the range.  Below it a dark strip of S rows holds the
 * scale: a bar of the colour map from t = 0 on the left to t = 1 on the
 * right, under it min (left) and max (right) as numbers ("%.Ng", as many
 * digits as fit, N <= 6; "n/a" when no value is finite) and the channel
 * name (NULL or "": none), in a built-in 3x5 pixel font scaled by
 * k = clamp(min(width / 256, height / 128), 1, 4).  S = (10 + 7 * lines) * k, where lines is 1
 * when min, name and max fit on one line, else 2 (3 when even min and max
 * do not fit side by side): 17 rows for a 64-pixel-wide image. */
bool image_write_heatmap(const char *path, const float *values, int stride,
                         int width, int height, const char *name,
                         char *err, size_t errlen);

/* The heatmap's colour map as 8-bit sRGB: t in [0, 1] (clamped) from dark
 * blue through blue, cyan and yellow to red, piecewise linear; a NaN or
 * infinite t gives the colour of non-finite values, black. */
void image_heatmap_colour(double t, unsigned char rgb[3]);

/* Every channel of an image as stored (tests): no sRGB decoding, 8-bit
 * values as k / 255.  Free with image_channels_free. */
typedef struct ImageChannels {
    int width, height, nchannels;
    char **names;          /* nchannels names, in the reader's order */
    char **formats;        /* each channel's type in the file: "half", "float", "uint8", ... */
    float *data;           /* width*height*nchannels floats, interleaved, row 0 on top */
} ImageChannels;

bool image_read_channels(const char *path, ImageChannels *out, char *err, size_t errlen);
void image_channels_free(ImageChannels *c);   /* zeroes *c; a zeroed one is fine */

/* ---- the C interface the plugin exports (dlsym names) --------------------
 *
 * image.c opens every output itself (outfile.h: symlinks, devices,
 * permissions, signals) and hands the plugin the name of the file to write:
 * the plugin writes exactly that path, by name, and never renames. */

typedef int (*ImagePluginRead)(const char *path, float **rgb, int *w, int *h,
                               char *err, size_t errlen);
#define IMAGE_PLUGIN_READ "sdfc_image_plugin_read"

/* A channel for sdfc_image_plugin_write_strips.  bits: 8 (round(255 v), v
 * clamped to [0, 1], NaN as 0; with srgb, v is first encoded from linear
 * by the sRGB curve, else it is already display-encoded), 16 (half: a
 * finite value beyond the largest half, 65504, clamped to +-65504, so that
 * a value finite in float stays finite; NaN and infinities as 0) or 32
 * (float, as is).  A file's channels are all 8-bit or none; mixed half and
 * float need a format with per-channel types (EXR). */
typedef struct ImagePluginChannel {
    const char *name;
    const float *data;     /* pixel p = j * w + i at data[p * stride] */
    int stride;            /* >= 1 */
    int bits;
    int srgb;              /* 8 bits only: encode linear values first */
    const unsigned char *data8;   /* 8 bits only, instead of data: the values
                                     as they are (a picture drawn in 8 bits) */
} ImagePluginChannel;

/* Writes the channels to path, converting and handing over a strip of rows
 * at a time (a few MB), so that writing costs no copy of the image. */
typedef int (*ImagePluginWriteStrips)(const char *path, int w, int h,
                                      const ImagePluginChannel *ch, int nch,
                                      char *err, size_t errlen);
#define IMAGE_PLUGIN_WRITE_STRIPS "sdfc_image_plugin_write_strips"

/* Whether OpenImageIO has a writer for path's extension (nothing is
 * created). */
typedef int (*ImagePluginCanWrite)(const char *path, char *err, size_t errlen);
#define IMAGE_PLUGIN_CAN_WRITE "sdfc_image_plugin_can_write"

/* *names and *formats: nch NUL-terminated strings back to back; *data:
 * w*h*nch floats; all three malloc()ed by the plugin. */
typedef int (*ImagePluginReadChannels)(const char *path, int *w, int *h, int *nch,
                                       char **names, char **formats, float **data,
                                       char *err, size_t errlen);
#define IMAGE_PLUGIN_READ_CHANNELS "sdfc_image_plugin_read_channels"

#endif
