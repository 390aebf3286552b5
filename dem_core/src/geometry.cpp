#include <dem/geometry.hpp>

#include "laws.hpp"  // closest_on_triangle

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <unordered_map>

namespace dem {

Lattice parse_lattice(const std::string& name) {
  if (name == "sc" || name == "simple_cubic") return Lattice::simple_cubic;
  if (name == "hcp" || name == "hexagonal_close_packed") return Lattice::hexagonal_close_packed;
  throw InputError(fmt::format("unknown lattice '{}' (expected sc or hcp)", name));
}

std::vector<Vec3> hollow_cylinder_lattice(double ro, double ri, double length, double a, Lattice lattice) {
  if (!(a > 0) || !(ro > ri) || !(ri >= 0) || !(length > 0))
    throw InputError("hollow cylinder: need outer > inner >= 0, length > 0, spacing > 0");
  std::vector<Vec3> c;
  if (lattice == Lattice::simple_cubic) {
    const int n = static_cast<int>(ro / a) + 2;
    const int nz = static_cast<int>(std::lround(length / a));
    for (int k = 0; k <= nz; ++k)
      for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j) {
          const double x = (i + 0.5) * a, y = (j + 0.5) * a, r = std::hypot(x, y);
          if (ri <= r && r <= ro) c.push_back({x, y, k * a});
        }
  } else {
    const double dz = a * std::sqrt(2.0 / 3.0);
    const int nz = static_cast<int>(length / dz);
    const int n = static_cast<int>(ro / a) + 3;
    for (int k = 0; k <= nz; ++k) {
      const double ox = k % 2 == 0 ? 0.0 : a / 2.0;
      const double oy = k % 2 == 0 ? 0.0 : a * std::sqrt(3.0) / 6.0;
      for (int j = -2 * n; j <= 2 * n; ++j)
        for (int i = -2 * n; i <= 2 * n; ++i) {
          const int jm = ((j % 2) + 2) % 2;  // Python's j % 2
          const double x = i * a + jm * a / 2.0 + ox;
          const double y = j * a * std::sqrt(3.0) / 2.0 + oy;
          const double r = std::hypot(x, y);
          if (ri <= r && r <= ro) c.push_back({x, y, k * dz});
        }
    }
  }
  return c;
}

std::vector<Vec3> lattice_fill(const Vec3& lo, const Vec3& hi, double a, Lattice lattice,
                               const std::function<bool(const Vec3&)>& inside) {
  if (!(a > 0)) throw InputError("lattice spacing must be > 0");
  std::vector<Vec3> c;
  if (lattice == Lattice::simple_cubic) {
    for (double z = lo.z; z <= hi.z + 1e-12; z += a)
      for (double y = lo.y; y <= hi.y + 1e-12; y += a)
        for (double x = lo.x; x <= hi.x + 1e-12; x += a)
          if (inside({x, y, z})) c.push_back({x, y, z});
  } else {
    const double dz = a * std::sqrt(2.0 / 3.0), dy = a * std::sqrt(3.0) / 2.0;
    int k = 0;
    for (double z = lo.z; z <= hi.z + 1e-12; z += dz, ++k) {
      const double ox = k % 2 == 0 ? 0.0 : a / 2.0, oy = k % 2 == 0 ? 0.0 : a * std::sqrt(3.0) / 6.0;
      int j = 0;
      for (double y = lo.y + oy; y <= hi.y + 1e-12; y += dy, ++j)
        for (double x = lo.x + ox + (j % 2) * a / 2.0; x <= hi.x + 1e-12; x += a)
          if (inside({x, y, z})) c.push_back({x, y, z});
    }
  }
  return c;
}

std::vector<Vec3> random_packing(const Vec3& lo, const Vec3& hi, double r, std::size_t count, std::uint64_t seed,
                                 const std::function<bool(const Vec3&)>& inside, std::size_t max_failures) {
  if (!(r > 0)) throw InputError("random packing: radius must be > 0");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x, hi.x), uy(lo.y, hi.y), uz(lo.z, hi.z);
  const double h = 2 * r;
  const int nx = std::max(1, static_cast<int>((hi.x - lo.x) / h) + 1), ny = std::max(1, static_cast<int>((hi.y - lo.y) / h) + 1),
            nz = std::max(1, static_cast<int>((hi.z - lo.z) / h) + 1);
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [&](int a, int b, int c) { return (static_cast<long long>(c) * ny + b) * nx + a; };
  std::vector<Vec3> out;
  std::size_t fails = 0;
  while ((count == 0 || out.size() < count) && fails < max_failures) {
    const Vec3 p{ux(rng), uy(rng), uz(rng)};
    if (!inside(p)) {
      ++fails;
      continue;
    }
    const int cx = std::min(nx - 1, static_cast<int>((p.x - lo.x) / h)), cy = std::min(ny - 1, static_cast<int>((p.y - lo.y) / h)),
              cz = std::min(nz - 1, static_cast<int>((p.z - lo.z) / h));
    bool ok = true;
    for (int dz = -1; dz <= 1 && ok; ++dz)
      for (int dy = -1; dy <= 1 && ok; ++dy)
        for (int dx = -1; dx <= 1 && ok; ++dx) {
          auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
          if (it == grid.end()) continue;
          for (int q : it->second) {
            const Vec3 d = out[q] - p;
            if (dot(d, d) < h * h) {
              ok = false;
              break;
            }
          }
        }
    if (!ok) {
      ++fails;
      continue;
    }
    fails = 0;
    grid[key(cx, cy, cz)].push_back(static_cast<int>(out.size()));
    out.push_back(p);
  }
  return out;
}

void jitter_sites(std::vector<Vec3>& sites, double amplitude, std::uint64_t seed) {
  if (!(amplitude > 0)) return;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (auto& q : sites) {
    const double dx = u(rng), dy = u(rng), dz = u(rng);
    q += Vec3{dx, dy, dz};
  }
}

namespace {
std::vector<Triangle> parse_ascii_stl(const std::string& text) {
  std::istringstream in(text);
  std::vector<Triangle> tris;
  std::string word;
  std::vector<Vec3> verts;
  while (in >> word) {
    if (word == "vertex") {
      Vec3 p;
      if (!(in >> p.x >> p.y >> p.z)) throw InputError("STL: malformed vertex line");
      verts.push_back(p);
    } else if (word == "endfacet") {
      if (verts.size() != 3) throw InputError("STL: a facet does not have 3 vertices");
      tris.push_back({verts[0], verts[1], verts[2]});
      verts.clear();
    }
  }
  return tris;
}
}  // namespace

std::vector<Triangle> read_stl(const std::filesystem::path& path, double scale, bool require_closed) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(fmt::format("{}: cannot open STL file", path.string()));
  std::string data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<Triangle> tris;
  bool binary = false;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n == data.size()) binary = true;
  }
  if (binary) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    for (std::uint32_t k = 0; k < n; ++k) {
      const char* p = data.data() + 84 + 50ull * k + 12;
      float v[9];
      std::memcpy(v, p, sizeof v);
      tris.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {v[6], v[7], v[8]}});
    }
  } else {
    if (data.compare(0, 5, "solid") != 0) throw InputError(fmt::format("{}: neither ASCII nor binary STL", path.string()));
    tris = parse_ascii_stl(data);
  }
  if (tris.empty()) throw InputError(fmt::format("{}: STL has no triangles", path.string()));
  for (auto& t : tris) {
    t.a *= scale;
    t.b *= scale;
    t.c *= scale;
  }
  if (require_closed) {
    // closed (watertight): every edge, with vertices merged exactly, is shared by exactly 2 triangles
    std::map<std::array<double, 3>, int> ids;
    auto id = [&](const Vec3& v) {
      auto it = ids.emplace(std::array<double, 3>{v.x, v.y, v.z}, static_cast<int>(ids.size())).first;
      return it->second;
    };
    std::map<std::pair<int, int>, int> edges;
    for (const auto& t : tris) {
      const int a = id(t.a), b = id(t.b), c = id(t.c);
      for (auto [u, w] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) ++edges[{std::min(u, w), std::max(u, w)}];
    }
    for (const auto& [e, k] : edges)
      if (k != 2)
        throw InputError(fmt::format("{}: STL surface is not closed ({} edges are not shared by exactly two triangles)",
                                     path.string(),
                                     std::count_if(edges.begin(), edges.end(), [](const auto& kv) { return kv.second != 2; })));
  }
  return tris;
}

bool inside_mesh(const std::vector<Triangle>& mesh, const Vec3& p) {
  // ray along a fixed irrational direction; count crossings (Moller-Trumbore)
  const Vec3 d{0.5773502691896258, 0.5773502691896258 * 1.0000001, 0.5773502691896258 * 0.9999999};
  int hits = 0;
  for (const auto& t : mesh) {
    const Vec3 e1 = t.b - t.a, e2 = t.c - t.a;
    const Vec3 h = cross(d, e2);
    const double a = dot(e1, h);
    if (std::abs(a) < 1e-30) continue;
    const double f = 1.0 / a;
    const Vec3 s = p - t.a;
    const double u = f * dot(s, h);
    if (u < 0 || u > 1) continue;
    const Vec3 q = cross(s, e1);
    const double v = f * dot(d, q);
    if (v < 0 || u + v > 1) continue;
    if (f * dot(e2, q) > 0) ++hits;
  }
  return hits % 2 == 1;
}

double distance_to_mesh(const std::vector<Triangle>& mesh, const Vec3& p) {
  double d2 = INFINITY;
  for (const auto& t : mesh) {
    const Vec3 d = p - laws::closest_on_triangle(p, t);
    d2 = std::min(d2, dot(d, d));
  }
  return std::sqrt(d2);
}

bool sphere_inside_mesh(const std::vector<Triangle>& mesh, const Vec3& p, double radius) {
  // 1e-9: a site one radius from a face, as the box fill places them, stays in despite the mm -> m
  // rounding. The first triangle nearer than that settles it (most sites of a fill are tried near
  // the surface), and the ray parity is counted only for a sphere clear of every triangle.
  const double r = radius * (1 - 1e-9), r2 = r * r;
  for (const auto& t : mesh) {
    const Vec3 d = p - laws::closest_on_triangle(p, t);
    if (dot(d, d) < r2) return false;
  }
  return inside_mesh(mesh, p);
}

void mesh_bounds(const std::vector<Triangle>& mesh, Vec3& lo, Vec3& hi) {
  lo = hi = mesh.at(0).a;
  for (const auto& t : mesh)
    for (const Vec3& v : {t.a, t.b, t.c}) {
      lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
      hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
    }
}

}  // namespace dem
