// Interchange formats (docs/interchange.md): glTF 2.0 export read back and animated, AMASS / SMPL
// npz motions (files made at test time by numpy with AMASS's key layout), PSP's SMPL npz round
// trip.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "body/kinematics.h"
#include "body/skinning.h"
#include "core/error.h"
#include "io/csv_field.h"
#include "io/gltf.h"
#include "io/smpl_npz.h"
#include "pipeline/offline.h"
#include "retarget/motion_file.h"
#include "test_util.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

namespace fs = std::filesystem;

// psp eval's CSV columns stay columns whatever a method is called
TEST(CsvField, QuotesWhatWouldSplitARow) {
  EXPECT_EQ(csv_field("psp"), "psp");
  EXPECT_EQ(csv_field("psp [true velocity,contact]"), "\"psp [true velocity,contact]\"");
  EXPECT_EQ(csv_field("a \"b\""), "\"a \"\"b\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
}

// joint positions from a glb's nodes: rest translations, animated rotations and root translation
std::vector<Vec3> glb_joints(const GlbContents& g, int frame) {
  std::vector<Mat3> R(size_t(g.joints));
  std::vector<Vec3> p(size_t(g.joints));
  for (int j = 0; j < g.joints; ++j) {
    const Mat3 Rl = g.rotation[size_t(frame)][size_t(j)].normalized().toRotationMatrix();
    const int par = g.parent[size_t(j)];
    R[size_t(j)] = par < 0 ? Rl : Mat3(R[size_t(par)] * Rl);
    p[size_t(j)] = par < 0 ? g.root_translation[size_t(frame)]
                           : Vec3(p[size_t(par)] + R[size_t(par)] * g.rest_translation[size_t(j)]);
  }
  return p;
}

TEST(Gltf, ExportReadsBackAndItsAnimationMatchesTheMotion) {
  std::mt19937 rng(3);
  const body::BodyShape shape = body::scale_to_height(body::template_body(), 1.2);
  const body::Motion m = test::random_motion(rng, 90, 60, shape, 0.7);
  const SkinnedMesh mesh = bone_boxes(shape);
  const std::string path = ::testing::TempDir() + "/motion.glb";
  write_glb(path, m, mesh);
  const GlbContents g = read_glb(path);
  EXPECT_EQ(g.joints, body::kNumJoints);
  EXPECT_EQ(g.nodes, body::kNumJoints + 1);
  EXPECT_EQ(g.frames, 90);
  EXPECT_EQ(g.vertices, int(mesh.rest.size()));
  EXPECT_EQ(g.triangles, int(mesh.triangles.size()));
  EXPECT_NEAR(g.times[1], 1 / 60.0, 1e-7);
  for (int j = 1; j < body::kNumJoints; ++j) {
    EXPECT_EQ(g.parent[size_t(j)], body::kParents[size_t(j)]);
    EXPECT_LT((g.rest_translation[size_t(j)] - shape.offsets[size_t(j)]).norm(), 1e-9);
  }
  body::FkFrame fk;
  double worst = 0, worst_skin = 0;
  std::vector<Vec3> skinned;
  body::SkinWeights w = mesh.skin;
  std::array<Vec3, body::kNumJoints> J_rest;
  body::FkFrame rest_fk;
  std::array<Mat3, body::kNumJoints> ident;
  ident.fill(Mat3::Identity());
  body::forward_kinematics(shape, ident.data(), shape.offsets[0], rest_fk);
  J_rest = rest_fk.p_wj;
  for (int t = 0; t < 90; t += 7) {
    body::forward_kinematics(shape, m.frame(t), m.root_w[size_t(t)], fk);
    const std::vector<Vec3> p = glb_joints(g, t);
    for (int j = 0; j < body::kNumJoints; ++j)
      worst = std::max(worst, (p[size_t(j)] - fk.p_wj[size_t(j)]).norm());
    // the skin as a glTF viewer applies it: joint global matrix x inverse bind matrix, blended
    body::skin_vertices(mesh.rest, w, J_rest, fk, skinned);
    for (int v = 0; v < g.vertices; v += 13) {
      Vec3 x = Vec3::Zero();
      for (int k = 0; k < 4; ++k) {
        const int j = g.skin_joints[size_t(v)][size_t(k)];
        Eigen::Matrix4d G = Eigen::Matrix4d::Identity();
        G.topLeftCorner<3, 3>() =
            fk.R_wj[size_t(j)];  // the glb's joints reproduce these (checked above)
        G.topRightCorner<3, 1>() = p[size_t(j)];
        x += g.skin_weights[size_t(v)][size_t(k)] *
             (G * g.inverse_bind[size_t(j)] * g.positions[size_t(v)].homogeneous()).head<3>();
      }
      worst_skin = std::max(worst_skin, (x - skinned[size_t(v)]).norm());
    }
  }
  EXPECT_LT(worst, 1e-5);  // float32 storage
  EXPECT_LT(worst_skin, 1e-5);
}

TEST(Gltf, MalformedFilesAreRefused) {
  std::mt19937 rng(1);
  const body::Motion m = test::random_motion(rng, 10, 60, body::template_body());
  const std::string path = ::testing::TempDir() + "/ok.glb";
  write_glb(path, m, bone_boxes(m.shape));
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  auto expect_error = [&](const std::string& b, const char* what) {
    const std::string p = ::testing::TempDir() + "/bad.glb";
    std::ofstream(p, std::ios::binary) << b;
    try {
      read_glb(p);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(bytes.substr(0, bytes.size() - 10), "length");
  std::string magic = bytes;
  magic[0] = 'X';
  expect_error(magic, "magic");
  body::Motion empty = m;
  empty.resize(0);
  EXPECT_THROW(write_glb(path, empty, bone_boxes(m.shape)), Error);
}

// ------------------------------------------------------------------ AMASS / SMPL npz
bool numpy_available() {
  return std::system("/usr/bin/python3 -c 'import numpy' > /dev/null 2>&1") == 0;
}

// writes an AMASS-layout npz with numpy: joint 5 (right knee) bent, root turned, trans moving
void make_amass(const std::string& path, int width, const char* rate_key, double fps, int frames) {
  const std::string py = path + ".py";  // per file: parallel test processes share the temp folder
  std::ofstream(py)
      << "import numpy as np, sys\n"
         "path, width, key, fps, n = sys.argv[1], int(sys.argv[2]), sys.argv[3], "
         "float(sys.argv[4]), int(sys.argv[5])\n"
         "t = np.arange(n) / fps\n"
         "poses = np.zeros((n, width))\n"
         "poses[:, 0] = np.pi / 2                  # AMASS root: +90 deg about x stands a Y-up "
         "body in Z-up\n"
         "poses[:, 15] = 0.8 * np.sin(2 * t)       # joint 5 (right knee), about x\n"
         "poses[:, 66:] = 0.3                      # hands / jaw / eyes: not PSP joints\n"
         "trans = np.stack([0.5 * t, 0.2 * t, 0.9 + 0 * t], 1)   # x, y (forward in Z-up), z (up)\n"
         "kw = {'poses': poses, 'trans': trans, 'betas': np.zeros(16), 'gender': "
         "np.array('female')}\n"
         "if key != 'none': kw[key] = np.array(fps)\n"
         "if width == 165: kw.update(surface_model_type=np.array('smplx'), root_orient=poses[:, "
         ":3], pose_body=poses[:, 3:66])\n"
         "np.savez(path, **kw)\n";
  const std::string cmd = "/usr/bin/python3 " + py + " " + path + " " + std::to_string(width) +
                          " " + rate_key + " " + std::to_string(fps) + " " + std::to_string(frames);
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST(AmassNpz, SmplHAndSmplXLayoutsAndRateKeys) {
  if (!numpy_available())
    GTEST_SKIP() << "needs Debian's python3-numpy (/usr/bin/python3) to write AMASS files";
  const std::string dir = ::testing::TempDir();
  struct Case {
    int width;
    const char* key;
    double fps;
    int joints;
  };
  for (const Case c :
       {Case{156, "mocap_framerate", 120, 52}, Case{165, "mocap_frame_rate", 30, 55}}) {
    const std::string path = dir + "/seq_" + std::to_string(c.width) + "_poses.npz";
    make_amass(path, c.width, c.key, c.fps, 60);
    SmplNpzInfo info;
    const body::Motion m = read_smpl_npz_motion(path, {}, &info);
    EXPECT_EQ(info.source_joints, c.joints);
    EXPECT_DOUBLE_EQ(m.fps, c.fps);
    EXPECT_TRUE(info.z_up);
    EXPECT_EQ(info.gender, "female");
    ASSERT_EQ(m.n_frames(), 60);
    // Z-up -> Y-up: the +90 deg root about x becomes identity (standing, facing +z)
    EXPECT_LT(geodesic_angle(m.frame(10)[0], Mat3::Identity()), 1e-9);
    // local rotations copied: joint 5 about x by 0.8 sin(2t)
    const double t = 10 / c.fps;
    EXPECT_LT(geodesic_angle(m.frame(10)[5], axis_rotation(0, 0.8 * std::sin(2 * t))), 1e-9);
    EXPECT_LT(geodesic_angle(m.frame(10)[22], Mat3::Identity()),
              1e-12);  // hands / jaw are not PSP joints
    // trans (x, y, z) in Z-up is (x, z, -y) in Y-up; the floor is fitted, so compare increments
    const Vec3 d = m.root_w[20] - m.root_w[10];
    EXPECT_LT((d - Vec3(0.5, 0, -0.2) * (10 / c.fps)).norm(), 1e-9);
    // through the one motion entry point: resampled to 60 Hz
    const body::Motion r = load_motion(path);
    EXPECT_EQ(r.fps, 60);
    EXPECT_NEAR(r.n_frames(), std::lround(59 / c.fps * 60) + 1, 1);
  }
  EXPECT_TRUE(is_amass_motion_name("a/b/walk_poses.npz"));
  EXPECT_TRUE(is_amass_motion_name("x_stageii.npz"));
  EXPECT_FALSE(is_amass_motion_name("shape.npz"));
}

TEST(AmassNpz, MissingRateAndBadShapesNameTheKey) {
  if (!numpy_available())
    GTEST_SKIP() << "needs Debian's python3-numpy (/usr/bin/python3) to write AMASS files";
  const std::string path = ::testing::TempDir() + "/norate_poses.npz";
  make_amass(path, 156, "none", 60, 5);
  try {
    read_smpl_npz_motion(path);
    ADD_FAILURE() << "accepted a file without a frame rate";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mocap_framerate: missing"), std::string::npos)
        << e.what();
  }
  const std::string bad = ::testing::TempDir() + "/bad_poses.npz";
  make_amass(bad, 100, "mocap_framerate", 60, 5);
  EXPECT_THROW(read_smpl_npz_motion(bad), Error);
  // issue 16: an infinite rate crashed resample, 0.001 asked for 8 GB
  for (double fps : {HUGE_VAL, 0.001}) {
    const std::string r = ::testing::TempDir() + "/rate_poses.npz";
    make_amass(r, 156, "mocap_framerate", fps, 5);
    try {
      load_motion(r);
      ADD_FAILURE() << "accepted rate " << fps;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("mocap_framerate: one rate within 1-2000 per second"),
                std::string::npos)
          << e.what();
    }
  }
}

// Issue 16: psp export of a child's result built the 177 cm template's skeleton (thigh 0.428 m on
// a 114 cm child); a result's own wearer is used when no --height is given.
TEST(SmplNpz, ExportUsesTheWearerTheResultNames) {
  std::mt19937 rng(10);
  body::BodySpec spec;
  spec.height_m = 1.14, spec.age = 5.4, spec.sex = 'f';
  const body::UserBody b = body::make_body(spec);
  const body::Motion m = test::random_motion(rng, 20, 60, b.shape);
  const std::string npz = ::testing::TempDir() + "/child_result.npz",
                    glb = ::testing::TempDir() + "/child_result.glb";
  io::write_smpl_npz(npz, m, b, spec);
  const std::string cmd =
      std::string(PSP_BINARY) + " export " + npz + " --gltf " + glb + " --no-mesh > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const GlbContents g = read_glb(glb);
  ASSERT_EQ(g.joints, body::kNumJoints);
  for (int j : {body::kLKnee, body::kLAnkle, body::kRElbow, body::kSpine3})
    EXPECT_NEAR(g.rest_translation[size_t(j)].norm(), b.shape.offsets[size_t(j)].norm(), 1e-5)
        << body::kJointNames[size_t(j)];
  EXPECT_LT(g.rest_translation[body::kLKnee].norm(),
            0.32);  // a child's thigh, not the template's 0.43
}

TEST(SmplNpz, PspResultsRoundTripAsSmplParameters) {
  std::mt19937 rng(9);
  body::BodySpec spec;
  spec.height_m = 1.3;
  const body::UserBody b = body::make_body(spec);
  const body::Motion m = test::random_motion(rng, 40, 60, b.shape);
  const std::string path = ::testing::TempDir() + "/result.npz";
  io::write_smpl_npz(path, m, b, spec);
  SmplNpzParams p;
  p.body = &b.shape;
  SmplNpzInfo info;
  const body::Motion back = read_smpl_npz_motion(path, p, &info);
  EXPECT_FALSE(info.z_up);  // up_axis = 'y': read as written
  EXPECT_EQ(info.source_joints, 24);
  ASSERT_EQ(back.n_frames(), 40);
  for (int t = 0; t < 40; t += 5) {
    for (int j = 0; j < body::kNumJoints; ++j)
      EXPECT_LT(geodesic_angle(back.frame(t)[j], m.frame(t)[j]), 1e-5);
    EXPECT_LT((back.root_w[size_t(t)] - m.root_w[size_t(t)]).norm(), 1e-6);
  }
  EXPECT_EQ(info.gender, "male");
  // read the way AMASS loaders read (issue 16: gender was uint8 [102], the rate shape (1,), no
  // betas)
  if (!numpy_available())
    GTEST_SKIP() << "needs Debian's python3-numpy to load the file as AMASS loaders do";
  spec.sex = 'f', spec.age = 7;
  io::write_smpl_npz(path, m, b, spec);
  const std::string cmd =
      "/usr/bin/python3 -c \"import numpy as np; d = np.load('" + path +
      "'); "
      "assert str(d['gender']) == 'female', d['gender']; fps = float(d['mocap_framerate']); "
      "assert d['mocap_framerate'].shape == () and fps == 60; assert d['betas'].shape == (16,); "
      "assert d['poses'].shape == (40, 72) and d['trans'].shape == (40, 3)\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

}  // namespace
}  // namespace psp::io
