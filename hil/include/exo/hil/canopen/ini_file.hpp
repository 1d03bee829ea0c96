#pragma once
/// @file
/// The INI layer of the CiA 306 EDS/DCF reader (eds.hpp): reads a file once into its sections
/// and keys, each with the line it is on, and checks the INI syntax. What the sections and keys
/// mean (objects, data types, access, limits) is the EDS loader's job. Public so that it can be
/// tested alone.
///
/// Syntax (that of Boost.PropertyTree's INI parser, which exohil used before): every line is
/// trimmed of white space; empty lines and lines starting with ';' or '#' are skipped; a line
/// starting with '[' opens the section named by the trimmed text up to the first ']' (the rest
/// of the line is ignored); any other line is `key = value`, split at the first '=', both sides
/// trimmed, and belongs to the last section opened. CiA 306 names are case-insensitive, so a
/// section or a key (within its section) given twice in any spelling is an error. Values are
/// kept as text.
///
/// Errors throw EdsError naming the file, the line and, where one applies, the section and key:
/// a line without '=', a key before any section, an empty key, an unmatched '[', a duplicate
/// section or key, and a file that cannot be read.

#include <filesystem>
#include <istream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace exo::hil::canopen {

/// True when `a` and `b` are equal ignoring ASCII case.
bool EqualsIgnoreCase(std::string_view a, std::string_view b) noexcept;

/// One `key = value` line.
struct IniKey {
  std::string name;   ///< as spelled in the file, trimmed
  std::string value;  ///< trimmed; may be empty
  int line = 0;       ///< 1-based line number
};

/// One `[section]` and its keys in file order.
struct IniSection {
  std::string name;  ///< as spelled between the brackets, trimmed
  int line = 0;      ///< 1-based line number of the header
  std::vector<IniKey> keys;
  /// The key called `key` (case-insensitive), or nullptr.
  [[nodiscard]] const IniKey* Find(std::string_view key) const noexcept;
};

/// A parsed INI file: its sections in file order. See the file comment.
class IniFile {
 public:
  /// Reads and parses `path`. Throws EdsError when it cannot be opened or is malformed.
  static IniFile Read(const std::filesystem::path& path);
  /// Parses `in`; `path` names the source in error messages.
  static IniFile Parse(std::istream& in, const std::filesystem::path& path);

  [[nodiscard]] const std::filesystem::path& Path() const noexcept { return path_; }
  [[nodiscard]] std::span<const IniSection> Sections() const noexcept { return sections_; }
  /// The section called `name` (case-insensitive), or nullptr.
  [[nodiscard]] const IniSection* Find(std::string_view name) const noexcept;

 private:
  std::filesystem::path path_;
  std::vector<IniSection> sections_;
};

}  // namespace exo::hil::canopen
