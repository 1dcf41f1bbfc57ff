#include "synth/split.h"

#include <cctype>
#include <cstdint>
#include <filesystem>

#include "core/error.h"

namespace psp::synth {

const char* split_name(Split s) {
  return s == Split::kTrain ? "train" : s == Split::kVal ? "val" : "test";
}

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
// CMU subject 5 (one dancer): whole routines go to test, so no take of a test routine is
// trained on (trials 9/10, 14/15 and 18-20 are takes of one routine each, cmu-index.csv):
// test 4, 9, 10, 14, 15, 18, 19, 20; train the other 12 (walk 1 and dance 2-3, 5-8, 11-13, 16-17).
Split cmu_dance_split(const std::string& name) {
  const size_t us = name.find('_');
  int trial = 0;
  for (size_t i = us + 1; us != std::string::npos && i < name.size() &&
                          std::isdigit(static_cast<unsigned char>(name[i]));
       ++i)
    trial = trial * 10 + (name[i] - '0');
  switch (trial) {
    case 4:
    case 9:
    case 10:
    case 14:
    case 15:
    case 18:
    case 19:
    case 20:
      return Split::kTest;
    default:
      return trial >= 1 && trial <= 20 ? Split::kTrain : Split::kTest;
  }
}

}  // namespace

Split split_of(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  if (name.rfind("HDM_tr_", 0) == 0) return Split::kTest;
  const std::string parent = std::filesystem::path(path).parent_path().filename().string();
  if (name.rfind("005_", 0) == 0 || (parent == "005" && name.rfind("05_", 0) == 0))
    return cmu_dance_split(name);
  // Bandai: hash within the content, so every content has train, val and test clips
  std::string key = name;
  const size_t a = name.find('_'), b = a == std::string::npos ? a : name.find('_', a + 1);
  if (name.rfind("dataset-", 0) == 0 && b != std::string::npos)
    key = name.substr(a + 1, b - a - 1) + "/" + name;
  const std::uint32_t bucket = fnv1a(key) % 100;
  return bucket < 90 ? Split::kTrain : bucket < 95 ? Split::kVal : Split::kTest;
}

}  // namespace psp::synth
