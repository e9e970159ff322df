#!/usr/bin/env bash
# Regenerates assets/gallery/*.png, the paper's figures drawn from the bundled assets and
# rigs by `probedeform render`. Builds nothing: it expects build/src/probedeform (run
# scripts/build.sh first), or the executable named by $PROBEDEFORM. Runs in seconds.
#
#   plate.png                       Figure 6: the plate bent by one probe, coloured by displacement
#   tentacle_swirl.png              Figure 2: the swirl at frame 48 with the lie, quat and linear blends
#   particles.png                   Figure 3: the particle torus and its six probes
#   pillar_vertex.png, pillar_arap.png
#                                   Figures 5 and 8: the twisted pillar, vertex by vertex and
#                                   as-rigid-as-possible with its painted stiffness
#   tentacle_weights_inverse.png, tentacle_weights_harmonic.png
#                                   Figure 7: the tip probe's weight, inverse distance and harmonic
#   splats.png                      Gaussian splats at rest and turned and stretched, each drawn
#                                   as its covariance's ellipse at 2 standard deviations
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
probedeform="${PROBEDEFORM:-$root/build/src/probedeform}"
if [[ ! -x "$probedeform" ]]; then
  echo "make_gallery.sh: $probedeform not found: build it first (scripts/build.sh)" >&2
  exit 2
fi
assets="$root/assets"
rigs="$assets/rigs"
gallery="${GALLERY:-$assets/gallery}"  # $GALLERY: elsewhere (the test compares)
size=480x360  # per panel: small pictures, small files
mkdir -p "$gallery"

render() { "$probedeform" render --size "$size" "$@"; }

render "$assets/plate.ply" --rig "$rigs/plate_bend.json" --color displacement -o "$gallery/plate.png"
render "$assets/tentacle.ply" --rig "$rigs/tentacle_swirl.json" --frame 48 --compare-blends lie,quat,linear \
  -o "$gallery/tentacle_swirl.png"
render "$assets/particles.ply" --rig "$rigs/particles_six.json" --background dark -o "$gallery/particles.png"
render "$assets/pillar.ply" --rig "$rigs/pillar_twist.json" -o "$gallery/pillar_vertex.png"
render "$assets/pillar.ply" --rig "$rigs/pillar_twist.json" --arap --iterations 5 --stiffness stiffness \
  -o "$gallery/pillar_arap.png"
render "$assets/tentacle.ply" --rig "$rigs/tentacle_swirl.json" --weights inverse --color weight:tip \
  -o "$gallery/tentacle_weights_inverse.png"
render "$assets/tentacle.ply" --rig "$rigs/tentacle_swirl.json" --weights harmonic --color weight:tip \
  -o "$gallery/tentacle_weights_harmonic.png"
render "$assets/splats.ply" --rig "$rigs/splats_twist.json" --compare-blends rest,lie \
  --camera 0.33,-6.2,1.0,0.33,0,0.3,0,0,1,35 -o "$gallery/splats.png"
echo "make_gallery.sh: wrote $(ls "$gallery"/*.png | wc -l) pictures to $gallery"
