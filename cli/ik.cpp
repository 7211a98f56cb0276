// `tasc ik`: full-pose inverse kinematics of the FR3 within the joint limits, as JSON on stdout.
// An unreachable pose is a normal result (exit 0, "reachable": false).
#include <cstdint>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/inverse_kinematics.hpp"

namespace tasc::cli {

namespace {

struct IkArgs {
  std::string position;
  std::string quaternion;
  std::string seed_q;
  std::string limits = limit_set_name(kDefaultLimitSet);
  std::uint64_t seed = InverseKinematicsOptions{}.random_seed;
  int max_seeds = InverseKinematicsOptions{}.max_seeds;
};

void run_ik(const IkArgs& args) {
  const std::vector<double> p = parse_double_list(args.position, "--position", 3);
  const std::vector<double> w = parse_double_list(args.quaternion, "--quaternion", 4);
  const Eigen::Vector4d wxyz(w[0], w[1], w[2], w[3]);
  const double norm = wxyz.norm();
  if (!(norm > 1e-9) || !std::isfinite(norm)) {
    throw UsageError("--quaternion",
                     "quaternion w,x,y,z has (near) zero norm; expected a rotation");
  }
  const Fr3Model model = make_fr3_model(parse_limit_set(args.limits, "--limits"));
  Vector7d seed_q = model.q_home_rad;
  if (!args.seed_q.empty()) {
    const std::vector<double> s = parse_double_list(args.seed_q, "--seed-q", kFr3Joints);
    seed_q = Eigen::Map<const Vector7d>(s.data());
  }
  if (args.max_seeds < 1) throw UsageError("--max-seeds", "expected at least 1");
  InverseKinematicsOptions options;
  options.random_seed = args.seed;
  options.max_seeds = args.max_seeds;
  // quaternion_from_wxyz normalises: a non-unit quaternion means the same rotation.
  const Pose target = make_pose(quaternion_from_wxyz(wxyz), Eigen::Vector3d(p[0], p[1], p[2]));
  const InverseKinematicsResult r = solve_inverse_kinematics(model, target, seed_q, options);

  OrderedJson out;
  out["reachable"] = r.reachable;
  out["q"] = to_json_vector(r.q_rad);
  out["position_error_m"] = r.position_error_m;
  out["rotation_error_rad"] = r.rotation_error_rad;
  out["limit_set"] = limit_set_name(model.limits.set);
  out["seeds_tried"] = r.seeds_tried;
  out["iterations"] = r.iterations;
  out["termination"] = r.termination;
  out["seed"] = args.seed;
  out["position_tolerance_m"] = options.position_tolerance_m;
  out["rotation_tolerance_rad"] = options.rotation_tolerance_rad;
  print_data(out.dump(2) + "\n");
}

}  // namespace

void add_ik_command(CLI::App& sub) {
  auto args = std::make_shared<IkArgs>();
  sub.add_option("--position", args->position, "target TCP position x,y,z (m) in the base frame")
      ->required();
  sub.add_option("--quaternion", args->quaternion,
                 "target TCP orientation as quaternion w,x,y,z (normalised here; zero norm is an "
                 "error)")
      ->required();
  sub.add_option("--seed-q", args->seed_q,
                 "initial guess q1,...,q7 (rad); default: the home configuration");
  sub.add_option("--limits", args->limits, "joint-limit set: hardware or conservative")
      ->capture_default_str();
  sub.add_option("--seed", args->seed, "random seed for the extra restarts")->capture_default_str();
  sub.add_option("--max-seeds", args->max_seeds, "number of starting points tried at most")
      ->capture_default_str();
  sub.callback([args] { run_ik(*args); });
}

}  // namespace tasc::cli
