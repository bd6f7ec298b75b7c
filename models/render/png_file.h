// PNG output of the cairo figures, written the way every whole file is
// (base/file_util.h): readers see the old file or the new one, never half.
#ifndef STYLEMOTION_MODELS_RENDER_PNG_FILE_H_
#define STYLEMOTION_MODELS_RENDER_PNG_FILE_H_

#include <cairo.h>

#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "common/file_util.h"

namespace stylemotion::render {

inline absl::Status WritePngAtomically(cairo_surface_t* surface,
                                       const std::string& path) {
  std::string png;
  const cairo_status_t encoded = cairo_surface_write_to_png_stream(
      surface,
      [](void* out, const unsigned char* data, unsigned int length) {
        static_cast<std::string*>(out)->append(
            reinterpret_cast<const char*>(data), length);
        return CAIRO_STATUS_SUCCESS;
      },
      &png);
  if (encoded != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(absl::StrCat(
        "cannot encode ", path, " as PNG: ", cairo_status_to_string(encoded)));
  }
  return WriteFileAtomically(path, png);
}

}  // namespace stylemotion::render

#endif  // STYLEMOTION_MODELS_RENDER_PNG_FILE_H_
