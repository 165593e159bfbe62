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

}  // namespace

void write_skyplot_png(const std::filesystem::path& path, std::span<const float> elevation_deg,
                       double azimuth_step_deg, const SkyplotStyle& style) {
  const int size = style.size_px;
  const int top = style.title.empty() ? 0 : 30;
  cv::Mat image(size + top, size, CV_8UC3, cv::Scalar(255, 255, 255));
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
  if (!style.title.empty())
    centred_text(image, style.title, cv::Point2d(size / 2.0, 16), 0.5, text);
  centred_text(image, "shaded: blocked by the DSM; red: elevation mask; rings every 15 deg",
               cv::Point2d(size / 2.0, top + size - 12), 0.4, text);

  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  write_png(path, rgb.cols, rgb.rows, 3, rgb.ptr<std::uint8_t>());
}

}  // namespace umbra::raster
