// Which tree this binary was built from, so that a run folder names the commit that trained
// it (cimarl experiment's results page reads <run>/trained_by.jsonl).
#pragma once

#include <string>

namespace cimarl {

// The full commit hash of the source checkout at build time; "unknown" outside git.
const char* build_commit();
// `git describe --always --dirty` at build time (a "-dirty" suffix: tracked files had
// uncommitted changes); "unknown" outside git.
const char* build_describe();

// Appends one JSON line to <run_dir>/trained_by.jsonl: {"commit", "describe", "command",
// "utc"}. One line per training invocation (a resumed run has one per binary that trained
// it). Throws std::runtime_error naming the file when it cannot be written.
void record_build(const std::string& run_dir, const std::string& command);

}  // namespace cimarl
