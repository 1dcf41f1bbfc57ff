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
  psp::apps::add_make_recording(app);
  psp::apps::add_demo(app);
  psp::apps::add_calibrate(app);
  psp::apps::add_live(app);
  psp::apps::add_diff(app);
  psp::apps::add_view(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const psp::Error& e) {
    std::fprintf(stderr, "psp: error: %s\n", e.what());
    return psp::apps::kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "psp: unexpected error: %s\n", e.what());
    return psp::apps::kExitFailure;
  }
  return 0;
}
