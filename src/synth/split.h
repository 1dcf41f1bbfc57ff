// The fixed train / val / test split, by source clip (docs/synth.md).
//   HDM05: actor "tr" is test; CMU subject 5 (dance): 8 trials of 4 routines are test, the other
//   12 train; everything else (Bandai, the rest of HDM05 and CMU, CMU-prediction, DeepMimic,
//   Reallusion) is hashed by clip name, 90 / 5 / 5, within Bandai's content label
//   (the word after "dataset-N_"). FNV-1a of the file name: stable across machines and runs.
#pragma once

#include <string>

namespace psp::synth {

enum class Split { kTrain, kVal, kTest };
const char* split_name(Split s);
Split parse_split(const std::string& s);  // "train", "val", "test"; throws psp::Error otherwise
Split split_of(const std::string& path);

}  // namespace psp::synth
