#include "positioning/map_tiles.hpp"

#include <cpl_compressor.h>
#include <cpl_vsi.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "core/progress.hpp"
#include "gnss/dsm_frame.hpp"

namespace umbra::positioning {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Json = nlohmann::json;

const char* gdal_codec(const std::string& name) {
  if (name == "deflate") return "zlib";
  if (name == "zstd") return "zstd";
  return nullptr;
}

Bytes compress(const Bytes& raw, const std::string& codec) {
  const char* id = gdal_codec(codec);
  if (!id || raw.empty()) return raw;
  const CPLCompressor* c = CPLGetCompressor(id);
  if (!c) fail("GDAL has no {} compressor", codec);
  void* out = nullptr;
  std::size_t size = 0;
  if (!c->pfnFunc(raw.data(), raw.size(), &out, &size, nullptr, c->user_data))
    fail("{} compression failed", codec);
  Bytes result(static_cast<std::uint8_t*>(out), static_cast<std::uint8_t*>(out) + size);
  VSIFree(out);
  return result;
}

Bytes decompress(const Bytes& packed, std::size_t raw_size, const std::string& codec,
                 const std::string& source) {
  const char* id = gdal_codec(codec);
  if (!id) {
    if (packed.size() != raw_size)
      fail("{}: a tile part has {} bytes, not {}", source, packed.size(), raw_size);
    return packed;
  }
  if (raw_size == 0) return {};
  const CPLCompressor* d = CPLGetDecompressor(id);
  if (!d) fail("GDAL has no {} decompressor", codec);
  Bytes out(raw_size);
  void* buffer = out.data();
  std::size_t size = raw_size;
  if (!d->pfnFunc(packed.data(), packed.size(), &buffer, &size, nullptr, d->user_data) ||
      size != raw_size)
    fail("{}: a tile part does not decompress ({}), the file is damaged", source, codec);
  return out;
}

void put_code(std::uint8_t* out, std::size_t k, std::uint16_t code) {
  const std::size_t byte = (k / 2) * 3;
  if (k % 2 == 0) {
    out[byte] = static_cast<std::uint8_t>(code >> 4);
    out[byte + 1] = static_cast<std::uint8_t>((out[byte + 1] & 0x0F) | ((code & 0x0F) << 4));
  } else {
    out[byte + 1] = static_cast<std::uint8_t>((out[byte + 1] & 0xF0) | (code >> 8));
    out[byte + 2] = static_cast<std::uint8_t>(code & 0xFF);
  }
}

std::uint16_t get_code(const std::uint8_t* in, std::size_t k) {
  const std::size_t byte = (k / 2) * 3;
  if (k % 2 == 0) return static_cast<std::uint16_t>((in[byte] << 4) | (in[byte + 1] >> 4));
  return static_cast<std::uint16_t>(((in[byte + 1] & 0x0F) << 8) | in[byte + 2]);
}

}  // namespace

// The tile grid over the DSM and the lattice nodes in each tile.
struct TileGrid {
  double ox = 0, oy = 0, tile_m = 100;  // the DSM's north-west corner
  Lattice lattice;
  std::int64_t tiles_x = 0, tiles_y = 0;
  std::int64_t i_lo(std::int64_t tx) const {
    return static_cast<std::int64_t>(
        std::ceil((ox + static_cast<double>(tx) * tile_m - lattice.x0) / lattice.spacing - 1e-9));
  }
  std::int64_t j_hi(std::int64_t ty) const {
    return static_cast<std::int64_t>(
        std::floor((oy - static_cast<double>(ty) * tile_m - lattice.y0) / lattice.spacing + 1e-9));
  }
  std::int64_t tile_x(std::int64_t i) const {
    return static_cast<std::int64_t>(std::floor((lattice.x(i) - ox) / tile_m + 1e-9));
  }
  std::int64_t tile_y(std::int64_t j) const {
    return static_cast<std::int64_t>(std::floor((oy - lattice.y(j)) / tile_m + 1e-9));
  }
  std::int64_t columns(std::int64_t tx) const { return i_lo(tx + 1) - i_lo(tx); }
  std::int64_t rows(std::int64_t ty) const { return j_hi(ty) - j_hi(ty + 1); }
};

void TileSettings::validate(double grid_m) const {
  if (compression != "none" && compression != "deflate" && compression != "zstd")
    fail("--compression '{}' is unknown (none, deflate, zstd)", compression);
  if (!(tile_m >= 10 && tile_m <= 10000)) fail("--tile {} m: use 10 to 10000 m", tile_m);
  if (!(terrain_cell_m > 0) ||
      std::abs(tile_m / terrain_cell_m - std::round(tile_m / terrain_cell_m)) > 1e-9)
    fail("--terrain-cell {} m must divide --tile {} m", terrain_cell_m, tile_m);
  if (std::abs(tile_m / grid_m - std::round(tile_m / grid_m)) > 1e-9)
    fail("--grid {} m must divide --tile {} m", grid_m, tile_m);
  if (!(terrain_step_m >= 0.001 && terrain_step_m <= 10))
    fail("--terrain-step {} m: use 0.001 to 10 m", terrain_step_m);
}

// ---------------------------------------------------------------------------------------------
// Reading

class TileFile {
 public:
  explicit TileFile(const std::filesystem::path& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) fail("{}: cannot open", path.string());
    char magic[8] = {};
    std::uint32_t format = 0, length = 0;
    in_.read(magic, 8);
    in_.read(reinterpret_cast<char*>(&format), 4);
    in_.read(reinterpret_cast<char*>(&length), 4);
    if (!in_ || std::memcmp(magic, kTileMagic, 8) != 0)
      fail("{}: not an umbra tile file (no UMBRATIL header)", path.string());
    if (format != kTileFormat)
      fail("{}: tile format {} (this umbra reads format {})", path.string(), format, kTileFormat);
    std::string text(length, '\0');
    in_.read(text.data(), length);
    if (!in_) fail("{}: truncated in its header", path.string());
    try {
      header_ = Json::parse(text);
      grid_.ox = header_.at("origin").at(0);
      grid_.oy = header_.at("origin").at(1);
      grid_.tile_m = header_.at("tile_m");
      grid_.lattice = {header_.at("lattice").at(0), header_.at("lattice").at(1),
                       header_.at("grid_m")};
      grid_.tiles_x = header_.at("tiles_x");
      grid_.tiles_y = header_.at("tiles_y");
      crs_ = header_.at("crs").get<std::string>();
      codec_ = header_.at("compression").get<std::string>();
      step_deg_ = header_.at("azimuth_step_deg");
      azimuths_ = header_.at("azimuths");
      terrain_cell_ = header_.at("terrain_cell_m");
      terrain_step_ = header_.at("terrain_step_m");
      antenna_ = header_.at("observer_height_m");
      convergence_ = header_.at("grid_convergence_deg");
      for (const auto& t : header_.at("tiles")) index_[{t.at("tx"), t.at("ty")}] = t;
    } catch (const std::exception& e) {
      fail("{}: damaged tile header ({})", path.string(), e.what());
    }
    data_start_ = 16 + length;
  }
  const Json& header() const { return header_; }
  const TileGrid& grid() const { return grid_; }
  const std::string& crs() const { return crs_; }
  int azimuths() const { return azimuths_; }
  double step_deg() const { return step_deg_; }
  double terrain_cell() const { return terrain_cell_; }
  double antenna() const { return antenna_; }
  double convergence_deg() const { return convergence_; }

  struct Decoded {
    std::vector<float> terrain;          // rows from north
    std::int64_t columns = 0, rows = 0;  // lattice nodes
    std::vector<std::int32_t> slot;      // per node: position index or -1
    Bytes boundaries;                    // position-major, azimuths per position
  };

  // nullptr for a tile outside the file.
  const Decoded* tile(std::int64_t tx, std::int64_t ty) {
    const auto key = std::pair{tx, ty};
    if (auto it = cache_.find(key); it != cache_.end()) return &it->second;
    const auto entry = index_.find(key);
    if (entry == index_.end()) return nullptr;
    const Json& t = entry->second;
    Decoded d;
    d.columns = grid_.columns(tx);
    d.rows = grid_.rows(ty);
    const Bytes terrain = part(t.at("terrain"));
    const auto cells = static_cast<std::size_t>(std::llround(grid_.tile_m / terrain_cell_));
    if (terrain.size() != 4 + (cells * cells * 3 + 1) / 2)
      fail("{}: tile {},{}: terrain part of {} bytes", path_.string(), tx, ty, terrain.size());
    float origin = 0;
    std::memcpy(&origin, terrain.data(), 4);
    d.terrain.resize(cells * cells);
    for (std::size_t k = 0; k < d.terrain.size(); ++k) {
      const std::uint16_t code = get_code(terrain.data() + 4, k);
      d.terrain[k] =
          code == kTerrainNoData ? NAN : origin + static_cast<float>(code * terrain_step_);
    }
    const Bytes b = part(t.at("boundaries"));
    const auto nodes = static_cast<std::size_t>(d.columns * d.rows);
    const std::size_t bitmap = (nodes + 7) / 8;
    const std::size_t positions = t.at("positions");
    if (b.size() != bitmap + positions * static_cast<std::size_t>(azimuths_))
      fail("{}: tile {},{}: boundary part of {} bytes", path_.string(), tx, ty, b.size());
    d.slot.assign(nodes, -1);
    std::int32_t next = 0;
    for (std::size_t k = 0; k < nodes; ++k)
      if (b[k / 8] & (1u << (k % 8))) d.slot[k] = next++;
    if (static_cast<std::size_t>(next) != positions)
      fail("{}: tile {},{}: bitmap and position count disagree", path_.string(), tx, ty);
    d.boundaries.resize(positions * static_cast<std::size_t>(azimuths_));
    for (int a = 0; a < azimuths_; ++a)
      for (std::size_t p = 0; p < positions; ++p)
        d.boundaries[p * static_cast<std::size_t>(azimuths_) + static_cast<std::size_t>(a)] =
            b[bitmap + static_cast<std::size_t>(a) * positions + p];
    return &cache_.emplace(key, std::move(d)).first->second;
  }

 private:
  Bytes part(const Json& where) {
    const std::uint64_t offset = where.at(0), size = where.at(1), raw = where.at(2);
    Bytes packed(size);
    in_.seekg(static_cast<std::streamoff>(data_start_ + offset));
    in_.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(size));
    if (!in_)
      fail("{}: truncated (a tile part at byte {} is missing)", path_.string(),
           data_start_ + offset);
    return decompress(packed, raw, codec_, path_.string());
  }
  std::filesystem::path path_;
  std::ifstream in_;
  Json header_;
  TileGrid grid_;
  std::string crs_, codec_;
  double step_deg_ = 1, terrain_cell_ = 5, terrain_step_ = 0.1, antenna_ = 1.5, convergence_ = 0;
  int azimuths_ = 360;
  std::uint64_t data_start_ = 0;
  std::map<std::pair<std::int64_t, std::int64_t>, Json> index_;
  std::map<std::pair<std::int64_t, std::int64_t>, Decoded> cache_;
};

bool is_tile_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::memcmp(magic, kTileMagic, 8) == 0;
}

namespace {

struct NodeInTile {
  std::int64_t tx, ty, column, row;
};

NodeInTile locate(const TileGrid& g, std::int64_t i, std::int64_t j) {
  const std::int64_t tx = g.tile_x(i), ty = g.tile_y(j);
  return {tx, ty, i - g.i_lo(tx), g.j_hi(ty) - j};
}

double terrain_at(const TileGrid& g, const TileFile::Decoded& d, double cell_m, std::int64_t tx,
                  std::int64_t ty, double x, double y) {
  const auto cells = static_cast<std::int64_t>(std::llround(g.tile_m / cell_m));
  const auto q = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(
          std::floor((x - g.ox - static_cast<double>(tx) * g.tile_m) / cell_m)),
      0, cells - 1);
  const auto r = std::clamp<std::int64_t>(
      static_cast<std::int64_t>(
          std::floor((g.oy - static_cast<double>(ty) * g.tile_m - y) / cell_m)),
      0, cells - 1);
  return d.terrain[static_cast<std::size_t>(r * cells + q)];
}

}  // namespace

TileBoundaries::TileBoundaries(const std::filesystem::path& path)
    : file_(std::make_unique<TileFile>(path)) {}
TileBoundaries::~TileBoundaries() = default;
const Lattice& TileBoundaries::lattice() const { return file_->grid().lattice; }
int TileBoundaries::azimuth_count() const { return file_->azimuths(); }
double TileBoundaries::azimuth_step_deg() const { return file_->step_deg(); }
const std::string& TileBoundaries::crs_wkt() const { return file_->crs(); }
double TileBoundaries::grid_convergence_deg() const { return file_->convergence_deg(); }

std::vector<CandidateCell> TileBoundaries::candidates(
    std::span<const std::pair<std::int64_t, std::int64_t>> cells) {
  const auto start = std::chrono::steady_clock::now();
  const TileGrid& g = file_->grid();
  std::vector<CandidateCell> out(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const auto [i, j] = cells[k];
    const NodeInTile n = locate(g, i, j);
    const TileFile::Decoded* d = file_->tile(n.tx, n.ty);
    if (!d || n.column < 0 || n.row < 0 || n.column >= d->columns || n.row >= d->rows) continue;
    const std::int32_t slot = d->slot[static_cast<std::size_t>(n.row * d->columns + n.column)];
    if (slot < 0) continue;
    const double ground =
        terrain_at(g, *d, file_->terrain_cell(), n.tx, n.ty, g.lattice.x(i), g.lattice.y(j));
    out[k].boundary = d->boundaries.data() +
                      static_cast<std::size_t>(slot) * static_cast<std::size_t>(file_->azimuths());
    out[k].z = ground + file_->antenna();
    ++read_;
  }
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

// ---------------------------------------------------------------------------------------------
// Packing

namespace {

// Per terrain cell of a tile: the mean of the DTM cells whose centres fall in it, or the DTM at
// its centre when none does (a DTM coarser than the terrain grid).
std::vector<float> terrain_of_tile(const raster::Raster<float>& dtm, double x_west, double y_north,
                                   double tile_m, double cell_m) {
  const auto cells = static_cast<std::int64_t>(std::llround(tile_m / cell_m));
  std::vector<double> sum(static_cast<std::size_t>(cells * cells), 0.0);
  std::vector<int> count(sum.size(), 0);
  const auto& t = dtm.georef.transform;
  const auto c0 = t.cell_at(x_west, y_north), c1 = t.cell_at(x_west + tile_m, y_north - tile_m);
  for (std::int64_t row = std::max<std::int64_t>(0, c0.row);
       row <= std::min(dtm.height() - 1, c1.row); ++row)
    for (std::int64_t col = std::max<std::int64_t>(0, c0.col);
         col <= std::min(dtm.width() - 1, c1.col); ++col) {
      const float v = dtm.data[static_cast<std::size_t>(row * dtm.width() + col)];
      if (!std::isfinite(v)) continue;
      const double x = t.col_centre_x(col), y = t.row_centre_y(row);
      const auto q = static_cast<std::int64_t>(std::floor((x - x_west) / cell_m));
      const auto r = static_cast<std::int64_t>(std::floor((y_north - y) / cell_m));
      if (q < 0 || r < 0 || q >= cells || r >= cells) continue;
      sum[static_cast<std::size_t>(r * cells + q)] += v;
      ++count[static_cast<std::size_t>(r * cells + q)];
    }
  std::vector<float> out(sum.size(), NAN);
  for (std::int64_t r = 0; r < cells; ++r)
    for (std::int64_t q = 0; q < cells; ++q) {
      const auto k = static_cast<std::size_t>(r * cells + q);
      if (count[k] > 0) {
        out[k] = static_cast<float>(sum[k] / count[k]);
        continue;
      }
      const auto c = t.cell_at(x_west + (static_cast<double>(q) + 0.5) * cell_m,
                               y_north - (static_cast<double>(r) + 0.5) * cell_m);
      if (c.row >= 0 && c.col >= 0 && c.row < dtm.height() && c.col < dtm.width())
        out[k] = dtm.data[static_cast<std::size_t>(c.row * dtm.width() + c.col)];
    }
  return out;
}

Bytes encode_terrain(const std::vector<float>& heights, double step, const std::string& where,
                     double& max_error) {
  float origin = NAN;
  for (float h : heights)
    if (std::isfinite(h) && !(h >= origin)) origin = h;
  Bytes out(4 + (heights.size() * 3 + 1) / 2, 0);
  const float stored = std::isfinite(origin) ? origin : 0.0f;
  std::memcpy(out.data(), &stored, 4);
  for (std::size_t k = 0; k < heights.size(); ++k) {
    std::uint16_t code = kTerrainNoData;
    if (std::isfinite(heights[k])) {
      const double c = std::round((heights[k] - stored) / step);
      if (c > kTerrainNoData - 1)
        fail(
            "{}: the terrain spans {:.1f} m, more than 12 bits of --terrain-step {} m hold "
            "({:.1f} m); use a larger step",
            where, heights[k] - stored, step, (kTerrainNoData - 1) * step);
      code = static_cast<std::uint16_t>(c);
      max_error = std::max(
          max_error,
          std::abs(static_cast<double>(stored + static_cast<float>(code * step)) - heights[k]));
    }
    put_code(out.data() + 4, k, code);
  }
  return out;
}

}  // namespace

PackStats pack_tiles(const std::filesystem::path& output, const raster::RasterSource& dsm,
                     const raster::Raster<float>& dsm_heights, const raster::Raster<float>& dtm,
                     const kernels::SemSettings& sem, const DsmCandidateRules& rules,
                     const TileSettings& tiles, kernels::Backend& backend) {
  tiles.validate(rules.spacing_m);
  const auto& t = dsm_heights.georef.transform;
  TileGrid grid;
  grid.ox = t.origin_x;
  grid.oy = t.origin_y;
  grid.tile_m = tiles.tile_m;
  grid.lattice = dsm_lattice(dsm_heights.georef, rules.spacing_m);
  grid.tiles_x = static_cast<std::int64_t>(
      std::ceil(static_cast<double>(dsm_heights.width()) * t.cell_width_m / tiles.tile_m - 1e-9));
  grid.tiles_y = static_cast<std::int64_t>(
      std::ceil(static_cast<double>(dsm_heights.height()) * t.cell_height_m / tiles.tile_m - 1e-9));
  PackStats stats;
  Json index = Json::array();
  // The parts go to a temporary file as they are made (a city's boundaries do not fit in
  // memory); the header, which indexes them, is written first once they are all known.
  OutputFile parts_file(output.string() + ".parts");
  std::ofstream parts(parts_file.temp_path(), std::ios::binary);
  if (!parts) fail("{}: cannot write its temporary parts file", output.string());
  std::uint64_t offset = 0;
  Progress progress("tiles", static_cast<std::uint64_t>(grid.tiles_x * grid.tiles_y));
  int azimuths = 0;
  for (std::int64_t ty = 0; ty < grid.tiles_y; ++ty)
    for (std::int64_t tx = 0; tx < grid.tiles_x; ++tx) {
      // One boundary store per tile: memory stays one tile's boundaries.
      DsmBoundaries store(dsm, dsm_heights, &dtm, sem, rules, backend);
      azimuths = store.azimuth_count();
      const std::int64_t cols = grid.columns(tx), rows = grid.rows(ty);
      std::vector<std::pair<std::int64_t, std::int64_t>> cells;
      for (std::int64_t r = 0; r < rows; ++r)
        for (std::int64_t c = 0; c < cols; ++c)
          cells.emplace_back(grid.i_lo(tx) + c, grid.j_hi(ty) - r);
      const auto found = store.candidates(cells);
      const std::size_t bitmap = (cells.size() + 7) / 8;
      std::size_t positions = 0;
      for (const auto& f : found) positions += f.boundary != nullptr;
      Bytes boundary(bitmap + positions * static_cast<std::size_t>(azimuths), 0);
      std::size_t p = 0;
      for (std::size_t k = 0; k < found.size(); ++k) {
        if (!found[k].boundary) continue;
        boundary[k / 8] = static_cast<std::uint8_t>(boundary[k / 8] | (1u << (k % 8)));
        for (int a = 0; a < azimuths; ++a)
          boundary[bitmap + static_cast<std::size_t>(a) * positions + p] = found[k].boundary[a];
        ++p;
      }
      const double x_west = grid.ox + static_cast<double>(tx) * grid.tile_m;
      const double y_north = grid.oy - static_cast<double>(ty) * grid.tile_m;
      const auto heights = terrain_of_tile(dtm, x_west, y_north, grid.tile_m, tiles.terrain_cell_m);
      const Bytes terrain = encode_terrain(heights, tiles.terrain_step_m,
                                           fmt::format("{}: tile {},{}", output.string(), tx, ty),
                                           stats.max_terrain_error_m);
      Json entry;
      entry["tx"] = tx;
      entry["ty"] = ty;
      entry["positions"] = positions;
      for (const auto& [name, raw] : {std::pair{"terrain", &terrain}, {"boundaries", &boundary}}) {
        const Bytes deflated = compress(*raw, "deflate"), zstd = compress(*raw, "zstd");
        const Bytes& kept = tiles.compression == "deflate" ? deflated
                            : tiles.compression == "zstd"  ? zstd
                                                           : *raw;
        entry[name] = {offset, kept.size(), raw->size()};
        offset += kept.size();
        parts.write(reinterpret_cast<const char*>(kept.data()),
                    static_cast<std::streamsize>(kept.size()));
        const bool is_terrain = std::string(name) == "terrain";
        (is_terrain ? stats.terrain_raw : stats.boundary_raw) += raw->size();
        (is_terrain ? stats.terrain_deflate : stats.boundary_deflate) += deflated.size();
        (is_terrain ? stats.terrain_zstd : stats.boundary_zstd) += zstd.size();
      }
      index.push_back(entry);
      stats.positions += positions;
      stats.terrain_cells += heights.size();
      ++stats.tiles;
      progress.advance();
    }
  progress.finish();
  stats.area_km2 = static_cast<double>(stats.tiles) * tiles.tile_m * tiles.tile_m / 1e6;
  Json header;
  header["crs"] = dsm_heights.georef.crs_wkt;
  header["origin"] = {grid.ox, grid.oy};
  header["tile_m"] = tiles.tile_m;
  header["tiles_x"] = grid.tiles_x;
  header["tiles_y"] = grid.tiles_y;
  header["grid_m"] = rules.spacing_m;
  header["lattice"] = {grid.lattice.x0, grid.lattice.y0};
  header["terrain_cell_m"] = tiles.terrain_cell_m;
  header["terrain_step_m"] = tiles.terrain_step_m;
  header["azimuth_step_deg"] = sem.azimuth_step_deg;
  header["azimuths"] = azimuths;
  header["boundary_step_deg"] = kBoundaryStepDeg;
  header["observer_height_m"] = sem.observer_height_m;
  header["max_distance_m"] =
      std::isfinite(sem.max_distance_m) ? Json(sem.max_distance_m) : Json(nullptr);
  header["building_height_m"] = rules.building_height_m;
  header["compression"] = tiles.compression;
  header["source"] = dsm.path().filename().string();
  // The DSM's, so matching from tiles turns azimuths into the grid exactly as from the DSM.
  header["grid_convergence_deg"] = gnss::dsm_grid_convergence_deg(dsm);
  header["tiles"] = index;
  const std::string text = header.dump();
  parts.close();
  if (!parts) fail("{}: writing its temporary parts file failed (disk full?)", output.string());
  write_text_file(output, [&](std::ostream& out) {
    const auto length = static_cast<std::uint32_t>(text.size());
    out.write(kTileMagic, 8);
    out.write(reinterpret_cast<const char*>(&kTileFormat), 4);
    out.write(reinterpret_cast<const char*>(&length), 4);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    std::ifstream in(parts_file.temp_path(), std::ios::binary);
    out << in.rdbuf();
  });
  return stats;
}

// ---------------------------------------------------------------------------------------------
// Query and unpack

TileAnswer query_tiles(const std::filesystem::path& path, const TileQuery& q) {
  if (q.azimuths_deg.empty()) fail("--azimuths: give at least one satellite azimuth");
  if (!(q.search_m > 0)) fail("--search must be > 0");
  TileBoundaries source(path);
  const TileFile& file = source.file();
  TileAnswer a;
  for (double az : q.azimuths_deg) {
    if (!std::isfinite(az)) fail("--azimuths: {} is not an azimuth", az);
    const int index = kernels::nearest_azimuth_index(az, file.step_deg(), file.azimuths());
    if (std::find(a.azimuth_index.begin(), a.azimuth_index.end(), index) == a.azimuth_index.end())
      a.azimuth_index.push_back(index);
  }
  const Lattice& l = source.lattice();
  const Lattice::Range r = l.square(q.centre_x, q.centre_y, q.search_m);
  std::vector<std::pair<std::int64_t, std::int64_t>> cells;  // rows from north, as the tiles
  for (std::int64_t j = r.j1; j >= r.j0; --j)
    for (std::int64_t i = r.i0; i <= r.i1; ++i) cells.emplace_back(i, j);
  const auto found = source.candidates(cells);
  Bytes answer;  // what a server would send: a bitmap of the area's nodes, then azimuth by azimuth
  answer.assign((cells.size() + 7) / 8, 0);
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (!found[k].boundary) continue;
    answer[k / 8] = static_cast<std::uint8_t>(answer[k / 8] | (1u << (k % 8)));
    a.x.push_back(l.x(cells[k].first));
    a.y.push_back(l.y(cells[k].second));
    a.ground_m.push_back(found[k].z - file.antenna());
    std::vector<std::uint8_t> bytes;
    for (int index : a.azimuth_index) bytes.push_back(found[k].boundary[index]);
    a.bytes.push_back(std::move(bytes));
  }
  if (a.x.empty())
    fail("{}: no candidate position within the {} m square around ({}, {})", path.string(),
         q.search_m, q.centre_x, q.centre_y);
  for (std::size_t n = 0; n < a.azimuth_index.size(); ++n)
    for (const auto& b : a.bytes) answer.push_back(b[n]);
  a.raw_bytes = answer.size();
  a.deflate_bytes = compress(answer, "deflate").size();
  a.zstd_bytes = compress(answer, "zstd").size();
  return a;
}

std::string tile_header_json(const std::filesystem::path& path) {
  TileFile file(path);
  Json h = file.header();
  h.erase("tiles");
  h["tile_count"] = file.header().at("tiles").size();
  return h.dump(2);
}

void unpack_tiles(const std::filesystem::path& path, const std::filesystem::path& terrain_tif,
                  const std::filesystem::path& boundaries_tif) {
  TileFile file(path);
  const TileGrid& g = file.grid();
  if (!terrain_tif.empty()) {
    const double cell = file.terrain_cell();
    const auto per = static_cast<std::int64_t>(std::llround(g.tile_m / cell));
    raster::Georef geo{g.tiles_x * per, g.tiles_y * per, {g.ox, cell, g.oy, cell}, file.crs()};
    raster::Raster<float> out(geo, NAN, NAN);
    for (std::int64_t ty = 0; ty < g.tiles_y; ++ty)
      for (std::int64_t tx = 0; tx < g.tiles_x; ++tx) {
        const auto* d = file.tile(tx, ty);
        if (!d) continue;
        for (std::int64_t r = 0; r < per; ++r)
          for (std::int64_t q = 0; q < per; ++q)
            out.data[static_cast<std::size_t>((ty * per + r) * geo.width + tx * per + q)] =
                d->terrain[static_cast<std::size_t>(r * per + q)];
      }
    raster::write_geotiff(terrain_tif, out);
  }
  if (!boundaries_tif.empty()) {
    const double s = g.lattice.spacing;
    const std::int64_t i0 = g.i_lo(0), i1 = g.i_lo(g.tiles_x), j_top = g.j_hi(0),
                       j_bottom = g.j_hi(g.tiles_y);
    raster::Georef geo{i1 - i0,
                       j_top - j_bottom,
                       {g.lattice.x(i0) - s / 2, s, g.lattice.y(j_top) + s / 2, s},
                       file.crs()};
    const int az = file.azimuths();
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(geo.width * geo.height * az), 255);
    for (std::int64_t ty = 0; ty < g.tiles_y; ++ty)
      for (std::int64_t tx = 0; tx < g.tiles_x; ++tx) {
        const auto* d = file.tile(tx, ty);
        if (!d) continue;
        for (std::int64_t r = 0; r < d->rows; ++r)
          for (std::int64_t c = 0; c < d->columns; ++c) {
            const std::int32_t slot = d->slot[static_cast<std::size_t>(r * d->columns + c)];
            if (slot < 0) continue;
            const std::int64_t row = j_top - (g.j_hi(ty) - r), col = g.i_lo(tx) + c - i0;
            std::memcpy(
                &pixels[static_cast<std::size_t>((row * geo.width + col) * az)],
                &d->boundaries[static_cast<std::size_t>(slot) * static_cast<std::size_t>(az)],
                static_cast<std::size_t>(az));
          }
      }
    raster::GeoTiffWriter tif(boundaries_tif, geo, az, raster::PixelType::uint8, 255,
                              raster::Compression::deflate);
    tif.set_metadata("UMBRA_BOUNDARY_STEP_DEG", fmt::format("{}", kBoundaryStepDeg));
    tif.set_metadata("UMBRA_AZIMUTH_STEP_DEG", fmt::format("{}", file.step_deg()));
    tif.write_window(0, 0, geo.width, geo.height, pixels.data());
    tif.commit();
  }
}

}  // namespace umbra::positioning
