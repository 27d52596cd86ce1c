#!/usr/bin/env bash
# Install the Khronos glTF validator pinned in package-lock.json into build/gltf-validator/
# (test time only: tests/animation/test_glb_valid.py runs it on animation.glb). Without npm it
# says so and exits 0, and those tests skip.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
dest="${GLTF_VALIDATOR_BUILD:-$root/build/gltf-validator}"
if ! command -v npm >/dev/null 2>&1; then
  echo "gltf-validator: npm not found — skipping (install nodejs and npm to validate animation.glb in the tests)" >&2
  exit 0
fi
mkdir -p "$dest"
if [ -f "$dest/node_modules/gltf-validator/package.json" ] && cmp -s "$here/package-lock.json" "$dest/package-lock.json"; then
  exit 0
fi
cp "$here/package.json" "$here/package-lock.json" "$dest/"
(cd "$dest" && npm ci --no-audit --no-fund --loglevel=error)
echo "gltf-validator: installed in $dest" >&2
