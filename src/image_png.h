/* image_png.h: PNG through libpng, without the OpenImageIO plugin (see
 * image_png.c).  image.c is the only user: it chooses the writer by
 * extension and opens the file (outfile.h). */
#ifndef SDFC_IMAGE_PNG_H
#define SDFC_IMAGE_PNG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* Fills one row (row 0 on top) of width 8-bit RGB pixels, 3 * width bytes. */
typedef void (*PngRowFn)(void *user, int row, unsigned char *rgb8);

/* Writes a width x height 8-bit RGB PNG to f, asking row() for each row in
 * turn. */
bool png_write_rgb8_rows(FILE *f, int width, int height, PngRowFn row, void *user,
                         char *err, size_t errlen);
/* true when the file starts with the PNG signature. */
bool png_is_png(const char *path);
/* Reads a PNG as linear floats (*rgb from mem_alloc), as image_read does. */
bool png_read_rgb(const char *path, float **rgb, int *width, int *height,
                  char *err, size_t errlen);
/* Reads an 8-bit RGB PNG's values as stored (*rgb8: width*height*3 bytes
 * from mem_alloc, row 0 on top); any other kind of PNG is an error. */
bool png_read_rgb8(const char *path, unsigned char **rgb8, int *width, int *height,
                   char *err, size_t errlen);

#endif
