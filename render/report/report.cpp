#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/metrics_tables.hpp"
#include "plant.hpp"
#include "plot/plot.hpp"
#include "version.hpp"

namespace auvtune::render {
namespace fs = std::filesystem;

namespace {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string base64(const std::vector<std::uint8_t>& in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint32_t(in[i]) << 16) | (uint32_t(in[i + 1]) << 8) | in[i + 2];
    for (int k = 18; k >= 0; k -= 6) out += kAlphabet[(v >> k) & 63];
  }
  if (i < in.size()) {
    uint32_t v = uint32_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= uint32_t(in[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// One line of markdown text as HTML: escaped, with `**bold**` and `` `code` `` spans (the only
// inline markup the report's own markdown uses: run labels in bold, config keys in code). An
// unpaired marker stays as typed, so nothing of the text is lost.
std::string md_inline_to_html(const std::string& line) {
  std::string out;
  size_t i = 0;
  while (i < line.size()) {
    const bool bold = line.compare(i, 2, "**") == 0;
    const bool code = !bold && line[i] == '`';
    if (bold || code) {
      const std::string mark = bold ? "**" : "`";
      const size_t end = line.find(mark, i + mark.size());
      if (end != std::string::npos && end > i + mark.size()) {
        const char* tag = bold ? "strong" : "code";
        out += std::string("<") + tag + ">" +
               html_escape(line.substr(i + mark.size(), end - i - mark.size())) + "</" + tag + ">";
        i = end + mark.size();
        continue;
      }
    }
    const size_t next = std::min(line.find("**", i + 1), line.find('`', i + 1));
    const size_t stop = next == std::string::npos ? line.size() : next;
    out += html_escape(line.substr(i, stop - i));
    i = stop;
  }
  return out;
}

// The markdown tables of metrics_tables.hpp as HTML (a header row, a rule, then body rows);
// other lines are paragraphs with md_inline_to_html's spans.
std::string md_table_to_html(const std::string& md) {
  std::ostringstream out;
  std::istringstream in(md);
  std::string line;
  int row = 0;
  bool open = false;
  auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::string cur;
    for (size_t i = 1; i < l.size(); ++i) {
      if (l[i] == '|') {
        const size_t a = cur.find_first_not_of(' '), b = cur.find_last_not_of(' ');
        c.push_back(a == std::string::npos ? "" : cur.substr(a, b - a + 1));
        cur.clear();
      } else {
        cur += l[i];
      }
    }
    return c;
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '|') {
      if (open) out << "</tbody></table>\n";
      open = false;
      row = 0;
      if (!line.empty()) out << "<p>" << md_inline_to_html(line) << "</p>\n";
      continue;
    }
    if (row == 0) {
      out << "<table><thead><tr>";
      for (const auto& c : cells(line)) out << "<th>" << md_inline_to_html(c) << "</th>";
      out << "</tr></thead><tbody>\n";
      open = true;
    } else if (row > 1) {
      out << "<tr>";
      for (const auto& c : cells(line)) out << "<td>" << md_inline_to_html(c) << "</td>";
      out << "</tr>\n";
    }
    ++row;
  }
  if (open) out << "</tbody></table>\n";
  return out.str();
}

ReportImage figure_image(const std::string& file, const std::string& caption, const Figure& f,
                         int level) {
  return {file, caption, encode_png(f.image, level)};
}

std::string fmt_s(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", t);
  return buf;
}

std::string fmt(const char* f, double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// " <printf of the values> |": one markdown table cell.
__attribute__((format(printf, 1, 2))) std::string cell(const char* f, ...) {
  char buf[96];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  std::string out = " ";
  out += buf;
  out += " |";
  return out;
}

std::string file_tag(const CapturedRun& r) {
  return r.cfg.controller == engine::ControllerKind::kPid ? "pid" : "adaptive";
}

// The disturbance pulses as marks on the figures: "P1" for the first pulse of the config.
std::vector<TimeSpan> pulse_marks(const engine::Config& cfg) {
  std::vector<TimeSpan> marks;
  const auto& pulses = cfg.plant.disturbance.pulses;
  for (size_t i = 0; i < pulses.size(); ++i)
    marks.push_back({pulses[i].t_start_s, pulses[i].t_end_s, "P" + std::to_string(i + 1)});
  return marks;
}

// Per pulse (in time order, as RunMetrics::plant has them) one row per run.
std::string pulse_section_md(const std::vector<CapturedRun>& runs) {
  char band[32];
  std::snprintf(band, sizeof band, "%g", engine::PlantMetrics::kRecoveryBand_deg);
  std::string md =
      "Each pulse's window runs from its start to the next pulse's start (or the run's end); the "
      "error is the geodesic angle between the attitude and its setpoint. Recovery: from the "
      "pulse's start until the error stays inside ";
  md += band;
  md +=
      " deg to the window's end.\n\n| pulse | on (s) | torque (N m) | controller | error at "
      "start (deg) | peak deviation (deg) | recovery into ";
  md += band;
  md += " deg (s) | IAE (deg s) |\n|---|---|---|---|---|---|---|---|\n";
  size_t most = 0;
  for (const auto& r : runs) most = std::max(most, r.metrics.plant.pulses.size());
  for (size_t k = 0; k < most; ++k)
    for (const auto& r : runs) {
      if (k >= r.metrics.plant.pulses.size()) continue;
      const engine::PulseMetrics& p = r.metrics.plant.pulses[k];
      char row[512];
      std::string rec = p.recovery_s ? fmt("%.3f", *p.recovery_s) : std::string("not recovered");
      if (!p.complete) rec += " (window cut short)";
      std::snprintf(
          row, sizeof row, "| P%d | %g to %g | (%g, %g, %g) | %s | %.3f | %.3f | %s | %.3f |\n",
          p.index + 1, p.t_start_s, p.t_end_s, p.torque_Nm.x(), p.torque_Nm.y(), p.torque_Nm.z(),
          r.label.c_str(), p.error_at_start_deg, p.peak_deviation_deg, rec.c_str(), p.iae_deg_s);
      md += row;
    }
  return md;
}

// A wrench direction in words when it is one of the six axes.
std::string direction_text(const engine::Wrench6& w) {
  static constexpr const char* kNames[6] = {"surge force X", "sway force Y",   "heave force Z",
                                            "roll torque K", "pitch torque M", "yaw torque N"};
  for (int k = 0; k < 6; ++k)
    if (std::abs(std::abs(w[k]) - 1.0) < 1e-9 && std::abs(w.norm() - 1.0) < 1e-9) return kNames[k];
  std::string s = "(";
  for (int k = 0; k < 6; ++k) {
    if (k) s += ", ";
    s += fmt("%.3g", std::abs(w[k]) < 1e-12 ? 0.0 : w[k]);
  }
  return s + ")";
}

std::string thruster_section_md(const std::vector<CapturedRun>& runs) {
  const CapturedRun* first = nullptr;
  for (const auto& r : runs)
    if (r.metrics.plant.thrusters) {
      first = &r;
      break;
    }
  const auto& layout = first->cfg.plant.actuators.thrusters;
  const engine::AllocationReport a = engine::allocation_report(layout);
  std::string md = "Layout of " + std::to_string(a.thrusters) +
                   " thrusters; its configuration matrix has rank " + std::to_string(a.rank) +
                   " of 6";
  if (a.unreachable.empty()) {
    md += ": it can produce every wrench direction.\n\n";
  } else {
    md += ". It cannot produce ";
    for (size_t i = 0; i < a.unreachable.size(); ++i) {
      if (i) md += i + 1 == a.unreachable.size() ? " and " : ", ";
      md += direction_text(a.unreachable[i]);
    }
    md += ": the torque demanded there is not achieved (the thrust figures show both).\n\n";
  }
  md +=
      "Share of the control samples at which a thruster's allocated thrust was clipped to its "
      "range:\n\n";
  const size_t n = layout.size();
  md += "| |";
  for (size_t i = 0; i < n; ++i) md += " f" + std::to_string(i + 1) + " |";
  md += " any |\n|---|";
  for (size_t i = 0; i <= n; ++i) md += "---|";
  md += "\n| range (N) |";
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on " " + a temporary string.
  for (const auto& t : layout) md += cell("%g to %g", t.min_N, t.max_N);
  md += " |\n";
  for (const auto& r : runs) {
    const engine::PlantMetrics& m = r.metrics.plant;
    if (!m.thrusters) continue;
    md += "| " + r.label + " |";
    for (double share : m.thruster_limit_share) md += cell("%.1f %%", 100.0 * share);
    for (size_t i = m.thruster_limit_share.size(); i < n; ++i) md += " |";
    md += cell("%.1f %%", 100.0 * m.any_thruster_limit_share);
    md += "\n";
  }
  return md;
}

}  // namespace

Report build_report(const std::vector<CapturedRun>& runs, const ReportOptions& o) {
  if (runs.empty()) throw std::invalid_argument("a report needs at least one run");
  Report rep;
  rep.scenario = runs.front().cfg.scenario.name;
  for (const auto& r : runs) rep.controllers.push_back(r.label);
  rep.engine_version = engine::engine_version();
  std::string labels;
  for (size_t i = 0; i < runs.size(); ++i)
    labels += (i ? (i + 1 == runs.size() ? " and " : ", ") : "") + runs[i].label;
  rep.title = rep.scenario + ": " + labels;

  // Figures 5, 6, 7.
  std::vector<RunTrace> traces;
  for (const auto& r : runs) traces.push_back(r.trace);
  PlotStyle style;
  style.width_px = o.figure_width_px;
  style.height_px = o.figure_height_px;
  const std::vector<TimeSpan> marks = pulse_marks(runs.front().cfg);
  const std::string marked =
      marks.empty() ? ""
                    : "; shaded: the disturbance pulses P1 to P" + std::to_string(marks.size());
  rep.figures.push_back(figure_image("fig5-attitude.png",
                                     "Fig. 5: attitude against the setpoints (dashed)" + marked,
                                     plot_attitude_marked(traces, style, marks), o.png_level));
  rep.figures.push_back(figure_image("fig6-rates.png", "Fig. 6: body angular velocities",
                                     plot_rates(traces, style), o.png_level));
  rep.figures.push_back(figure_image("fig7-moments.png",
                                     "Fig. 7: control moments and the actuator limits",
                                     plot_moments(traces, style), o.png_level));

  // The plant's figures (issue 12): only for the parts that are on.
  std::vector<PlantTrace> measured;
  for (const auto& r : runs) {
    if (!r.plant_trace) continue;
    if (r.plant_trace->sensors()) measured.push_back(*r.plant_trace);
    if (!r.plant_trace->thrusters()) continue;
    char cap[480];
    std::snprintf(cap, sizeof cap,
                  "Thrust per thruster against its limits (dashed), and per axis the torque "
                  "demanded of the thrusters (dashed) against the torque they produce, %s; the "
                  "allocation was clipped to a thruster's range in %.1f %% of the samples (the "
                  "thrust drawn is after the thrusters' lag)%s",
                  r.label.c_str(), 100.0 * r.metrics.plant.any_thruster_limit_share,
                  marked.c_str());
    rep.figures.push_back(figure_image("thrust-" + file_tag(r) + ".png", cap,
                                       plot_thrust(*r.plant_trace, style, marks), o.png_level));
  }
  if (!measured.empty()) {
    const auto& sc = runs.front().cfg.plant.sensors;
    char cap[480];
    std::snprintf(cap, sizeof cap,
                  "Measured minus true attitude, what the controllers saw (attitude noise %g deg, "
                  "gyro noise %g rad/s, %d sample%s of delay; one seed for every run, so the runs' "
                  "curves differ only where the delay meets different rates); the metrics use the "
                  "true attitude%s",
                  sc.attitude_sigma_rad * 180.0 / std::numbers::pi, sc.gyro_sigma_radps,
                  sc.delay_samples, sc.delay_samples == 1 ? "" : "s", marked.c_str());
    rep.figures.push_back(figure_image("measured-attitude.png", cap,
                                       plot_measured(measured, style, marks), o.png_level));
  }

  // Snapshots: one renderer for all of them (same tank, vehicle and size).
  SceneSetup setup;
  setup.tank = runs.front().cfg.tank;
  setup.vehicle = runs.front().cfg.vehicle;
  setup.mesh_path = o.mesh_path;
  setup.msaa_samples = o.msaa_samples;
  SceneRenderer renderer(setup, o.snapshot_width_px, o.snapshot_height_px);
  rep.snapshot_columns = static_cast<int>(runs.size());
  const auto& rows = runs.front().cfg.scenario.schedule;
  for (size_t k = 1; k < rows.size(); ++k) {
    const double t = rows[k].t_s + o.snapshot_delay_s;
    for (const auto& r : runs) {
      if (t > run_end_s(r)) continue;
      const SceneFrame f = frame_at(r, t);
      char cap[200];
      std::snprintf(cap, sizeof cap,
                    "%s, t = %s s: %s s after the step to (%g, %g, %g) deg; ghost = desired",
                    r.label.c_str(), fmt_s(f.t_s).c_str(), fmt_s(o.snapshot_delay_s).c_str(),
                    rows[k].phi_deg, rows[k].theta_deg, rows[k].psi_deg);
      char file[96];
      std::snprintf(file, sizeof file, "snapshot-%s-step%zu.png",
                    r.cfg.controller == engine::ControllerKind::kPid ? "pid" : "adaptive", k);
      rep.snapshots.push_back({file, cap, encode_png(renderer.render(f, o.camera), o.png_level)});
    }
  }

  // Metrics: compare's table for PID against adaptive, run's table otherwise.
  const CapturedRun* pid = nullptr;
  const CapturedRun* ad = nullptr;
  for (const auto& r : runs)
    (r.cfg.controller == engine::ControllerKind::kPid ? pid : ad) = &r;
  if (runs.size() == 2 && pid && ad) {
    const auto c = io::compare_tables(pid->metrics, ad->metrics);
    rep.metrics_md = c.table_md + "\nVerdict: " + c.verdict + ".\n";
  } else {
    for (const auto& r : runs) rep.metrics_md += "**" + r.label + "**\n\n" + io::run_table_md(r.metrics) + "\n";
  }
  bool pulses = false, thrusters = false;
  for (const auto& r : runs) {
    pulses = pulses || !r.metrics.plant.pulses.empty();
    thrusters = thrusters || r.metrics.plant.thrusters;
  }
  if (pulses) rep.plant_sections.push_back({"Disturbance pulses", pulse_section_md(runs)});
  if (thrusters) rep.plant_sections.push_back({"Thrusters", thruster_section_md(runs)});
  for (const auto& r : runs) {
    if (r.fault) rep.notes.push_back(r.label + ": the run stopped early: " + *r.fault);
    if (r.contact_samples > 0)
      rep.notes.push_back(r.label + ": contact with the tank in " +
                          std::to_string(r.contact_samples) + " control samples");
  }
  io::Json cfg = io::to_json(runs.front().cfg);
  cfg.erase("controller");  // the report covers the controllers listed, not the file's default
  rep.config_json = cfg.dump(2) + "\n";
  return rep;
}

std::string report_markdown(const Report& r) {
  std::ostringstream out;
  out << "# " << r.title << "\n\nEngine " << r.engine_version << ".\n\n## Metrics\n\n"
      << r.metrics_md << "\n";
  for (const auto& n : r.notes) out << "- " << n << "\n";
  for (size_t i = 0; i < r.plant_sections.size(); ++i)
    out << (i > 0 || !r.notes.empty() ? "\n" : "") << "## " << r.plant_sections[i].title << "\n\n"
        << r.plant_sections[i].md;
  out << "\n## Figures\n\n";
  for (const auto& f : r.figures) out << "![" << f.caption << "](" << f.file << ")\n\n";
  for (const auto& t : r.figure_sections) {
    out << "## " << t.title << "\n\n" << t.md << "\n";
    for (const auto& f : t.figures) out << "![" << f.caption << "](" << f.file << ")\n\n";
  }
  out << "## Scene at each setpoint change\n\n";
  for (const auto& s : r.snapshots) out << "![" << s.caption << "](" << s.file << ")\n\n";
  out << "## Config\n\nThe config of every run (also `config.json`):\n\n```json\n"
      << r.config_json << "```\n";
  return out.str();
}

std::string report_html(const Report& r, bool inline_images) {
  auto src = [&](const ReportImage& img) {
    return inline_images ? "data:image/png;base64," + base64(img.png) : html_escape(img.file);
  };
  std::ostringstream out;
  out << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
      << html_escape(r.title) << "</title>\n<style>\n"
      << "body{font-family:'DejaVu Sans',sans-serif;margin:2em auto;max-width:1250px;color:#111}\n"
      << "table{border-collapse:collapse;font-size:12px;margin:1em 0}\n"
      << "th,td{border:1px solid #bbb;padding:3px 6px;text-align:right}\n"
      << "th{background:#eee}\nfigure{margin:1em 0}\nimg{max-width:100%;border:1px solid #ddd}\n"
      << ".grid{display:grid;gap:8px;grid-template-columns:repeat(" << r.snapshot_columns
      << ",1fr)}\n.grid figure{margin:0}\nfigcaption{font-size:12px;color:#444}\n"
      << "pre{background:#f6f6f6;padding:1em;font-size:11px;overflow:auto;max-height:40em}\n"
      << "</style></head><body>\n<h1>" << html_escape(r.title) << "</h1>\n<p>Engine "
      << html_escape(r.engine_version) << ". Controllers: ";
  for (size_t i = 0; i < r.controllers.size(); ++i)
    out << (i ? ", " : "") << html_escape(r.controllers[i]);
  out << ".</p>\n<h2>Metrics</h2>\n" << md_table_to_html(r.metrics_md);
  if (!r.notes.empty()) {
    out << "<ul>\n";
    for (const auto& n : r.notes) out << "<li>" << html_escape(n) << "</li>\n";
    out << "</ul>\n";
  }
  for (const auto& sec : r.plant_sections)
    out << "<h2>" << html_escape(sec.title) << "</h2>\n" << md_table_to_html(sec.md);
  out << "<h2>Figures</h2>\n";
  for (const auto& f : r.figures)
    out << "<figure><img src=\"" << src(f) << "\" alt=\"" << html_escape(f.caption)
        << "\"><figcaption>" << html_escape(f.caption) << "</figcaption></figure>\n";
  for (const auto& t : r.figure_sections) {
    out << "<h2>" << html_escape(t.title) << "</h2>\n" << md_table_to_html(t.md);
    for (const auto& f : t.figures)
      out << "<figure><img src=\"" << src(f) << "\" alt=\"" << html_escape(f.caption)
          << "\"><figcaption>" << html_escape(f.caption) << "</figcaption></figure>\n";
  }
  out << "<h2>Scene at each setpoint change</h2>\n<div class=\"grid\">\n";
  for (const auto& s : r.snapshots)
    out << "<figure><img src=\"" << src(s) << "\" alt=\"" << html_escape(s.caption)
        << "\"><figcaption>" << html_escape(s.caption) << "</figcaption></figure>\n";
  out << "</div>\n<h2>Config</h2>\n<pre>" << html_escape(r.config_json) << "</pre>\n</body></html>\n";
  return out.str();
}

void write_report_dir(const Report& r, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  auto bytes = [](const std::vector<std::uint8_t>& v) {
    return std::string_view(reinterpret_cast<const char*>(v.data()), v.size());
  };
  for (const auto* list : {&r.figures, &r.snapshots})
    for (const auto& img : *list) io::write_file_atomic(dir / img.file, bytes(img.png));
  for (const auto& t : r.figure_sections)
    for (const auto& img : t.figures) io::write_file_atomic(dir / img.file, bytes(img.png));
  io::write_file_atomic(dir / "config.json", r.config_json);
  io::write_file_atomic(dir / "report.md", report_markdown(r));
  // Last: a folder with index.html is a whole report.
  io::write_file_atomic(dir / "index.html", report_html(r, false));
}

}  // namespace auvtune::render
