#include "exo/support/yaml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "exo/support/format.hpp"
#include "exo/support/input_files.hpp"

namespace exo::support {
namespace {

std::string Join(const auto& names) {
  std::string list;
  for (const auto& n : names) {
    if (!list.empty()) list += ", ";
    list += n;
  }
  return list;
}

template <typename Names>
void CheckKeysImpl(const YamlReader& r, const YAML::Node& node, std::string_view key,
                   const Names& allowed) {
  if (!node.IsMap()) r.Fail(node, key.empty() ? "(file)" : key, "expected a mapping");
  for (const auto& entry : node) {
    const std::string name = entry.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      r.Fail(entry.first, YamlReader::Child(key, name),
             "unknown key (expected one of: " + Join(allowed) + ")");
    }
  }
}

/// The text of a scalar for "got '...'" (or what the node is instead).
std::string Got(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "'" + node.Scalar() + "'";
}

}  // namespace

YamlReader::YamlReader(const YAML::Node& root, std::string source, std::filesystem::path base_dir)
    : root_(root), source_(std::move(source)), base_dir_(std::move(base_dir)) {}

YamlReader YamlReader::FromFile(const std::filesystem::path& path) {
  const std::string text = ReadInputFile(path, "a YAML mapping");
  YamlReader r = FromText(text, path.string(), path.parent_path());
  // A file of comments only is as empty as one of nothing (docs/architecture.md "Bad input").
  if (r.root().IsNull()) r.Fail(r.root(), "(file)", "holds no YAML content, expected a mapping");
  return r;
}

YamlReader YamlReader::FromText(const std::string& text, std::string source,
                                std::filesystem::path base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) +
                      ": (file): not valid YAML: " + e.msg);
  }
  return {root, std::move(source), std::move(base_dir)};
}

std::string YamlReader::Child(std::string_view key, std::string_view name) {
  if (key.empty()) return std::string(name);
  std::string out(key);
  out += '.';
  out += name;
  return out;
}

std::string YamlReader::Item(std::string_view key, std::size_t i) {
  std::string out(key);
  out += '[';
  out += std::to_string(i);
  out += ']';
  return out;
}

void YamlReader::Fail(const YAML::Node& node, std::string_view key, std::string_view what) const {
  std::string message = source_;
  if (node.IsDefined() && node.Mark().line >= 0) {
    message += ':';
    message += std::to_string(node.Mark().line + 1);
  }
  message += ": ";
  message += key;
  message += ": ";
  message += what;
  throw ConfigError(message);
}

void YamlReader::CheckKeys(const YAML::Node& node, std::string_view key,
                           std::initializer_list<std::string_view> allowed) const {
  CheckKeysImpl(*this, node, key, allowed);
}

void YamlReader::CheckKeys(const YAML::Node& node, std::string_view key,
                           const std::vector<std::string>& allowed) const {
  CheckKeysImpl(*this, node, key, allowed);
}

void YamlReader::Section(const YAML::Node& node, std::string_view key,
                         const KeyHandlers& handlers) const {
  if (!node.IsMap()) Fail(node, key.empty() ? "(file)" : key, "expected a mapping");
  for (const auto& entry : node) {
    const std::string name = entry.first.Scalar();
    const std::string full = Child(key, name);
    const auto it = handlers.find(name);
    if (it == handlers.end()) {
      std::vector<std::string> names;
      for (const auto& [known, handler] : handlers) names.push_back(known);
      Fail(entry.first, full, "unknown key (expected one of: " + Join(names) + ")");
    }
    it->second(entry.second, full);
  }
}

YAML::Node YamlReader::Find(std::string_view key) const {
  YAML::Node node = root_;
  std::size_t i = 0;
  while (i < key.size()) {
    if (key[i] == '.') {
      ++i;
      continue;
    }
    if (key[i] == '[') {
      const std::size_t close = key.find(']', i);
      if (close == std::string_view::npos) break;
      std::size_t index = 0;
      bool digits = false;
      for (std::size_t k = i + 1; k < close && key[k] >= '0' && key[k] <= '9'; ++k) {
        index = index * 10 + static_cast<std::size_t>(key[k] - '0');
        digits = true;
      }
      i = close + 1;
      if (!digits || !node.IsSequence() || index >= node.size()) continue;
      const YAML::Node& seq = node;  // const: a lookup creates nothing
      node.reset(seq[index]);        // reset(): operator= would overwrite the document's node
      continue;
    }
    const std::size_t end = key.find_first_of(".[", i);
    const std::string name(key.substr(i, end == std::string_view::npos ? key.size() - i : end - i));
    i = end == std::string_view::npos ? key.size() : end;
    if (!node.IsMap()) break;
    const YAML::Node& map = node;
    const YAML::Node child = map[name];
    if (!child) break;
    node.reset(child);
  }
  return node;
}

YAML::Node YamlReader::TopLevel(std::string_view name) const {
  if (!root_.IsMap()) Fail(root_, "(file)", "expected a mapping");
  YAML::Node node = root_[std::string(name)];
  if (!node || node.IsNull()) return YAML::Node(YAML::NodeType::Null);
  return node;
}

YamlReader::KeyHandler YamlReader::NumberInto(double& out) const {
  return [this, &out](const YAML::Node& n, const std::string& k) { out = Number(n, k); };
}

YamlReader::KeyHandler YamlReader::IntegerInto(int& out, int lo, int hi) const {
  return [this, &out, lo, hi](const YAML::Node& n, const std::string& k) {
    out = static_cast<int>(Integer(n, k, lo, hi));
  };
}

YAML::Node YamlReader::Required(const YAML::Node& parent, std::string_view parent_key,
                                std::string_view name, std::string_view expected) const {
  YAML::Node node = parent[std::string(name)];
  if (!node)
    Fail(parent, Child(parent_key, name), "missing (expected " + std::string(expected) + ")");
  return node;
}

double YamlReader::Number(const YAML::Node& node, std::string_view key) const {
  if (!node.IsScalar()) Fail(node, key, "expected a number, got " + Got(node));
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    Fail(node, key, "expected a number, got " + Got(node));
  }
  if (!std::isfinite(v)) Fail(node, key, "expected a finite number, got " + Got(node));
  return v;
}

double YamlReader::Number(const YAML::Node& node, std::string_view key, double lo,
                          double hi) const {
  const double v = Number(node, key);
  if (v < lo || v > hi) {
    Fail(node, key,
         "expected a number in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " +
             FormatNumber(v));
  }
  return v;
}

double YamlReader::Positive(const YAML::Node& node, std::string_view key) const {
  const double v = Number(node, key);
  if (!(v > 0.0)) Fail(node, key, "expected a number > 0, got " + FormatNumber(v));
  return v;
}

double YamlReader::NonNegative(const YAML::Node& node, std::string_view key) const {
  const double v = Number(node, key);
  if (!(v >= 0.0)) Fail(node, key, "expected a number >= 0, got " + FormatNumber(v));
  return v;
}

std::int64_t YamlReader::Integer(const YAML::Node& node, std::string_view key, std::int64_t lo,
                                 std::int64_t hi) const {
  const std::string expected =
      "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got ";
  if (!node.IsScalar()) Fail(node, key, expected + Got(node));
  std::int64_t v = 0;
  try {
    v = node.as<std::int64_t>();
  } catch (const YAML::Exception&) {
    // "3.0" is the integer 3; "3.5", "1e30" and "abc" are not integers.
    double d = 0.0;
    try {
      d = node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(node, key, expected + Got(node));
    }
    if (!(std::isfinite(d) && d == std::round(d) && std::fabs(d) < 9.0e15)) {
      Fail(node, key, expected + Got(node));
    }
    v = static_cast<std::int64_t>(d);
  }
  if (v < lo || v > hi) Fail(node, key, expected + std::to_string(v));
  return v;
}

bool YamlReader::Bool(const YAML::Node& node, std::string_view key) const {
  if (!node.IsScalar()) Fail(node, key, "expected true or false, got " + Got(node));
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(node, key, "expected true or false, got " + Got(node));
  }
}

std::string YamlReader::String(const YAML::Node& node, std::string_view key) const {
  if (!node.IsScalar()) Fail(node, key, "expected a string, got " + Got(node));
  return node.Scalar();
}

std::string YamlReader::NonEmptyString(const YAML::Node& node, std::string_view key) const {
  if (!node.IsScalar() || node.Scalar().empty()) {
    Fail(node, key, "expected a non-empty string, got " + Got(node));
  }
  return node.Scalar();
}

std::filesystem::path YamlReader::Path(const YAML::Node& node, std::string_view key) const {
  const std::string text = String(node, key);
  if (text.empty()) Fail(node, key, "expected a path, got an empty string");
  const std::filesystem::path p(text);
  return p.is_absolute() ? p : base_dir_ / p;
}

std::vector<double> YamlReader::Numbers(const YAML::Node& node, std::string_view key, std::size_t n,
                                        std::string_view what) const {
  std::string expected = "expected a list of " + std::to_string(n) + " numbers";
  if (!what.empty()) expected.append(" (").append(what).append(")");
  if (!node.IsSequence()) Fail(node, key, expected + ", got " + Got(node));
  if (node.size() != n) {
    Fail(node, key, expected + ", got " + std::to_string(node.size()) + " entries");
  }
  std::vector<double> values;
  values.reserve(n);
  for (std::size_t i = 0; i < n; ++i) values.push_back(Number(node[i], Item(key, i)));
  return values;
}

}  // namespace exo::support
