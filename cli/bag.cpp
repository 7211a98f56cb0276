// `tasc bag info BAG` (topics, types, counts, time span as JSON) and `tasc bag export BAG --out
// DIR` (a capture scene folder and a trace CSV; docs/formats.md, "ROS 2 bags").
#include <string>

#include "cli/command.hpp"
#include "tasc/bag/bag_export.hpp"
#include "tasc/bag/bag_reader.hpp"
#include "tasc/core/error.hpp"

namespace tasc::cli {

namespace {
struct BagInfoArgs {
  std::string bag;
  bool decode = false;
};
struct BagExportArgs {
  std::string bag, out, topics;
  double capture_time_s = -1.0;
  bool no_capture = false, no_trace = false, overwrite = false;
};
// -1 is the "not given" default; any other negative is a mistake.
bool ex_time_given(double t) { return t != -1.0; }
}  // namespace

void add_bag_command(CLI::App& sub) {
  sub.require_subcommand(1);
  CLI::App* info =
      sub.add_subcommand("info", "Topics, types, message counts and time span of a bag, as JSON");
  auto a = std::make_shared<BagInfoArgs>();
  info->add_option("bag", a->bag,
                   "bag folder (metadata.yaml + .db3/.mcap files) or one .db3/.mcap file")
      ->required();
  info->add_flag("--decode", a->decode,
                 "also decode every message of a known type (checks the whole bag)");
  info->callback([a] { print_data(bag_info_json(read_bag_info(a->bag, true, a->decode))); });

  CLI::App* ex =
      sub.add_subcommand("export",
                         "A capture scene folder (<out>/capture) and a trace (<out>/trace.csv, "
                         "tcp_check.csv) from a bag; summary as JSON on stdout");
  auto e = std::make_shared<BagExportArgs>();
  ex->add_option("bag", e->bag, "bag folder or .db3/.mcap file")->required();
  ex->add_option("--out", e->out, "output folder: capture/, trace.csv, tcp_check.csv, export.json")
      ->required();
  ex->add_option("--topics", e->topics,
                 "topic map YAML (default: RealSense + MoveIt Servo names; docs/formats.md)");
  ex->add_option("--capture-time", e->capture_time_s,
                 "seconds after the bag's first message: the frames nearest it "
                 "(default: the first colour frame and the depth nearest it)");
  ex->add_flag("--no-capture", e->no_capture, "write no capture");
  ex->add_flag("--no-trace", e->no_trace, "write no trace");
  ex->add_flag("--overwrite", e->overwrite, "replace an existing non-empty output folder");
  ex->callback([e] {
    BagExportOptions o;
    if (!e->topics.empty()) o.map = read_topic_map(e->topics);
    if (e->capture_time_s >= 0.0)
      o.capture_time_s = e->capture_time_s;
    else if (ex_time_given(e->capture_time_s))
      throw UsageError("--capture-time", "must be >= 0 s");
    o.capture = !e->no_capture;
    o.trace = !e->no_trace;
    o.overwrite = e->overwrite;
    print_data(export_bag(e->bag, e->out, o));
  });
}

}  // namespace tasc::cli
