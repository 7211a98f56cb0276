// `tasc fk`: forward kinematics of the FR3 (TCP pose in the base frame) as JSON on stdout.
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"

namespace tasc::cli {

namespace {

struct FkArgs {
  std::string q;
  std::string limits = limit_set_name(kDefaultLimitSet);
};

void run_fk(const FkArgs& args) {
  const std::vector<double> values = parse_double_list(args.q, "--q", kFr3Joints);
  const Vector7d q = Eigen::Map<const Vector7d>(values.data());
  const Fr3Model model = make_fr3_model(parse_limit_set(args.limits, "--limits"));
  Fr3Data data;
  const Pose& T = forward_kinematics(model, q, data);

  OrderedJson out;
  out["limit_set"] = limit_set_name(model.limits.set);
  out["q_rad"] = to_json_vector(q);
  out["position_m"] = to_json_vector(T.translation());
  out["rotation"] = to_json(T.linear());
  out["quaternion_wxyz"] = to_json_vector(quaternion_to_wxyz(Eigen::Quaterniond(T.linear())));
  out["within_limits"] = within_limits(model, q);
  print_data(out.dump(2) + "\n");
}

}  // namespace

void add_fk_command(CLI::App& sub) {
  auto args = std::make_shared<FkArgs>();
  sub.add_option("--q", args->q,
                 "joint angles q1,...,q7 (rad), comma-separated; use --q=... when q1 is negative")
      ->required();
  sub.add_option("--limits", args->limits, "limit set for within_limits: hardware or conservative")
      ->capture_default_str();
  sub.callback([args] { run_fk(*args); });
}

}  // namespace tasc::cli
