#include "voxel/voxel_map_dir.hpp"

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace umbra::voxel {
namespace {

constexpr const char* kFormatName = "umbra-voxel-map";

std::uint32_t parse_crc(const std::string& hex, const std::string& source) {
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(hex, &used, 16);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != hex.size() || hex.size() != 8 || v > 0xffffffffUL)
    fail("{}: crc32 '{}' is not 8 hex digits", source, hex);
  return static_cast<std::uint32_t>(v);
}

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  OutputFile out(path);
  {
    std::ofstream stream(out.temp_path(), std::ios::binary | std::ios::trunc);
    stream.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    stream.flush();
    if (!stream)
      fail("{}: cannot write ({} bytes; is the disk full?)", path.string(), bytes.size());
  }
  out.commit();
}

}  // namespace

bool is_voxel_map_dir(const std::filesystem::path& path) {
  std::string s = path.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s.size() > 4 && s.compare(s.size() - 4, 4, ".uvx") == 0;
}

void prepare_voxel_map_dir(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir) && !fs::is_directory(dir))
    fail("{}: exists and is not a directory (a .uvx map is a directory)", dir.string());
  if (fs::is_directory(dir) && !fs::exists(dir / "manifest.json") && !fs::is_empty(dir))
    fail("{}: is a directory with files but no manifest.json: not overwriting it", dir.string());
}

MapDirWrite::MapDirWrite(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  existed_ = std::filesystem::exists(dir_, ec);
  for (const auto& e : std::filesystem::directory_iterator(dir_ / "tiles", ec))
    before_.insert(e.path());
}

MapDirWrite::~MapDirWrite() {
  if (committed_) return;
  std::error_code ec;
  if (!existed_) {
    std::filesystem::remove_all(dir_, ec);
    return;
  }
  for (const auto& e : std::filesystem::directory_iterator(dir_ / "tiles", ec))
    if (before_.count(e.path()) == 0) std::filesystem::remove(e.path(), ec);
}

MapTileEntry write_voxel_map_tile(const BrickMap& bricks, TileId id, const TileBricks& members,
                                  const std::filesystem::path& dir, std::string& buffer) {
  namespace fs = std::filesystem;
  const fs::path tiles_dir = dir / "tiles";
  std::error_code ec;
  fs::create_directories(tiles_dir, ec);
  if (ec) fail("{}: cannot create the map directory: {}", dir.string(), ec.message());
  TileSummary t;
  encode_tile_into(buffer, bricks, id, members, /*with_touched=*/false, &t);
  const fs::path file = tiles_dir / fmt::format("{}_{}_{:08x}.uvt", id.x, id.y, t.crc32);
  // The CRC is in the name: a file of that name and size already holds these bytes, unless it
  // was damaged, which reading it back would say.
  bool present = fs::exists(file) && fs::file_size(file) == buffer.size();
  if (present) present = crc32_of(read_whole_file(file)) == t.crc32;
  if (!present) write_bytes(file, buffer);
  return {id.x,           id.y,    t.crc32,   buffer.size(),
          t.known_voxels, t.dense, t.uniform, t.occupied_voxels};
}

std::vector<MapTileEntry> write_voxel_map_tiles(const VoxelMap& map,
                                                const std::filesystem::path& dir,
                                                const std::function<bool(TileId)>& keep) {
  std::vector<MapTileEntry> entries;
  std::mutex entries_lock;
  tbb::enumerable_thread_specific<std::string> buffers;  // reused tile after tile
  // Tiles are encoded and written in parallel; the manifest lists them in (y, x) order.
  map.store->for_each_tile_concurrently(
      map.bricks, [&](TileId id, const BrickMap& bricks, const TileBricks& members) {
        if (keep && !keep(id)) return;
        const MapTileEntry entry = write_voxel_map_tile(bricks, id, members, dir, buffers.local());
        const std::lock_guard<std::mutex> hold(entries_lock);
        entries.push_back(entry);
      });
  return entries;
}

MapDirSummary write_voxel_map_manifest(const VoxelMap& map, const std::filesystem::path& dir,
                                       std::vector<MapTileEntry> entries) {
  namespace fs = std::filesystem;
  // The tiles in (y, x) order, as one process writes them.
  std::sort(entries.begin(), entries.end(), [](const MapTileEntry& a, const MapTileEntry& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  MapDirSummary s;
  nlohmann::ordered_json tiles = nlohmann::ordered_json::array();
  std::set<std::string> written;
  for (const MapTileEntry& t : entries) {
    const std::string name = fmt::format("{}_{}_{:08x}.uvt", t.x, t.y, t.crc32);
    written.insert(name);
    tiles.push_back({{"x", t.x},
                     {"y", t.y},
                     {"file", "tiles/" + name},
                     {"bytes", t.bytes},
                     {"crc32", fmt::format("{:08x}", t.crc32)},
                     {"known_voxels", t.known_voxels},
                     {"dense_bricks", t.dense},
                     {"uniform_bricks", t.uniform}});
    ++s.tiles;
    s.known_voxels += t.known_voxels;
    s.occupied_voxels += t.occupied_voxels;
    s.dense += t.dense;
    s.uniform += t.uniform;
    s.bytes += t.bytes;
  }

  const MapVolume& v = map.volume;
  nlohmann::ordered_json doc;
  doc["format"] = kFormatName;
  doc["version"] = kMapFormatVersion;
  doc["key"] = "floor((x - origin) / resolution) + 32768 per axis, as OctoMap's";
  doc["resolution_m"] = v.resolution;
  doc["origin"] = {v.origin[0], v.origin[1], v.origin[2]};
  doc["bounds"] = {v.bounds.min[0], v.bounds.min[1], v.bounds.min[2],
                   v.bounds.max[0], v.bounds.max[1], v.bounds.max[2]};
  doc["crs_wkt"] = v.crs_wkt;
  doc["update"] = to_string(map.rule);
  doc["clamp_min"] = map.clamp_min;
  doc["clamp_max"] = map.clamp_max;
  doc["brick_side"] = BrickMap::kBrickSide;
  doc["tile_bricks"] = kTileBricks;
  doc["tile_format_version"] = kTileFormatVersion;
  doc["known_voxels"] = s.known_voxels;
  doc["occupied_voxels"] = s.occupied_voxels;
  doc["tiles"] = std::move(tiles);
  const fs::path tiles_dir = dir / "tiles";
  std::error_code ec;
  fs::create_directories(tiles_dir, ec);  // a map without tiles
  write_bytes(dir / "manifest.json", doc.dump(1) + "\n");

  // Tiles the new manifest does not name (an earlier map's) go only now.
  for (const auto& entry : fs::directory_iterator(tiles_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".uvt" && written.count(name) == 0)
      fs::remove(entry.path(), ec);
  }
  return s;
}

MapDirSummary write_voxel_map_dir(const VoxelMap& map, const std::filesystem::path& dir) {
  prepare_voxel_map_dir(dir);
  MapDirWrite write(dir);
  const MapDirSummary s = write_voxel_map_manifest(map, dir, write_voxel_map_tiles(map, dir, {}));
  write.commit();
  return s;
}

void open_voxel_map_dir(const std::filesystem::path& dir, VoxelMap& map, bool lazy) {
  const std::filesystem::path manifest_path = dir / "manifest.json";
  const std::string source = manifest_path.string();
  if (!std::filesystem::exists(manifest_path))
    fail("{}: no manifest.json: not an umbra voxel map (.uvx)", dir.string());
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(read_whole_file(manifest_path));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON ({})", source, e.what());
  }
  try {
    if (doc.value("format", std::string{}) != kFormatName)
      fail("{}: 'format' is not \"{}\"", source, kFormatName);
    const int version = doc.at("version").get<int>();
    if (version != kMapFormatVersion)
      fail("{}: map format version {} (this umbra reads version {})", source, version,
           kMapFormatVersion);
    if (doc.at("brick_side").get<int>() != BrickMap::kBrickSide ||
        doc.at("tile_bricks").get<std::uint32_t>() != kTileBricks)
      fail("{}: bricks of {} voxels in tiles of {} bricks (this umbra uses {} and {})", source,
           doc.at("brick_side").get<int>(), doc.at("tile_bricks").get<int>(), BrickMap::kBrickSide,
           kTileBricks);
    const double res = doc.at("resolution_m").get<double>();
    if (std::fabs(res - map.volume.resolution) > 1e-9 * map.volume.resolution)
      fail("{}: its resolution is {:g} m, the map's {:g} m", source, res, map.volume.resolution);
    const auto origin = doc.at("origin").get<std::vector<double>>();
    if (origin.size() != 3 || origin[0] != map.volume.origin[0] ||
        origin[1] != map.volume.origin[1] || origin[2] != map.volume.origin[2])
      fail(
          "{}: its origin is not the map's ({:.3f}, {:.3f}, {:.3f}): give --origin as the map "
          "was made",
          source, map.volume.origin[0], map.volume.origin[1], map.volume.origin[2]);
    const std::string rule = doc.at("update").get<std::string>();
    if (rule != "octomap" && rule != "noisy-or")
      fail("{}: 'update' is '{}', not octomap or noisy-or", source, rule);
    map.rule = rule == "octomap" ? UpdateRule::octomap : UpdateRule::noisy_or;
    map.clamp_min = doc.at("clamp_min").get<float>();
    map.clamp_max = doc.at("clamp_max").get<float>();
    std::uint64_t known = 0;
    for (const auto& t : doc.at("tiles")) {
      const TileId id{t.at("x").get<std::uint32_t>(), t.at("y").get<std::uint32_t>()};
      const std::string file = t.at("file").get<std::string>();
      if (file.find("..") != std::string::npos || file.empty() || file[0] == '/')
        fail("{}: tile file '{}' is not inside the map", source, file);
      const std::uint32_t crc = parse_crc(t.at("crc32").get<std::string>(), source);
      const std::uint64_t tile_known = t.at("known_voxels").get<std::uint64_t>();
      map.store->add_backing(id, dir / file, crc, tile_known,
                             t.at("dense_bricks").get<std::uint64_t>(),
                             t.at("uniform_bricks").get<std::uint64_t>());
      known += tile_known;
    }
    if (known != doc.at("known_voxels").get<std::uint64_t>())
      fail("{}: its tiles hold {} voxels, 'known_voxels' says {}", source, known,
           doc.at("known_voxels").get<std::uint64_t>());
  } catch (const nlohmann::json::exception& e) {
    fail("{}: {}", source, e.what());
  }
  if (!lazy) map.store->load_all(map.bricks);
}

}  // namespace umbra::voxel
