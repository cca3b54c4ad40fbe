#include "tempomesh/pipeline/track_files.h"

#include "tempomesh/core/files.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/pipeline/group_writer.h"

namespace tempomesh {
namespace {

TrackFrameReport describe(const TrackedFrame& t, const GroupInput& in) {
  TrackFrameReport r;
  r.frame = t.frame;
  r.input_frame = in.input_frame;
  r.input = in.name;
  r.key = t.key;
  r.remeshed = t.remeshed;
  r.rule = t.rule;
  r.key_frame = t.key_index;
  r.remeshed_frame = t.remeshed_index;
  r.input_faces = t.input->faces.size();
  r.vertices = t.mesh.positions.size();
  r.extreme_distance = t.extreme_distance;
  r.deform_error = t.deform_error;
  r.error = t.error;
  r.error_p999 = t.error_p999;
  r.error_max = t.error_max;
  r.error_outliers = t.error_outliers;
  r.uncovered = t.uncovered;
  r.uncovered_patch = t.uncovered_patch;
  r.deform = t.deform;
  r.seconds = t.seconds;
  r.remesh_seconds = t.remesh_seconds;
  return r;
}

/// Every tracked frame to its file, with its re-baked texture.
class TrackFilesSink : public GroupSink {
 public:
  TrackFilesSink(const TrackFilesOptions& options, std::function<void(const TrackFrameReport&)> on_frame)
      : o_(options), on_frame_(std::move(on_frame)), baker_(options.run.texture.bake) {
    outputs_.make_folder(o_.folder);
    if (o_.run.texture.enabled) outputs_.make_folder(o_.texture_folder);
  }

  void begin(const RunSetup& setup) override { report_.units = setup.units; }

  void write(const TrackedGroup& group) override {
    GroupPictures baked;
    if (o_.run.texture.enabled) {
      std::vector<std::vector<Vec3>> positions;
      for (const TrackedFrame& t : group.frames) positions.push_back(t.mesh.positions);
      baked = bake_group(baker_, group.frames[group.remeshed].mesh, positions, group);
    }
    for (std::size_t k = 0; k < group.frames.size(); ++k) {
      const TrackedFrame& t = group.frames[k];
      TrackFrameReport r = describe(t, group.inputs[k]);
      r.output = o_.folder / frame_file_name(r.input_frame, o_.format);
      Mesh mesh = t.mesh;
      if (o_.run.texture.enabled) {
        // This frame's own texture in the key's layout; the tracked frame's material names it.
        r.texture = o_.texture_folder / texture_file_name(r.input_frame);
        r.texture_source = t.input->texture_path.empty() ? "embedded" : t.input->texture_path;
        r.bake = baked.reports[k];
        outputs_.write(r.texture, encode_png(baked.pictures[k]));
        mesh.texture_path = r.texture.string();
      }
      for (const FileContent& f : format_mesh(r.output, mesh)) outputs_.write(f.path, f.bytes);
      report_.key_frames += r.key;
      report_.frames.push_back(std::move(r));
      if (on_frame_) on_frame_(report_.frames.back());
    }
  }

  void finish() override { report_.files = outputs_.commit(); }

  [[nodiscard]] TrackReport& report() { return report_; }

 private:
  const TrackFilesOptions& o_;
  std::function<void(const TrackFrameReport&)> on_frame_;
  GroupBaker baker_;
  OutputSet outputs_;  // staged; moved into place when every frame is tracked
  TrackReport report_;
};

}  // namespace

TrackReport track_sequence(const Sequence& sequence, const TrackFilesOptions& options,
                           const std::function<void(const TrackFrameReport&)>& on_frame,
                           const std::function<void(std::size_t)>& on_tracked) {
  TrackFilesSink sink(options, on_frame);
  const RunReport run = run_pipeline(sequence, options.run, {&sink}, {on_tracked});
  TrackReport report = std::move(sink.report());
  report.seconds = run.seconds;
  return report;
}

}  // namespace tempomesh
