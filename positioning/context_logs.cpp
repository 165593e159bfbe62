#include "positioning/context_logs.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "core/error.hpp"
#include "gnss/gnsslogger.hpp"
#include "gnss/observations.hpp"
#include "gnss/rinex_obs.hpp"

namespace umbra::positioning {
namespace {

bool is_rinex_observation_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  return first.find("RINEX VERSION / TYPE") != std::string::npos && first.size() > 20 &&
         first[20] == 'O';
}

gnss::Observation received(gnss::GpsSeconds t, const gnss::SatId& sat, double cn0) {
  gnss::Observation o;
  o.time = t;
  o.sat = sat;
  o.cn0_dbhz = cn0 > 0 ? cn0 : NAN;
  o.received = true;
  return o;
}

std::vector<gnss::Observation> gnsslogger_signals(const std::filesystem::path& path) {
  const gnss::GnssLoggerLog log = gnss::read_gnsslogger(path);
  if (log.raw.empty()) fail("{}: no Raw measurement with a GPS time", path.string());
  std::vector<gnss::Observation> rows;
  std::set<gnss::SatId> seen;
  gnss::for_each_gnsslogger_epoch(log, [&](gnss::GpsSeconds t, int, const auto& signals) {
    seen.clear();
    for (const auto& [sat, cn0] : signals)  // one row per satellite and epoch, as the table
      if (seen.insert(sat).second) rows.push_back(received(t, sat, cn0));
  });
  return rows;
}

std::vector<gnss::Observation> rinex_signals(const std::filesystem::path& path) {
  gnss::RinexObsReader reader(path);
  const std::map<gnss::System, int> columns = reader.cn0_columns();
  if (std::none_of(columns.begin(), columns.end(), [](const auto& c) { return c.second >= 0; }))
    fail("{}: no C/N0 observable (S1*) for any system: context detection needs signal strength",
         path.string());
  std::vector<gnss::Observation> rows;
  gnss::ObsEpoch epoch;
  while (reader.next(epoch))
    for (const auto& [sat, cn0] : gnss::RinexObsReader::signals_of(epoch, columns))
      rows.push_back(received(epoch.time, sat, cn0));
  if (rows.empty()) fail("{}: no observation epochs after the header", path.string());
  return rows;
}

}  // namespace

std::optional<std::vector<gnss::Observation>> received_signals_of_log(
    const std::filesystem::path& path) {
  if (gnss::is_gnsslogger_log(path)) return gnsslogger_signals(path);
  if (is_rinex_observation_file(path)) return rinex_signals(path);
  return std::nullopt;
}

}  // namespace umbra::positioning
