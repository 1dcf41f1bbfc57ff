// psp shrink-models DIR: every network file of a model folder rewritten with float16 weights
// (nn::halve_network_file), half the size; the shipped models/ are stored so
// (scripts/train_models.sh's last step; docs/model-card.md).
#include <algorithm>
#include <filesystem>

#include "apps/psp/commands.h"
#include "core/error.h"
#include "nn/fast_net.h"

namespace psp::apps {

void add_shrink_models(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "shrink-models", "store a model folder's networks with float16 weights (half the size)");
  cmd->add_option("DIR", *dir, "model folder (the .npz networks in it)")->required();
  cmd->callback([dir] {
    namespace fs = std::filesystem;
    if (!fs::is_directory(*dir)) throw Error(*dir + ": not a folder");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(*dir))
      if (e.path().extension() == ".npz") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    std::uintmax_t before = 0, after = 0;
    for (const fs::path& f : files) {
      before += fs::file_size(f);
      const int n = nn::halve_network_file(f.string());
      after += fs::file_size(f);
      std::fprintf(stderr, "%s: %d arrays to float16\n", f.string().c_str(), n);
    }
    std::printf("%zu networks: %.1f MB -> %.1f MB\n", files.size(), double(before) / 1e6,
                double(after) / 1e6);
  });
}

}  // namespace psp::apps
