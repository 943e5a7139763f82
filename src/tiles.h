/* tiles.h: one picture rendered as bands by separate jobs, and joined
 * again (sdfc --tile I/N, sdfc --merge; docs/distributed.md).
 *
 * Band I of N of an H-row picture is the rows [floor(I*H/N),
 * floor((I+1)*H/N)), full width; the N bands stacked top to bottom are the
 * picture.  The renderer gives each band's pixels bit for bit as the whole
 * render does (render.h, render_rows), so a merge of the bands is the
 * whole picture, pixel for pixel.
 *
 * Nothing here prints: errors come back as a message (the file named in
 * it) for main to print.
 */
#ifndef SDFC_TILES_H
#define SDFC_TILES_H

#include <stdbool.h>
#include <stddef.h>

/* "I/N": whole numbers with 0 <= I < N <= TILE_MAX_BANDS; false with the
 * reason in err when spec is not that. */
enum { TILE_MAX_BANDS = 16384 };
bool tile_parse(const char *spec, int *index, int *count, char *err, size_t errlen);

/* The rows [*y0, *y1) of band index of count of a height-row picture
 * (empty when count > height leaves it no row). */
void tile_band(int index, int count, int height, int *y0, int *y1);

/* Joins the bands (files, top to bottom) into out, written whole or not at
 * all (outfile.h).  out's format decides: .png (each band an 8-bit RGB PNG,
 * the values copied as they are), .exr or .tif (each band read by the
 * image plugin, every channel kept in its type: half, float or 8-bit).
 * The bands must agree in width and channels (names and types), and their
 * heights must be those of bands 0..n-1 of n of their sum (so a band
 * missing, repeated or out of place is found when the heights show it).
 * JPEG is refused: it would be encoded, lossily, a second time. */
bool tiles_merge(const char *out, const char *const *bands, int n, char *err, size_t errlen);

#endif
