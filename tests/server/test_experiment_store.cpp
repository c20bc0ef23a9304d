// Tests of the experiment store (issue 3, REST "Experiments" and persistence): validation at
// submit, a 20-run gain sweep that completes and persists, the decimated CSV, divergence,
// removal, and recovery after a crash, both simulated and real (kill -9 of a child mid-sweep).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "io/atomic_file.hpp"
#include "experiment_store.hpp"
#include "io/csv_writer.hpp"
#include "runner.hpp"

namespace {

namespace fs = std::filesystem;
using auvtune::engine::ConfigError;
using auvtune::server::ExperimentLimits;
using auvtune::server::ExperimentStore;
using Json = auvtune::io::Json;
using namespace std::chrono_literals;

const std::string kConfigDir = std::string(AUVTUNE_SOURCE_DIR) + "/config";
const std::vector<std::string> kFiles = {"request.json", "config.json", "timeseries.csv",
                                         "result.json", "status.json", "run.mcap"};
// 50 s of paper-table4 at 1 kHz control: samples at steps 0..49999 (run_to_end samples before
// each step and stops at step 50000, so t = 50 s itself is never sampled). Every 10th from 0 is
// 5000 rows at t = 0, 0.01, ..., 49.99, plus the header.
constexpr size_t kPaperCsvLines = 5001;

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("auvtune-experiments-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path experiments() const { return path_ / "experiments"; }

 private:
  fs::path path_;
};

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t CountLines(const std::string& text) {
  return static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
}

std::optional<Json> ReadJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    return Json::parse(in);
  } catch (const Json::exception&) {
    return std::nullopt;
  }
}

Json PaperPid(double kp) {
  return {{"scenario", "paper-table4"},
          {"controller", "pid"},
          {"overrides", {{"controllers.pid.kp", {kp, kp, 0.75 * kp}}}}};
}

std::vector<std::string> FolderNames(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string StatusOnDisk(const fs::path& dir) {
  const auto st = ReadJson(dir / "status.json");
  return st && st->contains("status") ? (*st)["status"].get<std::string>() : "";
}

// A finished run's folder: exactly the five files, each complete, status.json saying `status`.
void ExpectComplete(const fs::path& dir, const std::string& status, size_t csv_lines) {
  SCOPED_TRACE(dir.string());
  std::vector<std::string> expected = kFiles;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(FolderNames(dir), expected) << "no temporaries left, nothing missing";
  EXPECT_EQ(StatusOnDisk(dir), status);
  for (const char* f : {"request.json", "config.json", "result.json"})
    EXPECT_TRUE(ReadJson(dir / f).has_value()) << f << " parses";
  const auto result = ReadJson(dir / "result.json");
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE((*result)["metrics"].is_object());
  EXPECT_TRUE((*result)["engine"].is_object());
  const std::string csv = ReadFile(dir / "timeseries.csv");
  EXPECT_EQ(CountLines(csv), csv_lines);
  EXPECT_EQ(csv.rfind(auvtune::io::csv_header(), 0), 0u);
  EXPECT_EQ(csv.back(), '\n') << "the last row is whole";
  EXPECT_EQ((*result)["timeseries"]["rows"].get<size_t>() + 1, CountLines(csv));
  // status.json, the completion record, is the newest file of the folder.
  const auto status_time = fs::last_write_time(dir / "status.json");
  for (const auto& f : kFiles) EXPECT_LE(fs::last_write_time(dir / f), status_time) << f;
}

// Polls `pred` until true or `timeout`; the store's own waits do not cover the listener.
template <class F>
bool Eventually(F pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Atomic files

TEST(AtomicFile, ReplacesWholeWithTheModeAskedAndLeavesNoTemporaries) {
  using auvtune::io::write_file_atomic;
  using fs::perms;
  TempDir tmp;
  const fs::path f = tmp.path() / "a.json";
  write_file_atomic(f, "one");
  EXPECT_EQ(ReadFile(f), "one");
  write_file_atomic(f, std::string(100000, 'x'));
  EXPECT_EQ(ReadFile(f), std::string(100000, 'x'));
  EXPECT_EQ(fs::status(f).permissions(),
            perms::owner_read | perms::owner_write | perms::group_read | perms::others_read);
  const fs::path secret = tmp.path() / "token";
  write_file_atomic(secret, "s", perms::owner_read | perms::owner_write);
  EXPECT_EQ(fs::status(secret).permissions(), perms::owner_read | perms::owner_write);
  EXPECT_EQ(FolderNames(tmp.path()), (std::vector<std::string>{"a.json", "token"}));

  EXPECT_THROW(write_file_atomic(tmp.path() / "no" / "such" / "f", "x"), std::runtime_error);
  // A directory cannot be replaced by a file: the rename fails after the temporary was written,
  // and the temporary must not stay behind.
  fs::create_directory(tmp.path() / "d");
  try {
    write_file_atomic(tmp.path() / "d", "x");
    ADD_FAILURE() << "replaced a directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((tmp.path() / "d").string()), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos)
        << "errno text: " << e.what();
  }
  EXPECT_EQ(FolderNames(tmp.path()), (std::vector<std::string>{"a.json", "d", "token"}));

  auvtune::io::rename_atomic(f, tmp.path() / "b.json");
  EXPECT_FALSE(fs::exists(f));
  EXPECT_EQ(ReadFile(tmp.path() / "b.json"), std::string(100000, 'x'));
  EXPECT_THROW(auvtune::io::rename_atomic(f, tmp.path() / "c"), std::runtime_error);
  EXPECT_THROW(auvtune::io::fsync_directory(tmp.path() / "none"), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Validation

struct BadRequest {
  const char* name;
  Json body;
  std::string field;  // expected ConfigError::field()
};

TEST(ExperimentStoreSubmit, RefusesBadRequestsNamingTheFieldAndCreatesNothing) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Json paper = {{"scenario", "paper-table4"}};
  auto with = [&](const char* key, Json value) {
    Json b = paper;
    b[key] = std::move(value);
    return b;
  };
  auto over = [&](const char* path, Json value) {
    return with("overrides", Json{{path, std::move(value)}});
  };
  const std::vector<BadRequest> cases = {
      {"UnknownScenario", {{"scenario", "no-such-scenario"}}, "scenario"},
      {"ScenarioAsPath", {{"scenario", "../scenarios/paper-table4"}}, "scenario"},
      {"ScenarioAbsolutePath",
       {{"scenario", kConfigDir + "/scenarios/paper-table4.json"}},
       "scenario"},
      {"ScenarioWithExtension", {{"scenario", "paper-table4.json"}}, "scenario"},
      {"ScenarioMissing", Json::object(), "scenario"},
      {"ScenarioNotString", {{"scenario", 4}}, "scenario"},
      {"UnknownOverridePath", over("controllers.pid.kq", 1), "overrides.controllers.pid.kq"},
      {"UnknownOverrideSection", over("controllers.lqr.kp", 1), "overrides.controllers.lqr"},
      {"OverrideIndexOutOfRange", over("controllers.pid.kp[3]", 1),
       "overrides.controllers.pid.kp[3]"},
      {"OverrideOutOfRange", over("controllers.pid.kp", {-1, 60, 45}),
       "overrides.controllers.pid.kp[0]"},
      {"OverrideNaN", over("controllers.pid.kp", {nan, 60, 45}), "overrides.controllers.pid.kp[0]"},
      {"OverrideInfinity", over("physics.dt", inf), "overrides.physics.dt"},
      {"OverrideNonFiniteString", over("controllers.pid.kp", {"inf", 60, 45}),
       "overrides.controllers.pid.kp[0]"},
      {"OverrideWrongType", over("controllers.pid.kp", "fast"), "overrides.controllers.pid.kp"},
      {"OverrideKeyWithEquals", over("physics.dt=0.001", 1), "overrides.physics.dt=0.001"},
      {"OverridesNotObject", with("overrides", Json::array({"physics.dt=0.001"})), "overrides"},
      {"BadController", with("controller", "lqr"), "controller"},
      {"ControllerNotString", with("controller", 1), "controller"},
      {"RateZero", with("timeseries_rate_hz", 0), "timeseries_rate_hz"},
      {"RateNegative", with("timeseries_rate_hz", -100), "timeseries_rate_hz"},
      {"RateNotDivisor", with("timeseries_rate_hz", 300), "timeseries_rate_hz"},
      {"RateAboveControlRate", with("timeseries_rate_hz", 2000), "timeseries_rate_hz"},
      {"RateString", with("timeseries_rate_hz", "100"), "timeseries_rate_hz"},
      {"RateBool", with("timeseries_rate_hz", true), "timeseries_rate_hz"},
      {"RateNaN", with("timeseries_rate_hz", nan), "timeseries_rate_hz"},
      // 100 Hz divides 1 kHz but not the 250 Hz control rate this override sets.
      {"RateNotDivisorOfOverriddenRate",
       Json{{"scenario", "paper-table4"},
            {"overrides", {{"controllers.rate_hz", 250}}},
            {"timeseries_rate_hz", 100}},
       "timeseries_rate_hz"},
      {"UnknownBodyKey", with("speed", 2), "speed"},
      {"BodyNotObject", Json::array({1, 2}), ""},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    try {
      store.submit(c.body);
      ADD_FAILURE() << "accepted " << c.body.dump();
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
      EXPECT_NE(std::string(e.what()).find("config error"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(FolderNames(tmp.experiments()).empty()) << "a refused request creates nothing";
  EXPECT_TRUE(store.list()["experiments"].empty());
}

TEST(ExperimentStoreSubmit, OverrideMessagesSpeakOfOverridesNotTheCliFlag) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  try {
    store.submit({{"scenario", "paper-table4"}, {"overrides", {{"controllers.pid.kq", 1}}}});
    FAIL();
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find("--set"), std::string::npos) << what;
    EXPECT_NE(what.find("controllers.pid.kp"), std::string::npos)
        << "suggests the near key: " << what;
  }
}

// ---------------------------------------------------------------------------------------------
// Runs

TEST(ExperimentStoreRun, SweepOf20CompletesAndPersists) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 2);
  std::mutex mu;
  std::map<std::string, std::vector<std::string>> events;
  store.set_listener([&](const Json& ev) {
    // Calling back into the store would deadlock if the listener ran under its lock.
    EXPECT_FALSE(store.list()["experiments"].empty());
    EXPECT_EQ(ev["event"], "experiment");
    std::lock_guard lk(mu);
    events[ev["id"].get<std::string>()].push_back(ev["status"].get<std::string>());
  });

  std::vector<std::string> ids;
  std::vector<double> kps;
  for (int i = 0; i < 20; ++i) {
    kps.push_back(20.0 + 5.0 * i);
    ids.push_back(store.submit(PaperPid(kps.back())));
    const std::string& id = ids.back();
    EXPECT_TRUE(id.size() == 13 && id[0] == 'e' &&
                id.find_first_not_of("0123456789abcdef", 1) == std::string::npos)
        << id;
  }
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), ids.size());
  ASSERT_TRUE(store.wait_idle(15s));

  const Json list = store.list()["experiments"];
  ASSERT_EQ(list.size(), ids.size());
  std::set<double> iae;
  for (size_t i = 0; i < ids.size(); ++i) {
    SCOPED_TRACE(ids[i]);
    EXPECT_EQ(list[i]["id"], ids[i]) << "listed in order of creation";
    EXPECT_EQ(list[i]["status"], "done");
    EXPECT_EQ(list[i]["scenario"], "paper-table4");
    EXPECT_EQ(list[i]["controller"], "pid");
    EXPECT_TRUE(list[i]["created"].is_string());
    EXPECT_TRUE(list[i]["finished"].is_string());

    const auto got = store.get(ids[i]);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ((*got)["status"], "done");
    EXPECT_EQ((*got)["request"], PaperPid(kps[i]));
    EXPECT_EQ((*got)["config"]["controllers"]["pid"]["kp"][0].get<double>(), kps[i]);
    ASSERT_TRUE((*got)["metrics"].is_object());
    EXPECT_FALSE((*got)["engine"]["diverged"].get<bool>());
    EXPECT_EQ((*got)["engine"]["steps"], 50000);
    EXPECT_EQ((*got)["timeseries"]["rate_hz"].get<double>(), 100.0);
    iae.insert((*got)["metrics"]["run"]["geodesic_iae_deg_s"].get<double>());

    ExpectComplete(tmp.experiments() / ids[i], "done", kPaperCsvLines);
    const auto csv = store.timeseries_path(ids[i]);
    ASSERT_TRUE(csv.has_value());
    EXPECT_EQ(*csv, tmp.experiments() / ids[i] / "timeseries.csv");
  }
  EXPECT_EQ(iae.size(), ids.size()) << "each gain gives its own response";

  // The stored CSV is exactly `auvtune run --every 10` of the stored config: the decimation
  // matches, config.json is the config that ran, and concurrent runs do not disturb each other.
  const fs::path dir = tmp.experiments() / ids[7];
  const auto cfg = auvtune::io::config_from_json(*ReadJson(dir / "config.json"));
  const fs::path serial = tmp.path() / "serial.csv";
  {
    auvtune::io::CsvWriter w(serial.string());
    long n = 0;
    auvtune::engine::run_config(cfg, [&](const auvtune::engine::ControlSample& s) {
      if (n++ % 10 == 0) w.write(s);
    });
    ASSERT_TRUE(w.close());
  }
  EXPECT_TRUE(ReadFile(serial) == ReadFile(dir / "timeseries.csv"));

  ASSERT_TRUE(Eventually(
      [&] {
        std::lock_guard lk(mu);
        size_t n = 0;
        for (const auto& [id, v] : events) n += v.size();
        return n == 3 * ids.size();
      },
      2s));
  std::lock_guard lk(mu);
  for (const auto& id : ids)
    EXPECT_EQ(events[id], (std::vector<std::string>{"queued", "running", "done"})) << id;
}

TEST(ExperimentStoreRun, TimeseriesRateSetsTheRowsKept) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 2);
  Json every_sample = PaperPid(60), slow = PaperPid(60), odd_control = PaperPid(60);
  every_sample["timeseries_rate_hz"] = 1000;  // all 50000 samples
  slow["timeseries_rate_hz"] = 20.0;          // every 50th: 1000 rows
  // Control at 250 Hz: 100 Hz does not divide it, so the default falls to 250/3 = 83.3 Hz,
  // every 3rd of 12500 samples: 4167 rows.
  odd_control["overrides"]["controllers.rate_hz"] = 250;
  const std::string a = store.submit(every_sample), b = store.submit(slow),
                    c = store.submit(odd_control);
  ASSERT_TRUE(store.wait_idle(15s));
  EXPECT_EQ(CountLines(ReadFile(*store.timeseries_path(a))), 50001u);
  EXPECT_EQ(CountLines(ReadFile(*store.timeseries_path(b))), 1001u);
  EXPECT_EQ(CountLines(ReadFile(*store.timeseries_path(c))), 4168u);
  EXPECT_NEAR((*store.get(c))["timeseries"]["rate_hz"].get<double>(), 250.0 / 3, 1e-9);
  EXPECT_EQ((*store.get(c))["timeseries"]["every"], 3);
}

TEST(ExperimentStoreRun, DivergingRunEndsDivergedWithPartialData) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  // The PID scales its torque by I-hat (MODEL.md (36)): a true inertia 250x smaller than I-hat
  // spins the vehicle past physics.max_rate at the first setpoint step (t = 5 s). I-hat is set,
  // or it would follow the vehicle.
  const std::string id = store.submit(
      {{"scenario", "paper-table4"},
       {"overrides",
        {{"vehicle.inertia", {0.001, 0.001, 0.001}},
         {"controllers.pid.inertia_estimate", {0.2568, 0.3841, 0.3716}}}}});
  ASSERT_TRUE(store.wait_idle(10s));
  const auto got = store.get(id);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ((*got)["status"], "diverged");
  EXPECT_TRUE((*got)["engine"]["diverged"].get<bool>());
  EXPECT_TRUE((*got)["engine"]["fault"].is_string());
  EXPECT_TRUE((*got)["metrics"].is_object()) << "the metrics of what ran are kept";
  const long samples = (*got)["engine"]["samples"].get<long>();
  EXPECT_LT(samples, 50000);
  const size_t rows = static_cast<size_t>((samples + 9) / 10);  // samples 0, 10, ... < samples
  ExpectComplete(tmp.experiments() / id, "diverged", rows + 1);
  ASSERT_TRUE(store.timeseries_path(id).has_value());
  EXPECT_EQ(store.list()["experiments"][0]["status"], "diverged");
}

TEST(ExperimentStoreRun, RunThatCannotWriteEndsFailed) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  std::mutex mu;
  std::map<std::string, std::vector<std::string>> events;
  store.set_listener([&](const Json& ev) {
    std::lock_guard lk(mu);
    events[ev["id"].get<std::string>()].push_back(ev["status"].get<std::string>());
  });
  // A keeps the single worker busy (500 s simulated without the tank walls, about 0.3 s) while
  // B's folder is deleted behind the store's back, so B's files cannot be written in its turn.
  Json long_run = PaperPid(60);
  long_run["overrides"]["scenario.duration"] = 500;
  long_run["overrides"]["physics.contacts"] = false;
  const std::string a = store.submit(long_run);
  const std::string b = store.submit(PaperPid(60));
  ASSERT_EQ((*store.get(b))["status"], "queued");
  fs::remove_all(tmp.experiments() / b);
  ASSERT_TRUE(store.wait_idle(10s));
  EXPECT_EQ((*store.get(a))["status"], "done");
  const auto got = store.get(b);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ((*got)["status"], "failed");
  EXPECT_TRUE((*got)["error"].is_string());
  EXPECT_TRUE((*got)["finished"].is_string());
  EXPECT_TRUE((*got)["metrics"].is_null());
  EXPECT_FALSE(store.timeseries_path(b).has_value());
  ASSERT_TRUE(Eventually(
      [&] {
        std::lock_guard lk(mu);
        return events[b].size() == 3;
      },
      2s));
  std::lock_guard lk(mu);
  EXPECT_EQ(events[b], (std::vector<std::string>{"queued", "running", "failed"}));
}

// ---------------------------------------------------------------------------------------------
// Removal

TEST(ExperimentStoreRemove, RemovesFinishedAndQueued) {
  TempDir tmp;
  std::optional<ExperimentStore> store;
  store.emplace(tmp.path(), kConfigDir, 1);
  const std::string done = store->submit(PaperPid(60));
  ASSERT_TRUE(store->wait_idle(10s));
  EXPECT_EQ(store->remove(done), ExperimentStore::RemoveResult::kRemoved);
  EXPECT_FALSE(fs::exists(tmp.experiments() / done));
  EXPECT_FALSE(store->get(done).has_value());
  EXPECT_FALSE(store->timeseries_path(done).has_value());
  EXPECT_EQ(store->remove(done), ExperimentStore::RemoveResult::kNotFound);
  EXPECT_EQ(store->remove("e000000000000"), ExperimentStore::RemoveResult::kNotFound);
  // Ids are looked up, never turned into paths.
  for (const char* evil : {"..", ".", "", "../experiments", "/", "experiments"})
    EXPECT_EQ(store->remove(evil), ExperimentStore::RemoveResult::kNotFound) << evil;
  EXPECT_TRUE(fs::is_directory(tmp.experiments()));
  EXPECT_TRUE(FolderNames(tmp.experiments()).empty()) << "no trash left behind";

  // 5000 s of simulated time (about 2 s of CPU) keeps the single worker busy.
  Json long_run = PaperPid(60);
  long_run["overrides"]["scenario.duration"] = 5000;
  const std::string long_id = store->submit(long_run);
  const std::string queued = store->submit(PaperPid(61));
  ASSERT_TRUE(Eventually([&] { return (*store->get(long_id))["status"] == "running"; }, 5s));
  EXPECT_FALSE(store->timeseries_path(long_id).has_value()) << "no CSV while running";
  EXPECT_TRUE((*store->get(long_id))["metrics"].is_null());
  EXPECT_EQ((*store->get(queued))["status"], "queued");
  EXPECT_EQ(store->remove(queued), ExperimentStore::RemoveResult::kRemoved);
  EXPECT_FALSE(fs::exists(tmp.experiments() / queued));
  EXPECT_EQ(store->list()["experiments"].size(), 1u);

  // Shutting down abandons the long run at its next sample rather than waiting for it.
  const auto t0 = std::chrono::steady_clock::now();
  store.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(FolderNames(tmp.experiments()), std::vector<std::string>{long_id});
  EXPECT_EQ(StatusOnDisk(tmp.experiments() / long_id), "interrupted");
  EXPECT_EQ(FolderNames(tmp.experiments() / long_id),
            (std::vector<std::string>{"config.json", "request.json", "status.json"}))
      << "the abandoned run's partial CSV is gone";
  store.emplace(tmp.path(), kConfigDir, 1);
  EXPECT_EQ(store->list()["experiments"][0]["status"], "interrupted");
}

// Removing a running experiment cancels it and removes it once its worker has let go.
TEST(ExperimentStoreRemove, RemovingARunningRunCancelsIt) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  Json long_run = PaperPid(60);
  long_run["overrides"]["scenario.duration"] = 5000;
  const std::string id = store.submit(long_run);
  ASSERT_TRUE(Eventually([&] { return (*store.get(id))["status"] == "running"; }, 5s));
  EXPECT_EQ(store.remove(id), ExperimentStore::RemoveResult::kRemoved);
  EXPECT_FALSE(store.get(id).has_value());
  EXPECT_FALSE(fs::exists(tmp.experiments() / id));
  EXPECT_TRUE(store.wait_idle(5s));
  EXPECT_TRUE(FolderNames(tmp.experiments()).empty()) << "no trash, no partial CSV left behind";
}

TEST(ExperimentStoreCancel, RunningQueuedAndEnded) {
  TempDir tmp;
  std::optional<ExperimentStore> store;
  store.emplace(tmp.path(), kConfigDir, 1);
  std::vector<Json> events;
  std::mutex mu;
  store->set_listener([&](const Json& e) {
    std::lock_guard lk(mu);
    events.push_back(e);
  });
  Json long_run = PaperPid(60);
  long_run["overrides"]["scenario.duration"] = 5000;
  const std::string running = store->submit(long_run);
  const std::string queued = store->submit(PaperPid(61));
  ASSERT_TRUE(Eventually([&] { return (*store->get(running))["status"] == "running"; }, 5s));

  // A queued run is cancelled at once and never starts.
  EXPECT_EQ(store->cancel(queued), ExperimentStore::CancelResult::kCancelled);
  EXPECT_EQ((*store->get(queued))["status"], "cancelled");
  EXPECT_EQ(StatusOnDisk(tmp.experiments() / queued), "cancelled");
  // A running one stops at its next control sample, keeping its request and config only.
  EXPECT_EQ(store->cancel(running), ExperimentStore::CancelResult::kCancelling);
  ASSERT_TRUE(store->wait_idle(5s));
  const Json j = *store->get(running);
  EXPECT_EQ(j["status"], "cancelled");
  EXPECT_TRUE(j["metrics"].is_null());
  EXPECT_TRUE(j["finished"].is_string());
  EXPECT_EQ(j["error"], "cancelled by a client");
  EXPECT_FALSE(store->timeseries_path(running).has_value());
  EXPECT_EQ(FolderNames(tmp.experiments() / running),
            (std::vector<std::string>{"config.json", "request.json", "status.json"}));
  EXPECT_EQ((*store->get(queued))["started"], nullptr) << "the queued run never started";
  // Ended runs, and ids that are not there.
  EXPECT_EQ(store->cancel(running), ExperimentStore::CancelResult::kFinal);
  EXPECT_EQ(store->cancel(queued), ExperimentStore::CancelResult::kFinal);
  EXPECT_EQ(store->cancel("e000000000000"), ExperimentStore::CancelResult::kNotFound);
  // The worker's event follows its in-memory status (wait_idle's note): wait for it.
  EXPECT_TRUE(Eventually(
      [&] {
        std::lock_guard lk(mu);
        int cancelled = 0;
        for (const auto& e : events) cancelled += e["status"] == "cancelled";
        return cancelled == 2;
      },
      5s));
  // A cancel is final across a restart.
  store.emplace(tmp.path(), kConfigDir, 1);
  EXPECT_EQ((*store->get(running))["status"], "cancelled");
  EXPECT_EQ((*store->get(queued))["status"], "cancelled");
}

// The server's limits (issue 10): each refused at submit with its field and the limit named,
// and nothing created.
TEST(ExperimentStoreLimits, StepsRowsAndDataBytes) {
  TempDir tmp;
  ExperimentLimits lim;
  lim.max_steps = 100000;  // 100 s at 1 ms
  lim.max_rows = 4000;     // 40 s at 100 Hz
  ExperimentStore store(tmp.path(), kConfigDir, 1, lim);
  auto refused = [&](const Json& body, const std::string& field, const std::string& says) {
    try {
      store.submit(body);
      ADD_FAILURE() << "accepted: " << body.dump();
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  Json steps = PaperPid(60);
  steps["overrides"]["scenario.duration"] = 1000;
  refused(steps, "overrides.scenario.duration", "1000000 steps; valid: at most 100000 steps per run (this server's --max-steps)");
  Json dt = PaperPid(60);
  dt["overrides"]["scenario.duration"] = 50;
  dt["overrides"]["physics.dt"] = 0.0001;
  dt["overrides"]["controllers.rate_hz"] = 1000;
  refused(dt, "overrides.scenario.duration", "500000 steps");
  Json dt_only = PaperPid(60);
  dt_only["overrides"]["physics.dt"] = 0.0001;
  dt_only["overrides"]["controllers.rate_hz"] = 1000;
  refused(dt_only, "overrides.physics.dt", "scenario.duration = 50 s at physics.dt = 0.0001 s is 500000 steps");
  refused(PaperPid(60), "timeseries_rate_hz",
          "5000 CSV rows; valid: at most 4000 rows per run (this server's --max-rows)");
  Json ok = PaperPid(60);
  ok["timeseries_rate_hz"] = 50;  // 2500 rows
  EXPECT_NO_THROW(store.submit(ok));
  ASSERT_TRUE(store.wait_idle(10s));
  EXPECT_EQ(store.list()["experiments"].size(), 1u) << "nothing created by the refused ones";

  // The data folder: what is there counts, plus each queued run's CSV at its longest.
  TempDir tmp2;
  ExperimentLimits small;
  // The 50 s paper run at 100 Hz may need 5001 x 264 B of CSV and 5000 x 1024 B + 512 KiB of
  // MCAP, 6.97 MB; the folder then holds about 2.5 MB of it.
  small.max_data_bytes = 8e6;
  ExperimentStore store2(tmp2.path(), kConfigDir, 1, small);
  EXPECT_NO_THROW(store2.submit(PaperPid(60)));
  ASSERT_TRUE(store2.wait_idle(10s));
  try {
    store2.submit(PaperPid(60));
    ADD_FAILURE() << "a second run fitted in 8 MB";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "timeseries_rate_hz");
    EXPECT_NE(std::string(e.what()).find("this server's --max-data-bytes"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store2.list()["experiments"].size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// The cached report page

TEST(ExperimentStoreReport, CachesThePageBesideTheRunUntilItIsRemoved) {
  TempDir tmp;
  std::optional<ExperimentStore> store;
  store.emplace(tmp.path(), kConfigDir, 1);
  const std::string id = store->submit(PaperPid(60));
  ASSERT_TRUE(store->wait_idle(10s));
  const fs::path dir = tmp.experiments() / id;
  EXPECT_FALSE(store->report_path(id).has_value()) << "nothing cached yet";

  const fs::path p = store->store_report(id, "<html>first</html>\n");
  EXPECT_EQ(p, dir / "report.html");
  EXPECT_EQ(ReadFile(p), "<html>first</html>\n");
  EXPECT_EQ(store->report_path(id), p);
  // Replaced whole, no temporaries left; the run's own files as they were.
  EXPECT_EQ(store->store_report(id, "<html>second</html>\n"), p);
  EXPECT_EQ(ReadFile(p), "<html>second</html>\n");
  std::vector<std::string> files = kFiles;
  files.push_back("report.html");
  std::sort(files.begin(), files.end());
  EXPECT_EQ(FolderNames(dir), files);
  EXPECT_EQ(StatusOnDisk(dir), "done");

  // It outlives a restart; a temporary left by a crash mid-write is swept then.
  std::ofstream(dir / ".report.html.tmp-AbCdEf") << "<html>tor";
  store.emplace(tmp.path(), kConfigDir, 1);
  EXPECT_EQ(store->report_path(id), p);
  EXPECT_EQ(ReadFile(p), "<html>second</html>\n");
  EXPECT_EQ(FolderNames(dir), files) << "the temporary is swept";
  EXPECT_EQ((*store->get(id))["status"], "done");

  // Unknown ids are looked up, never turned into paths.
  for (const char* bad : {"e000000000000", "..", ".", "", "../experiments", "/"}) {
    EXPECT_THROW(store->store_report(bad, "x"), std::out_of_range) << bad;
    EXPECT_FALSE(store->report_path(bad).has_value()) << bad;
  }
  EXPECT_EQ(FolderNames(tmp.experiments()), std::vector<std::string>{id}) << "nothing created";

  // Removal takes the page with the folder; the id is gone for both calls then.
  EXPECT_EQ(store->remove(id), ExperimentStore::RemoveResult::kRemoved);
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(store->report_path(id).has_value());
  EXPECT_THROW(store->store_report(id, "x"), std::out_of_range);
  EXPECT_FALSE(fs::exists(dir)) << "not recreated";
}

TEST(ExperimentStoreReport, RunsThatHaveNotEndedOrCannotBeWrittenAreRefused) {
  TempDir tmp;
  ExperimentStore store(tmp.path(), kConfigDir, 1);
  // 5000 s of simulated time keeps the single worker busy; the second waits in the queue.
  Json long_run = PaperPid(60);
  long_run["overrides"]["scenario.duration"] = 5000;
  const std::string running = store.submit(long_run);
  const std::string queued = store.submit(PaperPid(61));
  ASSERT_TRUE(Eventually([&] { return (*store.get(running))["status"] == "running"; }, 5s));
  for (const std::string& id : {running, queued}) {
    EXPECT_THROW(store.store_report(id, "x"), std::invalid_argument) << id;
    EXPECT_FALSE(store.report_path(id).has_value()) << id;
    EXPECT_FALSE(fs::exists(tmp.experiments() / id / "report.html")) << id;
  }
  EXPECT_EQ(store.remove(queued), ExperimentStore::RemoveResult::kRemoved);

  // A folder deleted behind the store's back: the id is known, the write fails.
  TempDir tmp2;
  ExperimentStore other(tmp2.path(), kConfigDir, 1);
  const std::string id = other.submit(PaperPid(60));
  ASSERT_TRUE(other.wait_idle(10s));
  fs::remove_all(tmp2.experiments() / id);
  try {
    other.store_report(id, "x");
    ADD_FAILURE() << "wrote into a folder that is gone";
  } catch (const std::out_of_range& e) {
    ADD_FAILURE() << "the experiment is still listed: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("report.html"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(other.report_path(id).has_value());
}

// ---------------------------------------------------------------------------------------------
// Recovery

TEST(ExperimentStoreRecovery, MarksUnfinishedInterruptedAndKeepsFinished) {
  TempDir tmp;
  std::string done;
  {
    ExperimentStore store(tmp.path(), kConfigDir, 1);
    done = store.submit(PaperPid(60));
    ASSERT_TRUE(store.wait_idle(10s));
  }
  const fs::path ex = tmp.experiments();
  const std::string result_before = ReadFile(ex / done / "result.json");
  const std::string csv_before = ReadFile(ex / done / "timeseries.csv");

  // As a kill would leave them: one run mid-flight, one killed inside submit (no status.json,
  // a temporary half written), a removal cut short, and things that are not ours.
  const std::string running = "e00000000a001", no_status = "e00000000b002";
  fs::create_directories(ex / running);
  std::ofstream(ex / running / "status.json") << Json{
      {"id", running},
      {"status", "running"},
      {"scenario", "paper-table4"},
      {"controller", "adaptive"},
      {"created", "2000-01-01T00:00:00.000000Z"},
      {"started", "2000-01-01T00:00:01.000000Z"},
      {"finished", nullptr},
      {"error", nullptr}}.dump();
  std::ofstream(ex / running / "timeseries.csv.part")
      << auvtune::io::csv_header() << "\n0.0,";
  fs::create_directories(ex / no_status);
  std::ofstream(ex / no_status / "request.json") << R"({"scenario": "tank-bump"})";
  std::ofstream(ex / no_status / ".config.json.tmp-AbCdEf") << "{\"contr";
  fs::create_directories(ex / ".trash-e00000000c003-123456789abc" / "x");
  fs::create_directories(ex / "notes");
  std::ofstream(ex / "notes" / "keep.txt") << "mine";
  std::ofstream(ex / "README") << "not an experiment";

  ExperimentStore store(tmp.path(), kConfigDir, 1);
  const Json list = store.list()["experiments"];
  ASSERT_EQ(list.size(), 3u);
  std::map<std::string, Json> by_id;
  for (const auto& e : list) by_id[e["id"].get<std::string>()] = e;
  EXPECT_EQ(list[0]["id"], running) << "ordered by creation time";
  EXPECT_EQ(by_id[done]["status"], "done");
  EXPECT_EQ(by_id[running]["status"], "interrupted");
  EXPECT_EQ(by_id[running]["scenario"], "paper-table4");
  EXPECT_EQ(by_id[running]["controller"], "adaptive");
  EXPECT_EQ(by_id[no_status]["status"], "interrupted");
  EXPECT_EQ(by_id[no_status]["scenario"], "tank-bump") << "recovered from request.json";
  EXPECT_TRUE(by_id[no_status]["created"].is_string());

  EXPECT_EQ(ReadFile(ex / done / "result.json"), result_before) << "finished runs untouched";
  EXPECT_EQ(ReadFile(ex / done / "timeseries.csv"), csv_before);
  ExpectComplete(ex / done, "done", kPaperCsvLines);
  EXPECT_EQ(StatusOnDisk(ex / running), "interrupted") << "marked on disk, atomically";
  EXPECT_EQ(StatusOnDisk(ex / no_status), "interrupted");
  EXPECT_EQ(FolderNames(ex / running), std::vector<std::string>{"status.json"}) << "part swept";
  EXPECT_EQ(FolderNames(ex / no_status), (std::vector<std::string>{"request.json", "status.json"}));
  EXPECT_FALSE(store.timeseries_path(running).has_value());
  EXPECT_TRUE((*store.get(running))["metrics"].is_null());
  std::vector<std::string> left = {"README", done, running, no_status, "notes"};
  std::sort(left.begin(), left.end());
  EXPECT_EQ(FolderNames(ex), left) << "the trash is swept, what is not ours is left alone";
  EXPECT_EQ(ReadFile(ex / "notes" / "keep.txt"), "mine");

  // A recovered interrupted run can be removed like any finished one.
  EXPECT_EQ(store.remove(running), ExperimentStore::RemoveResult::kRemoved);
  EXPECT_FALSE(fs::exists(ex / running));
}

// The one that matters: a real kill -9 in the middle of a sweep. A child process runs the store
// (one worker, so the kill lands mid-run) and the parent kills it once `threshold` runs are done
// on disk; the restarted store must show every experiment done or interrupted, and every done one
// complete. Three kill points: during the submits, early and late in the sweep.
TEST(ExperimentStoreRecovery, KillNineMidSweepLosesNothingFinished) {
  for (const int threshold : {1, 6, 12}) {
    SCOPED_TRACE("killed after " + std::to_string(threshold) + " done");
    TempDir tmp;
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // The child reports by exit code only; gtest must not run on in it.
      ::alarm(60);  // never outlive a parent that failed to kill us
      try {
        ExperimentStore store(tmp.path(), kConfigDir, 1);
        for (int i = 0; i < 20; ++i) store.submit(PaperPid(20.0 + 5.0 * i));
        for (;;) ::pause();
      } catch (...) {
        ::_exit(3);
      }
    }

    auto done_on_disk = [&] {
      int n = 0;
      for (const auto& name : FolderNames(tmp.experiments()))
        n += StatusOnDisk(tmp.experiments() / name) == "done";
      return n;
    };
    int status = 0;
    const bool reached = Eventually(
        [&] {
          if (::waitpid(child, &status, WNOHANG) == child) return true;  // died on its own
          return done_on_disk() >= threshold;
        },
        20s);
    ::kill(child, SIGKILL);
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(reached);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;

    ExperimentStore store(tmp.path(), kConfigDir, 1);
    const Json list = store.list()["experiments"];
    EXPECT_LE(list.size(), 20u);
    EXPECT_EQ(list.size(), FolderNames(tmp.experiments()).size());
    int done = 0, interrupted = 0;
    for (const auto& e : list) {
      const std::string id = e["id"], st = e["status"];
      SCOPED_TRACE(id + " " + st);
      const fs::path dir = tmp.experiments() / id;
      if (st == "done") {
        ++done;
        ExpectComplete(dir, "done", kPaperCsvLines);
        EXPECT_TRUE((*store.get(id))["metrics"].is_object());
      } else {
        ++interrupted;
        EXPECT_EQ(st, "interrupted");
        EXPECT_EQ(StatusOnDisk(dir), "interrupted");
        for (const auto& f : FolderNames(dir)) {
          EXPECT_TRUE(f != "timeseries.csv.part" && f.find(".tmp-") == std::string::npos) << f;
        }
      }
    }
    EXPECT_GE(done, threshold);
    EXPECT_GE(interrupted, 1) << "killed mid-sweep, so something was unfinished";
    std::printf("kill after %d done: %d done, %d interrupted, %zu of 20 submitted\n", threshold,
                done, interrupted, list.size());
  }
}

}  // namespace
