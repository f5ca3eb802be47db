#!/usr/bin/env bash
# Re-make the vendored three.js (assets/three.module.js and its licence) from the npm
# registry: three@$THREE — the library, and from its examples OrbitControls,
# RoundedBoxGeometry and the OBJ and STL loaders (a URDF robot hand's meshes) — bundled
# into one ES module and minified by esbuild@$ESBUILD. Run by hand when upgrading
# three.js; the build and CI never run it (they need no network).
set -euo pipefail
THREE=0.187.0
ESBUILD=0.25.12
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE" "esbuild@$ESBUILD" >/dev/null
cat > entry.js <<'JS'
export * from 'three';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
export { RoundedBoxGeometry } from 'three/examples/jsm/geometries/RoundedBoxGeometry.js';
export { OBJLoader } from 'three/examples/jsm/loaders/OBJLoader.js';
export { STLLoader } from 'three/examples/jsm/loaders/STLLoader.js';
JS
banner="/* three.js $THREE (npm three@$THREE: the library, OrbitControls, RoundedBoxGeometry, OBJLoader, STLLoader), MIT License, (c) 2010-2026 three.js authors, see three-LICENSE.txt. Bundled and minified by esbuild@$ESBUILD with crates/waldo-view/assets/vendor-three.sh. */"
npx esbuild entry.js --bundle --minify --format=esm --legal-comments=none "--banner:js=$banner" --outfile="$here/three.module.js" --log-level=warning
cp node_modules/three/LICENSE "$here/three-LICENSE.txt"
echo "wrote $here/three.module.js ($(wc -c < "$here/three.module.js") bytes)"
