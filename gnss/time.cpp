#include "gnss/time.hpp"

#include <cmath>
#include <cstdio>

#include "core/error.hpp"

namespace umbra::gnss {
namespace {

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
std::int64_t days_from_civil(std::int64_t y, int m, int d) {
  y -= m <= 2;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void civil_from_days(std::int64_t z, int& y, int& m, int& d) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  d = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  m = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  y = static_cast<int>(yoe + era * 400 + (m <= 2));
}

const std::int64_t kGpsEpochDays = days_from_civil(1980, 1, 6);

}  // namespace

GpsSeconds gps_from_calendar(const Calendar& c) {
  const std::int64_t days = days_from_civil(c.year, c.month, c.day) - kGpsEpochDays;
  return static_cast<double>(days) * kSecondsPerDay + c.hour * 3600.0 + c.minute * 60.0 + c.second;
}

Calendar calendar_from_gps(GpsSeconds t) {
  const double days = std::floor(t / kSecondsPerDay);
  double rest = t - days * kSecondsPerDay;
  Calendar c;
  civil_from_days(static_cast<std::int64_t>(days) + kGpsEpochDays, c.year, c.month, c.day);
  c.hour = static_cast<int>(rest / 3600.0);
  rest -= c.hour * 3600.0;
  c.minute = static_cast<int>(rest / 60.0);
  c.second = rest - c.minute * 60.0;
  return c;
}

int gps_week(GpsSeconds t) { return static_cast<int>(std::floor(t / kSecondsPerWeek)); }
double time_of_week(GpsSeconds t) { return t - gps_week(t) * kSecondsPerWeek; }

int leap_seconds_at_utc(const Calendar& utc) {
  // Dates (UTC) from which GPST - UTC took each value (IERS Bulletin C).
  static constexpr struct {
    int year, month, leap;
  } kTable[] = {{2017, 1, 18}, {2015, 7, 17}, {2012, 7, 16}, {2009, 1, 15}, {2006, 1, 14},
                {1999, 1, 13}, {1997, 7, 12}, {1996, 1, 11}, {1994, 7, 10}, {1993, 7, 9},
                {1992, 7, 8},  {1991, 1, 7},  {1990, 1, 6},  {1988, 1, 5},  {1985, 7, 4},
                {1983, 7, 3},  {1982, 7, 2},  {1981, 7, 1}};
  for (const auto& entry : kTable)
    if (utc.year > entry.year || (utc.year == entry.year && utc.month >= entry.month))
      return entry.leap;
  return 0;
}

GpsSeconds gps_from_utc(const Calendar& utc) {
  return gps_from_calendar(utc) + leap_seconds_at_utc(utc);
}

GpsSeconds parse_gps_time(const std::string& text, const char* flag) {
  Calendar c;
  int week = 0;
  double tow = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d-%d-%dT%d:%d:%lf%c", &c.year, &c.month, &c.day, &c.hour,
                  &c.minute, &c.second, &tail) == 6) {
    if (c.year < 1980 || c.month < 1 || c.month > 12 || c.day < 1 || c.day > 31 || c.hour > 23 ||
        c.minute > 59 || c.second < 0 || c.second >= 61)
      fail("{} '{}' is not a date and time", flag, text);
    return gps_from_calendar(c);
  }
  if (std::sscanf(text.c_str(), "%d:%lf%c", &week, &tow, &tail) == 2 && week >= 0 && tow >= 0 &&
      tow < kSecondsPerWeek)
    return gps_from_week_tow(week, tow);
  fail("{} '{}': expected YYYY-MM-DDTHH:MM:SS (GPS time) or WEEK:TOW", flag, text);
}

}  // namespace umbra::gnss
