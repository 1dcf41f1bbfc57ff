#include "io/source_skeleton.h"

namespace psp::io {

int SourceSkeleton::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (names[i] == name) return i;
  return -1;
}

void source_fk(const SourceMotion& m, int frame, std::vector<Mat3>& R_w, std::vector<Vec3>& p_w) {
  const int n = m.skeleton.size();
  R_w.resize(size_t(n));
  p_w.resize(size_t(n));
  const Mat3* R = m.rotations(frame);
  const Vec3* t = m.translations(frame);
  for (int i = 0; i < n; ++i) {
    const int p = m.skeleton.parents[i];
    if (p < 0) {
      R_w[i] = R[i];
      p_w[i] = t[i];
    } else {
      R_w[i] = R_w[p] * R[i];
      p_w[i] = p_w[p] + R_w[p] * t[i];
    }
  }
}

void source_rest_fk(const SourceSkeleton& s, std::vector<Vec3>& p_w) {
  p_w.resize(size_t(s.size()));
  for (int i = 0; i < s.size(); ++i) {
    const int p = s.parents[i];
    p_w[i] = p < 0 ? Vec3::Zero() : Vec3(p_w[p] + s.offsets[i]);
  }
}

}  // namespace psp::io
