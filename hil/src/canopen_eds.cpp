// The CiA 306 rules of the EDS/DCF loader: which sections describe objects and sub-objects,
// how data types, access types, values and limits are written. The INI syntax (sections, keys,
// their lines, duplicates) is IniFile's (ini_file.hpp); the file is read once.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/ini_file.hpp"
#include "exo/hil/hex_text.hpp"

namespace exo::hil::canopen {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return s;
}

std::string Compose(const std::filesystem::path& file, const std::string& section,
                    const std::string& key, int line, const std::string& message) {
  std::string out = file.string();
  if (line > 0) out += ":" + std::to_string(line);
  out += ": ";
  if (!section.empty()) out += "[" + section + "] ";
  if (!key.empty()) out += key + ": ";
  out += message;
  return out;
}

/// A parsed integer literal: sign, magnitude, and whether it was written in hex.
struct Integer {
  bool negative = false;
  std::uint64_t magnitude = 0;
  bool hex = false;
};

using Section = IniSection;

class Loader {
 public:
  Loader(std::filesystem::path path, std::uint8_t node_id)
      : path_(std::move(path)), node_id_(node_id) {}

  EdsDevice Load();

 private:
  [[noreturn]] void Fail(const Section& s, const std::string& key, const std::string& msg) const {
    throw EdsError(path_, s.name, key, KeyLine(s, key), msg);
  }
  [[noreturn]] void FailFile(const std::string& msg, int line = 0) const {
    throw EdsError(path_, "", "", line, msg);
  }
  /// Line of `key` in `s`, or of the section header when the key is missing.
  static int KeyLine(const Section& s, const std::string& key) {
    const IniKey* k = s.Find(key);
    return k != nullptr ? k->line : s.line;
  }
  /// Value of `key` (case-insensitive) in `s`, or nullopt.
  static std::optional<std::string> Get(const Section& s, std::string_view key) {
    const IniKey* k = s.Find(key);
    if (k == nullptr) return std::nullopt;
    return k->value;
  }
  std::string Require(const Section& s, const std::string& key) const {
    auto v = Get(s, key);
    if (!v) Fail(s, key, "missing; expected this mandatory key");
    return *v;
  }
  const Section* FindSection(std::string_view name) const { return ini_.Find(name); }

  std::optional<Integer> ParseInteger(std::string_view text) const;
  std::uint64_t ParseUnsigned(const Section& s, const std::string& key, const std::string& text,
                              std::uint64_t max, const std::string& expected) const;
  std::vector<std::uint8_t> ParseValue(const Section& s, const std::string& key,
                                       const std::string& text, DataType t) const;
  DataType ParseDataType(const Section& s, const std::string& text) const;
  Access ParseAccess(const Section& s, const std::string& text) const;
  std::vector<std::uint16_t> ReadObjectLists();
  void LoadObject(std::uint16_t index, ObjectDictionary& od) const;
  EntrySpec ReadVar(const Section& s, std::uint16_t index, std::uint8_t sub) const;
  void AddEntry(ObjectDictionary& od, const Section& s, const EntrySpec& spec) const;
  void LoadCompact(const Section& s, std::uint16_t index, ObjectType type, const std::string& name,
                   std::uint64_t count, ObjectDictionary& od) const;

  std::filesystem::path path_;
  std::uint8_t node_id_;
  IniFile ini_;
};

std::optional<Integer> Loader::ParseInteger(std::string_view text) const {
  // [sign] literal | $NODEID | literal + $NODEID | $NODEID + literal
  const std::string lower = Lower(Trim(text));
  std::string_view t = lower;
  bool with_node = false;
  const std::string_view kNode = "$nodeid";
  if (const auto p = t.find(kNode); p != std::string_view::npos) {
    std::string_view rest;
    if (p == 0) {
      rest = Trim(t.substr(kNode.size()));
      if (!rest.empty()) {
        if (rest[0] != '+') return std::nullopt;
        rest = Trim(rest.substr(1));
        if (rest.empty()) return std::nullopt;
      }
    } else {
      std::string_view before = Trim(t.substr(0, p));
      if (!Trim(t.substr(p + kNode.size())).empty()) return std::nullopt;
      if (before.empty() || before.back() != '+') return std::nullopt;
      before.remove_suffix(1);
      rest = Trim(before);
      if (rest.empty()) return std::nullopt;
    }
    with_node = true;
    t = rest;
    if (t.empty()) return Integer{false, node_id_, false};
  }
  Integer out;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
    out.negative = t[0] == '-';
    t.remove_prefix(1);
    if (with_node) return std::nullopt;
  }
  if (t.empty()) return std::nullopt;
  int base = 10;
  if (t.size() > 2 && t[0] == '0' && t[1] == 'x') {
    base = 16;
    out.hex = true;
    t.remove_prefix(2);
  } else if (t.size() > 1 && t[0] == '0') {
    base = 8;
    t.remove_prefix(1);
  }
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out.magnitude, base);
  if (ec != std::errc() || ptr != t.data() + t.size()) return std::nullopt;
  if (with_node) {
    if (out.magnitude > std::numeric_limits<std::uint64_t>::max() - node_id_) return std::nullopt;
    out.magnitude += node_id_;
  }
  return out;
}

std::uint64_t Loader::ParseUnsigned(const Section& s, const std::string& key,
                                    const std::string& text, std::uint64_t max,
                                    const std::string& expected) const {
  const auto v = ParseInteger(text);
  if (!v || (v->negative && v->magnitude != 0) || v->magnitude > max) {
    Fail(s, key, "'" + text + "'; expected " + expected);
  }
  return v->magnitude;
}

std::vector<std::uint8_t> Loader::ParseValue(const Section& s, const std::string& key,
                                             const std::string& text, DataType t) const {
  const std::string type_name(ToString(t));
  if (t == DataType::kVisibleString) return {text.begin(), text.end()};
  if (t == DataType::kOctetString || t == DataType::kDomain) {
    std::vector<std::uint8_t> out;
    std::string digits;
    for (const char c : text) {
      if (std::isspace(static_cast<unsigned char>(c)) == 0) digits += c;
    }
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
      digits.erase(0, 2);
    }
    std::string bad_hex = "'";
    bad_hex += text;
    bad_hex += "'; expected hex byte pairs for ";
    bad_hex += type_name;
    if (digits.size() % 2 != 0) Fail(s, key, bad_hex);
    for (std::size_t i = 0; i < digits.size(); i += 2) {
      std::uint8_t b = 0;
      const auto [ptr, ec] = std::from_chars(digits.data() + i, digits.data() + i + 2, b, 16);
      if (ec != std::errc() || ptr != digits.data() + i + 2) Fail(s, key, bad_hex);
      out.push_back(b);
    }
    return out;
  }
  const std::size_t n = FixedSize(t);
  std::vector<std::uint8_t> out(n, 0);
  if (Trim(text).empty()) return out;  // CiA 306: an empty value means 0
  if (IsReal(t)) {
    std::string_view v = Trim(text);
    const std::string lower = Lower(v);
    if (lower.rfind("0x", 0) == 0) {
      const auto bits = ParseUnsigned(s, key, text, n == 4 ? 0xFFFFFFFFULL : ~0ULL,
                                      "a " + type_name + " bit pattern");
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(bits >> (8 * i));
      return out;
    }
    if (!v.empty() && v[0] == '+') v.remove_prefix(1);
    double d = 0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
    if (ec != std::errc() || ptr != v.data() + v.size()) {
      Fail(s, key, "'" + text + "'; expected a decimal number for " + type_name);
    }
    if (t == DataType::kReal32) {
      const auto b = EncodeValue<float>(static_cast<float>(d));
      std::copy(b.begin(), b.end(), out.begin());
    } else {
      const auto b = EncodeValue<double>(d);
      std::copy(b.begin(), b.end(), out.begin());
    }
    return out;
  }
  const auto v = ParseInteger(text);
  const unsigned bits = static_cast<unsigned>(8 * n);
  const std::uint64_t umax = bits == 64 ? ~0ULL : ((1ULL << bits) - 1);
  std::uint64_t raw = 0;
  if (t == DataType::kBoolean) {
    if (!v || v->magnitude > 1 || (v->negative && v->magnitude != 0)) {
      Fail(s, key, "'" + text + "'; expected 0 or 1 for BOOLEAN");
    }
    raw = v->magnitude;
  } else if (IsSigned(t)) {
    const std::uint64_t pos_max = umax >> 1;  // 2^(bits-1) - 1
    const std::string range = "an integer in " +
                              std::to_string(-static_cast<std::int64_t>(pos_max) - 1) + ".." +
                              std::to_string(pos_max) + " for " + type_name;
    if (!v) Fail(s, key, "'" + text + "'; expected " + range);
    if (v->negative) {
      if (v->magnitude > pos_max + 1)
        Fail(s, key, "'" + text + "' is out of range; expected " + range);
      raw = (~v->magnitude + 1) & umax;
    } else if (v->magnitude <= pos_max || (v->hex && v->magnitude <= umax)) {
      raw = v->magnitude;
    } else {
      Fail(s, key, "'" + text + "' is out of range; expected " + range);
    }
  } else {
    const std::string range = "an integer in 0.." + std::to_string(umax) + " for " + type_name;
    if (!v) Fail(s, key, "'" + text + "'; expected " + range);
    if ((v->negative && v->magnitude != 0) || v->magnitude > umax) {
      Fail(s, key, "'" + text + "' is out of range; expected " + range);
    }
    raw = v->magnitude;
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(raw >> (8 * i));
  return out;
}

DataType Loader::ParseDataType(const Section& s, const std::string& text) const {
  constexpr DataType kSupported[] = {
      DataType::kBoolean,       DataType::kInteger8,    DataType::kInteger16,  DataType::kInteger32,
      DataType::kUnsigned8,     DataType::kUnsigned16,  DataType::kUnsigned32, DataType::kReal32,
      DataType::kVisibleString, DataType::kOctetString, DataType::kDomain,     DataType::kReal64,
      DataType::kInteger64,     DataType::kUnsigned64};
  std::string expected = "one of";
  for (const DataType t : kSupported) {
    expected += " " + HexText(static_cast<unsigned>(t), 4) + " " + std::string(ToString(t)) +
                (t == DataType::kUnsigned64 ? "" : ",");
  }
  const auto v = ParseInteger(text);
  if (v && !v->negative) {
    for (const DataType t : kSupported) {
      if (v->magnitude == static_cast<std::uint64_t>(t)) return t;
    }
  }
  Fail(s, "DataType", "unknown data type '" + text + "'; expected " + expected);
}

Access Loader::ParseAccess(const Section& s, const std::string& text) const {
  const std::string a = Lower(text);
  if (a == "ro") return Access::kRo;
  if (a == "wo") return Access::kWo;
  if (a == "rw") return Access::kRw;
  if (a == "rwr") return Access::kRwr;
  if (a == "rww") return Access::kRww;
  if (a == "const") return Access::kConst;
  Fail(s, "AccessType", "'" + text + "'; expected one of ro, wo, rw, rwr, rww, const");
}

std::vector<std::uint16_t> Loader::ReadObjectLists() {
  std::vector<std::uint16_t> indices;
  std::vector<std::pair<std::string, std::string>> where;  // section, key of each index
  bool any = false;
  for (const char* list : {"MandatoryObjects", "OptionalObjects", "ManufacturerObjects"}) {
    const Section* s = FindSection(list);
    if (s == nullptr) continue;
    any = true;
    const auto count_text = Require(*s, "SupportedObjects");
    const auto count = ParseUnsigned(*s, "SupportedObjects", count_text, 0xFFFF,
                                     "the number of objects listed (0..65535)");
    for (const IniKey& entry : s->keys) {
      const std::string& key = entry.name;
      if (EqualsIgnoreCase(key, "SupportedObjects")) continue;
      const auto k = ParseInteger(key);
      if (!k || k->hex || k->negative || k->magnitude < 1 || k->magnitude > count) {
        Fail(*s, key,
             "unexpected key; expected SupportedObjects and the keys 1.." + std::to_string(count));
      }
    }
    for (std::uint64_t i = 1; i <= count; ++i) {
      const std::string key = std::to_string(i);
      const auto text = Get(*s, key);
      if (!text) {
        Fail(*s, key,
             "missing; expected keys 1.." + std::to_string(count) +
                 " (SupportedObjects=" + count_text + ")");
      }
      const auto index = ParseUnsigned(*s, key, *text, 0xFFFF, "an object index 0x0001..0xFFFF");
      if (index == 0) Fail(*s, key, "'" + *text + "'; expected an object index 0x0001..0xFFFF");
      const auto idx = static_cast<std::uint16_t>(index);
      const auto dup = std::find(indices.begin(), indices.end(), idx);
      if (dup != indices.end()) {
        const auto& first = where[static_cast<std::size_t>(dup - indices.begin())];
        Fail(*s, key,
             "duplicate object " + HexText(idx, 4) + " (already listed in [" + first.first +
                 "] key " + first.second + "); expected each object listed once");
      }
      indices.push_back(idx);
      where.emplace_back(s->name, key);
    }
  }
  if (!any) {
    FailFile(
        "no object lists; expected [MandatoryObjects] (and optionally [OptionalObjects], "
        "[ManufacturerObjects]) naming the objects");
  }
  // Every object section must be listed (and every sub-section must have its object).
  for (const Section& s : ini_.Sections()) {
    const std::string n = Lower(s.name);
    if (n.size() < 4 ||
        !std::all_of(n.begin(), n.begin() + 4, [](char c) { return std::isxdigit(c) != 0; })) {
      continue;
    }
    const std::string rest = n.substr(4);
    if (!rest.empty() && rest.rfind("sub", 0) != 0 && rest != "name" && rest != "value") continue;
    std::uint16_t idx = 0;
    std::from_chars(n.data(), n.data() + 4, idx, 16);
    if (std::find(indices.begin(), indices.end(), idx) == indices.end()) {
      throw EdsError(path_, s.name, "", s.line,
                     "object " + HexText(idx, 4) +
                         " is not listed; expected it in [MandatoryObjects], [OptionalObjects] "
                         "or [ManufacturerObjects]");
    }
  }
  return indices;
}

EntrySpec Loader::ReadVar(const Section& s, std::uint16_t index, std::uint8_t sub) const {
  EntrySpec e;
  e.index = index;
  e.sub = sub;
  e.name = Require(s, "ParameterName");
  e.type = ParseDataType(s, Require(s, "DataType"));
  e.access = ParseAccess(s, Require(s, "AccessType"));
  if (const auto m = Get(s, "PDOMapping"); m && !m->empty()) {
    e.pdo_mappable = ParseUnsigned(s, "PDOMapping", *m, 1, "0 or 1") == 1;
  }
  const auto def = Get(s, "DefaultValue");
  const auto param = Get(s, "ParameterValue");
  const bool use_param = param.has_value() && !param->empty();
  const std::string value_key = use_param ? "ParameterValue" : "DefaultValue";
  e.default_value = ParseValue(s, value_key, use_param ? *param : def.value_or(""), e.type);
  for (const char* lim : {"LowLimit", "HighLimit"}) {
    const auto l = Get(s, lim);
    if (!l || l->empty()) continue;
    if (IsVariableSize(e.type) || e.type == DataType::kBoolean) {
      Fail(s, lim,
           "given for " + std::string(ToString(e.type)) +
               "; expected limits only on numeric data types");
    }
    auto bytes = ParseValue(s, lim, *l, e.type);
    (std::string_view(lim) == "LowLimit" ? e.low_limit : e.high_limit) = std::move(bytes);
  }
  if (!e.low_limit.empty() && !e.high_limit.empty() &&
      CompareValues(e.type, e.low_limit, e.high_limit) > 0) {
    Fail(s, "LowLimit",
         FormatValue(e.type, e.low_limit) + " is above HighLimit " +
             FormatValue(e.type, e.high_limit) + "; expected LowLimit <= HighLimit");
  }
  if (!e.low_limit.empty() && CompareValues(e.type, e.default_value, e.low_limit) < 0) {
    Fail(s, value_key,
         FormatValue(e.type, e.default_value) + " is below LowLimit " +
             FormatValue(e.type, e.low_limit) + "; expected a value within the limits");
  }
  if (!e.high_limit.empty() && CompareValues(e.type, e.default_value, e.high_limit) > 0) {
    Fail(s, value_key,
         FormatValue(e.type, e.default_value) + " is above HighLimit " +
             FormatValue(e.type, e.high_limit) + "; expected a value within the limits");
  }
  return e;
}

void Loader::AddEntry(ObjectDictionary& od, const Section& s, const EntrySpec& spec) const {
  try {
    od.Add(spec);
  } catch (const OdError& err) {
    throw EdsError(path_, s.name, "", s.line, err.what());
  }
}

void Loader::LoadCompact(const Section& s, std::uint16_t index, ObjectType type,
                         const std::string& name, std::uint64_t count, ObjectDictionary& od) const {
  const std::string base = Lower(s.name);
  for (const Section& other : ini_.Sections()) {
    const std::string n = Lower(other.name);
    if (n.rfind(base + "sub", 0) == 0) {
      throw EdsError(path_, other.name, "", other.line,
                     "sub-section of an object with CompactSubObj; expected either "
                     "CompactSubObj or [" +
                         s.name + "subN] sections, not both");
    }
  }
  EntrySpec sub0 = EntrySpec::Of<std::uint8_t>(index, 0, "NrOfObjects", Access::kRo,
                                               static_cast<std::uint8_t>(count));
  sub0.InObject(type, name);
  AddEntry(od, s, sub0);
  EntrySpec proto = ReadVar(s, index, 1);
  const Section* names = FindSection(base + "name");
  const Section* values = FindSection(base + "value");
  for (std::uint64_t i = 1; i <= count; ++i) {
    EntrySpec e = proto;
    e.sub = static_cast<std::uint8_t>(i);
    e.name = name + std::to_string(i);
    e.InObject(type, name);
    const std::string key = std::to_string(i);
    if (names != nullptr) {
      if (auto n = Get(*names, key)) e.name = *n;
    }
    if (values != nullptr) {
      if (auto v = Get(*values, key)) {
        e.default_value = ParseValue(*values, key, *v, e.type);
        if ((!e.low_limit.empty() && CompareValues(e.type, e.default_value, e.low_limit) < 0) ||
            (!e.high_limit.empty() && CompareValues(e.type, e.default_value, e.high_limit) > 0)) {
          Fail(*values, key,
               FormatValue(e.type, e.default_value) + " is outside LowLimit..HighLimit of [" +
                   s.name + "]; expected a value within the limits");
        }
      }
    }
    AddEntry(od, s, e);
  }
}

void Loader::LoadObject(std::uint16_t index, ObjectDictionary& od) const {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(index));
  const std::string base = buf;
  const Section* s = FindSection(base);
  if (s == nullptr) {
    FailFile("object " + HexText(index, 4) + " is listed but has no section; expected a section [" +
             std::string(buf) + "] (hex, any case)");
  }
  const std::string name = Require(*s, "ParameterName");
  ObjectType type = ObjectType::kVar;
  if (const auto ot = Get(*s, "ObjectType"); ot && !ot->empty()) {
    const auto v =
        ParseUnsigned(*s, "ObjectType", *ot, 0xFF, "0x7 (VAR), 0x8 (ARRAY) or 0x9 (RECORD)");
    switch (v) {
      case 0x2:  // DOMAIN object: a variable of data type DOMAIN
      case 0x5:  // DEFTYPE: a variable giving a data type's size
      case 0x7: type = ObjectType::kVar; break;
      case 0x6:  // DEFSTRUCT: a record describing a structure
      case 0x9: type = ObjectType::kRecord; break;
      case 0x8: type = ObjectType::kArray; break;
      default:
        Fail(*s, "ObjectType", "'" + *ot + "'; expected 0x7 (VAR), 0x8 (ARRAY) or 0x9 (RECORD)");
    }
  }
  // Sub-sections [IIIIsubS], sorted by sub-index.
  std::vector<std::pair<std::uint8_t, const Section*>> subs;
  for (const Section& other : ini_.Sections()) {
    const std::string n = Lower(other.name);
    if (n.rfind(base + "sub", 0) != 0) continue;
    const std::string digits = n.substr(base.size() + 3);
    unsigned v = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v, 16);
    if (digits.empty() || ec != std::errc() || ptr != digits.data() + digits.size() || v > 0xFE) {
      throw EdsError(path_, other.name, "", other.line,
                     "bad sub-section name; expected [" + s->name +
                         "subS] with S the sub-index in hex, 0..FE");
    }
    for (const auto& [existing, sec] : subs) {
      if (existing == v) {
        throw EdsError(path_, other.name, "", other.line,
                       "sub-index " + HexText(v, 2) + " given twice (also as [" + sec->name +
                           "]); expected each sub-index once");
      }
    }
    subs.emplace_back(static_cast<std::uint8_t>(v), &other);
  }
  std::sort(subs.begin(), subs.end());

  if (type == ObjectType::kVar) {
    if (!subs.empty()) {
      throw EdsError(path_, subs.front().second->name, "", subs.front().second->line,
                     "sub-section of a VAR object; expected ObjectType=0x8 or 0x9 in [" + s->name +
                         "] for an object with sub-indices");
    }
    EntrySpec e = ReadVar(*s, index, 0);
    e.InObject(type, name);
    AddEntry(od, *s, e);
    return;
  }
  if (const auto compact = Get(*s, "CompactSubObj"); compact && !compact->empty()) {
    const auto n = ParseUnsigned(*s, "CompactSubObj", *compact, 0xFE, "0..254 sub-objects");
    if (n != 0) {
      LoadCompact(*s, index, type, name, n, od);
      return;
    }
  }
  const std::string sub_number_text = Require(*s, "SubNumber");
  const auto sub_number =
      ParseUnsigned(*s, "SubNumber", sub_number_text, 0xFF, "the number of sub-indices 0..255");
  if (sub_number != subs.size()) {
    Fail(*s, "SubNumber",
         "is " + sub_number_text + " but the file has " + std::to_string(subs.size()) + " [" +
             s->name + "subS] sections; expected SubNumber to equal their number");
  }
  for (const auto& [sub, sec] : subs) {
    EntrySpec e = ReadVar(*sec, index, sub);
    e.InObject(type, name);
    AddEntry(od, *sec, e);
  }
}

EdsDevice Loader::Load() {
  ini_ = IniFile::Read(path_);
  EdsDevice dev;
  if (const Section* info = FindSection("DeviceInfo")) {
    for (const IniKey& key : info->keys) dev.device_info[key.name] = key.value;
  }
  for (const std::uint16_t index : ReadObjectLists()) LoadObject(index, dev.od);
  return dev;
}

}  // namespace

EdsError::EdsError(std::filesystem::path file, std::string section, std::string key, int line,
                   const std::string& message)
    : std::runtime_error(Compose(file, section, key, line, message)),
      file_(std::move(file)),
      section_(std::move(section)),
      key_(std::move(key)),
      line_(line) {}

EdsDevice LoadEdsDevice(const std::filesystem::path& path, std::uint8_t node_id) {
  if (!ValidNodeId(node_id)) {
    throw std::invalid_argument("LoadEds(" + path.string() + "): node id " +
                                std::to_string(node_id) + "; expected 1..127");
  }
  return Loader(path, node_id).Load();
}

ObjectDictionary LoadEds(const std::filesystem::path& path, std::uint8_t node_id) {
  return LoadEdsDevice(path, node_id).od;
}

}  // namespace exo::hil::canopen
