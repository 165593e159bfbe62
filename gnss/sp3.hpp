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
  // Lagrange interpolation over 10 epochs around t (ECEF at t), all of them inside one run of
  // evenly spaced epochs (no step over 1.5 times the file's median interval) that contains t.
  // nullopt outside the tabulated span, inside a gap of missing epochs, where the run holds
  // fewer than 10 epochs (or the whole file, if shorter), or where a window position is missing:
  // RTKLIB likewise refuses beyond its node span rather than bridging a gap.
  std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const override;
  double nominal_interval_s() const { return interval_; }

 private:
  void index_runs();
  double interval_ = 0;
  std::vector<int> run_first_, run_last_;  // per epoch: the first and last epoch of its run
  char version_ = 'c';
  std::vector<GpsSeconds> epochs_;
  std::map<SatId, std::vector<Vec3>> positions_;  // per epoch; NaN: missing
};

}  // namespace umbra::gnss
