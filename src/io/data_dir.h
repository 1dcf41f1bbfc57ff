// Where the shared data lives and where unpacked archives are cached.
#pragma once

#include <string>

namespace psp::io {

/// The data folder: `explicit_dir` if given, else $PSP_DATA_DIR, else ../shared/data (relative
/// to the working directory, then to the source tree). Throws psp::Error if none exists, or when
/// the variable is "none" (as if the folder were absent: the tests run this way in CI too).
std::string resolve_data_dir(const std::string& explicit_dir = "");

/// The cache folder for unpacked data: $PSP_CACHE_DIR, else $XDG_CACHE_HOME/psp, else
/// ~/.cache/psp. Created if missing.
std::string cache_dir();

/// The trained networks: `explicit_dir` if given, else $PSP_MODELS, else the repository's models/
/// (the shipped default set); throws psp::Error when none exists.
std::string resolve_model_dir(const std::string& explicit_dir = "");

/// A file shipped in the repository (e.g. "samples/demo_child.npz"), by its path in the source
/// tree.
std::string repo_file(const std::string& relative);

/// Unpacks a .tar.xz archive into cache_dir()/<stem>/ once (a marker file records success) and
/// returns that folder.
std::string unpack_archive(const std::string& archive_path);

}  // namespace psp::io
