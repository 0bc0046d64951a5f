/* image.h - the C interface of bench/image_oiio.cpp, the one C++ translation unit. */
#ifndef BRT_IMAGE_H
#define BRT_IMAGE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Writes an RGB float image (row-major, top row first, values in [0,1] for 8-bit formats) to
 * `path`, the format chosen by its extension (.png, .exr, ... anything OpenImageIO writes).
 * The file is written under a temporary name and renamed. @return 0, or -1 with err set. */
int brt_image_write_rgb(const char *path, int width, int height, const float *rgb, char *err,
                        size_t errcap);

#ifdef __cplusplus
}
#endif
#endif
