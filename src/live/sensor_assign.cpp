#include "live/sensor_assign.h"

#include <algorithm>

#include "core/error.h"

namespace psp::live {

SensorMap assign_sensors(SensorSource& src, const AssignParams& p, std::FILE* prompts,
                         const std::atomic<bool>* stop) {
  SensorMap map;
  std::vector<int> taken;
  std::vector<SensorSample> samples;
  samples.reserve(4096);
  for (int site = 0; site < kImus; ++site) {
    if (prompts)
      std::fprintf(prompts, "assign %d/6: turn the sensor on the %s\n", site + 1,
                   kImuNames[size_t(site)]),
          std::fflush(prompts);
    std::vector<Quat> ref;
    std::vector<bool> have;
    const double start = steady_seconds();
    int chosen = -1;
    while (chosen < 0) {
      if (stop && *stop) throw Error("sensor assignment interrupted");
      samples.clear();
      const bool alive = src.poll(0.01, samples);
      const double now = steady_seconds();
      if (now - start > p.timeout_s)
        throw Error(std::string("sensor assignment: no sensor turned for the ") +
                    kImuNames[size_t(site)] + " within the time limit");
      ref.resize(size_t(src.device_count())), have.resize(size_t(src.device_count()), false);
      for (const SensorSample& x : samples) {
        if (x.device < 0 || std::find(taken.begin(), taken.end(), x.device) != taken.end())
          continue;
        if (!have[size_t(x.device)] || now - start < p.settle_s * (site > 0)) {
          ref[size_t(x.device)] = x.q, have[size_t(x.device)] = true;
          continue;
        }
        if (quat_angle(ref[size_t(x.device)], x.q) > p.turn_deg * M_PI / 180) {
          chosen = x.device;
          break;
        }
      }
      if (!alive && chosen < 0) throw Error("sensor assignment: the source ended");
    }
    taken.push_back(chosen);
    map.device[size_t(site)] = src.device_name(chosen);
    if (prompts)
      std::fprintf(prompts, "  %s = device %s\n", kImuNames[size_t(site)],
                   map.device[size_t(site)].c_str());
  }
  return map;
}

}  // namespace psp::live
