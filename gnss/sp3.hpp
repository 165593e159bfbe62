#pragma once
// SP3-c/d precise orbits and their Lagrange interpolation.
#include <filesystem>
#include <map>
#include <optional>
#include <vector>

#include "gnss/geodesy.hpp"
#include "gnss/orbits.hpp"
#include "gnss/satellite.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {

class Sp3 final : public OrbitSource {
 public:
  static Sp3 read(const std::filesystem::path& path);

  char version() const { return version_; }                          // 'c' or 'd' (also 'a', 'b')
  const std::vector<GpsSeconds>& epochs() const { return epochs_; }  // GPST
  std::vector<SatId> satellites() const override;
  // Tabulated position at epoch index i (ECEF m), nullopt where the file has none.
  std::optional<Vec3> at_epoch(const SatId& sat, std::size_t i) const;
  // Lagrange interpolation over up to 10 epochs around t (ECEF at t); nullopt outside the
  // tabulated span or where the window has a gap.
  std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const override;

 private:
  char version_ = 'c';
  std::vector<GpsSeconds> epochs_;
  std::map<SatId, std::vector<Vec3>> positions_;  // per epoch; NaN: missing
};

}  // namespace umbra::gnss
