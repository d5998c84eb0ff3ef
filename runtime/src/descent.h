#ifndef EMPC_DESCENT_H
#define EMPC_DESCENT_H
/* Point location in the blob: a controller's tree descended to the leaf that holds theta, and
 * the leaf's law evaluated. Private to the runtime. The step asks this file for a corner's first
 * move only through blob_moves (and empc_eval_node through eval_controller); how the blob
 * locates theta is this file's business alone. */
#include "step_kernels.h"

/* A controller's record, read once into locals. */
typedef struct ctrl_view {
  const unsigned char* splits; /* its split records */
  const unsigned char* hp;     /* its hyperplanes */
  const unsigned char* law;    /* its laws */
  const unsigned char* box;    /* theta_lb then theta_ub */
  uint32_t root, root_hp, depth;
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
  v.root = empc_rd_u32(rec + 4u * EMPC_C_ROOT);
  v.root_hp = empc_rd_u32(rec + 4u * EMPC_C_ROOT_HP);
  v.depth = empc_rd_u32(rec + 4u * EMPC_C_DEPTH);
  return v;
}

/* Where the split record, hyperplane or law at a byte offset of a tree is (blob_format.h: the
 * offsets are stored so that finding a record is one addition). */
EMPC_HOT const unsigned char* split_at(const ctrl_view* v, uint32_t ref) {
  return v->splits + ref;
}
EMPC_HOT const unsigned char* hp_at(const ctrl_view* v, uint32_t hp) {
  return v->hp + hp;
}
EMPC_HOT const unsigned char* law_at(const ctrl_view* v, uint32_t law) {
  return v->law + law;
}

/* Requests what a descent of this controller reads first: the box, the root's record and its
 * hyperplane. The feedback's controllers are known before the feedforward is computed, so their
 * first reads can be on their way while the feedforward's trees are descended. */
EMPC_HOT void prefetch_start(const ctrl_view* v, const uint32_t p, const int f32) {
  EMPC_PREFETCH(v->box);
  EMPC_PREFETCH(v->box + (f32 ? 4u : 8u) * (2u * p - 1u)); /* theta_ub's end: maybe a line on */
  EMPC_PREFETCH(split_at(v, 0));
  EMPC_PREFETCH(hp_at(v, v->root_hp));
}

/* One level: which child of split `ref` (hyperplane `hp`) theta lies on, as that child's
 * reference and hyperplane; going left means a' theta <= b. The side picks the word pair by
 * arithmetic, not by a branch. */
EMPC_HOT void descend(const ctrl_view* v, uint32_t* ref, uint32_t* hp, const double* theta,
                      const uint32_t p, const int f32) {
  const unsigned char* const rec = split_at(v, *ref);
  const unsigned char* const h = hp_at(v, *hp);
  const size_t side = dot(h, theta, p, f32) > rd_at(h + (f32 ? 4u : 8u) * p, f32);
  *ref = empc_rd_u32(rec + 8u * side);
  *hp = empc_rd_u32(rec + 8u * side + 4u);
}

/* The law (its offset) a descent ended at. After a successful init every descent ends at a leaf
 * within its depth; law 0 (which init proved exists) keeps even a broken promise inside the
 * blob. */
EMPC_HOT uint32_t leaf_law(uint32_t ref) {
  return (ref & EMPC_TREE_LEAF) ? ref & ~EMPC_TREE_LEAF : 0u;
}

/* What a descent reads next at child `ref`: its split record, or a leaf's law. */
EMPC_HOT const unsigned char* child_at(const ctrl_view* v, uint32_t ref) {
  return (ref & EMPC_TREE_LEAF) ? law_at(v, ref & ~EMPC_TREE_LEAF) : split_at(v, ref);
}

/* out = K theta + k of the law at offset `law`. */
EMPC_HOT void eval_law(const ctrl_view* v, uint32_t law, const double* theta, double out[2],
                       const uint32_t p, const int f32) {
  const size_t z = f32 ? 4u : 8u;
  const unsigned char* const k = law_at(v, law);
  out[0] = dot(k, theta, p, f32) + rd_at(k + z * EMPC_NU * p, f32);
  out[1] = dot(k + z * p, theta, p, f32) + rd_at(k + z * (EMPC_NU * p + 1), f32);
}

/* Clamps theta onto the controller's box (returns 1 if it moved), descends its tree and
 * evaluates the leaf's law: out = K theta + k. Returns the levels descended in *levels. p is a
 * constant (init proved the controller has it). */
EMPC_HOT int eval_controller(const empc_ctrl* c, uint32_t ctrl, double* theta, double out[2],
                             uint32_t* levels, const uint32_t p, const int f32) {
  const ctrl_view v = view_controller(c, ctrl, f32);
  uint32_t lvl, ref = v.root, hp = v.root_hp;
  const int clamped = clamp_theta(theta, v.box, p, f32);
  /* init proved every path reaches a leaf within `depth` levels; the bound makes it explicit */
  for (lvl = 0; lvl < v.depth && !(ref & EMPC_TREE_LEAF); ++lvl)
    descend(&v, &ref, &hp, theta, p, f32);
  *levels = lvl;
  eval_law(&v, leaf_law(ref), theta, out, p, f32);
  return clamped;
}

/* The first moves of four corners' controllers of one kind at their theta (already clamped onto
 * each box): the four trees descended in lockstep, then the laws; levels[n] counts corner n's
 * levels. The four descents are independent chains of dependent loads; interleaved level by
 * level the processor overlaps them, where one after the other each waited for its own loads
 * (and a mispredicted leaf exit) before the next began. */
EMPC_HOT void blob_moves(const ctrl_view v[4], double theta[4][EMPC_P_MAX], double out[4][2],
                         uint32_t levels[4], const uint32_t p, const int f32) {
  uint32_t ref[4], hp[4], n, lvl, deepest = 0;
  for (n = 0; n < 4; ++n) {
    ref[n] = v[n].root;
    hp[n] = v[n].root_hp;
    levels[n] = 0;
    if (v[n].depth > deepest) deepest = v[n].depth;
  }
  /* init proved every path of a tree reaches a leaf within its depth, so within `deepest`
   * levels every corner is at a leaf; the bound makes it explicit. */
  for (lvl = 0; lvl < deepest; ++lvl) {
    uint32_t walking = 0;
    for (n = 0; n < 4; ++n) {
      if (ref[n] & EMPC_TREE_LEAF) continue;
      {
        /* Fetch the next level while this one's dot product runs: the split's record names
         * both children and their hyperplanes, so what the next level reads (a child split's
         * record and hyperplane, or a leaf's law) can be requested now, one memory access ahead
         * of the descent. A leaf child's hyperplane word is 0: the root's, in the cache anyway. */
        const unsigned char* const rec = split_at(&v[n], ref[n]);
        EMPC_PREFETCH(child_at(&v[n], empc_rd_u32(rec)));
        EMPC_PREFETCH(child_at(&v[n], empc_rd_u32(rec + 8u)));
        EMPC_PREFETCH(hp_at(&v[n], empc_rd_u32(rec + 4u)));
        EMPC_PREFETCH(hp_at(&v[n], empc_rd_u32(rec + 12u)));
      }
      descend(&v[n], &ref[n], &hp[n], theta[n], p, f32);
      ++levels[n];
      walking = 1;
    }
    if (!walking) break;
  }
  for (n = 0; n < 4; ++n) eval_law(&v[n], leaf_law(ref[n]), theta[n], out[n], p, f32);
}

#endif /* EMPC_DESCENT_H */
