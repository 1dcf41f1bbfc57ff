#include "io/data_dir.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/error.h"

#ifndef PSP_SOURCE_DIR
#define PSP_SOURCE_DIR "."
#endif

namespace psp::io {

namespace fs = std::filesystem;

namespace {
// an option's folder, else the environment variable's, else the first default that exists
std::string resolve_dir(const std::string& explicit_dir, const char* option, const char* env_name,
                        const std::vector<fs::path>& defaults, const char* missing) {
  std::error_code ec;
  if (!explicit_dir.empty()) {
    if (!fs::is_directory(explicit_dir, ec))
      throw Error(std::string(option) + " " + explicit_dir + ": not a directory");
    return explicit_dir;
  }
  if (const char* env = std::getenv(env_name); env && *env) {
    // "none": behave as on a machine without the folder (CI runs the tests this way too)
    if (std::string(env) == "none") throw Error(std::string(missing) + " (" + env_name + "=none)");
    if (!fs::is_directory(env, ec))
      throw Error(std::string(env_name) + "=" + env + ": not a directory");
    return env;
  }
  for (const fs::path& p : defaults)
    if (fs::is_directory(p, ec)) return fs::weakly_canonical(p, ec).string();
  throw Error(missing);
}
}  // namespace

std::string resolve_data_dir(const std::string& explicit_dir) {
  return resolve_dir(
      explicit_dir, "--data", "PSP_DATA_DIR",
      {fs::path("../shared/data"), fs::path(PSP_SOURCE_DIR) / "../shared/data"},
      "data folder not found: give --data DIR or set PSP_DATA_DIR (default ../shared/data)");
}

std::string resolve_model_dir(const std::string& explicit_dir) {
  return resolve_dir(explicit_dir, "--models", "PSP_MODELS", {fs::path(PSP_SOURCE_DIR) / "models"},
                     "models folder not found: give --models DIR or set PSP_MODELS (default: the "
                     "repository's models/)");
}

std::string repo_file(const std::string& relative) {
  return (fs::path(PSP_SOURCE_DIR) / relative).string();
}

std::string cache_dir() {
  fs::path p;
  if (const char* env = std::getenv("PSP_CACHE_DIR"); env && *env)
    p = env;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    p = fs::path(x) / "psp";
  else if (const char* h = std::getenv("HOME"); h && *h)
    p = fs::path(h) / ".cache" / "psp";
  else
    p = fs::temp_directory_path() / "psp-cache";
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error("cache folder " + p.string() + ": " + ec.message());
  return p.string();
}

namespace {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

std::string unpack_archive(const std::string& archive) {
  if (!fs::exists(archive)) throw Error(archive + ": no such archive");
  std::string stem = fs::path(archive).filename().string();
  for (const char* ext : {".tar.xz", ".tar.gz", ".tgz", ".tar"})
    if (stem.size() > std::string(ext).size() &&
        stem.compare(stem.size() - std::string(ext).size(), std::string::npos, ext) == 0) {
      stem.resize(stem.size() - std::string(ext).size());
      break;
    }
  const fs::path dest = fs::path(cache_dir()) / stem;
  const fs::path marker = dest / ".psp-unpacked";
  std::error_code ec;
  if (fs::exists(marker, ec)) return dest.string();
  fs::remove_all(dest, ec);
  fs::create_directories(dest, ec);
  const std::string cmd = "tar -xf " + shell_quote(archive) + " -C " + shell_quote(dest.string());
  if (std::system(cmd.c_str()) != 0) throw Error(archive + ": unpacking failed (" + cmd + ")");
  std::ofstream(marker) << archive << "\n";
  return dest.string();
}

}  // namespace psp::io
