// scrollgrid geometry: how our mesh forests voxelise against forest_gen's own octomaps and against the
// occupied-area facts of common/sim/data/forest_gen/README.md, e.g.
//   scrollgrid geometry --forests 50 --out docs/results/geometry
// (i) per shared world 0..9 but 6 (degenerate): the mesh world (worlds/forestK.world) voxelised by the
//     generator rule and by touched cells at the .bt's resolution over the .bt's box, IoU against
//     forestK.bt, and the occupied area per height for the three;
// (ii) --forests generated 50 m x 50 m mesh forests (ForestParams defaults, seeds 1..N) at 0.15 m: area
//     per height by touched cells (the README's mesh row) and by the generator rule (its octomap row);
// (iii) the same forests with cone trees, touched cells by the exact analytic rule (its cone row).
// Areas by both layer rules (sim::LayerRule). Prints the report and writes README.md, summary.csv,
// worlds.csv and forests.csv into --out; progress on stderr.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/octomap_world.h"
#include "scrollgrid/sim/tree_mesh.h"
#include "scrollgrid/sim/voxelise.h"
#include "scrollgrid/sim/world.h"

namespace scrollgrid::tools {
namespace {

namespace fs = std::filesystem;

constexpr int kHeights = 5;
constexpr double kHeightsM[kHeights] = {0.6, 1.0, 1.5, 2.0, 3.0};
// The first is primary (octomap_world's occupiedAreaShare, which reproduces the README's 10 m row); the
// others are the single layers above and below a boundary, for the 0.15 m rows whose rule is unknown.
constexpr int kRules = 3;
constexpr sim::LayerRule kRule[kRules] = {sim::LayerRule::kAround, sim::LayerRule::kContaining,
                                          sim::LayerRule::kBelow};
constexpr const char* kRuleKey[kRules] = {"around", "above", "below"};
constexpr const char* kRuleLabel[kRules] = {"layer around h", "layer above h", "layer below h"};
// The README's rows (per cent at the heights above).
constexpr double kReadmeBt10[kHeights] = {3.0, 5.2, 12.7, 21.6, 36.7};      // the 10 m worlds' octomaps
constexpr double kReadmeOctomap50[kHeights] = {1.9, 2.4, 8.3, 11.2, 22.2};  // 50 m world, octomap
constexpr double kReadmeMesh50[kHeights] = {2.2, 3.6, 8.8, 15.9, 29.3};     // 50 m world, touched cells
constexpr double kReadmeCone50[kHeights] = {5.6, 20.0, 45.0, 51.2, 69.1};   // trunk-and-cone trees
constexpr double kTolerance = 0.15;                                         // relative difference that passes
constexpr int kWorlds = 10;
constexpr int kDegenerateWorld = 6;  // forest6.bt: every leaf occupied

struct GeometryOptions {
  std::string out = "docs/results/geometry";
  std::string data;  // forest_gen's directory; default: the project's copy
  int forests = 50;
  double cell_m = 0.15;
  double generator_top_m = 5.0;  // top of the generator rule's box for the 50 m forests
};

using Areas = std::array<double, kHeights>;   // per cent
using RuleAreas = std::array<Areas, kRules>;  // per layer rule

RuleAreas areas(const std::vector<std::uint8_t>& grid, const sim::Box& box, double cell_m) {
  RuleAreas a;
  for (int r = 0; r < kRules; ++r)
    for (int h = 0; h < kHeights; ++h)
      a[r][h] = 100.0 * sim::layerOccupiedShare(grid, box, cell_m, kHeightsM[h], kRule[r]);
  return a;
}

struct Stat {
  double mean = 0.0, sd = 0.0, min = 0.0, max = 0.0;
  double p5 = 0.0, p95 = 0.0;  // nearest-rank percentiles
  std::size_t n = 0;
};

Stat stat(std::vector<double> v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front(), s.max = v.back();
  const auto rank = [&](double q) {
    return v[static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1];
  };
  s.p5 = rank(0.05), s.p95 = rank(0.95);
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  }
  return s;
}

using HeightStats = std::array<Stat, kHeights>;

HeightStats stats(const std::vector<const Areas*>& rows) {
  HeightStats out;
  for (int h = 0; h < kHeights; ++h) {
    std::vector<double> v;
    for (const Areas* r : rows) v.push_back((*r)[h]);
    out[h] = stat(v);
  }
  return out;
}

std::string fmt(const char* f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

bool passes(double ours, double readme) { return std::abs(ours - readme) <= kTolerance * readme; }

// ---------------------------------------------------------------------------------------------------
// (i) the shared worlds

struct WorldRow {
  int world = 0;
  sim::GridOverlap generator, touched;  // a: ours, b: the .bt
  sim::FloodFillStats fill;
  RuleAreas bt{}, gen{}, touch{};
  bool degenerate() const { return fill.seeds_blocked == 2; }
};

Result<WorldRow> measureWorld(const fs::path& data, int k) {
  const std::string name = "forest" + std::to_string(k);
  Result<sim::OctomapWorld> map = sim::readOctomap((data / "octomaps" / (name + ".bt")).string());
  if (!map) return map.status();
  Result<sim::Forest> world = sim::loadWorld((data / "worlds" / (name + ".world")).string());
  if (!world) return world.status();
  const sim::OctomapWorld& w = map.value();
  const double res = w.resolution_m;
  // The world file is centred on the origin like the .bt; loadWorld moved it by +side / 2.
  const double shift = world.value().sideM() / 2.0;
  sim::Box box = w.bounds;
  box.min_m.head<2>().array() += shift;
  box.max_m.head<2>().array() += shift;
  const sim::MeshScene& scene = *world.value().meshScene();
  const std::vector<std::uint8_t> bt = sim::voxelise(w, w.bounds, res);
  WorldRow r;
  r.world = k;
  const std::vector<std::uint8_t> gen = sim::voxeliseGeneratorRule(scene, box, res, {}, &r.fill);
  const std::vector<std::uint8_t> touched = sim::voxeliseTouched(scene, box, res);
  r.generator = sim::compareGrids(gen, bt);
  r.touched = sim::compareGrids(touched, bt);
  r.bt = areas(bt, w.bounds, res);  // kAround: occupiedAreaShare (voxelise_test.cc)
  r.gen = areas(gen, box, res);
  r.touch = areas(touched, box, res);
  return r;
}

// ---------------------------------------------------------------------------------------------------
// (ii), (iii) generated forests

struct ForestRow {
  std::uint64_t seed = 0;
  std::size_t trees = 0;
  RuleAreas touched{}, generator{}, generator_low{}, cone{};
  sim::FloodFillStats fill, fill_low;
  std::size_t lid_differences = 0;  // cells below the low lid where the two generator boxes disagree
  // Both seeds blocked (a crown in the top seed's cell): every cell occupied, as forest_gen's forest6.bt.
  bool degenerate() const { return fill.seeds_blocked == 2; }
  bool degenerateLow() const { return fill_low.seeds_blocked == 2; }
};

Result<ForestRow> measureForest(std::uint64_t seed, const GeometryOptions& o) {
  sim::ForestParams p;
  p.seed = seed;
  Result<sim::Forest> mesh = sim::Forest::generate(p);
  if (!mesh) return mesh.status();
  p.trees = sim::TreeKind::kCone;
  Result<sim::Forest> cone = sim::Forest::generate(p);
  if (!cone) return cone.status();
  const double side = p.side_m, cell = o.cell_m;
  // Touched cells are local: the layers the heights read suffice.
  const sim::Box low{Eigen::Vector3d::Zero(),
                     Eigen::Vector3d(side, side, sim::layerTopM(sim::Box{}, cell, kHeightsM[kHeights - 1]))};
  const sim::Box full{Eigen::Vector3d::Zero(), Eigen::Vector3d(side, side, o.generator_top_m)};
  ForestRow r;
  r.seed = seed;
  r.trees = mesh.value().trees().size();
  const sim::MeshScene& scene = *mesh.value().meshScene();
  r.touched = areas(sim::voxeliseTouched(scene, low, cell), low, cell);
  const std::vector<std::uint8_t> gen = sim::voxeliseGeneratorRule(scene, full, cell, {}, &r.fill);
  const std::vector<std::uint8_t> gen_low = sim::voxeliseGeneratorRule(scene, low, cell, {}, &r.fill_low);
  r.generator = areas(gen, full, cell);
  r.generator_low = areas(gen_low, low, cell);
  // x fastest, then y, then z: the low box's cells are the first ones of the full box's.
  for (std::size_t i = 0; i < gen_low.size() && i < gen.size(); ++i)
    r.lid_differences += gen[i] != gen_low[i];
  r.cone = areas(sim::voxeliseTouched(cone.value(), low, cell), low, cell);
  return r;
}

// ---------------------------------------------------------------------------------------------------
// Output

// One README row against our measurements of one or more sources, each by both layer rules.
struct Comparison {
  std::string key;    // for the CSV
  std::string title;  // the table's first header cell
  std::string readme_label;
  const double* readme;
  struct Source {
    std::string key, label;
    std::array<HeightStats, kRules> ours;
  };
  std::vector<Source> sources;
};

Comparison::Source source(std::string key, std::string label, const std::vector<const RuleAreas*>& rows) {
  Comparison::Source s{std::move(key), std::move(label), {}};
  for (int r = 0; r < kRules; ++r) {
    std::vector<const Areas*> per;
    for (const RuleAreas* a : rows) per.push_back(&(*a)[r]);
    s.ours[r] = stats(per);
  }
  return s;
}

// The first `rules` layer rules of every source (summary.csv has all).
std::string markdown(const Comparison& c, int rules = kRules) {
  std::ostringstream md;
  md << "| " << c.title << " | 0.6 m | 1.0 m | 1.5 m | 2.0 m | 3.0 m |\n|---|---:|---:|---:|---:|---:|\n";
  md << "| **README: " << c.readme_label << "** (%)";
  for (int h = 0; h < kHeights; ++h) md << " | **" << fmt("%.1f", c.readme[h]) << "**";
  md << " |\n";
  for (const Comparison::Source& s : c.sources)
    for (int r = 0; r < rules; ++r) {
      const HeightStats& st = s.ours[r];
      md << "| " << s.label << ", " << kRuleLabel[r] << ": mean +- sd [5-95 %] (%)";
      for (int h = 0; h < kHeights; ++h)
        md << " | " << fmt("%.2f", st[h].mean) << " +- " << fmt("%.2f", st[h].sd) << " ["
           << fmt("%.1f", st[h].p5) << "-" << fmt("%.1f", st[h].p95) << "]";
      md << " |\n| &nbsp;&nbsp; relative difference, within 15 %";
      for (int h = 0; h < kHeights; ++h) {
        md << " | " << fmt("%+.0f %%", 100.0 * (st[h].mean - c.readme[h]) / c.readme[h]) << ' '
           << (passes(st[h].mean, c.readme[h]) ? "pass" : "**fail**");
      }
      md << " |\n";
    }
  return md.str();
}

void summaryCsv(std::ostream& csv, const Comparison& c) {
  for (const Comparison::Source& s : c.sources)
    for (int r = 0; r < kRules; ++r)
      for (int h = 0; h < kHeights; ++h) {
        const Stat& st = s.ours[r][h];
        csv << c.key << ',' << s.key << ',' << kRuleKey[r] << ',' << kHeightsM[h] << ',' << st.n << ','
            << fmt("%.4f", st.mean) << ',' << fmt("%.4f", st.sd) << ',' << fmt("%.4f", st.min) << ','
            << fmt("%.4f", st.max) << ',' << fmt("%.4f", st.p5) << ',' << fmt("%.4f", st.p95) << ','
            << c.readme[h] << ',' << fmt("%.4f", (st.mean - c.readme[h]) / c.readme[h]) << ','
            << (passes(st.mean, c.readme[h]) ? "pass" : "fail") << '\n';
      }
}

std::string slashes(const Areas& a) {
  std::string s;
  for (int h = 0; h < kHeights; ++h) s += (h ? " / " : "") + fmt("%.1f", a[h]);
  return s;
}

double share(std::size_t part, std::size_t whole) {
  return whole == 0 ? 0.0 : static_cast<double>(part) / static_cast<double>(whole);
}

int runGeometry(const GeometryOptions& o) {
  const fs::path data =
      o.data.empty() ? fs::path(sim::TreeModels::standardDirectory()).parent_path() : fs::path(o.data);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec)
    return std::fprintf(stderr, "geometry: cannot create %s: %s\n", o.out.c_str(), ec.message().c_str()), 1;
  const auto start = std::chrono::steady_clock::now();

  std::vector<WorldRow> worlds;
  for (int k = 0; k < kWorlds; ++k) {
    if (k == kDegenerateWorld) continue;
    Result<WorldRow> r = measureWorld(data, k);
    if (!r) return std::fprintf(stderr, "geometry: %s\n", r.status().message().c_str()), 1;
    worlds.push_back(r.value());
    std::fprintf(stderr, "geometry: world forest%d: IoU generator rule %.3f%s, touched %.3f [%.1f s]\n", k,
                 r.value().generator.iou(), r.value().degenerate() ? " (both seeds blocked)" : "",
                 r.value().touched.iou(), seconds(start));
  }
  std::vector<ForestRow> forests;
  for (int i = 1; i <= o.forests; ++i) {
    Result<ForestRow> r = measureForest(static_cast<std::uint64_t>(i), o);
    if (!r) return std::fprintf(stderr, "geometry: %s\n", r.status().message().c_str()), 1;
    forests.push_back(r.value());
    std::fprintf(stderr,
                 "geometry: forest %d/%d (%zu trees): at 1 m touched %.2f %%, generator rule %.2f %%%s, cone "
                 "%.2f %% [%.1f s]\n",
                 i, o.forests, r.value().trees, r.value().touched[0][1], r.value().generator[0][1],
                 r.value().degenerate() ? " (degenerate: both seeds blocked)" : "", r.value().cone[0][1],
                 seconds(start));
  }

  // (i) summaries.
  std::vector<const RuleAreas*> w_bt, w_gen, w_gen_ok, w_touch;
  std::vector<double> iou_gen, iou_gen_ok, iou_touch;
  std::string degenerate;
  for (const WorldRow& w : worlds) {
    w_bt.push_back(&w.bt), w_gen.push_back(&w.gen), w_touch.push_back(&w.touch);
    iou_gen.push_back(w.generator.iou()), iou_touch.push_back(w.touched.iou());
    if (w.degenerate()) {
      degenerate += (degenerate.empty() ? "forest" : ", forest") + std::to_string(w.world);
    } else {
      w_gen_ok.push_back(&w.gen), iou_gen_ok.push_back(w.generator.iou());
    }
  }
  const Stat iou_gen_s = stat(iou_gen), iou_gen_ok_s = stat(iou_gen_ok), iou_touch_s = stat(iou_touch);
  Comparison c_worlds{"worlds",
                      "the 10 m worlds (0.1 m), mean over the worlds",
                      "the 10 m worlds' octomaps",
                      kReadmeBt10,
                      {}};
  c_worlds.sources.push_back(source("bt", "the .bt files", w_bt));
  c_worlds.sources.push_back(
      source("generator", "generator rule, all " + std::to_string(w_gen.size()), w_gen));
  if (w_gen_ok.size() != w_gen.size())
    c_worlds.sources.push_back(
        source("generator_nondegenerate",
               "generator rule, the " + std::to_string(w_gen_ok.size()) + " not degenerate", w_gen_ok));
  c_worlds.sources.push_back(source("touched", "touched cells", w_touch));

  // (ii), (iii) summaries.
  std::vector<const RuleAreas*> f_touch, f_gen, f_gen_low, f_cone;
  double enclosed = 0.0, lid_max_points = 0.0;
  std::size_t lid_differences = 0, lid_compared = 0;
  std::string degenerate_forests, degenerate_low;
  for (const ForestRow& f : forests) {
    f_touch.push_back(&f.touched), f_cone.push_back(&f.cone);
    if (f.degenerate()) {
      degenerate_forests += (degenerate_forests.empty() ? "" : ", ") + std::to_string(f.seed);
    } else {
      f_gen.push_back(&f.generator);
      enclosed += static_cast<double>(f.fill.enclosed);
    }
    if (f.degenerateLow()) {
      degenerate_low += (degenerate_low.empty() ? "" : ", ") + std::to_string(f.seed);
    } else {
      f_gen_low.push_back(&f.generator_low);
    }
    if (f.degenerate() || f.degenerateLow()) continue;
    ++lid_compared;
    lid_differences += f.lid_differences;
    for (int r = 0; r < kRules; ++r)
      for (int h = 0; h < kHeights; ++h)
        lid_max_points = std::max(lid_max_points, std::abs(f.generator[r][h] - f.generator_low[r][h]));
  }
  if (!f_gen.empty()) enclosed /= static_cast<double>(f_gen.size());
  const double low_top = sim::layerTopM(sim::Box{}, o.cell_m, kHeightsM[kHeights - 1]);
  Comparison c_mesh{"mesh_touched",
                    "50 m mesh forests, touched cells",
                    "the 50 m world's meshes, touched",
                    kReadmeMesh50,
                    {}};
  c_mesh.sources.push_back(source("touched", "touched cells", f_touch));
  Comparison c_octo{"mesh_generator",
                    "50 m mesh forests, generator rule",
                    "the 50 m world's octomap",
                    kReadmeOctomap50,
                    {}};
  c_octo.sources.push_back(source("generator",
                                  "generator rule, z 0-" + fmt("%.2f", o.generator_top_m) + " m, the " +
                                      std::to_string(f_gen.size()) + " not degenerate",
                                  f_gen));
  Comparison c_octo_low = c_octo;  // the lower lid: in summary.csv only (the report states the difference)
  c_octo_low.key = "mesh_generator_low_lid";
  c_octo_low.sources = {source("generator_low_lid",
                               "generator rule, z 0-" + fmt("%.2f", low_top) + " m, the " +
                                   std::to_string(f_gen_low.size()) + " not degenerate",
                               f_gen_low)};
  Comparison c_cone{
      "cone_touched", "50 m cone forests, touched cells (exact)", "trunk-and-cone trees", kReadmeCone50, {}};
  c_cone.sources.push_back(source("cone_touched", "touched cells", f_cone));

  std::ostringstream cmd;
  cmd << "build/bin/scrollgrid geometry --forests " << o.forests << " --out " << o.out;
  if (o.cell_m != 0.15) cmd << " --cell " << o.cell_m;
  if (o.generator_top_m != 5.0) cmd << " --generator-top " << o.generator_top_m;
  if (!o.data.empty()) cmd << " --data " << o.data;

  std::ostringstream md;
  md << "# Geometry: our mesh forests voxelised against forest_gen's octomaps\n\n"
     << "Made by `" << cmd.str() << "` (tools/scrollgrid/geometry.cc, " << fmt("%.0f", seconds(start))
     << " s). The voxelisations are common/sim/include/scrollgrid/sim/voxelise.h, tested in "
     << "tests/common/sim/voxelise_test.cc; the README rows are common/sim/data/forest_gen/README.md's.\n\n"
     << "**Rules.** *touched*: a cell is occupied when a triangle meets its closed box (separating-axis "
        "test). "
     << "*generator rule*: rotors_simulator's gazebo_octomap_plugin as forest_gen used it: a cell is "
        "occupied "
     << "when one of the three axis-aligned segments of one cell length through its centre crosses a "
        "triangle "
     << "or Gazebo's ground plane z = 0 (so the whole bottom layer, as in every forest_gen octomap); free "
        "space "
     << "is flood-filled 6-connected from the cells at the box's xy centre + half a cell in the top and the "
     << "bottom layer (the bottom one always lies in the ground's layer); every free cell not reached is set "
     << "occupied (the trunks' hollow interiors). When both seeds are blocked everything is occupied "
     << "(forest6.bt). *cone, exact*: a cell is occupied when its closed box meets a trunk cylinder or a "
        "solid "
     << "crown cone (the box's xy rectangle within the section's radius at the lowest height both share; "
     << "Forest::clearanceM(centre) <= half the cell diagonal would over-estimate and is not used).\n\n"
     << "**Areas** are per cent of the square's 2D cells whose voxel at the height is occupied, layers "
        "counted "
     << "from z = 0. The primary rule, *layer around h*, is octomap_world.h's occupiedAreaShare (the layer "
     << "holding h, both layers when h lies on a layer boundary): it reproduces the README's 10 m row "
        "exactly "
     << "and decides pass / fail. *Layer above h* (the half-open layer [k L, (k + 1) L) holding h) and "
        "*layer "
     << "below h* read one layer at a boundary; they are shown because at 0.15 m the heights 0.6, 1.5 and "
        "3.0 m "
     << "lie on boundaries (1.0 and 2.0 m do not, and there the rules agree) and the README does not say how "
     << "its 0.15 m rows read them.\n\n"
     << "## (i) The shared 10 m worlds (0.1 m over the .bt's box [-5, 5]^2 x [0, 5] m; forest6 skipped)\n\n"
     << "Each world voxelised over the .bt's box moved by +side / 2 = 5 m into the forest's frame "
        "(loadWorld's "
     << "shift). Areas by the layer around h.\n\n"
     << "| world | IoU generator rule | IoU touched | .bt cells | generator cells | touched cells | "
        "generator "
        "in .bt | .bt in generator | enclosed | seeds blocked | .bt: 0.6 / 1.0 / 1.5 / 2.0 / 3.0 m (%) | "
        "generator rule (%) | touched (%) |\n"
     << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|\n";
  for (const WorldRow& w : worlds) {
    md << "| forest" << w.world << " | " << fmt("%.3f", w.generator.iou()) << " | "
       << fmt("%.3f", w.touched.iou()) << " | " << w.generator.b << " | " << w.generator.a << " | "
       << w.touched.a << " | " << fmt("%.3f", share(w.generator.both, w.generator.a)) << " | "
       << fmt("%.3f", share(w.generator.both, w.generator.b)) << " | " << w.fill.enclosed << " | "
       << w.fill.seeds_blocked << " | " << slashes(w.bt[0]) << " | " << slashes(w.gen[0]) << " | "
       << slashes(w.touch[0]) << " |\n";
  }
  md << "| **mean of " << worlds.size() << "** | **" << fmt("%.3f", iou_gen_s.mean) << "** | **"
     << fmt("%.3f", iou_touch_s.mean) << "** | | | | | | | | | | |\n";
  if (iou_gen_ok.size() != iou_gen.size())
    md << "| **mean of the " << iou_gen_ok.size() << " not degenerate** | **"
       << fmt("%.3f", iou_gen_ok_s.mean) << "** | | | | | | | | | | | |\n";
  md << "\nIoU of the generator rule: " << fmt("%.3f", iou_gen_s.mean) << " over all " << iou_gen.size()
     << " (" << fmt("%.3f", iou_gen_s.min) << " - " << fmt("%.3f", iou_gen_s.max) << ")";
  if (!degenerate.empty())
    md << ", " << fmt("%.3f", iou_gen_ok_s.mean) << " (" << fmt("%.3f", iou_gen_ok_s.min) << " - "
       << fmt("%.3f", iou_gen_ok_s.max) << ") over the " << iou_gen_ok.size() << " where our rule is not "
       << "degenerate; degenerate with our meshes (both seeds blocked, every cell occupied): " << degenerate
       << ", whose .bt is not"
       << (degenerate.find("forest8") != std::string::npos
               ? " (in forest8 a Tree3 crown triangle crosses the top seed's vertical segment in our meshes, "
                 "and "
                 "in Gazebo's mesh as voxelise_test.cc rebuilds it, but forest8.bt holds that cell free: "
                 "unexplained, ForestGen.Forest8sTopSeedIsBlockedInOurMeshesButFreeInItsOctomap)"
               : "");
  md << ". Touched cells: " << fmt("%.3f", iou_touch_s.mean) << " (" << fmt("%.3f", iou_touch_s.min) << " - "
     << fmt("%.3f", iou_touch_s.max) << ").\n\n"
     << "Why not 1: forest_gen's octomaps were made from Gazebo's collision mesh of the models, which is not "
        "their triangles. Gazebo's COLLADA loader also loads the files' `<lines>` (SketchUp's edges) as "
        "submeshes "
        "and ODE reads the concatenated index buffer three indices at a time, so the edges' end points "
        "become "
        "triangle corners and every `<lines>` element of a length not a multiple of 3 regroups the triangles "
        "after it. With that mesh rebuilt from the files, forest0's IoU rises from 0.773 to 0.885 "
        "(voxelise_test.cc, ForestGen.GazebosCollisionMeshOfTheLinesAndTrianglesExplainsTheRest; this "
        "reading "
        "of Gazebo is our hypothesis, supported by that number). The trunks agree cell for cell; the "
        "differences lie in the branches, one cell from a surface, mostly pockets between branches that "
        "Gazebo's extra triangles close and the flood fill then fills.\n\n"
     << "Mean over the worlds, the layer around h (the other rules in summary.csv):\n\n"
     << markdown(c_worlds, 1) << '\n'
     << "## (ii) Generated 50 m x 50 m mesh forests (0.1 trees/m^2, ForestParams defaults, seeds 1.."
     << o.forests << ", " << o.cell_m << " m)\n\n"
     << "Our forests are new draws of forest_gen's placement ("
     << (forests.empty() ? 0 : forests.front().trees)
     << " trees each), not the README's 50 m world, whose poses we do not have: the spread over the forests "
     << "says how far one world may lie from the mean. Touched cells over z 0-" << fmt("%.2f", low_top)
     << " m (the layers the heights read; touched is local). The generator rule over z 0-"
     << fmt("%.2f", o.generator_top_m)
     << " m, the height of forest_gen's octomap boxes: its flood fill is global, and a lid lower than that "
        "can "
        "only enclose more (paths that rise above the lid are cut), while the trunks' interiors, closed "
        "laterally, are enclosed either way. Measured: over z 0-"
     << fmt("%.2f", low_top) << " m the two boxes differ in " << lid_differences << " cells over the "
     << lid_compared
     << " forests where neither is degenerate (pockets that open only upwards), which moves no "
     << "area by more than " << fmt("%.2f", lid_max_points) << " percentage points (summary.csv, "
     << "mesh_generator_low_lid); but the lid decides where the top seed lies: degenerate with the 5 m box: "
     << (degenerate_forests.empty() ? std::string("none") : "seeds " + degenerate_forests)
     << "; with the low lid: " << (degenerate_low.empty() ? std::string("none") : "seeds " + degenerate_low)
     << ". A degenerate forest (both seeds blocked: the bottom one always lies in the ground's layer, the "
        "top "
        "one here in a crown) comes out all occupied, like forest_gen's forest6.bt, and is left out of the "
        "generator rule's statistics as forest_gen left out forest6. Enclosed cells per forest: "
     << fmt("%.0f", enclosed) << " on average.\n\n"
     << markdown(c_mesh) << '\n'
     << markdown(c_octo) << '\n'
     << "## (iii) The same forests with trunk-and-cone trees (ForestParams::trees = cone)\n\n"
     << "Our cone shapes (forest.cc's six, fitted to the thesis's obstacle radii) are not the README's cones "
        "\"fitted to the mesh extents\", so this row compares kinds of tree more than it checks a number.\n\n"
     << markdown(c_cone) << '\n'
     << "Files: summary.csv (every comparison per source, layer rule and height), worlds.csv (per world), "
        "forests.csv (per forest, source and layer rule).\n";

  const fs::path out(o.out);
  std::ofstream readme(out / "README.md");
  readme << md.str();
  std::ofstream summary(out / "summary.csv");
  summary
      << "comparison,source,layer_rule,height_m,n,mean_pct,sd_pct,min_pct,max_pct,p5_pct,p95_pct,readme_pct,"
         "relative_difference,within_15pct\n";
  for (const Comparison* c : {&c_worlds, &c_mesh, &c_octo, &c_octo_low, &c_cone}) summaryCsv(summary, *c);
  std::ofstream wcsv(out / "worlds.csv");
  wcsv << "world,iou_generator,iou_touched,cells_bt,cells_generator,cells_touched,cells_generator_and_bt,"
          "cells_touched_and_bt,enclosed,seeds_blocked";
  for (const char* s : {"bt", "generator", "touched"})
    for (int r = 0; r < kRules; ++r)
      for (double h : kHeightsM) wcsv << ",area_" << s << '_' << kRuleKey[r] << '_' << h << "m_pct";
  wcsv << '\n';
  for (const WorldRow& w : worlds) {
    wcsv << "forest" << w.world << ',' << fmt("%.5f", w.generator.iou()) << ','
         << fmt("%.5f", w.touched.iou()) << ',' << w.generator.b << ',' << w.generator.a << ',' << w.touched.a
         << ',' << w.generator.both << ',' << w.touched.both << ',' << w.fill.enclosed << ','
         << w.fill.seeds_blocked;
    for (const RuleAreas* a : {&w.bt, &w.gen, &w.touch})
      for (const Areas& per : *a)
        for (double v : per) wcsv << ',' << fmt("%.4f", v);
    wcsv << '\n';
  }
  std::ofstream fcsv(out / "forests.csv");
  fcsv << "seed,trees,source,layer_rule";
  for (double h : kHeightsM) fcsv << ",area_" << h << "m_pct";
  fcsv << ",enclosed,lid_differences\n";
  for (const ForestRow& f : forests) {
    const std::pair<const char*, const RuleAreas*> sources[] = {{"mesh_touched", &f.touched},
                                                                {"mesh_generator", &f.generator},
                                                                {"mesh_generator_low_lid", &f.generator_low},
                                                                {"cone_touched", &f.cone}};
    for (const auto& [name, a] : sources)
      for (int r = 0; r < kRules; ++r) {
        fcsv << f.seed << ',' << f.trees << ',' << name << ',' << kRuleKey[r];
        for (double v : (*a)[r]) fcsv << ',' << fmt("%.4f", v);
        fcsv << ',' << f.fill.enclosed << ',' << f.lid_differences << '\n';
      }
  }
  if (!readme || !summary || !wcsv || !fcsv)
    return std::fprintf(stderr, "geometry: cannot write into %s\n", o.out.c_str()), 1;
  std::printf("%s", md.str().c_str());
  std::fprintf(stderr, "geometry: wrote %s/{README.md,summary.csv,worlds.csv,forests.csv} [%.1f s]\n",
               o.out.c_str(), seconds(start));
  return 0;
}

}  // namespace

void addGeometryCommand(CLI::App& app, std::function<int()>* run) {
  auto o = std::make_shared<GeometryOptions>();
  CLI::App* cmd = app.add_subcommand(
      "geometry", "Our mesh forests voxelised like forest_gen's octomaps: IoU and occupied area per height");
  cmd->add_option("--forests", o->forests, "Generated 50 m forests (seeds 1..N)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_option("--data", o->data,
                  "forest_gen's directory (worlds/, octomaps/); default: the project's copy");
  cmd->add_option("--cell", o->cell_m, "Cell edge of the generated forests' grids, m")
      ->capture_default_str()
      ->check(CLI::Range(0.02, 1.0));
  cmd->add_option("--generator-top", o->generator_top_m,
                  "Top of the generator rule's box for the 50 m forests, m")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 20.0));
  cmd->callback([run, o] { *run = [o] { return runGeometry(*o); }; });
}

}  // namespace scrollgrid::tools
