#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for a bounded
# time with memory and time limits:
#   fuzz_decode      the .tmv decoder, from the decoder's sources alone (no
#                    encoder, no Eigen sparse solver), seeded with tests/codec/streams/;
#   fuzz_video       the texture track's video decoders (dav1d, libvpx) through
#                    tests/video/fuzz_video.cpp, seeded with the packets of a stream the CLI writes;
#   fuzz_sound       the sound decoders: sound files through libsndfile, and a stream's sound
#                    blocks through libopus (tests/audio/fuzz_sound.cpp), seeded with the sample's
#                    WAV in other formats (sox, where present) and a stream with a sound track;
#   fuzz_package     a packaged stream's manifest, Range headers and request paths
#                    (tests/package/fuzz_package.cpp), seeded with a package the CLI writes;
#   fuzz_read_obj/ply/off/gltf/glb/drc/png
#                    the mesh readers and the texture image decoder (PNG and
#                    JPEG; tests/io/fuzz_read.cpp, one binary per format), seeded with real files from ../shared/data (where
#                    present), small meshes the CLI writes and tests/hostile/files/.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
#   SECONDS: the decoder's time (default 60; TEMPOMESH_FUZZ_SECONDS too); each
#   reader gets half of it. TARGETs: a subset (decode video sound package obj ply off gltf glb drc png).
# A finding (crash, leak, time-out, memory limit, an exception other than
# tempomesh::Error) fails the script; its input is kept in build-fuzz/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-${TEMPOMESH_FUZZ_SECONDS:-60}}
shift || true
targets=${*:-decode video sound package obj ply off gltf glb drc png}
reader_seconds=$(( seconds / 2 > 0 ? seconds / 2 : 1 ))
out=$root/build-fuzz
mkdir -p "$out/obj"
src=$root/src/tempomesh
data=${TEMPOMESH_DATA:-$root/../shared/data}
# httplib's own defines (its TLS, zlib and brotli parts), so that its classes have the layout
# of the library they link against.
read -r -a httplib_flags <<<"$(pkg-config --cflags cpp-httplib 2>/dev/null || true)"
# libopus's header lives in its own folder.
read -r -a opus_flags <<<"$(pkg-config --cflags opus 2>/dev/null || true)"
flags=(-std=c++20 -O1 -gline-tables-only -fsanitize=address,undefined -fno-sanitize-recover=undefined -I "$root/src"
  -I /usr/include/eigen3 "${httplib_flags[@]}" "${opus_flags[@]}")
limits=(-rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 -print_final_stats=1)
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1

# Objects are kept between runs and rebuilt when their source is newer; a header
# newer than the last run (a struct's layout changed) rebuilds them all.
stamp=$out/obj/.headers
if [ -f "$stamp" ] && [ -n "$(find "$root/src" -name '*.h' -newer "$stamp" -print -quit)" ]; then
  rm -f "$out"/obj/*.o
fi
touch "$stamp"

# One object per source, compiled once for every target that needs it.
object() {
  local source=$1 name
  name=$(echo "${source#"$src"/}" | tr '/' '_')
  name=$out/obj/${name%.cpp}.o
  if [ ! -f "$name" ] || [ "$source" -nt "$name" ]; then
    clang++ "${flags[@]}" -fsanitize=fuzzer-no-link -DTINYGLTF_NO_STB_IMAGE -DTINYGLTF_NO_STB_IMAGE_WRITE -w \
      -c "$source" -o "$name"
  fi
  echo "$name"
}
# Every object the targets link, compiled as many at a time as there are cores first (the
# targets below then find them made: `object` compiles only what is missing or older than its
# source, and reports a failure there, one at a time).
prebuild=(core/mesh core/geometry core/topology core/files core/parallel core/image core/log core/sha256
  codec/key_coder codec/detail/inter_state codec/inter_decoder codec/detail/container codec/stream_reader
  video/video audio/sound audio/opus package/manifest package/package_reader serve/serve
  io/io io/obj io/ply io/off io/draco io/gltf io/image io/detail/tiny_gltf_impl)
for f in "${prebuild[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
  (object "$src/$f.cpp" >/dev/null 2>&1 || true) &
done
wait
core=()
for f in mesh geometry topology files parallel image log; do core+=("$(object "$src/core/$f.cpp")"); done

run_target() {  # name corpus seconds [max_len]
  local name=$1 corpus=$2 time=$3 max_len=${4:-}
  echo "-- $name: ${time} s, corpus of $(find "$out/$corpus" -type f | wc -l) inputs"
  (cd "$out" && "./$name" "$corpus" -max_total_time="$time" "${limits[@]}" ${max_len:+-max_len=$max_len} 2>&1 |
    tail -n 12)
}

if [[ " $targets " == *" decode "* ]]; then
  decoder=()
  for f in codec/key_coder codec/detail/inter_state codec/inter_decoder codec/detail/container codec/stream_reader; do
    decoder+=("$(object "$src/$f.cpp")")
  done
  clang++ "${flags[@]}" -fsanitize=fuzzer "$root/tests/codec/fuzz_decode.cpp" "${decoder[@]}" "${core[@]}" -lfmt \
    -lpthread -o "$out/fuzz_decode"
  mkdir -p "$out/corpus"
  # Seeds: every test stream whole (mode 0) and from its first key block on (mode 1).
  for f in "$root"/tests/codec/streams/v*/*.tmv "$root"/tests/hostile/files/*.tmv; do
    name=$(basename "$f" .tmv)
    { printf '\x00'; cat "$f"; } > "$out/corpus/0_$name"
    if [ "$(stat -c %s "$f")" -gt 200 ]; then
      { printf '\x01'; tail -c +145 "$f"; } > "$out/corpus/1_$name"
    fi
  done
  printf '\x02\x00\x00\x00\x00' > "$out/corpus/2_zero"
  # A stream with a texture track (format 1.1), written by the CLI.
  cli=$root/build/apps/tempomesh/tempomesh
  if [ -x "$cli" ] && [ ! -f "$out/textured.tmv" ]; then
    "$cli" sample --frames 3 --faces 600 --texture-size 16 -o "$out/textured_sample" -y >/dev/null
    "$cli" encode "$out/textured_sample/frames" -o "$out/textured.tmv" --texture-size 16 -y >/dev/null
    "$cli" encode "$out/textured_sample/frames" -o "$out/textured_vp9.tmv" --texture-size 16 \
      --texture-codec vp9 -y >/dev/null
  fi
  for f in "$out"/textured*.tmv; do
    [ -f "$f" ] && { printf '\x00'; cat "$f"; } > "$out/corpus/0_$(basename "$f" .tmv)"
  done
  run_target fuzz_decode corpus "$seconds"
fi

if [[ " $targets " == *" video "* ]]; then
  video=()
  for f in codec/key_coder codec/detail/inter_state codec/inter_decoder codec/detail/container codec/stream_reader \
    video/video; do
    video+=("$(object "$src/$f.cpp")")
  done
  clang++ "${flags[@]}" -fsanitize=fuzzer "$root/tests/video/fuzz_video.cpp" "${video[@]}" "${core[@]}" \
    -laom -ldav1d -lvpx -lfmt -lpthread -o "$out/fuzz_video"
  mkdir -p "$out/corpus_video"
  # Seeds: the textured streams whole (mode 0; their packets are real AV1 and VP9).
  for f in "$out"/textured*.tmv; do
    [ -f "$f" ] && { printf '\x00'; cat "$f"; } > "$out/corpus_video/0_$(basename "$f" .tmv)"
  done
  run_target fuzz_video corpus_video "$reader_seconds" 262144
fi

if [[ " $targets " == *" sound "* ]]; then
  sound=()
  for f in codec/key_coder codec/detail/inter_state codec/inter_decoder codec/detail/container codec/stream_reader \
    audio/sound audio/opus; do
    sound+=("$(object "$src/$f.cpp")")
  done
  clang++ "${flags[@]}" -fsanitize=fuzzer "$root/tests/audio/fuzz_sound.cpp" "${sound[@]}" "${core[@]}" \
    -lsndfile -lsoxr -lopus -lfmt -lpthread -o "$out/fuzz_sound"
  mkdir -p "$out/corpus_sound"
  # Seeds: the sample's sound as WAV (and FLAC, Ogg Vorbis, MP3 where sox writes them), short;
  # a stream with a sound track, written by the CLI.
  cli=$root/build/apps/tempomesh/tempomesh
  if [ -x "$cli" ] && [ ! -f "$out/sound.tmv" ]; then
    "$cli" sample --frames 3 --faces 600 --texture-size 16 -o "$out/sound_sample" -y >/dev/null
    "$cli" encode "$out/sound_sample/frames" -o "$out/sound.tmv" --no-texture-track \
      --audio "$out/sound_sample/audio.wav" --audio-bitrate 12 -y >/dev/null
  fi
  if [ -f "$out/sound_sample/audio.wav" ]; then
    { printf '\x00'; cat "$out/sound_sample/audio.wav"; } > "$out/corpus_sound/0_wav"
    for ext in flac ogg mp3; do
      if command -v sox >/dev/null && sox "$out/sound_sample/audio.wav" -r 8000 "$out/sound_sample/s.$ext" 2>/dev/null; then
        { printf '\x00'; cat "$out/sound_sample/s.$ext"; } > "$out/corpus_sound/0_$ext"
      fi
    done
  fi
  [ -f "$out/sound.tmv" ] && { printf '\x01'; cat "$out/sound.tmv"; } > "$out/corpus_sound/1_stream"
  LSAN_OPTIONS=suppressions=$root/tests/audio/lsan.supp run_target fuzz_sound corpus_sound "$reader_seconds" 65536
fi

if [[ " $targets " == *" package "* ]]; then
  package=()
  for f in codec/key_coder codec/detail/inter_state codec/inter_decoder codec/detail/container codec/stream_reader \
    video/video package/manifest package/package_reader serve/serve core/sha256; do
    package+=("$(object "$src/$f.cpp")")
  done
  clang++ "${flags[@]}" -fsanitize=fuzzer "$root/tests/package/fuzz_package.cpp" "${package[@]}" "${core[@]}" \
    -lcpp-httplib -laom -ldav1d -lvpx -lfmt -lpthread -o "$out/fuzz_package"
  mkdir -p "$out/corpus_package"
  # Seeds: a manifest the CLI writes, Range headers, request paths.
  cli=$root/build/apps/tempomesh/tempomesh
  if [ -x "$cli" ] && [ ! -f "$out/package/manifest.json" ]; then
    "$cli" sample --frames 4 --faces 600 --texture-size 16 -o "$out/package_sample" -y >/dev/null
    "$cli" package "$out/package_sample/frames" -o "$out/package" --key-interval 2 \
      --ladder 1:2.5e-4:16:50,0.5:1e-3:16:20 -y >/dev/null
  fi
  [ -f "$out/package/manifest.json" ] && { printf '\x00'; cat "$out/package/manifest.json"; } > "$out/corpus_package/0_manifest"
  printf '\x01\x00\x10\x00\x00\x00\x00\x00\x00bytes=0-9,-5,100-' > "$out/corpus_package/1_range"
  printf '\x02/debian/../x' > "$out/corpus_package/2_path"
  run_target fuzz_package corpus_package "$reader_seconds" 65536
fi

# Copies the first N files (in sorted order) that a command lists into DIR. Not a pipe into
# head: with pipefail, the lister killed by SIGPIPE when head has enough would fail the script
# (at random, with no message).
copy_first() {  # N DIR COMMAND...
  local n=$1 dir=$2 files=()
  shift 2
  mapfile -t files < <("$@" 2>/dev/null | sort)
  [ ${#files[@]} -eq 0 ] || cp -t "$dir/" "${files[@]:0:$n}"
}

readers=()
for f in io obj ply off draco gltf image detail/tiny_gltf_impl; do readers+=("$(object "$src/io/$f.cpp")"); done
reader_main=$root/tests/io/fuzz_read.cpp

# Seeds the CLI writes: small remeshed meshes in every format, a textured
# sample frame (its MTL after a "#mtl" line, as fuzz_read.cpp splits it).
seeds=$out/seeds
mkdir -p "$seeds"
cli=$root/build/apps/tempomesh/tempomesh
if [ -x "$cli" ] && [ ! -f "$seeds/done" ]; then
  "$cli" sample --frames 1 --faces 600 --texture-size 16 -o "$seeds/sample" -y >/dev/null
  for ext in obj ply off; do
    "$cli" remesh "$seeds/sample/frames/00000.obj" -o "$seeds/small.$ext" --target-vertices 120 --samples 1000 \
      -y >/dev/null
  done
  { sed 's/^mtllib .*/mtllib m.mtl/' "$seeds/sample/frames/00000.obj"; echo '#mtl'
    cat "$seeds/sample/frames/00000.mtl"; } > "$seeds/textured.obj"
  touch "$seeds/done"
fi
# JPEG seeds for the image decoder (stb_image_write from Debian's libstb): colour and grey.
if [ ! -f "$seeds/rgb.jpg" ]; then
  cat > "$out/make_jpeg.c" <<'C'
#include <stb_image_write.h>
int main(void) {
  unsigned char px[24 * 16 * 3];
  for (int i = 0; i < 24 * 16 * 3; ++i) px[i] = (unsigned char)(i * 37 % 251);
  return !(stbi_write_jpg("rgb.jpg", 24, 16, 3, px, 80) && stbi_write_jpg("grey.jpg", 24, 16, 1, px, 60));
}
C
  cc -I /usr/include/stb "$out/make_jpeg.c" -lstb -o "$out/make_jpeg" && (cd "$seeds" && "$out/make_jpeg")
fi

for ext in obj ply off gltf glb drc png; do
  [[ " $targets " == *" $ext "* ]] || continue
  clang++ "${flags[@]}" -fsanitize=fuzzer "-DTEMPOMESH_FUZZ_EXT=\".$ext\"" "$reader_main" "${readers[@]}" \
    "${core[@]}" -ldraco -lfmt -lpng -lturbojpeg -lpthread -o "$out/fuzz_read_$ext"
  corpus=$out/corpus_$ext
  mkdir -p "$corpus"
  for f in "$seeds"/*."$ext" "$root"/tests/hostile/files/*."$ext"; do
    [ -f "$f" ] && cp "$f" "$corpus/"
  done
  max_len=65536
  case $ext in  # real files of the shared data, the smallest few
    off) copy_first 4 "$corpus" find "$data" -name '*.off' -size -200k; max_len=262144 ;;
    glb) copy_first 3 "$corpus" find "$data" -name '*.glb' -size -200k; max_len=262144 ;;
    drc) copy_first 2 "$corpus" find "$data" -name '*.drc'; max_len=262144 ;;
    png) copy_first 2 "$corpus" find "$seeds/sample" -name '*.png'; cp "$seeds"/*.jpg "$corpus/" ;;
  esac
  run_target "fuzz_read_$ext" "corpus_$ext" "$reader_seconds" "$max_len"
done
