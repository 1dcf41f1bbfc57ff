#include "io/analysis_csv.h"

#include <fmt/format.h>

#include "core/text_reader.h"

namespace psp::io {

void write_analysis_csv(const std::string& path, const body::MotionAnalysis& a,
                        const std::vector<std::array<double, 2>>& contact, double fps) {
  std::string out =
      "frame,time_s,pelvis_height_m,pelvis_heading_deg,hip_flexion_l_deg,hip_flexion_r_deg,"
      "knee_flexion_l_deg,knee_flexion_r_deg,contact_l,contact_r,contact_prob_l,contact_prob_r";
  for (int j = 0; j < body::kNumJoints; ++j)
    for (const char* ax : {"x", "y", "z"})
      out += fmt::format(",{}_{}", body::kJointNames[size_t(j)], ax);
  out += '\n';
  for (size_t t = 0; t < a.joints_w.size(); ++t) {
    const std::array<double, 2> c = t < contact.size() ? contact[t] : std::array<double, 2>{0, 0};
    out += fmt::format("{},{:.4f},{:.4f},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{},{},{:.3f},{:.3f}", t,
                       double(t) / fps, a.pelvis_height_m[t], a.pelvis_heading_deg[t],
                       a.hip_flexion_deg[t][0], a.hip_flexion_deg[t][1], a.knee_flexion_deg[t][0],
                       a.knee_flexion_deg[t][1], int(c[0] >= 0.5), int(c[1] >= 0.5), c[0], c[1]);
    for (const Vec3& p : a.joints_w[t])
      out += fmt::format(",{:.4f},{:.4f},{:.4f}", p.x(), p.y(), p.z());
    out += '\n';
  }
  write_text_file(path, out);
}

}  // namespace psp::io
