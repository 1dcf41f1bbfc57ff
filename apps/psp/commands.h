// The psp subcommands: each file adds one to the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace psp::apps {

void add_convert(CLI::App& app);
void add_render(CLI::App& app);
void add_scan(CLI::App& app);
void add_body(CLI::App& app);
void add_body_report(CLI::App& app);
void add_body_tables(CLI::App& app);
void add_imu_check(CLI::App& app);
void add_synth(CLI::App& app);
void add_acc_plot(CLI::App& app);
void add_physics_track(CLI::App& app);
void add_train(CLI::App& app);
void add_net_eval(CLI::App& app);
void add_eval(CLI::App& app);
void add_track(CLI::App& app);
void add_shape(CLI::App& app);
void add_shape_eval(CLI::App& app);
void add_shape_fit(CLI::App& app);
void add_make_recording(CLI::App& app);
void add_demo(CLI::App& app);
void add_calibrate(CLI::App& app);
void add_import(CLI::App& app);
void add_live(CLI::App& app);
void add_recover(CLI::App& app);
void add_diff(CLI::App& app);
void add_view(CLI::App& app);
void add_shrink_models(CLI::App& app);

/// Exit codes: 0 ok, 1 bad input or failure, 2 usage (CLI11 uses its own codes for parse errors).
constexpr int kExitFailure = 1;  // the work failed (bad input file, ...): the message says why
constexpr int kExitUsage =
    2;  // the command line was wrong (unknown command, missing or bad option)

}  // namespace psp::apps
