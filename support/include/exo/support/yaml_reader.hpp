#pragma once
/// @file
/// The one reader of exohil's YAML configuration files. Every loader (simulator, scenarios,
/// controller, control law, supervisor, signal chain, exoskeleton, subjects, bus map) reads
/// through it, so every configuration error has the same shape:
///
///   FILE:LINE: KEY: what was expected[, got what was there]
///
/// FILE is the source given at construction (the file's path, or a name for text that did not
/// come from a file), LINE the 1-based line of the offending node (of its parent mapping when a
/// key is missing; left out when YAML gives none), KEY the full dotted path of the entry
/// ("physics.solver_iterations", "safety.torque_limit_nm[4]", "(file)" for the document itself).
///
/// Configuration is read before anything moves, so the reader throws (ConfigError); nothing of
/// it is meant for a real-time path.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "exo/support/config_error.hpp"

namespace exo::support {

/// Reads one YAML document; see the file comment. Copyable (YAML::Node is a handle).
class YamlReader {
 public:
  /// Reads and parses the file at `path`; relative paths in it resolve against its folder. A
  /// missing, unreadable or empty file, a folder, or a file of comments only is an error
  /// (ReadInputFile(); docs/architecture.md "Bad input": no file stands for the defaults).
  /// @throws ConfigError "FILE: (file): does not exist", "... is a folder, expected a file",
  ///         "... is empty, expected a YAML mapping", "FILE:LINE: (file): not valid YAML: ..."
  static YamlReader FromFile(const std::filesystem::path& path);
  /// Parses `text`, named `source` in messages; relative paths resolve against `base_dir`.
  /// @throws ConfigError "SOURCE:LINE: (file): not valid YAML: ..."
  static YamlReader FromText(const std::string& text, std::string source,
                             std::filesystem::path base_dir = {});

  /// The document (a null node for an empty file).
  [[nodiscard]] const YAML::Node& root() const noexcept { return root_; }
  /// The name of the document in messages (its path for a file).
  [[nodiscard]] const std::string& source() const noexcept { return source_; }
  /// Where relative paths resolve (the file's folder).
  [[nodiscard]] const std::filesystem::path& base_dir() const noexcept { return base_dir_; }

  /// "KEY.NAME", or NAME at the top level (KEY empty).
  [[nodiscard]] static std::string Child(std::string_view key, std::string_view name);
  /// "KEY[I]".
  [[nodiscard]] static std::string Item(std::string_view key, std::size_t i);

  /// @throws ConfigError "SOURCE:LINE: KEY: WHAT", LINE that of `node` (left out when `node` is
  ///         undefined, e.g. a missing key: then pass the parent mapping instead)
  [[noreturn]] void Fail(const YAML::Node& node, std::string_view key, std::string_view what) const;

  /// Checks that `node` (the entry at `key`; "" for the document) is a mapping whose keys are all
  /// in `allowed`: "expected a mapping", "NAME: unknown key (expected one of: a, b, c)".
  void CheckKeys(const YAML::Node& node, std::string_view key,
                 std::initializer_list<std::string_view> allowed) const;
  void CheckKeys(const YAML::Node& node, std::string_view key,
                 const std::vector<std::string>& allowed) const;

  /// The handler of one key of a mapping: called with the entry's value and full key.
  using KeyHandler = std::function<void(const YAML::Node&, const std::string&)>;
  /// The handler of each known key of a mapping.
  using KeyHandlers = std::map<std::string, KeyHandler, std::less<>>;
  /// Calls the handler of every entry of mapping `node` (at `key`), in file order; a key without
  /// a handler is an error as in CheckKeys().
  void Section(const YAML::Node& node, std::string_view key, const KeyHandlers& handlers) const;

  /// The node at the dotted `key` of the document ("safety.torque_limit_nm[4 EL1]",
  /// "fcm.f_mc_c.ua[1]"; what follows a space inside brackets is ignored), or the deepest node
  /// on the way that exists (a scalar given for a whole list is its every entry). For the line of
  /// a value that a validator checks after loading: Fail(Find(key), key, what).
  [[nodiscard]] YAML::Node Find(std::string_view key) const;

  /// The top-level entry `name` of the document, which must be a mapping ("(file): expected a
  /// mapping"); a null node when the entry is absent or empty.
  [[nodiscard]] YAML::Node TopLevel(std::string_view name) const;
  /// Section() handlers that store the entry in `out`: Number(), and Integer() in [lo, hi]
  /// (`out` and the reader must outlive the handler).
  [[nodiscard]] KeyHandler NumberInto(double& out) const;
  [[nodiscard]] KeyHandler IntegerInto(int& out, int lo, int hi) const;

  /// `parent[name]`, which must be there: "KEY.NAME: missing (expected EXPECTED)" at the
  /// parent's line. `parent_key` is the parent's key ("" for the document).
  [[nodiscard]] YAML::Node Required(const YAML::Node& parent, std::string_view parent_key,
                                    std::string_view name, std::string_view expected) const;

  /// A finite number: "expected a number, got 'abc'", "expected a finite number".
  [[nodiscard]] double Number(const YAML::Node& node, std::string_view key) const;
  /// A number in [lo, hi]: "expected a number in [LO, HI], got V".
  [[nodiscard]] double Number(const YAML::Node& node, std::string_view key, double lo,
                              double hi) const;
  /// A number > 0: "expected a number > 0, got V".
  [[nodiscard]] double Positive(const YAML::Node& node, std::string_view key) const;
  /// A number >= 0: "expected a number >= 0, got V".
  [[nodiscard]] double NonNegative(const YAML::Node& node, std::string_view key) const;
  /// A whole number in [lo, hi] ("3" and "3.0" are 3; "3.5" is an error):
  /// "expected an integer in [LO, HI], got '3.5'".
  [[nodiscard]] std::int64_t Integer(const YAML::Node& node, std::string_view key, std::int64_t lo,
                                     std::int64_t hi) const;
  /// true or false (YAML's spellings): "expected true or false, got 'maybe'".
  [[nodiscard]] bool Bool(const YAML::Node& node, std::string_view key) const;
  /// A scalar as text (may be empty): "expected a string".
  [[nodiscard]] std::string String(const YAML::Node& node, std::string_view key) const;
  /// A scalar that is not empty: "expected a non-empty string".
  [[nodiscard]] std::string NonEmptyString(const YAML::Node& node, std::string_view key) const;
  /// A path, relative ones resolved against base_dir(): "expected a path, got an empty string".
  [[nodiscard]] std::filesystem::path Path(const YAML::Node& node, std::string_view key) const;
  /// A list of exactly `n` finite numbers, each checked as Number(): "expected a list of N numbers
  /// (WHAT)", "... got M entries"; `what` says what they are ("Fx Fy Fz Tx Ty Tz in N, N m") and
  /// may be empty.
  [[nodiscard]] std::vector<double> Numbers(const YAML::Node& node, std::string_view key,
                                            std::size_t n, std::string_view what = {}) const;

 private:
  YamlReader(const YAML::Node& root, std::string source, std::filesystem::path base_dir);

  YAML::Node root_;
  std::string source_;
  std::filesystem::path base_dir_;
};

}  // namespace exo::support
