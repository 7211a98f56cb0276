#pragma once
// TASC-minus's pair queries (docs/replay.md "TASC-minus"): the VLM provider asked, at run time,
// about a predicted (held, target) pair with the constraints prompt and no relation from the
// graph. One answer per pair and scene, cached; safe to call from every trial thread.
#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "tasc/assist/method.hpp"
#include "tasc/graph/graph_builder.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {

struct PairAnswer {
  std::string held, target;  // node ids
  PairReply reply;
};

class VlmPairQueries final : public PairConstraintSource {
 public:
  // `graph` must outlive this; `node_points_world` per graph node (for the overlay images; may be
  // empty when the provider does not look at images).
  VlmPairQueries(std::shared_ptr<VlmProvider> vlm, PairQueryScene scene,
                 const InteractionGraph& graph, std::vector<Eigen::Matrix3Xd> node_points_world);
  std::vector<AxisConstraint> constraints(const std::string& held,
                                          const std::string& target) const override;
  std::vector<PairAnswer> answers() const;  // every pair asked so far, sorted by (held, target)
  // Asks every ordered pair of nodes now: with recorded replies, a missing one is reported before
  // any trial runs instead of in the middle of a study.
  void ask_all() const;

 private:
  std::shared_ptr<VlmProvider> vlm_;
  PairQueryScene scene_;
  const InteractionGraph& graph_;
  std::vector<Eigen::Matrix3Xd> points_;
  mutable std::mutex mutex_;
  mutable std::map<std::pair<std::string, std::string>, PairReply> cache_;
};

// Whether a provider looks at the overlay images (oracle and none do not).
bool provider_reads_images(const VlmProvider& vlm);

}  // namespace tasc
