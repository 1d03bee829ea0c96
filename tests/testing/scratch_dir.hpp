#pragma once
// A scratch directory of the running test: <temp>/exohil-<pid>-<Suite>.<Test>, created on first
// use. ctest runs every test case as a process of its own, several at once (-j), and two runs
// of the suite can share a machine, so a fixed name under /tmp is a race between them; this
// name belongs to one test of one process. The directories are removed when the process exits.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace exo::test {

/// The scratch directories made by this process, removed at exit.
class ScratchDirRegistry {
 public:
  ScratchDirRegistry() = default;
  ScratchDirRegistry(const ScratchDirRegistry&) = delete;
  ScratchDirRegistry& operator=(const ScratchDirRegistry&) = delete;
  ~ScratchDirRegistry() {
    for (const std::filesystem::path& d : dirs_) {
      std::error_code ignored;
      std::filesystem::remove_all(d, ignored);
    }
  }
  void Add(const std::filesystem::path& dir) {
    for (const std::filesystem::path& d : dirs_) {
      if (d == dir) return;
    }
    dirs_.push_back(dir);
  }
  static ScratchDirRegistry& Instance() {
    static ScratchDirRegistry registry;
    return registry;
  }

 private:
  std::vector<std::filesystem::path> dirs_;
};

inline std::filesystem::path ScratchDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test = info == nullptr
                               ? std::string("none")
                               : std::string(info->test_suite_name()) + "." + info->name();
  std::string name = "exohil-" + std::to_string(::getpid()) + "-" + test;
  for (char& c : name) {
    if (c == '/') c = '_';  // parameterised names
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::create_directories(dir);
  ScratchDirRegistry::Instance().Add(dir);
  return dir;
}

}  // namespace exo::test
