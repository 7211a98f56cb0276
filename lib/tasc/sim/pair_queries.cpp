#include "tasc/sim/pair_queries.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace tasc {

bool provider_reads_images(const VlmProvider& vlm) {
  return vlm.kind() != VlmKind::kOracle && vlm.kind() != VlmKind::kNone;
}

VlmPairQueries::VlmPairQueries(std::shared_ptr<VlmProvider> vlm, PairQueryScene scene,
                               const InteractionGraph& graph,
                               std::vector<Eigen::Matrix3Xd> node_points_world)
    : vlm_(std::move(vlm)),
      scene_(std::move(scene)),
      graph_(graph),
      points_(std::move(node_points_world)) {
  if (!vlm_) throw std::invalid_argument("VlmPairQueries: no provider");
  points_.resize(graph_.nodes.size());
}

std::vector<AxisConstraint> VlmPairQueries::constraints(const std::string& held,
                                                        const std::string& target) const {
  const int h = graph_.node_index(held), t = graph_.node_index(target);
  if (h < 0 || t < 0)
    throw std::invalid_argument("VlmPairQueries: unknown node '" + held + "' or '" + target + "'");
  std::lock_guard<std::mutex> lock(mutex_);
  const auto key = std::make_pair(held, target);
  if (const auto it = cache_.find(key); it != cache_.end()) return it->second.constraints;
  const auto hu = static_cast<std::size_t>(h), tu = static_cast<std::size_t>(t);
  const ConstraintQuery q =
      make_constraint_query(scene_, graph_.nodes[hu], points_[hu], graph_.nodes[tu], points_[tu],
                            kPairQueryAction, provider_reads_images(*vlm_));
  PairReply reply = vlm_->query_pair(q);
  spdlog::debug("{}: pair query {} -> {}: {} ({} constraints)", scene_.id, held, target,
                reply.action.empty() ? "-" : reply.action, reply.constraints.size());
  return cache_.emplace(key, std::move(reply)).first->second.constraints;
}

void VlmPairQueries::ask_all() const {
  for (const GraphNode& held : graph_.nodes)
    for (const GraphNode& target : graph_.nodes)
      if (held.id != target.id) constraints(held.id, target.id);
}

std::vector<PairAnswer> VlmPairQueries::answers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<PairAnswer> out;
  for (const auto& [key, reply] : cache_) out.push_back({key.first, key.second, reply});
  return out;
}

}  // namespace tasc
