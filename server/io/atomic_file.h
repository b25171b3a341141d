// Writing a file so that a crash, a full disk or a failed write never leaves
// a half-written file in its place: the text goes to PATH.tmp, is flushed to
// the disk (fsync), renamed over PATH, and the directory is fsynced so the
// rename itself survives a power cut. On any failure PATH keeps its old
// contents, PATH.tmp is removed, and the caller is told why.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>

namespace gran {

/// Replaces `path` by `text` atomically (see above). Throws
/// std::runtime_error naming the path and the system's reason.
void write_file_atomically(const std::filesystem::path& path, std::string_view text);

/// Keeps the first `keep` bytes of `path` (made if missing), appends
/// `bytes` after them and syncs the file to the disk: an append-only file
/// whose readers trust only the length a later document records, so a
/// crash mid-append costs nothing that was counted. Throws
/// std::runtime_error naming the path and the system's reason.
void append_file_durably(const std::filesystem::path& path, std::uint64_t keep,
                         std::string_view bytes);

/// Whether `dir` (made if missing) takes an atomic write now (a probe file
/// written and removed); never throws. Tells a data dir that failed when it recovers.
bool writable(const std::filesystem::path& dir);

}  // namespace gran
