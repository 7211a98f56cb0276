// The goal-directed methods' logic, tick by tick, on a small graph (issue 13, item 7): the
// interaction-phase target against a hand computation, TASC-minus's pair queries, and each
// method's candidate set per phase.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <set>

#include "tasc/assist/method.hpp"

namespace tasc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Four objects; marker -> mug (insert, axis 0 of the marker along the mug's up axis) and
// banana -> plate. The plate has no grasp candidate (not graspable).
InteractionGraph small_graph(bool with_edges) {
  InteractionGraph g;
  g.scene = "small";
  for (const auto& [id, c] :
       std::vector<std::pair<std::string, Eigen::Vector3d>>{{"marker", {0.40, 0.00, 0.01}},
                                                            {"mug", {0.50, 0.15, 0.05}},
                                                            {"plate", {0.50, -0.20, 0.01}},
                                                            {"banana", {0.30, 0.20, 0.02}}}) {
    GraphNode n;
    n.id = n.name = id;
    n.centre_world = c;
    n.extents_m = {0.1, 0.03, 0.03};
    g.nodes.push_back(n);
  }
  if (with_edges) {
    g.edges.push_back({"marker", "insert", "mug", {{0, 2, 1}}, true});
    g.edges.push_back({"banana", "place", "plate", {{2, 2, 1}}, true});
  }
  return g;
}

MethodContext context_for(const InteractionGraph& g, const PairConstraintSource* pairs) {
  MethodContext c;
  c.graph = &g;
  for (const GraphNode& n : g.nodes) {
    std::vector<GraspCandidate> grasps;
    if (n.id != "plate") {
      GraspCandidate k;
      k.world_from_grasp = make_pose(
          Eigen::Matrix3d(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX())), n.centre_world);
      k.object = n.id;
      grasps.push_back(k);
    }
    c.node_grasps.push_back(grasps);
  }
  c.pairs = pairs;
  return c;
}

// A VLM stand-in: a fixed answer per pair, and a log of what was asked.
class ScriptedPairs final : public PairConstraintSource {
 public:
  std::map<std::pair<std::string, std::string>, std::vector<AxisConstraint>> answers;
  mutable std::vector<std::pair<std::string, std::string>> asked;
  std::vector<AxisConstraint> constraints(const std::string& held,
                                          const std::string& target) const override {
    asked.emplace_back(held, target);
    const auto it = answers.find({held, target});
    return it == answers.end() ? std::vector<AxisConstraint>{} : it->second;
  }
};

const Eigen::Matrix3d kDown = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();

MethodInput input_at(const Eigen::Vector3d& p, const Eigen::Matrix3d& R,
                     const Eigen::Vector3d& lin) {
  MethodInput in;
  in.world_from_tcp = make_pose(R, p);
  in.user_lin_mps = lin;
  in.hand = HandEvent{};
  return in;
}

// Grasps `held` (the world reports the attach) at its centre with the hand at R0.
void grasp(AssistMethod& m, const InteractionGraph& g, const std::string& held,
           const Eigen::Matrix3d& R0) {
  const Eigen::Vector3d p = g.find_node(held)->centre_world;
  m.start(make_pose(R0, p + Eigen::Vector3d(0, 0, 0.1)));
  MethodInput in = input_at(p, R0, Eigen::Vector3d::Zero());
  in.close_command = true;
  m.step(in);  // the close; the world answers on the next tick
  in.close_command = false;
  in.hand = HandEvent{HandEventKind::kGrasped, held};
  const MethodOutput out = m.step(in);
  ASSERT_EQ(out.mode, AssistMode::kInteraction);
}

// The rotation vector (axis * angle) of the smallest rotation taking unit a to unit b.
Eigen::Vector3d smallest_rotation(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d axis = a.cross(b);
  return axis.normalized() * std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

TEST(Method, InteractionTargetIsRStarOfTheHeldObjectsCurrentAxes) {
  const InteractionGraph g = small_graph(true);
  const MethodContext ctx = context_for(g, nullptr);
  const auto tasc = make_assist_method(MethodId::kTasc, ctx);
  grasp(*tasc, g, "marker", kDown);
  // The hand has turned since the grasp: the marker's axes turned with it, A = R1 R0^T I.
  const Eigen::Matrix3d R1 =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix() * kDown;
  const Eigen::Vector3d a0 = (R1 * kDown.transpose()).col(0);
  const Eigen::Vector3d p = g.find_node("marker")->centre_world + Eigen::Vector3d(0, 0, 0.1);
  const MethodOutput out = tasc->step(input_at(p, R1, Eigen::Vector3d(0.1, 0.1, 0)));
  ASSERT_EQ(out.goal, "mug");
  // R* takes the marker's axis 0 onto the mug's axis 2 with the least turn (one constraint); the
  // target R* R1 is reached by turning about R*'s axis: the assist points along it.
  const Eigen::Vector3d expected = smallest_rotation(a0, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d w = out.twist.tail<3>();
  ASSERT_GT(w.norm(), 0.1);
  EXPECT_NEAR(w.normalized().dot(expected.normalized()), 1.0, 1e-9)
      << w.transpose() << " vs " << expected.transpose();
  // Translation is never altered by TASC.
  EXPECT_EQ(out.twist.head<3>(), Eigen::Vector3d(0.1, 0.1, 0));
}

TEST(Method, TascMinusAppliesTheProvidersAnswerForAPairThatIsNotAnEdge) {
  const InteractionGraph g = small_graph(true);
  ScriptedPairs pairs;
  pairs.answers[{"marker", "plate"}] = {{2, 2, 1}};  // not an edge of the graph
  const MethodContext ctx = context_for(g, &pairs);
  const auto minus = make_assist_method(MethodId::kTascMinus, ctx);
  grasp(*minus, g, "marker", kDown);
  const Eigen::Matrix3d R1 =
      Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()).toRotationMatrix() * kDown;
  const Eigen::Vector3d a2 = (R1 * kDown.transpose()).col(2);
  Eigen::Vector3d p = g.find_node("marker")->centre_world + Eigen::Vector3d(0, 0, 0.1);
  const Eigen::Vector3d plate = g.find_node("plate")->centre_world;
  MethodOutput out;
  for (int k = 0; k < 40 && out.goal != "plate";
       ++k) {  // move toward the plate until it is predicted
    const Eigen::Vector3d u = 0.1 * (plate - p).normalized();
    out = minus->step(input_at(p, R1, u));
    p += 0.05 * u;
  }
  ASSERT_EQ(out.goal, "plate");
  const Eigen::Vector3d expected = smallest_rotation(a2, Eigen::Vector3d::UnitZ());
  ASSERT_GT(out.twist.tail<3>().norm(), 0.1);
  EXPECT_NEAR(out.twist.tail<3>().normalized().dot(expected.normalized()), 1.0, 1e-9);
  EXPECT_NE(std::find(pairs.asked.begin(), pairs.asked.end(),
                      std::make_pair(std::string("marker"), std::string("plate"))),
            pairs.asked.end());
  // Without an answer for the pair (a provider that says "no constraint") there is no help.
  ScriptedPairs silent;
  const MethodContext ctx2 = context_for(g, &silent);
  const auto minus2 = make_assist_method(MethodId::kTascMinus, ctx2);
  grasp(*minus2, g, "marker", kDown);
  p = g.find_node("marker")->centre_world + Eigen::Vector3d(0, 0, 0.1);
  MethodOutput quiet;
  for (int k = 0; k < 40 && quiet.goal != "plate"; ++k) {
    const Eigen::Vector3d u = 0.1 * (plate - p).normalized();
    quiet = minus2->step(input_at(p, R1, u));
    p += 0.05 * u;
  }
  ASSERT_EQ(quiet.goal, "plate");
  EXPECT_EQ(quiet.twist.tail<3>(), Eigen::Vector3d::Zero());
}

TEST(Method, TascMinusDoesNotReadTheGraphsEdges) {
  const InteractionGraph with = small_graph(true), without = small_graph(false);
  ScriptedPairs pairs;
  pairs.answers[{"marker", "mug"}] = {{0, 2, -1}};
  pairs.answers[{"marker", "plate"}] = {{2, 2, 1}};
  const MethodContext a = context_for(with, &pairs), b = context_for(without, &pairs);
  const auto ma = make_assist_method(MethodId::kTascMinus, a),
             mb = make_assist_method(MethodId::kTascMinus, b);
  grasp(*ma, with, "marker", kDown);
  grasp(*mb, without, "marker", kDown);
  Eigen::Vector3d p = with.find_node("marker")->centre_world + Eigen::Vector3d(0, 0, 0.1);
  const Eigen::Matrix3d R1 =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix() * kDown;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d u =
        0.1 *
        ((k < 30 ? with.find_node("mug") : with.find_node("plate"))->centre_world - p).normalized();
    const MethodOutput oa = ma->step(input_at(p, R1, u)), ob = mb->step(input_at(p, R1, u));
    ASSERT_EQ(oa.twist, ob.twist) << "tick " << k;
    ASSERT_EQ(oa.goal, ob.goal);
    p += 0.05 * u;
  }
}

// Nodes with a non-zero probability: the method's candidate set on that tick.
std::set<std::string> candidates(const InteractionGraph& g, const MethodOutput& out) {
  std::set<std::string> s;
  for (Eigen::Index k = 0; k < out.node_probabilities.size(); ++k)
    if (out.node_probabilities(k) > 0.0) s.insert(g.nodes[static_cast<std::size_t>(k)].id);
  return s;
}

TEST(Method, CandidateSetsPerPhase) {
  const InteractionGraph g = small_graph(true);
  ScriptedPairs pairs;
  const MethodContext ctx = context_for(g, &pairs);
  const std::set<std::string> graspable = {"marker", "mug",
                                           "banana"};  // the plate has no grasp candidate
  const std::map<MethodId, std::pair<std::set<std::string>, std::set<std::string>>> expected = {
      {MethodId::kTasc,
       {{"marker", "banana"}, {"mug"}}},  // out-degree > 0; the held marker's targets
      {MethodId::kTascMinus, {graspable, {"mug", "plate", "banana"}}},
      {MethodId::kVosa, {graspable, {"mug", "plate", "banana"}}},
      {MethodId::kMaxentIoc, {graspable, {"mug", "plate", "banana"}}},
  };
  for (const auto& [method, sets] : expected) {
    const std::string name = to_string(method);
    const auto m = make_assist_method(method, ctx);
    m->start(make_pose(kDown, Eigen::Vector3d(0.4, 0.0, 0.3)));
    const MethodOutput before =
        m->step(input_at(Eigen::Vector3d(0.4, 0.0, 0.3), kDown, Eigen::Vector3d(0, 0, -0.1)));
    EXPECT_EQ(before.mode, AssistMode::kGrasp) << name;
    EXPECT_EQ(candidates(g, before), sets.first) << name;
    grasp(*m, g, "marker", kDown);
    const MethodOutput after =
        m->step(input_at(Eigen::Vector3d(0.4, 0.0, 0.2), kDown, Eigen::Vector3d(0, 0, 0.1)));
    EXPECT_EQ(candidates(g, after), sets.second) << name;
  }
  const auto teleop = make_assist_method(MethodId::kTeleop, ctx);
  EXPECT_EQ(teleop->step(input_at(Eigen::Vector3d(0.4, 0, 0.3), kDown, Eigen::Vector3d(0.1, 0, 0)))
                .node_probabilities.size(),
            0);
}

TEST(Method, TascMinusNeedsPairQueries) {
  const InteractionGraph g = small_graph(true);
  const MethodContext ctx = context_for(g, nullptr);
  EXPECT_THROW(make_assist_method(MethodId::kTascMinus, ctx), std::invalid_argument);
}

}  // namespace
}  // namespace tasc
