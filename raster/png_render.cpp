#include "raster/png_render.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::raster {
namespace {

int colormap_code(const std::string& name) {
  if (name == "viridis") return cv::COLORMAP_VIRIDIS;
  if (name == "magma") return cv::COLORMAP_MAGMA;
  if (name == "inferno") return cv::COLORMAP_INFERNO;
  if (name == "plasma") return cv::COLORMAP_PLASMA;
  if (name == "turbo") return cv::COLORMAP_TURBO;
  if (name == "gray") return -1;
  fail("--colormap '{}' is unknown (viridis, magma, inferno, plasma, turbo, gray)", name);
}

cv::Mat colourise(const cv::Mat& grey, int code) {
  cv::Mat bgr;
  if (code < 0)
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  else
    cv::applyColorMap(grey, bgr, code);
  return bgr;
}

}  // namespace

void write_colour_png(const std::filesystem::path& path, const Raster<float>& raster,
                      const ColourScale& scale) {
  const int code = colormap_code(scale.colormap);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (float v : raster.data)
    if (!std::isnan(v)) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
    }
  if (!std::isfinite(lo)) fail("{}: nothing to draw, every cell is nodata", path.string());
  lo = scale.min.value_or(lo);
  hi = scale.max.value_or(hi);
  if (!(hi > lo)) hi = lo + 1.0;

  const int w = static_cast<int>(raster.width()), h = static_cast<int>(raster.height());
  cv::Mat grey(h, w, CV_8UC1), valid(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const float v = raster.at(r, c);
      valid.at<std::uint8_t>(r, c) = std::isnan(v) ? 0 : 255;
      const double u = std::clamp((double(v) - lo) / (hi - lo), 0.0, 1.0);
      grey.at<std::uint8_t>(r, c) =
          std::isnan(v) ? 0 : static_cast<std::uint8_t>(std::lround(u * 255));
    }
  cv::Mat bgr = colourise(grey, code);
  // Small rasters are enlarged (whole cells, nearest neighbour) to at least ~500 pixels.
  const int zoom = std::max(1, 500 / std::max(w, h));
  if (zoom > 1) {
    cv::resize(bgr, bgr, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
    cv::resize(valid, valid, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  }
  const int map_w = bgr.cols, map_h = bgr.rows;

  // Canvas: the map, then a legend column with a colour bar and its range.
  const int legend_w = 110, bar_w = 20, margin = 10;
  const int canvas_h = std::max(map_h, 200);
  cv::Mat canvas(canvas_h, map_w + legend_w, CV_8UC4, cv::Scalar(255, 255, 255, 255));
  cv::Mat map_bgra;
  cv::cvtColor(bgr, map_bgra, cv::COLOR_BGR2BGRA);
  std::vector<cv::Mat> channels;
  cv::split(map_bgra, channels);
  channels[3] = valid;
  cv::merge(channels, map_bgra);
  map_bgra.copyTo(canvas(cv::Rect(0, 0, map_w, map_h)));
  if (canvas_h > map_h)
    canvas(cv::Rect(0, map_h, map_w, canvas_h - map_h)).setTo(cv::Scalar(0, 0, 0, 0));

  const int bar_top = 30, bar_h = canvas_h - 2 * bar_top;
  cv::Mat ramp(bar_h, 1, CV_8UC1);
  for (int i = 0; i < bar_h; ++i)
    ramp.at<std::uint8_t>(i, 0) =
        static_cast<std::uint8_t>(255 - (255 * i) / std::max(1, bar_h - 1));
  cv::Mat ramp_bgr = colourise(ramp, code), ramp_bgra;
  cv::resize(ramp_bgr, ramp_bgr, cv::Size(bar_w, bar_h), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(ramp_bgr, ramp_bgra, cv::COLOR_BGR2BGRA);
  ramp_bgra.copyTo(canvas(cv::Rect(map_w + margin, bar_top, bar_w, bar_h)));
  const cv::Scalar ink(30, 30, 30, 255);
  auto label = [&](const std::string& text, int y) {
    cv::putText(canvas, text, cv::Point(map_w + margin + bar_w + 5, y), cv::FONT_HERSHEY_SIMPLEX,
                0.4, ink, 1, cv::LINE_AA);
  };
  label(fmt::format("{:.4g}", hi), bar_top + 5);
  label(fmt::format("{:.4g}", (lo + hi) / 2), bar_top + bar_h / 2 + 4);
  label(fmt::format("{:.4g}", lo), bar_top + bar_h);
  if (!scale.label.empty())
    cv::putText(canvas, scale.label, cv::Point(map_w + 4, 18), cv::FONT_HERSHEY_SIMPLEX, 0.38, ink,
                1, cv::LINE_AA);

  cv::Mat rgba;
  cv::cvtColor(canvas, rgba, cv::COLOR_BGRA2RGBA);
  write_png(path, rgba.cols, rgba.rows, 4, rgba.ptr<std::uint8_t>());
}

}  // namespace umbra::raster
