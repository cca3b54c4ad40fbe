#include "tempomesh/pipeline/chunks.h"

#include "tempomesh/core/error.h"
#include "tempomesh/io/frame_files.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>

namespace tempomesh {
namespace {

/// An environment variable as a non-negative integer; nullopt when unset. A bad value is a UsageError.
std::optional<std::size_t> env_index(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == 0) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(value, &end, 10);
  if (*end != 0 || errno != 0 || value[0] == '-')
    throw UsageError(fmt::format("${}={}: expected a task index (0, 1, ...)", name, value));
  return static_cast<std::size_t>(v);
}

}  // namespace

std::optional<std::size_t> cluster_task_index() {
  if (const auto id = env_index("SLURM_ARRAY_TASK_ID")) return id;
  return env_index("JOB_COMPLETION_INDEX");
}

Sequence chunk_of(const Sequence& sequence, std::size_t chunk, std::size_t chunks) {
  if (chunk >= chunks)
    throw UsageError(fmt::format("--chunks {}: no chunk {} (they are 0 to {})", chunks, chunk, chunks - 1));
  if (chunks > sequence.size())
    throw UsageError(
        fmt::format("--chunks {}: {} has only {} frames", chunks, sequence.source(), sequence.size()));
  const std::size_t first = chunk * sequence.size() / chunks, end = (chunk + 1) * sequence.size() / chunks;
  return sequence.select(FrameRange{first, end - 1, 1});
}

std::string chunk_output(std::string output, std::size_t chunk, std::size_t chunks) {
  while (output.size() > 1 && output.back() == '/') output.pop_back();
  if (chunks > 1 && numbered_path(output, 0, chunks) == numbered_path(output, 1, chunks))
    throw UsageError(
        fmt::format("-o {}: with --chunks, the name takes the chunk's number (%d or %05d)", output));
  return numbered_path(output, chunk, chunks).string();
}

}  // namespace tempomesh
