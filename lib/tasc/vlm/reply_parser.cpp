#include "tasc/vlm/reply_parser.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <set>
#include <sstream>
#include <utility>

#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/scene/constraint_json.hpp"

namespace tasc {

namespace {

constexpr std::size_t kMaxReplyBytes = 1 << 20;  // a reply longer than 1 MiB is not a reply
constexpr int kMaxObjects = 256;
constexpr std::size_t kMaxNameLength = 128;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Trims, collapses inner whitespace runs to one space.
std::string normalise_words(const std::string& s) {
  std::string out;
  bool space = false;
  for (char c : trim(s)) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = true;
      continue;
    }
    if (space && !out.empty()) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

// Printable text only: control characters, quotes used for code, or braces mean this is not a
// name or verb.
bool is_plain_words(const std::string& s) {
  if (s.empty() || s.size() > kMaxNameLength) return false;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) return false;
    if (c == '(' || c == ')' || c == '{' || c == '}' || c == '[' || c == ']' || c == ';' ||
        c == '=' || c == '<' || c == '>' || c == '`' || c == '"' || c == '\\') {
      return false;
    }
  }
  return true;
}

std::string strip_code_fences(const std::string& text) {
  std::istringstream in(text);
  std::string out, line;
  while (std::getline(in, line)) {
    if (trim(line).rfind("```", 0) == 0) continue;
    out += line;
    out += '\n';
  }
  return out;
}

// Content between <tag> and </tag> (the closing tag may be missing: then up to the next '<tag'
// of any kind or the end). nullopt when the opening tag is absent.
std::optional<std::string> tagged_block(const std::string& text, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const auto b = text.find(open);
  if (b == std::string::npos) return std::nullopt;
  if (text.find(open, b + open.size()) != std::string::npos) return std::string("\x01dup");
  const auto start = b + open.size();
  auto e = text.find(close, start);
  if (e == std::string::npos) e = text.find("<output", start);
  return text.substr(start, e == std::string::npos ? std::string::npos : e - start);
}

std::vector<std::pair<int, std::string>> non_empty_lines(const std::string& block) {
  std::vector<std::pair<int, std::string>> lines;
  std::istringstream in(block);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = trim(line);
    // Tolerate list decorations models add: "- ", "* ", "1. " is NOT stripped (it is an index).
    if (line.rfind("- ", 0) == 0 || line.rfind("* ", 0) == 0) line = trim(line.substr(2));
    if (!line.empty()) lines.emplace_back(n, line);
  }
  return lines;
}

std::optional<int> small_index(const std::string& token) {
  const std::string t = trim(token);
  if (t.empty() || t.size() > 4) return std::nullopt;
  for (char c : t)
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  return std::stoi(t);
}

void validate_scene(VlmSceneReply& reply, const std::string& source) {
  if (reply.objects.empty()) throw InputError(source, "objects", "the reply names no objects");
  if (static_cast<int>(reply.objects.size()) > kMaxObjects) {
    throw InputError(source, "objects", "more than " + std::to_string(kMaxObjects) + " objects");
  }
  std::set<int> indices;
  std::set<std::string> names;
  for (const auto& o : reply.objects) {
    if (!indices.insert(o.index).second) {
      throw InputError(source, "objects",
                       "object index " + std::to_string(o.index) + " appears twice");
    }
    if (!names.insert(o.name).second) {
      throw InputError(source, "objects", "object name '" + o.name + "' appears twice");
    }
  }
  std::set<std::tuple<int, std::string, int>> seen;
  for (const auto& r : reply.relations) {
    const std::string what =
        std::to_string(r.actor) + "-" + r.action + "-" + std::to_string(r.target);
    if (!indices.count(r.actor)) {
      throw InputError(
          source, "relations",
          "'" + what + "': actor index " + std::to_string(r.actor) + " is not a listed object");
    }
    if (!indices.count(r.target)) {
      throw InputError(
          source, "relations",
          "'" + what + "': target index " + std::to_string(r.target) + " is not a listed object");
    }
    if (r.actor == r.target) {
      throw InputError(source, "relations", "'" + what + "': an object cannot act on itself");
    }
    if (!seen.insert({r.actor, r.action, r.target}).second) {
      throw InputError(source, "relations", "'" + what + "' appears twice");
    }
  }
}

VlmSceneReply parse_tagged_scene(const std::string& text, const std::string& source) {
  const auto objects_block = tagged_block(text, "output1");
  const auto relations_block = tagged_block(text, "output2");
  if (!objects_block) throw InputError(source, "<output1>", "missing the object list tag");
  if (!relations_block) throw InputError(source, "<output2>", "missing the interaction list tag");
  if (*objects_block == "\x01dup") throw InputError(source, "<output1>", "tag appears twice");
  if (*relations_block == "\x01dup") throw InputError(source, "<output2>", "tag appears twice");
  VlmSceneReply reply;
  for (const auto& [n, line] : non_empty_lines(*objects_block)) {
    const std::string field = "<output1> line " + std::to_string(n);
    const auto dash = line.find('-');
    const auto index = dash == std::string::npos ? std::nullopt : small_index(line.substr(0, dash));
    std::string rest = dash == std::string::npos ? "" : line.substr(dash + 1);
    VlmObject obj;
    // A trailing [..] group is a 2-D hint: parsed as numbers, never evaluated.
    const auto open = rest.rfind('[');
    const std::string trimmed = trim(rest);
    if (open != std::string::npos && !trimmed.empty() && trimmed.back() == ']') {
      const std::string group = rest.substr(open + 1, rest.rfind(']') - open - 1);
      std::vector<double> v;
      std::stringstream ss(group);
      std::string tok;
      bool ok = true;
      while (std::getline(ss, tok, ',')) {
        const auto d = parse_double(tok);
        if (!d || std::abs(*d) > 1e5)
          ok = false;
        else
          v.push_back(*d);
      }
      if (!ok || (v.size() != 2 && v.size() != 4)) {
        throw InputError(
            source, field,
            "a 2-D hint must be [u, v] or [u0, v0, u1, v1], got '[" + group.substr(0, 60) + "]'");
      }
      if (v.size() == 4)
        obj.box_px = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
      else
        obj.point_px = Eigen::Vector2d(v[0], v[1]);
      rest = rest.substr(0, open);
    }
    obj.name = normalise_words(rest);
    if (!index || !is_plain_words(obj.name)) {
      throw InputError(source, field,
                       "expected 'Index-Name' (e.g. '0-hammer'), got '" + line.substr(0, 80) + "'");
    }
    obj.index = *index;
    reply.objects.push_back(std::move(obj));
  }
  for (const auto& [n, line] : non_empty_lines(*relations_block)) {
    const std::string field = "<output2> line " + std::to_string(n);
    const auto first = line.find('-');
    const auto last = line.rfind('-');
    std::optional<int> actor, target;
    std::string action;
    if (first != std::string::npos && last != first) {
      actor = small_index(line.substr(0, first));
      target = small_index(line.substr(last + 1));
      action = normalise_words(line.substr(first + 1, last - first - 1));
    }
    if (!actor || !target || !is_plain_words(action)) {
      throw InputError(source, field,
                       "expected 'ActorIndex-action-TargetIndex' (e.g. '0-hit-1'), got '" +
                           line.substr(0, 80) + "'");
    }
    reply.relations.push_back({*actor, action, *target});
  }
  return reply;
}

int json_index(const Json& v, const std::vector<VlmObject>& objects, const std::string& source,
               const std::string& field) {
  if (v.is_number_integer()) {
    const auto i = v.get<long long>();
    if (i < 0 || i > 9999) throw InputError(source, field, "index out of range");
    return static_cast<int>(i);
  }
  if (v.is_string()) {
    const std::string name = normalise_words(v.get<std::string>());
    for (const auto& o : objects)
      if (o.name == name) return o.index;
    throw InputError(source, field, "'" + name.substr(0, 80) + "' is not a listed object");
  }
  throw InputError(source, field, "expected an object index or name");
}

VlmSceneReply parse_json_scene(const Json& j, const std::string& source) {
  VlmSceneReply reply;
  const Json& objs = require(j, "objects", source, "");
  if (!objs.is_array()) throw InputError(source, "/objects", "expected a list");
  for (std::size_t k = 0; k < objs.size(); ++k) {
    const std::string field = "/objects/" + std::to_string(k);
    const Json& o = objs[k];
    VlmObject obj;
    if (o.is_string()) {
      obj.index = static_cast<int>(k);
      obj.name = normalise_words(o.get<std::string>());
    } else if (o.is_object()) {
      const Json& idx = require(o, "index", source, field);
      if (!idx.is_number_integer() || idx.get<long long>() < 0 || idx.get<long long>() > 9999) {
        throw InputError(source, field + "/index", "expected a non-negative integer");
      }
      obj.index = static_cast<int>(idx.get<long long>());
      obj.name = normalise_words(require_string(o, "name", source, field));
      for (const char* key : {"bbox_2d", "box_2d"}) {
        if (o.contains(key))
          obj.box_px = require_matrix(o[key], 1, 4, source, field + "/" + key).row(0).transpose();
      }
      if (o.contains("point_2d"))
        obj.point_px =
            require_matrix(o["point_2d"], 1, 2, source, field + "/point_2d").row(0).transpose();
    } else {
      throw InputError(source, field, "expected a name or {\"index\", \"name\"}");
    }
    if (!is_plain_words(obj.name))
      throw InputError(source, field, "object name is empty or not plain text");
    reply.objects.push_back(std::move(obj));
  }
  if (j.contains("relations")) {
    const Json& rels = j["relations"];
    if (!rels.is_array()) throw InputError(source, "/relations", "expected a list");
    for (std::size_t k = 0; k < rels.size(); ++k) {
      const std::string field = "/relations/" + std::to_string(k);
      const Json& r = rels[k];
      VlmRelation rel;
      rel.actor =
          json_index(require(r, "actor", source, field), reply.objects, source, field + "/actor");
      rel.target =
          json_index(require(r, "target", source, field), reply.objects, source, field + "/target");
      rel.action = normalise_words(require_string(r, "action", source, field));
      if (!is_plain_words(rel.action))
        throw InputError(source, field + "/action", "action is empty or not plain text");
      reply.relations.push_back(std::move(rel));
    }
  }
  return reply;
}

std::vector<AxisConstraint> reply_constraints(const Json& list, const std::string& source,
                                              const std::string& where) {
  ConstraintListOptions o;
  o.accept_integral_floats = true;  // models write 1.0 for 1; 1.5 is not an index
  return constraints_from_json(list, source, where, o);
}

std::optional<Json> try_json(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty() || (t.front() != '{' && t.front() != '[')) return std::nullopt;
  if (t.size() > kMaxReplyBytes) return std::nullopt;
  Json j = Json::parse(t, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

void check_size(const std::string& text, const std::string& source) {
  if (text.size() > kMaxReplyBytes) throw InputError(source, "", "reply longer than 1 MiB");
  if (trim(text).empty()) throw InputError(source, "", "empty reply");
}

}  // namespace

VlmSceneReply parse_scene_reply(const std::string& raw, const std::string& source) {
  check_size(raw, source);
  const std::string text = strip_code_fences(raw);
  VlmSceneReply reply;
  if (text.find("<output1>") != std::string::npos || text.find("<output2>") != std::string::npos) {
    reply = parse_tagged_scene(text, source);
  } else if (auto j = try_json(text)) {
    if (!j->is_object()) throw InputError(source, "", "expected a JSON object with \"objects\"");
    reply = parse_json_scene(*j, source);
  } else {
    throw InputError(
        source, "",
        "not a scene reply: expected <output1>/<output2> tags or JSON with \"objects\"");
  }
  validate_scene(reply, source);
  return reply;
}

std::vector<AxisConstraint> parse_constraint_reply(const std::string& raw,
                                                   const std::string& source) {
  check_size(raw, source);
  const std::string text = strip_code_fences(raw);
  if (text.find("<output>") != std::string::npos) {
    const auto block = tagged_block(text, "output");
    if (*block == "\x01dup") throw InputError(source, "<output>", "tag appears twice");
    const std::string body = trim(*block);
    if (body.empty()) return {};
    const auto j = try_json(body);
    if (!j)
      throw InputError(source, "<output>",
                       "expected a list of [i, j, s] triples, got '" + body.substr(0, 80) + "'");
    return reply_constraints(*j, source, "<output>");
  }
  if (auto j = try_json(text)) {
    if (j->is_object())
      return reply_constraints(require(*j, "constraints", source, ""), source, "/constraints");
    return reply_constraints(*j, source, "");
  }
  throw InputError(source, "",
                   "not a constraint reply: expected <output>[[i, j, s], ...]</output> or JSON");
}

}  // namespace tasc
