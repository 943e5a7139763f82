/* image.h: writing images, with OpenImageIO loaded on demand.
 *
 * OpenImageIO is C++ and costs ~0.5 s and ~130 MB of shared libraries to
 * load, so it lives in a plugin (image_oiio.cpp built as sdfc-image.so) that
 * is dlopen()ed only when an image is written.  The format follows the
 * extension (png, exr, jpg/jpeg, tif/tiff); PNG/JPEG/TIFF get sRGB-encoded
 * 8-bit values, EXR linear half floats.  The image goes to a temporary file
 * in the same folder, renamed over the target only when complete, so a
 * failure never leaves a partial file nor harms an existing one.
 */
#ifndef SDFC_IMAGE_H
#define SDFC_IMAGE_H

#include <stdbool.h>
#include <stddef.h>

/* true when the extension of path is one we can write. */
bool image_format_supported(const char *path);

/* Writes W*H*3 linear floats (row 0 on top).  On failure returns false with
 * a message in err. */
bool image_write(const char *path, const float *rgb, int width, int height,
                 char *err, size_t errlen);

/* Reads an image as linear floats (tests, cross-check); *rgb from mem_alloc. */
bool image_read(const char *path, float **rgb, int *width, int *height,
                char *err, size_t errlen);

/* The C interface the plugin exports (dlsym names). */
typedef int (*ImagePluginWrite)(const char *path, const float *rgb, int w, int h,
                                int srgb, char *err, size_t errlen);
typedef int (*ImagePluginRead)(const char *path, float **rgb, int *w, int *h,
                               char *err, size_t errlen);
#define IMAGE_PLUGIN_WRITE "sdfc_image_plugin_write"
#define IMAGE_PLUGIN_READ "sdfc_image_plugin_read"

#endif
