// tasc replay: closed-loop simulated user studies (every method x task x user), open-loop
// re-execution of a logged trace, and merging of shard outputs. A thin shell over lib/tasc/sim.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

#include "cli/command.hpp"
#include "cli/prepared_cache_flags.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/core/staging_folder.hpp"
#include "tasc/core/text.hpp"
#include "tasc/core/version.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/sim/dataset_scenes.hpp"
#include "tasc/sim/log_replay.hpp"
#include "tasc/sim/partial_trials.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/sim/user_profile.hpp"
#include "tasc/trace/tasc_recording.hpp"

namespace tasc::cli {
namespace {

namespace fs = std::filesystem;

// Track logs at least this long report progress on stderr (every 10 %).
constexpr std::size_t kTrackProgressFrames = 2000;

struct ReplayArgs {
  std::string dataset, out, trace, scene, method, shard,
      user_model = to_string(UserModel::kKeyboard), segmentation = "masks";
  std::string vlm = "oracle";
  // --vlm and --segmentation parsed once (run_replay), for every stage after it.
  VlmKind vlm_kind = VlmKind::kOracle;
  Segmentation segmentation_kind = Segmentation::kMasks;
  // A logged trial (--trace): format, mode, start, recording frames, track tolerances.
  std::string format = "auto", replay_mode = to_string(ReplayMode::kCommands), start = "auto", q0;
  std::string world_from_base = format_pose_argument(RecordingFrames{}.world_from_base);
  std::string eef_from_tcp = format_pose_argument(RecordingFrames{}.eef_from_tcp);
  TrackOptions track;
  std::string limits = limit_set_name(kDefaultLimitSet);
  std::string collisions = WorldOptions{}.collisions ? "on" : "off";
  std::vector<std::string> tasks, methods = name_list(kMethodNames), merge;
  int users = 10;
  std::uint64_t seed = 0;
  unsigned threads = 0;
  bool traces = false, overwrite = false;
  ReplayOptions options;
  std::string user_profile;         // --user-profile FILE ("" = built-in defaults)
  std::string user_profile_sha256;  // of the file's bytes
  std::vector<std::pair<CLI::Option*, double UserOptions::*>> user_flags;  // override the profile
  CLI::Option* user_model_flag = nullptr;
  std::string user_skill;  // --user-skill GROUP=FACTOR (the skill sweep)
  PreparedCacheFlags prepared_cache;
};

// A method name given on the command line (`flag`).
MethodId parse_method_flag(const std::string& name, const char* flag) {
  const std::optional<MethodId> m = method_from_string(name);
  if (!m)
    throw UsageError(flag, "unknown method '" + name + "' (known: " + names_of(kMethodNames) + ")");
  return *m;
}

// The profile file (when given) with the --user-* flags given on the command line on top.
void apply_user_profile(ReplayArgs& a) {
  const std::optional<UserModel> model = user_model_from_string(a.user_model);
  if (!model)
    throw UsageError("--user-model",
                     "expected " + names_of(kUserModelNames) + "; got '" + a.user_model + "'");
  a.options.user.model = *model;
  std::optional<SkillGroup> group;
  std::optional<double> factor;
  if (!a.user_skill.empty()) {
    const auto eq = a.user_skill.find('=');
    if (eq != std::string::npos) {
      group = skill_group_from_string(a.user_skill.substr(0, eq));
      factor = parse_double(a.user_skill.substr(eq + 1));
    }
    if (!group || !factor || !(*factor > 0.0))
      throw UsageError("--user-skill", "expected GROUP=FACTOR, GROUP one of " +
                                           names_of(kSkillGroupNames) + " (e.g. speed=0.5); got '" +
                                           a.user_skill + "'");
  }
  const auto scale = [&a, group, factor] {
    if (group) a.options.user = scale_user_skill(a.options.user, *group, *factor);
  };
  if (a.user_profile.empty()) return scale();
  const UserProfile p = load_user_profile(a.user_profile);
  UserOptions u = p.user;
  for (const auto& [flag, field] : a.user_flags)
    if (flag->count() > 0) u.*field = a.options.user.*field;
  if (a.user_model_flag->count() > 0) u.model = a.options.user.model;
  a.options.user = u;
  a.user_profile_sha256 = p.sha256;
  scale();
}

// Where a UserOptions field got its value, for reporting the library's field error: the --user-*
// flag bound to it when given, else the skill scaling or the profile (or its built-in defaults).
std::string user_flag_for(const ReplayArgs& a, const std::string& field) {
  const UserParameter* p = find_user_parameter(field);
  for (const auto& [flag, member] : a.user_flags)
    if (p != nullptr && member == p->real && flag->count() > 0) return flag->get_name();
  return a.user_skill.empty() ? "--user-profile" : "--user-skill";
}

std::vector<std::string> split_list(const std::vector<std::string>& items) {
  std::vector<std::string> out;  // accepts "a,b c" as well as repeated flags
  for (const auto& item : items) {
    std::stringstream in(item);
    std::string s;
    while (std::getline(in, s, ','))
      if (!s.empty()) out.push_back(s);
  }
  return out;
}

OrderedJson options_json(const ReplayArgs& a) {
  OrderedJson j;
  j["tool"] = "tasc replay";
  j["version"] = version();
  j["git_revision"] = git_revision();
  j["seed"] = a.seed;
  j["limits"] = a.limits;
  j["control_rate_hz"] = a.options.world.control_rate_hz;
  j["substeps"] = a.options.world.substeps;
  j["collisions"] = a.collisions;
  j["contact_tolerance_m"] = kContactTolerance_m;
  j["timeout_s"] = a.options.timeout_s;
  j["max_failed_grasps"] = a.options.max_failed_grasps;
  j["user_model"] = to_string(a.options.user.model);
  {
    OrderedJson profile;
    profile["file"] = a.user_profile.empty() ? "(built-in defaults)" : a.user_profile;
    profile["sha256"] = a.user_profile_sha256;
    profile["skill_scale"] = a.user_skill;
    // The effective parameters (profile and flags) and the hash of their canonical text.
    profile["effective_sha256"] = sha256_hex(format_user_profile(a.options.user, ""));
    OrderedJson values;
    for (const UserParameter& p : user_parameters())
      values[p.name] = user_parameter_value(a.options.user, p);
    profile["parameters"] = values;
    j["user_profile"] = profile;
  }
  j["user"] = {{"reaction_time_s", a.options.user.reaction_time_s},
               {"wrong_key_probability", a.options.user.wrong_key_probability},
               {"position_noise_m", a.options.user.position_noise_m},
               {"rotation_noise_rad", a.options.user.rotation_noise_rad},
               {"rotation_tolerance_rad", a.options.user.rotation_tolerance_rad},
               {"key_translation_step_m", a.options.user.key_translation_step_m},
               {"key_rotation_step_rad", a.options.user.key_rotation_step_rad}};
  j["graph"] = {{"vlm", a.vlm}, {"segmentation", a.segmentation}};
  return j;
}

// Scenes prepared in parallel (graph, grasps), in the given order, through the prepared-scene
// cache beside the dataset (or the scene folder of an open-loop replay).
std::vector<std::unique_ptr<ReplayScene>> prepare_scenes(const std::vector<const Scene*>& loaded,
                                                         const ReplayArgs& a) {
  const fs::path cache =
      prepared_cache_folder(a.prepared_cache, a.dataset.empty() ? a.scene : a.dataset);
  return prepare_replay_scenes(
      loaded, SceneSetupChoice{a.segmentation_kind, a.seed, a.threads, a.vlm_kind, cache});
}

// Per scene: grasp candidates, how many the world's attach rule would reject, the nodes that are
// not graspable and why (docs/replay.md "Graspable").
OrderedJson grasp_evidence_json(const std::vector<const ReplayScene*>& scenes) {
  OrderedJson out = OrderedJson::object();
  for (const ReplayScene* s : scenes) {
    OrderedJson j;
    j["candidates"] = grasp_candidate_count(*s);
    j["world_rejects"] = world_rejected_candidate_count(*s);
    OrderedJson ungraspable = OrderedJson::object();
    for (const NodeGraspEvidence& ev : s->grasp_evidence)
      if (ev.candidates == 0) ungraspable[ev.node] = ev.reason;
    j["not_graspable"] = ungraspable;
    out[s->id] = j;
  }
  return out;
}

// Per scene: every pair TASC-minus asked the VLM about, with the reply.
OrderedJson pair_queries_json(const std::vector<const ReplayScene*>& scenes) {
  OrderedJson out = OrderedJson::object();
  for (const ReplayScene* s : scenes) {
    OrderedJson list = OrderedJson::array();
    for (const PairAnswer& p : s->pairs->answers()) {
      OrderedJson c = OrderedJson::array();
      for (const AxisConstraint& k : p.reply.constraints)
        c.push_back({k.actor_axis, k.target_axis, k.sign});
      list.push_back(
          {{"held", p.held}, {"target", p.target}, {"action", p.reply.action}, {"constraints", c}});
    }
    if (!list.empty()) out[s->id] = list;
  }
  return out;
}

std::string trace_file_name(const TrialSpec& s, UserModel user_model) {
  return identifier_from_name(s.task) + "__" + identifier_from_name(to_string(s.method)) + "__" +
         identifier_from_name(s.scene) + "__" + std::to_string(s.seed) + "__" +
         to_string(user_model) + ".csv";
}

// The scenes of the requested tasks (of every task when none is named), loaded (cheap: the
// expensive preparation comes later, for the scenes with trials left). Scene ids are unique.
std::vector<const Scene*> study_scenes(const std::vector<Scene>& loaded, const StudySpec& spec,
                                       const std::string& dataset) {
  std::vector<const Scene*> needed;
  std::set<std::string> ids;
  for (const Scene& s : loaded) {
    if (!s.truth || s.truth->task.empty() ||
        (!spec.tasks.empty() &&
         std::find(spec.tasks.begin(), spec.tasks.end(), s.truth->task) == spec.tasks.end()))
      continue;
    if (!ids.insert(s.id).second)
      throw InputError(dataset, "scene ids", "two scene folders have the id '" + s.id + "'");
    needed.push_back(&s);
  }
  return needed;
}

// The plan needs only each scene's id and task: it is made, and the partial results of an earlier
// run checked against it, before the expensive preparation.
std::vector<TrialSpec> plan_for(const std::vector<const Scene*>& needed, const StudySpec& spec) {
  std::vector<std::unique_ptr<ReplayScene>> heads;
  std::vector<const ReplayScene*> views;
  for (const Scene* s : needed) {
    heads.push_back(std::make_unique<ReplayScene>());
    heads.back()->id = s->id;
    heads.back()->truth = *s->truth;
    views.push_back(heads.back().get());
  }
  return plan_study(views, spec);
}

// Runs the trials left (in parallel), each appended to the partial results as it finishes, with
// progress on stderr every 5 %; per-trial traces into `traces` when asked.
void run_trials(const std::vector<const TrialSpec*>& todo,
                const std::map<std::string, const ReplayScene*>& by_id, const ReplayArgs& a,
                PartialTrials& partial, const fs::path& traces) {
  std::atomic<std::size_t> done{0};
  std::mutex progress;
  const std::size_t step = std::max<std::size_t>(1, todo.size() / 20);
  parallel_for(todo.size(), a.threads, [&](std::size_t i) {
    TrialResult r = run_closed_loop_trial(*by_id.at(todo[i]->scene), *todo[i], a.options, a.traces);
    if (a.traces)
      write_trace_csv(r.trace, traces / trace_file_name(*todo[i], a.options.user.model));
    r.trace = Trace{};
    partial.append(r);
    const std::size_t k = ++done;
    if (k % step == 0 || k == todo.size()) {
      std::lock_guard<std::mutex> lock(progress);
      spdlog::info("replay: {}/{} trials ({}%)", k, todo.size(),
                   100 * k / std::max<std::size_t>(1, todo.size()));
    }
  });
}

// The study's settings, as recorded in the partial results (the resume check) and, with the
// dataset, in run.json.
OrderedJson study_json(const ReplayArgs& a, const StudySpec& spec,
                       const std::vector<std::string>& methods, const std::string& shard,
                       bool with_dataset) {
  OrderedJson j = options_json(a);
  if (with_dataset) j["dataset"] = a.dataset;
  j["tasks"] = spec.tasks;
  j["methods"] = methods;
  j["users"] = spec.users;
  j["shard"] = shard;
  return j;
}

void run_study(const ReplayArgs& a) {
  if (a.out.empty()) throw UsageError("--out", "an output folder is required");
  StudySpec spec;
  spec.tasks = split_list(a.tasks);
  const std::vector<std::string> methods = split_list(a.methods);
  for (const std::string& m : methods) spec.methods.push_back(parse_method_flag(m, "--methods"));
  spec.users = a.users;
  spec.seed = a.seed;
  int shard_i = 1, shard_n = 1;
  if (!a.shard.empty()) std::tie(shard_i, shard_n) = resolve_shard(a.shard);
  const std::string shard = std::to_string(shard_i) + "/" + std::to_string(shard_n);
  StagingFolder staging(a.out, a.overwrite);  // refuses a non-empty folder before any work

  std::vector<Scene> loaded;
  for (const fs::path& f : list_dataset_scenes(a.dataset))
    loaded.push_back(load_replay_scene(f, !a.prepared_cache.off));
  const std::vector<const Scene*> needed = study_scenes(loaded, spec, a.dataset);
  const std::vector<TrialSpec> plan = plan_for(needed, spec);  // plan_study checks the flags
  if (needed.empty())
    throw InputError(a.dataset, "ground_truth.task", "no scene has a task to replay");
  const std::vector<TrialSpec> mine = shard_of(plan, shard_i, shard_n);

  // Every finished trial is appended to <out>.partial/trials.csv at once; a rerun after a kill
  // checks that file and runs only the trials it lacks (docs/cluster.md, "Resumable shards").
  OrderedJson study = study_json(a, spec, methods, shard, false);
  study["traces"] = a.traces;
  study["plan"] = plan_fingerprint(mine, a.options.user.model);
  PartialTrials partial(partial_folder_for(a.out), study, mine, a.options.user.model);
  std::vector<const TrialSpec*> todo;
  std::set<std::string> todo_scenes;
  for (const TrialSpec& t : mine)
    if (!partial.finished(t)) {
      todo.push_back(&t);
      todo_scenes.insert(t.scene);
    }
  spdlog::info(
      "replay: {} trials ({} tasks x {} methods x {} users){}", mine.size(),
      plan.size() / (spec.methods.size() * static_cast<std::size_t>(spec.users)),
      spec.methods.size(), spec.users,
      shard_n > 1 ? ", shard " + shard + " of " + std::to_string(plan.size()) : std::string());
  if (partial.finished_count() > 0)
    spdlog::info("replay: resuming {}: {} of {} trials already finished", partial.folder().string(),
                 partial.finished_count(), mine.size());
  std::vector<const Scene*> to_prepare;
  for (const Scene* s : needed)
    if (todo_scenes.count(s->id)) to_prepare.push_back(s);
  spdlog::info("replay: preparing {} scenes ({} graph, {} grounding, grasp candidates)",
               to_prepare.size(), a.vlm, a.segmentation);
  const auto scenes = prepare_scenes(to_prepare, a);
  std::map<std::string, const ReplayScene*> by_id;
  std::vector<const ReplayScene*> prepared;
  for (const auto& s : scenes) {
    by_id.emplace(s->id, s.get());
    prepared.push_back(s.get());
  }
  // Recorded pair replies are files: check them all before the trials rather than in the middle.
  if (a.vlm_kind == VlmKind::kRecorded && std::find(spec.methods.begin(), spec.methods.end(),
                                                    MethodId::kTascMinus) != spec.methods.end())
    for (const ReplayScene* s : prepared) s->pairs->ask_all();

  const fs::path traces = partial.folder() / "traces";
  if (a.traces) fs::create_directories(traces);
  run_trials(todo, by_id, a, partial, traces);
  const std::string trials = partial.trials_csv();
  write_file_atomically(staging.path() / "trials.csv", trials);
  if (a.traces) fs::rename(traces, staging.path() / "traces");
  OrderedJson run = study_json(a, spec, methods, shard, true);
  run["trials_in_plan"] = plan.size();
  run["trials_here"] = mine.size();
  // Of the scenes prepared by this run (a resumed run prepares only those with trials left).
  run["grasp_candidates"] = grasp_evidence_json(prepared);
  run["pair_queries"] = pair_queries_json(prepared);
  write_json_file(staging.path() / "run.json", run);
  staging.commit();
  partial.remove();
  const CsvTable rows = parse_csv(trials, (fs::path(a.out) / "trials.csv").string());
  const std::size_t success = rows.column("success");
  const auto ok = std::count_if(rows.rows.begin(), rows.rows.end(),
                                [&](const CsvRecord& r) { return r.fields[success] == "1"; });
  spdlog::info("replay: wrote {} ({} of {} trials succeeded)",
               (fs::path(a.out) / "trials.csv").string(), ok, rows.rows.size());
}

// The method a trace was recorded with: the method part of replay's trace file names
// (<task>__<method>__<scene>__<seed>__<user>.csv), or teleop when every tick's mode says so.
MethodId recorded_method(const fs::path& file, const Trace& trace) {
  const std::string stem = file.stem().string();
  const auto a = stem.find("__");
  const auto b = a == std::string::npos ? a : stem.find("__", a + 2);
  if (b != std::string::npos) {
    std::string m = stem.substr(a + 2, b - a - 2);
    std::replace(m.begin(), m.end(), '_', '-');
    if (const std::optional<MethodId> id = method_from_string(m)) return *id;
  }
  if (trace.has_mode && std::all_of(trace.ticks.begin(), trace.ticks.end(), [](const TraceTick& t) {
        return assist_mode_from_string(t.mode) == AssistMode::kTeleop;
      }))
    return MethodId::kTeleop;
  throw UsageError("--method", "cannot tell which method " + file.string() +
                                   " was recorded with; give --method");
}

// The logged trial in our frames (base_from_tcp, base twists), and how it got there.
struct LoggedTrial {
  Trace trace;
  TraceFormat format = TraceFormat::kTasc;
  std::string pose_column;  // where the pose is in the file, for messages
  OrderedJson frames;       // the recording frames used (recordings only)
};

LoggedTrial load_logged_trial(const ReplayArgs& a) {
  LoggedTrial log;
  log.format = resolve_trace_format(a.trace, a.format);
  log.trace = read_trace_file(a.trace, log.format);
  if (log.format == TraceFormat::kTasc) {
    log.pose_column = "eef_x..eef_qz";
    return log;
  }
  RecordingFrames frames;
  frames.world_from_base = parse_pose_argument(a.world_from_base, "--world-from-base");
  frames.eef_from_tcp = parse_pose_argument(a.eef_from_tcp, "--eef-from-tcp");
  log.trace = tcp_trace_from_recording(log.trace, frames);
  log.pose_column = "eef_pose";
  log.frames = {{"world_from_base", format_pose_argument(frames.world_from_base)},
                {"eef_from_tcp", format_pose_argument(frames.eef_from_tcp)}};
  return log;
}

// --start auto: the logged joints when the trace has them, else IK of the first pose.
StartConfiguration choose_start(const Fr3Model& model, const LoggedTrial& log,
                                const ReplayArgs& a) {
  if (a.start != "auto" && a.start != "logged" && a.start != "ik")
    throw UsageError("--start", "expected auto, logged or ik; got '" + a.start + "'");
  Vector7d seed = model.q_home_rad;  // Franka's ready posture
  if (!a.q0.empty()) {
    const std::vector<double> q = parse_double_list(a.q0, "--q0", kFr3Joints);
    seed = Eigen::Map<const Vector7d>(q.data());
    if (!within_limits(model, seed))
      throw UsageError(
          "--q0", std::string("outside the ") + limit_set_name(model.limits.set) + " joint limits");
  }
  const bool logged = a.start == "logged" || (a.start == "auto" && log.trace.has_q && a.q0.empty());
  if (logged) return start_configuration_from_joints(model, log.trace);
  return start_configuration_from_pose(model, log.trace, seed, log.pose_column);
}

void run_log_commands(const ReplayArgs& a, const LoggedTrial& log, const StartConfiguration& start,
                      const fs::path& staging, OrderedJson& j) {
  const MethodId method = a.method.empty() ? recorded_method(a.trace, log.trace)
                                           : parse_method_flag(a.method, "--method");
  if (a.method.empty())
    spdlog::info("replay: re-executing with the recorded method '{}'", to_string(method));
  const Scene scene = load_scene(a.scene);
  const auto scenes = prepare_scenes({&scene}, a);
  const OpenLoopResult r =
      run_open_loop(*scenes.front(), log.trace, method, a.options, start.q_rad);
  write_trace_csv(r.trace, staging / "replayed.csv");
  j["scene"] = a.scene;
  j["method"] = to_string(method);
  j["ticks"] = r.stats.ticks;
  j["max_deviation_m"] = r.max_deviation_m;
  j["mean_deviation_m"] = r.mean_deviation_m;
  j["max_rotation_deviation_rad"] = r.max_rotation_deviation_rad;
  j["path_length_m"] = r.stats.path_length_m;
  j["inputs"] = r.stats.inputs;
  print_data("ticks " + std::to_string(r.stats.ticks) + ", EEF deviation from the log: max " +
             format_double(r.max_deviation_m) + " m, mean " + format_double(r.mean_deviation_m) +
             " m, rotation max " + format_double(r.max_rotation_deviation_rad) + " rad\n");
}

void run_log_track(const ReplayArgs& a, const LoggedTrial& log, const StartConfiguration& start,
                   const fs::path& staging, OrderedJson& j) {
  if (!a.scene.empty())
    spdlog::warn("replay: --scene is not used by --replay-mode track (no objects, no method)");
  TrackOptions o = a.track;
  try {
    o.validate();
  } catch (const InputError& e) {
    throw UsageError("--follow-tolerance-m/--follow-tolerance-rad", e.problem());
  }
  const std::size_t step = std::max<std::size_t>(1, log.trace.ticks.size() / 10);
  o.progress = [step](std::size_t done, std::size_t total) {
    if (total >= kTrackProgressFrames && (done % step == 0 || done == total))
      spdlog::info("replay: tracked {}/{} frames ({}%)", done, total, 100 * done / total);
  };
  const TrackResult r = run_track(log.trace, start.q_rad, a.options.world, o);
  write_file_atomically(staging / "replayed.csv", format_track_csv(r));
  j["follow_tolerance_m"] = o.follow_tolerance_m;
  j["follow_tolerance_rad"] = o.follow_tolerance_rad;
  j["at_limit_margin_rad"] = o.at_limit_margin_rad;
  j["track"] = track_summary_json(r);
  std::string where = "followed throughout";
  if (r.first_not_following)
    where = "not followed from frame " + std::to_string(r.frames[*r.first_not_following].frame) +
            " (" + std::to_string(r.not_following.size()) + " segments)";
  print_data("frames " + std::to_string(r.frames.size()) + ", tracking error max " +
             format_double(r.max_position_error_m) + " m, " +
             format_double(r.max_rotation_error_rad) + " rad; " + where + "; deadlocks " +
             std::to_string(r.deadlocks) + "\n");
}

void run_open(const ReplayArgs& a) {
  const ReplayMode mode = parse_replay_mode(a.replay_mode);
  if (mode == ReplayMode::kCommands && a.scene.empty())
    throw UsageError("--scene", "commands replay needs the trial's scene folder");
  if (a.out.empty()) throw UsageError("--out", "an output folder is required");
  StagingFolder staging(a.out, a.overwrite);
  const LoggedTrial log = load_logged_trial(a);
  const Fr3Model model = make_fr3_model(a.options.world.limits);
  const StartConfiguration start = choose_start(model, log, a);
  OrderedJson j = options_json(a);
  j["trace"] = a.trace;
  j["format"] = to_string(log.format);
  if (!log.frames.is_null()) j["recording_frames"] = log.frames;
  j["replay_mode"] = to_string(mode);
  j["start"] = start_json(start);
  if (mode == ReplayMode::kCommands)
    run_log_commands(a, log, start, staging.path(), j);
  else
    run_log_track(a, log, start, staging.path(), j);
  write_json_file(staging.path() / "replay.json", j);
  staging.commit();
}

void run_replay(ReplayArgs a) {
  const int modes = (!a.dataset.empty()) + (!a.trace.empty()) + (!a.merge.empty());
  if (modes != 1) throw UsageError("--dataset/--trace/--merge", "give exactly one of them");
  const std::optional<VlmKind> vlm = vlm_kind_from_string(a.vlm);
  if (!vlm || *vlm == VlmKind::kNone)  // replay's methods need the graph's interactions
    throw UsageError("--vlm", "expected oracle, recorded or openai; got '" + a.vlm + "'");
  a.vlm_kind = *vlm;
  const std::optional<Segmentation> segmentation = segmentation_from_string(a.segmentation);
  if (!segmentation)
    throw UsageError("--segmentation", "expected masks or geometric; got '" + a.segmentation + "'");
  a.segmentation_kind = *segmentation;
  a.options.world.limits = parse_limit_set(a.limits);
  a.options.world.collisions = collisions_on(a.collisions);
  apply_user_profile(a);
  try {
    a.options.user.validate();
  } catch (const InputError& e) {
    throw UsageError(user_flag_for(a, e.field()), e.field() + " " + e.problem());
  }
  if (!(a.options.timeout_s > 0.0 && a.options.timeout_s <= 3600.0))
    throw UsageError("--timeout-s", "must be in (0, 3600]");
  try {
    a.options.world.validate();
  } catch (const InputError& e) {
    throw UsageError("--rate-hz/--substeps", e.what());
  }
  if (!a.merge.empty()) {
    if (a.out.empty()) throw UsageError("--out", "an output folder is required");
    std::vector<fs::path> files;
    for (const auto& m : a.merge) files.emplace_back(m);
    const std::string merged = merge_trials_csv(files);
    StagingFolder staging(a.out, a.overwrite);
    write_file_atomically(staging.path() / "trials.csv", merged);
    staging.commit();
    spdlog::info("replay: merged {} files into {}", files.size(),
                 (fs::path(a.out) / "trials.csv").string());
    return;
  }
  if (!a.trace.empty()) return run_open(a);
  run_study(a);
}

}  // namespace

void add_replay_command(CLI::App& sub) {
  auto a = std::make_shared<ReplayArgs>();
  sub.add_option("--dataset", a->dataset,
                 "closed loop: a folder of scene folders with ground truth (tasks)");
  sub.add_option("--trace", a->trace,
                 "a logged trial to replay: our trace CSV or the TASC authors' recording CSV");
  sub.add_option("--merge", a->merge, "merge trials.csv files of shards into <out>/trials.csv");
  sub.add_option("--out", a->out,
                 "output folder (trials.csv, run.json, traces/; or replayed.csv, replay.json)");
  sub.add_option("--scene", a->scene, "open loop: the scene folder the trace was recorded in");
  sub.add_option("--method", a->method,
                 "commands replay: method to re-execute with (default: the recorded one, from "
                 "replay's trace file name)");
  sub.add_option("--format", a->format, "--trace format: auto, tasc or tasc-recording")
      ->capture_default_str();
  sub.add_option("--replay-mode", a->replay_mode,
                 "--trace: commands (re-execute the logged commands through --method) or track "
                 "(follow the logged "
                 "TCP poses under the FR3 limits)")
      ->capture_default_str();
  sub.add_option("--start", a->start,
                 "--trace start: auto (logged q1..q7 if present, else IK), logged or ik")
      ->capture_default_str();
  sub.add_option(
      "--q0", a->q0,
      "IK seed q1,...,q7 (rad) for the start configuration (default: the ready posture)");
  sub.add_option("--world-from-base", a->world_from_base,
                 "recordings: our FR3 base in the recording's world frame, x,y,z,qw,qx,qy,qz "
                 "(default: robosuite's Panda base)")
      ->capture_default_str();
  sub.add_option("--eef-from-tcp", a->eef_from_tcp,
                 "recordings: our TCP in the recording's EEF frame, x,y,z,qw,qx,qy,qz")
      ->capture_default_str();
  sub.add_option("--follow-tolerance-m", a->track.follow_tolerance_m,
                 "track: a frame is followed within this (m)")
      ->capture_default_str();
  sub.add_option("--follow-tolerance-rad", a->track.follow_tolerance_rad,
                 "track: ... and this (rad)")
      ->capture_default_str();
  sub.add_option("--users", a->users, "simulated users per task and method")->capture_default_str();
  sub.add_option("--tasks", a->tasks,
                 "tasks (comma-separated; default: every task in the dataset)");
  sub.add_option("--methods", a->methods,
                 "methods (comma-separated): teleop, tasc, tasc-minus, vosa, maxent-ioc")
      ->capture_default_str();
  a->user_model_flag =
      sub.add_option("--user-model", a->user_model,
                     "keyboard (the paper's simulation) or joystick (the real setup)")
          ->capture_default_str();
  sub.add_option("--user-profile", a->user_profile,
                 "user profile YAML (configs/users/; default: the built-in defaults = "
                 "configs/users/default.yaml); "
                 "--user-* flags given as well override it");
  sub.add_option(
      "--user-skill", a->user_skill,
      "GROUP=FACTOR: scale the profile's speed, pause or precision parameters (the skill sweep)");
  sub.add_option("--seed", a->seed, "study seed (users, grounding, grasp sampling)")
      ->capture_default_str();
  sub.add_option("--threads", a->threads,
                 "trials run in parallel (0 = all cores); outputs do not depend on it")
      ->capture_default_str();
  sub.add_option("--shard", a->shard,
                 "i/n: run only the i-th of n interleaved parts of the study; auto: the Slurm "
                 "array task's part "
                 "(SLURM_ARRAY_TASK_ID/_MIN/_COUNT, docs/cluster.md)");
  sub.add_flag("--traces", a->traces, "also write one per-tick trace per trial into <out>/traces/");
  sub.add_flag("--overwrite", a->overwrite, "replace an existing non-empty output folder");
  sub.add_option("--vlm", a->vlm,
                 "VLM provider of the methods' graphs and of TASC-minus's pair queries: oracle, "
                 "recorded (the scenes' vlm/ replies) or openai ($TASC_VLM_BASE_URL, ...)")
      ->capture_default_str();
  sub.add_option("--segmentation", a->segmentation,
                 "grounding for the methods' graph: masks or geometric")
      ->capture_default_str();
  add_prepared_cache_flags(sub, a->prepared_cache);
  sub.add_option("--limits", a->limits, "FR3 joint limit set: conservative or hardware")
      ->capture_default_str();
  add_collisions_option(sub, a->collisions);
  sub.add_option("--rate-hz", a->options.world.control_rate_hz, "command rate")
      ->capture_default_str();
  sub.add_option("--substeps", a->options.world.substeps, "differential IK steps per command")
      ->capture_default_str();
  sub.add_option("--timeout-s", a->options.timeout_s,
                 "a trial fails with 'timeout' after this long")
      ->capture_default_str();
  const auto user_flag = [&](const char* flag, double UserOptions::*field, const char* help) {
    a->user_flags.emplace_back(
        sub.add_option(flag, a->options.user.*field, help)->capture_default_str(), field);
  };
  user_flag("--user-reaction-time", &UserOptions::reaction_time_s, "s");
  user_flag("--user-wrong-key", &UserOptions::wrong_key_probability, "probability per key press");
  user_flag("--user-position-noise", &UserOptions::position_noise_m, "m (std per axis)");
  user_flag("--user-rotation-noise", &UserOptions::rotation_noise_rad, "rad (std per axis)");
  user_flag("--user-rotation-tolerance", &UserOptions::rotation_tolerance_rad,
            "rad: the user fixes orientation only beyond this");
  sub.callback([a] { run_replay(*a); });
}

}  // namespace tasc::cli
