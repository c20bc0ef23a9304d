#include "record.hpp"

#include <chrono>
#include <cstdio>

#include "io/atomic_file.hpp"
#include "io/csv_writer.hpp"
#include "io/mcap_recording.hpp"
#include "io/json_text.hpp"
#include "io/results_json.hpp"

namespace auvtune::studies::sweep {
namespace {

Json steps_aggregates(const RunMetrics& m) {
  long count = 0, settled2 = 0, settled5 = 0;
  double max2 = 0, sum2 = 0, max5 = 0, sum5 = 0, overshoot = 0;
  for (const auto& s : m.segments) {
    if (!s.any_axis_defined) continue;
    ++count;
    overshoot = std::max(overshoot, s.max_overshoot_pct);
    if (s.settling_2pct_s)
      ++settled2, max2 = std::max(max2, *s.settling_2pct_s), sum2 += *s.settling_2pct_s;
    if (s.settling_5pct_s)
      ++settled5, max5 = std::max(max5, *s.settling_5pct_s), sum5 += *s.settling_5pct_s;
  }
  // A run that leaves a step unsettled has no settling time: null, so that it never ranks as
  // fast (the counts say how many settled).
  auto stat = [&](long settled, double mx, double sum) {
    if (count == 0 || settled < count) return Json{{"max", nullptr}, {"mean", nullptr}};
    return Json{{"max", mx}, {"mean", sum / static_cast<double>(count)}};
  };
  Json j;
  j["count"] = count;
  j["settled_2pct"] = settled2;
  j["settled_5pct"] = settled5;
  j["settling_2pct_s"] = stat(settled2, max2, sum2);
  j["settling_5pct_s"] = stat(settled5, max5, sum5);
  j["overshoot_pct"] = {{"max", count ? Json(overshoot) : Json(nullptr)}};
  return j;
}

// Removes a run's .part file when the run leaves without renaming it: abandoned by a cancel
// (RunAbandoned unwinds through here), or failed. A rerun writes the run afresh; a half time
// series beside the finished ones would only mislead. After the rename there is nothing to remove.
class PartFileRemover {
 public:
  explicit PartFileRemover(std::filesystem::path part) : part_(std::move(part)) {}
  ~PartFileRemover() {
    std::error_code ec;
    std::filesystem::remove(part_, ec);
  }
  PartFileRemover(const PartFileRemover&) = delete;
  PartFileRemover& operator=(const PartFileRemover&) = delete;

 private:
  std::filesystem::path part_;
};

Json null_metrics(const SweepSpec& spec) {
  Json m = Json::object();
  for (const auto& name : spec.metrics) m[name] = nullptr;
  return m;
}

}  // namespace

Json metric_document(const RunResult& r, const Config& cfg) {
  Json doc = io::to_json(r.metrics);
  Json engine = io::engine_report(r, 0.0, cfg);
  // Timings differ between two runs of the same config; they stay out of the metrics.
  engine.erase("wall_s");
  engine.erase("realtime_factor");
  doc["engine"] = std::move(engine);
  doc["steps"] = steps_aggregates(r.metrics);
  return doc;
}

std::string check_metric_name(const std::string& name, const Config& base) {
  for (const char* timing : {"engine.wall_s", "engine.realtime_factor"})
    if (name == timing) return "is a timing, not a metric (each line keeps it in timing.wall_s)";
  RunResult probe;
  probe.metrics.segments.resize(base.scenario.schedule.size());
  for (size_t k = 0; k < probe.metrics.segments.size(); ++k)
    probe.metrics.segments[k].index = static_cast<int>(k);
  // The plant's metrics have the shape the base config gives them (its pulses, its thrusters).
  probe.metrics.plant = PlantMetricsRecorder(base.plant, base.scenario.duration_s,
                                             base.control_period_s()).finish();
  const Json doc = metric_document(probe, base);
  const Json* v = find_path(doc, name);
  const std::string valid =
      "; valid: run.<key>, segments[K].<key> (K < " +
      std::to_string(base.scenario.schedule.size()) +
      "), segments[K].axes.<roll|pitch|yaw>.<key>, engine.<key>, steps.<settled_2pct|settled_5pct|"
      "count>, steps.<settling_2pct_s|settling_5pct_s>.<max|mean>, steps.overshoot_pct.max" +
      std::string(base.plant.disturbance.pulses.empty() ? "" : ", plant.pulses[K].<key>") +
      std::string(base.plant.thrusters() ? ", plant.any_thruster_limit_share, "
                                           "plant.thruster_limit_share[K]" : "");
  if (!v) return "is not a metric" + valid;
  if (v->is_array()) return "is a list; name one element, e.g. " + name + "[0]";
  if (v->is_object()) return "is a group of metrics; name one of them" + valid;
  if (v->is_string()) return "is not a number" + valid;
  return "";
}

Json metric_value(const Json& doc, const std::string& name) {
  const Json* v = find_path(doc, name);
  if (!v) return nullptr;
  if (v->is_boolean()) return v->get<bool>() ? 1 : 0;
  if (v->is_number()) return *v;
  return nullptr;
}

RunRecord run_one(const SweepSpec& spec, uint64_t index,
                  const std::filesystem::path& timeseries_dir, const std::atomic<bool>* cancel) {
  RunRecord rec;
  rec.index = index;
  Json out;
  double wall_s = 0.0;
  out["index"] = index;
  out["seed"] = run_seed(spec, index);
  Json metrics = null_metrics(spec);
  Json error = nullptr;
  try {
    RunPoint pt = expand(spec, index);
    rec.parameters = pt.parameters;
    Config cfg;
    bool valid = true;
    try {
      cfg = io::config_from_json(pt.doc);
    } catch (const ConfigError& e) {
      rec.status = kStatusInvalid;
      error = e.what();
      valid = false;
    }
    if (valid) {
      const std::filesystem::path csv_path =
          timeseries_dir / ("run-" + std::to_string(index) + ".csv");
      const std::filesystem::path part = csv_path.string() + ".part";
      // Declared before the writer, so that it closes the file first.
      std::optional<PartFileRemover> remove_part;
      std::optional<io::CsvWriter> csv;
      if (spec.timeseries_every > 0) {
        remove_part.emplace(part);
        csv.emplace(part.string(), cfg.plant);
      }
      long n = 0;
      const long every = spec.timeseries_every;
      Simulation sim(cfg);
      // The MCAP recording (its temporary is removed if the run is abandoned or fails).
      std::optional<io::RunRecording> mcap;
      if (spec.mcap_every > 0) {
        static const std::string mesh = io::default_vehicle_mesh();
        io::RecordingOptions ro;
        ro.compression = spec.mcap_zstd ? io::mcap::Compression::kZstd : io::mcap::Compression::kNone;
        ro.mesh_obj = mesh;
        mcap.emplace(timeseries_dir / ("run-" + std::to_string(index) + ".mcap"), cfg, ro);
      }
      long m = 0;
      const long mcap_every = spec.mcap_every;
      const auto t0 = std::chrono::steady_clock::now();
      // run_to_end has no cancellation of its own; unwinding out of the sink is clean.
      RunResult r = run_to_end(sim, csv || mcap || cancel ? SampleSink([&](const ControlSample& s) {
                                 if (cancel && cancel->load(std::memory_order_relaxed))
                                   throw RunAbandoned{};
                                 if (csv && n++ % every == 0) csv->write(s);
                                 if (mcap && m++ % mcap_every == 0)
                                   mcap->add(s, sim.controller().telemetry());
                               })
                                                  : SampleSink{});
      wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (csv) {
        if (!csv->close())
          throw std::runtime_error("cannot write " + part.string() + " (disk full?)");
        io::rename_atomic(part, csv_path);
      }
      if (mcap) mcap->finish(r);
      const Json doc = metric_document(r, cfg);
      for (const auto& name : spec.metrics) metrics[name] = metric_value(doc, name);
      rec.status = r.fault ? kStatusDiverged : kStatusOk;
      if (r.fault) error = *r.fault;
    }
  } catch (const std::exception& e) {
    rec.status = kStatusFailed;
    error = e.what();
    metrics = null_metrics(spec);
  }
  out["status"] = rec.status;
  out["error"] = error;
  out["parameters"] = rec.parameters.is_null() ? Json::object() : rec.parameters;
  out["metrics"] = metrics;
  out["timing"] = {{"wall_s", wall_s}};
  for (const auto& name : spec.metrics) {
    const Json& v = metrics[name];
    rec.metrics.push_back(v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt);
    rec.metric_json.push_back(v);
  }
  rec.line = out.dump(-1, ' ', false, Json::error_handler_t::replace);
  return rec;
}

std::optional<RunRecord> parse_record(const SweepSpec& spec, const std::string& line) {
  Json j;
  try {
    j = io::parse_json(line);
  } catch (const io::JsonTextError&) {
    return std::nullopt;
  }
  if (!j.is_object() || !j.contains("index") || !j["index"].is_number_unsigned())
    return std::nullopt;
  const uint64_t index = j["index"].get<uint64_t>();
  if (index >= spec.runs) return std::nullopt;
  if (!j.contains("seed") || !j["seed"].is_number_unsigned() ||
      j["seed"].get<uint64_t>() != run_seed(spec, index))
    return std::nullopt;
  if (!j.contains("status") || !j["status"].is_string()) return std::nullopt;
  const std::string status = j["status"].get<std::string>();
  if (status != kStatusOk && status != kStatusDiverged && status != kStatusInvalid &&
      status != kStatusFailed)
    return std::nullopt;
  if (!j.contains("metrics") || !j["metrics"].is_object() || !j.contains("parameters"))
    return std::nullopt;
  RunRecord rec;
  rec.index = index;
  rec.status = status;
  rec.parameters = j["parameters"];
  for (const auto& name : spec.metrics) {
    auto it = j["metrics"].find(name);
    if (it == j["metrics"].end()) return std::nullopt;  // written for other metrics
    if (!it->is_number() && !it->is_null()) return std::nullopt;
    rec.metrics.push_back(it->is_number() ? std::optional<double>(it->get<double>())
                                          : std::nullopt);
    rec.metric_json.push_back(*it);
  }
  rec.line = line;
  return rec;
}

Json without_timing(const Json& record) {
  Json j = record;
  if (j.is_object()) j.erase("timing");
  return j;
}

}  // namespace auvtune::studies::sweep
