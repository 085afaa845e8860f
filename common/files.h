// Durable file writes: temporary file, fsync, rename, so a crash or a full disk never
// leaves a half-written file in place of a good one. The temporary is created under a fresh
// random name with O_EXCL|O_NOFOLLOW, so a file or symbolic link planted beside the target
// (`<path>.tmp -> victim`) is never written through. Reads of outside input refuse what is
// not a regular file, and readers of a run folder refuse links that lead out of it.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cimarl {

// Writes `bytes` to `path` atomically, the file made with `mode` less the umask (under
// `--secure` the umask is 077: 0600); throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::string& path, const std::string& bytes, mode_t mode = 0644);
// The same, for a file that is the concatenation of `pieces` (written in order, no copy).
void write_file_atomic(const std::string& path, const std::vector<std::string_view>& pieces,
                       mode_t mode = 0644);

// Reads a whole regular file (a folder, FIFO or device is refused, never waited on);
// throws std::runtime_error naming the path on failure.
std::string read_file(const std::string& path);
// The same with a size limit, and an empty file refused too (configs: `what` names the
// kind of file in the message, e.g. "config file").
std::string read_file_limited(const std::string& path, size_t max_bytes, const std::string& what);

// Throws std::runtime_error when `path`, all its symbolic links followed, is not inside
// `folder`: readers of a run folder never follow a link planted there to a file elsewhere.
void require_inside(const std::string& folder, const std::string& path);

// Creates a directory and its parents; throws on failure.
void make_dirs(const std::string& path);

// Eight bytes from the kernel's random source (getrandom); throws if it fails.
uint64_t random_u64();

}  // namespace cimarl
