// image_oiio.cpp: the OpenImageIO plugin (built as sdfc-image.so), the only
// C++ in sdfc.  It exports the C functions of image.h (write, read,
// write_channels, read_channels) and nothing else that sdfc uses; image.c
// dlopen()s it when an image is written or read.
//
// Writing: write_strips takes named channels of 8 bits (encoded here with
// the sRGB curve, or already display-encoded), half (clamped to +-65504)
// or float, per channel where the format allows it (EXR), and converts and
// writes them a strip of rows at a time, so that no copy of the whole
// image is ever made.  It writes exactly the path it is given: image.c
// opens every output through outfile.h (the temporary beside the target
// and its rename, devices, symlinks, permissions, signals), so nothing
// here creates, renames or removes files.
//
// Reading: any format OpenImageIO knows; 8- and 16-bit data is decoded from
// sRGB to linear, float data is taken as linear.  The buffer is malloc()ed
// here (the plugin cannot reach sdfc's allocator); image.c copies it.
//
// Error messages give the reason only; the caller names the file.

#include "image.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>


using OIIO::ImageInput;
using OIIO::ImageOutput;
using OIIO::ImageSpec;
using OIIO::TypeDesc;

static void set_error(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void set_error(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

// Linear [0, 1] to the sRGB-encoded value (IEC 61966-2-1 piecewise curve).
static float srgb_encode(float v)
{
    if (!(v > 0.0f))                     // negative and NaN
        return 0.0f;
    if (v >= 1.0f)
        return 1.0f;
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

static float srgb_decode(float e)
{
    if (!(e > 0.0f))
        return 0.0f;
    return e <= 0.04045f ? e / 12.92f : std::pow((e + 0.055f) / 1.055f, 2.4f);
}

// One channel's value as the plugin stores it (image.h ImagePluginChannel).
static float stored_value(const ImagePluginChannel &c, float v)
{
    if (c.bits == 8) {
        if (c.srgb)
            v = srgb_encode(v);
        v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;    // NaN to 0
        return std::round(v * 255.0f);
    }
    if (c.bits == 16) {                  // half: finite stays finite
        const float half_max = 65504.0f;
        if (!std::isfinite(v))
            return 0.0f;
        return v > half_max ? half_max : v < -half_max ? -half_max : v;
    }
    return v;
}

// A strip of about 4 MB of converted values, in whole blocks of 16 rows
// (OpenEXR's zip block) when the image is that tall.
static int strip_rows(int w, int h, int nch, size_t elem)
{
    size_t row = (size_t)w * (size_t)nch * elem;
    size_t rows = ((size_t)4 << 20) / (row ? row : 1);
    if (rows >= 16)
        rows -= rows % 16;
    if (rows < 1)
        rows = 1;
    return rows > (size_t)h ? h : (int)rows;
}

// Channels of any count and names, each 8-bit, half or float (image.h),
// written to exactly path, a strip of rows at a time.
extern "C" int sdfc_image_plugin_write_strips(const char *path, int w, int h,
                                              const ImagePluginChannel *ch, int nch,
                                              char *err, size_t errlen)
{
    if (w <= 0 || h <= 0 || nch <= 0 || !ch) {
        set_error(err, errlen, "empty image");
        return 0;
    }
    int n8 = 0, n16 = 0;
    for (int c = 0; c < nch; c++) {
        if (!ch[c].name || !ch[c].name[0] || !(ch[c].data || ch[c].data8) || ch[c].stride < 1 ||
            (ch[c].bits != 8 && ch[c].bits != 16 && ch[c].bits != 32) ||
            (ch[c].data8 && ch[c].bits != 8)) {
            set_error(err, errlen, "bad channel %d", c);
            return 0;
        }
        n8 += ch[c].bits == 8;
        n16 += ch[c].bits == 16;
    }
    if (n8 && n8 != nch) {
        set_error(err, errlen, "8-bit and floating-point channels cannot share a file");
        return 0;
    }
    bool bytes = n8 == nch;
    bool mixed = !bytes && n16 && n16 != nch;

    auto out = ImageOutput::create(path);
    if (!out) {
        set_error(err, errlen, "%s", OIIO::geterror().c_str());
        return 0;
    }
    if (mixed && !out->supports("channelformats")) {
        set_error(err, errlen, "this file format cannot mix half and float channels (use .exr)");
        return 0;
    }
    if (nch > 4 && !out->supports("nchannels")) {
        set_error(err, errlen, "this file format cannot hold more than 4 channels (use .exr)");
        return 0;
    }
    TypeDesc fmt = bytes ? TypeDesc::UINT8 : n16 == nch ? TypeDesc::HALF : TypeDesc::FLOAT;
    ImageSpec spec(w, h, nch, fmt);
    spec.channelnames.clear();
    for (int c = 0; c < nch; c++) {
        spec.channelnames.push_back(ch[c].name);
        if (mixed)
            spec.channelformats.push_back(ch[c].bits == 16 ? TypeDesc::HALF : TypeDesc::FLOAT);
    }
    spec.alpha_channel = -1;
    if (bytes) {
        spec.attribute("oiio:ColorSpace", "sRGB");
        spec.attribute("CompressionQuality", 95);
    } else {
        spec.attribute("oiio:ColorSpace", "Linear");
        spec.attribute("compression", "zip");      // lossless for float too
    }
    if (!out->open(path, spec)) {
        set_error(err, errlen, "%s", out->geterror().c_str());
        return 0;
    }
    // One strip buffer, converted from the caller's channels and handed
    // over; 8-bit values go as bytes, the rest as floats (OpenImageIO
    // converts to each channel's type).
    int rows = strip_rows(w, h, nch, bytes ? 1 : sizeof(float));
    size_t per_row = (size_t)w * (size_t)nch;
    std::vector<unsigned char> px8(bytes ? per_row * (size_t)rows : 0);
    std::vector<float> pxf(bytes ? 0 : per_row * (size_t)rows);
    bool ok = true;
    for (int y0 = 0; ok && y0 < h; y0 += rows) {
        int y1 = y0 + rows < h ? y0 + rows : h;
        for (int y = y0; y < y1; y++)
            for (int i = 0; i < w; i++) {
                size_t p = (size_t)y * (size_t)w + (size_t)i;
                size_t q = ((size_t)(y - y0) * (size_t)w + (size_t)i) * (size_t)nch;
                for (int c = 0; c < nch; c++) {
                    size_t at = p * (size_t)ch[c].stride;
                    if (ch[c].data8)
                        px8[q + (size_t)c] = ch[c].data8[at];
                    else if (bytes)
                        px8[q + (size_t)c] = (unsigned char)stored_value(ch[c], ch[c].data[at]);
                    else
                        pxf[q + (size_t)c] = stored_value(ch[c], ch[c].data[at]);
                }
            }
        ok = bytes ? out->write_scanlines(y0, y1, 0, TypeDesc::UINT8, px8.data())
                   : out->write_scanlines(y0, y1, 0, TypeDesc::FLOAT, pxf.data());
    }
    std::string why = ok ? "" : out->geterror();
    if (!out->close() && ok) {
        ok = false;
        why = out->geterror();
    }
    if (!ok)
        set_error(err, errlen, "%s", why.empty() ? "unknown OpenImageIO error" : why.c_str());
    return ok ? 1 : 0;
}

extern "C" int sdfc_image_plugin_can_write(const char *path, char *err, size_t errlen)
{
    auto out = ImageOutput::create(path);      // by the extension; creates no file
    if (!out) {
        std::string why = OIIO::geterror();
        set_error(err, errlen, "OpenImageIO cannot write this format%s%s",
                  why.empty() ? "" : ": ", why.c_str());
        return 0;
    }
    return 1;
}

// Every channel of the first subimage as floats (interleaved), and its spec.
static bool read_floats(const char *path, ImageSpec &spec, std::vector<float> &px, char *err,
                        size_t errlen)
{
    auto in = ImageInput::open(path);
    if (!in) {
        set_error(err, errlen, "%s", OIIO::geterror().c_str());
        return false;
    }
    spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
        set_error(err, errlen, "empty image");
        return false;
    }
    px.resize((size_t)spec.width * (size_t)spec.height * (size_t)spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::FLOAT, px.data())) {
        set_error(err, errlen, "%s", in->geterror().c_str());
        return false;
    }
    in->close();
    return true;
}

extern "C" int sdfc_image_plugin_read(const char *path, float **rgb, int *w, int *h,
                                      char *err, size_t errlen)
{
    *rgb = nullptr;
    ImageSpec spec;
    std::vector<float> data;
    if (!read_floats(path, spec, data, err, errlen))
        return 0;
    int nch = spec.nchannels;
    size_t npix = (size_t)spec.width * (size_t)spec.height;
    bool encoded = spec.format.basetype == TypeDesc::UINT8 ||
                   spec.format.basetype == TypeDesc::UINT16;
    float *outp = (float *)std::malloc(npix * 3 * sizeof(float));
    if (!outp) {
        set_error(err, errlen, "out of memory");
        return 0;
    }
    for (size_t i = 0; i < npix; i++)
        for (int c = 0; c < 3; c++) {
            float v = data[i * (size_t)nch + (size_t)(c < nch ? c : 0)];
            outp[i * 3 + (size_t)c] = encoded ? srgb_decode(v) : v;
        }
    *rgb = outp;
    *w = spec.width;
    *h = spec.height;
    return 1;
}

// Every channel as stored, as floats, with the names and per-channel types.
extern "C" int sdfc_image_plugin_read_channels(const char *path, int *w, int *h, int *nch,
                                               char **names, char **formats, float **data,
                                               char *err, size_t errlen)
{
    *names = *formats = nullptr;
    *data = nullptr;
    ImageSpec spec;
    std::vector<float> px;
    if (!read_floats(path, spec, px, err, errlen))
        return 0;
    int n = spec.nchannels;
    size_t count = px.size();
    std::string nm, fm;
    for (int c = 0; c < n; c++) {
        nm += c < (int)spec.channelnames.size() ? spec.channelnames[(size_t)c] : std::string();
        nm.push_back('\0');
        fm += spec.channelformat(c).c_str();
        fm.push_back('\0');
    }
    char *pn = (char *)std::malloc(nm.size());
    char *pf = (char *)std::malloc(fm.size());
    float *pd = (float *)std::malloc(count * sizeof(float));
    if (!pn || !pf || !pd) {
        std::free(pn);
        std::free(pf);
        std::free(pd);
        set_error(err, errlen, "out of memory");
        return 0;
    }
    std::memcpy(pn, nm.data(), nm.size());
    std::memcpy(pf, fm.data(), fm.size());
    std::memcpy(pd, px.data(), count * sizeof(float));
    *names = pn;
    *formats = pf;
    *data = pd;
    *w = spec.width;
    *h = spec.height;
    *nch = n;
    return 1;
}
