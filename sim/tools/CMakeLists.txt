# exo-sim: the Bullet physics server that is the hardware on the bus (docs/simulator.md).
add_executable(exo_sim_bin exo_sim.cpp)
set_target_properties(exo_sim_bin PROPERTIES OUTPUT_NAME exo-sim)
target_link_libraries(exo_sim_bin PRIVATE exo::sim exo::hil exo::cli)
exo_target_warnings(exo_sim_bin)
install(TARGETS exo_sim_bin RUNTIME DESTINATION bin)

# exo-lockstep-sync: a trivial lock-step SYNC source for exo-sim's real-time factor
# (scripts/bench-sim-rtf). Raw SocketCAN only.
add_executable(exo_lockstep_sync exo_lockstep_sync.cpp)
set_target_properties(exo_lockstep_sync PROPERTIES OUTPUT_NAME exo-lockstep-sync)
exo_target_warnings(exo_lockstep_sync)
target_link_libraries(exo_lockstep_sync PRIVATE exo::hil exo::cli)
