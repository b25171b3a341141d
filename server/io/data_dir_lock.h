// One server per data dir: an exclusive lock (flock) on DIR/granserve.lock,
// held for the life of the process (of this object), with the holder's pid
// written in the file so that a second server can say who holds it. Two
// servers on one --data-dir would both hand out s2 and overwrite each
// other's files.
#pragma once

#include <string>

namespace gran {

class DataDirLock {
 public:
  /// Creates DIR if needed and takes the lock. When another process (or
  /// another DataDirLock) holds it, waits up to `wait_seconds` for it (a
  /// server stopped by SIGTERM still saves; a restart script starts the
  /// next one at once), saying so on stderr, then throws std::runtime_error
  /// naming the dir and the holder's pid; also when the lock file cannot be
  /// made.
  explicit DataDirLock(const std::string& dir, double wait_seconds = 0.0);
  /// Releases the lock (the file stays, holding the last pid).
  ~DataDirLock();
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace gran
