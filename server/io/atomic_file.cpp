#include "server/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gran {

namespace {

std::runtime_error failure(const std::string& what, const std::filesystem::path& path, int err) {
  return std::runtime_error(what + " " + path.string() + ": " + std::strerror(err));
}

// Writes all of `bytes` (again after an interrupted or partial write);
// false with errno set when the system refuses.
bool write_all(int fd, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

void append_file_durably(const std::filesystem::path& path, std::uint64_t keep,
                         std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw failure("cannot open", path, errno);
  auto give_up = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    return failure(what, path, err);
  };
  // What a crash left past the counted length goes (and a shorter file is
  // the caller's to have checked: it counted from what it read).
  if (::ftruncate(fd, static_cast<off_t>(keep)) != 0) throw give_up("cannot truncate");
  if (::lseek(fd, static_cast<off_t>(keep), SEEK_SET) < 0) throw give_up("cannot seek in");
  if (!write_all(fd, bytes)) throw give_up("cannot write");
  if (::fsync(fd) != 0) throw give_up("cannot flush");
  if (::close(fd) != 0) throw failure("cannot close", path, errno);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view text) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw failure("cannot create", tmp, errno);
  auto give_up = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    return failure(what, tmp, err);
  };
  if (!write_all(fd, text)) throw give_up("cannot write");
  if (::fsync(fd) != 0) throw give_up("cannot flush");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw failure("cannot close", tmp, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw failure("cannot rename over", path, err);
  }
  // The rename is durable once the directory is on the disk too.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

bool writable(const std::filesystem::path& dir) {
  const std::filesystem::path probe = dir / ".granserve-probe";
  std::error_code made;
  std::filesystem::create_directories(dir, made);  // as a save would
  try {
    write_file_atomically(probe, "probe\n");
  } catch (const std::exception&) {
    return false;
  }
  std::error_code ec;
  std::filesystem::remove(probe, ec);
  return true;
}

}  // namespace gran
