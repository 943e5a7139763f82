/* test_plugin.h: for unit tests that write or read images.  The image
 * plugin (sdfc-image.so, src/image.c) is found beside the sdfc binary;
 * a test binary lives in BUILD/tests/, so use_build_plugin points
 * SDFC_IMAGE_PLUGIN at BUILD/sdfc-image.so unless the environment already
 * says where it is.  channel_index finds a channel of an image read back.
 */
#ifndef SDFC_TEST_PLUGIN_H
#define SDFC_TEST_PLUGIN_H

#include "image.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void use_build_plugin(void)
{
    if (getenv("SDFC_IMAGE_PLUGIN"))
        return;
    char exe[1024];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 64);
    if (n <= 0)
        return;
    exe[n] = '\0';
    char *slash = strrchr(exe, '/');
    if (!slash)
        return;
    *slash = '\0';
    char plugin[1200];
    snprintf(plugin, sizeof plugin, "%s/../sdfc-image.so", exe);
    if (access(plugin, R_OK) == 0)
        setenv("SDFC_IMAGE_PLUGIN", plugin, 1);
}

/* The index of the channel called name, or -1. */
__attribute__((unused)) static int channel_index(const ImageChannels *c, const char *name)
{
    for (int k = 0; k < c->nchannels; k++)
        if (!strcmp(c->names[k], name))
            return k;
    return -1;
}

#endif
