// Durable file writes: temporary file, fsync, rename, so a crash or a full disk never
// leaves a half-written file in place of a good one.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace cimarl {

// Writes `bytes` to `path` atomically; throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::string& path, const std::string& bytes);
// The same, for a file that is the concatenation of `pieces` (written in order, no copy).
void write_file_atomic(const std::string& path, const std::vector<std::string_view>& pieces);

// Reads a whole file; throws std::runtime_error naming the path on failure.
std::string read_file(const std::string& path);

// Creates a directory and its parents; throws on failure.
void make_dirs(const std::string& path);

}  // namespace cimarl
