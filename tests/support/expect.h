// Assertions shared by the reader tests.
#pragma once

#include "tempomesh/core/error.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <string>

namespace tempomesh::test {

/// Expects read_mesh(path) to throw IoError with a one-line message holding every fragment.
inline void expect_read_error(const std::filesystem::path& path,
                              std::initializer_list<const char*> fragments) {
  try {
    (void)read_mesh(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const char* f : fragments)
      EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

}  // namespace tempomesh::test
