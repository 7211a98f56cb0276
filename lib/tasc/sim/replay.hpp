#pragma once
// The replay engine (issue 6): closed-loop trials of a simulated user with a method in the
// kinematic world and the study plan with shards (replays of a log: log_replay.hpp).
// docs/replay.md has the definitions of every trials.csv column.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/assist/method.hpp"
#include "tasc/graph/graph_builder.hpp"
#include "tasc/sim/grasp_evidence.hpp"
#include "tasc/sim/input_counts.hpp"
#include "tasc/sim/pair_queries.hpp"
#include "tasc/sim/task_check.hpp"
#include "tasc/sim/user_model.hpp"
#include "tasc/sim/world.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {

class PreparedSceneCache;

// Everything a trial on one scene needs, built once and shared read-only by all its trials.
struct ReplayScene {
  std::string id;
  SceneTruth truth;
  std::vector<WorldObject> objects;          // the physical world (ground truth)
  InteractionGraph graph;                    // what the methods know (perceived)
  MethodContext context;                     // points into `graph`: keep ReplayScene where it is
  std::vector<std::string> node_for_object;  // per truth object: matched node id or ""
  std::shared_ptr<VlmProvider> vlm;          // built the graph; answers TASC-minus's pair queries
  std::unique_ptr<VlmPairQueries> pairs;     // context.pairs points here
  std::vector<NodeGraspEvidence> grasp_evidence;  // per node: candidates vs the world's attach rule
  ReplayScene() = default;
  ReplayScene(const ReplayScene&) = delete;
  ReplayScene& operator=(const ReplayScene&) = delete;
};

struct SceneSetupOptions {
  GraphBuildOptions graph;  // grounding (default: the scene's masks) for the graph
  std::size_t grasps_per_node = kDefaultGraspSubsetSize;  // farthest point subset (+ jaw flips)
  int antipodal_attempts = 2000;
  int box_grasps = 3;            // fallback top-down grasps when the sampler finds < 2
  int rim_pinches = 8;           // ... and rim pinches around a round outline when neither fits
  double match_radius_m = 0.05;  // nodes to true objects
  std::uint64_t seed = 0;
};
// Builds the graph with `vlm` (oracle for studies), then per node grasp candidates: the antipodal
// sampler on the node's points, else top-down box grasps, else rim / edge pinches (a node with
// none is not graspable; the reason is logged). The scene keeps `vlm` for TASC-minus's pair
// queries. InputError when the scene has no ground truth. With a cache (prepared_cache.hpp), the
// graph and the grasp candidates are read from it when a valid entry of the scene's key is there,
// and stored into it when not (never for a live VLM); the result is the same either way.
std::unique_ptr<ReplayScene> prepare_replay_scene(const Scene& scene,
                                                  std::shared_ptr<VlmProvider> vlm,
                                                  const SceneSetupOptions& options,
                                                  const PreparedSceneCache* cache = nullptr);
// Summed over nodes: candidates, and those the world's attach rule rejects (run.json).
std::size_t grasp_candidate_count(const ReplayScene& scene);
std::size_t world_rejected_candidate_count(const ReplayScene& scene);

// Top-down grasps from a node's box: approach straight down, jaws closing along the in-plane
// minor axis (axis 1), `count` TCPs at the centre height spread over the middle half of axis 0.
// Empty when the object is wider than the Franka Hand opens (kFrankaHandMaxOpening_m).
std::vector<GraspCandidate> box_grasps(const GraphNode& node, int count);

struct ReplayOptions {
  WorldOptions world;
  MethodOptions method;
  UserOptions user;
  TaskCheckOptions check;
  double timeout_s = 120.0;
  int max_failed_grasps = 3;
};

struct TrialSpec {
  std::string task;  // scene truth task, e.g. "marker-mug"
  MethodId method = MethodId::kTeleop;
  std::string scene;  // scene id
  std::uint64_t seed = 0;
};

struct TrialResult {
  TrialSpec spec;
  UserModel user_model = UserModel::kKeyboard;
  bool success = false;
  TrialFailure failure = TrialFailure::kNone;
  double completion_time_s = 0.0;
  double path_length_m = 0.0;
  std::size_t inputs = 0;           // ticks with any user input (key, stick or gripper)
  std::size_t rotation_inputs = 0;  // ticks with a user rotation command
  std::size_t presses = 0;          // key-down transitions (input_counts.hpp)
  std::size_t rotation_presses = 0;
  // Up to and including the tick on which the world first attached the task's actor ("before the
  // grasp"); the whole trial when it never did (then time_to_grasp_s is empty).
  std::optional<double> time_to_grasp_s;
  InputCounts to_grasp;
  double assisted_fraction = 0.0;       // ticks on which the method changed the command / ticks
  std::optional<double> goal_accuracy;  // belief-update ticks whose argmax was the true goal
  Trace trace;                          // per tick, when asked for
};

// One closed-loop trial. Deterministic in (scene, spec, options). Throws std::logic_error from
// the limit guard if a joint command ever leaves the limits (a bug).
TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec,
                                  const ReplayOptions& options, bool keep_trace);
// The same with a given robot (scripted ones in tests); spec.method only names the trial.
TrialResult run_closed_loop_trial(const ReplayScene& scene, const TrialSpec& spec,
                                  const ReplayOptions& options, bool keep_trace,
                                  AssistMethod& method);

// Open-loop re-execution of a logged trace and pose tracking: log_replay.hpp.

// Most simulated users per task and method (a bound on the plan's size: docs/formats.md "Limits").
inline constexpr int kMaxUsersPerCell = 100000;

struct StudySpec {
  std::vector<std::string> tasks;  // empty: every task of the scenes
  std::vector<MethodId> methods;
  int users = 10;  // per task and method
  std::uint64_t seed = 0;
};
// UsageError for a user count outside 1..kMaxUsersPerCell or no method.
void validate_study_spec(const StudySpec& spec);
// User k (0-based) of a task runs on the task's scenes in turn (k mod count, scenes sorted by id)
// with seed = study seed * 1000003 + k, the same for every method (paired comparisons).
// Sorted by (task, method, scene, seed). UsageError for a task with no scene.
std::vector<TrialSpec> plan_study(const std::vector<const ReplayScene*>& scenes,
                                  const StudySpec& spec);
// Shard i of n (1-based, "--shard i/n"): the trials whose index in the plan is = i - 1 mod n.
std::vector<TrialSpec> shard_of(const std::vector<TrialSpec>& plan, int index, int count);
// Parses "i/n" (1 <= i <= n). UsageError("--shard") otherwise.
std::pair<int, int> parse_shard(const std::string& text);
// "auto": the shard of a Slurm array task, i = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN + 1 of
// n = SLURM_ARRAY_TASK_COUNT (docs/cluster.md); UsageError("--shard") naming the variable when
// one is unset or not an integer, or when the array is sparse (i > n). Else parse_shard(text).
std::pair<int, int> resolve_shard(const std::string& text);

// trials.csv (docs/replay.md, columns: core/formats.hpp); rows sorted by (task, method, scene,
// seed, user_model).
std::string format_trials_csv(std::vector<TrialResult> results);
// Merges trials.csv files (shards): checks the header, rejects a trial that appears twice
// (InputError naming both files), and returns the merged text in the canonical order.
std::string merge_trials_csv(const std::vector<std::filesystem::path>& files);

}  // namespace tasc
