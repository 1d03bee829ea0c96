# exo::model: the shared description of the bodies: URDF loading (urdfdom), the kinematic tree,
# kinematics and dynamics (Eigen), the exoskeleton's segment-length configuration, the
# per-subject human-arm generator, and the vocabulary both sides share (joint and cuff names,
# JointVector, Wrench). The controller and the simulator both build on it; it depends on neither
# exo::hil nor Bullet (tests/lint/include_direction.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

file(GLOB EXO_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(exo_model ${EXO_MODEL_SOURCES})
add_library(exo::model ALIAS exo_model)
target_include_directories(exo_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# Imported targets: their include directories are SYSTEM, so their warnings do not count.
target_link_libraries(exo_model PUBLIC Eigen3::Eigen urdfdom::urdfdom_model exo::support)
# TinyXML (urdfdom's own XML parser, Debian libtinyxml-dev): the loader checks the numbers of
# the URDF with their line numbers before urdfdom reads them (docs/models.md "URDF checks").
find_library(EXO_TINYXML_LIBRARY tinyxml REQUIRED)
find_path(EXO_TINYXML_INCLUDE tinyxml.h REQUIRED)
target_include_directories(exo_model SYSTEM PRIVATE ${EXO_TINYXML_INCLUDE})
target_link_libraries(exo_model PRIVATE ${EXO_TINYXML_LIBRARY})
target_compile_features(exo_model PUBLIC cxx_std_20)
exo_target_warnings(exo_model)

# exo-make-arm: writes the URDF of a subject's arm (config/subjects.yaml).
add_executable(exo-make-arm tools/make_arm.cpp)
target_link_libraries(exo-make-arm PRIVATE exo::model exo::cli)
exo_target_warnings(exo-make-arm)

# exo-kinematics: the exoskeleton's forward kinematics for rows of joint positions (exo-bench's
# hand path and speed from the drives' encoders).
add_executable(exo-kinematics tools/exo_kinematics.cpp)
target_link_libraries(exo-kinematics PRIVATE exo::model exo::cli)
exo_target_warnings(exo-kinematics)

# exo-fit-exoskeleton: the exoskeleton configuration fitted to a subject (exo-bench's per-subject
# fit; docs/models.md "Per-subject fit").
add_executable(exo-fit-exoskeleton tools/fit_exoskeleton.cpp)
target_link_libraries(exo-fit-exoskeleton PRIVATE exo::model exo::cli)
exo_target_warnings(exo-fit-exoskeleton)
