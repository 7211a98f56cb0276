#include "tasc/sim/replay.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <map>
#include <sstream>
#include <tuple>

#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/sim/replay_steps.hpp"

namespace tasc {
namespace {

const RelationTruth& required_relation(const ReplayScene& scene) {
  if (scene.truth.required.empty() || scene.truth.required.front() >= scene.truth.relations.size())
    throw InputError(scene.id, "truth.required", "the scene has no required relation to replay");
  return scene.truth.relations[scene.truth.required.front()];
}

std::string node_of(const ReplayScene& scene, const std::string& object) {
  for (std::size_t i = 0; i < scene.truth.objects.size(); ++i)
    if (scene.truth.objects[i].name == object) return scene.node_for_object[i];
  return "";
}

// Sort key of a trial row: task, method, scene, seed (numeric), user model.
using TrialKey = std::tuple<std::string, std::string, std::string, std::uint64_t, std::string>;

}  // namespace

// One tick of a trace: the user's command of this tick with the state it was issued in.
TraceTick trace_tick(double t_s, const Eigen::Vector3d& lin, const Eigen::Vector3d& rot, GripperCommand gripper,
                     const std::vector<std::string>& events, const KinematicWorld& world, const MethodOutput& out) {
  TraceTick t;
  t.t_s = t_s;
  t.user_lin_mps = lin;
  t.user_rot_radps = rot;
  t.gripper = gripper;
  t.events = events;
  t.eef_p_world = world.world_from_tcp().translation();
  t.eef_q_world = Eigen::Quaterniond(world.world_from_tcp().linear());
  if (t.eef_q_world.w() < 0) t.eef_q_world.coeffs() *= -1.0;
  t.q_rad = world.q();
  t.assist = out.assist;
  t.mode = out.mode;
  t.assisted = out.assisted;
  return t;
}

// What the method learns on the next tick from the world's grasp report: the attach (with the
// node of the attached object) or the release.
HandEvent hand_event(const ReplayScene& scene, const KinematicWorld::StepReport& rep) {
  if (rep.grasp == GraspEvent::kAttached) return {HandEventKind::kGrasped, node_of(scene, rep.object)};
  if (rep.grasp == GraspEvent::kReleased) return {HandEventKind::kReleased, ""};
  return {};
}

// The trace's `held` cell after a tick: the held object's node, "unknown" without one, "" when none.
std::string held_cell(const ReplayScene& scene, const KinematicWorld& world) {
  if (world.held() < 0) return "";
  const std::string& node = scene.node_for_object[static_cast<std::size_t>(world.held())];
  return node.empty() ? kUnknownHeld : node;
}

MethodInput method_input(const KinematicWorld& world, const Eigen::Vector3d& lin, const Eigen::Vector3d& rot,
                         GripperCommand gripper) {
  MethodInput in;
  in.world_from_tcp = world.world_from_tcp();
  in.user_lin_mps = lin;
  in.user_rot_radps = rot;
  in.close_command = gripper == GripperCommand::kClose;
  in.open_command = gripper == GripperCommand::kOpen;
  return in;
}

std::vector<GraspCandidate> box_grasps(const GraphNode& node, int count) {
  // Top-down grasps across the minor in-plane axis, spread along the major one: what a person
  // would try on an object seen from above; used when the antipodal sampler finds nothing (a top
  // view shows the upper half of a lying cylinder, with no antipodal pair of normals).
  std::vector<GraspCandidate> out;
  const double width = node.extents_m.y();
  if (!(width > 0.0) || width > 0.08 || count < 1) return out;
  const Eigen::Vector3d x0 = node.axes_world.col(0), up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y = (node.axes_world.col(1) - node.axes_world.col(1).dot(up) * up).normalized();
  const Eigen::Vector3d z = -up, x = y.cross(z);
  for (int k = 0; k < count; ++k) {
    const double s = count == 1 ? 0.0 : (static_cast<double>(k) / (count - 1) - 0.5) * 0.5 * node.extents_m.x();
    GraspCandidate c;
    Eigen::Matrix3d R;
    R << x, y, z;
    c.world_from_grasp = make_pose(R, node.centre_world + s * x0);
    c.width_m = width;
    c.score = 0.5;
    c.object = node.id;
    out.push_back(c);
  }
  return out;
}

std::unique_ptr<ReplayScene> prepare_replay_scene(const Scene& scene, std::shared_ptr<VlmProvider> vlm,
                                                  const SceneSetupOptions& options) {
  if (!vlm) throw std::invalid_argument("prepare_replay_scene: no VLM provider");
  if (!scene.truth) throw InputError((scene.folder / "scene.json").string(), "truth", "replay needs the scene's ground truth");
  auto out = std::make_unique<ReplayScene>();
  out->id = scene.id;
  out->truth = *scene.truth;
  out->objects = world_objects_from_truth(scene);
  GraphBuildResult built = build_graph(scene, *vlm, options.graph);
  out->graph = std::move(built.graph);
  out->node_for_object = match_nodes_to_truth(out->graph, out->truth, options.match_radius_m);

  // Grasp candidates per node: antipodal sampler on the node's points, the rest of the scene as
  // obstacles, thinned by farthest point sampling, with the jaw-flip twins.
  Eigen::Index total = 0;
  for (const GroundedObject& g : built.grounding.objects) total += g.points_world.cols();
  Eigen::Matrix3Xd scene_points(3, total);
  Eigen::Index at = 0;
  for (const GroundedObject& g : built.grounding.objects) {
    scene_points.middleCols(at, g.points_world.cols()) = g.points_world;
    at += g.points_world.cols();
  }
  SupportPlane table;  // synthetic scenes: z = 0 is the table top in the world frame
  for (std::size_t n = 0; n < out->graph.nodes.size(); ++n) {
    std::vector<GraspCandidate> grasps;
    const GroundedObject& g = built.grounding.objects[built.grounded_index[n]];
    AntipodalOptions ao;
    ao.max_attempts = options.antipodal_attempts;
    ao.object = out->graph.nodes[n].id;
    if (g.points_world.cols() > ao.normal_neighbours) {
      const std::uint64_t seed = Rng(options.seed).fork(n).next_u64();
      grasps = sample_antipodal_grasps(g.points_world, scene_points, table, ao, seed);
      grasps = with_jaw_flips(farthest_point_subset(grasps, options.grasps_per_node, seed));
    }
    // What the antipodal sampler misses on a top view: top-down grasps of the parts that fit the
    // hand, side grasps of upright objects.
    for (auto extra : {slab_grasps(out->graph.nodes[n], g.points_world), side_grasps(out->graph.nodes[n], g.points_world)})
      for (const GraspCandidate& c : with_jaw_flips(extra)) grasps.push_back(c);
    if (grasps.size() < 2) grasps = with_jaw_flips(box_grasps(out->graph.nodes[n], options.box_grasps));
    if (grasps.empty()) grasps = with_jaw_flips(rim_pinch_grasps(out->graph.nodes[n], options.rim_pinches));
    out->context.node_grasps.push_back(std::move(grasps));
  }
  out->context.graph = &out->graph;
  // TASC-minus's pair queries go to the same provider, with the nodes' points for the overlays.
  std::vector<Eigen::Matrix3Xd> node_points;
  if (provider_reads_images(*vlm))
    for (std::size_t n = 0; n < out->graph.nodes.size(); ++n)
      node_points.push_back(built.grounding.objects[built.grounded_index[n]].points_world);
  out->vlm = vlm;
  out->pairs = std::make_unique<VlmPairQueries>(
      vlm, PairQueryScene{scene.id, scene.folder, &out->truth, options.graph.prompt_folder}, out->graph,
      std::move(node_points));
  out->context.pairs = out->pairs.get();
  // Graspable from evidence: the candidates against the world's attach rule.
  out->grasp_evidence = check_grasps_against_world(out->graph, out->context.node_grasps, out->node_for_object,
                                                   KinematicWorld(out->objects, WorldOptions{}));
  for (const NodeGraspEvidence& ev : out->grasp_evidence) {
    if (ev.candidates == 0) spdlog::info("{}: {} is not graspable: {}", out->id, ev.node, ev.reason);
    else if (!ev.object.empty() && ev.world_accepts == 0)
      spdlog::debug("{}: none of the {} grasp candidates of {} is accepted by the world", out->id, ev.candidates, ev.node);
  }
  // How far the methods' grasp candidates are from the valid grasps of the true object: logged,
  // since a candidate far from every valid grasp makes grasp assistance pull the wrong way.
  if (spdlog::should_log(spdlog::level::debug)) {
    const KinematicWorld world(out->objects, WorldOptions{});
    for (std::size_t o = 0; o < out->truth.objects.size(); ++o) {
      const int n = out->graph.node_index(out->node_for_object[o]);
      if (n < 0) continue;
      std::vector<double> angles;
      for (const GraspCandidate& c : out->context.node_grasps[static_cast<std::size_t>(n)]) {
        double best = 10.0;
        for (const GraspFrame& f : world.grasp_frames(o))
          best = std::min(best, geodesic_angle(f.world_from_grasp.linear(), c.world_from_grasp.linear()));
        angles.push_back(best);
      }
      std::sort(angles.begin(), angles.end());
      std::string list;
      for (double a : angles) list += format_fixed(a, 2) + " ";
      spdlog::debug("{}: {} grasp candidates vs valid grasps (rad): {}", out->id, out->truth.objects[o].name, list);
    }
  }
  return out;
}

std::size_t grasp_candidate_count(const ReplayScene& scene) {
  std::size_t n = 0;
  for (const NodeGraspEvidence& ev : scene.grasp_evidence) n += ev.candidates;
  return n;
}

std::size_t world_rejected_candidate_count(const ReplayScene& scene) {
  std::size_t n = 0;
  for (const NodeGraspEvidence& ev : scene.grasp_evidence) n += ev.candidates - ev.world_accepts;
  return n;
}

TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec, const ReplayOptions& options,
                                  bool keep_trace) {
  std::unique_ptr<AssistMethod> method = make_assist_method(spec.method, scene.context, options.method);
  return run_closed_loop_trial(scene, spec, options, keep_trace, *method);
}

TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec, const ReplayOptions& options,
                                  bool keep_trace, AssistMethod& robot) {
  const RelationTruth& relation = required_relation(scene);
  KinematicWorld world(scene.objects, options.world);
  AssistMethod* method = &robot;
  method->start(world.world_from_tcp());
  SimulatedUser user(options.user, relation, spec.seed);
  const int actor = world.object_index(relation.actor), target = world.object_index(relation.target);
  if (actor < 0 || target < 0) throw InputError(scene.id, "truth.relations", "required relation names a missing object");
  const std::string actor_node = node_of(scene, relation.actor), target_node = node_of(scene, relation.target);

  TrialResult r;
  r.spec = spec;
  r.user_model = options.user.model;
  const double dt = world.dt_s();
  const int delay = user.reaction_ticks(dt);
  std::deque<Pose> seen;  // TCP poses of the last `delay` ticks, oldest first
  if (keep_trace) {
    r.trace.source = spec.task + "/" + spec.method + "/" + spec.scene + "/" + std::to_string(spec.seed);
    r.trace.has_q = r.trace.has_assist = r.trace.has_mode = r.trace.has_true_goal = r.trace.has_held = true;
    r.trace.has_goal = spec.method != "teleop";
    if (r.trace.has_goal)
      for (const GraphNode& n : scene.graph.nodes) r.trace.belief_nodes.push_back(n.id);
  }
  std::size_t assisted = 0, counted = 0, correct = 0;
  const auto max_ticks = static_cast<std::size_t>(std::ceil(options.timeout_s / dt));
  std::size_t tick = 0;
  InputCounter counter;
  HandEvent hand;  // the world's grasp event of the previous tick, told to the method
  for (; tick < max_ticks; ++tick) {
    seen.push_back(world.world_from_tcp());
    if (static_cast<int>(seen.size()) > delay + 1) seen.pop_front();
    const UserStage stage_before = user.stage();
    const UserCommand cmd = user.act(world, seen.front());
    if (user.stage() != stage_before)
      spdlog::debug("{} t={:.2f}: user {} -> {}", r.trace.source.empty() ? spec.scene : r.trace.source,
                    static_cast<double>(tick) * dt, to_string(stage_before), to_string(user.stage()));
    MethodInput in = method_input(world, cmd.lin_mps, cmd.rot_radps, cmd.gripper);
    in.hand = hand;
    const MethodOutput out = method->step(in);
    const std::string true_goal = out.mode == "interaction" ? target_node : actor_node;
    if (keep_trace) {
      TraceTick t = trace_tick(static_cast<double>(tick) * dt, cmd.lin_mps, cmd.rot_radps, cmd.gripper, cmd.events,
                               world, out);
      if (r.trace.has_goal) {
        t.goal = out.goal;
        t.belief.assign(out.node_probabilities.data(), out.node_probabilities.data() + out.node_probabilities.size());
      }
      t.true_goal = true_goal;
      r.trace.ticks.push_back(std::move(t));
    }
    const Eigen::Vector3d before = world.world_from_tcp().translation();
    const KinematicWorld::StepReport rep = world.step(out.twist, cmd.gripper);
    r.path_length_m += (world.world_from_tcp().translation() - before).norm();
    hand = hand_event(scene, rep);
    if (keep_trace) r.trace.ticks.back().held = held_cell(scene, world);
    counter.add(cmd.events, cmd.any(), cmd.rotation());
    if (!r.time_to_grasp_s && rep.grasp == GraspEvent::kAttached && rep.object == relation.actor) {
      r.time_to_grasp_s = static_cast<double>(tick + 1) * dt;
      r.to_grasp = counter.counts();
    }
    assisted += out.assisted ? 1 : 0;
    if (out.belief_updated && !true_goal.empty()) {
      ++counted;
      correct += out.goal == true_goal ? 1 : 0;
    }
    if (rep.grasp != GraspEvent::kNone)
      spdlog::debug("{} t={:.2f}: grasp {} {}", spec.scene, static_cast<double>(tick) * dt, to_string(rep.grasp), rep.object);
    if (rep.grasp == GraspEvent::kAttached || rep.grasp == GraspEvent::kFailed) {
      user.on_grasp_result(rep.grasp, rep.object);
      if (user.failed_grasps() >= options.max_failed_grasps) {
        r.failure = "failed_grasp_limit";
        break;
      }
    }
    if (rep.deadlocked) {
      r.failure = "deadlock";
      break;
    }
    const bool held = world.held() == actor;
    const TaskKind kind = task_kind_from_action(relation.action);
    const bool judged_now = (kind == TaskKind::kPlace || kind == TaskKind::kGeneric)
                                ? rep.grasp == GraspEvent::kReleased && rep.object == relation.actor
                                : held;
    if (judged_now) {
      const TaskStatus st = check_task(relation, world.objects()[actor], world.objects()[target], held, options.check);
      if (st.satisfied) {
        r.success = true;
        break;
      }
      if (!held && !user.backing_off()) {  // a back-off's release is a regrasp, not a drop
        r.failure = "dropped";
        break;
      }
    }
  }
  if (!r.success && r.failure.empty()) r.failure = "timeout";
  if (!r.success) {
    const Pose& g = user.last_goal();
    const Pose& c = world.world_from_tcp();
    spdlog::debug("{}/{}/{}: {} in stage {}: TCP ({:.3f}, {:.3f}, {:.3f}), goal ({:.3f}, {:.3f}, {:.3f}), {:.2f} rad apart",
                  spec.method, spec.scene, spec.seed, r.failure, to_string(user.stage()), c.translation().x(),
                  c.translation().y(), c.translation().z(), g.translation().x(), g.translation().y(),
                  g.translation().z(), geodesic_angle(g.linear(), c.linear()));
  }
  r.completion_time_s = static_cast<double>(std::min(tick + 1, max_ticks)) * dt;
  const InputCounts& counts = counter.counts();
  r.inputs = counts.inputs;
  r.rotation_inputs = counts.rotation_inputs;
  r.presses = counts.presses;
  r.rotation_presses = counts.rotation_presses;
  if (!r.time_to_grasp_s) r.to_grasp = counts;
  r.assisted_fraction = static_cast<double>(assisted) / static_cast<double>(std::min(tick + 1, max_ticks));
  if (spec.method != "teleop" && counted > 0) r.goal_accuracy = static_cast<double>(correct) / counted;
  return r;
}

void validate_study_spec(const StudySpec& spec) {
  if (spec.users < 1 || spec.users > kMaxUsersPerCell)
    throw UsageError("--users", "must be in 1.." + std::to_string(kMaxUsersPerCell));
  if (spec.methods.empty()) throw UsageError("--methods", "no method given");
  for (const std::string& m : spec.methods) check_assist_method_name(m);
}

std::vector<TrialSpec> plan_study(const std::vector<const ReplayScene*>& scenes, const StudySpec& spec) {
  validate_study_spec(spec);
  std::map<std::string, std::vector<std::string>> by_task;  // task -> scene ids (sorted)
  for (const ReplayScene* s : scenes)
    if (!s->truth.task.empty()) by_task[s->truth.task].push_back(s->id);
  for (auto& [task, ids] : by_task) std::sort(ids.begin(), ids.end());
  std::vector<std::string> tasks = spec.tasks;
  if (tasks.empty())
    for (const auto& [task, ids] : by_task) tasks.push_back(task);
  std::vector<TrialSpec> plan;
  for (const std::string& task : tasks) {
    const auto it = by_task.find(task);
    if (it == by_task.end()) throw UsageError("--tasks", "no scene of the dataset has task '" + task + "'");
    for (const std::string& method : spec.methods)
      for (int k = 0; k < spec.users; ++k)
        plan.push_back({task, method, it->second[static_cast<std::size_t>(k) % it->second.size()],
                        spec.seed * 1000003ULL + static_cast<std::uint64_t>(k)});
  }
  std::sort(plan.begin(), plan.end(), [](const TrialSpec& a, const TrialSpec& b) {
    return std::tie(a.task, a.method, a.scene, a.seed) < std::tie(b.task, b.method, b.scene, b.seed);
  });
  return plan;
}

std::vector<TrialSpec> shard_of(const std::vector<TrialSpec>& plan, int index, int count) {
  std::vector<TrialSpec> out;
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(count)) == index - 1) out.push_back(plan[i]);
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const std::optional<long long> i = slash == std::string::npos ? std::nullopt : parse_int(text.substr(0, slash));
  const std::optional<long long> n = slash == std::string::npos ? std::nullopt : parse_int(text.substr(slash + 1));
  if (!i || !n || *n < 1 || *n > 100000 || *i < 1 || *i > *n) throw UsageError("--shard", "expected i/n with 1 <= i <= n; got '" + text + "'");
  return {static_cast<int>(*i), static_cast<int>(*n)};
}

std::pair<int, int> resolve_shard(const std::string& text) {
  if (text != "auto") return parse_shard(text);
  long long v[3] = {0, 0, 0};
  const char* const names[3] = {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT"};
  for (int k = 0; k < 3; ++k) {
    const char* env = std::getenv(names[k]);
    const std::optional<long long> x = env ? parse_int(env) : std::nullopt;
    if (!x)
      throw UsageError("--shard", std::string("auto needs ") + names[k] +
                                      (env ? " to be an integer; got '" + std::string(env) + "'"
                                           : " (set inside a Slurm job array: sbatch --array=...); it is not set"));
    v[k] = *x;
  }
  const long long i = v[0] - v[1] + 1, n = v[2];
  if (n < 1 || i < 1 || i > n)
    throw UsageError("--shard", "auto: array task " + std::to_string(v[0]) + " of a " + std::to_string(n) +
                                    "-task array starting at " + std::to_string(v[1]) +
                                    " is not a shard (use a contiguous --array=0-" + std::to_string(n - 1) + ")");
  return parse_shard(std::to_string(i) + "/" + std::to_string(n));
}

const char* const kTrialsCsvHeader =
    "task,method,scene,seed,user_model,success,failure,completion_time_s,path_length_m,inputs,rotation_inputs,"
    "assisted_fraction,goal_accuracy,presses,rotation_presses,time_to_grasp_s,inputs_to_grasp,"
    "rotation_inputs_to_grasp,presses_to_grasp,rotation_presses_to_grasp";

namespace {
std::vector<std::string> trials_header() {
  std::vector<std::string> h;
  std::stringstream in(kTrialsCsvHeader);
  std::string c;
  while (std::getline(in, c, ',')) h.push_back(c);
  return h;
}
}  // namespace

std::string format_trials_csv(std::vector<TrialResult> results) {
  std::sort(results.begin(), results.end(), [](const TrialResult& a, const TrialResult& b) {
    return TrialKey{a.spec.task, a.spec.method, a.spec.scene, a.spec.seed, a.user_model} <
           TrialKey{b.spec.task, b.spec.method, b.spec.scene, b.spec.seed, b.user_model};
  });
  std::ostringstream os;
  CsvWriter w(os, trials_header());
  for (const TrialResult& r : results) {
    w.cell(r.spec.task).cell(r.spec.method).cell(r.spec.scene).cell(std::to_string(r.spec.seed)).cell(r.user_model);
    w.cell(r.success).cell(r.failure).cell(r.completion_time_s).cell(r.path_length_m).cell(r.inputs);
    w.cell(r.rotation_inputs).cell(r.assisted_fraction);
    if (r.goal_accuracy) w.cell(*r.goal_accuracy); else w.cell("");
    w.cell(r.presses).cell(r.rotation_presses);
    if (r.time_to_grasp_s) w.cell(*r.time_to_grasp_s); else w.cell("");
    w.cell(r.to_grasp.inputs).cell(r.to_grasp.rotation_inputs).cell(r.to_grasp.presses).cell(r.to_grasp.rotation_presses);
    w.end_row();
  }
  return os.str();
}

std::string merge_trials_csv(const std::vector<std::filesystem::path>& files) {
  const std::vector<std::string> header = trials_header();
  std::map<TrialKey, std::pair<std::vector<std::string>, std::string>> rows;  // key -> cells, file
  for (const auto& f : files) {
    const CsvTable t = read_csv_file(f);
    if (t.header != header)
      throw InputError(f.string(), "header", std::string("not a trials.csv header (expected ") + kTrialsCsvHeader + ")");
    for (const CsvRecord& rec : t.rows) {
      const std::optional<long long> seed = parse_int(rec.fields[3]);
      if (!seed || *seed < 0) throw InputError(f.string(), t.where(rec, 3), "expected a non-negative integer seed");
      TrialKey key{rec.fields[0], rec.fields[1], rec.fields[2], static_cast<std::uint64_t>(*seed), rec.fields[4]};
      const auto [it, inserted] = rows.emplace(key, std::make_pair(rec.fields, f.string()));
      if (!inserted)
        throw InputError(f.string(), "line " + std::to_string(rec.line),
                         "trial " + rec.fields[0] + "/" + rec.fields[1] + "/" + rec.fields[2] + "/" + rec.fields[3] +
                             " also in " + it->second.second);
    }
  }
  std::ostringstream os;
  CsvWriter w(os, header);
  for (const auto& [key, row] : rows) {
    for (const std::string& c : row.first) w.cell(c);
    w.end_row();
  }
  return os.str();
}

}  // namespace tasc
