// Trial traces: CSV round trip, statistics against hand computation, TASC recording import against
// hand-computed values, and one test per kind of bad row.
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/trace/trace.hpp"
#include "trace/bad_trace_cases.hpp"

using tasc::Trace;
using tasc::TraceTick;

namespace {

Trace random_full_trace(std::uint64_t seed) {
  tasc::Rng rng(seed);
  Trace tr;
  tr.has_q = tr.has_assist = tr.has_mode = tr.has_goal = tr.has_true_goal = true;
  tr.belief_nodes = {"mug", "plate_2", "banana"};
  double t = 0.0;
  for (int i = 0; i < 40; ++i) {
    TraceTick k;
    t += rng.uniform(0.01, 0.1);
    k.t_s = t;
    for (int j = 0; j < 3; ++j) {
      k.user_lin_mps(j) = i % 3 ? rng.uniform(-0.2, 0.2) : 0.0;
      k.user_rot_radps(j) = rng.normal() * 1e-7;
      k.eef_p_world(j) = rng.uniform(-1, 1);
    }
    k.eef_q_world =
        Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalized();
    for (int j = 0; j < 7; ++j) k.q_rad(j) = rng.uniform(-2.8, 2.8);
    for (int j = 0; j < 6; ++j) k.assist(j) = rng.uniform(-1, 1) / 3.0;
    k.gripper = static_cast<tasc::GripperCommand>(i % 3);
    if (i % 4 == 1) k.events = {"key_up", "space"};
    if (i % 4 == 2) k.events = {"k+"};
    k.mode = i < 20 ? "grasp" : "interaction, phase 2";  // a comma: must be quoted
    k.assisted = i % 2;
    k.goal = i % 5 ? "mug" : "";
    const double a = rng.uniform(), b = rng.uniform() * (1 - a);
    k.belief = {a, b, 1 - a - b};
    k.true_goal = "plate_2";
    tr.ticks.push_back(k);
  }
  return tr;
}

void expect_same(const Trace& a, const Trace& b) {
  EXPECT_EQ(a.has_q, b.has_q);
  EXPECT_EQ(a.has_assist, b.has_assist);
  EXPECT_EQ(a.has_mode, b.has_mode);
  EXPECT_EQ(a.has_goal, b.has_goal);
  EXPECT_EQ(a.has_true_goal, b.has_true_goal);
  EXPECT_EQ(a.belief_nodes, b.belief_nodes);
  ASSERT_EQ(a.ticks.size(), b.ticks.size());
  for (std::size_t i = 0; i < a.ticks.size(); ++i) {
    const TraceTick &x = a.ticks[i], &y = b.ticks[i];
    EXPECT_EQ(x.t_s, y.t_s);
    EXPECT_TRUE(x.user_lin_mps == y.user_lin_mps);
    EXPECT_TRUE(x.user_rot_radps == y.user_rot_radps);
    EXPECT_EQ(x.gripper, y.gripper);
    EXPECT_EQ(x.events, y.events);
    EXPECT_TRUE(x.eef_p_world == y.eef_p_world);
    EXPECT_TRUE(x.eef_q_world.coeffs() == y.eef_q_world.coeffs());
    if (a.has_q) {
      EXPECT_TRUE(x.q_rad == y.q_rad);
    }
    if (a.has_assist) {
      EXPECT_TRUE(x.assist == y.assist);
    }
    EXPECT_EQ(x.mode, y.mode);
    EXPECT_EQ(x.assisted, y.assisted);
    EXPECT_EQ(x.goal, y.goal);
    EXPECT_EQ(x.belief, y.belief);
    EXPECT_EQ(x.true_goal, y.true_goal);
  }
}

}  // namespace

TEST(TraceCsv, RoundTripIsExact) {
  tasc::test::TempDir tmp;
  const Trace tr = random_full_trace(11);
  tasc::write_trace_csv(tr, tmp / "t.csv");
  const Trace back = tasc::read_trace_csv(tmp / "t.csv");
  expect_same(tr, back);
  EXPECT_EQ(back.source, (tmp / "t.csv").string());
  // Deterministic bytes: writing the read-back trace gives the same file.
  EXPECT_EQ(tasc::format_trace_csv(back), tasc::test::slurp(tmp / "t.csv"));
}

TEST(TraceCsv, MinimalTraceHasTheDocumentedColumns) {
  Trace tr;
  TraceTick k;
  k.t_s = 0.5;
  k.gripper = tasc::GripperCommand::kOpen;
  tr.ticks.push_back(k);
  const std::string csv = tasc::format_trace_csv(tr);
  EXPECT_EQ(
      csv,
      "t_s,u_x,u_y,u_z,w_x,w_y,w_z,gripper,events,eef_x,eef_y,eef_z,eef_qw,eef_qx,eef_qy,eef_qz\n"
      "0.5,0,0,0,0,0,0,open,,0,0,0,1,0,0,0\n");
  expect_same(tr, tasc::parse_trace_csv(csv, "mem"));
}

TEST(TraceCsv, ReadsTheHandMadeTraceAndItsStatistics) {
  const Trace tr =
      tasc::parse_trace_csv(tasc::test::to_csv(tasc::test::valid_trace_cells()), "t.csv");
  ASSERT_EQ(tr.ticks.size(), 3u);
  EXPECT_EQ(tr.belief_nodes, (std::vector<std::string>{"mug", "plate"}));
  EXPECT_EQ(tr.ticks[2].gripper, tasc::GripperCommand::kClose);
  EXPECT_EQ(tr.ticks[2].events, (std::vector<std::string>{"space", "key_q"}));
  EXPECT_EQ(tr.ticks[2].goal, "plate");
  EXPECT_EQ(tr.ticks[2].belief[1], 0.7);
  const tasc::TraceStats s = tasc::trace_stats(tr);
  EXPECT_EQ(s.ticks, 3u);
  EXPECT_DOUBLE_EQ(s.duration_s, 0.1);
  EXPECT_EQ(s.inputs, 2u);  // tick 1 translates, tick 2 rotates and closes; tick 0 is idle
  // EEF steps: (0, 0.4, 0) then (0, 0, 1.2): 0.4 + 1.2.
  EXPECT_NEAR(s.path_length_m, 1.6, 1e-15);
}

TEST(TascRecording, ImportMatchesHandComputedValues) {
  const std::string csv = tasc::test::to_csv(tasc::test::valid_recording_cells());
  const Trace tr = tasc::parse_tasc_recording(csv, "rec.csv");
  ASSERT_EQ(tr.ticks.size(), 3u);
  EXPECT_TRUE(tr.has_assist && tr.has_mode && tr.has_goal);
  EXPECT_FALSE(tr.has_q);
  // Goal ids in order of first appearance; absent ones are p = 0 on that frame.
  EXPECT_EQ(tr.belief_nodes, (std::vector<std::string>{"2", "4", "5"}));
  EXPECT_EQ(tr.ticks[0].belief, (std::vector<double>{0.25, 0.75, 0.0}));
  EXPECT_EQ(tr.ticks[2].belief, (std::vector<double>{0.0, 0.0, 1.0}));
  EXPECT_EQ(tr.ticks[0].goal, "");  // "None"
  EXPECT_EQ(tr.ticks[1].goal, "4");
  EXPECT_EQ(tr.ticks[2].mode, "interaction");
  EXPECT_FALSE(tr.ticks[0].assisted);
  EXPECT_TRUE(tr.ticks[1].assisted);
  EXPECT_EQ(tr.ticks[1].t_s, 0.05);
  EXPECT_TRUE(tr.ticks[1].user_lin_mps == Eigen::Vector3d(0.1, 0.0, -0.2));
  EXPECT_TRUE(tr.ticks[1].user_rot_radps == Eigen::Vector3d(0, 0, 0.5));
  EXPECT_EQ(tr.ticks[1].assist(3), 0.01);
  EXPECT_EQ(tr.ticks[1].assist(5), 0.03);
  EXPECT_TRUE(tr.ticks[1].eef_p_world == Eigen::Vector3d(0.503, 0.004, 0.99));
  // R = Rz(90 deg) -> q = (cos 45, 0, 0, sin 45) in w, x, y, z.
  const double h = std::sqrt(0.5);
  EXPECT_NEAR(tr.ticks[1].eef_q_world.w(), h, 1e-15);
  EXPECT_NEAR(tr.ticks[1].eef_q_world.x(), 0.0, 1e-15);
  EXPECT_NEAR(tr.ticks[1].eef_q_world.y(), 0.0, 1e-15);
  EXPECT_NEAR(tr.ticks[1].eef_q_world.z(), h, 1e-15);
  EXPECT_EQ(tr.ticks[0].eef_q_world.w(), 1.0);
  const tasc::TraceStats s = tasc::trace_stats(tr);
  EXPECT_EQ(s.inputs, 1u);
  EXPECT_DOUBLE_EQ(s.duration_s, 0.1);
  EXPECT_NEAR(s.path_length_m, std::sqrt(0.003 * 0.003 + 0.004 * 0.004 + 0.01 * 0.01), 1e-15);
  // The imported trace is a valid trace of ours: it writes and reads back unchanged.
  expect_same(tr, tasc::parse_trace_csv(tasc::format_trace_csv(tr), "mem"));
}

TEST(TascRecording, CommittedFixtureImports) {
  const auto path =
      std::filesystem::path(TASC_SOURCE_DIR) / "tests/data/traces/tasc_recording_small.csv";
  const Trace a = tasc::import_tasc_recording(path);
  const Trace b =
      tasc::parse_tasc_recording(tasc::test::to_csv(tasc::test::valid_recording_cells()), "mem");
  expect_same(a, b);
}

class BadTrace : public ::testing::TestWithParam<tasc::test::BadTraceCase> {};

TEST_P(BadTrace, ReportsFileLineAndColumn) {
  const tasc::test::BadTraceCase& c = GetParam();
  tasc::test::CellTable cells =
      c.recording ? tasc::test::valid_recording_cells() : tasc::test::valid_trace_cells();
  tasc::test::TempDir tmp;
  const auto path = tmp / "trace.csv";
  tasc::test::spit(path, tasc::test::to_csv(cells));
  // Valid before the mutation.
  ASSERT_NO_THROW(c.recording ? tasc::import_tasc_recording(path) : tasc::read_trace_csv(path));
  c.mutate(cells);
  tasc::test::spit(path, tasc::test::to_csv(cells));
  try {
    if (c.recording)
      tasc::import_tasc_recording(path);
    else
      tasc::read_trace_csv(path);
    FAIL() << c.name << ": expected InputError";
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), path.string()) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadTrace, ::testing::ValuesIn(tasc::test::bad_trace_cases()),
                         [](const ::testing::TestParamInfo<tasc::test::BadTraceCase>& i) {
                           return i.param.name;
                         });

TEST(TraceCsv, WriterRefusesAnInvalidTraceAndLeavesNoFile) {
  tasc::test::TempDir tmp;
  Trace tr = random_full_trace(3);
  tr.ticks[5].t_s = tr.ticks[4].t_s;
  EXPECT_THROW(tasc::write_trace_csv(tr, tmp / "t.csv"), tasc::InputError);
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
}
