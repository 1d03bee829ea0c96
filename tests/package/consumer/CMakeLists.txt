# A user's own project on an installed exohil: find_package(exohil), then its libraries.
cmake_minimum_required(VERSION 3.25)
project(exohil_consumer LANGUAGES CXX)
find_package(exohil 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE exohil::hil exohil::model)
target_compile_definitions(consumer PRIVATE EXOHIL_CONFIG_DIR="${EXOHIL_CONFIG_DIR}"
                                            EXOHIL_URDF_DIR="${EXOHIL_URDF_DIR}")
