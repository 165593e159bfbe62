#include "sampling/charts.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::sampling {
namespace {

constexpr int kPanelWidth = 560, kPanelHeight = 400, kTitleHeight = 44;
constexpr int kLeft = 70, kRight = 20, kTop = 36, kBottom = 56;  // plot area margins
const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200);

void text(cv::Mat& image, const std::string& s, cv::Point at, double scale, int align,
          bool vertical = false) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
  if (!vertical) {
    const int x = align < 0 ? at.x : align == 0 ? at.x - size.width / 2 : at.x - size.width;
    cv::putText(image, s, {x, at.y + size.height / 2}, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, 1,
                cv::LINE_AA);
    return;
  }
  cv::Mat strip(size.height + baseline + 4, size.width + 4, image.type(), cv::Scalar::all(255));
  cv::putText(strip, s, {2, size.height + 2}, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, 1,
              cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = at.x - rotated.cols / 2, y = at.y - rotated.rows / 2;
  if (x >= 0 && y >= 0 && x + rotated.cols <= image.cols && y + rotated.rows <= image.rows)
    rotated.copyTo(image(cv::Rect(x, y, rotated.cols, rotated.rows)));
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < 1e-9 * step) v = 0;  // ceil(-0.2 / 0.5) * 0.5 is -0: no "-0.0" label
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return fmt::format("{:.{}f}", v, decimals);
}

void draw_panel(cv::Mat& image, const Panel& p, cv::Rect area) {
  const cv::Rect plot(area.x + kLeft, area.y + kTop, area.width - kLeft - kRight,
                      area.height - kTop - kBottom);
  const auto px = [&](double x) {
    return plot.x + (x - p.x_min) / (p.x_max - p.x_min) * plot.width;
  };
  const auto py = [&](double y) {
    return plot.y + plot.height - (y - p.y_min) / (p.y_max - p.y_min) * plot.height;
  };
  text(image, p.title, {area.x + area.width / 2, area.y + 16}, 0.55, 0);
  const double xs = nice_step(p.x_max - p.x_min, 6), ys = nice_step(p.y_max - p.y_min, 5);
  for (double x = std::ceil(p.x_min / xs) * xs; x <= p.x_max + 1e-9 * xs; x += xs) {
    const int X = static_cast<int>(std::lround(px(x)));
    cv::line(image, {X, plot.y}, {X, plot.y + plot.height}, kGrey, 1);
    text(image, tick_label(x, xs), {X, plot.y + plot.height + 14}, 0.42, 0);
  }
  for (double y = std::ceil(p.y_min / ys) * ys; y <= p.y_max + 1e-9 * ys; y += ys) {
    const int Y = static_cast<int>(std::lround(py(y)));
    cv::line(image, {plot.x, Y}, {plot.x + plot.width, Y}, kGrey, 1);
    text(image, tick_label(y, ys), {plot.x - 6, Y}, 0.42, 1);
  }
  cv::rectangle(image, plot, kBlack, 1);
  text(image, p.x_label, {plot.x + plot.width / 2, plot.y + plot.height + 38}, 0.48, 0);
  text(image, p.y_label, {area.x + 14, plot.y + plot.height / 2}, 0.48, 0, true);

  cv::Mat clip = image(plot);
  for (const Series& s : p.series) {
    const cv::Scalar colour(s.rgb[2], s.rgb[1], s.rgb[0]);  // OpenCV is BGR
    if (s.bars) {
      const double width = s.x.size() > 1 ? s.x[1] - s.x[0] : 1.0;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (std::isnan(s.y[i])) continue;
        const cv::Point a(static_cast<int>(px(s.x[i] - width / 2)) - plot.x,
                          static_cast<int>(py(s.y[i])) - plot.y);
        const cv::Point b(static_cast<int>(px(s.x[i] + width / 2)) - plot.x - 1,
                          static_cast<int>(py(std::max(p.y_min, 0.0))) - plot.y);
        cv::rectangle(clip, a, b, colour, cv::FILLED);
      }
      continue;
    }
    std::vector<cv::Point> run;
    const auto flush = [&] {
      if (run.size() > 1) cv::polylines(clip, run, false, colour, 2, cv::LINE_AA);
      run.clear();
    };
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (std::isnan(s.y[i])) {
        flush();
        continue;
      }
      run.emplace_back(static_cast<int>(std::lround(px(s.x[i]))) - plot.x,
                       static_cast<int>(std::lround(py(s.y[i]))) - plot.y);
    }
    flush();
  }
  // Legend, top right inside the plot.
  int y = plot.y + 14;
  for (const Series& s : p.series) {
    if (s.label.empty()) continue;
    const cv::Scalar colour(s.rgb[2], s.rgb[1], s.rgb[0]);
    const int x = plot.x + plot.width - 130;
    cv::line(image, {x, y}, {x + 22, y}, colour, 3, cv::LINE_AA);
    text(image, s.label, {x + 28, y}, 0.42, -1);
    y += 18;
  }
}

}  // namespace

double nice_step(double span, int ticks) {
  if (!(span > 0)) return 1;
  const double raw = span / ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) return m * power;
  return 10 * power;
}

void write_chart_png(const std::filesystem::path& path, const std::string& title,
                     const std::vector<Panel>& panels, int columns) {
  if (panels.empty() || columns < 1) fail("internal: a chart needs panels");
  const int rows = static_cast<int>((panels.size() + columns - 1) / columns);
  cv::Mat image(kTitleHeight + rows * kPanelHeight, columns * kPanelWidth, CV_8UC3,
                cv::Scalar::all(255));
  text(image, title, {image.cols / 2, kTitleHeight / 2}, 0.65, 0);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    draw_panel(
        image, panels[i],
        cv::Rect(c * kPanelWidth, kTitleHeight + r * kPanelHeight, kPanelWidth, kPanelHeight));
  }
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  raster::write_png(path, rgb.cols, rgb.rows, 3, rgb.data);
}

}  // namespace umbra::sampling
