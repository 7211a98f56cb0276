#include "tasc/sim/user_profile.hpp"

#include <openssl/evp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/text.hpp"

namespace tasc {
namespace {

using U = UserOptions;

UserParameter real(const char* name, double U::*m, double lo, double hi, bool lo_open,
                   SkillGroup skill = SkillGroup::kNone) {
  UserParameter p;
  p.name = name;
  p.real = m;
  p.min = lo;
  p.max = hi;
  p.min_exclusive = lo_open;
  p.skill = skill;
  return p;
}

std::string yaml_where(const YAML::Mark& m) {
  return m.line >= 0 ? "line " + std::to_string(m.line + 1) : "document";
}

}  // namespace

const std::vector<UserParameter>& user_parameters() {
  static const std::vector<UserParameter> table = [] {
    const bool open = true, closed = false;
    constexpr SkillGroup speed = SkillGroup::kSpeed, pause = SkillGroup::kPause,
                         precision = SkillGroup::kPrecision;
    std::vector<UserParameter> t = {
        real("key_translation_step_m", &U::key_translation_step_m, 0.0, 0.05, open, speed),
        real("key_rotation_step_rad", &U::key_rotation_step_rad, 0.0, 0.5, open, speed),
        real("wrong_key_probability", &U::wrong_key_probability, 0.0, 1.0, closed, precision),
        real("tap_distance_m", &U::tap_distance_m, 0.0, 0.5, closed),
        real("joystick_linear_mps", &U::joystick_linear_mps, 0.0, 1.0, open, speed),
        real("joystick_angular_radps", &U::joystick_angular_radps, 0.0, 2.5, open, speed),
        real("joystick_slow_distance_m", &U::joystick_slow_distance_m, 0.0, 0.5, open),
        real("joystick_slow_angle_rad", &U::joystick_slow_angle_rad, 0.0, kPi, open),
        real("reaction_time_s", &U::reaction_time_s, 0.0, 2.0, closed, pause),
        real("position_tolerance_m", &U::position_tolerance_m, 0.0, 0.05, open),
        real("waypoint_tolerance_m", &U::waypoint_tolerance_m, 0.0, 0.1, open),
        real("rotation_tolerance_rad", &U::rotation_tolerance_rad, 0.0, 1.0, open),
        real("grasp_rotation_tolerance_rad", &U::grasp_rotation_tolerance_rad, 0.0, 1.0, open),
        real("orientation_distance_m", &U::orientation_distance_m, 0.0, 1.0, open),
        real("carry_orientation_distance_m", &U::carry_orientation_distance_m, 0.0, 1.0, open),
        real("position_noise_m", &U::position_noise_m, 0.0, 0.05, closed, precision),
        real("rotation_noise_rad", &U::rotation_noise_rad, 0.0, 0.5, closed, precision),
        real("pregrasp_distance_m", &U::pregrasp_distance_m, 0.0, 0.3, closed),
        real("approach_height_m", &U::approach_height_m, 0.0, 0.3, closed),
        real("place_clearance_m", &U::place_clearance_m, 0.0, 0.1, closed),
        real("insert_depth_m", &U::insert_depth_m, 0.0, 0.2, closed),
        real("comfortable_reach_m", &U::comfortable_reach_m, 0.0, 1.2, open),
        real("reach_weight_per_m", &U::reach_weight_per_m, 0.0, 1000.0, closed),
        real("wrist_weight_rad", &U::wrist_weight_rad, 0.0, 100.0, closed),
        real("fight_margin_rad", &U::fight_margin_rad, 0.0, 1.0, closed),
        real("fight_pause_s", &U::fight_pause_s, 0.0, 30.0, closed, pause),
        real("hold_mean_s", &U::hold_mean_s, 0.0, 10.0, closed),
        real("hold_sigma", &U::hold_sigma, 0.0, 3.0, open),
        real("think_pause_mean_s", &U::think_pause_mean_s, 0.0, 60.0, closed, pause),
        real("think_pause_sigma", &U::think_pause_sigma, 0.0, 3.0, open),
        real("think_pause_probability", &U::think_pause_probability, 0.0, 1.0, closed),
        real("counter_rotation_s", &U::counter_rotation_s, 0.0, 10.0, closed),
        real("stuck_time_s", &U::stuck_time_s, 0.0, 10.0, closed),
        real("backoff_distance_m", &U::backoff_distance_m, 0.0, 0.5, open),
        real("open_angle_rad", &U::open_angle_rad, 0.0, kPi, open),
        real("pull_step_rad", &U::pull_step_rad, 0.0, 1.0, open),
    };
    UserParameter attempts;
    attempts.name = "backoff_attempts";
    attempts.integer = &U::backoff_attempts;
    attempts.min = 0;
    attempts.max = 20;
    t.push_back(attempts);
    return t;
  }();
  return table;
}

const UserParameter* find_user_parameter(const std::string& name) {
  for (const UserParameter& p : user_parameters())
    if (name == p.name) return &p;
  return nullptr;
}

double user_parameter_value(const UserOptions& u, const UserParameter& p) {
  return p.real ? u.*p.real : static_cast<double>(u.*p.integer);
}

std::string user_parameter_violation(const UserParameter& p, double value) {
  const bool below = p.min_exclusive ? !(value > p.min) : !(value >= p.min);
  if (!std::isfinite(value) || below || !(value <= p.max))
    return format_double(value) + " is out of range " + (p.min_exclusive ? "(" : "[") +
           format_double(p.min) + ", " + format_double(p.max) + "]";
  if (p.integer && value != std::floor(value)) return format_double(value) + " is not an integer";
  return "";
}

void set_user_parameter(UserOptions& u, const UserParameter& p, double value,
                        const std::string& source) {
  const std::string violation = user_parameter_violation(p, value);
  if (!violation.empty()) throw InputError(source, p.name, violation);
  if (p.integer) {
    u.*p.integer = static_cast<int>(value);
  } else {
    u.*p.real = value;
  }
}

UserProfile parse_user_profile(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, yaml_where(e.mark), "not valid YAML: " + e.msg);
  }
  if (!root.IsMap())
    throw InputError(source, "document", "a user profile is a map of parameter: value");
  UserProfile out;
  out.source = source;
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    const YAML::Node& v = kv.second;
    if (!v.IsScalar())
      throw InputError(source, key, "expected a single value (" + yaml_where(v.Mark()) + ")");
    if (key == "model") {
      const std::optional<UserModel> model = user_model_from_string(v.Scalar());
      if (!model)
        throw InputError(source, key,
                         "expected " + names_of(kUserModelNames) + "; got '" + v.Scalar() + "'");
      out.user.model = *model;
      continue;
    }
    if (key == "description") {
      out.description = v.Scalar();
      continue;
    }
    const UserParameter* p = find_user_parameter(key);
    if (!p)
      throw InputError(
          source, key,
          "unknown key (" + yaml_where(kv.first.Mark()) + "; docs/replay.md lists the parameters)");
    const std::optional<double> value = parse_double(v.Scalar());
    if (!value) throw InputError(source, key, "expected a number; got '" + v.Scalar() + "'");
    set_user_parameter(out.user, *p, *value, source);
  }
  return out;
}

UserProfile load_user_profile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError(file.string(), "file", "cannot read the user profile (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  UserProfile p = parse_user_profile(text.str(), file.string());
  p.sha256 = sha256_hex(text.str());
  return p;
}

std::string format_user_profile(const UserOptions& user, const std::string& description,
                                const std::vector<std::string>& header) {
  std::ostringstream os;
  for (const std::string& h : header) os << "# " << h << "\n";
  os << "model: " << to_string(user.model) << "\n";
  if (!description.empty()) {
    YAML::Emitter e;
    e << YAML::DoubleQuoted << description;
    os << "description: " << e.c_str() << "\n";
  }
  for (const UserParameter& p : user_parameters())
    os << p.name << ": " << format_double(user_parameter_value(user, p)) << "\n";
  return os.str();
}

std::string sha256_hex(const std::string& bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &size, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("sha256: OpenSSL EVP_Digest failed");
  return hex_lower(digest, size);
}

UserOptions scale_user_skill(const UserOptions& user, SkillGroup group, double factor) {
  UserOptions out = user;
  for (const UserParameter& p : user_parameters()) {
    if (group == SkillGroup::kNone || group != p.skill || !p.real) continue;
    out.*p.real = std::clamp(out.*p.real * factor, p.min, p.max);
  }
  return out;
}

}  // namespace tasc
