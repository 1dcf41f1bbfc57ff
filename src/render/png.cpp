#include "render/png.h"

#include <cstdio>

#include "core/error.h"

namespace psp::render {

void write_png(cairo_surface_t* surface, const std::string& path) {
  // one temporary name per output (as write_text_file, write_npz): a killed write's leftover is
  // replaced by the next write of the same PNG, a failed write removes its own
  const std::string tmp = path + ".tmp";
  if (cairo_surface_write_to_png(surface, tmp.c_str()) != CAIRO_STATUS_SUCCESS) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write PNG");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot replace file");
  }
}

}  // namespace psp::render
