#!/usr/bin/env bash
# Installs every Debian 12 package tempomesh needs to build, test and
# benchmark. Idempotent: quiet and quick when everything is already there.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config git xz-utils
  libeigen3-dev libnanoflann-dev libdraco-dev draco libtinygltf-dev nlohmann-json3-dev
  libcli11-dev libfmt-dev libstb-dev libpng-dev libturbojpeg0-dev libaom-dev libdav1d-dev libvpx-dev
  libgtest-dev libgmock-dev libbenchmark-dev libtinyobjloader-dev
  cloudcompare clang libclang-rt-14-dev clang-format clang-tidy
  libcpp-httplib-dev libmeshoptimizer-dev python3-jsonschema
  libsndfile1-dev libsoxr-dev libopus-dev libwebm-dev
  emscripten chromium slurm-wlm munge
)
# cloudcompare is the reference the eval stage is checked against (tests/eval);
# its tests skip with a message if it is missing. clang-format and clang-tidy
# check the sources (scripts/format.sh, scripts/tidy.sh). clang and its runtime build
# the decoder's libFuzzer target (scripts/fuzz.sh). libpng and libjpeg-turbo
# decode texture images; libaom, dav1d and libvpx code the texture track (AV1, VP9;
# BSD-licensed, used directly rather than through libavcodec); nodejs and npm run
# tools/ktx2png (KTX2/Basis textures). cpp-httplib serves packaged streams (tempomesh
# serve); meshoptimizer compresses exported glTF (EXT_meshopt_compression);
# libsndfile reads sound files (WAV, FLAC, Ogg, MP3), soxr resamples them and libopus codes the
# sound track (audio/); libwebm's parser reads back the WebM files decode writes (tests/io). python3-jsonschema checks manifests against docs/schema in the tests. slurm-wlm and munge
# run a one-node Slurm on loopback for the cluster path's test (tests/slurm, scripts/slurm).
# emscripten compiles the stream decoder to WebAssembly for the web player
# (scripts/build_web.sh); Debian's chromium runs the player's tests headless.

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm from Debian unless a node and npm are on the PATH already.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The npm packages (package.json, pinned by package-lock.json): three's Basis
# transcoder for tools/ktx2png, the browser tests' playwright-core, TypeScript and three's types
# for the module's declarations. Installed again only when the lock file changed.
root=$(cd "$(dirname "$0")/.." && pwd)
if [ ! -f "$root/node_modules/.package-lock.json" ] || [ "$root/package-lock.json" -nt "$root/node_modules/.package-lock.json" ]; then
  echo "setup: npm ci" >&2
  if ! (cd "$root" && npm ci --ignore-scripts --no-audit --no-fund >/dev/null); then
    echo "setup: npm ci failed (no npm registry?): tools/ktx2png cannot run, and its test skips" >&2
  fi
fi
