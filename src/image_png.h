/* image_png.h: PNG through libpng, without the OpenImageIO plugin (see
 * image_png.c).  image.c is the only user: it chooses the writer by
 * extension and makes the write atomic. */
#ifndef SDFC_IMAGE_PNG_H
#define SDFC_IMAGE_PNG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

/* Writes width*height 8-bit RGB pixels (row 0 on top) as a PNG to f. */
bool png_write_rgb8(FILE *f, const unsigned char *px, int width, int height,
                    char *err, size_t errlen);
/* true when the file starts with the PNG signature. */
bool png_is_png(const char *path);
/* Reads a PNG as linear floats (*rgb from mem_alloc), as image_read does. */
bool png_read_rgb(const char *path, float **rgb, int *width, int *height,
                  char *err, size_t errlen);

#endif
