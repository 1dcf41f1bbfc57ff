#!/usr/bin/env bash
# Builds the browser viewer's static files (docs/viewer.md) into BUILD/viewer: `npm ci` of the
# pinned three.js, uPlot and (for the browser test) playwright-core into BUILD/viewer-npm when the
# lock file changed, then the page and the vendored modules copied beside it. Nothing is
# downloaded at run time. Called by the build (CMake target `viewer`).
# Usage: scripts/build_viewer.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
SRC=$1 OUT=$2
NPM_DIR=$OUT/viewer-npm SITE=$OUT/viewer
if ! command -v npm > /dev/null; then
  echo "viewer: npm not found (scripts/setup.sh installs it): the browser viewer is not built" >&2
  exit 0
fi
mkdir -p "$NPM_DIR" "$SITE"
if ! cmp -s "$SRC/viewer/package-lock.json" "$NPM_DIR/package-lock.json" || [ ! -d "$NPM_DIR/node_modules/three" ]; then
  cp "$SRC/viewer/package.json" "$SRC/viewer/package-lock.json" "$NPM_DIR/"
  (cd "$NPM_DIR" && npm ci --no-audit --no-fund --loglevel=error)
fi
NM=$NPM_DIR/node_modules
mkdir -p "$SITE/vendor/three/build" "$SITE/vendor/three/examples/jsm/loaders" "$SITE/vendor/three/examples/jsm/utils" \
         "$SITE/vendor/three/examples/jsm/controls" "$SITE/vendor/uplot"
cp "$NM/three/build/three.module.js" "$NM/three/build/three.core.js" "$NM/three/LICENSE" "$SITE/vendor/three/build/"
cp "$NM/three/examples/jsm/loaders/GLTFLoader.js" "$SITE/vendor/three/examples/jsm/loaders/"
cp "$NM/three/examples/jsm/utils/BufferGeometryUtils.js" "$NM/three/examples/jsm/utils/SkeletonUtils.js" "$SITE/vendor/three/examples/jsm/utils/"
cp "$NM/three/examples/jsm/controls/OrbitControls.js" "$SITE/vendor/three/examples/jsm/controls/"
cp "$NM/uplot/dist/uPlot.esm.js" "$NM/uplot/dist/uPlot.min.css" "$NM/uplot/LICENSE" "$SITE/vendor/uplot/"
cp "$SRC"/viewer/index.html "$SRC"/viewer/viewer.js "$SRC"/viewer/viewer.css "$SITE/"
