// The authors' recording: frame conventions against hand computation, and the writer against the
// reader (export -> import is the identity on what the format carries).
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/trace/tasc_recording.hpp"
#include "trace/bad_trace_cases.hpp"

namespace tasc {
namespace {

constexpr double kPi = 3.14159265358979323846;

Trace small_recording() {
  return parse_tasc_recording(test::to_csv(test::valid_recording_cells()), "rec.csv");
}

TEST(RecordingFrames, DefaultIsRobosuitesPandaBaseAndAnIdentityTcp) {
  const RecordingFrames f;
  EXPECT_TRUE(f.world_from_base.linear().isIdentity(0.0));
  EXPECT_EQ(f.world_from_base.translation(),
            Eigen::Vector3d(-0.56, 0.0, 0.912));  // -0.16 - 0.8 / 2
  EXPECT_TRUE(f.eef_from_tcp.matrix().isIdentity(0.0));
}

// Frame 1 of the fixture: EEF at (0.503, 0.004, 0.99), rotated +90 deg about z, user command
// (0.1, 0, -0.2 | 0, 0, 0.5). Base turned +90 deg about z at (-0.56, 0, 0.912), TCP 0.1 m along
// the EEF's z: by hand, base_from_tcp = Rz(-90) (p - t) + Rz(-90) Rz(90) (0, 0, 0.1).
TEST(RecordingFrames, ConvertsPosesAndCommandsToTheBaseAndTcpAsComputedByHand) {
  RecordingFrames f;
  f.world_from_base =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(-0.56, 0.0, 0.912));
  f.eef_from_tcp = make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.1));
  const Trace ours = tcp_trace_from_recording(small_recording(), f);
  const TraceTick& t = ours.ticks[1];
  // p - t = (1.063, 0.004, 0.078); Rz(-90) (x, y, z) = (y, -x, z); plus 0.1 along z (R = I).
  EXPECT_NEAR((t.eef_p_world - Eigen::Vector3d(0.004, -1.063, 0.078 + 0.1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(geodesic_angle(t.world_from_eef().linear(), Eigen::Matrix3d::Identity()), 0.0, 1e-12);
  EXPECT_NEAR((t.user_lin_mps - Eigen::Vector3d(0.0, -0.1, -0.2)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((t.user_rot_radps - Eigen::Vector3d(0.0, 0.0, 0.5)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((t.assist.tail<3>() - Eigen::Vector3d(0.02, -0.01, 0.03)).norm(), 0.0, 1e-15);
  // And back.
  const Trace rec = recording_from_tcp_trace(ours, f);
  EXPECT_NEAR((rec.ticks[1].eef_p_world - Eigen::Vector3d(0.503, 0.004, 0.99)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((rec.ticks[1].user_lin_mps - Eigen::Vector3d(0.1, 0.0, -0.2)).norm(), 0.0, 1e-15);
}

TEST(RecordingExport, ImportOfTheExportGivesBackWhatTheFormatCarries) {
  Trace tr = tcp_trace_from_recording(small_recording(), RecordingFrames{});
  tr.ticks[1].gripper = GripperCommand::kClose;
  tr.ticks[2].gripper = GripperCommand::kOpen;
  tr.frame_ids = {3, 5, 9};
  const RecordingFrames f;
  const std::string csv = format_tasc_recording(tr, f);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "frame_id,time_elapsed,assistance_mode,assistance_goal,is_assisted,user_action,assist_"
            "action,eef_pose,"
            "prob_distribution,gripper");
  const Trace back = tcp_trace_from_recording(parse_tasc_recording(csv, "x.csv"), f);
  ASSERT_EQ(back.ticks.size(), tr.ticks.size());
  EXPECT_EQ(back.frame_ids, tr.frame_ids);
  EXPECT_EQ(back.belief_nodes, tr.belief_nodes);
  for (std::size_t i = 0; i < tr.ticks.size(); ++i) {
    const TraceTick &a = tr.ticks[i], &b = back.ticks[i];
    EXPECT_EQ(a.t_s, b.t_s);
    EXPECT_EQ(a.mode, b.mode);
    EXPECT_EQ(a.goal, b.goal);
    EXPECT_EQ(a.assisted, b.assisted);
    EXPECT_EQ(a.gripper, b.gripper);
    EXPECT_EQ(a.belief, b.belief);
    EXPECT_NEAR((a.eef_p_world - b.eef_p_world).norm(), 0.0, 1e-12);
    EXPECT_NEAR(geodesic_angle(a.eef_q_world, b.eef_q_world), 0.0, 1e-12);
    EXPECT_NEAR((a.user_lin_mps - b.user_lin_mps).norm(), 0.0, 1e-15);
    EXPECT_NEAR((a.assist - b.assist).norm(), 0.0, 1e-15);
  }
}

TEST(RecordingExport, WriterRefusesAnInvalidTraceAndLeavesNoFile) {
  test::TempDir tmp;
  Trace tr = small_recording();
  tr.ticks[2].t_s = tr.ticks[1].t_s;
  EXPECT_THROW(write_tasc_recording(tr, tmp / "r.csv", RecordingFrames{}), InputError);
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path()));
}

TEST(RecordingImport, AMirroredEefFrameIsRefused) {
  test::CellTable cells = test::valid_recording_cells();
  cells[2][test::column_of(cells, "eef_pose")] =
      "[[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, -1, 1.0], [0, 0, 0, 1]]";
  try {
    parse_tasc_recording(test::to_csv(cells), "rec.csv");
    FAIL() << "a left-handed EEF frame was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 3, frame 1, column 'eef_pose'");
  }
}

TEST(RecordingImport, AMissingColumnNamesTheHeader) {
  test::CellTable cells = test::valid_recording_cells();
  const std::size_t c = test::column_of(cells, "eef_pose");
  for (auto& row : cells) row.erase(row.begin() + static_cast<std::ptrdiff_t>(c));
  try {
    parse_tasc_recording(test::to_csv(cells), "rec.csv");
    FAIL() << "missing column accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "header, column 'eef_pose'");
  }
}

}  // namespace
}  // namespace tasc
