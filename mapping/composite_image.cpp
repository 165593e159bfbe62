#include "mapping/composite_image.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "mapping/savitzky_golay.hpp"

namespace umbra::mapping {
namespace {

// Blurs `m` with a horizontal and a vertical kernel, wrapping round the columns (the perimeter
// closes on itself) and with zeros above and below (no signals there). The image is tiled
// sideways first, so a kernel wider than the perimeter still wraps correctly.
cv::Mat blur_wrapped(const cv::Mat& m, const cv::Mat& kx, const cv::Mat& ky) {
  const int pad = kx.rows / 2;
  const int tiles = 2 * ((pad + m.cols - 1) / m.cols) + 1;
  cv::Mat tiled;
  cv::repeat(m, 1, tiles, tiled);
  cv::Mat out;
  cv::sepFilter2D(tiled, out, CV_32F, kx, ky, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
  const int first = (tiles / 2) * m.cols;
  return out(cv::Rect(first, 0, m.cols, m.rows)).clone();
}

cv::Mat gaussian(double sigma_px) {
  if (sigma_px <= 0.3) return (cv::Mat_<double>(1, 1) << 1.0);
  const int half = static_cast<int>(std::ceil(3.0 * sigma_px));
  return cv::getGaussianKernel(2 * half + 1, sigma_px, CV_64F);
}

}  // namespace

void CompositeSettings::validate() const {
  if (!(perimeter_bin_m > 0) || !(height_bin_m > 0) || perimeter_bin_m > 100 || height_bin_m > 10)
    fail("composite image: --perimeter-bin must be in (0, 100] m and --height-bin in (0, 10] m");
  if (!(blur_sigma_m >= 0) || !(vertical_sigma_m >= 0) || !(derivative_sigma_m > 0) ||
      blur_sigma_m > 1000 || vertical_sigma_m > 100 || derivative_sigma_m > 100)
    fail("composite image: blur and derivative sigmas must be >= 0 (the derivative's > 0) m");
  savitzky_golay_coefficients(sg_window, sg_order, sg_derivative);  // throws when invalid
  if (sg_derivative != 1)
    fail("composite image: the edge is the first derivative (--sg-derivative 1)");
}

CompositeImage composite_image(const HeightSamples& s, double low_m, double high_m,
                               const CompositeSettings& settings) {
  CompositeImage img;
  img.settings = settings;
  if (s.size() == 0 || !(high_m > low_m) || !(s.perimeter_length_m > 0)) return img;
  img.low_m = low_m;
  img.rows = std::max(1, static_cast<int>(std::ceil((high_m - low_m) / settings.height_bin_m)));
  img.cols =
      std::max(1, static_cast<int>(std::ceil(s.perimeter_length_m / settings.perimeter_bin_m)));
  if (static_cast<double>(img.rows) * img.cols > 5e7)
    fail("composite image: {} x {} pixels; use coarser --perimeter-bin / --height-bin", img.rows,
         img.cols);
  cv::Mat sum = cv::Mat::zeros(img.rows, img.cols, CV_32F), count = sum.clone();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double r = std::floor((s.height_m[i] - low_m) / settings.height_bin_m);
    if (r < 0 || r >= img.rows) continue;
    int c = static_cast<int>(std::floor(s.perimeter_m[i] / settings.perimeter_bin_m));
    c = std::clamp(c, 0, img.cols - 1);
    sum.at<float>(static_cast<int>(r), c) += static_cast<float>(s.cn0_dbhz[i]);
    count.at<float>(static_cast<int>(r), c) += 1.0f;
  }
  const cv::Mat kx = gaussian(settings.blur_sigma_m / settings.perimeter_bin_m);
  const cv::Mat ky = gaussian(settings.vertical_sigma_m / settings.height_bin_m);
  const cv::Mat blurred_sum = blur_wrapped(sum, kx, ky);
  const cv::Mat blurred_count = blur_wrapped(count, kx, ky);
  const std::size_t n = static_cast<std::size_t>(img.rows) * static_cast<std::size_t>(img.cols);
  img.mean_cn0.assign(n, NAN);
  img.signals.assign(blurred_count.begin<float>(), blurred_count.end<float>());
  img.raw_count.assign(count.begin<float>(), count.end<float>());
  cv::Mat filled = cv::Mat::zeros(img.rows, img.cols, CV_32F), invalid = filled.clone();
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const float w = blurred_count.at<float>(r, c);
      const std::size_t k = static_cast<std::size_t>(r) * img.cols + c;
      if (w > 1e-3f) {
        img.mean_cn0[k] = blurred_sum.at<float>(r, c) / w;
        filled.at<float>(r, c) = img.mean_cn0[k];
      } else {
        invalid.at<float>(r, c) = 1.0f;
      }
    }
  // The vertical derivative, as a correlation down each column.
  std::vector<double> k;
  if (settings.derivative == EdgeDerivative::savitzky_golay) {
    k = savitzky_golay_coefficients(settings.sg_window, settings.sg_order, 1);
  } else {  // the least-squares slope under Gaussian weights
    const double sigma = settings.derivative_sigma_m / settings.height_bin_m;
    const int half = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
    double norm = 0;
    for (int o = -half; o <= half; ++o) norm += o * o * std::exp(-0.5 * o * o / (sigma * sigma));
    for (int o = -half; o <= half; ++o)
      k.push_back(o * std::exp(-0.5 * o * o / (sigma * sigma)) / norm);
  }
  cv::Mat ky_d(static_cast<int>(k.size()), 1, CV_64F), reach(static_cast<int>(k.size()), 1, CV_64F);
  for (std::size_t j = 0; j < k.size(); ++j) {
    ky_d.at<double>(static_cast<int>(j)) = k[j] / settings.height_bin_m;
    reach.at<double>(static_cast<int>(j)) = 1.0;
  }
  const cv::Mat one = (cv::Mat_<double>(1, 1) << 1.0);
  cv::Mat d, touched;
  cv::sepFilter2D(filled, d, CV_32F, one, ky_d, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
  cv::sepFilter2D(invalid, touched, CV_32F, one, reach, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
  const int half = static_cast<int>(k.size() / 2);
  img.derivative.assign(n, NAN);
  for (int r = half; r + half < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c)
      if (touched.at<float>(r, c) < 0.5f)
        img.derivative[static_cast<std::size_t>(r) * img.cols + c] = d.at<float>(r, c);
  return img;
}

CompositeImage composite_of(const HeightSamples& s, const CompositeSettings& settings) {
  const HeightProfile range = bin_samples(s, settings.height_bin_m);
  if (range.bins() == 0) return {};
  return composite_image(s, range.low, range.low + static_cast<double>(range.bins()) * range.step,
                         settings);
}

HeightCurve edge_profile(const CompositeImage& img) {
  HeightCurve curve;
  // Rows with few signals behind them give loud, unreliable derivatives: each row's mean
  // derivative is scaled by the square root of its share of the best-supported row's signals
  // (a mean's noise falls with the square root of its count).
  std::vector<double> support(static_cast<std::size_t>(img.rows), 0.0);
  double most = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c)
      if (!std::isnan(img.derivative[static_cast<std::size_t>(r) * img.cols + c]))
        support[static_cast<std::size_t>(r)] +=
            img.signals[static_cast<std::size_t>(r) * img.cols + c];
    most = std::max(most, support[static_cast<std::size_t>(r)]);
  }
  for (int r = 0; r < img.rows; ++r) {
    double sw = 0, swd = 0, swv = 0;
    for (int c = 0; c < img.cols; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * img.cols + c;
      if (std::isnan(img.derivative[k])) continue;
      sw += img.signals[k];
      swd += img.signals[k] * img.derivative[k];
      swv += img.signals[k] * img.mean_cn0[k];
    }
    curve.x.push_back(img.row_height(r));
    curve.gradient.push_back(
        sw > 0 ? swd / sw * std::sqrt(support[static_cast<std::size_t>(r)] / most) : NAN);
    curve.value.push_back(sw > 0 ? swv / sw : NAN);
  }
  curve.find_edges();
  return curve;
}

}  // namespace umbra::mapping
