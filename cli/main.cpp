// tasc: one binary, subcommands dispatched from the table below.
// stdout carries data only; logs and errors go to stderr. Exit codes: see README ("Exit codes").
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "cli/command.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/heap_policy.hpp"
#include "tasc/core/logging.hpp"
#include "tasc/core/version.hpp"

namespace tasc::cli {

void print_data(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
}

void add_collisions_option(CLI::App& sub, std::string& value) {
  sub.add_option("--collisions", value,
                 "on: the hand or the held object touching the scene deeper than the contact "
                 "tolerance ends a trial as 'disturbed'; "
                 "off: the hand may pass through things")
      ->capture_default_str();
}

bool collisions_on(const std::string& value) {
  if (value == "on") return true;
  if (value == "off") return false;
  throw UsageError("--collisions", "expected on or off; got '" + value + "'");
}

namespace {

const CommandSpec kCommands[] = {
    {"fk", "Forward kinematics of the FR3: TCP pose of a joint configuration, as JSON",
     &add_fk_command},
    {"ik",
     "Inverse kinematics of the FR3 (joint limits respected): joint configuration for a TCP "
     "pose, as JSON",
     &add_ik_command},
    {"kinematics-demo",
     "Drive the FR3 TCP along a square with differential IK and write a per-step CSV",
     &add_kinematics_demo_command},
    {"synth",
     "Generate synthetic RGB-D scenes with ground truth (one scene, or a dataset manifest)",
     &add_synth_command},
    {"build-graph",
     "Interaction graph of a scene, capture or dataset (grounding + VLM), with Rel-SR, Rel-RR, "
     "Aff-SR",
     &add_build_graph_command},
    {"infer",
     "Goal inference over a graph for a logged trial: per-tick posterior.csv and a per-phase "
     "summary",
     &add_infer_command},
    {"solve-align",
     "Target orientation per constrained edge (Wahba over the axis constraints): align.csv",
     &add_solve_align_command},
    {"score",
     "Tables, paired statistics, plots and the metric regression gate over "
     "relations/trials/posterior/align CSVs",
     &add_score_command},
    {"replay",
     "FR3 kinematic replay: simulated user studies for every method, or a logged trace "
     "re-executed; trials.csv",
     &add_replay_command},
    {"calibrate-user",
     "Fit simulated-user profile parameters to unassisted (teleop) targets: a means CSV or teleop "
     "traces",
     &add_calibrate_user_command},
    {"export", "Write one of our traces in another format: the TASC authors' recording CSV",
     &add_export_command},
    {"bag",
     "ROS 2 bags (sqlite3, MCAP): 'info' lists topics as JSON, 'export' writes a capture scene and "
     "a trace",
     &add_bag_command},
    {"check", "Validate a scene folder, an RGB-D capture or a trial trace; print a JSON summary",
     &add_check_command},
};

int run(int argc, char** argv) {
  CLI::App app{"tasc: Task-Aware Shared Control (TASC) offline toolkit for the Franka Research 3"};
  app.set_version_flag("--version",
                       std::string("tasc ") + version() + " (git " + git_revision() + ")");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "stderr log level: trace, debug, info, warn, error, off")
      ->capture_default_str();
  app.require_subcommand(1);
  app.fallthrough();  // global options (--log-level) may also follow the subcommand
  app.parse_complete_callback([&] {
    configure_logging(log_level);
    spdlog::debug("heap policy: {}, huge pages: {}", to_string(heap_policy_in_effect()),
                  to_string(huge_pages_in_effect()));
  });
  for (const CommandSpec& spec : kCommands) spec.add(*app.add_subcommand(spec.name, spec.summary));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error (the hint rides on it): scripts and tests read one line.
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    std::cerr << "tasc: usage error: " << what << " (see 'tasc <command> --help')\n";
    return static_cast<int>(ExitCode::kUsage);
  }
  return 0;
}

}  // namespace
}  // namespace tasc::cli

namespace {
// Errors are one line: a message quoting file contents (a CSV cell with a newline, a VLM reply)
// must not break that, so control characters are shown escaped.
std::string one_line(const char* what) {
  std::string out;
  for (const char* c = what; *c; ++c) {
    if (*c == '\n')
      out += "\\n";
    else if (*c == '\r')
      out += "\\r";
    else if (static_cast<unsigned char>(*c) < 0x20)
      out += ' ';
    else
      out += *c;
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  tasc::keep_freed_heap_memory();  // before any thread or frame buffer (heap_policy.hpp)
  try {
    return tasc::cli::run(argc, argv);
  } catch (const tasc::UsageError& e) {
    std::cerr << "tasc: usage error: " << one_line(e.what()) << "\n";
    return static_cast<int>(e.exit_code());
  } catch (const tasc::InputError& e) {
    std::cerr << "tasc: bad input: " << one_line(e.what()) << "\n";
    return static_cast<int>(e.exit_code());
  } catch (const tasc::Error& e) {
    std::cerr << "tasc: error: " << one_line(e.what()) << "\n";
    return static_cast<int>(e.exit_code());
  } catch (const std::exception& e) {
    std::cerr << "tasc: internal error: " << one_line(e.what()) << "\n";
    return static_cast<int>(tasc::ExitCode::kFailure);
  }
}
