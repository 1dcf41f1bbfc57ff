// psp diff A.npz B.npz [--exclude T0:T1]... [--max-mean-deg X]: how far two tracked motions
// (SMPL-convention npz from psp track / psp live) are apart, frames matched by time; exit 1 when
// over the limit (the loopback test's check).
#include <memory>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "eval/motion_diff.h"
#include "io/smpl_npz.h"

namespace psp::apps {

namespace {
struct DiffArgs {
  std::string a, b;
  std::vector<std::string> exclude;
  double max_mean_deg = 0, max_p95_deg = 0;
};

void run_diff(const DiffArgs& a) {
  std::vector<std::pair<double, double>> ex;
  for (const auto& e : a.exclude) {
    const size_t c = e.find(':');
    try {
      if (c == std::string::npos) throw std::invalid_argument(e);
      ex.emplace_back(std::stod(e.substr(0, c)), std::stod(e.substr(c + 1)));
    } catch (const std::exception&) {
      throw Error("--exclude " + e + ": expected T0:T1 in seconds");
    }
  }
  io::SmplNpzInfo info;
  const body::Motion first = io::read_smpl_npz_motion(a.a, {}, &info),
                     second = io::read_smpl_npz_motion(a.b);
  const eval::MotionDiff d = eval::diff_motions(first, info.time_s, second, ex);
  std::printf(
      "%ld frames compared: joint rotation difference mean %.3f deg, p95 %.3f, max %.3f; root mean "
      "%.2f cm, max %.2f cm\n",
      d.frames, d.mean_deg, d.p95_deg, d.max_deg, d.root_mean_cm, d.root_max_cm);
  if (d.frames == 0) throw Error("no frames in common (check the times)");
  if (a.max_mean_deg > 0 && d.mean_deg > a.max_mean_deg)
    throw Error("mean difference " + std::to_string(d.mean_deg) + " deg is over --max-mean-deg " +
                std::to_string(a.max_mean_deg));
  if (a.max_p95_deg > 0 && d.p95_deg > a.max_p95_deg)
    throw Error("p95 difference " + std::to_string(d.p95_deg) + " deg is over --max-p95-deg " +
                std::to_string(a.max_p95_deg));
}
}  // namespace

void add_diff(CLI::App& app) {
  auto a = std::make_shared<DiffArgs>();
  CLI::App* cmd =
      app.add_subcommand("diff", "compare two tracked motions (SMPL npz), frames matched by time");
  cmd->add_option("a", a->a, "first motion (.npz; its `time` key places the frames)")->required();
  cmd->add_option("b", a->b, "reference motion (.npz)")->required();
  cmd->add_option("--exclude", a->exclude, "T0:T1 seconds to leave out (repeatable)");
  cmd->add_option("--max-mean-deg", a->max_mean_deg, "fail if the mean difference is larger");
  cmd->add_option("--max-p95-deg", a->max_p95_deg, "fail if the 95th percentile frame is larger");
  cmd->callback([a] { run_diff(*a); });
}

}  // namespace psp::apps
