# The generator of the bundled assets: `make_assets DIR` writes plate.ply, pillar.ply,
# tentacle.ply, particles.ply, sphere.xyz and splats.ply into DIR, deterministically (the
# committed files are its output; a test checks that they still are).
add_executable(make_assets make_assets.cpp)
target_link_libraries(make_assets PRIVATE probedeform_io probedeform_warnings)
