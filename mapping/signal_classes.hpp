#pragma once
// The signal classes of the road-side cuboid model (seed 002, Section 3): LOS, NLOS, and BS
// (blocked: predicted by the ephemeris above the cut-off, not received), from a label column, a
// C/N0 threshold, an external NLOS flag, or the vector-tracking receiver's code-discriminator
// counter.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::mapping {

enum class SignalClass : std::uint8_t { los, nlos, blocked };
const char* signal_class_name(SignalClass c);

// A label: los and diffracted (the simulator's states that reach the antenna directly or over
// an edge) are LOS; nlos is NLOS; blocked or bs is BS; an empty label is nullopt (unclassified).
// Throws umbra::Error naming `where` for anything else.
std::optional<SignalClass> signal_class_from_label(std::string_view label,
                                                   const std::string& where);

// BS for a row not received, NLOS for a received one whose C/N0 is below `threshold_dbhz`, LOS
// at or above it; nullopt for a received row without a C/N0 (it cannot be classified).
std::vector<std::optional<SignalClass>> classify_by_cn0(std::span<const gnss::Observation> rows,
                                                        double threshold_dbhz);

// BS for a row not received; for received rows the flag: 1, true, yes or nlos is NLOS, 0, false,
// no or los is LOS, empty is unclassified; anything else throws naming `source`.
std::vector<std::optional<SignalClass>> classify_by_flag(std::span<const gnss::Observation> rows,
                                                         std::span<const std::string> flags,
                                                         const std::string& source);

// The VT receiver's NLOS detector (Section 3): per satellite (and per receiver when `receivers`
// is given), in windows of `window_s` from the satellite's first epoch, a received epoch whose
// code-discriminator output is below -threshold (chips; NLOS drives it strongly negative)
// increments a counter; when the counter exceeds `count` in a window, the window's received
// epochs are NLOS, otherwise LOS, and the counter restarts. Rows not received are BS. A received
// row with an empty discriminator does not count and is classified with its window.
struct DiscriminatorRule {
  double threshold_chips = 0.1;
  int count = 5;
  double window_s = 1.0;
};
std::vector<std::optional<SignalClass>> classify_by_discriminator(
    std::span<const gnss::Observation> rows, std::span<const std::string> discriminator,
    std::span<const std::uint32_t> receivers, const DiscriminatorRule& rule,
    const std::string& source);

}  // namespace umbra::mapping
