#!/usr/bin/env bash
# Copies the studio page's JavaScript libraries, at the versions pinned in torchlight/studio/package-lock.json,
# from the npm registry into torchlight/studio/static/vendor/ (committed: the studio needs no npm, no build step
# and no CDN at run time). Run it after changing torchlight/studio/package.json:
#   bash scripts/vendor_js.sh
set -euo pipefail
cd "$(dirname "$0")/.."
studio=torchlight/studio
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$studio/package.json" "$studio/package-lock.json" "$work/"
(cd "$work" && npm ci --no-audit --no-fund --ignore-scripts >/dev/null)
vendor="$studio/static/vendor"
rm -rf "$vendor"
mkdir -p "$vendor/three/addons/controls" "$vendor/three-mesh-bvh"
m="$work/node_modules"
cp "$m/three/build/three.module.js" "$m/three/build/three.core.js" "$m/three/LICENSE" "$vendor/three/"
cp "$m/three/examples/jsm/controls/OrbitControls.js" "$vendor/three/addons/controls/"
cp "$m/three-mesh-bvh/build/index.module.js" "$m/three-mesh-bvh/LICENSE" "$vendor/three-mesh-bvh/"
for p in three three-mesh-bvh; do
  node -e "console.log('$p', require('$m/$p/package.json').version)"
done > "$vendor/VERSIONS"
cat "$vendor/VERSIONS"
