// glTF reader through tinygltf: static scenes and baked animation clips.
#include "tempomesh/io/gltf.h"

#include "tempomesh/core/error.h"
#include "tempomesh/io/detail/formats.h"

#include <fmt/format.h>
#include <tiny_gltf.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>

namespace tempomesh {
namespace {

using Mat4 = Eigen::Matrix4d;
using Quat = Eigen::Quaterniond;

/// Local transform of one node, as translation, rotation and scale (or a matrix).
struct NodePose {
  Vec3 t = Vec3::Zero();
  Quat r = Quat::Identity();
  Vec3 s = Vec3::Ones();
  bool has_matrix = false;
  Mat4 matrix = Mat4::Identity();
  std::vector<double> weights;  // morph target weights

  [[nodiscard]] Mat4 local() const {
    if (has_matrix) return matrix;
    Eigen::Affine3d a = Eigen::Translation3d(t) * r * Eigen::Scaling(s);
    return a.matrix();
  }
};

/// Nesting depth allowed in a glTF's JSON: real files use a dozen levels; a
/// crafted one with 200 000 nested arrays overflowed the parser's stack.
constexpr int kMaxJsonDepth = 256;

/// The JSON chunk of a GLB (its first chunk), or the whole data when it is not
/// well formed (tinygltf reports that).
std::string_view glb_json_chunk(std::string_view data) {
  if (data.size() < 20) return data;
  std::uint32_t length = 0;
  std::memcpy(&length, data.data() + 12, 4);
  return length <= data.size() - 20 ? data.substr(20, length) : data.substr(20);
}

/// Throws through `owner.fail` when arrays and objects nest deeper than kMaxJsonDepth.
template <typename Owner>
void check_json_nesting(std::string_view json, const Owner& owner) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        owner.fail(fmt::format("JSON nests deeper than {} levels (at byte {})", kMaxJsonDepth, i));
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

bool gltf_file_exists(const std::string& path, void* /*user*/) {
  try {
    check_regular_file(path);
    return true;
  } catch (const IoError&) {
    return false;
  }
}

std::string gltf_expand_path(const std::string& path, void* /*user*/) { return path; }

bool gltf_read_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                    void* /*user*/) {
  try {
    const std::string data = read_regular_file(path);
    out->assign(data.begin(), data.end());
    return true;
  } catch (const IoError& e) {
    if (err) *err += e.what();
    return false;
  }
}

bool gltf_write_file(std::string* err, const std::string& path, const std::vector<unsigned char>& /*data*/,
                     void* /*user*/) {
  if (err) *err += path + ": tempomesh does not write glTF through tinygltf";
  return false;
}

/// Images are not decoded here: their encoded bytes are kept per image index
/// (for embedded images; files are named by their path) and decoded when a
/// texture is needed (io/image.h's load_texture).
bool keep_image_bytes(tinygltf::Image*, const int index, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void* user) {
  auto& kept = *static_cast<std::map<int, std::shared_ptr<const std::string>>*>(user);
  if (bytes && size > 0)
    kept[index] = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes),
                                                      static_cast<std::size_t>(size));
  return true;
}

}  // namespace

struct GltfAnimation::Impl {
  std::string file;
  tinygltf::Model model;
  std::vector<GltfClip> clips;
  int clip = -1;
  double fps = 30.0;
  std::vector<NodePose> rest_pose;
  std::vector<int> parent;
  // Welding: vertex k of the concatenated primitives maps to position weld[k].
  bool weld = true;
  std::vector<std::uint32_t> weld_map;
  std::size_t welded_count = 0;
  std::string texture_path;
  std::map<int, std::shared_ptr<const std::string>> image_bytes;  // by image index (keep_image_bytes)
  std::shared_ptr<const std::string> texture_data;                // an embedded base-colour image
  // Bound of values an accessor without data may expand to (from the input's size).
  std::size_t input_bytes = 0, max_values = 0;

  [[noreturn]] void fail(const std::string& what) const { throw IoError(fmt::format("{}: {}", file, what)); }

  /// Reads accessor `index` as `count` rows of `n` doubles (normalised integers mapped to [0,1]/[-1,1]).
  std::vector<double> read_accessor(int index, int n) const {
    if (index < 0 || index >= static_cast<int>(model.accessors.size())) fail("bad accessor index");
    const tinygltf::Accessor& acc = model.accessors[index];
    const int comps = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
    if (comps != n) fail(fmt::format("accessor {} has {} components, expected {}", index, comps, n));
    if (acc.sparse.isSparse) fail(fmt::format("accessor {} is sparse (not supported)", index));
    if (acc.bufferView < 0) {
      // No data: all zeros by the spec. Bounded by the input's size before
      // allocating (a 649-byte file once asked for 3 GB).
      if (acc.count > max_values / static_cast<std::size_t>(n))
        fail(fmt::format("accessor {} has {} values without data, more than this {}-byte input can mean",
                         index, acc.count, input_bytes));
      return std::vector<double>(acc.count * static_cast<std::size_t>(n), 0.0);
    }
    if (acc.bufferView >= static_cast<int>(model.bufferViews.size())) fail("bad buffer view index");
    const tinygltf::BufferView& view = model.bufferViews[acc.bufferView];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) fail("bad buffer index");
    const std::vector<unsigned char>& buf = model.buffers[view.buffer].data;
    const int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
    if (csize <= 0) fail(fmt::format("accessor {} has an unknown component type", index));
    const int stride_raw = acc.ByteStride(view);
    const std::size_t stride =
        stride_raw > 0 ? static_cast<std::size_t>(stride_raw) : static_cast<std::size_t>(csize * n);
    // Overflow-safe bounds: every sum and product is checked by subtraction
    // or division (a byteOffset near 2^64 once wrapped the check).
    const std::size_t element = static_cast<std::size_t>(csize) * static_cast<std::size_t>(n);
    const auto past_end = [&] { fail(fmt::format("accessor {} reads past the end of its buffer", index)); };
    if (view.byteOffset > buf.size() || view.byteLength > buf.size() - view.byteOffset) past_end();
    if (acc.byteOffset > view.byteLength) past_end();
    const std::size_t room = view.byteLength - acc.byteOffset;  // bytes the accessor may read
    if (acc.count > 0 && (room < element || (acc.count - 1) > (room - element) / stride)) past_end();
    const std::size_t begin = view.byteOffset + acc.byteOffset;
    std::vector<double> out(acc.count * static_cast<std::size_t>(n), 0.0);
    for (std::size_t i = 0; i < acc.count; ++i) {
      const unsigned char* p = buf.data() + begin + i * stride;
      for (int k = 0; k < n; ++k) {
        const unsigned char* q = p + static_cast<std::ptrdiff_t>(k) * csize;
        double v = 0.0;
        switch (acc.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, q, 4);
            v = f;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
            std::memcpy(&v, q, 8);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            v = *q;
            if (acc.normalized) v /= 255.0;
            break;
          case TINYGLTF_COMPONENT_TYPE_BYTE:
            v = static_cast<std::int8_t>(*q);
            if (acc.normalized) v = std::max(v / 127.0, -1.0);
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t s;
            std::memcpy(&s, q, 2);
            v = s;
            if (acc.normalized) v /= 65535.0;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t s;
            std::memcpy(&s, q, 2);
            v = s;
            if (acc.normalized) v = std::max(v / 32767.0, -1.0);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            std::uint32_t s;
            std::memcpy(&s, q, 4);
            v = s;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_INT: {
            std::int32_t s;
            std::memcpy(&s, q, 4);
            v = s;
            break;
          }
          default:
            fail(fmt::format("accessor {} has an unknown component type", index));
        }
        out[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(k)] = v;
      }
    }
    return out;
  }

  void load_rest_pose() {
    rest_pose.resize(model.nodes.size());
    parent.assign(model.nodes.size(), -1);
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
      const tinygltf::Node& node = model.nodes[i];
      NodePose& p = rest_pose[i];
      if (node.matrix.size() == 16) {
        p.has_matrix = true;
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r)
            p.matrix(r, c) = node.matrix[4 * static_cast<std::size_t>(c) + static_cast<std::size_t>(r)];
      }
      if (node.translation.size() == 3)
        p.t = Vec3(node.translation[0], node.translation[1], node.translation[2]);
      if (node.rotation.size() == 4)
        p.r = Quat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized();
      if (node.scale.size() == 3) p.s = Vec3(node.scale[0], node.scale[1], node.scale[2]);
      if (!node.weights.empty())
        p.weights = node.weights;
      else if (node.mesh >= 0 && node.mesh < static_cast<int>(model.meshes.size()))
        p.weights = model.meshes[node.mesh].weights;
      for (int c : node.children) {
        if (c < 0 || c >= static_cast<int>(model.nodes.size()) || parent[c] != -1 ||
            c == static_cast<int>(i)) {
          fail(fmt::format("node {} has a bad child {}", i, c));
        }
        parent[c] = static_cast<int>(i);
      }
    }
    // Each node has at most one parent now; a chain longer than the node
    // count is a cycle (0 -> 1 -> 0 once recursed until memory ran out).
    for (std::size_t i = 0; i < parent.size(); ++i) {
      std::size_t steps = 0;
      for (int p = parent[i]; p >= 0; p = parent[static_cast<std::size_t>(p)])
        if (++steps > parent.size()) fail(fmt::format("node {} is its own ancestor (a cycle)", i));
    }
  }

  /// Roots of the scene to draw: the default scene, else scene 0, else every parentless node.
  std::vector<int> roots() const {
    int s = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
    if (s >= 0 && s < static_cast<int>(model.scenes.size())) return model.scenes[s].nodes;
    std::vector<int> r;
    for (std::size_t i = 0; i < parent.size(); ++i)
      if (parent[i] < 0) r.push_back(static_cast<int>(i));
    return r;
  }

  std::vector<Mat4> global_transforms(const std::vector<NodePose>& pose) const {
    std::vector<Mat4> global(pose.size(), Mat4::Identity());
    std::vector<char> done(pose.size(), 0);
    // Depth-first from each root; parents are always computed before children.
    std::vector<std::pair<int, Mat4>> stack;
    for (std::size_t i = 0; i < pose.size(); ++i) {
      if (parent[i] >= 0) continue;
      stack.emplace_back(static_cast<int>(i), Mat4::Identity());
      while (!stack.empty()) {
        auto [n, parent_m] = stack.back();
        stack.pop_back();
        if (done[n]) fail(fmt::format("node {} is reached twice (cycle)", n));
        done[n] = 1;
        global[n] = parent_m * pose[n].local();
        for (int c : model.nodes[n].children) stack.emplace_back(c, global[n]);
      }
    }
    return global;
  }

  std::vector<NodePose> pose_at(double time) const {
    std::vector<NodePose> pose = rest_pose;
    if (clip < 0) return pose;
    const tinygltf::Animation& anim = model.animations[clip];
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(pose.size())) continue;
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(anim.samplers.size()))
        fail("bad animation sampler index");
      const tinygltf::AnimationSampler& smp = anim.samplers[ch.sampler];
      const std::vector<double> times = read_accessor(smp.input, 1);
      if (times.empty()) continue;
      int n = 0;
      if (ch.target_path == "translation" || ch.target_path == "scale")
        n = 3;
      else if (ch.target_path == "rotation")
        n = 4;
      else if (ch.target_path == "weights")
        n = 1;
      else
        continue;
      const std::vector<double> values = read_accessor(smp.output, n);
      const bool cubic = smp.interpolation == "CUBICSPLINE";
      const std::size_t keys = times.size();
      const std::size_t per_key = (values.size() / static_cast<std::size_t>(n)) / keys / (cubic ? 3 : 1);
      const std::size_t width = per_key * static_cast<std::size_t>(n);  // values per key (weights: many)
      if (width == 0) fail("animation sampler has too few output values");
      // value(k, j) for key k, element j; for cubic splines the middle of each triplet.
      auto value = [&](std::size_t k, std::size_t j, int part) {
        const std::size_t base = cubic ? (3 * k + static_cast<std::size_t>(part)) * width : k * width;
        return values[base + j];
      };
      std::size_t k1 =
          static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), time) - times.begin());
      std::vector<double> out(width);
      if (k1 == 0 || keys == 1) {
        for (std::size_t j = 0; j < width; ++j) out[j] = value(0, j, 1);
      } else if (k1 >= keys) {
        for (std::size_t j = 0; j < width; ++j) out[j] = value(keys - 1, j, 1);
      } else {
        const std::size_t k0 = k1 - 1;
        const double dt = times[k1] - times[k0];
        const double u = dt > 0 ? (time - times[k0]) / dt : 0.0;
        if (smp.interpolation == "STEP") {
          for (std::size_t j = 0; j < width; ++j) out[j] = value(k0, j, 1);
        } else if (cubic) {
          const double u2 = u * u, u3 = u2 * u;
          for (std::size_t j = 0; j < width; ++j) {
            out[j] = (2 * u3 - 3 * u2 + 1) * value(k0, j, 1) + (u3 - 2 * u2 + u) * dt * value(k0, j, 2) +
                     (-2 * u3 + 3 * u2) * value(k1, j, 1) + (u3 - u2) * dt * value(k1, j, 0);
          }
        } else if (n == 4) {
          const Quat a(value(k0, 3, 1), value(k0, 0, 1), value(k0, 1, 1), value(k0, 2, 1));
          const Quat b(value(k1, 3, 1), value(k1, 0, 1), value(k1, 1, 1), value(k1, 2, 1));
          const Quat q = a.normalized().slerp(u, b.normalized());
          out = {q.x(), q.y(), q.z(), q.w()};
        } else {
          for (std::size_t j = 0; j < width; ++j) out[j] = (1 - u) * value(k0, j, 1) + u * value(k1, j, 1);
        }
      }
      NodePose& p = pose[ch.target_node];
      p.has_matrix = false;
      if (ch.target_path == "translation")
        p.t = Vec3(out[0], out[1], out[2]);
      else if (ch.target_path == "scale")
        p.s = Vec3(out[0], out[1], out[2]);
      else if (ch.target_path == "rotation")
        p.r = Quat(out[3], out[0], out[1], out[2]).normalized();
      else
        p.weights = out;
    }
    return pose;
  }

  /// Concatenates every triangle primitive of the scene posed by `pose`.
  /// Positions are per glTF vertex (unwelded); `uv_present` tells whether every primitive has TEXCOORD_0.
  /// `hidden`, when given, marks each vertex of a node whose transform is singular in
  /// this pose (scaled to nothing: a node an animation shows only part of the time).
  Mesh assemble(const std::vector<NodePose>& pose, std::vector<char>* hidden = nullptr) const {
    const std::vector<Mat4> global = global_transforms(pose);
    Mesh mesh;
    bool all_uv = true;
    std::vector<int> order;
    // Scene nodes in depth-first order.
    std::vector<int> stack;
    std::vector<int> rs = roots();
    for (auto it = rs.rbegin(); it != rs.rend(); ++it) stack.push_back(*it);
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      if (n < 0 || n >= static_cast<int>(model.nodes.size()))
        fail(fmt::format("scene names a bad node {}", n));
      order.push_back(n);
      const auto& ch = model.nodes[n].children;
      for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
    }
    for (int n : order) {
      const tinygltf::Node& node = model.nodes[n];
      if (node.mesh < 0) continue;
      if (node.mesh >= static_cast<int>(model.meshes.size()))
        fail(fmt::format("node {} names a bad mesh", n));
      const tinygltf::Mesh& gm = model.meshes[node.mesh];
      std::vector<Mat4> joint_matrices;
      if (node.skin >= 0) {
        if (node.skin >= static_cast<int>(model.skins.size()))
          fail(fmt::format("node {} names a bad skin", n));
        const tinygltf::Skin& skin = model.skins[node.skin];
        std::vector<double> ibm;
        if (skin.inverseBindMatrices >= 0) ibm = read_accessor(skin.inverseBindMatrices, 16);
        for (std::size_t j = 0; j < skin.joints.size(); ++j) {
          const int jn = skin.joints[j];
          if (jn < 0 || jn >= static_cast<int>(global.size())) fail("skin names a bad joint node");
          Mat4 inv = Mat4::Identity();
          if (ibm.size() >= 16 * (j + 1)) {
            for (int c = 0; c < 4; ++c)
              for (int r = 0; r < 4; ++r) inv(r, c) = ibm[16 * j + static_cast<std::size_t>(c * 4 + r)];
          }
          joint_matrices.push_back(global[jn] * inv);
        }
      }
      for (const tinygltf::Primitive& prim : gm.primitives) {
        const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            mode != TINYGLTF_MODE_TRIANGLE_FAN)
          continue;
        const auto pos_it = prim.attributes.find("POSITION");
        if (pos_it == prim.attributes.end()) continue;
        std::vector<double> pos = read_accessor(pos_it->second, 3);
        const std::size_t nv = pos.size() / 3;
        // Morph targets.
        const std::vector<double>& w = pose[n].weights;
        for (std::size_t t = 0; t < prim.targets.size() && t < w.size(); ++t) {
          if (w[t] == 0.0) continue;
          const auto d = prim.targets[t].find("POSITION");
          if (d == prim.targets[t].end()) continue;
          const std::vector<double> delta = read_accessor(d->second, 3);
          if (delta.size() != pos.size()) fail("morph target size differs from its primitive");
          for (std::size_t i = 0; i < pos.size(); ++i) pos[i] += w[t] * delta[i];
        }
        const auto j_it = prim.attributes.find("JOINTS_0");
        const auto w_it = prim.attributes.find("WEIGHTS_0");
        const bool skinned =
            !joint_matrices.empty() && j_it != prim.attributes.end() && w_it != prim.attributes.end();
        std::vector<double> joints, weights;
        if (skinned) {
          joints = read_accessor(j_it->second, 4);
          weights = read_accessor(w_it->second, 4);
          if (joints.size() != 4 * nv || weights.size() != 4 * nv)
            fail("skin attributes differ in size from positions");
        }
        const std::uint32_t base = static_cast<std::uint32_t>(mesh.positions.size());
        if (hidden)
          hidden->resize(base + nv, !skinned && global[n].topLeftCorner<3, 3>().determinant() == 0.0);
        for (std::size_t i = 0; i < nv; ++i) {
          const Eigen::Vector4d p(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0);
          Eigen::Vector4d q;
          if (skinned) {
            Mat4 m = Mat4::Zero();
            double wsum = 0.0;
            for (int k = 0; k < 4; ++k) {
              const double wk = weights[4 * i + static_cast<std::size_t>(k)];
              if (wk == 0.0) continue;
              const auto j = static_cast<std::size_t>(joints[4 * i + static_cast<std::size_t>(k)]);
              if (j >= joint_matrices.size()) fail(fmt::format("vertex joint {} out of range", j));
              m += wk * joint_matrices[j];
              wsum += wk;
            }
            q = wsum > 0 ? Eigen::Vector4d(m * p / wsum) : Eigen::Vector4d(global[n] * p);
          } else {
            q = global[n] * p;
          }
          mesh.positions.emplace_back(q.x(), q.y(), q.z());
        }
        const auto uv_it = prim.attributes.find("TEXCOORD_0");
        if (uv_it != prim.attributes.end()) {
          const std::vector<double> uv = read_accessor(uv_it->second, 2);
          if (uv.size() != 2 * nv) fail("TEXCOORD_0 differs in size from POSITION");
          // glTF's v runs downwards; Mesh's v runs upwards (as in OBJ).
          for (std::size_t i = 0; i < nv; ++i) mesh.uvs.emplace_back(uv[2 * i], 1.0 - uv[2 * i + 1]);
        } else {
          all_uv = false;
          mesh.uvs.resize(mesh.positions.size(), Vec2::Zero());
        }
        std::vector<std::uint32_t> idx;
        if (prim.indices >= 0) {
          for (double d : read_accessor(prim.indices, 1)) idx.push_back(static_cast<std::uint32_t>(d));
        } else {
          for (std::size_t i = 0; i < nv; ++i) idx.push_back(static_cast<std::uint32_t>(i));
        }
        for (std::uint32_t i : idx)
          if (i >= nv) fail(fmt::format("mesh {} has an index {} out of range (have {})", node.mesh, i, nv));
        auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
          mesh.faces.push_back({base + a, base + b, base + c});
        };
        if (mode == TINYGLTF_MODE_TRIANGLES) {
          for (std::size_t i = 0; i + 2 < idx.size(); i += 3) add(idx[i], idx[i + 1], idx[i + 2]);
        } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
          for (std::size_t i = 0; i + 2 < idx.size(); ++i) {
            if (i % 2 == 0)
              add(idx[i], idx[i + 1], idx[i + 2]);
            else
              add(idx[i + 1], idx[i], idx[i + 2]);
          }
        } else {
          for (std::size_t i = 1; i + 1 < idx.size(); ++i) add(idx[0], idx[i], idx[i + 1]);
        }
      }
    }
    if (!all_uv && std::all_of(mesh.uvs.begin(), mesh.uvs.end(), [](const Vec2& v) { return v.isZero(); })) {
      mesh.uvs.clear();
    }
    if (!mesh.uvs.empty()) mesh.uv_faces = mesh.faces;
    return mesh;
  }

  void build_weld_map() {
    std::vector<char> hidden;
    const Mesh rest_mesh = assemble(rest_pose, &hidden);
    weld_map.resize(rest_mesh.positions.size());
    if (!weld) {
      for (std::size_t i = 0; i < weld_map.size(); ++i) weld_map[i] = static_cast<std::uint32_t>(i);
      welded_count = weld_map.size();
      return;
    }
    std::map<std::array<double, 3>, std::uint32_t> seen;
    std::uint32_t next = 0;
    for (std::size_t i = 0; i < rest_mesh.positions.size(); ++i) {
      // A node hidden at rest has every vertex at one point: its vertices stay apart.
      if (i < hidden.size() && hidden[i]) {
        weld_map[i] = next++;
        continue;
      }
      const Vec3& p = rest_mesh.positions[i];
      const auto [it, inserted] = seen.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, next);
      if (inserted) ++next;
      weld_map[i] = it->second;
    }
    welded_count = next;
  }

  Mesh evaluate(const std::vector<NodePose>& pose) const {
    Mesh raw = assemble(pose);
    if (raw.positions.size() != weld_map.size()) fail("scene changed its vertex count between frames");
    Mesh mesh;
    mesh.positions.assign(welded_count, Vec3::Zero());
    std::vector<char> set(welded_count, 0);
    for (std::size_t i = 0; i < raw.positions.size(); ++i) {
      const std::uint32_t w = weld_map[i];
      if (!set[w]) {
        mesh.positions[w] = raw.positions[i];
        set[w] = 1;
      }
    }
    mesh.faces.reserve(raw.faces.size());
    for (const Tri& t : raw.faces) mesh.faces.push_back({weld_map[t[0]], weld_map[t[1]], weld_map[t[2]]});
    mesh.uvs = std::move(raw.uvs);
    mesh.uv_faces = std::move(raw.uv_faces);
    mesh.texture_path = texture_path;
    if (texture_path.empty()) mesh.texture_data = texture_data;
    detail::drop_index_degenerate_faces(mesh);
    return mesh;
  }

  void find_texture(const std::filesystem::path& path) {
    for (const tinygltf::Material& m : model.materials) {
      const int tex = m.pbrMetallicRoughness.baseColorTexture.index;
      if (tex < 0 || tex >= static_cast<int>(model.textures.size())) continue;
      const int img = model.textures[tex].source;
      if (img < 0 || img >= static_cast<int>(model.images.size())) continue;
      const std::string& uri = model.images[img].uri;
      if (!uri.empty() && !uri.starts_with("data:")) {
        texture_path = (path.parent_path() / uri).lexically_normal().string();
      } else if (const auto it = image_bytes.find(img); it != image_bytes.end()) {
        texture_data = it->second;  // a bufferView or a data: URI
      }
      image_bytes.clear();
      return;
    }
  }
};

GltfAnimation::GltfAnimation(const std::filesystem::path& path, const GltfAnimationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.file = path.string();
  m.fps = options.fps;
  m.weld = options.weld_positions;
  if (!(options.fps > 0.0) || !std::isfinite(options.fps)) m.fail("fps must be positive");
  const std::string data = detail::read_file(path);  // regular files only, bounded
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_image_bytes, &m.image_bytes);
  // External buffers are read as every input is: regular files, bounded.
  tinygltf::FsCallbacks fs{};
  fs.FileExists = &gltf_file_exists;
  fs.ExpandFilePath = &gltf_expand_path;
  fs.ReadWholeFile = &gltf_read_file;
  fs.WriteWholeFile = &gltf_write_file;
  fs.user_data = nullptr;
  loader.SetFsCallbacks(fs);
  std::string err, warn;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool binary = ext == ".glb";
  check_json_nesting(binary ? glb_json_chunk(data) : std::string_view(data), m);
  const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : std::string(".");
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&m.model, &err, &warn,
                                              reinterpret_cast<const unsigned char*>(data.data()),
                                              static_cast<unsigned int>(data.size()), base_dir)
                : loader.LoadASCIIFromString(&m.model, &err, &warn, data.data(),
                                             static_cast<unsigned int>(data.size()), base_dir);
  } catch (const std::exception& e) {  // tinygltf's JSON library throws on some damage
    m.fail(fmt::format("cannot parse glTF: {}", e.what()));
  }
  m.input_bytes = data.size();
  for (const auto& b : m.model.buffers) m.input_bytes += b.data.size();
  m.max_values = std::max<std::size_t>(std::size_t{1} << 20, 64 * m.input_bytes);
  if (!ok) {
    std::string msg = err.empty() ? "cannot parse glTF" : err;
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    while (!msg.empty() && msg.back() == ' ') msg.pop_back();
    m.fail(msg);
  }
  for (std::size_t a = 0; a < m.model.animations.size(); ++a) {
    GltfClip c;
    c.name = m.model.animations[a].name.empty() ? fmt::format("clip{}", a) : m.model.animations[a].name;
    for (const auto& s : m.model.animations[a].samplers) {
      if (s.input < 0 || s.input >= static_cast<int>(m.model.accessors.size())) continue;
      const auto& acc = m.model.accessors[s.input];
      if (acc.maxValues.size() == 1)
        c.duration = std::max(c.duration, acc.maxValues[0]);
      else {
        const std::vector<double> t = m.read_accessor(s.input, 1);
        if (!t.empty()) c.duration = std::max(c.duration, *std::max_element(t.begin(), t.end()));
      }
    }
    m.clips.push_back(c);
  }
  if (!m.clips.empty()) {
    if (options.clip.empty()) {
      m.clip = 0;
    } else {
      for (std::size_t a = 0; a < m.clips.size(); ++a)
        if (m.clips[a].name == options.clip) m.clip = static_cast<int>(a);
      if (m.clip < 0 && !options.clip.empty() &&
          std::all_of(options.clip.begin(), options.clip.end(), ::isdigit)) {
        std::size_t i = 0;
        const auto [end, ec] =
            std::from_chars(options.clip.data(), options.clip.data() + options.clip.size(), i);
        if (ec == std::errc() && i < m.clips.size()) m.clip = static_cast<int>(i);
      }
      if (m.clip < 0) {
        std::string names;
        for (const auto& c : m.clips) names += (names.empty() ? "" : ", ") + c.name;
        m.fail(fmt::format("no animation clip '{}' (have: {})", options.clip, names));
      }
    }
  } else if (!options.clip.empty()) {
    m.fail(fmt::format("no animation clip '{}': the file has no animations", options.clip));
  }
  m.load_rest_pose();
  m.find_texture(path);
  m.build_weld_map();
  if (m.clip >= 0) {
    // Bounded before anything is baked: 1e9 s of animation (or --fps 1e9) once
    // baked until memory ran out.
    const double duration = m.clips[static_cast<std::size_t>(m.clip)].duration;
    const double frames = std::floor(duration * m.fps + 1e-9) + 1;
    const double work = frames * static_cast<double>(std::max<std::size_t>(1, m.welded_count));
    if (!std::isfinite(duration) || duration < 0)
      m.fail(fmt::format("clip '{}' has a bad duration {}", m.clips[static_cast<std::size_t>(m.clip)].name,
                         duration));
    if (frames > static_cast<double>(kMaxGltfFrames) || work > kMaxGltfVertexFrames)
      m.fail(fmt::format(
          "clip '{}' lasts {:.6g} s: {:.6g} frames of {} vertices at {:.6g} fps, more than a sequence "
          "may have ({} frames, {:.3g} vertex-frames)",
          m.clips[static_cast<std::size_t>(m.clip)].name, duration, frames, m.welded_count, m.fps,
          kMaxGltfFrames, kMaxGltfVertexFrames));
  }
}

GltfAnimation::~GltfAnimation() = default;
GltfAnimation::GltfAnimation(GltfAnimation&&) noexcept = default;
GltfAnimation& GltfAnimation::operator=(GltfAnimation&&) noexcept = default;

const std::vector<GltfClip>& GltfAnimation::clips() const { return impl_->clips; }
int GltfAnimation::clip_index() const { return impl_->clip; }

std::size_t GltfAnimation::frame_count() const {
  if (impl_->clip < 0) return 1;
  const double d = impl_->clips[static_cast<std::size_t>(impl_->clip)].duration;
  return static_cast<std::size_t>(std::floor(d * impl_->fps + 1e-9)) + 1;
}

double GltfAnimation::frame_time(std::size_t i) const { return static_cast<double>(i) / impl_->fps; }

Mesh GltfAnimation::frame(std::size_t i) const { return impl_->evaluate(impl_->pose_at(frame_time(i))); }

Mesh GltfAnimation::rest() const { return impl_->evaluate(impl_->rest_pose); }

namespace detail {

Mesh read_gltf_scene(const std::filesystem::path& path, const ReadOptions& options) {
  GltfAnimationOptions o;
  o.weld_positions = options.weld_positions;
  return GltfAnimation(path, o).rest();
}

}  // namespace detail
}  // namespace tempomesh
