# Every dependency comes from a Debian 12 package (see scripts/setup.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(draco REQUIRED)

find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)  # header only, see src/tempomesh/CMakeLists.txt
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
find_package(PNG REQUIRED)  # texture images (io/image.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# The texture track (video/video.cpp): AV1 encoded by libaom, decoded by dav1d; VP9 by libvpx.
pkg_check_modules(AOM REQUIRED IMPORTED_TARGET aom)
pkg_check_modules(DAV1D REQUIRED IMPORTED_TARGET dav1d)
pkg_check_modules(VPX REQUIRED IMPORTED_TARGET vpx)
# The sound track (audio/): files read by libsndfile (LGPL, linked dynamically: WAV, FLAC,
# Ogg Vorbis/Opus, MP3), resampled by soxr (LGPL), coded by libopus (BSD).
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(OPUS REQUIRED IMPORTED_TARGET opus)
# Serving packaged streams (serve/serve.cpp): cpp-httplib (MIT; Debian builds it with OpenSSL, zlib, brotli).
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# glTF export's EXT_meshopt_compression (MIT; Debian's libmeshoptimizer-dev), optional.
find_package(meshoptimizer CONFIG QUIET)
set(TEMPOMESH_HAVE_MESHOPT ${meshoptimizer_FOUND})
if(NOT meshoptimizer_FOUND)
  message(STATUS "meshoptimizer not found: glTF export without EXT_meshopt_compression")
endif()
if(TEMPOMESH_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(TEMPOMESH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  find_package(tinyobjloader REQUIRED)  # the peer our OBJ reader is measured against
endif()
