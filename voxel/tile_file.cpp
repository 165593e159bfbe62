#include "voxel/tile_file.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <fstream>

#include "core/error.hpp"

namespace umbra::voxel {
namespace {

static_assert(std::endian::native == std::endian::little,
              "tile files are little-endian and written by memcpy");

constexpr char kMagic[8] = {'U', 'M', 'B', 'R', 'A', 'V', 'O', 'X'};
constexpr std::size_t kHeaderBytes = 56;
constexpr std::uint16_t kFlagTouched = 1;
constexpr std::size_t kUniformRecord = 16;  // key, value, flags

struct Header {
  std::uint16_t version = kTileFormatVersion, flags = 0;
  std::uint32_t tile_bricks = kTileBricks;
  std::uint32_t tile_x = 0, tile_y = 0;
  std::uint32_t dense = 0, uniform = 0;
  std::uint64_t known_voxels = 0, payload_bytes = 0;
  std::uint32_t payload_crc = 0;
};

template <class T>
void put(std::string& out, const T& v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& source) : bytes_(bytes), source_(source) {}
  template <class T>
  T get() {
    if (bytes_.size() - pos_ < sizeof(T))
      fail("{}: truncated at byte {} (a tile file of {} bytes)", source_, pos_, bytes_.size());
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void copy(void* to, std::size_t n) {
    if (bytes_.size() - pos_ < n)
      fail("{}: truncated at byte {} (a tile file of {} bytes)", source_, pos_, bytes_.size());
    std::memcpy(to, bytes_.data() + pos_, n);
    pos_ += n;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::string_view bytes_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

std::string encode_header(const Header& h) {
  std::string out(kMagic, sizeof kMagic);
  out.reserve(kHeaderBytes);
  put(out, h.version);
  put(out, h.flags);
  put(out, h.tile_bricks);
  put(out, h.tile_x);
  put(out, h.tile_y);
  put(out, h.dense);
  put(out, h.uniform);
  put(out, h.known_voxels);
  put(out, h.payload_bytes);
  put(out, h.payload_crc);
  put(out, crc32_of(out));
  return out;
}

}  // namespace

std::uint32_t crc32_of(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large buffers in pieces.
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), static_cast<uInt>(n));
    at += n;
  }
  return static_cast<std::uint32_t>(crc);
}

std::string read_whole_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail("{}: cannot open", path.string());
  const std::streamoff size = in.tellg();
  if (size < 0) {  // not a regular file: read to its end
    in.clear();
    in.seekg(0);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) fail("{}: read error", path.string());
    return bytes;
  }
  // In one read (a tile is megabytes: not a character at a time).
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(bytes.data(), size);
  if (in.bad() || in.gcount() != size)
    fail("{}: read error at byte {} of {}", path.string(), in.gcount(), size);
  return bytes;
}

std::unordered_map<std::uint64_t, TileBricks> group_by_tile(const BrickMap& map) {
  std::unordered_map<std::uint64_t, TileBricks> tiles;
  map.for_each_dense([&](BrickMap::BrickKey key, std::uint32_t b) {
    tiles[tile_of(key).packed()].dense.push_back(b);
  });
  map.for_each_uniform([&](BrickMap::BrickKey key, const BrickMap::Uniform&) {
    tiles[tile_of(key).packed()].uniform.push_back(key);
  });
  return tiles;
}

std::uint64_t occupied_voxels(const BrickMap& map, const TileBricks& bricks) {
  std::uint64_t n = 0;
  for (const std::uint32_t b : bricks.dense) {
    const BrickMap::Mask known = map.known_mask(b);
    const std::span<const float> v = map.brick_values(b);
    for (int i = 0; i < BrickMap::kBrickVoxels; ++i)
      n += ((known[i >> 6] >> (i & 63)) & 1u) & static_cast<unsigned>(v[i] >= 0.0f);
  }
  for (const BrickMap::BrickKey k : bricks.uniform)
    n += map.find_uniform(k)->value >= 0.0f ? BrickMap::kBrickVoxels : 0;
  return n;
}

std::string encode_tile(const BrickMap& map, TileId tile, const TileBricks& bricks,
                        bool with_touched, TileSummary* summary) {
  std::string file;
  encode_tile_into(file, map, tile, bricks, with_touched, summary);
  return file;
}

void encode_tile_into(std::string& payload, const BrickMap& map, TileId tile,
                      const TileBricks& bricks, bool with_touched, TileSummary* summary) {
  std::vector<std::pair<BrickMap::BrickKey, std::uint32_t>> dense;
  dense.reserve(bricks.dense.size());
  for (const std::uint32_t b : bricks.dense) dense.emplace_back(map.key_of_brick(b), b);
  std::sort(dense.begin(), dense.end());
  std::vector<BrickMap::BrickKey> uniform = bricks.uniform;
  std::sort(uniform.begin(), uniform.end());

  Header h;
  h.flags = with_touched ? kFlagTouched : 0;
  h.tile_x = tile.x;
  h.tile_y = tile.y;
  h.dense = static_cast<std::uint32_t>(dense.size());
  h.uniform = static_cast<std::uint32_t>(uniform.size());
  // The header's room first, filled in once the payload's size and CRC are known: a tile is
  // tens of megabytes, not to be copied behind its header.
  payload.assign(kHeaderBytes, '\0');
  payload.reserve(kHeaderBytes + uniform.size() * kUniformRecord +
                  dense.size() * (8 + (with_touched ? 2 : 1) * sizeof(BrickMap::Mask)) +
                  dense.size() * BrickMap::kBrickVoxels * sizeof(float));
  std::array<float, BrickMap::kBrickVoxels> known_values;
  std::uint64_t occupied = 0;
  for (const BrickMap::BrickKey key : uniform) {
    if (!(tile_of(key) == tile)) fail("brick {:#x} is not in tile {},{}", key, tile.x, tile.y);
    const BrickMap::Uniform& u = *map.find_uniform(key);
    put(payload, key);
    put(payload, u.value);
    put(payload, std::uint32_t{with_touched && u.touched ? 1u : 0u});
    h.known_voxels += BrickMap::kBrickVoxels;
    occupied += u.value >= 0.0f ? BrickMap::kBrickVoxels : 0;
  }
  for (const auto& [key, b] : dense) {
    if (!(tile_of(key) == tile)) fail("brick {:#x} is not in tile {},{}", key, tile.x, tile.y);
    const BrickMap::Mask known = map.known_mask(b);
    put(payload, key);
    for (const std::uint64_t w : known) {
      put(payload, w);
      h.known_voxels += static_cast<std::uint64_t>(std::popcount(w));
    }
    if (with_touched)
      for (const std::uint64_t w : map.touched_mask(b)) put(payload, w);
    // Only the known voxels' values, in voxel order (by the mask's set bits: a city map's
    // bricks know a tenth of their voxels).
    const std::span<const float> v = map.brick_values(b);
    std::size_t n = 0;
    for (std::size_t w = 0; w < known.size(); ++w)
      for (std::uint64_t bits = known[w]; bits != 0; bits &= bits - 1) {
        const float value = v[w * 64 + static_cast<std::size_t>(std::countr_zero(bits))];
        known_values[n++] = value;
        occupied += static_cast<std::size_t>(value >= 0.0f);
      }
    payload.append(reinterpret_cast<const char*>(known_values.data()), n * sizeof(float));
  }
  const std::string_view body = std::string_view(payload).substr(kHeaderBytes);
  h.payload_bytes = body.size();
  h.payload_crc = crc32_of(body);
  const std::string header = encode_header(h);
  payload.replace(0, kHeaderBytes, header);
  if (summary != nullptr) {
    summary->tile = tile;
    summary->known_voxels = h.known_voxels;
    summary->dense = h.dense;
    summary->uniform = h.uniform;
    summary->occupied_voxels = occupied;
    // The file's CRC from its two parts' (zlib's crc32_combine): one pass over the payload.
    summary->crc32 = static_cast<std::uint32_t>(
        crc32_combine(crc32_of(header), h.payload_crc, static_cast<z_off_t>(body.size())));
  }
}

TileSummary decode_tile(std::string_view bytes, const std::string& source, BrickMap& into,
                        const TileId* expected) {
  if (bytes.size() < kHeaderBytes)
    fail("{}: truncated at byte {} (a tile file has a {}-byte header)", source, bytes.size(),
         kHeaderBytes);
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    fail("{}: not an umbra voxel tile (no UMBRAVOX magic at byte 0)", source);
  Reader r(bytes, source);
  for (std::size_t i = 0; i < sizeof kMagic; ++i) r.get<char>();
  Header h;
  h.version = r.get<std::uint16_t>();
  if (h.version != kTileFormatVersion)
    fail("{}: tile format version {} (this umbra reads version {})", source, h.version,
         kTileFormatVersion);
  h.flags = r.get<std::uint16_t>();
  h.tile_bricks = r.get<std::uint32_t>();
  h.tile_x = r.get<std::uint32_t>();
  h.tile_y = r.get<std::uint32_t>();
  h.dense = r.get<std::uint32_t>();
  h.uniform = r.get<std::uint32_t>();
  h.known_voxels = r.get<std::uint64_t>();
  h.payload_bytes = r.get<std::uint64_t>();
  h.payload_crc = r.get<std::uint32_t>();
  const std::uint32_t header_crc = r.get<std::uint32_t>();
  if (crc32_of(bytes.substr(0, kHeaderBytes - 4)) != header_crc)
    fail("{}: the header's checksum does not match (byte 52): the file is damaged", source);
  if (h.tile_bricks != kTileBricks)
    fail("{}: tiles of {} bricks (this umbra writes and reads {})", source, h.tile_bricks,
         kTileBricks);
  if ((h.flags & ~kFlagTouched) != 0) fail("{}: unknown flags {:#x} at byte 10", source, h.flags);
  const bool with_touched = h.flags & kFlagTouched;
  if (bytes.size() != kHeaderBytes + h.payload_bytes)
    fail("{}: {} bytes, the header says {} (truncated or extended at byte {})", source,
         bytes.size(), kHeaderBytes + h.payload_bytes,
         std::min<std::size_t>(bytes.size(), kHeaderBytes + h.payload_bytes));
  if (crc32_of(bytes.substr(kHeaderBytes)) != h.payload_crc)
    fail("{}: the payload's checksum does not match: the file is damaged", source);
  const TileId tile{h.tile_x, h.tile_y};
  if (expected != nullptr && !(tile == *expected))
    fail("{}: holds tile {},{} where tile {},{} was expected", source, tile.x, tile.y, expected->x,
         expected->y);

  std::uint64_t known_voxels = 0;
  BrickMap::BrickKey previous = 0;
  bool first = true;
  const auto check_key = [&](BrickMap::BrickKey key, std::size_t at) {
    if (!(tile_of(key) == tile))
      fail("{}: brick {:#x} at byte {} lies outside tile {},{}", source, key, at, tile.x, tile.y);
    if (!first && key <= previous)
      fail("{}: brick {:#x} at byte {} is out of order", source, key, at);
    if (into.has_brick(key))
      fail("{}: brick {:#x} at byte {} is already in the map", source, key, at);
    first = false;
    previous = key;
  };
  for (std::uint32_t i = 0; i < h.uniform; ++i) {
    const std::size_t at = r.pos();
    const auto key = r.get<BrickMap::BrickKey>();
    check_key(key, at);
    BrickMap::Uniform u;
    u.value = r.get<float>();
    u.touched = r.get<std::uint32_t>() & 1u;
    into.insert_uniform(key, u);
    known_voxels += BrickMap::kBrickVoxels;
  }
  first = true;
  float values[BrickMap::kBrickVoxels];
  for (std::uint32_t i = 0; i < h.dense; ++i) {
    const std::size_t at = r.pos();
    const auto key = r.get<BrickMap::BrickKey>();
    check_key(key, at);
    BrickMap::Mask known{}, touched{};
    int count = 0;
    for (std::uint64_t& w : known) {
      w = r.get<std::uint64_t>();
      count += std::popcount(w);
    }
    if (count == 0) fail("{}: brick {:#x} at byte {} knows no voxel", source, key, at);
    known_voxels += static_cast<std::uint64_t>(count);
    if (with_touched)
      for (std::uint64_t& w : touched) w = r.get<std::uint64_t>();
    float packed[BrickMap::kBrickVoxels];
    r.copy(packed, static_cast<std::size_t>(count) * sizeof(float));
    std::fill(std::begin(values), std::end(values), 0.0f);
    int k = 0;
    for (std::size_t w = 0; w < known.size(); ++w)
      for (std::uint64_t bits = known[w]; bits != 0; bits &= bits - 1)
        values[w * 64 + static_cast<std::size_t>(std::countr_zero(bits))] = packed[k++];
    into.insert_dense(key, values, known, touched);
  }
  if (r.pos() != bytes.size())
    fail("{}: {} bytes left over after the last brick (byte {})", source, bytes.size() - r.pos(),
         r.pos());
  if (known_voxels != h.known_voxels)
    fail("{}: holds {} known voxels, its header says {}", source, known_voxels, h.known_voxels);
  // The file's CRC from its two parts' (zlib's crc32_combine): the payload's is known.
  const auto file_crc = static_cast<std::uint32_t>(
      crc32_combine(crc32_of(bytes.substr(0, kHeaderBytes)), h.payload_crc,
                    static_cast<z_off_t>(h.payload_bytes)));
  return {tile, known_voxels, h.dense, h.uniform, file_crc};
}

}  // namespace umbra::voxel
