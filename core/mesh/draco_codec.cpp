// Draco <-> PolygonSoup (see draco_codec.h for the two modes).
//
// Metadata written on the geometry ("wavequad" = layout name):
//   corner_counts   varint per polygon, input order (only when some polygon is
//                   not a triangle): polygon k is the fan of the next
//                   corner_counts[k] - 2 triangles.
//   triangle_order  compact only: for each decoded triangle, zigzag varint
//                   delta of the fan-triangle index it had in the input.
//   triangle_turns  compact only: 2 bits per decoded triangle, how far the
//                   edgebreaker rotated its corners.
//   vertex_count    compact only: input vertex count.
// Compact mode also adds a GENERIC uint32 attribute named wavequad_vertex_id.
#include "core/mesh/draco_codec.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include "core/common/errors.h"

namespace wq {

namespace {

constexpr const char* kLayoutKey = "wavequad";
constexpr const char* kExactLayout = "exact/1";
constexpr const char* kCompactLayout = "compact/1";
constexpr const char* kVertexIdName = "wavequad_vertex_id";

void put_varint(std::vector<uint8_t>& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<uint8_t>(v));
}

class VarintReader {
 public:
  explicit VarintReader(const std::vector<uint8_t>& b) : b_(b) {}
  uint64_t next(const char* what) {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= b_.size()) throw InvalidInput(std::string("Draco metadata '") + what + "' is truncated");
      uint8_t byte = b_[pos_++];
      v |= uint64_t(byte & 0x7f) << shift;
      if (!(byte & 0x80)) return v;
    }
    throw InvalidInput(std::string("Draco metadata '") + what + "' holds a malformed number");
  }

 private:
  const std::vector<uint8_t>& b_;
  size_t pos_ = 0;
};

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t v) { return static_cast<int64_t>(v >> 1) ^ -static_cast<int64_t>(v & 1); }

// The polygons as triangle fans from the first corner, after checking them.
std::vector<std::array<int64_t, 3>> fan_triangles(const PolygonSoup& s, bool& all_triangles) {
  std::vector<std::array<int64_t, 3>> tris;
  tris.reserve(s.polygons.size());
  all_triangles = true;
  const auto nv = static_cast<int64_t>(s.points.size());
  if (nv > int64_t(UINT32_MAX)) throw LimitExceeded("Draco: more than 2^32 vertices");
  for (size_t f = 0; f < s.polygons.size(); ++f) {
    const auto& p = s.polygons[f];
    if (p.size() < 3)
      throw InvalidInput("Draco encoder: face " + std::to_string(f) + " has " + std::to_string(p.size()) +
                         " corners; a face needs at least 3");
    for (int64_t i : p)
      if (i < 0 || i >= nv)
        throw InvalidInput("Draco encoder: face " + std::to_string(f) + " uses vertex " + std::to_string(i) +
                           " but there are " + std::to_string(nv) + " vertices");
    if (p.size() != 3) all_triangles = false;
    for (size_t k = 1; k + 1 < p.size(); ++k) tris.push_back({p[0], p[k], p[k + 1]});
  }
  return tris;
}

std::unique_ptr<draco::Mesh> build_mesh(const PolygonSoup& s, const std::vector<std::array<int64_t, 3>>& tris,
                                        bool compact) {
  auto mesh = std::make_unique<draco::Mesh>();
  // Geometry metadata first: AddMetadata replaces it, attribute metadata included.
  mesh->AddMetadata(std::make_unique<draco::GeometryMetadata>());
  mesh->metadata()->AddEntryString(kLayoutKey, compact ? kCompactLayout : kExactLayout);
  const auto nv = static_cast<uint32_t>(s.points.size());
  mesh->set_num_points(nv);
  draco::GeometryAttribute pos;
  if (compact)
    pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  else
    pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT64, false, sizeof(double) * 3, 0);
  const int pos_id = mesh->AddAttribute(pos, true, nv);
  draco::PointAttribute* pa = mesh->attribute(pos_id);
  for (uint32_t i = 0; i < nv; ++i) {
    const Eigen::Vector3d& p = s.points[i];
    if (compact) {
      float f[3] = {float(p[0]), float(p[1]), float(p[2])};
      pa->SetAttributeValue(draco::AttributeValueIndex(i), f);
    } else {
      pa->SetAttributeValue(draco::AttributeValueIndex(i), p.data());
    }
  }
  if (compact) {
    draco::GeometryAttribute ids;
    ids.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_UINT32, false, sizeof(uint32_t), 0);
    const int id_att = mesh->AddAttribute(ids, true, nv);
    draco::PointAttribute* ia = mesh->attribute(id_att);
    for (uint32_t i = 0; i < nv; ++i) ia->SetAttributeValue(draco::AttributeValueIndex(i), &i);
    auto md = std::make_unique<draco::AttributeMetadata>();
    md->AddEntryString("name", kVertexIdName);
    mesh->AddAttributeMetadata(id_att, std::move(md));
  }
  mesh->SetNumFaces(tris.size());
  for (size_t t = 0; t < tris.size(); ++t) {
    draco::Mesh::Face f;
    for (int c = 0; c < 3; ++c) f[c] = draco::PointIndex(static_cast<uint32_t>(tris[t][c]));
    mesh->SetFace(draco::FaceIndex(static_cast<uint32_t>(t)), f);
  }
  return mesh;
}

std::string encode_buffer(const draco::Mesh& mesh, const DracoOptions& opt) {
  draco::Encoder enc;
  if (opt.mode == DracoOptions::Exact) {
    enc.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
    enc.SetSpeedOptions(10, 10);
  } else {
    enc.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, opt.quantization_bits);
    const int speed = 10 - std::clamp(opt.compression_level, 0, 10);
    enc.SetSpeedOptions(speed, speed);
  }
  draco::EncoderBuffer buf;
  draco::Status st = enc.EncodeMeshToBuffer(mesh, &buf);
  if (!st.ok()) throw InvalidInput(std::string("Draco encoder: ") + st.error_msg());
  return std::string(buf.data(), buf.size());
}

std::unique_ptr<draco::Mesh> decode_buffer(std::string_view bytes) {
  draco::DecoderBuffer db;
  db.Init(bytes.data(), bytes.size());
  auto type = draco::Decoder::GetEncodedGeometryType(&db);
  if (!type.ok()) throw InvalidInput(std::string("not a Draco file: ") + type.status().error_msg());
  if (type.value() == draco::POINT_CLOUD) throw InvalidInput("the Draco data is a point cloud, not a mesh");
  if (type.value() != draco::TRIANGULAR_MESH) throw InvalidInput("the Draco data is not a triangle mesh");
  draco::Decoder dec;
  auto res = dec.DecodeMeshFromBuffer(&db);
  if (!res.ok()) throw InvalidInput(std::string("Draco mesh does not decode: ") + res.status().error_msg());
  std::unique_ptr<draco::Mesh> mesh = std::move(res).value();
  if (!mesh) throw InvalidInput("Draco mesh does not decode");
  return mesh;
}

const draco::PointAttribute* vertex_id_attribute(const draco::Mesh& m) {
  const int id = m.GetAttributeIdByMetadataEntry("name", kVertexIdName);
  if (id < 0) return nullptr;
  const draco::PointAttribute* a = m.attribute(id);
  if (!a || a->num_components() != 1 || a->data_type() != draco::DT_UINT32) return nullptr;
  return a;
}

// The attribute value of a point, bounds-checked (the decoder trusts its
// input's mapping more than we do).
draco::AttributeValueIndex value_index(const draco::PointAttribute& a, uint32_t point) {
  const draco::AttributeValueIndex i = a.mapped_index(draco::PointIndex(point));
  if (i.value() >= a.size()) throw InvalidInput("Draco point " + std::to_string(point) + " maps to a missing value");
  return i;
}

std::vector<uint8_t> binary_entry(const draco::GeometryMetadata* md, const char* name, bool& found) {
  std::vector<uint8_t> b;
  found = md && md->GetEntryBinary(name, &b);
  return b;
}

}  // namespace

std::string encode_draco(const PolygonSoup& soup, const DracoOptions& opt) {
  if (opt.mode == DracoOptions::Compact && (opt.quantization_bits < 1 || opt.quantization_bits > 30))
    throw InvalidInput("Draco quantization bits must be 1..30, got " + std::to_string(opt.quantization_bits));
  for (size_t i = 0; i < soup.points.size(); ++i)
    if (!soup.points[i].allFinite())
      throw InvalidInput("Draco encoder: vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
  if (soup.polygons.empty()) throw InvalidInput("Draco encoder: the mesh has no faces (Draco meshes need at least one)");
  bool all_triangles = true;
  const auto tris = fan_triangles(soup, all_triangles);
  const bool compact = opt.mode == DracoOptions::Compact;
  auto mesh = build_mesh(soup, tris, compact);

  draco::GeometryMetadata* md = mesh->metadata();
  if (!all_triangles) {
    std::vector<uint8_t> counts;
    for (const auto& p : soup.polygons) put_varint(counts, p.size());
    md->AddEntryBinary("corner_counts", counts);
  }
  if (compact) {
    // The edgebreaker reorders triangles and rotates their corners. Encode
    // once, decode to see where each triangle went, and record it.
    auto trial = decode_buffer(encode_buffer(*mesh, opt));
    const draco::PointAttribute* ids = vertex_id_attribute(*trial);
    if (!ids) throw NumericalFailure("Draco encoder: the vertex id attribute did not survive encoding");
    if (trial->num_faces() != tris.size())
      throw Unsupported("compact Draco drops " + std::to_string(tris.size() - trial->num_faces()) +
                        " degenerate or duplicate triangles; use the exact mode for this mesh");
    // Input triangle by its corners, rotated so the smallest corner is first.
    struct Key {
      std::array<int64_t, 3> c;
      uint32_t tri;
      int turn;  // input corner k sits at canonical position (k + 3 - turn) % 3
    };
    std::vector<Key> keys(tris.size());
    auto canonical = [](const std::array<int64_t, 3>& t, int& turn) {
      turn = int(std::min_element(t.begin(), t.end()) - t.begin());
      return std::array<int64_t, 3>{t[turn], t[(turn + 1) % 3], t[(turn + 2) % 3]};
    };
    for (uint32_t t = 0; t < tris.size(); ++t) {
      keys[t].c = canonical(tris[t], keys[t].turn);
      keys[t].tri = t;
    }
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) { return a.c != b.c ? a.c < b.c : a.tri < b.tri; });
    std::vector<char> used(tris.size(), 0);
    std::vector<uint8_t> order, turns((trial->num_faces() + 3) / 4, 0);
    int64_t prev = 0;
    for (uint32_t f = 0; f < trial->num_faces(); ++f) {
      const auto& face = trial->face(draco::FaceIndex(f));
      std::array<int64_t, 3> d;
      for (int c = 0; c < 3; ++c) {
        uint32_t id = 0;
        ids->GetValue(value_index(*ids, face[c].value()), &id);
        d[c] = id;
      }
      int dturn;
      const auto dc = canonical(d, dturn);
      auto it = std::lower_bound(keys.begin(), keys.end(), dc,
                                 [](const Key& k, const std::array<int64_t, 3>& c) { return k.c < c; });
      while (it != keys.end() && it->c == dc && used[it->tri]) ++it;
      if (it == keys.end() || it->c != dc)
        throw Unsupported("compact Draco changed the orientation of a triangle; use the exact mode for this mesh");
      used[it->tri] = 1;
      put_varint(order, zigzag(int64_t(it->tri) - prev));
      prev = it->tri;
      // decoded corner j is canonical position (j + 3 - dturn) % 3, i.e. input
      // corner (j - dturn + turn) mod 3.
      const int rot = (it->turn - dturn + 3) % 3;
      turns[f / 4] = static_cast<uint8_t>(turns[f / 4] | (rot << (2 * (f % 4))));
    }
    md->AddEntryBinary("triangle_order", order);
    md->AddEntryBinary("triangle_turns", turns);
    md->AddEntryInt("vertex_count", static_cast<int32_t>(std::min<size_t>(soup.points.size(), INT32_MAX)));
  }
  return encode_buffer(*mesh, opt);
}

PolygonSoup decode_draco(std::string_view bytes) {
  auto mesh = decode_buffer(bytes);
  const draco::PointAttribute* pos = mesh->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pos || pos->num_components() < 3) throw InvalidInput("the Draco mesh has no 3-D position attribute");
  const draco::GeometryMetadata* md = mesh->GetMetadata();
  std::string layout;
  if (md) md->GetEntryString(kLayoutKey, &layout);
  const uint32_t np = mesh->num_points();
  const uint32_t nf = mesh->num_faces();

  // Triangles as decoded, by point index.
  std::vector<std::array<int64_t, 3>> tris(nf);
  for (uint32_t f = 0; f < nf; ++f) {
    const auto& face = mesh->face(draco::FaceIndex(f));
    for (int c = 0; c < 3; ++c) {
      if (face[c].value() >= np) throw InvalidInput("Draco face " + std::to_string(f) + " names a missing point");
      tris[f][c] = face[c].value();
    }
  }
  auto point_position = [&](uint32_t p) {
    double xyz[3] = {0, 0, 0};
    if (!pos->ConvertValue<double>(value_index(*pos, p), 3, xyz))
      throw InvalidInput("Draco position of point " + std::to_string(p) + " cannot be read");
    return Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  };

  PolygonSoup soup;
  const draco::PointAttribute* ids = vertex_id_attribute(*mesh);
  if (layout == kCompactLayout && ids) {
    // Back to input vertex ids, renumbered densely in input order (vertices no
    // face used were not encoded).
    std::vector<uint32_t> id_of(np);
    for (uint32_t p = 0; p < np; ++p) ids->GetValue(value_index(*ids, p), &id_of[p]);
    std::vector<uint32_t> sorted = id_of;
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    soup.points.resize(sorted.size());
    std::vector<int64_t> dense(np);
    for (uint32_t p = 0; p < np; ++p) {
      dense[p] = std::lower_bound(sorted.begin(), sorted.end(), id_of[p]) - sorted.begin();
      soup.points[dense[p]] = point_position(p);
    }
    bool has_order = false, has_turns = false;
    auto order = binary_entry(md, "triangle_order", has_order);
    auto turns = binary_entry(md, "triangle_turns", has_turns);
    if (!has_order || !has_turns || turns.size() < (nf + 3) / 4)
      throw InvalidInput("compact Draco mesh lacks its triangle order metadata");
    std::vector<std::array<int64_t, 3>> input_tris(nf);
    std::vector<char> seen(nf, 0);
    VarintReader rd(order);
    int64_t prev = 0;
    for (uint32_t f = 0; f < nf; ++f) {
      const int64_t t = prev + unzigzag(rd.next("triangle_order"));
      if (t < 0 || t >= int64_t(nf) || seen[t]) throw InvalidInput("compact Draco triangle order is not a permutation");
      seen[t] = 1;
      prev = t;
      const int rot = (turns[f / 4] >> (2 * (f % 4))) & 3;
      if (rot > 2) throw InvalidInput("compact Draco triangle turn out of range");
      // input corner k = decoded corner (k + 3 - rot) % 3
      for (int k = 0; k < 3; ++k) input_tris[t][k] = dense[tris[f][(k + 3 - rot) % 3]];
    }
    tris = std::move(input_tris);
  } else {
    soup.points.resize(np);
    for (uint32_t p = 0; p < np; ++p) soup.points[p] = point_position(p);
  }

  bool has_counts = false;
  auto counts = binary_entry(md, "corner_counts", has_counts);
  if (!has_counts) {
    soup.polygons.reserve(tris.size());
    for (const auto& t : tris) soup.polygons.push_back({t[0], t[1], t[2]});
    return soup;
  }
  VarintReader rd(counts);
  size_t next = 0;
  while (next < tris.size()) {
    const uint64_t k = rd.next("corner_counts");
    if (k < 3 || k - 2 > tris.size() - next) throw InvalidInput("Draco corner counts do not match the triangles");
    std::vector<int64_t> poly = {tris[next][0], tris[next][1], tris[next][2]};
    for (uint64_t j = 1; j < k - 2; ++j) {
      const auto& t = tris[next + j];
      if (t[0] != poly[0] || t[1] != poly.back())
        throw InvalidInput("Draco triangle " + std::to_string(next + j) + " does not continue the fan of its polygon");
      poly.push_back(t[2]);
    }
    next += k - 2;
    soup.polygons.push_back(std::move(poly));
  }
  return soup;
}

}  // namespace wq
