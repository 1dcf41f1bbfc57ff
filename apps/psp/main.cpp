// psp: real-time motion capture from six IMUs for bodies of any size. One binary, subcommands.
#include <cstdio>

#include "apps/psp/commands.h"
#include "core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"PSP: sparse-IMU motion capture for bodies of any size"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "psp 0.1");
  psp::apps::add_convert(app);
  psp::apps::add_render(app);
  psp::apps::add_scan(app);
  psp::apps::add_body(app);
  psp::apps::add_body_report(app);
  psp::apps::add_body_tables(app);
  psp::apps::add_imu_check(app);
  psp::apps::add_synth(app);
  psp::apps::add_acc_plot(app);
  psp::apps::add_physics_track(app);
  psp::apps::add_train(app);
  psp::apps::add_net_eval(app);
  psp::apps::add_eval(app);
  psp::apps::add_track(app);
  psp::apps::add_shape(app);
  psp::apps::add_shape_eval(app);
  psp::apps::add_shape_fit(app);
  psp::apps::add_shrink_models(app);
  psp::apps::add_make_recording(app);
  psp::apps::add_demo(app);
  psp::apps::add_calibrate(app);
  psp::apps::add_import(app);
  psp::apps::add_live(app);
  psp::apps::add_recover(app);
  psp::apps::add_diff(app);
  psp::apps::add_view(app);
  // a first word that is no command: say so (CLI11 only says "a subcommand is required")
  bool known = false;
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; }))
    known |= argc > 1 && c->get_name() == argv[1];
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::fprintf(stderr, "psp: unknown command '%s' (psp --help lists them)\n", argv[1]);
    return psp::apps::kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // help and version print and succeed; every usage error exits 2, as Unix tools do (CLI11's own
    // codes 105, 106, 109 ... are not a contract anyone can rely on)
    const int code = app.exit(e);
    return code == 0 ? 0 : psp::apps::kExitUsage;
  } catch (const psp::Error& e) {
    std::fprintf(stderr, "psp: error: %s\n", e.what());
    return psp::apps::kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "psp: unexpected error: %s\n", e.what());
    return psp::apps::kExitFailure;
  }
  return 0;
}
