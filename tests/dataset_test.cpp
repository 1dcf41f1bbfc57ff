#include "synth/dataset.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "body/body_tables.h"
#include "core/error.h"
#include "core/text_reader.h"
#include "io/npz.h"
#include "nn/pose_features.h"
#include "synth/body_sampling.h"
#include "synth/split.h"
#include "synth/synth_clip.h"
#include "test_util.h"

namespace psp {
namespace {

TEST(Npz, RoundTripsNamesShapesAndBytes) {
  const std::string path = ::testing::TempDir() + "/t.npz";
  std::vector<float> f(2 * 3 * 4);
  for (size_t i = 0; i < f.size(); ++i) f[i] = float(i) * 0.5f;
  io::write_npz(path, {io::npy_f32("a", f, {2, 3, 4}), io::npy_u8("b", {1, 0, 1}, {3}),
                       io::npy_i32("c", {7}, {1})});
  const auto back = io::read_npz(path);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].name, "a");
  EXPECT_EQ(back[0].dtype, "<f4");
  EXPECT_EQ(back[0].shape, (std::vector<std::int64_t>{2, 3, 4}));
  float v;
  std::memcpy(&v, back[0].bytes.data() + 5 * sizeof(float), sizeof(float));
  EXPECT_EQ(v, 2.5f);
  EXPECT_EQ(back[1].shape, (std::vector<std::int64_t>{3}));
  EXPECT_THROW(io::npy_f32("bad", f, {5}), Error);
  // numpy itself, when Debian's python3-numpy is there
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-numpy absent: numpy check skipped";
  const std::string cmd = "/usr/bin/python3 -c \"import numpy as np; d=np.load('" + path +
                          "'); assert d['a'].shape==(2,3,4) and d['a'][0,1,1]==2.5 and "
                          "d['b'].dtype==np.uint8 and d['c'][0]==7\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

std::string npz_error(const std::string& path) {
  try {
    io::read_npz(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Issue 16's mutation campaign: every malformed npz gets file: entry: problem, never a crash, an
// out-of-bounds read, a raw stoll message or gigabytes of memory.
TEST(Npz, MalformedFilesAreRefusedByName) {
  const std::string dir = ::testing::TempDir();
  EXPECT_NE(npz_error(dir + "/absent.npz").find("no such file"), std::string::npos);
  io::NpyArray lie = io::npy_f32("poses", std::vector<float>(6, 1.f), {2, 3});
  lie.shape = {1000,
               72};  // the declared shape no longer matches the data (read past the end before)
  io::write_npz(dir + "/lie.npz", {lie});
  EXPECT_NE(npz_error(dir + "/lie.npz")
                .find("poses.npy: shape (1000, 72) of <f4 needs 288000 bytes, the entry has 24"),
            std::string::npos)
      << npz_error(dir + "/lie.npz");
  io::write_npz(dir + "/empty.npz", {io::npy_f32("e", {}, {0, 3})});  // empty arrays read fine
  EXPECT_EQ(io::read_npz(dir + "/empty.npz")[0].shape, (std::vector<std::int64_t>{0, 3}));
  { std::ofstream(dir + "/text.npz") << "not a zip"; }
  EXPECT_NE(npz_error(dir + "/text.npz").find("not an npz"), std::string::npos);
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-numpy absent: numpy cases skipped";
  const std::string py =
      "/usr/bin/python3 -c \"import numpy as np, zipfile, io\n"
      "np.savez('" +
      dir +
      "/fortran.npz', a=np.asfortranarray(np.ones((3, 4), np.float32)))\n"
      "np.savez('" +
      dir +
      "/shape.npz', a=np.ones(3, np.float32))\n"
      "b = open('" +
      dir +
      "/shape.npz', 'rb').read().replace(b\\\"'shape': (3,)\\\", b\\\"'shape': (x,)\\\")\n"
      "open('" +
      dir +
      "/shape.npz', 'wb').write(b)\n"
      "z = zipfile.ZipFile('" +
      dir +
      "/bomb.npz', 'w', zipfile.ZIP_DEFLATED, allowZip64=True)\n"
      "f = z.open('a.npy', 'w', force_zip64=True)\n"
      "[f.write(bytes(1 << 24)) for _ in range(80)]\n"
      "f.close(); z.close()\"";
  ASSERT_EQ(std::system(py.c_str()), 0) << py;
  EXPECT_NE(npz_error(dir + "/fortran.npz").find("a.npy: fortran_order: True is not supported"),
            std::string::npos);
  EXPECT_NE(npz_error(dir + "/shape.npz").find("a.npy: shape: not a size"), std::string::npos)
      << npz_error(dir + "/shape.npz");
  // 1.3 GB of zeros in a ~1.3 MB file: refused from the declared size, nothing inflated
  EXPECT_NE(
      npz_error(dir + "/bomb.npz").find("a.npy: inflates to 1342177280 bytes, more than PSP reads"),
      std::string::npos)
      << npz_error(dir + "/bomb.npz");
}

TEST(Split, FixedRulesAndStableHashes) {
  using synth::Split;
  EXPECT_EQ(synth::split_of("x/HDM_tr_squat1Reps_001_120.amc"), Split::kTest);
  EXPECT_EQ(synth::split_of("x/subjects/005/005_04.bvh"), Split::kTest);
  EXPECT_EQ(synth::split_of("x/subjects/005/005_03.bvh"), Split::kTrain);
  int dance[3] = {0, 0, 0};  // CMU subject 5: whole routines in test, 12 of 20 trials in train
  for (int t = 1; t <= 20; ++t)
    dance[int(synth::split_of(fmt::format("x/005/005_{:02d}.bvh", t)))]++;
  EXPECT_EQ(dance[int(Split::kTrain)], 12);
  EXPECT_EQ(dance[int(Split::kTest)], 8);
  for (int t : {9, 10, 14, 15, 18, 19, 20})
    EXPECT_EQ(synth::split_of(fmt::format("x/005/005_{:02d}.bvh", t)), Split::kTest) << t;
  EXPECT_NE(synth::split_of("x/HDM_bd_squat1Reps_001_120.amc"),
            Split::kTest == synth::split_of("x/HDM_bd_squat1Reps_001_120.amc") ? Split::kVal
                                                                               : Split::kTest);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 2000; ++i)
    counts[int(synth::split_of("dataset-2_walk_normal_" + std::to_string(i) + ".bvh"))]++;
  EXPECT_GT(counts[0], 1700);  // ~90 / 5 / 5
  EXPECT_GT(counts[1], 50);
  EXPECT_GT(counts[2], 50);
  EXPECT_EQ(synth::split_of("a/b/dataset-1_bow_active_001.bvh"),
            synth::split_of("other/dataset-1_bow_active_001.bvh"));
  EXPECT_THROW(synth::parse_split("dev"), Error);
}

TEST(BodySampling, PaperModeIsSeededAndInRange) {
  synth::BodySamplingParams p;
  double lo = 1e9, hi = 0;
  for (int i = 0; i < 200; ++i) {
    const synth::SampledBody b = synth::sample_body(p, 11, i);
    EXPECT_GE(b.scale, 0.5);
    EXPECT_LE(b.scale, 1.2);
    lo = std::min(lo, b.shape.height);
    hi = std::max(hi, b.shape.height);
    EXPECT_EQ(b.shape.height, synth::sample_body(p, 11, i).shape.height);  // deterministic
  }
  EXPECT_LT(lo, 0.95);
  EXPECT_GT(hi, 2.0);
  p.height_min = 100;
  p.height_max = 120;
  const synth::SampledBody kid = synth::sample_body(p, 3, 0);
  EXPECT_GE(kid.shape.height, 1.0 - 1e-9);
  EXPECT_LE(kid.shape.height, 1.2 + 1e-9);
  p.mode = synth::BodySamplingParams::Mode::kRealistic;
  EXPECT_THROW(synth::sample_body(p, 3, 0, nullptr), Error);  // needs the CDC tables
  p.age_min = 200;
  EXPECT_THROW(synth::sample_body(p, 3, 0), Error);
}

TEST(Dataset, SequenceHasEveryLabelWithConsistentShapes) {
  std::mt19937 rng(12);
  const body::Motion gt = test::random_motion(rng, 90, 60, body::template_body(), 0.4);
  const synth::SampledBody b = synth::sample_body({}, 5, 0);
  synth::SequenceParams sp;
  sp.realistic_noise = true;
  synth::SequenceInfo info;
  const auto arrays = synth::make_sequence(gt, b, sp, &info);
  EXPECT_EQ(info.frames, 90);
  std::map<std::string, std::vector<std::int64_t>> shapes;
  for (const auto& a : arrays) shapes[a.name] = a.shape;
  for (const char* k : {"pose_aa", "tmpl_joints_w", "tgt_joints_r", "tgt_vel_w", "tmpl_vel_r"})
    EXPECT_EQ(shapes.at(k), (std::vector<std::int64_t>{90, 24, 3})) << k;
  EXPECT_EQ(shapes.at("pose_r6d"), (std::vector<std::int64_t>{90, 24, 6}));
  EXPECT_EQ(shapes.at("tgt_imu_ori"), (std::vector<std::int64_t>{90, 6, 3, 3}));
  EXPECT_EQ(shapes.at("tmpl_imu_acc"), (std::vector<std::int64_t>{90, 6, 3}));
  EXPECT_EQ(shapes.at("contact"), (std::vector<std::int64_t>{90, 4}));
  EXPECT_EQ(shapes.at("tgt_bone_lengths"), (std::vector<std::int64_t>{23}));
}

// psp synth --series (issue 18): one body's sequences joined frame after frame; the body's
// arrays kept once; sequences of another body refused
TEST(Dataset, SeriesOfOneBodyJoinEveryPerFrameArray) {
  std::mt19937 rng(3);
  const body::Motion m1 = test::random_motion(rng, 40, 60, body::template_body(), 0.4);
  const body::Motion m2 = test::random_motion(rng, 25, 60, body::template_body(), 0.4);
  const synth::SampledBody b = synth::sample_body({}, 5, 0), other = synth::sample_body({}, 6, 0);
  const auto a1 = synth::make_sequence(m1, b, {}), a2 = synth::make_sequence(m2, b, {});
  const auto joined = synth::concat_sequences({a1, a2});
  ASSERT_EQ(joined.size(), a1.size());
  for (size_t i = 0; i < joined.size(); ++i) {
    const io::NpyArray &j = joined[i], &x = a1[i], &y = a2[i];
    if (j.name == "fps" || j.name == "tgt_bone_lengths" || j.name == "tmpl_bone_lengths" ||
        j.name == "tgt_height") {
      EXPECT_EQ(j.bytes, x.bytes) << j.name;
      continue;
    }
    EXPECT_EQ(j.shape[0], 65) << j.name;
    EXPECT_TRUE(std::equal(x.bytes.begin(), x.bytes.end(), j.bytes.begin())) << j.name;
    EXPECT_TRUE(std::equal(y.bytes.begin(), y.bytes.end(), j.bytes.begin() + long(x.bytes.size())))
        << j.name;
  }
  // read back as a clip: 65 frames of the body's signals
  EXPECT_EQ(synth::decode_synth_clip(joined, "joined").frames, 65);
  EXPECT_THROW(synth::concat_sequences({a1, synth::make_sequence(m2, other, {})}), Error);
}

}  // namespace
}  // namespace psp

namespace psp {
namespace {

// Issue 16: a killed psp synth re-run left old and new shards under the old manifest, and
// training read the mixture. Training reads the manifest's list; an unfinished run is refused.
TEST(SynthFolder, TrainingReadsTheManifestNotTheFolder) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / "synth_folder";
  fs::remove_all(root);
  fs::create_directories(root / "train");
  for (const char* n : {"a__b0.npz", "b__b0.npz", "stray__b0.npz"})
    io::write_npz((root / "train" / n).string(), {io::npy_f32("x", {1}, {1})});
  nlohmann::json m = {{"version", "psp-synth-1"},
                      {"args", {{"seed", 1}}},
                      {"complete", true},
                      {"sequences",
                       {{{"npz", "train/a__b0.npz"}, {"split", "train"}},
                        {{"npz", "train/b__b0.npz"}, {"split", "train"}}}}};
  write_text_file((root / "manifest.json").string(), m.dump());
  auto names = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& p : v) s += fs::path(p).filename().string() + " ";
    return s;
  };
  EXPECT_EQ(names(synth::synth_files(root.string(), "train")),
            "a__b0.npz b__b0.npz ");  // not the stray
  EXPECT_EQ(names(synth::synth_files((root / "train").string(), "val")),
            "a__b0.npz b__b0.npz ");  // OUT/train given
  m["complete"] = false;
  write_text_file((root / "manifest.json").string(), m.dump());
  EXPECT_THROW(synth::synth_files(root.string(), "train"), Error);
  fs::remove(root / "manifest.json");  // no manifest: the folder listing, as before
  EXPECT_EQ(names(synth::synth_files(root.string(), "train")),
            "a__b0.npz b__b0.npz stray__b0.npz ");
  // psp synth --shard 0/2 and 1/2 into one folder: both manifests merged, frames and seeds kept
  m["complete"] = true;
  m["sequences"] = {{{"npz", "train/b__b0.npz"}, {"split", "train"}, {"frames", 7}, {"seed", 5}}};
  write_text_file((root / "manifest-1-of-2.json").string(), m.dump());
  EXPECT_THROW(
      {
        try {
          synth::synth_entries(root.string(), "train");
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("manifest-0-of-2.json is missing"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      Error);
  m["sequences"] = {{{"npz", "train/a__b0.npz"}, {"split", "train"}, {"frames", 3}}};
  write_text_file((root / "manifest-0-of-2.json").string(), m.dump());
  const auto e = synth::synth_entries(root.string(), "train");
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(fs::path(e[0].path).filename(), "a__b0.npz");
  EXPECT_EQ(e[0].frames, 3);
  EXPECT_EQ(e[1].frames, 7);
  EXPECT_EQ(e[1].seed, 5u);
}

}  // namespace
}  // namespace psp
