// PNG files written whole or not at all: to a temporary name beside the target, then renamed (a
// killed `psp track` left a truncated preview before, issue 16).
#pragma once

#include <cairo.h>

#include <string>

namespace psp::render {

/// Writes the surface to `path` atomically; throws psp::Error naming the file.
void write_png(cairo_surface_t* surface, const std::string& path);

}  // namespace psp::render
