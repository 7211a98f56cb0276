// CDR decoding driven by .msg definitions (header comment in cdr.hpp).
#include "tasc/bag/cdr.hpp"

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "tasc/bag/message_definitions.hpp"
#include "tasc/core/number_format.hpp"

namespace tasc {

// ---- Values ---------------------------------------------------------------------------------

const MsgValue& MsgValue::operator[](const std::string& name) const {
  for (const auto& [n, v] : fields)
    if (n == name) return v;
  throw std::out_of_range("message has no field '" + name + "'");
}

double MsgValue::as_double() const {
  switch (kind) {
    case Kind::kFloat:
      return f;
    case Kind::kInt:
      return static_cast<double>(i);
    case Kind::kUInt:
      return static_cast<double>(u);
    default:
      throw std::logic_error("not a number");
  }
}

bool operator==(const MsgValue& a, const MsgValue& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case MsgValue::Kind::kBool:
      return a.b == b.b;
    case MsgValue::Kind::kInt:
      return a.i == b.i;
    case MsgValue::Kind::kUInt:
      return a.u == b.u;
    case MsgValue::Kind::kFloat:
      return std::memcmp(&a.f, &b.f, sizeof(double)) == 0;
    case MsgValue::Kind::kString:
      return a.s == b.s;
    case MsgValue::Kind::kBytes:
      return a.bytes == b.bytes;
    case MsgValue::Kind::kArray:
      return a.items == b.items;
    case MsgValue::Kind::kMessage:
      return a.fields == b.fields;
  }
  return false;
}

namespace {
void append_text(const MsgValue& v, std::string& out) {
  switch (v.kind) {
    case MsgValue::Kind::kBool:
      out += v.b ? "true" : "false";
      break;
    case MsgValue::Kind::kInt:
      out += std::to_string(v.i);
      break;
    case MsgValue::Kind::kUInt:
      out += std::to_string(v.u);
      break;
    case MsgValue::Kind::kFloat:
      out += format_double(v.f);
      break;
    case MsgValue::Kind::kString:
      out += '"' + v.s + '"';
      break;
    case MsgValue::Kind::kBytes:
      out += "<" + std::to_string(v.bytes.size()) + " bytes>";
      break;
    case MsgValue::Kind::kArray:
      out += '[';
      for (std::size_t k = 0; k < v.items.size(); ++k) {
        if (k) out += ',';
        append_text(v.items[k], out);
      }
      out += ']';
      break;
    case MsgValue::Kind::kMessage:
      out += '{';
      for (std::size_t k = 0; k < v.fields.size(); ++k) {
        if (k) out += ',';
        out += v.fields[k].first + ':';
        append_text(v.fields[k].second, out);
      }
      out += '}';
      break;
  }
}
}  // namespace

std::string to_text(const MsgValue& v) {
  std::string out;
  append_text(v, out);
  return out;
}

// ---- Definitions ----------------------------------------------------------------------------

namespace {

enum class Prim {
  kBool,
  kByte,
  kChar,
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat32,
  kFloat64,
  kString,
  kMessage
};

struct PrimName {
  const char* name;
  Prim prim;
  std::size_t size;  // bytes (and alignment); strings: the length prefix
};
constexpr PrimName kPrims[] = {
    {"bool", Prim::kBool, 1},       {"byte", Prim::kByte, 1},     {"char", Prim::kChar, 1},
    {"int8", Prim::kInt8, 1},       {"uint8", Prim::kUInt8, 1},   {"int16", Prim::kInt16, 2},
    {"uint16", Prim::kUInt16, 2},   {"int32", Prim::kInt32, 4},   {"uint32", Prim::kUInt32, 4},
    {"int64", Prim::kInt64, 8},     {"uint64", Prim::kUInt64, 8}, {"float32", Prim::kFloat32, 4},
    {"float64", Prim::kFloat64, 8}, {"string", Prim::kString, 4},
};

enum class ArrayKind { kNone, kFixed, kSequence };

struct FieldDef {
  std::string name;
  Prim prim = Prim::kMessage;
  std::size_t size = 0;
  std::string message_type;  // Prim::kMessage: normalised type
  ArrayKind array = ArrayKind::kNone;
  std::size_t length = 0;  // kFixed: element count; kSequence: bound (0 = unbounded)
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::string package_of(const std::string& type) { return type.substr(0, type.find('/')); }

}  // namespace

struct MsgRegistry {
  std::map<std::string, std::vector<FieldDef>> types;
};

std::string normalise_type_name(const std::string& type) {
  const auto first = type.find('/');
  if (first == std::string::npos) return type;
  const auto last = type.rfind('/');
  if (first == last) return type.substr(0, first) + "/msg/" + type.substr(first + 1);
  return type;
}

namespace {

// One .msg text (no sections) of `type` into the registry. Throws std::invalid_argument.
void parse_one_definition(const std::string& type, const std::string& text, MsgRegistry& reg) {
  std::vector<FieldDef> fields;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    std::istringstream words(line);
    std::string type_word, name;
    words >> type_word >> name;
    if (name.empty()) throw std::invalid_argument(type + ": field line '" + line + "' has no name");
    std::string rest;
    std::getline(words, rest);
    if (name.find('=') != std::string::npos || trim(rest).rfind('=', 0) == 0)
      continue;  // a constant
    FieldDef f;
    f.name = name;
    const auto bracket = type_word.find('[');
    std::string base = type_word.substr(0, bracket);
    if (bracket != std::string::npos) {
      const std::string inside = type_word.substr(bracket + 1, type_word.size() - bracket - 2);
      if (type_word.back() != ']')
        throw std::invalid_argument(type + ": bad array type '" + type_word + "'");
      if (inside.empty()) {
        f.array = ArrayKind::kSequence;
      } else if (inside.rfind("<=", 0) == 0) {
        f.array = ArrayKind::kSequence;
        f.length = std::stoul(inside.substr(2));
      } else {
        f.array = ArrayKind::kFixed;
        f.length = std::stoul(inside);
      }
    }
    if (const auto le = base.find("<="); le != std::string::npos)
      base = base.substr(0, le);  // string<=N
    const PrimName* prim = nullptr;
    for (const PrimName& p : kPrims)
      if (base == p.name) prim = &p;
    if (prim) {
      f.prim = prim->prim;
      f.size = prim->size;
    } else if (base == "wstring") {
      throw std::invalid_argument(type + ": wstring fields are not supported");
    } else {
      f.prim = Prim::kMessage;
      if (base == "Header") base = "std_msgs/Header";
      f.message_type = normalise_type_name(
          base.find('/') == std::string::npos ? package_of(type) + "/" + base : base);
    }
    fields.push_back(std::move(f));
  }
  // rosidl gives a message without fields one uint8 so that it is never empty on the wire.
  if (fields.empty())
    fields.push_back(
        {"structure_needs_at_least_one_member", Prim::kUInt8, 1, "", ArrayKind::kNone, 0});
  reg.types[type] = std::move(fields);
}

void check_resolved(const MsgRegistry& reg) {
  for (const auto& [type, fields] : reg.types)
    for (const FieldDef& f : fields)
      if (f.prim == Prim::kMessage && !reg.types.count(f.message_type))
        throw std::invalid_argument(type + ": field '" + f.name + "' has undefined type " +
                                    f.message_type);
}

void add_definitions(const std::string& main_type, const std::string& text, MsgRegistry& reg) {
  std::istringstream in(text);
  std::string line, current = normalise_type_name(main_type), body;
  while (std::getline(in, line)) {
    if (line.rfind("====", 0) == 0) {
      parse_one_definition(current, body, reg);
      body.clear();
      current.clear();
      continue;
    }
    if (current.empty()) {
      const std::string t = trim(line);
      if (t.rfind("MSG:", 0) == 0) current = normalise_type_name(trim(t.substr(4)));
      continue;
    }
    body += line + "\n";
  }
  if (!current.empty()) parse_one_definition(current, body, reg);
}

const MsgRegistry& builtin_registry() {
  static const MsgRegistry reg = [] {
    MsgRegistry r;
    for (const BuiltinDefinition& d : builtin_message_definitions())
      add_definitions(d.type, d.text, r);
    check_resolved(r);
    return r;
  }();
  return reg;
}

// ---- Decoding -------------------------------------------------------------------------------

constexpr std::size_t kEncapsulationBytes = 4;

class CdrReader {
 public:
  CdrReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    if (size < kEncapsulationBytes)
      throw CdrError{"", "payload of " + std::to_string(size) + " bytes has no CDR header"};
    if (data[0] != 0 || (data[1] != 0 && data[1] != 1))
      throw CdrError{"", "unsupported encoding: encapsulation " + std::to_string(data[0]) + "," +
                             std::to_string(data[1]) + " (plain CDR 0,0 or 0,1 only)"};
    little_ = data[1] == 1;
    pos_ = kEncapsulationBytes;
  }
  std::size_t remaining() const { return size_ - pos_; }
  std::size_t position() const { return pos_; }
  std::size_t size() const { return size_; }

  void align(std::size_t n, const std::string& field) {
    const std::size_t offset = pos_ - kEncapsulationBytes;
    const std::size_t pad = (n - offset % n) % n;
    need(pad, field);
    pos_ += pad;
  }
  void need(std::size_t n, const std::string& field) {
    if (n > remaining())
      throw CdrError{field, "message shorter than its schema: needs " + std::to_string(n) +
                                " more bytes at offset " + std::to_string(pos_) + " of " +
                                std::to_string(size_)};
  }
  template <typename T>
  T read(const std::string& field) {
    align(sizeof(T), field);
    need(sizeof(T), field);
    unsigned char b[sizeof(T)];
    std::memcpy(b, data_ + pos_, sizeof(T));
    if (!little_) std::reverse(b, b + sizeof(T));
    pos_ += sizeof(T);
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  const std::uint8_t* take(std::size_t n, const std::string& field) {
    need(n, field);
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
  bool little_ = true;
};

MsgValue decode_message(const MsgRegistry& reg, const std::string& type, CdrReader& r,
                        const std::string& path, int depth);

MsgValue decode_scalar(const MsgRegistry& reg, const FieldDef& f, CdrReader& r,
                       const std::string& path, int depth) {
  MsgValue v;
  switch (f.prim) {
    case Prim::kBool: {
      const auto x = r.read<std::uint8_t>(path);
      if (x > 1) throw CdrError{path, "bool byte is " + std::to_string(x) + " (0 or 1)"};
      v.kind = MsgValue::Kind::kBool;
      v.b = x == 1;
      break;
    }
    case Prim::kByte:
    case Prim::kChar:
    case Prim::kUInt8:
      v.kind = MsgValue::Kind::kUInt;
      v.u = r.read<std::uint8_t>(path);
      break;
    case Prim::kUInt16:
      v.kind = MsgValue::Kind::kUInt;
      v.u = r.read<std::uint16_t>(path);
      break;
    case Prim::kUInt32:
      v.kind = MsgValue::Kind::kUInt;
      v.u = r.read<std::uint32_t>(path);
      break;
    case Prim::kUInt64:
      v.kind = MsgValue::Kind::kUInt;
      v.u = r.read<std::uint64_t>(path);
      break;
    case Prim::kInt8:
      v.kind = MsgValue::Kind::kInt;
      v.i = r.read<std::int8_t>(path);
      break;
    case Prim::kInt16:
      v.kind = MsgValue::Kind::kInt;
      v.i = r.read<std::int16_t>(path);
      break;
    case Prim::kInt32:
      v.kind = MsgValue::Kind::kInt;
      v.i = r.read<std::int32_t>(path);
      break;
    case Prim::kInt64:
      v.kind = MsgValue::Kind::kInt;
      v.i = r.read<std::int64_t>(path);
      break;
    case Prim::kFloat32:
      v.kind = MsgValue::Kind::kFloat;
      v.f = static_cast<double>(r.read<float>(path));
      break;
    case Prim::kFloat64:
      v.kind = MsgValue::Kind::kFloat;
      v.f = r.read<double>(path);
      break;
    case Prim::kString: {
      const auto n = r.read<std::uint32_t>(path);
      if (n == 0) throw CdrError{path, "string length 0 (a CDR string counts its NUL)"};
      const std::uint8_t* p = r.take(n, path);
      if (p[n - 1] != 0) throw CdrError{path, "string is not NUL-terminated"};
      v.kind = MsgValue::Kind::kString;
      v.s.assign(reinterpret_cast<const char*>(p), n - 1);
      break;
    }
    case Prim::kMessage:
      return decode_message(reg, f.message_type, r, path, depth + 1);
  }
  return v;
}

bool is_byte_like(Prim p) { return p == Prim::kByte || p == Prim::kChar || p == Prim::kUInt8; }

MsgValue decode_field(const MsgRegistry& reg, const FieldDef& f, CdrReader& r,
                      const std::string& path, int depth) {
  if (f.array == ArrayKind::kNone) return decode_scalar(reg, f, r, path, depth);
  std::size_t count = f.length;
  if (f.array == ArrayKind::kSequence) {
    count = r.read<std::uint32_t>(path);
    if (f.length && count > f.length)
      throw CdrError{path, "sequence of " + std::to_string(count) + " exceeds its bound " +
                               std::to_string(f.length)};
  }
  // Every element takes at least one byte: a count beyond the payload is a corrupt message, and
  // refusing it here keeps a hostile count from allocating gigabytes.
  if (count > r.remaining() && !(count == 0))
    throw CdrError{path, "message shorter than its schema: " + std::to_string(count) +
                             " elements, " + std::to_string(r.remaining()) + " bytes left"};
  MsgValue v;
  if (is_byte_like(f.prim)) {
    v.kind = MsgValue::Kind::kBytes;
    const std::uint8_t* p = r.take(count, path);
    v.bytes.assign(p, p + count);
    return v;
  }
  v.kind = MsgValue::Kind::kArray;
  v.items.reserve(count);
  for (std::size_t k = 0; k < count; ++k)
    v.items.push_back(decode_scalar(reg, f, r, path + "[" + std::to_string(k) + "]", depth));
  return v;
}

constexpr int kMaxNesting = 32;

MsgValue decode_message(const MsgRegistry& reg, const std::string& type, CdrReader& r,
                        const std::string& path, int depth) {
  if (depth > kMaxNesting)
    throw CdrError{path, "messages nested deeper than " + std::to_string(kMaxNesting)};
  const auto it = reg.types.find(type);
  if (it == reg.types.end()) throw CdrError{path, "no definition of " + type};
  MsgValue v;
  v.kind = MsgValue::Kind::kMessage;
  v.fields.reserve(it->second.size());
  for (const FieldDef& f : it->second)
    v.fields.emplace_back(
        f.name, decode_field(reg, f, r, path.empty() ? f.name : path + "." + f.name, depth));
  return v;
}

// Writers pad the payload to a multiple of 4 bytes (Fast DDS, Foxglove's writer): at most 3
// trailing bytes are padding, more means the definition does not describe the payload.
constexpr std::size_t kMaxTrailingPadding = 3;

}  // namespace

std::shared_ptr<MsgRegistry> parse_msg_definitions(const std::string& main_type,
                                                   const std::string& text) {
  auto reg = std::make_shared<MsgRegistry>();
  add_definitions(main_type, text, *reg);
  check_resolved(*reg);
  return reg;
}

bool has_message_definition(const std::string& type) {
  return builtin_registry().types.count(normalise_type_name(type)) > 0;
}

std::vector<std::string> known_message_types() {
  std::vector<std::string> out;
  for (const BuiltinDefinition& d : builtin_message_definitions()) out.push_back(d.type);
  std::sort(out.begin(), out.end());
  return out;
}

MsgValue decode_cdr(const MsgRegistry& registry, const std::string& type, const std::uint8_t* data,
                    std::size_t size) {
  CdrReader r(data, size);
  MsgValue v = decode_message(registry, normalise_type_name(type), r, "", 0);
  if (r.remaining() > kMaxTrailingPadding)
    throw CdrError{"", std::to_string(r.remaining()) +
                           " bytes left after the last field: the payload is not a " + type};
  return v;
}

MsgValue decode_cdr(const std::string& type, const std::uint8_t* data, std::size_t size) {
  return decode_cdr(builtin_registry(), type, data, size);
}

}  // namespace tasc
