# Google Benchmark programs of exo::sim. Run from the build tree, e.g.
#   build/sim/bench/exo_sim_bench --benchmark_repetitions=10 \
#     --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
# (scripts/bench-sim-step). It prints the medians of the full-scene step and the bare Bullet
# step, their ratio and the real-time factor, the host's effective clock and each step in cycles,
# with Bullet's articulated-body pass of the two bodies alone.
add_executable(exo_sim_bench sim_bench.cpp)
target_link_libraries(exo_sim_bench PRIVATE exo::sim exo::model benchmark::benchmark)
target_compile_definitions(exo_sim_bench PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_sim_bench)

# In the default test command (label bench): the program runs and prints its figures, so the
# output of every CI run carries them; it never fails on slowness (timing is not a test).
if(EXO_BUILD_TESTS)
  add_test(NAME exo_sim_step_bench
           COMMAND exo_sim_bench --benchmark_repetitions=3
                   --benchmark_enable_random_interleaving=true
                   --benchmark_report_aggregates_only=true)
  set_tests_properties(exo_sim_step_bench PROPERTIES LABELS bench TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "ratio [0-9.]+ \\(target <= 1.5\\)")
endif()
