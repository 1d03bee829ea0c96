# exo::support: what every other library and tool shares and that knows nothing of CAN, robots
# or physics: the one YAML configuration reader (messages "FILE:LINE: KEY: what was expected")
# and number formatting for messages. It is the bottom layer: it includes nothing of exohil
# (tests/lint/include_direction.sh), and hil, model, controller and sim may all use it.
find_package(yaml-cpp REQUIRED)

file(GLOB EXO_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(exo_support ${EXO_SUPPORT_SOURCES})
add_library(exo::support ALIAS exo_support)
target_include_directories(exo_support PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# yaml-cpp is PUBLIC: YamlReader's interface takes and returns YAML::Node.
target_link_libraries(exo_support PUBLIC yaml-cpp)
target_compile_features(exo_support PUBLIC cxx_std_20)
exo_target_warnings(exo_support)
