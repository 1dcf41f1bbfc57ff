#include "synth/split.h"

#include <cstdint>
#include <filesystem>

#include "core/error.h"

namespace psp::synth {

const char* split_name(Split s) { return s == Split::kTrain ? "train" : s == Split::kVal ? "val" : "test"; }

Split parse_split(const std::string& s) {
  if (s == "train") return Split::kTrain;
  if (s == "val") return Split::kVal;
  if (s == "test") return Split::kTest;
  throw Error("--split: expected train, val or test, got '" + s + "'");
}

namespace {
std::uint32_t fnv1a(const std::string& s) {
  std::uint32_t h = 2166136261u;
  for (unsigned char c : s) h = (h ^ c) * 16777619u;
  return h;
}
}  // namespace

Split split_of(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  if (name.rfind("HDM_tr_", 0) == 0) return Split::kTest;
  const std::string parent = std::filesystem::path(path).parent_path().filename().string();
  if (name.rfind("005_", 0) == 0 || (parent == "005" && name.rfind("05_", 0) == 0)) return Split::kTest;
  // Bandai: hash within the content, so every content has train, val and test clips
  std::string key = name;
  const size_t a = name.find('_'), b = a == std::string::npos ? a : name.find('_', a + 1);
  if (name.rfind("dataset-", 0) == 0 && b != std::string::npos) key = name.substr(a + 1, b - a - 1) + "/" + name;
  const std::uint32_t bucket = fnv1a(key) % 100;
  return bucket < 90 ? Split::kTrain : bucket < 95 ? Split::kVal : Split::kTest;
}

}  // namespace psp::synth
