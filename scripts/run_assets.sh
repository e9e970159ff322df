#!/usr/bin/env bash
# The main job: install what is missing, build, and deform the bundled assets into out/
# with the paper's rigs (Figures 2, 3 and 6, and two more), the particles as a VDB cache,
# the meshes through the as-rigid-as-possible deformer (Figures 5 and 8), and a Gaussian-
# splat scene whose covariances and spherical harmonics follow the deformation.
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
# Gaussian splats (3DGS layout, SH degree 3), turned and stretched: every splat's
# covariance becomes J Σ Jᵀ and its spherical harmonics turn with the rotation of J.
$probedeform deform assets/rigs/splats_twist.json assets/splats.ply -o out/splats_twist.ply
$probedeform info out/splats_twist.ply
# Pictures: the swirl with three blends side by side (Figure 2), the ARAP pillar, the splats
# before and after as their covariance ellipses.
$probedeform render assets/tentacle.ply --rig assets/rigs/tentacle_swirl.json --frame 48 \
  --compare-blends lie,quat,linear -o out/tentacle_swirl.png
$probedeform render assets/pillar.ply --rig assets/rigs/pillar_twist.json --arap --iterations 5 \
  --stiffness stiffness --color displacement -o out/pillar_twist_arap.png
$probedeform render assets/splats.ply --rig assets/rigs/splats_twist.json --compare-blends rest,lie \
  --camera 0.33,-6.2,1.0,0.33,0,0.3,0,0,1,35 -o out/splats_twist.png
echo "done: the deformed assets and their pictures are in out/"
