// Mesh section parsing and the memory estimate.
#include "io/mesh_case.hpp"

#include <unistd.h>

#include <sstream>

#include "core/error.hpp"
#include "core/generators.hpp"

namespace granflow {

std::size_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) : 0;
}

namespace {

void check_memory(const CaseNode& m, const std::string& key, double cells, std::size_t bytes_per_cell) {
  // Mesh construction itself needs ~1 kB per cell on the host (keys, geometry, connectivity).
  const double need = cells * (static_cast<double>(bytes_per_cell) + 1000.0);
  const double have = static_cast<double>(physical_memory_bytes());
  if (cells > 2.0e9) m.fail(key, "asks for " + std::to_string(cells) + " cells, above the 2^31 limit per rank");
  if (have > 0 && need > 0.8 * have) {
    std::ostringstream os;
    os.precision(3);
    os << "asks for " << cells << " cells, estimated " << need / 1e9 << " GB, but this machine has "
       << have / 1e9 << " GB; use fewer cells or more ranks";
    m.fail(key, os.str());
  }
}

}  // namespace

MeshRequest read_mesh_request(const CaseNode& m, std::size_t bytes_per_cell) {
  MeshRequest r;
  const std::string type = m.choice("type", {"line", "box"});
  r.renumber = m.boolean("renumber", true);
  if (type == "line") {
    const long n = m.integer("cells", 1, 100000000);
    const double x0 = m.number("x0", 0.0, Range{});
    const double x1 = m.number("x1", Range::above(x0));
    const double area = m.number("area", 1.0, Range::positive());
    check_memory(m, "cells", static_cast<double>(n), bytes_per_cell);
    r.source = line_source(static_cast<Index>(n), x0, x1, area);
  } else {
    BoxSpec b;
    const auto n = m.numbers("cells", Range::between(1, 1e9), 3, 3);
    const auto lo = m.numbers("lower", {0.0, 0.0, 0.0}, Range{}, 3, 3);
    const auto hi = m.numbers("upper", Range{}, 3, 3);
    double cells = 1;
    for (int d = 0; d < 3; ++d) {
      if (n[d] != static_cast<long>(n[d])) m.fail("cells", "entries must be integers");
      if (!(hi[d] > lo[d])) {
        std::ostringstream os;
        os << "upper[" << d << "] = " << hi[d] << " must be > lower[" << d << "] = " << lo[d];
        m.fail("upper", os.str());
      }
      b.n[d] = static_cast<Index>(n[d]);
      b.lo[d] = lo[d];
      b.hi[d] = hi[d];
      cells *= n[d];
    }
    check_memory(m, "cells", cells, bytes_per_cell);
    r.source = box_source(b);
  }
  return r;
}

Mesh build_mesh_from_case(const CaseNode& m, std::size_t bytes_per_cell) {
  MeshRequest r = read_mesh_request(m, bytes_per_cell);
  if (r.renumber) r.source = renumber_rcm(r.source);
  try {
    return build_mesh(r.source);
  } catch (const MeshError& e) {
    throw MeshError(m.file() + ": key '" + m.path() + "': " + e.what());
  }
}

}  // namespace granflow
