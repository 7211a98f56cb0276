// tasc export: one of our trial traces in another tool's format, so that logs travel both ways.
// Today: the TASC authors' recording CSV (lib/tasc/trace/tasc_recording.hpp). A thin shell.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "tasc/core/error.hpp"
#include "tasc/geometry/pose.hpp"
#include "tasc/trace/tasc_recording.hpp"

namespace tasc::cli {
namespace {

struct ExportArgs {
  std::string trace, format = "tasc-recording", out;
  std::string world_from_base = format_pose_argument(RecordingFrames{}.world_from_base);
  std::string eef_from_tcp = format_pose_argument(RecordingFrames{}.eef_from_tcp);
  bool overwrite = false;
};

void run_export(const ExportArgs& a) {
  if (trace_format_from_string(a.format) != TraceFormat::kTascRecording)
    throw UsageError("--format", std::string("expected ") + to_string(TraceFormat::kTascRecording) +
                                     " (the only export "
                                     "format); got '" +
                                     a.format + "'");
  if (!a.overwrite && std::filesystem::exists(a.out))
    throw UsageError("--out", a.out + " exists; give --overwrite to replace it");
  RecordingFrames frames;
  frames.world_from_base = parse_pose_argument(a.world_from_base, "--world-from-base");
  frames.eef_from_tcp = parse_pose_argument(a.eef_from_tcp, "--eef-from-tcp");
  const Trace trace = read_trace_csv(a.trace);
  write_tasc_recording(trace, a.out, frames);
  spdlog::info("export: wrote {} ({} frames, world_from_base {}, eef_from_tcp {})", a.out,
               trace.ticks.size(), format_pose_argument(frames.world_from_base),
               format_pose_argument(frames.eef_from_tcp));
}

}  // namespace

void add_export_command(CLI::App& sub) {
  auto a = std::make_shared<ExportArgs>();
  sub.add_option("--trace", a->trace, "our trace CSV (e.g. from replay --traces)")->required();
  sub.add_option("--format", a->format, "output format: tasc-recording")->capture_default_str();
  sub.add_option("--out", a->out, "output file (written atomically)")->required();
  sub.add_option("--world-from-base", a->world_from_base,
                 "our FR3 base in the recording's world frame, x,y,z,qw,qx,qy,qz (default: "
                 "robosuite's Panda base)")
      ->capture_default_str();
  sub.add_option("--eef-from-tcp", a->eef_from_tcp,
                 "our TCP in the recording's EEF frame, x,y,z,qw,qx,qy,qz")
      ->capture_default_str();
  sub.add_flag("--overwrite", a->overwrite, "replace an existing output file");
  sub.callback([a] { run_export(*a); });
}

}  // namespace tasc::cli
