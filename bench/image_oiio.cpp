// image_oiio.cpp - image output through OpenImageIO, behind the C interface of image.h. The only
// C++ in bezierrt: OpenImageIO's API is C++.
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <memory>
#include <string>
#include <unistd.h>

#include "image.h"

extern "C" int brt_image_write_rgb(const char *path, int width, int height, const float *rgb,
                                   char *err, size_t errcap)
{
    using namespace OIIO;
    const std::string final_path(path);
    const std::string ext = final_path.substr(final_path.find_last_of('.') + 1);
    // OpenImageIO picks the format from the name, so the temporary keeps the extension.
    const std::string tmp = final_path + ".tmp." + std::to_string(getpid()) + "." + ext;
    auto out = ImageOutput::create(tmp);
    if (!out) {
        std::snprintf(err, errcap, "%s: no image writer for this extension: %s", path,
                      OIIO::geterror().c_str());
        return -1;
    }
    const bool is_float = ext == "exr" || ext == "hdr" || ext == "tif" || ext == "tiff";
    ImageSpec spec(width, height, 3, is_float ? TypeDesc::FLOAT : TypeDesc::UINT8);
    if (!out->open(tmp, spec) ||
        !out->write_image(TypeDesc::FLOAT, rgb) || !out->close()) {
        std::snprintf(err, errcap, "%s: %s", path, out->geterror().c_str());
        std::remove(tmp.c_str());
        return -1;
    }
    if (std::rename(tmp.c_str(), path) != 0) {
        std::snprintf(err, errcap, "%s: cannot rename the finished image into place", path);
        std::remove(tmp.c_str());
        return -1;
    }
    return 0;
}
