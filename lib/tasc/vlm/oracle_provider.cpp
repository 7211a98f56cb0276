// The oracle answers from the scene's ground truth, so that the rest of the pipeline can be
// scored without a model, and robustness studies can inject known errors. Its replies go through
// the same parser as a model's (it writes the tagged text, then parses it).
#include <algorithm>
#include <cmath>
#include <mutex>
#include <set>
#include <sstream>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/vlm/providers_internal.hpp"

namespace tasc {

namespace {

// FNV-1a: a stable hash, so each scene and pair draws its own errors whatever the order of calls.
std::uint64_t stable_hash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

std::string relation_key(const RelationTruth& r) {
  return r.actor + "-" + r.action + "-" + r.target;
}

}  // namespace

const std::vector<OraclePairPolicy>& oracle_pair_policies() {
  // Per target category (object library): what a person would do with an object held over it.
  // Axis 2 is the table normal of both objects; axis 0 the held object's long axis (tip -> cap
  // for markers and tubes, as in marker -> mug).
  static const std::vector<OraclePairPolicy> table = {
      {"mug",
       "insert",
       {{0, 2, 1}},
       "an opening on top: the held object goes in along its long axis"},
      {"cup",
       "insert",
       {{0, 2, 1}},
       "an opening on top: the held object goes in along its long axis"},
      {"bottle",
       "insert",
       {{0, 2, 1}},
       "a narrow opening on top: the held object goes in along its long axis"},
      {"bowl", "put in", {{2, 2, 1}}, "a wide opening: the held object goes in upright"},
      {"plate", "put on", {{2, 2, 1}}, "a flat top: the held object is put on it upright"},
      {"peg_block", "put on", {{2, 2, 1}}, "a flat top: the held object is put on it upright"},
      {"box", "put on", {{2, 2, 1}}, "a flat top: the held object is put on it upright"},
      {"can", "put on", {{2, 2, 1}}, "a flat top: the held object is put on it upright"},
      {"scale", "put on", {{2, 2, 1}}, "a flat top: the held object is put on it upright"},
      {"banana", "put on", {{2, 2, 1}}, "no opening, no flat top: put on it, kept upright"},
      {"hammer", "put on", {{2, 2, 1}}, "no opening, no flat top: put on it, kept upright"},
      {"marker", "put on", {{2, 2, 1}}, "no opening, no flat top: put on it, kept upright"},
      {"tube", "put on", {{2, 2, 1}}, "no opening, no flat top: put on it, kept upright"},
  };
  return table;
}

const OraclePairPolicy& oracle_pair_policy(const std::string& category,
                                           const std::map<std::string, double>& shape) {
  for (const OraclePairPolicy& p : oracle_pair_policies())
    if (p.category == category) return p;
  // A category the table does not know: from its shape, an opening when it has a wall.
  static const OraclePairPolicy opening{
      "", "insert", {{0, 2, 1}}, "an unknown category with a wall: an opening"};
  static const OraclePairPolicy flat{
      "", "put on", {{2, 2, 1}}, "an unknown category without a wall: put on it upright"};
  return shape.count("wall") ? opening : flat;
}

namespace {

class OracleProvider final : public VlmProvider {
 public:
  explicit OracleProvider(const OracleErrors& e) : errors_(e) {}
  VlmKind kind() const override { return VlmKind::kOracle; }
  const OracleLog* oracle_log() const override { return &log_; }

  VlmSceneReply query_scene(const SceneQuery& q) override {
    const SceneTruth& truth = require_truth(q.truth, q.scene_id);
    Rng rng = Rng(errors_.seed).fork(stable_hash("scene:" + q.scene_id));
    std::ostringstream text;
    text << "<output1>\n";
    for (std::size_t i = 0; i < truth.objects.size(); ++i) {
      text << i << "-" << truth.objects[i].name;
      // Like a grounding-capable model, point at each object: its centre projected into the image.
      if (q.camera && q.camera->world_from_cam) {
        const Eigen::Vector3d p_cam =
            q.camera->world_from_cam->inverse() * truth.objects[i].world_from_object.translation();
        if (p_cam.z() > 1e-6) {
          const Eigen::Vector2d uv = project_to_pixel(*q.camera, p_cam);
          text << " [" << std::lround(uv.x()) << ", " << std::lround(uv.y()) << "]";
        }
      }
      text << "\n";
    }
    text << "</output1>\n<output2>\n";
    auto index_of = [&](const std::string& name) {
      for (std::size_t i = 0; i < truth.objects.size(); ++i)
        if (truth.objects[i].name == name) return static_cast<int>(i);
      throw InputError(q.scene_id, "ground_truth/relations",
                       "relation names unknown object '" + name + "'");
    };
    std::set<std::pair<int, int>> related;
    for (const auto& r : truth.relations) {
      const int a = index_of(r.actor), t = index_of(r.target);
      related.insert({a, t});
      if (rng.bernoulli(errors_.drop_relation)) {
        record(log_.dropped, relation_key(r));
        continue;
      }
      text << a << "-" << r.action << "-" << t << "\n";
    }
    const int n = static_cast<int>(truth.objects.size());
    if (n >= 2 && rng.bernoulli(errors_.spurious_relation)) {
      std::vector<std::pair<int, int>> free_pairs;
      for (int a = 0; a < n; ++a)
        for (int t = 0; t < n; ++t)
          if (a != t && !related.count({a, t})) free_pairs.push_back({a, t});
      if (!free_pairs.empty()) {
        const auto [a, t] = free_pairs[static_cast<std::size_t>(
            rng.uniform_int(0, static_cast<std::int64_t>(free_pairs.size()) - 1))];
        text << a << "-place-" << t << "\n";
        record(log_.spurious, truth.objects[a].name + "-place-" + truth.objects[t].name);
      }
    }
    text << "</output2>\n";
    return parse_scene_reply(text.str(), "oracle reply for scene " + q.scene_id);
  }

  std::vector<AxisConstraint> query_constraints(const ConstraintQuery& q) override {
    const SceneTruth& truth = require_truth(q.truth, q.scene_id);
    const RelationTruth* rel = find_relation(truth, q);
    if (!rel) return {};  // a spurious relation: the oracle sees no constraint
    return answer(q, *rel, relation_key(*rel));
  }

  PairReply query_pair(const ConstraintQuery& q) override {
    const SceneTruth& truth = require_truth(q.truth, q.scene_id);
    // A pair with a true relation gets the truth (as a model that understood the scene would);
    // any other pair the pair policy's plausible use of the target, never no answer.
    if (const RelationTruth* rel = find_relation(truth, q))
      return {rel->action, answer(q, *rel, relation_key(*rel))};
    const ObjectTruth* target = find_object(truth, q.target_name);
    find_object(truth, q.actor_name);
    const OraclePairPolicy& policy = oracle_pair_policy(target->category, target->shape_params);
    const RelationTruth guessed{q.actor_name, policy.action, q.target_name, policy.constraints};
    return {policy.action, answer(q, guessed, "pair:" + relation_key(guessed))};
  }

 private:
  static const RelationTruth* find_relation(const SceneTruth& truth, const ConstraintQuery& q) {
    for (const auto& r : truth.relations)
      if (r.actor == q.actor_name && r.target == q.target_name) return &r;
    return nullptr;
  }
  // The relation's constraints (true-object axes) expressed in the perceived axes of the query,
  // with the configured errors injected, through the parser like a model's reply.
  std::vector<AxisConstraint> answer(const ConstraintQuery& q, const RelationTruth& rel,
                                     const std::string& key) {
    const SceneTruth& truth = *q.truth;
    const ObjectTruth* actor = find_object(truth, rel.actor);
    const ObjectTruth* target = find_object(truth, rel.target);
    Rng rng =
        Rng(errors_.seed)
            .fork(stable_hash("pair:" + q.scene_id + "/" + q.actor_name + "/" + q.target_name));
    std::vector<AxisConstraint> out;
    for (const auto& c : rel.constraints) {
      // Express the true constraint in the perceived axes: the perceived axis closest to the
      // true one (up to sign) takes its index, and the signs fold into s.
      const auto [ia, sa] = closest_axis(q.actor_axes_world, actor->axes_world().col(c.actor_axis));
      const auto [it, st] =
          closest_axis(q.target_axes_world, target->axes_world().col(c.target_axis));
      out.push_back({ia, it, c.sign * sa * st});
    }
    bool corrupted = false;
    for (auto& c : out) {
      if (rng.bernoulli(errors_.flip_sign)) {
        c.sign = -c.sign;
        corrupted = true;
      }
      if (rng.bernoulli(errors_.swap_axis)) {
        c.actor_axis = (c.actor_axis + 1 + static_cast<int>(rng.uniform_int(0, 1))) % 3;
        corrupted = true;
      }
    }
    if (corrupted) record(log_.corrupted, key);
    std::ostringstream text;
    text << "<output>[";
    for (std::size_t k = 0; k < out.size(); ++k) {
      text << (k ? ", " : "") << "[" << out[k].actor_axis << ", " << out[k].target_axis << ", "
           << out[k].sign << "]";
    }
    text << "]</output>";
    return parse_constraint_reply(text.str(),
                                  "oracle reply for " + q.actor_name + " -> " + q.target_name);
  }
  static const ObjectTruth* find_object(const SceneTruth& t, const std::string& name) {
    for (const auto& o : t.objects)
      if (o.name == name) return &o;
    throw InputError("ground truth", "relations", "relation names unknown object '" + name + "'");
  }
  static std::pair<int, int> closest_axis(const Eigen::Matrix3d& axes, const Eigen::Vector3d& v) {
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(axes.col(k).dot(v)) > std::abs(axes.col(best).dot(v))) best = k;
    return {best, axes.col(best).dot(v) >= 0.0 ? 1 : -1};
  }
  static const SceneTruth& require_truth(const SceneTruth* t, const std::string& scene) {
    if (!t)
      throw InputError(scene, "ground_truth", "the oracle VLM needs a scene with ground truth");
    return *t;
  }
  void record(std::vector<std::string>& list, const std::string& item) {
    std::lock_guard<std::mutex> lock(mutex_);
    list.push_back(item);
  }
  OracleErrors errors_;
  OracleLog log_;
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<VlmProvider> make_oracle_provider(const OracleErrors& errors) {
  return std::make_unique<OracleProvider>(errors);
}

}  // namespace tasc
