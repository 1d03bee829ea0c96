#include "exo/support/input_files.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <fstream>
#include <sstream>
#include <system_error>

#include "exo/support/config_error.hpp"

namespace exo::support {
namespace {

std::string Reason(int err) { return std::generic_category().message(err); }

}  // namespace

void CheckInputFile(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (name.empty()) throw ConfigError("(no file name): (file): expected a path to a file");
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found) {
    throw ConfigError(name + ": (file): does not exist");
  }
  if (ec) throw ConfigError(name + ": (file): cannot be read (" + ec.message() + ")");
  if (st.type() == std::filesystem::file_type::directory) {
    throw ConfigError(name + ": (file): is a folder, expected a file");
  }
  if (::access(path.c_str(), R_OK) != 0) {
    const int err = errno;
    throw ConfigError(name + ": (file): cannot be read (" + Reason(err) + ")");
  }
}

std::string ReadInputFile(const std::filesystem::path& path, std::string_view what,
                          EmptyFile empty) {
  CheckInputFile(path);
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw ConfigError(name + ": (file): cannot be read (" + Reason(err) + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(name + ": (file): cannot be read (read error)");
  std::string content = std::move(text).str();
  if (empty == EmptyFile::kRefuse &&
      std::all_of(content.begin(), content.end(),
                  [](unsigned char c) { return std::isspace(c) != 0; })) {
    throw ConfigError(name + ": (file): is empty, expected " + std::string(what));
  }
  return content;
}

void CheckOutputFile(const std::filesystem::path& path, std::string_view option) {
  const std::string prefix = std::string(option) + ": ";
  if (path.empty()) throw ConfigError(prefix + "expected a file path, got an empty one");
  const std::string name = path.string();
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::directory) {
    throw ConfigError(prefix + name + ": is a folder, expected a file path");
  }
  if (std::filesystem::exists(st)) {
    if (::access(path.c_str(), W_OK) != 0) {
      const int err = errno;
      throw ConfigError(prefix + name + ": cannot be written (" + Reason(err) + ")");
    }
    return;
  }
  std::filesystem::path folder = path.parent_path();
  if (folder.empty()) folder = ".";
  const std::filesystem::file_status fs = std::filesystem::status(folder, ec);
  if (!std::filesystem::exists(fs)) {
    throw ConfigError(prefix + name + ": the folder " + folder.string() + " does not exist");
  }
  if (fs.type() != std::filesystem::file_type::directory) {
    throw ConfigError(prefix + name + ": " + folder.string() + " is not a folder");
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    const int err = errno;
    throw ConfigError(prefix + name + ": the folder " + folder.string() + " cannot be written (" +
                      Reason(err) + ")");
  }
}

}  // namespace exo::support
