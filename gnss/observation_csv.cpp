#include "gnss/observation_csv.hpp"

#include <cmath>
#include <fstream>
#include <map>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {

std::vector<Observation> read_observation_csv(const std::filesystem::path& path,
                                              const ReceiverToEcef& to_ecef,
                                              ReceiverColumn* receivers,
                                              std::vector<TextColumn>* text_columns) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  std::string line;
  LineReader lines(in, path.string());
  if (!lines.next(line)) fail("{}: empty file (an observation CSV needs a header)", path.string());
  std::string receiver_crs;
  if (line.rfind(kReceiverCrsComment, 0) == 0) {
    receiver_crs = csv::trim(line.substr(std::string_view(kReceiverCrsComment).size()));
    if (receiver_crs.empty()) fail("{}:1: '# receiver_crs=' names no CRS", path.string());
    if (!lines.next(line)) fail("{}: no header after the receiver_crs line", path.string());
  }
  const std::vector<std::string> header = csv::split_line(line);
  const std::int64_t header_line = lines.line_number();
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  const bool map_frame = column.count("rx_e") > 0;
  if (map_frame && receiver_crs.empty())
    fail("{}:{}: rx_e,rx_n,rx_h columns without the '# receiver_crs=CRS' line that says their CRS",
         path.string(), header_line);
  if (!map_frame && !receiver_crs.empty())
    fail("{}:{}: a receiver_crs line, but the receiver columns are not rx_e,rx_n,rx_h",
         path.string(), header_line);
  const char* rx[3] = {"rx_x", "rx_y", "rx_z"};
  if (map_frame) rx[0] = "rx_e", rx[1] = "rx_n", rx[2] = "rx_h";
  const char* needed[] = {"gps_week", "tow_s", "sat", "az_deg", "el_deg",
                          "cn0_dbhz", rx[0],   rx[1], rx[2]};
  for (const char* name : needed)
    if (!column.count(name))
      fail("{}:{}: no '{}' column (an observation CSV as `umbra obs` writes it is expected)",
           path.string(), header_line, name);
  const bool has_received = column.count("received") > 0;
  const bool has_receiver = receivers && column.count("receiver") > 0;
  std::map<std::string, std::uint32_t, std::less<>> receiver_index;
  if (receivers) *receivers = {};
  std::vector<std::pair<TextColumn*, std::size_t>> wanted;  // column, its field index
  if (text_columns)
    for (TextColumn& c : *text_columns) {
      c.values.clear();
      c.found = column.count(c.name) > 0;
      if (c.found) wanted.emplace_back(&c, column.at(c.name));
    }
  // Each column's field index, looked up once.
  struct Field {
    const char* name;
    std::size_t index;
  };
  const auto field = [&](const char* name) { return Field{name, column.at(name)}; };
  const Field week_field = field("gps_week"), tow_field = field("tow_s"), sat_field = field("sat"),
              az_field = field("az_deg"), el_field = field("el_deg"), cn0_field = field("cn0_dbhz"),
              rx_field[3] = {field(rx[0]), field(rx[1]), field(rx[2])};
  const std::size_t received_field = has_received ? column.at("received") : 0;
  const std::size_t receiver_field = has_receiver ? column.at("receiver") : 0;
  std::vector<Observation> rows;
  std::vector<std::int64_t> row_lines;
  csv::FieldSplitter splitter;
  while (lines.next(line)) {
    const std::int64_t n = lines.line_number();
    if (line.empty()) continue;
    const std::vector<std::string_view>& f = splitter.split(line);
    if (f.size() < header.size())
      fail("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), header.size());
    const auto number = [&](const Field& c, bool optional = false) -> double {
      const std::string_view text = f[c.index];
      if (text.empty()) {
        if (optional) return NAN;
        fail("{}:{}: {} is empty", path.string(), n, c.name);
      }
      const auto v = csv::to_number(text);
      if (!v) fail("{}:{}: {} '{}' is not a number", path.string(), n, c.name, text);
      return *v;
    };
    Observation o;
    const double week = number(week_field), tow = number(tow_field);
    if (week < 0 || week > 1e5 || week != std::floor(week) || tow < 0 || tow >= kSecondsPerWeek)
      fail("{}:{}: gps_week {} / tow_s {} is not a GPS time", path.string(), n, week, tow);
    o.time = gps_from_week_tow(static_cast<int>(week), tow);
    const auto sat = parse_sat_id(f[sat_field.index]);
    if (!sat)
      fail("{}:{}: '{}' is not a satellite (like G05)", path.string(), n, f[sat_field.index]);
    o.sat = *sat;
    o.az_deg = number(az_field);
    o.el_deg = number(el_field);
    if (o.az_deg < 0 || o.az_deg >= 360 || o.el_deg < -90 || o.el_deg > 90)
      fail("{}:{}: azimuth {} / elevation {} out of range", path.string(), n, o.az_deg, o.el_deg);
    o.cn0_dbhz = number(cn0_field, true);
    if (has_received) {
      const std::string_view r = f[received_field];
      if (r != "0" && r != "1") fail("{}:{}: received '{}' is not 0 or 1", path.string(), n, r);
      o.received = r == "1";
      if (!o.received && !std::isnan(o.cn0_dbhz))
        fail("{}:{}: a C/N0 on a row that was not received", path.string(), n);
    } else {
      o.received = !std::isnan(o.cn0_dbhz);  // tables before the received column
    }
    o.receiver = Vec3(number(rx_field[0]), number(rx_field[1]), number(rx_field[2]));
    if (!map_frame && (o.receiver.norm() < 6.0e6 || o.receiver.norm() > 6.5e6))
      fail(
          "{}:{}: rx_x,rx_y,rx_z ({:.0f}, {:.0f}, {:.0f}) are not ECEF metres (a table in a map "
          "CRS names its columns rx_e,rx_n,rx_h under a '# receiver_crs=' line, as `umbra obs "
          "--crs` writes it)",
          path.string(), n, o.receiver.x(), o.receiver.y(), o.receiver.z());
    if (has_receiver) {
      const std::string_view id = f[receiver_field];
      auto it = receiver_index.find(id);
      if (it == receiver_index.end()) {
        it = receiver_index
                 .emplace(std::string(id), static_cast<std::uint32_t>(receivers->names.size()))
                 .first;
        receivers->names.emplace_back(id);
      }
      receivers->index.push_back(it->second);
    }
    for (auto& [c, index] : wanted) c->values.emplace_back(f[index]);
    rows.push_back(o);
    row_lines.push_back(n);
  }
  if (rows.empty()) fail("{}: no observations after the header", path.string());
  if (map_frame) {
    if (!to_ecef)
      fail("{}: receivers in {} (rx_e,rx_n,rx_h); this reader takes ECEF tables only",
           path.string(), receiver_crs);
    std::vector<Vec3> enh;
    enh.reserve(rows.size());
    for (const auto& o : rows) enh.push_back(o.receiver);
    const std::vector<Vec3> ecef = to_ecef(receiver_crs, enh);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!ecef[i].allFinite())
        fail("{}:{}: the receiver cannot be transformed from {}", path.string(), row_lines[i],
             receiver_crs);
      rows[i].receiver = ecef[i];
    }
  }
  return rows;
}

}  // namespace umbra::gnss
