#pragma once
// User profiles (docs/replay.md "User profiles"): every parameter of the simulated user
// (UserOptions) in one YAML file under configs/users/. The table below is the one list of those
// parameters: profile reading and writing, range checks, run.json and `tasc calibrate-user`'s
// parameter names all come from it.
//
//   # comment
//   model: keyboard            # keyboard | joystick
//   description: free text     # optional
//   key_translation_step_m: 0.005
//   ...                        # any parameter of the table; a missing one keeps its default
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tasc/core/formats.hpp"
#include "tasc/sim/user_model.hpp"

namespace tasc {

// The skill sweep's groups (docs/replay.md "Skill sweep"): "speed" (key steps and stick speeds),
// "pause" (reaction time, think and fight pauses), "precision" (perception noise, wrong keys).
// kNone: a parameter in no group.
enum class SkillGroup { kNone, kSpeed, kPause, kPrecision };
inline constexpr NameTable<SkillGroup, 3> kSkillGroupNames = {
    {{SkillGroup::kSpeed, "speed"},
     {SkillGroup::kPause, "pause"},
     {SkillGroup::kPrecision, "precision"}}};
inline const char* to_string(SkillGroup g) {
  return g == SkillGroup::kNone ? "" : detail::name_in(kSkillGroupNames, g);
}
inline std::optional<SkillGroup> skill_group_from_string(std::string_view name) {
  return detail::value_in(kSkillGroupNames, name);
}

struct UserParameter {
  const char* name;                     // YAML key = UserOptions field name
  double UserOptions::*real = nullptr;  // exactly one of real / integer is set
  int UserOptions::*integer = nullptr;
  double min = 0.0, max = 0.0;  // inclusive range, except...
  bool min_exclusive = false;   // ... (min, max] for the strictly positive ones
  SkillGroup skill = SkillGroup::kNone;
};
// The one table of the parameters and their ranges: profiles, CLI flags, UserOptions::validate
// (the same ranges for every way a value gets in), run.json and calibrate-user all use it.
const std::vector<UserParameter>& user_parameters();
// nullptr when `name` is not in the table.
const UserParameter* find_user_parameter(const std::string& name);
double user_parameter_value(const UserOptions& u, const UserParameter& p);
// The rule `value` breaks for p ("is out of range (0, 0.05]", "is not an integer"), or "" when
// it is a valid value of p.
std::string user_parameter_violation(const UserParameter& p, double value);
// InputError(source, p.name, ...) when `value` is out of p's range (or not an integer for one).
void set_user_parameter(UserOptions& u, const UserParameter& p, double value,
                        const std::string& source);

struct UserProfile {
  UserOptions user;
  std::string description;
  std::string source;  // file it came from ("" for the built-in defaults)
  std::string sha256;  // of the file's bytes, lower-case hex ("" for the built-in defaults)
};
// Throws InputError(file, key, ...) for a missing or unreadable file, invalid YAML, an unknown
// key, a non-number, or a value out of range (exit code 3).
UserProfile load_user_profile(const std::filesystem::path& file);
UserProfile parse_user_profile(const std::string& text, const std::string& source);
// Every parameter of the table, in table order, numbers in shortest round-trip form; `header`
// lines become '#' comments. Reading the text back gives the same UserOptions exactly.
std::string format_user_profile(const UserOptions& user, const std::string& description,
                                const std::vector<std::string>& header = {});
std::string sha256_hex(const std::string& bytes);

// The skill sweep: every parameter of `group` multiplied by `factor`, clamped to its range.
UserOptions scale_user_skill(const UserOptions& user, SkillGroup group, double factor);

}  // namespace tasc
