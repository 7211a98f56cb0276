#include "tasc/inference/goal_tracker.hpp"

#include <algorithm>

#include "tasc/core/error.hpp"

namespace tasc {

GoalTrackerOptions GoalTrackerOptions::for_model(InferenceModel model) {
  GoalTrackerOptions o;
  switch (model) {
    case InferenceModel::kTasc:
      break;
    case InferenceModel::kTascMinus:
      o.rule = CandidateRule::kAllObjects;
      break;
    case InferenceModel::kReference:
      o.belief = BeliefOptions::reference();
      o.rule = CandidateRule::kReference;
      break;
  }
  return o;
}

GoalTracker::GoalTracker(const InteractionGraph& graph, GoalTrackerOptions options)
    : graph_(graph), options_(options), belief_(options.belief) {}

void GoalTracker::start(const Eigen::Vector3d& eef) {
  grasped_.clear();
  enter(Phase::kGrasp, eef);
}

void GoalTracker::enter(Phase phase, const Eigen::Vector3d& eef) {
  phase_ = phase;
  candidates_ = phase == Phase::kGrasp ? graph_.grasp_candidates(options_.rule)
                                       : graph_.interaction_candidates(grasped_, options_.rule);
  if (phase == Phase::kGrasp && options_.graspable) {
    const auto& ok = *options_.graspable;
    candidates_.erase(std::remove_if(candidates_.begin(), candidates_.end(),
                                     [&](const std::string& id) {
                                       return std::find(ok.begin(), ok.end(), id) == ok.end();
                                     }),
                      candidates_.end());
  }
  std::vector<Eigen::Vector3d> centres;
  for (const auto& id : candidates_) centres.push_back(graph_.find_node(id)->centre_world);
  belief_.reset(centres, eef);
}

std::string GoalTracker::nearest_node(const Eigen::Vector3d& eef) const {
  // Any node: the user may grasp an object the method did not consider a candidate.
  double best = options_.grasp_radius_m;
  std::string held;
  for (const auto& n : graph_.nodes) {
    const double d = (n.centre_world - eef).norm();
    if (d <= best) {
      best = d;
      held = n.id;
    }
  }
  return held;
}

GoalTracker::Step GoalTracker::step(const Eigen::Vector3d& eef,
                                    const Eigen::Matrix<double, 6, 1>& u, bool close_command,
                                    bool open_command) {
  bool changed = false;
  if (close_command && phase_ == Phase::kGrasp) {
    // What the hand closed on, without a hand state: the nearest object within reach.
    const std::string held = nearest_node(eef);
    if (!held.empty()) {
      grasped_ = held;
      enter(Phase::kInteraction, eef);
      changed = true;
    }
  } else if (open_command && phase_ == Phase::kInteraction) {
    grasped_.clear();
    enter(Phase::kGrasp, eef);
    changed = true;
  }
  return finish(eef, u, changed);
}

GoalTracker::Step GoalTracker::step(const Eigen::Vector3d& eef,
                                    const Eigen::Matrix<double, 6, 1>& u, const HandEvent& hand) {
  bool changed = false;
  if (hand.kind == HandEventKind::kGrasped && phase_ == Phase::kGrasp) {
    // The hand holds something: which object, when the hand does not say, by the nearest centre.
    grasped_ = graph_.find_node(hand.node) != nullptr ? hand.node : nearest_node(eef);
    if (!grasped_.empty()) {
      enter(Phase::kInteraction, eef);
      changed = true;
    }
  } else if (hand.kind == HandEventKind::kReleased && phase_ == Phase::kInteraction) {
    grasped_.clear();
    enter(Phase::kGrasp, eef);
    changed = true;
  }
  return finish(eef, u, changed);
}

GoalTracker::Step GoalTracker::finish(const Eigen::Vector3d& eef,
                                      const Eigen::Matrix<double, 6, 1>& u, bool changed) {
  Step s;
  s.phase_changed = changed;
  s.updated = belief_.update(eef, u);
  s.phase = phase_;
  s.grasped = grasped_;
  const int a = belief_.argmax();
  s.argmax = a < 0 ? "" : candidates_[static_cast<std::size_t>(a)];
  return s;
}

Eigen::VectorXd GoalTracker::node_probabilities() const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(graph_.nodes.size()));
  const Eigen::VectorXd b = belief_.probabilities();
  for (std::size_t i = 0; i < candidates_.size(); ++i)
    p(graph_.node_index(candidates_[i])) = b(static_cast<Eigen::Index>(i));
  return p;
}

}  // namespace tasc
