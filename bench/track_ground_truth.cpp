// Tracking accuracy against ground truth (issue 5), on sequences whose frames share one
// connectivity (Vlasic crane, Sumner horse/elephant gallops): every frame is first
// re-triangulated on its own (remeshed, as a capture would deliver it), tracked, and the
// tracked key vertices are compared with their true positions, carried by barycentric
// coordinates through the original connectivity. Also the built-in sample (exact rest points).
// Usage: track_ground_truth FRAME_PATTERN FRAMES [KEY_RATIO [FIRST [WOBBLE]]] [FLAGS]   e.g.
//        /tmp/crane/mesh_%04d.obj 175 1.0
//        track_ground_truth sample FRAMES [KEY_RATIO] [FLAGS]  (--faces N, --frame-textures: the sample's)
// FIRST: number of the first file, default 0. WOBBLE: each frame's re-triangulation density
// varies by up to this share, e.g. 0.05 for +-5 %, as reconstruction software's does; default 0.
// FLAGS: --paper-rules (the paper's 20 cm and 1000-face rules on), --no-topology, --no-predict,
// --point-to-plane W, --fine-stiffness W (the tracker's options of those names).
// Prints one line per deformed frame and a summary, in % of the first frame's bounding-box diagonal.
#include "tempomesh/core/geometry.h"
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
#include <vector>

using namespace tempomesh;

int main(int argc, char** argv) {
  std::vector<std::string> args;
  std::size_t sample_faces = SampleOptions{}.target_faces;
  bool sample_textures = false;
  TrackOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--paper-rules") {  // the paper's 20 cm and 1000-face rules, off by default
      o.key_distance = 0.0;
      o.key_face_delta = 1000;
    } else if (a == "--no-topology") {
      o.key_topology = false;
    } else if (a == "--no-predict") {
      o.deform.predict = false;
    } else if (a == "--point-to-plane" && i + 1 < argc) {
      o.deform.point_to_plane = std::atof(argv[++i]);
    } else if (a == "--claim-ratio" && i + 1 < argc) {  // the pairs' claim rejection (0: off)
      o.deform.correspond.claim_ratio = std::atof(argv[++i]);
    } else if (a == "--normal-angle" && i + 1 < argc) {  // the pairs' normal rejection, degrees
      o.deform.correspond.max_normal_angle = std::atof(argv[++i]);
    } else if (a == "--fine-iterations" && i + 1 < argc) {
      o.deform.fine_iterations = std::atoi(argv[++i]);
    } else if (a == "--fine-stiffness" && i + 1 < argc) {
      o.deform.fine_stiffness = std::atof(argv[++i]);
    } else if (a == "--last-stiffness" && i + 1 < argc) {  // the softest level of the graph
      o.deform.stiffness.back() = std::atof(argv[++i]);
    } else if (a == "--key-interval" && i + 1 < argc) {
      o.key_interval = std::atoi(argv[++i]);
    } else if (a == "--faces" && i + 1 < argc) {  // the sample's faces per frame
      sample_faces = static_cast<std::size_t>(std::atol(argv[++i]));
    } else if (a == "--frame-textures") {  // the sample with a UV layout per frame (seams)
      sample_textures = true;
    } else if (a == "--key-first") {  // the paper's key placement
      o.key_placement = KeyPlacement::first;
    } else {
      args.push_back(a);
    }
  }
  if (args.size() < 2) {
    std::fprintf(
        stderr,
        "usage: %s FRAME_PATTERN|sample FRAMES [KEY_RATIO [FIRST [WOBBLE]]] [--paper-rules] "
        "[--no-topology] [--no-predict] [--point-to-plane W] [--fine-stiffness W] [--last-stiffness W] "
        "[--key-first] [--key-interval N] [--claim-ratio R] [--normal-angle DEG] "
        "[--fine-iterations N] [--faces N] [--frame-textures]\n",
        argv[0]);
    return 2;
  }
  const std::string source = args[0];
  const int frames = std::atoi(args[1].c_str());
  if (args.size() > 2) o.remesh.target_ratio = std::atof(args[2].c_str());
  const int first = args.size() > 3 ? std::atoi(args[3].c_str()) : 0;
  const double wobble = args.size() > 4 ? std::atof(args[4].c_str()) : 0.0;
  std::mt19937 random(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const bool sample = source == "sample";
  SampleOptions so;
  so.frames = static_cast<std::size_t>(frames);
  so.target_faces = sample_faces;
  so.frame_textures = sample_textures;
  const SampleFigure figure(so);
  try {
    Tracker tracker(o);
    // Per frame until it comes out of the tracker: its ground truth (and, for the sample, its
    // input and its vertices' rest points).
    struct Held {
      Mesh truth, input;
      std::vector<Vec3> rest;
    };
    std::map<std::size_t, Held> held;
    // Per remeshed frame: where each vertex of its remesh lies on the true surface (a face of
    // that frame's truth and barycentrics, or for the sample its rest point).
    struct Anchor {
      std::vector<std::uint32_t> face;
      std::vector<Vec3> bary, rest;
    };
    std::map<std::size_t, Anchor> anchors;
    double diag = 0.0, corr_sum = 0.0, surf_sum = 0.0, secs = 0.0, lag_p999_worst = 0.0, lag_max_worst = 0.0,
           truth_p999_worst = 0.0, truth_max_worst = 0.0;
    int n = 0, keys = 0;
    std::map<std::string, int> rules;
    auto anchor = [&](const TrackedFrame& t) {
      const Held& h = held.at(t.frame);
      const TriangleBvh bvh(sample ? h.input : h.truth);
      Anchor& a = anchors[t.frame];
      for (const Vec3& p : t.mesh.positions) {
        const ClosestPoint c = bvh.closest(p);
        if (sample) {
          const Tri& f = h.input.faces[c.face];
          a.rest.push_back(c.barycentric[0] * h.rest[f[0]] + c.barycentric[1] * h.rest[f[1]] +
                           c.barycentric[2] * h.rest[f[2]]);
        } else {
          a.face.push_back(c.face);
          a.bary.push_back(c.barycentric);
        }
      }
    };
    auto measure = [&](const TrackedFrame& t) {
      const std::size_t i = t.frame;
      const Held& h = held.at(i);
      if (t.key) {
        ++keys;
        ++rules[key_rule_name(t.rule)];
        std::printf(
            "frame %zu: key frame (%s; deformed mean error %.4f %%, extreme-point distance %.4f %%, %zu of "
            "%zu vertices beyond the bound, %zu of the frame's %zu uncovered, %zu folded faces)\n",
            i, key_rule_name(t.rule), 100 * t.deform_error / diag, 100 * t.extreme_distance / diag,
            t.error_outliers, t.mesh.positions.size(), t.uncovered, h.input.positions.size(),
            t.deform.folded_faces);
      }
      if (t.remeshed) return;
      const Anchor& a = anchors.at(t.remeshed_index);
      double err = 0.0;
      std::vector<Vec3> truth(t.mesh.positions.size());
      for (std::size_t v = 0; v < t.mesh.positions.size(); ++v) {
        Vec3& gt = truth[v];
        if (sample) {
          gt = figure.pose(a.rest[v], i);
        } else {
          const Tri& f = h.truth.faces[a.face[v]];
          gt = a.bary[v][0] * h.truth.positions[f[0]] + a.bary[v][1] * h.truth.positions[f[1]] +
               a.bary[v][2] * h.truth.positions[f[2]];
        }
        err += (t.mesh.positions[v] - gt).norm();
      }
      err /= static_cast<double>(t.mesh.positions.size());
      CompareOptions co;
      co.sampling.count = 100000;
      const Comparison c = compare(h.truth, t.mesh, co);
      // The lag: the tracked vertices' distance to the input surface (no ground truth needed).
      const TriangleBvh input_tree(h.input, /*signs=*/false);
      const std::vector<double> lag = cloud_to_mesh(t.mesh.positions, input_tree).distances;
      std::size_t worst = 0;
      for (std::size_t v = 0; v < lag.size(); ++v)
        if (std::abs(lag[v]) > std::abs(lag[worst])) worst = v;
      const DistanceStats ls = distance_stats(lag);
      // The same of the true positions: where the input's triangles do not follow its own motion
      // (the sample's, stretched by skinning between forearm and hip) even the truth is off it.
      const DistanceStats ts = distance_stats(cloud_to_mesh(truth, input_tree).distances);
      std::printf(
          "frame %zu (remeshed %zu): correspondence %.4f %%, surface %.4f %%, lag p99.9 %.4f %% max %.4f %% "
          "(the truth's %.4f %% and %.4f %%), %.3f s, %d rounds",
          i, t.remeshed_index, 100 * err / diag, 100 * c.surface->mean() / diag, 100 * ls.p999_abs / diag,
          100 * ls.max_abs / diag, 100 * ts.p999_abs / diag, 100 * ts.max_abs / diag, t.seconds,
          t.deform.iterations);
      if (sample) {
        const Vec3& r = a.rest[worst];
        std::printf(" (worst at rest %.0f %.0f %.0f)", r.x(), r.y(), r.z());
      }
      std::printf("\n");
      lag_p999_worst = std::max(lag_p999_worst, ls.p999_abs);
      lag_max_worst = std::max(lag_max_worst, ls.max_abs);
      truth_p999_worst = std::max(truth_p999_worst, ts.p999_abs);
      truth_max_worst = std::max(truth_max_worst, ts.max_abs);
      corr_sum += err;
      surf_sum += c.surface->mean();
      secs += t.seconds;
      ++n;
    };
    auto take = [&](const std::vector<TrackedFrame>& batch) {
      for (const TrackedFrame& t : batch)
        if (t.remeshed) anchor(t);
      for (const TrackedFrame& t : batch) measure(t);
      for (const TrackedFrame& t : batch) held.erase(t.frame);
    };
    for (int i = 0; i < frames; ++i) {
      Held h;
      if (sample) {
        SampleFrame f = figure.frame(static_cast<std::size_t>(i));
        h.input = f.mesh;
        h.truth = f.mesh;
        h.rest = f.rest;  // rest points per vertex of this frame
      } else {
        char name[1024];
        std::snprintf(name, sizeof name, source.c_str(), first + i);
        h.truth = read_mesh(name);
        RemeshOptions ro;
        ro.target_ratio = 0.8 * (1.0 + wobble * unit(random));
        ro.iterations = 3;
        h.input = remesh(h.truth, ro).mesh;  // an independent triangulation of this frame
      }
      if (i == 0) {
        const BoundingBox b = bounding_box(h.truth);
        diag = (b.max - b.min).norm();
      }
      const Mesh input = h.input;
      held[static_cast<std::size_t>(i)] = std::move(h);
      take(tracker.push(input));
    }
    take(tracker.finish());
    std::printf(
        "%d frames, %d key frames; deformed frames: correspondence %.4f %% of the diagonal, surface %.4f %%, "
        "%.3f s each; lag (tracked vertices to the input) worst frame's p99.9 %.4f %%, worst vertex %.4f %% "
        "(%.3g and %.3g in the input's units; the true positions' %.4f %% and %.4f %%)\n",
        frames, keys, n ? 100 * corr_sum / n / diag : 0.0, n ? 100 * surf_sum / n / diag : 0.0,
        n ? secs / n : 0.0, 100 * lag_p999_worst / diag, 100 * lag_max_worst / diag, lag_p999_worst,
        lag_max_worst, 100 * truth_p999_worst / diag, 100 * truth_max_worst / diag);
    std::printf("key frames by rule:");
    for (const auto& [rule, count] : rules) std::printf(" %s %d", rule.c_str(), count);
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "track_ground_truth: %s\n", e.what());
    return 1;
  }
  return 0;
}
