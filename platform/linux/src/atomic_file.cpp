#include "platform/atomic_file.hpp"

#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "platform/unique_fd.hpp"

namespace poleslam::platform {

using hal::Status;

namespace {

Status fail(int e, const char* call, int* err, const char** what) {
  if (err != nullptr) *err = e;
  if (what != nullptr) *what = call;
  return Status::kIoError;
}

std::string parent_dir(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

Status write_file_atomically(const std::string& path, const void* data, size_t len, int* err,
                             const char** what) {
  if (path.empty() || (data == nullptr && len > 0)) return Status::kInvalidArgument;
  const std::string tmp = path + ".tmp";
  UniqueFd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (!fd.valid()) return fail(errno, "open", err, what);
  const char* p = static_cast<const char*>(data);
  size_t left = len;
  while (left > 0) {
    const ssize_t n = ::write(fd.get(), p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      (void)::unlink(tmp.c_str());
      return fail(e, "write", err, what);
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // The data must be on disk before the rename makes it the file: otherwise a power cut after
  // the rename can leave an empty `path`.
  if (::fsync(fd.get()) != 0) {
    const int e = errno;
    (void)::unlink(tmp.c_str());
    return fail(e, "fsync", err, what);
  }
  if (::close(fd.release()) != 0) {
    const int e = errno;
    (void)::unlink(tmp.c_str());
    return fail(e, "close", err, what);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    (void)::unlink(tmp.c_str());
    return fail(e, "rename", err, what);
  }
  UniqueFd dir(::open(parent_dir(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!dir.valid()) return fail(errno, "open (folder)", err, what);
  // The new file is in place; a failing folder fsync only means the rename may not survive a
  // power cut yet: reported, the file is not touched.
  if (::fsync(dir.get()) != 0) return fail(errno, "fsync (folder)", err, what);
  return Status::kOk;
}

Status read_file(const std::string& path, size_t max_bytes, std::string* out, int* err) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) {
    if (err != nullptr) *err = errno;
    return errno == ENOENT ? Status::kDisconnected : Status::kIoError;
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return fail(errno, "fstat", err, nullptr);
  if (!S_ISREG(st.st_mode)) return fail(EINVAL, "fstat", err, nullptr);
  if (static_cast<uint64_t>(st.st_size) > max_bytes) return Status::kOverflow;
  out->clear();
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(errno, "read", err, nullptr);
    }
    if (n == 0) break;
    if (out->size() + static_cast<size_t>(n) > max_bytes) return Status::kOverflow;
    out->append(buf, static_cast<size_t>(n));
  }
  return Status::kOk;
}

}  // namespace poleslam::platform
