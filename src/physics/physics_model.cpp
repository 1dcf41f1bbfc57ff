#include "physics/physics_model.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <cstring>

#include "core/error.h"

namespace psp::physics {

using namespace body;

namespace {

constexpr double kMinMass = 1e-3;     // MuJoCo needs mass on every moving body (kg)
constexpr double kMinInertia = 1e-6;  // kg m^2

void body_xml(std::string& out, const BodyShape& s,
              const std::array<SegmentInertia, kNumJoints>& seg, int j, int depth) {
  const std::string ind(size_t(depth) * 2, ' ');
  const Vec3 pos = j == 0 ? s.offsets[0] : s.offsets[size_t(j)];
  out += fmt::format("{}<body name=\"{}\" pos=\"{:.9g} {:.9g} {:.9g}\">\n", ind,
                     kJointNames[size_t(j)], pos.x(), pos.y(), pos.z());
  out += j == 0
             ? ind + "  <freejoint name=\"root\"/>\n"
             : fmt::format("{}  <joint name=\"{}\" type=\"ball\"/>\n", ind, kJointNames[size_t(j)]);
  const SegmentInertia& g = seg[size_t(j)];
  const double m = std::max(g.mass, kMinMass);
  Mat3 I = g.inertia;
  for (int k = 0; k < 3; ++k) I(k, k) = std::max(I(k, k), kMinInertia);
  out += fmt::format(
      "{}  <inertial pos=\"{:.9g} {:.9g} {:.9g}\" mass=\"{:.9g}\" fullinertia=\"{:.9g} {:.9g} "
      "{:.9g} {:.9g} {:.9g} {:.9g}\"/>\n",
      ind, g.com_j.x(), g.com_j.y(), g.com_j.z(), m, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2),
      I(1, 2));
  for (int c = 1; c < kNumJoints; ++c)
    if (kParents[size_t(c)] == j) body_xml(out, s, seg, c, depth + 1);
  out += ind + "</body>\n";
}

std::string model_xml(const BodyShape& s, const std::array<SegmentInertia, kNumJoints>& seg) {
  std::string out =
      "<mujoco model=\"psp-body\">\n"
      "  <compiler angle=\"radian\" balanceinertia=\"true\" inertiafromgeom=\"false\"/>\n"
      "  <option gravity=\"0 -9.81 0\" timestep=\"0.0166666666666667\"/>\n"  // y up (digest 0), 60
                                                                             // Hz
      "  <worldbody>\n";
  body_xml(out, s, seg, 0, 2);
  return out + "  </worldbody>\n</mujoco>\n";
}

}  // namespace

PhysicsModel::PhysicsModel(const BodyShape& shape,
                           const std::array<SegmentInertia, kNumJoints>& seg)
    : shape_(shape) {
  xml_ = model_xml(shape, seg);
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* name = "psp_body.xml";
  if (mj_makeEmptyFileVFS(&vfs, name, int(xml_.size())) != 0)
    throw Error("MuJoCo: cannot create the in-memory model file");
  std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, name)], xml_.data(), xml_.size());
  char err[1000] = "";
  m_ = mj_loadXML(name, &vfs, err, sizeof err);
  mj_deleteVFS(&vfs);
  if (!m_) throw Error(std::string("MuJoCo: model of ") + shape.name + " rejected: " + err);
  for (int j = 0; j < kNumJoints; ++j) {
    body_[size_t(j)] = mj_name2id(m_, mjOBJ_BODY, kJointNames[size_t(j)]);
    const int jid = m_->body_jntadr[body_[size_t(j)]];
    qpos_[size_t(j)] = m_->jnt_qposadr[jid];
    dof_[size_t(j)] = m_->jnt_dofadr[jid];
  }
}

PhysicsModel::~PhysicsModel() {
  if (m_) mj_deleteModel(m_);
}

int PhysicsModel::nq() const { return m_->nq; }
int PhysicsModel::nv() const { return m_->nv; }
double PhysicsModel::total_mass() const { return mj_getTotalmass(m_); }

PhysicsState::PhysicsState(const PhysicsModel& model)
    : model_(&model), d_(mj_makeData(model.mj())) {
  if (!d_) throw Error("MuJoCo: cannot allocate the state");
}

PhysicsState::~PhysicsState() {
  if (d_) mj_deleteData(d_);
}

void set_pose(const PhysicsModel& model, PhysicsState& state, const Mat3* R_local,
              const Vec3& root_w) {
  const mjModel* m = model.mj();
  mjData* d = state.mj();
  for (int j = 0; j < kNumJoints; ++j) {
    double* q = d->qpos + model.qpos_adr(j);
    if (j == 0) {
      for (int k = 0; k < 3; ++k) q[k] = root_w[k];
      q += 3;
    }
    const Quat r = quat_from_matrix(R_local[j]);
    q[0] = r.w();
    q[1] = r.x();
    q[2] = r.y();
    q[3] = r.z();
  }
  mj_kinematics(m, d);
  mj_comPos(m, d);
}

Vec3 joint_position(const PhysicsModel& model, const PhysicsState& state, int joint) {
  const double* p = state.mj()->xpos + 3 * model.body_id(joint);
  return Vec3(p[0], p[1], p[2]);
}

void mass_matrix_and_bias(const PhysicsModel& model, PhysicsState& state, Eigen::MatrixXd& M,
                          Eigen::VectorXd& h) {
  const mjModel* m = model.mj();
  mjData* d = state.mj();
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_crb(m, d);
  mj_comVel(m, d);
  M.resize(m->nv, m->nv);
  h.resize(m->nv);
  // row-major dense M from MuJoCo's sparse qM (symmetric, so the layout does not matter)
  mj_fullM(m, M.data(), d->qM);
  mj_rne(m, d, 0, h.data());  // flg_acc = 0: Coriolis + gravity
}

}  // namespace psp::physics
