// Writes the golden and must-fail streams of one format version:
//   make_test_streams STREAMS_DIR      (writes STREAMS_DIR/vMAJOR.MINOR/)
// A version's folder is written once, when that version is created, and never
// again: the tool refuses a folder that exists. Older versions' folders stay
// as they are and keep decoding (or failing with their messages) in the tests.
#include "codec/test_streams.h"
#include "tempomesh/codec/detail/bytes.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>

using namespace tempomesh;

namespace {

std::vector<std::uint8_t> read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
std::uint32_t get32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
void fix_header_crc(std::vector<std::uint8_t>& b) { put32(b, 108, codec::crc32(b.data(), 108)); }
/// Recomputes segment (at offset `seg`) payload and header checksums.
void fix_segment_crc(std::vector<std::uint8_t>& b, std::size_t seg) {
  const std::uint32_t payload = get32(b, seg + 16);
  put32(b, seg + 20, codec::crc32(b.data() + seg + 28, payload));
  put32(b, seg + 24, codec::crc32(b.data() + seg, 24));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_test_streams STREAMS_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = std::filesystem::path(argv[1]) / test::golden_dir().filename();
  if (std::filesystem::exists(dir)) {
    std::fprintf(stderr, "make_test_streams: %s exists; a version's golden streams are never regenerated\n",
                 dir.string().c_str());
    return 1;
  }
  std::filesystem::create_directories(dir);
  std::ofstream hashes(dir / "decoded.txt");
  hashes
      << "# Per decoded frame: the FNV-1a 64 hashes of the integer grid positions, the faces, and the UVs\n"
         "# with their faces, as tests/codec/test_streams.h computes them. Written with the streams.\n";
  for (const test::GoldenStream& g : test::golden_streams()) {
    g.write(dir / g.name);
    for (const std::string& line : test::decoded_hashes(dir / g.name)) hashes << line << "\n";
  }
  const std::vector<std::uint8_t> g = read(dir / "golden_sphere.tmv");
  const std::size_t seg0 = 112, seg1 = seg0 + 28 + get32(g, seg0 + 16);

  auto b = g;
  b[1] = 'X';
  write(dir / "fail_bad_magic.tmv", b);
  b = g;
  b[8] = 2;  // major version 2
  fix_header_crc(b);
  write(dir / "fail_version.tmv", b);
  b = g;
  b[40] ^= 0x10;  // a bbox byte, checksum left as it was
  write(dir / "fail_header_checksum.tmv", b);
  b = g;
  b[12] |= 0x02;  // a reserved flag bit (checksum fixed)
  fix_header_crc(b);
  write(dir / "fail_reserved_flags.tmv", b);
  write(dir / "fail_truncated_header.tmv", std::vector<std::uint8_t>(g.begin(), g.begin() + 60));
  write(dir / "fail_empty.tmv", {});
  b = g;
  b[seg1 + 28 + 200] ^= 0x01;  // inside segment 1's key block
  write(dir / "damaged_segment1.tmv", b);
  write(dir / "damaged_truncated.tmv",
        std::vector<std::uint8_t>(g.begin(), g.begin() + static_cast<long>(seg1 + 300)));
  b = g;
  put32(b, seg0 + 28 + 4 + 4, 1u << 24);  // segment 0's key: 16 M faces (checksums fixed)
  fix_segment_crc(b, seg0);
  write(dir / "damaged_huge_counts.tmv", b);
  b = g;
  put32(b, seg0 + 28 + 4 + 0, 0xFFFFFFFFu);  // segment 0's key: 4 G vertices
  fix_segment_crc(b, seg0);
  write(dir / "damaged_vertex_count.tmv", b);
  // What the decoder makes of each must-fail and damaged stream, pinned with them.
  std::ofstream failures(dir / "failures.txt");
  failures << "# Per must-fail or damaged stream: NAME, refused or the frames decoded past the damage,\n"
              "# and the messages, as tests/codec/test_streams.h (failure_record) makes them.\n";
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".tmv" && name.rfind("golden_", 0) != 0) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) failures << test::failure_record(dir / name) << "\n";
  std::printf("wrote %s\n", dir.string().c_str());
  return 0;
}
