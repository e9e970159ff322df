# Benchmarks (Google Benchmark, Debian's libbenchmark-dev). Included from the top level
# when PROBEDEFORM_BUILD_BENCH=ON.
#
#   cmake --build build --target bench_cpu_deform
#   build/bench/bench_cpu_deform --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)

# deform_points on 1M points, 8 probes, every blend mode, 1 and 2 threads.
add_executable(bench_cpu_deform cpu_deform.cpp)
target_link_libraries(bench_cpu_deform PRIVATE probedeform_deform benchmark::benchmark
  probedeform_warnings)

# The Vulkan backend beside the CPU: 10M points, 8 probes, every blend mode; upload,
# dispatch and download reported apart.
#
#   LP_NUM_THREADS=2 build/bench/bench_gpu_deform
add_executable(bench_gpu_deform gpu_deform.cpp)
target_link_libraries(bench_gpu_deform PRIVATE probedeform_gpu probedeform_deform benchmark::benchmark
  probedeform_warnings)

# The inputs of the end-to-end VDB benchmark (bench/vdb_cache_bench.sh): a seeded point
# cache (P fxpt16, v, id, Cd), its 8-probe rig, and the same blend as an OpenVDB AX program.
#
#   build/bench/make_vdb_cache --points 10000000 --out build/bench/vdb_cache/10000000
#   bash bench/vdb_cache_bench.sh build 10000000    (generates them if missing, then times)
add_executable(make_vdb_cache make_vdb_cache.cpp)
target_link_libraries(make_vdb_cache PRIVATE probedeform_deform OpenVDB::openvdb CLI11::CLI11
  nlohmann_json::nlohmann_json probedeform_warnings)
