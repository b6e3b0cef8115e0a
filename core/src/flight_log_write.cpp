// Flight log version 1: the streaming CSV writer (docs/formats.md), every number exact.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/flight_log.hpp"

namespace colibri {

LogWriter::LogWriter(const std::filesystem::path& path, const LogGroups& groups, LogWriterOptions opt)
    : path_(path), partial_(path.string() + ".partial"), groups_(groups), opt_(opt) {
  f_ = std::fopen(partial_.c_str(), "wb");
  if (!f_) throw InputError(path.string() + ": cannot open " + partial_.string() + " for writing");
  const auto cols = log_columns(groups);
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) buf_.push_back(',');
    buf_ += cols[i];
  }
  buf_.push_back('\n');
}

LogWriter::~LogWriter() {
  if (f_) {
    std::fwrite(buf_.data(), 1, buf_.size(), f_);
    std::fclose(f_);
  }
}

namespace {
void put_exact(std::string& b, double v) {
  char tmp[32];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  b.append(tmp, r.ptr);
}
void put(std::string& b, double v, int precision) {
  char tmp[48];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::general, precision);
  b.append(tmp, r.ptr);
}
void put_event(std::string& b, const std::string& e) {
  if (e.find_first_of(",\"\n\r") == std::string::npos) {
    b += e;
    return;
  }
  b.push_back('"');
  for (char c : e) {
    if (c == '\n' || c == '\r') c = ' ';
    if (c == '"') b.push_back('"');
    b.push_back(c);
  }
  b.push_back('"');
}
}  // namespace

void LogWriter::write_event(double t, const std::string& event) {
  if (event.empty()) return;
  if (!groups_.event) throw std::logic_error("LogWriter::write_event: the log has no event column");
  // On microseconds, the drone clock's resolution, as the rows of a drone's link are.
  auto us = [](double s) { return std::round(s * 1e6) / 1e6; };
  LogRow r;
  r.t = last_t_ ? std::max(us(t), us(*last_t_ + 1e-6)) : us(t);
  if (last_t_ && !(r.t > *last_t_)) r.t = *last_t_ + 1e-6;  // rows off the microsecond grid (a simulation's)
  r.has_u = r.has_nav = false;
  r.event = event;
  write(r);
}

void LogWriter::write(const LogRow& r) {
  if (last_t_ && !(r.t > *last_t_))
    throw std::logic_error("LogWriter::write: time " + format_double(r.t) + " s does not increase (last " + format_double(*last_t_) + " s)");
  last_t_ = r.t;
  const int p = opt_.precision;
  std::string& b = buf_;
  put_exact(b, r.t);
  for (int a = 0; a < 4; ++a) {
    b.push_back(',');
    if (r.has_u) put(b, r.u(a), p);
  }
  for (double v : {r.nav.vx_b, r.nav.vy_b, r.nav.z, r.nav.roll, r.nav.pitch, r.nav.yaw}) {
    b.push_back(',');
    if (r.has_nav) put(b, v, p);
  }
  if (groups_.vis) {
    if (r.has_vis) {
      b.push_back(',');
      put_exact(b, r.vis.t_capture);
      b.push_back(',');
      put(b, r.vis.x_w, p);
      b.push_back(',');
      put(b, r.vis.y_w, p);
    } else {
      b += ",,,";
    }
  }
  auto vec = [&](bool on, bool has, const double* d, int n) {
    if (!on) return;
    for (int k = 0; k < n; ++k) {
      b.push_back(',');
      if (has) put(b, d[k], p);
    }
  };
  vec(groups_.est, r.has_est, r.est.data(), 8);
  vec(groups_.ref, r.has_ref, r.ref.data(), 4);
  vec(groups_.gt, r.has_gt, r.gt.data(), 8);
  if (groups_.link) {
    if (r.has_link) {
      b.push_back(',');
      b += std::to_string(r.seq);
      b.push_back(',');
      put_exact(b, r.t_rx);
      b.push_back(',');
      put_event(b, r.state);
    } else {
      b += ",,,";
    }
  }
  if (groups_.event) {
    b.push_back(',');
    put_event(b, r.event);
  }
  if (groups_.mark) {
    b.push_back(',');
    if (r.has_vis && r.vis_yaw) put(b, *r.vis_yaw, p);
  }
  b.push_back('\n');
  if (r.t - last_flush_t_ >= opt_.flush_interval_s || b.size() > (1u << 20)) {
    if (std::fwrite(b.data(), 1, b.size(), f_) != b.size() || std::fflush(f_) != 0)
      throw InputError(path_.string() + ": write error");
    b.clear();
    last_flush_t_ = r.t;
  }
}

void LogWriter::close() {
  if (!f_) return;
  const bool ok = std::fwrite(buf_.data(), 1, buf_.size(), f_) == buf_.size();
  buf_.clear();
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok || !closed) throw InputError(partial_.string() + ": write error");
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw InputError(path_.string() + ": cannot move the finished log into place: " + ec.message());
}

void write_log(const std::filesystem::path& path, const FlightLog& log) {
  LogWriter w(path, log.groups);
  std::size_t e = 0;  // events interleaved by time; an event at a row's time goes after it
  for (const LogRow& r : log.rows) {
    while (e < log.events.size() && log.events[e].t < r.t) w.write_event(log.events[e].t, log.events[e].text), ++e;
    w.write(r);
  }
  for (; e < log.events.size(); ++e) w.write_event(log.events[e].t, log.events[e].text);
  w.close();
}

}  // namespace colibri
