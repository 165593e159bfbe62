#pragma once
// Savitzky-Golay filter coefficients (Press & Teukolsky 1990) by least squares with Eigen: the
// weights c_j, j = -m..m, with which sum_j c_j f(x + j h) is the `derivative`-th derivative at x
// of the polynomial of `order` fitted to the 2m + 1 samples around x (h = 1; divide by h^d).
#include <vector>

namespace umbra::mapping {

// Throws umbra::Error unless window = 2m + 1 >= 3 is odd, order < window and derivative <= order.
std::vector<double> savitzky_golay_coefficients(int window, int order, int derivative);

}  // namespace umbra::mapping
