#pragma once
// Broadcast ephemerides and the satellite positions they give (ECEF, metres, at a GPS time).
#include "gnss/geodesy.hpp"
#include "gnss/satellite.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {

// GPS, QZSS, Galileo and BeiDou: Keplerian elements with harmonic corrections (IS-GPS-200
// Table 20-IV; Galileo OS SIS ICD 5.1.1; BeiDou B1I ICD 5.2.4, GEO with its own rotation).
struct KeplerEphemeris {
  SatId sat;
  GpsSeconds toc = 0;  // clock reference epoch (GPST)
  GpsSeconds toe = 0;  // ephemeris reference epoch (GPST)
  double toe_sow = 0;  // toe in seconds of the system's own week (BDT for BeiDou)
  double af0 = 0, af1 = 0, af2 = 0;
  double sqrt_a = 0, e = 0, i0 = 0, omega0 = 0, omega = 0, m0 = 0;
  double delta_n = 0, idot = 0, omega_dot = 0;
  double cuc = 0, cus = 0, crc = 0, crs = 0, cic = 0, cis = 0;
  double tgd = 0;  // group delay (s): GPS TGD, Galileo BGD E1/E5a, BeiDou TGD1
  int iode = 0;
  int health = 0;  // 0: healthy
  int source_line = 0;
};

// GLONASS: the state vector at tb in PZ-90, integrated with J2 and the lunisolar
// accelerations held constant (GLONASS ICD 2008, Appendix J).
struct GlonassEphemeris {
  SatId sat;
  GpsSeconds toe = 0;  // tb, converted from UTC(SU) to GPST
  double tau_n = 0;    // clock bias (s): satellite time - GLONASS time = -tau_n + gamma_n (t - tb)
  double gamma_n = 0;
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
  Vec3 acceleration_mps2 = Vec3::Zero();
  int health = 0;
  int frequency = 0;  // channel number k
  int source_line = 0;
};

Vec3 satellite_position(const KeplerEphemeris& eph, GpsSeconds t);
double satellite_clock_s(const KeplerEphemeris& eph, GpsSeconds t);  // with the relativistic term
Vec3 satellite_position(const GlonassEphemeris& eph, GpsSeconds t);
double satellite_clock_s(const GlonassEphemeris& eph, GpsSeconds t);

// BeiDou geostationary satellites (C01-C05, C59-C63) use their own rotation.
bool is_beidou_geo(const SatId& sat);

}  // namespace umbra::gnss
