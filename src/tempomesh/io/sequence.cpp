#include "tempomesh/io/sequence.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"

#include <fmt/format.h>

#include <algorithm>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

bool is_gltf(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".gltf" || ext == ".glb";
}

/// The file-name part of a printf pattern with one integer conversion
/// (%d, %i, %u, optionally with a width such as %05d), split around it.
struct NamePattern {
  std::string prefix;
  std::string suffix;

  /// The frame number of `name`, or -1 when it does not match.
  [[nodiscard]] long long match(const std::string& name) const {
    if (name.size() <= prefix.size() + suffix.size()) return -1;
    if (name.compare(0, prefix.size(), prefix) != 0) return -1;
    if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return -1;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); })) {
      return -1;
    }
    return std::stoll(digits);
  }
};

NamePattern parse_pattern(const std::string& name, const std::string& spec) {
  NamePattern p;
  std::string* out = &p.prefix;
  int conversions = 0;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '%') {
      *out += name[i];
      continue;
    }
    if (i + 1 < name.size() && name[i + 1] == '%') {
      *out += '%';
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
    if (j >= name.size() || (name[j] != 'd' && name[j] != 'i' && name[j] != 'u')) {
      throw IoError(fmt::format("{}: pattern needs an integer conversion such as %05d", spec));
    }
    ++conversions;
    out = &p.suffix;
    i = j;
  }
  if (conversions != 1) throw IoError(fmt::format("{}: pattern must hold exactly one %d conversion", spec));
  return p;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      // Compare numerically without overflow: strip leading zeros, then length, then digits.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "5" before "005"
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

Sequence Sequence::from_files(std::vector<fs::path> files, const SequenceOptions& options) {
  Sequence s;
  s.kind_ = "files";
  s.source_ = files.size() == 1 ? files[0].string() : fmt::format("{} files", files.size());
  s.options_ = options;
  s.files_ = std::move(files);
  return s;
}

Sequence Sequence::open(const std::string& spec, const SequenceOptions& options) {
  Sequence s;
  s.source_ = spec;
  s.options_ = options;
  std::error_code ec;
  const fs::path path(spec);
  if (spec.find('%') != std::string::npos) {
    s.kind_ = "pattern";
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
      throw IoError(fmt::format("{}: folder '{}' does not exist", spec, dir.string()));
    const NamePattern pattern = parse_pattern(path.filename().string(), spec);
    s.folder_ = dir;
    s.pattern_ = path.filename().string();
    std::vector<std::pair<long long, fs::path>> found;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (!entry.is_regular_file(ec)) continue;
      const long long number = pattern.match(entry.path().filename().string());
      if (number >= 0) found.emplace_back(number, entry.path());
    }
    std::sort(found.begin(), found.end());
    for (auto& f : found) s.files_.push_back(std::move(f.second));
    if (s.files_.empty()) throw IoError(fmt::format("{}: no file matches the pattern", spec));
    return s;
  }
  if (fs::is_directory(path, ec)) {
    s.kind_ = "folder";
    s.folder_ = path;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      if (entry.is_regular_file(ec) && is_mesh_file(entry.path())) s.files_.push_back(entry.path());
    }
    std::sort(s.files_.begin(), s.files_.end(), [](const fs::path& a, const fs::path& b) {
      return natural_less(a.filename().string(), b.filename().string());
    });
    if (s.files_.empty())
      throw IoError(fmt::format("{}: folder holds no mesh files (.obj .ply .off .gltf .glb .drc)", spec));
    return s;
  }
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: no such file or folder", spec));
  if (!is_mesh_file(path)) {
    throw IoError(fmt::format("{}: unknown mesh format '{}' (expected one of .obj .ply .off .gltf .glb .drc)",
                              spec, path.extension().string()));
  }
  if (is_gltf(path)) {
    auto anim = std::make_shared<const GltfAnimation>(path, options.gltf);
    if (anim->clip_index() >= 0) {
      s.kind_ = "gltf clip";
      s.fps_ = options.gltf.fps;
      s.gltf_name_ = fmt::format("{}#{}", path.filename().string(),
                                 anim->clips()[static_cast<std::size_t>(anim->clip_index())].name);
      s.gltf_ = std::move(anim);
      s.files_.push_back(path);
      return s;
    }
  }
  s.kind_ = "file";
  s.files_.push_back(path);
  return s;
}

bool Sequence::reads(const std::filesystem::path& path) const {
  for (const fs::path& f : files_)
    if (same_file(path, f)) return true;
  if (folder_.empty()) return false;
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!same_file(parent, folder_)) return false;
  if (pattern_.empty()) return is_mesh_file(path);
  return parse_pattern(pattern_, source_).match(path.filename().string()) >= 0;
}

std::vector<GltfClip> Sequence::clips() const { return gltf_ ? gltf_->clips() : std::vector<GltfClip>{}; }

std::size_t Sequence::size() const { return gltf_ ? gltf_->frame_count() : files_.size(); }

std::string Sequence::frame_name(std::size_t i) const {
  if (gltf_) return fmt::format("{}@{}", gltf_name_, i);
  return files_.at(i).string();
}

Mesh Sequence::load(std::size_t i) const {
  if (i >= size()) throw IoError(fmt::format("frame {} out of range (sequence has {})", i, size()));
  if (!gltf_) return read_mesh(files_[i], options_.read);
  Mesh mesh = gltf_->frame(i);
  try {
    validate(mesh, frame_name(i));
  } catch (const MeshError& e) {
    throw IoError(e.what());
  }
  return mesh;
}

}  // namespace tempomesh
