// A motion on the template body, synthesized as psp synth writes it (tests of the training data).
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "body/body_tables.h"
#include "io/npz.h"
#include "synth/dataset.h"
#include "synth/synth_clip.h"

namespace psp::test {

inline synth::SynthClip template_clip(const body::Motion& m, const std::string& name) {
  synth::SampledBody b;
  b.shape = body::template_body();
  b.imu_offsets = body::embedded_tables().template_imu_offsets;
  const std::string path = ::testing::TempDir() + "/" + name + ".npz";
  io::write_npz(path, synth::make_sequence(m, b, {}, nullptr));
  return synth::load_synth_clip(path);
}

}  // namespace psp::test
