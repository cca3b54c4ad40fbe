#include "tempomesh/io/glb_export.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/seams.h"
#include "tempomesh/core/version.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#ifdef TEMPOMESH_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace tempomesh {
namespace {

using json = nlohmann::json;

// glTF's enums.
constexpr int kFloat = 5126, kByte = 5120, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr double kUvSteps = 65535.0;
/// UVs this far outside [0, 1] are clamped into it for 16-bit UVs: under CLAMP_TO_EDGE
/// every point within half a texel of an edge samples the edge texel (half a texel of a
/// 1024-texel side; the codec's UV rounding leaves Liam's 1.3e-4 outside).
constexpr double kUvSlack = 1.0 / 2048;

template <typename T>
void append(std::string& out, const T& value) {
  const auto* p = reinterpret_cast<const char*>(&value);
  out.append(p, sizeof value);
}

void pad4(std::string& out, char fill = '\0') {
  while (out.size() % 4 != 0) out.push_back(fill);
}

/// The file's binary chunk, its bufferViews and accessors as they are added.
class Builder {
 public:
  explicit Builder(bool meshopt) : meshopt_(meshopt) {}

  /// A bufferView of `count` elements of `stride` bytes: a vertex attribute, or
  /// triangle indices (2 or 4 bytes); with meshopt, their compressed form in the
  /// file and a view of the fallback buffer (which holds no data).
  int vertex_view(const std::string& data, int stride, std::size_t count, bool indices) {
    json view = {{"byteLength", data.size()}, {"target", indices ? kElementArrayBuffer : kArrayBuffer}};
    if (!indices) view["byteStride"] = stride;
    if (meshopt_) {
      view["buffer"] = 1;
      view["byteOffset"] = fallback_bytes_;
      fallback_bytes_ += data.size();
      fallback_bytes_ += (4 - fallback_bytes_ % 4) % 4;
      const std::string packed = compress(data, stride, count, indices);
      pad4(bin_);
      view["extensions"]["EXT_meshopt_compression"] = {{"buffer", 0},
                                                       {"byteOffset", bin_.size()},
                                                       {"byteLength", packed.size()},
                                                       {"byteStride", stride},
                                                       {"count", count},
                                                       {"mode", indices ? "TRIANGLES" : "ATTRIBUTES"}};
      bin_ += packed;
      geometry_bytes_ += packed.size();
    } else {
      view["buffer"] = 0;
      pad4(bin_);
      view["byteOffset"] = bin_.size();
      bin_ += data;
      geometry_bytes_ += data.size();
    }
    views_.push_back(std::move(view));
    return static_cast<int>(views_.size()) - 1;
  }

  /// A bufferView of plain bytes in the file (images, animation data).
  int plain_view(const std::string& data, bool geometry) {
    pad4(bin_);
    views_.push_back({{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", data.size()}});
    bin_ += data;
    if (geometry) geometry_bytes_ += data.size();
    return static_cast<int>(views_.size()) - 1;
  }

  int accessor(json a) {
    accessors_.push_back(std::move(a));
    return static_cast<int>(accessors_.size()) - 1;
  }

  /// A FLOAT accessor of `values` in its own bufferView (animation input or output).
  int float_accessor(const std::vector<float>& values, const char* type, bool min_max) {
    std::string data;
    for (float v : values) append(data, v);
    json a = {{"bufferView", plain_view(data, true)},
              {"componentType", kFloat},
              {"count", values.size() / (std::strcmp(type, "VEC3") == 0 ? 3 : 1)},
              {"type", type}};
    if (min_max) {
      a["min"] = {*std::min_element(values.begin(), values.end())};
      a["max"] = {*std::max_element(values.begin(), values.end())};
    }
    return accessor(std::move(a));
  }

  [[nodiscard]] std::string& bin() { return bin_; }
  [[nodiscard]] const json& views() const { return views_; }
  [[nodiscard]] json& accessors() { return accessors_; }
  [[nodiscard]] std::size_t fallback_bytes() const { return fallback_bytes_; }
  [[nodiscard]] std::size_t geometry_bytes() const { return geometry_bytes_; }

 private:
  static std::string compress(const std::string& data, int element, std::size_t count, bool indices) {
#ifdef TEMPOMESH_HAVE_MESHOPT
    // The codec versions EXT_meshopt_compression specifies (0xe1 indices, 0xa0 vertices),
    // whatever the library's defaults (0.18 writes index version 0; later ones vertex version 1).
    meshopt_encodeIndexVersion(1);
    meshopt_encodeVertexVersion(0);
    std::vector<unsigned char> out;
    std::size_t size = 0;
    if (indices) {
      std::vector<unsigned int> index(count);
      for (std::size_t i = 0; i < count; ++i) {
        if (element == 2) {
          std::uint16_t v = 0;
          std::memcpy(&v, data.data() + 2 * i, 2);
          index[i] = v;
        } else {
          std::memcpy(&index[i], data.data() + 4 * i, 4);
        }
      }
      out.resize(meshopt_encodeIndexBufferBound(
          count, count == 0 ? 0 : *std::max_element(index.begin(), index.end()) + 1));
      size = meshopt_encodeIndexBuffer(out.data(), out.size(), index.data(), count);
    } else {
      out.resize(meshopt_encodeVertexBufferBound(count, static_cast<std::size_t>(element)));
      size = meshopt_encodeVertexBuffer(out.data(), out.size(), data.data(), count,
                                        static_cast<std::size_t>(element));
    }
    if (size == 0) throw MeshError("encode_glb: meshopt could not encode a buffer");
    return {reinterpret_cast<const char*>(out.data()), size};
#else
    (void)data;
    (void)element;
    (void)count;
    (void)indices;
    throw MeshError("encode_glb: this build has no meshoptimizer (EXT_meshopt_compression)");
#endif
  }

  bool meshopt_;
  std::string bin_;
  json views_ = json::array(), accessors_ = json::array();
  std::size_t fallback_bytes_ = 0, geometry_bytes_ = 0;
};

/// A group's glTF vertices: one per distinct (position, UV) pair of its corners (core/seams.h).
using Split = SeamSplit;

Split split_vertices(const Mesh& mesh, bool uvs) {
  return split_uv_seams(mesh.faces, uvs ? mesh.uv_faces : std::vector<Tri>{});
}

/// With meshopt: triangles in vertex-cache order and vertices in the order the
/// triangles first use them (meshoptimizer's), which its vertex codec compresses
/// best (Liam's default stream: 11 % less geometry). Each triangle keeps its corners' order.
void optimize_order(Split& s) {
#ifdef TEMPOMESH_HAVE_MESHOPT
  const std::size_t nv = s.position.size();
  std::vector<unsigned int> triangles(s.indices.size());
  meshopt_optimizeVertexCache(triangles.data(), s.indices.data(), s.indices.size(), nv);
  std::vector<unsigned int> remap(nv);
  const std::size_t used =
      meshopt_optimizeVertexFetchRemap(remap.data(), triangles.data(), triangles.size(), nv);
  Split out;
  out.position.resize(used);
  out.uv.resize(used);
  for (std::size_t v = 0; v < nv; ++v) {
    if (remap[v] == ~0U) continue;  // every split vertex is used; kept for safety
    out.position[remap[v]] = s.position[v];
    out.uv[remap[v]] = s.uv[v];
  }
  out.indices.reserve(triangles.size());
  for (unsigned int i : triangles) out.indices.push_back(remap[i]);
  s = std::move(out);
#else
  (void)s;
#endif
}

void check_group(const GlbGroup& g, std::size_t index, GlbLayout layout) {
  const std::string what = fmt::format("encode_glb: group {}", index);
  if (g.frames.empty()) throw MeshError(what + " has no frame");
  if (g.mesh.faces.empty()) throw MeshError(what + " has no face");
  if (!g.frame_numbers.empty() && g.frame_numbers.size() != g.frames.size())
    throw MeshError(what + ": frame_numbers do not match its frames");
  const std::size_t n = g.frames[0].size();
  for (const auto& f : g.frames) {
    if (f.size() != n) throw MeshError(what + ": its frames have different vertex counts");
    for (const Vec3& p : f)
      if (!p.allFinite()) throw MeshError(what + ": a position is not finite");
  }
  for (const Tri& t : g.mesh.faces)
    for (std::uint32_t v : t)
      if (v >= n) throw MeshError(what + ": a face indexes a vertex past the frame's");
  if (g.mesh.has_uvs()) {
    if (g.mesh.uv_faces.size() != g.mesh.faces.size())
      throw MeshError(what + ": uv_faces do not match its faces");
    for (const Tri& t : g.mesh.uv_faces)
      for (std::uint32_t v : t)
        if (v >= g.mesh.uvs.size()) throw MeshError(what + ": a UV face indexes past the UVs");
  }
  const std::size_t pictures = g.pictures.size();
  if (pictures > 1 && (pictures != g.frames.size() || layout == GlbLayout::morph))
    throw MeshError(fmt::format("{}: {} pictures for {} frames ({} layout)", what, pictures, g.frames.size(),
                                layout == GlbLayout::morph ? "morph" : "frames"));
  for (const GlbImage& im : g.pictures)
    if (!im.bytes || im.bytes->empty() || (im.mime_type != "image/png" && im.mime_type != "image/jpeg"))
      throw MeshError(what + ": a picture that is not a PNG or JPEG");
}

/// A keyframe time as a float no later than `t` seconds, so that a player
/// sampling at exactly frame k's time (k / fps, in double) gets frame k's key.
float key_time(double t) {
  float f = static_cast<float>(t);
  if (static_cast<double>(f) > t) f = std::nextafter(f, -1.0F);
  return f;
}

/// The STEP samplers and channels of the file's one animation.
struct Animation {
  json samplers = json::array(), channels = json::array();
  void add(Builder& b, const std::vector<float>& times, const std::vector<float>& values, const char* type,
           int node, const char* path) {
    samplers.push_back({{"input", b.float_accessor(times, "SCALAR", true)},
                        {"output", b.float_accessor(values, type, false)},
                        {"interpolation", "STEP"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  }
};

/// Keyframes showing a node (scale 1) from frame `from` to before frame `to` and
/// hiding it (scale 0) before and after, in an animation of `total` frames.
/// Every time is a frame index / fps, the same as the morph weights' keys.
void visibility(Builder& b, Animation& anim, int node, std::size_t from, std::size_t to, std::size_t total,
                double fps) {
  std::vector<float> times, scales;
  auto key = [&](std::size_t frame, float s) {
    times.push_back(key_time(static_cast<double>(frame) / fps));
    scales.insert(scales.end(), {s, s, s});
  };
  if (from > 0) key(0, 0.0F);
  key(from, 1.0F);
  key(to, to < total ? 0.0F : 1.0F);  // the last frame stays shown to the animation's end
  anim.add(b, times, scales, "VEC3", node, "scale");
}

}  // namespace

bool glb_meshopt_available() {
#ifdef TEMPOMESH_HAVE_MESHOPT
  return true;
#else
  return false;
#endif
}

namespace {

/// A group's positions on its grid: its bounding box over every frame, one step = the box's
/// side / (2^position_bits - 1); each glTF vertex's grid integers per frame when quantized.
struct GroupGrid {
  Vec3 lo = Vec3::Zero();
  double step = 1.0;
  std::vector<std::vector<std::int32_t>> q;  ///< Per frame, 3 per glTF vertex (quantized only).
};

GroupGrid group_grid(const GlbGroup& g, const Split& split, const GlbOptions& o, double& max_error) {
  GroupGrid grid;
  Vec3 hi = g.frames[0][0];
  grid.lo = hi;
  for (const auto& f : g.frames)
    for (const Vec3& p : f) {
      grid.lo = grid.lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const double extent = (hi - grid.lo).maxCoeff();
  const double steps = std::ldexp(1.0, o.position_bits) - 1;
  grid.step = o.quantize ? (extent > 0 ? extent / steps : 1.0) : 1.0;
  const std::size_t n = g.frames.size(), nv = split.position.size();
  grid.q.resize(o.quantize ? n : 0);
  for (std::size_t k = 0; k < grid.q.size(); ++k) {
    grid.q[k].resize(3 * nv);
    for (std::size_t v = 0; v < nv; ++v) {
      const Vec3 r = (g.frames[k][split.position[v]] - grid.lo) / grid.step;
      for (int a = 0; a < 3; ++a)
        grid.q[k][3 * v + static_cast<std::size_t>(a)] =
            static_cast<std::int32_t>(std::clamp(std::lround(r[a]), 0L, static_cast<long>(steps)));
    }
  }
  // Positions of frame k as the file holds them: grid integers, or floats from the box's corner.
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t v = 0; v < nv; ++v) {
      const Vec3& p = g.frames[k][split.position[v]];
      const Vec3 exported =
          o.quantize
              ? Vec3(grid.lo + grid.step * Vec3(grid.q[k][3 * v], grid.q[k][3 * v + 1], grid.q[k][3 * v + 2]))
              : Vec3((p - grid.lo).cast<float>().cast<double>() + grid.lo);
      max_error = std::max(max_error, (exported - p).norm());
    }
  return grid;
}

/// A POSITION accessor: absolute for frame k, or (`offsets`) frame k's offsets from frame 0;
/// offsets as bytes where every one fits, else shorts, else floats (of grid steps).
int position_accessor(Builder& b, const GlbGroup& g, const Split& split, const GroupGrid& grid, std::size_t k,
                      bool offsets, bool quantize) {
  const std::size_t nv = split.position.size();
  const auto& q = grid.q;
  std::string data;
  std::array<double, 3> mn{}, mx{};
  mn.fill(std::numeric_limits<double>::max());
  mx.fill(std::numeric_limits<double>::lowest());
  std::int32_t largest = 0;
  if (quantize && offsets)
    for (std::size_t i = 0; i < 3 * nv; ++i) largest = std::max(largest, std::abs(q[k][i] - q[0][i]));
  int component = kFloat, stride = 12;
  if (quantize) {
    component = !offsets ? kUnsignedShort : largest <= 127 ? kByte : largest <= 32767 ? kShort : kFloat;
    stride = component == kFloat ? 12 : component == kByte ? 4 : 8;
  }
  for (std::size_t v = 0; v < nv; ++v) {
    for (std::size_t a = 0; a < 3; ++a) {
      double value = 0;
      if (quantize) {
        value = offsets ? q[k][3 * v + a] - q[0][3 * v + a] : q[k][3 * v + a];
      } else {
        const double p = g.frames[k][split.position[v]][static_cast<int>(a)] - grid.lo[static_cast<int>(a)];
        const double p0 = g.frames[0][split.position[v]][static_cast<int>(a)] - grid.lo[static_cast<int>(a)];
        value = offsets ? static_cast<double>(static_cast<float>(p) - static_cast<float>(p0))
                        : static_cast<double>(static_cast<float>(p));
      }
      mn[a] = std::min(mn[a], value);
      mx[a] = std::max(mx[a], value);
      if (component == kFloat) {
        append(data, static_cast<float>(value));
      } else if (component == kByte) {
        append(data, static_cast<std::int8_t>(value));
      } else if (component == kShort) {
        append(data, static_cast<std::int16_t>(value));
      } else {
        append(data, static_cast<std::uint16_t>(value));
      }
    }
    if (stride == 8) append(data, std::uint16_t{0});  // each element on 4 bytes
    if (stride == 4) append(data, std::int8_t{0});
  }
  return b.accessor({{"bufferView", b.vertex_view(data, stride, nv, false)},
                     {"componentType", component},
                     {"count", nv},
                     {"type", "VEC3"},
                     {"min", mn},
                     {"max", mx}});
}

/// The triangles' indices, shared by every frame of a group (shorts where they fit).
int index_accessor(Builder& b, const Split& split) {
  const bool short_indices = split.position.size() <= 65535;
  std::string data;
  for (std::uint32_t i : split.indices) {
    if (short_indices) {
      append(data, static_cast<std::uint16_t>(i));
    } else {
      append(data, i);
    }
  }
  const int view = b.vertex_view(data, short_indices ? 2 : 4, split.indices.size(), true);
  return b.accessor({{"bufferView", view},
                     {"componentType", short_indices ? kUnsignedShort : kUnsignedInt},
                     {"count", split.indices.size()},
                     {"type", "SCALAR"}});
}

/// The UVs, shared by every frame of a group: 16-bit normalized where every one lies in
/// [0, 1] (within kUvSlack), else floats; glTF's v runs down the image.
int uv_accessor(Builder& b, const GlbGroup& g, const Split& split, bool quantize) {
  const std::size_t nv = split.position.size();
  bool unit = quantize;
  for (std::size_t v = 0; v < nv && unit; ++v) {
    const Vec2& t = g.mesh.uvs[split.uv[v]];
    unit = t.x() >= -kUvSlack && t.x() <= 1 + kUvSlack && t.y() >= -kUvSlack && t.y() <= 1 + kUvSlack;
  }
  std::string data;
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec2& t = g.mesh.uvs[split.uv[v]];
    const double s = t.x(), u = 1.0 - t.y();
    if (unit) {
      append(data, static_cast<std::uint16_t>(std::lround(std::clamp(s, 0.0, 1.0) * kUvSteps)));
      append(data, static_cast<std::uint16_t>(std::lround(std::clamp(u, 0.0, 1.0) * kUvSteps)));
    } else {
      append(data, static_cast<float>(s));
      append(data, static_cast<float>(u));
    }
  }
  json a = {{"bufferView", b.vertex_view(data, unit ? 4 : 8, nv, false)},
            {"componentType", unit ? kUnsignedShort : kFloat},
            {"count", nv},
            {"type", "VEC2"}};
  if (unit) a["normalized"] = true;
  return b.accessor(std::move(a));
}

/// The .glb being built: its nodes, meshes, materials and images, and its one animation,
/// group after group on one timeline.
class Document {
 public:
  Document(const GlbOptions& options, const std::vector<GlbGroup>& groups)
      : o_(options), b_(options.meshopt) {
    for (const GlbGroup& g : groups) total_frames_ += g.frames.size();
    groups_ = groups.size();
    result_.animation_seconds = static_cast<double>(total_frames_) / o_.fps;
  }
  void add_group(const GlbGroup& g);
  GlbResult finish();

 private:
  /// A group's mesh and node, where its primitives go.
  struct Placed {
    const GlbGroup& g;
    std::string name;
    int group_node = 0, grid_node = 0, indices = 0, uvs = -1;
  };
  int material(const GlbImage* picture);
  json primitive(const Placed& p, int position, const GlbImage* picture);
  void add_morph(const Placed& p, const Split& split, const GroupGrid& grid);
  void add_frames(const Placed& p, const Split& split, const GroupGrid& grid);
  [[nodiscard]] std::size_t number(const GlbGroup& g, std::size_t k) const {
    return g.frame_numbers.empty() ? frame_base_ + k : g.frame_numbers[k];
  }

  const GlbOptions& o_;
  Builder b_;
  json nodes_ = json::array(), meshes_ = json::array(), materials_ = json::array(), textures_ = json::array(),
       images_ = json::array(), scene_nodes_ = json::array();
  Animation anim_;
  bool unlit_any_ = false;
  std::size_t total_frames_ = 0, groups_ = 0, frame_base_ = 0;
  // Images are embedded once each (a picture shared by groups is shared in the file too).
  std::unordered_map<const std::string*, int> material_of_;
  int untextured_material_ = -1;
  GlbResult result_;
};

int Document::material(const GlbImage* picture) {
  if (!picture) {
    if (untextured_material_ < 0) {
      materials_.push_back(
          {{"name", "untextured"},
           {"pbrMetallicRoughness",
            {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.8}}}});
      untextured_material_ = static_cast<int>(materials_.size()) - 1;
    }
    return untextured_material_;
  }
  if (const auto it = material_of_.find(picture->bytes.get()); it != material_of_.end()) return it->second;
  images_.push_back(
      {{"bufferView", b_.plain_view(*picture->bytes, false)}, {"mimeType", picture->mime_type}});
  result_.image_bytes += picture->bytes->size();
  textures_.push_back({{"source", images_.size() - 1}, {"sampler", 0}});
  json m = {{"name", fmt::format("texture {}", images_.size() - 1)},
            {"pbrMetallicRoughness",
             {{"baseColorTexture", {{"index", textures_.size() - 1}}},
              {"metallicFactor", 0.0},
              {"roughnessFactor", 1.0}}}};
  if (o_.unlit) {
    m["extensions"]["KHR_materials_unlit"] = json::object();
    unlit_any_ = true;
  }
  materials_.push_back(std::move(m));
  material_of_[picture->bytes.get()] = static_cast<int>(materials_.size()) - 1;
  return material_of_[picture->bytes.get()];
}

json Document::primitive(const Placed& p, int position, const GlbImage* picture) {
  json prim = {{"attributes", {{"POSITION", position}}}, {"indices", p.indices}, {"mode", 4}};
  if (p.uvs >= 0) prim["attributes"]["TEXCOORD_0"] = p.uvs;
  prim["material"] = material(p.uvs >= 0 ? picture : nullptr);
  return prim;
}

void Document::add_group(const GlbGroup& g) {
  const std::size_t n = g.frames.size();
  // UVs only with a texture for them to map (as gltfpack does): without, the surface is
  // not split at the UV seams either.
  const bool uvs = g.mesh.has_uvs() && !g.pictures.empty();
  Split split = split_vertices(g.mesh, uvs);
  if (o_.meshopt) optimize_order(split);
  result_.vertices += split.position.size();
  result_.frames += n;
  const GroupGrid grid = group_grid(g, split, o_, result_.max_position_error);
  Placed p{g, n == 1 ? fmt::format("frame {:05}", number(g, 0))
                     : fmt::format("frames {:05}-{:05}", number(g, 0), number(g, n - 1))};
  p.indices = index_accessor(b_, split);
  if (uvs) p.uvs = uv_accessor(b_, g, split, o_.quantize);
  // The group's node (named by its frames), holding the grid's transform.
  const Vec3 translation = grid.lo * o_.metres_per_unit;
  const double scale = grid.step * o_.metres_per_unit;
  p.group_node = static_cast<int>(nodes_.size());
  nodes_.push_back({{"name", p.name},
                    {"extras", {{"first_frame", number(g, 0)}, {"frames", n}}},
                    {"children", json::array()}});
  // What the animation hides at its start is hidden at rest too, so that a viewer that does not
  // play it shows the first frame alone.
  if (o_.layout == GlbLayout::morph && groups_ > 1 && frame_base_ > 0)
    nodes_[static_cast<std::size_t>(p.group_node)]["scale"] = {0.0, 0.0, 0.0};
  scene_nodes_.push_back(p.group_node);
  p.grid_node = static_cast<int>(nodes_.size());
  nodes_.push_back({{"name", p.name + " grid"},
                    {"translation", {translation.x(), translation.y(), translation.z()}},
                    {"scale", {scale, scale, scale}},
                    {"children", json::array()}});
  nodes_[static_cast<std::size_t>(p.group_node)]["children"].push_back(p.grid_node);
  if (o_.layout == GlbLayout::morph)
    add_morph(p, split, grid);
  else
    add_frames(p, split, grid);
  frame_base_ += n;
}

void Document::add_morph(const Placed& p, const Split& split, const GroupGrid& grid) {
  const GlbGroup& g = p.g;
  const std::size_t n = g.frames.size();
  json prim = primitive(p, position_accessor(b_, g, split, grid, 0, false, o_.quantize),
                        g.pictures.empty() ? nullptr : &g.pictures[0]);
  json names = json::array();
  for (std::size_t k = 1; k < n; ++k) {
    prim["targets"].push_back({{"POSITION", position_accessor(b_, g, split, grid, k, true, o_.quantize)}});
    names.push_back(fmt::format("frame {:05}", number(g, k)));
  }
  json mesh = {{"name", p.name}, {"primitives", {prim}}};
  if (n > 1) {
    mesh["weights"] = std::vector<double>(n - 1, 0.0);
    mesh["extras"]["targetNames"] = names;
  }
  meshes_.push_back(std::move(mesh));
  nodes_[static_cast<std::size_t>(p.grid_node)]["mesh"] = meshes_.size() - 1;
  result_.morph_targets += n - 1;
  if (n > 1) {
    // Frame k at (frame_base + k) / fps: weight k - 1 on, the others off; the last held to the
    // group's end.
    std::vector<float> times, weights;
    for (std::size_t k = 0; k <= n; ++k) {
      times.push_back(key_time(static_cast<double>(frame_base_ + k) / o_.fps));
      const std::size_t on = std::min(k, n - 1);
      for (std::size_t w = 1; w < n; ++w) weights.push_back(w == on ? 1.0F : 0.0F);
    }
    anim_.add(b_, times, weights, "SCALAR", p.grid_node, "weights");
  }
  if (groups_ > 1) visibility(b_, anim_, p.group_node, frame_base_, frame_base_ + n, total_frames_, o_.fps);
}

void Document::add_frames(const Placed& p, const Split& split, const GroupGrid& grid) {
  const GlbGroup& g = p.g;
  for (std::size_t k = 0; k < g.frames.size(); ++k) {
    const GlbImage* picture = g.pictures.size() > 1 ? &g.pictures[k]
                              : g.pictures.empty()  ? nullptr
                                                    : &g.pictures[0];
    meshes_.push_back(
        {{"name", fmt::format("frame {:05}", number(g, k))},
         {"primitives",
          {primitive(p, position_accessor(b_, g, split, grid, k, false, o_.quantize), picture)}}});
    const int frame_node = static_cast<int>(nodes_.size());
    nodes_.push_back({{"name", fmt::format("frame {:05}", number(g, k))}, {"mesh", meshes_.size() - 1}});
    if (frame_base_ + k > 0) nodes_.back()["scale"] = {0.0, 0.0, 0.0};  // hidden at rest (above)
    nodes_[static_cast<std::size_t>(p.grid_node)]["children"].push_back(frame_node);
    if (total_frames_ > 1)
      visibility(b_, anim_, frame_node, frame_base_ + k, frame_base_ + k + 1, total_frames_, o_.fps);
  }
}

GlbResult Document::finish() {
  result_.groups = groups_;
  result_.images = images_.size();
  for (json& node : nodes_)
    if (node.contains("children") && node["children"].empty()) node.erase("children");
  json doc = {{"asset",
               {{"version", "2.0"},
                {"generator", o_.generator.empty() ? fmt::format("tempomesh {}", kVersion) : o_.generator}}},
              {"scene", 0},
              {"scenes", {{{"nodes", scene_nodes_}}}},
              {"nodes", nodes_},
              {"meshes", meshes_},
              {"materials", materials_}};
  if (!images_.empty()) {
    doc["images"] = images_;
    doc["textures"] = textures_;
    doc["samplers"] = {{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}}};
  }
  if (!anim_.channels.empty())
    doc["animations"] = {{{"name", "frames"}, {"samplers", anim_.samplers}, {"channels", anim_.channels}}};
  json used = json::array(), required = json::array();
  if (o_.quantize) {
    used.push_back("KHR_mesh_quantization");
    required.push_back("KHR_mesh_quantization");
  }
  if (unlit_any_) used.push_back("KHR_materials_unlit");
  if (o_.meshopt) {
    used.push_back("EXT_meshopt_compression");
    required.push_back("EXT_meshopt_compression");
  }
  if (!used.empty()) doc["extensionsUsed"] = used;
  if (!required.empty()) doc["extensionsRequired"] = required;
  std::string& bin = b_.bin();
  pad4(bin);
  json buffers = json::array({{{"byteLength", bin.size()}}});
  if (o_.meshopt)
    buffers.push_back({{"byteLength", b_.fallback_bytes()},
                       {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
  doc["buffers"] = buffers;
  doc["bufferViews"] = b_.views();
  doc["accessors"] = b_.accessors();
  result_.geometry_bytes = b_.geometry_bytes();
  std::string text = doc.dump();
  pad4(text, ' ');
  const std::size_t total = 12 + 8 + text.size() + 8 + bin.size();
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw MeshError(fmt::format("encode_glb: {} bytes is past the 4 GiB a .glb can hold", total));
  std::string head;
  append(head, std::uint32_t{0x46546C67});  // "glTF"
  append(head, std::uint32_t{2});
  append(head, static_cast<std::uint32_t>(total));
  append(head, static_cast<std::uint32_t>(text.size()));
  append(head, std::uint32_t{0x4E4F534A});  // "JSON"
  head += text;
  append(head, static_cast<std::uint32_t>(bin.size()));
  append(head, std::uint32_t{0x004E4942});  // "BIN\0"
  bin.insert(0, head);  // in place when the binary chunk has the room (no second copy of it)
  result_.bytes = std::move(bin);
  return std::move(result_);
}

}  // namespace

GlbResult encode_glb(const std::vector<GlbGroup>& groups, const GlbOptions& options) {
  if (groups.empty()) throw MeshError("encode_glb: no group");
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw MeshError("encode_glb: fps must be positive");
  if (!(options.metres_per_unit > 0) || !std::isfinite(options.metres_per_unit))
    throw MeshError("encode_glb: metres_per_unit must be positive");
  if (options.position_bits < 8 || options.position_bits > 16)
    throw MeshError(fmt::format("encode_glb: position_bits {} is not 8..16", options.position_bits));
  if (options.meshopt && !glb_meshopt_available())
    throw MeshError("encode_glb: this build has no meshoptimizer (EXT_meshopt_compression)");
  for (std::size_t g = 0; g < groups.size(); ++g) check_group(groups[g], g, options.layout);
  Document doc(options, groups);
  for (const GlbGroup& g : groups) doc.add_group(g);
  return doc.finish();
}

}  // namespace tempomesh
