// A small MCAP writer (issue 15; the format of the MCAP specification, major version 0): no MCAP
// library for C++ is packaged in Debian, and the format is short.
//
// The file it writes, all integers little-endian:
//
//   <magic> Header
//   [Chunk Message-Index...]...     Schema and Channel records go into the chunk open when they
//   [Metadata] [Attachment]         are added; a chunk closes once its records reach chunk_size
//   ...                             (uncompressed), or before a Metadata or Attachment record,
//   DataEnd                         which never go inside a chunk. Each chunk is followed by one
//   Schema... Channel... Statistics Message Index per channel it has messages of.
//   ChunkIndex... AttachmentIndex... MetadataIndex...        <- the summary, grouped by opcode
//   SummaryOffset...                                         <- one per group
//   Footer <magic>
//
// Every CRC is filled in: each chunk's uncompressed_crc, each attachment's crc, the data section
// CRC of DataEnd and the footer's summary CRC. Chunks are zstd-compressed (libzstd) or stored.
//
// Crash safety as for other results (io/atomic_file.hpp): the file is written under a temporary
// name beside the target (".NAME.tmp-XXXXXX") and renamed to it by close(), after an fsync. Each
// chunk reaches the file as it closes, so a recording cut short (a kill, a power loss) leaves a
// temporary that a streaming reader reads up to its last whole chunk.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace auvtune::io::mcap {

enum class Compression { kNone, kZstd };
// "none" or "zstd"; empty for anything else.
std::optional<Compression> parse_compression(std::string_view name);
const char* to_string(Compression c);  // "none", "zstd"

// CRC-32 (IEEE 802.3, reflected, as zlib and MCAP): crc32(b, crc32(a)) == crc32(a + b).
// Folded with the carry-less multiply where the CPU has one (x86-64 PCLMULQDQ), else by tables.
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);
// The same by the tables alone (for the tests, which check one against the other).
std::uint32_t crc32_tables(std::string_view bytes, std::uint32_t crc = 0);

using KeyValues = std::vector<std::pair<std::string, std::string>>;

struct WriterOptions {
  Compression compression = Compression::kZstd;
  std::size_t chunk_size = 1 << 20;  // uncompressed bytes of records per chunk, about
  int zstd_level = 1;                // libzstd's fastest level that still shrinks JSON ~10x
  // log2 of the entries of zstd's match-finding hash table; 0: the level's own (2^14 at level 1
  // for 1 MB chunks). 2^11 entries (8 KiB) stay in the L1 cache, and the recordings' JSON, a
  // few hundred keys repeated, still finds its matches there: on the paper run's records 25 %
  // less time than 2^14 and 8 % fewer bytes (bench/mcap_bench.py, README).
  int zstd_hash_log = 11;
  std::string profile;              // the Header's profile ("": none of the well-known ones)
  std::string library = "auvtune";  // the Header's library
};

class Writer {
 public:
  // Creates the temporary file beside `path` and writes the magic and the Header. Throws
  // std::runtime_error (a std::system_error naming the path) if it cannot.
  explicit Writer(std::filesystem::path path, WriterOptions options = {});
  // Without a close() (an exception, an abandoned run): the temporary file is removed.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids count from 1 in the order of the calls. Throws std::length_error past 65535.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding, const KeyValues& metadata = {});
  // A message; its sequence number is the count of earlier messages on the channel. Throws
  // std::invalid_argument for a channel id that add_channel did not return.
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
             std::string_view data);
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::string_view data) {
    write(channel_id, log_time, log_time, data);
  }
  void add_metadata(std::string_view name, const KeyValues& metadata);
  void add_attachment(std::string_view name, std::string_view media_type, std::string_view data,
                      std::uint64_t log_time, std::uint64_t create_time = 0);

  // Closes the last chunk, writes DataEnd, the summary, the summary offsets and the footer,
  // fsyncs and renames the file into place. Throws std::runtime_error; the temporary file is
  // removed then. Nothing may be written after it.
  void close();

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temporary_path() const { return tmp_; }
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t bytes_written() const { return offset_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length, compressed_size, uncompressed_size;
  };
  struct AttachmentIndex {
    std::uint64_t offset, length, log_time, create_time, data_size;
    std::string name, media_type;
  };
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };

  void append_file(std::string_view bytes);  // buffered; counts offset_ and the data CRC
  void flush_file();
  void close_chunk();
  void check_open() const;

  std::filesystem::path path_, tmp_;
  WriterOptions options_;
  int fd_ = -1;
  void* zstd_ = nullptr;  // ZSTD_CCtx*
  std::string file_buf_;
  std::uint64_t offset_ = 0;    // bytes of the file so far (written and buffered)
  std::uint32_t data_crc_ = 0;  // of every byte so far, for DataEnd
  bool closed_ = false;

  // The open chunk: its records, and per channel (log_time, offset in the records).
  std::string chunk_;
  std::string compressed_;
  // Per channel id - 1; the ids with messages in this chunk, in the order first seen.
  std::vector<std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;
  std::vector<std::uint16_t> chunk_channels_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;

  // Summary material.
  std::vector<std::string> schema_records_, channel_records_;  // whole records, as written
  std::vector<std::uint32_t> channel_sequence_;                // next sequence, per channel id - 1
  std::vector<std::uint64_t> channel_counts_;
  std::vector<ChunkIndex> chunks_;
  std::vector<AttachmentIndex> attachments_;
  std::vector<MetadataIndex> metadata_;
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
};

}  // namespace auvtune::io::mcap
