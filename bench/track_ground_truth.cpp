// Tracking accuracy against ground truth (issue 5), on sequences whose frames share one
// connectivity (Vlasic crane, Sumner horse/elephant gallops): every frame is first
// re-triangulated on its own (remeshed, as a capture would deliver it), tracked, and the
// tracked key vertices are compared with their true positions, carried by barycentric
// coordinates through the original connectivity. Also the built-in sample (exact rest points).
// Usage: track_ground_truth FRAME_PATTERN FRAMES [KEY_RATIO [FIRST [WOBBLE]]]   e.g. /tmp/crane/mesh_%04d.obj
// 175 1.0
//        track_ground_truth sample FRAMES [KEY_RATIO]                  (FIRST: number of the first file,
//        default 0; WOBBLE: each frame's re-triangulation density varies by up to this share, e.g. 0.05 for
//        +-5 %, as reconstruction software's does; default 0)
// Prints one line per deformed frame and a summary, in % of the first frame's bounding-box diagonal.
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/correspond/correspond.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"
#include "tempomesh/remesh/remesh.h"
#include "tempomesh/sample/sample.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/track/track.h"

#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

using namespace tempomesh;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FRAME_PATTERN|sample FRAMES [KEY_RATIO [FIRST [WOBBLE]]]\n", argv[0]);
    return 2;
  }
  const std::string source = argv[1];
  const int frames = std::atoi(argv[2]);
  TrackOptions o;
  if (argc > 3) o.remesh.target_ratio = std::atof(argv[3]);
  const int first = argc > 4 ? std::atoi(argv[4]) : 0;
  const double wobble = argc > 5 ? std::atof(argv[5]) : 0.0;
  std::mt19937 random(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  if (std::getenv("TM_NODIST")) o.key_distance = 1e30;
  if (const char* v = std::getenv("TM_P2P")) o.deform.point_to_plane = std::atof(v);
  if (std::getenv("TM_NOPREDICT")) o.deform.predict = false;
  if (const char* v = std::getenv("TM_FINE")) o.deform.fine_stiffness = std::atof(v);
  const bool sample = source == "sample";
  SampleOptions so;
  so.frames = static_cast<std::size_t>(frames);
  const SampleFigure figure(so);
  try {
    Tracker tracker(o);
    Mesh truth_key;                   // the key frame's ground-truth mesh
    std::vector<std::uint32_t> face;  // per tracked vertex: face of truth_key it lies on
    std::vector<Vec3> bary, rest;     // ... its barycentrics; or (sample) its rest point
    double diag = 0.0, corr_sum = 0.0, surf_sum = 0.0, secs = 0.0;
    int n = 0, keys = 0;
    std::map<std::string, int> rules;
    for (int i = 0; i < frames; ++i) {
      Mesh truth, input;
      if (sample) {
        SampleFrame f = figure.frame(static_cast<std::size_t>(i));
        input = f.mesh;
        truth = f.mesh;
        truth_key.positions = f.rest;  // rest points per vertex of this frame
        truth_key.faces = f.mesh.faces;
      } else {
        char name[1024];
        std::snprintf(name, sizeof name, source.c_str(), first + i);
        truth = read_mesh(name);
        RemeshOptions ro;
        ro.target_ratio = 0.8 * (1.0 + wobble * unit(random));
        ro.iterations = 3;
        input = remesh(truth, ro).mesh;  // an independent triangulation of this frame
      }
      if (i == 0) {
        const BoundingBox b = bounding_box(truth);
        diag = (b.max - b.min).norm();
      }
      if (std::getenv("TM_SIG")) {
        const TopologySignature sig = topology_signature(input);
        const TopologyReport rep = analyze_topology(input);
        std::printf("frame %d: %zu components, euler %ld, %zu boundary edges; parts:", i, rep.components,
                    rep.euler_characteristic, rep.boundary_edges);
        for (const auto& p : sig.parts) std::printf(" (euler %ld, loops %zu)", p.euler, p.loops);
        std::printf("\n");
        continue;
      }
      const TrackedFrame t = tracker.push(input);
      if (t.key) {
        ++keys;
        ++rules[key_rule_name(t.rule)];
        std::printf(
            "frame %d: key frame (%s; deformed mean error %.4f %%, extreme-point distance %.4f %%, %zu of "
            "%zu "
            "vertices beyond the bound, %zu of the frame's %zu uncovered, %zu folded faces)\n",
            i, key_rule_name(t.rule), 100 * t.deform_error / diag, 100 * t.extreme_distance / diag,
            t.error_outliers, t.mesh.positions.size(), t.uncovered, input.positions.size(),
            t.deform.folded_faces);
        // Ground truth of the new key's vertices: where they lie on this frame's true surface.
        const TriangleBvh bvh(sample ? input : truth);
        face.clear();
        bary.clear();
        rest.clear();
        for (const Vec3& p : t.mesh.positions) {
          const ClosestPoint c = bvh.closest(p);
          if (sample) {
            const Tri& f = input.faces[c.face];
            rest.push_back(c.barycentric[0] * truth_key.positions[f[0]] +
                           c.barycentric[1] * truth_key.positions[f[1]] +
                           c.barycentric[2] * truth_key.positions[f[2]]);
          } else {
            face.push_back(c.face);
            bary.push_back(c.barycentric);
          }
        }
        continue;
      }
      double err = 0.0;
      std::vector<Vec3> truths;
      for (std::size_t v = 0; v < t.mesh.positions.size(); ++v) {
        Vec3 gt;
        if (sample) {
          gt = figure.pose(rest[v], static_cast<std::size_t>(i));
        } else {
          const Tri& f = truth.faces[face[v]];
          gt = bary[v][0] * truth.positions[f[0]] + bary[v][1] * truth.positions[f[1]] +
               bary[v][2] * truth.positions[f[2]];
        }
        err += (t.mesh.positions[v] - gt).norm();
        truths.push_back(gt);
      }
      if (std::getenv("TM_DEBUG")) {
        // How much of the error is one rigid motion of the whole key.
        const Similarity q = fit_similarity(truths, t.mesh.positions, {}, false);
        double rest_err = 0.0;
        for (std::size_t v = 0; v < truths.size(); ++v)
          rest_err += (q.apply(truths[v]) - t.mesh.positions[v]).norm();
        const double angle = Eigen::AngleAxisd(q.rotation).angle();
        if (sample) {
          double sum[6] = {0, 0, 0, 0, 0, 0};
          int cnt[6] = {0, 0, 0, 0, 0, 0};
          for (std::size_t v = 0; v < truths.size(); ++v) {
            const Vec3& r = rest[v];
            const int part = (std::abs(r.x()) > 250 && r.y() < 870)   ? 0
                             : (std::abs(r.x()) > 170 && r.y() > 870) ? 1
                             : r.y() < 120                            ? 2
                             : r.y() > 1380                           ? 3
                             : r.y() < 940                            ? 4
                                                                      : 5;
            sum[part] += (truths[v] - t.mesh.positions[v]).norm();
            ++cnt[part];
          }
          std::printf(
              "  error by part (mm): hand %.1f, arm %.1f, foot %.1f, head/neck %.1f, legs %.1f, trunk %.1f\n",
              sum[0] / std::max(1, cnt[0]), sum[1] / std::max(1, cnt[1]), sum[2] / std::max(1, cnt[2]),
              sum[3] / std::max(1, cnt[3]), sum[4] / std::max(1, cnt[4]), sum[5] / std::max(1, cnt[5]));
        }
        std::printf("  rigid part: %.3f deg, %.2f mm shift; error without it %.4f %%\n", angle * 180 / M_PI,
                    q.translation.norm(), 100 * rest_err / static_cast<double>(truths.size()) / diag);
      }
      err /= static_cast<double>(t.mesh.positions.size());
      if (sample && std::getenv("TM_DEBUG")) {
        SampleFrame f = figure.frame(static_cast<std::size_t>(i));
        const double bound = std::max(0.002 * diag, 0.2 * edge_stats(t.mesh).mean);
        const TriangleBvh back(t.mesh, false);
        const CloudToMesh c2m = cloud_to_mesh(input.positions, back);
        int parts[6] = {0, 0, 0, 0, 0, 0};
        for (std::size_t v = 0; v < input.positions.size(); ++v) {
          if (std::abs(c2m.distances[v]) <= bound) continue;
          const Vec3& r = f.rest[v];
          const int part = (std::abs(r.x()) > 250 && r.y() < 870)    ? 0
                           : (std::abs(r.x()) > 225 && r.y() < 1130) ? 1
                           : r.y() < 120                             ? 2
                           : r.y() > 1500                            ? 3
                           : r.y() < 940                             ? 4
                                                                     : 5;
          ++parts[part];
        }
        // Largest connected patch of uncovered frame vertices (through the frame's faces).
        std::vector<std::uint32_t> up(input.positions.size());
        for (std::size_t v = 0; v < up.size(); ++v) up[v] = static_cast<std::uint32_t>(v);
        auto find = [&](std::uint32_t v) {
          while (up[v] != v) v = up[v] = up[up[v]];
          return v;
        };
        auto far = [&](std::uint32_t v) { return std::abs(c2m.distances[v]) > bound; };
        for (const Tri& tri : input.faces)
          for (int e = 0; e < 3; ++e) {
            const std::uint32_t a0 = tri[e], b0 = tri[(e + 1) % 3];
            if (far(a0) && far(b0)) up[find(a0)] = find(b0);
          }
        std::vector<int> size(up.size(), 0);
        int largest = 0;
        for (std::size_t v = 0; v < up.size(); ++v)
          if (far(static_cast<std::uint32_t>(v)))
            largest = std::max(largest, ++size[find(static_cast<std::uint32_t>(v))]);
        std::printf("  largest uncovered patch %d vertices\n", largest);
        std::printf(
            "  uncovered (bound %.2f): hand %d, forearm %d, foot %d, head %d, legs %d, trunk/arms %d\n",
            bound, parts[0], parts[1], parts[2], parts[3], parts[4], parts[5]);
      }
      CompareOptions co;
      co.sampling.count = 100000;
      const Comparison c = compare(truth, t.mesh, co);
      std::printf("frame %d (key %zu): correspondence %.4f %%, surface %.4f %%, %.3f s, %d rounds\n", i,
                  t.key_index, 100 * err / diag, 100 * c.surface->mean() / diag, t.seconds,
                  t.deform.iterations);
      corr_sum += err;
      surf_sum += c.surface->mean();
      secs += t.seconds;
      ++n;
    }
    std::printf(
        "%d frames, %d key frames; deformed frames: correspondence %.4f %% of the diagonal, surface %.4f %%, "
        "%.3f s each\n",
        frames, keys, n ? 100 * corr_sum / n / diag : 0.0, n ? 100 * surf_sum / n / diag : 0.0,
        n ? secs / n : 0.0);
    std::printf("key frames by rule:");
    for (const auto& [rule, count] : rules) std::printf(" %s %d", rule.c_str(), count);
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "track_ground_truth: %s\n", e.what());
    return 1;
  }
  return 0;
}
