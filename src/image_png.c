/* image_png.c: PNG files through libpng, in the executable itself.
 *
 * PNG is the format of nearly every render, and libpng costs a couple of
 * shared libraries (libpng, zlib) where the OpenImageIO plugin costs
 * hundreds and half a second to load (docs/performance.md), so image.c
 * sends PNG here and everything else to the plugin.  What is written is
 * what the plugin wrote: 8-bit RGB, sRGB-encoded by image_srgb8, rows top
 * to bottom; what is read is what the plugin read: the first three
 * channels (a grey image's one channel three times), 8- or 16-bit values
 * decoded from sRGB to linear.
 *
 * An image is written a row at a time from the caller's pixels (one row
 * of 8-bit values at a time, never a copy of the whole picture), so that
 * a large render costs its float buffer and no second one.
 *
 * libpng reports errors by longjmp; every call that can fail runs inside
 * one setjmp, with nothing on the C stack that needs freeing past it (the
 * rows are allocated before, freed after).
 */
#include "image_png.h"

#include "diag.h"
#include "image.h"
#include "mem.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* libpng's message goes into the caller's buffer (the first one wins). */
typedef struct PngErr {
    char *buf;
    size_t len;
} PngErr;

static void on_error(png_structp png, png_const_charp msg)
{
    PngErr *pe = png_get_error_ptr(png);
    if (pe && pe->buf && pe->len && !pe->buf[0])
        errbuf_printf(pe->buf, pe->len, "%s", msg);
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;                           /* warnings (odd chunks) are not errors */
}

/* libpng's writes, through stdio, with the reason of a failure (ENOSPC)
 * kept for the message instead of libpng's bare "Write Error". */
static void write_data(png_structp png, png_bytep data, size_t n)
{
    FILE *f = png_get_io_ptr(png);
    if (fwrite(data, 1, n, f) != n)
        png_error(png, strerror(errno));
}

static void flush_data(png_structp png)
{
    FILE *f = png_get_io_ptr(png);
    if (fflush(f) != 0)
        png_error(png, strerror(errno));
}

bool png_write_rgb8_rows(FILE *f, int width, int height, PngRowFn row, void *user,
                         char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    PngErr pe = { err, errlen };
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &pe, on_error, on_warning);
    if (!png) {
        errbuf_printf(err, errlen, "out of memory");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    unsigned char *line = mem_alloc((size_t)width * 3);
    volatile bool ok = false;
    if (info && !setjmp(png_jmpbuf(png))) {
        png_set_write_fn(png, f, write_data, flush_data);
        /* level 6 is zlib's own default: a render compresses to about what
         * the plugin wrote, in a fraction of level 9's time.  One filter,
         * each row less the row above, instead of libpng's trial of all
         * five per row: a render's rows are smooth from one to the next.
         * examples/sphere.sdf at 800x600 takes 55 ms of the process's CPU
         * against 70 and 31.6 KB against 32.7; the examples at 400x300 are
         * 3% larger in all (matrices.sdf 25%). */
        png_set_compression_level(png, 6);
        png_set_filter(png, 0, PNG_FILTER_UP);
        png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
        png_write_info(png, info);
        for (int j = 0; j < height; j++) {
            row(user, j, line);
            png_write_row(png, line);
        }
        png_write_end(png, info);
        ok = true;
    }
    if (!ok && err && errlen && !err[0])
        errbuf_printf(err, errlen, "%s", info ? "cannot write the PNG" : "out of memory");
    png_destroy_write_struct(&png, info ? &info : NULL);
    mem_free(line);
    return ok;
}

bool png_is_png(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return false;
    unsigned char sig[8];
    bool yes = fread(sig, 1, 8, f) == 8 && !png_sig_cmp(sig, 0, 8);
    fclose(f);
    return yes;
}

/* Reads a PNG: as linear floats into *rgb, or, when rgb is NULL, as the
 * 8-bit RGB values stored into *rgb8 (only an 8-bit RGB file, what sdfc
 * writes, can be read so). */
static bool read_png(const char *path, float **rgb, unsigned char **rgb8, int *width,
                     int *height, char *err, size_t errlen)
{
    if (rgb)
        *rgb = NULL;
    if (rgb8)
        *rgb8 = NULL;
    if (err && errlen)
        err[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f) {
        errbuf_printf(err, errlen, "%s", strerror(errno));
        return false;
    }
    PngErr pe = { err, errlen };
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &pe, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        png_destroy_read_struct(png ? &png : NULL, info ? &info : NULL, NULL);
        fclose(f);
        errbuf_printf(err, errlen, "out of memory");
        return false;
    }
    /* set before the jump: what the error path frees */
    unsigned char *volatile data = NULL;
    png_bytep *volatile rows = NULL;
    volatile bool ok = false;
    if (!setjmp(png_jmpbuf(png))) {
        png_init_io(png, f);
        png_set_user_limits(png, 1u << 16, 1u << 16);
        png_read_info(png, info);
        png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
        int depth = png_get_bit_depth(png, info), type = png_get_color_type(png, info);
        if (!rgb && (depth != 8 || type != PNG_COLOR_TYPE_RGB))
            png_error(png, "not an 8-bit RGB PNG (what sdfc writes)");
        /* to 8 or 16 bits per channel, grey or RGB, no alpha, no palette */
        if (type == PNG_COLOR_TYPE_PALETTE)
            png_set_palette_to_rgb(png);
        if (type == PNG_COLOR_TYPE_GRAY && depth < 8)
            png_set_expand_gray_1_2_4_to_8(png);
        if (type & PNG_COLOR_MASK_ALPHA)
            png_set_strip_alpha(png);    /* (a tRNS chunk is ignored the same way) */
        if (depth == 16)
            png_set_swap(png);           /* host order (little-endian) */
        png_read_update_info(png, info);
        int nch = png_get_channels(png, info);
        int bytes = png_get_bit_depth(png, info) == 16 ? 2 : 1;
        size_t rowbytes = png_get_rowbytes(png, info);
        data = mem_alloc(rowbytes * h);
        rows = mem_alloc(h * sizeof *rows);
        for (png_uint_32 j = 0; j < h; j++)
            rows[j] = data + j * rowbytes;
        png_read_image(png, rows);
        png_read_end(png, NULL);
        if (rgb) {
            float *out = mem_alloc((size_t)w * h * 3 * sizeof *out);
            float scale = bytes == 2 ? 65535.0f : 255.0f;
            for (png_uint_32 j = 0; j < h; j++)
                for (png_uint_32 i = 0; i < w; i++)
                    for (int c = 0; c < 3; c++) {
                        int k = c < nch ? c : 0;
                        const unsigned char *q = rows[j] + ((size_t)i * nch + k) * bytes;
                        unsigned v = bytes == 2 ? (unsigned)(q[0] | q[1] << 8) : q[0];
                        out[((size_t)j * w + i) * 3 + c] = image_srgb_decode((float)v / scale);
                    }
            *rgb = out;
        } else {
            *rgb8 = data;                /* rowbytes is 3 * w: the rows back to back */
            data = NULL;
        }
        *width = (int)w;
        *height = (int)h;
        ok = true;
    }
    if (!ok && err && errlen && !err[0])
        errbuf_printf(err, errlen, "not a readable PNG");
    png_destroy_read_struct(&png, &info, NULL);
    mem_free(rows);
    mem_free(data);
    fclose(f);
    return ok;
}

bool png_read_rgb(const char *path, float **rgb, int *width, int *height,
                  char *err, size_t errlen)
{
    return read_png(path, rgb, NULL, width, height, err, errlen);
}

bool png_read_rgb8(const char *path, unsigned char **rgb8, int *width, int *height,
                   char *err, size_t errlen)
{
    return read_png(path, NULL, rgb8, width, height, err, errlen);
}
