#include "gnss/ephemeris.hpp"

#include <cmath>

#include "core/angles.hpp"

namespace umbra::gnss {
namespace {

struct KeplerConstants {
  double mu;     // m^3/s^2
  double omega;  // Earth rotation, rad/s
};

KeplerConstants constants(System system) {
  switch (system) {
    case System::galileo:
      return {3.986004418e14, 7.2921151467e-5};
    case System::beidou:
      return {3.986004418e14, 7.292115e-5};
    default:
      return {3.986005e14, 7.2921151467e-5};  // GPS, QZSS
  }
}

double eccentric_anomaly(double mean, double e) {
  double ecc = mean;
  for (int i = 0; i < 30; ++i) {
    const double step = (ecc - e * std::sin(ecc) - mean) / (1.0 - e * std::cos(ecc));
    ecc -= step;
    if (std::fabs(step) < 1e-14) break;
  }
  return ecc;
}

}  // namespace

bool is_beidou_geo(const SatId& sat) {
  return sat.system == System::beidou && (sat.prn <= 5 || sat.prn >= 59);
}

Vec3 satellite_position(const KeplerEphemeris& eph, GpsSeconds t) {
  const KeplerConstants k = constants(eph.sat.system);
  const double a = eph.sqrt_a * eph.sqrt_a;
  const double tk = t - eph.toe;
  const double n = std::sqrt(k.mu / (a * a * a)) + eph.delta_n;
  const double ecc = eccentric_anomaly(eph.m0 + n * tk, eph.e);
  const double v =
      std::atan2(std::sqrt(1.0 - eph.e * eph.e) * std::sin(ecc), std::cos(ecc) - eph.e);
  const double phi = v + eph.omega;
  const double s2 = std::sin(2.0 * phi), c2 = std::cos(2.0 * phi);
  const double u = phi + eph.cus * s2 + eph.cuc * c2;
  const double r = a * (1.0 - eph.e * std::cos(ecc)) + eph.crs * s2 + eph.crc * c2;
  const double i = eph.i0 + eph.cis * s2 + eph.cic * c2 + eph.idot * tk;
  const double xp = r * std::cos(u), yp = r * std::sin(u);
  if (is_beidou_geo(eph.sat)) {
    // Orbit in the frame of the reference epoch, then rotated by -5 deg about x and by the
    // Earth's rotation since toe about z (BeiDou ICD 5.2.4.12).
    const double big_omega = eph.omega0 + eph.omega_dot * tk - k.omega * eph.toe_sow;
    const Vec3 g(xp * std::cos(big_omega) - yp * std::cos(i) * std::sin(big_omega),
                 xp * std::sin(big_omega) + yp * std::cos(i) * std::cos(big_omega),
                 yp * std::sin(i));
    const double f = deg_to_rad(-5.0), z = k.omega * tk;
    Eigen::Matrix3d rx, rz;
    rx << 1, 0, 0, 0, std::cos(f), std::sin(f), 0, -std::sin(f), std::cos(f);
    rz << std::cos(z), std::sin(z), 0, -std::sin(z), std::cos(z), 0, 0, 0, 1;
    return rz * rx * g;
  }
  const double big_omega = eph.omega0 + (eph.omega_dot - k.omega) * tk - k.omega * eph.toe_sow;
  return {xp * std::cos(big_omega) - yp * std::cos(i) * std::sin(big_omega),
          xp * std::sin(big_omega) + yp * std::cos(i) * std::cos(big_omega), yp * std::sin(i)};
}

double satellite_clock_s(const KeplerEphemeris& eph, GpsSeconds t) {
  const KeplerConstants k = constants(eph.sat.system);
  const double a = eph.sqrt_a * eph.sqrt_a;
  const double n = std::sqrt(k.mu / (a * a * a)) + eph.delta_n;
  const double ecc = eccentric_anomaly(eph.m0 + n * (t - eph.toe), eph.e);
  constexpr double kRelativity = -4.442807633e-10;  // -2 sqrt(mu) / c^2, s / m^0.5
  const double dt = t - eph.toc;
  return eph.af0 + eph.af1 * dt + eph.af2 * dt * dt +
         kRelativity * eph.e * eph.sqrt_a * std::sin(ecc);
}

namespace {

struct GlonassState {
  Vec3 r, v;
};

// PZ-90 equations of motion (GLONASS ICD 2008, A.3.1.2).
GlonassState derivative(const GlonassState& s, const Vec3& lunisolar) {
  constexpr double kMu = 3.9860044e14, kAe = 6378136.0, kJ2 = 1.0826257e-3, kOmega = 7.292115e-5;
  const double r2 = s.r.squaredNorm(), r = std::sqrt(r2);
  const double mu_r3 = kMu / (r2 * r);
  const double j2 = 1.5 * kJ2 * kMu * kAe * kAe / (r2 * r2 * r);
  const double z2 = s.r.z() * s.r.z() / r2;
  Vec3 a;
  a.x() = -mu_r3 * s.r.x() - j2 * s.r.x() * (1.0 - 5.0 * z2) + kOmega * kOmega * s.r.x() +
          2.0 * kOmega * s.v.y() + lunisolar.x();
  a.y() = -mu_r3 * s.r.y() - j2 * s.r.y() * (1.0 - 5.0 * z2) + kOmega * kOmega * s.r.y() -
          2.0 * kOmega * s.v.x() + lunisolar.y();
  a.z() = -mu_r3 * s.r.z() - j2 * s.r.z() * (3.0 - 5.0 * z2) + lunisolar.z();
  return {s.v, a};
}

}  // namespace

Vec3 satellite_position(const GlonassEphemeris& eph, GpsSeconds t) {
  GlonassState s{eph.position_m, eph.velocity_mps};
  double remaining = t - eph.toe;
  constexpr double kStep = 60.0;  // s; RK4 error well below a millimetre per step at this height
  while (std::fabs(remaining) > 1e-9) {
    const double h = std::fabs(remaining) > kStep ? std::copysign(kStep, remaining) : remaining;
    const Vec3& acc = eph.acceleration_mps2;
    const GlonassState k1 = derivative(s, acc);
    const GlonassState k2 = derivative({s.r + 0.5 * h * k1.r, s.v + 0.5 * h * k1.v}, acc);
    const GlonassState k3 = derivative({s.r + 0.5 * h * k2.r, s.v + 0.5 * h * k2.v}, acc);
    const GlonassState k4 = derivative({s.r + h * k3.r, s.v + h * k3.v}, acc);
    s.r += h / 6.0 * (k1.r + 2.0 * k2.r + 2.0 * k3.r + k4.r);
    s.v += h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
    remaining -= h;
  }
  return s.r;
}

double satellite_clock_s(const GlonassEphemeris& eph, GpsSeconds t) {
  return -eph.tau_n + eph.gamma_n * (t - eph.toe);
}

}  // namespace umbra::gnss
