// The reports of the library's calls as JSON: what every verb of the command line prints with
// `--json` (its own names, input and output, added by the verb), written once here so that the
// command line stays a thin layer and any other front end prints the same documents.
#pragma once

#include "tempomesh/codec/concat.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/eval/sequence_eval.h"
#include "tempomesh/io/glb_writer.h"
#include "tempomesh/io/summary.h"
#include "tempomesh/package/package_concat.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/pipeline/track_files.h"
#include "tempomesh/remesh/remesh.h"

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace tempomesh {

/// How many key frames each rule made, by rule name.
nlohmann::json key_rule_totals(const std::vector<KeyRule>& rules);

/// `encode_sequence`'s report: the paper's Table 2 per frame and in total, the input distances,
/// the texture track.
nlohmann::json encode_json(const EncodeReport& report);

/// `track_sequence`'s report: per frame what tracking did, and its totals.
nlohmann::json track_json(const TrackReport& report);

/// `package_sequence`'s report: per rendition its rates, key vertices and texture size.
nlohmann::json package_json(const PackageReport& report);

/// What a read of a source (`decode`, `export`) did: frames, damage, time, the glTF files.
nlohmann::json decode_json(const FrameSource& source, const SourceRead& read,
                           const std::vector<GlbFileReport>& glb_files);
/// One glTF file written.
nlohmann::json glb_json(const GlbFileReport& file);
/// The same as a line of text, the output named `output`.
std::string decode_text(const FrameSource& source, const SourceRead& read,
                        const std::vector<GlbFileReport>& glb_files, const std::string& output);

/// A stream's or a package's description (`info`): its header (a package's manifest), its
/// groups, its texture track and files.
nlohmann::json source_json(const FrameSource& source);

/// `info`'s documents as text: a stream's or package's (`source_json` with "input"), a mesh's
/// (`mesh_json`), a sequence's (`sequence_json` with "input", "kind", "fps" and, per frame,
/// "per_frame").
std::string source_text(const nlohmann::json& source);
std::string mesh_text(const nlohmann::json& mesh);
std::string sequence_text(const nlohmann::json& sequence, bool per_frame);

/// A mesh's description (`info`).
nlohmann::json mesh_json(const MeshSummary& mesh);
/// A sequence's description over its frames (`info`).
nlohmann::json sequence_json(const SequenceSummary& summary);

/// One frame's evaluation and the sequence's (`eval`).
nlohmann::json frame_evaluation_json(const FrameEvaluation& frame);
nlohmann::json evaluation_json(const SequenceEvaluation& evaluation, bool surface);

/// `remesh`'s report, and the remeshed surface's distance to its input (`two_way_distance` with
/// `samples`).
nlohmann::json remesh_json(const RemeshReport& report, double min_angle_threshold);
nlohmann::json distance_json(const TwoWayDistance& distance, std::size_t samples);

/// The joins of `concat`: streams, packages.
nlohmann::json concat_json(const ConcatResult& result);
nlohmann::json concat_json(const PackageConcatResult& result);

/// A chunk record: first input frame, step, input frames.
nlohmann::json chunk_json(const ChunkInfo& chunk);

}  // namespace tempomesh
