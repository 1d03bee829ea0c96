# Google Benchmark programs of exo::controller. Run from the build tree, e.g.
#   build/controller/bench/exo_model_bench --benchmark_repetitions=20 \
#     --benchmark_report_aggregates_only=true
add_executable(exo_model_bench model_bench.cpp)
target_link_libraries(exo_model_bench PRIVATE exo::controller benchmark::benchmark)
target_compile_definitions(exo_model_bench PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_model_bench)

# The control law's per-cycle compute: each method, and the per-cycle median / p99 of
# bas+fcm. Run e.g. build/controller/bench/exo_law_bench --benchmark_repetitions=20 \
#   --benchmark_report_aggregates_only=true
add_executable(exo_law_bench law_bench.cpp)
target_link_libraries(exo_law_bench PRIVATE exo::controller benchmark::benchmark)
target_compile_definitions(exo_law_bench PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_law_bench)
