// The export's topic map: YAML in (yaml-cpp), the effective map out (docs/formats.md, "ROS 2
// bags").
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "tasc/bag/bag_export.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"

namespace tasc {

const char* to_string(CommandSource s) {
  switch (s) {
    case CommandSource::kAuto:
      return "auto";
    case CommandSource::kTwist:
      return "twist";
    case CommandSource::kJoy:
      return "joy";
  }
  return "auto";
}
CommandSource parse_command_source(const std::string& text, const std::string& source,
                                   const std::string& field) {
  for (CommandSource s : {CommandSource::kAuto, CommandSource::kTwist, CommandSource::kJoy})
    if (text == to_string(s)) return s;
  throw InputError(source, field, "'" + text + "' (expected auto, twist or joy)");
}

const char* to_string(TcpSource s) { return s == TcpSource::kFk ? "fk" : "tf"; }
TcpSource parse_tcp_source(const std::string& text, const std::string& source,
                           const std::string& field) {
  for (TcpSource s : {TcpSource::kFk, TcpSource::kTf})
    if (text == to_string(s)) return s;
  throw InputError(source, field, "'" + text + "' (expected fk or tf)");
}

namespace {

std::string where(const std::string& key, const YAML::Node& n) {
  return key + " (line " + std::to_string(n.Mark().line + 1) + ")";
}

template <typename T>
T scalar(const YAML::Node& n, const std::string& key, const std::string& src,
         const char* expected) {
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(src, where(key, n), std::string("expected ") + expected);
  }
}

double positive(const YAML::Node& n, const std::string& key, const std::string& src) {
  const double v = scalar<double>(n, key, src, "a number");
  if (!std::isfinite(v) || v <= 0.0)
    throw InputError(src, where(key, n), "expected a finite number > 0");
  return v;
}

template <typename T, std::size_t N>
std::array<T, N> fixed_list(const YAML::Node& n, const std::string& key, const std::string& src,
                            const char* expected) {
  if (!n.IsSequence() || n.size() != N)
    throw InputError(src, where(key, n),
                     "expected a list of " + std::to_string(N) + " " + expected);
  std::array<T, N> out{};
  for (std::size_t k = 0; k < N; ++k)
    out[k] = scalar<T>(n[k], key + "[" + std::to_string(k) + "]", src, expected);
  return out;
}

void read_joy(const YAML::Node& j, JoyMapping& m, const std::string& src) {
  if (!j.IsMap()) throw InputError(src, where("joy_mapping", j), "expected a mapping");
  for (const auto& kv : j) {
    const std::string key = "joy_mapping." + kv.first.as<std::string>();
    const std::string k = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (k == "axis") {
      m.axis = fixed_list<int, 6>(v, key, src, "axis indices (-1 = none)");
      for (int a : m.axis)
        if (a < -1) throw InputError(src, where(key, v), "axis indices are >= -1");
    } else if (k == "sign") {
      m.sign = fixed_list<double, 6>(v, key, src, "numbers");
      for (double s : m.sign)
        if (!std::isfinite(s)) throw InputError(src, where(key, v), "signs must be finite");
    } else if (k == "linear_scale_mps")
      m.linear_scale_mps = positive(v, key, src);
    else if (k == "angular_scale_radps")
      m.angular_scale_radps = positive(v, key, src);
    else if (k == "close_button")
      m.close_button = scalar<int>(v, key, src, "a button index (-1 = none)");
    else if (k == "open_button")
      m.open_button = scalar<int>(v, key, src, "a button index (-1 = none)");
    else
      throw InputError(src, where(key, kv.first),
                       "unknown key (axis, sign, linear_scale_mps, angular_scale_radps, "
                       "close_button, open_button)");
  }
}

}  // namespace

TopicMap read_topic_map(const std::filesystem::path& path) {
  const std::string src = path.string();
  YAML::Node root;
  try {
    root = YAML::Load(read_text_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError(src, "line " + std::to_string(e.mark.line + 1), "not valid YAML: " + e.msg);
  }
  TopicMap m;
  if (root.IsNull()) return m;
  if (!root.IsMap()) throw InputError(src, "", "expected a mapping of topic map keys");
  for (const auto& kv : root) {
    const std::string k = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    auto text = [&] { return scalar<std::string>(v, k, src, "a string"); };
    if (k == "color")
      m.color = text();
    else if (k == "depth")
      m.depth = text();
    else if (k == "camera_info")
      m.camera_info = text();
    else if (k == "joint_states")
      m.joint_states = text();
    else if (k == "joy")
      m.joy = text();
    else if (k == "twist")
      m.twist = text();
    else if (k == "tf")
      m.tf = text();
    else if (k == "tf_static")
      m.tf_static = text();
    else if (k == "base_frame")
      m.base_frame = text();
    else if (k == "tcp_frame")
      m.tcp_frame = text();
    else if (k == "joint_names") {
      const auto names = fixed_list<std::string, 7>(v, k, src, "joint names");
      m.joint_names.assign(names.begin(), names.end());
    } else if (k == "command")
      m.command = parse_command_source(text(), src, where(k, v));
    else if (k == "tcp_pose")
      m.tcp_pose = parse_tcp_source(text(), src, where(k, v));
    else if (k == "command_timeout_s")
      m.command_timeout_s = positive(v, k, src);
    else if (k == "depth_scale_16u")
      m.depth_scale_16u = positive(v, k, src);
    else if (k == "depth_scale_32f")
      m.depth_scale_32f = positive(v, k, src);
    else if (k == "joy_mapping")
      read_joy(v, m.joy_mapping, src);
    else
      throw InputError(src, where(k, kv.first),
                       "unknown key (see docs/formats.md, \"ROS 2 bags\")");
  }
  return m;
}

std::string topic_map_yaml(const TopicMap& m) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "color" << YAML::Value << m.color;
  out << YAML::Key << "depth" << YAML::Value << m.depth;
  out << YAML::Key << "camera_info" << YAML::Value << m.camera_info;
  out << YAML::Key << "joint_states" << YAML::Value << m.joint_states;
  out << YAML::Key << "joy" << YAML::Value << m.joy;
  out << YAML::Key << "twist" << YAML::Value << m.twist;
  out << YAML::Key << "tf" << YAML::Value << m.tf;
  out << YAML::Key << "tf_static" << YAML::Value << m.tf_static;
  out << YAML::Key << "base_frame" << YAML::Value << m.base_frame;
  out << YAML::Key << "tcp_frame" << YAML::Value << m.tcp_frame;
  out << YAML::Key << "joint_names" << YAML::Value << YAML::Flow << m.joint_names;
  out << YAML::Key << "command" << YAML::Value << to_string(m.command);
  out << YAML::Key << "tcp_pose" << YAML::Value << to_string(m.tcp_pose);
  out << YAML::Key << "command_timeout_s" << YAML::Value << m.command_timeout_s;
  out << YAML::Key << "depth_scale_16u" << YAML::Value << m.depth_scale_16u;
  out << YAML::Key << "depth_scale_32f" << YAML::Value << m.depth_scale_32f;
  out << YAML::Key << "joy_mapping" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "axis" << YAML::Value << YAML::Flow
      << std::vector<int>(m.joy_mapping.axis.begin(), m.joy_mapping.axis.end());
  out << YAML::Key << "sign" << YAML::Value << YAML::Flow
      << std::vector<double>(m.joy_mapping.sign.begin(), m.joy_mapping.sign.end());
  out << YAML::Key << "linear_scale_mps" << YAML::Value << m.joy_mapping.linear_scale_mps;
  out << YAML::Key << "angular_scale_radps" << YAML::Value << m.joy_mapping.angular_scale_radps;
  out << YAML::Key << "close_button" << YAML::Value << m.joy_mapping.close_button;
  out << YAML::Key << "open_button" << YAML::Value << m.joy_mapping.open_button;
  out << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace tasc
