// Exceptions thrown by the pipeline. Messages are one line and name the input.
#pragma once

#include <stdexcept>
#include <string>

namespace tempomesh {

/// Base class of every error tempomesh reports to a user.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file could not be read or written, or its contents are malformed.
/// The message starts with the file's path (and line or element, if known).
class IoError : public Error {
 public:
  using Error::Error;
};

/// Encoded data is damaged or not what it claims to be (a .tmv stream, one of
/// its segments or frames). The message names the file (when known) and the
/// segment or frame at fault.
class DecodeError : public Error {
 public:
  using Error::Error;
};

/// A mesh breaks an invariant of `Mesh` (index out of range, NaN, empty...).
class MeshError : public Error {
 public:
  using Error::Error;
};

/// A value a caller chose is out of its range or malformed (an option's: a frame range, a
/// ladder, a format). The message names the option; the command line exits 2 on it, as on
/// its own parser's errors.
class UsageError : public Error {
 public:
  using Error::Error;
};

}  // namespace tempomesh
