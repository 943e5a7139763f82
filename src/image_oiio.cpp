// image_oiio.cpp: the OpenImageIO plugin (built as sdfc-image.so), the only
// C++ in sdfc.  It exports the C functions of image.h (write, read,
// write_channels, read_channels) and nothing else that sdfc uses; image.c
// dlopen()s it when an image is written or read.
//
// Writing: PNG, JPEG and TIFF get 8-bit values encoded here with the sRGB
// curve (round to nearest, clamped); EXR gets linear half floats.  The image
// is written to a temporary `.name.XXXXXX.ext` beside the target (so the
// format still follows the extension), then renamed over the target; on
// any failure the temporary is removed, so no partial file is ever left and
// an existing file is never harmed.  write_channels (EXR AOVs, heatmaps)
// takes named channels of 8 bits (values already display-encoded), half or
// float, per channel where the format allows it (EXR).
//
// Reading: any format OpenImageIO knows; 8- and 16-bit data is decoded from
// sRGB to linear, float data is taken as linear.  The buffer is malloc()ed
// here (the plugin cannot reach sdfc's allocator); image.c copies it.
//
// Error messages give the reason only; the caller names the file.

#include "image.h"

#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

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

static std::string extension_of(const std::string &path)
{
    size_t slash = path.find_last_of('/');
    size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
        return "";
    return path.substr(dot);
}

// Creates the temporary `.stem.XXXXXX.ext` beside path (permissions as an
// ordinary new file would get); false with the reason in err.
static bool make_temp(const char *path, std::string &tmp, char *err, size_t errlen)
{
    std::string target(path);
    size_t slash = target.find_last_of('/');
    std::string dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
    std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
    std::string ext = extension_of(base);
    std::string stem = base.substr(0, base.size() - ext.size());
    std::string tmpl = dir + "." + stem + ".XXXXXX" + ext;
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    int fd = mkstemps(buf.data(), (int)ext.size());
    if (fd < 0) {
        set_error(err, errlen, "cannot create a file in '%s': %s",
                  dir.empty() ? "." : dir.c_str(), std::strerror(errno));
        return false;
    }
    // mkstemps makes the file 0600; give the image the usual permissions.
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
    close(fd);
    tmp = buf.data();
    return true;
}

// Renames a complete temporary over path, or removes it and reports why.
static int finish(bool ok, const std::string &tmp, const char *path, std::string why,
                  char *err, size_t errlen)
{
    if (ok && std::rename(tmp.c_str(), path) != 0) {
        why = std::string("cannot rename the temporary file: ") + std::strerror(errno);
        ok = false;
    }
    if (!ok) {
        std::remove(tmp.c_str());
        set_error(err, errlen, "%s", why.empty() ? "unknown OpenImageIO error" : why.c_str());
    }
    return ok ? 1 : 0;
}

// Writes the pixels (in `type`) to the open output, then closes it.
static bool write_and_close(ImageOutput &out, TypeDesc type, const void *px, std::string &why)
{
    bool wrote = out.write_image(type, px);
    if (!wrote)
        why = out.geterror();
    if (!out.close() && wrote) {
        wrote = false;
        why = out.geterror();
    }
    return wrote;
}

extern "C" int sdfc_image_plugin_write(const char *path, const float *rgb, int w, int h,
                                       int srgb, char *err, size_t errlen)
{
    std::string tmp;
    if (!make_temp(path, tmp, err, errlen))
        return 0;

    bool ok = false;
    std::string why;
    auto out = ImageOutput::create(tmp);
    if (!out) {
        why = OIIO::geterror();
    } else {
        size_t n = (size_t)w * (size_t)h * 3;
        ImageSpec spec(w, h, 3, srgb ? TypeDesc::UINT8 : TypeDesc::HALF);
        if (srgb) {
            spec.attribute("oiio:ColorSpace", "sRGB");
            spec.attribute("CompressionQuality", 95);
        } else {
            spec.attribute("oiio:ColorSpace", "Linear");
        }
        if (!out->open(tmp, spec)) {
            why = out->geterror();
        } else if (srgb) {
            std::vector<unsigned char> px(n);
            for (size_t i = 0; i < n; i++)
                px[i] = (unsigned char)std::lround(srgb_encode(rgb[i]) * 255.0f);
            ok = write_and_close(*out, TypeDesc::UINT8, px.data(), why);
        } else {
            std::vector<float> px(rgb, rgb + n);
            for (size_t i = 0; i < n; i++)     // half cannot hold NaN usefully
                if (!std::isfinite(px[i]))
                    px[i] = 0.0f;
            ok = write_and_close(*out, TypeDesc::FLOAT, px.data(), why);
        }
    }
    return finish(ok, tmp, path, why, err, errlen);
}

// Channels of any count and names, each 8-bit, half or float (image.h).
extern "C" int sdfc_image_plugin_write_channels(const char *path, int w, int h,
                                                const ImagePluginChannel *ch, int nch,
                                                char *err, size_t errlen)
{
    if (w <= 0 || h <= 0 || nch <= 0 || !ch) {
        set_error(err, errlen, "empty image");
        return 0;
    }
    int n8 = 0, n16 = 0;
    for (int c = 0; c < nch; c++) {
        if (!ch[c].name || !ch[c].name[0] || !ch[c].data || ch[c].stride < 1 ||
            (ch[c].bits != 8 && ch[c].bits != 16 && ch[c].bits != 32)) {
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

    std::string tmp;
    if (!make_temp(path, tmp, err, errlen))
        return 0;
    bool ok = false;
    std::string why;
    auto out = ImageOutput::create(tmp);
    if (!out) {
        why = OIIO::geterror();
    } else if (mixed && !out->supports("channelformats")) {
        why = "this file format cannot mix half and float channels (use .exr)";
    } else if (nch > 4 && !out->supports("nchannels")) {
        why = "this file format cannot hold more than 4 channels (use .exr)";
    } else {
        TypeDesc fmt = bytes ? TypeDesc::UINT8 : n16 == nch ? TypeDesc::HALF : TypeDesc::FLOAT;
        ImageSpec spec(w, h, nch, fmt);
        spec.channelnames.clear();
        for (int c = 0; c < nch; c++) {
            spec.channelnames.push_back(ch[c].name);
            if (mixed)
                spec.channelformats.push_back(ch[c].bits == 16 ? TypeDesc::HALF
                                                               : TypeDesc::FLOAT);
        }
        spec.alpha_channel = -1;
        if (bytes) {
            spec.attribute("oiio:ColorSpace", "sRGB");
            spec.attribute("CompressionQuality", 95);
        } else {
            spec.attribute("oiio:ColorSpace", "Linear");
            spec.attribute("compression", "zip");      // lossless for float too
        }
        size_t npix = (size_t)w * (size_t)h;
        if (!out->open(tmp, spec)) {
            why = out->geterror();
        } else if (bytes) {
            std::vector<unsigned char> px(npix * (size_t)nch);
            for (size_t p = 0; p < npix; p++)
                for (int c = 0; c < nch; c++) {
                    float v = ch[c].data[p * (size_t)ch[c].stride];
                    v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;    // NaN to 0
                    px[p * (size_t)nch + (size_t)c] = (unsigned char)std::lround(v * 255.0f);
                }
            ok = write_and_close(*out, TypeDesc::UINT8, px.data(), why);
        } else {
            std::vector<float> px(npix * (size_t)nch);
            for (size_t p = 0; p < npix; p++)
                for (int c = 0; c < nch; c++) {
                    float v = ch[c].data[p * (size_t)ch[c].stride];
                    if (ch[c].bits == 16 && !std::isfinite(v))
                        v = 0.0f;
                    px[p * (size_t)nch + (size_t)c] = v;
                }
            ok = write_and_close(*out, TypeDesc::FLOAT, px.data(), why);
        }
    }
    return finish(ok, tmp, path, why, err, errlen);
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
