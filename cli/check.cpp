// `tasc check`: validates a scene folder, a raw RGB-D capture or a trial trace and prints a JSON
// summary on stdout. Bad input: one stderr line "tasc: bad input: <file>: <field>: <problem>",
// exit 3, nothing on stdout and no output file.
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc::cli {

namespace {

struct CheckArgs {
  std::string scene, capture_rgb, capture_depth, intrinsics, trace;
  std::string format = "tasc";
  std::string ply;
  std::string ply_frame = "camera";
  double min_depth_m = 0.0;
  double max_depth_m = 10.0;
};

OrderedJson scene_summary(const Scene& s, const CheckArgs& args,
                          const DepthToCloudOptions& depth_options) {
  OrderedJson j;
  j["kind"] = args.scene.empty() ? "capture" : "scene";
  j["path"] = args.scene.empty() ? args.capture_rgb : args.scene;
  j["id"] = s.id;
  j["width_px"] = s.camera.width_px;
  j["height_px"] = s.camera.height_px;
  OrderedJson cam;
  cam["fx_px"] = s.camera.K(0, 0);
  cam["fy_px"] = s.camera.K(1, 1);
  cam["cx_px"] = s.camera.K(0, 2);
  cam["cy_px"] = s.camera.K(1, 2);
  cam["depth_scale"] = s.camera.depth_scale;
  cam["has_world_from_cam"] = s.camera.world_from_cam.has_value();
  j["camera"] = cam;
  const DepthStats d = depth_stats(s.depth, depth_options);
  OrderedJson dj;
  dj["valid_px"] = d.valid_px;
  dj["valid_fraction"] = static_cast<double>(d.valid_px) / static_cast<double>(s.depth.raw.size());
  dj["min_m"] = d.min_depth_m;
  dj["max_m"] = d.max_depth_m;
  dj["range_limits_m"] = {depth_options.min_depth_m, depth_options.max_depth_m};
  j["depth"] = dj;
  OrderedJson masks = OrderedJson::array();
  for (const ObjectMask& m : s.masks) masks.push_back(m.object);
  j["masks"] = masks;
  OrderedJson objects = OrderedJson::array(), relations = OrderedJson::array(),
              required = OrderedJson::array();
  if (s.truth) {
    for (const ObjectTruth& o : s.truth->objects) {
      objects.push_back({{"name", o.name}, {"category", o.category}, {"role", o.role}});
    }
    for (const RelationTruth& r : s.truth->relations) {
      OrderedJson cs = OrderedJson::array();
      for (const AxisConstraint& c : r.constraints)
        cs.push_back({c.actor_axis, c.target_axis, c.sign});
      relations.push_back(
          {{"actor", r.actor}, {"action", r.action}, {"target", r.target}, {"constraints", cs}});
    }
    for (std::size_t i : s.truth->required) required.push_back(i);
  }
  j["has_ground_truth"] = s.truth.has_value();
  j["objects"] = objects;
  j["relations"] = relations;
  j["required"] = required;
  j["task"] = s.truth ? s.truth->task : "";
  return j;
}

OrderedJson trace_summary(const Trace& t, const CheckArgs& args) {
  const TraceStats st = trace_stats(t);
  OrderedJson j;
  j["kind"] = "trace";
  j["path"] = args.trace;
  j["format"] = args.format;
  j["ticks"] = st.ticks;
  j["duration_s"] = st.duration_s;
  j["inputs"] = st.inputs;
  j["path_length_m"] = st.path_length_m;
  j["columns"] = {{"q", t.has_q},
                  {"assist", t.has_assist},
                  {"mode", t.has_mode},
                  {"goal", t.has_goal},
                  {"true_goal", t.has_true_goal}};
  j["belief_nodes"] = t.belief_nodes;
  return j;
}

void run_check(const CheckArgs& args) {
  const int modes =
      !args.scene.empty() + !args.trace.empty() +
      (!args.capture_rgb.empty() || !args.capture_depth.empty() || !args.intrinsics.empty());
  if (modes != 1) {
    throw UsageError("--scene/--capture-*/--trace",
                     "give exactly one of --scene, a capture, or --trace");
  }
  const std::optional<TraceFormat> format = trace_format_from_string(args.format);
  if (!format)
    throw UsageError("--format",
                     "expected " + names_of(kTraceFormatNames) + "; got '" + args.format + "'");
  if (args.ply_frame != "camera" && args.ply_frame != "world")
    throw UsageError("--ply-frame", "expected camera or world");
  OrderedJson summary;
  if (!args.trace.empty()) {
    if (!args.ply.empty()) throw UsageError("--ply", "only for a scene or a capture");
    const Trace t = read_trace_file(args.trace, *format);
    summary = trace_summary(t, args);
  } else {
    if (args.scene.empty() &&
        (args.capture_rgb.empty() || args.capture_depth.empty() || args.intrinsics.empty())) {
      throw UsageError("--capture-rgb/--capture-depth/--intrinsics", "a capture needs all three");
    }
    DepthToCloudOptions opt;
    opt.min_depth_m = args.min_depth_m;
    opt.max_depth_m = args.max_depth_m;
    if (!(opt.min_depth_m >= 0.0 && opt.min_depth_m <= opt.max_depth_m && opt.max_depth_m < 1e6)) {
      throw UsageError("--min-depth/--max-depth", "expected 0 <= min <= max");
    }
    const Scene s = !args.scene.empty()
                        ? load_scene(args.scene)
                        : load_capture(args.capture_rgb, args.capture_depth, args.intrinsics);
    summary = scene_summary(s, args, opt);
    if (!args.ply.empty()) {
      opt.frame = args.ply_frame == "world" ? CloudFrame::kWorld : CloudFrame::kCamera;
      const PointCloud cloud = depth_to_cloud(s, opt);
      if (cloud.size() == 0) {
        throw InputError(args.scene.empty() ? args.capture_depth : args.scene, "depth",
                         "no valid depth pixel to write");
      }
      write_ply(cloud, args.ply);  // atomic; only after everything validated
      summary["ply"] = {{"path", args.ply}, {"points", cloud.size()}, {"frame", cloud.frame}};
    }
  }
  print_data(summary.dump(2) + "\n");
}

}  // namespace

void add_check_command(CLI::App& sub) {
  auto args = std::make_shared<CheckArgs>();
  sub.add_option("--scene", args->scene, "scene folder (scene.json, rgb.png, depth.png, ...)");
  sub.add_option("--capture-rgb", args->capture_rgb, "raw capture: 8-bit RGB PNG");
  sub.add_option("--capture-depth", args->capture_depth, "raw capture: 16-bit depth PNG");
  sub.add_option("--intrinsics", args->intrinsics,
                 "raw capture: plain intrinsics JSON (fx, fy, cx/x_offset, ...)");
  sub.add_option("--trace", args->trace, "trial trace CSV");
  sub.add_option("--format", args->format,
                 "trace format: tasc (ours) or tasc-recording (the authors')")
      ->capture_default_str();
  sub.add_option("--ply", args->ply,
                 "also write the depth as a binary PLY point cloud (scene/capture)");
  sub.add_option("--ply-frame", args->ply_frame,
                 "PLY frame: camera or world (needs world_from_cam)")
      ->capture_default_str();
  sub.add_option("--min-depth", args->min_depth_m, "depth readings below this (m) count as invalid")
      ->capture_default_str();
  sub.add_option("--max-depth", args->max_depth_m,
                 "depth readings beyond this (m) count as invalid")
      ->capture_default_str();
  sub.callback([args] { run_check(*args); });
}

}  // namespace tasc::cli
