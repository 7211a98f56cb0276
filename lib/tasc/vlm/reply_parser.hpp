#pragma once
// Parsing of VLM replies. Model output is untrusted text: it is never evaluated, every index and
// sign is validated, and a malformed reply throws InputError naming the file it came from and the
// line or field that is wrong (CLI exit code 3).
//
// Accepted formats (see docs/formats.md, "VLM replies"):
//  * scene call, TASC tagged text:
//      <output1>            one object per line: `Index-Name`       e.g. `0-hammer`, `3-wooden
//      block`,
//                           optionally with a 2-D box or point: `0-hammer [12, 40, 96, 130]`
//      </output1>
//      <output2>            one candidate per line: `Actor-action-Target`, indices into output1,
//      </output2>           the action may hold spaces or hyphens: `2-pour into-5`, `0-put-on-1`
//  * scene call, JSON: {"objects": ["hammer", ...] | [{"index": 0, "name": "hammer"}, ...],
//                       "relations": [{"actor": 0, "action": "hit", "target": 1}, ...]}
//    (actor/target may also be object names)
//  * constraint call, tagged: <output>[[i, j, s], ...]</output> (may be empty: [])
//  * constraint call, JSON: {"constraints": [[i, j, s], ...]} or a bare list.
// Markdown code fences around a reply are ignored.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tasc/scene/scene.hpp"

namespace tasc {

struct VlmObject {
  int index = 0;     // as the model numbered it
  std::string name;  // trimmed, inner whitespace collapsed
  // Optional 2-D grounding (Qwen-VL style), pixels of the scene image: a box u0, v0, u1, v1 or a
  // point u, v. Tagged form: `0-hammer [u0, v0, u1, v1]` or `0-hammer [u, v]`; JSON form:
  // "bbox_2d" (or "box_2d") and "point_2d".
  std::optional<Eigen::Vector4d> box_px;
  std::optional<Eigen::Vector2d> point_px;
};

struct VlmRelation {
  int actor = 0;  // VlmObject::index
  std::string action;
  int target = 0;  // VlmObject::index
};

struct VlmSceneReply {
  std::vector<VlmObject> objects;      // in reply order; indices unique
  std::vector<VlmRelation> relations;  // in reply order; no duplicates, no self-relations
};

// `source` names where the text came from (a file path, or "openai reply for <scene>").
// Throws InputError(source, field, problem).
VlmSceneReply parse_scene_reply(const std::string& text, const std::string& source);
std::vector<AxisConstraint> parse_constraint_reply(const std::string& text,
                                                   const std::string& source);

}  // namespace tasc
