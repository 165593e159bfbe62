#include "raster/skyplot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::raster {
namespace {

// Equidistant polar projection: radius proportional to zenith angle (90° - elevation).
cv::Point2d sky_point(cv::Point2d centre, double radius, double azimuth_deg, double elevation_deg) {
  const double r = radius * (90.0 - std::clamp(elevation_deg, 0.0, 90.0)) / 90.0;
  const double a = deg_to_rad(azimuth_deg);
  return {centre.x + r * std::sin(a), centre.y - r * std::cos(a)};
}

void centred_text(cv::Mat& image, const std::string& text, cv::Point2d at, double scale,
                  cv::Scalar colour) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
  cv::putText(image, text,
              cv::Point(static_cast<int>(at.x - size.width / 2.0),
                        static_cast<int>(at.y + size.height / 2.0)),
              cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

// C/N0 colour bar: 15 dB-Hz (dark blue) .. 50 dB-Hz (yellow), OpenCV's viridis.
constexpr double kCn0Low = 15.0, kCn0High = 50.0;

cv::Scalar cn0_colour(double cn0) {
  const double u = std::clamp((cn0 - kCn0Low) / (kCn0High - kCn0Low), 0.0, 1.0);
  cv::Mat grey(1, 1, CV_8UC1, cv::Scalar(static_cast<int>(std::lround(u * 255.0))));
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  const cv::Vec3b c = colour.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

void draw_tracks(cv::Mat& image, cv::Point2d centre, double radius,
                 std::span<const SkyTrack> tracks) {
  if (tracks.empty()) return;
  const cv::Scalar missing(120, 120, 120), text(40, 40, 40);
  for (const SkyTrack& track : tracks) {
    for (const SkyTrackPoint& p : track.points) {
      if (p.el_deg < 0) continue;
      const cv::Point2d at = sky_point(centre, radius, p.az_deg, p.el_deg);
      const cv::Point c(static_cast<int>(std::lround(at.x)), static_cast<int>(std::lround(at.y)));
      if (!p.received)
        cv::drawMarker(image, c, missing, cv::MARKER_TILTED_CROSS, 5, 1, cv::LINE_AA);
      else if (std::isnan(p.cn0_dbhz))  // received, no C/N0 in the file: a ring
        cv::circle(image, c, 3, text, 1, cv::LINE_AA);
      else
        cv::circle(image, c, 3, cn0_colour(p.cn0_dbhz), cv::FILLED, cv::LINE_AA);
    }
    const auto last = std::find_if(track.points.rbegin(), track.points.rend(),
                                   [](const SkyTrackPoint& p) { return p.el_deg >= 0; });
    if (last != track.points.rend())
      centred_text(image, track.label,
                   sky_point(centre, radius, last->az_deg, last->el_deg) + cv::Point2d(0, -10), 0.4,
                   text);
  }
  // Colour bar at the right edge.
  const int x0 = image.cols - 36, y0 = static_cast<int>(centre.y - radius),
            height = static_cast<int>(2 * radius);
  for (int y = 0; y < height; ++y) {
    const double cn0 = kCn0High - (kCn0High - kCn0Low) * y / height;
    cv::line(image, cv::Point(x0, y0 + y), cv::Point(x0 + 12, y0 + y), cn0_colour(cn0));
  }
  centred_text(image, fmt::format("{:.0f}", kCn0High), cv::Point2d(x0 + 6, y0 - 10), 0.35, text);
  centred_text(image, fmt::format("{:.0f}", kCn0Low), cv::Point2d(x0 + 6, y0 + height + 10), 0.35,
               text);
  centred_text(image, "dB-Hz", cv::Point2d(x0 + 6, y0 + height + 24), 0.35, text);
}

}  // namespace

void write_skyplot_png(const std::filesystem::path& path, std::span<const float> elevation_deg,
                       double azimuth_step_deg, const SkyplotStyle& style,
                       std::span<const SkyTrack> tracks) {
  const int size = style.size_px;
  const int top = style.title.empty() ? 0 : 30;
  const int legend = tracks.empty() ? 0 : 56;  // room for the C/N0 colour bar
  cv::Mat image(size + top, size + legend, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Point2d centre(size / 2.0, top + size / 2.0);
  const double radius = size * 0.40;
  const cv::Scalar grid(150, 150, 150), text(40, 40, 40), shade(190, 190, 190),
      mask_line(30, 30, 220);

  // Blocked sky: the horizon disc shaded, then the open sky above the mask cleared.
  cv::circle(image, centre, static_cast<int>(radius), shade, cv::FILLED, cv::LINE_AA);
  std::vector<cv::Point> outline;
  for (std::size_t k = 0; k < elevation_deg.size(); ++k) {
    const double el = std::isnan(elevation_deg[k]) ? 0.0 : elevation_deg[k];
    // Each azimuth holds its value over its sector, drawn as two points.
    const double az = k * azimuth_step_deg;
    for (double a : {az - azimuth_step_deg / 2.0, az + azimuth_step_deg / 2.0}) {
      const cv::Point2d p = sky_point(centre, radius, a, el);
      outline.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    }
  }
  if (!outline.empty()) {
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{outline}, cv::Scalar(255, 255, 255),
                 cv::LINE_AA);
  }
  for (int el = 0; el < 90; el += 15) {
    cv::circle(image, centre, static_cast<int>(radius * (90 - el) / 90.0), grid, 1, cv::LINE_AA);
    centred_text(image, fmt::format("{}", el), sky_point(centre, radius, 15.0, el + 2.5), 0.4,
                 text);
  }
  for (int az = 0; az < 360; az += 30) {
    cv::line(image, centre, sky_point(centre, radius, az, 0.0), grid, 1, cv::LINE_AA);
    const cv::Point2d tick = sky_point(centre, radius * 1.05, az, 0.0);
    const cv::Point2d label = sky_point(centre, radius * 1.14, az, 0.0);
    cv::line(image, sky_point(centre, radius, az, 0.0), tick, text, 1, cv::LINE_AA);
    static const char* kCardinal[] = {"N", "E", "S", "W"};
    const std::string name = az % 90 == 0 ? kCardinal[az / 90] : fmt::format("{}", az);
    centred_text(image, name, label, az % 90 == 0 ? 0.6 : 0.45, text);
  }
  if (!outline.empty()) cv::polylines(image, outline, true, mask_line, 2, cv::LINE_AA);
  draw_tracks(image, centre, radius, tracks);
  if (!style.title.empty())
    centred_text(image, style.title, cv::Point2d(size / 2.0, 16), 0.5, text);
  centred_text(image,
               tracks.empty()
                   ? "shaded: blocked by the DSM; red: elevation mask; rings every 15 deg"
                   : "shaded: blocked; red: mask; dots: C/N0 (colour bar), grey x: missing",
               cv::Point2d(size / 2.0, top + size - 12), 0.4, text);

  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  write_png(path, rgb.cols, rgb.rows, 3, rgb.ptr<std::uint8_t>());
}

}  // namespace umbra::raster
