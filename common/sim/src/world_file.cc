#include "scrollgrid/sim/world_file.h"

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <system_error>
#include <tinyxml2.h>
#include <unistd.h>

namespace scrollgrid::sim {
namespace {

namespace tx = tinyxml2;

constexpr std::string_view kWhitespace = " \t\r\n";

std::string_view trimmed(std::string_view s) {
  const std::size_t first = s.find_first_not_of(kWhitespace);
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(kWhitespace) - first + 1);
}

// The shortest text that reads back (std::from_chars, strtod, Gazebo's stream >>) to exactly `v`.
void appendNumber(std::string* out, double v) {
  std::array<char, 32> buf{};
  const std::to_chars_result r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out->append(buf.data(), r.ptr);
}

std::string numberText(double v) {
  std::string s;
  appendNumber(&s, v);
  return s;
}

// Whitespace-separated numbers of an element's text; false when a token is not a whole finite number.
bool parseFiniteNumbers(std::string_view text, std::vector<double>* out) {
  out->clear();
  std::size_t i = 0;
  while (true) {
    i = text.find_first_not_of(kWhitespace, i);
    if (i == std::string_view::npos) return true;
    std::size_t end = text.find_first_of(kWhitespace, i);
    if (end == std::string_view::npos) end = text.size();
    double v = 0.0;
    const std::from_chars_result r = std::from_chars(text.data() + i, text.data() + end, v);
    if (r.ec != std::errc() || r.ptr != text.data() + end || !std::isfinite(v)) return false;
    out->push_back(v);
    i = end;
  }
}

// The file name of mesh `index` and its index from a uri (-1 when the uri names no tree mesh).
std::string meshFileName(int index) { return "Tree" + std::to_string(index + 1) + ".dae"; }

int meshIndexOfUri(std::string_view uri) {
  const std::size_t slash = uri.rfind('/');
  const std::string_view file = slash == std::string_view::npos ? uri : uri.substr(slash + 1);
  if (file.size() != 9 || file.substr(0, 4) != "Tree" || file.substr(5) != ".dae") return -1;
  if (file[4] < '1' || file[4] > '0' + kNumTreeModels) return -1;
  return file[4] - '1';
}

const char* textOf(const tx::XMLElement* e) { return e->GetText() != nullptr ? e->GetText() : ""; }

std::string nameOf(const tx::XMLElement* e) {
  const char* n = e->Attribute("name");
  return n != nullptr ? std::string("'") + n + "'" : std::string("(unnamed)");
}

// The reader: the document's name and the link or model being read, for the messages.
class WorldReader {
 public:
  explicit WorldReader(std::string_view name) : name_(name) {}

  Result<std::vector<TreePlacement>> read(std::string_view xml) {
    if (const std::size_t nul = xml.find('\0'); nul != std::string_view::npos)
      return fail(nullptr, "byte " + std::to_string(nul) + " is NUL: not a text XML file");
    tx::XMLDocument doc;
    if (doc.Parse(xml.data(), xml.size()) != tx::XML_SUCCESS) {
      if (doc.ErrorID() == tx::XML_ERROR_EMPTY_DOCUMENT)
        return fail(nullptr, "empty document: no XML element");
      // ErrorStr() is "Error=NAME ErrorID=.. (0x..) Line number=..[: detail]"; keep the name and detail.
      const std::string str = doc.ErrorStr();
      const std::size_t detail = str.find(": ");
      return Status::invalid(std::string(name_) + ":" + std::to_string(doc.ErrorLineNum()) +
                             ": not well-formed XML: " + doc.ErrorName() +
                             (detail == std::string::npos ? "" : " (" + str.substr(detail + 2) + ")"));
    }
    const tx::XMLElement* root = doc.RootElement();
    if (root == nullptr) return fail(nullptr, "no XML element");
    if (root->NextSiblingElement() != nullptr)
      return fail(root->NextSiblingElement(), "more than one top-level element: not well-formed XML");
    if (std::strcmp(root->Name(), "sdf") != 0)
      return fail(root, std::string("root element is <") + root->Name() + ">, expected <sdf>");
    const tx::XMLElement* world = root->FirstChildElement("world");
    if (world == nullptr) return fail(root, "no <world> element in <sdf>");
    if (world->NextSiblingElement("world") != nullptr)
      return fail(world->NextSiblingElement("world"), "more than one <world>");

    std::vector<TreePlacement> trees;
    for (const tx::XMLElement* m = world->FirstChildElement("model"); m != nullptr;
         m = m->NextSiblingElement("model")) {
      if (Status s = readModel(m, nullptr, &trees); !s) return s;
    }
    if (trees.empty()) return fail(world, "no trees: no link of any model has a Tree1.dae .. Tree6.dae mesh");
    return trees;
  }

 private:
  // "NAME:LINE: [link 'L' of model 'M': ]what".
  Status fail(const tx::XMLElement* at, const std::string& what) const {
    std::string m(name_);
    if (at != nullptr) m += ":" + std::to_string(at->GetLineNum());
    m += ": ";
    if (!context_.empty()) m += context_ + ": ";
    return Status::invalid(m + what);
  }

  // The one child `tag` of `parent`, nullptr when there is none, an error when there are more.
  Result<const tx::XMLElement*> optionalChild(const tx::XMLElement* parent, const char* tag) const {
    const tx::XMLElement* c = parent->FirstChildElement(tag);
    if (c != nullptr && c->NextSiblingElement(tag) != nullptr)
      return fail(c->NextSiblingElement(tag),
                  std::string("more than one <") + tag + "> in <" + parent->Name() + ">");
    return c;
  }

  static bool hasMesh(const tx::XMLElement* link) {
    for (const char* tag : {"visual", "collision"}) {
      for (const tx::XMLElement* vc = link->FirstChildElement(tag); vc != nullptr;
           vc = vc->NextSiblingElement(tag)) {
        const tx::XMLElement* g = vc->FirstChildElement("geometry");
        if (g != nullptr && g->FirstChildElement("mesh") != nullptr) return true;
      }
    }
    return false;
  }

  // A <pose>: 6 finite numbers in the parent's frame (no relative_to / frame attribute).
  Result<std::array<double, 6>> readPose(const tx::XMLElement* pose) const {
    for (const char* attribute : {"relative_to", "frame"}) {
      const char* v = pose->Attribute(attribute);
      if (v != nullptr && *v != '\0')
        return fail(pose, std::string("pose ") + attribute + "='" + v +
                              "' is not supported: poses must be in the parent's frame");
    }
    std::vector<double> v;
    if (!parseFiniteNumbers(textOf(pose), &v) || v.size() != 6)
      return fail(pose, "pose '" + std::string(trimmed(textOf(pose))) +
                            "' is not 6 finite numbers (x y z roll pitch yaw)");
    return std::array<double, 6>{v[0], v[1], v[2], v[3], v[4], v[5]};
  }

  // An optional <pose> of `parent` that must be zero if present; `what` names the parent.
  Status requireZeroPose(const tx::XMLElement* parent, const std::string& what) const {
    Result<const tx::XMLElement*> pose = optionalChild(parent, "pose");
    if (!pose) return pose.status();
    if (pose.value() == nullptr) return Status::ok();
    Result<std::array<double, 6>> p = readPose(pose.value());
    if (!p) return p.status();
    for (double x : p.value()) {
      if (x != 0.0)
        return fail(pose.value(), what + " has a non-zero pose '" +
                                      std::string(trimmed(textOf(pose.value()))) +
                                      "': the tree poses would not be in the world's coordinates");
    }
    return Status::ok();
  }

  struct MeshRef {
    int mesh = -1;
    double scale = 1.0;
    std::string scale_text = "1 1 1";
  };

  // The tree mesh of the one <visual> or <collision> (`tag`) of a tree link.
  Result<MeshRef> readMesh(const tx::XMLElement* link, const char* tag) const {
    const tx::XMLElement* vc = link->FirstChildElement(tag);
    if (vc == nullptr)
      return fail(link,
                  std::string("no <") + tag + ">: forest_gen gives each tree a visual and a collision mesh");
    if (const tx::XMLElement* second = vc->NextSiblingElement(tag); second != nullptr)
      return fail(second, std::string("more than one <") + tag + ">: forest_gen writes one per tree");
    if (Status s = requireZeroPose(vc, std::string("<") + tag + ">"); !s) return s;
    Result<const tx::XMLElement*> geometry = optionalChild(vc, "geometry");
    if (!geometry) return geometry.status();
    if (geometry.value() == nullptr)
      return fail(vc, std::string(tag) + " has no <geometry>: a model holding trees may hold only trees");
    Result<const tx::XMLElement*> mesh = optionalChild(geometry.value(), "mesh");
    if (!mesh) return mesh.status();
    if (mesh.value() == nullptr) {
      const tx::XMLElement* shape = geometry.value()->FirstChildElement();
      return fail(geometry.value(),
                  std::string(tag) + " geometry is " +
                      (shape != nullptr ? std::string("<") + shape->Name() + ">" : "empty") +
                      ", not a tree mesh: a model holding trees may hold only trees");
    }
    Result<const tx::XMLElement*> uri = optionalChild(mesh.value(), "uri");
    if (!uri) return uri.status();
    if (uri.value() == nullptr) return fail(mesh.value(), std::string(tag) + " mesh has no <uri>");
    MeshRef ref;
    const std::string_view uri_text = trimmed(textOf(uri.value()));
    ref.mesh = meshIndexOfUri(uri_text);
    if (ref.mesh < 0)
      return fail(uri.value(), std::string("unknown mesh reference '") + std::string(uri_text) + "' in " +
                                   tag + ": a tree is models_low_res/Tree1.dae .. Tree6.dae");
    Result<const tx::XMLElement*> scale = optionalChild(mesh.value(), "scale");
    if (!scale) return scale.status();
    if (scale.value() != nullptr) {
      const tx::XMLElement* e = scale.value();
      ref.scale_text = trimmed(textOf(e));
      std::vector<double> v;
      const std::string quoted = std::string(tag) + " scale '" + ref.scale_text + "'";
      if (!parseFiniteNumbers(ref.scale_text, &v) || v.size() != 3)
        return fail(e, quoted + " is not 3 finite numbers");
      if (v[0] != v[1] || v[0] != v[2])
        return fail(e, quoted + " is not uniform: forest_gen scales a tree by one factor");
      if (!(v[0] > 0.0)) return fail(e, quoted + " is not positive: " + numberText(v[0]));
      ref.scale = v[0];
    }
    return ref;
  }

  Result<TreePlacement> readTreeLink(const tx::XMLElement* link) const {
    Result<MeshRef> visual = readMesh(link, "visual");
    if (!visual) return visual.status();
    Result<MeshRef> collision = readMesh(link, "collision");
    if (!collision) return collision.status();
    if (visual.value().mesh != collision.value().mesh)
      return fail(link, "visual mesh " + meshFileName(visual.value().mesh) + " and collision mesh " +
                            meshFileName(collision.value().mesh) + " differ");
    if (visual.value().scale != collision.value().scale)
      return fail(link, "visual scale '" + visual.value().scale_text + "' and collision scale '" +
                            collision.value().scale_text + "' differ");
    Result<const tx::XMLElement*> pose = optionalChild(link, "pose");
    if (!pose) return pose.status();
    if (pose.value() == nullptr) return fail(link, "no <pose> (forest_gen writes 'x y 0 0 0 yaw')");
    Result<std::array<double, 6>> p = readPose(pose.value());
    if (!p) return p.status();
    static constexpr std::array<const char*, 3> kMustBeZero = {"z", "roll", "pitch"};
    for (int k = 0; k < 3; ++k) {
      const double v = p.value()[2 + k];
      if (v != 0.0)
        return fail(pose.value(),
                    std::string("pose ") + kMustBeZero[k] + " = " + numberText(v) +
                        " is not 0: forest_gen stands trees upright on the ground (z, roll, pitch 0)");
    }
    TreePlacement t;
    t.mesh = visual.value().mesh;
    t.position_m = {p.value()[0], p.value()[1]};
    t.yaw_rad = p.value()[5];
    t.scale = visual.value().scale;
    return t;
  }

  // Why the pose of `model` keeps its links' poses from being world coordinates; empty when it has no pose
  // or a zero one.
  static std::string posePreventingWorldCoordinates(const tx::XMLElement* model) {
    const tx::XMLElement* pose = model->FirstChildElement("pose");
    if (pose == nullptr) return {};
    if (pose->NextSiblingElement("pose") != nullptr) return "more than one <pose>";
    const std::string text(trimmed(textOf(pose)));
    for (const char* attribute : {"relative_to", "frame"}) {
      const char* v = pose->Attribute(attribute);
      if (v != nullptr && *v != '\0') return std::string("a pose ") + attribute + "='" + v + "'";
    }
    std::vector<double> v;
    if (!parseFiniteNumbers(text, &v) || v.size() != 6)
      return "a pose '" + text + "' that is not 6 finite numbers";
    for (double x : v) {
      if (x != 0.0) return "a non-zero pose '" + text + "'";
    }
    return {};
  }

  // Trees of `model` and of its nested models. `offset_model`: the nearest enclosing model (or this one)
  // whose pose is not zero, nullptr when none; trees below it are an error.
  Status readModel(const tx::XMLElement* model, const tx::XMLElement* offset_model,
                   std::vector<TreePlacement>* out) {
    std::string offset_reason;
    if (offset_model == nullptr) {
      offset_reason = posePreventingWorldCoordinates(model);
      if (!offset_reason.empty()) offset_model = model;
    } else {
      offset_reason = posePreventingWorldCoordinates(offset_model);
    }
    bool holds_trees = false;
    for (const tx::XMLElement* l = model->FirstChildElement("link"); l != nullptr;
         l = l->NextSiblingElement("link"))
      holds_trees = holds_trees || hasMesh(l);
    if (holds_trees) {
      if (offset_model != nullptr)
        return fail(offset_model->FirstChildElement("pose"),
                    "model " + nameOf(offset_model) + " holds trees but has " + offset_reason +
                        ": the tree poses would not be in the world's coordinates");
      std::set<std::string> names;
      for (const tx::XMLElement* l = model->FirstChildElement("link"); l != nullptr;
           l = l->NextSiblingElement("link")) {
        if (l->Attribute("name") == nullptr)
          return fail(l, "a link of model " + nameOf(model) + " has no name attribute");
        context_ = "link " + nameOf(l) + " of model " + nameOf(model);
        if (!names.insert(nameOf(l)).second) return fail(l, "a second link of this name in the model");
        Result<TreePlacement> t = readTreeLink(l);
        if (!t) return t.status();
        out->push_back(t.value());
      }
      context_.clear();
    }
    for (const tx::XMLElement* m = model->FirstChildElement("model"); m != nullptr;
         m = m->NextSiblingElement("model")) {
      if (Status s = readModel(m, offset_model, out); !s) return s;
    }
    return Status::ok();
  }

  std::string_view name_;
  std::string context_;  // "link 'tree3' of model 'forest'" while reading a link
};

Status checkTrees(const std::vector<TreePlacement>& trees) {
  if (trees.empty()) return Status::invalid("no trees: a forest world needs at least one");
  for (std::size_t i = 0; i < trees.size(); ++i) {
    const TreePlacement& t = trees[i];
    const std::string at = "tree " + std::to_string(i) + ": ";
    if (t.mesh < 0 || t.mesh >= kNumTreeModels)
      return Status::invalid(at + "mesh " + std::to_string(t.mesh) + " is not in 0..5");
    if (!t.position_m.allFinite()) return Status::invalid(at + "position is not finite");
    if (!std::isfinite(t.yaw_rad)) return Status::invalid(at + "yaw is not finite");
    if (!std::isfinite(t.scale) || !(t.scale > 0.0))
      return Status::invalid(at + "scale " + numberText(t.scale) + " is not finite and positive");
  }
  return Status::ok();
}

void appendMesh(std::string* out, const char* tag, const TreePlacement& t) {
  std::string s;
  appendNumber(&s, t.scale);
  *out += std::string("        <") + tag + " name=\"" + tag + "\">\n" +
          "          <geometry>\n"
          "            <mesh>\n"
          "              <uri>file://models_low_res/" +
          meshFileName(t.mesh) + "</uri>\n" + "              <scale>" + s + " " + s + " " + s + "</scale>\n" +
          "            </mesh>\n"
          "          </geometry>\n";
  if (std::strcmp(tag, "collision") == 0) *out += "          <max_contacts>0</max_contacts>\n";
  *out += std::string("        </") + tag + ">\n";
}

// forest_gen's physics settings, as it writes them.
constexpr std::string_view kPhysics = R"(    <physics name='default_physics' default='0' type='ode'>
      <ode>
        <solver>
          <type>quick</type>
          <iters>1000</iters>
          <sor>1.3</sor>
          <use_dynamic_moi_rescaling>0</use_dynamic_moi_rescaling>
        </solver>
        <constraints>
          <cfm>0</cfm>
          <erp>0.2</erp>
          <contact_max_correcting_vel>100</contact_max_correcting_vel>
          <contact_surface_layer>0.001</contact_surface_layer>
        </constraints>
      </ode>
      <max_step_size>0.01</max_step_size>
      <real_time_factor>1</real_time_factor>
      <real_time_update_rate>100</real_time_update_rate>
      <gravity>0 0 -9.8</gravity>
      <magnetic_field>6e-06 2.3e-05 -4.2e-05</magnetic_field>
    </physics>
)";

}  // namespace

Result<std::vector<TreePlacement>> parseWorld(std::string_view xml, std::string_view name_for_errors) {
  return WorldReader(name_for_errors).read(xml);
}

std::string formatWorld(const std::vector<TreePlacement>& trees) {
  const Status valid = checkTrees(trees);
  SCROLLGRID_CHECK(valid.isOk(), valid.message().c_str());
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<sdf version=\"1.4\">\n"
      "  <world name=\"default\">\n"
      "    <include>\n"
      "      <uri>model://ground_plane</uri>\n"
      "    </include>\n"
      "    <include>\n"
      "      <uri>model://sun</uri>\n"
      "    </include>\n"
      "    <scene>\n"
      "      <shadows>0</shadows>\n"
      "    </scene>\n"
      "    <model name=\"forest\">\n"
      "      <static>true</static>\n";
  out.reserve(out.size() + trees.size() * 900 + kPhysics.size() + 64);
  for (std::size_t i = 0; i < trees.size(); ++i) {
    const TreePlacement& t = trees[i];
    out += "      <link name=\"tree" + std::to_string(i) + "\">\n        <pose>";
    appendNumber(&out, t.position_m.x());
    out += ' ';
    appendNumber(&out, t.position_m.y());
    out += " 0 0 0 ";
    appendNumber(&out, t.yaw_rad);
    out += "</pose>\n";
    appendMesh(&out, "visual", t);
    appendMesh(&out, "collision", t);
    out += "      </link>\n";
  }
  out += "    </model>\n";
  out += kPhysics;
  out += "  </world>\n</sdf>\n";
  return out;
}

Result<std::vector<TreePlacement>> readWorldFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return Status::invalid(path + ": is a directory, not a world file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::invalid(path + ": cannot open: " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::invalid(path + ": read failed: " + std::strerror(errno));
  return parseWorld(text, path);
}

Status writeWorldFile(const std::string& path, const std::vector<TreePlacement>& trees) {
  if (Status s = checkTrees(trees); !s) return Status::invalid(path + ": not written: " + s.message());
  const std::string text = formatWorld(trees);
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status::invalid(path + ": cannot write " + tmp + ": " + std::strerror(errno));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      const std::string reason = std::strerror(errno);
      std::remove(tmp.c_str());
      return Status::invalid(path + ": writing " + tmp + " failed: " + reason);
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return Status::invalid(path + ": cannot rename " + tmp + " to it: " + ec.message());
  }
  return Status::ok();
}

}  // namespace scrollgrid::sim
