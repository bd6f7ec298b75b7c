#include "client/gltf_writer.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/file_util.h"
#include "nlohmann/json.hpp"

namespace stylemotion::client {
namespace {

using nlohmann::json;
using Vec = std::array<double, 3>;

constexpr int kFloat = 5126, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr double kBoneRadius = 0.025;  // metres: the stand-in body's boxes

// The binary chunk and the JSON that describes it, one bufferView per accessor.
class GltfBuilder {
 public:
  json& doc() { return doc_; }
  const std::string& bin() const { return bin_; }

  int Floats(const std::vector<float>& v, const char* type, int components,
             int target, bool min_max) {
    const int accessor = Add(v.data(), v.size() * 4, kFloat,
                             v.size() / components, type, target);
    if (min_max) {
      json lo = json::array(), hi = json::array();
      for (int c = 0; c < components; ++c) {
        float a = v[c], b = v[c];
        for (size_t i = c; i < v.size(); i += components) {
          a = std::min(a, v[i]);
          b = std::max(b, v[i]);
        }
        lo.push_back(a);
        hi.push_back(b);
      }
      doc_["accessors"][accessor]["min"] = lo;
      doc_["accessors"][accessor]["max"] = hi;
    }
    return accessor;
  }
  int Shorts(const std::vector<uint16_t>& v, const char* type, int components,
             int target) {
    return Add(v.data(), v.size() * 2, kUnsignedShort, v.size() / components,
               type, target);
  }

 private:
  int Add(const void* data, size_t bytes, int component_type, size_t count,
          const char* type, int target) {
    json view = {
        {"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes}};
    if (target != 0) view["target"] = target;
    bin_.append(static_cast<const char*>(data), bytes);
    bin_.append((4 - bin_.size() % 4) % 4, '\0');
    doc_["bufferViews"].push_back(view);
    doc_["accessors"].push_back({{"bufferView", doc_["bufferViews"].size() - 1},
                                 {"componentType", component_type},
                                 {"count", count},
                                 {"type", type}});
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }
  json doc_ = {{"asset", {{"version", "2.0"}, {"generator", "StyleMotion"}}},
               {"bufferViews", json::array()},
               {"accessors", json::array()}};  // objects: pairs of pairs
  std::string bin_;
};

Vec Of(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }
Vec Add(const Vec& a, const Vec& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec Scale(const Vec& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
          a[0] * b[1] - a[1] * b[0]};
}
double Norm(const Vec& a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

// Rest-pose pivots (all rotations identity) and each joint's bone vector.
void RestPose(const v1::Skeleton& s, std::vector<Vec>* pivot,
              std::vector<Vec>* bone) {
  const int n = s.joints_size();
  pivot->assign(n, Vec{0, 0, 0});
  bone->assign(n, Vec{0, 0, 0});
  for (int j = 0; j < n; ++j) {
    const int p = s.joints(j).parent();
    if (p >= 0) {
      (*pivot)[j] = Add((*pivot)[p], Of(s.joints(j).rest_offset()));
      (*bone)[p] = Of(s.joints(j).rest_offset());
    }
  }
  for (int j = 0; j < n; ++j) {
    if (Norm((*bone)[j]) == 0) (*bone)[j] = Of(s.end_offsets(j));
  }
}

// A box around each bone, bound to its joint; the skin's inverse bind matrices.
void AddBody(const v1::Skeleton& s, GltfBuilder* b) {
  std::vector<Vec> pivot, bone;
  RestPose(s, &pivot, &bone);
  std::vector<float> positions, weights, bind;
  std::vector<uint16_t> joints, indices;
  for (int j = 0; j < s.joints_size(); ++j) {
    bind.insert(bind.end(), {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0,
                             static_cast<float>(-pivot[j][0]),
                             static_cast<float>(-pivot[j][1]),
                             static_cast<float>(-pivot[j][2]), 1});
    const double length = Norm(bone[j]);
    if (length < 1e-4) continue;
    const Vec up =
        std::abs(bone[j][1]) < 0.9 * length ? Vec{0, 1, 0} : Vec{1, 0, 0};
    Vec u = Cross(bone[j], up), v;
    u = Scale(u, kBoneRadius / Norm(u));
    v = Cross(bone[j], u);
    v = Scale(v, kBoneRadius / Norm(v));
    const uint16_t first = static_cast<uint16_t>(positions.size() / 3);
    for (const Vec& end : {pivot[j], Add(pivot[j], bone[j])}) {
      for (const auto& [su, sv] :
           {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        const Vec p = Add(end, Add(Scale(u, su), Scale(v, sv)));
        positions.insert(positions.end(),
                         {static_cast<float>(p[0]), static_cast<float>(p[1]),
                          static_cast<float>(p[2])});
        weights.insert(weights.end(), {1, 0, 0, 0});
        joints.insert(joints.end(), {static_cast<uint16_t>(j), 0, 0, 0});
      }
    }
    const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7},
                              {0, 1, 5}, {0, 5, 4}, {1, 2, 6}, {1, 6, 5},
                              {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    for (const auto& f : faces) {
      for (int k : f) indices.push_back(static_cast<uint16_t>(first + k));
    }
  }
  json& doc = b->doc();
  const int position = b->Floats(positions, "VEC3", 3, kArrayBuffer, true);
  const int joint = b->Shorts(joints, "VEC4", 4, kArrayBuffer);
  const int weight = b->Floats(weights, "VEC4", 4, kArrayBuffer, false);
  const int index = b->Shorts(indices, "SCALAR", 1, kElementArrayBuffer);
  json material = {{"name", "body"}, {"doubleSided", true}};
  material["pbrMetallicRoughness"] = {
      {"baseColorFactor", {0.25, 0.45, 0.75, 1.0}}, {"metallicFactor", 0.0}};
  doc["materials"] = json::array({material});
  json primitive = {{"indices", index}, {"material", 0}};
  primitive["attributes"] = {
      {"POSITION", position}, {"JOINTS_0", joint}, {"WEIGHTS_0", weight}};
  json mesh = {{"name", "body"}};
  mesh["primitives"] = json::array({primitive});
  doc["meshes"] = json::array({mesh});
  json skin_joints = json::array();
  for (int j = 0; j < s.joints_size(); ++j) skin_joints.push_back(j);
  json skin = {{"joints", skin_joints}, {"skeleton", 0}};
  skin["inverseBindMatrices"] = b->Floats(bind, "MAT4", 16, 0, false);
  doc["skins"] = json::array({skin});
}

void AddNodes(const v1::Skeleton& s, GltfBuilder* b) {
  json nodes = json::array();
  for (int j = 0; j < s.joints_size(); ++j) {
    const Vec offset = Of(s.joints(j).rest_offset());
    nodes.push_back({{"name", s.joints(j).name()},
                     {"translation", {offset[0], offset[1], offset[2]}}});
  }
  for (int j = 1; j < s.joints_size(); ++j) {
    nodes[s.joints(j).parent()]["children"].push_back(j);
  }
  nodes.push_back({{"name", "body"}, {"mesh", 0}, {"skin", 0}});
  b->doc()["nodes"] = nodes;
  json scene;
  scene["nodes"] = {0, s.joints_size()};
  b->doc()["scenes"] = json::array({scene});
  b->doc()["scene"] = 0;
}

json Sampler(int input, int output) {
  return {{"input", input}, {"output", output}, {"interpolation", "LINEAR"}};
}

json Channel(int sampler, int node, const char* path) {
  json target = {{"node", node}, {"path", path}};
  return {{"sampler", sampler}, {"target", target}};
}

// Every joint's rotation and the root's translation, one key per frame.
void AddAnimation(const v1::Skeleton& s,
                  const google::protobuf::RepeatedPtrField<v1::Frame>& frames,
                  double fps, const std::string& name, GltfBuilder* b) {
  std::vector<float> times, root;
  for (int t = 0; t < frames.size(); ++t) {
    times.push_back(static_cast<float>(t / fps));
    const v1::Vec3& p = frames[t].root_position();
    root.insert(root.end(), {p.x(), p.y(), p.z()});
  }
  const int input = b->Floats(times, "SCALAR", 1, 0, true);
  json samplers = json::array(), channels = json::array();
  for (int j = 0; j < s.joints_size(); ++j) {
    std::vector<float> q;
    std::array<double, 4> last = {0, 0, 0, 1};
    for (const v1::Frame& frame : frames) {
      const v1::Quat& r = frame.joint_rotations(j);
      std::array<double, 4> x = {r.x(), r.y(), r.z(), r.w()};
      const double n =
          std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]);
      // Unit length, and the sign nearest the last key's (the short way round).
      const double dot =
          x[0] * last[0] + x[1] * last[1] + x[2] * last[2] + x[3] * last[3];
      const double k = (n > 0 ? 1 / n : 0) * (dot < 0 ? -1 : 1);
      for (double& c : x) c *= k;
      if (n == 0) x = {0, 0, 0, 1};
      q.insert(q.end(), x.begin(), x.end());
      last = x;
    }
    samplers.push_back(Sampler(input, b->Floats(q, "VEC4", 4, 0, false)));
    channels.push_back(Channel(j, j, "rotation"));
  }
  samplers.push_back(Sampler(input, b->Floats(root, "VEC3", 3, 0, false)));
  channels.push_back(Channel(s.joints_size(), 0, "translation"));
  json animation = {{"name", name}};
  animation["samplers"] = samplers;
  animation["channels"] = channels;
  b->doc()["animations"] = json::array({animation});
}

void AppendU32(uint32_t v, std::string* out) {
  char bytes[4];
  std::memcpy(bytes, &v, 4);  // glb is little-endian, as this machine
  out->append(bytes, 4);
}

std::string Glb(GltfBuilder* b) {
  json buffer;
  buffer["byteLength"] = b->bin().size();
  b->doc()["buffers"] = json::array({buffer});
  std::string text = b->doc().dump();
  text.append((4 - text.size() % 4) % 4, ' ');
  std::string out;
  AppendU32(0x46546C67, &out);  // "glTF"
  AppendU32(2, &out);
  AppendU32(static_cast<uint32_t>(12 + 8 + text.size() + 8 + b->bin().size()),
            &out);
  AppendU32(static_cast<uint32_t>(text.size()), &out);
  AppendU32(0x4E4F534A, &out);  // "JSON"
  out += text;
  AppendU32(static_cast<uint32_t>(b->bin().size()), &out);
  AppendU32(0x004E4942, &out);  // "BIN"
  out += b->bin();
  return out;
}

}  // namespace

absl::StatusOr<std::string> EncodeGlb(
    const v1::Skeleton& skeleton,
    const google::protobuf::RepeatedPtrField<v1::Frame>& frames, double fps,
    const std::string& clip_name) {
  if (skeleton.coordinates() != v1::COORDINATE_SYSTEM_NATIVE) {
    return absl::InvalidArgumentError(
        "glTF is right-handed, Y up, in metres: the clip must be in native "
        "coordinates");
  }
  const int n = skeleton.joints_size();
  if (n == 0 || n > 65535 || skeleton.end_offsets_size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the skeleton has ", n, " joints and ", skeleton.end_offsets_size(),
        " end offsets; glTF export needs 1-65535 joints, an end offset each"));
  }
  if (frames.empty() || !(fps > 0)) {
    return absl::InvalidArgumentError(
        "glTF export needs frames and an fps > 0");
  }
  for (int t = 0; t < frames.size(); ++t) {
    if (frames[t].joint_rotations_size() != n) {
      return absl::InvalidArgumentError(
          absl::StrCat("frame ", t, " has ", frames[t].joint_rotations_size(),
                       " joint rotations for ", n, " joints"));
    }
  }
  GltfBuilder builder;
  AddNodes(skeleton, &builder);
  AddBody(skeleton, &builder);
  AddAnimation(skeleton, frames, fps, clip_name, &builder);
  return Glb(&builder);
}

absl::Status WriteGlb(
    const v1::Skeleton& skeleton,
    const google::protobuf::RepeatedPtrField<v1::Frame>& frames, double fps,
    const std::string& clip_name, const std::string& path) {
  absl::StatusOr<std::string> bytes =
      EncodeGlb(skeleton, frames, fps, clip_name);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomically(path, *bytes);
}

}  // namespace stylemotion::client
