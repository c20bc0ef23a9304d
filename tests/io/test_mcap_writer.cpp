// The MCAP writer (io/mcap_writer.hpp, issue 15) read back by a small parser of the
// specification's record layout written here: CRC-32 against its check value, the records'
// fields, chunks and their message indexes, the summary offsets pointing at their groups, the
// footer, every CRC, a file with no messages, and the temporary file's life. The third-party
// check (@mcap/core's readers) is tests/mcap/check_mcap.mjs.
#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <unistd.h>
#include <sstream>
#include <string>
#include <vector>

#include "io/config_json.hpp"
#include "io/mcap_recording.hpp"
#include "io/mcap_writer.hpp"
#include "runner.hpp"

namespace {

namespace fs = std::filesystem;
namespace mcap = auvtune::io::mcap;

const std::string kMagic("\x89MCAP0\r\n", 8);

// A folder of this process's own, removed when the binary exits.
const fs::path& ScratchDir() {
  static const struct Dir {
    fs::path p = fs::temp_directory_path() / ("auvtune_test_mcap_" + std::to_string(::getpid()));
    Dir() { fs::create_directories(p); }
    ~Dir() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } dir;
  return dir.p;
}
fs::path Scratch(const std::string& name) { return ScratchDir() / name; }

std::string ReadFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A cursor over little-endian fields.
struct Cursor {
  std::string_view s;
  size_t at = 0;
  template <class T>
  T get() {
    if (at + sizeof(T) > s.size()) throw std::out_of_range("past the end");
    T v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<unsigned char>(s[at + i])) << (8 * i);
    at += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    std::string v(s.substr(at, n));
    at += n;
    return v;
  }
  bool done() const { return at >= s.size(); }
};

struct Record {
  std::uint8_t op;
  std::uint64_t offset;  // of the opcode, in the file (or in the chunk's records)
  std::string content;
};

std::vector<Record> Records(std::string_view bytes, std::uint64_t base = 0) {
  std::vector<Record> v;
  Cursor c{bytes};
  while (!c.done()) {
    Record r;
    r.offset = base + c.at;
    r.op = c.get<std::uint8_t>();
    const auto n = c.get<std::uint64_t>();
    r.content = std::string(bytes.substr(c.at, n));
    c.at += n;
    v.push_back(std::move(r));
  }
  return v;
}

// The records between the magics, checked to be exactly that.
std::vector<Record> FileRecords(const std::string& file) {
  EXPECT_EQ(file.substr(0, 8), kMagic);
  EXPECT_EQ(file.substr(file.size() - 8), kMagic);
  return Records(std::string_view(file).substr(8, file.size() - 16), 8);
}

struct Chunk {
  std::uint64_t start, end, uncompressed_size;
  std::uint32_t crc;
  std::string compression, records;  // records decompressed
};

Chunk ParseChunk(const Record& r) {
  Cursor c{r.content};
  Chunk k;
  k.start = c.get<std::uint64_t>();
  k.end = c.get<std::uint64_t>();
  k.uncompressed_size = c.get<std::uint64_t>();
  k.crc = c.get<std::uint32_t>();
  k.compression = c.str();
  const auto n = c.get<std::uint64_t>();
  const std::string_view data = std::string_view(r.content).substr(c.at, n);
  EXPECT_EQ(c.at + n, r.content.size());
  if (k.compression == "zstd") {
    k.records.resize(k.uncompressed_size);
    const size_t got = ZSTD_decompress(k.records.data(), k.records.size(), data.data(), data.size());
    EXPECT_FALSE(ZSTD_isError(got));
    EXPECT_EQ(got, k.uncompressed_size);
  } else {
    EXPECT_EQ(k.compression, "");
    k.records = std::string(data);
  }
  return k;
}

TEST(McapWriter, Crc32CheckValueAndChaining) {
  EXPECT_EQ(mcap::crc32("123456789"), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(mcap::crc32(""), 0u);
  EXPECT_EQ(mcap::crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  // Chained over pieces of every length (the slicing-by-8 loop and its tail).
  const std::string text = "MCAP chunks are checked with the same CRC as zlib's crc32().";
  for (size_t cut = 0; cut <= text.size(); ++cut)
    EXPECT_EQ(mcap::crc32(text.substr(cut), mcap::crc32(text.substr(0, cut))), mcap::crc32(text));
}

// The folded CRC (carry-less multiply, on hosts that have it) against zlib's crc32 and the
// tables: every length to 1200 bytes (the four-lane loop, the single-lane loop, the tail and the
// short inputs below 64 bytes) at every alignment, from zero and from a running CRC, on seeded
// random bytes; then a megabyte in uneven pieces.
TEST(McapWriter, Crc32FoldedAgreesWithZlib) {
  std::mt19937 rng(15);
  std::string bytes(1200 + 16, '\0');
  for (char& b : bytes) b = static_cast<char>(rng());
  auto zlib = [](std::string_view v, std::uint32_t crc) {
    return static_cast<std::uint32_t>(
        ::crc32(crc, reinterpret_cast<const Bytef*>(v.data()), static_cast<uInt>(v.size())));
  };
  for (size_t offset = 0; offset < 16; ++offset) {
    for (size_t n = 0; n <= 1200; ++n) {
      const std::string_view v = std::string_view(bytes).substr(offset, n);
      const std::uint32_t start = n % 3 == 0 ? 0u : static_cast<std::uint32_t>(rng());
      const std::uint32_t want = zlib(v, start);
      ASSERT_EQ(mcap::crc32(v, start), want) << "offset " << offset << ", " << n << " bytes";
      ASSERT_EQ(mcap::crc32_tables(v, start), want) << "offset " << offset << ", " << n << " bytes";
    }
  }
  std::string big(1 << 20, '\0');
  for (char& b : big) b = static_cast<char>(rng() % 7 == 0 ? rng() : 'a' + rng() % 3);
  std::uint32_t crc = 0;
  for (size_t at = 0, piece = 1; at < big.size(); at += piece, piece = piece * 3 + 1)
    crc = mcap::crc32(std::string_view(big).substr(at, piece), crc);
  EXPECT_EQ(crc, zlib(big, 0));
  EXPECT_EQ(mcap::crc32(big), zlib(big, 0));
}

TEST(McapWriter, RecordsLayoutUncompressed) {
  const fs::path path = Scratch("layout.mcap");
  mcap::WriterOptions o;
  o.compression = mcap::Compression::kNone;
  o.library = "auvtune test";
  mcap::Writer w(path, o);
  const fs::path tmp = w.temporary_path();
  EXPECT_TRUE(fs::exists(tmp));
  EXPECT_FALSE(fs::exists(path)) << "nothing at the target before close";
  EXPECT_EQ(tmp.parent_path(), path.parent_path());
  const auto schema = w.add_schema("s.Schema", "jsonschema", R"({"type":"object"})");
  const auto a = w.add_channel(schema, "/a", "json", {{"k", "v"}});
  const auto b = w.add_channel(schema, "/b", "json");
  EXPECT_EQ(schema, 1);
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 2);
  w.write(a, 1000, R"({"x":1})");
  w.write(b, 2000, 1500, R"({"x":2})");
  w.write(a, 3000, R"({"x":3})");
  w.add_metadata("auvtune", {{"engine_version", "1.2.3"}});
  w.add_attachment("metrics.json", "application/json", "{}", 3000, 7);
  w.close();
  EXPECT_FALSE(fs::exists(tmp));
  const std::string file = ReadFile(path);
  const std::vector<Record> recs = FileRecords(file);

  // Header, Chunk, Message Index x2, Metadata, Attachment, DataEnd, summary..., Footer.
  ASSERT_GE(recs.size(), 8u);
  EXPECT_EQ(recs[0].op, 0x01);
  {
    Cursor c{recs[0].content};
    EXPECT_EQ(c.str(), "");
    EXPECT_EQ(c.str(), "auvtune test");
  }
  ASSERT_EQ(recs[1].op, 0x06);
  const Chunk chunk = ParseChunk(recs[1]);
  EXPECT_EQ(chunk.start, 1000u);
  EXPECT_EQ(chunk.end, 3000u);
  EXPECT_EQ(chunk.crc, mcap::crc32(chunk.records));
  const std::vector<Record> inner = Records(chunk.records);
  ASSERT_EQ(inner.size(), 6u);
  EXPECT_EQ(inner[0].op, 0x03);
  EXPECT_EQ(inner[1].op, 0x04);
  EXPECT_EQ(inner[2].op, 0x04);
  {
    Cursor c{inner[1].content};
    EXPECT_EQ(c.get<std::uint16_t>(), 1);
    EXPECT_EQ(c.get<std::uint16_t>(), 1);
    EXPECT_EQ(c.str(), "/a");
    EXPECT_EQ(c.str(), "json");
    Cursor m{c.str()};  // the metadata map: its bytes, then key, value
    EXPECT_EQ(m.str(), "k");
    EXPECT_EQ(m.str(), "v");
    EXPECT_TRUE(m.done());
  }
  {
    Cursor c{inner[4].content};  // the message on /b
    ASSERT_EQ(inner[4].op, 0x05);
    EXPECT_EQ(c.get<std::uint16_t>(), 2);
    EXPECT_EQ(c.get<std::uint32_t>(), 0u);  // its channel's first
    EXPECT_EQ(c.get<std::uint64_t>(), 2000u);
    EXPECT_EQ(c.get<std::uint64_t>(), 1500u);
    EXPECT_EQ(inner[4].content.substr(c.at), R"({"x":2})");
    Cursor d{inner[5].content};
    d.get<std::uint16_t>();
    EXPECT_EQ(d.get<std::uint32_t>(), 1u) << "the second on /a";
  }
  // Message indexes: one per channel, each entry pointing at that message in the records.
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  for (int i : {2, 3}) {
    ASSERT_EQ(recs[i].op, 0x07);
    Cursor c{recs[i].content};
    const auto channel = c.get<std::uint16_t>();
    index_offsets[channel] = recs[i].offset;
    const auto n = c.get<std::uint32_t>();
    EXPECT_EQ(n, channel == 1 ? 32u : 16u);
    for (std::uint32_t k = 0; k < n / 16; ++k) {
      const auto t = c.get<std::uint64_t>();
      const auto off = c.get<std::uint64_t>();
      const Record* hit = nullptr;
      for (const Record& r : inner) if (r.offset == off) hit = &r;
      ASSERT_NE(hit, nullptr) << "offset " << off;
      Cursor m{hit->content};
      EXPECT_EQ(m.get<std::uint16_t>(), channel);
      m.get<std::uint32_t>();
      EXPECT_EQ(m.get<std::uint64_t>(), t);
    }
  }
  EXPECT_EQ(recs[4].op, 0x0C);
  ASSERT_EQ(recs[5].op, 0x09);
  {
    const std::string& c = recs[5].content;
    Cursor k{c};
    EXPECT_EQ(k.get<std::uint64_t>(), 3000u);
    EXPECT_EQ(k.get<std::uint64_t>(), 7u);
    EXPECT_EQ(k.str(), "metrics.json");
    EXPECT_EQ(k.str(), "application/json");
    EXPECT_EQ(k.get<std::uint64_t>(), 2u);
    k.at += 2;
    EXPECT_EQ(k.get<std::uint32_t>(), mcap::crc32(std::string_view(c).substr(0, c.size() - 4)));
  }
  ASSERT_EQ(recs[6].op, 0x0F);
  {
    Cursor c{recs[6].content};
    EXPECT_EQ(c.get<std::uint32_t>(), mcap::crc32(std::string_view(file).substr(0, recs[6].offset)))
        << "DataEnd's CRC covers every byte before it";
  }

  // The footer, and the summary it points at.
  const Record& footer = recs.back();
  ASSERT_EQ(footer.op, 0x02);
  Cursor f{footer.content};
  const auto summary_start = f.get<std::uint64_t>();
  const auto summary_offset_start = f.get<std::uint64_t>();
  const auto summary_crc = f.get<std::uint32_t>();
  EXPECT_EQ(summary_start, recs[7].offset);
  EXPECT_EQ(summary_crc, mcap::crc32(std::string_view(file).substr(
                             summary_start, footer.offset + 1 + 8 + 16 - summary_start)));
  std::map<std::uint8_t, std::vector<const Record*>> by_op;
  std::vector<const Record*> offsets;
  for (const Record& r : recs) {
    if (r.offset < summary_start || r.op == 0x02) continue;
    if (r.offset >= summary_offset_start) {
      EXPECT_EQ(r.op, 0x0E);
      offsets.push_back(&r);
    } else {
      by_op[r.op].push_back(&r);
    }
  }
  // Grouped by opcode: schemas, channels, statistics, chunk, attachment and metadata indexes.
  EXPECT_EQ(by_op[0x03].size(), 1u);
  EXPECT_EQ(by_op[0x04].size(), 2u);
  EXPECT_EQ(by_op[0x0B].size(), 1u);
  EXPECT_EQ(by_op[0x08].size(), 1u);
  EXPECT_EQ(by_op[0x0A].size(), 1u);
  EXPECT_EQ(by_op[0x0D].size(), 1u);
  ASSERT_EQ(offsets.size(), by_op.size());
  for (const Record* so : offsets) {
    Cursor c{so->content};
    const auto op = c.get<std::uint8_t>();
    const auto start = c.get<std::uint64_t>();
    const auto length = c.get<std::uint64_t>();
    ASSERT_TRUE(by_op.count(op)) << int(op);
    const auto& group = by_op[op];
    EXPECT_EQ(start, group.front()->offset) << int(op);
    std::uint64_t total = 0;
    for (const Record* r : group) total += 9 + r->content.size();
    EXPECT_EQ(length, total) << int(op);
    // The group's records read from the offset alone.
    for (const Record& r : Records(std::string_view(file).substr(start, length), start))
      EXPECT_EQ(r.op, op);
  }
  // The summary's schema and channel records are the data section's, byte for byte.
  EXPECT_EQ(by_op[0x04][0]->content, inner[1].content);
  {
    Cursor s{by_op[0x0B][0]->content};
    EXPECT_EQ(s.get<std::uint64_t>(), 3u);   // messages
    EXPECT_EQ(s.get<std::uint16_t>(), 1u);   // schemas
    EXPECT_EQ(s.get<std::uint32_t>(), 2u);   // channels
    EXPECT_EQ(s.get<std::uint32_t>(), 1u);   // attachments
    EXPECT_EQ(s.get<std::uint32_t>(), 1u);   // metadata
    EXPECT_EQ(s.get<std::uint32_t>(), 1u);   // chunks
    EXPECT_EQ(s.get<std::uint64_t>(), 1000u);
    EXPECT_EQ(s.get<std::uint64_t>(), 3000u);
    EXPECT_EQ(s.get<std::uint32_t>(), 20u);
    EXPECT_EQ(s.get<std::uint16_t>(), 1u);
    EXPECT_EQ(s.get<std::uint64_t>(), 2u);
    EXPECT_EQ(s.get<std::uint16_t>(), 2u);
    EXPECT_EQ(s.get<std::uint64_t>(), 1u);
  }
  {
    Cursor c{by_op[0x08][0]->content};
    EXPECT_EQ(c.get<std::uint64_t>(), 1000u);
    EXPECT_EQ(c.get<std::uint64_t>(), 3000u);
    EXPECT_EQ(c.get<std::uint64_t>(), recs[1].offset);
    EXPECT_EQ(c.get<std::uint64_t>(), 9 + recs[1].content.size());
    EXPECT_EQ(c.get<std::uint32_t>(), 20u);
    for (int i = 0; i < 2; ++i) {
      const auto channel = c.get<std::uint16_t>();
      EXPECT_EQ(c.get<std::uint64_t>(), index_offsets[channel]);
    }
    EXPECT_EQ(c.get<std::uint64_t>(), 9 + recs[2].content.size() + 9 + recs[3].content.size());
    EXPECT_EQ(c.str(), "");
  }
  {
    Cursor c{by_op[0x0A][0]->content};
    EXPECT_EQ(c.get<std::uint64_t>(), recs[5].offset);
    EXPECT_EQ(c.get<std::uint64_t>(), 9 + recs[5].content.size());
  }
  {
    Cursor c{by_op[0x0D][0]->content};
    EXPECT_EQ(c.get<std::uint64_t>(), recs[4].offset);
    EXPECT_EQ(c.get<std::uint64_t>(), 9 + recs[4].content.size());
    EXPECT_EQ(c.str(), "auvtune");
  }
}

TEST(McapWriter, ZeroMessages) {
  const fs::path path = Scratch("empty.mcap");
  {
    mcap::Writer w(path);
    w.add_channel(w.add_schema("s", "jsonschema", "{}"), "/quiet", "json");
    w.close();
  }
  const std::string file = ReadFile(path);
  const std::vector<Record> recs = FileRecords(file);
  std::vector<int> ops;
  for (const Record& r : recs) ops.push_back(r.op);
  // Header, the chunk with the schema and channel, DataEnd, schema, channel, statistics, chunk
  // index, their four summary offsets, footer.
  EXPECT_EQ(ops, (std::vector<int>{0x01, 0x06, 0x0F, 0x03, 0x04, 0x0B, 0x08, 0x0E, 0x0E, 0x0E,
                                   0x0E, 0x02}));
  const Chunk c = ParseChunk(recs[1]);
  EXPECT_EQ(c.start, 0u);
  EXPECT_EQ(c.end, 0u);
  Cursor s{recs[5].content};
  EXPECT_EQ(s.get<std::uint64_t>(), 0u);
  s.at += 2 + 4 * 4;  // the schema, channel, attachment, metadata and chunk counts
  EXPECT_EQ(s.get<std::uint64_t>(), 0u) << "no start time without messages";
  EXPECT_EQ(s.get<std::uint64_t>(), 0u);

  // Nothing at all: header, DataEnd, statistics and its offset, footer.
  const fs::path bare = Scratch("bare.mcap");
  {
    mcap::Writer w(bare);
    w.close();
  }
  ops.clear();
  for (const Record& r : FileRecords(ReadFile(bare))) ops.push_back(r.op);
  EXPECT_EQ(ops, (std::vector<int>{0x01, 0x0F, 0x0B, 0x0E, 0x02}));
}

TEST(McapWriter, ZstdChunksSplitAtTheirSize) {
  const fs::path path = Scratch("zstd.mcap");
  mcap::WriterOptions o;
  o.chunk_size = 4096;
  mcap::Writer w(path, o);
  const auto ch = w.add_channel(w.add_schema("s", "jsonschema", "{}"), "/n", "json");
  std::vector<std::string> sent;
  for (int i = 0; i < 1000; ++i) {
    sent.push_back("{\"i\":" + std::to_string(i) + ",\"pad\":\"" + std::string(i % 50, 'x') + "\"}");
    w.write(ch, 1000u * i, sent.back());
  }
  w.close();
  EXPECT_EQ(w.message_count(), 1000u);
  const std::string file = ReadFile(path);
  std::vector<std::string> got;
  int chunks = 0;
  std::uint64_t last_end = 0;
  for (const Record& r : FileRecords(file)) {
    if (r.op != 0x06) continue;
    ++chunks;
    const Chunk c = ParseChunk(r);
    EXPECT_EQ(c.compression, "zstd");
    EXPECT_EQ(c.crc, mcap::crc32(c.records));
    EXPECT_LT(c.records.size(), o.chunk_size + 200);
    EXPECT_LT(r.content.size(), c.records.size()) << "compressed";
    EXPECT_GE(c.start, last_end);
    last_end = c.end;
    for (const Record& m : Records(c.records))
      if (m.op == 0x05) got.push_back(m.content.substr(22));
  }
  EXPECT_GT(chunks, 5);
  EXPECT_EQ(got, sent);
}

TEST(McapWriter, AbandonedWriterLeavesNothing) {
  const fs::path path = Scratch("abandoned.mcap");
  fs::path tmp;
  {
    mcap::Writer w(path);
    tmp = w.temporary_path();
    w.write(w.add_channel(w.add_schema("s", "", ""), "/x", "json"), 0, "{}");
    EXPECT_THROW(w.write(9, 0, "{}"), std::invalid_argument);
  }
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_FALSE(fs::exists(path));
  // A folder that does not exist: refused at once, naming the target.
  try {
    mcap::Writer w(Scratch("no/such/dir/x.mcap"));
    ADD_FAILURE() << "opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.mcap"), std::string::npos) << e.what();
  }
  // A zstd parameter libzstd refuses: named in the message, and no temporary is left behind.
  mcap::WriterOptions bad;
  bad.zstd_hash_log = 99;
  try {
    mcap::Writer w(Scratch("bad-hash.mcap"), bad);
    ADD_FAILURE() << "opened";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zstd hash_log 99"), std::string::npos) << e.what();
  }
  for (const auto& entry : fs::directory_iterator(ScratchDir()))
    EXPECT_EQ(entry.path().filename().string().find(".bad-hash.mcap"), std::string::npos)
        << entry.path();
  EXPECT_EQ(mcap::parse_compression("zstd"), mcap::Compression::kZstd);
  EXPECT_EQ(mcap::parse_compression("none"), mcap::Compression::kNone);
  EXPECT_FALSE(mcap::parse_compression("lz4"));
}

// The recording's thread changes when the work is done, not what is written: the same bytes as
// written inline. Abandoned (no finish), it leaves nothing.
TEST(McapRecording, ThreadedOrInlineTheSameBytes) {
  auvtune::io::LoadRequest req{AUVTUNE_SOURCE_DIR "/config", "paper-table4",
                               {"controller=\"adaptive\""}};
  const auvtune::engine::Config cfg = auvtune::io::load_config(req);
  std::vector<std::string> files;
  for (bool threaded : {true, false}) {
    auvtune::io::RecordingOptions o;
    o.threaded = threaded;
    o.chunk_size = 64 << 10;  // many chunks
    o.mesh_obj = "v 0 0 0\nv 1 1 1\n";
    const fs::path path = Scratch(threaded ? "threaded.mcap" : "inline.mcap");
    auvtune::io::RunRecording rec(path, cfg, o);
    auvtune::engine::Simulation sim(cfg);
    long n = 0;
    const auto r = auvtune::engine::run_to_end(sim, [&](const auvtune::engine::ControlSample& s) {
      if (n++ % 7 == 0) rec.add(s, sim.controller().telemetry());
    });
    rec.finish(r);
    files.push_back(ReadFile(path));
  }
  ASSERT_GT(files[0].size(), 100000u);
  // The metadata holds the engine version, the same in both; nothing else differs.
  EXPECT_TRUE(files[0] == files[1]) << files[0].size() << " and " << files[1].size() << " bytes";

  const fs::path gone = Scratch("gone.mcap");
  {
    auvtune::io::RunRecording rec(gone, cfg);
    auvtune::engine::Simulation sim(cfg);
    for (int i = 0; i < 3000; ++i)
      if (const auto* s = sim.step()) rec.add(*s, sim.controller().telemetry());
  }
  EXPECT_FALSE(fs::exists(gone));
  for (const auto& e : fs::directory_iterator(ScratchDir()))
    EXPECT_EQ(e.path().filename().string().find("gone"), std::string::npos) << e.path();
}

}  // namespace
