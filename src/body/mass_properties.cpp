#include "body/mass_properties.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/field_check.h"

namespace psp::body {

bool MassParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(voxel_m >= 0.002 && voxel_m <= 0.05, "voxel_m", voxel_m, "in [0.002, 0.05] m")
      .need(density > 500 && density < 2000, "density", density, "in (500, 2000) kg/m^3")
      .need(neighbours >= 1 && neighbours <= 16, "neighbours", neighbours, "in 1..16")
      .ok();
}

namespace {

// a uniform hash grid over the vertices for nearest-neighbour queries
struct VertexGrid {
  double cell;
  std::unordered_map<long long, std::vector<int>> bins;
  static long long key(long i, long j, long k) {
    return (i * 73856093LL) ^ (j * 19349663LL) ^ (k * 83492791LL);
  }
  VertexGrid(const std::vector<Vec3>& v, double c) : cell(c) {
    for (size_t n = 0; n < v.size(); ++n)
      bins[key(long(std::floor(v[n].x() / c)), long(std::floor(v[n].y() / c)),
               long(std::floor(v[n].z() / c)))]
          .push_back(int(n));
  }
  // the k nearest vertices within the 3x3x3 (growing) neighbourhood
  void nearest(const std::vector<Vec3>& v, const Vec3& p, int k,
               std::vector<std::pair<double, int>>& out) const {
    out.clear();
    const long ci = long(std::floor(p.x() / cell)), cj = long(std::floor(p.y() / cell)),
               ck = long(std::floor(p.z() / cell));
    for (int r = 1; r <= 4 && int(out.size()) < k; ++r) {
      out.clear();
      for (long i = ci - r; i <= ci + r; ++i)
        for (long j = cj - r; j <= cj + r; ++j)
          for (long l = ck - r; l <= ck + r; ++l) {
            auto it = bins.find(key(i, j, l));
            if (it == bins.end()) continue;
            for (int n : it->second) out.emplace_back((v[size_t(n)] - p).squaredNorm(), n);
          }
    }
    if (int(out.size()) < k) {  // far from the surface of a coarse mesh: look at every vertex
      out.clear();
      for (size_t n = 0; n < v.size(); ++n) out.emplace_back((v[n] - p).squaredNorm(), int(n));
    }
    const size_t m = std::min(out.size(), size_t(k));
    std::partial_sort(out.begin(), out.begin() + long(m), out.end());
    out.resize(m);
  }
};

}  // namespace

MassProperties mass_properties(const BodyMesh& mesh, const BodyShape& shape, const MassParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("mass properties: " + err);
  const std::vector<Vec3>& V = mesh.rest;
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const Vec3& v : V) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double h = p.voxel_m;
  const int nx = int(std::ceil((hi.x() - lo.x()) / h)) + 1,
            nz = int(std::ceil((hi.z() - lo.z()) / h)) + 1;
  // vertical rays through the column centres: surface crossings per column
  std::vector<std::vector<double>> cross(size_t(nx) * size_t(nz));
  auto tri = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const double x0 = std::min({a.x(), b.x(), c.x()}), x1 = std::max({a.x(), b.x(), c.x()});
    const double z0 = std::min({a.z(), b.z(), c.z()}), z1 = std::max({a.z(), b.z(), c.z()});
    const double det = (b.x() - a.x()) * (c.z() - a.z()) - (c.x() - a.x()) * (b.z() - a.z());
    if (std::abs(det) < 1e-18) return;  // edge-on: a vertical ray misses it
    for (int i = std::max(0, int(std::ceil((x0 - lo.x()) / h - 0.5))); i < nx; ++i) {
      const double x = lo.x() + (i + 0.5) * h + 1e-7;  // off the grid lines to avoid double hits
      if (x > x1) break;
      for (int k = std::max(0, int(std::ceil((z0 - lo.z()) / h - 0.5))); k < nz; ++k) {
        const double z = lo.z() + (k + 0.5) * h + 1.3e-7;
        if (z > z1) break;
        const double u = ((x - a.x()) * (c.z() - a.z()) - (c.x() - a.x()) * (z - a.z())) / det;
        const double w = ((b.x() - a.x()) * (z - a.z()) - (x - a.x()) * (b.z() - a.z())) / det;
        if (u < 0 || w < 0 || u + w > 1) continue;
        cross[size_t(i) * size_t(nz) + size_t(k)].push_back(a.y() + u * (b.y() - a.y()) +
                                                            w * (c.y() - a.y()));
      }
    }
  };
  for (const auto& f : mesh.faces) {
    tri(V[size_t(f[0])], V[size_t(f[1])], V[size_t(f[2])]);
    if (f[3] != f[2]) tri(V[size_t(f[0])], V[size_t(f[2])], V[size_t(f[3])]);
  }
  MassProperties out;
  const double vm = p.density * h * h * h;
  const VertexGrid grid(V, 0.03);
  std::vector<std::pair<double, int>> nn;
  std::array<double, kNumJoints> m{};
  std::array<Vec3, kNumJoints> s1;  // first moments
  std::array<Mat3, kNumJoints> s2;  // second moments sum m r r^T
  s1.fill(Vec3::Zero());
  s2.fill(Mat3::Zero());
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) {
      auto& c = cross[size_t(i) * size_t(nz) + size_t(k)];
      if (c.empty()) continue;
      std::sort(c.begin(), c.end());
      if (c.size() % 2) {
        ++out.odd_columns;
        c.pop_back();
      }
      for (size_t e = 0; e + 1 < c.size(); e += 2)
        for (int j = int(std::ceil((c[e] - lo.y()) / h - 0.5)); lo.y() + (j + 0.5) * h < c[e + 1];
             ++j) {
          const Vec3 q(lo.x() + (i + 0.5) * h, lo.y() + (j + 0.5) * h, lo.z() + (k + 0.5) * h);
          grid.nearest(V, q, p.neighbours, nn);
          double wsum = 0;
          std::array<double, kNumJoints> wj{};
          for (const auto& [d2, n] : nn) {
            const double iw = 1.0 / (std::sqrt(d2) + 1e-4);
            for (int t = 0; t < 4; ++t)
              wj[size_t(mesh.skin.joint[size_t(n)][size_t(t)])] +=
                  iw * mesh.skin.weight[size_t(n)][size_t(t)];
            wsum += iw;
          }
          ++out.n_voxels;
          for (int jt = 0; jt < kNumJoints; ++jt) {
            if (wj[size_t(jt)] == 0) continue;
            const double mm = vm * wj[size_t(jt)] / wsum;
            m[size_t(jt)] += mm;
            s1[size_t(jt)] += mm * q;
            s2[size_t(jt)] += mm * q * q.transpose();
          }
        }
    }
  out.volume_m3 = double(out.n_voxels) * h * h * h;
  const auto J = shape.rest_positions();
  for (int j = 0; j < kNumJoints; ++j) {
    SegmentInertia& s = out.segments[size_t(j)];
    s.mass = m[size_t(j)];
    out.mass += s.mass;
    out.com_w += s1[size_t(j)];
    if (s.mass <= 0) continue;
    const Vec3 com = s1[size_t(j)] / s.mass;
    s.com_j = com - J[size_t(j)];
    const Mat3 C = s2[size_t(j)] - s.mass * com * com.transpose();  // central second moment
    s.inertia = C.trace() * Mat3::Identity() - C;
  }
  if (out.mass > 0) out.com_w /= out.mass;
  return out;
}

const char* segment_group_name(SegmentGroup g) {
  static const char* n[] = {"headneck", "trunk", "arm", "forearm", "hand", "thigh", "leg", "foot"};
  return n[int(g)];
}

SegmentGroup segment_group_of_joint(int j) {
  switch (j) {
    case kNeck:
    case kHead:
      return SegmentGroup::kHeadNeck;
    case kLShoulder:
    case kRShoulder:
      return SegmentGroup::kUpperArm;
    case kLElbow:
    case kRElbow:
      return SegmentGroup::kForearm;
    case kLWrist:
    case kRWrist:
    case kLHand:
    case kRHand:
      return SegmentGroup::kHand;
    case kLHip:
    case kRHip:
      return SegmentGroup::kThigh;
    case kLKnee:
    case kRKnee:
      return SegmentGroup::kShank;
    case kLAnkle:
    case kRAnkle:
    case kLFoot:
    case kRFoot:
      return SegmentGroup::kFoot;
    default:
      return SegmentGroup::kTrunk;  // pelvis, spine, collars
  }
}

std::array<double, kNumGroups> group_mass_percent(const MassProperties& m) {
  std::array<double, kNumGroups> g{};
  for (int j = 0; j < kNumJoints; ++j)
    g[size_t(segment_group_of_joint(j))] += m.segments[size_t(j)].mass;
  for (int k = 0; k < kNumGroups; ++k) {
    const bool limb = k >= int(SegmentGroup::kUpperArm);
    g[size_t(k)] *= 100.0 / m.mass / (limb ? 2.0 : 1.0);
  }
  return g;
}

}  // namespace psp::body
