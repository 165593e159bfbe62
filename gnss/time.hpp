#pragma once
// GNSS time scales. umbra keeps every epoch as seconds since the GPS epoch (1980-01-06 00:00:00
// GPST) in a double: 0.24 us resolution at present dates, in which a satellite moves 1 mm.
// Other systems convert at the parser: BDT = GPST - 14 s, Galileo system time = GPST (its week
// aligned to GPS in RINEX), GLONASS broadcasts UTC(SU) + 3 h, converted with the leap seconds.
#include <cstdint>
#include <string>

namespace umbra::gnss {

using GpsSeconds = double;

inline constexpr double kSecondsPerWeek = 604800.0;
inline constexpr double kSecondsPerDay = 86400.0;
inline constexpr double kBdtToGpst = 14.0;  // GPST = BDT + 14 s

struct Calendar {
  int year = 1980;
  int month = 1;
  int day = 6;
  int hour = 0;
  int minute = 0;
  double second = 0.0;
};

// A calendar date and time on the GPS time scale (no leap seconds) -> seconds since the epoch.
GpsSeconds gps_from_calendar(const Calendar& c);
Calendar calendar_from_gps(GpsSeconds t);
inline GpsSeconds gps_from_week_tow(int week, double tow) { return week * kSecondsPerWeek + tow; }
int gps_week(GpsSeconds t);
double time_of_week(GpsSeconds t);

// GPST - UTC in seconds at a UTC instant given on the GPS scale's calendar (0 before 1981-07-01;
// 18 since 2017-01-01, the last leap second announced by 2026).
int leap_seconds_at_utc(const Calendar& utc);
GpsSeconds gps_from_utc(const Calendar& utc);

// "2016-06-06T11:30:00" (GPS time scale) or "WEEK:TOW" ("1900:126000.5"); throws
// umbra::Error naming `flag` otherwise.
GpsSeconds parse_gps_time(const std::string& text, const char* flag);

}  // namespace umbra::gnss
