#include "tasc/graph/graph_io.hpp"

#include <sstream>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/scene/constraint_json.hpp"

namespace tasc {

namespace {

constexpr int kFormatVersion = 1;
constexpr std::size_t kMaxNodes = 1000;
constexpr std::size_t kMaxEdges = 100000;
constexpr std::uint64_t kMaxLabelId = 65535;  // 16-bit labels.png

Eigen::Vector3d vec3(const Json& v, const std::string& source, const std::string& where) {
  return require_matrix(v, 1, 3, source, where).row(0).transpose();
}

OrderedJson vec_json(const Eigen::Vector3d& v) { return OrderedJson::array({v.x(), v.y(), v.z()}); }

}  // namespace

InteractionGraph graph_from_json_text(const std::string& text, const std::string& source) {
  const Json j = parse_json(text, source);
  if (!j.is_object()) throw InputError(source, "/", "expected a JSON object");
  const std::string format = require_string(j, "format", source, "");
  if (format != "tasc-graph")
    throw InputError(source, "/format", "expected \"tasc-graph\", got \"" + format + "\"");
  const double version = require_number(j, "format_version", source, "");
  if (version != kFormatVersion) {
    throw InputError(source, "/format_version",
                     "this tool reads version " + std::to_string(kFormatVersion));
  }
  InteractionGraph g;
  g.scene = require_string(j, "scene", source, "");
  if (j.contains("provenance")) {
    const Json& p = j["provenance"];
    if (!p.is_object()) throw InputError(source, "/provenance", "expected an object");
    for (auto it = p.begin(); it != p.end(); ++it) {
      g.provenance[it.key()] = it->is_string() ? it->get<std::string>() : it->dump();
    }
  }
  if (j.contains("world_from_cam")) {
    g.world_from_cam =
        pose_from_matrix(require_matrix(j["world_from_cam"], 4, 4, source, "/world_from_cam"),
                         source, "/world_from_cam");
  }
  const Json& nodes = require(j, "nodes", source, "");
  if (!nodes.is_array()) throw InputError(source, "/nodes", "expected a list");
  if (nodes.size() > kMaxNodes)
    throw InputError(source, "/nodes", "more than " + std::to_string(kMaxNodes) + " nodes");
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string w = "/nodes/" + std::to_string(i);
    const Json& n = nodes[i];
    GraphNode node;
    node.id = require_string(n, "id", source, w);
    node.name = require_string(n, "name", source, w);
    node.centre_world = vec3(require(n, "centre_m", source, w), source, w + "/centre_m");
    // "axes": [axis0, axis1, axis2], each a unit vector in world: the rows are the matrix columns.
    node.axes_world =
        require_matrix(require(n, "axes", source, w), 3, 3, source, w + "/axes").transpose();
    node.extents_m = vec3(require(n, "extents_m", source, w), source, w + "/extents_m");
    const Json& pc = require(n, "point_count", source, w);
    if (!pc.is_number_unsigned())
      throw InputError(source, w + "/point_count", "expected a non-negative integer");
    node.point_count = pc.get<std::size_t>();
    if (n.contains("label_id")) {
      const Json& l = n["label_id"];
      if (!l.is_number_unsigned() || l.get<std::uint64_t>() > kMaxLabelId)
        throw InputError(source, w + "/label_id", "expected an integer 0..65535");
      node.label_id = l.get<int>();
    }
    g.nodes.push_back(std::move(node));
  }
  const Json& edges = require(j, "edges", source, "");
  if (!edges.is_array()) throw InputError(source, "/edges", "expected a list");
  if (edges.size() > kMaxEdges) throw InputError(source, "/edges", "too many edges");
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::string w = "/edges/" + std::to_string(i);
    const Json& e = edges[i];
    GraphEdge edge;
    edge.actor = require_string(e, "actor", source, w);
    edge.action = require_string(e, "action", source, w);
    edge.target = require_string(e, "target", source, w);
    edge.constraints =
        constraints_from_json(require(e, "constraints", source, w), source, w + "/constraints");
    if (e.contains("constraints_known")) {
      if (!e["constraints_known"].is_boolean())
        throw InputError(source, w + "/constraints_known", "expected true or false");
      edge.constraints_known = e["constraints_known"].get<bool>();
    } else {
      edge.constraints_known = !edge.constraints.empty();
    }
    g.edges.push_back(std::move(edge));
  }
  g.validate(source);
  return g;
}

InteractionGraph read_graph_json(const std::filesystem::path& path) {
  return graph_from_json_text(read_text_file(path), path.string());
}

std::string graph_to_json_text(const InteractionGraph& g) {
  OrderedJson j;
  j["format"] = "tasc-graph";
  j["format_version"] = kFormatVersion;
  j["scene"] = g.scene;
  OrderedJson prov = OrderedJson::object();
  for (const auto& [k, v] : g.provenance) prov[k] = v;
  j["provenance"] = prov;
  if (g.world_from_cam) {
    OrderedJson m = OrderedJson::array();
    for (int r = 0; r < 4; ++r)
      m.push_back(
          OrderedJson::array({g.world_from_cam->matrix()(r, 0), g.world_from_cam->matrix()(r, 1),
                              g.world_from_cam->matrix()(r, 2), g.world_from_cam->matrix()(r, 3)}));
    j["world_from_cam"] = std::move(m);
  }
  OrderedJson nodes = OrderedJson::array();
  OrderedJson labels = OrderedJson::object();
  for (const auto& n : g.nodes) {
    OrderedJson o;
    o["id"] = n.id;
    o["name"] = n.name;
    o["centre_m"] = vec_json(n.centre_world);
    o["axes"] = OrderedJson::array({vec_json(n.axes_world.col(0)), vec_json(n.axes_world.col(1)),
                                    vec_json(n.axes_world.col(2))});
    o["extents_m"] = vec_json(n.extents_m);
    o["point_count"] = n.point_count;
    if (n.label_id > 0) {
      o["label_id"] = n.label_id;
      labels[std::to_string(n.label_id)] = n.id;
    }
    nodes.push_back(std::move(o));
  }
  j["nodes"] = std::move(nodes);
  // The scene format's label table ("<id>": name) for the run's labels.png.
  if (!labels.empty()) j["labels"] = std::move(labels);
  OrderedJson edges = OrderedJson::array();
  for (const auto& e : g.edges) {
    OrderedJson o;
    o["actor"] = e.actor;
    o["action"] = e.action;
    o["target"] = e.target;
    o["constraints"] = constraints_to_json(e.constraints);
    o["constraints_known"] = e.constraints_known;
    edges.push_back(std::move(o));
  }
  j["edges"] = std::move(edges);
  OrderedJson cand;
  cand["grasp"] = g.grasp_candidates(CandidateRule::kGraph);
  OrderedJson inter = OrderedJson::object();
  for (const auto& n : g.nodes) {
    if (g.out_degree(n.id) > 0) inter[n.id] = g.interaction_candidates(n.id, CandidateRule::kGraph);
  }
  cand["interaction"] = std::move(inter);
  j["candidates"] = std::move(cand);
  return j.dump(2) + "\n";
}

void write_graph_json(const InteractionGraph& g, const std::filesystem::path& path) {
  write_file_atomically(path, graph_to_json_text(g));
}

namespace {
std::string dot_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}
}  // namespace

std::string graph_to_dot(const InteractionGraph& g) {
  std::ostringstream o;
  o << "digraph \"" << dot_escape(g.scene)
    << "\" {\n  rankdir=LR;\n  node [shape=box, style=rounded];\n";
  for (const auto& n : g.nodes) {
    o << "  \"" << dot_escape(n.id) << "\" [label=\"" << dot_escape(n.name) << "\"";
    if (g.out_degree(n.id) > 0) o << ", penwidth=2";
    o << "];\n";
  }
  for (const auto& e : g.edges) {
    o << "  \"" << dot_escape(e.actor) << "\" -> \"" << dot_escape(e.target) << "\" [label=\""
      << dot_escape(e.action);
    if (!e.constraints.empty()) {
      o << "\\n";
      for (std::size_t k = 0; k < e.constraints.size(); ++k) {
        const auto& c = e.constraints[k];
        o << (k ? " " : "") << "[" << c.actor_axis << "," << c.target_axis << ","
          << (c.sign > 0 ? "+1" : "-1") << "]";
      }
    }
    o << "\"];\n";
  }
  o << "}\n";
  return o.str();
}

void write_graph_dot(const InteractionGraph& g, const std::filesystem::path& path) {
  write_file_atomically(path, graph_to_dot(g));
}

}  // namespace tasc
