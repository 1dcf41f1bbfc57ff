// Mutated fixtures: every bad file must give psp::Error (naming the file) or parse; never crash,
// hang or throw anything else.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "core/error.h"
#include "core/text_reader.h"
#include "io/asf_amc.h"
#include "io/bvh.h"
#include "io/npz.h"
#include "pipeline/tracker.h"
#include "retarget/motion_file.h"
#include "retarget/retarget.h"
#include "test_util.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

std::string psp_bvh() {
  std::mt19937 rng(31);
  body::Motion m = test::random_motion(rng, 8, 60, body::template_body());
  return write_bvh(m);
}

// parse, and if that works push it through retargeting too; returns "ok" or the error text
std::string try_bvh(const std::string& text) {
  try {
    BvhReadParams p;
    p.max_frames = 100000;
    const SourceMotion m = read_bvh(TextFile::from_string("mut.bvh", text), p);
    if (m.n_frames > 0) {
      const JointMap map = detect_joint_map(m.skeleton, "mut.bvh");
      const body::Motion out = retarget_motion(m, map, body::template_body());
      for (const auto& r : out.root_w)
        if (!r.allFinite()) return "non-finite output";
    }
    return "ok";
  } catch (const Error& e) {
    return e.what();
  }
}

std::vector<std::string> mutations(const std::string& base, unsigned seed) {
  std::vector<std::string> out;
  for (size_t cut = 0; cut < base.size(); cut += std::max<size_t>(1, base.size() / 97))
    out.push_back(base.substr(0, cut));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> pos(0, base.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 200; ++i) {  // random byte changes
    std::string s = base;
    for (int k = 0; k < 1 + i % 5; ++k) s[pos(rng)] = char(byte(rng));
    out.push_back(s);
  }
  const char* inserts[] = {" nan", " inf", " 1e999", " -", "\n\n", " 7", "{", "}", "\x00\xff"};
  for (int i = 0; i < 100; ++i) {
    std::string s = base;
    s.insert(pos(rng), inserts[i % 9]);
    out.push_back(s);
  }
  std::string garbage(4096, '\0');
  for (auto& c : garbage) c = char(byte(rng));
  out.push_back(garbage);
  return out;
}

TEST(BadInput, MutatedBvhNeverCrashes) {
  const std::string base = psp_bvh();
  ASSERT_EQ(try_bvh(base), "ok");
  int rejected = 0;
  for (const std::string& s : mutations(base, 32)) {
    const std::string r = try_bvh(s);
    if (r != "ok") {
      ++rejected;
      ASSERT_NE(r.find("mut.bvh"), std::string::npos) << r;  // names the file
    }
  }
  EXPECT_GT(rejected, 100);
}

TEST(BadInput, SpecificBvhProblemsAreNamed) {
  const std::string base = psp_bvh();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = base;
    s.replace(s.find(from), from.size(), to);
    return try_bvh(s);
  };
  EXPECT_NE(with("Frames: 8", "Frames: 99999999999").find("limit"), std::string::npos);
  EXPECT_NE(with("Frames: 8", "Frames: 800").find("only"), std::string::npos);
  EXPECT_NE(with("Frames: 8", "Frames: -2").find("Frames"), std::string::npos);
  EXPECT_NE(with("Frame Time: ", "Frame Time: -").find("Frame Time"), std::string::npos);
  EXPECT_NE(with("CHANNELS 3", "CHANNELS 9").find("CHANNELS"), std::string::npos);
  EXPECT_NE(with("CHANNELS 3 Z", "CHANNELS 3 Q").find("unknown channel"), std::string::npos);
  EXPECT_NE(try_bvh("").find("empty"), std::string::npos);
  EXPECT_NE(try_bvh("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n").find("end of file"), std::string::npos);
}

TEST(BadInput, DeepNestingIsRefused) {
  std::string s = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 0; i < 400; ++i) s += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  EXPECT_NE(try_bvh(s).find("deeper"), std::string::npos);
}

// issue 16: values no body has passed into the outputs, and huge skeletons took half a minute
TEST(BadInput, AbsurdMagnitudesAndHugeSkeletonsAreRefused) {
  const std::string path = ::testing::TempDir() + "/huge_offset.bvh";
  std::string s = psp_bvh();
  const size_t o = s.find("OFFSET", s.find("JOINT"));
  s.replace(o, s.find('\n', o) - o, "OFFSET 1e300 0 0");
  write_text_file(path, s);
  try {
    MotionLoadParams lp;
    lp.unit = LengthUnit::kMetre;  // with the unit guessed the reader already refuses it
    load_motion(path, lp);
    ADD_FAILURE() << "accepted an offset of 1e300";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("offset not finite or beyond 10 km"), std::string::npos)
        << e.what();
  }
  std::string wide = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 0; i < 5000; ++i)
    wide += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n";
  wide += "}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
  EXPECT_NE(try_bvh(wide).find("more than 1000 joints"), std::string::npos)
      << try_bvh(wide).substr(0, 200);
}

std::string try_amc(const std::string& asf_text, const std::string& amc_text) {
  try {
    const AsfSkeleton asf = read_asf(TextFile::from_string("mut.asf", asf_text));
    read_amc(TextFile::from_string("mut.amc", amc_text), asf);
    return "ok";
  } catch (const Error& e) {
    return e.what();
  }
}

TEST(BadInput, MutatedAsfAmcNeverCrashes) {
  const std::string asf =
      ":units\nlength 0.45\nangle deg\n:root\norder TX TY TZ RX RY RZ\naxis XYZ\nposition 0 0 0\n"
      ":bonedata\nbegin\nid 1\nname a\ndirection 0 1 0\nlength 2\naxis 0 0 0 XYZ\ndof rx ry "
      "rz\nend\n"
      "begin\nid 2\nname b\ndirection 1 0 0\nlength 3\naxis 0 0 10 XYZ\ndof rz\nend\n"
      ":hierarchy\nbegin\nroot a\na b\nend\n";
  const std::string amc = "1\nroot 0 1 0 0 0 0\na 1 2 3\nb 4\n2\nroot 0 1 0 0 0 0\na 1 2 3\nb 5\n";
  ASSERT_EQ(try_amc(asf, amc), "ok");
  for (const std::string& s : mutations(asf, 41)) {
    const std::string r = try_amc(s, amc);
    if (r != "ok")
      ASSERT_TRUE(r.find("mut.asf") != std::string::npos || r.find("mut.amc") != std::string::npos)
          << r;
  }
  for (const std::string& s : mutations(amc, 42)) {
    const std::string r = try_amc(asf, s);
    if (r != "ok") ASSERT_NE(r.find("mut.amc"), std::string::npos) << r;
  }
}

}  // namespace
}  // namespace psp::io

// ---- body files (psp track --body): issue 16's values no body can have

namespace psp::io {
namespace {

// issue 16: temporaries of a failed write were left behind; a killed write's leftover is replaced
// by the next write of the same output. Renaming onto a folder fails even for root.
TEST(AtomicWrites, AFailedWriteLeavesNoTemporary) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "atomic_tmp";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "out.json");  // the output path is a folder
  std::filesystem::create_directories(dir / "out.npz");
  EXPECT_THROW(write_text_file((dir / "out.json").string(), "{}"), Error);
  EXPECT_THROW(write_npz((dir / "out.npz").string(), {npy_f32("x", {1.f}, {1})}), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.json.tmp"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.npz.tmp"));
  // a leftover of a killed write: the next write replaces it and leaves only the output
  std::ofstream(dir / "ok.json.tmp") << "half a fi";
  write_text_file((dir / "ok.json").string(), "{\"a\": 1}\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "ok.json.tmp"));
  EXPECT_EQ(TextFile::load((dir / "ok.json").string()).content(), "{\"a\": 1}\n");
}

}  // namespace
}  // namespace psp::io

namespace psp::pipeline {
namespace {

std::string body_error(const nlohmann::json& j, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".json";
  std::ofstream(path) << j.dump();
  try {
    body::load_body_file(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BodyFile, ValuesNoBodyCanHaveAreRefusedByField) {
  const std::string good = ::testing::TempDir() + "/body_good.json";
  const std::string cmd = std::string("PSP_DATA_DIR=none ") + PSP_BINARY +
                          " body --age 6 --sex f --height 115 --json " + good + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  nlohmann::json j;
  std::ifstream(good) >> j;
  EXPECT_EQ(body_error(j, "ok"), "");  // the embedded-shape-space body file itself loads
  auto bad = [&](const char* what, auto&& change) {
    nlohmann::json k = j;
    change(k);
    return body_error(k, what);
  };
  EXPECT_NE(bad("head", [](auto& k) { k["head_top_m"] = 1e300; })
                .find("head_top_m: 1e+300 is outside 0..0.5 m"),
            std::string::npos);
  EXPECT_NE(bad("com", [](auto& k) { k["segments"]["L_Knee"]["com_m"][1] = 1e300; })
                .find("segments.L_Knee.com_m"),
            std::string::npos);
  EXPECT_NE(bad("feet", [](auto& k) { k["feet"]["left"]["toe_in_foot_m"][2] = -3; })
                .find("feet.left.toe_in_foot_m: -3 is outside"),
            std::string::npos);
  EXPECT_NE(bad("inertia", [](auto& k) { k["segments"]["Head"]["inertia_kgm2"][0] = -1; })
                .find("segments.Head.inertia_kgm2"),
            std::string::npos);
  EXPECT_NE(
      bad("height", [](auto& k) { k["height_m"] = 12; }).find("height_m: 12 is outside 0.4..2.5 m"),
      std::string::npos);
}

}  // namespace
}  // namespace psp::pipeline
