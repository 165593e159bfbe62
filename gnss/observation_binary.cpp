#include "gnss/observation_binary.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "core/error.hpp"
#include "gnss/observation_csv.hpp"

namespace umbra::gnss {

static_assert(std::endian::native == std::endian::little,
              "the binary observation table is little-endian, as written and read here");

namespace {

constexpr std::int16_t kMissingCn0 = std::numeric_limits<std::int16_t>::min();
// Format 3: received, but the file recorded no C/N0.
constexpr std::int16_t kUnknownCn0 = std::numeric_limits<std::int16_t>::min() + 1;

template <class T>
void put(std::ostream& out, T v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}

template <class T>
bool take(std::istream& in, T& v) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&v), sizeof v));
}

std::int16_t hundredths(double v) { return static_cast<std::int16_t>(std::lround(v * 100.0)); }

}  // namespace

ObservationBinaryWriter::ObservationBinaryWriter(std::ostream& out) : out_(out) {
  out_.write(kObservationMagic, 8);
  put(out_, kObservationFormat);
  put(out_, std::uint32_t{0});
}

ObservationBinaryWriter::~ObservationBinaryWriter() = default;

void ObservationBinaryWriter::write(const Observation& o) {
  if (!epoch_.empty() && (epoch_.front().time != o.time || epoch_.front().receiver != o.receiver ||
                          epoch_.size() == 65535))
    flush();
  epoch_.push_back(o);
}

void ObservationBinaryWriter::finish() { flush(); }

void ObservationBinaryWriter::flush() {
  if (epoch_.empty()) return;
  const Observation& first = epoch_.front();
  put(out_, first.time);
  put(out_, first.receiver.x());
  put(out_, first.receiver.y());
  put(out_, first.receiver.z());
  put(out_, static_cast<std::uint16_t>(epoch_.size()));
  for (const Observation& o : epoch_) {
    put(out_, static_cast<char>(o.sat.system));
    put(out_, static_cast<std::uint16_t>(o.sat.prn));
    put(out_, static_cast<std::uint16_t>(std::lround(o.az_deg * 100.0) % 36000));
    put(out_, hundredths(o.el_deg));
    put(out_, o.missing() ? kMissingCn0 : o.has_cn0() ? hundredths(o.cn0_dbhz) : kUnknownCn0);
  }
  epoch_.clear();
}

bool is_observation_binary(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  return in.read(magic, 8) && std::memcmp(magic, kObservationMagic, 8) == 0;
}

std::vector<Observation> read_observation_binary(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("{}: cannot open", path.string());
  char magic[8];
  std::uint32_t format = 0, reserved = 0;
  if (!in.read(magic, 8) || std::memcmp(magic, kObservationMagic, 8) != 0 || !take(in, format) ||
      !take(in, reserved))
    fail("{}: not a binary observation table (no UMBRAOBS header)", path.string());
  if (format != kObservationFormat && format != 2)  // 2: no unknown-C/N0 rows yet
    fail("{}: binary observation table format {}; this umbra reads formats 2 and {}", path.string(),
         format, kObservationFormat);
  std::vector<Observation> rows;
  std::uint64_t epochs = 0;
  while (in.peek() != std::char_traits<char>::eof()) {
    const auto at = static_cast<long long>(in.tellg());
    double t = 0, x = 0, y = 0, z = 0;
    std::uint16_t count = 0;
    if (!take(in, t) || !take(in, x) || !take(in, y) || !take(in, z) || !take(in, count))
      fail("{}: truncated epoch header at byte {}", path.string(), at);
    const Vec3 receiver(x, y, z);
    if (!std::isfinite(t) || !receiver.allFinite() || count == 0)
      fail("{}: damaged epoch header at byte {}", path.string(), at);
    for (std::uint16_t k = 0; k < count; ++k) {
      char letter = 0;
      std::uint16_t prn = 0;
      std::uint16_t az = 0;
      std::int16_t el = 0, cn0 = 0;
      if (!take(in, letter) || !take(in, prn) || !take(in, az) || !take(in, el) || !take(in, cn0))
        fail("{}: truncated in epoch {} (byte {})", path.string(), epochs, at);
      const auto system = system_from_letter(letter);
      if (!system || prn < 1 || az >= 36000 || el < -9000 || el > 9000)
        fail("{}: damaged row {} of epoch {} (byte {})", path.string(), k, epochs, at);
      rows.push_back({t,
                      {*system, prn},
                      az / 100.0,
                      el / 100.0,
                      cn0 == kMissingCn0 || cn0 == kUnknownCn0 ? NAN : cn0 / 100.0,
                      receiver,
                      cn0 != kMissingCn0});
    }
    ++epochs;
  }
  if (rows.empty()) fail("{}: no observations after the header", path.string());
  return rows;
}

std::vector<Observation> read_observation_table(const std::filesystem::path& path,
                                                const ReceiverToEcef& to_ecef,
                                                ReceiverColumn* receivers,
                                                std::vector<TextColumn>* text_columns) {
  if (receivers) *receivers = {};
  if (!is_observation_binary(path))
    return read_observation_csv(path, to_ecef, receivers, text_columns);
  if (text_columns)
    for (TextColumn& c : *text_columns) c.found = false, c.values.clear();
  return read_observation_binary(path);
}

}  // namespace umbra::gnss
