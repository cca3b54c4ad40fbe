// A long input cut into chunks, one per task of a cluster's array job (docs/SCALING.md): which
// chunk a task is, its frames, and the name of its output. Each chunk's stream or package
// carries a chunk record, and `concat` joins them (codec/concat.h, package/package_concat.h).
#pragma once

#include "tempomesh/io/sequence.h"

#include <cstddef>
#include <optional>
#include <string>

namespace tempomesh {

/// The index of the cluster task running this process: Slurm's array index
/// ($SLURM_ARRAY_TASK_ID: an array's indices are the chunks' numbers, so `sbatch --array=17`
/// runs chunk 17 alone), else a Kubernetes Indexed Job's ($JOB_COMPLETION_INDEX); none when
/// neither is set. Throws UsageError on a value that is not an index.
std::optional<std::size_t> cluster_task_index();

/// Chunk `chunk` of `chunks` (consecutive, as equal as they can be) of `sequence`'s frames.
/// Throws UsageError when there is no such chunk or more chunks than frames.
Sequence chunk_of(const Sequence& sequence, std::size_t chunk, std::size_t chunks);

/// The output of chunk `chunk` of `chunks`: `output`'s printf number (`%d`, `%05d`) or else
/// `_NNNNN` before its extension (a folder's name: its trailing slashes dropped). Throws
/// UsageError when the name would not differ between chunks.
std::string chunk_output(std::string output, std::size_t chunk, std::size_t chunks);

}  // namespace tempomesh
