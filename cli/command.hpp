#pragma once
// The subcommand table entry. Each cli/<name>.cpp defines one `add_<name>_command`, which adds its
// options to the subcommand it is given and sets the callback that runs it. Callbacks throw
// tasc::Error (UsageError, InputError, OutputError) for main() to turn into an exit code.
#include <CLI/CLI.hpp>
#include <string>

namespace tasc::cli {

struct CommandSpec {
  const char* name;
  const char* summary;
  void (*add)(CLI::App& sub);
};

// Subcommands (one line each in main.cpp's table).
void add_fk_command(CLI::App& sub);
void add_ik_command(CLI::App& sub);
void add_kinematics_demo_command(CLI::App& sub);
void add_synth_command(CLI::App& sub);
void add_check_command(CLI::App& sub);
void add_build_graph_command(CLI::App& sub);
void add_infer_command(CLI::App& sub);
void add_solve_align_command(CLI::App& sub);
void add_replay_command(CLI::App& sub);
void add_score_command(CLI::App& sub);
void add_calibrate_user_command(CLI::App& sub);
void add_export_command(CLI::App& sub);
void add_bag_command(CLI::App& sub);

// Writes data to stdout (the only thing that goes there) and flushes.
void print_data(const std::string& text);

// `--collisions on|off` of the commands that run closed-loop trials (replay, calibrate-user):
// the world's contact checks (docs/replay.md "Collisions"). `value` starts as the default.
void add_collisions_option(CLI::App& sub, std::string& value);
// true for "on", false for "off"; UsageError("--collisions") otherwise.
bool collisions_on(const std::string& value);

}  // namespace tasc::cli
