// Where the real data sets are: $TEMPOMESH_DATA, else the folder CMake was
// given (../shared/data beside the checkout). Used by data tests and benchmarks.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace tempomesh::test {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("TEMPOMESH_DATA")) return env;
  return TEMPOMESH_DATA_DIR;
}

}  // namespace tempomesh::test
