#include "tasc/sim/input_counts.hpp"

#include <algorithm>

namespace tasc {
namespace {

bool is_rotation_key(const std::string& event) {
  return event.rfind("key_roll", 0) == 0 || event.rfind("key_pitch", 0) == 0 ||
         event.rfind("key_yaw", 0) == 0;
}

// Names down on this tick that were not down on the previous one.
std::size_t new_downs(const std::vector<std::string>& now, const std::vector<std::string>& before) {
  std::size_t n = 0;
  for (const std::string& k : now)
    n += std::find(before.begin(), before.end(), k) == before.end() ? 1 : 0;
  return n;
}

}  // namespace

void InputCounter::add(const std::vector<std::string>& events, bool any_input,
                       bool rotation_input) {
  std::vector<std::string> down, rotation;
  if (any_input) {
    down = events;
    // A command without a key name (a joystick log without events) is one device "down".
    if (down.empty()) down.emplace_back("device");
  }
  if (rotation_input) {
    for (const std::string& e : events)
      if (is_rotation_key(e)) rotation.push_back(e);
    if (rotation.empty()) rotation.emplace_back("rotation");  // joystick: its rotation component
  }
  counts_.inputs += any_input ? 1 : 0;
  counts_.rotation_inputs += rotation_input ? 1 : 0;
  counts_.presses += new_downs(down, keys_down_);
  counts_.rotation_presses += new_downs(rotation, rotation_down_);
  keys_down_ = std::move(down);
  rotation_down_ = std::move(rotation);
}

InputCounts count_inputs(const Trace& trace) {
  InputCounter c;
  for (const TraceTick& t : trace.ticks)
    c.add(t.events, t.has_user_input(), t.user_rot_radps.cwiseAbs().maxCoeff() > 0.0);
  return c.counts();
}

}  // namespace tasc
