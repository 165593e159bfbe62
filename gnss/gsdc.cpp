#include "gnss/gsdc.hpp"

#include <fstream>
#include <map>
#include <set>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "gnss/epoch_emitter.hpp"
#include "gnss/gnsslogger.hpp"

namespace umbra::gnss {
namespace {

std::map<std::string, std::size_t> header_columns(const std::string& line) {
  std::map<std::string, std::size_t> column;
  const auto names = csv::split_line(line);
  for (std::size_t i = 0; i < names.size(); ++i) column[names[i]] = i;
  return column;
}

constexpr const char* kRequired[] = {"utcTimeMillis", "Svid", "ConstellationType", "Cn0DbHz"};

}  // namespace

bool is_gsdc_device_gnss(const std::filesystem::path& path) {
  std::ifstream in(path);
  LineReader lines(in, path.string());
  std::string line;
  if (!lines.next(line)) return false;
  const auto column = header_columns(line);
  for (const char* name : kRequired)
    if (!column.count(name)) return false;
  return true;
}

ObservationStats observations_from_gsdc(const std::filesystem::path& path,
                                        const OrbitSource& orbits,
                                        const ObservationOptions& options,
                                        const std::function<void(const Observation&)>& sink) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  LineReader lines(in, path.string());
  std::string line;
  if (!lines.next(line)) fail("{}: empty file", path.string());
  const auto column = header_columns(line);
  for (const char* name : kRequired)
    if (!column.count(name))
      fail("{}:1: no '{}' column (a GSDC device_gnss.csv is expected)", path.string(), name);
  const auto optional_column = [&](const char* name) -> long {
    const auto it = column.find(name);
    return it == column.end() ? -1 : static_cast<long>(it->second);
  };
  const long message = optional_column("MessageType");
  const long carrier = optional_column("CarrierFrequencyHz");
  const long wls[3] = {optional_column("WlsPositionXEcefMeters"),
                       optional_column("WlsPositionYEcefMeters"),
                       optional_column("WlsPositionZEcefMeters")};
  const bool have_wls = wls[0] >= 0 && wls[1] >= 0 && wls[2] >= 0;
  if (!options.receiver && !options.trajectory && !have_wls)
    fail(
        "{}: no WlsPosition*EcefMeters columns; give the receiver with --receiver X,Y,Z or --truth",
        path.string());

  struct Signal {
    std::int64_t utc_ms;
    SatId sat;
    double cn0;
    Vec3 wls;
    std::int64_t line;
  };
  std::vector<Signal> signals;
  std::set<System> tracked;
  while (lines.next(line)) {
    const std::int64_t n = lines.line_number();
    if (line.empty()) continue;
    const auto f = csv::split_line(line);
    if (message >= 0 && static_cast<std::size_t>(message) < f.size() && f[message] != "Raw")
      continue;
    const auto field = [&](const char* name, long index) -> std::optional<double> {
      if (index < 0 || static_cast<std::size_t>(index) >= f.size() || f[index].empty())
        return std::nullopt;
      const auto v = csv::to_number(f[index]);
      if (!v) fail("{}:{}: {} '{}' is not a number", path.string(), n, name, f[index]);
      return v;
    };
    const auto required = [&](const char* name) {
      const auto v = field(name, static_cast<long>(column.at(name)));
      if (!v) fail("{}:{}: {} is empty", path.string(), n, name);
      return *v;
    };
    const double utc_ms = required("utcTimeMillis");
    const double constellation = required("ConstellationType"), svid = required("Svid");
    const auto sat = android_satellite(static_cast<int>(constellation), static_cast<int>(svid));
    if (!sat) continue;  // GLONASS frequency-only Svid: no satellite to name
    if (carrier >= 0) {
      const auto hz = field("CarrierFrequencyHz", carrier);
      if (hz && !l1_band(*hz)) continue;
    }
    Signal s{static_cast<std::int64_t>(utc_ms), *sat,
             field("Cn0DbHz", static_cast<long>(column.at("Cn0DbHz"))).value_or(NAN),
             Vec3::Constant(NAN), n};
    if (have_wls) {
      const auto x = field("WlsPositionXEcefMeters", wls[0]),
                 y = field("WlsPositionYEcefMeters", wls[1]),
                 z = field("WlsPositionZEcefMeters", wls[2]);
      if (x && y && z) s.wls = Vec3(*x, *y, *z);
    }
    tracked.insert(sat->system);
    signals.push_back(s);
  }
  if (signals.empty()) fail("{}: no Raw signal rows after the header", path.string());

  ObservationStats stats;
  EpochEmitter emitter(orbits, options, sink, stats);
  emitter.track(tracked);
  std::vector<std::pair<SatId, double>> epoch;
  for (std::size_t i = 0; i < signals.size();) {
    const std::int64_t ms = signals[i].utc_ms;
    const double unix_s = static_cast<double>(ms) * 1e-3;
    const GpsSeconds t =
        unix_s - 315964800.0 + leap_seconds_at_utc(calendar_from_gps(unix_s - 315964800.0));
    epoch.clear();
    const std::int64_t first_line = signals[i].line;
    std::optional<Vec3> own;  // the WLS position of the epoch's first row with one
    for (; i < signals.size() && signals[i].utc_ms == ms; ++i) {
      epoch.emplace_back(signals[i].sat, signals[i].cn0);
      if (!own && signals[i].wls.allFinite()) own = signals[i].wls;
    }
    const std::optional<Vec3> at = emitter.receiver_at(t, [&] { return own; });
    if (!at && options.trajectory == nullptr)
      fail("{}:{}: the epoch has no WLS position; give --receiver X,Y,Z", path.string(),
           first_line);
    emitter.epoch(t, at, epoch);
  }
  require_orbit_coverage(path, stats);
  return stats;
}

}  // namespace umbra::gnss
