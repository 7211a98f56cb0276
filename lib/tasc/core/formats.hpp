#pragma once
// The file schemas and the closed name sets that more than one module writes or reads, each
// defined once (docs/formats.md). Header-only, so that `report` keeps depending on `core` alone.
//
// A closed set is an enum with one name table; to_string and <set>_from_string are its one
// to/from-string pair (the pattern of Ceres's types.h). Parse at the edges: the CLI turns an
// unknown name into a UsageError naming the flag, a reader into an InputError naming the file and
// the field. To add a value, add it to the enum and one line to its table.
#include <array>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tasc {

// ---------------------------------------------------------------------------------------------
// trials.csv (tasc replay, docs/replay.md): one row per trial.
// The columns every trials.csv has; then two groups that files written before them lack (a reader
// takes all of a group or none).
inline const std::vector<std::string> kTrialsColumns = {
    "task",          "method",  "scene",           "seed",
    "user_model",    "success", "failure",         "completion_time_s",
    "path_length_m", "inputs",  "rotation_inputs", "assisted_fraction",
    "goal_accuracy"};
inline const std::vector<std::string> kTrialsPressColumns = {"presses", "rotation_presses"};
inline const std::vector<std::string> kTrialsPhaseColumns = {
    "time_to_grasp_s", "inputs_to_grasp", "rotation_inputs_to_grasp", "presses_to_grasp",
    "rotation_presses_to_grasp"};

// relations.csv (tasc build-graph, docs/formats.md): one row per scored scene, then the summary
// row. aff_success_implied is optional for readers (files written before it lack it).
inline const std::vector<std::string> kRelationsColumns = {
    "kind",   "dataset",     "scene",       "n_objects",     "n_relations_kept",
    "rel_rr", "rel_success", "aff_success", "aff_error_rad", "missing"};
inline const std::vector<std::string> kRelationsOptionalColumns = {"aff_success_implied"};

// The columns concatenated in order.
inline std::vector<std::string> concat_columns(
    std::initializer_list<const std::vector<std::string>*> groups) {
  std::vector<std::string> out;
  for (const auto* g : groups) out.insert(out.end(), g->begin(), g->end());
  return out;
}
// What tasc replay writes: every group, in order.
inline std::vector<std::string> trials_csv_header() {
  return concat_columns({&kTrialsColumns, &kTrialsPressColumns, &kTrialsPhaseColumns});
}
// What tasc build-graph writes.
inline std::vector<std::string> relations_csv_header() {
  return concat_columns({&kRelationsColumns, &kRelationsOptionalColumns});
}
// "a,b,c": a header line as written (no newline).
inline std::string csv_header_line(const std::vector<std::string>& columns) {
  std::string out;
  for (const auto& c : columns) out += (out.empty() ? "" : ",") + c;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Name tables.
template <class E, std::size_t N>
using NameTable = std::array<std::pair<E, const char*>, N>;

namespace detail {
template <class E, std::size_t N>
constexpr const char* name_in(const NameTable<E, N>& table, E value) {
  for (const auto& [v, name] : table)
    if (v == value) return name;
  return "?";
}
template <class E, std::size_t N>
std::optional<E> value_in(const NameTable<E, N>& table, std::string_view name) {
  for (const auto& [v, n] : table)
    if (name == n) return v;
  return std::nullopt;
}
}  // namespace detail

// "a, b, c": the names of a table, for error messages.
template <class E, std::size_t N>
std::string names_of(const NameTable<E, N>& table) {
  std::string out;
  for (const auto& entry : table) out += (out.empty() ? "" : ", ") + std::string(entry.second);
  return out;
}

// The names of a table, in its order.
template <class E, std::size_t N>
std::vector<std::string> name_list(const NameTable<E, N>& table) {
  std::vector<std::string> out;
  for (const auto& entry : table) out.emplace_back(entry.second);
  return out;
}

// The assistance methods of tasc replay (assist/method.hpp says what each does); trials.csv
// column `method`, the --methods flag.
enum class MethodId { kTeleop, kTasc, kTascMinus, kVosa, kMaxentIoc };
inline constexpr NameTable<MethodId, 5> kMethodNames = {{{MethodId::kTeleop, "teleop"},
                                                         {MethodId::kTasc, "tasc"},
                                                         {MethodId::kTascMinus, "tasc-minus"},
                                                         {MethodId::kVosa, "vosa"},
                                                         {MethodId::kMaxentIoc, "maxent-ioc"}}};
inline const char* to_string(MethodId m) { return detail::name_in(kMethodNames, m); }
inline std::optional<MethodId> method_from_string(std::string_view name) {
  return detail::value_in(kMethodNames, name);
}

// The goal tracker's phase (inference/goal_tracker.hpp): before the grasp, the grasp candidates;
// after it, the grasped object's targets. infer's summary.csv column `phase`.
enum class Phase { kGrasp, kInteraction };
inline constexpr NameTable<Phase, 2> kPhaseNames = {
    {{Phase::kGrasp, "grasp"}, {Phase::kInteraction, "interaction"}}};
inline const char* to_string(Phase p) { return detail::name_in(kPhaseNames, p); }
inline std::optional<Phase> phase_from_string(std::string_view name) {
  return detail::value_in(kPhaseNames, name);
}

// The simulated user's input device (sim/user_model.hpp); trials.csv column `user_model`.
enum class UserModel { kKeyboard, kJoystick };
inline constexpr NameTable<UserModel, 2> kUserModelNames = {
    {{UserModel::kKeyboard, "keyboard"}, {UserModel::kJoystick, "joystick"}}};
inline const char* to_string(UserModel m) { return detail::name_in(kUserModelNames, m); }
inline std::optional<UserModel> user_model_from_string(std::string_view name) {
  return detail::value_in(kUserModelNames, name);
}

// Why a closed-loop trial failed (docs/replay.md "Failures"); trials.csv column `failure`, empty
// for a successful trial. The table's order is the order of score's failures_* columns.
enum class TrialFailure { kNone, kDeadlock, kTimeout, kFailedGraspLimit, kDropped, kDisturbed };
inline constexpr NameTable<TrialFailure, 6> kTrialFailureNames = {
    {{TrialFailure::kNone, ""},
     {TrialFailure::kDeadlock, "deadlock"},
     {TrialFailure::kTimeout, "timeout"},
     {TrialFailure::kFailedGraspLimit, "failed_grasp_limit"},
     {TrialFailure::kDropped, "dropped"},
     {TrialFailure::kDisturbed, "disturbed"}}};
inline const char* to_string(TrialFailure f) { return detail::name_in(kTrialFailureNames, f); }
inline std::optional<TrialFailure> trial_failure_from_string(std::string_view name) {
  return detail::value_in(kTrialFailureNames, name);
}

}  // namespace tasc
