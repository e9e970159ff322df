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

# ns per call of every public function of src/math, the weights per falloff and blend()
# per mode at 1, 8, 64 and 512 probes, and deform_points per mode on 100k points at the
# same probe counts. About 25 s on 2 cores.
#
#   build/bench/bench_math --benchmark_filter='blend/|point_weights/'
add_executable(bench_math math_functions.cpp)
target_link_libraries(bench_math PRIVATE probedeform_deform benchmark::benchmark
  probedeform_warnings)

# The Vulkan backend beside the CPU: 10M points, 8 probes, every blend mode; upload,
# dispatch and download reported apart.
#
#   LP_NUM_THREADS=2 build/bench/bench_gpu_deform
add_executable(bench_gpu_deform gpu_deform.cpp)
target_link_libraries(bench_gpu_deform PRIVATE probedeform_gpu probedeform_deform benchmark::benchmark
  probedeform_warnings)

# The native float backend (--backend simd) per instruction set beside the double CPU
# reference, and the machine's limits: one fixed affine map (the floor of our API) and a
# float3 copy (memory bandwidth). 10M points, 8 probes, lie, inverse weights, 1 and 2 threads.
#
#   build/bench/bench_simd_deform --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
add_executable(bench_simd_deform simd_deform.cpp)
target_link_libraries(bench_simd_deform PRIVATE probedeform_simd benchmark::benchmark
  probedeform_warnings)

# The simd backend beside a hand-written native float kernel of the same blend (structure of
# arrays, every probe at every point, TBB on all cores): both rates and their ratio, one run.
# The kernel's flags are the backend's (sqrt vectorises, a * b + c fuses where FMA exists),
# and -fno-trapping-math, without which GCC keeps the arms of the selects (a product, a
# division) as branches and the loop scalar (7x slower).
#
#   build/bench/bench_simd_floor --runs 5
add_executable(bench_simd_floor simd_floor.cpp)
target_link_libraries(bench_simd_floor PRIVATE probedeform_simd probedeform_warnings)
set_source_files_properties(simd_floor.cpp PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math;-ffp-contract=fast;-Wno-psabi")

# The inputs of the end-to-end VDB benchmark (bench/vdb_cache_bench.sh): a seeded point
# cache (P fxpt16, v, id, Cd), its 8-probe rig, and the same blend as an OpenVDB AX program.
#
#   build/bench/make_vdb_cache --points 10000000 --out build/bench/vdb_cache/10000000
#   bash bench/vdb_cache_bench.sh build 10000000    (generates them if missing, then times)
add_executable(make_vdb_cache make_vdb_cache.cpp)
target_link_libraries(make_vdb_cache PRIVATE probedeform_deform OpenVDB::openvdb CLI11::CLI11
  nlohmann_json::nlohmann_json probedeform_warnings)

# The mesh deformer against mesh size (bench/arap_bench.sh runs both and joins them): ours
# (mesh::ArapSolver: factor, face targets, solve with 1 and 5 iterations) and CGAL's
# Surface_mesh_deformation (preprocess, one iteration), on assets/tentacle.ply subdivided
# to 10k .. 200k vertices (bench/mesh_subdivision.hpp) and posed by tentacle_swirl.json.
#
#   cmake --build build --target bench_arap bench_cgal_arap
#   bash bench/arap_bench.sh build
add_executable(bench_arap arap_bench.cpp)
target_link_libraries(bench_arap PRIVATE probedeform_mesh probedeform_io CLI11::CLI11
  probedeform_warnings)
target_compile_definitions(bench_arap PRIVATE PROBEDEFORM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Built only where Debian's libcgal-dev (header-only CGAL 5) and its Eigen support are found.
find_package(CGAL QUIET)
if(CGAL_FOUND)
  include(CGAL_Eigen3_support)
endif()
if(TARGET CGAL::Eigen3_support)
  add_executable(bench_cgal_arap cgal_arap_bench.cpp)
  target_link_libraries(bench_cgal_arap PRIVATE probedeform_rig probedeform_io CGAL::CGAL
    CGAL::Eigen3_support CLI11::CLI11 probedeform_warnings)
  target_compile_definitions(bench_cgal_arap PRIVATE PROBEDEFORM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
else()
  message(STATUS "bench: CGAL (with Eigen support) not found: bench_cgal_arap not built")
endif()

# The scaling study's picture: bench/results/scaling.csv drawn as two
# log-log panels (points/s against points and against probes) with our own PNG writer and
# text, so that no plotting package is needed. bench/scaling_study.sh runs it.
#
#   build/bench/bench_plot_scaling bench/results/scaling.csv bench/results/scaling.png
add_executable(bench_plot_scaling plot_scaling.cpp)
target_link_libraries(bench_plot_scaling PRIVATE probedeform_render probedeform_warnings)

# Parse time of the rig, PLY, OBJ, OFF and XYZ parsers at N and 2N (rig 10^6 probes, PLY
# headers of 200k properties or elements, OBJ 200k groups): linear parsers double.
#
#   build/bench/bench_parse
add_executable(bench_parse parse.cpp)
target_link_libraries(bench_parse PRIVATE probedeform_rig probedeform_io benchmark::benchmark
  probedeform_warnings)

# ns per point of the attribute rules and per splat of the Gaussian-splat rules (SH band
# rotation, Σ' = J Σ Jᵀ), one thread.
#
#   build/bench/bench_attribute_rules
add_executable(bench_attribute_rules attribute_rules.cpp)
target_link_libraries(bench_attribute_rules PRIVATE probedeform_math benchmark::benchmark
  probedeform_warnings)

# The Gaussian-splat benchmark's input (bench/splat_bench.sh runs it): N splats of SH
# degree 3 in the 3DGS PLY layout and a rig that turns and stretches them.
#
#   bash bench/splat_bench.sh build 3000000
add_executable(make_splats make_splats.cpp)
target_link_libraries(make_splats PRIVATE probedeform_math CLI11::CLI11 probedeform_warnings)

# A checked, durable write (util/atomic_file.hpp: exclusive temporary, every write checked,
# fsync of file and folder, rename) against a plain std::ofstream, 1 to 256 MiB.
#
#   build/bench/bench_atomic_write --benchmark_repetitions=3
add_executable(bench_atomic_write atomic_write.cpp)
target_link_libraries(bench_atomic_write PRIVATE probedeform_util benchmark::benchmark probedeform_warnings)
target_compile_definitions(bench_atomic_write PRIVATE PROBEDEFORM_BENCH_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# Each Vulkan device's heaps, memory types, resizable BAR and compute limits, the one-matrix
# floor with its buffers in device-local memory and in host memory, and vkCmdCopyBuffer
# host -> device, device -> host and device -> device. The GPU bundle's run.sh
# (scripts/gpu_bundle.sh) prints it first.
#
#   build/bench/gpu_device_report --points 1000000 --copy-mib 16
add_executable(gpu_device_report gpu_device_report.cpp)
target_link_libraries(gpu_device_report PRIVATE probedeform_gpu probedeform_shaders CLI11::CLI11
  probedeform_warnings)
