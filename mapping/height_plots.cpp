#include "mapping/height_plots.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "raster/gdal_io.hpp"
#include "sampling/charts.hpp"

namespace umbra::mapping {
namespace {

const cv::Scalar kBlack(0, 0, 0);

void label(cv::Mat& img, const std::string& s, cv::Point at, int align) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &baseline);
  const int x = align < 0 ? at.x : align == 0 ? at.x - size.width / 2 : at.x - size.width;
  cv::putText(img, s, {x, at.y + size.height / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.42, kBlack, 1,
              cv::LINE_AA);
}

}  // namespace

void write_composite_png(const std::filesystem::path& path, const CompositeImage& c,
                         const std::string& title, double edge_height_m) {
  constexpr int kLeft = 60, kRight = 90, kTop = 34, kBottom = 46;
  const int sx = std::clamp(900 / std::max(c.cols, 1), 1, 8);
  const int sy = std::clamp(500 / std::max(c.rows, 1), 1, 8);
  const int w = c.cols * sx, h = c.rows * sy;
  cv::Mat img(h + kTop + kBottom, w + kLeft + kRight, CV_8UC3, cv::Scalar::all(255));
  double lo = INFINITY, hi = -INFINITY;
  for (const float v : c.mean_cn0)
    if (std::isfinite(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  if (!(hi > lo)) lo = 0, hi = 1;
  cv::Mat grey(1, 256, CV_8UC1), lut;
  for (int i = 0; i < 256; ++i) grey.at<std::uint8_t>(i) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(grey, lut, cv::COLORMAP_VIRIDIS);
  const auto colour = [&](double v) {
    const int i = std::clamp(static_cast<int>((v - lo) / (hi - lo) * 255.0), 0, 255);
    const cv::Vec3b b = lut.at<cv::Vec3b>(0, i);
    return cv::Scalar(b[0], b[1], b[2]);
  };
  for (int r = 0; r < c.rows; ++r)
    for (int col = 0; col < c.cols; ++col) {
      const float v = c.mean_cn0[static_cast<std::size_t>(r) * c.cols + col];
      if (!std::isfinite(v)) continue;
      const int y = kTop + (c.rows - 1 - r) * sy;  // height grows upwards
      cv::rectangle(img, cv::Rect(kLeft + col * sx, y, sx, sy), colour(v), cv::FILLED);
    }
  cv::rectangle(img, cv::Rect(kLeft, kTop, w, h), kBlack, 1);
  const double top_m = c.low_m + c.rows * c.settings.height_bin_m;
  const double perimeter = c.cols * c.settings.perimeter_bin_m;
  const double xs = sampling::nice_step(perimeter, 6), ys = sampling::nice_step(top_m - c.low_m, 6);
  for (double x = 0; x <= perimeter + 1e-9; x += xs) {
    const int X = kLeft + static_cast<int>(std::lround(x / perimeter * w));
    cv::line(img, {X, kTop + h}, {X, kTop + h + 4}, kBlack, 1);
    label(img, fmt::format("{:g}", x), {X, kTop + h + 14}, 0);
  }
  for (double y = std::ceil(c.low_m / ys) * ys; y <= top_m + 1e-9; y += ys) {
    const int Y = kTop + h - static_cast<int>(std::lround((y - c.low_m) / (top_m - c.low_m) * h));
    cv::line(img, {kLeft - 4, Y}, {kLeft, Y}, kBlack, 1);
    label(img, fmt::format("{:g}", y), {kLeft - 6, Y}, 1);
  }
  label(img, "position along the perimeter (m)", {kLeft + w / 2, kTop + h + 32}, 0);
  label(img, "height (m)", {4, kTop - 14}, -1);
  label(img, title, {kLeft + w / 2, 12}, 0);
  if (std::isfinite(edge_height_m) && edge_height_m >= c.low_m && edge_height_m <= top_m) {
    const int Y =
        kTop + h - static_cast<int>(std::lround((edge_height_m - c.low_m) / (top_m - c.low_m) * h));
    for (int x = kLeft; x < kLeft + w; x += 10)
      cv::line(img, {x, Y}, {std::min(x + 5, kLeft + w), Y}, cv::Scalar(0, 0, 255), 2);
    label(img, fmt::format("edge {:.1f} m", edge_height_m), {kLeft + w - 4, Y - 10}, 1);
  }
  // The colour bar.
  const int bx = kLeft + w + 16, bw = 16;
  for (int y = 0; y < h; ++y)
    cv::line(img, {bx, kTop + y}, {bx + bw, kTop + y},
             colour(hi - (hi - lo) * y / std::max(h - 1, 1)));
  cv::rectangle(img, cv::Rect(bx, kTop, bw, h), kBlack, 1);
  const double cs = sampling::nice_step(hi - lo, 5);
  for (double v = std::ceil(lo / cs) * cs; v <= hi + 1e-9; v += cs) {
    const int Y = kTop + h - static_cast<int>(std::lround((v - lo) / (hi - lo) * h));
    label(img, fmt::format("{:g}", v), {bx + bw + 4, Y}, -1);
  }
  label(img, "dB-Hz", {bx - 4, kTop + h + 14}, -1);
  cv::Mat rgb;
  cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
  raster::write_png(path, rgb.cols, rgb.rows, 3, rgb.data);
}

void write_composite_geotiff(const std::filesystem::path& path, const CompositeImage& c) {
  raster::Georef g;
  g.width = c.cols;
  g.height = c.rows;
  // Pixel units: x in metres along the perimeter, y in metres of height (north-up, row 0 top).
  g.transform = {0.0, c.settings.perimeter_bin_m, c.low_m + c.rows * c.settings.height_bin_m,
                 c.settings.height_bin_m};
  raster::Raster<float> r(g, std::nullopt, NAN);
  for (int row = 0; row < c.rows; ++row)
    for (int col = 0; col < c.cols; ++col)
      r.at(row, col) = c.mean_cn0[static_cast<std::size_t>(c.rows - 1 - row) * c.cols + col];
  raster::write_geotiff(path, r);
}

void write_curves_png(const std::filesystem::path& path, const std::string& title,
                      const HeightSamples& s, const FootprintEstimate& e, double step_m) {
  const HeightProfile p = bin_samples(s, std::max(step_m, 0.5));
  sampling::Panel values{"C/N0 against intersection height",
                         "intersection height (m)",
                         "C/N0 (dB-Hz)",
                         0,
                         1,
                         0,
                         1,
                         {}};
  sampling::Panel slopes{"gradient", "intersection height (m)", "dB-Hz per m", 0, 1, 0, 1, {}};
  sampling::Series means{"binned signals", {}, {}, {150, 150, 150}, false};
  for (std::size_t b = 0; b < p.bins(); ++b) {
    means.x.push_back(p.centre(b));
    means.y.push_back(p.weight[b] > 0 ? p.weighted_sum[b] / p.weight[b] : NAN);
  }
  values.series.push_back(means);
  const std::array<std::array<std::uint8_t, 3>, 6> colours{
      {{228, 26, 28}, {55, 126, 184}, {77, 175, 74}, {152, 78, 163}, {255, 127, 0}, {0, 0, 0}}};
  std::size_t k = 0;
  for (const MethodEstimate& m : e.methods) {
    if (m.curve.x.empty() || m.method == HeightMethod::edge || m.method == HeightMethod::logistic_b)
      continue;
    const auto rgb = colours[k++ % colours.size()];
    const std::string name =
        fmt::format("{} ({:.1f} m)", method_name(m.method), m.readings[0].roof_m);
    values.series.push_back({name, m.curve.x, m.curve.value, rgb, false});
    slopes.series.push_back({name, m.curve.x, m.curve.gradient, rgb, false});
  }
  const auto fit = [](sampling::Panel& panel) {
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const auto& series : panel.series)
      for (std::size_t i = 0; i < series.x.size(); ++i)
        if (std::isfinite(series.y[i])) {
          x0 = std::min(x0, series.x[i]), x1 = std::max(x1, series.x[i]);
          y0 = std::min(y0, series.y[i]), y1 = std::max(y1, series.y[i]);
        }
    if (!(x1 > x0)) x0 = 0, x1 = 1;
    if (!(y1 > y0)) y0 = 0, y1 = 1;
    panel.x_min = x0, panel.x_max = x1, panel.y_min = y0, panel.y_max = y1 + 0.05 * (y1 - y0);
  };
  fit(values);
  fit(slopes);
  sampling::write_chart_png(path, title, {values, slopes}, 2);
}

}  // namespace umbra::mapping
