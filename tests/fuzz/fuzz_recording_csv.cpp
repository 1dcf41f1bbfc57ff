// the IMU recording CSV reader
#include "core/error.h"
#include "fuzz_common.h"
#include "io/imu_recording.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    psp::io::read_imu_recording(psp::fuzz::temp_file(data, size, ".csv"));
  } catch (const psp::Error&) {
  }
  return 0;
}
