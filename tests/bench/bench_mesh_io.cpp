// Mesh I/O figures: read + validate of igea.ply (134K vertices, triangle
// strips; the target is under 0.5 s), each stage alone, prepare_surface,
// and the Draco codec in both modes.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/mesh/draco_codec.h"
#include "core/mesh/io.h"
#include "core/mesh/validate.h"

namespace {

std::string path(const char* name) { return std::string(WAVEQUAD_SHARED_MESHES) + "/" + name; }

const std::string& bytes_of(const char* name) {
  static std::map<std::string, std::string> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    std::ifstream in(path(name), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    it = cache.emplace(name, ss.str()).first;
  }
  return it->second;
}

bool present(benchmark::State& state, const char* name) {
  if (std::filesystem::exists(path(name))) return true;
  state.SkipWithError("shared mesh missing");
  return false;
}

void BM_ReadValidate(benchmark::State& state, const char* name) {
  if (!present(state, name)) return;
  for (auto _ : state) {
    wq::PolygonSoup s = wq::read_mesh(path(name));
    wq::MeshFindings f = wq::validate(s);
    benchmark::DoNotOptimize(f.input.edges);
  }
}

void BM_Read(benchmark::State& state, const char* name) {
  if (!present(state, name)) return;
  const std::string& b = bytes_of(name);
  for (auto _ : state) benchmark::DoNotOptimize(wq::read_mesh_bytes(b, name).polygons.size());
  state.SetBytesProcessed(int64_t(state.iterations() * b.size()));
}

void BM_Validate(benchmark::State& state, const char* name) {
  if (!present(state, name)) return;
  const wq::PolygonSoup s = wq::read_mesh_bytes(bytes_of(name), name);
  for (auto _ : state) benchmark::DoNotOptimize(wq::validate(s).input.edges);
}

void BM_PrepareSurface(benchmark::State& state, const char* name) {
  if (!present(state, name)) return;
  const wq::PolygonSoup s = wq::read_mesh_bytes(bytes_of(name), name);
  for (auto _ : state) benchmark::DoNotOptimize(wq::prepare_surface(s).mesh.n_faces());
}

void BM_Draco(benchmark::State& state, const char* name, bool compact, bool decode) {
  if (!present(state, name)) return;
  const wq::PolygonSoup s = wq::read_mesh_bytes(bytes_of(name), name);
  wq::DracoOptions o;
  if (compact) o.mode = wq::DracoOptions::Compact;
  const std::string enc = wq::encode_draco(s, o);
  for (auto _ : state) {
    if (decode) benchmark::DoNotOptimize(wq::decode_draco(enc).points.size());
    else benchmark::DoNotOptimize(wq::encode_draco(s, o).size());
  }
  state.counters["bytes"] = double(enc.size());
  state.counters["bytes_per_vertex"] = double(enc.size()) / double(s.points.size());
}

}  // namespace

BENCHMARK_CAPTURE(BM_ReadValidate, igea, "igea.ply")->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Read, igea, "igea.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Validate, igea, "igea.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PrepareSurface, igea, "igea.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, nefertiti_obj, "nefertiti.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, bunny_pmp_off, "bunny_pmp.off")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Draco, igea_exact_encode, "igea.ply", false, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Draco, igea_exact_decode, "igea.ply", false, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Draco, igea_compact_encode, "igea.ply", true, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Draco, igea_compact_decode, "igea.ply", true, true)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
