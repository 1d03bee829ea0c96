# exo::hil: the wire. CAN frames, transports, candump logs, CANopen CiA 301/402, F/T sensor
# protocol, EDS loading. Depends on nothing else of exohil.
file(GLOB EXO_HIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(exo_hil ${EXO_HIL_SOURCES})
add_library(exo::hil ALIAS exo_hil)
target_include_directories(exo_hil PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:include>)
target_link_libraries(exo_hil PUBLIC Boost::headers Threads::Threads)
# yaml-cpp: the bus map loader (busmap_loader.cpp).
find_package(yaml-cpp REQUIRED)
target_link_libraries(exo_hil PUBLIC exo::support)
target_compile_features(exo_hil PUBLIC cxx_std_20)
# Where the tools find config/ when neither an option nor EXO_CONFIG_DIR says.
set_source_files_properties(src/tool_support.cpp PROPERTIES
  COMPILE_DEFINITIONS EXO_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
exo_target_warnings(exo_hil)

add_subdirectory(tools)
