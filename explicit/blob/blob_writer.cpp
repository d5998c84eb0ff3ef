#include "explicit/blob/blob_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <stdexcept>
#include <string>

#include "common/error.hpp"
#include "empc/blob_format.h"
#include "empc/crc32.h"

namespace empc::expl {

BlobScalar parse_blob_scalar(const std::string& name, const std::string& where) {
  if (name == "float64") return BlobScalar::Float64;
  if (name == "float32") return BlobScalar::Float32;
  throw InputError(where + ": expected 'float64' or 'float32', got '" + name + "'");
}

const char* blob_scalar_name(BlobScalar s) {
  return s == BlobScalar::Float32 ? "float32" : "float64";
}

namespace {

// One controller in blob form; its tree words are byte offsets local to it (blob_format.h).
struct Encoded {
  std::uint32_t p = 0, depth = 0, root = 0;
  std::vector<double> box, hp, laws;      // rounded to the blob's scalar type
  std::vector<std::uint32_t> tree;        // EMPC_TREE_WORDS per split
  std::vector<std::uint32_t> lat;         // lattice records (blob_format.h), back to back
  std::vector<std::uint32_t> lat_starts;  // the word offset of each record in lat
  std::uint32_t lattices = 0, max_lat_laws = 0, max_lat_terms = 0;
  int hp_reused = 0;

  // Identical encodings are stored once.
  std::string key() const {
    std::string k(reinterpret_cast<const char*>(&p), sizeof p);
    for (const auto* v : {&box, &hp, &laws}) {
      const std::uint64_t n = v->size();
      k.append(reinterpret_cast<const char*>(&n), sizeof n);
      k.append(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(double));
    }
    k.append(reinterpret_cast<const char*>(tree.data()), tree.size() * sizeof(std::uint32_t));
    k.append(reinterpret_cast<const char*>(&root), sizeof root);
    k.append(reinterpret_cast<const char*>(lat.data()), lat.size() * sizeof(std::uint32_t));
    return k;
  }
};

class ControllerEncoder {
 public:
  ControllerEncoder(BlobScalar scalar, std::string where)
      : scalar_(scalar), where_(std::move(where)) {}

  Encoded encode(const ExplicitController& c, int p) {
    Encoded e;
    e.p = static_cast<std::uint32_t>(p);
    if (c.theta_lb.size() != p || c.theta_ub.size() != p) {
      fail("theta box", "dimension " + std::to_string(p));
    }
    for (int m = 0; m < p; ++m) e.box.push_back(value(c.theta_lb[m], "theta_lb"));
    for (int m = 0; m < p; ++m) {
      e.box.push_back(value(c.theta_ub[m], "theta_ub"));
      if (!(e.box[m] <= e.box[p + m])) fail("theta box", "theta_lb <= theta_ub");
    }
    check_graph(c);
    check_lattices(c);
    std::map<std::vector<double>, std::uint32_t> hp_index, law_index;
    std::map<std::vector<std::uint32_t>, std::uint32_t> lat_index;  // record -> its offset
    // A child's code as the runtime holds it (its 16 bits, its payload's high bits in 16..19):
    // its hyperplane's index, EMPC_TREE_LEAF | its law's index, or EMPC_TREE_LEAF |
    // EMPC_TREE_LATTICE | its lattice record's offset (blob_format.h). Splits are numbered in the
    // order they are named, which is the order they are queued, so the k-th split taken from the
    // queue is stored k-th: breadth-first.
    const auto code = [&](std::uint32_t index, std::uint32_t max, const char* what) {
      if (index > max) {
        fail("tree",
             std::string("at most ") + std::to_string(max + 1) + " " + what + " per controller");
      }
      return index;
    };
    std::deque<int> queue;
    std::uint32_t named = 0;
    // The code of node `src`; a split is queued and numbered.
    const auto name = [&](int src) -> std::uint32_t {
      const TreeNode& n = c.nodes[static_cast<std::size_t>(src)];
      if (n.left < 0 && n.right < 0 && n.lattice >= 0) {
        const std::uint32_t at =
            lattice(c, c.lattices[static_cast<std::size_t>(n.lattice)], p, law_index, lat_index, e);
        return leaf_code(EMPC_TREE_LEAF | EMPC_TREE_LATTICE,
                         code(at, EMPC_TREE_MAX_LEAF, "lattice words"));
      }
      if (n.left < 0 && n.right < 0) {
        const std::uint32_t law = intern(law_index, law_values(c.laws[n.law], p), e.laws);
        return leaf_code(EMPC_TREE_LEAF, code(law, EMPC_TREE_MAX_LEAF, "laws"));
      }
      const std::string at = "tree node " + std::to_string(src);
      if (n.a.size() != p) fail(at, "a hyperplane of dimension " + std::to_string(p));
      std::vector<double> h;
      for (int m = 0; m < p; ++m) h.push_back(value(n.a[m], at + " a"));
      h.push_back(value(n.b, at + " b"));
      const std::size_t before = hp_index.size();
      const std::uint32_t hp =
          code(intern(hp_index, std::move(h), e.hp), EMPC_TREE_MAX_CODE, "hyperplanes");
      if (hp_index.size() == before) ++e.hp_reused;
      ++named;
      queue.push_back(src);
      return hp;
    };
    e.root = name(0);
    std::vector<std::uint32_t> level_of{0};  // depth of each queued split, by its number
    for (std::uint32_t k = 0; k < named; ++k) {
      const int src = queue.front();
      queue.pop_front();
      e.depth = std::max(e.depth, level_of[k] + 1);
      const TreeNode& n = c.nodes[static_cast<std::size_t>(src)];
      const std::uint32_t first = named;
      const std::uint32_t left = name(n.left), right = name(n.right);
      level_of.resize(named, level_of[k] + 1);
      // word 0: the first split child and the children's high bits; word 1: their 16 bits
      e.tree.push_back((named > first ? code(first, EMPC_TREE_CHILD_MASK, "splits") : 0u) |
                       (left >> 16) << EMPC_TREE_HIGH_SHIFT |
                       (right >> 16) << (EMPC_TREE_HIGH_SHIFT + 4u));
      e.tree.push_back((left & 0xFFFFu) | (right & 0xFFFFu) << 16);
    }
    return e;
  }

  double value(double v, const std::string& what) const {
    const double r =
        scalar_ == BlobScalar::Float32 ? static_cast<double>(static_cast<float>(v)) : v;
    if (!std::isfinite(r)) {
      fail(what, std::string("a finite number in ") + blob_scalar_name(scalar_));
    }
    return r;
  }

 private:
  // Before the breadth-first copy: every index in range, no cycle (depth-first with colours),
  // and the depth and the size of the copy (shared subtrees are copied) within the runtime's
  // bounds.
  void check_graph(const ExplicitController& c) const {
    const int n = static_cast<int>(c.nodes.size());
    if (n == 0) fail("tree", "at least one node");
    for (int i = 0; i < n; ++i) {
      const TreeNode& t = c.nodes[static_cast<std::size_t>(i)];
      const std::string at = "tree node " + std::to_string(i);
      if (t.left < 0 && t.right < 0) {
        const bool law = t.law >= 0 && t.law < static_cast<int>(c.laws.size());
        const bool lattice = t.lattice >= 0 && t.lattice < static_cast<int>(c.lattices.size());
        if (!(law && t.lattice < 0) && !(lattice && t.law < 0)) {
          fail(at, "a law index in [0, " + std::to_string(c.laws.size()) +
                       ") or a lattice index in [0, " + std::to_string(c.lattices.size()) +
                       "), not both");
        }
      } else if (t.left < 0 || t.right < 0) {
        fail(at, "both children or none");
      } else if (t.left >= n || t.right >= n) {
        fail(at, "child indices in [0, " + std::to_string(n) + ")");
      }
    }
    constexpr std::uint64_t kMaxCopy = 1u << 24;
    std::vector<int> colour(static_cast<std::size_t>(n), 0);  // 0 new, 1 on the path, 2 done
    std::vector<std::uint32_t> depth(static_cast<std::size_t>(n), 0);
    std::vector<std::uint64_t> copies(static_cast<std::size_t>(n), 1);
    std::vector<std::pair<int, int>> stack{{0, 0}};  // node, children visited so far
    colour[0] = 1;
    while (!stack.empty()) {
      auto& [node, next] = stack.back();
      const TreeNode& t = c.nodes[static_cast<std::size_t>(node)];
      if (t.left >= 0 && next < 2) {
        const int child = next++ == 0 ? t.left : t.right;
        if (colour[static_cast<std::size_t>(child)] == 1) {
          fail("tree node " + std::to_string(node), "a tree without cycles");
        }
        if (colour[static_cast<std::size_t>(child)] == 0) {
          colour[static_cast<std::size_t>(child)] = 1;
          stack.push_back({child, 0});
        }
        continue;
      }
      if (t.left >= 0) {
        const auto l = static_cast<std::size_t>(t.left), r = static_cast<std::size_t>(t.right);
        depth[static_cast<std::size_t>(node)] = 1 + std::max(depth[l], depth[r]);
        copies[static_cast<std::size_t>(node)] = std::min(kMaxCopy + 1, 1 + copies[l] + copies[r]);
      }
      colour[static_cast<std::size_t>(node)] = 2;
      stack.pop_back();
    }
    if (depth[0] > EMPC_MAX_TREE_DEPTH) {
      fail("tree", "at most " + std::to_string(EMPC_MAX_TREE_DEPTH) + " levels, got " +
                       std::to_string(depth[0]));
    }
    if (copies[0] > kMaxCopy) fail("tree", "at most 2^24 nodes once shared subtrees are copied");
  }

  // A lattice leaf's record (blob_format.h) and its offset in e.lat: its laws interned with the
  // law leaves', identical records stored once.
  std::uint32_t lattice(const ExplicitController& c, const LatticeLeaf& l, int p,
                        std::map<std::vector<double>, std::uint32_t>& law_index,
                        std::map<std::vector<std::uint32_t>, std::uint32_t>& lat_index,
                        Encoded& e) const {
    std::vector<std::uint32_t> laws, masks;
    for (const int law : l.laws) {
      laws.push_back(
          intern(law_index, law_values(c.laws[static_cast<std::size_t>(law)], p), e.laws));
      if (laws.back() > kMaxLatticeLawIndex) {
        fail("lattice", "law indices of at most 16 bits (" +
                            std::to_string(kMaxLatticeLawIndex + 1) + " laws per controller)");
      }
    }
    for (const auto& t : l.terms) masks.insert(masks.end(), t.begin(), t.end());
    const auto n = static_cast<std::uint32_t>(laws.size());
    const auto t0 = static_cast<std::uint32_t>(l.terms[0].size());
    const auto t1 = static_cast<std::uint32_t>(l.terms[1].size());
    std::vector<std::uint32_t> rec{n | t0 << 8 | t1 << 16};
    for (const auto* half : {&laws, &masks}) {
      for (std::size_t i = 0; i < half->size(); i += 2)
        rec.push_back((*half)[i] | (i + 1 < half->size() ? (*half)[i + 1] << 16 : 0u));
    }
    const auto [it, added] = lat_index.emplace(rec, static_cast<std::uint32_t>(e.lat.size()));
    if (added) {
      e.lat_starts.push_back(static_cast<std::uint32_t>(e.lat.size()));
      e.lat.insert(e.lat.end(), rec.begin(), rec.end());
      ++e.lattices;
      e.max_lat_laws = std::max(e.max_lat_laws, n);
      e.max_lat_terms = std::max({e.max_lat_terms, t0, t1});
    }
    return it->second;
  }

  // Every lattice as the runtime reads it (blob_format.h): 1 to EMPC_MAX_LATTICE_LAWS laws in
  // range, masks for each of the EMPC_NU outputs, 1 to EMPC_MAX_LATTICE_TERMS each, every mask
  // nonzero and naming only the lattice's laws.
  void check_lattices(const ExplicitController& c) const {
    static_assert(kMaxLatticeLaws == EMPC_MAX_LATTICE_LAWS, "one limit for table and blob");
    for (std::size_t k = 0; k < c.lattices.size(); ++k) {
      const LatticeLeaf& l = c.lattices[k];
      const std::string at = "lattice " + std::to_string(k);
      const int n = static_cast<int>(l.laws.size());
      if (n < 1 || n > EMPC_MAX_LATTICE_LAWS) {
        fail(at,
             "1 to " + std::to_string(EMPC_MAX_LATTICE_LAWS) + " laws, got " + std::to_string(n));
      }
      for (const int law : l.laws) {
        if (law < 0 || law >= static_cast<int>(c.laws.size()))
          fail(at, "law indices in [0, " + std::to_string(c.laws.size()) + "), got " +
                       std::to_string(law));
      }
      if (l.terms.size() != EMPC_NU) {
        fail(at, "masks for " + std::to_string(EMPC_NU) + " outputs, got " +
                     std::to_string(l.terms.size()));
      }
      for (std::size_t j = 0; j < l.terms.size(); ++j) {
        const std::size_t t = l.terms[j].size();
        if (t < 1 || t > EMPC_MAX_LATTICE_TERMS) {
          fail(at + " output " + std::to_string(j), "1 to " +
                                                        std::to_string(EMPC_MAX_LATTICE_TERMS) +
                                                        " masks, got " + std::to_string(t));
        }
        for (const std::uint16_t m : l.terms[j]) {
          if (m == 0 || (m >> n) != 0)
            fail(at + " output " + std::to_string(j), "masks that are nonzero and name only its " +
                                                          std::to_string(n) + " laws, got " +
                                                          std::to_string(m));
        }
      }
    }
  }

  [[noreturn]] void fail(const std::string& what, const std::string& expected) const {
    throw InputError("controller table: " + where_ + ": " + what + ": expected " + expected);
  }

  std::vector<double> law_values(const ExplicitLaw& law, int p) const {
    if (law.K.rows() != EMPC_NU || law.K.cols() != p || law.k.size() != EMPC_NU) {
      fail("law", "K of " + std::to_string(EMPC_NU) + " x " + std::to_string(p) + " and k of " +
                      std::to_string(EMPC_NU));
    }
    std::vector<double> v;
    for (int i = 0; i < EMPC_NU; ++i) {
      for (int m = 0; m < p; ++m) v.push_back(value(law.K(i, m), "law K"));
    }
    for (int i = 0; i < EMPC_NU; ++i) v.push_back(value(law.k[i], "law k"));
    return v;
  }

  // The index of `v` among the records already in `pool`, appending it if new.
  static std::uint32_t intern(std::map<std::vector<double>, std::uint32_t>& index,
                              std::vector<double> v, std::vector<double>& pool) {
    const auto found = index.find(v);
    if (found != index.end()) return found->second;
    const auto i = static_cast<std::uint32_t>(index.size());
    pool.insert(pool.end(), v.begin(), v.end());
    index.emplace(std::move(v), i);
    return i;
  }

  // A leaf's code as the runtime holds it: the flags, the payload's low bits, and its high bits
  // at 16..19 (blob_format.h).
  static std::uint32_t leaf_code(std::uint32_t flags, std::uint32_t payload) {
    return flags | (payload & ((1u << EMPC_TREE_LOW_BITS) - 1u)) |
           (payload >> EMPC_TREE_LOW_BITS) << 16;
  }

  static constexpr std::uint32_t kMaxLatticeLawIndex = 0xFFFFu;  // 16-bit halves of a record

  BlobScalar scalar_;
  std::string where_;
};

void put_u32(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

void append_scalar(std::vector<std::uint8_t>& out, double v, BlobScalar s) {
  if (s == BlobScalar::Float32) {
    const float f = static_cast<float>(v);
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  } else {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  }
}

std::string node_name(std::size_t node, std::size_t nf) {
  return "node (" + std::to_string(node / nf) + ", " + std::to_string(node % nf) + ")";
}

void check_axis(const std::vector<double>& axis, const char* name) {
  if (axis.size() < 2 || axis.size() > EMPC_MAX_AXIS) {
    throw InputError(std::string("controller table: ") + name + ": expected 2 to " +
                     std::to_string(EMPC_MAX_AXIS) + " points");
  }
  for (std::size_t i = 0; i < axis.size(); ++i) {
    if (!std::isfinite(axis[i]) || (i > 0 && !(axis[i - 1] < axis[i]))) {
      throw InputError(std::string("controller table: ") + name +
                       ": expected finite, strictly increasing values");
    }
  }
}

}  // namespace

ControllerBlobSize controller_blob_size(const ExplicitController& controller, int p,
                                        BlobScalar scalar) {
  ControllerEncoder enc(scalar, "controller");
  const Encoded e = enc.encode(controller, p);
  const std::size_t z = scalar == BlobScalar::Float32 ? 4 : 8;
  ControllerBlobSize out;
  out.splits = static_cast<int>(e.tree.size() / EMPC_TREE_WORDS);
  out.hyperplanes = static_cast<int>(e.hp.size() / (e.p + 1));
  out.laws = static_cast<int>(e.laws.size() / (EMPC_NU * (e.p + 1)));
  out.depth = static_cast<int>(e.depth);
  out.lattices = static_cast<int>(e.lattices);
  out.lattice_words = static_cast<int>(e.lat.size());
  out.max_lattice_laws = static_cast<int>(e.max_lat_laws);
  out.max_lattice_terms = static_cast<int>(e.max_lat_terms);
  // its lattice words' share of the record-start bitmap rounded up to a word
  out.bytes = (e.box.size() + e.hp.size() + e.laws.size()) * z +
              (e.tree.size() + e.lat.size() + (e.lat.size() + 31) / 32 + EMPC_CTRL_WORDS) *
                  sizeof(std::uint32_t);
  return out;
}

namespace {

// The blob's scalar section as it is filled, and where its grid-wide tables start.
struct ScalarSection {
  std::vector<double> values;  // rounded values, in section order
  std::uint32_t speed_axis = 0, fuel_axis = 0, limits = 0, node_scalars = 0;
};

// The axes and the limits, checked as the runtime reads them (strictly increasing when rounded).
ScalarSection grid_scalars(const ControllerTable& table, BlobScalar scalar) {
  ControllerEncoder top(scalar, "limits");
  ScalarSection sc;
  std::vector<double>& v = sc.values;
  for (double x : table.speed_rpm) v.push_back(top.value(x, "speed_rpm"));
  sc.fuel_axis = static_cast<std::uint32_t>(v.size());
  for (double x : table.fuel_mg) v.push_back(top.value(x, "fuel_mg"));
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (i != sc.fuel_axis && !(v[i - 1] < v[i])) {
      throw InputError(
          "controller table: grid axes: expected values that stay strictly "
          "increasing when rounded to " +
          std::string(blob_scalar_name(scalar)));
    }
  }
  sc.limits = static_cast<std::uint32_t>(v.size());
  for (int i = 0; i < 2; ++i) v.push_back(top.value(table.u_min[i], "u_min"));
  for (int i = 0; i < 2; ++i) v.push_back(top.value(table.u_max[i], "u_max"));
  v.push_back(top.value(table.dt_s, "dt_s"));
  for (int i = 0; i < 2; ++i) {
    if (!(v[sc.limits + i] <= v[sc.limits + 2 + i]) || !(table.dt_s > 0)) {
      throw InputError("controller table: limits: expected u_min <= u_max and dt_s > 0");
    }
  }
  sc.node_scalars = static_cast<std::uint32_t>(v.size());
  return sc;
}

// The grid nodes: their scalar records into the section, their word records, and their
// controllers encoded, identical ones once.
struct NodeSection {
  std::vector<Encoded> ctrls;
  std::vector<std::uint32_t> node_words;
};

NodeSection encode_nodes(const ControllerTable& table, BlobScalar scalar, ScalarSection& sc,
                         BlobStats& st) {
  const std::size_t nf = table.fuel_mg.size();
  NodeSection out;
  std::map<std::string, std::uint32_t> ctrl_index;
  std::vector<double>& v = sc.values;
  for (std::size_t n = 0; n < table.nodes.size(); ++n) {
    const GridNodeTables& g = table.nodes[n];
    const std::string where = node_name(n, nf);
    ControllerEncoder enc(scalar, where);
    for (int i = 0; i < 2; ++i) v.push_back(enc.value(g.x_ss[i], "x_ss"));
    for (int i = 0; i < 2; ++i) v.push_back(enc.value(g.u_ss[i], "u_ss"));
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) v.push_back(enc.value(g.A(i, j), "A"));
    }
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) v.push_back(enc.value(g.B(i, j), "B"));
    }
    for (int i = 0; i < 2; ++i) v.push_back(enc.value(g.Bf[i], "Bf"));
    v.push_back(enc.value(g.x_egr_split, "x_egr_split"));
    out.node_words.push_back(g.feasible ? EMPC_NODE_FEASIBLE : 0u);
    for (const auto* set : {&g.fb, &g.ff}) {
      const bool fb = set == &g.fb;
      if (set->empty() || set->size() > 2) {
        throw InputError("controller table: " + where + ": " + (fb ? "fb" : "ff") +
                         ": expected 1 or 2 tuning variants, got " + std::to_string(set->size()));
      }
      std::uint32_t slot[2];
      for (std::size_t k = 0; k < set->size(); ++k) {
        ControllerEncoder venc(scalar,
                               where + " " + (fb ? "fb" : "ff") + " variant " + std::to_string(k));
        Encoded e = venc.encode((*set)[k], fb ? EMPC_P_FB : EMPC_P_FF);
        const auto [it, added] =
            ctrl_index.emplace(e.key(), static_cast<std::uint32_t>(out.ctrls.size()));
        if (added) {
          out.ctrls.push_back(std::move(e));
        } else {
          ++st.controllers_shared;
        }
        slot[k] = it->second;
      }
      if (set->size() == 1) slot[1] = slot[0];
      out.node_words.push_back(slot[0]);
      out.node_words.push_back(slot[1]);
    }
  }
  return out;
}

// The controllers' tables: box, hyperplanes and laws into the scalars; records, split records
// and lattice records into their word tables.
struct ControllerSections {
  std::vector<std::uint32_t> ctrl_words, tree_words, lat_words;
  std::vector<std::uint32_t> lat_starts;  // the record-start bitmap over lat_words
};

ControllerSections lay_out_controllers(const std::vector<Encoded>& ctrls, ScalarSection& sc,
                                       BlobStats& st) {
  ControllerSections out;
  std::vector<double>& v = sc.values;
  for (const Encoded& e : ctrls) {
    const auto box = static_cast<std::uint32_t>(v.size());
    v.insert(v.end(), e.box.begin(), e.box.end());
    const auto hp_first = static_cast<std::uint32_t>(v.size());
    v.insert(v.end(), e.hp.begin(), e.hp.end());
    const auto law_first = static_cast<std::uint32_t>(v.size());
    v.insert(v.end(), e.laws.begin(), e.laws.end());
    const auto n_splits = static_cast<std::uint32_t>(e.tree.size() / EMPC_TREE_WORDS);
    const auto n_hp = static_cast<std::uint32_t>(e.hp.size() / (e.p + 1));
    const auto n_laws = static_cast<std::uint32_t>(e.laws.size() / (EMPC_NU * (e.p + 1)));
    std::uint32_t rec[EMPC_CTRL_WORDS];
    rec[EMPC_C_P] = e.p;
    rec[EMPC_C_N_SPLITS] = n_splits;
    rec[EMPC_C_SPLIT_FIRST] = static_cast<std::uint32_t>(out.tree_words.size() / EMPC_TREE_WORDS);
    rec[EMPC_C_N_HP] = n_hp;
    rec[EMPC_C_HP_FIRST] = hp_first;
    rec[EMPC_C_N_LAWS] = n_laws;
    rec[EMPC_C_LAW_FIRST] = law_first;
    rec[EMPC_C_BOX] = box;
    rec[EMPC_C_DEPTH] = e.depth;
    rec[EMPC_C_ROOT] = e.root;
    // for now from the lattice table's start; made relative to the record by assemble_words. A
    // controller without lattice leaves has all-zero lattice fields, as a blob without any has.
    rec[EMPC_C_LAT_FIRST] = e.lat.empty() ? 0u : static_cast<std::uint32_t>(out.lat_words.size());
    rec[EMPC_C_N_LAT_WORDS] = static_cast<std::uint32_t>(e.lat.size());
    out.ctrl_words.insert(out.ctrl_words.end(), rec, rec + EMPC_CTRL_WORDS);
    out.tree_words.insert(out.tree_words.end(), e.tree.begin(), e.tree.end());
    const auto lat_base = static_cast<std::uint32_t>(out.lat_words.size());
    out.lat_words.insert(out.lat_words.end(), e.lat.begin(), e.lat.end());
    out.lat_starts.resize((out.lat_words.size() + 31) / 32, 0u);
    for (const std::uint32_t s : e.lat_starts)
      out.lat_starts[(lat_base + s) / 32] |= 1u << ((lat_base + s) % 32);
    st.lattices += static_cast<int>(e.lattices);
    st.max_lattice_laws = std::max(st.max_lattice_laws, static_cast<int>(e.max_lat_laws));
    st.max_lattice_terms = std::max(st.max_lattice_terms, static_cast<int>(e.max_lat_terms));
    st.tree_nodes += static_cast<int>(2 * n_splits + 1);  // splits and leaves
    st.splits += static_cast<int>(n_splits);
    st.hyperplanes += static_cast<int>(n_hp);
    st.laws += static_cast<int>(n_laws);
    st.hyperplanes_deduped += e.hp_reused;
    st.max_depth = std::max(st.max_depth, static_cast<int>(e.depth));
  }
  return out;
}

// The word section, node words first, and where each of its tables starts.
struct WordSection {
  std::vector<std::uint32_t> words;
  std::uint32_t node_words = 0, ctrl_words = 0, tree_words = 0, lat_words = 0, lat_starts = 0;
};

WordSection assemble_words(const NodeSection& nodes, const ControllerSections& c) {
  WordSection w;
  std::vector<std::uint32_t>& words = w.words;
  words = nodes.node_words;
  w.ctrl_words = static_cast<std::uint32_t>(words.size());
  words.insert(words.end(), c.ctrl_words.begin(), c.ctrl_words.end());
  w.tree_words = static_cast<std::uint32_t>(words.size());
  words.insert(words.end(), c.tree_words.begin(), c.tree_words.end());
  w.lat_words = c.lat_words.empty() ? 0u : static_cast<std::uint32_t>(words.size());
  words.insert(words.end(), c.lat_words.begin(), c.lat_words.end());
  w.lat_starts = c.lat_starts.empty() ? 0u : static_cast<std::uint32_t>(words.size());
  words.insert(words.end(), c.lat_starts.begin(), c.lat_starts.end());
  // EMPC_C_LAT_FIRST counts from the controller's own record (blob_format.h)
  for (std::size_t k = 0; k < nodes.ctrls.size(); ++k) {
    const std::size_t at = w.ctrl_words + k * EMPC_CTRL_WORDS;
    if (words[at + EMPC_C_N_LAT_WORDS] != 0)
      words[at + EMPC_C_LAT_FIRST] += w.lat_words - static_cast<std::uint32_t>(at);
  }
  return w;
}

// The header's fields (blob_format.h), the CRC last.
void write_header(std::vector<std::uint8_t>& out, const ControllerTable& table, BlobScalar scalar,
                  const ScalarSection& sc, const WordSection& w, const ControllerSections& c,
                  std::size_t n_ctrl, std::size_t words_offset, std::size_t total,
                  const BlobStats& st) {
  const auto u32 = [](std::size_t v) { return static_cast<std::uint32_t>(v); };
  put_u32(out, EMPC_H_MAGIC, EMPC_BLOB_MAGIC);
  put_u32(out, EMPC_H_VERSION, EMPC_BLOB_VERSION);
  put_u32(out, EMPC_H_TOTAL_SIZE, u32(total));
  put_u32(out, EMPC_H_HEADER_SIZE, EMPC_BLOB_HEADER_SIZE);
  put_u32(out, EMPC_H_SCALAR_TYPE,
          scalar == BlobScalar::Float32 ? EMPC_SCALAR_FLOAT32 : EMPC_SCALAR_FLOAT64);
  put_u32(out, EMPC_H_NX, EMPC_NX);
  put_u32(out, EMPC_H_NU, EMPC_NU);
  put_u32(out, EMPC_H_P_FB, EMPC_P_FB);
  put_u32(out, EMPC_H_P_FF, EMPC_P_FF);
  put_u32(out, EMPC_H_N_SPEED, u32(table.speed_rpm.size()));
  put_u32(out, EMPC_H_N_FUEL, u32(table.fuel_mg.size()));
  put_u32(out, EMPC_H_N_CTRL, u32(n_ctrl));
  put_u32(out, EMPC_H_N_TREE_NODES, u32(c.tree_words.size() / EMPC_TREE_WORDS));
  put_u32(out, EMPC_H_N_SCALARS, u32(sc.values.size()));
  put_u32(out, EMPC_H_N_WORDS, u32(w.words.size()));
  put_u32(out, EMPC_H_SCALARS_OFFSET, EMPC_BLOB_HEADER_SIZE);
  put_u32(out, EMPC_H_WORDS_OFFSET, u32(words_offset));
  put_u32(out, EMPC_H_SPEED_AXIS, sc.speed_axis);
  put_u32(out, EMPC_H_FUEL_AXIS, sc.fuel_axis);
  put_u32(out, EMPC_H_LIMITS, sc.limits);
  put_u32(out, EMPC_H_NODE_SCALARS, sc.node_scalars);
  put_u32(out, EMPC_H_NODE_WORDS, w.node_words);
  put_u32(out, EMPC_H_CTRL_WORDS, w.ctrl_words);
  put_u32(out, EMPC_H_TREE_WORDS, w.tree_words);
  put_u32(out, EMPC_H_MAX_DEPTH, u32(st.max_depth));
  put_u32(out, EMPC_H_N_LAT_WORDS, u32(c.lat_words.size()));
  put_u32(out, EMPC_H_LAT_WORDS, w.lat_words);
  put_u32(out, EMPC_H_LAT_STARTS, w.lat_starts);
  put_u32(out, EMPC_H_MAX_LAT_LAWS, u32(st.max_lattice_laws));
  put_u32(out, EMPC_H_MAX_LAT_TERMS, u32(st.max_lattice_terms));
  put_u32(out, EMPC_H_CRC32,
          empc_crc32(0, out.data() + EMPC_H_CRC_START, total - EMPC_H_CRC_START));
}

}  // namespace

std::vector<std::uint8_t> write_blob(const ControllerTable& table, BlobScalar scalar,
                                     BlobStats* stats) {
  check_axis(table.speed_rpm, "speed_rpm");
  check_axis(table.fuel_mg, "fuel_mg");
  const std::size_t ns = table.speed_rpm.size(), nf = table.fuel_mg.size();
  if (table.nodes.size() != ns * nf) {
    throw InputError("controller table: nodes: expected " + std::to_string(ns * nf) +
                     " (speed x fuel), got " + std::to_string(table.nodes.size()));
  }
  BlobStats st;
  ScalarSection sc = grid_scalars(table, scalar);
  const NodeSection nodes = encode_nodes(table, scalar, sc, st);
  const ControllerSections c = lay_out_controllers(nodes.ctrls, sc, st);
  const WordSection w = assemble_words(nodes, c);

  const std::size_t ssize = scalar == BlobScalar::Float32 ? 4 : 8;
  const std::size_t words_offset = (EMPC_BLOB_HEADER_SIZE + sc.values.size() * ssize + 7) / 8 * 8;
  const std::size_t total = words_offset + w.words.size() * 4;
  if (total > 0xFFFFFFF0u) throw InputError("controller table: expected a blob below 4 GB");

  std::vector<std::uint8_t> out(EMPC_BLOB_HEADER_SIZE, 0);
  for (double v : sc.values) append_scalar(out, v, scalar);
  out.resize(words_offset, 0);
  for (std::uint32_t x : w.words) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  write_header(out, table, scalar, sc, w, c, nodes.ctrls.size(), words_offset, total, st);

  if (stats) {
    st.bytes = total;
    st.scalar_bytes = sc.values.size() * ssize;
    st.word_bytes = w.words.size() * 4;
    st.lattice_words = static_cast<int>(c.lat_words.size());
    st.controllers = static_cast<int>(nodes.ctrls.size());
    st.split_bytes = EMPC_TREE_WORDS * 4;
    st.hyperplane_fb_bytes = (EMPC_P_FB + 1) * ssize;
    st.hyperplane_ff_bytes = (EMPC_P_FF + 1) * ssize;
    st.law_fb_bytes = EMPC_NU * (EMPC_P_FB + 1) * ssize;
    st.law_ff_bytes = EMPC_NU * (EMPC_P_FF + 1) * ssize;
    *stats = st;
  }
  return out;
}

}  // namespace empc::expl
