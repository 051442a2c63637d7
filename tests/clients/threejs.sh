#!/usr/bin/env bash
# Client test: three.js's BVHLoader (npm `three`, plain Node, no DOM) reads the
# BVH files our writer produces from real clips, and the world joint positions it
# computes (all joints and end sites, 6 frames per clip) agree with our FK within
# 0.1 mm. Prints one JSON line per clip with the max difference.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CLIENT_NAME=threejs
. "$here/common.bash"

command -v node >/dev/null 2>&1 || client_missing "Node.js (node)"
[ -f "$here/node_modules/three/package.json" ] ||
    client_missing "npm package three in tests/clients/node_modules"
echo "node $(node --version), three $(node -p "require('$here/node_modules/three/package.json').version")"

client_prepare
status=0
for json in "${CLIENT_JSON[@]}"; do
    node "$here/threejs_positions.mjs" "$json" "$CLIENT_TOL_MM" || status=1
done
[ $status -eq 0 ] && echo "PASS: three.js agrees with our FK within $CLIENT_TOL_MM mm on ${#CLIENT_JSON[@]} clips (our canonical rig + real clips)"
exit $status
