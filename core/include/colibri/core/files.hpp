// File helpers: atomic replacement of an output file and SHA-256 of an input file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>
#include <string_view>

namespace colibri {

/// Writes `contents` to `path` atomically: a temporary file in the same directory, flushed and
/// renamed over the target, so an interrupted run leaves the previous file intact.
/// Throws InputError when the directory cannot be written.
void write_file_atomic(const std::filesystem::path& path, std::string_view contents);

/// Lower-case hex SHA-256 of a file's bytes (OpenSSL's EVP interface). Throws InputError if the
/// file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

/// A whole file's bytes (captures, packets). Throws InputError naming the file when it cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path);

/// Whether a path's extension is `ext` (".mat", ".bag"), whatever its case: how an import tells
/// the file it was given.
bool has_extension(const std::filesystem::path& path, std::string_view ext);

/// Lower-case hex SHA-256 of a byte string.
std::string sha256_bytes(std::string_view bytes);

/// UTC time now as ISO 8601 (e.g. 2026-12-13T05:43:53Z), for the `meta` section.
std::string utc_timestamp_now();  // ISO 8601 UTC; honours SOURCE_DATE_EPOCH

/// Shortest decimal text that reads back to exactly `v` (std::to_chars), e.g. 0.1 -> "0.1".
std::string format_double(double v);

/// v with exactly `digits` decimals ("%.*f"), for tables people read.
std::string format_fixed(double v, int digits);

}  // namespace colibri
