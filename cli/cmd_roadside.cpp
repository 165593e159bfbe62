// umbra roadside OBS... --road ROAD --road-width W0 --depth W1 --antenna-height H0: the
// road-side cuboid building model from classified signals (seed 002, Sections 2.2-2.3, 3).
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/map_observations.hpp"
#include "mapping/roadside_outputs.hpp"
#include "raster/gdal_io.hpp"
#include "raster/road_line.hpp"

namespace umbra::cli {
namespace {

struct RoadsideOptions {
  std::vector<std::string> observations;
  std::string road, crs, output, profile, cityjson, obj, plot, classify, lateral = "reported";
  std::string class_column = "state";
  bool class_column_given = false, json = false;
  double ground_height = NAN;
  mapping::RoadsideParameters p;
};

struct RoadInput {
  std::vector<mapping::PlanPoint> points;
  std::string crs_wkt;
};

// --road: a vector file with one line, or two points X0,Y0,X1,Y1 in --crs.
RoadInput read_road(const RoadsideOptions& o) {
  const auto fields = csv::split_line(o.road);
  if (fields.size() == 4 && !std::filesystem::exists(o.road)) {
    RoadInput road;
    double v[4];
    for (int i = 0; i < 4; ++i) {
      const auto x = csv::to_number(fields[i]);
      if (!x)
        fail("--road '{}': '{}' is not a number (X0,Y0,X1,Y1 or a vector file)", o.road, fields[i]);
      v[i] = *x;
    }
    if (o.crs.empty()) fail("--road '{}': two points need --crs (the CRS they are in)", o.road);
    if (v[0] == v[2] && v[1] == v[3]) fail("--road '{}': the two points coincide", o.road);
    raster::RoadLine line = raster::road_from_points({{v[0], v[1]}, {v[2], v[3]}}, o.crs, "--road");
    road.points = std::move(line.points);
    road.crs_wkt = std::move(line.crs_wkt);
    return road;
  }
  raster::RoadLine line = raster::read_road_line(o.road, o.crs);
  return {std::move(line.points), std::move(line.crs_wkt)};
}

struct ClassifiedTable {
  std::vector<gnss::Observation> rows;
  std::vector<std::optional<mapping::SignalClass>> classes;
};

// The rows of every OBS file and their classes, by --classify or the class column.
ClassifiedTable read_classified(const RoadsideOptions& o) {
  ClassifiedTable t;
  std::string kind, argument;
  if (!o.classify.empty()) {
    const auto colon = o.classify.find(':');
    kind = o.classify.substr(0, colon);
    argument = colon == std::string::npos ? "" : o.classify.substr(colon + 1);
    if (kind != "cn0" && kind != "flag" && kind != "discriminator")
      fail("--classify '{}': use cn0:THRESHOLD, flag:COLUMN or discriminator:THRESHOLD,N,WINDOW",
           o.classify);
    if (o.class_column_given)
      fail("--classify and --class-column exclude each other (flag:COLUMN names an NLOS column)");
  }
  double threshold = 0;
  mapping::DiscriminatorRule rule;
  if (kind == "cn0") {
    const auto v = csv::to_number(argument);
    if (!v || *v < 0 || *v > 80)
      fail("--classify '{}': the C/N0 threshold must be a number of dB-Hz in 0 .. 80", o.classify);
    threshold = *v;
  } else if (kind == "flag") {
    if (argument.empty()) fail("--classify '{}': flag:COLUMN names the NLOS column", o.classify);
  } else if (kind == "discriminator") {
    const auto f = csv::split_line(argument);
    double v[3] = {NAN, NAN, NAN};
    for (std::size_t i = 0; i < 3 && f.size() == 3; ++i) v[i] = csv::to_number(f[i]).value_or(NAN);
    const double a = v[0], n = v[1], w = v[2];
    if (!(a > 0) || !(n >= 0) || n != std::floor(n) || n > 1e6 || !(w > 0) || w > 3600)
      fail(
          "--classify '{}': discriminator:THRESHOLD,N,WINDOW wants a threshold > 0 (chips), a "
          "count N >= 0 and a window in (0, 3600] s",
          o.classify);
    rule = {a, static_cast<int>(n), w};
  }
  for (const std::string& path : o.observations) {
    std::vector<gnss::TextColumn> columns;
    if (kind.empty() || kind == "flag")
      columns.emplace_back().name = kind.empty() ? o.class_column : argument;
    if (kind == "discriminator") columns.emplace_back().name = "discriminator";
    gnss::ReceiverColumn receivers;
    std::vector<gnss::Observation> rows = gnss::read_observations(path, &receivers, &columns);
    if (!columns.empty() && !columns[0].found && kind.empty())
      fail(
          "{}: no '{}' class column (the simulator's state; name another with --class-column, "
          "or derive classes with --classify cn0:THRESHOLD)",
          path, columns[0].name);
    if (!columns.empty() && !columns[0].found)
      fail("{}: no '{}' column for --classify {}", path, columns[0].name, kind);
    std::vector<std::optional<mapping::SignalClass>> classes;
    if (kind == "cn0") {
      classes = mapping::classify_by_cn0(rows, threshold);
    } else if (kind == "flag") {
      classes = mapping::classify_by_flag(rows, columns[0].values, path);
    } else if (kind == "discriminator") {
      classes =
          mapping::classify_by_discriminator(rows, columns[0].values, receivers.index, rule, path);
    } else {
      for (std::size_t i = 0; i < rows.size(); ++i)
        classes.push_back(mapping::signal_class_from_label(
            columns[0].values[i], fmt::format("{}: data row {}", path, i + 1)));
    }
    t.rows.insert(t.rows.end(), rows.begin(), rows.end());
    t.classes.insert(t.classes.end(), classes.begin(), classes.end());
  }
  return t;
}

void run_roadside(RoadsideOptions& o) {
  if (o.output.empty() && o.profile.empty() && o.cityjson.empty() && o.obj.empty() &&
      o.plot.empty())
    fail(
        "roadside: no output: give -o cuboids.geojson and/or --profile, --cityjson, --obj, --plot");
  std::vector<NamedPath> inputs;
  for (const auto& path : o.observations) inputs.push_back({"OBSERVATIONS", path});
  if (std::filesystem::exists(o.road)) inputs.push_back({"--road", o.road});
  const NamedPath outputs[] = {{"-o", o.output},
                               {"--profile", o.profile},
                               {"--cityjson", o.cityjson},
                               {"--obj", o.obj},
                               {"--plot", o.plot}};
  check_outputs_distinct(inputs, outputs);
  if (!o.output.empty()) check_seekable_output(o.output, "-o");
  if (!o.plot.empty()) check_seekable_output(o.plot, "--plot");
  o.p.lateral =
      o.lateral == "centre" ? mapping::LateralPosition::centre : mapping::LateralPosition::reported;

  const RoadInput road_input = read_road(o);
  const mapping::Road road(road_input.points);
  const ClassifiedTable table = read_classified(o);
  const gnss::MapObservations placed =
      gnss::place_observations(table.rows, road_input.crs_wkt, o.observations.front());
  const mapping::ConstraintSet set = mapping::build_constraints(placed, table.classes, road, o.p);
  const auto& st = set.stats;
  if (st.receivers_on_road == 0)
    fail(
        "{}: no receiver within {} m of the road (W0/2 + --off-road); is --road in the right "
        "place and CRS?",
        o.observations.front(), 0.5 * o.p.road_width_m + o.p.off_road_m);
  if (st.used == 0)
    fail(
        "{}: no signal left after the selection (within {} deg of cross-street, elevation >= {} "
        "deg, classified, reaching the facades within the road's length)",
        o.observations.front(), o.p.cross_street_deg, o.p.min_elevation_deg);
  const mapping::RoadsideModel model =
      mapping::solve_roadside(set, o.p, road_input.crs_wkt, o.ground_height);

  if (!o.output.empty()) mapping::write_cuboids_vector(o.output, model, road, o.p);
  if (!o.profile.empty()) mapping::write_roadside_profile_csv(o.profile, model, road);
  if (!o.cityjson.empty()) mapping::write_cuboids_cityjson(o.cityjson, model, road, o.p);
  if (!o.obj.empty()) mapping::write_cuboids_obj(o.obj, model, road, o.p);
  if (!o.plot.empty()) mapping::write_roadside_plot_png(o.plot, model, road);

  std::size_t cells = 0, reached = 0, buildings = 0;
  for (const auto& prof : model.profiles)
    for (const auto& c : prof.cells) {
      ++cells;
      reached += c.constraints > 0;
      buildings += std::isfinite(c.height_m) && c.height_m > 0;
    }
  log::info(
      "roadside: {} of {} signals used ({} along the road, {} below {} deg, {} beyond the road's "
      "ends, {} from {} receiver positions off the road, {} unclassified); {} of {} cells "
      "reached, {} with a building; {} cuboids",
      st.used, st.signals, st.along_road, st.low_elevation, o.p.min_elevation_deg,
      st.beyond_segment, st.off_road, st.receivers_off_road, st.unclassified, reached, cells,
      buildings, model.cuboids.size());
  if (o.json) {
    nlohmann::json j = {{"signals", st.signals},
                        {"used", st.used},
                        {"along_road", st.along_road},
                        {"low_elevation", st.low_elevation},
                        {"beyond_road_ends", st.beyond_segment},
                        {"off_road", st.off_road},
                        {"unclassified", st.unclassified},
                        {"receivers_on_road", st.receivers_on_road},
                        {"receivers_off_road", st.receivers_off_road},
                        {"cells", cells},
                        {"cells_reached", reached},
                        {"cells_with_building", buildings},
                        {"cuboids", model.cuboids.size()},
                        {"ground_m", model.ground_m},
                        {"road_length_m", road.length_m()}};
    std::cout << j.dump(2) << '\n';
  }
}

}  // namespace

void add_roadside_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<RoadsideOptions>();
  CLI::App* cmd = app.add_subcommand(
      "roadside",
      "Road-side cuboid building model from classified signals (seed 002): each LOS, NLOS or\n"
      "blocked (BS) signal within 45 deg of the cross-street direction and at >= 15 deg\n"
      "elevation reaches the facade plane W0/2 off the centre line at height\n"
      "z = H0 + d tan(el); LOS says the building there is lower, NLOS/BS that it is at least z.\n"
      "Per --cell the height violating the fewest constraints (lowest among equals), < 3 m no\n"
      "building; similar neighbours merge into cuboids of depth W1.\n"
      "  umbra roadside drives.csv --road road.geojson --road-width 20 --depth 15 \\\n"
      "      --antenna-height 1.5 -o cuboids.geojson --profile profile.csv --plot profile.png\n"
      "  umbra roadside pass1.csv pass2.csv --road 147800,6398650,147900,6398650 --crs EPSG:3006 "
      "\\\n"
      "      --road-width 18 --depth 12 --antenna-height 1.8 --cityjson city.json --obj city.obj\n"
      "  umbra roadside log.csv --classify cn0:30 ... (BS = predicted, not received; NLOS below "
      "30 dB-Hz)");
  cmd->add_option("observations", o->observations,
                  "Observation tables (umbra obs / simulate, .csv or .bin), one per pass or all "
                  "in one; every row one signal")
      ->required();
  cmd->add_option("--road", o->road,
                  "Road centre line: a vector file with one LineString (GeoJSON, GPKG, ...) or "
                  "two points X0,Y0,X1,Y1 (with --crs); left and right face from its first point")
      ->required();
  cmd->add_option("--crs", o->crs,
                  "Projected CRS of a two-point --road, or the frame a road file is reprojected "
                  "to (default: its own, or its UTM zone when geographic)");
  cmd->add_option("--road-width", o->p.road_width_m, "W0: facade to facade, sidewalks included, m")
      ->required()
      ->check(finite_in(1, 500, "m"));
  cmd->add_option("--depth", o->p.depth_m, "W1: the common depth of the buildings, m")
      ->required()
      ->check(finite_in(0.5, 500, "m"));
  cmd->add_option("--antenna-height", o->p.antenna_height_m, "H0: the antenna above the road, m")
      ->required()
      ->check(finite_in(0, 20, "m"));
  cmd->add_option("-o,--output", o->output,
                  "Cuboids as polygons (.geojson or .gpkg): id, side, segment, cells, "
                  "violations, constraints, height_m, length_m, depth_m, s_start_m, s_end_m, "
                  "ground_m");
  cmd->add_option("--profile", o->profile,
                  "Per-cell CSV: side,s_m,height_m,violations,constraints (height_m empty where "
                  "no signal reached, 0 for no building)");
  cmd->add_option("--cityjson", o->cityjson, "Cuboids as CityJSON 2.0 LOD1 solids");
  cmd->add_option("--obj", o->obj, "Cuboids as a Wavefront OBJ (relative to the road's start)");
  cmd->add_option("--plot", o->plot, "Profile PNG of both sides (the paper's Fig. 5)");
  cmd->add_option("--cell", o->p.cell_m, "Along-road cell, m")
      ->check(finite_in(0.1, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--class-column", o->class_column,
                  "Column of the class labels: los / diffracted (LOS), nlos (NLOS), blocked / bs "
                  "(BS)")
      ->capture_default_str()
      ->each([o](const std::string&) { o->class_column_given = true; });
  cmd->add_option("--classify", o->classify,
                  "Derive the classes instead: cn0:THRESHOLD (NLOS below it, dB-Hz), flag:COLUMN "
                  "(an external NLOS flag, 1/0), or discriminator:THRESHOLD,N,WINDOW (the VT "
                  "receiver's rule on a 'discriminator' column, chips: NLOS where more than N "
                  "outputs below -THRESHOLD fall in a WINDOW s); BS is always a predicted signal "
                  "not received");
  cmd->add_option("--min-height", o->p.min_height_m, "Lower heights mean no building, m")
      ->check(finite_in(0, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--merge-tolerance", o->p.merge_tolerance_m,
                  "A cell joins the cuboid beside it when within this of its mean height, m")
      ->check(finite_in(0, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--cross-street", o->p.cross_street_deg,
                  "Eq. 1: signals at most this far from the cross-street direction, deg")
      ->check(finite_in(0, 90, "deg"))
      ->capture_default_str();
  cmd->add_option("--min-elevation", o->p.min_elevation_deg, "Eq. 2: lowest elevation used, deg")
      ->check(finite_in(0, 90, "deg"))
      ->capture_default_str();
  cmd->add_option("--diffraction-allowance", o->p.diffraction_allowance_deg,
                  "Raise every elevation by this before the height is taken: signals diffracted "
                  "up to this far below a roof edge are received and classified LOS (seed 000: "
                  "5 deg); 0 is the paper's rule, which then finds the roof this far too low, deg")
      ->check(finite_in(0, 20, "deg"))
      ->capture_default_str();
  cmd->add_option("--lateral", o->lateral,
                  "Receiver across the road: reported (its position, clamped to the road) or "
                  "centre (on the centre line)")
      ->check(CLI::IsMember({"reported", "centre"}))
      ->capture_default_str();
  cmd->add_option("--off-road", o->p.off_road_m,
                  "Receivers farther than this outside the road edge are not on the road, m")
      ->check(finite_in(0, 1000, "m"))
      ->capture_default_str();
  cmd->add_option("--ground-height", o->ground_height,
                  "Height of the road in the observations' height frame, for the CityJSON "
                  "(default: the receivers' median height less H0)")
      ->check(finite_in(-1000, 10000, "m"));
  cmd->add_flag("--json", o->json, "Print a JSON summary of the selection and the model");
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_roadside(*o);
  });
}

}  // namespace umbra::cli
