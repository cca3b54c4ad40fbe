// Per-format entry points behind read_mesh / write_mesh (internal).
#pragma once

#include "tempomesh/core/files.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/io/io.h"

#include <filesystem>
#include <string>
#include <string_view>

namespace tempomesh::detail {

Mesh read_obj(const std::filesystem::path& path, const ReadOptions& options);
Mesh read_ply(const std::filesystem::path& path, const ReadOptions& options);
Mesh read_off(const std::filesystem::path& path, const ReadOptions& options);
Mesh read_draco(const std::filesystem::path& path, const ReadOptions& options);
Mesh read_gltf_scene(const std::filesystem::path& path, const ReadOptions& options);

/// The files of an OBJ: the OBJ, and its MTL when the mesh has a texture.
std::vector<FileContent> format_obj(const std::filesystem::path& path, const Mesh& mesh,
                                    const WriteOptions& options);
std::string format_ply(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options);
std::string format_off(const Mesh& mesh, const WriteOptions& options);

/// Largest MTL file read (bytes): a material library is a few lines.
inline constexpr std::uint64_t kMaxMtlBytes = std::uint64_t{16} << 20;

/// The whole regular file as bytes (read_regular_file); throws IoError naming
/// the path when it cannot be read, is not a regular file or is too large.
std::string read_file(const std::filesystem::path& path, std::uint64_t max_bytes = kMaxInputFileBytes);

/// Appends the shortest text that reads back as exactly `x` (as a float when
/// `x` is a float value, which keeps float data short); with `decimals` 0 to 17, `x` rounded
/// to that many decimals, trailing zeros dropped.
void append_number(std::string& out, double x, int decimals = -1);

/// The decimals that keep a number within `resolution` of its value (rounding to d
/// decimals moves it by at most half of 10^-d); -1 (exact) when `resolution` is not positive
/// or would need more than 17.
int decimals_for(double resolution);

/// Appends `prefix`, then the coefficients of `v` separated by spaces, then a newline:
/// one OBJ/OFF text line such as "v 1 2 3".
template <typename Vector>
void append_line(std::string& out, std::string_view prefix, const Vector& v, int decimals = -1) {
  out += prefix;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (k > 0 || !prefix.empty()) out += ' ';
    append_number(out, v[k], decimals);
  }
  out += '\n';
}

/// Parses a decimal number at the start of `s` (a leading '+' allowed);
/// returns the characters consumed, 0 when there is no number.
std::size_t parse_number(std::string_view s, double* value);
/// Parses a decimal integer at the start of `s`; returns characters consumed or 0.
std::size_t parse_integer(std::string_view s, long long* value);

/// Removes faces that repeat a vertex index (with their UV/normal triangles).
/// Returns how many were removed.
std::size_t drop_index_degenerate_faces(Mesh& mesh);

}  // namespace tempomesh::detail
