#!/usr/bin/env bash
# The main job: install what is missing, build, and deform the bundled assets into out/
# with the paper's rigs (Figures 2, 3 and 6, and two more), the particles as a VDB cache,
# and the meshes through the as-rigid-as-possible deformer (Figures 5 and 8).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
mkdir -p out
probedeform=build/src/probedeform
$probedeform deform assets/rigs/plate_bend.json assets/plate.ply -o out/plate_bend.ply
$probedeform deform assets/rigs/tentacle_swirl.json assets/tentacle.ply -o 'out/tentacle_swirl.####.ply' --frames 1-48
$probedeform deform assets/rigs/particles_six.json assets/particles.ply -o out/particles_six.ply --velocity-from-motion
$probedeform deform assets/rigs/pillar_twist.json assets/pillar.ply -o out/pillar_twist.ply
$probedeform deform assets/rigs/sphere_squash.json assets/sphere.xyz -o out/sphere_squash.xyz
$probedeform info out/particles_six.ply
# The particles as an OpenVDB point cache (P fxpt16), deformed as a 12-frame sequence.
$probedeform convert assets/particles.ply out/particles.vdb
$probedeform deform assets/rigs/particles_six.json out/particles.vdb -o 'out/particles_six.####.vdb' --frames 1-12 --stats
$probedeform info out/particles_six.0012.vdb
# The mesh deformer (Figures 5 and 8): the pillar solved as-rigid-as-possible with its
# painted stiffness, and the tentacle's swirl solved with harmonic weights, frame by frame
# on one factor.
$probedeform deform assets/rigs/pillar_twist.json assets/pillar.ply -o out/pillar_twist_arap.ply \
  --arap --iterations 5 --stiffness stiffness --stats
$probedeform deform assets/rigs/tentacle_swirl.json assets/tentacle.ply -o 'out/tentacle_swirl_arap.####.ply' \
  --frames 1-48 --arap --weights harmonic
# Pictures: the swirl with three blends side by side (Figure 2), the ARAP pillar.
$probedeform render assets/tentacle.ply --rig assets/rigs/tentacle_swirl.json --frame 48 \
  --compare-blends lie,quat,linear -o out/tentacle_swirl.png
$probedeform render assets/pillar.ply --rig assets/rigs/pillar_twist.json --arap --iterations 5 \
  --stiffness stiffness --color displacement -o out/pillar_twist_arap.png
echo "done: the deformed assets and their pictures are in out/"
