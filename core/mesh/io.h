#pragma once
// Mesh files <-> PolygonSoup. Readers: OBJ, PLY (ascii, binary little/big
// endian; face lists and triangle strips), OFF (OFF/COFF/NOFF/...), STL
// (ascii, binary), Draco .drc. Writers: OBJ, PLY (binary), OFF, .drc.
// Every reader throws InvalidInput saying what is wrong and where (line or
// byte offset), or LimitExceeded naming the limit; nothing else.
#include <cstdint>
#include <string>
#include <string_view>

#include "core/mesh/draco_codec.h"
#include "core/mesh/soup.h"
#include "core/mesh/surface.h"

namespace wq {

enum class MeshFormat { Unknown, Obj, Ply, Off, Stl, Draco };

// Limits a reader enforces before it allocates; each is checked against the
// counts a file declares as well as the ones it actually holds.
struct ReadOptions {
  uint64_t max_file_bytes = uint64_t(1) << 30;  // 1 GiB
  uint64_t max_vertices = 20'000'000;
  uint64_t max_faces = 40'000'000;
};

// "obj", "ply", "off", "stl", "drc" (and names like them) -> format.
MeshFormat format_from_name(const std::string& path_or_name);
// Format from the first bytes (magic words, STL size arithmetic), Unknown
// when the bytes say nothing.
MeshFormat format_from_content(std::string_view bytes);
const char* format_name(MeshFormat f);

PolygonSoup read_mesh(const std::string& path, const ReadOptions& opt = {});
// The format comes from the content where possible, else from name_hint's
// extension.
PolygonSoup read_mesh_bytes(std::string_view bytes, const std::string& name_hint,
                            const ReadOptions& opt = {});

// Serializes to the format (Unknown -> InvalidInput).
std::string write_mesh_bytes(const PolygonSoup& soup, MeshFormat format,
                             const DracoOptions& draco = {});
// Format by the extension of path. Throws InvalidInput when the file cannot be
// created or the extension is not a writable format.
void write_mesh(const std::string& path, const PolygonSoup& soup, const DracoOptions& draco = {});
void write_mesh(const std::string& path, const TriMesh& mesh, const DracoOptions& draco = {});
void write_mesh(const std::string& path, const QuadMesh& mesh, const DracoOptions& draco = {});

PolygonSoup to_soup(const TriMesh& mesh);
PolygonSoup to_soup(const QuadMesh& mesh);

}  // namespace wq
