// Crash-safe file replacement for the data directory (issue 3, "Results persist"): a reader, or
// the server after a kill -9 or power loss, sees either the old file or the whole new one, never
// a torn one. The recipe is the usual POSIX one: write a temporary file in the same directory
// (rename is only atomic within one file system), fsync it, rename it over the target, fsync the
// directory so the rename itself is durable.
#pragma once

#include <filesystem>
#include <string_view>

#include "io/engine_types.hpp"

namespace auvtune::io {

// Replaces `path` with `content` atomically and durably. The temporary file is named
// ".<name>.tmp-XXXXXX" next to the target (unique, mkstemp) and given `perms` before any byte is
// written: 0644 by default like the CSVs beside it; pass owner_read | owner_write for a secret
// such as the token file, which is then never readable by others, not even briefly. Throws
// std::runtime_error naming the path and errno's text; on failure the temporary file is removed
// and the target is untouched.
void write_file_atomic(const std::filesystem::path& path, std::string_view content,
                       std::filesystem::perms perms = std::filesystem::perms::owner_read |
                                                      std::filesystem::perms::owner_write |
                                                      std::filesystem::perms::group_read |
                                                      std::filesystem::perms::others_read);

// fsync of a directory, which makes the creation, rename or removal of its entries durable.
// Throws std::runtime_error on failure.
void fsync_directory(const std::filesystem::path& dir);

// fsync of an already closed file (opens it read-only; on Linux fsync flushes the file, not the
// descriptor). Throws std::runtime_error on failure.
void fsync_file(const std::filesystem::path& path);

// For files streamed in place under a temporary name (the experiment CSV): fsyncs `from`,
// renames it to `to`, and fsyncs the parent directory (both, if they differ). Throws
// std::runtime_error on failure; `from` is left in place then, the caller decides.
void rename_atomic(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace auvtune::io
