# A program outside probedeform's build that uses the installed library, as a user would:
# find_package(probedeform) with CMAKE_PREFIX_PATH at the install.
cmake_minimum_required(VERSION 3.16)
project(probedeform_consumer LANGUAGES CXX)

find_package(probedeform 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_compile_features(consumer PRIVATE cxx_std_17)
target_link_libraries(consumer PRIVATE probedeform::probedeform)
