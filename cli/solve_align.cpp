// `tasc solve-align`: the interaction-phase target orientation for every constrained edge of a
// graph (or one actor/target pair): R* from the axis constraints (Wahba), and the end-effector
// target R_eef* = R* R_eef for the current EEF orientation.
#include <spdlog/spdlog.h>

#include <memory>
#include <optional>
#include <string>

#include "cli/command.hpp"
#include "tasc/assist/alignment.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace tasc::cli {

namespace {

struct SolveAlignArgs {
  std::string graph, out, scene, actor, target;
  std::string eef_quaternion = "0,1,0,0";  // w,x,y,z: the FR3 home orientation (TCP z down)
  std::string solver = "closed-form";
  std::string loss = "cauchy";
  double aff_tolerance_rad = RelationMetricOptions{}.aff_tolerance_rad;
  double match_radius_m = RelationMetricOptions{}.match_radius_m;
};

void run_solve_align(const SolveAlignArgs& a) {
  const std::vector<double> q = parse_double_list(a.eef_quaternion, "--eef-quaternion", 4);
  const Eigen::Vector4d wxyz(q[0], q[1], q[2], q[3]);
  if (!(wxyz.norm() > 1e-9)) throw UsageError("--eef-quaternion", "zero quaternion");
  const Eigen::Matrix3d R_eef = quaternion_from_wxyz(wxyz).toRotationMatrix();
  if (a.solver != "closed-form" && a.solver != "robust")
    throw UsageError("--solver", "expected closed-form or robust");
  if ((a.actor.empty()) != (a.target.empty()))
    throw UsageError("--actor/--target", "give both or neither");
  RobustAlignmentOptions ro;
  const std::optional<RobustLoss> loss = robust_loss_from_string(a.loss);
  if (!loss)
    throw UsageError("--loss", "expected " + names_of(kRobustLossNames) + "; got '" + a.loss + "'");
  ro.loss = *loss;

  const InteractionGraph graph = read_graph_json(a.graph);
  std::optional<Scene> scene;
  std::vector<std::string> node_for_object;
  if (!a.scene.empty()) {
    scene = load_scene(a.scene);
    if (!scene->truth)
      throw InputError(a.scene, "ground_truth",
                       "--scene was given for Aff but has no ground truth");
    node_for_object = match_nodes_to_truth(graph, *scene->truth, a.match_radius_m);
  }
  std::vector<const GraphEdge*> edges;
  for (const auto& e : graph.edges) {
    if (!a.actor.empty() ? (e.actor == a.actor && e.target == a.target) : !e.constraints.empty())
      edges.push_back(&e);
  }
  if (!a.actor.empty() && edges.empty()) {
    throw InputError(a.graph, "edges", "no edge " + a.actor + " -> " + a.target);
  }

  std::vector<std::string> header = {
      "actor",         "target",        "action",        "n_constraints",
      "rstar_qw",      "rstar_qx",      "rstar_qy",      "rstar_qz",
      "eef_target_qw", "eef_target_qx", "eef_target_qy", "eef_target_qz",
      "angle_rad",     "residual_max",  "residuals",     "degenerate"};
  if (scene) header.insert(header.end(), {"aff_success", "aff_error_rad"});
  AtomicFileWriter w(a.out);
  CsvWriter csv(w.stream(), header);
  for (const GraphEdge* e : edges) {
    const GraphNode& an = *graph.find_node(e->actor);
    const GraphNode& tn = *graph.find_node(e->target);
    std::vector<AlignmentTerm> terms;
    for (const auto& c : e->constraints) {
      AlignmentTerm t;
      t.a = an.axes_world.col(c.actor_axis);
      t.b = tn.axes_world.col(c.target_axis);
      t.sign = c.sign;
      terms.push_back(t);
    }
    const AlignmentResult r =
        a.solver == "robust" ? solve_alignment_robust(terms, ro) : solve_alignment(terms);
    const Eigen::Vector4d rq = quaternion_to_wxyz(Eigen::Quaterniond(r.rotation));
    const Eigen::Vector4d eq = quaternion_to_wxyz(Eigen::Quaterniond(r.rotation * R_eef));
    double worst = 0.0;
    std::string residuals;
    for (double x : r.residuals) {
      worst = std::max(worst, x);
      residuals += (residuals.empty() ? "" : ";") + format_double(x);
    }
    csv.cell(e->actor).cell(e->target).cell(e->action).cell(e->constraints.size());
    for (int k = 0; k < 4; ++k) csv.cell(rq(k));
    for (int k = 0; k < 4; ++k) csv.cell(eq(k));
    // angle of the EEF change: geodesic(R_eef, R* R_eef) = angle of R*
    csv.cell(r.angle_from_reference_rad).cell(worst).cell(residuals).cell(r.degenerate);
    if (scene) {
      const RelationTruth* rel = nullptr;
      for (const auto& t : scene->truth->relations) {
        for (std::size_t i = 0; i < scene->truth->objects.size(); ++i) {
          if (scene->truth->objects[i].name != t.actor || node_for_object[i] != e->actor) continue;
          for (std::size_t j = 0; j < scene->truth->objects.size(); ++j)
            if (scene->truth->objects[j].name == t.target && node_for_object[j] == e->target)
              rel = &t;
        }
      }
      if (rel) {
        const double err = constraint_error_rad(r.rotation, *rel, *scene->truth);
        csv.cell(err <= a.aff_tolerance_rad).cell(err);
      } else {
        csv.cell("").cell("");  // no true relation for this edge
      }
    }
    csv.end_row();
  }
  w.commit();
  spdlog::info("{} edge(s) -> {}", edges.size(), a.out);
}

}  // namespace

void add_solve_align_command(CLI::App& sub) {
  auto a = std::make_shared<SolveAlignArgs>();
  sub.add_option("--graph", a->graph, "graph.json (from build-graph)")->required();
  sub.add_option("--out", a->out, "align.csv to write")->required();
  sub.add_option("--eef-quaternion", a->eef_quaternion,
                 "current EEF orientation w,x,y,z (world); default: TCP pointing down")
      ->capture_default_str();
  sub.add_option("--actor", a->actor, "only this edge: actor node id (with --target)");
  sub.add_option("--target", a->target, "only this edge: target node id (with --actor)");
  sub.add_option("--scene", a->scene, "scene folder with ground truth: adds aff_success per edge");
  sub.add_option("--solver", a->solver, "closed-form (SVD) or robust (Ceres, robust loss)")
      ->capture_default_str();
  sub.add_option("--loss", a->loss, "robust solver loss: none, huber, cauchy")
      ->capture_default_str();
  sub.add_option("--aff-tolerance-rad", a->aff_tolerance_rad,
                 "largest constraint angle counted as right")
      ->capture_default_str();
  sub.callback([a] { run_solve_align(*a); });
}

}  // namespace tasc::cli
