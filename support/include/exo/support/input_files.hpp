#pragma once
/// @file
/// Reading an input file and checking an output path, with the messages every loader and tool
/// gives (docs/architecture.md "Bad input"). An input that is missing, a folder, unreadable or
/// empty is refused with its name; an output path is checked before anything starts (its folder
/// exists and can be written, the path is not a folder), so that a run never learns at its end
/// that its log could not be written.
///
/// Not for a real-time path: these read files and throw.

#include <filesystem>
#include <string>
#include <string_view>

namespace exo::support {

/// What ReadInputFile() accepts.
enum class EmptyFile {
  kRefuse,  ///< an empty file (or one of whitespace only) is an error
  kAllow,   ///< an empty file is read as ""
};

/// The whole content of the regular file `path` (bytes as they are).
/// @throws ConfigError "PATH: (file): does not exist", "PATH: (file): is a folder, expected a
///         file", "PATH: (file): cannot be read (REASON)", "PATH: (file): is empty, expected
///         WHAT" (`empty` kRefuse; WHAT is `what`, e.g. "a YAML mapping")
std::string ReadInputFile(const std::filesystem::path& path, std::string_view what = "content",
                          EmptyFile empty = EmptyFile::kRefuse);

/// Checks that `path` is a regular file this process can read, without reading it (for inputs
/// read as a stream, such as a long candump log).
/// @throws ConfigError as ReadInputFile(), without the empty-file case
void CheckInputFile(const std::filesystem::path& path);

/// Checks that a file can be created or overwritten at `path` without creating it: the path is
/// not empty and not a folder, its folder exists and is a folder this process may write to, and
/// an existing file there is writable. `option` names where the path came from ("--log-truth",
/// "log.path") and starts the message.
/// @throws ConfigError "OPTION: PATH: the folder FOLDER does not exist", "... is a folder, expected
///         a file path", "... cannot be written (Permission denied)"
void CheckOutputFile(const std::filesystem::path& path, std::string_view option);

}  // namespace exo::support
