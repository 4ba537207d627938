// SPDX-License-Identifier: BSD-3-Clause
// Gmsh .msh 4.1 ASCII reader: a bounds-checked tokenizer that knows line numbers, then one parser
// per section ($MeshFormat, $PhysicalNames, $Entities, $Nodes, $Elements); others are skipped.
#include "core/gmsh_reader.hpp"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <map>
#include <new>
#include <sstream>
#include <string_view>
#include <utility>

#include "core/error.hpp"
#include "core/input_file.hpp"
#include "core/names.hpp"

namespace granflow {

namespace {

// Tokens are runs of non-blank characters; every error names origin:line.
class Cursor {
 public:
  Cursor(const std::string& text, std::string origin) : s_(text), origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& msg, std::size_t line) const {
    throw MeshError(origin_ + ":" + std::to_string(line) + ": " + msg);
  }
  [[noreturn]] void fail(const std::string& msg) const { fail(msg, tok_line_); }

  // True when only blanks remain.
  bool at_end() {
    skip_blanks();
    return pos_ >= s_.size();
  }
  std::size_t line() const { return tok_line_; }
  std::size_t current_line() const { return line_; }
  std::size_t bytes_left() const { return s_.size() - std::min(pos_, s_.size()); }

  std::string_view token(const std::string& what) {
    skip_blanks();
    tok_line_ = line_;
    if (pos_ >= s_.size()) fail("unexpected end of file while reading " + what + " (the file is truncated)");
    const std::size_t b = pos_;
    while (pos_ < s_.size() && !blank(s_[pos_])) ++pos_;
    return std::string_view(s_).substr(b, pos_ - b);
  }

  long long integer(const std::string& what, long long lo, long long hi) {
    const std::string_view t = token(what);
    long long v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail("expected " + what + " (an integer), found something else");
    if (v < lo || v > hi)
      fail(what + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }

  Real real(const std::string& what) {
    const std::string_view t = token(what);
    double v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail("expected " + what + " (a number), found something else");
    if (!std::isfinite(v)) fail(what + " is not finite");
    return v;
  }

  // A count of items each needing at least `tokens_per_item` tokens: each token takes at least
  // two bytes (itself and a blank), so a count the rest of the file cannot hold is an error
  // before anything is allocated for it.
  std::size_t count(const std::string& what, std::size_t tokens_per_item) {
    const long long v = integer(what, 0, LLONG_MAX);
    const std::size_t need = 2 * std::max<std::size_t>(tokens_per_item, 1);
    if (static_cast<unsigned long long>(v) > bytes_left() / need)
      fail(what + " = " + std::to_string(v) + " cannot fit in the " + std::to_string(bytes_left()) +
           " bytes left in the file (truncated or corrupt header)");
    return static_cast<std::size_t>(v);
  }

  // A double-quoted name on the current line.
  std::string quoted(const std::string& what) {
    skip_blanks();
    tok_line_ = line_;
    if (pos_ >= s_.size()) fail("unexpected end of file while reading " + what + " (the file is truncated)");
    if (s_[pos_] != '"') fail("expected " + what + " in double quotes");
    const std::size_t b = ++pos_;
    while (pos_ < s_.size() && s_[pos_] != '"' && s_[pos_] != '\n') ++pos_;
    if (pos_ >= s_.size() || s_[pos_] != '"') fail(what + " has no closing quote on its line");
    return std::string(s_.substr(b, pos_++ - b));
  }

  void expect(std::string_view want, const std::string& hint) {
    const std::string_view t = token(std::string(want));
    if (t != want) fail("expected " + std::string(want) + hint);
  }

  // Errors quote no text of the file (it may be any file a case points at, README "Case
  // files"): only a section name of at most 20 letters, digits and '_', which cannot carry a
  // line of another file; any other header reads as "a section header".
  static std::string section_label(std::string_view name) {
    const bool plain = !name.empty() && name.size() <= 20 &&
                       std::all_of(name.begin(), name.end(), [](char c) {
                         return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
                       });
    return plain ? "$" + std::string(name) : std::string("a section header");
  }

 private:
  static bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
  void skip_blanks() {
    while (pos_ < s_.size() && blank(s_[pos_])) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  const std::string& s_;
  std::string origin_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t tok_line_ = 1;
};

enum class Kind { Cell, Face, Skip, HighOrder, Unknown };

struct ElementType {
  Kind kind = Kind::Unknown;
  int dim = -1;
  int nodes = 0;
  CellShape shape = CellShape::Tet;
  const char* name = "unknown";
};

ElementType element_type(long long t) {
  switch (t) {
    case 15: return {Kind::Skip, 0, 1, CellShape::Tet, "point"};
    case 1: return {Kind::Skip, 1, 2, CellShape::Tet, "2-node line"};
    case 8: return {Kind::Skip, 1, 3, CellShape::Tet, "3-node line"};
    case 26: return {Kind::Skip, 1, 4, CellShape::Tet, "4-node line"};
    case 27: return {Kind::Skip, 1, 5, CellShape::Tet, "5-node line"};
    case 28: return {Kind::Skip, 1, 6, CellShape::Tet, "6-node line"};
    case 2: return {Kind::Face, 2, 3, CellShape::Tet, "3-node triangle"};
    case 3: return {Kind::Face, 2, 4, CellShape::Tet, "4-node quadrangle"};
    case 4: return {Kind::Cell, 3, 4, CellShape::Tet, "4-node tetrahedron"};
    case 5: return {Kind::Cell, 3, 8, CellShape::Hex, "8-node hexahedron"};
    case 6: return {Kind::Cell, 3, 6, CellShape::Prism, "6-node prism"};
    case 7: return {Kind::Cell, 3, 5, CellShape::Pyramid, "5-node pyramid"};
    case 9: return {Kind::HighOrder, 2, 6, CellShape::Tet, "6-node triangle"};
    case 10: return {Kind::HighOrder, 2, 9, CellShape::Tet, "9-node quadrangle"};
    case 16: return {Kind::HighOrder, 2, 8, CellShape::Tet, "8-node quadrangle"};
    case 20: return {Kind::HighOrder, 2, 9, CellShape::Tet, "9-node triangle"};
    case 21: return {Kind::HighOrder, 2, 10, CellShape::Tet, "10-node triangle"};
    case 11: return {Kind::HighOrder, 3, 10, CellShape::Tet, "10-node tetrahedron"};
    case 12: return {Kind::HighOrder, 3, 27, CellShape::Hex, "27-node hexahedron"};
    case 13: return {Kind::HighOrder, 3, 18, CellShape::Prism, "18-node prism"};
    case 14: return {Kind::HighOrder, 3, 14, CellShape::Pyramid, "14-node pyramid"};
    case 17: return {Kind::HighOrder, 3, 20, CellShape::Hex, "20-node hexahedron"};
    case 18: return {Kind::HighOrder, 3, 15, CellShape::Prism, "15-node prism"};
    case 19: return {Kind::HighOrder, 3, 13, CellShape::Pyramid, "13-node pyramid"};
    case 29: return {Kind::HighOrder, 3, 20, CellShape::Tet, "20-node tetrahedron"};
    default: return {};
  }
}

// Node tag -> index: a dense table when the tags are compact, else binary search.
class NodeLookup {
 public:
  void build(const std::vector<long long>& tags) {
    if (tags.empty()) return;
    min_ = *std::min_element(tags.begin(), tags.end());
    const long long max = *std::max_element(tags.begin(), tags.end());
    const unsigned long long range = static_cast<unsigned long long>(max - min_) + 1;
    if (range <= 4ull * tags.size() + 1024) {
      dense_.assign(static_cast<std::size_t>(range), -1);
      for (std::size_t i = 0; i < tags.size(); ++i) dense_[static_cast<std::size_t>(tags[i] - min_)] = static_cast<Index>(i);
    } else {
      sorted_.resize(tags.size());
      for (std::size_t i = 0; i < tags.size(); ++i) sorted_[i] = {tags[i], static_cast<Index>(i)};
      std::sort(sorted_.begin(), sorted_.end());
    }
  }
  Index find(long long tag) const {
    if (!dense_.empty()) {
      if (tag < min_ || static_cast<unsigned long long>(tag - min_) >= dense_.size()) return -1;
      return dense_[static_cast<std::size_t>(tag - min_)];
    }
    auto it = std::lower_bound(sorted_.begin(), sorted_.end(), std::make_pair(tag, Index(-1)));
    return (it != sorted_.end() && it->first == tag) ? it->second : -1;
  }

 private:
  long long min_ = 0;
  std::vector<Index> dense_;
  std::vector<std::pair<long long, Index>> sorted_;
};

constexpr long long kMaxTag = (1LL << 62);

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

class Parser {
 public:
  Parser(const std::string& text, const std::string& origin) : cur_(text, origin), origin_(origin) {}

  MeshSource run() {
    if (cur_.at_end()) cur_.fail("empty file: not a Gmsh mesh", cur_.current_line());
    const std::string_view first = cur_.token("$MeshFormat");
    if (first != "$MeshFormat")
      cur_.fail("not a Gmsh .msh file: it does not start with $MeshFormat");
    mesh_format();
    while (!cur_.at_end()) {
      const std::string_view t = cur_.token("a section header");
      const std::size_t line = cur_.line();
      if (t.size() < 2 || t[0] != '$') cur_.fail("expected a section header ($Name), found other text");
      const std::string name(t.substr(1));
      if (name == "MeshFormat") cur_.fail("a second $MeshFormat section");
      if (name == "PartitionedEntities" || name == "GhostElements")
        cur_.fail("partitioned meshes ($" + name + ") are not supported: save the mesh unpartitioned");
      if (name == "PhysicalNames") {
        once(seen_names_, name);
        physical_names();
      } else if (name == "Entities") {
        once(seen_entities_, name);
        if (seen_nodes_) cur_.fail("$Entities after $Nodes: the sections are out of order");
        entities();
      } else if (name == "Nodes") {
        once(seen_nodes_, name);
        nodes();
      } else if (name == "Elements") {
        once(seen_elements_, name);
        if (!seen_nodes_) cur_.fail("$Elements before $Nodes: the sections are out of order");
        elements_line_ = line;
        elements();
      } else {
        skip_section(name);
      }
    }
    const std::size_t last = cur_.current_line();
    if (!seen_nodes_) cur_.fail("no $Nodes section (truncated file?)", last);
    if (!seen_elements_) cur_.fail("no $Elements section (truncated file?)", last);
    if (src_.shapes.empty())
      cur_.fail("no 3D elements (tetrahedra, hexahedra, prisms, pyramids) in $Elements: a surface mesh? "
                "Mesh it in 3D (gmsh -3)",
                elements_line_);
    finish();
    return std::move(src_);
  }

 private:
  void once(bool& seen, const std::string& name) {
    if (seen) cur_.fail("a second $" + name + " section");
    seen = true;
  }

  void end_of(const std::string& name, const char* hint) { cur_.expect("$End" + name, hint); }

  void mesh_format() {
    const std::string_view v = cur_.token("the format version");
    double version = 0;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), version);
    if (r.ec != std::errc() || r.ptr != v.data() + v.size())
      cur_.fail("expected the format version (a number) after $MeshFormat");
    if (std::fabs(version - 4.1) > 1e-9)
      cur_.fail("Gmsh format version " + number_text(version) +
                " is not supported: only 4.1 ASCII is read (gmsh -format msh41, or Mesh.MshFileVersion = 4.1)");
    const long long file_type = cur_.integer("the file type (0 = ASCII)", 0, LLONG_MAX);
    if (file_type != 0) cur_.fail("binary .msh files are not supported: save as ASCII (Mesh.Binary = 0)");
    cur_.integer("the data size", 0, 64);
    end_of("MeshFormat", "");
  }

  void physical_names() {
    const std::size_t n = cur_.count("the number of physical names", 3);
    for (std::size_t i = 0; i < n; ++i) {
      const int dim = static_cast<int>(cur_.integer("a physical name's dimension", 0, 3));
      const int tag = static_cast<int>(cur_.integer("a physical tag", INT_MIN, INT_MAX));
      std::string name = cur_.quoted("a physical name");
      // Patch and region names reach the case's keys and the output files (core/names.hpp);
      // the message does not quote the name (it is text of the file).
      if (!is_valid_name(name))
        cur_.fail("physical name of dimension " + std::to_string(dim) + ", tag " + std::to_string(tag) +
                  " is not a valid patch or region name: use " + name_rule());
      names_[{dim, tag}] = std::move(name);
    }
    end_of("PhysicalNames", " (more names than the count says?)");
  }

  void entities() {
    std::size_t n[4];
    for (int d = 0; d < 4; ++d) n[d] = cur_.count("the number of entities of dimension " + std::to_string(d), 5);
    for (int d = 0; d < 4; ++d) {
      const std::string what = d == 0 ? "point" : d == 1 ? "curve" : d == 2 ? "surface" : "volume";
      for (std::size_t i = 0; i < n[d]; ++i) {
        const int tag = static_cast<int>(cur_.integer("a " + what + " entity tag", INT_MIN, INT_MAX));
        for (int k = 0; k < (d == 0 ? 3 : 6); ++k) cur_.real("a " + what + " entity coordinate");
        const std::size_t np = cur_.count("the number of physical tags of " + what + " " + std::to_string(tag), 1);
        std::vector<int> phys(np);
        for (auto& p : phys) p = static_cast<int>(cur_.integer("a physical tag", INT_MIN, INT_MAX));
        if (d > 0) {
          const std::size_t nb = cur_.count("the number of bounding entities of " + what + " " + std::to_string(tag), 1);
          for (std::size_t b = 0; b < nb; ++b) cur_.integer("a bounding entity tag", INT_MIN, INT_MAX);
        }
        if (d >= 2) {
          auto& map = d == 2 ? surface_phys_ : volume_phys_;
          if (map.count(tag)) cur_.fail(what + " entity " + std::to_string(tag) + " is listed twice");
          map[tag] = std::move(phys);
        }
      }
    }
    end_of("Entities", " (more entities than the counts say?)");
  }

  void nodes() {
    const std::size_t blocks = cur_.count("the number of node blocks", 4);
    const std::size_t total = cur_.count("the number of nodes", 4);
    if (total > static_cast<std::size_t>(INT_MAX)) cur_.fail("too many nodes for one rank (> 2^31)");
    cur_.integer("the smallest node tag", 0, kMaxTag);
    cur_.integer("the largest node tag", 0, kMaxTag);
    src_.points.reserve(total);
    tags_.reserve(total);
    tag_lines_.reserve(total);
    for (std::size_t b = 0; b < blocks; ++b) {
      const int dim = static_cast<int>(cur_.integer("a node block's entity dimension", 0, 3));
      cur_.integer("a node block's entity tag", INT_MIN, INT_MAX);
      const int parametric = static_cast<int>(cur_.integer("a node block's parametric flag (0 or 1)", 0, 1));
      const std::size_t n = cur_.count("the number of nodes in a block", 4);
      if (n > total - tags_.size())
        cur_.fail("node blocks hold more nodes than the $Nodes header's " + std::to_string(total));
      const std::size_t first = tags_.size();
      for (std::size_t i = 0; i < n; ++i) {
        tags_.push_back(cur_.integer("a node tag", 1, kMaxTag));
        tag_lines_.push_back(cur_.line());
      }
      const int extra = parametric ? dim : 0;
      for (std::size_t i = 0; i < n; ++i) {
        std::array<Real, 3> x;
        for (int d = 0; d < 3; ++d) x[d] = cur_.real("the coordinates of node " + std::to_string(tags_[first + i]));
        for (int d = 0; d < extra; ++d) cur_.real("a parametric coordinate of node " + std::to_string(tags_[first + i]));
        src_.points.push_back(x);
      }
    }
    if (tags_.size() != total)
      cur_.fail("the node blocks hold " + std::to_string(tags_.size()) + " nodes, the $Nodes header says " +
                std::to_string(total));
    end_of("Nodes", " (more nodes than the counts say?)");
    // Repeated tags would make the lookup ambiguous.
    std::vector<std::size_t> order(tags_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return tags_[a] != tags_[b] ? tags_[a] < tags_[b] : a < b;
    });
    for (std::size_t i = 1; i < order.size(); ++i)
      if (tags_[order[i]] == tags_[order[i - 1]])
        cur_.fail("node tag " + std::to_string(tags_[order[i]]) + " is defined twice (also on line " +
                      std::to_string(tag_lines_[order[i - 1]]) + ")",
                  tag_lines_[order[i]]);
    lookup_.build(tags_);
    tag_lines_.clear();
    tag_lines_.shrink_to_fit();
  }

  int patch_of_surface(int entity) {
    if (!seen_entities_) return -1;
    auto it = surface_phys_.find(entity);
    if (it == surface_phys_.end()) cur_.fail("element block on surface " + std::to_string(entity) + ", which $Entities does not list");
    return it->second.empty() ? -1 : patch_index_.at(it->second.front());
  }
  int region_of_volume(int entity) {
    if (!seen_entities_ || region_index_.empty()) return 0;
    auto it = volume_phys_.find(entity);
    if (it == volume_phys_.end()) cur_.fail("element block on volume " + std::to_string(entity) + ", which $Entities does not list");
    if (it->second.empty()) {
      if (unassigned_region_ < 0) {
        src_.region_names.push_back("unassigned");
        unassigned_region_ = static_cast<int>(src_.region_names.size()) - 1;
      }
      return unassigned_region_;
    }
    return region_index_.at(it->second.front());
  }

  // Patches and regions from the physical groups the entities carry, in ascending tag order.
  void number_groups() {
    std::vector<int> ptags, rtags;
    for (const auto& [e, phys] : surface_phys_) ptags.insert(ptags.end(), phys.begin(), phys.end());
    for (const auto& [e, phys] : volume_phys_) rtags.insert(rtags.end(), phys.begin(), phys.end());
    for (auto* v : {&ptags, &rtags}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    for (int t : ptags) {
      patch_index_[t] = static_cast<int>(src_.patch_names.size());
      auto it = names_.find({2, t});
      src_.patch_names.push_back(it != names_.end() ? it->second : "patch_" + std::to_string(t));
    }
    if (!rtags.empty()) {
      src_.region_names.clear();
      for (int t : rtags) {
        region_index_[t] = static_cast<int>(src_.region_names.size());
        auto it = names_.find({3, t});
        src_.region_names.push_back(it != names_.end() ? it->second : "region_" + std::to_string(t));
      }
    }
  }

  void elements() {
    number_groups();
    const std::size_t blocks = cur_.count("the number of element blocks", 4);
    const std::size_t total = cur_.count("the number of elements", 2);
    cur_.integer("the smallest element tag", 0, kMaxTag);
    cur_.integer("the largest element tag", 0, kMaxTag);
    std::vector<std::pair<long long, std::size_t>> element_tags;  // (tag, line) for the duplicate check
    element_tags.reserve(total);
    const bool with_regions = !region_index_.empty();
    std::vector<Index> nodes;
    for (std::size_t b = 0; b < blocks; ++b) {
      const int dim = static_cast<int>(cur_.integer("an element block's entity dimension", 0, 3));
      const int entity = static_cast<int>(cur_.integer("an element block's entity tag", INT_MIN, INT_MAX));
      const long long type = cur_.integer("an element type", LLONG_MIN, LLONG_MAX);
      const ElementType et = element_type(type);
      if (et.kind == Kind::Unknown)
        cur_.fail("element type " + std::to_string(type) +
                  " is not supported (granflow reads first-order tetrahedra 4, hexahedra 5, prisms 6, pyramids 7, "
                  "triangles 2, quadrangles 3; points and lines are skipped)");
      if (et.kind == Kind::HighOrder)
        cur_.fail("element type " + std::to_string(type) + " (" + et.name +
                  ") is high-order and not supported: mesh with first-order elements (gmsh -order 1)");
      if (et.dim != dim)
        cur_.fail("element type " + std::to_string(type) + " (" + et.name + ") in a block of entity dimension " +
                  std::to_string(dim));
      const std::size_t n = cur_.count("the number of elements in a block", 1 + et.nodes);
      if (n > total - element_tags.size())
        cur_.fail("element blocks hold more elements than the $Elements header's " + std::to_string(total));
      int patch = -1, region = 0;
      if (et.kind == Kind::Face) patch = patch_of_surface(entity);
      if (et.kind == Kind::Cell) region = region_of_volume(entity);
      for (std::size_t i = 0; i < n; ++i) {
        const long long tag = cur_.integer("an element tag", 1, kMaxTag);
        const std::size_t line = cur_.line();
        element_tags.emplace_back(tag, line);
        nodes.clear();
        for (int k = 0; k < et.nodes; ++k) {
          const long long nt = cur_.integer("a node tag of element " + std::to_string(tag), LLONG_MIN, LLONG_MAX);
          const Index id = lookup_.find(nt);
          if (id < 0)
            cur_.fail("element " + std::to_string(tag) + " refers to node " + std::to_string(nt) +
                      ", which $Nodes does not define");
          if (std::find(nodes.begin(), nodes.end(), id) != nodes.end())
            cur_.fail("element " + std::to_string(tag) + " uses node " + std::to_string(nt) + " twice (degenerate element)");
          nodes.push_back(id);
        }
        if (et.kind == Kind::Cell) {
          if (src_.cell_nodes.size() + nodes.size() > static_cast<std::size_t>(INT_MAX))
            cur_.fail("too many cells for one rank (cell node list > 2^31)");
          src_.shapes.push_back(et.shape);
          src_.cell_nodes.insert(src_.cell_nodes.end(), nodes.begin(), nodes.end());
          src_.cell_node_offsets.push_back(static_cast<Index>(src_.cell_nodes.size()));
          if (with_regions) src_.cell_region.push_back(region);
        } else if (et.kind == Kind::Face && patch >= 0) {
          src_.tagged_face_nodes.push_back(nodes);
          src_.tagged_face_patch.push_back(patch);
        }
      }
    }
    if (element_tags.size() != total)
      cur_.fail("the element blocks hold " + std::to_string(element_tags.size()) + " elements, the $Elements header says " +
                std::to_string(total));
    end_of("Elements", " (more elements than the counts say?)");
    std::sort(element_tags.begin(), element_tags.end());
    for (std::size_t i = 1; i < element_tags.size(); ++i)
      if (element_tags[i].first == element_tags[i - 1].first)
        cur_.fail("element tag " + std::to_string(element_tags[i].first) + " is defined twice (lines " +
                      std::to_string(element_tags[i - 1].second) + " and " + std::to_string(element_tags[i].second) + ")",
                  element_tags[i].second);
  }

  void skip_section(const std::string& name) {
    const std::size_t start = cur_.line();
    const std::string end = "$End" + name;
    while (true) {
      if (cur_.at_end())
        cur_.fail("section " + Cursor::section_label(name) + " has no matching $End line (the file is truncated)", start);
      if (cur_.token(end) == end) return;
    }
  }

  void finish() {
    src_.origin = origin_;
    src_.dim = 3;
  }

  Cursor cur_;
  std::string origin_;
  MeshSource src_;
  bool seen_names_ = false, seen_entities_ = false, seen_nodes_ = false, seen_elements_ = false;
  std::size_t elements_line_ = 1;
  std::map<std::pair<int, int>, std::string> names_;
  std::map<int, std::vector<int>> surface_phys_, volume_phys_;
  std::map<int, int> patch_index_, region_index_;
  int unassigned_region_ = -1;
  std::vector<long long> tags_;
  std::vector<std::size_t> tag_lines_;
  NodeLookup lookup_;
};

}  // namespace

MeshSource parse_gmsh(const std::string& text, const std::string& origin) {
  try {
    Parser p(text, origin);
    return p.run();
  } catch (const MeshError&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw MeshError(origin + ": out of memory while reading the mesh");
  } catch (const std::exception& e) {
    // Nothing else is expected; keep the promise that only MeshError leaves the reader.
    throw MeshError(origin + ": failed to read the mesh: " + e.what());
  }
}

MeshSource read_gmsh(const std::string& path) {
  // A regular file of at most input_size_limit(InputKind::Mesh) bytes (core/input_file.hpp).
  const std::string text = read_input_file(path, InputKind::Mesh);
  return parse_gmsh(text, path);
}

}  // namespace granflow
