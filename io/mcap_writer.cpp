#include "io/mcap_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "io/atomic_file.hpp"

namespace auvtune::io::mcap {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Slicing-by-16 tables of the reflected polynomial 0xEDB88320 (16 KiB: in the L1 cache), for
// hosts without a carry-less multiply and for the tails the folding below leaves.
using CrcTables = std::array<std::array<std::uint32_t, 256>, 16>;
constexpr CrcTables make_crc_tables() {
  CrcTables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (int s = 1; s < 16; ++s)
    for (std::uint32_t i = 0; i < 256; ++i)
      t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
  return t;
}
constexpr CrcTables kCrc = make_crc_tables();

// Four bytes as a little-endian word, whatever the host.
inline std::uint32_t le32(const unsigned char* p) {
  return p[0] | p[1] << 8 | p[2] << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

// The CRC register (no pre- or post-inversion) advanced over n bytes by the tables.
std::uint32_t crc_tables(std::uint32_t c, const unsigned char* p, size_t n) {
  const auto& T = kCrc;
  while (n >= 16) {
    const std::uint32_t a = c ^ le32(p), b = le32(p + 4), d = le32(p + 8), e = le32(p + 12);
    c = T[15][a & 0xFF] ^ T[14][(a >> 8) & 0xFF] ^ T[13][(a >> 16) & 0xFF] ^ T[12][a >> 24] ^
        T[11][b & 0xFF] ^ T[10][(b >> 8) & 0xFF] ^ T[9][(b >> 16) & 0xFF] ^ T[8][b >> 24] ^
        T[7][d & 0xFF] ^ T[6][(d >> 8) & 0xFF] ^ T[5][(d >> 16) & 0xFF] ^ T[4][d >> 24] ^
        T[3][e & 0xFF] ^ T[2][(e >> 8) & 0xFF] ^ T[1][(e >> 16) & 0xFF] ^ T[0][e >> 24];
    p += 16;
    n -= 16;
  }
  while (n--) c = T[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return c;
}

#if defined(__x86_64__)
// x^n mod P in the reflected form of the CRC register (bit i is the coefficient of x^(31-i)):
// x^0 is bit 31, and a multiplication by x is the register's shift right, reducing x^32 to
// 0xEDB88320 (P without its x^32 term).
constexpr std::uint64_t x_pow_mod_p(int n) {
  std::uint32_t r = 0x80000000u;
  for (int i = 0; i < n; ++i) r = (r & 1u) ? (r >> 1) ^ 0xEDB88320u : r >> 1;
  return r;
}

// Folding with the carry-less multiply (PCLMULQDQ), ~4x the tables' speed (the paper run's 84 MB
// of records: 0.008 s against 0.030 s), whose CRC was 10 % of the recording's time.
//
// Sixteen bytes loaded little-endian are the polynomial whose bit j is the coefficient of
// x^(127-j) (the message's first bit is its highest power): the low 64 bits are H x^64 and the
// high ones L, H and L in the 64-bit reflected form. A block D bits before the end of another
// counts as itself times x^D, and H x^(64+D) + L x^D mod P has at most 95 bits, which are XORed
// into the later block in place of the earlier one; the CRC of what is left equals the CRC of
// what was folded (the CRC only depends on the message mod P). The carry-less product of a
// 64-bit reflected H and a 32-bit reflected constant comes out with bit m the coefficient of
// x^(94-m), 33 powers below the block's x^(127-m): hence the constants x^(64+D-33) and x^(D-33).
struct FoldConstants {
  std::uint64_t high_part, low_part;  // for H (low qword) and L (high qword)
};
constexpr FoldConstants fold_by(int d_bits) {
  return {x_pow_mod_p(64 + d_bits - 33), x_pow_mod_p(d_bits - 33)};
}
constexpr FoldConstants kFold512 = fold_by(512);  // four 16-byte lanes at once
constexpr FoldConstants kFold128 = fold_by(128);  // one lane into the next

__attribute__((target("pclmul,sse2"))) inline __m128i fold(__m128i x, __m128i k) {
  return _mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11));
}

__attribute__((target("pclmul,sse2"))) std::uint32_t crc_clmul(std::uint32_t c,
                                                               const unsigned char* p, size_t n) {
  auto load = [](const unsigned char* q) {
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(q));
  };
  const __m128i k512 = _mm_set_epi64x(static_cast<long long>(kFold512.low_part),
                                      static_cast<long long>(kFold512.high_part));
  const __m128i k128 = _mm_set_epi64x(static_cast<long long>(kFold128.low_part),
                                      static_cast<long long>(kFold128.high_part));
  // The register's start value is the same as XORing it into the first four bytes.
  __m128i x0 = _mm_xor_si128(load(p), _mm_cvtsi32_si128(static_cast<int>(c)));
  __m128i x1 = load(p + 16), x2 = load(p + 32), x3 = load(p + 48);
  p += 64;
  n -= 64;
  for (; n >= 64; p += 64, n -= 64) {
    x0 = _mm_xor_si128(fold(x0, k512), load(p));
    x1 = _mm_xor_si128(fold(x1, k512), load(p + 16));
    x2 = _mm_xor_si128(fold(x2, k512), load(p + 32));
    x3 = _mm_xor_si128(fold(x3, k512), load(p + 48));
  }
  x1 = _mm_xor_si128(fold(x0, k128), x1);
  x2 = _mm_xor_si128(fold(x1, k128), x2);
  x3 = _mm_xor_si128(fold(x2, k128), x3);
  for (; n >= 16; p += 16, n -= 16) x3 = _mm_xor_si128(fold(x3, k128), load(p));
  // The last 16 bytes stand for everything folded: the tables finish from a zero register.
  alignas(16) unsigned char last[16];
  _mm_store_si128(reinterpret_cast<__m128i*>(last), x3);
  return crc_tables(crc_tables(0, last, 16), p, n);
}

bool has_clmul() {
  static const bool yes = [] {
    __builtin_cpu_init();  // (a static initialiser may run before libgcc's own)
    return __builtin_cpu_supports("pclmul") != 0;
  }();
  return yes;
}
#endif

// Little-endian fields appended to a record under construction.
void u8(std::string& s, std::uint8_t v) { s.push_back(static_cast<char>(v)); }
void u16(std::string& s, std::uint16_t v) {
  char b[2] = {static_cast<char>(v), static_cast<char>(v >> 8)};
  s.append(b, 2);
}
void u32(std::string& s, std::uint32_t v) {
  char b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<char>(v >> (8 * i));
  s.append(b, 4);
}
void u64(std::string& s, std::uint64_t v) {
  char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<char>(v >> (8 * i));
  s.append(b, 8);
}
void str(std::string& s, std::string_view v) {
  if (v.size() > 0xFFFFFFFFu) throw std::length_error("MCAP string over 4 GiB");
  u32(s, static_cast<std::uint32_t>(v.size()));
  s.append(v);
}
void key_values(std::string& s, const KeyValues& kv) {
  std::string body;
  for (const auto& [k, v] : kv) {
    str(body, k);
    str(body, v);
  }
  str(s, body);  // a map is its byte length, then the entries
}
// Starts a record: opcode and a length placeholder; end_record fills the length in.
size_t begin_record(std::string& s, Op op) {
  u8(s, op);
  const size_t at = s.size();
  u64(s, 0);
  return at;
}
void end_record(std::string& s, size_t at) {
  const std::uint64_t n = s.size() - at - 8;
  for (int i = 0; i < 8; ++i) s[at + i] = static_cast<char>(n >> (8 * i));
}

// A compression context with the options' level and hash table size. Throws
// std::invalid_argument for a value libzstd refuses (naming it), std::bad_alloc.
ZSTD_CCtx* make_zstd(const WriterOptions& o) {
  ZSTD_CCtx* z = ZSTD_createCCtx();
  if (!z) throw std::bad_alloc();
  auto set = [z](ZSTD_cParameter param, int value, const char* name) {
    const size_t rc = ZSTD_CCtx_setParameter(z, param, value);
    if (ZSTD_isError(rc)) {
      ZSTD_freeCCtx(z);
      throw std::invalid_argument(std::string("MCAP writer: zstd ") + name + " " +
                                  std::to_string(value) + ": " + ZSTD_getErrorName(rc));
    }
  };
  set(ZSTD_c_compressionLevel, o.zstd_level, "level");
  if (o.zstd_hash_log != 0) set(ZSTD_c_hashLog, o.zstd_hash_log, "hash_log");
  return z;
}

[[noreturn]] void fail(const std::string& what, const fs::path& path, int err) {
  throw std::system_error(err, std::generic_category(), what + " " + path.string());
}

}  // namespace

std::optional<Compression> parse_compression(std::string_view name) {
  if (name == "zstd") return Compression::kZstd;
  if (name == "none") return Compression::kNone;
  return std::nullopt;
}

const char* to_string(Compression c) { return c == Compression::kZstd ? "zstd" : "none"; }

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
#if defined(__x86_64__)
  if (bytes.size() >= 64 && has_clmul()) return ~crc_clmul(~crc, p, bytes.size());
#endif
  return ~crc_tables(~crc, p, bytes.size());
}

std::uint32_t crc32_tables(std::string_view bytes, std::uint32_t crc) {
  return ~crc_tables(~crc, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
}

Writer::Writer(fs::path path, WriterOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  const fs::path dir = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
  std::string leaf = ".";
  leaf += path_.filename().string();
  leaf += ".tmp-XXXXXX";
  std::string name = (dir / leaf).string();
  fd_ = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd_ < 0) fail("cannot create a temporary file for", path_, errno);
  tmp_ = name;
  // mkstemp makes 0600; the recordings are read like the CSV beside them.
  if (::fchmod(fd_, 0644) != 0) {
    const int err = errno;
    ::close(fd_);
    ::unlink(tmp_.c_str());
    fail("cannot chmod", tmp_, err);
  }
  if (options_.compression == Compression::kZstd) {
    try {
      zstd_ = make_zstd(options_);
    } catch (...) {  // (no destructor runs for a constructor that throws)
      ::close(fd_);
      ::unlink(tmp_.c_str());
      throw;
    }
  }
  file_buf_.reserve(1 << 20);
  chunk_.reserve(options_.chunk_size + (64 << 10));
  append_file({kMagic, sizeof kMagic});
  std::string rec;
  const size_t at = begin_record(rec, kHeader);
  str(rec, options_.profile);
  str(rec, options_.library);
  end_record(rec, at);
  append_file(rec);
}

Writer::~Writer() {
  if (zstd_) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
  if (fd_ >= 0) ::close(fd_);
  if (!closed_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void Writer::check_open() const {
  if (closed_) throw std::logic_error("MCAP writer used after close: " + path_.string());
}

void Writer::append_file(std::string_view bytes) {
  data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
  file_buf_.append(bytes);
  if (file_buf_.size() >= (1u << 20)) flush_file();
}

void Writer::flush_file() {
  const char* p = file_buf_.data();
  size_t left = file_buf_.size();
  const std::uint64_t start = offset_ - left;  // where these bytes go in the file
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", tmp_, errno);
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // Starts their writeback now, without waiting for it: close()'s fsync, on the caller's thread
  // at the end of a run, then has only the last chunk to wait for (it took 17 to 42 ms for the
  // paper run's 11 MB at once on this machine). Best effort: an error here is fsync's to report.
  if (!file_buf_.empty())  // (a length of 0 would mean "to the end of the file")
    ::sync_file_range(fd_, static_cast<off_t>(start), static_cast<off_t>(file_buf_.size()),
                      SYNC_FILE_RANGE_WRITE);
  file_buf_.clear();
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::string_view data) {
  check_open();
  if (schema_records_.size() >= 0xFFFF) throw std::length_error("more than 65535 MCAP schemas");
  const auto id = static_cast<std::uint16_t>(schema_records_.size() + 1);
  std::string rec;
  const size_t at = begin_record(rec, kSchema);
  u16(rec, id);
  str(rec, name);
  str(rec, encoding);
  str(rec, data);  // uint32 length-prefixed bytes
  end_record(rec, at);
  chunk_.append(rec);
  schema_records_.push_back(std::move(rec));
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, std::string_view topic,
                                  std::string_view message_encoding, const KeyValues& metadata) {
  check_open();
  if (schema_id > schema_records_.size())
    throw std::invalid_argument("MCAP channel " + std::string(topic) + ": no schema " +
                                std::to_string(schema_id));
  if (channel_records_.size() >= 0xFFFF) throw std::length_error("more than 65535 MCAP channels");
  const auto id = static_cast<std::uint16_t>(channel_records_.size() + 1);
  std::string rec;
  const size_t at = begin_record(rec, kChannel);
  u16(rec, id);
  u16(rec, schema_id);
  str(rec, topic);
  str(rec, message_encoding);
  key_values(rec, metadata);
  end_record(rec, at);
  chunk_.append(rec);
  channel_records_.push_back(std::move(rec));
  channel_sequence_.push_back(0);
  channel_counts_.push_back(0);
  chunk_messages_.emplace_back();
  return id;
}

void Writer::write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                   std::string_view data) {
  check_open();
  if (channel_id == 0 || channel_id > channel_records_.size())
    throw std::invalid_argument("MCAP message on unknown channel " + std::to_string(channel_id));
  auto& index = chunk_messages_[channel_id - 1];
  if (index.empty()) chunk_channels_.push_back(channel_id);
  index.emplace_back(log_time, chunk_.size());
  // opcode, length, channel_id, sequence, log_time, publish_time, data: the fixed fields put
  // together here and appended at once (the recordings write ~250,000 messages a paper run).
  char head[1 + 8 + 2 + 4 + 8 + 8];
  char* p = head;
  auto put = [&p](std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) *p++ = static_cast<char>(v >> (8 * i));
  };
  put(kMessage, 1);
  put(2 + 4 + 8 + 8 + data.size(), 8);
  put(channel_id, 2);
  put(channel_sequence_[channel_id - 1]++, 4);
  put(log_time, 8);
  put(publish_time, 8);
  chunk_.append(head, sizeof head);
  chunk_.append(data);
  ++channel_counts_[channel_id - 1];
  if (!chunk_has_messages_) {
    chunk_start_ = chunk_end_ = log_time;
    chunk_has_messages_ = true;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time);
    chunk_end_ = std::max(chunk_end_, log_time);
  }
  if (message_count_++ == 0) {
    first_time_ = last_time_ = log_time;
  } else {
    first_time_ = std::min(first_time_, log_time);
    last_time_ = std::max(last_time_, log_time);
  }
  if (chunk_.size() >= options_.chunk_size) close_chunk();
}

void Writer::close_chunk() {
  if (chunk_.empty()) return;
  const std::uint32_t crc = crc32(chunk_);
  std::string_view records = chunk_;
  const char* compression = "";
  if (options_.compression == Compression::kZstd) {
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n = ZSTD_compress2(static_cast<ZSTD_CCtx*>(zstd_), compressed_.data(),
                                    compressed_.size(), chunk_.data(), chunk_.size());
    if (ZSTD_isError(n))
      throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n) + " for " +
                               path_.string());
    records = std::string_view(compressed_.data(), n);
    compression = "zstd";
  }
  ChunkIndex ix{};
  ix.start_time = chunk_has_messages_ ? chunk_start_ : 0;
  ix.end_time = chunk_has_messages_ ? chunk_end_ : 0;
  ix.offset = offset_;
  ix.compressed_size = records.size();
  ix.uncompressed_size = chunk_.size();

  std::string head;
  const std::uint64_t content = 8 + 8 + 8 + 4 + 4 + std::strlen(compression) + 8 + records.size();
  u8(head, kChunk);
  u64(head, content);
  u64(head, ix.start_time);
  u64(head, ix.end_time);
  u64(head, chunk_.size());
  u32(head, crc);
  str(head, compression);
  u64(head, records.size());
  append_file(head);
  append_file(records);
  ix.length = offset_ - ix.offset;

  // A Message Index per channel with messages here, in channel order.
  const std::uint64_t index_start = offset_;
  std::string rec;
  std::sort(chunk_channels_.begin(), chunk_channels_.end());
  for (const std::uint16_t channel : chunk_channels_) {
    std::vector<std::pair<std::uint64_t, std::uint64_t>>& entries = chunk_messages_[channel - 1];
    rec.clear();
    const size_t at = begin_record(rec, kMessageIndex);
    u16(rec, channel);
    u32(rec, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      u64(rec, t);
      u64(rec, off);
    }
    end_record(rec, at);
    ix.message_index_offsets.emplace_back(channel, offset_);
    append_file(rec);
    entries.clear();  // (keeps its capacity for the next chunk)
  }
  chunk_channels_.clear();
  ix.message_index_length = offset_ - index_start;
  chunks_.push_back(std::move(ix));

  chunk_.clear();
  chunk_has_messages_ = false;
  // The whole chunk reaches the file now: a recording cut short keeps every closed chunk.
  flush_file();
}

void Writer::add_metadata(std::string_view name, const KeyValues& metadata) {
  check_open();
  close_chunk();
  std::string rec;
  const size_t at = begin_record(rec, kMetadata);
  str(rec, name);
  key_values(rec, metadata);
  end_record(rec, at);
  metadata_.push_back({offset_, rec.size(), std::string(name)});
  append_file(rec);
}

void Writer::add_attachment(std::string_view name, std::string_view media_type,
                            std::string_view data, std::uint64_t log_time,
                            std::uint64_t create_time) {
  check_open();
  close_chunk();
  std::string rec;
  const size_t at = begin_record(rec, kAttachment);
  u64(rec, log_time);
  u64(rec, create_time);
  str(rec, name);
  str(rec, media_type);
  u64(rec, data.size());  // uint64 length-prefixed bytes
  rec.append(data);
  // The CRC of the fields before it: the record's content, without opcode and length.
  u32(rec, crc32(std::string_view(rec).substr(at + 8)));
  end_record(rec, at);
  attachments_.push_back({offset_, rec.size(), log_time, create_time, data.size(),
                          std::string(name), std::string(media_type)});
  append_file(rec);
}

void Writer::close() {
  check_open();
  try {
    close_chunk();
    std::string rec;
    u8(rec, kDataEnd);
    u64(rec, 4);
    u32(rec, data_crc_);  // of every byte before this record
    append_file(rec);

    // The summary, grouped by opcode; then one Summary Offset per group; then the footer. Its
    // CRC covers the summary through the footer's summary_offset_start field.
    const std::uint64_t summary_start = offset_;
    std::string tail;
    struct Group {
      Op op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](Op op, auto&& write_records) {
      const std::uint64_t start = summary_start + tail.size();
      write_records();
      const std::uint64_t length = summary_start + tail.size() - start;
      if (length > 0) groups.push_back({op, start, length});
    };
    group(kSchema, [&] {
      for (const auto& r : schema_records_) tail += r;
    });
    group(kChannel, [&] {
      for (const auto& r : channel_records_) tail += r;
    });
    group(kStatistics, [&] {
      const size_t at = begin_record(tail, kStatistics);
      u64(tail, message_count_);
      u16(tail, static_cast<std::uint16_t>(schema_records_.size()));
      u32(tail, static_cast<std::uint32_t>(channel_records_.size()));
      u32(tail, static_cast<std::uint32_t>(attachments_.size()));
      u32(tail, static_cast<std::uint32_t>(metadata_.size()));
      u32(tail, static_cast<std::uint32_t>(chunks_.size()));
      u64(tail, message_count_ ? first_time_ : 0);
      u64(tail, message_count_ ? last_time_ : 0);
      u32(tail, static_cast<std::uint32_t>(channel_counts_.size() * 10));
      for (size_t i = 0; i < channel_counts_.size(); ++i) {
        u16(tail, static_cast<std::uint16_t>(i + 1));
        u64(tail, channel_counts_[i]);
      }
      end_record(tail, at);
    });
    group(kChunkIndex, [&] {
      for (const ChunkIndex& c : chunks_) {
        const size_t at = begin_record(tail, kChunkIndex);
        u64(tail, c.start_time);
        u64(tail, c.end_time);
        u64(tail, c.offset);
        u64(tail, c.length);
        u32(tail, static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
        for (const auto& [channel, off] : c.message_index_offsets) {
          u16(tail, channel);
          u64(tail, off);
        }
        u64(tail, c.message_index_length);
        str(tail, options_.compression == Compression::kZstd ? "zstd" : "");
        u64(tail, c.compressed_size);
        u64(tail, c.uncompressed_size);
        end_record(tail, at);
      }
    });
    group(kAttachmentIndex, [&] {
      for (const AttachmentIndex& a : attachments_) {
        const size_t at = begin_record(tail, kAttachmentIndex);
        u64(tail, a.offset);
        u64(tail, a.length);
        u64(tail, a.log_time);
        u64(tail, a.create_time);
        u64(tail, a.data_size);
        str(tail, a.name);
        str(tail, a.media_type);
        end_record(tail, at);
      }
    });
    group(kMetadataIndex, [&] {
      for (const MetadataIndex& m : metadata_) {
        const size_t at = begin_record(tail, kMetadataIndex);
        u64(tail, m.offset);
        u64(tail, m.length);
        str(tail, m.name);
        end_record(tail, at);
      }
    });
    const std::uint64_t summary_offset_start = summary_start + tail.size();
    for (const Group& g : groups) {
      const size_t at = begin_record(tail, kSummaryOffset);
      u8(tail, g.op);
      u64(tail, g.start);
      u64(tail, g.length);
      end_record(tail, at);
    }
    u8(tail, kFooter);
    u64(tail, 8 + 8 + 4);
    u64(tail, summary_start);
    u64(tail, summary_offset_start);
    u32(tail, crc32(tail));
    tail.append(kMagic, sizeof kMagic);
    append_file(tail);
    flush_file();

    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail("cannot close", tmp_, errno);
    rename_atomic(tmp_, path_);  // fsync, rename, fsync of the folder
    closed_ = true;
  } catch (...) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    ::unlink(tmp_.c_str());
    closed_ = true;  // the temporary is gone; nothing more can be written
    throw;
  }
}

}  // namespace auvtune::io::mcap
