#ifndef EMPC_DESCENT_H
#define EMPC_DESCENT_H
/* Point location in the blob: a controller's tree descended to the leaf that holds theta, and
 * the leaf's law evaluated (or, at a lattice leaf, its laws and their max-min). Private to the
 * runtime. The step asks this file for a corner's first move only through blob_moves (and
 * empc_eval_node through eval_controller); how the blob locates theta is this file's business
 * alone. */
#include "lattice_kernels.h"
#include "step_kernels.h"

/* A controller's record, read once into locals. */
typedef struct ctrl_view {
  const unsigned char* splits; /* its split records */
  const unsigned char* hp;     /* its hyperplanes */
  const unsigned char* law;    /* its laws */
  const unsigned char* box;    /* theta_lb then theta_ub */
  const unsigned char* rec;    /* its record: where its lattice records are, read when needed */
  uint32_t root, depth;        /* the root's code (blob_format.h), the deepest leaf's level */
  size_t hp_bytes, law_bytes;  /* one hyperplane, one law */
} ctrl_view;

EMPC_HOT const unsigned char* ctrl_record(const empc_ctrl* c, uint32_t ctrl) {
  return c->blob + c->words_offset + 4u * ((size_t)c->ctrl_words + (size_t)ctrl * EMPC_CTRL_WORDS);
}

EMPC_HOT ctrl_view view_controller(const empc_ctrl* c, uint32_t ctrl, const int f32) {
  const unsigned char* const s = c->blob + c->scalars_offset;
  const unsigned char* const wd = c->blob + c->words_offset;
  const unsigned char* const rec = ctrl_record(c, ctrl);
  ctrl_view v;
  v.splits = wd + 4u * ((size_t)c->tree_words +
                        (size_t)empc_rd_u32(rec + 4u * EMPC_C_SPLIT_FIRST) * EMPC_TREE_WORDS);
  v.hp = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_HP_FIRST), f32);
  v.law = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_LAW_FIRST), f32);
  v.box = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_BOX), f32);
  /* only a lattice leaf reads where its controller's lattice records are (counted from the
   * record, so the record is all it needs): a law leaf's step pays nothing for it */
  v.rec = rec;
  v.root = empc_rd_u32(rec + 4u * EMPC_C_ROOT);
  v.depth = empc_rd_u32(rec + 4u * EMPC_C_DEPTH);
  v.hp_bytes = (f32 ? 4u : 8u) * ((size_t)empc_rd_u32(rec + 4u * EMPC_C_P) + 1u);
  v.law_bytes = EMPC_NU * v.hp_bytes;
  return v;
}

/* A descent's position: the split it is at (its index from the controller's first) and the
 * code its parent named it by (blob_format.h), or a leaf's code once the descent is over. */
typedef struct tree_pos {
  uint32_t split, code;
} tree_pos;

/* Where split `index`, hyperplane `hp` or law `law` is. */
EMPC_HOT const unsigned char* split_at(const ctrl_view* v, uint32_t index) {
  return v->splits + 4u * EMPC_TREE_WORDS * (size_t)index;
}
EMPC_HOT const unsigned char* hp_at(const ctrl_view* v, uint32_t hp) {
  return v->hp + v->hp_bytes * hp;
}
EMPC_HOT const unsigned char* law_at(const ctrl_view* v, uint32_t law) {
  return v->law + v->law_bytes * law;
}
EMPC_HOT const unsigned char* lattice_at(const ctrl_view* v, uint32_t offset) {
  return v->rec + 4u * ((size_t)empc_rd_u32(v->rec + 4u * EMPC_C_LAT_FIRST) + offset);
}

/* A leaf's code names a lattice record (else a law). */
EMPC_HOT int is_lattice(uint32_t code) {
  return (code & (EMPC_TREE_LEAF | EMPC_TREE_LATTICE)) == (EMPC_TREE_LEAF | EMPC_TREE_LATTICE);
}

/* Where a lattice leaf's record is. */
EMPC_HOT const unsigned char* leaf_lattice(const ctrl_view* v, uint32_t code) {
  return lattice_at(v, EMPC_TREE_PAYLOAD(code));
}

/* Requests a lattice leaf's record. A call of its own: the compiler cannot turn it into work
 * done for every leaf (it did, computing the lattice address of law leaves too). */
EMPC_APART void prefetch_lattice(const ctrl_view* v, uint32_t code) {
  EMPC_PREFETCH(leaf_lattice(v, code));
}

/* Requests what a leaf reads first: its law, or its lattice record. */
EMPC_HOT void prefetch_leaf(const ctrl_view* v, uint32_t code) {
  if (EMPC_UNLIKELY(code & EMPC_TREE_LATTICE)) {
    prefetch_lattice(v, code);
  } else {
    EMPC_PREFETCH(law_at(v, EMPC_TREE_PAYLOAD(code)));
  }
}

/* Requests what a descent of this controller reads first: the box, the root's record and its
 * hyperplane (a leaf root's law). The feedback's controllers are known before the feedforward is
 * computed, so their first reads can be on their way while the feedforward's trees are
 * descended. */
EMPC_HOT void prefetch_start(const ctrl_view* v, const uint32_t p, const int f32) {
  EMPC_PREFETCH(v->box);
  EMPC_PREFETCH(v->box + (f32 ? 4u : 8u) * (2u * p - 1u)); /* theta_ub's end: maybe a line on */
  EMPC_PREFETCH(split_at(v, 0));
  if (v->root & EMPC_TREE_LEAF) {
    prefetch_leaf(v, v->root);
  } else {
    EMPC_PREFETCH(hp_at(v, v->root));
  }
}

/* The split children of split `at`, from its record: the child on `side` (0 left, 1 right), as
 * its position; going left means a' theta <= b. Both words of the record are one 8-byte read:
 * the high bits of a leaf's payload (word 0) cost no load of their own. */
EMPC_HOT tree_pos child_pos(const unsigned char* rec, const size_t side) {
  const uint32_t first = empc_rd_u32(rec), codes = empc_rd_u32(rec + 4u);
  const uint32_t left_split = (codes & EMPC_TREE_LEAF) == 0u;
  tree_pos c;
  c.code = EMPC_TREE_CODE(first, codes, (uint32_t)side);
  c.split = (first & EMPC_TREE_CHILD_MASK) + (uint32_t)(side & left_split);
  return c;
}

/* One level: which child of the split at `pos` theta lies on. The side picks the child's code by
 * arithmetic, not by a branch. */
EMPC_HOT void descend(const ctrl_view* v, tree_pos* pos, const double* theta, const uint32_t p,
                      const int f32) {
  const unsigned char* const h = hp_at(v, pos->code);
  const size_t side = dot(h, theta, p, f32) > rd_at(h + (f32 ? 4u : 8u) * p, f32);
  *pos = child_pos(split_at(v, pos->split), side);
}

/* The law a descent ended at (a law leaf). After a successful init every descent ends at a leaf
 * within its depth; law 0 (which init proved exists) keeps even a broken promise inside the
 * blob. */
EMPC_HOT uint32_t leaf_law(uint32_t code) {
  return (code & EMPC_TREE_LEAF) ? EMPC_TREE_PAYLOAD(code) : 0u;
}

/* Requests what a descent reads at the children of the split record `rec`: a split's record and
 * hyperplane, or a leaf's law. A lattice leaf's record is not requested here: telling the two
 * leaves apart at every level cost law leaves about 100 instructions a step (callgrind, demo
 * blob), so the record is read once the descents are over, and the law address requested for it
 * is a harmless miss. A leaf's high payload bits (word 0) are assembled only for a leaf child: a
 * split child has none. */
EMPC_HOT void prefetch_children(const ctrl_view* v, const unsigned char* rec) {
  const uint32_t first = empc_rd_u32(rec), codes = empc_rd_u32(rec + 4u);
  const uint32_t split = first & EMPC_TREE_CHILD_MASK;
  const uint32_t left_split = (codes & EMPC_TREE_LEAF) == 0u;
  uint32_t side;
  for (side = 0; side < 2u; ++side) {
    const uint32_t code = (codes >> (16u * side)) & 0xFFFFu;
    if (code & EMPC_TREE_LEAF) {
      EMPC_PREFETCH(law_at(v, EMPC_TREE_PAYLOAD(EMPC_TREE_CODE(first, codes, side))));
    } else {
      EMPC_PREFETCH(split_at(v, split + (side & left_split)));
      EMPC_PREFETCH(hp_at(v, code));
    }
  }
}

/* out = K theta + k of law `law`. */
EMPC_HOT void eval_law(const ctrl_view* v, uint32_t law, const double* theta, double out[2],
                       const uint32_t p, const int f32) {
  law_rows(law_at(v, law), theta, p, f32, out);
}

/* 16-bit entry i of a lattice record's run of halves at `w` (two per word, the first low: so
 * entry i is the two bytes at 2 i, one 16-bit load; a shift and mask of the word cost 15 % of
 * a lattice leaf's instructions). */
EMPC_HOT uint32_t lattice_half(const unsigned char* w, uint32_t i) {
  return empc_rd_u16(w + 2u * (size_t)i);
}

/* Requests the laws of the lattice record at `rec`: both ends of each (a law may straddle a
 * line). Init proved n <= EMPC_MAX_LATTICE_LAWS; the bound makes it explicit. */
EMPC_HOT void prefetch_lattice_laws(const ctrl_view* v, const unsigned char* rec) {
  const uint32_t n = EMPC_LAT_N_LAWS(empc_rd_u32(rec));
  uint32_t i;
  for (i = 0; i < n && i < EMPC_MAX_LATTICE_LAWS; ++i) {
    const unsigned char* const k = law_at(v, lattice_half(rec + 4u, i));
    EMPC_PREFETCH(k);
    EMPC_PREFETCH(k + v->law_bytes - 1u);
  }
}

/* The values of the lattice record's n laws at theta, per output: val[j][i] is law i's row j
 * (i < n, bounded by init's proof n <= EMPC_MAX_LATTICE_LAWS); an odd n's last pair is filled
 * with a finite 0 for mask_min. Returns each output's sum of the values in sum[j]. */
EMPC_HOT void lattice_values(const ctrl_view* v, const unsigned char* rec, const uint32_t n,
                             const double* theta, double val[EMPC_NU][EMPC_MAX_LATTICE_LAWS],
                             double sum[EMPC_NU], const uint32_t p, const int f32) {
  uint32_t i;
  sum[0] = sum[1] = 0.0;
  for (i = 0; i < n && i < EMPC_MAX_LATTICE_LAWS; ++i) {
    double rows[EMPC_NU];
    law_rows(law_at(v, lattice_half(rec + 4u, i)), theta, p, f32, rows);
    val[0][i] = rows[0];
    val[1][i] = rows[1];
    sum[0] += val[0][i];
    sum[1] += val[1][i];
  }
  if (i & 1u) val[0][i] = val[1][i] = 0.0;
}

/* out_j = max over output j's masks of (min over the mask's laws of their row j) at theta: the
 * lattice record at `rec` (blob_format.h). Every law is evaluated once (lattice_values), then
 * each mask's min without a branch per law (mask_min, lattice_kernels.h); init proved each
 * output's masks <= EMPC_MAX_LATTICE_TERMS, and the loop's bound makes it explicit. Every law of
 * a record is named by masks of both outputs in nearly every record (99.6 % of the demo blob's
 * rows), so evaluating only the named rows would save nothing worth a test. Min and max drop a
 * NaN, so a non-finite law value (an overflow) is carried into out_j by adding (sum - sum), 0
 * for finite values: the step's finiteness check then holds the command instead of moving on a
 * wrong value. Returns the laws evaluated. */
EMPC_HOT uint32_t eval_lattice(const ctrl_view* v, const unsigned char* rec, const double* theta,
                               double out[2], const uint32_t p, const int f32) {
  const uint32_t head = empc_rd_u32(rec);
  const uint32_t n = EMPC_LAT_N_LAWS(head), pairs = (n + 1u) / 2u;
  const unsigned char* const masks = rec + 4u * (1u + pairs);
  double val[EMPC_NU][EMPC_MAX_LATTICE_LAWS];
  double sum[EMPC_NU];
  uint32_t j, t, first = 0;
  lattice_values(v, rec, n, theta, val, sum, p, f32);
  for (j = 0; j < EMPC_NU; ++j) {
    const uint32_t terms = EMPC_LAT_N_TERMS(head, j);
    double best = mask_min(val[j], lattice_half(masks, first), pairs);
    for (t = 1; t < terms && t < EMPC_MAX_LATTICE_TERMS; ++t) {
      const double term = mask_min(val[j], lattice_half(masks, first + t), pairs);
      best = term > best ? term : best;
    }
    first += terms;
    out[j] = best + (sum[j] - sum[j]);
  }
  return n;
}

/* Clamps theta onto the controller's box (returns 1 if it moved), descends its tree and
 * evaluates the leaf: out = K theta + k of its law, or its lattice's max-min. Returns the levels
 * descended in *levels and the laws evaluated in *laws. p is a constant (init proved the
 * controller has it). */
EMPC_HOT int eval_controller(const empc_ctrl* c, uint32_t ctrl, double* theta, double out[2],
                             uint32_t* levels, uint32_t* laws, const uint32_t p, const int f32) {
  const ctrl_view v = view_controller(c, ctrl, f32);
  tree_pos pos;
  uint32_t lvl;
  const int clamped = clamp_theta(theta, v.box, p, f32);
  pos.split = 0;
  pos.code = v.root;
  /* init proved every path reaches a leaf within `depth` levels; the bound makes it explicit */
  for (lvl = 0; lvl < v.depth && !(pos.code & EMPC_TREE_LEAF); ++lvl)
    descend(&v, &pos, theta, p, f32);
  *levels = lvl;
  if (is_lattice(pos.code)) {
    *laws = eval_lattice(&v, leaf_lattice(&v, pos.code), theta, out, p, f32);
  } else {
    eval_law(&v, leaf_law(pos.code), theta, out, p, f32);
    *laws = 1;
  }
  return clamped;
}

/* Corners `first` to 3's leaves, the first a lattice leaf: the lattice records requested
 * together (their misses overlap), then every lattice's laws, then each corner's leaf
 * evaluated. Returns the laws they evaluated. */
EMPC_HOT uint32_t lattice_corners(const ctrl_view v[4], const tree_pos pos[4],
                                  double theta[4][EMPC_P_MAX], double out[4][2],
                                  const uint32_t first, const uint32_t p, const int f32) {
  uint32_t n, laws = 0;
  for (n = first; n < 4; ++n) {
    if (is_lattice(pos[n].code)) EMPC_PREFETCH(leaf_lattice(&v[n], pos[n].code));
  }
  for (n = first; n < 4; ++n) {
    if (is_lattice(pos[n].code)) prefetch_lattice_laws(&v[n], leaf_lattice(&v[n], pos[n].code));
  }
  for (n = first; n < 4; ++n) {
    if (is_lattice(pos[n].code)) {
      laws += eval_lattice(&v[n], leaf_lattice(&v[n], pos[n].code), theta[n], out[n], p, f32);
    } else {
      eval_law(&v[n], leaf_law(pos[n].code), theta[n], out[n], p, f32);
      ++laws;
    }
  }
  return laws;
}

/* lattice_corners for each tree kind and scalar type, out of line: inlined into the descent it
 * made the law leaves' step 3 % slower (12 ns of 405 in FF MPC mode on the demo blob, a timing
 * loop over a recorded walk), though it never ran there. Each copy keeps p and the scalar type
 * constant. */
EMPC_APART uint32_t lattice_fb_f32(const ctrl_view v[4], const tree_pos pos[4],
                                   double theta[4][EMPC_P_MAX], double out[4][2], uint32_t first) {
  return lattice_corners(v, pos, theta, out, first, EMPC_P_FB, 1);
}
EMPC_APART uint32_t lattice_fb_f64(const ctrl_view v[4], const tree_pos pos[4],
                                   double theta[4][EMPC_P_MAX], double out[4][2], uint32_t first) {
  return lattice_corners(v, pos, theta, out, first, EMPC_P_FB, 0);
}
EMPC_APART uint32_t lattice_ff_f32(const ctrl_view v[4], const tree_pos pos[4],
                                   double theta[4][EMPC_P_MAX], double out[4][2], uint32_t first) {
  return lattice_corners(v, pos, theta, out, first, EMPC_P_FF, 1);
}
EMPC_APART uint32_t lattice_ff_f64(const ctrl_view v[4], const tree_pos pos[4],
                                   double theta[4][EMPC_P_MAX], double out[4][2], uint32_t first) {
  return lattice_corners(v, pos, theta, out, first, EMPC_P_FF, 0);
}

/* The first moves of four corners' controllers of one kind at their theta (already clamped onto
 * each box): the four trees descended in lockstep, then the leaves (a lattice leaf's laws all
 * requested before any corner's leaf is evaluated); levels[n] counts corner n's levels. Returns
 * the laws the four leaves evaluated (4 at law leaves: the counter costs them nothing). The four
 * descents are independent chains of dependent loads; interleaved level by level the processor
 * overlaps them, where one after the other each waited for its own loads (and a mispredicted leaf
 * exit) before the next began. */
EMPC_HOT uint32_t blob_moves(const ctrl_view v[4], double theta[4][EMPC_P_MAX], double out[4][2],
                             uint32_t levels[4], const uint32_t p, const int f32) {
  tree_pos pos[4];
  uint32_t n, lvl, deepest = 0, lattices;
  for (n = 0; n < 4; ++n) {
    pos[n].split = 0;
    pos[n].code = v[n].root;
    levels[n] = 0;
    if (v[n].depth > deepest) deepest = v[n].depth;
  }
  /* init proved every path of a tree reaches a leaf within its depth, so within `deepest`
   * levels every corner is at a leaf; the bound makes it explicit. */
  for (lvl = 0; lvl < deepest; ++lvl) {
    uint32_t walking = 0;
    for (n = 0; n < 4; ++n) {
      if (pos[n].code & EMPC_TREE_LEAF) continue;
      {
        /* Fetch the next level while this one's dot product runs: the split's record names
         * both children and their hyperplanes, so what the next level reads (a child split's
         * record and hyperplane, or a leaf's law) can be requested now, one memory access ahead
         * of the descent. */
        prefetch_children(&v[n], split_at(&v[n], pos[n].split));
      }
      descend(&v[n], &pos[n], theta[n], p, f32);
      ++levels[n];
      walking = 1;
    }
    if (!walking) break;
  }
  /* One test for the four corners (a lattice code has both flag bits set), then law leaves as
   * before; a test per corner inside the loop cost law leaves 3 %. */
  lattices = (pos[0].code & pos[0].code << 1) | (pos[1].code & pos[1].code << 1) |
             (pos[2].code & pos[2].code << 1) | (pos[3].code & pos[3].code << 1);
  if (EMPC_UNLIKELY(lattices & EMPC_TREE_LEAF)) {
    if (p == EMPC_P_FB) return (f32 ? lattice_fb_f32 : lattice_fb_f64)(v, pos, theta, out, 0);
    return (f32 ? lattice_ff_f32 : lattice_ff_f64)(v, pos, theta, out, 0);
  }
  for (n = 0; n < 4; ++n) eval_law(&v[n], leaf_law(pos[n].code), theta[n], out[n], p, f32);
  return 4u;
}

#endif /* EMPC_DESCENT_H */
