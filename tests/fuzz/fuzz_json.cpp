// JSON inputs: a joint map (against a fixed PSP-named skeleton), a calibration file and a body
// file (psp body --json; tests/fixtures/body_child.json seeds it)
#include "body/skeleton.h"
#include "body/user_body.h"
#include "core/error.h"
#include "fuzz_common.h"
#include "pipeline/calibration.h"
#include "retarget/name_maps.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = psp::fuzz::temp_file(data, size, ".json");
  psp::io::SourceSkeleton skel;
  for (int j = 0; j < psp::body::kNumJoints; ++j) {
    skel.names.push_back(psp::body::kJointNames[size_t(j)]);
    skel.parents.push_back(psp::body::kParents[size_t(j)]);
    skel.offsets.push_back(psp::Vec3(0, 0.1, 0));
    skel.end_sites.push_back(psp::Vec3::Zero());
  }
  try {
    psp::retarget::read_joint_map(path, skel);
  } catch (const psp::Error&) {
  }
  try {
    psp::pipeline::load_calibration(path);
  } catch (const psp::Error&) {
  }
  try {
    psp::body::load_body_file(path);
  } catch (const psp::Error&) {
  }
  return 0;
}
