// A sweep's results file (results.jsonl, or one shard's): one JSON line per finished run,
// appended as runs end (in any order), then rewritten in index order with a completion record
// last. Crash safety: a line is one write(2) on an O_APPEND descriptor and counts only when it is
// whole (its newline written, it parses, its index and seed belong to this sweep), so a kill -9
// or a power cut can lose a run, never fake one; the rewrite goes through a temporary file,
// fsync and rename (io/atomic_file.hpp). A lock file beside it keeps two processes out.
//
// Also the two summaries: summary.csv and the table printed on stdout.
#pragma once

#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "record.hpp"
#include "studies/line_log.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {

// What a results file holds, read without writing anything.
struct ReadBack {
  std::map<uint64_t, RunRecord> records;  // finished runs (the first line of each index)
  size_t dropped = 0;                     // torn, foreign or failed-run lines
  bool completed = false;                 // ends with a completion record over its records
  bool needs_rewrite = false;             // holds something that is not a finished run
};
ReadBack read_results(const std::filesystem::path& path, const SweepSpec& spec);

class ResultsFile {
 public:
  // Opens (creating) `path`, locks it, and reads the records already there; if it holds a torn
  // line, a failed run or anything else that is not a finished run of this sweep, rewrites it
  // with the finished runs only. Throws std::runtime_error if another process holds the lock or
  // on an I/O error.
  ResultsFile(std::filesystem::path path, const SweepSpec& spec);
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  // Finished runs by index. Not to be read while append() may run.
  const std::map<uint64_t, RunRecord>& records() const { return records_; }
  bool has(uint64_t index) const { return records_.count(index) > 0; }
  // Lines dropped at open (torn, foreign, failed runs that will be redone).
  size_t dropped() const { return dropped_; }
  // True if the file ended with a completion record over exactly its records.
  bool completed() const { return completed_; }

  // Thread-safe. A finished run is kept and its line appended; a failed one only appended (for
  // the record; a rerun redoes it) and counted. Throws std::runtime_error on a write error.
  void append(const RunRecord& rec);
  size_t failed() const { return failed_; }
  const std::string& first_error() const { return first_error_; }

  // Rewrites the file: the finished runs in index order, then the completion record
  // {"complete": true, "runs", "ok", "diverged", "invalid", "timing": {"wall_s"}}.
  void finalize(double wall_s);

 private:
  std::filesystem::path path_;
  const SweepSpec& spec_;
  LineLog log_;
  std::mutex mu_;
  std::map<uint64_t, RunRecord> records_;
  size_t dropped_ = 0, failed_ = 0;
  std::string first_error_;
  bool completed_ = false;
};

// The completion record's counts of a set of records.
Json completion_record(const std::map<uint64_t, RunRecord>& records, double wall_s);
// The whole file as finalize() writes it.
std::string results_text(const std::map<uint64_t, RunRecord>& records, double wall_s);

// index, seed, status, one column per parameter (or per component), one per metric; nulls empty.
std::string summary_csv(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records);
// Markdown: the counts, the best `top` ok runs by rank_by, and with distributions the spread
// (n, min, median, p95, max) of every metric per grid point (overall when there are more than 12).
std::string summary_table(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records);
// The same summary for programs (GET /api/sweeps/{id}): {"runs", "ok", "diverged", "invalid",
// "rank_by": [{"metric", "order"}], "best": [result lines without timing, best first],
// "spread": [{"group", "runs", "ok", "diverged", "invalid", "metrics": {NAME: {"n", "min",
// "median", "p95", "max"}}}]} (spread only with distributions, grouped as in the table).
Json summary_json(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records);

// The parts both summaries are built from.
struct StatusCounts {
  size_t ok = 0, diverged = 0, invalid = 0;
};
StatusCounts count_status(const std::vector<const RunRecord*>& runs);
// The ok runs ranked by spec.rank_by (the index breaks ties), at most spec.top of them.
std::vector<const RunRecord*> best_runs(const SweepSpec& spec,
                                        const std::map<uint64_t, RunRecord>& records);
struct MetricSpread {
  size_t n = 0;  // ok runs with a value; the rest are meaningless when 0
  double min = 0.0, median = 0.0, p95 = 0.0, max = 0.0;
};
MetricSpread metric_spread(const std::vector<const RunRecord*>& group, size_t metric);
struct SpreadGroup {
  std::string title;
  std::vector<const RunRecord*> members;
  StatusCounts counts;
};
// With distributions: one group per grid point, or one over all runs past 12 grid points.
std::vector<SpreadGroup> spread_groups(const SweepSpec& spec,
                                       const std::map<uint64_t, RunRecord>& records);

// Linear interpolation between order statistics (numpy's default); `sorted` is ascending.
double percentile(const std::vector<double>& sorted, double p);

}  // namespace auvtune::studies::sweep
