#include "tempomesh/io/sequence.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/parallel.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>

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

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

/// The files a folder or a printf pattern names: a pattern's matches by their
/// number, a folder's files that `wanted` accepts in natural order. `folder`
/// and `pattern` are set to what was listed. Throws IoError when the folder is
/// missing (empty results are the caller's to judge).
std::vector<fs::path> list_files(const std::string& spec, bool (*wanted)(const fs::path&), fs::path& folder,
                                 std::string& pattern) {
  std::error_code ec;
  const fs::path path(spec);
  std::vector<fs::path> files;
  if (spec.find('%') != std::string::npos) {
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
      throw IoError(fmt::format("{}: folder '{}' does not exist", spec, dir.string()));
    const NamePattern names = parse_pattern(path.filename().string(), spec);
    folder = dir;
    pattern = path.filename().string();
    std::vector<std::pair<long long, fs::path>> found;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (!entry.is_regular_file(ec)) continue;
      const long long number = names.match(entry.path().filename().string());
      if (number >= 0) found.emplace_back(number, entry.path());
    }
    std::sort(found.begin(), found.end());
    for (auto& f : found) files.push_back(std::move(f.second));
    return files;
  }
  folder = path;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (entry.is_regular_file(ec) && wanted(entry.path())) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  return files;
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

FrameRange FrameRange::parse(std::string_view text, std::string_view option) {
  auto number = [&](std::string_view t) -> std::size_t {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string_view::npos)
      throw Error(fmt::format("{} {}: expected A-B, A- or A (frame numbers from 0)", option, text));
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
      throw Error(fmt::format("{} {}: frame number {} is too large", option, text, t));
    return value;
  };
  FrameRange r;
  const auto dash = text.find('-');
  if (dash == std::string_view::npos) {
    r.first = r.last = number(text);
    return r;
  }
  r.first = number(text.substr(0, dash));
  if (dash + 1 != text.size()) r.last = number(text.substr(dash + 1));
  if (r.last < r.first) throw Error(fmt::format("{} {}: the range is empty (B < A)", option, text));
  return r;
}

Sequence Sequence::select(const FrameRange& range) const {
  if (range.every == 0) throw IoError(fmt::format("{}: every 0th frame is no frame", source_));
  const std::size_t n = size();
  if (range.first >= n)
    throw IoError(fmt::format("{}: has frames 0 to {}; none from {} on", source_, n - 1, range.first));
  Sequence s = *this;
  s.chosen_.clear();
  s.fps_ = fps_ / static_cast<double>(range.every);
  s.step_ = step_ * range.every;
  const std::size_t last = std::min(range.last, n - 1);
  for (std::size_t i = range.first; i <= last; i += range.every) {
    s.chosen_.push_back(source_frame(i));
    if (last - i < range.every) break;  // i + every would pass last (or wrap)
  }
  return s;
}

std::size_t Sequence::source_frame(std::size_t i) const {
  if (chosen_.empty()) return i;
  return chosen_.at(i);
}

struct FrameReader::Pending {
  std::shared_ptr<const Mesh> mesh;
  double seconds = 0.0;
  std::optional<BackgroundTask> task;
};

FrameReader::FrameReader(const Sequence& sequence, std::optional<std::size_t> ahead)
    : sequence_(sequence), ahead_(ahead.value_or(std::min<std::size_t>(thread_count(), kMaxDefaultAhead))) {}

FrameReader::~FrameReader() = default;  // each Pending's task waits for its frame

std::shared_ptr<const Mesh> FrameReader::next(double* seconds) {
  if (next_ >= sequence_.size()) return nullptr;
  const auto read = [this](std::size_t i, Pending& p) {
    const auto t0 = std::chrono::steady_clock::now();
    p.mesh = std::make_shared<const Mesh>(sequence_.load(i));
    p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // Frames next_ + 1 .. next_ + ahead_ read on the pool; this one here unless started already.
  const std::size_t end = std::min(sequence_.size(), next_ + 1 + ahead_);
  if (started_ == next_) {
    pending_.push_back(std::make_shared<Pending>());
    ++started_;
  }
  for (; started_ < end; ++started_) {
    auto p = std::make_shared<Pending>();
    p->task.emplace([read, i = started_, raw = p.get()] { read(i, *raw); },
                    BackgroundTask::Priority::when_idle);
    pending_.push_back(std::move(p));
  }
  const std::shared_ptr<Pending> p = std::move(pending_.front());
  pending_.pop_front();
  const std::size_t i = next_++;  // a frame that fails to read is passed, as any other
  if (p->task)
    p->task->wait();  // helps with the pool's queue meanwhile: reads the next frames
  else
    read(i, *p);
  if (seconds) *seconds = p->seconds;
  return std::move(p->mesh);
}

Mesh Sequence::load_source(std::size_t i) const {
  Sequence all = *this;
  all.chosen_.clear();
  return all.load(i);
}

std::size_t Sequence::source_size() const { return gltf_ ? gltf_->frame_count() : files_.size(); }

Sequence Sequence::from_files(std::vector<fs::path> files, const SequenceOptions& options) {
  Sequence s;
  s.kind_ = "files";
  s.source_ = files.size() == 1 ? files[0].string() : fmt::format("{} files", files.size());
  s.options_ = options;
  s.files_ = std::move(files);
  s.attach_textures();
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
    s.files_ = list_files(spec, is_mesh_file, s.folder_, s.pattern_);
    if (s.files_.empty()) throw IoError(fmt::format("{}: no file matches the pattern", spec));
    s.attach_textures();
    return s;
  }
  if (fs::is_directory(path, ec)) {
    s.kind_ = "folder";
    s.files_ = list_files(spec, is_mesh_file, s.folder_, s.pattern_);
    if (s.files_.empty())
      throw IoError(fmt::format("{}: folder holds no mesh files (.obj .ply .off .gltf .glb .drc)", spec));
    s.attach_textures();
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
      s.attach_textures();
      return s;
    }
  }
  s.kind_ = "file";
  s.files_.push_back(path);
  s.attach_textures();
  return s;
}

void Sequence::attach_textures() {
  const std::string& spec = options_.textures;
  if (spec.empty()) return;
  std::error_code ec;
  if (spec.find('%') == std::string::npos && !fs::is_directory(spec, ec))
    throw IoError(
        fmt::format("{}: textures: no such folder (give a folder of images or a pattern such as "
                    "tex/%05d.png)",
                    spec));
  fs::path folder;
  std::string pattern;
  textures_ = list_files(spec, is_image_file, folder, pattern);
  if (textures_.empty()) throw IoError(fmt::format("{}: textures: no .png/.jpg/.jpeg image found", spec));
  const std::size_t n = source_size();
  if (textures_.size() != n)
    throw IoError(fmt::format("{}: textures: {} image{} for {} frame{} of {} (one per frame is needed)", spec,
                              textures_.size(), textures_.size() == 1 ? "" : "s", n, n == 1 ? "" : "s",
                              source_));
}

bool Sequence::reads(const std::filesystem::path& path) const {
  for (const fs::path& f : files_)
    if (same_file(path, f)) return true;
  for (const fs::path& f : textures_)
    if (same_file(path, f)) return true;
  if (folder_.empty()) return false;
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!same_file(parent, folder_)) return false;
  if (pattern_.empty()) return is_mesh_file(path);
  return parse_pattern(pattern_, source_).match(path.filename().string()) >= 0;
}

std::vector<GltfClip> Sequence::clips() const { return gltf_ ? gltf_->clips() : std::vector<GltfClip>{}; }

std::size_t Sequence::size() const { return chosen_.empty() ? source_size() : chosen_.size(); }

std::string Sequence::frame_name(std::size_t k) const {
  const std::size_t i = source_frame(k);
  if (gltf_) return fmt::format("{}@{}", gltf_name_, i);
  return files_.at(i).string();
}

Mesh Sequence::load(std::size_t k) const {
  if (k >= size()) throw IoError(fmt::format("frame {} out of range (sequence has {})", k, size()));
  const std::size_t i = source_frame(k);
  if (!gltf_) {
    Mesh mesh = read_mesh(files_[i], options_.read);
    if (!textures_.empty()) {
      mesh.texture_path = textures_[i].string();
      mesh.texture_data.reset();
    }
    return mesh;
  }
  Mesh mesh = gltf_->frame(i);
  if (!textures_.empty()) {
    mesh.texture_path = textures_[i].string();
    mesh.texture_data.reset();
  }
  try {
    validate(mesh, frame_name(k));
  } catch (const MeshError& e) {
    throw IoError(e.what());
  }
  return mesh;
}

}  // namespace tempomesh
