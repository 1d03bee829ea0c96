# exo::cli: the command-line conventions of every exohil tool on CLI11 (docs/architecture.md
# "Command-line tools"): the CLI::App with the project's settings and help layout, the exit
# status of bad usage, the value kinds' parsers and validators. Uses nothing else of exohil, so
# that the tools of every folder (model/tools included) can link it; not installed: no exohil
# library's interface needs CLI11.
# Debian 12 libcli11-dev (header-only) installs its CMake package in /usr/share/cmake/CLI11.
find_package(CLI11 CONFIG REQUIRED)
add_library(exo_cli STATIC src/tool_options.cpp)
add_library(exo::cli ALIAS exo_cli)
target_include_directories(exo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(exo_cli PUBLIC CLI11::CLI11)
target_compile_features(exo_cli PUBLIC cxx_std_20)
exo_target_warnings(exo_cli)
