// User profiles and the human-like behaviours of the simulated user, with scripted robots: a
// "joint limit" that freezes the arm near the object until the hand is lifted, and assistance
// that turns the hand away from the user's goal.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "sim_fixture.hpp"
#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/sim/user_profile.hpp"

namespace tasc {
namespace {

const std::filesystem::path kSource = TASC_SOURCE_DIR;

const ReplayScene& banana_plate() {
  static const auto scene = test::make_replay_scene("banana-plate", 101);
  return *scene;
}

Eigen::Vector3d object_position(const ReplayScene& scene, const std::string& name) {
  for (const WorldObject& o : scene.objects)
    if (o.name == name) return o.world_from_object.translation();
  ADD_FAILURE() << "no object " << name;
  return Eigen::Vector3d::Zero();
}

std::string actor_of(const ReplayScene& scene) {
  return scene.truth.relations[scene.truth.required.front()].actor;
}

// ---- profiles ---------------------------------------------------------------------------------

TEST(UserProfile, DefaultYamlHoldsTheBuiltInDefaultsExactly) {
  const UserProfile p = load_user_profile(kSource / "configs/users/default.yaml");
  const UserOptions defaults;
  EXPECT_EQ(p.user.model, defaults.model);
  for (const UserParameter& q : user_parameters())
    EXPECT_EQ(user_parameter_value(p.user, q), user_parameter_value(defaults, q)) << q.name;
  // Every parameter of the table is written in the file (nothing left to a default silently).
  std::ifstream in(kSource / "configs/users/default.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const UserParameter& q : user_parameters())
    EXPECT_NE(text.find(std::string(q.name) + ":"), std::string::npos) << q.name;
  EXPECT_EQ(p.sha256.size(), 64u);
}

TEST(UserProfile, FormattedProfilesReadBackExactly) {
  UserOptions u;
  u.key_translation_step_m = 0.0123456789012345;
  u.think_pause_mean_s = 1.0 / 3.0;
  u.backoff_attempts = 5;
  u.model = UserModel::kJoystick;
  const UserProfile back =
      parse_user_profile(format_user_profile(u, "a \"quoted\" note: yes", {"header"}), "mem");
  for (const UserParameter& q : user_parameters())
    EXPECT_EQ(user_parameter_value(back.user, q), user_parameter_value(u, q)) << q.name;
  EXPECT_EQ(back.user.model, UserModel::kJoystick);
  EXPECT_EQ(back.description, "a \"quoted\" note: yes");
}

TEST(UserProfile, BadProfilesNameTheFileAndTheKey) {
  const auto message = [](const std::string& text) {
    try {
      parse_user_profile(text, "p.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  for (const auto& [text, key] : std::vector<std::pair<std::string, std::string>>{
           {"think_pause_mean: 2\n", "think_pause_mean"},
           {"wrong_key_probability: 1.5\n", "wrong_key_probability"},
           {"key_translation_step_m: 0\n", "key_translation_step_m"},
           {"hold_mean_s: fast\n", "hold_mean_s"},
           {"backoff_attempts: 2.5\n", "backoff_attempts"},
           {"model: mouse\n", "model"},
           {"stuck_time_s: [1, 2]\n", "stuck_time_s"}}) {
    const std::string m = message(text);
    EXPECT_NE(m.find("p.yaml"), std::string::npos) << text << ": " << m;
    EXPECT_NE(m.find(key), std::string::npos) << text << ": " << m;
  }
  EXPECT_THROW(load_user_profile("/nonexistent/profile.yaml"), InputError);
}

// UserOptions::validate and the profile reader apply the same table: each parameter at its
// bounds is accepted, just past them refused by both, naming the parameter.
TEST(UserProfile, ValidateAndProfilesShareOneRangePerParameter) {
  EXPECT_NO_THROW(UserOptions{}.validate());
  for (const UserParameter& q : user_parameters()) {
    const double past_max = q.max + std::max(1.0, std::abs(q.max));
    const double at_or_past_min = q.min_exclusive ? q.min : q.min - 1.0;
    for (const double bad : {past_max, at_or_past_min}) {
      UserOptions u;
      if (q.real)
        u.*q.real = bad;
      else
        u.*q.integer = static_cast<int>(bad);
      try {
        u.validate();
        ADD_FAILURE() << q.name << " = " << bad << " passed validate";
      } catch (const InputError& e) {
        EXPECT_EQ(e.field(), q.name);
      }
      EXPECT_THROW(parse_user_profile(std::string(q.name) + ": " + std::to_string(bad) + "\n", "p"),
                   InputError)
          << q.name;
    }
    UserOptions u;
    if (q.real)
      u.*q.real = q.max;
    else
      u.*q.integer = static_cast<int>(q.max);
    EXPECT_NO_THROW(u.validate()) << q.name;
  }
  // The hinged-front parameters are settable from a profile (they were validate-only).
  EXPECT_DOUBLE_EQ(parse_user_profile("open_angle_rad: 1.2\n", "p").user.open_angle_rad, 1.2);
}

TEST(UserProfile, SkillSweepScalesOnlyItsGroup) {
  const UserOptions u;
  const UserOptions fast = scale_user_skill(u, SkillGroup::kSpeed, 2.0);
  EXPECT_DOUBLE_EQ(fast.key_translation_step_m, 0.01);
  EXPECT_DOUBLE_EQ(fast.joystick_linear_mps, 0.2);
  EXPECT_DOUBLE_EQ(fast.reaction_time_s, u.reaction_time_s);
  const UserOptions sloppy = scale_user_skill(u, SkillGroup::kPrecision, 2.0);
  EXPECT_DOUBLE_EQ(sloppy.position_noise_m, 0.004);
  EXPECT_DOUBLE_EQ(sloppy.key_translation_step_m, u.key_translation_step_m);
  EXPECT_FALSE(skill_group_from_string("luck").has_value());
  EXPECT_EQ(skill_group_from_string("pause"), SkillGroup::kPause);
}

// ---- scripted robots --------------------------------------------------------------------------

// What teleop does with a tick: the user's twist, unassisted. The scripted robots below start
// from it and add their one disturbance.
MethodOutput pass_through(const MethodInput& in) {
  MethodOutput out;
  out.mode = AssistMode::kTeleop;
  out.twist << in.user_lin_mps, in.user_rot_radps;
  return out;
}

// Follows the user's command, except that the arm freezes (as at a joint bound, every joint
// command cut) when a command would bring the hand closer than `wall_m` to `object`; the bound is
// gone once the hand has been lifted 5 cm above where it first stopped (another arm posture).
class JointLimitRobot : public AssistMethod {
 public:
  JointLimitRobot(Eigen::Vector3d object, double wall_m)
      : object_(std::move(object)), wall_m_(wall_m) {}
  const std::string& name() const override { return name_; }
  void start(const Pose&) override {}
  MethodOutput step(const MethodInput& in) override {
    MethodOutput out = pass_through(in);
    const Eigen::Vector3d p = in.world_from_tcp.translation();
    if (active_ && hit_z_ && p.z() > *hit_z_ + 0.05) {
      active_ = false;
      lifted = true;
    }
    const Eigen::Vector3d to_object = object_ - p;
    if (active_ && to_object.norm() < wall_m_ && in.user_lin_mps.dot(to_object) > 0.0) {
      if (!hit_z_) hit_z_ = p.z();
      out.twist.setZero();
      ++blocked_ticks;
    }
    out.assist = out.twist - (Vector6d() << in.user_lin_mps, in.user_rot_radps).finished();
    out.assisted = out.assist.norm() > 0.0;
    return out;
  }
  bool lifted = false;
  int blocked_ticks = 0;

 private:
  std::string name_ = "joint-limit";
  Eigen::Vector3d object_;
  double wall_m_;
  bool active_ = true;
  std::optional<double> hit_z_;
};

TEST(UserBehaviour, BackOffEndsAStuckTrialInARegraspNotATimeout) {
  const ReplayScene& s = banana_plate();
  ReplayOptions o;
  o.timeout_s = 60.0;
  const Eigen::Vector3d banana = object_position(s, actor_of(s));
  const TrialSpec spec{"banana-plate", MethodId::kTeleop, s.id, 7};

  // Without back-off the user presses against the bound until the timeout (the arm is frozen:
  // nothing is commanded, so the world's deadlock clock does not even run).
  JointLimitRobot stuck(banana, 0.14);
  const TrialResult without = run_closed_loop_trial(s, spec, o, false, stuck);
  EXPECT_FALSE(without.success);
  EXPECT_EQ(without.failure, TrialFailure::kTimeout);
  EXPECT_FALSE(stuck.lifted);
  EXPECT_GT(stuck.blocked_ticks, 100);

  o.user.stuck_time_s = 0.6;
  JointLimitRobot limit(banana, 0.14);
  const TrialResult with = run_closed_loop_trial(s, spec, o, true, limit);
  EXPECT_TRUE(limit.lifted);  // it backed off, lifting the hand out of the blocked posture
  EXPECT_TRUE(with.success) << to_string(with.failure);  // regrasped and finished
  EXPECT_NE(with.failure, TrialFailure::kTimeout);
  // The back-off: once stuck, no command toward the object until the hand is lifted, and the
  // lift happens within a few seconds of the first blocked command (not at the timeout).
  double first_block_s = -1.0, lift_s = -1.0;
  std::optional<double> hit_z;
  for (const TraceTick& t : with.trace.ticks) {
    const bool blocked = t.assisted && t.user_lin_mps.norm() > 0.0;
    if (blocked && first_block_s < 0.0) {
      first_block_s = t.t_s;
      hit_z = t.eef_p_world.z();
    }
    if (hit_z && lift_s < 0.0 && t.eef_p_world.z() > *hit_z + 0.05) lift_s = t.t_s;
  }
  ASSERT_GE(first_block_s, 0.0);
  ASSERT_GE(lift_s, 0.0);
  EXPECT_LT(lift_s - first_block_s, 10.0);
}

// Follows the user, adding a turn about the world vertical at `rate_radps` on every tick with
// user input once the open hand is within 15 cm of `object`, for `ticks` such ticks (assistance
// aligning the hand with another object's grasp while the user approaches its own). At 2 rad/s
// it out-turns a rotation key (0.075 rad per 0.05 s tick), so the error grows while the user
// presses.
class WrongTurnRobot : public AssistMethod {
 public:
  WrongTurnRobot(Eigen::Vector3d object, double rate_radps, int ticks)
      : object_(std::move(object)), rate_(rate_radps), left_(ticks) {}
  const std::string& name() const override { return name_; }
  void start(const Pose&) override {}
  MethodOutput step(const MethodInput& in) override {
    MethodOutput out = pass_through(in);
    closed_ = (closed_ || in.close_command) && !in.open_command;
    const bool input = in.user_lin_mps.norm() > 0.0 || in.user_rot_radps.norm() > 0.0;
    const bool near = (in.world_from_tcp.translation() - object_).norm() < 0.15;
    if (input && near && !closed_ && left_ > 0) {
      out.twist[5] += rate_;
      --left_;
    }
    out.assist = out.twist - (Vector6d() << in.user_lin_mps, in.user_rot_radps).finished();
    out.assisted = out.assist.norm() > 0.0;
    return out;
  }

 private:
  std::string name_ = "wrong-turn";
  Eigen::Vector3d object_;
  double rate_;
  int left_;
  bool closed_ = false;
};

// Ticks on which the user turns against the robot's added turn, and the first such tick.
struct Fight {
  int against = 0;
  double first_turn_s = -1.0, first_counter_s = -1.0;
};
Fight fight_in(const Trace& trace) {
  Fight f;
  for (const TraceTick& t : trace.ticks) {
    if (f.first_turn_s < 0.0 && t.assist[5] > 0.0) f.first_turn_s = t.t_s;
    if (t.assist[5] > 0.0 && t.user_rot_radps.z() < 0.0) {
      ++f.against;
      if (f.first_counter_s < 0.0) f.first_counter_s = t.t_s;
    }
  }
  return f;
}

TEST(UserBehaviour, CounterRotationAgainstWrongAssistanceCostsMoreInputsThanNoAssistance) {
  const ReplayScene& s = banana_plate();
  const Eigen::Vector3d banana = object_position(s, actor_of(s));
  ReplayOptions o;
  o.timeout_s = 90.0;
  const ReplayOptions original = o;  // the original fight rule: stop turning at once
  o.user.counter_rotation_s = 1.0;
  for (std::uint64_t seed : {3u, 4u, 5u}) {
    const TrialSpec spec{"banana-plate", MethodId::kTeleop, s.id, seed};
    const TrialResult none = run_closed_loop_trial(s, spec, o, false);
    WrongTurnRobot robot(banana, 2.0, 60), robot2(banana, 2.0, 60);
    const TrialResult wrong = run_closed_loop_trial(s, spec, o, true, robot);
    const TrialResult wrong_original = run_closed_loop_trial(s, spec, original, true, robot2);
    ASSERT_TRUE(none.success) << to_string(none.failure);
    ASSERT_TRUE(wrong.success) << to_string(wrong.failure);
    EXPECT_GT(wrong.inputs, none.inputs) << "seed " << seed;  // fighting the robot costs inputs
    // The user presses against the robot, no sooner than its reaction time after the robot began
    // to turn, and more often than a user that stops turning at once.
    const Fight f = fight_in(wrong.trace), g = fight_in(wrong_original.trace);
    ASSERT_GE(f.first_turn_s, 0.0);
    ASSERT_GE(f.first_counter_s, 0.0) << "seed " << seed << ": never pressed against the robot";
    EXPECT_GE(f.first_counter_s - f.first_turn_s, o.user.reaction_time_s - 1e-9);
    EXPECT_GT(f.against, g.against) << "seed " << seed;
  }
}

// ---- behaviours seen in the trace -------------------------------------------------------------

TEST(UserBehaviour, HoldsAndThinkPausesShowTheirDrawnDurations) {
  const ReplayScene& s = banana_plate();
  ReplayOptions o;
  o.user.hold_mean_s = 0.5;
  o.user.think_pause_mean_s = 2.0;
  o.user.think_pause_probability = 0.3;
  o.timeout_s = 200.0;
  // Idle gaps between inputs: exactly the reaction time (3 ticks) or a think pause; runs of one
  // held key: at least two ticks, with a mean near hold_mean_s (a lognormal of that mean).
  std::map<std::size_t, std::size_t> gaps;
  double hold_sum = 0.0, holds = 0.0;
  for (std::uint64_t seed = 10; seed < 16; ++seed) {
    const TrialResult r =
        run_closed_loop_trial(s, {"banana-plate", MethodId::kTeleop, s.id, seed}, o, true);
    std::size_t gap = 0, run = 0;
    std::string key;
    bool started = false;
    for (const TraceTick& t : r.trace.ticks) {
      const std::string k = t.events.size() == 1 && t.events[0] != "key_gripper" ? t.events[0] : "";
      if (!k.empty() && k == key)
        ++run;
      else {
        if (run >= 2) hold_sum += static_cast<double>(run), holds += 1.0;
        run = k.empty() ? 0 : 1;
        key = k;
      }
      if (t.has_user_input()) {
        if (started && gap > 0) ++gaps[gap];
        gap = 0;
        started = true;
      } else if (started) {
        ++gap;
      }
    }
  }
  ASSERT_GT(holds, 50.0);
  EXPECT_NEAR(hold_sum / holds * 0.05, 0.5, 0.06);
  std::size_t longs = 0, total = 0;
  for (const auto& [g, c] : gaps) {
    total += c;
    longs += g > 5 ? c : 0;
  }
  EXPECT_GT(gaps[3], total / 3);  // the look after a release
  EXPECT_GT(longs, total / 10);   // think pauses
}

}  // namespace
}  // namespace tasc
