// platform/atomic_file.hpp: replace a file so that a reader (or a restart after a crash, a
// SIGKILL or a power cut) finds the old contents or the new ones, never a part.
//
// write_file_atomically(path, ...): writes "<path>.tmp" in the same folder, fsync()s it, renames
// it over `path` (atomic on one POSIX file system) and fsync()s the folder so the rename itself
// is durable. On any failure the temporary file is removed and `path` is left as it was.
// A process killed mid-write leaves at most "<path>.tmp" (the next write replaces it), never a
// truncated `path`. One writer per path at a time (the caller serialises).
#pragma once

#include <cstddef>
#include <string>

#include "hal/status.hpp"

namespace poleslam::platform {

/// @return kOk; kInvalidArgument (empty path, null data with len > 0); kIoError with *err
///         (if not null) the errno of the failing call and *what (if not null) naming it.
hal::Status write_file_atomically(const std::string& path, const void* data, size_t len,
                                  int* err = nullptr, const char** what = nullptr);

/// Reads a whole regular file of at most max_bytes. @return kOk; kDisconnected when it does not
/// exist; kOverflow when it is larger; kIoError (errno in *err) otherwise.
hal::Status read_file(const std::string& path, size_t max_bytes, std::string* out,
                      int* err = nullptr);

}  // namespace poleslam::platform
