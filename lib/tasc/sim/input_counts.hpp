#pragma once
// What a user did with the input device over a trial (docs/replay.md, trials.csv):
//   inputs            ticks with any user command (a key held for 10 ticks counts 10)
//   presses           key-down transitions, the paper's button presses: a key (event name) that is
//                     down on a tick and was not on the previous one (a key held for 10 ticks
//                     counts 1; a joystick deflection counts 1 from leaving rest to returning)
//   rotation_*        the same, for rotation commands only (keys roll, pitch, yaw; a joystick's
//                     rotation component)
#include <cstddef>
#include <string>
#include <vector>

#include "tasc/trace/trace.hpp"

namespace tasc {

struct InputCounts {
  std::size_t inputs = 0, rotation_inputs = 0, presses = 0, rotation_presses = 0;
};

class InputCounter {
 public:
  // One tick: the event names of the keys down on it (e.g. "key_x+", "key_yaw-", "key_gripper",
  // "joystick") and whether it commanded anything / a rotation.
  void add(const std::vector<std::string>& events, bool any_input, bool rotation_input);
  const InputCounts& counts() const { return counts_; }

 private:
  std::vector<std::string> keys_down_, rotation_down_;  // of the previous tick
  InputCounts counts_;
};

// The counts of a logged trace (its events, commands and gripper column), tick by tick.
InputCounts count_inputs(const Trace& trace);

}  // namespace tasc
