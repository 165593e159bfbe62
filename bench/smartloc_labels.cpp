// smartLoc's NLOS-labelled u-blox export (tu_chemnitz_berlin_1_raw.csv) as a labelled table for
// `umbra voxel fit-sensor`: each GPS/GLONASS signal's elevation from the broadcast orbits at the
// ground-truth position, its C/N0, and los = 1 - NLOS (rows labelled '#' and SBAS are left out).
//   smartloc_labels RAW.csv NAV... > labels.csv
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "core/csv.hpp"
#include "gnss/geodesy.hpp"
#include "gnss/orbits.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/time.hpp"

using namespace umbra;

namespace {
std::vector<std::string> split_semicolons(const std::string& line) {
  std::vector<std::string> out(1);
  for (const char c : line)
    if (c == ';')
      out.emplace_back();
    else if (c != '\r')
      out.back().push_back(c);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: smartloc_labels RAW.csv NAV...\n";
    return 2;
  }
  try {
    gnss::BroadcastOrbits orbits;
    for (int i = 2; i < argc; ++i) orbits.add(gnss::read_rinex_nav(argv[i]));
    orbits.finish();
    std::ifstream in(argv[1]);
    std::string line;
    if (!std::getline(in, line)) throw std::runtime_error("empty file");
    const std::vector<std::string> header = split_semicolons(line);
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < header.size(); ++i)
      col[header[i].substr(0, header[i].find(" ("))] = i;
    const auto at = [&](const std::string& prefix) {
      for (const auto& [name, i] : col)
        if (name.rfind(prefix, 0) == 0) return i;
      throw std::runtime_error("no column " + prefix);
    };
    const std::size_t week = at("GPSWeek"), tow = at("GPSSecondsOfWeek"), lon = at("Longitude"),
                      lat = at("Latitude"), h = at("Height above ellipsoid"),
                      gnss_id = at("GNSS identifier"), sv = at("Satellite identifier"),
                      cno = at("Carrier-to-noise"), nlos = at("NLOS");
    std::cout << "gps_week,tow_s,sat,el_deg,cn0_dbhz,received,los\n";
    std::size_t kept = 0, skipped = 0;
    while (std::getline(in, line)) {
      const std::vector<std::string> f = split_semicolons(line);
      if (f.size() < header.size()) continue;
      gnss::System system;
      if (f[gnss_id] == "GPS")
        system = gnss::System::gps;
      else if (f[gnss_id] == "Glonass")
        system = gnss::System::glonass;
      else {
        ++skipped;
        continue;
      }
      if (f[nlos] != "0" && f[nlos] != "1") {
        ++skipped;
        continue;
      }
      const gnss::SatId sat{system, std::stoi(f[sv])};
      const double t = gnss::gps_from_week_tow(std::stoi(f[week]), std::stod(f[tow]));
      const gnss::Vec3 rx =
          gnss::ecef_from_geodetic({std::stod(f[lat]), std::stod(f[lon]), std::stod(f[h])});
      const auto position = gnss::position_seen_from(orbits, sat, t, rx);
      if (!position) {
        ++skipped;
        continue;
      }
      const gnss::AzEl ae = gnss::azimuth_elevation(rx, *position);
      std::cout << f[week] << ',' << f[tow] << ',' << sat.str() << ',' << ae.el_deg << ',' << f[cno]
                << ",1," << (f[nlos] == "0" ? 1 : 0) << '\n';
      ++kept;
    }
    std::cerr << "smartloc_labels: " << kept << " labelled signals, " << skipped
              << " left out (SBAS, unlabelled, no orbit)\n";
  } catch (const std::exception& e) {
    std::cerr << "smartloc_labels: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
