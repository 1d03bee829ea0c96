#include <cctype>
#include <sstream>
#include <string>
#include <utility>

#include "exo/hil/canopen/eds.hpp"
#include "exo/hil/canopen/ini_file.hpp"
#include "exo/support/config_error.hpp"
#include "exo/support/input_files.hpp"

namespace exo::hil::canopen {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return s;
}

}  // namespace

bool EqualsIgnoreCase(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

const IniKey* IniSection::Find(std::string_view key) const noexcept {
  for (const IniKey& k : keys) {
    if (EqualsIgnoreCase(k.name, key)) return &k;
  }
  return nullptr;
}

const IniSection* IniFile::Find(std::string_view name) const noexcept {
  for (const IniSection& s : sections_) {
    if (EqualsIgnoreCase(s.name, name)) return &s;
  }
  return nullptr;
}

IniFile IniFile::Read(const std::filesystem::path& path) {
  std::string text;
  try {
    text = support::ReadInputFile(path, "a CiA 306 EDS/DCF file");
  } catch (const support::ConfigError& e) {
    // A folder, a missing or an empty file: the reason, as an EdsError naming the file.
    std::string reason = e.what();
    const std::string prefix = path.string() + ": (file): ";
    if (reason.rfind(prefix, 0) == 0) reason.erase(0, prefix.size());
    throw EdsError(path, "", "", 0, reason + "; expected a readable CiA 306 EDS/DCF file");
  }
  std::istringstream in(text);
  return Parse(in, path);
}

IniFile IniFile::Parse(std::istream& in, const std::filesystem::path& path) {
  IniFile file;
  file.path_ = path;
  std::string text;
  int line = 0;
  IniSection* current = nullptr;
  while (std::getline(in, text)) {
    ++line;
    const std::string_view t = Trim(text);
    if (t.empty() || t[0] == ';' || t[0] == '#') continue;
    if (t[0] == '[') {
      const auto end = t.find(']');
      if (end == std::string_view::npos) {
        throw EdsError(path, "", "", line,
                       "unmatched '['; expected a section header [name] (INI syntax)");
      }
      std::string name(Trim(t.substr(1, end - 1)));
      if (const IniSection* other = file.Find(name)) {
        throw EdsError(path, name, "", line,
                       "section given twice (also as [" + other->name + "] on line " +
                           std::to_string(other->line) +
                           "; section names are case-insensitive); expected each section once");
      }
      file.sections_.push_back(IniSection{std::move(name), line, {}});
      current = &file.sections_.back();
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string_view::npos) {
      throw EdsError(path, current != nullptr ? current->name : "", "", line,
                     "'=' character not found in line; expected key=value, a [section] header "
                     "or a ';' comment (INI syntax)");
    }
    std::string key(Trim(t.substr(0, eq)));
    if (key.empty()) {
      throw EdsError(path, current != nullptr ? current->name : "", "", line,
                     "no key before '='; expected key=value (INI syntax)");
    }
    if (current == nullptr) {
      throw EdsError(path, "", key, line,
                     "key outside of any section; expected every key below a [section]");
    }
    if (const IniKey* first = current->Find(key)) {
      throw EdsError(path, current->name, key, line,
                     "given twice (also on line " + std::to_string(first->line) +
                         "; keys are case-insensitive); expected each key once");
    }
    current->keys.push_back(IniKey{std::move(key), std::string(Trim(t.substr(eq + 1))), line});
  }
  return file;
}

}  // namespace exo::hil::canopen
