# The controller's suites, one folder per source folder of controller/src: law/ (the control
# law), signals/ (the signal chain), safety/ (the supervisor), runtime/ (ExoskeletonHardware,
# the runtime, exo-controller and its closed loop over vcan).
foreach(part law signals safety runtime)
  add_subdirectory(${part})
endforeach()
