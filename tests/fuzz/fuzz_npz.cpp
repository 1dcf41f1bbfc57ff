// npz readers: the archive itself, then the IMU recording and SMPL / AMASS motion readers on it
#include "core/error.h"
#include "fuzz_common.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "io/smpl_npz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = psp::fuzz::temp_file(data, size, ".npz");
  try {
    psp::io::read_npz(path);
  } catch (const psp::Error&) {
    return 0;
  }
  try {
    psp::io::read_imu_recording(path);
  } catch (const psp::Error&) {
  }
  try {
    psp::io::read_smpl_npz_motion(path);
  } catch (const psp::Error&) {
  }
  return 0;
}
