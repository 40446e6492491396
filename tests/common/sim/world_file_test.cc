// Gazebo SDF world files of forest_gen: the ten shared worlds, bit-exact round trips, and one clear error
// per kind of bad input.

#include "scrollgrid/sim/world_file.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <tinyxml2.h>
#include <vector>

#include <gtest/gtest.h>

#include "support/random.h"

namespace scrollgrid::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kWorldsDir = fs::path(SCROLLGRID_FOREST_GEN_DIR) / "worlds";

std::string fileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::uint64_t bitsOf(double v) { return std::bit_cast<std::uint64_t>(v); }

// Bit-for-bit equality of two placements (tells -0 from 0), with the index and values on failure.
void expectBitEqual(const std::vector<TreePlacement>& expected, const std::vector<TreePlacement>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const TreePlacement& e = expected[i];
    const TreePlacement& a = actual[i];
    EXPECT_EQ(e.mesh, a.mesh) << "tree " << i;
    EXPECT_EQ(bitsOf(e.position_m.x()), bitsOf(a.position_m.x()))
        << "tree " << i << " x " << e.position_m.x();
    EXPECT_EQ(bitsOf(e.position_m.y()), bitsOf(a.position_m.y()))
        << "tree " << i << " y " << e.position_m.y();
    EXPECT_EQ(bitsOf(e.yaw_rad), bitsOf(a.yaw_rad)) << "tree " << i << " yaw " << e.yaw_rad;
    EXPECT_EQ(bitsOf(e.scale), bitsOf(a.scale)) << "tree " << i << " scale " << e.scale;
  }
}

// A tree link as text, each part replaceable; nullopt leaves the element out.
struct LinkXml {
  std::string name = "tree0";
  std::optional<std::string> pose = "1.5 -2.25 0 0 0 0.75";
  std::string visual_uri = "file://models_low_res/Tree4.dae";
  std::optional<std::string> visual_scale = "0.5 0.5 0.5";
  std::string collision_uri = "file://models_low_res/Tree4.dae";
  std::optional<std::string> collision_scale = "0.5 0.5 0.5";

  std::string text() const {
    auto mesh = [](const char* tag, const std::string& uri, const std::optional<std::string>& scale) {
      return std::string("<") + tag + " name=\"" + tag + "\"><geometry><mesh><uri>" + uri + "</uri>" +
             (scale ? "<scale>" + *scale + "</scale>" : "") + "</mesh></geometry></" + tag + ">\n";
    };
    return "<link name=\"" + name + "\">\n" + (pose ? "<pose>" + *pose + "</pose>\n" : "") +
           mesh("visual", visual_uri, visual_scale) + mesh("collision", collision_uri, collision_scale) +
           "</link>\n";
  }
};

std::string forestModel(const std::string& links, const std::string& extra = "") {
  return "<model name=\"forest\">\n<static>true</static>\n" + extra + links + "</model>\n";
}

std::string world(const std::string& models) {
  return "<?xml version=\"1.0\"?>\n<sdf version=\"1.4\">\n<world name=\"default\">\n"
         "<include><uri>model://ground_plane</uri></include>\n"
         "<include><uri>model://sun</uri></include>\n" +
         models + "</world>\n</sdf>\n";
}

std::string oneTreeWorld(const LinkXml& link) { return world(forestModel(link.text())); }

// parseWorld refuses `xml` with a message that names the document and contains every one of `parts`.
void expectRefused(const std::string& xml, const std::vector<std::string>& parts) {
  const Result<std::vector<TreePlacement>> sut = parseWorld(xml, "bad.world");
  ASSERT_FALSE(sut.isOk()) << "accepted:\n" << xml;
  const std::string& m = sut.status().message();
  EXPECT_EQ(m.rfind("bad.world", 0), 0u) << m;
  for (const std::string& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' not in: " << m;
}

TEST(WorldFileRead, AllTenForestGenWorldsHaveTwentyTrees) {
  for (int k = 0; k < 10; ++k) {
    const fs::path path = kWorldsDir / ("forest" + std::to_string(k) + ".world");
    const Result<std::vector<TreePlacement>> sut = readWorldFile(path.string());
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    EXPECT_EQ(sut.value().size(), 20u) << path;
    for (const TreePlacement& t : sut.value()) {
      // forest_gen: a 10 m square centred on the origin, scales in [0.3, 1], yaw in [0, 2 pi).
      EXPECT_LE(t.position_m.cwiseAbs().maxCoeff(), 5.0) << path;
      EXPECT_GE(t.scale, 0.3) << path;
      EXPECT_LE(t.scale, 1.0) << path;
      EXPECT_GE(t.yaw_rad, 0.0) << path;
      EXPECT_LT(t.yaw_rad, 2.0 * std::numbers::pi) << path;
    }
  }
}

TEST(WorldFileRead, FirstTreeOfForest0IsExactlyAsInTheFile) {
  // <pose>2.2537645306 -4.12767774163 0 0 0 6.15932265451 </pose>, Tree4.dae, scale 0.569341717575.
  const Result<std::vector<TreePlacement>> sut = readWorldFile((kWorldsDir / "forest0.world").string());
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  const TreePlacement& t = sut.value().front();
  EXPECT_EQ(t.mesh, 3);
  EXPECT_EQ(t.position_m.x(), 2.2537645306);
  EXPECT_EQ(t.position_m.y(), -4.12767774163);
  EXPECT_EQ(t.yaw_rad, 6.15932265451);
  EXPECT_EQ(t.scale, 0.569341717575);
  // The last one too: tree19, Tree6.dae.
  const TreePlacement& last = sut.value().back();
  EXPECT_EQ(last.mesh, 5);
  EXPECT_EQ(last.position_m.x(), -0.13596814208);
  EXPECT_EQ(last.position_m.y(), 3.99849096619);
  EXPECT_EQ(last.yaw_rad, 3.42265698657);
  EXPECT_EQ(last.scale, 0.580490540076);
}

TEST(WorldFileRead, ParseOfTheTextEqualsReadOfTheFile) {
  const fs::path path = kWorldsDir / "forest3.world";
  const Result<std::vector<TreePlacement>> from_file = readWorldFile(path.string());
  const Result<std::vector<TreePlacement>> sut = parseWorld(fileText(path), "forest3.world");
  ASSERT_TRUE(from_file.isOk() && sut.isOk());
  expectBitEqual(from_file.value(), sut.value());
}

TEST(WorldFileRoundTrip, RandomPlacementsAreReadBackBitExact) {
  std::mt19937_64 rng = test::seededRng(71);
  std::uniform_int_distribution<int> mesh(0, kNumTreeModels - 1);
  std::uniform_real_distribution<double> position(-500.0, 500.0),
      yaw(-std::numbers::pi, 3.0 * std::numbers::pi), scale(0.01, 5.0);
  std::vector<TreePlacement> trees(200);
  for (TreePlacement& t : trees) {
    t.mesh = mesh(rng);
    t.position_m = {position(rng), position(rng)};
    t.yaw_rad = yaw(rng);
    t.scale = scale(rng);
  }
  // Values whose shortest text is awkward: signed zero, subnormals, extremes, exact integers.
  trees[0].position_m = {-0.0, 0.0};
  trees[1].position_m = {std::numeric_limits<double>::denorm_min(), -std::numeric_limits<double>::max()};
  trees[1].scale = std::numeric_limits<double>::denorm_min();
  trees[2].position_m = {1e22, -1e-300};
  trees[2].yaw_rad = -0.0;
  trees[2].scale = std::numeric_limits<double>::max();
  trees[3].position_m = {0.1 + 0.2, 1.0 / 3.0};
  trees[3].yaw_rad = 5.0;

  const Result<std::vector<TreePlacement>> sut = parseWorld(formatWorld(trees), "random.world");
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  expectBitEqual(trees, sut.value());

  const std::string path = (fs::path(testing::TempDir()) / "world_file_test_random.world").string();
  ASSERT_TRUE(writeWorldFile(path, trees).isOk());
  const Result<std::vector<TreePlacement>> from_file = readWorldFile(path);
  ASSERT_TRUE(from_file.isOk()) << from_file.status().message();
  expectBitEqual(trees, from_file.value());
  fs::remove(path);
}

TEST(WorldFileRoundTrip, ForestGenWorldsSurviveFormatting) {
  for (int k = 0; k < 10; ++k) {
    const Result<std::vector<TreePlacement>> original =
        readWorldFile((kWorldsDir / ("forest" + std::to_string(k) + ".world")).string());
    ASSERT_TRUE(original.isOk()) << original.status().message();
    const Result<std::vector<TreePlacement>> sut = parseWorld(formatWorld(original.value()), "formatted");
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    expectBitEqual(original.value(), sut.value());
  }
}

TEST(WorldFileFormat, OutputIsSdfWithGroundPlaneSunAndOneStaticForestModel) {
  std::vector<TreePlacement> trees(3);
  trees[1].mesh = 5;
  trees[2].scale = 0.25;
  const std::string sut = formatWorld(trees);

  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(sut.c_str(), sut.size()), tinyxml2::XML_SUCCESS) << doc.ErrorStr();
  const tinyxml2::XMLElement* sdf = doc.RootElement();
  ASSERT_NE(sdf, nullptr);
  EXPECT_STREQ(sdf->Name(), "sdf");
  EXPECT_STREQ(sdf->Attribute("version"), "1.4");
  const tinyxml2::XMLElement* w = sdf->FirstChildElement("world");
  ASSERT_NE(w, nullptr);
  std::vector<std::string> includes;
  for (const tinyxml2::XMLElement* i = w->FirstChildElement("include"); i;
       i = i->NextSiblingElement("include"))
    includes.emplace_back(i->FirstChildElement("uri")->GetText());
  EXPECT_EQ(includes, (std::vector<std::string>{"model://ground_plane", "model://sun"}));
  const tinyxml2::XMLElement* model = w->FirstChildElement("model");
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->NextSiblingElement("model"), nullptr);
  EXPECT_STREQ(model->Attribute("name"), "forest");
  EXPECT_STREQ(model->FirstChildElement("static")->GetText(), "true");
  int links = 0;
  for (const tinyxml2::XMLElement* l = model->FirstChildElement("link"); l;
       l = l->NextSiblingElement("link")) {
    EXPECT_EQ(l->Attribute("name"), "tree" + std::to_string(links));
    for (const char* tag : {"visual", "collision"}) {
      const tinyxml2::XMLElement* uri = l->FirstChildElement(tag)
                                            ->FirstChildElement("geometry")
                                            ->FirstChildElement("mesh")
                                            ->FirstChildElement("uri");
      EXPECT_EQ(std::string(uri->GetText()),
                links == 1 ? "file://models_low_res/Tree6.dae" : "file://models_low_res/Tree1.dae");
    }
    ++links;
  }
  EXPECT_EQ(links, 3);
  EXPECT_NE(w->FirstChildElement("physics"), nullptr);
}

TEST(WorldFileWrite, RefusesInvalidTreesAndWritesNothing) {
  const std::string path = (fs::path(testing::TempDir()) / "world_file_test_refused.world").string();
  fs::remove(path);
  auto refused = [&](std::vector<TreePlacement> trees, const std::string& reason) {
    const Status sut = writeWorldFile(path, trees);
    ASSERT_FALSE(sut.isOk()) << reason;
    EXPECT_NE(sut.message().find(path), std::string::npos) << sut.message();
    EXPECT_NE(sut.message().find(reason), std::string::npos) << sut.message();
    EXPECT_FALSE(fs::exists(path));
  };
  refused({}, "no trees");
  std::vector<TreePlacement> trees(2);
  trees[1].mesh = 6;
  refused(trees, "tree 1: mesh 6 is not in 0..5");
  trees[1].mesh = -1;
  refused(trees, "mesh -1 is not in 0..5");
  trees[1] = {};
  trees[1].position_m.y() = std::numeric_limits<double>::quiet_NaN();
  refused(trees, "position is not finite");
  trees[1] = {};
  trees[1].yaw_rad = std::numeric_limits<double>::infinity();
  refused(trees, "yaw is not finite");
  trees[1] = {};
  trees[1].scale = 0.0;
  refused(trees, "scale 0 is not finite and positive");
  trees[1].scale = -2.5;
  refused(trees, "scale -2.5 is not finite and positive");
}

TEST(WorldFileWrite, ReplacesAnExistingFile) {
  const std::string path = (fs::path(testing::TempDir()) / "world_file_test_replace.world").string();
  std::ofstream(path) << "old contents";
  std::vector<TreePlacement> trees(1);
  trees[0].mesh = 2;
  ASSERT_TRUE(writeWorldFile(path, trees).isOk());
  EXPECT_EQ(fileText(path), formatWorld(trees));
  fs::remove(path);
}

TEST(WorldFileRead, MissingFileIsRefusedNamingIt) {
  const std::string path = (fs::path(testing::TempDir()) / "no_such_dir" / "missing.world").string();
  const Result<std::vector<TreePlacement>> sut = readWorldFile(path);
  ASSERT_FALSE(sut.isOk());
  EXPECT_NE(sut.status().message().find(path + ": cannot open"), std::string::npos) << sut.status().message();
}

TEST(WorldFileRead, DirectoryIsRefused) {
  const Result<std::vector<TreePlacement>> sut = readWorldFile(kWorldsDir.string());
  ASSERT_FALSE(sut.isOk());
  EXPECT_NE(sut.status().message().find("is a directory"), std::string::npos) << sut.status().message();
}

TEST(WorldFileRead, NotXmlIsRefused) {
  expectRefused("", {"empty document"});
  expectRefused(" \n\t", {"empty document"});
  expectRefused("hello world", {"bad.world:1:", "not well-formed XML"});
  expectRefused(std::string("<sdf>\0</sdf>", 12), {"byte 5 is NUL"});
  expectRefused("<gazebo version=\"1.0\"/>", {"root element is <gazebo>, expected <sdf>"});
  expectRefused("<sdf/><sdf/>", {"more than one top-level element"});
}

TEST(WorldFileRead, MalformedXmlGivesTinyxml2sLine) {
  expectRefused("<?xml version=\"1.0\"?>\n<sdf>\n  <world>\n</sdf>\n",
                {"bad.world:3:", "not well-formed XML"});
  // A forest_gen world cut short in the middle of a link.
  const std::string text = fileText(kWorldsDir / "forest0.world");
  expectRefused(text.substr(0, text.find("<link name=\"tree5\">") + 40), {"not well-formed XML"});
}

TEST(WorldFileRead, EveryStrictPrefixOfAWorldIsRefused) {
  const std::string text = fileText(kWorldsDir / "forest1.world");
  const std::size_t complete = text.rfind("</sdf>") + 6;
  for (std::size_t n = 0; n < complete; n += 3) {
    const Result<std::vector<TreePlacement>> sut = parseWorld(std::string_view(text).substr(0, n), "prefix");
    ASSERT_FALSE(sut.isOk()) << "prefix of " << n << " bytes accepted";
  }
  EXPECT_TRUE(parseWorld(std::string_view(text).substr(0, complete), "prefix").isOk());
}

TEST(WorldFileRead, NoWorldIsRefused) {
  expectRefused("<?xml version=\"1.0\"?>\n<sdf version=\"1.4\">\n</sdf>\n", {"bad.world:2:", "no <world>"});
  expectRefused("<sdf><world name=\"a\"/><world name=\"b\"/></sdf>", {"more than one <world>"});
}

TEST(WorldFileRead, WorldWithoutTreesIsRefused) {
  expectRefused(world(""), {"no trees"});
  // A model without mesh geometry is not a forest: ignored, so still no trees.
  expectRefused(world("<model name=\"box\"><link name=\"l\"><collision name=\"c\"><geometry><box><size>1 1 1"
                      "</size></box></geometry></collision></link></model>\n"),
                {"no trees"});
  expectRefused(world(forestModel("")), {"no trees"});
}

TEST(WorldFileRead, TreeWithoutPoseIsRefused) {
  LinkXml link;
  link.pose.reset();
  expectRefused(oneTreeWorld(link), {"link 'tree0' of model 'forest'", "no <pose>"});
}

TEST(WorldFileRead, PoseThatIsNotSixFiniteNumbersIsRefused) {
  for (const char* pose : {"1 2 0 0 0", "1 2 0 0 0 0 7", "1 x 0 0 0 0", "1 2 0 0 0 nan", "inf 2 0 0 0 0",
                           "1e999 2 0 0 0 0", "1,5 2 0 0 0 0", "", "0x1p3 2 0 0 0 0"}) {
    SCOPED_TRACE(pose);
    LinkXml link;
    link.pose = pose;
    expectRefused(oneTreeWorld(link), {"link 'tree0' of model 'forest'", "is not 6 finite numbers"});
  }
}

TEST(WorldFileRead, NonZeroHeightRollOrPitchIsRefusedWithTheReason) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1 2 0.5 0 0 3", "pose z = 0.5 is not 0"},
      {"1 2 0 -0.25 0 3", "pose roll = -0.25 is not 0"},
      {"1 2 0 0 1e-9 3", "pose pitch = 1e-09 is not 0"}};
  for (const auto& [pose, reason] : cases) {
    LinkXml link;
    link.name = "tree7";
    link.pose = pose;
    expectRefused(oneTreeWorld(link), {"link 'tree7' of model 'forest'", reason, "upright on the ground"});
  }
  LinkXml negative_zero;
  negative_zero.pose = "1 2 -0 -0.0 0e5 3";  // zeros however written are zero
  EXPECT_TRUE(parseWorld(oneTreeWorld(negative_zero), "ok.world").isOk());
}

TEST(WorldFileRead, PoseRelativeToAnotherFrameIsRefused) {
  std::string xml = oneTreeWorld(LinkXml{});
  xml.replace(xml.find("<pose>"), 6, "<pose relative_to=\"rock\">");
  expectRefused(xml, {"link 'tree0'", "relative_to='rock'"});
}

TEST(WorldFileRead, UnknownMeshReferenceIsRefusedNamingIt) {
  for (const char* uri : {"file://models_low_res/Tree7.dae", "file://models_low_res/Tree0.dae",
                          "file://models_low_res/Rock.dae", "file://models_low_res/tree4.dae",
                          "file://models_low_res/Tree4.DAE", "file://models_low_res/MyTree4.dae",
                          "file://models_low_res/Tree4.dae.bak", "model://trees/", ""}) {
    SCOPED_TRACE(uri);
    LinkXml link;
    link.visual_uri = uri;
    link.collision_uri = uri;
    expectRefused(oneTreeWorld(link),
                  {"link 'tree0' of model 'forest'", std::string("unknown mesh reference '") + uri + "'"});
  }
}

TEST(WorldFileRead, AcceptsTheUriFormsOfATreeMesh) {
  for (const char* uri :
       {"file://models_low_res/Tree2.dae", "model://forest_trees/meshes/Tree2.dae",
        "/home/user/models/Tree2.dae", "Tree2.dae", "\n   file://models_low_res/Tree2.dae  \n"}) {
    SCOPED_TRACE(uri);
    LinkXml link;
    link.visual_uri = uri;
    link.collision_uri = "file://models_low_res/Tree2.dae";
    const Result<std::vector<TreePlacement>> sut = parseWorld(oneTreeWorld(link), "ok.world");
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    EXPECT_EQ(sut.value().at(0).mesh, 1);
  }
}

TEST(WorldFileRead, ScaleThatIsNotThreeEqualFinitePositiveNumbersIsRefused) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"0 0 0", "scale '0 0 0' is not positive: 0"},
      {"-0.5 -0.5 -0.5", "scale '-0.5 -0.5 -0.5' is not positive: -0.5"},
      {"-0 -0 -0", "is not positive: -0"},
      {"1 1", "scale '1 1' is not 3 finite numbers"},
      {"1 1 1 1", "is not 3 finite numbers"},
      {"nan nan nan", "is not 3 finite numbers"},
      {"inf inf inf", "is not 3 finite numbers"},
      {"0.5 0.5 0.6", "scale '0.5 0.5 0.6' is not uniform"}};
  for (const auto& [scale, reason] : cases) {
    SCOPED_TRACE(scale);
    LinkXml link;
    link.visual_scale = scale;
    link.collision_scale = scale;
    expectRefused(oneTreeWorld(link), {"link 'tree0' of model 'forest'", reason});
  }
}

TEST(WorldFileRead, MissingScaleIsSdfsDefaultOfOne) {
  LinkXml link;
  link.visual_scale.reset();
  link.collision_scale.reset();
  const Result<std::vector<TreePlacement>> sut = parseWorld(oneTreeWorld(link), "ok.world");
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  EXPECT_EQ(sut.value().at(0).scale, 1.0);
}

TEST(WorldFileRead, VisualAndCollisionThatDisagreeAreRefused) {
  LinkXml mesh;
  mesh.collision_uri = "file://models_low_res/Tree2.dae";
  expectRefused(oneTreeWorld(mesh),
                {"link 'tree0'", "visual mesh Tree4.dae and collision mesh Tree2.dae differ"});
  LinkXml scale;
  scale.collision_scale = "0.75 0.75 0.75";
  expectRefused(oneTreeWorld(scale), {"link 'tree0'",
                                      "visual scale '0.5 0.5 0.5' and collision scale "
                                      "'0.75 0.75 0.75' differ"});
  LinkXml missing;
  missing.collision_scale.reset();  // the default 1 against 0.5
  expectRefused(oneTreeWorld(missing), {"differ"});
}

TEST(WorldFileRead, TreeLinkWithoutCollisionOrWithTwoVisualsIsRefused) {
  std::string no_collision = oneTreeWorld(LinkXml{});
  const std::size_t c = no_collision.find("<collision");
  no_collision.erase(c, no_collision.find("</collision>") + 13 - c);
  expectRefused(no_collision, {"link 'tree0'", "no <collision>"});

  std::string two_visuals = oneTreeWorld(LinkXml{});
  const std::size_t v = two_visuals.find("<visual");
  const std::size_t v_end = two_visuals.find("</visual>") + 10;
  two_visuals.insert(v_end, two_visuals.substr(v, v_end - v));
  expectRefused(two_visuals, {"link 'tree0'", "more than one <visual>"});
}

TEST(WorldFileRead, LinkWithoutMeshInAForestModelIsRefused) {
  LinkXml tree;
  const std::string cylinder =
      "<link name=\"pole\"><pose>0 0 0 0 0 0</pose><visual name=\"v\"><geometry>"
      "<cylinder><radius>1</radius><length>2</length></cylinder></geometry></visual>"
      "<collision name=\"c\"><geometry><cylinder><radius>1</radius><length>2</length>"
      "</cylinder></geometry></collision></link>\n";
  expectRefused(world(forestModel(tree.text() + cylinder)),
                {"link 'pole' of model 'forest'", "geometry is <cylinder>, not a tree mesh"});
  expectRefused(world(forestModel(tree.text() + "<link name=\"empty\"/>\n")),
                {"link 'empty' of model 'forest'", "no <visual>"});
}

TEST(WorldFileRead, ModelsWithoutMeshesAreIgnoredBesideTheForest) {
  const std::string other =
      "<model name=\"marker\"><pose>3 4 5 0 0 1</pose><link name=\"l\"><visual name=\"v\">"
      "<geometry><box><size>1 1 1</size></box></geometry></visual></link></model>\n";
  const Result<std::vector<TreePlacement>> sut =
      parseWorld(world(other + forestModel(LinkXml{}.text())), "ok");
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  ASSERT_EQ(sut.value().size(), 1u);
  EXPECT_EQ(sut.value()[0].position_m, Eigen::Vector2d(1.5, -2.25));
  EXPECT_EQ(sut.value()[0].yaw_rad, 0.75);
  EXPECT_EQ(sut.value()[0].scale, 0.5);
  EXPECT_EQ(sut.value()[0].mesh, 3);
}

TEST(WorldFileRead, TreesOfSeveralAndNestedModelsAreReadInDocumentOrder) {
  LinkXml a, b, c;
  a.pose = "1 0 0 0 0 0";
  b.pose = "2 0 0 0 0 0";
  c.pose = "3 0 0 0 0 0";
  const std::string nested = "<model name=\"outer\"><pose>0 0 0 0 0 0</pose>" + b.text() +
                             "<model name=\"inner\">" + c.text() + "</model></model>\n";
  const Result<std::vector<TreePlacement>> sut = parseWorld(world(forestModel(a.text()) + nested), "ok");
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  ASSERT_EQ(sut.value().size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(sut.value()[i].position_m.x(), i + 1.0);
}

TEST(WorldFileRead, ModelWithANonZeroPoseHoldingTreesIsRefused) {
  expectRefused(world(forestModel(LinkXml{}.text(), "<pose>10 0 0 0 0 0</pose>\n")),
                {"model 'forest' holds trees but has a non-zero pose '10 0 0 0 0 0'"});
  const std::string nested = "<model name=\"outer\"><pose>0 0 0 0 0 1.5</pose><model name=\"inner\">" +
                             LinkXml{}.text() + "</model></model>\n";
  expectRefused(world(nested), {"model 'outer' holds trees but has a non-zero pose '0 0 0 0 0 1.5'"});
  expectRefused(world(forestModel(LinkXml{}.text(), "<pose>0 0 0</pose>\n")),
                {"model 'forest'", "is not 6 finite numbers"});
}

TEST(WorldFileRead, TwoLinksOfTheSameNameAreRefused) {
  expectRefused(world(forestModel(LinkXml{}.text() + LinkXml{}.text())),
                {"link 'tree0' of model 'forest'", "a second link of this name"});
}

}  // namespace
}  // namespace scrollgrid::sim
